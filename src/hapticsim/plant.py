"""The one seam between tasks and what they control: the generic `Plant` protocol.

A plant is a MuJoCo simulation, a hardware device or a replayed recording. Each system
defines its own frozen frame type (what one synchronous read of its sensors holds) and
command type (what its actuators are sent); a plant of that system, whatever its backend,
reads the same frame and takes the same command, so controllers and tasks never know
which plant they run on (docs/ARCHITECTURE.md).

What only a simulator knows (true contact forces, object pose, true joint angles) is not
in the frame: a simulating plant offers it through its `truth` attribute, a per-system
`SimTruth` object, and every other plant sets `truth = None`. Metrics computed from truth
are named as such and left out, not faked, when a plant has none.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, TypeVar, runtime_checkable

import numpy as np

FrameT = TypeVar("FrameT", covariant=True)
CommandT = TypeVar("CommandT")


def readonly_float_array(array: np.ndarray) -> np.ndarray:
    """A read-only float64 copy (a plain float64 ndarray is copied without conversion)."""
    if type(array) is np.ndarray and array.dtype == np.float64:
        array = array.copy()
    else:
        array = np.array(array, dtype=np.float64, copy=True)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class PlantStatus:
    """Health of a plant since its last reset.

    Attributes:
        faults: names of active faults (empty when healthy), e.g. "physics_diverged",
            "sensor_timeout", "end_of_recording".
        warnings: simulator warnings (MuJoCo's instability and contact-overflow counters)
            or driver warnings since reset.
        overruns: control periods that took longer than `control_dt_s` (real-time plants).
    """

    faults: tuple[str, ...] = field(default=())
    warnings: int = 0
    overruns: int = 0

    @property
    def healthy(self) -> bool:
        return not self.faults


@runtime_checkable
class SimTruth(Protocol):
    """Marker for what only a simulator knows; each system's plant defines the readings.

    A `Plant` whose `truth` is not None promises a system-specific object here (e.g. the
    AR10's `Ar10Truth`); tasks and metrics must work with `truth is None`.
    """


@runtime_checkable
class Plant(Protocol[FrameT, CommandT]):
    """What every task needs from the thing it controls, for one system's frame and command.

    Attributes:
        control_dt_s: the control period [s]: one `step` advances this much plant time.
        truth: a `SimTruth` of the system when the plant simulates, else None.
    """

    control_dt_s: float
    truth: object | None

    def reset(self, seed: int | None = None) -> FrameT:
        """Go to the safe starting state and return the first frame."""

    def apply(self, command: CommandT) -> CommandT:
        """Set the command held until the next `step`; return what was actually sent
        (after clamping to the actuators' ranges): that is what gets logged."""

    def step(self) -> FrameT:
        """Advance one control period and return the frame read at its end."""

    def status(self) -> PlantStatus:
        """Faults and warnings since the last reset."""

    def close(self) -> None:
        """Release resources; a hardware plant goes to its safe state."""
