"""Figures for the planar finger MJCF (assets/finger2dof_mjcf): sliding-force smoothness, stiffness, speed.

    python benchmarks/finger_model_checks.py            # everything (about a minute on 2 cores)
    python benchmarks/finger_model_checks.py --quick    # 0.5 N only, 2 and 20 mm/s

Sliding test (the risk): the finger is posed on the `touch` keyframe (tip just touching the
top of the object at X_O = 60 mm), joint 1 is commanded `depth` rad further down and held
(no force controller), the stage is left to settle, then driven away from the finger's base
(+x) at constant speed by ramping `stage_x_act`. The normal force is the z component of the
ground-truth `finger_tip_contact` sensor (netforce, world frame). Depth is calibrated per
setting and target force from a static press. SD is over the last `window` seconds of a 2 s slide; "lost"
is the fraction of those steps without contact. Contrast: the same with MuJoCo's default
contact impedance (solimp 0.9 0.95 0.001 on every geom, pyramidal cone, impratio 1),
and on the soft sponge.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from hapticsim.assets import asset_path
from hapticsim.systems.finger.fidelity import calibrate_depth, load, press, slide, static_force

ASSETS = asset_path("finger2dof_mjcf")

def step_rate(obj: str, seconds: float = 1.0, depth_rad: float = 0.02) -> float:
    """Raw mj_step(m, d, nstep=...) rate [steps/s] while pressed and sliding at 10 mm/s."""
    model, data = load(obj)
    press(model, data, depth_rad, settle_s=0.2)
    n = int(round(seconds / model.opt.timestep))
    data.ctrl[2] = data.qpos[2] + 0.01 * seconds  # moving stage
    t0 = time.perf_counter()
    mujoco.mj_step(model, data, nstep=n)
    return n / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    forces = (0.5,) if args.quick else (0.2, 0.5, 0.7)
    speeds = (2.0, 20.0) if args.quick else (2.0, 5.0, 10.0, 20.0)
    print(f"mujoco {mujoco.__version__}; scenes in {ASSETS}")
    print("\n## Sliding on smooth_plate at constant commanded depth (no controller), normal force [N]")
    print("| contacts | target N | depth mrad | speed mm/s | mean | SD | SD detrended | min | max | lost % |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    cases = [("smooth_plate", False), ("smooth_plate", True), ("sponge", False)]
    for obj, default in cases:
        model, data = load(obj, default_contacts=default)
        label = ("default" if default else "ours") + ("" if obj == "smooth_plate" else f" ({obj})")
        for target in forces:
            depth = calibrate_depth(model, data, target)  # static force = target, per setting
            for v in speeds:
                r = slide(model, data, depth, v)
                print(f"| {label} | {target} | {depth * 1e3:.2f} | {v:g} | {r['mean']:.4f} | {r['sd']:.2e} | "
                      f"{r['sd_detrended']:.2e} | {r['min']:.4f} | {r['max']:.4f} | {100 * r['lost']:.1f} |")
    # max tip force at the operating posture: command joint 1 far down
    model, data = load("smooth_plate")
    fmax = static_force(model, data, 0.5)
    print(f"\nmax normal force at X_O = 60 mm (joint-1 command 0.5 rad below touch): {fmax:.3f} N")
    print("\n## Static stiffness at the touch posture (smooth_plate and soft objects)")
    print("| object | F at 20/40/60/80 mrad [N] |")
    print("|---|---|")
    for obj in ("smooth_plate", "sponge", "soft_sponge_on_plastic", "finger_like"):
        model, data = load(obj)
        fs = [static_force(model, data, d) for d in (0.02, 0.04, 0.06, 0.08)]
        print(f"| {obj} | " + " / ".join(f"{x:.3f}" for x in fs) + " |")
    print("\n## Every object: joint 1 at 40 mrad below touch, stage 2 s at 10 mm/s (open loop)")
    print("| object | mean N | SD N | min | max | lost % | warnings |")
    print("|---|---|---|---|---|---|---|")
    for p in sorted(ASSETS.glob("scene_*.xml")):
        obj = p.stem.removeprefix("scene_")
        model, data = load(obj)
        r = slide(model, data, 0.04, 10.0)
        warn = sum(int(w.number) for w in data.warning)
        print(f"| {obj} | {r['mean']:.3f} | {r['sd']:.3f} | {r['min']:.3f} | {r['max']:.3f} | "
              f"{100 * r['lost']:.1f} | {warn} |")
    print("\n## Raw mj_step rate, pressed at 20 mrad while the stage moves at 10 mm/s")
    print("| scene | ngeom | steps/s |")
    print("|---|---|---|")
    for p in sorted(ASSETS.glob("scene_*.xml")):
        obj = p.stem.removeprefix("scene_")
        m = mujoco.MjModel.from_xml_path(str(p))
        print(f"| {obj} | {m.ngeom} | {step_rate(obj, 0.5 if args.quick else 1.0):,.0f} |")


if __name__ == "__main__":
    main()
