"""The AR10's frame and command types: what its plants read and what they are sent.

Sim (`Ar10MujocoPlant`), hardware and replay plants of the AR10 all return these frozen
types, so controllers, the simulated person and the task never know which plant they
run on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hapticsim.plant import readonly_float_array

#: Fingers that carry a force sensor in the AR10 tripod, in this order everywhere.
TRIPOD_FINGERS: tuple[str, ...] = ("thumb", "index", "middle")

#: Joint order of the hand (joint_pos_rad of every frame, joint_ref_rad of every command).
AR10_JOINTS: tuple[str, ...] = (
    "thumb_rot", "thumb_flex", "index_mcp", "index_pip", "middle_mcp",
    "middle_pip", "ring_mcp", "ring_pip", "pinky_mcp", "pinky_pip",
)


@dataclass(frozen=True)
class SensorFrame:
    """One synchronous read of a hand's sensors.

    Attributes:
        time_s: plant time of the read, seconds since reset.
        fingertip_force_n: (3, 3) tared fingertip forces [N], rows thumb/index/middle,
            columns the sensor's x, y, z axes.
        joint_pos_rad: (n_J,) measured joint positions [rad].
        faults: names of active faults (empty when healthy).
    """

    time_s: float
    fingertip_force_n: np.ndarray
    joint_pos_rad: np.ndarray
    faults: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "fingertip_force_n", readonly_float_array(self.fingertip_force_n))
        object.__setattr__(self, "joint_pos_rad", readonly_float_array(self.joint_pos_rad))
        if self.fingertip_force_n.shape != (len(TRIPOD_FINGERS), 3):
            raise ValueError(
                f"fingertip_force_n must have shape (3, 3), got {self.fingertip_force_n.shape}"
            )

    @property
    def force_magnitude_n(self) -> np.ndarray:
        """|f_i| of Eq. 1 of the AR10 paper for thumb, index, middle [N] (read-only).

        Computed on first use and kept: a frame is read several times per control period.
        """
        magnitude = self.__dict__.get("_force_magnitude_n")
        if magnitude is None:
            f = self.fingertip_force_n
            magnitude = np.sqrt(np.sum(f * f, axis=1))
            magnitude.setflags(write=False)
            object.__setattr__(self, "_force_magnitude_n", magnitude)
        return magnitude


@dataclass(frozen=True)
class HandCommand:
    """Joint position references for the hand's servos [rad], shape (n_J,)."""

    joint_ref_rad: np.ndarray

    def __post_init__(self) -> None:
        ref = readonly_float_array(self.joint_ref_rad)
        object.__setattr__(self, "joint_ref_rad", ref)
        # math.isfinite over the few entries is several times cheaper than np.isfinite.
        if not all(map(math.isfinite, ref.ravel().tolist())):
            raise ValueError("joint_ref_rad contains NaN or inf")
