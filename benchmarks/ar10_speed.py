"""Speed of the AR10 testbed, as ratios measured in one run (the machine is shared).

Reports: raw mj_step rate of each scene, measured from the held grasp the env steps
(3 soft contacts + noslip, restored with mj_setState), not from the open hand; env step
time / (substeps x raw step time) (goal < 1.5); the cost of each part of one control
period; and a 30 s trial's real-time factor with the person and sEMG included (goal
>= 50x on one core), over the round alone and over all simulated time (grasp phase +
settle + round; the wall time then includes the person's calibration).

Run: python benchmarks/ar10_speed.py [--objects sphere] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
from timing import best_of

STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def raw_step_rate(plant, state: np.ndarray, steps: int, repeats: int) -> float:
    """mj_step/s from `state` (restored before every repeat), ctrl as held there."""
    m, d = plant.model, plant.data

    def run():
        mujoco.mj_setState(m, d, state, STATE)
        for _ in range(steps):
            mujoco.mj_step(m, d)
    rate = steps / best_of(repeats, run)
    mujoco.mj_setState(m, d, state, STATE)
    return rate


def contacts_in(plant) -> int:
    return int(plant.data.ncon)


def timed_trial(obj: str) -> dict[str, float]:
    """`run_ar10_trial`'s loop (fuzzy, typical user, 30 s round), timed per phase."""
    from hapticsim.systems.ar10.task import Ar10TaskParams, Ar10TripodTask

    t0 = time.perf_counter()
    params = Ar10TaskParams(targets_n=(0.8, 1.0, 1.2), round_duration_s=30.0, finger_reference="thumb")
    task = Ar10TripodTask(obj, user="typical", controller="fuzzy", params=params)
    t1 = time.perf_counter()
    task.reset(0)
    t2 = time.perf_counter()
    sim_before_round = task.plant.time_s
    for _ in range(params.round_steps):
        task.step()
        task.plant.truth.true_force_magnitude_n()
        if task.dropped():
            break
    t3 = time.perf_counter()
    return {"build_s": t1 - t0, "reset_s": t2 - t1, "round_s": t3 - t2,
            "sim_pre_s": sim_before_round, "sim_round_s": task.plant.time_s - sim_before_round}


def main() -> None:
    from hapticsim.systems.ar10.env import Ar10TripodEnv
    from hapticsim.systems.ar10.frames import HandCommand
    from hapticsim.systems.ar10.task import Ar10TripodTask

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="sphere,cube,cylinder")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    print(f"mujoco {mujoco.__version__}; best of {args.repeats} repeats\n")
    rows, trials = [], []
    for obj in args.objects.split(","):
        env = Ar10TripodEnv(object=obj, role="force_controller", round_duration_s=30.0)
        env.reset(seed=0)
        plant = env.task.plant
        state = np.empty(mujoco.mj_stateSize(plant.model, STATE))
        mujoco.mj_getState(plant.model, plant.data, state, STATE)
        ncon = contacts_in(plant)
        rate = raw_step_rate(plant, state, 5000, args.repeats)
        action = np.full(3, -0.8, dtype=np.float32)
        n = 500

        def env_steps():  # continues from the held grasp (the person's clock cannot go back)
            for _ in range(n):
                env.task.round_step = 0  # keep stepping inside the round
                env.step(action)
        env_step_s = best_of(args.repeats, env_steps) / n
        ideal_s = plant.substeps / rate
        rows.append(f"| {obj} | {plant.model.opt.timestep * 1e3:g} ms x {plant.substeps} | {ncon} | "
                    f"{rate:,.0f} | {env_step_s * 1e6:.0f} | {ideal_s * 1e6:.0f} | "
                    f"{env_step_s / ideal_s:.2f} |")
        env.close()
        runs = [timed_trial(obj) for _ in range(args.repeats)]
        best_round = min(runs, key=lambda r: r["round_s"])
        best_all = min(runs, key=lambda r: r["reset_s"] + r["round_s"])
        sim_all = best_all["sim_pre_s"] + best_all["sim_round_s"]
        wall_all = best_all["reset_s"] + best_all["round_s"]
        trials.append(f"| {obj} | {best_round['round_s']:.2f} | "
                      f"{best_round['sim_round_s'] / best_round['round_s']:.0f}x | "
                      f"{best_all['sim_pre_s']:.2f} | {best_all['reset_s']:.2f} | "
                      f"{sim_all:.2f} | {wall_all:.2f} | {sim_all / wall_all:.0f}x | "
                      f"{min(r['build_s'] for r in runs):.2f} |")

    print("Env step from the held grasp (the raw rate is measured from that same state).\n")
    print("| object | physics dt x substeps | contacts | raw mj_step/s | env step [us] | "
          "substeps x raw step [us] | overhead ratio |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print("\n30 s trial (fuzzy, typical user, seed 0); real-time factor = simulated / wall time.\n")
    print("| object | round wall [s] | RTF round | grasp + settle sim [s] | reset wall [s] "
          "(calibration, grasp, settle) | all sim [s] | all wall [s] | RTF all | build [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    print("\n".join(trials))

    task = Ar10TripodTask("sphere", controller="fuzzy")
    task.reset(0)
    frame = task.last.frame
    plant = task.plant
    command = HandCommand(plant.data.ctrl.copy())

    def clamp_ufuncs(ref):
        np.maximum(ref, plant.ctrl_low, out=plant.data.ctrl)
        np.minimum(plant.data.ctrl, plant.ctrl_high, out=plant.data.ctrl)

    def clamp_np_clip(ref):
        np.clip(ref, plant.ctrl_low, plant.ctrl_high, out=plant.data.ctrl)
    state = np.empty(mujoco.mj_stateSize(plant.model, STATE))
    mujoco.mj_getState(plant.model, plant.data, state, STATE)
    raw = raw_step_rate(plant, state, 3000, args.repeats)

    def substeps():
        for _ in range(plant.substeps):
            mujoco.mj_step(plant.model, plant.data)
    # (part, restore the held physics state before each repeat?)
    parts = {
        f"{plant.substeps} x mj_step (raw)": (substeps, True),
        "person.step (20 sEMG samples + pipeline)": (lambda: task.person.step(1.0, 0.9, frame.time_s), False),
        "fuzzy controller (3 fingers)": (lambda: task.controller(np.full(3, 1.0), frame.force_magnitude_n), False),
        "synergy hand law": (lambda: task.hand_law.step(0.2, np.full(3, 0.1)), False),
        "plant.apply (clamp into ctrl, HandCommand returned)": (lambda: plant.apply(command), False),
        "  of which np.maximum + np.minimum, out=ctrl": (lambda: clamp_ufuncs(command.joint_ref_rad), False),
        "  np.clip(out=ctrl) instead, for comparison": (lambda: clamp_np_clip(command.joint_ref_rad), False),
        f"plant.step ({plant.substeps} substeps + sensor model)": (plant.step, True),
        "whole task.step": (task.step, False),
    }
    print(f"\nParts of one 20 ms control period (sphere, held grasp; raw mj_step {raw:,.0f}/s).\n")
    print("| part of one 20 ms control period | time [us] |\n|---|---|")
    for name, (fn, restore) in parts.items():
        n = 300
        if not restore:  # task.step continues the trial from where the plant stands
            mujoco.mj_setState(plant.model, plant.data, state, STATE)

        def run():
            if restore:
                mujoco.mj_setState(plant.model, plant.data, state, STATE)
            for _ in range(n):
                fn()
        seconds = best_of(args.repeats, run) / n
        print(f"| {name} | {seconds * 1e6:.1f} |")


if __name__ == "__main__":
    main()
