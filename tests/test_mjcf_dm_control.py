"""Our MJCF parses with dm_control's strict schema and compiles to the same model as mujoco's."""

import mujoco
import numpy as np
import pytest

from hapticsim.assets import asset_path

mjcf = pytest.importorskip("dm_control.mjcf")


@pytest.mark.parametrize("name", ["cube", "cylinder", "sphere"])
def test_scene_parses_with_dm_control_and_matches_mujoco(name):
    path = asset_path("ar10_mjcf", f"scene_{name}.xml")
    root = mjcf.from_path(str(path))
    physics = mjcf.Physics.from_mjcf_model(root)
    direct = mujoco.MjModel.from_xml_path(str(path))
    assert (physics.model.nq, physics.model.nu, physics.model.nsensor) == (direct.nq, direct.nu, direct.nsensor)
    for j in range(direct.njnt):  # dm_control may order bodies differently: compare by name
        name = direct.joint(j).name
        np.testing.assert_allclose(physics.model.joint(name).range, direct.joint(j).range)
    names = {s.name for s in root.find_all("sensor")}
    for finger in ("thumb", "index", "middle"):
        assert {f"{finger}_tip_force", f"{finger}_tip_contact"} <= names
