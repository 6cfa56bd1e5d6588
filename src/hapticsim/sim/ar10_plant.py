"""The AR10 tripod scene as a `Plant`: MuJoCo physics behind the SensorFrame seam.

Everything above this module sees `SensorFrame`s (tared, noisy fingertip forces and
joint positions) and sends `HandCommand`s (servo position references); a hardware
plant for the real AR10 fills the same frame. Sensors are read from `sensordata`
through indices computed once at load time (reading by name costs ~20 us a step).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hapticsim.assets import asset_path
from hapticsim.errors import ConfigError
from hapticsim.plant import TRIPOD_FINGERS, HandCommand, SensorFrame
from hapticsim.sensing.force_sensor import ForceSensorArray, ForceSensorParams

#: Objects of Sec. V-A of the AR10 paper, one scene file each.
AR10_OBJECTS: tuple[str, ...] = ("cube", "cylinder", "sphere")

#: Joint order of the model (qpos, ctrl and joint_pos_rad of every frame).
AR10_JOINTS: tuple[str, ...] = (
    "thumb_rot", "thumb_flex", "index_mcp", "index_pip", "middle_mcp",
    "middle_pip", "ring_mcp", "ring_pip", "pinky_mcp", "pinky_pip",
)


@dataclass(frozen=True)
class GroundTruth:
    """What the simulator knows and a real rig would not: for tests, metrics and logs."""

    contact_force_n: np.ndarray  # (3, 3) net contact force on each tip, world frame
    object_pos_m: np.ndarray  # (3,)
    object_quat: np.ndarray  # (4,) w, x, y, z
    object_drop_m: float  # how far the object sank below its pose at support removal


def _sensor_slice(model: mujoco.MjModel, name: str) -> slice:
    sensor_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    if sensor_id < 0:
        names = [model.sensor(i).name for i in range(model.nsensor)]
        raise ValueError(f"sensor {name!r} not in the model; available: {names}")
    start = model.sensor_adr[sensor_id]
    return slice(start, start + model.sensor_dim[sensor_id])


class Ar10MujocoPlant:
    """MuJoCo AR10 hand holding one object in a tripod grasp.

    Args:
        object_name: one of AR10_OBJECTS.
        control_dt_s: control period; must be a whole multiple of the model timestep.
        sensor: fingertip force sensor model (OptoForce-like by default).
        support_drop_m, support_lower_s: how far and how fast `lower_support` moves the
            pedestal away so that only the fingers hold the object.
    """

    def __init__(self, object_name: str = "sphere", control_dt_s: float = 0.02,
                 sensor: ForceSensorParams | None = None, support_drop_m: float = 0.05,
                 support_lower_s: float = 0.5) -> None:
        if object_name not in AR10_OBJECTS:
            raise ConfigError(f"unknown object {object_name!r}; valid: {', '.join(AR10_OBJECTS)}")
        self.object_name = object_name
        self.model = mujoco.MjModel.from_xml_path(str(asset_path("ar10_mjcf", f"scene_{object_name}.xml")))
        self.data = mujoco.MjData(self.model)
        m = self.model
        substeps = control_dt_s / m.opt.timestep
        if abs(substeps - round(substeps)) > 1e-9 or round(substeps) < 1:
            raise ConfigError(f"control_dt_s={control_dt_s} is not a whole multiple of the "
                              f"model timestep {m.opt.timestep}")
        self.substeps = int(round(substeps))
        self.control_dt_s = control_dt_s
        self.sensor_params = sensor or ForceSensorParams()

        self._force_slices = [_sensor_slice(m, f"{f}_tip_force") for f in TRIPOD_FINGERS]
        self._contact_slices = [_sensor_slice(m, f"{f}_tip_contact") for f in TRIPOD_FINGERS]
        self._joint_index = np.concatenate([np.arange(_sensor_slice(m, f"{j}_pos").start,
                                                      _sensor_slice(m, f"{j}_pos").stop)
                                            for j in AR10_JOINTS])
        self._force_index = np.array([np.arange(s.start, s.stop) for s in self._force_slices])
        self._contact_index = np.array([np.arange(s.start, s.start + 3) for s in self._contact_slices])
        self._site_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{f}_tip_site")
                          for f in TRIPOD_FINGERS]
        self._tip_mass = np.array([m.body_subtreemass[m.site_bodyid[s]] for s in self._site_ids])
        self._key_open = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "tripod_open")
        self._object_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
        support_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "support")
        self._support_mocap = m.body_mocapid[support_body]
        self.ctrl_low, self.ctrl_high = m.actuator_ctrlrange[:, 0].copy(), m.actuator_ctrlrange[:, 1].copy()
        self.joint_low = m.jnt_range[[m.joint(j).id for j in AR10_JOINTS], 0].copy()
        self.joint_high = m.jnt_range[[m.joint(j).id for j in AR10_JOINTS], 1].copy()
        self.support_drop_m = support_drop_m
        self.support_lower_s = support_lower_s
        self.sensors = ForceSensorArray(self.sensor_params, len(TRIPOD_FINGERS), m.opt.timestep,
                                        np.random.default_rng(0))
        self._raw = np.zeros((self.substeps, len(TRIPOD_FINGERS), 3))
        self.reset(seed=0)

    # -- Plant protocol -------------------------------------------------------------
    def reset(self, seed: int | None = None) -> SensorFrame:
        """Keyframe `tripod_open`, object on its support, sensors zeroed (tared)."""
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self._key_open)
        mujoco.mj_forward(m, d)
        self._support_home = d.mocap_pos[self._support_mocap].copy()
        self._support_t = None
        self._drop_ref_z = None
        self._gravity_sign = self._calibrate_gravity_sign()
        self.sensors.reset(np.random.default_rng(seed))
        self.faults: tuple[str, ...] = ()
        return self._frame(np.repeat(self._compensated()[None], 1, axis=0))

    def apply(self, command: HandCommand) -> None:
        self.data.ctrl[:] = np.clip(command.joint_ref_rad, self.ctrl_low, self.ctrl_high)

    def step(self) -> SensorFrame:
        m, d = self.model, self.data
        for k in range(self.substeps):
            mujoco.mj_step(m, d)
            self._raw[k] = d.sensordata[self._force_index]
        # The tip's weight in the sensor frame barely turns within one control period.
        self._raw -= self._gravity_sign * self._gravity_in_sites()
        self._move_support()
        if not np.all(np.isfinite(d.qpos)):
            raise FloatingPointError("physics diverged (NaN in qpos)")
        return self._frame(self._raw)

    def close(self) -> None:
        pass

    # -- scene actions and ground truth --------------------------------------------------
    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def lower_support(self) -> None:
        """Start moving the pedestal down so the fingers alone hold the object."""
        self._support_t = float(self.data.time)
        self._drop_ref_z = float(self.data.xpos[self._object_body, 2])

    def truth(self) -> GroundTruth:
        d = self.data
        z = float(d.xpos[self._object_body, 2])
        drop = 0.0 if self._drop_ref_z is None else max(0.0, self._drop_ref_z - z)
        return GroundTruth(contact_force_n=d.sensordata[self._contact_index].copy(),
                           object_pos_m=d.xpos[self._object_body].copy(),
                           object_quat=d.xquat[self._object_body].copy(), object_drop_m=drop)

    def true_force_magnitude_n(self) -> np.ndarray:
        """|contact force| on each tip from the contact sensors (no sensor model) [N]."""
        return np.linalg.norm(self.data.sensordata[self._contact_index], axis=1)

    def warnings(self) -> int:
        """Total MuJoCo warnings raised since reset (instability, contact overflow...)."""
        return int(sum(w.number for w in self.data.warning))

    # -- internals ---------------------------------------------------------------------
    def _gravity_in_sites(self) -> np.ndarray:
        xmat = self.data.site_xmat[self._site_ids].reshape(-1, 3, 3)
        return np.einsum("kji,j->ki", xmat, self.model.opt.gravity) * self._tip_mass[:, None]

    def _calibrate_gravity_sign(self) -> float:
        """The sign with which the tip's weight appears in the force sensor (no contact at reset)."""
        reading = self.data.sensordata[self._force_index]
        weight = self._gravity_in_sites()
        dot = float(np.sum(reading * weight))
        return 1.0 if dot >= 0 else -1.0

    def _compensated(self) -> np.ndarray:
        """Force sensor readings minus the tip's weight in the sensor frame (as zeroing does)."""
        return self.data.sensordata[self._force_index] - self._gravity_sign * self._gravity_in_sites()

    def _move_support(self) -> None:
        if self._support_t is None:
            return
        progress = min(1.0, (self.data.time - self._support_t) / self.support_lower_s)
        target = self._support_home.copy()
        target[2] -= self.support_drop_m * progress
        self.data.mocap_pos[self._support_mocap] = target

    def _frame(self, physics_forces: np.ndarray) -> SensorFrame:
        forces = self.sensors.sample(physics_forces)
        return SensorFrame(time_s=float(self.data.time), fingertip_force_n=forces,
                           joint_pos_rad=self.data.sensordata[self._joint_index], faults=self.faults)
