"""Speed of the grasp predictors for the exoskeleton glove: one update per 20 Hz sample.

Reports, for one synthetic subject with all 33 grasps modelled: the time of one
trajectory-predictor update at 20 Hz (Sec. II-C, both time scalings; the matching is
vectorised over the 33 grasps) and of one regression-predictor update (Eq. 5-9), best of N
repeats, at a history of 1 s (20 samples) and at the 10 s cap (200 samples), against the
50 ms sample period; and the offline cost of training (PCA + GP table of Eq. 10-13).
`hapticsim bench glove` prints the same measurement (`hapticsim.systems.glove.bench.update_timing`).
Timings are of this machine in this run (it may be shared).

Run: python benchmarks/glove_prediction_speed.py [--repeats 20] [--threads 1]
(--threads sets OPENBLAS_NUM_THREADS before numpy loads; the arrays are small, so BLAS
threads mostly add overhead.)
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20, help="best of N (default 20)")
    parser.add_argument("--threads", type=int, default=1, help="BLAS threads (default 1)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", str(args.threads))
        os.environ.setdefault("OMP_NUM_THREADS", str(args.threads))

    from hapticsim.systems.glove.bench import best_update_times_ms, synthetic_stream
    from hapticsim.prediction import TrajectoryParams

    rate_hz, history_cap = 20.0, 200
    start = time.perf_counter()
    models, time_s, angles = synthetic_stream(args.seed, history_cap, rate_hz)  # 10 s at 20 Hz, noisy
    train_s = time.perf_counter() - start  # data generation + training
    n = history_cap

    def per_update_best(make):
        return best_update_times_ms(make, time_s, angles, args.repeats)

    period_ms = 1e3 / rate_hz
    print(f"one synthetic subject, {len(models.table.grasps)} grasps, p = {models.pca.n_components} PCs, "
          f"table m' = {models.table.t_s.size}; best of {args.repeats}; sample period {period_ms:.0f} ms")  # fmt: skip
    print(f"data + training (PCA + {len(models.table.grasps)}x{models.pca.n_components} GPs + regression poses): "
          f"{train_s * 1e3:.1f} ms (one run)")  # fmt: skip
    rows = [
        ("trajectory, scalar rho (Eq. 16)",
         lambda: models.trajectory_predictor(TrajectoryParams(time_scaling="scalar", max_history=history_cap))),
        ("trajectory, Algorithm 1",
         lambda: models.trajectory_predictor(TrajectoryParams(time_scaling="algorithm1", max_history=history_cap))),
        ("regression (Eq. 5-9)", lambda: models.regression_predictor()),
    ]  # fmt: skip
    for label, make in rows:
        best = per_update_best(make)
        at_1s, at_cap = best[int(rate_hz) - 1], best[-1]
        print(f"  {label:32s} per update: {at_1s:6.3f} ms at 1 s history, {at_cap:6.3f} ms at {n} samples "
              f"(worst {best.max():.3f} ms; {100 * best.max() / period_ms:.1f} % of the period)")  # fmt: skip


if __name__ == "__main__":
    main()
