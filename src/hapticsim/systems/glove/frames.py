"""The RML glove's seam types: what one read of its sensors holds, what its motors are sent.

The same types serve every glove plant (MuJoCo, hardware, replay): a `GloveFrame` holds only
what the real glove measures (Sec. III-B of the grasp-prediction paper: MCP potentiometers,
the SEA motor encoders and spring deflections), a `GloveCommand` the five SEA motor position
references. What only a simulator knows (true MCP angles and speeds) is the plant's `truth`
(`GloveTruth`), never the frame.

The hand inside the glove is not an argument of `step`: a plant is given a `HandTorqueSource`
at construction (in simulation the `hapticsim.human.wearer.SimulatedWearer`; a real glove's
hand is simply there), which the simulator asks for joint torques every physics substep.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from hapticsim.plant import readonly_float_array

#: Digit order of every per-digit array (actuator order of the MJCF).
GLOVE_DIGITS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
#: Distance of the SEA's connection to the proximal phalanx from the MCP axis [m] (the
#: ``<digit>_sea_link`` anchor of assets/rml_glove): interaction force = SEA torque / arm.
SEA_ARM_M = 0.015


@dataclass(frozen=True)
class GloveFrame:
    """One control period's sensor readings (per digit, `GLOVE_DIGITS` order).

    Attributes:
        time_s: plant time at the end of the period [s].
        mcp_rad: MCP potentiometers (Bourns 3382; in simulation a 20 Hz sample-and-hold
            with U(-6.3, 6.3) deg noise) [rad].
        motor_rad: SEA motor encoders [rad].
        sea_rad: SEA spring deflection, mcp - motor [rad].
        sea_torque_nm: spring torque on the finger, -k sea [N m].
        pot_sample_time_s: when the held potentiometer sample was taken [s].
        faults: active fault names (empty when healthy), as in `PlantStatus.faults`.
    """

    time_s: float
    mcp_rad: np.ndarray
    motor_rad: np.ndarray
    sea_rad: np.ndarray
    sea_torque_nm: np.ndarray
    pot_sample_time_s: float
    faults: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        for name in ("mcp_rad", "motor_rad", "sea_rad", "sea_torque_nm"):
            object.__setattr__(self, name, readonly_float_array(getattr(self, name)))
        object.__setattr__(self, "faults", tuple(self.faults))


@dataclass(frozen=True)
class GloveCommand:
    """Position references of the five SEA motors [rad], `GLOVE_DIGITS` order."""

    motor_ref_rad: np.ndarray

    def __post_init__(self) -> None:
        array = readonly_float_array(self.motor_ref_rad)
        if array.shape != (len(GLOVE_DIGITS),):
            raise ValueError(f"motor_ref_rad must hold {len(GLOVE_DIGITS)} angles, got shape {array.shape}")
        object.__setattr__(self, "motor_ref_rad", array)


@runtime_checkable
class HandTorqueSource(Protocol):
    """The hand inside the glove as a simulator sees it: joint torques [N m] on the five MCP
    joints at ``time_s`` for the hand's true MCP angles [rad] and speeds [rad/s] (`GLOVE_DIGITS`
    order). A simulating plant calls it every physics substep (1 kHz); `SimulatedWearer`
    implements it."""

    def torque(self, time_s: float, mcp_rad: np.ndarray, mcp_vel_rad_s: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class GloveTruth(Protocol):
    """What only a glove simulator knows (`Plant.truth` of a simulating glove plant)."""

    def mcp_rad(self) -> np.ndarray:
        """True MCP angles [rad] now."""

    def mcp_vel_rad_s(self) -> np.ndarray:
        """True MCP speeds [rad/s] now."""
