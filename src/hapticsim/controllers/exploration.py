"""Surface exploration of the exploration paper: next position (Sec. 3.3), force laws, velocity.

One control period (100 Hz in the paper, Sec. 2 / Fig. 3):

 1. Contact: the finger is in contact while |f| > theta_n (Sec. 3.1); `contact_detected`.
 2. Force law: K from the force error eps_t = F_N - F_d and its rate (Table 1), either
    the Mamdani FIS of Sec. 3.4 (`FuzzyForceLaw`) or the paper's PID baseline
    (`PidForceLaw`, Sec. 3.4 / Fig. 5).
 3. Step size S_v: fixed (open loop, `OpenLoopStep`) or the velocity PID of Algorithm 1
    (`VelocityStepController`).
 4. Next position, Table 2 of the exploration paper (`next_position`): correcting force
    F'_N = |K (F_N - F_d)|, virtual tangential force F'_T = K_P F_T with K_P = -1,
    beta' = atan2(-|F'_T|, K |F'_N| / |K|), alpha = theta_N + beta',
    P_next = P_now + S_v [cos alpha, sin alpha]  (also Eq. 12-14).
    theta_N = theta_12 - theta_c with theta_c = atan2(z_c, y_c) (`normal_angle_rad`).
    The finger then goes to P_next through inverse kinematics (Algorithm 2, line 8).

`ExplorationController` is steps 2-4 for one period, `controller(ContactReading) ->
ExplorationCommand`; `steer(k, S_v, reading)` is step 4 alone, for K and S_v chosen
elsewhere (an RL agent). Both the finger's env and its bench call it, so the law is
composed once.

theta_N points from the tip's centre through the contact point, i.e. along the force the
finger applies to the object ("the real normal force" of Fig. 4); K > 0 moves towards the
object (close), K < 0 away from it (leave). At zero force error the step is along the
tangent, turned clockwise from theta_N (the sign of -|F'_T| in Table 2; `tangent_sign`
flips it). If the tip is not sliding (F_T = 0) and the error is zero, Table 2 gives
atan2(0, 0) = 0: the finger pushes straight in; `min_tangential_force_n` (default 0, as
in the paper) puts a floor under |F'_T| so that exploration can start from rest.

Metrics (Algorithm 2, Sec. 4.1): mean mu_f, SD sigma_f and MSE of the normal force; the
rising period after first contact is left out ("only the data when the force became
stable were used"): our rule is that the stable part starts at the first sample within
`settle_band_n` of the target (`rising_end_index`).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hapticsim.controllers.fuzzy import RateEstimator
from hapticsim.controllers.mamdani import MamdaniFis, MamdaniParams
from hapticsim.controllers.pid import PidGains, PidLaw

__all__ = [
    "NORMAL_ANGLE_METHODS",
    "FORCE_LAWS",
    "contact_detected",
    "normal_angle_rad",
    "NextPosition",
    "next_position",
    "ForceLaw",
    "FuzzyForceLaw",
    "PidForceLaw",
    "make_force_law",
    "MovingAverage",
    "OpenLoopStep",
    "VelocityStepController",
    "StepSource",
    "ExplorationParams",
    "ContactReading",
    "ExplorationCommand",
    "ExplorationController",
    "ExplorationMetrics",
    "rising_end_index",
    "trailing_mean",
    "exploration_metrics",
]

#: How theta_c is taken from the contact point: "radial" is Table 2's atan2(z_c, y_c);
#: "surface" uses the ellipse's true normal (differs from radial off the tip's axes).
NORMAL_ANGLE_METHODS: tuple[str, ...] = ("radial", "surface")


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return float(value)


def contact_detected(force_n: np.ndarray | float, threshold_n: float = 0.05) -> bool:
    """Sec. 3.1: in contact when sqrt(f_x^2 + f_y^2 + f_z^2) > theta_n.

    force_n is the F/T force vector (or its magnitude); theta_n default 0.05 N, our
    choice (8 counts of the Nano17's 1/160 N resolution; the paper gives no value).
    """
    return bool(float(np.linalg.norm(np.atleast_1d(np.asarray(force_n, float)))) > threshold_n)


def normal_angle_rad(
    theta12_rad: float,
    contact_tip_mm: np.ndarray,
    method: str = "radial",
    semi_axes_yz_mm: tuple[float, float] = (15.0, 9.5),
) -> float:
    """theta_N = theta_12 - theta_c of Table 2 of the exploration paper [rad], in {O}.

    contact_tip_mm = (y_c, z_c) in the tip frame {E} (ellipsoid centre), or the 3-vector
    `ContactEstimate.point_tip_mm` = (x_e, y_e, z_e) (its last two entries). "radial":
    theta_c = atan2(z_c, y_c) as in Table 2; "surface": the outward normal of the tip's
    section y^2/b^2 + z^2/c^2 = 1, theta_c = atan2(z_c / c^2, y_c / b^2).
    """
    y, z = (float(v) for v in np.asarray(contact_tip_mm, dtype=np.float64).ravel()[-2:])
    if method == "radial":
        theta_c = math.atan2(z, y)
    elif method == "surface":
        b, c = semi_axes_yz_mm
        theta_c = math.atan2(z / (c * c), y / (b * b))
    else:
        raise ValueError(f"unknown normal angle method {method!r}; valid: {NORMAL_ANGLE_METHODS}")
    return float(theta12_rad) - theta_c


@dataclass(frozen=True)
class NextPosition:
    """Result of Table 2: the next contact position and the angles and forces behind it.

    Attributes:
        position_mm: P_next in {O} [mm].
        alpha_rad: angle of the guiding force F_G in {O}.
        beta_rad: beta', the angle from F'_N's axis (theta_N) to F_G.
        correcting_force_n: |F'_N| = |K (F_N - F_d)|.
        tangential_force_n: |F'_T| = |K_P| |F_T| (with the floor, if any).
    """

    position_mm: np.ndarray
    alpha_rad: float
    beta_rad: float
    correcting_force_n: float
    tangential_force_n: float


def next_position(
    position_mm: np.ndarray,
    normal_angle: float,
    k: float,
    normal_force_n: float,
    target_force_n: float,
    tangential_force_n: float,
    step_mm: float,
    kp_tangential: float = -1.0,
    tangent_sign: int = -1,
    min_tangential_force_n: float = 0.0,
) -> NextPosition:
    """Next position determination of Sec. 3.3, Table 2 of the exploration paper (Eq. 12-14).

    position_mm: P_now (2,) in {O}; normal_angle: theta_N [rad]; k: K (FIS or PID
    output); normal_force_n: measured |F_N|; target_force_n: F_d; tangential_force_n:
    |F_T| (friction, >= 0); step_mm: S_v. The sign of K picks the side of the tangent
    (K > 0 towards the object), as K |F'_N| / |K| does in Table 2.
    """
    p = np.asarray(position_mm, dtype=np.float64)
    if p.shape != (2,):
        raise ValueError(f"position_mm must have shape (2,), got {p.shape}")
    if tangent_sign not in (-1, 1):
        raise ValueError(f"tangent_sign must be -1 (Table 2) or +1, got {tangent_sign!r}")
    k = _finite("k", k)
    step = _finite("step_mm", step_mm)
    if step < 0.0:
        raise ValueError(f"step_mm (S_v) must be >= 0 mm, got {step}")
    correcting = abs(k * (_finite("normal_force_n", normal_force_n) - target_force_n))
    tangential = max(
        abs(_finite("kp_tangential", kp_tangential)) * abs(_finite("|F_T|", tangential_force_n)),
        min_tangential_force_n,
    )
    sign_k = (k > 0.0) - (k < 0.0)
    beta = math.atan2(tangent_sign * tangential, sign_k * correcting)
    alpha = _finite("normal_angle", normal_angle) + beta
    nxt = p + step * np.array([math.cos(alpha), math.sin(alpha)])
    return NextPosition(nxt, alpha, beta, correcting, tangential)


# ----- force laws: K from the normal force ---------------------------------------------
class ForceLaw(Protocol):
    """K for the next position from the measured normal force (one call per period)."""

    name: str

    def reset(self) -> None: ...

    def __call__(self, normal_force_n: float, target_force_n: float) -> float: ...


class FuzzyForceLaw:
    """K = alpha_k FIS(eps_t, d eps_t / dt): the Mamdani FIS of Sec. 3.4 (Table 3, Eq. 8).

    eps_t = F_N - F_d (Table 1: measured minus target). Sec. 3.3 writes the rate as
    "eps_t / dt"; we read it as the change of the error per period (Table 1: "change
    rate of error"), a backward difference, optionally low-passed (`rate_cutoff_hz`,
    default None: raw, as in the paper). The first period's rate is 0.
    """

    name: str = "fuzzy"

    def __init__(
        self,
        params: MamdaniParams | None = None,
        dt_s: float = 0.01,
        rate_cutoff_hz: float | None = None,
    ) -> None:
        self.fis = MamdaniFis(params)
        self._rate = RateEstimator(dt_s, rate_cutoff_hz, shape=())
        self.last_error_n = 0.0
        self.last_rate_n_per_s = 0.0

    @property
    def params(self) -> MamdaniParams:
        return self.fis.params

    def reset(self) -> None:
        self._rate.reset()
        self.last_error_n = 0.0
        self.last_rate_n_per_s = 0.0

    def __call__(self, normal_force_n: float, target_force_n: float) -> float:
        force = _finite("normal_force_n", normal_force_n)
        error = force - _finite("target_force_n", target_force_n)
        rate = float(self._rate.update(np.float64(error)))
        self.last_error_n, self.last_rate_n_per_s = error, rate
        return float(self.fis(error, rate))


class PidForceLaw:
    """The PID baseline of Sec. 3.4 (Fig. 5): K = clip(PID(F_d - F_N), -k_limit, k_limit).

    The paper says only that PID with fixed gains replaced the FIS; we read it as PID
    producing K directly, with the FIS's sign convention (K > 0 when the force is below
    the target). `PidLaw` gives derivative on measurement and conditional-integration
    anti-windup at +-k_limit. Default gains kp = 2 /N, ki = 2 /(N s), kd = 0.01 s/N (our
    choices: a 0.5 N error saturates K, as the FIS's output does at the universe edge).
    """

    name: str = "pid"

    def __init__(
        self,
        gains: PidGains | None = None,
        dt_s: float = 0.01,
        k_limit: float = 1.0,
        derivative_cutoff_hz: float | None = 20.0,
    ) -> None:
        if not (math.isfinite(k_limit) and k_limit > 0.0):
            raise ValueError(f"k_limit must be > 0, got {k_limit!r}")
        self.gains = PidGains(kp=2.0, ki=2.0, kd=0.01) if gains is None else gains
        self.law = PidLaw(self.gains, dt_s, -k_limit, k_limit, (), derivative_cutoff_hz)
        self.last_error_n = 0.0

    def reset(self) -> None:
        self.law.reset()
        self.last_error_n = 0.0

    def __call__(self, normal_force_n: float, target_force_n: float) -> float:
        f = _finite("normal_force_n", normal_force_n)
        error = _finite("target_force_n", target_force_n) - f
        self.last_error_n = -error  # eps_t = F_N - F_d, as the FIS sees it
        return float(self.law.update(np.float64(error), np.float64(f)))


#: `make_force_law` names.
FORCE_LAWS: tuple[str, ...] = ("fuzzy", "pid")


def make_force_law(name: str, dt_s: float = 0.01) -> ForceLaw:
    """A force law with default parameters by name ("fuzzy" or "pid")."""
    if name == "fuzzy":
        return FuzzyForceLaw(dt_s=dt_s)
    if name == "pid":
        return PidForceLaw(dt_s=dt_s)
    raise ValueError(f"unknown force law {name!r}; valid: {FORCE_LAWS}")


# ----- exploration velocity: the step size S_v -------------------------------------------
class MovingAverage:
    """Mean of the last `window` samples (fewer until the window fills); Algorithm 1 line 10."""

    def __init__(self, window: int = 10) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ValueError(f"window must be an int >= 1, got {window!r}")
        self.window = window
        self.reset()

    def reset(self) -> None:
        self._buffer: deque[float] = deque(maxlen=self.window)

    def update(self, x: float) -> float:
        self._buffer.append(_finite("sample", x))
        return float(sum(self._buffer) / len(self._buffer))


class OpenLoopStep:
    """Fixed S_v [mm] (open-loop velocity, Sec. 3.5 / Table 6: 0.15-0.95 mm)."""

    def __init__(self, step_mm: float = 0.45) -> None:
        self.step_mm = _finite("step_mm", step_mm)
        if self.step_mm < 0.0:
            raise ValueError(f"step_mm must be >= 0 mm, got {self.step_mm}")

    def reset(self) -> None:
        pass

    def update(self, position_mm: np.ndarray, time_s: float) -> float:
        return self.step_mm


class VelocityStepController:
    """Exploration velocity control, Algorithm 1 of the exploration paper.

    Each period: v_m = |P_t' - P_t| / (t' - t) [mm/s] from consecutive contact positions
    in {O}, smoothed by a 10-point moving average, eps_v = v_d - v_m, and
    S_v = kp eps_v + ki I + kd d(eps_v)/dt, clipped to [min_step_mm, max_step_mm].
    The first call returns the initial S_v (0.45 mm, Algorithm 1 line 1).

    Differences from Algorithm 1 (all ours, documented): the PID is `PidLaw` with the
    nominal period dt_s (v_m uses the measured t' - t), derivative on the measurement
    (no kick on the first period: Algorithm 1 starts eps_v = v_d), anti-windup at the
    step limits, and the integrator starts at the initial S_v instead of 0 so that the
    second step does not jump (bumpless start).

    Default gains kp = 0.02 s, ki = 0.2 (mm per mm/s per s), kd = 0 (our choices): in
    the paper's Table 6 the velocity is about 10 S_v per second, so the loop gain is
    about 0.2 proportional and 2 /s integral.
    """

    def __init__(
        self,
        target_velocity_mm_per_s: float = 5.0,
        gains: PidGains | None = None,
        dt_s: float = 0.01,
        initial_step_mm: float = 0.45,
        min_step_mm: float = 0.02,
        max_step_mm: float = 1.5,
        window: int = 10,
    ) -> None:
        self.target_velocity_mm_per_s = _finite(
            "target_velocity_mm_per_s", target_velocity_mm_per_s
        )
        if self.target_velocity_mm_per_s < 0.0:
            raise ValueError("target_velocity_mm_per_s must be >= 0")
        if not 0.0 <= min_step_mm <= initial_step_mm <= max_step_mm:
            raise ValueError(
                "need 0 <= min_step_mm <= initial_step_mm <= max_step_mm, got "
                f"{min_step_mm}, {initial_step_mm}, {max_step_mm}"
            )
        if min_step_mm == max_step_mm:
            raise ValueError("min_step_mm must be < max_step_mm")
        self.gains = PidGains(kp=0.02, ki=0.2, kd=0.0) if gains is None else gains
        self.initial_step_mm = float(initial_step_mm)
        self.law = PidLaw(self.gains, dt_s, min_step_mm, max_step_mm, (), None)
        self.filter = MovingAverage(window)
        self.reset()

    def reset(self) -> None:
        self.law.reset()
        self.law.integral = np.float64(self.initial_step_mm)
        self.filter.reset()
        self._previous: tuple[np.ndarray, float] | None = None
        self.step_mm = self.initial_step_mm
        self.velocity_mm_per_s = 0.0
        self.filtered_velocity_mm_per_s = 0.0

    def update(self, position_mm: np.ndarray, time_s: float) -> float:
        """S_v [mm] for the next position, from the contact position now and the time."""
        p = np.asarray(position_mm, dtype=np.float64).copy()
        t = _finite("time_s", time_s)
        if self._previous is None:
            self._previous = (p, t)
            return self.step_mm
        p0, t0 = self._previous
        if not t > t0:
            raise ValueError(f"time_s must increase, got {t} after {t0}")
        self.velocity_mm_per_s = float(np.linalg.norm(p - p0)) / (t - t0)
        v = self.filter.update(self.velocity_mm_per_s)
        self.filtered_velocity_mm_per_s = v
        error = self.target_velocity_mm_per_s - v
        self.step_mm = float(self.law.update(np.float64(error), np.float64(v)))
        self._previous = (p, t)
        return self.step_mm


class StepSource(Protocol):
    """Where S_v comes from: `OpenLoopStep` or `VelocityStepController`."""

    def reset(self) -> None: ...

    def update(self, position_mm: np.ndarray, time_s: float) -> float: ...


# ----- the controller ----------------------------------------------------------------------
@dataclass(frozen=True)
class ExplorationParams:
    """Parameters of Sec. 3.1-3.3 of the exploration paper.

    Attributes:
        target_force_n: F_d (Table 4 uses 0.2-0.7 N; Fig. 11 0.6 N).
        dt_s: control period (100 Hz, Sec. 2).
        kp_tangential: K_P of Table 2 (-1).
        tangent_sign: the sign of |F'_T| in beta' (-1 as printed in Table 2).
        min_tangential_force_n: floor under |F'_T| (0 in the paper; see module docstring).
        normal_angle_method: one of NORMAL_ANGLE_METHODS (Table 2: "radial").
        contact_threshold_n: theta_n of Sec. 3.1.
        k_limit: K is clipped to +-k_limit before Table 2 (None: not clipped); a finger
            whose action space bounds K (FingerExplore-v0: 1) sets it.
        step_range_mm: S_v is clipped to (low, high) [mm] before Table 2 (None: not).
    """

    target_force_n: float = 0.6
    dt_s: float = 0.01
    kp_tangential: float = -1.0
    tangent_sign: int = -1
    min_tangential_force_n: float = 0.0
    normal_angle_method: str = "radial"
    contact_threshold_n: float = 0.05
    k_limit: float | None = None
    step_range_mm: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("target_force_n", "dt_s", "kp_tangential", "min_tangential_force_n",
                     "contact_threshold_n"):  # fmt: skip
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if self.target_force_n <= 0.0 or self.dt_s <= 0.0:
            raise ValueError("target_force_n and dt_s must be > 0")
        if self.min_tangential_force_n < 0.0 or self.contact_threshold_n < 0.0:
            raise ValueError("min_tangential_force_n and contact_threshold_n must be >= 0")
        if self.tangent_sign not in (-1, 1):
            raise ValueError(f"tangent_sign must be -1 (Table 2) or +1, got {self.tangent_sign!r}")
        if self.normal_angle_method not in NORMAL_ANGLE_METHODS:
            raise ValueError(
                f"unknown normal_angle_method {self.normal_angle_method!r}; "
                f"valid: {NORMAL_ANGLE_METHODS}"
            )
        if self.k_limit is not None and not _finite("k_limit", self.k_limit) > 0.0:
            raise ValueError(f"k_limit must be > 0 or None, got {self.k_limit!r}")
        if self.step_range_mm is not None:
            lo, hi = (_finite("step_range_mm", v) for v in self.step_range_mm)
            if not 0.0 <= lo < hi:
                raise ValueError(f"step_range_mm must be (low, high) with 0 <= low < high, got {self.step_range_mm!r}")
            object.__setattr__(self, "step_range_mm", (lo, hi))


@dataclass(frozen=True)
class ContactReading:
    """What `ExplorationController` sees each period: the ICS outputs and P_now.

    Attributes:
        normal_force_n: |F_N| from the ICS (Sec. 3.2) [N]; 0 out of contact.
        tangential_force_n: |F_T| [N].
        normal_angle_rad: theta_N in {O} (Table 2, `normal_angle_rad`).
        position_mm: (2,) P_now, the contact point in {O} [mm].
        time_s: time of the reading [s] (Algorithm 1's t).
        law_force_n: the F_N the force law reads, where a caller hands it another
            rounding of the same number (FingerExplore-v0's float32 observation); None
            = `normal_force_n`. Table 2 always uses `normal_force_n`.
    """

    normal_force_n: float
    tangential_force_n: float
    normal_angle_rad: float
    position_mm: np.ndarray
    time_s: float
    law_force_n: float | None = None


@dataclass(frozen=True)
class ExplorationCommand:
    """One period's output: where to go next and why.

    Attributes:
        next_position_mm: (2,) P_next in {O} [mm] (Table 2).
        k: K used in Table 2 (after `ExplorationParams.k_limit`).
        step_mm: S_v used [mm] (after `ExplorationParams.step_range_mm`).
        alpha_rad: the guiding force's angle alpha in {O}.
        error_n: eps_t = F_N - F_d [N].
        correcting_force_n: |F'_N| = |K (F_N - F_d)| [N].
    """

    next_position_mm: np.ndarray
    k: float
    step_mm: float
    alpha_rad: float
    error_n: float
    correcting_force_n: float


class ExplorationController:
    """Sec. 3.1-3.5 of the exploration paper for one finger, one call per control period.

    ``controller(reading)`` takes a `ContactReading` (the ICS outputs |F_N|, |F_T|,
    theta_N and P_now in {O}), runs the force law (K) and the step source (S_v), and
    returns the `ExplorationCommand` of Table 2. ``steer(k, step_mm, reading)`` is Table 2
    alone, for K and S_v chosen elsewhere (an RL agent acting on FingerExplore-v0).
    `reset()` at the start of each exploration. Controllers see data, never the
    simulator.
    """

    def __init__(
        self,
        params: ExplorationParams | None = None,
        force_law: ForceLaw | None = None,
        step_source: StepSource | None = None,
    ) -> None:
        self.params = ExplorationParams() if params is None else params
        self.force_law = FuzzyForceLaw(dt_s=self.params.dt_s) if force_law is None else force_law
        self.step_source = OpenLoopStep() if step_source is None else step_source

    def reset(self) -> None:
        self.force_law.reset()
        self.step_source.reset()

    def __call__(self, reading: ContactReading) -> ExplorationCommand:
        law_force = reading.normal_force_n if reading.law_force_n is None else reading.law_force_n
        k = self.force_law(law_force, self.params.target_force_n)
        step_mm = self.step_source.update(reading.position_mm, reading.time_s)
        return self.steer(k, step_mm, reading)

    def steer(self, k: float, step_mm: float, reading: ContactReading) -> ExplorationCommand:
        """Table 2 for a given K and S_v (each clipped to the params' limits, if set)."""
        p = self.params
        if p.k_limit is not None:
            k = min(max(float(k), -p.k_limit), p.k_limit)
        if p.step_range_mm is not None:
            step_mm = min(max(float(step_mm), p.step_range_mm[0]), p.step_range_mm[1])
        nxt = next_position(
            reading.position_mm, reading.normal_angle_rad, k, reading.normal_force_n, p.target_force_n,
            reading.tangential_force_n, step_mm, p.kp_tangential, p.tangent_sign,
            p.min_tangential_force_n,
        )  # fmt: skip
        return ExplorationCommand(
            nxt.position_mm, float(k), float(step_mm), nxt.alpha_rad,
            reading.normal_force_n - p.target_force_n, nxt.correcting_force_n,
        )  # fmt: skip


# ----- metrics (Algorithm 2) -----------------------------------------------------------------
@dataclass(frozen=True)
class ExplorationMetrics:
    """mu_f, sigma_f, MSE (and mu_v, sigma_v) of one exploration, Algorithm 2.

    Attributes:
        mean_force_n, sd_force_n, mse_n2: over the stable samples.
        mean_velocity_mm_per_s, sd_velocity_mm_per_s: over the same samples (NaN if no
            velocities were given).
        first_stable_index: index of the first sample used (the end of the rising
            period), or 0 if the force never reached the band (then all samples count).
        settled: whether the force reached the band.
        samples: how many samples were used.
    """

    mean_force_n: float
    sd_force_n: float
    mse_n2: float
    mean_velocity_mm_per_s: float
    sd_velocity_mm_per_s: float
    first_stable_index: int
    settled: bool
    samples: int


def rising_end_index(
    normal_force_n: np.ndarray, target_force_n: float, settle_band_n: float = 0.05
) -> int | None:
    """First sample within settle_band_n of the target (the end of the rising period).

    Samples start at the first contact. None if the force never gets that close. The
    default band, 0.05 N, is our choice: about the SD the paper reports at 0.2-0.5 N.
    """
    f = np.asarray(normal_force_n, dtype=np.float64)
    if f.ndim != 1:
        raise ValueError(f"normal_force_n must be 1-D, got shape {f.shape}")
    if not settle_band_n > 0.0:
        raise ValueError(f"settle_band_n must be > 0 N, got {settle_band_n!r}")
    inside = np.flatnonzero(np.abs(f - target_force_n) <= settle_band_n)
    return int(inside[0]) if inside.size else None


def trailing_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Causal moving average: each sample is the mean of the last `window` (fewer at the start)."""
    x = np.asarray(x, dtype=np.float64)
    if isinstance(window, bool) or not isinstance(window, int) or window < 1:
        raise ValueError(f"window must be an int >= 1, got {window!r}")
    c = np.concatenate([[0.0], np.cumsum(x)])
    i = np.arange(1, x.size + 1)
    lo = np.maximum(i - window, 0)
    return (c[i] - c[lo]) / (i - lo)


def exploration_metrics(
    normal_force_n: np.ndarray,
    target_force_n: float,
    velocity_mm_per_s: np.ndarray | None = None,
    settle_band_n: float = 0.05,
    smooth_window: int = 1,
) -> ExplorationMetrics:
    """Algorithm 2's mu_f, sigma_f, MSE (and mu_v, sigma_v), rising period excluded.

    Algorithm 2 (line 14) smooths the stored force and velocity vectors "to get rid of the
    erroneous data" before the statistics, without naming the filter: `smooth_window`
    > 1 applies a trailing moving average of that many samples (the 10-point filter of
    Algorithm 1 is the natural reading; 1 = no smoothing) to the samples after the rising
    period. SDs are population SDs (ddof = 0), MSE = mean((F - F_d)^2) as in Algorithm 2.
    A run whose force never reaches the band keeps all its samples, so that Algorithm 3
    still sees how far off it was.
    """
    f = np.asarray(normal_force_n, dtype=np.float64)
    if f.ndim != 1 or f.size == 0:
        raise ValueError(f"normal_force_n must be a non-empty 1-D array, got shape {f.shape}")
    start = rising_end_index(f, target_force_n, settle_band_n)
    settled = start is not None
    start = start or 0
    used = trailing_mean(f[start:], smooth_window)
    if velocity_mm_per_s is not None:
        v = np.asarray(velocity_mm_per_s, dtype=np.float64)
        if v.shape != f.shape:
            raise ValueError(
                f"velocity_mm_per_s must match normal_force_n's shape {f.shape}, got {v.shape}"
            )
        v = trailing_mean(v[start:], smooth_window)
        mean_v, sd_v = float(v.mean()), float(v.std())
    else:
        mean_v = sd_v = math.nan
    return ExplorationMetrics(
        mean_force_n=float(used.mean()),
        sd_force_n=float(used.std()),
        mse_n2=float(np.mean((used - target_force_n) ** 2)),
        mean_velocity_mm_per_s=mean_v,
        sd_velocity_mm_per_s=sd_v,
        first_stable_index=int(start),
        settled=settled,
        samples=int(used.size),
    )
