"""The planar finger MJCF (assets/finger2dof_mjcf): layout, geometry vs. Eq. 2-6, robustness, contact physics.

Fast checks (a few seconds); the long figures live in benchmarks/finger_model_checks.py.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from hapticsim.sensing.finger_kinematics import FingerGeometry, forward_kinematics
from hapticsim.sensing.ics import IntrinsicContactSensor, TipEllipsoid

try:
    from hapticsim.assets import asset_path

    ASSETS = asset_path("finger2dof_mjcf")
except ImportError:  # a checkout without an install
    ASSETS = Path(__file__).resolve().parents[1] / "src" / "hapticsim" / "assets" / "finger2dof_mjcf"

SCENES = sorted(ASSETS.glob("scene_*.xml"))
OBJECTS = ("smooth_plate", "high_friction_plate", "rough_plate", "convex_pattern", "concave_pattern",
           "bulb", "cup", "bottle", "sponge", "soft_sponge_on_plastic", "finger_like", "spring")
ACTUATORS = ("finger_j1_act", "finger_j2_act", "stage_x_act", "stage_y_act", "stage_z_act")


def _load(name: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(ASSETS / name))
    return model, mujoco.MjData(model)


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}


def _press(model, data, depth_rad: float, settle_s: float = 0.6) -> None:
    mujoco.mj_resetDataKeyframe(model, data, model.key("touch").id)
    data.ctrl[0] -= depth_rad
    mujoco.mj_step(model, data, nstep=int(round(settle_s / model.opt.timestep)))


def _contact(model, data) -> np.ndarray:
    """(found, force on the object [3], torque [3]) of the ground-truth netforce sensor, world frame."""
    a = model.sensor("finger_tip_contact").adr[0]
    return data.sensordata[a:a + 7].copy()


def _tip_wrench(model, data) -> tuple[np.ndarray, np.ndarray]:
    """Environment's wrench on the tip about the F/T origin, sensor frame (the ICS convention).

    MuJoCo's force/torque sensors read what link 2 applies to the tip; remove the tip's weight.
    """
    site = model.site("finger_tip_ft").id
    body = model.site_bodyid[site]
    rot = data.site_xmat[site].reshape(3, 3)
    weight = model.body_subtreemass[body] * model.opt.gravity
    r_com = data.xipos[body] - data.site_xpos[site]
    f_world = -rot @ data.sensor("finger_tip_force").data - weight
    m_world = -rot @ data.sensor("finger_tip_torque").data - np.cross(r_com, weight)
    return rot.T @ f_world, rot.T @ m_world


# -- layout and names ---------------------------------------------------------------------

def test_folder_layout():
    names = {p.name for p in ASSETS.iterdir()}
    assert {"finger2dof.xml", "README.md", "LICENSE", "CHANGELOG.md"} <= names
    assert {p.stem.removeprefix("scene_") for p in SCENES} == set(OBJECTS)
    readme = (ASSETS / "README.md").read_text()
    for obj in OBJECTS:  # every object documented
        assert f"`{obj}`" in readme


def test_finger_alone_matches_finger_kinematics():
    model, data = _load("finger2dof.xml")
    assert model.nq == model.nu == 2 and model.nkey == 0 and model.nmocap == 0
    geometry = FingerGeometry()
    for i, (joint, rng) in enumerate((("finger_j1", geometry.theta1_range_rad),
                                      ("finger_j2", geometry.theta2_range_rad))):
        np.testing.assert_allclose(model.jnt_range[model.joint(joint).id], rng, atol=1e-6)
        np.testing.assert_array_equal(model.actuator_ctrlrange[i], model.jnt_range[model.joint(joint).id])
    tip = TipEllipsoid()
    np.testing.assert_allclose(model.geom("finger_tip_geom").size * 1e3, tip.semi_axes_mm)
    base = model.body("finger_base").id
    site = model.site("finger_tip_ft").id
    rng = np.random.default_rng(0)
    for _ in range(20):
        theta = rng.uniform(*np.transpose([geometry.theta1_range_rad, geometry.theta2_range_rad]))
        data.qpos[:] = theta
        mujoco.mj_kinematics(model, data)
        to_base = data.xmat[base].reshape(3, 3).T
        centre = to_base @ (data.xpos[model.body("finger_tip").id] - data.xpos[base]) * 1e3
        np.testing.assert_allclose(centre[:2], forward_kinematics(theta, np.zeros(2)), atol=1e-6)
        assert abs(centre[2]) < 1e-9  # planar
        # a contact point (y_e, z_e) of {E} = sensor-frame point relative to the centre
        ye_ze = np.array([7.0, 3.0])
        p_world = data.site_xpos[site] + data.site_xmat[site].reshape(3, 3) @ (
            (np.array(tip.centre_mm) + [0.0, *ye_ze]) * 1e-3)
        p_base = to_base @ (p_world - data.xpos[base]) * 1e3
        np.testing.assert_allclose(p_base[:2], forward_kinematics(theta, ye_ze), atol=1e-6)


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_scene_names_keys_and_ranges(scene):
    model, data = _load(scene.name)
    assert [model.actuator(i).name for i in range(model.nu)] == list(ACTUATORS)
    for i in range(model.nu):
        np.testing.assert_array_equal(model.actuator_ctrlrange[i], model.jnt_range[model.actuator_trnid[i, 0]])
    for name in ("finger_tip_force", "finger_tip_torque"):
        assert model.sensor(name).dim[0] == 3
    assert model.sensor("finger_tip_contact").dim[0] == 7
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.impratio == 10
    assert model.opt.noslip_iterations == 0
    fromto = np.zeros(6)
    tip = model.geom("finger_tip_geom").id
    obj = [g for g in range(model.ngeom) if model.geom_bodyid[g] == model.body("object").id]
    for key, low, high in (("hover", 0.003, 0.006), ("touch", -2e-4, 2e-4)):
        mujoco.mj_resetDataKeyframe(model, data, model.key(key).id)
        mujoco.mj_forward(model, data)
        gap = min(mujoco.mj_geomDistance(model, data, tip, g, 0.05, fromto) for g in obj)
        assert low <= gap <= high, (key, gap)


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_quasi_random_controls_no_warnings(scene):
    model, data = _load(scene.name)
    mujoco.mj_resetDataKeyframe(model, data, model.key("hover").id)
    lo, hi = model.actuator_ctrlrange.T
    rng = np.random.default_rng(1)
    for _ in range(25):  # 25 targets x 20 steps
        data.ctrl[:] = lo + (hi - lo) * rng.random(model.nu)
        mujoco.mj_step(model, data, nstep=20)
    assert not _warnings(data)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.sensordata))


# -- contact physics ----------------------------------------------------------------------

@pytest.mark.parametrize("obj", ["smooth_plate", "sponge", "finger_like"])
def test_scripted_press_gives_monotone_force(obj):
    model, data = _load(f"scene_{obj}.xml")
    mujoco.mj_resetDataKeyframe(model, data, model.key("hover").id)
    forces = []
    for depth in np.linspace(0.0, 0.09, 10):  # from 5 mm above to deep: ramped, then held
        data.ctrl[0] = model.key("touch").ctrl[0] - depth
        mujoco.mj_step(model, data, nstep=150)
        forces.append(-_contact(model, data)[3])
    forces = np.array(forces)
    assert forces[0] < 0.06 and forces[-1] > 0.3  # first target: the touch pose (gravity sags it)
    assert np.all(np.diff(forces) >= -1e-6), forces
    assert forces.max() < 1.4  # motors limit the tip force (about 1.1-1.3 N here)


def test_ft_agrees_with_contact_sensor_and_ics():
    model, data = _load("scene_smooth_plate.xml")
    _press(model, data, 0.035)
    c = _contact(model, data)
    assert c[0] >= 1  # number of contacts
    f_s, m_s = _tip_wrench(model, data)
    rot = data.site_xmat[model.site("finger_tip_ft").id].reshape(3, 3)
    np.testing.assert_allclose(rot @ f_s, -c[1:4], atol=2e-4)  # netforce = force on the object
    assert 0.3 < -c[3] < 0.8
    est = IntrinsicContactSensor().estimate(f_s, m_s)
    con = data.contact[0]  # pos is mid-penetration; the tip's surface point is half a depth back
    tip = model.geom("finger_tip_geom").id
    assert con.geom1 == tip  # ellipsoid vs box: the tip is geom1, the normal points from it (systems/finger/truth.py)
    on_tip = con.pos - 0.5 * con.dist * con.frame[:3]
    true_point = rot.T @ (on_tip - data.site_xpos[model.site("finger_tip_ft").id]) * 1e3
    np.testing.assert_allclose(est.point_mm, true_point, atol=0.2)


def test_sliding_normal_force_smooth_on_smooth_plate():
    """Constant commanded depth, stage sliding away from the base at 20 mm/s: SD < 0.01 N."""
    model, data = _load("scene_smooth_plate.xml")
    _press(model, data, 0.0335)  # about 0.5 N static
    dt = model.opt.timestep
    fz, found = [], []
    for k in range(500):  # 1 s at 20 mm/s
        data.ctrl[2] = 0.020 * (k + 1) * dt
        mujoco.mj_step(model, data)
        c = _contact(model, data)
        found.append(c[0])
        fz.append(-c[3])
    fz = np.array(fz[150:])
    assert min(found) >= 1  # no contact loss (found = number of contacts)
    assert fz.std() < 0.01 and fz.min() > 0.2
    assert data.qpos[2] == pytest.approx(0.020, abs=1e-3)  # the guide followed the command
    assert not _warnings(data)
