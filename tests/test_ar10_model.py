"""The AR10 MJCF (assets/ar10_mjcf) as a product: layout, names, robustness, tripod physics.

Fast checks (a few seconds); the long figures live in benchmarks/ar10_model_checks.py.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

try:
    import hapticsim

    ASSETS = Path(hapticsim.__file__).parent / "assets" / "ar10_mjcf"
except ImportError:  # running from a checkout without an install
    ASSETS = Path(__file__).resolve().parents[1] / "src" / "hapticsim" / "assets" / "ar10_mjcf"

SCENES = sorted(ASSETS.glob("scene*.xml"))
JOINTS = ("thumb_rot", "thumb_flex", "index_mcp", "index_pip", "middle_mcp", "middle_pip",
          "ring_mcp", "ring_pip", "pinky_mcp", "pinky_pip")
TIPS = ("thumb", "index", "middle")
CONTROL_DT_S = 0.02


def _load(scene: Path) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(scene))
    return model, mujoco.MjData(model)


def _reset(model: mujoco.MjModel, data: mujoco.MjData, key: str = "tripod_open") -> None:
    mujoco.mj_resetDataKeyframe(model, data, model.key(key).id)
    mujoco.mj_forward(model, data)


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}


def _adr(model: mujoco.MjModel, sensor: str) -> np.ndarray:
    s = model.sensor(sensor)
    return np.arange(s.adr[0], s.adr[0] + s.dim[0])


def _compensated_force(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Tip force sensors with each dome's weight removed in the sensor frame: (3, 3)."""
    out = np.empty((3, 3))
    for k, tip in enumerate(TIPS):
        site = model.site(f"{tip}_tip_site").id
        weight = model.body_subtreemass[model.site_bodyid[site]] * model.opt.gravity
        out[k] = data.sensordata[_adr(model, f"{tip}_tip_force")] + data.site_xmat[site].reshape(3, 3).T @ weight
    return out


def _contact_force(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    return np.array([data.sensordata[_adr(model, f"{tip}_tip_contact")] for tip in TIPS])


def _tripod_direction(model: mujoco.MjModel) -> np.ndarray:
    """Closure direction from the keyframes: tripod_open -> tripod_contact, unit per finger."""
    step = model.key("tripod_contact").ctrl - model.key("tripod_open").ctrl
    for k in range(3):
        step[2 * k:2 * k + 2] /= np.linalg.norm(step[2 * k:2 * k + 2])
    return step


# -- layout and names ---------------------------------------------------------------------

def test_folder_layout():
    names = {p.name for p in ASSETS.iterdir()}
    assert {"ar10.xml", "README.md", "LICENSE", "CHANGELOG.md"} <= names
    assert {p.name for p in SCENES} == {"scene_cube.xml", "scene_cylinder.xml", "scene_sphere.xml"}


def test_hand_alone_compiles_without_scene_elements():
    model = mujoco.MjModel.from_xml_path(str(ASSETS / "ar10.xml"))
    assert model.nq == model.nu == 10
    assert model.nkey == 0 and model.nmocap == 0
    assert model.body("palm").parentid == 0 and model.jnt_bodyid.min() > 1  # palm welded to world


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_scene_names_order_and_ranges(scene):
    model, _ = _load(scene)
    assert model.opt.timestep == pytest.approx(0.004)  # 5 steps per 20 ms control period
    assert [model.joint(i).name for i in range(10)] == list(JOINTS)
    assert [model.actuator(i).name for i in range(10)] == [f"{j}_act" for j in JOINTS]
    for i, joint in enumerate(JOINTS):
        assert model.actuator_trnid[i, 0] == model.joint(joint).id
        np.testing.assert_array_equal(model.actuator_ctrlrange[i], model.jnt_range[model.joint(joint).id])
        assert model.sensor(f"{joint}_pos").type == mujoco.mjtSensor.mjSENS_JOINTPOS
    for tip in TIPS:
        assert model.sensor(f"{tip}_tip_force").dim[0] == 3
        assert model.sensor(f"{tip}_tip_contact").dim[0] == 3
        site = model.site(f"{tip}_tip_site").id
        assert model.body_jntnum[model.site_bodyid[site]] == 0  # rigidly on the distal link
    assert model.joint("object_free").type == mujoco.mjtJoint.mjJNT_FREE
    assert model.geom("object_geom").bodyid == model.body("object").id
    assert model.body_mocapid[model.body("support").id] >= 0
    # qpos0 is the open hand, inside every joint range
    q0 = model.qpos0[:10]
    assert np.all(q0 >= model.jnt_range[:10, 0]) and np.all(q0 <= model.jnt_range[:10, 1])


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_keyframes_open_and_contact(scene):
    model, data = _load(scene)
    dome_ids = [model.geom(f"{tip}_dome").id for tip in TIPS]
    obj = model.geom("object_geom").id
    fromto = np.zeros(6)
    for key, low, high in (("tripod_open", 0.005, 0.02), ("tripod_contact", -0.0005, 0.0005)):
        _reset(model, data, key)
        np.testing.assert_allclose(data.ctrl, data.qpos[:10])
        gaps = [mujoco.mj_geomDistance(model, data, g, obj, 0.1, fromto) for g in dome_ids]
        assert all(low <= gap <= high for gap in gaps), (key, gaps)


# -- robustness ---------------------------------------------------------------------------

@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_quasi_random_controls_no_warnings(scene):
    model, data = _load(scene)
    _reset(model, data)
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T
    for step in range(3000):
        if step % 10 == 0:
            data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert not _warnings(data), _warnings(data)


def test_dmcontrol_mjcf_parses_every_scene():
    mjcf = pytest.importorskip("dm_control.mjcf")
    for scene in SCENES:
        assert mjcf.from_path(str(scene)).find("body", "object") is not None


# -- tripod physics -----------------------------------------------------------------------

def _close(model, data, direction, until_n=None, closure=None, rate=0.1):
    """Ramp the closure s along `direction` one 50 Hz control period at a time."""
    q_open = model.key("tripod_open").ctrl
    substeps = int(round(CONTROL_DT_S / model.opt.timestep))
    s, log = 0.0, []
    while s < 0.5:
        if closure is not None and s >= closure:
            break
        s = s + rate * CONTROL_DT_S if closure is None else min(closure, s + rate * CONTROL_DT_S)
        data.ctrl[:] = q_open + s * direction
        for _ in range(substeps):
            mujoco.mj_step(model, data)
        f = np.linalg.norm(_compensated_force(model, data)[0])
        log.append((s, f))
        if until_n is not None and f >= until_n:
            break
    return s, np.array(log)


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_scripted_press_force_increases_monotonically(scene):
    model, data = _load(scene)
    _reset(model, data)
    tare = data.sensordata[_adr(model, "thumb_tip_force")].copy()
    _, log = _close(model, data, _tripod_direction(model), until_n=1.5, rate=0.05)
    force = log[:, 1]  # |thumb force|, dome weight compensated
    touch = np.argmax(force > 0.01)
    assert 0 < touch < len(force) - 10 and force[-1] >= 1.5
    assert np.all(np.diff(force[touch:]) > 0), "thumb force must rise with every closure step"
    tared = np.linalg.norm(data.sensordata[_adr(model, "thumb_tip_force")] - tare)
    assert tared == pytest.approx(force[-1], abs=0.015)  # static tare: the dome weight turned


def test_sphere_held_after_support_lowered():
    model, data = _load(ASSETS / "scene_sphere.xml")
    _reset(model, data)
    tare = np.array([data.sensordata[_adr(model, f"{tip}_tip_force")] for tip in TIPS])
    _close(model, data, _tripod_direction(model), until_n=1.0)
    substeps = int(round(CONTROL_DT_S / model.opt.timestep))
    mocap = model.body_mocapid[model.body("support").id]
    home = data.mocap_pos[mocap].copy()
    obj = model.body("object").id
    for k in range(25):  # lower the pedestal 5 cm in 0.5 s
        data.mocap_pos[mocap] = home - [0.0, 0.0, 0.05 * (k + 1) / 25]
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    z0 = data.xpos[obj, 2]
    forces, agree, agree_tare = [], [], []
    for _ in range(int(3.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        comp = np.linalg.norm(_compensated_force(model, data), axis=1)
        contact = np.linalg.norm(_contact_force(model, data), axis=1)
        raw = np.array([data.sensordata[_adr(model, f"{tip}_tip_force")] for tip in TIPS])
        forces.append(comp[0])
        agree.append(np.abs(comp - contact).max())
        agree_tare.append(np.abs(np.linalg.norm(raw - tare, axis=1) - contact).max())
    forces = np.array(forces)
    assert z0 - data.xpos[obj, 2] < 0.001, "object slipped"
    assert data.sensordata[_adr(model, "thumb_tip_contact")].any(), "object dropped"
    assert 0.8 < forces.mean() < 1.3
    assert forces.std() < 0.003, "the solver must not be the force noise"
    assert max(agree) < 1e-6  # weight-compensated sensor == contact ground truth
    assert max(agree_tare) < 0.012  # static tare: off by the dome weight turning with the finger
    assert not _warnings(data)
