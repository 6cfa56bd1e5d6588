"""The protocol every grasp-force controller follows.

A force controller schedules the per-finger closure gains K_i of Eq. 9 of the AR10
paper from the fingertip force magnitudes. It sees numbers, never the simulator, so the
same object runs on sim, hardware and replay.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class ForceController(Protocol):
    """Maps (per-finger reference, per-finger force) to per-finger gains.

    Call contract: `gains = controller(reference_n, force_n)` once per control period
    (``dt_s`` fixed at construction), both arrays of shape (3,) for thumb, index,
    middle [N]; returns the gains K_T, K_I, K_M (shape (3,), dimensionless, >= 0).
    `reset()` clears internal state (rate estimates, integrators).
    """

    name: str

    def reset(self) -> None: ...

    def __call__(self, reference_n: np.ndarray, force_n: np.ndarray) -> np.ndarray: ...


def tripod_inputs(reference_n, force_n) -> tuple[np.ndarray, np.ndarray]:
    """Validate a controller call's inputs: references (3,) or scalar, forces (3,) [N]."""
    reference = np.asarray(reference_n, dtype=np.float64)
    force = np.asarray(force_n, dtype=np.float64)
    if force.shape != (3,) or reference.shape not in ((3,), ()):
        raise ValueError(
            f"reference_n and force_n must have shape (3,) (thumb, index, middle), "
            f"got {reference.shape} and {force.shape}"
        )
    return reference, force
