"""Vibrotactile and on-screen force-error cues of the AR10 paper (Sec. II-E, Sec. V-A).

The wristband motor gets nu in [0, 1] from the thumb-force error (Eq. 11). The
microcontroller runs it at 1 Hz: nu is the duty cycle of a 1 s on/off waveform
(Sec. II-A). The motor is an eccentric-rotating-mass (ERM) type whose vibration builds up
and decays with a lag; Precision Microdrives quote about 180 ms to full amplitude at rated
voltage (FACTS Sec. 4). The GUI makes "Close a bit" blink when the force is below the band
around F_ref and "Open a bit" when above (Sec. V-A).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np


class Cue(enum.IntEnum):
    """On-screen cue. The value is the direction of the needed correction (+1 closes)."""

    OPEN_A_BIT = -1
    NONE = 0
    CLOSE_A_BIT = 1


@dataclass(frozen=True)
class VibrotactileParams:
    """Parameters of Eq. 11 and of the wristband motor.

    Attributes:
        beta_n: tolerance band beta of Eq. 11, 0.03 N (Sec. II-E: 5 % of the highest target).
        c_norm_n: normalizing constant c_norm of Eq. 11; the paper gives no value. Our
            choice: 0.3 N, one quarter of the highest target force (1.2 N), so the full
            duty cycle is reached for errors that are plainly large.
        pwm_period_s: period of the binary waveform (1 Hz motor, Sec. II-A).
        erm_rise_time_s: time to (about) full vibration after switch-on, 180 ms (Precision
            Microdrives, 5 mm ERM; the 10 mm coin motor's value is not found). We take
            "full" as 95 %, i.e. a first-order lag with time constant rise/3; the same
            constant is used for spin-down (ASSUMPTION: no active braking).
        cue_blink_hz: blink rate of the on-screen cue (ASSUMPTION: the paper says only
            "blinking"; 2 Hz).
    """

    beta_n: float = 0.03
    c_norm_n: float = 0.3
    pwm_period_s: float = 1.0
    erm_rise_time_s: float = 0.18
    cue_blink_hz: float = 2.0

    def __post_init__(self) -> None:
        if not 0 < self.beta_n < self.c_norm_n:
            raise ValueError(
                f"need 0 < beta_n < c_norm_n (Eq. 11), got {self.beta_n}, {self.c_norm_n}"
            )
        if self.pwm_period_s <= 0:
            raise ValueError(f"pwm_period_s must be > 0, got {self.pwm_period_s}")
        if self.erm_rise_time_s < 0:
            raise ValueError(f"erm_rise_time_s must be >= 0, got {self.erm_rise_time_s}")
        if self.cue_blink_hz <= 0:
            raise ValueError(f"cue_blink_hz must be > 0, got {self.cue_blink_hz}")

    @property
    def erm_time_constant_s(self) -> float:
        """First-order time constant of the motor's amplitude (rise time / 3)."""
        return self.erm_rise_time_s / 3.0


def vibration_intensity(
    thumb_force_n: float | np.ndarray,
    force_ref_n: float | np.ndarray,
    beta_n: float = 0.03,
    c_norm_n: float = 0.3,
) -> float | np.ndarray:
    """nu of Eq. 11 of the AR10 paper from |f_T| and F_ref.

    nu = 0 if ||f_T| - F_ref| <= beta; = ||f_T| - F_ref| / c_norm if beta < err <= c_norm;
    = 1 above c_norm. Note the step from 0 to beta/c_norm at the band edge, as in the paper.
    """
    if not 0 < beta_n < c_norm_n:
        raise ValueError(f"need 0 < beta_n < c_norm_n, got {beta_n}, {c_norm_n}")
    if isinstance(thumb_force_n, (int, float)) and isinstance(force_ref_n, (int, float)):
        e = abs(abs(thumb_force_n) - force_ref_n)
        return 0.0 if e <= beta_n else (e / c_norm_n if e <= c_norm_n else 1.0)
    err = np.abs(np.abs(np.asarray(thumb_force_n, dtype=np.float64)) - np.asarray(force_ref_n))
    nu = np.where(err <= beta_n, 0.0, np.where(err <= c_norm_n, err / c_norm_n, 1.0))
    return float(nu) if nu.ndim == 0 else nu


def screen_cue(thumb_force_n: float, force_ref_n: float, beta_n: float = 0.03) -> Cue:
    """The GUI cue of Sec. V-A: close a bit below the band, open a bit above it."""
    error = float(force_ref_n) - abs(float(thumb_force_n))
    if error > beta_n:
        return Cue.CLOSE_A_BIT
    if error < -beta_n:
        return Cue.OPEN_A_BIT
    return Cue.NONE


def cue_is_lit(cue: Cue, time_s: float, blink_hz: float = 2.0) -> bool:
    """Whether a blinking cue is drawn lit at ``time_s`` (50 % duty); NONE is never lit."""
    if cue == Cue.NONE:
        return False
    return (time_s * blink_hz) % 1.0 < 0.5


class VibrationMotor:
    """The 1 Hz PWM-driven ERM motor of the wristband.

    ``command(nu)`` sets the duty cycle, which takes effect at once (the compare value of
    the PWM is updated mid-period, as a microcontroller timer does). ``is_on(t_s)`` is the
    binary drive: on during the first nu * period of every period. ``advance(t_s)``
    integrates the ERM amplitude (0..1, first-order lag toward the drive) up to ``t_s``
    exactly, splitting at the PWM edges, and returns it.
    """

    def __init__(self, params: VibrotactileParams | None = None) -> None:
        self.params = params if params is not None else VibrotactileParams()
        self.reset()

    def reset(self, time_s: float = 0.0) -> None:
        """Motor off and still at ``time_s``."""
        self._nu = 0.0
        self._amplitude = 0.0
        self._time_s = float(time_s)

    @property
    def nu(self) -> float:
        """Commanded duty cycle."""
        return self._nu

    @property
    def amplitude(self) -> float:
        """Vibration amplitude as a fraction of full (after the last `advance`)."""
        return self._amplitude

    def command(self, nu: float) -> None:
        """Set the duty cycle nu in [0, 1]."""
        nu = float(nu)
        if not 0.0 <= nu <= 1.0:
            raise ValueError(f"nu must be in [0, 1], got {nu}")
        self._nu = nu

    def is_on(self, time_s: float) -> bool:
        """Binary PWM drive at ``time_s``."""
        if self._nu <= 0.0:
            return False
        if self._nu >= 1.0:
            return True
        period = self.params.pwm_period_s
        return (time_s % period) < self._nu * period

    def advance(self, time_s: float) -> float:
        """Integrate the ERM amplitude up to ``time_s`` and return it."""
        t0, t1 = self._time_s, float(time_s)
        if t1 < t0:
            raise ValueError(f"time went backwards: {t1} < {t0}")
        tau = self.params.erm_time_constant_s
        if self._nu == 0.0 and self._amplitude == 0.0:  # off and still: nothing to integrate
            self._time_s = t1
            return 0.0
        period = self.params.pwm_period_s
        edges = [t0]
        if 0.0 < self._nu < 1.0:
            k0, k1 = math.floor(t0 / period), math.floor(t1 / period)
            for k in range(k0, k1 + 1):
                for e in (k * period, (k + self._nu) * period):
                    if t0 < e < t1:
                        edges.append(e)
            edges.sort()
        edges.append(t1)
        a = self._amplitude
        for start, end in zip(edges[:-1], edges[1:]):
            if end <= start:
                continue
            drive = 1.0 if self.is_on(0.5 * (start + end)) else 0.0
            if tau <= 0.0:
                a = drive
            else:
                a = drive + (a - drive) * math.exp(-(end - start) / tau)
        if a < 1e-12:  # spun down: let the idle fast path take over
            a = 0.0
        self._amplitude = a
        self._time_s = t1
        return a
