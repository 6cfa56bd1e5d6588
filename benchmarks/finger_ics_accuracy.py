"""ICS (Eq. 1 of the exploration paper) against MuJoCo's true contact point, over real explorations.

Drives `hapticsim/FingerExplore-v0` with the paper's Mamdani force law (`FuzzyForceLaw`,
Sec. 3.4) and a fixed step S_v (0.35 / 0.45 / 0.55 mm, Sec. 4.1), several episodes per
object (random initial contact position), and every period in contact compares the
contact point that ICS finds with `systems/finger/truth.py`'s reference: the tip-side witness
point on the undeformed tip surface, in the tip frame {E} [mm]. ICS runs on:

  * contact wrench: the wrench of MuJoCo's contacts themselves (an ideal massless sensor);
  * noise-free F/T: `plant.truth.true_wrench()` (the F/T site: also sees the 5 g tip's inertia);
  * sensor model: the Nano17-like frame the env sees (filter, noise, quantisation).

Why ICS is not exactly on the witness point (see `systems/finger/truth.py`): MuJoCo applies
each contact force at `contact.pos`, the middle of the penetration (|dist|/2 inside the
tip), so the line of action enters the surface (|dist|/2) |f_t| / |f_n| from the witness
point, against the friction force ("friction shift" column: its prediction). Against
`contact.pos` itself ICS is about |dist|/2 off ("vs mid" column). Several contacts (rough
plate ridges, spring coils) give one resultant, compared with their force-weighted mean.

Samples: periods where the env is in contact and MuJoCo's normal force is >= 0.2 N (the
bottom of the paper's controlled range); "quasi-static" is the share of them where the
tip's inertial force is under 2 % of the normal force. Each sensor keeps its own warm
start, reset when contact is lost.

Run: python benchmarks/finger_ics_accuracy.py [--objects smooth_plate,bulb] [--episodes 3]
     [--steps 1000] [--target 0.5] [--quick]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.controllers.exploration import FuzzyForceLaw
from hapticsim.sensing.ics import IntrinsicContactSensor
from hapticsim.systems.finger.plant import FINGER_OBJECTS
from hapticsim.systems.finger.truth import TipContactProbe, ft_site_in_tip_frame

MIN_FORCE_N = 0.2
QUASI_STATIC = 0.02
STEPS_MM = (0.35, 0.45, 0.55)


def step_action(env: gym.Env, step_mm: float) -> float:
    """The action entry giving S_v = step_mm: the env's affine `action_to_physical`, inverted."""
    lo = env.unwrapped.action_to_physical(np.array([0.0, -1.0]))[1]
    hi = env.unwrapped.action_to_physical(np.array([0.0, 1.0]))[1]
    return -1.0 + 2.0 * (step_mm - lo) / (hi - lo)


def explore(obj: str, episodes: int, steps: int, target_n: float) -> dict[str, np.ndarray]:
    env = gym.make("hapticsim/FingerExplore-v0", object=obj, target_force=target_n, max_steps=steps)
    u = env.unwrapped
    plant = u.plant
    m, d = plant.truth.model, plant.truth.data
    probe = TipContactProbe(m)
    tip_body = m.body("finger_tip").id
    tip_mass = float(m.body_mass[tip_body])
    acc = np.zeros(6)
    rows: dict[str, list] = {k: [] for k in (
        "ideal", "true", "noisy", "vs_mid", "shift", "pen", "count", "quasi", "fn", "valid")}
    for episode in range(episodes):
        _, info = env.reset(seed=episode)
        site_mm, _ = ft_site_in_tip_frame(m, d)
        law = FuzzyForceLaw()
        sensors = [IntrinsicContactSensor() for _ in range(3)]
        a_step = step_action(env, STEPS_MM[episode % len(STEPS_MM)])
        for _ in range(steps):
            k = law(info["normal_force_n"], target_n)
            _, _, terminated, truncated, info = env.step(np.array([k, a_step], dtype=np.float32))
            t = probe.read(d)
            if not info["in_contact"] or t is None or t.normal_force_n < MIN_FORCE_N:
                for s in sensors:
                    s.reset()
            else:
                frame = u.frame
                wrenches = (t.wrench_about(site_mm), plant.truth.true_wrench(), (frame.force_n, frame.torque_n_m))
                try:
                    points = [s.estimate(*w).point_tip_mm for s, w in zip(sensors, wrenches)]
                except (ValueError, AttributeError):  # no valid root / below min force
                    rows["valid"].append(False)
                    for s in sensors:
                        s.reset()
                    continue
                rows["valid"].append(True)
                ref = t.point_surface_mm
                for key, p in zip(("ideal", "true", "noisy"), points):
                    rows[key].append(float(np.linalg.norm(p - ref)))
                rows["vs_mid"].append(float(np.linalg.norm(points[0] - t.point_mid_mm)))
                f_t = t.force_tip_n - (t.force_tip_n @ t.normal_tip) * t.normal_tip
                rows["shift"].append(0.5 * t.penetration_mm * float(np.linalg.norm(f_t)) / t.normal_force_n)
                rows["pen"].append(t.penetration_mm)
                rows["count"].append(t.count)
                rows["fn"].append(t.normal_force_n)
                mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, tip_body, acc, 1)
                a = acc[3:] + d.xmat[tip_body].reshape(3, 3).T @ m.opt.gravity
                rows["quasi"].append(tip_mass * float(np.linalg.norm(a)) < QUASI_STATIC * t.normal_force_n)
            if terminated or truncated:
                break
    env.close()
    return {k: np.asarray(v) for k, v in rows.items()}


def stats(x: np.ndarray) -> str:
    if x.size == 0:
        return "   -      -      -  "
    return f"{x.mean():5.3f} {np.percentile(x, 95):5.3f} {x.max():6.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default=",".join(FINGER_OBJECTS))
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--target", type=float, default=0.5)
    parser.add_argument("--quick", action="store_true", help="smooth plate, bulb, rough plate; 1 x 400 steps")
    args = parser.parse_args()
    objects = args.objects.split(",")
    if args.quick:
        objects, args.episodes, args.steps = ["smooth_plate", "bulb", "rough_plate"], 1, 400
    print(f"FingerExplore-v0, fuzzy force law, F_d = {args.target} N, S_v cycling {STEPS_MM} mm, "
          f"{args.episodes} episode(s) x {args.steps} steps per object; samples with F_N >= "
          f"{MIN_FORCE_N} N.\nError = |ICS point - MuJoCo's tip-surface contact point| in {{E}} [mm], "
          "as mean / p95 / max.\n")
    print("| object | samples | contact wrench | noise-free F/T | sensor model | friction shift (pred.) "
          "| ICS vs mid-penetration | penetration [mm] | multi-contact | quasi-static | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    pooled: dict[str, list] = {"true": [], "noisy": []}
    for obj in objects:
        start = time.perf_counter()
        r = explore(obj, args.episodes, args.steps, args.target)
        wall = time.perf_counter() - start
        n = int(r["valid"].sum())
        failed = int((~r["valid"]).sum()) if r["valid"].size else 0
        note = f" ({failed} no root)" if failed else ""
        if n == 0:
            print(f"| {obj} | 0{note} | - | - | - | - | - | - | - | - | {wall:.1f} |")
            continue
        pooled["true"].append(r["true"])
        pooled["noisy"].append(r["noisy"])
        print(f"| {obj} | {n}{note} | {stats(r['ideal'])} | {stats(r['true'])} | {stats(r['noisy'])} | "
              f"{r['shift'].mean():5.3f} | {r['vs_mid'].mean():5.3f} | {r['pen'].mean():4.2f} | "
              f"{np.mean(r['count'] > 1):4.0%} | {np.mean(r['quasi']):4.0%} | {wall:.1f} |")
    if pooled["true"]:
        t, z = np.concatenate(pooled["true"]), np.concatenate(pooled["noisy"])
        print(f"\nAll objects: noise-free F/T mean {t.mean():.3f} mm, max {t.max():.3f} mm; "
              f"sensor model mean {z.mean():.3f} mm, max {z.max():.3f} mm ({t.size} samples).")


if __name__ == "__main__":
    main()
