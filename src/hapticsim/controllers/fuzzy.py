"""Zero-order Sugeno gain scheduler of Sec. III-A of the AR10 paper.

Inputs per finger: the force error e_f = F_ref - |f| [N] and the force rate df/dt [N/s];
output: the closure gain K [rad/s per unit sigma] of Eq. 5/9. Triangular memberships
(Eq. 12), product firing (Eq. 13), normalisation (Eq. 14) and a weighted sum of the rule
outputs (Eq. 15).

Parameterisation of the 11-vector M of Eq. 16 (our design; the paper does not spell it
out). Each input is covered by a *strong partition* ("Ruspini partition") of triangles
fixed by its ordered peaks p_0 < ... < p_{n-1}: label j is the triangle
(a, b, c) = (p_{j-1}, p_j, p_{j+1}), and the two end labels are shoulders that stay at 1
beyond their peaks. In such a partition the start point of a label is its left
neighbour's peak and its end point the right neighbour's peak, so the 5 + 3 numbers the
paper names as a/c points of M_ef and M_df determine every triangle, and we store them
as peaks. Memberships sum to 1 at every input, including far outside the universes, so
the firing sum of Eq. 14 is never 0. The 3 numbers M_K are the peaks of the output
labels (very low, medium, very high); in a zero-order Sugeno system only these peaks
matter, and they are the rule outputs z_go of Eq. 15.

The search box of `FuzzyParams.bounds()` gives each entry of M its own interval, and the
intervals are disjoint and separated by at least the minimum spacing, so every point of
the box is a valid (ordered, non-degenerate) FIS and `FuzzyParams.repair()` (clip to
the box) can never produce a broken one.

With a strong partition and product AND the output is the bilinear interpolation of the
rule table's outputs over the grid of peaks, so K is continuous and lies between the
smallest and largest output peak.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

__all__ = [
    "EF_LABELS",
    "DF_LABELS",
    "K_LABELS",
    "DEFAULT_RULES",
    "MIN_SPACING",
    "FuzzyParams",
    "SugenoFis",
    "RateEstimator",
    "FuzzyController",
    "triangular_membership",
    "partition_memberships",
    "sugeno_gain",
]

#: Labels of the force error e_f = F_ref - |f| (negative: force above the reference).
EF_LABELS: tuple[str, ...] = ("large_neg", "negative", "zero", "positive", "large_pos")
#: Labels of the force rate df/dt.
DF_LABELS: tuple[str, ...] = ("falling", "steady", "rising")
#: Labels of the output gain K.
K_LABELS: tuple[str, ...] = ("very_low", "medium", "very_high")

#: Rule table: DEFAULT_RULES[g][o] is the output label for error label g and rate label o.
#: Rows follow EF_LABELS, columns DF_LABELS (falling, steady, rising).
DEFAULT_RULES: tuple[tuple[str, ...], ...] = (
    # large_neg, far above the reference: the person must open. Falling or steady ->
    # medium, so the opening command acts promptly without slamming the force to zero;
    # rising (still squeezing) -> very low, to stop the overshoot from growing.
    ("medium", "medium", "very_low"),
    # negative, a little above: falling means the force is already coming back -> very
    # low (no undershoot); steady -> medium (let the person open); rising -> very low.
    ("very_low", "medium", "very_low"),
    # zero, on target: very low whatever the rate, for fine regulation and a steady hold.
    ("very_low", "very_low", "very_low"),
    # positive, a little below: falling or steady -> medium, so closing a bit is felt;
    # rising -> very low, because the force is already heading into the target.
    ("medium", "medium", "very_low"),
    # large_pos, far below (free air or first touch): falling or steady -> very high,
    # approach fast; rising (contact is building) -> medium, to start braking.
    ("very_high", "very_high", "medium"),
)

#: Smallest gap between consecutive peaks of each group for a valid FIS
#: (error [N], rate [N/s], gain [rad/s per unit sigma]).
MIN_SPACING: dict[str, float] = {"m_ef": 0.01, "m_df": 0.05, "m_k": 0.01}

_GROUPS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("m_ef", EF_LABELS, "N"),
    ("m_df", DF_LABELS, "N/s"),
    ("m_k", K_LABELS, "rad/s per unit sigma"),
)

# Search box of M, one interval per entry: disjoint and at least MIN_SPACING apart, so
# that every point inside is valid. Errors span about +-1.2 N (references 0.8-1.2 N,
# forces 0-2 N), rates about +-5 N/s, gains [0, 1] rad/s per unit sigma. In contact the
# AR10 model's grasp stiffness (~56 N/rad) makes a person with ~0.3-0.45 s of loop delay
# stable only below ~0.1 rad/s per unit sigma, so "very low" and "medium" live there
# and only "very high" (free air, far from contact) reaches the free-closing speed.
_LOWER = (-1.20, -0.25, -0.02, 0.04, 0.55, -5.0, -0.1, 0.2, 0.00, 0.095, 0.47)
_UPPER = (-0.30, -0.04, 0.02, 0.50, 1.20, -0.2, 0.1, 5.0, 0.08, 0.45, 1.00)

_DEFAULT_EF = (-0.5, -0.12, 0.0, 0.2, 0.8)
_DEFAULT_DF = (-1.5, 0.0, 1.5)
_DEFAULT_K = (0.03, 0.12, 1.0)

_SIZES = (len(EF_LABELS), len(DF_LABELS), len(K_LABELS))
_N_M = sum(_SIZES)


def _group_errors(
    name: str, values: Sequence[float], labels: Sequence[str], unit: str
) -> list[str]:
    errors = []
    if len(values) != len(labels):
        return [f"{name} must have {len(labels)} entries ({', '.join(labels)}), got {len(values)}"]
    if not all(math.isfinite(v) for v in values):
        return [f"{name} must be finite, got {list(values)}"]
    gap = MIN_SPACING[name]
    for j in range(len(values) - 1):
        if values[j + 1] - values[j] < gap:
            errors.append(
                f"{name}: peak '{labels[j + 1]}' ({values[j + 1]:g} {unit}) must exceed "
                f"'{labels[j]}' ({values[j]:g} {unit}) by at least {gap:g} {unit}"
            )
    if name == "m_k" and values[0] < 0.0:
        errors.append(f"m_k: gains must be >= 0, got '{labels[0]}' = {values[0]:g}")
    return errors


def _split(vector: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n_ef, n_df, _ = _SIZES
    return vector[:n_ef], vector[n_ef : n_ef + n_df], vector[n_ef + n_df :]


@dataclass(frozen=True)
class FuzzyParams:
    """The 11 membership parameters M of Eq. 16 of the AR10 paper plus the rule table.

    Attributes:
        m_ef: peaks of the error labels EF_LABELS, strictly increasing [N].
        m_df: peaks of the rate labels DF_LABELS, strictly increasing [N/s].
        m_k: output peaks z of K_LABELS, strictly increasing, >= 0 [rad/s per unit sigma].
        rules: 5 x 3 table of K_LABELS names, rows EF_LABELS, columns DF_LABELS.

    Consecutive peaks must differ by at least MIN_SPACING. Defaults are our choices for
    the tripod task (references 0.8-1.2 N, 50 Hz control).
    """

    m_ef: tuple[float, ...] = _DEFAULT_EF
    m_df: tuple[float, ...] = _DEFAULT_DF
    m_k: tuple[float, ...] = _DEFAULT_K
    rules: tuple[tuple[str, ...], ...] = DEFAULT_RULES

    def __post_init__(self) -> None:
        errors: list[str] = []
        for name, labels, unit in _GROUPS:
            try:
                values = tuple(
                    float(v) for v in np.asarray(getattr(self, name), dtype=float).ravel()
                )
            except (TypeError, ValueError) as exc:
                raise TypeError(f"FuzzyParams.{name} must be a sequence of numbers: {exc}") from exc
            object.__setattr__(self, name, values)
            errors += _group_errors(name, values, labels, unit)
        rules = tuple(tuple(str(label) for label in row) for row in self.rules)
        object.__setattr__(self, "rules", rules)
        if len(rules) != len(EF_LABELS) or any(len(row) != len(DF_LABELS) for row in rules):
            errors.append(
                f"rules must be a {len(EF_LABELS)} x {len(DF_LABELS)} table "
                f"(rows {EF_LABELS}, columns {DF_LABELS})"
            )
        else:
            for g, row in enumerate(rules):
                for o, label in enumerate(row):
                    if label not in K_LABELS:
                        errors.append(
                            f"rules[{EF_LABELS[g]}][{DF_LABELS[o]}] = {label!r} is not an "
                            f"output label; valid labels: {K_LABELS}"
                        )
        if errors:
            raise ValueError("invalid FuzzyParams: " + "; ".join(errors))

    # ----- the vector M of Eq. 16 -------------------------------------------------
    def to_vector(self) -> np.ndarray:
        """M = [M_ef, M_df, M_K] of Eq. 16, shape (11,)."""
        return np.array(self.m_ef + self.m_df + self.m_k, dtype=np.float64)

    @classmethod
    def from_vector(
        cls, m: Sequence[float] | np.ndarray, rules: tuple[tuple[str, ...], ...] = DEFAULT_RULES
    ) -> FuzzyParams:
        """Build from M of Eq. 16 (shape (11,)); raises ValueError if M is not valid."""
        vector = cls._as_vector(m)
        m_ef, m_df, m_k = _split(vector)
        return cls(tuple(m_ef), tuple(m_df), tuple(m_k), rules)

    @staticmethod
    def bounds() -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the search box for M, each shape (11,).

        Every point of the box is a valid FIS (see the module docstring).
        """
        return np.array(_LOWER, dtype=np.float64), np.array(_UPPER, dtype=np.float64)

    @staticmethod
    def validation_errors(m: Sequence[float] | np.ndarray) -> list[str]:
        """Reasons why M is not a valid FIS (empty list when valid); bounds not required."""
        vector = np.asarray(m, dtype=np.float64).ravel()
        if vector.shape != (_N_M,):
            return [
                f"M must have {_N_M} entries (5 error, 3 rate, 3 gain peaks), got {vector.size}"
            ]
        errors: list[str] = []
        for (name, labels, unit), part in zip(_GROUPS, _split(vector), strict=True):
            errors += _group_errors(name, tuple(part.tolist()), labels, unit)
        return errors

    @classmethod
    def is_valid(cls, m: Sequence[float] | np.ndarray) -> bool:
        """True when M is ordered, non-degenerate and finite (inside the box or not)."""
        return not cls.validation_errors(m)

    @classmethod
    def in_bounds(cls, m: Sequence[float] | np.ndarray) -> bool:
        """True when M lies inside the search box of `bounds()`."""
        vector = cls._as_vector(m)
        lower, upper = cls.bounds()
        return bool(np.all(vector >= lower) and np.all(vector <= upper))

    @classmethod
    def repair(cls, m: Sequence[float] | np.ndarray) -> np.ndarray:
        """Project M onto the search box, which yields a valid FIS for any input.

        NaN entries are replaced by the default parameters, +-inf go to the box corners,
        everything else is clipped (the Euclidean projection onto the box).
        """
        vector = cls._as_vector(m).copy()
        nan = np.isnan(vector)
        vector[nan] = cls().to_vector()[nan]
        lower, upper = cls.bounds()
        return np.clip(vector, lower, upper)

    @staticmethod
    def _as_vector(m: Sequence[float] | np.ndarray) -> np.ndarray:
        vector = np.asarray(m, dtype=np.float64)
        if vector.shape != (_N_M,):
            raise ValueError(
                f"M must have shape ({_N_M},) = 5 error peaks [N], 3 rate peaks [N/s], "
                f"3 gain peaks; got shape {vector.shape}"
            )
        return vector

    # ----- JSON / TOML --------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain dict (lists and strings) for JSON/TOML."""
        return {
            "m_ef": list(self.m_ef),
            "m_df": list(self.m_df),
            "m_k": list(self.m_k),
            "rules": [list(row) for row in self.rules],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FuzzyParams:
        """Inverse of `to_dict`; ``rules`` may be omitted (default table)."""
        valid = {f.name for f in fields(cls)}
        unknown = set(data) - valid
        if unknown:
            raise ValueError(
                f"unknown FuzzyParams keys {sorted(unknown)}; valid keys: {sorted(valid)}"
            )
        kwargs = dict(data)
        if "rules" in kwargs:
            kwargs["rules"] = tuple(tuple(row) for row in kwargs["rules"])
        return cls(**kwargs)

    @property
    def rule_indices(self) -> np.ndarray:
        """Rule table as indices into K_LABELS, shape (5, 3)."""
        return np.array([[K_LABELS.index(label) for label in row] for row in self.rules])


def triangular_membership(x: np.ndarray | float, a: float, b: float, c: float) -> np.ndarray:
    """Eq. 12 of the AR10 paper: max(min((x - a)/(b - a), (c - x)/(c - b)), 0), a < b < c."""
    x = np.asarray(x, dtype=np.float64)
    return np.maximum(np.minimum((x - a) / (b - a), (c - x) / (c - b)), 0.0)


def _partition_triangles(peaks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, c) of each label of the strong partition with these peaks.

    The end labels' outer points are mirrored across their peaks; they never act
    once inputs are clamped to [p_0, p_{n-1}], which is what makes those labels shoulders.
    """
    b = np.asarray(peaks, dtype=np.float64)
    a = np.concatenate(([2.0 * b[0] - b[1]], b[:-1]))
    c = np.concatenate((b[1:], [2.0 * b[-1] - b[-2]]))
    return a, b, c


def partition_memberships(x: np.ndarray | float, peaks: Sequence[float] | np.ndarray) -> np.ndarray:
    """Memberships of x in each label of a shouldered strong partition, shape x.shape + (n,).

    Eq. 12 of the AR10 paper evaluated at x clamped to the outer peaks, so the end
    labels are 1 beyond their peaks and the memberships always sum to 1.
    """
    a, b, c = _partition_triangles(np.asarray(peaks, dtype=np.float64))
    xc = np.clip(np.asarray(x, dtype=np.float64), b[0], b[-1])[..., None]
    return np.maximum(np.minimum((xc - a) / (b - a), (c - xc) / (c - b)), 0.0)


class SugenoFis:
    """The FIS of Sec. III-A compiled to arrays once, for the hot path.

    `fis(error_n, rate_n_per_s)` broadcasts any shapes and returns K of Eq. 15. Both
    inputs' memberships are evaluated in one pass over 8 columns (5 error labels, then
    3 rate labels). Each edge of Eq. 12 is precomputed as slope * x + offset; a
    shoulder is the limit of Eq. 12 with its outer point at infinity, where that edge
    becomes the constant 1 (slope 0, offset 1).
    """

    def __init__(self, params: FuzzyParams) -> None:
        if not isinstance(params, FuzzyParams):
            raise TypeError(f"params must be FuzzyParams, got {type(params).__name__}")
        self.params = params
        edges = []  # per input: slope and offset of the rising and the falling edge
        for peaks in (params.m_ef, params.m_df):
            a, b, c = _partition_triangles(np.asarray(peaks))
            # (x - a)/(b - a) and (c - x)/(c - b) of Eq. 12 as slope * x + offset.
            s_up, o_up = 1.0 / (b - a), -a / (b - a)
            s_down, o_down = -1.0 / (c - b), c / (c - b)
            s_up[0], o_up[0] = 0.0, 1.0  # left shoulder: a -> -inf
            s_down[-1], o_down[-1] = 0.0, 1.0  # right shoulder: c -> +inf
            edges.append((s_up, o_up, s_down, o_down))
        self._s_up, self._o_up, self._s_down, self._o_down = (
            np.concatenate(parts) for parts in zip(*edges, strict=True)
        )
        self._n_ef = len(params.m_ef)
        self._e_range = (params.m_ef[0], params.m_ef[-1])
        self._r_range = (params.m_df[0], params.m_df[-1])
        # z_go of Eq. 15: the peak of the output label each rule points to, shape (5, 3).
        self._z = np.asarray(params.m_k)[params.rule_indices]
        self._z_and_one = np.stack((self._z.ravel(), np.ones(self._z.size)), axis=1)
        # For `_gain_1d`: both edges of Eq. 12 as the rows of one (2, 8) slope/offset pair.
        self._edge_slopes = np.stack((self._s_up, self._s_down))
        self._edge_offsets = np.stack((self._o_up, self._o_down))
        self._buffers: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def _inputs(
        self, error_n: np.ndarray | float, rate_n_per_s: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        # Clamping to the outer peaks changes no membership (shoulders are flat there)
        # and keeps +-inf out of slope * x.
        e, r = np.broadcast_arrays(
            np.clip(np.asarray(error_n, dtype=np.float64), *self._e_range),
            np.clip(np.asarray(rate_n_per_s, dtype=np.float64), *self._r_range),
        )
        return e, r

    def memberships(
        self, error_n: np.ndarray | float, rate_n_per_s: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 12 memberships: (mu_ef, mu_df) of shapes broadcast + (5,) and + (3,)."""
        mu = self._memberships(*self._inputs(error_n, rate_n_per_s))
        return mu[..., : self._n_ef], mu[..., self._n_ef :]

    def _memberships(self, e: np.ndarray, r: np.ndarray) -> np.ndarray:
        # Finite inputs only (see _inputs).
        x = np.empty(e.shape + (self._s_up.size,))
        x[..., : self._n_ef] = e[..., None]
        x[..., self._n_ef :] = r[..., None]
        rising = x * self._s_up
        rising += self._o_up
        x *= self._s_down
        x += self._o_down
        np.minimum(rising, x, out=rising)
        return np.maximum(rising, 0.0, out=rising)

    def firing_strengths(
        self, error_n: np.ndarray | float, rate_n_per_s: np.ndarray | float
    ) -> np.ndarray:
        """w_go of Eq. 13 (product of the two memberships), shape broadcast + (5, 3)."""
        mu_e, mu_r = self.memberships(error_n, rate_n_per_s)
        return mu_e[..., :, None] * mu_r[..., None, :]

    def _gain(self, e: np.ndarray, r: np.ndarray) -> np.ndarray:
        mu = self._memberships(e, r)
        mu_e, mu_r = mu[..., : self._n_ef], mu[..., self._n_ef :]
        w = mu_e[..., :, None] * mu_r[..., None, :]  # Eq. 13
        # One product gives both double sums: column 0 is sum_go w_go z_go (Eq. 15
        # before normalising), column 1 is sum_go w_go (the Eq. 14 denominator).
        sums = w.reshape(w.shape[:-2] + (self._z_and_one.shape[0],)) @ self._z_and_one
        return sums[..., 0] / sums[..., 1]

    def _gain_1d(self, e: np.ndarray, r: np.ndarray) -> np.ndarray:
        """`_gain` for finite 1-D e and r of one length (a controller's fingers).

        The same arithmetic as `_gain` (bit for bit) with fewer, preallocated operations:
        both edges of Eq. 12 for both inputs are evaluated as one (n, 2, 8) block.
        """
        n = e.shape[0]
        buffers = self._buffers.get(n)
        if buffers is None:
            buffers = (np.empty((n, 2, self._s_up.size)), np.empty((n, self._s_up.size)),
                       np.empty((n, self._n_ef, self._s_up.size - self._n_ef)))
            self._buffers[n] = buffers
        x, mu, w = buffers
        n_ef = self._n_ef
        x[:, :, :n_ef] = e[:, None, None]
        x[:, :, n_ef:] = r[:, None, None]
        x *= self._edge_slopes  # Eq. 12: (x - a)/(b - a) and (c - x)/(c - b) ...
        x += self._edge_offsets
        np.minimum(x[:, 0], x[:, 1], out=mu)  # ... min of the two edges, floored at 0
        np.maximum(mu, 0.0, out=mu)
        np.multiply(mu[:, :n_ef, None], mu[:, None, n_ef:], out=w)  # Eq. 13
        sums = w.reshape(n, -1) @ self._z_and_one  # Eq. 15 numerator, Eq. 14 denominator
        return sums[:, 0] / sums[:, 1]

    def __call__(self, error_n: np.ndarray | float, rate_n_per_s: np.ndarray | float) -> np.ndarray:
        """K of Eq. 15: the normalised (Eq. 14) product firings (Eq. 13) weighting z_go.

        NaN inputs give NaN; +-inf are handled by the shoulders. The firing sum is 1 up
        to rounding everywhere, so the normalisation never divides by 0.
        """
        return self._gain(*self._inputs(error_n, rate_n_per_s))


def sugeno_gain(
    error_n: np.ndarray | float, rate_n_per_s: np.ndarray | float, params: FuzzyParams
) -> np.ndarray:
    """Gain K [rad/s per unit sigma] of the FIS of Sec. III-A (Eq. 12-15), any shape.

    error_n is F_ref - |f| [N], rate_n_per_s is d|f|/dt [N/s]; they broadcast.
    """
    return SugenoFis(params)(error_n, rate_n_per_s)


class RateEstimator:
    """Backward-difference derivative of a sampled signal, optionally low-passed.

    raw_k = (x_k - x_{k-1}) / dt_s; with a cutoff f_c the estimate is the backward-Euler
    first-order low-pass y_k = y_{k-1} + beta (raw_k - y_{k-1}),
    beta = dt_s / (dt_s + 1 / (2 pi f_c)), so a ramp of slope r gives
    y_k = r (1 - (1 - beta)^k) after k differences. The first sample has no history
    and gives 0. Differentiating sensor noise at 50 Hz is what the filter is for.
    """

    def __init__(
        self, dt_s: float, cutoff_hz: float | None = None, shape: tuple[int, ...] = (3,)
    ) -> None:
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
        if cutoff_hz is not None and not (math.isfinite(cutoff_hz) and cutoff_hz > 0.0):
            raise ValueError(f"cutoff_hz must be > 0 Hz or None (no filter), got {cutoff_hz!r}")
        self.dt_s = float(dt_s)
        self.cutoff_hz = cutoff_hz
        self.beta = 1.0 if cutoff_hz is None else dt_s / (dt_s + 1.0 / (2.0 * math.pi * cutoff_hz))
        self.shape = tuple(shape)
        self._keep = 1.0 - self.beta
        self._scale = self.beta / self.dt_s
        self.reset()

    def reset(self) -> None:
        """Forget the history: the next sample gives a rate of 0."""
        self._previous: np.ndarray | None = None
        self._rate = np.zeros(self.shape)

    @property
    def rate(self) -> np.ndarray:
        """The latest estimate (a copy)."""
        return self._rate.copy()

    @property
    def previous(self) -> np.ndarray | None:
        """The latest sample (a copy), None before the first."""
        return None if self._previous is None else self._previous.copy()

    def update(self, x: np.ndarray) -> np.ndarray:
        """Feed one sample (shape `shape`); returns the new rate estimate (a copy)."""
        return self._update(np.asarray(x, dtype=np.float64)).copy()

    def _update(self, x: np.ndarray) -> np.ndarray:
        # Returns the internal state array itself; callers must not modify it.
        if self._previous is None:
            self._previous = np.array(x, dtype=np.float64)
            if self._previous.shape != self.shape:
                raise ValueError(
                    f"samples must have shape {self.shape}, got {self._previous.shape}"
                )
            return self._rate
        # y += beta (raw - y), written as y = (1 - beta) y + (beta / dt) (x - x_prev).
        step = np.subtract(x, self._previous)
        step *= self._scale
        self._rate *= self._keep
        self._rate += step
        self._previous[...] = x
        return self._rate


class FuzzyController:
    """`ForceController` scheduling K_T, K_I, K_M with the FIS of Sec. III-A.

    Per finger: e_f = F_ref - |f| and df/dt from a `RateEstimator` (backward difference
    at the fixed ``dt_s``, low-passed at ``rate_cutoff_hz``; default 5 Hz, one fifth of
    the 25 Hz Nyquist rate at 50 Hz; None disables the filter). A non-finite force
    reading freezes its finger (gain 0, like the "otherwise" branch of Eq. 10) and the
    rate estimator holds that finger's last force, so its rate decays towards 0.
    A non-finite reference is a ValueError.
    """

    name: str = "fuzzy"

    def __init__(
        self,
        params: FuzzyParams | None = None,
        dt_s: float = 0.02,
        rate_cutoff_hz: float | None = 5.0,
    ) -> None:
        self.params = FuzzyParams() if params is None else params
        self.fis = SugenoFis(self.params)
        self.dt_s = float(dt_s)
        self.rate_estimator = RateEstimator(dt_s, rate_cutoff_hz, shape=(3,))

    def reset(self) -> None:
        """Clear the rate estimate."""
        self.rate_estimator.reset()

    @property
    def last_rate_n_per_s(self) -> np.ndarray:
        """The rate estimate used by the latest call [N/s], shape (3,)."""
        return self.rate_estimator.rate

    def __call__(self, reference_n: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        """Gains K_T, K_I, K_M [rad/s per unit sigma] from references and |f| [N], (3,)."""
        reference = reference_n
        if not (type(reference) is np.ndarray and reference.dtype == np.float64):
            reference = np.asarray(reference_n, dtype=np.float64)
        force = force_n
        if not (type(force) is np.ndarray and force.dtype == np.float64):
            force = np.asarray(force_n, dtype=np.float64)
        if force.shape != (3,) or reference.shape not in ((3,), ()):
            raise ValueError(
                f"reference_n and force_n must have shape (3,) (thumb, index, middle), "
                f"got {reference.shape} and {force.shape}"
            )
        if not all(map(math.isfinite, reference.ravel().tolist())):
            raise ValueError(f"reference_n must be finite, got {reference.tolist()}")
        if all(map(math.isfinite, force.tolist())):
            rate = self.rate_estimator._update(force)
            return self.fis._gain_1d(reference - force, rate)
        finite = np.isfinite(force)
        previous = self.rate_estimator.previous
        held = np.where(finite, force, previous if previous is not None else 0.0)
        rate = self.rate_estimator._update(held)
        gains = self.fis._gain(np.broadcast_to(reference - held, (3,)), rate)
        return np.where(finite, gains, 0.0)
