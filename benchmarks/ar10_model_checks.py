"""Exploratory checks of the AR10 MJCF (assets/ar10_mjcf): speed, robustness, tripod holds.

Prints, per scene (cube, cylinder, sphere):
  1. raw mj_step rate from a Python loop and with mj_step(nstep=...);
  2. 1e5 steps of random controls (uniform in ctrlrange, new every 10 steps): NaN, warnings;
  3. tripod holds at 0.8 / 1.0 / 1.2 N on the thumb: the hand closes slowly from
     `tripod_open` along TRIPOD_DIRECTION, holds a constant closure, the support is lowered,
     then 10 s of hold: object drift, drop, mean and SD of |f_thumb|, force-sensor vs
     contact-sensor agreement, grasp stiffness dF/ds;
  4. the closure (ctrl vector) that gives each thumb force in the held state.

Run:  .venv/bin/python benchmarks/ar10_model_checks.py [--objects sphere cube] [--quick]
Not a test: the numbers feed assets/ar10_mjcf/README.md.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

ASSETS = Path(__file__).resolve().parents[1] / "src" / "hapticsim" / "assets" / "ar10_mjcf"
OBJECTS = ("cube", "cylinder", "sphere")
TIPS = ("thumb", "index", "middle")
CONTROL_DT_S = 0.02  # 50 Hz control loop of the paper (Sec. V-A)

#: Joint-velocity direction that closes the tripod (unit norm per finger; ring, pinky 0).
TRIPOD_DIRECTION = np.array([-0.3401, 0.9404, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])


@dataclass
class Scene:
    """A compiled scene with the indices the checks need."""

    name: str
    model: mujoco.MjModel
    data: mujoco.MjData
    force_adr: np.ndarray  # (3, 3) sensordata indices of the tip force sensors
    contact_adr: np.ndarray  # (3, 3) sensordata indices of the tip contact sensors
    site_ids: np.ndarray
    tip_mass: np.ndarray
    object_body: int
    support_mocap: int
    key_open: int

    @classmethod
    def load(cls, name: str) -> "Scene":
        m = mujoco.MjModel.from_xml_path(str(ASSETS / f"scene_{name}.xml"))

        def adr(sensor: str) -> np.ndarray:
            s = m.sensor(sensor)
            return np.arange(s.adr[0], s.adr[0] + 3)

        site_ids = np.array([m.site(f"{t}_tip_site").id for t in TIPS])
        return cls(name, m, mujoco.MjData(m),
                   np.array([adr(f"{t}_tip_force") for t in TIPS]),
                   np.array([adr(f"{t}_tip_contact") for t in TIPS]),
                   site_ids, m.body_subtreemass[m.site_bodyid[site_ids]],
                   m.body("object").id, int(m.body_mocapid[m.body("support").id]),
                   m.key("tripod_open").id)

    def reset(self) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.key_open)
        mujoco.mj_forward(self.model, self.data)

    def tip_weight_in_sites(self) -> np.ndarray:
        """Each dome's weight, m g, in its sensor frame (what the force sensor adds)."""
        xmat = self.data.site_xmat[self.site_ids].reshape(-1, 3, 3)
        return np.einsum("kji,j->ki", xmat, self.model.opt.gravity) * self.tip_mass[:, None]

    def compensated_force(self) -> np.ndarray:
        """Force sensors with the dome weight removed: minus the contact force on each dome."""
        return self.data.sensordata[self.force_adr] + self.tip_weight_in_sites()

    def contact_force(self) -> np.ndarray:
        return self.data.sensordata[self.contact_adr]


def step_rate(scene: Scene, n: int = 20000) -> tuple[float, float]:
    m, d = scene.model, scene.data
    scene.reset()
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    loop = n / (time.perf_counter() - t0)
    scene.reset()
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    batch = n / (time.perf_counter() - t0)
    return loop, batch


def random_controls(scene: Scene, n: int = 100_000, hold: int = 10, seed: int = 0) -> dict:
    m, d = scene.model, scene.data
    rng = np.random.default_rng(seed)
    scene.reset()
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    nan = False
    max_ncon = 0
    for k in range(n):
        if k % hold == 0:
            d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d)
        max_ncon = max(max_ncon, d.ncon)
        if not np.all(np.isfinite(d.qpos)):
            nan = True
            break
    warnings = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(d.warning) if w.number}
    return {"nan": nan, "warnings": warnings, "max_ncon": max_ncon}


@dataclass
class Hold:
    closure: float  # s, rad along TRIPOD_DIRECTION from tripod_open
    ctrl: np.ndarray
    f_mean: float
    f_sd: float
    f_hf_sd: float  # SD of |f| after removing a 0.5 s moving average (solver noise)
    f_drift_n_per_s: float
    index_mean: float
    middle_mean: float
    drift_mm: float  # object displacement over the 10 s hold
    sink_mm: float  # object sink from support lowering to the end
    dropped: bool
    agree_max_n: float  # max | |f_sensor| - |f_contact| | while holding, weight compensated
    agree_tare_max_n: float  # the same with a static tare taken at tripod_open


def run_hold(scene: Scene, closure: float, ramp_rate: float = 0.05, settle_s: float = 1.0,
             lower_s: float = 0.5, drop_m: float = 0.05, post_lower_s: float = 1.5,
             hold_s: float = 10.0) -> Hold:
    """Close along TRIPOD_DIRECTION to `closure`, lower the support, hold; measure."""
    m, d = scene.model, scene.data
    scene.reset()
    tare = d.sensordata[scene.force_adr].copy()
    q_open = d.ctrl.copy()
    substeps = int(round(CONTROL_DT_S / m.opt.timestep))
    support_home = d.mocap_pos[scene.support_mocap].copy()

    def control_step() -> None:
        for _ in range(substeps):
            mujoco.mj_step(m, d)

    s = 0.0
    while s < closure:  # slow ramp, one control period at a time
        s = min(closure, s + ramp_rate * CONTROL_DT_S)
        d.ctrl[:] = q_open + s * TRIPOD_DIRECTION
        control_step()
    for _ in range(int(settle_s / CONTROL_DT_S)):
        control_step()
    z_lower = d.xpos[scene.object_body, 2]
    n_lower = int(lower_s / CONTROL_DT_S)
    for k in range(n_lower):
        d.mocap_pos[scene.support_mocap] = support_home - [0, 0, drop_m * (k + 1) / n_lower]
        control_step()
    for _ in range(int(post_lower_s / CONTROL_DT_S)):
        control_step()

    p0 = d.xpos[scene.object_body].copy()
    n = int(hold_s / m.opt.timestep)
    f_thumb = np.empty(n)
    f_fingers = np.empty((n, 2))
    agree = np.empty(n)
    agree_tare = np.empty(n)
    for k in range(n):
        mujoco.mj_step(m, d)
        comp = np.linalg.norm(scene.compensated_force(), axis=1)
        contact = np.linalg.norm(scene.contact_force(), axis=1)
        tared = np.linalg.norm(d.sensordata[scene.force_adr] - tare, axis=1)
        f_thumb[k] = comp[0]
        f_fingers[k] = comp[1:]
        agree[k] = np.max(np.abs(comp - contact))
        agree_tare[k] = np.max(np.abs(tared - contact))
    p1 = d.xpos[scene.object_body]
    window = int(0.5 / m.opt.timestep)
    smooth = np.convolve(f_thumb, np.ones(window) / window, mode="valid")
    hf = f_thumb[window // 2: window // 2 + smooth.size] - smooth
    t = np.arange(n) * m.opt.timestep
    sink = z_lower - p1[2]
    return Hold(closure, q_open + closure * TRIPOD_DIRECTION, float(f_thumb.mean()),
                float(f_thumb.std()), float(hf.std()), float(np.polyfit(t, f_thumb, 1)[0]),
                float(f_fingers[:, 0].mean()), float(f_fingers[:, 1].mean()),
                float(np.linalg.norm(p1 - p0) * 1e3), float(sink * 1e3), bool(sink > 0.02),
                float(agree.max()), float(agree_tare.max()))


def closure_for_force(scene: Scene, target_n: float, s0: float, s1: float,
                      hold_s: float = 1.0, iters: int = 8) -> float:
    """Secant search for the closure whose held thumb force (support lowered) is target_n."""
    f0 = run_hold(scene, s0, hold_s=hold_s).f_mean - target_n
    f1 = run_hold(scene, s1, hold_s=hold_s).f_mean - target_n
    for _ in range(iters):
        if abs(f1) < 2e-3 or f1 == f0:
            break
        s0, s1, f0 = s1, s1 - f1 * (s1 - s0) / (f1 - f0), f1
        f1 = run_hold(scene, s1, hold_s=hold_s).f_mean - target_n
    return s1


def press_curve(scene: Scene, s_max: float, ramp_rate: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """Thumb |f| against closure during a slow press with the object on its support."""
    m, d = scene.model, scene.data
    scene.reset()
    q_open = d.ctrl.copy()
    substeps = int(round(CONTROL_DT_S / m.opt.timestep))
    s_log, f_log = [], []
    s = 0.0
    while s < s_max:
        s += ramp_rate * CONTROL_DT_S
        d.ctrl[:] = q_open + s * TRIPOD_DIRECTION
        for _ in range(substeps):
            mujoco.mj_step(m, d)
        s_log.append(s)
        f_log.append(np.linalg.norm(scene.compensated_force()[0]))
    return np.array(s_log), np.array(f_log)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", nargs="+", default=list(OBJECTS), choices=OBJECTS)
    parser.add_argument("--quick", action="store_true", help="1e4 random steps, 3 s holds")
    args = parser.parse_args()
    n_random = 10_000 if args.quick else 100_000
    hold_s = 3.0 if args.quick else 10.0
    np.set_printoptions(precision=3, suppress=True)
    print(f"mujoco {mujoco.__version__}, TRIPOD_DIRECTION = {TRIPOD_DIRECTION.tolist()}")

    for name in args.objects:
        scene = Scene.load(name)
        m = scene.model
        print(f"\n=== {name}: object mass {m.body_mass[scene.object_body] * 1e3:.1f} g, "
              f"nq {m.nq}, dt {m.opt.timestep * 1e3:g} ms")
        loop, batch = step_rate(scene)
        print(f"1. mj_step rate: {loop:,.0f} steps/s (Python loop), {batch:,.0f} steps/s (nstep)")
        r = random_controls(scene, n_random)
        print(f"2. {n_random:,} random-ctrl steps: NaN={r['nan']}, warnings={r['warnings'] or 'none'}, "
              f"max ncon={r['max_ncon']}")

        s_curve, f_curve = press_curve(scene, 0.5)
        touch = s_curve[np.argmax(f_curve > 0.02)]
        print(f"   press: first touch (thumb |f| > 0.02 N) at closure s = {touch:.3f} rad")
        print("3./4. holds (support lowered, constant closure):")
        print("   target  s[rad]  |f_T| mean   SD     HF-SD   drift/s   |f_I|   |f_M|  "
              "drift  sink  drop  agree(comp/tare)")
        holds = {}
        s_guess = touch + 0.02
        for target in (0.8, 1.0, 1.2):
            s = closure_for_force(scene, target, s_guess, s_guess + 0.01)
            h = run_hold(scene, s, hold_s=hold_s)
            holds[target] = h
            s_guess = s
            print(f"   {target:.1f} N  {s:.4f}  {h.f_mean:8.4f}  {h.f_sd:.2e} {h.f_hf_sd:.1e} "
                  f"{h.f_drift_n_per_s * 1e3:+7.3f}mN {h.index_mean:6.3f}  {h.middle_mean:6.3f}  "
                  f"{h.drift_mm:5.2f}mm {h.sink_mm:5.2f}mm {'YES' if h.dropped else 'no ':3}  "
                  f"{h.agree_max_n * 1e3:.2f} / {h.agree_tare_max_n * 1e3:.2f} mN")
        k = (holds[1.2].f_mean - holds[0.8].f_mean) / (holds[1.2].closure - holds[0.8].closure)
        print(f"   grasp stiffness dF/ds around 1 N: {k:.1f} N/rad of closure")
        for target, h in holds.items():
            print(f"   ctrl @ {target:.1f} N: {np.array2string(h.ctrl, precision=4, separator=' ')}")


if __name__ == "__main__":
    main()
