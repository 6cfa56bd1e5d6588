"""Shifting-authority assist of the grasp-prediction paper (Sec. IV, Eq. 22), pure numpy.

    u_eu = w(phi) u_p + (1 - w(phi)) u_u                                        (Eq. 22)

All three are SEA motor position references [rad], one per digit:

- u_p, the prediction's command: move the motor toward the predicted grasp's MCP targets,
  rate-limited to ``max_rate_rad_s``: u_p = m + clip(q*_pred - m, +-max_rate dt).
- u_u, the user's command: an amplification of the wearer's motion sensed by the SEA
  deflection (positive feedback, as in the paper's ref. [28], with a first-order low-pass
  filter for stability): u_u = m + K lpf(delta), delta = mcp - motor. K = 1 makes the motor
  follow the finger (a transparent glove); K > 1 leads it, so the spring pulls the finger on
  in the direction the wearer moves.
- w, the prediction confidence in [0, 1] (e.g. the top grasp probability).

m is the measured motor position. The blend is clipped to the motor range.

A property of this u_u worth knowing: with a servo that reaches its reference, any law
u_u = m + f(delta) with f(0) = 0 has its equilibrium at delta = 0, so u_u on its own only
helps while the finger moves (it leads the finger) and holds no static assistive torque; in
`tests/test_glove_env.py` the impaired wearer's final error improves through u_p (the
prediction's pull toward the grasp), weighted by the confidence w.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hapticsim.errors import ConfigError


@dataclass(frozen=True)
class AssistParams:
    """``amplification``: K of u_u; ``lpf_cutoff_hz``: the low-pass of the SEA deflection;
    ``max_rate_rad_s``: rate limit of u_p; ``dt_s``: control period. Values are our choices."""

    amplification: float = 2.5
    lpf_cutoff_hz: float = 3.0
    max_rate_rad_s: float = 1.5
    dt_s: float = 0.05

    def __post_init__(self) -> None:
        for name in ("amplification", "lpf_cutoff_hz", "max_rate_rad_s", "dt_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be > 0, got {value}")


@dataclass(frozen=True)
class AssistCommand:
    u: np.ndarray  # Eq. 22 blend
    u_p: np.ndarray
    u_u: np.ndarray
    w: float


class ShiftingAuthorityAssist:
    """Eq. 22 controller. `command` once per control period."""

    def __init__(self, params: AssistParams = AssistParams(), ctrl_low: np.ndarray | None = None,
                 ctrl_high: np.ndarray | None = None, n: int = 5) -> None:
        self.params = params
        self.ctrl_low = np.full(n, -np.inf) if ctrl_low is None else np.asarray(ctrl_low, dtype=np.float64)
        self.ctrl_high = np.full(n, np.inf) if ctrl_high is None else np.asarray(ctrl_high, dtype=np.float64)
        # Exact discretisation of a first-order low-pass: y += alpha (x - y).
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * params.lpf_cutoff_hz * params.dt_s)
        self._n = n
        self.reset()

    def reset(self) -> None:
        self._filtered = np.zeros(self._n)

    def user_command(self, motor_rad: np.ndarray, sea_rad: np.ndarray) -> np.ndarray:
        """u_u = m + K lpf(delta); advances the filter."""
        self._filtered += self._alpha * (np.asarray(sea_rad, dtype=np.float64) - self._filtered)
        return np.asarray(motor_rad, dtype=np.float64) + self.params.amplification * self._filtered

    def prediction_command(self, motor_rad: np.ndarray, target_rad: np.ndarray) -> np.ndarray:
        """u_p = m + clip(q* - m, +-max_rate dt)."""
        m = np.asarray(motor_rad, dtype=np.float64)
        step = self.params.max_rate_rad_s * self.params.dt_s
        return m + np.clip(np.asarray(target_rad, dtype=np.float64) - m, -step, step)

    def command(self, motor_rad: np.ndarray, sea_rad: np.ndarray, target_rad: np.ndarray | None,
                w: float) -> AssistCommand:
        """Eq. 22. ``target_rad`` None (no prediction yet) forces w = 0."""
        w = float(w)
        if not (math.isfinite(w) and 0.0 <= w <= 1.0):
            raise ConfigError(f"w must lie in [0, 1], got {w}")
        u_u = self.user_command(motor_rad, sea_rad)
        if target_rad is None:
            u_p, w = u_u.copy(), 0.0
        else:
            u_p = self.prediction_command(motor_rad, target_rad)
        u = np.clip(w * u_p + (1.0 - w) * u_u, self.ctrl_low, self.ctrl_high)
        return AssistCommand(u=u, u_p=u_p, u_u=u_u, w=w)
