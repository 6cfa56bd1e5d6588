"""Postural-synergy velocity hand law: Eq. 5-9 of the AR10 paper.

    dQ_ref/dt = K_gain S_P alpha_v sigma                    (Eq. 5)
    sigma     = dead zone of sigma_input                     (Eq. 6)
    alpha_v   = unit direction from alpha_open to alpha_closed (Eq. 7)
    Q_ref    <- Q_ref + dQ_ref/dt dt_s, clipped to the joint limits (Eq. 8)
    K_gain    = diag of each finger's gain repeated on its joints (Eq. 9)

Joint order (n_J = 10): thumb_rot, thumb_flex, index_mcp, index_pip, middle_mcp,
middle_pip, ring_mcp, ring_pip, pinky_mcp, pinky_pip. Thumb = joints 0-1, index 2-3,
middle 4-5, ring 6-7, pinky 8-9. Units: joint references [rad]; S_P and alpha are
dimensionless directions; finger gains are [rad/s per unit sigma].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "JOINT_NAMES",
    "FINGER_JOINTS",
    "DEFAULT_TRIPOD_DIRECTION",
    "SynergyParams",
    "SynergyHandLaw",
    "dead_zone",
    "activation_direction",
    "expand_finger_gains",
]

JOINT_NAMES: tuple[str, ...] = (
    "thumb_rot", "thumb_flex", "index_mcp", "index_pip", "middle_mcp",
    "middle_pip", "ring_mcp", "ring_pip", "pinky_mcp", "pinky_pip",
)  # fmt: skip
N_JOINTS = len(JOINT_NAMES)

#: Joint indices of each finger.
FINGER_JOINTS: dict[str, tuple[int, int]] = {
    "thumb": (0, 1), "index": (2, 3), "middle": (4, 5), "ring": (6, 7), "pinky": (8, 9),
}  # fmt: skip

#: Placeholder closure direction until the model author supplies the measured one: a
#: small thumb rotation, full thumb flexion, MCP and PIP of index and middle closing,
#: ring and pinky still (dimensionless, relative joint speeds).
DEFAULT_TRIPOD_DIRECTION: tuple[float, ...] = (0.2, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0)


def _readonly(values: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    array = np.array(values, dtype=np.float64, copy=True)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    array.setflags(write=False)
    return array


def dead_zone(sigma_input: np.ndarray | float, sigma_1: float, sigma_2: float) -> np.ndarray:
    """Eq. 6 of the AR10 paper: sigma_input - sigma_1 at or below sigma_1, 0 strictly
    between the thresholds, sigma_input - sigma_2 at or above sigma_2 (continuous)."""
    x = np.asarray(sigma_input, dtype=np.float64)
    return np.where(x <= sigma_1, x - sigma_1, np.where(x >= sigma_2, x - sigma_2, 0.0))


def activation_direction(alpha_open: np.ndarray, alpha_closed: np.ndarray) -> np.ndarray:
    """Eq. 7 of the AR10 paper: (alpha_closed - alpha_open) / ||alpha_closed - alpha_open||."""
    delta = np.asarray(alpha_closed, dtype=np.float64) - np.asarray(alpha_open, dtype=np.float64)
    norm = float(np.linalg.norm(delta))
    if norm == 0.0:
        raise ValueError(
            "alpha_closed must differ from alpha_open (Eq. 7 divides by their distance)"
        )
    return delta / norm


def expand_finger_gains(finger_gains: np.ndarray, ring_pinky_gain: float = 0.0) -> np.ndarray:
    """Diagonal of K_gain, Eq. 9 of the AR10 paper: (K_T, K_T, K_I, K_I, K_M, K_M, g, g, g, g)
    with g the fixed ring/pinky gain. Shape (10,)."""
    k = np.asarray(finger_gains, dtype=np.float64)
    return np.concatenate((np.repeat(k, 2), np.full(4, float(ring_pinky_gain))))


@dataclass(frozen=True, eq=False)
class SynergyParams:
    """Parameters of Eq. 5-7 and 9 of the AR10 paper.

    Attributes:
        synergy_matrix: S_P, shape (10, n_S), columns are eigen-postures (dimensionless).
        alpha_open: open-hand posture in synergy space, shape (n_S,).
        alpha_closed: closed-hand posture in synergy space, shape (n_S,), != alpha_open.
        sigma_1: lower dead-zone threshold of Eq. 6, <= 0 (paper: -0.1).
        sigma_2: upper dead-zone threshold of Eq. 6, >= 0 (paper: 0.1).
        ring_pinky_gain: fixed gain of ring and pinky joints [rad/s per unit sigma], >= 0
            (0 in a tripod: only thumb, index and middle are force-controlled).

    The thresholds must straddle 0 so that a relaxed user (sigma_input = 0) does not
    move the hand. Arrays are stored read-only; equality compares values.
    """

    synergy_matrix: np.ndarray
    alpha_open: np.ndarray
    alpha_closed: np.ndarray
    sigma_1: float = -0.1
    sigma_2: float = 0.1
    ring_pinky_gain: float = 0.0

    def __post_init__(self) -> None:
        s_p = np.asarray(self.synergy_matrix, dtype=np.float64)
        if s_p.ndim != 2 or s_p.shape[0] != N_JOINTS or s_p.shape[1] < 1:
            raise ValueError(f"synergy_matrix must have shape ({N_JOINTS}, n_S), got {s_p.shape}")
        n_s = s_p.shape[1]
        object.__setattr__(
            self, "synergy_matrix", _readonly(s_p, (N_JOINTS, n_s), "synergy_matrix")
        )
        object.__setattr__(self, "alpha_open", _readonly(self.alpha_open, (n_s,), "alpha_open"))
        object.__setattr__(
            self, "alpha_closed", _readonly(self.alpha_closed, (n_s,), "alpha_closed")
        )
        activation_direction(self.alpha_open, self.alpha_closed)
        for name in ("sigma_1", "sigma_2", "ring_pinky_gain"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
            ):
                raise ValueError(f"SynergyParams.{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not self.sigma_1 <= 0.0 <= self.sigma_2:
            raise ValueError(
                f"dead-zone thresholds must satisfy sigma_1 <= 0 <= sigma_2, got "
                f"sigma_1={self.sigma_1}, sigma_2={self.sigma_2}"
            )
        if self.ring_pinky_gain < 0.0:
            raise ValueError(f"ring_pinky_gain must be >= 0, got {self.ring_pinky_gain}")

    @property
    def n_synergies(self) -> int:
        """n_S, the number of eigen-postures."""
        return self.synergy_matrix.shape[1]

    @property
    def alpha_v(self) -> np.ndarray:
        """Unit activation direction of Eq. 7, shape (n_S,)."""
        return activation_direction(self.alpha_open, self.alpha_closed)

    @classmethod
    def tripod(
        cls, direction10: Sequence[float] | np.ndarray = DEFAULT_TRIPOD_DIRECTION, **kwargs: Any
    ) -> SynergyParams:
        """Tripod synergies from a 10-vector of joint closure directions.

        Column 0 holds the thumb entries (joints 0-1) of ``direction10``, column 1 the
        index entries (2-3), column 2 the middle entries (4-5); the ring and pinky
        entries are not used. alpha_open = 0 and alpha_closed = (1, 1, 1), so
        alpha_v = (1, 1, 1)/sqrt(3) drives the three fingers together. Other fields
        (sigma_1, sigma_2, ring_pinky_gain) pass through ``kwargs``.
        """
        direction = _readonly(direction10, (N_JOINTS,), "direction10")
        s_p = np.zeros((N_JOINTS, 3))
        for column, finger in enumerate(("thumb", "index", "middle")):
            joints = list(FINGER_JOINTS[finger])
            s_p[joints, column] = direction[joints]
        return cls(s_p, np.zeros(3), np.ones(3), **kwargs)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SynergyParams):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, name), getattr(other, name))
            for name in ("synergy_matrix", "alpha_open", "alpha_closed")
        ) and (self.sigma_1, self.sigma_2, self.ring_pinky_gain) == (
            other.sigma_1, other.sigma_2, other.ring_pinky_gain,
        )  # fmt: skip

    __hash__ = None  # type: ignore[assignment]

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (nested lists) for JSON/TOML."""
        return {
            "synergy_matrix": self.synergy_matrix.tolist(),
            "alpha_open": self.alpha_open.tolist(),
            "alpha_closed": self.alpha_closed.tolist(),
            "sigma_1": self.sigma_1,
            "sigma_2": self.sigma_2,
            "ring_pinky_gain": self.ring_pinky_gain,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SynergyParams:
        """Inverse of `to_dict`; unknown keys are an error."""
        valid = {
            "synergy_matrix",
            "alpha_open",
            "alpha_closed",
            "sigma_1",
            "sigma_2",
            "ring_pinky_gain",
        }
        unknown = set(data) - valid
        if unknown:
            raise ValueError(
                f"unknown SynergyParams keys {sorted(unknown)}; valid keys: {sorted(valid)}"
            )
        return cls(**dict(data))


class SynergyHandLaw:
    """Integrates the synergy velocity law into joint references at the control rate.

    ``step(sigma_input, finger_gains)`` applies Eq. 6 to sigma_input, expands the
    thumb/index/middle gains with Eq. 9, forms the velocity of Eq. 5 and advances
    Q_ref by Eq. 8, clipping it to [joint_lower, joint_upper]. Call `reset(q0)` first.

    Arguments:
        params: the synergy parameters.
        joint_lower, joint_upper: joint limits [rad], shape (10,), lower < upper.
        dt_s: control period [s], > 0.
    """

    def __init__(
        self,
        params: SynergyParams,
        joint_lower: Sequence[float] | np.ndarray,
        joint_upper: Sequence[float] | np.ndarray,
        dt_s: float,
    ) -> None:
        if not isinstance(params, SynergyParams):
            raise TypeError(f"params must be SynergyParams, got {type(params).__name__}")
        lower = _readonly(joint_lower, (N_JOINTS,), "joint_lower")
        upper = _readonly(joint_upper, (N_JOINTS,), "joint_upper")
        bad = [JOINT_NAMES[j] for j in np.flatnonzero(~(lower < upper))]
        if bad:
            raise ValueError(f"joint_lower must be < joint_upper; violated for joints {bad}")
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
        self.params = params
        self.joint_lower = lower
        self.joint_upper = upper
        self.dt_s = float(dt_s)
        # S_P alpha_v is constant: precompute the per-joint closure direction.
        self._direction = params.synergy_matrix @ params.alpha_v
        self._q: np.ndarray | None = None

    def reset(self, q0: Sequence[float] | np.ndarray) -> np.ndarray:
        """Start from joint configuration q0 [rad], shape (10,), clipped to the limits
        (measured joints may sit a hair outside them). Returns the clipped copy."""
        q = _readonly(q0, (N_JOINTS,), "q0")
        self._q = np.clip(q, self.joint_lower, self.joint_upper)
        return self._q.copy()

    @property
    def q_ref(self) -> np.ndarray:
        """The current reference [rad], shape (10,) (a copy)."""
        if self._q is None:
            raise RuntimeError("SynergyHandLaw has no state yet; call reset(q0) first")
        return self._q.copy()

    def _checked_gains(self, sigma_input: float, finger_gains: np.ndarray) -> np.ndarray:
        """finger_gains as a float64 (3,) array, or the documented ValueError."""
        gains = finger_gains
        if not (type(gains) is np.ndarray and gains.dtype == np.float64):
            gains = np.asarray(finger_gains, dtype=np.float64)
        if gains.shape != (3,):
            raise ValueError(
                f"finger_gains must have shape (3,) (K_T, K_I, K_M), got {gains.shape}"
            )
        k_t, k_i, k_m = gains.tolist()
        # One chained comparison per gain: False for NaN, inf and negatives.
        if not (0.0 <= k_t < math.inf and 0.0 <= k_i < math.inf and 0.0 <= k_m < math.inf):
            raise ValueError(f"finger_gains must be finite and >= 0, got {gains.tolist()}")
        if not math.isfinite(sigma_input):
            raise ValueError(f"sigma_input must be finite, got {sigma_input!r}")
        return gains

    def _sigma(self, sigma_input: float) -> float:
        """Eq. 6 on a float: the same arithmetic as `dead_zone`."""
        p = self.params
        if sigma_input <= p.sigma_1:
            return sigma_input - p.sigma_1
        if sigma_input >= p.sigma_2:
            return sigma_input - p.sigma_2
        return 0.0

    def _velocity(self, sigma_input: float, gains: np.ndarray) -> np.ndarray:
        """Eq. 5 for checked inputs, into a new array: K_gain (Eq. 9) * S_P alpha_v * sigma."""
        p = self.params
        sigma = self._sigma(sigma_input)
        k = np.empty(N_JOINTS)  # expand_finger_gains without its allocations
        k[0:6:2] = gains
        k[1:6:2] = gains
        k[6:] = p.ring_pinky_gain
        k *= self._direction
        k *= sigma
        return k

    def velocity(self, sigma_input: float, finger_gains: np.ndarray) -> np.ndarray:
        """dQ_ref/dt of Eq. 5 [rad/s], shape (10,), without integrating."""
        gains = self._checked_gains(sigma_input, finger_gains)
        return self._velocity(float(sigma_input), gains)

    def step(self, sigma_input: float, finger_gains: np.ndarray) -> np.ndarray:
        """Advance one period (Eq. 8) and return Q_ref [rad], shape (10,) (a copy)."""
        if self._q is None:
            raise RuntimeError("SynergyHandLaw.step() before reset(q0); call reset(q0) first")
        gains = self._checked_gains(sigma_input, finger_gains)
        q = self._velocity(float(sigma_input), gains)
        q *= self.dt_s
        q += self._q  # Q_ref + dQ_ref/dt dt_s
        # np.clip in place as two public ufuncs (valid since joint_lower < joint_upper), the same
        # numbers: 2.1 us against np.clip's 4.5 us on a 12-element array (numpy 2.4).
        np.maximum(q, self.joint_lower, out=q)
        np.minimum(q, self.joint_upper, out=q)
        self._q = q
        return q.copy()
