"""`hapticsim run ar10`: one simulated trial of the AR10 protocol, metrics as JSON."""

from __future__ import annotations

import argparse
import json

from hapticsim.bench.figures import plot_tracking
from hapticsim.bench.options import csv_list
from hapticsim.bench.runner import make_trials
from hapticsim.recording import Recorder
from hapticsim.systems.ar10.bench import SIGNAL_LABELS, run_ar10_trial


class Ar10Run:
    help = "one AR10 tripod trial (grasp phase, then the F_ref staircase)"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--controller", default="fuzzy", help="force controller spec (default: fuzzy)")
        parser.add_argument("--object", default="sphere", help="cube | cylinder | sphere (default: sphere)")
        parser.add_argument("--user", default="typical", help="simulated user preset (default: typical)")
        parser.add_argument("--seed", type=int, default=0)
        parser.add_argument("--duration", type=float, default=30.0, help="round duration [s]")
        parser.add_argument("--targets", type=csv_list(float), default=[0.8, 1.0, 1.2],
                            help="force levels [N], comma-separated (default: 0.8,1.0,1.2)")
        parser.add_argument("--finger-reference", default="thumb", help="thumb | share | literal")
        parser.add_argument("--figure", default=None, metavar="FILE.png",
                            help="save force tracking and sigma_input (like Figs. 11-13)")
        parser.add_argument("--save-stream", default=None, metavar="FILE.npz",
                            help="save the trial's stream of frames, applied commands and loop signals "
                                 "(replay it with bench ar10 --backend replay --recording FILE.npz)")

    def run(self, args: argparse.Namespace) -> int:
        case = {"object": args.object, "user": args.user, "finger_reference": args.finger_reference,
                "targets": tuple(args.targets), "duration": args.duration}
        trial = make_trials("ar10", [args.controller], [case], [args.seed])[0]
        result = run_ar10_trial(trial, want_signals=True, stream_out=args.save_stream)
        print(json.dumps({"trial": trial.key, **result.metrics}, indent=2))
        if args.save_stream:
            print(f"stream: {args.save_stream}")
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


RUN = Ar10Run()
