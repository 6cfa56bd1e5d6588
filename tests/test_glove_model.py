"""The RML glove MJCF (assets/rml_glove): layout, closed-chain coupling (Eq. 21), SEA, robustness.

Fast checks (a few seconds); the long figures live in benchmarks/glove_model_checks.py.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from hapticsim.systems.glove import linkage_design as ld

try:
    import hapticsim

    ASSETS = Path(hapticsim.__file__).parent / "assets" / "rml_glove"
except ImportError:  # running from a checkout without an install
    ASSETS = Path(__file__).resolve().parents[1] / "src" / "hapticsim" / "assets" / "rml_glove"

DIGITS = ("thumb", "index", "middle", "ring", "little")
FINGERS = DIGITS[1:]
#: Sim vs synthesis (closed form) [deg]: the soft equality constraints and gravity sag.
SIM_VS_SYNTHESIS_DEG = 1.0
#: Synthesised four-bars vs the Eq. 21 lines [deg] over MCP 0..80 (see README's table).
PIP_VS_EQ21_DEG = 2.5
DIP_VS_EQ21_DEG = 5.5
#: Equality residual bound [m].
RESIDUAL_M = 0.5e-3


def _load(name: str = "scene.xml") -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(ASSETS / name))
    return model, mujoco.MjData(model)


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}


def _q(model: mujoco.MjModel, data: mujoco.MjData, joint: str) -> float:
    return float(data.qpos[model.jnt_qposadr[model.joint(joint).id]])


def _residual(data: mujoco.MjData) -> float:
    return float(np.abs(data.efc_pos[:data.ne]).max()) if data.ne else 0.0


def _sweep(model: mujoco.MjModel, data: mujoco.MjData, duration_s: float = 3.0, n: int = 10):
    """Ramp every motor slowly from 0 to its ctrlrange top; sample n poses on the way up."""
    steps = int(duration_s / model.opt.timestep)
    marks = set(np.linspace(steps // 10, steps - 1, n).astype(int))
    rows, worst = [], 0.0
    for i in range(steps):
        data.ctrl[:] = min(1.0, i / (0.9 * steps)) * model.actuator_ctrlrange[:, 1]
        mujoco.mj_step(model, data)
        worst = max(worst, _residual(data))
        if i in marks:
            rows.append({d: {j: np.degrees(_q(model, data, f"{d}_{j}"))
                             for j in (("mcp", "ip") if d == "thumb" else ("mcp", "pip", "dip"))}
                         for d in DIGITS})
    return rows, worst


# -- layout and names ---------------------------------------------------------------------

def test_folder_layout():
    names = {p.name for p in ASSETS.iterdir()}
    assert {"glove_hand.xml", "scene.xml", "README.md", "LICENSE", "CHANGELOG.md"} <= names


def test_model_file_is_generated_from_the_frozen_design():
    assert (ASSETS / "glove_hand.xml").read_text() == ld.glove_hand_xml(ld.design())


def test_compiles_alone_and_in_scene():
    hand = mujoco.MjModel.from_xml_path(str(ASSETS / "glove_hand.xml"))
    assert hand.nu == 5 and hand.nkey == 0
    # 4 fingers x (3 hand + 2 rods + motor + spring) + thumb (2 CMC + MCP + IP + rod + motor + spring)
    assert hand.nq == hand.nv == 35
    assert hand.neq == 14  # 9 rod closures + 5 SEA links, all connect
    assert set(hand.eq_type.tolist()) == {int(mujoco.mjtEq.mjEQ_CONNECT)}
    model, _ = _load()
    assert model.nkey == 2


def test_named_joints_sensors_and_actuators():
    model, _ = _load()
    for d in DIGITS:
        for role in ("mcp_pos", "motor_pos", "sea_pos"):
            assert model.sensor(f"{d}_{role}").type == mujoco.mjtSensor.mjSENS_JOINTPOS
        assert model.actuator(f"{d}_motor_act").trntype == mujoco.mjtTrn.mjTRN_JOINT
        k = model.jnt_stiffness[model.joint(f"{d}_sea").id]
        assert k == pytest.approx(ld.SEA_STIFFNESS_NM_PER_RAD)
    for f in FINGERS:
        for j in ("mcp", "pip", "dip", "rod1", "rod2"):
            model.joint(f"{f}_{j}")


# -- robustness ---------------------------------------------------------------------------

def test_random_controls_no_warnings_no_nan_small_residual():
    model, data = _load()
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    worst = 0.0
    for _ in range(60):  # 60 x 40 ms = 2.4 s
        data.ctrl[:] = rng.uniform(lo, hi)
        for _ in range(40):
            mujoco.mj_step(model, data)
            worst = max(worst, _residual(data))
    assert not _warnings(data)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert worst < RESIDUAL_M


# -- coupling (Eq. 21) --------------------------------------------------------------------

@pytest.fixture(scope="module")
def sweep():
    model, data = _load()
    return _sweep(model, data)


def test_sweep_residual_small(sweep):
    assert sweep[1] < RESIDUAL_M


def test_sim_coupling_matches_synthesis_and_eq21(sweep):
    rows, _ = sweep
    linkages = ld.design()
    for f in FINGERS:
        mcp = np.array([r[f]["mcp"] for r in rows])
        pip = np.array([r[f]["pip"] for r in rows])
        dip = np.array([r[f]["dip"] for r in rows])
        assert mcp[-1] > 75.0  # the sweep reached the top of the range
        want = linkages[f].coupled_deg(mcp)
        np.testing.assert_allclose(pip, want["pip"], atol=SIM_VS_SYNTHESIS_DEG, err_msg=f)
        np.testing.assert_allclose(dip, want["dip"], atol=SIM_VS_SYNTHESIS_DEG, err_msg=f)
        np.testing.assert_allclose(pip, mcp / ld.EQ21_MCP_PIP, atol=PIP_VS_EQ21_DEG + SIM_VS_SYNTHESIS_DEG, err_msg=f)
        np.testing.assert_allclose(dip, mcp / ld.EQ21_MCP_DIP, atol=DIP_VS_EQ21_DEG + SIM_VS_SYNTHESIS_DEG, err_msg=f)
    mcp = np.array([r["thumb"]["mcp"] for r in rows])
    ip = np.array([r["thumb"]["ip"] for r in rows])
    np.testing.assert_allclose(ip, linkages["thumb"].coupled_deg(mcp)["ip"], atol=SIM_VS_SYNTHESIS_DEG)


def test_synthesis_stays_near_eq21_over_the_range():
    for f, lk in ld.design().items():
        if f == "thumb":
            mcp = np.linspace(0, ld.DESIGN_RANGE_DEG["thumb"], 56)
            assert np.abs(lk.coupled_deg(mcp)["ip"] - mcp / ld.THUMB_MCP_IP).max() < PIP_VS_EQ21_DEG
            continue
        mcp = np.linspace(0, ld.DESIGN_RANGE_DEG["finger"], 81)
        q = lk.coupled_deg(mcp)
        assert np.abs(q["pip"] - mcp / ld.EQ21_MCP_PIP).max() < PIP_VS_EQ21_DEG, f
        assert np.abs(q["dip"] - mcp / ld.EQ21_MCP_DIP).max() < DIP_VS_EQ21_DEG, f
        _, mu = lk.bars["pip"].output_deg(mcp)
        assert np.all((mu > 29.0) & (mu < 151.0)), f  # transmission angle


# -- series elastic actuator --------------------------------------------------------------

def _settle(model, data, seconds):
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)


def test_spring_deflection_zero_at_rest():
    model, data = _load()
    model.opt.gravity[:] = 0.0
    _settle(model, data, 0.3)
    for d in DIGITS:
        assert abs(data.sensordata[model.sensor(f"{d}_sea_pos").adr[0]]) < 1e-6
    model, data = _load()  # with gravity: the finger's weight only, far under the pot noise
    _settle(model, data, 0.5)
    for d in DIGITS:
        assert abs(np.degrees(data.sensordata[model.sensor(f"{d}_sea_pos").adr[0]])) < 1.0


def test_spring_deflection_grows_with_blocked_finger():
    model, data = _load()
    block = 0.35  # rad: the index MCP stops here (an object in the way)
    joint = model.joint("index_mcp").id
    model.jnt_range[joint] = (-0.785, block)
    model.jnt_solref[joint] = (0.002, 1.0)  # a hard stop, unlike the soft anatomical limit
    k = ld.SEA_STIFFNESS_NM_PER_RAD
    deflections = []
    for cmd in (0.2, 0.42, 0.50, 0.58):
        data.ctrl[model.actuator("index_motor_act").id] = cmd
        _settle(model, data, 0.6)
        motor = data.sensordata[model.sensor("index_motor_pos").adr[0]]
        mcp = data.sensordata[model.sensor("index_mcp_pos").adr[0]]
        sea = data.sensordata[model.sensor("index_sea_pos").adr[0]]
        assert sea == pytest.approx(mcp - motor, abs=2e-3)  # both-sides readings agree
        deflections.append(-sea)
        if cmd > block:
            assert mcp == pytest.approx(block, abs=0.01)
            # spring torque carries the motor torque at steady state
            assert k * -sea == pytest.approx(data.actuator_force[model.actuator("index_motor_act").id], rel=0.05)
    assert abs(deflections[0]) < np.radians(1.0)  # free finger: its weight only
    assert np.all(np.diff(deflections) > 0.02)
