"""`hapticsim bench ar10`: the force-tracking protocol of Sec. V of the AR10 paper.

Each trial: grasp phase, then one round in which F_ref steps through the targets
(default 0.8, 1.0, 1.2 N over 30 s at 50 Hz) while the simulated person tracks it
through myocontrol and the force controller schedules the finger gains. Metrics are
computed on the thumb force as the sensor reports it (as in the paper's Table II);
metrics named "true"/"truth" (`rmse_true_n`, `truth_dropped`, `truth_max_drop_m`)
need the simulator's truth and are absent on a plant without one. `dropped` is the
task's frame-based grasp-loss detector, which ends the round. Trials run over
controllers x objects x users x finger reference modes x seeds.

With ``--save-streams DIR`` every trial also writes its stream (`hapticsim.replay`);
``--backend replay --recording FILE.npz`` replays one recorded trial's frames and
recorded sigma_input to each of ``--controllers``, open loop, and reports each
controller's commands (gains, joint references) beside the recorded ones.
"""

from __future__ import annotations

import argparse
import functools
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hapticsim.bench.options import csv_list
from hapticsim.bench.report import format_table, group, mean_sd, metric_values
from hapticsim.bench.runner import Trial, TrialResult, make_trials
from hapticsim.errors import ConfigError
from hapticsim.systems.ar10.replay_bench import (plot_replay, replay_trials, run_ar10_replay_trial,
                                                 run_replay_trial_saving_stream, summarize_replay)

# The task, the MuJoCo plant, the controllers and the person are imported inside the
# functions that use them (a measured start-up cost): `hapticsim` builds every system's
# bench parser at start-up, and importing them costs about 1.8 s more there
# (python -X importtime: 2.2 s for systems.ar10.task against 0.4 s for this module).

#: Table II of the AR10 paper: RMSE of force tracking [N] per controller.
PAPER_TABLE_II_RMSE_N = {"heuristic": 0.0525, "fuzzy": 0.040, "nn": 0.025}
PAPER_NAMES = {"heuristic": "Model-Based", "fuzzy": "Fuzzy-based", "nn": "Neural Network-Based"}

DEFAULT_CONTROLLERS = ("heuristic", "fuzzy", "nn", "pid")
BACKENDS = ("sim", "replay")
FINGERS = ("thumb", "index", "middle")
SIGNAL_LABELS = {"force_n": FINGERS, "true_force_n": FINGERS, "gains": FINGERS}
def tracking_metrics(time_s: np.ndarray, force_ref_n: np.ndarray, thumb_n: np.ndarray,
                     true_thumb_n: np.ndarray | None, band_n: float, dropped: bool) -> dict[str, float]:
    """RMSE, SD, overshoot and time in band of the thumb force against F_ref.

    RMSE is over every sample of the round, as the paper's RMSE "over a time window of n
    samples" (Table II of the AR10 paper). Overshoot is the largest excess over F_ref
    within each level after the reference steps up, averaged over the step-ups. Time in
    band is the fraction of samples within +-band_n. `rmse_true_n` (the true contact
    force's RMSE) only when `true_thumb_n` is given (a plant with truth).
    """
    error = thumb_n - force_ref_n
    levels = np.flatnonzero(np.diff(force_ref_n) > 0) + 1
    bounds = np.concatenate([levels, [len(force_ref_n)]])
    overshoots = [max(0.0, float(np.max(error[a:b]))) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    metrics = {"rmse_n": float(np.sqrt(np.mean(error**2)))}
    if true_thumb_n is not None:
        metrics["rmse_true_n"] = float(np.sqrt(np.mean((true_thumb_n - force_ref_n) ** 2)))
    return {
        **metrics,
        "error_sd_n": float(np.std(error)),
        "mean_error_n": float(np.mean(error)),
        "overshoot_n": float(np.mean(overshoots)) if overshoots else 0.0,
        "time_in_band": float(np.mean(np.abs(error) <= band_n)),
        "dropped": float(dropped),
        "duration_s": float(time_s[-1] - time_s[0]) if len(time_s) > 1 else 0.0,
    }


def _task_params(case: dict):
    from hapticsim.systems.ar10.task import Ar10TaskParams

    return Ar10TaskParams(targets_n=tuple(case["targets"]), round_duration_s=case["duration"],
                          finger_reference=case["finger_reference"])


def run_ar10_trial(trial: Trial, want_signals: bool, stream_out: str | Path | None = None) -> TrialResult:
    """Run one trial of the protocol and return its metrics (and signals if asked).

    With `stream_out` the trial's stream (every control tick from reset) is written there.
    """
    from hapticsim.systems.ar10.task import Ar10TripodTask

    case = trial.case_dict
    task = Ar10TripodTask(case["object"], user=case["user"], controller=trial.controller,
                          params=_task_params(case), stream_out=stream_out)
    return run_protocol(task, trial.seed, want_signals)


def run_protocol(task, seed: int, want_signals: bool) -> TrialResult:
    """Reset `task` (an `Ar10TripodTask` on any plant) and run one round; its metrics.

    Frame-based metrics always; the truth ones only where `task.plant.truth` exists.
    """
    params = task.params
    truth = task.plant.truth
    n = params.round_steps
    time_s, ref, force = np.zeros(n), np.zeros(n), np.zeros((n, 3))
    sigma, gains, vibration = np.zeros(n), np.zeros((n, 3)), np.zeros(n)
    true_force = np.zeros((n, 3)) if truth is not None else None
    object_pose = np.zeros((n, 7)) if want_signals and truth is not None else None
    max_drop_m = 0.0
    steps = 0
    try:
        task.reset(seed)
        for steps in range(1, n + 1):
            record = task.step()
            i = steps - 1
            time_s[i], ref[i], sigma[i], vibration[i] = (record.frame.time_s, record.force_ref_n,
                                                         record.sigma_input, record.vibration)
            force[i], gains[i] = record.frame.force_magnitude_n, record.gains
            if truth is not None:
                true_force[i] = truth.true_force_magnitude_n()
                max_drop_m = max(max_drop_m, truth.object_drop_m())
                if object_pose is not None:
                    object_pose[i, :3], object_pose[i, 3:] = truth.object_pose()
            if task.dropped():
                break
    except BaseException:
        task.close_stream(complete=False)  # what finished is kept, marked incomplete
        raise
    task.close_stream()
    sl = slice(0, steps)
    metrics = tracking_metrics(time_s[sl], ref[sl], force[sl, 0],
                               None if true_force is None else true_force[sl, 0], params.band_n, task.dropped())
    metrics.update(task.grasp_record)
    metrics["warnings"] = float(task.plant.status().warnings)
    if truth is not None:
        metrics["truth_dropped"] = float(max_drop_m > params.drop_threshold_m)
        metrics["truth_max_drop_m"] = max_drop_m
    signals = None
    if want_signals:
        signals = {"force_ref_n": ref[sl], "force_n": force[sl], "sigma_input": sigma[sl],
                   "gains": gains[sl], "vibration": vibration[sl]}
        if truth is not None:
            signals["true_force_n"] = true_force[sl]
            signals["pose/object"] = object_pose[sl]
    return TrialResult(metrics, signals, time_s[sl] - time_s[0], SIGNAL_LABELS)


def stream_file_name(trial: Trial) -> str:
    """``<controller>_<object>_<user>_<finger_reference>_seed<k>.npz``, file-name safe."""
    case = trial.case_dict
    name = f"{trial.controller}_{case['object']}_{case['user']}_{case['finger_reference']}_seed{trial.seed}"
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", name) + ".npz"


def run_ar10_trial_saving_stream(trial: Trial, want_signals: bool, stream_dir: str) -> TrialResult:
    """`run_ar10_trial` writing the trial's stream to `stream_dir`/`stream_file_name(trial)`."""
    return run_ar10_trial(trial, want_signals, Path(stream_dir) / stream_file_name(trial))


@dataclass
class Ar10Bench:
    help: str = "AR10 tripod force tracking (Table II of the AR10 paper)"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        from hapticsim.human import USER_PRESETS
        from hapticsim.systems.ar10.plant import AR10_OBJECTS

        parser.add_argument("--controllers", type=csv_list(str), default=list(DEFAULT_CONTROLLERS),
                            help=f"force controller specs (default: {','.join(DEFAULT_CONTROLLERS)}; "
                                 "'fuzzy:PATH.json' loads saved parameters; 'rl' the shipped policy of "
                                 "`hapticsim train rl`, 'rl:DIR' another)")
        parser.add_argument("--objects", type=csv_list(str), default=list(AR10_OBJECTS),
                            help=f"objects (default: {','.join(AR10_OBJECTS)})")
        parser.add_argument("--users", type=csv_list(str), default=list(USER_PRESETS),
                            help=f"simulated user presets (default: all: {','.join(USER_PRESETS)})")
        parser.add_argument("--targets", type=csv_list(float), default=[0.8, 1.0, 1.2],
                            help="force reference levels of the staircase in N (default: 0.8,1.0,1.2)")
        parser.add_argument("--duration", type=float, default=30.0,
                            help="round duration in s, split among the targets (default: 30)")
        parser.add_argument("--finger-reference", type=csv_list(str), default=["thumb"],
                            help="how index/middle errors are referenced: thumb, share, literal "
                                 "(several to compare; default: thumb)")
        parser.add_argument("--figure", default=None, metavar="FILE.png",
                            help="also plot one trial per controller (first object, user and seed) "
                                 "like Figs. 11-13 of the paper (replay: each controller's gains "
                                 "beside the recorded ones)")
        parser.add_argument("--backend", choices=BACKENDS, default="sim",
                            help="sim (default) or replay: evaluate --controllers open loop on the "
                                 "recorded trial --recording (object, user and protocol come from it)")
        parser.add_argument("--recording", default=None, metavar="FILE.npz",
                            help="stream file to replay (from --save-streams or run ar10 --save-stream)")
        parser.add_argument("--save-streams", default=None, metavar="DIR",
                            help="write every trial's stream of frames and applied commands to DIR "
                                 "(one .npz per trial; see hapticsim.replay)")
        parser.set_defaults(seeds=3)

    def build(self, args: argparse.Namespace):
        from hapticsim.controllers import make_force_controller
        from hapticsim.systems.ar10.task import FINGER_REFERENCE_MODES, Ar10TaskParams
        from hapticsim.human import user_preset
        from hapticsim.systems.ar10.plant import AR10_OBJECTS

        backend = getattr(args, "backend", "sim")
        controllers = [make_force_controller(spec, 0.02) for spec in args.controllers]  # fails early
        if backend == "replay":
            return self._build_replay(args)
        if getattr(args, "recording", None):
            raise ConfigError("--recording needs --backend replay")
        for name in args.objects:
            if name not in AR10_OBJECTS:
                raise ConfigError(f"unknown object {name!r}; valid: {', '.join(AR10_OBJECTS)}")
        for user in args.users:
            user_preset(user)
        for mode in args.finger_reference:
            if mode not in FINGER_REFERENCE_MODES:
                raise ConfigError(f"unknown finger reference {mode!r}; valid: {', '.join(FINGER_REFERENCE_MODES)}")
        if not (args.duration > 0):
            raise ConfigError(f"--duration must be > 0 s, got {args.duration}")
        Ar10TaskParams(targets_n=tuple(args.targets), round_duration_s=args.duration)
        for controller in controllers:
            if hasattr(controller, "warn_outside"):
                # A learned controller warns here, once, if a target lies outside its training
                # envelope; the workers fork after this and inherit the warning as shown.
                controller.warn_outside(args.targets)
        cases = [{"object": o, "user": u, "finger_reference": f, "targets": tuple(args.targets),
                  "duration": args.duration}
                 for o in args.objects for u in args.users for f in args.finger_reference]
        trials = make_trials("ar10", args.controllers, cases, range(args.seeds))
        return trials, _with_streams(run_ar10_trial, getattr(args, "save_streams", None))

    def _build_replay(self, args: argparse.Namespace):
        trials = replay_trials(args.recording, args.controllers)
        return trials, _with_streams(run_ar10_replay_trial, getattr(args, "save_streams", None))

    def summarize(self, records: list[dict], args: argparse.Namespace) -> str:
        if getattr(args, "backend", "sim") == "replay":
            order = {c: k for k, c in enumerate(args.controllers)}
            return summarize_replay(sorted(records, key=lambda r: order.get(r["controller"], len(order))),
                                    args.recording)
        return summarize_ar10(records)

    def figures(self, args: argparse.Namespace) -> list[str]:
        """With --figure: one representative trial per controller, re-run with signals."""
        if not args.figure:
            return []
        if getattr(args, "backend", "sim") == "replay":
            return [str(plot_replay(replay_trials(args.recording, args.controllers), args.recording,
                                    args.figure))]
        from concurrent.futures import ProcessPoolExecutor

        from hapticsim.bench.figures import plot_tracking  # matplotlib: only with --figure

        trials, _ = self.build(args)
        first = trials[0].case
        chosen = [t for t in trials if t.case == first and t.seed == 0]
        with ProcessPoolExecutor(max_workers=min(len(chosen), args.jobs)) as pool:
            results = list(pool.map(run_ar10_trial, chosen, [True] * len(chosen)))
        panels = []
        for trial, result in zip(chosen, results):
            case = trial.case_dict
            panels.append({"title": f"{trial.controller} ({case['object']}, {case['user']}, seed 0): "
                                    f"RMSE {result.metrics['rmse_n']:.3f} N",
                           "time_s": result.time_s, "force_ref_n": result.signals["force_ref_n"],
                           "thumb_n": result.signals["force_n"][:, 0],
                           "sigma_input": result.signals["sigma_input"]})
        return [str(plot_tracking(panels, args.figure))]


def _with_streams(trial_fn, stream_dir: str | None):
    """`trial_fn`, or (with a stream directory) it writing each trial's stream there."""
    if stream_dir is None:
        return trial_fn
    Path(stream_dir).mkdir(parents=True, exist_ok=True)
    if trial_fn is run_ar10_trial:
        return functools.partial(run_ar10_trial_saving_stream, stream_dir=str(stream_dir))
    return functools.partial(run_replay_trial_saving_stream, stream_dir=str(stream_dir))


def _paper(controller: str) -> str:
    base = controller.split(":")[0]
    if base in PAPER_TABLE_II_RMSE_N:
        return f"{PAPER_TABLE_II_RMSE_N[base]:.4f} ({PAPER_NAMES[base]})"
    return "-"


def summarize_ar10(records: list[dict]) -> str:
    """Table II layout per controller (paper beside ours), then per object, then per mode."""
    parts = []
    by_controller = group(records, lambda r: r["controller"])
    rows = []
    for controller, recs in by_controller.items():
        held = [r for r in recs if not r["metrics"].get("dropped")]
        rows.append([controller, mean_sd(metric_values(held, "rmse_n")), _paper(controller),
                     mean_sd(metric_values(held, "rmse_true_n")), mean_sd(metric_values(held, "overshoot_n"), 3),
                     mean_sd(metric_values(held, "time_in_band"), 2),
                     f"{sum(bool(r['metrics'].get('dropped')) for r in recs)}/{len(recs)}"])
    parts.append(format_table(
        ["controller", "RMSE |f_T| [N] (ours)", "RMSE [N] (paper, Table II)", "RMSE true force [N]",
         "overshoot [N]", "time in ±0.03 N", "drops"], rows,
        title="AR10 tripod force tracking, per controller (mean ± SD over trials that held the object)"))
    rows = []
    for (controller, obj), recs in group(records, lambda r: (r["controller"], r["case"]["object"])).items():
        held = [r for r in recs if not r["metrics"].get("dropped")]
        rows.append([controller, obj, mean_sd(metric_values(held, "rmse_n")),
                     mean_sd(metric_values(held, "overshoot_n"), 3), mean_sd(metric_values(held, "time_in_band"), 2),
                     f"{sum(bool(r['metrics'].get('dropped')) for r in recs)}/{len(recs)}"])
    parts.append(format_table(["controller", "object", "RMSE [N]", "overshoot [N]", "time in band", "drops"],
                              rows, title="\nPer object"))
    modes = {r["case"].get("finger_reference") for r in records}
    users = {r["case"].get("user") for r in records}
    for factor, values in (("finger_reference", modes), ("user", users)):
        if len(values) > 1:
            rows = []
            for (controller, value), recs in group(records, lambda r: (r["controller"], r["case"][factor])).items():
                held = [r for r in recs if not r["metrics"].get("dropped")]
                rows.append([controller, value, mean_sd(metric_values(held, "rmse_n")),
                             mean_sd(metric_values(held, "time_in_band"), 2),
                             f"{sum(bool(r['metrics'].get('dropped')) for r in recs)}/{len(recs)}"])
            parts.append(format_table(["controller", factor, "RMSE [N]", "time in band", "drops"], rows,
                                      title=f"\nPer {factor}"))
    parts.append(summarize_ar10_statistics(records))
    return "\n".join(parts)


def _held(record: dict) -> bool:
    return not record["metrics"].get("dropped")


def summarize_ar10_statistics(records: list[dict]) -> str:
    """Paired comparisons of RMSE |f_T| for every pair of controllers, overall and per user.

    Pairs: the same object, user, finger reference, targets, duration and seed; a pair
    where either trial dropped the object is left out (its RMSE covers a shorter round).
    Statistics and the power estimate: `hapticsim.bench.statistics`.
    """
    from hapticsim.bench.statistics import case_key, compare_controllers, format_comparisons, power_summary

    ok = [r for r in records if r.get("status") == "ok"]
    controllers = list(dict.fromkeys(r["controller"] for r in ok))
    if len(controllers) < 2:
        return ""
    overall = compare_controllers(ok, "rmse_n", keep=_held, controllers=controllers)
    parts = [format_comparisons(overall, "N", title=(
        "\nPaired comparisons of RMSE |f_T| [N], A - B (same object, user, finger reference, targets and seed; "
        "pairs where either dropped the object left out); 95 % bootstrap CI (10,000 resamples, seed 0), "
        "two-sided Wilcoxon signed-rank p"))]
    users = list(dict.fromkeys(r["case"]["user"] for r in ok))
    rows_users, per_user = [], []
    for user in users:
        comparisons = compare_controllers([r for r in ok if r["case"]["user"] == user], "rmse_n", keep=_held,
                                          controllers=controllers)
        per_user += comparisons
        rows_users += [user] * len(comparisons)
    if len(users) > 1 or per_user:
        parts.append(format_comparisons(per_user, "N", title="\nPer user", extra=[("user", rows_users)]))
    cells = len({case_key(r) for r in ok})
    seeds = len({r["seed"] for r in ok})
    parts.append(power_summary(overall, cells, seeds))
    return "\n".join(p for p in parts if p)


BENCH = Ar10Bench()
