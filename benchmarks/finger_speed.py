"""Speed of the finger testbed (FingerExplore-v0), as ratios measured in one run (shared machine).

Reports, each the best of `--repeats`:
  * raw physics: `mj_step` per second of the finger scene from a pressed, sliding state
    taken from an exploration (restored with mj_setState before each repeat), in a
    Python loop and as one `mj_step(m, d, nstep=N)`; simulated seconds per wall second;
  * env overhead: `env.step` time / (substeps x raw step time), the raw physics of the
    same simulated period; and the parts of one period (plant step with the servo and
    F/T models, one ICS solve, Table 2 + inverse kinematics);
  * one exploration's real-time factor: a full 10 s episode (1000 periods) with the
    Mamdani force law (Sec. 3.4) and S_v = EPISODE_STEP_MM = 0.15 mm (the bottom of
    Table 6's 0.15-0.95 mm: at the paper's 0.35-0.55 mm the finger crosses the smooth
    plate's workspace and the episode ends before 10 s), simulated / wall time, over
    the episode and with the reset's approach included (the periods run are printed);
  * the LM contact solve (Eq. 1, `IntrinsicContactSensor`) per call on the wrenches of
    that exploration (noise-free and sensor-model frames, in order): warm-started
    (each call from the previous solution, as in the env) vs cold (reset before each
    call), both MINPACK front ends, with the mean residual evaluations per call.

Run: python benchmarks/finger_speed.py [--object smooth_plate] [--repeats 5] [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym
import mujoco
import numpy as np

import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.controllers.exploration import FuzzyForceLaw, next_position
from hapticsim.sensing.finger_kinematics import inverse_kinematics
from hapticsim.sensing.ics import SOLVERS, IntrinsicContactSensor
from timing import best_of

STATE = mujoco.mjtState.mjSTATE_INTEGRATION
TARGET_N = 0.5
EPISODE_STEP_MM = 0.15


def step_action(env: gym.Env, step_mm: float) -> float:
    """The action entry giving S_v = step_mm: the env's affine `action_to_physical`, inverted."""
    lo = env.unwrapped.action_to_physical(np.array([0.0, -1.0]))[1]
    hi = env.unwrapped.action_to_physical(np.array([0.0, 1.0]))[1]
    return -1.0 + 2.0 * (step_mm - lo) / (hi - lo)


def make_env(obj: str, steps: int):
    return gym.make("hapticsim/FingerExplore-v0", object=obj, target_force=TARGET_N, max_steps=steps)


def advance(env, law: FuzzyForceLaw, info: dict, n: int, a_step: float) -> dict:
    for _ in range(n):
        _, _, terminated, truncated, info = env.step(np.array([law(info["normal_force_n"], TARGET_N), a_step],
                                                                dtype=np.float32))
        if terminated or truncated:
            raise RuntimeError("episode ended while warming up")
    return info


def episode(obj: str, step_mm: float, steps: int) -> dict:
    """One timed exploration; returns timings and the in-contact wrenches, in order."""
    env = make_env(obj, steps)
    u = env.unwrapped
    t0 = time.perf_counter()
    _, info = env.reset(seed=0)
    t1 = time.perf_counter()
    sim_reset = info["time_s"]
    law, a_step = FuzzyForceLaw(), step_action(env, step_mm)
    true_w, noisy_w, n = [], [], 0
    while True:
        _, _, terminated, truncated, info = env.step(np.array([law(info["normal_force_n"], TARGET_N), a_step],
                                                                dtype=np.float32))
        n += 1
        if info["in_contact"]:
            true_w.append(tuple(v.copy() for v in u.plant.truth.true_wrench()))
            noisy_w.append((u.frame.force_n.copy(), u.frame.torque_n_m.copy()))
        if terminated or truncated:
            break
    t2 = time.perf_counter()
    env.close()
    return {"reset_wall": t1 - t0, "episode_wall": t2 - t1, "sim_reset": sim_reset,
            "sim_episode": info["time_s"] - sim_reset, "periods": n, "true": true_w, "noisy": noisy_w}


def ics_per_call_us(wrenches: list, solver: str, warm: bool, repeats: int) -> tuple[float, float]:
    """Best-of-repeats time per estimate [us] over the sequence, and mean residual evaluations."""
    sensor = IntrinsicContactSensor(solver=solver)
    nfev = []

    def run():
        sensor.reset()
        nfev.clear()
        for f, m in wrenches:
            if not warm:
                sensor.reset()
            e = sensor.estimate(f, m)
            nfev.append(0 if e is None else e.nfev)
    seconds = best_of(repeats, run)
    return seconds / len(wrenches) * 1e6, float(np.mean(nfev))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="smooth_plate")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="2 repeats, shorter timing loops")
    args = parser.parse_args()
    repeats = 2 if args.quick else args.repeats
    raw_steps, env_steps = (2000, 200) if args.quick else (10000, 500)
    obj = args.object

    # -- a pressed, sliding state from an exploration -------------------------------------
    env = make_env(obj, 100000)
    u = env.unwrapped
    plant = u.plant
    m, d = plant.truth.model, plant.truth.data
    _, info = env.reset(seed=0)
    law, a_step = FuzzyForceLaw(), step_action(env, EPISODE_STEP_MM)
    info = advance(env, law, info, 100, a_step)
    state = np.empty(mujoco.mj_stateSize(m, STATE))
    mujoco.mj_getState(m, d, state, STATE)
    ncon = int(d.ncon)

    def python_loop():
        mujoco.mj_setState(m, d, state, STATE)
        for _ in range(raw_steps):
            mujoco.mj_step(m, d)

    def nstep():
        mujoco.mj_setState(m, d, state, STATE)
        mujoco.mj_step(m, d, nstep=raw_steps)
    raw_loop = best_of(repeats, python_loop) / raw_steps
    raw_nstep = best_of(repeats, nstep) / raw_steps
    mujoco.mj_setState(m, d, state, STATE)
    h = m.opt.timestep

    # -- env.step vs the raw physics of one period ----------------------------------------
    # every repeat: the same seed, the same 100 warm-up periods, then env_steps timed periods
    def env_run():
        nonlocal info
        _, info = env.reset(seed=0)
        fresh = FuzzyForceLaw()
        info = advance(env, fresh, info, 100, a_step)
        start = time.perf_counter()
        advance(env, fresh, info, env_steps, a_step)
        return time.perf_counter() - start
    env_step = min(env_run() for _ in range(repeats)) / env_steps
    ideal = plant.substeps * raw_loop

    # -- parts of one period ---------------------------------------------------------------
    frame = u.frame
    ics = IntrinsicContactSensor()
    ics.estimate(frame.force_n, frame.torque_n_m)
    n_parts = 300

    def plant_steps():
        mujoco.mj_setState(m, d, state, STATE)
        for _ in range(n_parts):
            plant.step()

    def ics_calls():
        for _ in range(n_parts):
            ics.estimate(frame.force_n, frame.torque_n_m)

    position, contact_tip = info["contact_position_mm"], info["contact_tip_mm"]

    def table2_ik():
        for _ in range(n_parts):
            nxt = next_position(position, u.task.state.normal_angle_rad, -0.1, 0.55, TARGET_N, 0.25, EPISODE_STEP_MM)
            inverse_kinematics(nxt.position_mm, contact_tip, u.task.geometry, near_rad=frame.joint_pos_rad)

    def law_calls():
        fl = FuzzyForceLaw()
        for i in range(n_parts):
            fl(0.5 + 0.01 * (i % 7), TARGET_N)
    parts = {
        f"{plant.substeps} x mj_step (raw, Python loop)": ideal,
        f"plant.step ({plant.substeps} substeps + servo + F/T model)": best_of(repeats, plant_steps) / n_parts,
        "ICS estimate (warm, same frame)": best_of(repeats, ics_calls) / n_parts,
        "Table 2 next position + inverse kinematics": best_of(repeats, table2_ik) / n_parts,
        "fuzzy force law (agent side)": best_of(repeats, law_calls) / n_parts,
        "whole env.step": env_step,
    }
    env.close()

    # -- one exploration's real-time factor -------------------------------------------------
    runs = [episode(obj, EPISODE_STEP_MM, 1000) for _ in range(repeats)]
    best = min(runs, key=lambda r: r["episode_wall"])
    best_all = min(runs, key=lambda r: r["reset_wall"] + r["episode_wall"])

    # -- LM on the exploration's wrenches -------------------------------------------------
    lm_rows = []
    for name in ("true", "noisy"):
        wrenches = best[name]
        for solver in SOLVERS:
            warm_us, warm_nfev = ics_per_call_us(wrenches, solver, True, repeats)
            cold_us, cold_nfev = ics_per_call_us(wrenches, solver, False, repeats)
            lm_rows.append(f"| {'noise-free F/T' if name == 'true' else 'sensor model'} | {solver} | "
                           f"{len(wrenches)} | {warm_us:.1f} | {warm_nfev:.1f} | {cold_us:.1f} | "
                           f"{cold_nfev:.1f} | {cold_us / warm_us:.2f} |")

    print(f"mujoco {mujoco.__version__}; object {obj}; best of {repeats} repeats (shared machine: "
          "compare ratios within this run)\n")
    print("| raw physics | value |\n|---|---|")
    print(f"| contacts in the sliding state | {ncon} |")
    print(f"| mj_step/s, Python loop | {1 / raw_loop:,.0f} |")
    print(f"| mj_step/s, mj_step(nstep={raw_steps}) | {1 / raw_nstep:,.0f} |")
    print(f"| simulated s per wall s (Python loop, dt {h * 1e3:g} ms) | {h / raw_loop:,.0f} |")
    print(f"\nEnv step vs the raw physics of the same 10 ms ({plant.substeps} x {h * 1e3:g} ms steps).\n")
    print("| part of one 10 ms period | time [us] | / raw physics |\n|---|---|---|")
    for name, seconds in parts.items():
        print(f"| {name} | {seconds * 1e6:.1f} | {seconds / ideal:.2f} |")
    print(f"\nEnv overhead ratio env.step / ({plant.substeps} x raw mj_step) = {env_step / ideal:.2f}; "
          f"env {1 / env_step:,.0f} steps/s = {plant.control_dt_s / env_step:,.0f}x real time.\n")
    sim_all = best_all["sim_reset"] + best_all["sim_episode"]
    wall_all = best_all["reset_wall"] + best_all["episode_wall"]
    print(f"One exploration (fuzzy law, F_d {TARGET_N} N, S_v {EPISODE_STEP_MM} mm, seed 0); "
          "RTF = simulated / wall time.\n")
    print("| periods | episode sim [s] | episode wall [s] | RTF episode | reset sim [s] (approach) | "
          "reset wall [s] | RTF incl. reset |\n|---|---|---|---|---|---|---|")
    print(f"| {best['periods']} | {best['sim_episode']:.2f} | {best['episode_wall']:.3f} | "
          f"{best['sim_episode'] / best['episode_wall']:.1f}x | {best_all['sim_reset']:.2f} | "
          f"{best_all['reset_wall']:.3f} | {sim_all / wall_all:.1f}x |")
    print("\nLM contact solve (Eq. 1) on that exploration's in-contact wrenches, in order.\n")
    print("| wrenches | solver | calls | warm [us/call] | warm nfev | cold [us/call] | cold nfev | "
          "cold / warm |\n|---|---|---|---|---|---|---|---|")
    print("\n".join(lm_rows))
    if not math.isfinite(env_step):
        raise SystemExit("timing failed")


if __name__ == "__main__":
    main()
