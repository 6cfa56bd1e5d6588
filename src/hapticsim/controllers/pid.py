"""PID force laws: a baseline beside Eq. 10 and the FIS of the AR10 paper (not in it).

One vectorised core, `PidLaw`, with
  * derivative on measurement, u_D = -k_d d|f|/dt, so a step in the reference gives no
    derivative kick; d|f|/dt is a backward difference low-passed at a documented cutoff;
  * anti-windup by conditional integration (clamping): while the error would drive the
    output further into saturation the integrator stops at the saturation boundary
    instead of growing, and its state is always kept inside the output range.

It is used two ways:
  (a) `PidGainScheduler` (a `ForceController`, name "pid_gains"): the person still closes the
      loop through sigma; PID only schedules each finger's gain,
      K_i = clip(K0 + PID(e_i), 0, K_max), e_i = F_ref - |f_i|. Below the reference the
      gain rises (the person's closing acts faster), at the reference it settles near
      K0, above it the gain drops towards 0 (squeezing cannot push the force much
      further; opening is slowed as well, the price of a signed error).
  (b) `PidSigmaController` (name "pid", the bench's PID baseline): an autonomous grasp
      with no person; PID on the thumb error (the thumb estimates the internal grasp
      force, Sec. II-E of the AR10 paper) outputs sigma_input in [-0.5, 0.5] directly,
      with the Eq. 6 dead zone inverted, and the task schedules the finger gains with
      Eq. 10. Default gains kp = ki = 1.5 put the loop's crossover near 5 rad/s for the
      model's ~3 N/s per unit sigma at the contact gain (our choice, not from a paper).

The gain scheduler (a) is not the baseline: because the gain K only scales the
person's signed command, a signed-error PID that drives K to 0 above the reference
also stops the person opening the hand; it is kept for study, not as the baseline.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from hapticsim.controllers.base import tripod_inputs
from hapticsim.controllers.fuzzy import RateEstimator

__all__ = ["PidGains", "PidLaw", "PidGainScheduler", "PidSigmaController"]


@dataclass(frozen=True)
class PidGains:
    """PID gains, all >= 0 and finite.

    Units depend on the use: for `PidGainScheduler` the output is a gain
    [rad/s per unit sigma], so kp is per N, ki per N s and kd per N/s; for
    `PidSigmaController` the output is sigma (dimensionless), so kp [1/N],
    ki [1/(N s)], kd [s/N].
    """

    kp: float
    ki: float = 0.0
    kd: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"PidGains.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"PidGains.{f.name} must be finite and >= 0, got {value!r}")
            object.__setattr__(self, f.name, float(value))

    def to_dict(self) -> dict[str, float]:
        """Plain dict for JSON/TOML."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PidGains:
        """Inverse of `to_dict`; unknown keys are an error."""
        valid = {f.name for f in fields(cls)}
        unknown = set(data) - valid
        if unknown:
            raise ValueError(
                f"unknown PidGains keys {sorted(unknown)}; valid keys: {sorted(valid)}"
            )
        return cls(**dict(data))


class PidLaw:
    """Vectorised PID with derivative on measurement and conditional integration.

    Each `update(error, measurement)`:
        P = kp e,  D = -kd dm/dt (filtered),  I' = I + ki e dt_s,
        I <- I' unless P + I' + D is beyond a limit and e pushes further beyond it; then
             I stops at the value that just reaches that limit (or stays, if already past),
        I <- clip(I, lower, upper),  u = clip(P + I + D, lower, upper).
    Channels are independent; ``shape`` is the channel shape (e.g. (3,) fingers).
    """

    def __init__(
        self,
        gains: PidGains,
        dt_s: float,
        output_lower: float | np.ndarray,
        output_upper: float | np.ndarray,
        shape: tuple[int, ...] = (3,),
        derivative_cutoff_hz: float | None = 5.0,
    ) -> None:
        if not isinstance(gains, PidGains):
            raise TypeError(f"gains must be PidGains, got {type(gains).__name__}")
        self.gains = gains
        self.dt_s = float(dt_s)
        self.lower = np.broadcast_to(np.asarray(output_lower, dtype=np.float64), shape).copy()
        self.upper = np.broadcast_to(np.asarray(output_upper, dtype=np.float64), shape).copy()
        if not np.all(self.lower < self.upper):
            raise ValueError(
                f"output_lower must be < output_upper, got {self.lower} and {self.upper}"
            )
        self.shape = tuple(shape)
        self._rate = RateEstimator(dt_s, derivative_cutoff_hz, shape=self.shape)
        self.reset()

    def reset(self) -> None:
        """Zero the integrator and forget the derivative history."""
        self.integral = np.zeros(self.shape)
        self._rate.reset()

    @property
    def previous_measurement(self) -> np.ndarray | None:
        """The measurement of the latest update (a copy), None before the first."""
        return self._rate.previous

    def update(self, error: np.ndarray, measurement: np.ndarray) -> np.ndarray:
        """One control period; returns the saturated output (shape `shape`)."""
        error = np.asarray(error, dtype=np.float64)
        g = self.gains
        p = g.kp * error
        d = -g.kd * self._rate.update(measurement)
        candidate = self.integral + g.ki * error * self.dt_s
        unsaturated = p + candidate + d
        # Integrate up to the saturation boundary and no further; an integrator already
        # beyond it is left where it is (the error's sign will bring it back).
        high = (unsaturated > self.upper) & (error > 0.0)
        low = (unsaturated < self.lower) & (error < 0.0)
        integral = np.where(high, np.maximum(self.integral, self.upper - p - d), candidate)
        integral = np.where(low, np.minimum(self.integral, self.lower - p - d), integral)
        self.integral = np.clip(integral, self.lower, self.upper)
        return np.clip(p + self.integral + d, self.lower, self.upper)


class PidGainScheduler:
    """`ForceController` scheduling K_i = clip(K0 + PID(e_i), 0, K_max) per finger.

    See use (a) in the module docstring. The PID's own output limits are
    [-K0, K_max - K0], so its anti-windup acts at exactly the gain clip. A non-finite
    force reading gives that finger gain 0 and leaves its integrator untouched.

    Arguments:
        gains: PID gains (defaults kp=0.8 /N, ki=0.1 /(N s), kd=0.02 s/N, our choices:
            1 N below the reference adds 0.8 rad/s per unit sigma).
        dt_s: control period [s].
        k0: gain at zero error [rad/s per unit sigma], default 0.1 (a contact gain).
        k_max: upper gain clip [rad/s per unit sigma], default 1.0 (the free-air gain).
        derivative_cutoff_hz: low-pass cutoff of d|f|/dt [Hz] (None: unfiltered).
    """

    name: str = "pid_gains"

    def __init__(
        self,
        gains: PidGains | None = None,
        dt_s: float = 0.02,
        k0: float = 0.1,
        k_max: float = 1.0,
        derivative_cutoff_hz: float | None = 5.0,
    ) -> None:
        if not (math.isfinite(k_max) and k_max > 0.0):
            raise ValueError(f"k_max must be > 0 rad/s per unit sigma, got {k_max!r}")
        if not (math.isfinite(k0) and 0.0 <= k0 < k_max):
            raise ValueError(f"k0 must satisfy 0 <= k0 < k_max = {k_max}, got {k0!r}")
        self.gains = PidGains(kp=0.8, ki=0.1, kd=0.02) if gains is None else gains
        self.k0 = float(k0)
        self.k_max = float(k_max)
        self.dt_s = float(dt_s)
        self.law = PidLaw(
            self.gains, dt_s, -self.k0, self.k_max - self.k0, (3,), derivative_cutoff_hz
        )

    def reset(self) -> None:
        """Zero the integrators and the derivative history."""
        self.law.reset()

    def __call__(self, reference_n: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        """Gains K_T, K_I, K_M [rad/s per unit sigma], shape (3,)."""
        reference, force = tripod_inputs(reference_n, force_n)
        finite = np.isfinite(force)
        if finite.all():
            return self.k0 + self.law.update(reference - force, force)
        # Hold the faulty finger's last force with zero error: its integrator is
        # unchanged and its derivative estimate decays as for a constant force.
        previous = self.law.previous_measurement
        held = np.where(finite, force, previous if previous is not None else 0.0)
        out = self.k0 + self.law.update(np.where(finite, reference - force, 0.0), held)
        return np.where(finite, out, 0.0)


class PidSigmaController:
    """Autonomous grasp: PID on one finger's force error outputs sigma_input.

    See use (b) in the module docstring. ``__call__(reference_n, force_n)`` takes the
    same (3,) arrays as a `ForceController` (a scalar reference is accepted too) and
    returns sigma_input in [-sigma_limit, sigma_limit]; positive closes the hand. The
    output passes through the dead zone of Eq. 6 in the hand law, which the integrator
    pushes through. A non-finite reading gives sigma 0 with the state untouched.

    Arguments:
        gains: default kp=1.5 /N, ki=1.5 /(N s), kd=0 (our choices, see the module
            docstring: 1/3 N below the reference already commands sigma 0.5, full
            closure speed).
        dt_s: control period [s].
        sigma_limit: output bound, default 0.5 (the range of Eq. 4).
        finger: index of the finger whose error is used, default 0 (thumb).
        derivative_cutoff_hz: low-pass cutoff of d|f|/dt [Hz] (None: unfiltered).
        dead_zone_compensation: added to |u| (sign kept) once |u| exceeds
            `compensation_threshold` (0.01), inverting the Eq. 6 dead zone; default 0.1,
            in [0, sigma_limit); 0 turns the inversion off.
    """

    name: str = "pid"
    #: Tells the task that this controller replaces the person's sigma_input.
    drives_sigma: bool = True

    def __init__(
        self,
        gains: PidGains | None = None,
        dt_s: float = 0.02,
        sigma_limit: float = 0.5,
        finger: int = 0,
        derivative_cutoff_hz: float | None = 5.0,
        dead_zone_compensation: float = 0.1,
    ) -> None:
        if not (math.isfinite(dead_zone_compensation) and 0.0 <= dead_zone_compensation < sigma_limit):
            raise ValueError(f"dead_zone_compensation must be in [0, sigma_limit), got {dead_zone_compensation!r}")
        if not (math.isfinite(sigma_limit) and sigma_limit > 0.0):
            raise ValueError(f"sigma_limit must be > 0, got {sigma_limit!r}")
        if finger not in (0, 1, 2):
            raise ValueError(f"finger must be 0 (thumb), 1 (index) or 2 (middle), got {finger!r}")
        self.gains = PidGains(kp=1.5, ki=1.5, kd=0.0) if gains is None else gains
        self.finger = finger
        self.dead_zone_compensation = float(dead_zone_compensation)
        #: |u| below which the dead zone is not inverted (about 2 counts of sensor noise x kp).
        self.compensation_threshold = 0.01
        self.dt_s = float(dt_s)
        self.law = PidLaw(self.gains, dt_s, -sigma_limit, sigma_limit, (), derivative_cutoff_hz)

    def reset(self) -> None:
        """Zero the integrator and the derivative history."""
        self.law.reset()

    def __call__(self, reference_n: np.ndarray | float, force_n: np.ndarray) -> float:
        """sigma_input for this period from references and |f| [N]."""
        reference, force = tripod_inputs(reference_n, force_n)
        f = force[self.finger]
        r = reference if reference.shape == () else reference[self.finger]
        if not math.isfinite(f):
            return 0.0
        u = float(self.law.update(r - f, f))
        if abs(u) < self.compensation_threshold or self.dead_zone_compensation == 0.0:
            return u  # inside the dead zone: no chattering across it on sensor noise
        # Inverse of the Eq. 6 dead zone, so the hand sees sigma = u beyond it.
        limit = self.law.upper
        return float(np.clip(u + math.copysign(self.dead_zone_compensation, u), -limit, limit))
