"""The AR10 tripod scene as a `Plant`: MuJoCo physics behind the SensorFrame seam.

Everything above this module sees `SensorFrame`s (tared, noisy fingertip forces and
joint positions) and sends `HandCommand`s (servo position references); a hardware
plant for the real AR10 fills the same frame. What only the simulator knows (object
pose and drop, the true contact forces) is on `Ar10MujocoPlant.truth`, an
`Ar10SimTruth`. Sensors are read from `sensordata` through indices computed once at
load time (reading by name costs ~20 us a step), as slices where the sensors are
adjacent; the per-step path allocates little (see `step`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import mujoco
import numpy as np

from hapticsim.assets import asset_path
from hapticsim.mujoco_io import sensor_slice, substeps_per_period
from hapticsim.errors import ConfigError
from hapticsim.plant import Plant, PlantStatus
from hapticsim.sensing.force_sensor import ForceSensorArray, ForceSensorParams
from hapticsim.systems.ar10.frames import AR10_JOINTS, TRIPOD_FINGERS, HandCommand, SensorFrame

#: Objects of Sec. V-A of the AR10 paper, one scene file each.
AR10_OBJECTS: tuple[str, ...] = ("cube", "cylinder", "sphere")



@runtime_checkable
class Ar10Plant(Plant[SensorFrame, HandCommand], Protocol):
    """An AR10 plant (sim, hardware or replay): a `Plant` plus the protocol's support event.

    Attributes (device constants a real hand has too):
        joint_low, joint_high: joint ranges [rad], (n_J,), AR10_JOINTS order.

    `release_object_support()` is the event of Sec. V-A of the AR10 paper after "start
    grasp": the object's support is taken away so that the fingers alone hold it. The
    simulation lowers the pedestal; a replay logs it; a hardware plant prompts the operator.
    """

    joint_low: np.ndarray
    joint_high: np.ndarray

    def release_object_support(self) -> None:
        """Take the object's support away (see the class docstring)."""


@dataclass(frozen=True)
class GroundTruth:
    """A snapshot of what the simulator knows and a real rig would not."""

    contact_force_n: np.ndarray  # (3, 3) net contact force on each tip, world frame
    object_pos_m: np.ndarray  # (3,)
    object_quat: np.ndarray  # (4,) w, x, y, z
    object_drop_m: float  # how far the object sank below its pose at support removal


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """A slice selecting the same entries as a flat index array when they are consecutive."""
    flat = np.asarray(index).ravel()
    if flat.size and np.array_equal(flat, np.arange(flat[0], flat[0] + flat.size)):
        return slice(int(flat[0]), int(flat[0]) + flat.size)
    return flat




class Ar10MujocoPlant:
    """MuJoCo AR10 hand holding one object in a tripod grasp.

    Args:
        object_name: one of AR10_OBJECTS.
        control_dt_s: control period; must be a whole multiple of the model timestep.
        sensor: fingertip force sensor model (OptoForce-like by default).
        support_drop_m, support_lower_s: how far and how fast `release_object_support`
            moves the pedestal away so that only the fingers hold the object.

    Attributes: `joint_low`/`joint_high` (joint ranges), `ctrl_low`/`ctrl_high` (actuator
    ranges) [rad], `control_dt_s`, and `truth` (an `Ar10SimTruth`).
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
        substeps = substeps_per_period(m, control_dt_s)
        self.substeps = substeps
        self.control_dt_s = control_dt_s
        self.sensor_params = sensor or ForceSensorParams()

        self._force_slices = [sensor_slice(m, f"{f}_tip_force") for f in TRIPOD_FINGERS]
        self._contact_slices = [sensor_slice(m, f"{f}_tip_contact") for f in TRIPOD_FINGERS]
        self._joint_index = np.concatenate([np.arange(sensor_slice(m, f"{j}_pos").start,
                                                      sensor_slice(m, f"{j}_pos").stop)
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
        n_tips = len(TRIPOD_FINGERS)
        # Hot-path views and selectors (MjData's arrays keep their address for its life).
        self._sensordata = self.data.sensordata
        self._force_sel = _as_slice(self._force_index)  # flat (9,) in thumb/index/middle x/y/z order
        self._contact_sel = _as_slice(self._contact_index)
        self._joint_sel = _as_slice(self._joint_index)
        self._site_sel = _as_slice(np.array(self._site_ids))
        self._tip_mass_col = self._tip_mass[:, None]
        self._raw = np.zeros((self.substeps, n_tips, 3))
        self._raw_flat = self._raw.reshape(self.substeps, n_tips * 3)
        # Per-substep copy of the tip force sensors as a memoryview copy (a plain memcpy,
        # about half the cost of a numpy slice assignment) when the sensors are adjacent.
        if isinstance(self._force_sel, slice):
            self._force_src = memoryview(self._sensordata)[self._force_sel]
            self._raw_rows = [memoryview(self._raw_flat[k]) for k in range(self.substeps)]
        else:
            self._force_src = None
        # Last rows of the tip sites' rotation matrices, a live view (see `_weight_in_sites`).
        self._site_zrows = (self.data.site_xmat[self._site_sel, 6:9]
                            if isinstance(self._site_sel, slice) else None)
        #: What only the simulator knows (see `Ar10SimTruth`).
        self.truth = Ar10SimTruth(self)
        self.reset(seed=0)

    # -- Plant protocol -------------------------------------------------------------
    def reset(self, seed: int | None = None) -> SensorFrame:
        """Keyframe `tripod_open`, object on its support, sensors zeroed (tared)."""
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self._key_open)
        mujoco.mj_forward(m, d)
        self._support_home = d.mocap_pos[self._support_mocap].copy()
        self._support_t = None
        self.truth.reset()
        # Gravity is read here, once per episode.
        self._gravity = m.opt.gravity.copy()
        self._gravity_z_only = bool(self._gravity[0] == 0.0 and self._gravity[1] == 0.0)
        self._gravity_sign = self._calibrate_gravity_sign()
        self.sensors.reset(np.random.default_rng(seed))
        self.faults: tuple[str, ...] = ()
        return self._frame(np.repeat(self._compensated()[None], 1, axis=0))

    def apply(self, command: HandCommand) -> HandCommand:
        """Write the references into ctrl, clamped to the actuators' ctrlrange; return them.

        np.maximum then np.minimum with out= compute np.clip's values (no NaN can reach
        here: HandCommand rejects it) without np.clip's Python-level argument handling:
        3.5 us against np.clip's 5.3 us (benchmarks/ar10_speed.py); the whole apply,
        with the returned HandCommand, is about 1 % of a control period.
        """
        ctrl = self.data.ctrl
        np.maximum(command.joint_ref_rad, self.ctrl_low, out=ctrl)
        np.minimum(ctrl, self.ctrl_high, out=ctrl)
        return HandCommand(ctrl)

    def step(self) -> SensorFrame:
        m, d = self.model, self.data
        mj_step = mujoco.mj_step
        source = self._force_src
        if source is not None:
            for row in self._raw_rows:
                mj_step(m, d)
                row[:] = source
        else:
            raw, sensordata, force = self._raw_flat, self._sensordata, self._force_sel
            for k in range(self.substeps):
                mj_step(m, d)
                raw[k] = sensordata[force]
        # The tip's weight in the sensor frame barely turns within one control period.
        self._raw -= self._signed_gravity_in_sites()
        if self._support_t is not None:
            self._move_support()
        if not all(map(math.isfinite, d.qpos.tolist())):
            raise FloatingPointError("physics diverged (NaN in qpos)")
        return self._frame(self._raw)

    def close(self) -> None:
        pass

    def status(self) -> PlantStatus:
        """Faults and the MuJoCo warnings (instability, contact overflow...) since reset."""
        return PlantStatus(faults=self.faults, warnings=int(sum(w.number for w in self.data.warning)))

    # -- the protocol's support event -------------------------------------------------
    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def release_object_support(self) -> None:
        """Start moving the pedestal down so the fingers alone hold the object."""
        self._support_t = float(self.data.time)
        self.truth.mark_support_release()

    # -- internals ---------------------------------------------------------------------
    def _gravity_in_sites(self) -> np.ndarray:
        """Each tip's weight m g in its sensor frame, R^T g m, shape (3, 3)."""
        return self._weight_in_sites(1.0)

    def _signed_gravity_in_sites(self) -> np.ndarray:
        """`_gravity_sign * _gravity_in_sites()` (the sign folded in exactly)."""
        return self._weight_in_sites(self._gravity_sign)

    def _weight_in_sites(self, sign: float) -> np.ndarray:
        if self._gravity_z_only and self._site_zrows is not None:
            # g^T R = g_z R[2, :] exactly (the other terms are 0 * R); a negative sign
            # only flips every product, so folding it into g_z changes no bit.
            weight = self._site_zrows * (sign * float(self._gravity[2]))
        else:
            xmat = self.data.site_xmat[self._site_ids].reshape(-1, 3, 3)
            weight = np.matmul(sign * self._gravity, xmat)  # (3,) @ (k, 3, 3): g^T R_k
        weight *= self._tip_mass_col
        return weight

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
        home = self._support_home
        self.data.mocap_pos[self._support_mocap] = (home[0], home[1],
                                                    home[2] - self.support_drop_m * progress)

    def _frame(self, physics_forces: np.ndarray) -> SensorFrame:
        forces = self.sensors.sample(physics_forces)
        return SensorFrame(time_s=float(self.data.time), fingertip_force_n=forces,
                           joint_pos_rad=self._sensordata[self._joint_sel], faults=self.faults)


class Ar10SimTruth:
    """What the AR10 simulation knows and a real hand would not (the plant's `truth`).

    Readings are of the plant's current state: the true contact forces on the tips (no
    sensor model), the object's pose, and how far the object sank since the support was
    released. For metrics labelled as truth, tests and logs; tasks never need it.
    """

    def __init__(self, plant: Ar10MujocoPlant) -> None:
        self._data = plant.data
        self._sensordata = plant.data.sensordata
        self._contact_sel = plant._contact_sel
        self._contact_index = plant._contact_index
        self._object_body = plant._object_body
        self._drop_ref_z: float | None = None

    def reset(self) -> None:
        self._drop_ref_z = None

    def mark_support_release(self) -> None:
        """Take the object's height now as the reference of `object_drop_m`."""
        self._drop_ref_z = float(self._data.xpos[self._object_body, 2])

    def contact_force_n(self) -> np.ndarray:
        """(3, 3) net contact force on each tip, world frame [N] (may be a view of sensordata)."""
        sel = self._contact_sel
        if isinstance(sel, slice):
            return self._sensordata[sel].reshape(-1, 3)
        return self._sensordata[self._contact_index]

    def true_force_magnitude_n(self) -> np.ndarray:
        """|contact force| on each tip, thumb/index/middle [N]."""
        f = self.contact_force_n()
        return np.sqrt(np.add.reduce(f * f, axis=1))  # what np.linalg.norm(f, axis=1) computes

    def object_drop_m(self) -> float:
        """How far the object sank below its height at support release [m] (0 before)."""
        if self._drop_ref_z is None:
            return 0.0
        return max(0.0, self._drop_ref_z - float(self._data.xpos[self._object_body, 2]))

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The object's position [m] (3,) and quaternion (w, x, y, z) (4,), copies."""
        return (self._data.xpos[self._object_body].copy(), self._data.xquat[self._object_body].copy())

    def snapshot(self) -> GroundTruth:
        """All of the above at once."""
        pos, quat = self.object_pose()
        return GroundTruth(contact_force_n=np.array(self.contact_force_n()), object_pos_m=pos,
                           object_quat=quat, object_drop_m=self.object_drop_m())
