"""`hapticsim bench finger`: the exploration paper's experiments on the simulated finger.

Parts (`--parts`, all by default), each a set of trials run in parallel by the runner:

* fidelity: the simulator's own normal-force SD while sliding on the smooth plate at a
  constant commanded depth, no controller, no sensor model (`systems/finger/fidelity.py`),
  ours against MuJoCo's default contact impedance; so that the tables below score the
  controller, not the solver.
* table4: Table 4 / Sec. 4.2: per object and target force (0.2-0.7 N), 9 explorations
  with Algorithm 3 adapting the FIS between them (`protocol.adaptive_session`);
  SD and MSE of the normal force averaged over the 9, the paper's row beside ours.
* adaptive: the effect of Algorithm 3: the same 9-exploration sessions with the FIS fixed,
  at 0.6 N, against the adaptive sessions, per exploration index.
* fig5: Fig. 5 / Sec. 3.4: fuzzy vs PID with parameters "obtained using the light bulb"
  and tested on the rough plate no. 25 at 0.6 N. The FIS is the paper's (its rules and
  MFs came from the bulb); the PID gains are picked from a grid by the lowest mean MSE on
  our bulb, then both run on the rough plate (our `concave_pattern`, plate 15 / no. 25).
* table6: Table 6 / Sec. 4.5: open-loop S_v 0.15-0.95 mm and the velocity PID of
  Algorithm 1 at v_d 2-10 mm/s, on the black sponge, the bulb and plate no. 25, at
  F_d 0.2 / 0.4 / 0.6 N: mean velocity L_e / T_e, its SD, and delta-v = abs(v_d - v_m).

Velocity: v_m = L_e / T_e (Sec. 4.5), with L_e the total explored distance, the sum of the
per-period lengths L of Algorithm 2 (line 11), i.e. the mean per-period velocity; its SD
is that of the per-period velocity after Algorithm 2's smoothing. Beside it, the path
speed: the contact point's path sampled every 0.1 s, which leaves out the ICS's
period-to-period contact-point jitter that the per-period sum counts as distance.

Streams: ``--save-streams DIR`` writes every exploration's stream (`systems.finger.stream`)
to DIR, named from the trial key (`stream_file_name`; a session's exploration j adds
``_exploration<j>``); fidelity trials have no plant or controller and write none.
``--backend replay --recording FILE.npz --laws ...`` evaluates force laws open loop on a
recorded exploration (`systems.finger.replay_bench`).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hapticsim.bench.options import csv_list
from hapticsim.bench.report import format_table, group, mean_sd, metric_values
from hapticsim.bench.runner import Trial, TrialResult, make_trials, read_results
from hapticsim.bench.statistics import compare_controllers, format_comparisons, power_summary
from hapticsim.controllers.exploration import NORMAL_ANGLE_METHODS
from hapticsim.controllers.policy import FINGER_ENV_ID, PolicyForceLaw, default_policy_dir
from hapticsim.errors import ConfigError
from hapticsim.replay import stream_file_name as replay_file_name
from hapticsim.systems.finger.fidelity import calibrate_depth, load, slide
from hapticsim.systems.finger.plant import FINGER_OBJECTS, STAGE_MODES
from hapticsim.systems.finger.protocol import ExplorationSetup, adaptive_session, explore
from hapticsim.systems.finger.replay_bench import (DEFAULT_REPLAY_LAWS, replay_trials, run_finger_replay_trial,
                                                   summarize_replay)
from hapticsim.systems.finger.task import MAX_TARGET_FORCE_N
from hapticsim.systems.finger.specs import (ForceLawSpec, FuzzySession, NoController, VelocityMode,
                                            parse_controller, parse_force_law)

PARTS = ("fidelity", "table4", "adaptive", "fig5", "table6")
TABLE4_TARGETS_N = (0.2, 0.4, 0.5, 0.6, 0.7)
#: Table 4 of the exploration paper, row "Avg.": (SD [N], MSE [N^2]) per target force.
PAPER_TABLE4_AVG = {0.2: (0.045, 0.0036), 0.4: (0.055, 0.0039), 0.5: (0.072, 0.0064),
                    0.6: (0.076, 0.0072), 0.7: (0.093, 0.0089)}
#: Table 4 rows for the objects we model (object number of Fig. 9; our mapping), as
#: printed: (SD, MSE) at 0.2, 0.4, 0.5, 0.6, 0.7 N. Rows 1-2 print 0.035 / 0.037 as the
#: 0.4 N MSE, ten times the other rows; kept as printed.
PAPER_TABLE4_ROWS = {
    "bulb": (1, ((0.047, 0.0038), (0.045, 0.035), (0.075, 0.0077), (0.09, 0.0083), (0.091, 0.0085))),
    "cup": (4, ((0.048, 0.0026), (0.05, 0.0033), (0.065, 0.0067), (0.075, 0.0063), (0.09, 0.0083))),
    "finger_like": (5, ((0.063, 0.0048), (0.07, 0.0055), (0.086, 0.008), (0.1, 0.01), (0.13, 0.012))),
    "soft_sponge_on_plastic": (7, ((0.04, 0.0033), (0.052, 0.005), (0.064, 0.0059), (0.085, 0.0082),
                                   (0.09, 0.0085))),
    "sponge": (8, ((0.04, 0.003), (0.045, 0.004), (0.075, 0.0065), (0.078, 0.0075), (0.093, 0.0094))),
    "spring": (9, ((0.047, 0.0032), (0.053, 0.003), (0.077, 0.007), (0.086, 0.0088), (0.1, 0.01))),
    "bottle": (10, ((0.045, 0.0031), (0.053, 0.003), (0.064, 0.0079), (0.089, 0.0085), (0.095, 0.009))),
    "smooth_plate": (11, ((0.039, 0.0027), (0.05, 0.0039), (0.068, 0.0052), (0.071, 0.006), (0.076, 0.0076))),
    "convex_pattern": (23, ((0.056, 0.0037), (0.059, 0.003), (0.07, 0.006), (0.073, 0.0085), (0.093, 0.01))),
    "concave_pattern": (25, ((0.055, 0.0036), (0.062, 0.0045), (0.085, 0.008), (0.095, 0.0085), (0.12, 0.0099))),
}
#: Fig. 5 / Sec. 3.4: (SD [N], MSE [N^2]) on plate no. 25 at 0.6 N.
PAPER_FIG5 = {"fuzzy": (0.08, 0.0067), "pid": (0.11, 0.013)}
FIG5_TRAIN_OBJECT, FIG5_TEST_OBJECT, FIG5_TARGET_N = "bulb", "concave_pattern", 0.6
#: The PID grid searched on the bulb: kp [1/N] x ki [1/(N s)] x kd [s/N].
PID_GRID = tuple((kp, ki, kd) for kp in (1.0, 2.0, 4.0) for ki in (1.0, 4.0) for kd in (0.0, 0.02))
TABLE6_OBJECTS = ("sponge", "bulb", "concave_pattern")
TABLE6_TARGETS_N = (0.2, 0.4, 0.6)
TABLE6_STEPS_MM = (0.15, 0.25, 0.35, 0.45, 0.55, 0.65, 0.75, 0.85, 0.95)
TABLE6_VELOCITIES = (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0)
#: Table 6 of the exploration paper, averages of three objects. Open loop: S_v ->
#: (mean, SD) [mm/s] at F_d 0.2 / 0.4 / 0.6 N; PID: v_d -> (mean, SD) x 3 and delta-v.
PAPER_TABLE6_OPEN = {
    0.15: ((1.92, 2.11), (1.86, 2.31), (1.78, 2.18)), 0.25: ((3.16, 2.59), (3.16, 2.68), (2.95, 2.5)),
    0.35: ((3.72, 2.68), (3.8, 2.8), (3.68, 2.64)), 0.45: ((4.69, 2.86), (4.55, 2.85), (4.67, 2.84)),
    0.55: ((5.52, 3.02), (5.55, 3.12), (5.3, 2.9)), 0.65: ((6.99, 3.15), (6.89, 3.2), (6.43, 2.96)),
    0.75: ((7.53, 3.24), (7.22, 3.34), (7.19, 2.9)), 0.85: ((8.38, 3.32), (8.02, 3.54), (8.23, 3.09)),
    0.95: ((9.03, 3.5), (9.04, 3.66), (8.95, 3.41)),
}
PAPER_TABLE6_PID = {
    2.0: (((1.78, 1.41), (1.75, 1.54), (1.81, 1.45)), 0.22), 3.0: (((2.69, 1.73), (2.65, 1.78), (2.72, 1.67)), 0.31),
    4.0: (((3.62, 1.78), (3.58, 1.86), (3.65, 1.76)), 0.38), 5.0: (((4.56, 1.91), (4.51, 1.9), (4.59, 1.89)), 0.45),
    6.0: (((5.51, 2.01), (5.46, 2.08), (5.54, 1.93)), 0.50), 7.0: (((6.48, 2.1), (6.42, 2.13), (6.4, 2.1)), 0.57),
    8.0: (((7.43, 2.22), (7.37, 2.43), (7.46, 2.23)), 0.58), 9.0: (((8.35, 2.41), (8.41, 2.56), (8.41, 2.56)), 0.61),
    10.0: (((9.26, 2.8), (9.27, 2.84), (9.34, 2.75)), 0.71),
}
PAPER_TABLE6_SUMMARY = "paper: delta-v average 0.48 mm/s, velocity SD average 2.07 mm/s (PID), 2.94 mm/s (open loop)"
FIDELITY_FORCES_N = (0.2, 0.5, 0.7)
FIDELITY_SPEEDS_MM_S = (2.0, 10.0, 20.0)
ADAPTIVE_TARGET_N = 0.6
#: Controller texts of the bench's trials (see `specs`).
ADAPTIVE, FIXED = str(FuzzySession(adaptive=True)), str(FuzzySession(adaptive=False))
OPEN_LOOP, VELOCITY_PID = str(VelocityMode(closed_loop=False)), str(VelocityMode(closed_loop=True))
#: Rerun signals: the contact point in {O} (the trajectory) and on the tip in {E}.
SIGNAL_LABELS = {"contact_position_mm": ("x_O", "y_O"), "contact_tip_mm": ("y_E", "z_E"),
                 "joint_rad": ("theta_1", "theta_2"), "joint_cmd_rad": ("theta_1", "theta_2")}


def path_velocity_mm_s(position_mm: np.ndarray, duration_s: float, stride: int = 10) -> float:
    """L_e / T_e of Sec. 4.5: path length of the contact point sampled every `stride` periods."""
    p = np.asarray(position_mm, dtype=np.float64)
    if len(p) < 2 or duration_s <= 0:
        return 0.0
    idx = np.unique(np.r_[np.arange(0, len(p), stride), len(p) - 1])
    return float(np.sum(np.hypot(*np.diff(p[idx], axis=0).T)) / duration_s)


def _session_result(runs, used, want_signals: bool) -> TrialResult:
    metrics: dict[str, float] = {}
    valid = [r for r in runs if r.metrics["valid"]]
    for key in ("sd_force_n", "mse_n2", "mean_force_n", "sd_force_raw_n"):
        metrics[key] = float(np.mean([r.metrics[key] for r in valid])) if valid else math.nan
    metrics["failed"] = float(len(runs) - len(valid))
    for j, (run, params) in enumerate(zip(runs, used), start=1):
        ok = bool(run.metrics["valid"])
        metrics[f"sd_force_n_{j}"] = run.metrics["sd_force_n"] if ok else math.nan
        metrics[f"mse_n2_{j}"] = run.metrics["mse_n2"] if ok else math.nan
        metrics[f"mean_force_n_{j}"] = run.metrics["mean_force_n"] if ok else math.nan
        metrics[f"close_small_{j}"] = params.output_centre("close_small")
    metrics["explorations"] = float(len(runs))
    metrics["lost"] = float(sum(r.metrics["lost"] for r in runs))
    metrics["warnings"] = float(sum(r.metrics["warnings"] for r in runs))
    if not want_signals:
        return TrialResult(metrics)
    times, offset, signals = [], 0.0, {}
    for run in runs:
        times.append(run.time_s + offset)
        offset += float(run.time_s[-1]) + 0.01 if len(run.time_s) else 0.0
    for key in runs[0].signals:
        signals[key] = np.concatenate([r.signals[key] for r in runs])
    return TrialResult(metrics, signals, np.concatenate(times), SIGNAL_LABELS)


def _fidelity_trial(case: dict) -> TrialResult:
    model, data = load("smooth_plate", default_contacts=case["contacts"] == "default")
    depth = calibrate_depth(model, data, case["target"])
    metrics = {"depth_mrad": depth * 1e3}
    for v in FIDELITY_SPEEDS_MM_S:
        r = slide(model, data, depth, v)
        metrics.update({f"mean_n@{v:g}": r["mean"], f"sd_n@{v:g}": r["sd"],
                        f"sd_detrended_n@{v:g}": r["sd_detrended"], f"lost@{v:g}": r["lost"]})
    return TrialResult(metrics)


def stream_file_name(trial: Trial) -> str:
    """The trial's stream file name (`hapticsim.replay.stream_file_name` of its key without
    the system); a session's exploration j adds ``_exploration<j>``."""
    return replay_file_name(trial.key.removeprefix(f"{trial.system}|"))


def run_finger_trial(trial: Trial, want_signals: bool, stream_dir: str | None = None) -> TrialResult:
    """Run one trial of a part of the bench (see the module docstring).

    The controller text is parsed once into its spec (`specs.parse_controller`) and the
    trial dispatches on the spec's type; the case's part must match it. With
    `stream_dir` each exploration's stream goes there (`stream_file_name`).
    """
    case = trial.case_dict
    spec = parse_controller(trial.controller)
    part = case["part"]
    expected = {NoController: "fidelity", FuzzySession: "session", ForceLawSpec: "fig5", VelocityMode: "table6"}
    if expected[type(spec)] != part:
        raise ConfigError(f"controller {trial.controller!r} runs part {expected[type(spec)]!r}, not {part!r}")
    variant = {k: case[k] for k in ("alpha_k", "normal_angle") if k in case}
    if isinstance(spec, NoController):
        return _fidelity_trial(case)
    stream_out = None if stream_dir is None else Path(stream_dir) / stream_file_name(trial)
    provenance = {"trial": trial.key, "controller": trial.controller}
    if isinstance(spec, FuzzySession):
        setup = ExplorationSetup(object=case["object"], target_force_n=case["target"], stage=case["stage"],
                                 max_steps=case["max_steps"], **variant)
        runs, used = adaptive_session(setup, trial.seed, adapt=spec.adaptive,
                                      explorations=case["explorations"], want_signals=want_signals,
                                      stream_out=stream_out, provenance=provenance)
        return _session_result(runs, used, want_signals)
    pid = None
    if isinstance(spec, ForceLawSpec):
        pid = spec.gains
        setup = ExplorationSetup(object=case["object"], target_force_n=FIG5_TARGET_N, stage=case["stage"],
                                 force_law=spec.law, policy_dir=spec.policy, step_mm=0.45,
                                 max_steps=case["max_steps"], **variant)
    elif spec.closed_loop:
        setup = ExplorationSetup(object=case["object"], target_force_n=case["target"], stage=case["stage"],
                                 target_velocity_mm_per_s=case["value"], max_steps=case["max_steps"], **variant)
    else:
        setup = ExplorationSetup(object=case["object"], target_force_n=case["target"], stage=case["stage"],
                                 step_mm=case["value"], max_steps=case["max_steps"], **variant)
    table6 = isinstance(spec, VelocityMode)
    run = explore(setup, trial.seed, pid_gains=pid, want_signals=want_signals or table6, stream_out=stream_out,
                  provenance=provenance)
    metrics = dict(run.metrics)
    if table6:
        metrics["path_velocity_mm_s"] = path_velocity_mm_s(run.signals["contact_position_mm"],
                                                           run.metrics["duration_s"])
    if want_signals:
        return TrialResult(metrics, run.signals, run.time_s, SIGNAL_LABELS)
    return TrialResult(metrics)


@dataclass
class FingerBench:
    help: str = "2-DoF finger surface exploration (Tables 4, 6 and Fig. 5 of the exploration paper)"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--parts", type=csv_list(str), default=list(PARTS),
                            help=f"which experiments (default: all: {','.join(PARTS)})")
        parser.add_argument("--objects", type=csv_list(str), default=list(FINGER_OBJECTS),
                            help="objects of the Table 4 and adaptive parts (default: all 12)")
        parser.add_argument("--targets", type=csv_list(float), default=list(TABLE4_TARGETS_N),
                            help="target forces of Table 4 in N (default: 0.2,0.4,0.5,0.6,0.7)")
        parser.add_argument("--explorations", type=int, default=9,
                            help="explorations per Table 4 / adaptive session (default: 9, Sec. 4.2)")
        parser.add_argument("--stage", default="handheld",
                            help=f"object motion: {', '.join(STAGE_MODES)} (default: handheld, Sec. 4.1)")
        parser.add_argument("--table6-objects", type=csv_list(str), default=list(TABLE6_OBJECTS),
                            help=f"objects of Table 6 (default: {','.join(TABLE6_OBJECTS)})")
        parser.add_argument("--table6-targets", type=csv_list(float), default=list(TABLE6_TARGETS_N),
                            help="target forces of Table 6 in N (default: 0.2,0.4,0.6)")
        parser.add_argument("--table6-steps", type=csv_list(float), default=list(TABLE6_STEPS_MM),
                            help="open-loop S_v values in mm (default: 0.15..0.95)")
        parser.add_argument("--table6-velocities", type=csv_list(float), default=list(TABLE6_VELOCITIES),
                            help="velocity-PID targets in mm/s (default: 2..10)")
        parser.add_argument("--pid-grid", type=csv_list(str), default=[f"{kp:g}/{ki:g}/{kd:g}" for kp, ki, kd in PID_GRID],
                            help="PID gain sets kp/ki/kd searched on the bulb for Fig. 5 (default: 12 sets, "
                                 "kp 1,2,4 x ki 1,4 x kd 0,0.02)")
        parser.add_argument("--rl", type=csv_list(str), default=[], metavar="SPEC",
                            help="learned force laws run in the fig5 part beside fuzzy and PID: rl (the "
                                 "packaged policy) | rl:DIR (from `hapticsim train rl`); default: none")
        parser.add_argument("--max-steps", type=int, default=1000,
                            help="the longest exploration in 100 Hz periods (default: 1000 = 10 s)")
        parser.add_argument("--fig5-seeds", type=int, default=6,
                            help="explorations per PID candidate and method in the Fig. 5 part (default: 6, "
                                 "the fewest at which the paired Wilcoxon test of fuzzy vs PID can reach "
                                 "p < 0.05)")
        parser.add_argument("--alpha-k", type=float, default=1.0,
                            help="FIS output scale alpha_k of Sec. 4.2 (default: 1, as in the paper)")
        parser.add_argument("--normal-angle", default="radial",
                            help="theta_c of Table 2: radial (the paper's) or surface (the tip's true normal)")
        parser.add_argument("--figure", default=None, metavar="FILE.png",
                            help="also plot the Fig. 5 comparison and the sliding-fidelity traces")
        parser.add_argument("--backend", choices=("sim", "replay"), default="sim",
                            help="sim (default) or replay: evaluate --laws open loop on the recorded "
                                 "exploration --recording (object, F_d and S_v source come from it)")
        parser.add_argument("--recording", default=None, metavar="FILE.npz",
                            help="stream file to replay (from --save-streams or run finger --save-stream)")
        parser.add_argument("--laws", type=csv_list(str), default=None,
                            help="force laws to replay: fuzzy, pid, pid:kp/ki/kd "
                                 f"(default: {','.join(DEFAULT_REPLAY_LAWS)}; --backend replay only)")
        parser.add_argument("--save-streams", default=None, metavar="DIR",
                            help="write every exploration's stream of frames, applied commands and loop "
                                 "signals to DIR (one .npz per exploration; see hapticsim.replay)")
        parser.set_defaults(seeds=1)

    def _validate(self, args: argparse.Namespace) -> None:
        for part in args.parts:
            if part not in PARTS:
                raise ConfigError(f"unknown part {part!r}; valid: {', '.join(PARTS)}")
        for name in [*args.objects, *args.table6_objects]:
            if name not in FINGER_OBJECTS:
                raise ConfigError(f"unknown object {name!r}; valid: {', '.join(FINGER_OBJECTS)}")
        if args.stage not in STAGE_MODES:
            raise ConfigError(f"unknown stage {args.stage!r}; valid: {', '.join(STAGE_MODES)}")
        for f in [*args.targets, *args.table6_targets]:
            if not (math.isfinite(f) and 0.0 < f <= MAX_TARGET_FORCE_N):
                raise ConfigError(f"target force {f} N is beyond what the finger can push "
                                  f"(0 < F_d <= {MAX_TARGET_FORCE_N} N, Sec. 4.1)")
        for s in args.table6_steps:
            if not (math.isfinite(s) and 0.05 <= s <= 1.5):
                raise ConfigError(f"S_v {s} mm is outside the finger's step range 0.05..1.5 mm")
        for v in args.table6_velocities:
            if not (math.isfinite(v) and 0.0 < v <= 20.0):
                raise ConfigError(f"target velocity {v} mm/s is outside 0..20 mm/s")
        if not 1 <= args.explorations <= 30:
            raise ConfigError(f"--explorations must be within 1..30, got {args.explorations}")
        for g in args.pid_grid:
            parse_force_law(f"pid:{g}")
        for text in getattr(args, "rl", []):
            spec = parse_force_law(text)
            if spec.law != "rl":
                raise ConfigError(f"--rl {text!r}: expected rl or rl:DIR")
            PolicyForceLaw.from_dir(spec.policy or default_policy_dir(FINGER_ENV_ID))  # fails early, one line
        if args.normal_angle not in NORMAL_ANGLE_METHODS:
            raise ConfigError(f"unknown normal angle {args.normal_angle!r}; valid: {', '.join(NORMAL_ANGLE_METHODS)}")
        if not (math.isfinite(args.alpha_k) and 0.0 < args.alpha_k <= 10.0):
            raise ConfigError(f"--alpha-k must be within 0..10, got {args.alpha_k}")
        if not 50 <= args.max_steps <= 100_000:
            raise ConfigError(f"--max-steps must be within 50..100000 periods, got {args.max_steps}")
        if not 1 <= args.fig5_seeds <= 20:
            raise ConfigError(f"--fig5-seeds must be within 1..20, got {args.fig5_seeds}")

    def build(self, args: argparse.Namespace):
        stream_dir = getattr(args, "save_streams", None)
        if getattr(args, "backend", "sim") == "replay":
            if args.figure:
                raise ConfigError("--figure draws the sim parts; with --backend replay use --rerun for the signals")
            trials = replay_trials(args.recording, list(args.laws or DEFAULT_REPLAY_LAWS))
            trial_fn, with_streams = run_finger_replay_trial, run_replay_trial_saving_stream
        else:
            if getattr(args, "recording", None):
                raise ConfigError("--recording needs --backend replay")
            if getattr(args, "laws", None):
                raise ConfigError("--laws needs --backend replay (the sim parts name their own laws)")
            trials, trial_fn = self._build_sim(args)
            with_streams = run_finger_trial
        if stream_dir is None:
            return trials, trial_fn
        Path(stream_dir).mkdir(parents=True, exist_ok=True)
        return trials, functools.partial(with_streams, stream_dir=str(stream_dir))

    def _build_sim(self, args: argparse.Namespace):
        self._validate(args)
        seeds = range(args.seeds)
        stage = args.stage
        variant = {}
        if args.alpha_k != 1.0:
            variant["alpha_k"] = args.alpha_k
        if args.normal_angle != "radial":
            variant["normal_angle"] = args.normal_angle
        trials: list[Trial] = []
        if "fidelity" in args.parts:
            cases = [{"part": "fidelity", "contacts": c, "target": f}
                     for c in ("ours", "default") for f in FIDELITY_FORCES_N]
            trials += make_trials("finger", [str(NoController())], cases, [0])
        session = {"part": "session", "stage": stage, "explorations": args.explorations, "max_steps": args.max_steps,
                   **variant}
        if "table4" in args.parts:
            cases = [{**session, "object": o, "target": f} for o in args.objects for f in args.targets]
            trials += make_trials("finger", [ADAPTIVE], cases, seeds)
        if "adaptive" in args.parts:
            cases = [{**session, "object": o, "target": ADAPTIVE_TARGET_N} for o in args.objects]
            trials += make_trials("finger", [FIXED], cases, seeds)
            known = {t.key for t in trials}
            trials += [t for t in make_trials("finger", [ADAPTIVE], cases, seeds) if t.key not in known]
        if "fig5" in args.parts:
            laws = [str(ForceLawSpec("fuzzy"))] + [str(parse_force_law(f"pid:{g}")) for g in args.pid_grid]
            laws += [str(parse_force_law(text)) for text in getattr(args, "rl", [])]
            cases = [{"part": "fig5", "object": o, "stage": stage, "max_steps": args.max_steps, **variant}
                     for o in (FIG5_TRAIN_OBJECT, FIG5_TEST_OBJECT)]
            trials += make_trials("finger", laws, cases, range(args.fig5_seeds))
        if "table6" in args.parts:
            base = [{"part": "table6", "object": o, "target": f, "stage": stage, "max_steps": args.max_steps,
                     **variant}
                    for o in args.table6_objects for f in args.table6_targets]
            trials += make_trials("finger", [OPEN_LOOP], [{**c, "value": s} for c in base for s in args.table6_steps],
                                  seeds)
            trials += make_trials("finger", [VELOCITY_PID],
                                  [{**c, "value": v} for c in base for v in args.table6_velocities], seeds)
        return trials, run_finger_trial

    def summarize(self, records: list[dict], args: argparse.Namespace) -> str:
        if getattr(args, "backend", "sim") == "replay":
            order = {str(parse_force_law(law)): k for k, law in enumerate(args.laws or DEFAULT_REPLAY_LAWS)}
            return summarize_replay(sorted(records, key=lambda r: order.get(r["controller"], len(order))),
                                    args.recording)
        return summarize_finger(records)

    def figures(self, args: argparse.Namespace) -> list[str]:
        if not args.figure:
            return []
        if getattr(args, "backend", "sim") == "replay":
            return []
        return [str(plot_finger_figure(args))]


def run_replay_trial_saving_stream(trial: Trial, want_signals: bool, stream_dir: str) -> TrialResult:
    """`run_finger_replay_trial` writing the replayed stream to `stream_dir`."""
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", f"replay_{trial.controller}_{Path(trial.case_dict['recording']).stem}")
    return run_finger_replay_trial(trial, want_signals, Path(stream_dir) / f"{name}.npz")


# ----- summaries ---------------------------------------------------------------------------------
def _ok(records):
    return [r for r in records if r.get("status", "ok") == "ok"]


def _part(records, part):
    return [r for r in _ok(records) if r["case"].get("part") == part]


def _num(x: float, digits: int = 4) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def summarize_fidelity(records) -> str:
    rows = []
    groups = group(_part(records, "fidelity"), lambda r: (r["case"]["contacts"], r["case"]["target"]))
    for (contacts, f), recs in sorted(groups.items(), key=lambda kv: (kv[0][0] != "ours", kv[0][1])):
        m = recs[0]["metrics"]
        for v in FIDELITY_SPEEDS_MM_S:
            if f"sd_n@{v:g}" in m:
                rows.append([contacts, f"{f:g}", f"{v:g}", f"{m[f'mean_n@{v:g}']:.3f}", f"{m[f'sd_n@{v:g}']:.1e}",
                             f"{m[f'sd_detrended_n@{v:g}']:.1e}", f"{100 * m[f'lost@{v:g}']:.1f}"])
    if not rows:
        return ""
    return format_table(["contacts", "static F [N]", "slide mm/s", "mean F [N]", "SD [N]", "SD detrended [N]",
                         "lost %"], rows,
                        title="Sliding fidelity: smooth plate, constant commanded depth, no controller, true "
                              "contact force (goal: SD < 0.01 N from the simulator)")


def summarize_table4(records) -> str:
    recs = [r for r in _part(records, "session") if r["controller"] == ADAPTIVE]
    if not recs:
        return ""
    targets = sorted({r["case"]["target"] for r in recs})
    head = ["object (paper no.)"] + [f"{f:g} N SD / MSE" for f in targets]
    rows, ours_avg = [], {f: ([], []) for f in targets}
    for obj, orecs in group(recs, lambda r: r["case"]["object"]).items():
        row = [f"{obj} ({PAPER_TABLE4_ROWS[obj][0]})" if obj in PAPER_TABLE4_ROWS else obj]
        paper_row = [f"  paper no. {PAPER_TABLE4_ROWS[obj][0]}"] if obj in PAPER_TABLE4_ROWS else None
        for f in targets:
            cell = [r for r in orecs if r["case"]["target"] == f]
            sd = metric_values(cell, "sd_force_n")
            mse = metric_values(cell, "mse_n2")
            row.append(f"{np.mean(sd):.3f} / {np.mean(mse):.4f}" if sd.size else "-")
            if cell:
                ours_avg[f][0].extend(sd)
                ours_avg[f][1].extend(mse)
            if paper_row is not None:
                i = TABLE4_TARGETS_N.index(f) if f in TABLE4_TARGETS_N else None
                paper_row.append("-" if i is None else "{:.3f} / {:.4f}".format(*PAPER_TABLE4_ROWS[obj][1][i]))
        rows.append(row)
        if paper_row is not None:
            rows.append(paper_row)
    rows.append(["Avg. (ours)"] + [f"{np.mean(ours_avg[f][0]):.3f} / {np.mean(ours_avg[f][1]):.4f}"
                                   if ours_avg[f][0] else "-" for f in targets])
    rows.append(["Avg. (paper, 25 objects)"] + ["{:.3f} / {:.4f}".format(*PAPER_TABLE4_AVG[f])
                                                if f in PAPER_TABLE4_AVG else "-" for f in targets])
    lost = sum(r["metrics"]["lost"] for r in recs)
    failed = sum(r["metrics"].get("failed", 0.0) for r in recs)
    n = sum(r["metrics"]["explorations"] for r in recs)
    return format_table(head, rows, title=(
        "Table 4 layout: normal-force SD [N] / MSE [N^2], mean over the explorations of each adaptive session "
        "(Algorithm 3), rising period excluded, 10-point smoothing (Algorithm 2); "
        f"{failed:g}/{n:g} explorations without 1 s of stable force left out; "
        f"{lost:g}/{n:g} ended by losing contact"))


def summarize_adaptive(records) -> str:
    recs = [r for r in _part(records, "session") if r["case"]["target"] == ADAPTIVE_TARGET_N]
    fixed = [r for r in recs if r["controller"] == FIXED]
    if not fixed:
        return ""
    pairs = {(r["case"]["object"], r["seed"]) for r in fixed}
    adaptive = [r for r in recs if r["controller"] == ADAPTIVE and (r["case"]["object"], r["seed"]) in pairs]
    n = int(min(r["metrics"]["explorations"] for r in fixed + adaptive))
    rows = []
    for j in range(1, n + 1):
        row = [str(j)]
        for group_recs in (fixed, adaptive):
            row += [f"{np.mean(metric_values(group_recs, f'mean_force_n_{j}')):.3f}",
                    f"{np.mean(metric_values(group_recs, f'sd_force_n_{j}')):.3f}",
                    f"{np.mean(metric_values(group_recs, f'mse_n2_{j}')):.4f}"]
        row.append(f"{np.mean(metric_values(adaptive, f'close_small_{j}')):.2f}")
        rows.append(row)
    rows.append(["mean"] + [f"{np.mean(metric_values(g, k)):.{d}f}" for g in (fixed, adaptive)
                            for k, d in (("mean_force_n", 3), ("sd_force_n", 3), ("mse_n2", 4))] + [""])
    return format_table(["exploration", "fixed mu_f", "fixed SD", "fixed MSE", "adaptive mu_f", "adaptive SD",
                         "adaptive MSE", "mu(close small)"], rows,
                        title=f"Adaptive tuning (Algorithm 3) vs fixed FIS at {ADAPTIVE_TARGET_N} N, per exploration "
                              f"index, mean over {len(pairs)} sessions ({', '.join(sorted({p[0] for p in pairs}))})")


def _tuned_pid(controller: str) -> bool:
    """A fig5 PID candidate (a controller text with gains)."""
    spec = parse_controller(controller)
    return isinstance(spec, ForceLawSpec) and spec.gains is not None


def fig5_selection(records) -> tuple[str | None, dict]:
    """The PID candidate with the lowest mean MSE on the training object, and per-law results."""
    recs = [r for r in _part(records, "fig5") if r["metrics"].get("valid", 1.0)]
    by = group(recs, lambda r: (r["controller"], r["case"]["object"]))
    train = {law: np.mean(metric_values(rs, "mse_n2")) for (law, obj), rs in by.items()
             if obj == FIG5_TRAIN_OBJECT and _tuned_pid(law)}
    best = min(train, key=train.get) if train else None
    return best, by


def summarize_fig5(records) -> str:
    best, by = fig5_selection(records)
    if not by:
        return ""
    n_candidates = len({law for law, _ in by if _tuned_pid(law)})
    rows = []
    learned = sorted({law for law, _ in by if getattr(parse_controller(law), "law", None) == "rl"})
    for law, paper in (("fuzzy", PAPER_FIG5["fuzzy"]), (best, PAPER_FIG5["pid"]), *((r, None) for r in learned)):
        if law is None:
            continue
        train = by.get((law, FIG5_TRAIN_OBJECT), [])
        test = by.get((law, FIG5_TEST_OBJECT), [])
        rows.append([law, mean_sd(metric_values(train, "mse_n2"), 4), mean_sd(metric_values(test, "sd_force_n"), 3),
                     mean_sd(metric_values(test, "mse_n2"), 4),
                     "-" if paper is None else f"{paper[0]:.2f} / {paper[1]:.4f}"])
    return format_table(["method (params from the bulb)", "bulb MSE [N^2]", "plate no. 25 SD [N]",
                         "plate no. 25 MSE [N^2]", "paper SD / MSE"], rows,
                        title=f"Fig. 5: fuzzy vs PID, tuned on the bulb, tested on plate no. 25 "
                              f"({FIG5_TEST_OBJECT}) at {FIG5_TARGET_N} N; PID picked from {n_candidates} "
                              "gain sets (kp/ki/kd) by bulb MSE")


def summarize_table6(records) -> str:
    """Table 6 layout: v_m = sum(L) / T (the paper's), its SD, path speed, delta-v, paper."""
    recs = _part(records, "table6")
    if not recs:
        return ""
    targets = sorted({r["case"]["target"] for r in recs})
    parts = []
    for controller, paper_of, label in ((OPEN_LOOP, PAPER_TABLE6_OPEN, "S_v [mm]"),
                                        (VELOCITY_PID, PAPER_TABLE6_PID, "v_d [mm/s]")):
        crecs = [r for r in recs if r["controller"] == controller]
        if not crecs:
            continue
        rows, deltas, sds = [], [], []
        for value, vrecs in sorted(group(crecs, lambda r: r["case"]["value"]).items()):
            row = [f"{value:g}"]
            for f in targets:
                cell = [r for r in vrecs if r["case"]["target"] == f]
                v = metric_values(cell, "mean_velocity_mm_s")
                sd = metric_values(cell, "sd_velocity_mm_s")
                sds.extend(sd)
                row.append(f"{np.mean(v):.2f} ± {np.mean(sd):.2f}" if cell else "-")
            row.append(f"{np.mean(metric_values(vrecs, 'path_velocity_mm_s')):.2f}")
            paper = paper_of.get(value)
            if controller == VELOCITY_PID:
                dv = abs(value - np.mean(metric_values(vrecs, "mean_velocity_mm_s")))
                deltas.append(dv)
                row.append(f"{dv:.2f}")
                row.append(" | ".join(f"{m:.2f} ± {s:.2f}" for m, s in paper[0]) + f"; dv {paper[1]:.2f}"
                           if paper else "-")
            else:
                row.append(" | ".join(f"{m:.2f} ± {s:.2f}" for m, s in paper) if paper else "-")
            rows.append(row)
        head = [label] + [f"F_d {f:g} N: v_m ± SD [mm/s]" for f in targets] + ["path speed [mm/s]"]
        head += (["delta-v [mm/s]", "paper (0.2 | 0.4 | 0.6 N)"] if controller == VELOCITY_PID
                 else ["paper (0.2 | 0.4 | 0.6 N)"])
        summary = f"velocity SD average {np.mean(sds):.2f} mm/s"
        if deltas:
            summary = f"delta-v average {np.mean(deltas):.2f} mm/s, " + summary
        objects = ", ".join(sorted({r["case"]["object"] for r in crecs}))
        parts.append(format_table(head, rows, title=f"\nTable 6 layout, {controller} ({objects}); ours: {summary}"))
    parts.append("v_m = sum of per-period path lengths / time (Sec. 4.5, L_e / T_e); path speed: the same with "
                 "the contact point sampled every 0.1 s, which leaves out the ICS's period-to-period jitter")
    parts.append(PAPER_TABLE6_SUMMARY)
    return "\n".join(parts)


def _renamed(comparisons, names: dict[str, str]):
    return [dataclasses.replace(c, a=names.get(c.a, c.a), b=names.get(c.b, c.b)) for c in comparisons]


def summarize_finger_statistics(records) -> str:
    """Paired comparisons: adaptive vs fixed FIS (pairs: object, seed) and, in Fig. 5, fuzzy
    vs the bulb-tuned PID on plate no. 25 (pairs: seed), of the force SD [N] and MSE [N^2].

    Statistics and the power estimate: `hapticsim.bench.statistics`; a session's metric is
    the mean over its valid explorations, a Fig. 5 trial's that of its one exploration.
    """
    parts = []
    sessions = [r for r in _part(records, "session") if r["case"]["target"] == ADAPTIVE_TARGET_N]
    if {r["controller"] for r in sessions} >= {ADAPTIVE, FIXED}:
        names = {ADAPTIVE: "adaptive", FIXED: "fixed"}
        comparisons, labels = [], []
        for metric in ("sd_force_n", "mse_n2"):
            comparisons += _renamed(compare_controllers(sessions, metric, controllers=[ADAPTIVE, FIXED]), names)
            labels.append(metric)
        n_objects = len({r["case"]["object"] for r in sessions})
        parts.append(format_comparisons(comparisons, "N or N^2", title=(
            f"Paired: adaptive - fixed FIS at {ADAPTIVE_TARGET_N} N (pairs: object and seed; session means); "
            "95 % bootstrap CI (10,000 resamples, seed 0), two-sided Wilcoxon signed-rank p"),
            extra=[("metric", labels)]) + _power_line(comparisons, n_objects, "object", labels))
    best, _ = fig5_selection(records)
    fig5 = [r for r in _part(records, "fig5") if r["case"]["object"] == FIG5_TEST_OBJECT
            and r["metrics"].get("valid", 1.0)]
    fuzzy = str(ForceLawSpec("fuzzy"))
    if best is not None and {r["controller"] for r in fig5} >= {fuzzy, best}:
        comparisons, labels = [], []
        for metric in ("sd_force_n", "mse_n2"):
            comparisons += _renamed(compare_controllers(fig5, metric, controllers=[fuzzy, best]),
                                    {fuzzy: "fuzzy"})
            labels.append(metric)
        parts.append(format_comparisons(comparisons, "N or N^2", title=(
            f"\nPaired: Fig. 5, fuzzy - bulb-tuned PID on plate no. 25 at {FIG5_TARGET_N} N (pairs: seed, "
            "--fig5-seeds)"), extra=[("metric", labels)]) + _power_line(comparisons, 1, "cell", labels))
    return "\n".join(parts)


def _power_line(comparisons, cells: int, cell: str, metrics) -> str:
    seeds = math.ceil(comparisons[0].n / cells) if comparisons and comparisons[0].n else 0
    labels = [f"{c.a} - {c.b} ({m})" for c, m in zip(comparisons, metrics)]
    text = power_summary(comparisons, cells, seeds, cell, labels)
    return "\n" + text if text else ""


def summarize_finger(records: list[dict]) -> str:
    sections = [summarize_fidelity(records), summarize_table4(records), summarize_adaptive(records),
                summarize_fig5(records), summarize_table6(records), summarize_finger_statistics(records)]
    failed = [r for r in records if r.get("status", "ok") != "ok"]
    if failed:
        sections.append(f"{len(failed)} trial(s) failed")
    return "\n\n".join(s for s in sections if s)


def plot_finger_figure(args: argparse.Namespace):
    """Fig. 5-like traces (fuzzy vs the bulb-tuned PID on plate no. 25) and sliding fidelity."""
    import matplotlib  # start-up cost: pyplot takes ~0.6 s to import, needed only for --figure

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    best = None
    if args.out:
        best, _ = fig5_selection(read_results(args.out))
    gains = parse_force_law(best).gains if best else None
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5))
    for law, colour in (("fuzzy", "tab:blue"), ("pid", "tab:red")):
        setup = ExplorationSetup(object=FIG5_TEST_OBJECT, target_force_n=FIG5_TARGET_N, stage=args.stage,
                                 force_law=law, max_steps=args.max_steps, normal_angle=args.normal_angle,
                                 alpha_k=args.alpha_k)
        run = explore(setup, 0, pid_gains=gains, want_signals=True)
        label = f"{law}{'' if law == 'fuzzy' or not best else ' ' + best[4:]}: SD {run.metrics['sd_force_n']:.3f} N"
        axes[0].plot(run.time_s, run.signals["normal_force_n"], color=colour, lw=0.8, label=label)
    axes[0].axhline(FIG5_TARGET_N, color="k", ls="--", lw=0.8)
    axes[0].set(xlabel="time [s]", ylabel="normal force [N]", title=f"plate no. 25 ({FIG5_TEST_OBJECT}), seed 0")
    axes[0].legend(fontsize=8)
    for contacts, colour in (("ours", "tab:green"), ("default", "tab:gray")):
        model, data = load("smooth_plate", default_contacts=contacts == "default")
        depth = calibrate_depth(model, data, 0.5)
        r = slide(model, data, depth, 20.0, trace=True)
        t = np.arange(len(r["force_n"])) * model.opt.timestep
        axes[1].plot(t, r["force_n"], color=colour, lw=0.8, label=f"{contacts} contacts: SD {r['sd']:.1e} N")
    axes[1].set(xlabel="time [s]", ylabel="normal force [N]",
                title="smooth plate, constant depth, stage at 20 mm/s, no controller")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    path = Path(args.figure)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


BENCH = FingerBench()
