"""Speed of the AR10 testbed, as ratios measured in one run (the machine is shared).

Reports: raw mj_step rate of each scene; env step time / (substeps x raw step time)
(goal < 1.5); the cost of each part of one control period; and a 30 s trial's
real-time factor with the person and sEMG included (goal >= 50x on one core).

Run: python benchmarks/ar10_speed.py [--objects sphere] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np


def best_of(repeats: int, fn) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def raw_step_rate(plant, steps: int, repeats: int) -> float:
    m, d = plant.model, plant.data
    plant.reset(0)

    def run():
        for _ in range(steps):
            mujoco.mj_step(m, d)
    return steps / best_of(repeats, run)


def main() -> None:
    from hapticsim.bench.ar10 import run_ar10_trial
    from hapticsim.bench.runner import make_trials
    from hapticsim.envs.ar10_task import Ar10TripodTask
    from hapticsim.envs.ar10_tripod import Ar10TripodEnv

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="sphere,cube,cylinder")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    print(f"mujoco {mujoco.__version__}; best of {args.repeats} repeats\n")
    print("| object | raw mj_step/s | env step [us] | substeps x raw step [us] | overhead ratio | "
          "30 s trial wall [s] | real-time factor |")
    print("|---|---|---|---|---|---|---|")
    for obj in args.objects.split(","):
        env = Ar10TripodEnv(object=obj, role="force_controller", round_duration_s=30.0)
        env.reset(seed=0)
        plant = env.task.plant
        state = np.empty(mujoco.mj_stateSize(plant.model, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(plant.model, plant.data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        rate = raw_step_rate(plant, 5000, args.repeats)
        mujoco.mj_setState(plant.model, plant.data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        action = np.full(3, -0.8, dtype=np.float32)
        n = 500

        def env_steps():
            for _ in range(n):
                env.task.round_step = 0  # keep stepping inside the round
                env.step(action)
        env_step_s = best_of(args.repeats, env_steps) / n
        ideal_s = plant.substeps / rate
        trial = make_trials("ar10", ["fuzzy"], [{"object": obj, "user": "typical", "finger_reference": "thumb",
                                                 "targets": (0.8, 1.0, 1.2), "duration": 30.0}], [0])[0]
        wall = best_of(1, lambda: run_ar10_trial(trial, False))
        print(f"| {obj} | {rate:,.0f} | {env_step_s * 1e6:.0f} | {ideal_s * 1e6:.0f} | "
              f"{env_step_s / ideal_s:.2f} | {wall:.2f} | {30.0 / wall:.0f}x (whole trial incl. grasp phase, "
              f"calibration) |")
        env.close()

    task = Ar10TripodTask("sphere", controller="fuzzy")
    task.reset(0)
    frame = task.last.frame
    parts = {
        "person.step (20 sEMG samples + pipeline)": lambda: task.person.step(1.0, 0.9, frame.time_s),
        "fuzzy controller (3 fingers)": lambda: task.controller(np.full(3, 1.0), frame.force_magnitude_n),
        "synergy hand law": lambda: task.hand_law.step(0.2, np.full(3, 0.1)),
        "plant.step (10 substeps + sensor model)": task.plant.step,
        "whole task.step": task.step,
    }
    print("\n| part of one 20 ms control period | time [us] |\n|---|---|")
    for name, fn in parts.items():
        n = 300
        seconds = best_of(args.repeats, lambda: [fn() for _ in range(n)]) / n
        print(f"| {name} | {seconds * 1e6:.1f} |")


if __name__ == "__main__":
    main()
