"""Heuristic contact gain law: Eq. 10 of the AR10 paper.

Each finger's closure gain falls linearly with its fingertip force, from the free-air
gain ``k_bar`` at no contact to the contact gain ``k_bar / gamma`` at the contact
threshold ``f_bar_n``, and stays there above it. The law looks at force only; the force
reference is accepted to satisfy the `ForceController` call contract and is ignored.

Units: gains are joint-reference velocity per unit of the synergy input sigma of Eq. 5,
[rad/s per unit sigma]; forces are fingertip force magnitudes |f_i| (Eq. 1) in [N].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

__all__ = ["HeuristicParams", "HeuristicController", "heuristic_gain"]

#: Up to this many forces, `heuristic_gain` evaluates Eq. 10 in plain floats (faster).
_SMALL_N = 8


@dataclass(frozen=True)
class HeuristicParams:
    """Parameters of Eq. 10 of the AR10 paper.

    The paper gives no values; the defaults are our choices for the simulated tripod:
    a free-air gain of 1 rad/s per unit sigma, a tenfold reduction on contact (contact
    gain 0.1) and a 0.1 N contact threshold (a few times the sensor noise floor).

    Attributes:
        k_bar: free-air gain K_bar [rad/s per unit sigma], > 0.
        gamma: contact reduction factor, >= 1 (the gain on contact is k_bar / gamma;
            gamma < 1 would raise the gain on contact, the opposite of Eq. 10's intent).
        f_bar_n: contact threshold f_bar [N], > 0.
    """

    k_bar: float = 1.0
    gamma: float = 10.0
    f_bar_n: float = 0.1

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"HeuristicParams.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"HeuristicParams.{f.name} must be finite, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.k_bar <= 0.0:
            raise ValueError(f"HeuristicParams.k_bar must be > 0 rad/s, got {self.k_bar}")
        if self.gamma < 1.0:
            raise ValueError(
                f"HeuristicParams.gamma must be >= 1 (contact gain = k_bar / gamma must not "
                f"exceed the free-air gain), got {self.gamma}"
            )
        if self.f_bar_n <= 0.0:
            raise ValueError(f"HeuristicParams.f_bar_n must be > 0 N, got {self.f_bar_n}")

    @property
    def contact_gain(self) -> float:
        """K_bar / gamma, the gain at and above the contact threshold [rad/s per unit sigma]."""
        return self.k_bar / self.gamma

    def to_dict(self) -> dict[str, float]:
        """Plain dict for JSON/TOML."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> HeuristicParams:
        """Inverse of `to_dict`; unknown keys are an error."""
        valid = {f.name for f in fields(cls)}
        unknown = set(data) - valid
        if unknown:
            raise ValueError(
                f"unknown HeuristicParams keys {sorted(unknown)}; valid keys: {sorted(valid)}"
            )
        return cls(**dict(data))


def heuristic_gain(force_n: np.ndarray | float, params: HeuristicParams) -> np.ndarray:
    """Eq. 10 of the AR10 paper, elementwise over any shape.

    K = K_bar ((1 - gamma)/gamma |f|/f_bar + 1) for |f| < f_bar, K_bar/gamma for
    |f| >= f_bar. The two branches meet at |f| = f_bar, so K is continuous. Eq. 10's
    third branch ("0 otherwise") is reached only by readings that satisfy neither
    comparison, i.e. NaN: a faulty sensor freezes its finger (gain 0).
    """
    f = force_n
    if not (type(f) is np.ndarray and f.dtype == np.float64):
        f = np.asarray(force_n, dtype=np.float64)
    k_bar, f_bar = params.k_bar, params.f_bar_n
    slope = (1.0 - params.gamma) / params.gamma
    if f.ndim == 1 and f.shape[0] <= _SMALL_N:
        # A few fingers: the same float arithmetic per element, without array temporaries.
        contact = params.contact_gain
        gains = []
        for value in f.tolist():
            value = abs(value)
            if value < f_bar:
                gains.append(k_bar * (slope * value / f_bar + 1.0))
            elif value >= f_bar:
                gains.append(contact)
            else:  # NaN
                gains.append(0.0)
        return np.array(gains)
    f = np.abs(f)
    ramp = k_bar * (slope * f / f_bar + 1.0)
    below = f < f_bar
    above = f >= f_bar
    return np.where(below, ramp, np.where(above, params.contact_gain, 0.0))


class HeuristicController:
    """`ForceController` applying Eq. 10 of the AR10 paper to thumb, index and middle.

    Stateless: `reset()` does nothing, and ``dt_s`` is kept only for a uniform
    constructor across controllers.
    """

    name: str = "heuristic"

    def __init__(self, params: HeuristicParams | None = None, dt_s: float | None = None) -> None:
        self.params = HeuristicParams() if params is None else params
        if not isinstance(self.params, HeuristicParams):
            raise TypeError(f"params must be HeuristicParams, got {type(self.params).__name__}")
        if dt_s is not None and not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
        self.dt_s = dt_s

    def reset(self) -> None:
        """No internal state."""

    def __call__(self, reference_n: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        """Gains K_T, K_I, K_M [rad/s per unit sigma] from forces |f| [N], shape (3,)."""
        force = force_n
        if not (type(force) is np.ndarray and force.dtype == np.float64):
            force = np.asarray(force_n, dtype=np.float64)
        if force.shape != (3,):
            raise ValueError(
                f"force_n must have shape (3,) (thumb, index, middle), got {force.shape}"
            )
        return heuristic_gain(force, self.params)
