"""`hapticsim bench glove --backend replay`: assist modes evaluated open loop on a recorded reach.

The recorded frames (`GloveReplayPlant`) drive the glove's one loop (`GloveAssistLoop`)
with the recording's predictor (the same training data: its provenance names it) and,
per mode (`--modes`: ``assisted`` w = P(predicted grasp), ``unassisted`` w = 0, or either
with another amplification K of u_u, ``assisted:K``), the Eq. 22 assist. Each mode's motor
commands are compared tick by tick with the recorded ones over every recorded tick. A
deterministic loop replayed with its own mode reproduces them bit for bit
(tests/test_replay_glove.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hapticsim.bench.report import format_table
from hapticsim.bench.runner import Trial, TrialResult, make_trials
from hapticsim.controllers.assist import AssistParams, ShiftingAuthorityAssist
from hapticsim.errors import ConfigError
from hapticsim.systems.glove.experiment import assist_predictor
from hapticsim.systems.glove.frames import GLOVE_DIGITS
from hapticsim.systems.glove.loop import GloveAssistLoop
from hapticsim.systems.glove.predictor import GlovePredictor, make_glove_predictor
from hapticsim.systems.glove.specs import ASSIST_MODES, parse_assist_mode
from hapticsim.systems.glove.stream import GloveReplayPlant

#: A motor reference within 0.01 rad (0.57 deg, a tenth of the potentiometer's +-6.3 deg
#: noise and an eighth of u_p's largest step per tick, 1.5 rad/s x 50 ms) counts as the same.
REPLAY_MOTOR_TOL_RAD = 0.01
SIGNAL_LABELS = {"motor_ref_rad": GLOVE_DIGITS, "recorded_motor_ref_rad": GLOVE_DIGITS}


def recorded_predictor(plant: GloveReplayPlant) -> GlovePredictor:
    """The predictor the recording names (``provenance["predictor"]``): trained on glove
    recordings (the bench's assist), or on synthetic reaches (the env; also when the
    recording names none)."""
    spec = plant.protocol.get("predictor") or {"kind": "synthetic"}
    try:
        if spec.get("kind") == "glove_recordings":
            predictor = assist_predictor(int(spec["seed"]), int(spec["train_trials"]))
        else:
            predictor = make_glove_predictor(int(spec.get("seed", 0)), int(spec.get("trials_per_grasp", 5)))
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{plant.stream.path}: the recorded predictor is not understood ({exc})") from None
    if plant.grasps and tuple(predictor.grasps) != plant.grasps:
        raise ConfigError(f"{plant.stream.path}: recorded grasps {plant.grasps} differ from the predictor's")
    return predictor


def replay_loop(recording: str | Path, mode: str, stream_out: str | Path | None = None) -> GloveAssistLoop:
    """The glove loop of `mode` on a `GloveReplayPlant` of `recording`, keeping its stream;
    ConfigError in one line for a missing, corrupt or other-system file or a bad mode."""
    spec = parse_assist_mode(mode)
    plant = GloveReplayPlant.from_file(recording)
    assist = ShiftingAuthorityAssist(AssistParams(amplification=spec.amplification, dt_s=plant.control_dt_s),
                                     plant.ctrl_low, plant.ctrl_high)  # fmt: skip
    loop = GloveAssistLoop(plant, recorded_predictor(plant), assist, prediction_authority=spec.assisted,
                           stream_out=stream_out, keep_stream=True)
    loop.provenance = {**plant.protocol, "backend": "replay", "mode": str(spec), "amplification": spec.amplification,
                       "prediction_authority": spec.assisted, "recording": str(recording)}
    target = plant.target_rad
    loop.target_rad = target if np.all(np.isfinite(target)) else None
    return loop


def replay_trials(recording: str | None, modes: list[str]) -> list[Trial]:
    """One trial per mode on `recording`; ConfigError in one line for a bad file or mode."""
    if not recording:
        raise ConfigError("--backend replay needs --recording FILE.npz")
    for mode in modes:
        parse_assist_mode(mode)
    GloveReplayPlant.from_file(recording)  # a missing, corrupt or other-system file fails here
    return make_trials("glove", [str(parse_assist_mode(m)) for m in modes],
                       [{"part": "replay", "recording": str(recording)}], [0])


def command_differences(recorded: dict[str, np.ndarray], replayed: dict[str, np.ndarray]) -> dict[str, float]:
    """A replayed mode's motor commands beside the recorded ones, per tick.

    Both hold ``motor_ref_rad`` (n, 5), ``w`` (n,) and ``predicted`` (n,). Returns per digit
    and over all digits the RMS and largest |difference| of the motor references, the
    fractions of ticks within `REPLAY_MOTOR_TOL_RAD` (all digits) and bit-identical
    (motor references and w), the mean w of each, and the share of ticks with the same
    predicted grasp.
    """
    n = min(len(recorded["w"]), len(replayed["w"]))
    d_u = replayed["motor_ref_rad"][:n] - recorded["motor_ref_rad"][:n]
    d_w = replayed["w"][:n] - recorded["w"][:n]
    if not n:
        return {"ticks": 0.0}
    metrics = {"ticks": float(n)}
    for k, digit in enumerate(GLOVE_DIGITS):
        metrics[f"motor_rms_diff_rad_{digit}"] = float(np.sqrt(np.mean(d_u[:, k] ** 2)))
    metrics.update({
        "motor_rms_diff_rad": float(np.sqrt(np.mean(d_u**2))), "motor_max_diff_rad": float(np.max(np.abs(d_u))),
        "motor_within_tol": float(np.mean(np.all(np.abs(d_u) <= REPLAY_MOTOR_TOL_RAD, axis=1))),
        "recorded_w_mean": float(np.mean(recorded["w"][:n])), "replayed_w_mean": float(np.mean(replayed["w"][:n])),
        "w_rms_diff": float(np.sqrt(np.mean(d_w**2))),
        "same_prediction": float(np.mean(replayed["predicted"][:n] == recorded["predicted"][:n])),
        "identical_ticks": float(np.mean(np.all(d_u == 0.0, axis=1) & (d_w == 0.0))),
    })
    return metrics


def run_glove_replay_trial(trial: Trial, want_signals: bool, stream_out: str | Path | None = None) -> TrialResult:
    """Replay the recording of `trial.case["recording"]` to the assist mode `trial.controller`,
    open loop over every recorded tick; metrics from `command_differences`. With
    `stream_out` the replayed stream is written there."""
    loop = replay_loop(trial.case_dict["recording"], trial.controller, stream_out)
    plant = loop.plant
    try:
        loop.reset(int(plant.protocol.get("seed") or 0))
        while not plant.at_end:
            loop.step()
    except BaseException:
        loop.close_stream(complete=False)
        raise
    replay = loop.close_stream().arrays()
    recorded = {"motor_ref_rad": plant.stream.commands["motor_ref_rad"], "w": plant.stream.signals["w"],
                "predicted": plant.stream.signals["predicted"]}
    replayed = {"motor_ref_rad": replay["command/motor_ref_rad"], "w": replay["signal/w"],
                "predicted": replay["signal/predicted"]}
    metrics = command_differences(recorded, replayed)
    n = int(metrics["ticks"])
    time_s = plant.stream.frames["time_s"][1:n + 1]
    signals = None
    if want_signals:
        signals = {"motor_ref_rad": replayed["motor_ref_rad"][:n], "recorded_motor_ref_rad": recorded["motor_ref_rad"][:n],
                   "w": replayed["w"][:n], "recorded_w": recorded["w"][:n]}
    return TrialResult(metrics, signals, time_s - time_s[0] if n else time_s, SIGNAL_LABELS)


def summarize_replay(records: list[dict], recording: str) -> str:
    """Each mode's motor commands beside the recorded ones (from `command_differences`)."""
    provenance = GloveReplayPlant.from_file(recording).protocol
    rows = []
    for record in records:
        m = record["metrics"]
        if record.get("status") != "ok":
            rows.append([record["controller"], "error"] + [""] * 6)
            continue
        rows.append([record["controller"], f"{m['ticks']:.0f}", f"{m['identical_ticks']:.2f}",
                     f"{m['motor_rms_diff_rad']:.4f} / {m['motor_max_diff_rad']:.4f}", f"{m['motor_within_tol']:.2f}",
                     f"{m['recorded_w_mean']:.3f} / {m['replayed_w_mean']:.3f}", f"{m['w_rms_diff']:.3f}",
                     f"{m['same_prediction']:.2f}"])
    where = ", ".join(f"{k} {provenance[k]}" for k in ("grasp", "impairment") if k in provenance)
    return format_table(
        ["mode", "ticks", "identical", "motor RMS / max diff [rad]", f"motor within {REPLAY_MOTOR_TOL_RAD} rad",
         "mean w rec. / repl.", "w RMS diff", "same prediction"], rows,
        title=f"Glove replay of {recording} (recorded with {provenance.get('mode', '?')}"
              f"{', ' + where if where else ''}): each mode's motor commands, open loop on the recorded frames, "
              f"beside the recorded ones (modes: {', '.join(ASSIST_MODES)}, or mode:K for another gain K)")
