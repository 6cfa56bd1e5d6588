"""The RML glove on a user's hand (assets/rml_glove) as a plant: MuJoCo physics behind the
`Plant[GloveFrame, GloveCommand]` seam (`hapticsim.plant`, `systems/glove/frames.py`).

Hardware of Sec. III-B of the grasp-prediction paper: one series elastic actuator (SEA) per
digit drives the coupled MCP/PIP/DIP chain (Eq. 21 coupling, built into the MJCF), and a
potentiometer (Bourns 3382) reads each MCP. The potentiometer model here: the true MCP angle
is sampled at 20 Hz and held between samples, with U(-6.3, 6.3) deg noise added to each
sample (the paper's stated accuracy). Motor positions and SEA deflections (encoders) are
read noise-free. Sensors are read from `sensordata` by indices computed once at load time.

The hand inside the glove is a `HandTorqueSource` given at construction (``hand=``, e.g. a
`hapticsim.human.wearer.SimulatedWearer`; it may be replaced between episodes through the
`hand` attribute): its joint torques enter through `qfrc_applied` on the five MCP dofs,
recomputed every physics substep (1 kHz). ``hand=None`` is a passive hand. True MCP angles
and speeds are `truth` (`MujocoGloveTruth`), not in the frame.

``sea_connected=False`` is the recording set-up of the glove experiment (Sec. III-B: "the SEA
is disconnected from the linkage mechanism so that the wearer of the glove can freely move and
the only restraint on their motion is the kinematic coupling" of Eq. 21): the five
``<digit>_sea_link`` equalities are switched off, so the motors and springs no longer act on
the fingers while the four-bar couplings and the potentiometers stay.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from hapticsim.assets import asset_path
from hapticsim.errors import ConfigError
from hapticsim.mujoco_io import sensor_slice, substeps_per_period
from hapticsim.plant import PlantStatus
from hapticsim.systems.glove.frames import GLOVE_DIGITS, GloveCommand, GloveFrame, HandTorqueSource

__all__ = ["GLOVE_DIGITS", "POT_NOISE_DEG", "POT_RATE_HZ", "SEA_STIFFNESS_NM_PER_RAD", "GloveCommand",
           "GloveFrame", "GloveMujocoPlant", "HandTorqueSource", "MujocoGloveTruth", "TorqueSource"]

#: SEA spring stiffness of the MJCF [N m/rad] (README of assets/rml_glove).
SEA_STIFFNESS_NM_PER_RAD = 1.5
POT_RATE_HZ = 20.0
POT_NOISE_DEG = 6.3
#: Former name of `HandTorqueSource` (deprecated; kept importable).
TorqueSource = HandTorqueSource


def _sensor_index(model: mujoco.MjModel, name: str) -> int:
    return sensor_slice(model, name).start


class MujocoGloveTruth:
    """`GloveTruth` of a `GloveMujocoPlant`: reads the live MuJoCo state (copies)."""

    def __init__(self, data: mujoco.MjData, mcp_sensor_idx: np.ndarray, mcp_dof: np.ndarray, palm_body: int) -> None:
        self._data = data
        self._mcp_idx = mcp_sensor_idx
        self._mcp_dof = mcp_dof
        self._palm = palm_body

    def mcp_rad(self) -> np.ndarray:
        return self._data.sensordata[self._mcp_idx].copy()

    def mcp_vel_rad_s(self) -> np.ndarray:
        return self._data.qvel[self._mcp_dof].copy()

    def palm_pos_m(self) -> np.ndarray:
        """World position of the palm body [m] (the render camera's look-at point)."""
        return self._data.xpos[self._palm].copy()


class GloveMujocoPlant:
    """MuJoCo hand + RML glove (`assets/rml_glove/scene.xml`), a `Plant[GloveFrame, GloveCommand]`.

    Args:
        control_dt_s: control period; a whole multiple of the 1 ms timestep.
        pot_rate_hz, pot_noise_deg: potentiometer sampling rate and uniform noise half-width.
        sea_connected: False disconnects the SEAs from the fingers (see the module docstring).
        hand: the `HandTorqueSource` moving the fingers (None: a passive hand).
    """

    def __init__(self, control_dt_s: float = 0.05, pot_rate_hz: float = POT_RATE_HZ,
                 pot_noise_deg: float = POT_NOISE_DEG, sea_connected: bool = True,
                 hand: HandTorqueSource | None = None) -> None:
        self.model = mujoco.MjModel.from_xml_path(str(asset_path("rml_glove", "scene.xml")))
        m = self.model
        self.sea_connected = bool(sea_connected)
        if not self.sea_connected:  # eq_active0 is what every reset restores
            m.eq_active0[[m.equality(f"{d}_sea_link").id for d in GLOVE_DIGITS]] = 0
        self.data = mujoco.MjData(m)
        substeps = substeps_per_period(m, control_dt_s)
        if not (pot_rate_hz > 0 and pot_noise_deg >= 0):
            raise ConfigError("pot_rate_hz must be > 0 and pot_noise_deg >= 0")
        if hand is not None and not isinstance(hand, HandTorqueSource):
            raise ConfigError(f"hand must have torque(time_s, mcp_rad, mcp_vel_rad_s), got {type(hand).__name__}")
        self.hand = hand
        self.substeps = substeps
        self.control_dt_s = float(control_dt_s)
        self.pot_period_s = 1.0 / float(pot_rate_hz)
        self.pot_noise_rad = math.radians(pot_noise_deg)
        self._mcp_idx = np.array([_sensor_index(m, f"{d}_mcp_pos") for d in GLOVE_DIGITS])
        self._motor_idx = np.array([_sensor_index(m, f"{d}_motor_pos") for d in GLOVE_DIGITS])
        self._sea_idx = np.array([_sensor_index(m, f"{d}_sea_pos") for d in GLOVE_DIGITS])
        jids = [m.joint(f"{d}_mcp").id for d in GLOVE_DIGITS]
        self._mcp_qpos = m.jnt_qposadr[jids].copy()
        self._mcp_dof = m.jnt_dofadr[jids].copy()
        self.mcp_low = m.jnt_range[jids, 0].copy()
        self.mcp_high = m.jnt_range[jids, 1].copy()
        self.ctrl_low = m.actuator_ctrlrange[:, 0].copy()
        self.ctrl_high = m.actuator_ctrlrange[:, 1].copy()
        self._key_open = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "open")
        palm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "palm")
        self.truth = MujocoGloveTruth(self.data, self._mcp_idx, self._mcp_dof, palm)
        self._faults: tuple[str, ...] = ()
        self.reset(seed=0)

    # -- Plant protocol ----------------------------------------------------------------
    def reset(self, seed: int | None = None) -> GloveFrame:
        """Keyframe `open` (motors at 0, hand straight), potentiometer sampled at t = 0."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key_open)
        mujoco.mj_forward(self.model, self.data)
        self._rng = np.random.default_rng(seed)
        self._faults = ()
        self._pot_value = np.zeros(len(GLOVE_DIGITS))
        self._pot_time = 0.0
        self._next_pot = 0.0
        self._sample_pot()
        return self._frame()

    def apply(self, command: GloveCommand) -> GloveCommand:
        """Hold ``command`` (clipped to the motors' ctrlrange) until the next `step`; returns
        the clipped command, the one actually sent."""
        np.clip(command.motor_ref_rad, self.ctrl_low, self.ctrl_high, out=self.data.ctrl)
        return GloveCommand(self.data.ctrl)

    def step(self) -> GloveFrame:
        """Advance one control period (the hand's torques recomputed every substep)."""
        m, d, hand = self.model, self.data, self.hand
        qpos, qvel, qfrc = d.qpos, d.qvel, d.qfrc_applied
        for _ in range(self.substeps):
            if hand is not None:
                qfrc[self._mcp_dof] = hand.torque(float(d.time), qpos[self._mcp_qpos], qvel[self._mcp_dof])
            mujoco.mj_step(m, d)
            if d.time >= self._next_pot - 1e-9:
                self._sample_pot()
        if not np.all(np.isfinite(qpos)):
            self._faults = ("physics_diverged",)
            raise FloatingPointError("physics diverged (NaN in qpos)")
        return self._frame()

    def status(self) -> PlantStatus:
        """Faults since reset and MuJoCo's warning counters."""
        return PlantStatus(faults=self._faults, warnings=self.warnings())

    def close(self) -> None:
        """Nothing to release (the MuJoCo model and data are garbage-collected)."""

    # -- simulator readouts ------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def warnings(self) -> int:
        return int(sum(w.number for w in self.data.warning))

    # -- internals ---------------------------------------------------------------------
    def _sample_pot(self) -> None:
        noise = self._rng.uniform(-self.pot_noise_rad, self.pot_noise_rad, len(GLOVE_DIGITS))
        self._pot_value = self.data.sensordata[self._mcp_idx] + noise
        self._pot_time = float(self.data.time)
        self._next_pot = self._pot_time + self.pot_period_s

    def _frame(self) -> GloveFrame:
        s = self.data.sensordata
        sea = s[self._sea_idx]
        return GloveFrame(time_s=float(self.data.time), mcp_rad=self._pot_value, motor_rad=s[self._motor_idx],
                          sea_rad=sea, sea_torque_nm=-SEA_STIFFNESS_NM_PER_RAD * sea,
                          pot_sample_time_s=self._pot_time, faults=self._faults)
