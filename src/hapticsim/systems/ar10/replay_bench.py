"""`hapticsim bench ar10 --backend replay`: controllers evaluated open loop on a recorded trial.

The recorded frames and the recorded person's sigma_input (`Ar10ReplayPlant`,
`RecordedPerson`) drive each controller through the task's one loop; its commands
(gains, joint references, sigma_input) are compared tick by tick with the recorded
ones. A deterministic loop replayed with the recorded controller reproduces them bit
for bit (tests/test_replay_ar10.py).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from hapticsim.bench.report import format_table
from hapticsim.bench.runner import Trial, TrialResult, make_trials
from hapticsim.errors import ConfigError
from hapticsim.replay import ReplayEnded, read_stream

# The task (MuJoCo, controllers, person) is imported where it is used, as in bench.py:
# a measured start-up cost of about 1.8 s for every `hapticsim` command line.

FINGERS = ("thumb", "index", "middle")
SIGNAL_LABELS = {"force_n": FINGERS, "gains": FINGERS, "recorded_gains": FINGERS}
#: Tolerances of the replay comparison: a gain within 0.05 (5 % of the largest gain,
#: 1.0) and a joint reference within 1 mrad (0.06 deg) count as the same command.
REPLAY_GAIN_TOL = 0.05
REPLAY_JOINT_TOL_RAD = 1e-3



def replay_trials(recording: str | None, controllers: list[str]) -> list[Trial]:
    """One trial per controller on `recording`; ConfigError in one line for a bad file."""
    if not recording:
        raise ConfigError("--backend replay needs --recording FILE.npz")
    replay_trial_task(recording, controllers[0])  # a missing, corrupt or other-system file fails here
    return make_trials("ar10", controllers, [{"backend": "replay", "recording": str(recording)}], [0])


def command_differences(recorded: dict[str, np.ndarray], replayed: dict[str, np.ndarray]) -> dict[str, float]:
    """A replayed controller's commands beside the recorded ones, per tick.

    `recorded`/`replayed` hold ``joint_ref_rad`` (n, n_J), ``gains`` (n, 3) and
    ``sigma_input`` (n,). Returns per finger the RMS and largest |difference| of the
    gains, over all joints those of the joint references, the fractions of ticks within
    `REPLAY_GAIN_TOL` / `REPLAY_JOINT_TOL_RAD` and bit-identical, and the mean gains.
    """
    n = min(len(recorded["gains"]), len(replayed["gains"]))
    d_gain = replayed["gains"][:n] - recorded["gains"][:n]
    d_q = replayed["joint_ref_rad"][:n] - recorded["joint_ref_rad"][:n]
    d_sigma = replayed["sigma_input"][:n] - recorded["sigma_input"][:n]
    metrics = {"ticks": float(n)}
    for k, finger in enumerate(FINGERS):
        metrics[f"gain_rms_diff_{finger}"] = float(np.sqrt(np.mean(d_gain[:, k] ** 2))) if n else 0.0
        metrics[f"gain_max_diff_{finger}"] = float(np.max(np.abs(d_gain[:, k]))) if n else 0.0
        metrics[f"recorded_gain_mean_{finger}"] = float(np.mean(recorded["gains"][:n, k])) if n else 0.0
        metrics[f"replayed_gain_mean_{finger}"] = float(np.mean(replayed["gains"][:n, k])) if n else 0.0
    metrics["gains_within_tol"] = float(np.mean(np.all(np.abs(d_gain) <= REPLAY_GAIN_TOL, axis=1))) if n else 0.0
    metrics["joint_ref_rms_diff_rad"] = float(np.sqrt(np.mean(d_q**2))) if n else 0.0
    metrics["joint_ref_max_diff_rad"] = float(np.max(np.abs(d_q))) if n else 0.0
    metrics["joint_ref_within_tol"] = float(np.mean(np.all(np.abs(d_q) <= REPLAY_JOINT_TOL_RAD, axis=1))) if n else 0.0
    metrics["sigma_rms_diff"] = float(np.sqrt(np.mean(d_sigma**2))) if n else 0.0
    same = np.all(d_q == 0.0, axis=1) & np.all(d_gain == 0.0, axis=1) & (d_sigma == 0.0)
    metrics["identical_ticks"] = float(np.mean(same)) if n else 0.0
    return metrics


def replay_trial_task(recording: str | Path, controller: str):
    """`Ar10TripodTask.from_recording(recording, controller, keep_stream=True)`."""
    from hapticsim.systems.ar10.task import Ar10TripodTask

    return Ar10TripodTask.from_recording(recording, controller, keep_stream=True)


def run_ar10_replay_trial(trial: Trial, want_signals: bool, stream_out: str | Path | None = None) -> TrialResult:
    """Replay the recording of `trial.case["recording"]` to `trial.controller`, open loop.

    The recorded frames and the recorded person's sigma_input drive the controller (a
    recording cannot react); an autonomous controller (one that drives sigma itself,
    e.g. "pid") computes its own sigma_input, compared as `sigma_rms_diff`. Metrics
    compare its commands with the recorded ones (`command_differences`) over every
    recorded tick (grasp phase, settle and round). With `stream_out` the replayed
    stream is written there.
    """
    task = replay_trial_task(trial.case_dict["recording"], trial.controller)
    task.stream_out = stream_out
    plant = task.plant
    try:
        task.reset(0)
        while not plant.at_end and not task.round_done:
            task.step()
    except ReplayEnded:
        raise ConfigError(f"{plant.stream.path} ends after {plant.stream.n_ticks} ticks, "
                          "before the grasp phase of its protocol is over") from None
    stream = task.close_stream()
    replay = stream.arrays()
    recorded = {"gains": plant.stream.signals["gains"], "sigma_input": plant.stream.signals["sigma_input"],
                "joint_ref_rad": plant.stream.commands["joint_ref_rad"]}
    replayed = {"gains": replay["signal/gains"], "sigma_input": replay["signal/sigma_input"],
                "joint_ref_rad": replay["command/joint_ref_rad"]}
    metrics = command_differences(recorded, replayed)
    metrics["warnings"] = float(plant.status().warnings)
    n = int(metrics["ticks"])
    time_s = plant.stream.frames["time_s"][1:n + 1]
    signals = None
    if want_signals:
        signals = {"gains": replayed["gains"][:n], "recorded_gains": recorded["gains"][:n],
                   "joint_ref_diff_rad": np.abs(replayed["joint_ref_rad"][:n] - recorded["joint_ref_rad"][:n]).max(axis=1),
                   "force_n": np.sqrt(np.sum(plant.stream.frames["fingertip_force_n"][1:n + 1] ** 2, axis=2)),
                   "sigma_input": recorded["sigma_input"][:n]}
    return TrialResult(metrics, signals, time_s - time_s[0] if n else time_s, SIGNAL_LABELS)


def run_replay_trial_saving_stream(trial: Trial, want_signals: bool, stream_dir: str) -> TrialResult:
    """`run_ar10_replay_trial` writing the replayed stream to `stream_dir`."""
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", f"replay_{trial.controller}_{Path(trial.case_dict['recording']).stem}")
    return run_ar10_replay_trial(trial, want_signals, Path(stream_dir) / f"{name}.npz")


def plot_replay(trials: list[Trial], recording: str, figure: str | Path) -> Path:
    """Each controller's gains over the recorded trial beside the recorded gains."""
    from hapticsim.bench.figures import _pyplot  # matplotlib: only with --figure

    plt = _pyplot()
    results = [run_ar10_replay_trial(t, True) for t in trials]
    fig, axes = plt.subplots(len(FINGERS), 1, figsize=(9, 2.4 * len(FINGERS)), sharex=True, squeeze=False)
    for k, finger in enumerate(FINGERS):
        ax = axes[k, 0]
        ax.plot(results[0].time_s, results[0].signals["recorded_gains"][:, k], color="black", lw=2,
                label="recorded")
        for trial, result in zip(trials, results):
            ax.plot(result.time_s, result.signals["gains"][:, k], lw=1, label=trial.controller)
        ax.set_ylabel(f"K {finger}")
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time since reset [s]")
    fig.suptitle(f"Replay of {Path(recording).name}: gains of each controller, open loop")
    fig.tight_layout()
    path = Path(figure)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def summarize_replay(records: list[dict], recording: str) -> str:
    """Each controller's commands beside the recorded ones (from `command_differences`)."""
    recorded_by = (read_stream(recording).meta.get("provenance") or {}).get("controller", "?")
    rows = []
    for record in records:
        m = record["metrics"]
        if record.get("status") != "ok":
            rows.append([record["controller"], "error"] + [""] * 7)
            continue
        rows.append([record["controller"], f"{m['ticks']:.0f}", f"{m['identical_ticks']:.2f}",
                     " / ".join(f"{m[f'gain_rms_diff_{f}']:.3f}" for f in FINGERS),
                     " / ".join(f"{m[f'gain_max_diff_{f}']:.3f}" for f in FINGERS),
                     f"{m['gains_within_tol']:.2f}", f"{m['joint_ref_rms_diff_rad']:.4f}",
                     f"{m['joint_ref_max_diff_rad']:.4f}", f"{m['joint_ref_within_tol']:.2f}"])
    return format_table(
        ["controller", "ticks", "identical", "gain RMS diff T/I/M", "gain max diff T/I/M",
         f"gains within {REPLAY_GAIN_TOL}", "q_ref RMS diff [rad]", "q_ref max diff [rad]",
         f"q_ref within {REPLAY_JOINT_TOL_RAD} rad"], rows,
        title=f"AR10 replay of {recording} (recorded with {recorded_by}): each controller's commands, "
              "open loop on the recorded frames and sigma_input, beside the recorded ones")
