"""Sliding-contact fidelity of the finger scenes: MuJoCo alone, no controller, no sensor model.

The finger is posed on the `touch` keyframe (tip just touching the top of the object at
X_O = 60 mm), joint 1 is commanded `depth` rad further down and held, the stage is left to
settle, then driven away from the finger's base (+x) at constant speed by ramping
`stage_x_act`. The normal force is the z component of the ground-truth
`finger_tip_contact` sensor (netforce, world frame). `calibrate_depth` finds the depth
giving a static target force. With `default_contacts=True` the scene gets MuJoCo's
default contact impedance (solimp 0.9 0.95 0.001 on every geom, pyramidal cone,
impratio 1), the contrast that shows why the model uses the settings of
`assets/finger2dof_mjcf/README.md` (FACTS-mujoco-contact.md).
"""

from __future__ import annotations

import mujoco
import numpy as np

from hapticsim.assets import asset_path

__all__ = ["load", "press", "static_force", "calibrate_depth", "slide"]

SETTLE_S = 0.6
SLIDE_S = 2.0
WINDOW_S = 1.5


def load(obj: str = "smooth_plate", default_contacts: bool = False) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The scene of `obj` (optionally with MuJoCo's default contact impedance) and its data."""
    model = mujoco.MjModel.from_xml_path(str(asset_path("finger2dof_mjcf", f"scene_{obj}.xml")))
    if default_contacts:
        model.geom_solimp[:] = [0.9, 0.95, 0.001, 0.5, 2.0]
        model.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
        model.opt.impratio = 1.0
    return model, mujoco.MjData(model)


def contact_adr(model: mujoco.MjModel) -> int:
    return int(model.sensor("finger_tip_contact").adr[0])


def press(model, data, depth_rad: float, settle_s: float = SETTLE_S) -> None:
    """Reset to `touch` and command joint 1 depth_rad below it; step settle_s."""
    mujoco.mj_resetDataKeyframe(model, data, model.key("touch").id)
    data.ctrl[0] -= depth_rad
    mujoco.mj_step(model, data, nstep=int(round(settle_s / model.opt.timestep)))


def static_force(model, data, depth_rad: float) -> float:
    press(model, data, depth_rad)
    a = contact_adr(model)
    return -float(data.sensordata[a + 3])  # netforce: force on the object (see README)


def calibrate_depth(model, data, target_n: float) -> float:
    """Depth [rad] of joint 1 giving target_n static normal force (secant on a few presses)."""
    lo, hi = 0.0, 0.15
    f_hi = static_force(model, data, hi)
    if f_hi < target_n:
        raise ValueError(f"cannot reach {target_n} N (max {f_hi:.3f} N)")
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        if static_force(model, data, mid) < target_n:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def slide(model, data, depth_rad: float, speed_mm_s: float, slide_s: float = SLIDE_S,
          window_s: float = WINDOW_S, trace: bool = False) -> dict:
    """Press at depth_rad, slide the stage at speed_mm_s; force statistics over the window.

    Returns mean, sd, sd_detrended, lost (fraction of steps without contact), min, max
    [N] and nan; with trace=True also "force_n" (every step of the slide).
    """
    press(model, data, depth_rad)
    a = contact_adr(model)
    dt = model.opt.timestep
    n = int(round(slide_s / dt))
    keep = int(round(window_s / dt))
    fz = np.empty(n)
    found = np.empty(n)  # number of tip-object contacts
    x0 = data.ctrl[2]
    for k in range(n):
        data.ctrl[2] = x0 + speed_mm_s * 1e-3 * (k + 1) * dt
        mujoco.mj_step(model, data)
        found[k] = data.sensordata[a]
        fz[k] = -data.sensordata[a + 3]
    w = fz[-keep:]
    t = np.arange(keep) * dt
    trend = np.polyval(np.polyfit(t, w, 1), t)
    return {"mean": float(w.mean()), "sd": float(w.std()), "sd_detrended": float((w - trend).std()),
            "lost": float(np.mean(found[-keep:] == 0)), "min": float(w.min()), "max": float(w.max()),
            "nan": bool(not np.all(np.isfinite(fz))), **({"force_n": fz} if trace else {})}


