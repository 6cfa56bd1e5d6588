"""Ar10MujocoPlant behind the generic seam: Plant/Ar10Plant conformance, clamping, status, truth."""

import mujoco
import numpy as np
import pytest

from hapticsim.plant import Plant, PlantStatus
from hapticsim.systems.ar10.frames import HandCommand, SensorFrame
from hapticsim.systems.ar10.plant import Ar10MujocoPlant, Ar10Plant, Ar10SimTruth


@pytest.fixture(scope="module")
def plant():
    plant = Ar10MujocoPlant("cube")
    yield plant
    plant.close()


def test_conforms_to_the_generic_and_the_ar10_protocol(plant):
    assert isinstance(plant, Plant) and isinstance(plant, Ar10Plant)
    assert isinstance(plant.truth, Ar10SimTruth)
    # sim-only readings live on the truth, not on the plant's public surface
    for name in ("object_drop_m", "true_force_magnitude_n", "warnings", "lower_support"):
        assert not hasattr(plant, name), name
    assert isinstance(plant.reset(seed=1), SensorFrame) and isinstance(plant.step(), SensorFrame)


def test_apply_returns_the_command_clamped_to_ctrlrange_exactly_as_np_clip(plant):
    plant.reset(seed=0)
    rng = np.random.default_rng(5)
    span = plant.ctrl_high - plant.ctrl_low
    for _ in range(50):
        ref = rng.uniform(plant.ctrl_low - span, plant.ctrl_high + span)
        applied = plant.apply(HandCommand(ref))
        expected = np.clip(ref, plant.ctrl_low, plant.ctrl_high)
        assert isinstance(applied, HandCommand)
        assert np.array_equal(applied.joint_ref_rad, expected)
        assert np.array_equal(plant.data.ctrl, expected)
    inside = (plant.ctrl_low + plant.ctrl_high) / 2
    assert np.array_equal(plant.apply(HandCommand(inside)).joint_ref_rad, inside)


def test_status_reports_mujoco_warnings_since_reset(plant):
    plant.reset(seed=0)
    for _ in range(10):
        plant.step()
    assert plant.status() == PlantStatus(faults=(), warnings=0)
    plant.data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)].number = 2
    assert plant.status().warnings == 2 and plant.status().healthy
    plant.reset(seed=0)
    assert plant.status().warnings == 0


def test_truth_measures_the_drop_from_support_release(plant):
    plant.reset(seed=0)
    truth = plant.truth
    assert truth.object_drop_m() == 0.0  # no reference before the support is released
    plant.release_object_support()
    z0 = truth.object_pose()[0][2]
    plant.data.xpos[plant._object_body, 2] = z0 - 0.03  # as if it had fallen (xpos is recomputed by a step)
    assert truth.object_drop_m() == pytest.approx(0.03)
    snap = truth.snapshot()
    assert snap.object_drop_m == pytest.approx(0.03) and snap.contact_force_n.shape == (3, 3)
    assert np.array_equal(truth.true_force_magnitude_n(), np.linalg.norm(truth.contact_force_n(), axis=1))
    plant.reset(seed=0)
    assert truth.object_drop_m() == 0.0
