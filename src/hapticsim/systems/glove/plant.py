"""The RML glove on a user's hand (assets/rml_glove) as a plant: MuJoCo physics behind a
`GloveFrame` seam.

Hardware of Sec. III-B of the grasp-prediction paper: one series elastic actuator (SEA) per
digit drives the coupled MCP/PIP/DIP chain (Eq. 21 coupling, built into the MJCF), and a
potentiometer (Bourns 3382) reads each MCP. The potentiometer model here: the true MCP angle
is sampled at 20 Hz and held between samples, with U(-6.3, 6.3) deg noise added to each
sample (the paper's stated accuracy). Motor positions and SEA deflections (encoders) are
read noise-free. Sensors are read from `sensordata` by indices computed once at load time.

Joint torques of a simulated wearer (`hapticsim.human.wearer`) enter through `qfrc_applied`
on the five MCP dofs, recomputed every physics substep (1 kHz).

``sea_connected=False`` is the recording set-up of the glove experiment (Sec. III-B: "the SEA
is disconnected from the linkage mechanism so that the wearer of the glove can freely move and
the only restraint on their motion is the kinematic coupling" of Eq. 21): the five
``<digit>_sea_link`` equalities are switched off, so the motors and springs no longer act on
the fingers while the four-bar couplings and the potentiometers stay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np

from hapticsim.assets import asset_path
from hapticsim.mujoco_io import sensor_slice
from hapticsim.errors import ConfigError

#: Digit order of every per-digit array (actuator order of the MJCF).
GLOVE_DIGITS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
#: SEA spring stiffness of the MJCF [N m/rad] (README of assets/rml_glove).
SEA_STIFFNESS_NM_PER_RAD = 1.5
POT_RATE_HZ = 20.0
POT_NOISE_DEG = 6.3


class TorqueSource(Protocol):
    """Anything that returns joint torques [N m] for the five MCP joints."""

    def torque(self, time_s: float, mcp_rad: np.ndarray, mcp_vel_rad_s: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class GloveFrame:
    """One control period's sensor readings (per digit, `GLOVE_DIGITS` order)."""

    time_s: float
    mcp_rad: np.ndarray  # potentiometer: 20 Hz sample-and-hold + U(-6.3, 6.3) deg
    motor_rad: np.ndarray  # motor encoder
    sea_rad: np.ndarray  # spring deflection, mcp - motor
    sea_torque_nm: np.ndarray  # spring torque on the finger, -k * sea
    pot_sample_time_s: float  # when the held potentiometer sample was taken

    def __post_init__(self) -> None:
        for name in ("mcp_rad", "motor_rad", "sea_rad", "sea_torque_nm"):
            array = np.array(getattr(self, name), dtype=np.float64, copy=True)
            array.setflags(write=False)
            object.__setattr__(self, name, array)



def _sensor_index(model: mujoco.MjModel, name: str) -> int:
    return sensor_slice(model, name).start


class GloveMujocoPlant:
    """MuJoCo hand + RML glove (`assets/rml_glove/scene.xml`).

    Args:
        control_dt_s: control period; a whole multiple of the 1 ms timestep.
        pot_rate_hz, pot_noise_deg: potentiometer sampling rate and uniform noise half-width.
        sea_connected: False disconnects the SEAs from the fingers (see the module docstring).
    """

    def __init__(self, control_dt_s: float = 0.05, pot_rate_hz: float = POT_RATE_HZ,
                 pot_noise_deg: float = POT_NOISE_DEG, sea_connected: bool = True) -> None:
        self.model = mujoco.MjModel.from_xml_path(str(asset_path("rml_glove", "scene.xml")))
        m = self.model
        self.sea_connected = bool(sea_connected)
        if not self.sea_connected:  # eq_active0 is what every reset restores
            m.eq_active0[[m.equality(f"{d}_sea_link").id for d in GLOVE_DIGITS]] = 0
        self.data = mujoco.MjData(m)
        substeps = control_dt_s / m.opt.timestep
        if abs(substeps - round(substeps)) > 1e-9 or round(substeps) < 1:
            raise ConfigError(f"control_dt_s={control_dt_s} is not a whole multiple of the "
                              f"model timestep {m.opt.timestep}")
        if not (pot_rate_hz > 0 and pot_noise_deg >= 0):
            raise ConfigError("pot_rate_hz must be > 0 and pot_noise_deg >= 0")
        self.substeps = int(round(substeps))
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
        self._palm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "palm")
        self.reset(seed=0)

    def reset(self, seed: int | None = None) -> GloveFrame:
        """Keyframe `open` (motors at 0, hand straight), potentiometer sampled at t = 0."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key_open)
        mujoco.mj_forward(self.model, self.data)
        self._rng = np.random.default_rng(seed)
        self._pot_value = np.zeros(len(GLOVE_DIGITS))
        self._pot_time = 0.0
        self._next_pot = 0.0
        self._sample_pot()
        return self._frame()

    def step(self, motor_ref_rad: np.ndarray, wearer: TorqueSource | None = None) -> GloveFrame:
        """Hold `motor_ref_rad` (clipped to ctrlrange) for one control period."""
        m, d = self.model, self.data
        np.clip(motor_ref_rad, self.ctrl_low, self.ctrl_high, out=d.ctrl)
        qpos, qvel, qfrc = d.qpos, d.qvel, d.qfrc_applied
        for _ in range(self.substeps):
            if wearer is not None:
                qfrc[self._mcp_dof] = wearer.torque(float(d.time), qpos[self._mcp_qpos], qvel[self._mcp_dof])
            mujoco.mj_step(m, d)
            if d.time >= self._next_pot - 1e-9:
                self._sample_pot()
        if not np.all(np.isfinite(qpos)):
            raise FloatingPointError("physics diverged (NaN in qpos)")
        return self._frame()

    # -- ground truth ------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def true_mcp_rad(self) -> np.ndarray:
        return self.data.sensordata[self._mcp_idx].copy()

    def true_mcp_vel_rad_s(self) -> np.ndarray:
        return self.data.qvel[self._mcp_dof].copy()

    def warnings(self) -> int:
        return int(sum(w.number for w in self.data.warning))

    def palm_pos_m(self) -> np.ndarray:
        return self.data.xpos[self._palm].copy()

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
                          pot_sample_time_s=self._pot_time)
