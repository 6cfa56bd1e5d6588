"""`hapticsim run` and `hapticsim calibrate` for the AR10 testbed."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("system", choices=["ar10"], help="testbed to run")
    parser.add_argument("--controller", default="fuzzy", help="force controller spec (default: fuzzy)")
    parser.add_argument("--object", default="sphere", help="cube | cylinder | sphere (default: sphere)")
    parser.add_argument("--user", default="typical", help="simulated user preset (default: typical)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=30.0, help="round duration [s]")
    parser.add_argument("--targets", default="0.8,1.0,1.2", help="force levels [N], comma-separated")
    parser.add_argument("--finger-reference", default="thumb", help="thumb | share | literal")
    parser.add_argument("--rerun", default=None, metavar="FILE.rrd", help="save a Rerun recording")
    parser.add_argument("--rerun-spawn", action="store_true", help="stream to a Rerun viewer")
    parser.add_argument("--figure", default=None, metavar="FILE.png",
                        help="save force tracking and sigma_input (like Figs. 11-13)")


def run_command(args: argparse.Namespace) -> int:
    """Run one simulated trial and print its metrics."""
    from hapticsim.bench.ar10 import SIGNAL_LABELS, run_ar10_trial
    from hapticsim.bench.figures import plot_tracking
    from hapticsim.bench.runner import make_trials
    from hapticsim.errors import ConfigError
    from hapticsim.recording import Recorder

    try:
        targets = tuple(float(t) for t in args.targets.split(","))
    except ValueError:
        raise ConfigError(f"--targets must be comma-separated numbers in N, got {args.targets!r}") from None
    case = {"object": args.object, "user": args.user, "finger_reference": args.finger_reference,
            "targets": targets, "duration": args.duration}
    trial = make_trials("ar10", [args.controller], [case], [args.seed])[0]
    result = run_ar10_trial(trial, want_signals=True)
    print(json.dumps({"trial": trial.key, **result.metrics}, indent=2))
    recorder = Recorder(args.rerun, spawn=args.rerun_spawn)
    recorder.send_signals(f"ar10/{args.controller}", result.time_s, result.signals, SIGNAL_LABELS)
    recorder.close()
    if args.figure:
        path = plot_tracking([{"title": f"{args.controller}, {args.object}, {args.user}, seed {args.seed}",
                               "time_s": result.time_s, "force_ref_n": result.signals["force_ref_n"],
                               "thumb_n": result.signals["force_n"][:, 0],
                               "sigma_input": result.signals["sigma_input"]}], args.figure)
        print(f"figure: {path}")
    return 0


def add_calibrate_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("what", choices=["myocontrol"], help="what to calibrate")
    parser.add_argument("--user", default="typical", help="simulated user preset (default: typical)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, metavar="FILE.json", help="save the calibration")


def calibrate_command(args: argparse.Namespace) -> int:
    """Phase 1 of Sec. V-A: two open/close cycles, NMF (Eq. 2), c_scale and c_offset (Eq. 4)."""
    import numpy as np

    from hapticsim.human import SimulatedPerson, user_preset

    person = SimulatedPerson(user_preset(args.user), np.random.default_rng(args.seed))
    calibration = person.calibrate()
    data = calibration.to_dict()
    print(json.dumps(data, indent=2, default=float))
    if args.out:
        Path(args.out).write_text(json.dumps(data, indent=2, default=float))
        print(f"calibration: {args.out}")
    return 0
