"""`hapticsim bench ar10`: the force-tracking protocol of Sec. V of the AR10 paper.

Each trial: grasp phase, then one round in which F_ref steps through the targets
(default 0.8, 1.0, 1.2 N over 30 s at 50 Hz) while the simulated person tracks it
through myocontrol and the force controller schedules the finger gains. Metrics are
computed on the thumb force as the sensor reports it (as in the paper's Table II) and
on the true contact force. Trials run over controllers x objects x users x finger
reference modes x seeds.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

from hapticsim.bench.options import csv_list
from hapticsim.bench.report import format_table, group, mean_sd, metric_values
from hapticsim.bench.runner import Trial, TrialResult, make_trials
from hapticsim.errors import ConfigError

#: Table II of the AR10 paper: RMSE of force tracking [N] per controller.
PAPER_TABLE_II_RMSE_N = {"heuristic": 0.0525, "fuzzy": 0.040, "nn": 0.025}
PAPER_NAMES = {"heuristic": "Model-Based", "fuzzy": "Fuzzy-based", "nn": "Neural Network-Based"}

DEFAULT_CONTROLLERS = ("heuristic", "fuzzy", "nn", "pid")
SIGNAL_LABELS = {"force_n": ("thumb", "index", "middle"), "true_force_n": ("thumb", "index", "middle"),
                 "gains": ("thumb", "index", "middle")}


def tracking_metrics(time_s: np.ndarray, force_ref_n: np.ndarray, thumb_n: np.ndarray,
                     true_thumb_n: np.ndarray, band_n: float, dropped: bool) -> dict[str, float]:
    """RMSE, SD, overshoot and time in band of the thumb force against F_ref.

    RMSE is over every sample of the round, as the paper's RMSE "over a time window of n
    samples". Overshoot is the largest excess over F_ref within each level after the
    reference steps up, averaged over the step-ups. Time in band is the fraction of
    samples within +-band_n.
    """
    error = thumb_n - force_ref_n
    levels = np.flatnonzero(np.diff(force_ref_n) > 0) + 1
    bounds = np.concatenate([levels, [len(force_ref_n)]])
    overshoots = [max(0.0, float(np.max(error[a:b]))) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    return {
        "rmse_n": float(np.sqrt(np.mean(error**2))),
        "rmse_true_n": float(np.sqrt(np.mean((true_thumb_n - force_ref_n) ** 2))),
        "error_sd_n": float(np.std(error)),
        "mean_error_n": float(np.mean(error)),
        "overshoot_n": float(np.mean(overshoots)) if overshoots else 0.0,
        "time_in_band": float(np.mean(np.abs(error) <= band_n)),
        "dropped": float(dropped),
        "duration_s": float(time_s[-1] - time_s[0]) if len(time_s) > 1 else 0.0,
    }


def run_ar10_trial(trial: Trial, want_signals: bool) -> TrialResult:
    """Run one trial of the protocol and return its metrics (and signals if asked)."""
    from hapticsim.systems.ar10.task import Ar10TaskParams, Ar10TripodTask

    case = trial.case_dict
    params = Ar10TaskParams(targets_n=tuple(case["targets"]), round_duration_s=case["duration"],
                            finger_reference=case["finger_reference"])
    task = Ar10TripodTask(case["object"], user=case["user"], controller=trial.controller, params=params)
    task.reset(trial.seed)
    n = params.round_steps
    time_s, ref, force, true_force = np.zeros(n), np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3))
    sigma, gains, vibration = np.zeros(n), np.zeros((n, 3)), np.zeros(n)
    object_pose = np.zeros((n, 7)) if want_signals else None
    dropped = False
    steps = 0
    for steps in range(1, n + 1):
        record = task.step()
        i = steps - 1
        time_s[i], ref[i], sigma[i], vibration[i] = record.frame.time_s, record.force_ref_n, record.sigma_input, record.vibration
        force[i], gains[i] = record.frame.force_magnitude_n, record.gains
        true_force[i] = task.plant.true_force_magnitude_n()
        if want_signals:
            truth = task.plant.truth()
            object_pose[i, :3], object_pose[i, 3:] = truth.object_pos_m, truth.object_quat
        if task.dropped():
            dropped = True
            break
    sl = slice(0, steps)
    metrics = tracking_metrics(time_s[sl], ref[sl], force[sl, 0], true_force[sl, 0], params.band_n, dropped)
    metrics.update(task.grasp_record)
    metrics["warnings"] = float(task.plant.warnings())
    signals = None
    if want_signals:
        signals = {"force_ref_n": ref[sl], "force_n": force[sl], "true_force_n": true_force[sl],
                   "sigma_input": sigma[sl], "gains": gains[sl], "vibration": vibration[sl],
                   "pose/object": object_pose[sl]}
    return TrialResult(metrics, signals, time_s[sl] - time_s[0], SIGNAL_LABELS)


@dataclass
class Ar10Bench:
    help: str = "AR10 tripod force tracking (Table II of the AR10 paper)"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        from hapticsim.human import USER_PRESETS
        from hapticsim.systems.ar10.plant import AR10_OBJECTS

        parser.add_argument("--controllers", type=csv_list(str), default=list(DEFAULT_CONTROLLERS),
                            help=f"force controller specs (default: {','.join(DEFAULT_CONTROLLERS)}; "
                                 "'fuzzy:PATH.json' loads saved parameters)")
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
                                 "like Figs. 11-13 of the paper")
        parser.set_defaults(seeds=3)

    def build(self, args: argparse.Namespace):
        from hapticsim.controllers import make_force_controller
        from hapticsim.systems.ar10.task import FINGER_REFERENCE_MODES, Ar10TaskParams
        from hapticsim.human import user_preset
        from hapticsim.systems.ar10.plant import AR10_OBJECTS

        for spec in args.controllers:
            make_force_controller(spec, 0.02)  # fails early, naming the valid specs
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
        cases = [{"object": o, "user": u, "finger_reference": f, "targets": tuple(args.targets),
                  "duration": args.duration}
                 for o in args.objects for u in args.users for f in args.finger_reference]
        return make_trials("ar10", args.controllers, cases, range(args.seeds)), run_ar10_trial

    def summarize(self, records: list[dict], args: argparse.Namespace) -> str:
        return summarize_ar10(records)

    def figures(self, args: argparse.Namespace) -> list[str]:
        """With --figure: one representative trial per controller, re-run with signals."""
        if not args.figure:
            return []
        from concurrent.futures import ProcessPoolExecutor

        from hapticsim.bench.figures import plot_tracking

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
    return "\n".join(parts)


BENCH = Ar10Bench()
