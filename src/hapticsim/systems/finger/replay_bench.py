"""`hapticsim bench finger --backend replay`: force laws evaluated open loop on a recorded exploration.

The recorded frames (`FingerReplayPlant`) drive each force law (`--laws`: fuzzy, pid,
pid:kp/ki/kd) through the task's one loop (`ExplorationTask`: ICS, Table 2, inverse
kinematics), under the recorded protocol (F_d, normal angle, alpha_k, the S_v source:
fixed S_v or the velocity PID of Algorithm 1; an agent's recorded S_v per tick when the
recording came from FingerExplore-v0). Each law's commands (K, S_v, joint references) are
compared tick by tick with the recorded ones over every recorded tick. "fuzzy" runs
with the FIS parameters the recording ran with (Algorithm 3's shifted labels included),
so a deterministic loop replayed with its own law reproduces its commands bit for bit
(tests/test_replay_finger.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hapticsim.bench.report import format_table
from hapticsim.bench.runner import Trial, TrialResult, make_trials
from hapticsim.controllers.exploration import (ExplorationController, FuzzyForceLaw, OpenLoopStep, PidForceLaw,
                                               VelocityStepController)
from hapticsim.controllers.mamdani import MamdaniParams
from hapticsim.errors import ConfigError
from hapticsim.replay import ReplayEnded
from hapticsim.systems.finger.specs import parse_force_law
from hapticsim.systems.finger.stream import FingerReplayPlant
from hapticsim.systems.finger.task import ExplorationTask, ExplorationTaskParams

#: Laws replayed when `--laws` is not given: the paper's FIS and Fig. 5's PID (4/4/0.02).
DEFAULT_REPLAY_LAWS = ("fuzzy", "pid:4/4/0.02")
#: Tolerances of the comparison: K within 0.05 (2.5 % of its -1..1 range), S_v within
#: 0.01 mm (2 % of the default 0.45 mm) and a joint reference within 1 mrad (0.1 mm at
#: the tip's ~100 mm radius, a fifth of a default step) count as the same command.
REPLAY_K_TOL = 0.05
REPLAY_STEP_TOL_MM = 0.01
REPLAY_JOINT_TOL_RAD = 1e-3
SIGNAL_LABELS = {"joint_ref_rad": ("theta_1", "theta_2"), "recorded_joint_ref_rad": ("theta_1", "theta_2")}


class RecordedStep:
    """An S_v source that gives the recorded S_v of the plant's current tick (a replay of
    an agent's run, whose S_v came from its actions)."""

    def __init__(self, plant: FingerReplayPlant) -> None:
        self.plant = plant

    def reset(self) -> None:
        pass

    def update(self, position_mm: np.ndarray, time_s: float) -> float:
        step = float(self.plant.recorded_signal("step_mm"))
        return step if np.isfinite(step) else 0.0


def replay_controller(plant: FingerReplayPlant, task: ExplorationTask, law_text: str) -> ExplorationController:
    """The exploration controller of `law_text` under the recording's protocol (module docstring)."""
    spec = parse_force_law(law_text)
    protocol, setup = plant.protocol, plant.setup
    dt = task.dt_s
    if spec.law == "fuzzy":
        recorded = protocol.get("fuzzy_params")
        try:
            params = (MamdaniParams.from_dict(recorded) if isinstance(recorded, dict)
                      else MamdaniParams(alpha_k=float(setup.get("alpha_k", 1.0))))
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{plant.stream.path}: recorded FIS parameters are invalid ({exc})") from None
        law = FuzzyForceLaw(params, dt_s=dt)
    else:
        law = PidForceLaw(spec.gains, dt_s=dt)
    if protocol.get("step_source") == "agent":
        steps = RecordedStep(plant)
    elif setup.get("target_velocity_mm_per_s") is not None:
        steps = VelocityStepController(float(setup["target_velocity_mm_per_s"]), dt_s=dt, min_step_mm=0.05,
                                       max_step_mm=1.5)
    else:
        steps = OpenLoopStep(float(setup["step_mm"]))
    return ExplorationController(task.controller_params, law, steps)


def replay_task(recording: str | Path, stream_out: str | Path | None = None) -> ExplorationTask:
    """An `ExplorationTask` on a `FingerReplayPlant` of `recording`, under its protocol,
    keeping its stream; ConfigError in one line for a missing, corrupt or other-system file."""
    plant = FingerReplayPlant.from_file(recording)
    setup = plant.setup
    try:
        params = ExplorationTaskParams(target_force_n=setup["target_force_n"],
                                       normal_angle=setup.get("normal_angle", "radial"))
    except KeyError as exc:
        raise ConfigError(f"{recording}: the recorded setup lacks {exc}") from None
    if abs(plant.control_dt_s - 0.01) > 1e-12:
        raise ConfigError(f"{recording}: control_dt_s {plant.control_dt_s} s; the finger runs at 0.01 s")
    return ExplorationTask(plant, params, stream_out=stream_out, keep_stream=True)


def replay_trials(recording: str | None, laws: list[str]) -> list[Trial]:
    """One trial per force law on `recording`; ConfigError in one line for a bad file or law."""
    if not recording:
        raise ConfigError("--backend replay needs --recording FILE.npz")
    for law in laws:
        parse_force_law(law)
    task = replay_task(recording)  # a missing, corrupt or other-system file fails here
    replay_controller(task.plant, task, laws[0])
    return make_trials("finger", [str(parse_force_law(law)) for law in laws],
                       [{"part": "replay", "recording": str(recording)}], [0])


def command_differences(recorded: dict[str, np.ndarray], replayed: dict[str, np.ndarray]) -> dict[str, float]:
    """A replayed law's commands beside the recorded ones, per tick.

    Both hold ``joint_ref_rad`` (n, 2), ``k`` (n,), ``step_mm`` (n,) and ``exploring`` (n,)
    (1 where the law ran; K and S_v are NaN on approach ticks). K and S_v are compared on
    the exploring ticks, joint references on every tick. Returns RMS and largest
    |difference|, the fractions of ticks within `REPLAY_K_TOL` / `REPLAY_STEP_TOL_MM` /
    `REPLAY_JOINT_TOL_RAD` and bit-identical (all three), and the mean K of each.
    """
    n = min(len(recorded["k"]), len(replayed["k"]))
    law = recorded["exploring"][:n] == 1.0
    d_k = (replayed["k"][:n] - recorded["k"][:n])[law]
    d_s = (replayed["step_mm"][:n] - recorded["step_mm"][:n])[law]
    d_q = replayed["joint_ref_rad"][:n] - recorded["joint_ref_rad"][:n]
    m = int(law.sum())

    def rms(d):
        return float(np.sqrt(np.mean(d**2))) if d.size else 0.0

    def largest(d):
        return float(np.max(np.abs(d))) if d.size else 0.0

    def share(ok):
        return float(np.mean(ok)) if ok.size else 0.0

    same_law = np.ones(n, dtype=bool)
    same_law[law] = (d_k == 0.0) & (d_s == 0.0)
    return {
        "ticks": float(n), "exploring_ticks": float(m),
        "k_rms_diff": rms(d_k), "k_max_diff": largest(d_k), "k_within_tol": share(np.abs(d_k) <= REPLAY_K_TOL),
        "recorded_k_mean": float(np.mean(recorded["k"][:n][law])) if m else 0.0,
        "replayed_k_mean": float(np.mean(replayed["k"][:n][law])) if m else 0.0,
        "step_rms_diff_mm": rms(d_s), "step_max_diff_mm": largest(d_s),
        "step_within_tol": share(np.abs(d_s) <= REPLAY_STEP_TOL_MM),
        "joint_ref_rms_diff_rad": rms(d_q), "joint_ref_max_diff_rad": largest(d_q),
        "joint_ref_within_tol": share(np.all(np.abs(d_q) <= REPLAY_JOINT_TOL_RAD, axis=1)),
        "identical_ticks": share(np.all(d_q == 0.0, axis=1) & same_law),
    }


def run_finger_replay_trial(trial: Trial, want_signals: bool, stream_out: str | Path | None = None) -> TrialResult:
    """Replay the recording of `trial.case["recording"]` to the force law `trial.controller`, open loop.

    The recorded approach is played back, then the law runs every recorded tick (a
    recording cannot react, so the replay does not stop where the law would have left
    the workspace). Metrics: `command_differences`. With `stream_out` the replayed stream
    is written there.
    """
    task = replay_task(trial.case_dict["recording"], stream_out)
    plant = task.plant
    controller = replay_controller(plant, task, trial.controller)
    setup = plant.setup
    try:
        state, _ = task.reset(int(plant.protocol.get("seed") or 0), float(setup.get("area_x_mm", 0.0)))
        controller.reset()
        obs = state.observation()
        while not plant.at_end:
            state = task.tick(controller(state.reading(obs))).state
            obs = state.observation()
    except ReplayEnded:
        raise ConfigError(f"{plant.stream.path} ends after {plant.stream.n_ticks} ticks, "
                          "before the finger touched the object") from None
    except BaseException:
        task.close_stream(complete=False)
        raise
    replay = task.close_stream().arrays()
    recorded = {"k": plant.stream.signals["k"], "step_mm": plant.stream.signals["step_mm"],
                "exploring": plant.stream.signals["exploring"], "joint_ref_rad": plant.stream.commands["joint_ref_rad"]}
    replayed = {"k": replay["signal/k"], "step_mm": replay["signal/step_mm"], "exploring": replay["signal/exploring"],
                "joint_ref_rad": replay["command/joint_ref_rad"]}
    metrics = command_differences(recorded, replayed)
    n = int(metrics["ticks"])
    time_s = plant.stream.frames["time_s"][1:n + 1]
    signals = None
    if want_signals:
        signals = {"k": replayed["k"][:n], "recorded_k": recorded["k"][:n], "step_mm": replayed["step_mm"][:n],
                   "recorded_step_mm": recorded["step_mm"][:n], "joint_ref_rad": replayed["joint_ref_rad"][:n],
                   "recorded_joint_ref_rad": recorded["joint_ref_rad"][:n]}
    return TrialResult(metrics, signals, time_s - time_s[0] if n else time_s, SIGNAL_LABELS)


def summarize_replay(records: list[dict], recording: str) -> str:
    """Each law's commands beside the recorded ones (from `command_differences`)."""
    provenance = FingerReplayPlant.from_file(recording).protocol
    rows = []
    for record in records:
        m = record["metrics"]
        if record.get("status") != "ok":
            rows.append([record["controller"], "error"] + [""] * 8)
            continue
        rows.append([record["controller"], f"{m['ticks']:.0f} ({m['exploring_ticks']:.0f})",
                     f"{m['identical_ticks']:.2f}", f"{m['recorded_k_mean']:.3f} / {m['replayed_k_mean']:.3f}",
                     f"{m['k_rms_diff']:.3f} / {m['k_max_diff']:.3f}", f"{m['k_within_tol']:.2f}",
                     f"{m['step_rms_diff_mm']:.3f} / {m['step_max_diff_mm']:.3f}", f"{m['step_within_tol']:.2f}",
                     f"{m['joint_ref_rms_diff_rad']:.5f} / {m['joint_ref_max_diff_rad']:.5f}",
                     f"{m['joint_ref_within_tol']:.2f}"])
    setup = provenance.get("setup") or {}
    return format_table(
        ["law", "ticks (law ran)", "identical", "mean K rec. / repl.", "K RMS / max diff", f"K within {REPLAY_K_TOL}",
         "S_v RMS / max diff [mm]", f"S_v within {REPLAY_STEP_TOL_MM} mm", "q_ref RMS / max diff [rad]",
         f"q_ref within {REPLAY_JOINT_TOL_RAD} rad"], rows,
        title=f"Finger replay of {recording} (recorded with {provenance.get('law', '?')}, "
              f"{setup.get('object', '?')} at {setup.get('target_force_n', '?')} N): each law's commands, open "
              "loop on the recorded frames, beside the recorded ones")
