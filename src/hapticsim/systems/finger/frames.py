"""The finger's frame and command types: what its plants read and what they are sent.

The MuJoCo plant (`FingerMujocoPlant`), a hardware plant of the real finger and a replay
of a recorded run all return these frozen types, so the exploration controller and the
task never know which plant they run on. Sim-only truth (contact point and force, stage
pose, true joint angles) is not here: see `FingerSimTruth`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.plant import readonly_float_array

__all__ = ["FingerFrame", "FingerCommand", "FingerStart", "KEYFRAMES"]

#: Named starting poses of the finger scenes (`assets/finger2dof_mjcf`).
KEYFRAMES: tuple[str, ...] = ("hover", "touch")


def _shaped(name: str, array: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    array = readonly_float_array(array)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    return array


@dataclass(frozen=True)
class FingerFrame:
    """One control period's sensor reading (what the real finger's software would see).

    Attributes:
        time_s: plant time at the end of the period [s].
        force_n: (3,) environment's force on the tip, sensor frame [N] (ICS convention,
            Eq. 1 of the exploration paper).
        torque_n_m: (3,) its torque about the F/T origin, sensor frame [N m].
        joint_pos_rad: (2,) (theta_1, theta_2) of Eq. 2-6 (encoders) [rad].
        joint_vel_rad_s: (2,) joint velocities [rad/s].
        faults: names of active faults (empty when healthy).
    """

    time_s: float
    force_n: np.ndarray
    torque_n_m: np.ndarray
    joint_pos_rad: np.ndarray
    joint_vel_rad_s: np.ndarray
    faults: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "force_n", _shaped("force_n", self.force_n, (3,)))
        object.__setattr__(self, "torque_n_m", _shaped("torque_n_m", self.torque_n_m, (3,)))
        object.__setattr__(self, "joint_pos_rad", _shaped("joint_pos_rad", self.joint_pos_rad, (2,)))
        object.__setattr__(self, "joint_vel_rad_s", _shaped("joint_vel_rad_s", self.joint_vel_rad_s, (2,)))


@dataclass(frozen=True)
class FingerCommand:
    """Joint position references (theta_1, theta_2) for the finger's servos [rad], shape (2,)."""

    joint_ref_rad: np.ndarray

    def __post_init__(self) -> None:
        ref = _shaped("joint_ref_rad", self.joint_ref_rad, (2,))
        object.__setattr__(self, "joint_ref_rad", ref)
        if not all(map(math.isfinite, ref.tolist())):
            raise ValueError("joint_ref_rad contains NaN or inf")


@dataclass(frozen=True)
class FingerStart:
    """Where the next `reset` starts: a keyframe and the stage's x offset.

    Attributes:
        keyframe: one of KEYFRAMES ("hover" over the object, or "touch").
        stage_x_offset_m: the object's stage shifted along x at reset [m] (which area of
            the object the finger meets; Sec. 4.1 of the exploration paper starts each
            exploration at a random contact position).
    """

    keyframe: str = "hover"
    stage_x_offset_m: float = 0.0

    def __post_init__(self) -> None:
        if self.keyframe not in KEYFRAMES:
            raise ConfigError(f"unknown keyframe {self.keyframe!r}; valid: {', '.join(KEYFRAMES)}")
        x = self.stage_x_offset_m
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not (math.isfinite(x) and abs(x) <= 0.05):
            raise ConfigError(f"stage_x_offset_m must be within -0.05..0.05 m, got {x!r}")
