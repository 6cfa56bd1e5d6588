"""Reference sweep of the NN force controller against its fuzzy teacher (issue 14.1).

Single-level rounds of `hapticsim bench ar10` (one F_ref for the whole round) over a
range of references, every object, the given users and seeds: per reference, how many
trials each controller held the object and its mean RMSE |f_T| over the trials that
held, and whether F_ref lies inside the NN's training envelope (the network schedules the
gains) or outside (its teacher does, after one warning).

Run: python benchmarks/nn_reference_sweep.py [--references 0.3,0.5,...] [--model FILE.npz]
     [--users typical] [--seeds 1] [--duration 10] [--jobs 2]
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from hapticsim.bench.report import format_table
from hapticsim.bench.runner import make_trials, run_trials
from hapticsim.controllers import NnForceController
from hapticsim.controllers.nn import NnEnvelopeWarning
from hapticsim.systems.ar10.bench import run_ar10_trial
from hapticsim.systems.ar10.plant import AR10_OBJECTS

DEFAULT_REFERENCES = (0.3, 0.4, 0.5, 0.65, 0.8, 1.0, 1.5, 2.5, 4.0, 6.0, 9.0, 12.0, 16.0, 25.0, 35.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--references", default=",".join(f"{r:g}" for r in DEFAULT_REFERENCES))
    parser.add_argument("--model", default=None, help="NN model file (default: the packaged one)")
    parser.add_argument("--objects", default=",".join(AR10_OBJECTS))
    parser.add_argument("--users", default="typical")
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    references = [float(r) for r in args.references.split(",")]
    nn = "nn" if args.model is None else f"nn:{args.model}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NnEnvelopeWarning)
        envelope = NnForceController(args.model).envelope_n
    cases = [{"object": o, "user": u, "finger_reference": "thumb", "targets": (r,), "duration": args.duration}
             for r in references for o in args.objects.split(",") for u in args.users.split(",")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NnEnvelopeWarning)  # the table's column says where the teacher ran
        records = run_trials(make_trials("ar10", ["fuzzy", nn], cases, range(args.seeds)), run_ar10_trial,
                             jobs=args.jobs, progress=False)
    rows = []
    for ref in references:
        cell = {c: [r for r in records if r["controller"] == c and r["case"]["targets"][0] == ref]
                for c in ("fuzzy", nn)}
        row = [f"{ref:g}", "network" if envelope[0] <= ref <= envelope[1] else "teacher"]
        for c in ("fuzzy", nn):
            held = [r for r in cell[c] if r["status"] == "ok" and not r["metrics"]["dropped"]]
            row.append(f"{len(held)}/{len(cell[c])}")
        for c in ("fuzzy", nn):
            held = [r["metrics"]["rmse_n"] for r in cell[c] if r["status"] == "ok" and not r["metrics"]["dropped"]]
            row.append(f"{np.mean(held):.4f}" if held else "-")
        rows.append(row)
    print(format_table(["F_ref [N]", "NN gains from", "fuzzy held", "nn held", "fuzzy RMSE [N]", "nn RMSE [N]"],
                       rows, title=f"NN envelope {envelope} N; {args.duration:g} s single-level rounds, "
                                   f"objects {args.objects}, users {args.users}, {args.seeds} seed(s)"))


if __name__ == "__main__":
    main()
