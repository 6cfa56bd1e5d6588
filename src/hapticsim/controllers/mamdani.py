"""Mamdani force-correction FIS of Sec. 3.4 of the exploration paper, and Algorithm 3.

Inputs: the force error eps_t = |F_N|_m - |F_N|_d [N] (Table 1; positive: pressing too
hard) and its rate d(eps_t)/dt [N/s]; output: the coefficient K of Table 2 (negative:
leave the surface, positive: close in), scaled by alpha_k (Sec. 4.2).

  * Fuzzifier: three Gaussian labels per input (Figs. 6-7): negative / zero / positive at
    -0.5 / 0 / 0.5 N and -10 / 0 / 10 N/s; inputs are saturated to those universes.
  * Rule base: the 9 rules of Table 3 of the exploration paper.
  * Inference: Mamdani max-min (a rule fires with the min of its two memberships, each
    output label is clipped at the max over the rules that conclude it, the clipped
    labels are joined by max).
  * Defuzzifier: the centroid of Eq. 8 of the exploration paper over the output universe
    [-1, 1] (Fig. 8), with 7 Gaussian labels at -1, -0.7, -0.3, 0, 0.25, 0.6, 1.

The paper gives the label centres but not their widths; the sigmas below are our choices
(stated in `MamdaniParams`). The centroid is computed *exactly*, not on a sampled
universe: the aggregated set max_j min(w_j, G_j(z)) is piecewise a clip level w_j or one
Gaussian G_j(z), each piece integrates in closed form (erf for the Gaussian pieces), and
the pieces' ends are found in closed form:
  * equal output widths (the defaults; Algorithm 3 only moves centres): G_i >= G_j
    exactly left of the midpoint of c_i and c_j, so two labels' clipped sets swap order
    once, at a switch point t_ij, and each label wins on one interval (see `MamdaniFis`);
  * any widths: every candidate breakpoint (G_j(z) = w_i: z = c_j +- s_j sqrt(-2 ln w_i);
    G_i(z) = G_j(z): z = (c_i s_j -+ c_j s_i) / (s_j -+ s_i)) is sorted and the winning
    piece of each interval is found at its midpoint (slower, same answer).
The only error is floating-point rounding (~1e-15; tests check both paths against each
other and a 400k-point quadrature). A scalar call takes tens of microseconds; scikit-fuzzy's
Mamdani, which samples the universes, takes 10-30 ms here.

`adapt_params` is Algorithm 3 of the exploration paper (one adaptation step after an
exploration: shift the "close" output labels by delta_f = 0.1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
from scipy.special import erf

__all__ = [
    "INPUT_LABELS",
    "OUTPUT_LABELS",
    "CLOSE_LABELS",
    "TABLE3_RULES",
    "MamdaniParams",
    "MamdaniFis",
    "gaussian_membership",
    "mamdani_k",
    "adaptive_shift",
    "adapt_params",
]

#: Labels of both inputs (error and error rate), Figs. 6-7 of the exploration paper.
INPUT_LABELS: tuple[str, ...] = ("negative", "zero", "positive")
#: Output labels of K, Fig. 8 of the exploration paper, in order of their centres.
OUTPUT_LABELS: tuple[str, ...] = (
    "leave_large",
    "leave_medium",
    "leave_small",
    "stay",
    "close_small",
    "close_medium",
    "close_large",
)
#: The labels Algorithm 3 of the exploration paper shifts.
CLOSE_LABELS: tuple[str, ...] = ("close_small", "close_medium", "close_large")

#: Table 3 of the exploration paper: TABLE3_RULES[i][j] is the conclusion for error label
#: INPUT_LABELS[i] and rate label INPUT_LABELS[j] (the paper's table is transposed:
#: its columns are the error, its rows the rate).
TABLE3_RULES: tuple[tuple[str, ...], ...] = (
    # error negative (force too low): rate negative / zero / positive
    ("close_large", "close_medium", "close_small"),
    # error zero
    ("close_medium", "stay", "leave_medium"),
    # error positive (force too high)
    ("leave_small", "leave_medium", "leave_large"),
)


def _floats(name: str, value: Any, n: int) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in np.asarray(value, dtype=np.float64).ravel())
    except (TypeError, ValueError) as exc:
        raise TypeError(f"MamdaniParams.{name} must be a sequence of {n} numbers: {exc}") from exc
    if len(out) != n:
        raise ValueError(f"MamdaniParams.{name} must have {n} entries, got {len(out)}")
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"MamdaniParams.{name} must be finite, got {out}")
    return out


@dataclass(frozen=True)
class MamdaniParams:
    """Membership functions, rules and output scale of the FIS of Sec. 3.4.

    Centres come from Figs. 6-8 of the exploration paper; all sigmas are our choices
    (the paper shows the curves without numbers): the error's "zero" label is narrower
    (0.1 N) than its outer labels (0.2 N), matching the ranges of Table 3 (zero spans
    -0.2..0.2 N, i.e. +-2 sigma); the rate labels are 4 N/s wide; the output labels
    0.12 wide, so neighbours (0.25-0.4 apart) overlap near half height.

    Attributes:
        error_centres_n, error_sigmas_n: Gaussian labels INPUT_LABELS of eps_t [N].
        error_range_n: universe of eps_t [N]; inputs are clipped to it.
        rate_centres_n_per_s, rate_sigmas_n_per_s: labels of d(eps_t)/dt [N/s].
        rate_range_n_per_s: universe of the rate [N/s]; inputs are clipped to it.
        output_centres, output_sigmas: the 7 labels OUTPUT_LABELS of K (dimensionless);
            centres strictly increasing.
        output_range: universe of K over which Eq. 8 integrates.
        rules: 3 x 3 table of OUTPUT_LABELS, rows error label, columns rate label.
        alpha_k: output scale, K = alpha_k * z* (Sec. 4.2; 1 in the paper's experiments).
    """

    error_centres_n: tuple[float, ...] = (-0.5, 0.0, 0.5)
    error_sigmas_n: tuple[float, ...] = (0.2, 0.1, 0.2)
    error_range_n: tuple[float, float] = (-0.5, 0.5)
    rate_centres_n_per_s: tuple[float, ...] = (-10.0, 0.0, 10.0)
    rate_sigmas_n_per_s: tuple[float, ...] = (4.0, 4.0, 4.0)
    rate_range_n_per_s: tuple[float, float] = (-10.0, 10.0)
    output_centres: tuple[float, ...] = (-1.0, -0.7, -0.3, 0.0, 0.25, 0.6, 1.0)
    output_sigmas: tuple[float, ...] = (0.12,) * 7
    output_range: tuple[float, float] = (-1.0, 1.0)
    rules: tuple[tuple[str, ...], ...] = TABLE3_RULES
    alpha_k: float = 1.0

    def __post_init__(self) -> None:
        sizes = {
            "error_centres_n": 3, "error_sigmas_n": 3, "error_range_n": 2,
            "rate_centres_n_per_s": 3, "rate_sigmas_n_per_s": 3, "rate_range_n_per_s": 2,
            "output_centres": 7, "output_sigmas": 7, "output_range": 2,
        }  # fmt: skip
        for name, n in sizes.items():
            object.__setattr__(self, name, _floats(name, getattr(self, name), n))
        errors: list[str] = []
        for name in ("error_sigmas_n", "rate_sigmas_n_per_s", "output_sigmas"):
            if min(getattr(self, name)) <= 0.0:
                errors.append(f"{name} must all be > 0, got {getattr(self, name)}")
        for name in ("error_range_n", "rate_range_n_per_s", "output_range"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                errors.append(f"{name} must be (lower, upper) with lower < upper, got {(lo, hi)}")
        for name, labels in (
            ("error_centres_n", INPUT_LABELS),
            ("rate_centres_n_per_s", INPUT_LABELS),
            ("output_centres", OUTPUT_LABELS),
        ):
            c = getattr(self, name)
            for j in range(len(c) - 1):
                if not c[j] < c[j + 1]:
                    errors.append(
                        f"{name}: '{labels[j + 1]}' ({c[j + 1]:g}) must be above "
                        f"'{labels[j]}' ({c[j]:g})"
                    )
        if isinstance(self.alpha_k, bool) or not isinstance(self.alpha_k, (int, float)):
            raise TypeError(f"MamdaniParams.alpha_k must be a number, got {self.alpha_k!r}")
        object.__setattr__(self, "alpha_k", float(self.alpha_k))
        if not (math.isfinite(self.alpha_k) and self.alpha_k > 0.0):
            errors.append(f"alpha_k must be finite and > 0, got {self.alpha_k!r}")
        rules = tuple(tuple(str(label) for label in row) for row in self.rules)
        object.__setattr__(self, "rules", rules)
        if len(rules) != 3 or any(len(row) != 3 for row in rules):
            errors.append(
                f"rules must be a 3 x 3 table (rows error {INPUT_LABELS}, "
                f"columns rate {INPUT_LABELS})"
            )
        else:
            for i, row in enumerate(rules):
                for j, label in enumerate(row):
                    if label not in OUTPUT_LABELS:
                        errors.append(
                            f"rules[{INPUT_LABELS[i]}][{INPUT_LABELS[j]}] = {label!r} is not "
                            f"an output label; valid labels: {OUTPUT_LABELS}"
                        )
        if errors:
            raise ValueError("invalid MamdaniParams: " + "; ".join(errors))

    def output_centre(self, label: str) -> float:
        """Centre of one output label; the error lists the valid labels."""
        if label not in OUTPUT_LABELS:
            raise ValueError(f"unknown output label {label!r}; valid labels: {OUTPUT_LABELS}")
        return self.output_centres[OUTPUT_LABELS.index(label)]

    def shift_outputs(self, labels: Sequence[str], delta: float) -> MamdaniParams:
        """New params with the centres of `labels` moved by `delta` (order must survive)."""
        unknown = [label for label in labels if label not in OUTPUT_LABELS]
        if unknown:
            raise ValueError(f"unknown output labels {unknown}; valid labels: {OUTPUT_LABELS}")
        centres = list(self.output_centres)
        for label in labels:
            centres[OUTPUT_LABELS.index(label)] += float(delta)
        return replace(self, output_centres=tuple(centres))

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (lists, strings, floats) for JSON/TOML."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "rules":
                out[f.name] = [list(row) for row in value]
            elif isinstance(value, tuple):
                out[f.name] = list(value)
            else:
                out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MamdaniParams:
        """Inverse of `to_dict`; missing keys take the defaults, unknown keys are an error."""
        valid = {f.name for f in fields(cls)}
        unknown = set(data) - valid
        if unknown:
            raise ValueError(
                f"unknown MamdaniParams keys {sorted(unknown)}; valid keys: {sorted(valid)}"
            )
        kwargs = dict(data)
        if "rules" in kwargs:
            kwargs["rules"] = tuple(tuple(row) for row in kwargs["rules"])
        return cls(**kwargs)


def gaussian_membership(x: np.ndarray | float, centre: float, sigma: float) -> np.ndarray:
    """exp(-(x - c)^2 / (2 sigma^2)), the Gaussian label of Sec. 3.4 (Figs. 6-8)."""
    u = (np.asarray(x, dtype=np.float64) - centre) / sigma
    return np.exp(-0.5 * u * u)


# Clip levels at or below this count as "no rule concludes this label" in the general path
# (they never occur in practice: inputs are saturated to the universes, so memberships
# stay >= exp(-0.5 (range / sigma)^2)).
_TINY = 1e-300
_SQRT_HALF_PI = math.sqrt(math.pi / 2.0)
_SQRT_HALF = math.sqrt(0.5)


#: Scalar types that take the plain-Python path (anything else goes through numpy).
_SCALARS = frozenset({float, int, np.float64, np.float32, np.int64, np.int32})


class MamdaniFis:
    """The FIS of Sec. 3.4 compiled once; ``fis(error_n, rate_n_per_s)`` returns K.

    Inputs broadcast against each other (any shape); the output has their shape, a float
    for two scalars. K lies in alpha_k * output_range; K = 0 if no rule fires at all
    (only possible with memberships that underflow, never with the defaults).

    The centroid of Eq. 8 is exact on every path (see the module docstring):
      * equal output widths (the defaults; Algorithm 3 keeps them): each pair of output
        labels i < j has one switch point t_ij, left of which i's clipped set is the
        larger and right of which j's is (t_ij = max(m, c_i + s h_j) if w_j <= w_i,
        else min(m, c_j - s h_i), m the midpoint of the centres, h = sqrt(-2 ln w)).
        Label j thus wins on [max_i<j t_ij, min_k>j t_jk], where its clipped Gaussian
        is integrated in closed form. Scalar calls (and arrays of up to 4 inputs) run
        this in plain Python, larger arrays in numpy.
      * unequal widths: all candidate breakpoints (module docstring), sorted; about
        10x slower per call, still exact.
    """

    def __init__(self, params: MamdaniParams | None = None) -> None:
        self.params = MamdaniParams() if params is None else params
        if not isinstance(self.params, MamdaniParams):
            raise TypeError(f"params must be MamdaniParams, got {type(self.params).__name__}")
        p = self.params
        self._ec = np.array(p.error_centres_n)
        self._es = np.array(p.error_sigmas_n)
        self._rc = np.array(p.rate_centres_n_per_s)
        self._rs = np.array(p.rate_sigmas_n_per_s)
        self._oc = np.array(p.output_centres)
        self._os = np.array(p.output_sigmas)
        self._lo, self._hi = p.output_range
        # rule r = 3 i + j (error label i, rate label j) concludes output label _rule_out[r];
        # _rule_mask[r, l] is True where it does.
        self._rule_out = np.array(
            [OUTPUT_LABELS.index(p.rules[i][j]) for i in range(3) for j in range(3)]
        )
        self._rule_mask = np.zeros((9, 7), dtype=bool)
        self._rule_mask[np.arange(9), self._rule_out] = True
        self._rule_list = [(r // 3, r % 3, int(self._rule_out[r])) for r in range(9)]
        self._scalar_ranges = p.error_range_n + p.rate_range_n_per_s
        self._e_ck = [(c, 1.0 / s) for c, s in zip(p.error_centres_n, p.error_sigmas_n)]
        self._r_ck = [
            (c, 1.0 / s) for c, s in zip(p.rate_centres_n_per_s, p.rate_sigmas_n_per_s)
        ]
        s_min, s_max = float(self._os.min()), float(self._os.max())
        #: True when all output labels share one width: the fast exact path applies.
        self.equal_widths = s_max - s_min <= 1e-12 * s_max
        self._sigma = float(self._os.mean())
        c, s = self._oc, self._os
        i, j = np.triu_indices(7, k=1)
        self._pi, self._pj = i, j
        self._pair_mid = 0.5 * (c[i] + c[j])
        self._c_list = [float(v) for v in c]
        self._pairs = [
            (int(a), int(b), float(m), self._c_list[a], self._c_list[b])
            for a, b, m in zip(i, j, self._pair_mid, strict=True)
        ]
        self._scalar_consts = (
            self._sigma * _SQRT_HALF_PI, _SQRT_HALF / self._sigma, self._sigma**2
        )
        # General path: breakpoints that do not depend on the input, i.e. the universe
        # ends and the crossings of every pair of output Gaussians, clipped into it.
        ci, cj, si, sj = c[i], c[j], s[i], s[j]
        with np.errstate(divide="ignore", invalid="ignore"):
            plus = (ci * sj - cj * si) / (sj - si)  # (z - ci)/si = (z - cj)/sj
        minus = (ci * sj + cj * si) / (si + sj)  # (z - ci)/si = -(z - cj)/sj
        fixed = np.concatenate(([self._lo, self._hi], minus, plus[np.isfinite(plus)]))
        self._fixed = np.clip(fixed, self._lo, self._hi)
        self._c_rep = np.repeat(c, 7)  # c_j for each (gaussian j, level i) pair, j major
        self._inv_os = 1.0 / s

    # ----- fuzzifier and inference --------------------------------------------------
    def _clip_inputs(self, error_n, rate_n_per_s) -> tuple[np.ndarray, np.ndarray]:
        p = self.params
        e = np.asarray(error_n, dtype=np.float64)
        r = np.asarray(rate_n_per_s, dtype=np.float64)
        if np.isnan(e).any() or np.isnan(r).any():
            raise ValueError("error_n and rate_n_per_s must not be NaN")
        e = np.clip(e, *p.error_range_n)
        r = np.clip(r, *p.rate_range_n_per_s)
        return np.broadcast_arrays(e, r)

    def memberships(
        self, error_n: np.ndarray | float, rate_n_per_s: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Memberships of the (clipped) inputs in INPUT_LABELS, each shape (..., 3)."""
        e, r = self._clip_inputs(error_n, rate_n_per_s)
        me, mr = self._memberships(e.reshape(-1), r.reshape(-1))
        return me.reshape(e.shape + (3,)), mr.reshape(e.shape + (3,))

    def _memberships(self, e: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ue = (e[:, None] - self._ec) / self._es
        ur = (r[:, None] - self._rc) / self._rs
        return np.exp(-0.5 * ue * ue), np.exp(-0.5 * ur * ur)

    def label_activations(
        self, error_n: np.ndarray | float, rate_n_per_s: np.ndarray | float
    ) -> np.ndarray:
        """Clip level of each output label (max over its rules of the min), (..., 7)."""
        e, r = self._clip_inputs(error_n, rate_n_per_s)
        return self._activations(e.reshape(-1), r.reshape(-1)).reshape(e.shape + (7,))

    def _activations(self, e: np.ndarray, r: np.ndarray) -> np.ndarray:
        me, mr = self._memberships(e, r)
        firing = np.minimum(me[:, :, None], mr[:, None, :]).reshape(-1, 9)  # (N, 9), min AND
        # max over the rules concluding each label (0 for a label no rule concludes)
        return np.where(self._rule_mask, firing[:, :, None], 0.0).max(axis=1)

    def _activations_scalar(self, e: float, r: float) -> list[float]:
        e_lo, e_hi, r_lo, r_hi = self._scalar_ranges
        e = e_lo if e < e_lo else (e_hi if e > e_hi else e)
        r = r_lo if r < r_lo else (r_hi if r > r_hi else r)
        exp = math.exp
        me = [exp(-0.5 * ((e - c) * k) ** 2) for c, k in self._e_ck]
        mr = [exp(-0.5 * ((r - c) * k) ** 2) for c, k in self._r_ck]
        w = [0.0] * 7
        for i, j, label in self._rule_list:
            f = me[i] if me[i] < mr[j] else mr[j]
            if f > w[label]:
                w[label] = f
        return w

    # ----- exact centroid (Eq. 8) ---------------------------------------------------
    def centroid(self, activations: np.ndarray) -> np.ndarray:
        """Eq. 8 of the exploration paper for clip levels `activations` (..., 7).

        Returns z* (before alpha_k) of the aggregated set max_j min(w_j, G_j(z)) on the
        output universe, exactly; 0 where every activation is 0.
        """
        w = np.asarray(activations, dtype=np.float64)
        if w.shape[-1:] != (7,) or np.isnan(w).any() or (w < 0).any() or (w > 1).any():
            raise ValueError(f"activations must be in [0, 1] with shape (..., 7), got {w.shape}")
        flat = w.reshape(-1, 7)
        z = self._centroid_thresholds(flat) if self.equal_widths else self._centroid_general(flat)
        return z.reshape(w.shape[:-1])

    def _centroid_scalar(self, w: list[float]) -> float:
        """Equal-width exact centroid of one input in plain Python (see class docstring)."""
        sigma, c = self._sigma, self._c_list
        log, sqrt, erf_, exp = math.log, math.sqrt, math.erf, math.exp
        # half-width of each plateau (sigma h_j), inf for a label no rule concludes
        sh = [sigma * sqrt(-2.0 * log(x)) if x > 0.0 else math.inf for x in w]
        left = [self._lo] * 7
        right = [self._hi] * 7
        for i, j, mid, ci, cj in self._pairs:
            if w[j] <= w[i]:
                t = ci + sh[j]
                if t < mid:
                    t = mid
            else:
                t = cj - sh[i]
                if t > mid:
                    t = mid
            if t > left[j]:
                left[j] = t
            if t < right[i]:
                right[i] = t
        scale, k, var = self._scalar_consts
        area = moment = 0.0
        for j in range(7):
            p, q, wj = left[j], right[j], w[j]
            if q <= p or wj <= 0.0:
                continue
            cj = c[j]
            # [p, f0] left tail, [f0, f1] plateau, [f1, q] right tail
            f0 = cj - sh[j]
            f0 = p if f0 < p else (q if f0 > q else f0)
            f1 = cj + sh[j]
            f1 = p if f1 < p else (q if f1 > q else f1)
            a = wj * (f1 - f0)
            area += a
            moment += 0.5 * a * (f1 + f0)
            if f0 > p:
                u0, u1 = (p - cj) * k, (f0 - cj) * k
                a = scale * (erf_(u1) - erf_(u0))
                area += a
                moment += cj * a + var * (exp(-u0 * u0) - exp(-u1 * u1))
            if q > f1:
                u0, u1 = (f1 - cj) * k, (q - cj) * k
                a = scale * (erf_(u1) - erf_(u0))
                area += a
                moment += cj * a + var * (exp(-u0 * u0) - exp(-u1 * u1))
        return moment / area if area > 0.0 else 0.0

    def _centroid_thresholds(self, w: np.ndarray) -> np.ndarray:
        """Equal-width exact centroid, vectorised over inputs, w shape (N, 7)."""
        n = w.shape[0]
        sigma, c = self._sigma, self._oc
        lo, hi = self._lo, self._hi
        with np.errstate(divide="ignore"):
            h = np.sqrt(-2.0 * np.log(w))  # inf where w == 0
        wi, wj = w[:, self._pi], w[:, self._pj]
        t = np.where(
            wj <= wi,
            np.maximum(self._pair_mid, c[self._pi] + sigma * h[:, self._pj]),
            np.minimum(self._pair_mid, c[self._pj] - sigma * h[:, self._pi]),
        )  # (N, 21)
        table = np.full((n, 7, 7), -np.inf)
        table[:, self._pi, self._pj] = t
        p = np.clip(table.max(axis=1), lo, hi)  # left end of label j's winning set
        table[:] = np.inf
        table[:, self._pi, self._pj] = t
        q = np.maximum(np.clip(table.min(axis=2), lo, hi), p)  # right end
        zl, zr = c - sigma * h, c + sigma * h
        f0 = np.minimum(np.maximum(zl, p), q)
        f1 = np.minimum(np.maximum(zr, p), q)
        u = (np.stack((p, f0, f1, q)) - c) * (_SQRT_HALF / sigma)  # (4, N, 7)
        cdf = erf(u)
        gauss = np.exp(-(u * u))
        tails = (sigma * _SQRT_HALF_PI) * (cdf[1] - cdf[0] + cdf[3] - cdf[2])
        flat = np.where(w > 0.0, w * (f1 - f0), 0.0)
        area = (tails + flat).sum(axis=1)
        moment = (
            c * tails
            + (sigma * sigma) * (gauss[0] - gauss[1] + gauss[2] - gauss[3])
            + 0.5 * flat * (f1 + f0)
        ).sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(area > 0.0, moment / area, 0.0)

    def _centroid_general(self, w: np.ndarray) -> np.ndarray:
        """Exact centroid for any widths: sorted candidate breakpoints, w shape (N, 7)."""
        n = w.shape[0]
        lo, hi = self._lo, self._hi
        dead = ~(w > _TINY)  # labels no rule concludes contribute nothing
        log_w = np.log(np.where(dead, _TINY, w))  # (N, 7)
        half = np.sqrt(-2.0 * log_w)  # G_j(z) = w_i at z = c_j +- s_j half_i
        offs = (self._os[:, None] * half[:, None, :]).reshape(n, 49)
        nf = self._fixed.size
        z = np.empty((n, nf + 98))
        z[:, :nf] = self._fixed
        np.subtract(self._c_rep, offs, out=z[:, nf : nf + 49])
        np.add(self._c_rep, offs, out=z[:, nf + 49 :])
        np.minimum(z, hi, out=z)
        np.maximum(z, lo, out=z)
        z.sort(axis=1)
        a, b = z[:, :-1], z[:, 1:]  # (N, P) intervals between breakpoints
        width = b - a
        mid = a + 0.5 * width
        # The winning piece on each interval, compared in log space (log G_j = -u^2 / 2):
        # argmax_j min(log w_j, log G_j(mid)); dead labels never win.
        u = (mid[:, :, None] - self._oc) * self._inv_os
        log_pieces = np.minimum(-0.5 * (u * u), log_w[:, None, :])  # (N, P, 7)
        log_pieces[np.broadcast_to(dead[:, None, :], log_pieces.shape)] = -np.inf
        win = log_pieces.argmax(axis=2)  # (N, P)
        rows = win + (7 * np.arange(n))[:, None]
        flat = log_pieces.max(axis=2) >= log_w.ravel()[rows]  # on the clip level
        w_win = np.where(dead, 0.0, w).ravel()[rows]
        c_win, s_win = self._oc[win], self._os[win]
        # Gaussian pieces: area s sqrt(pi/2) [erf(u_b / sqrt 2) - erf(u_a / sqrt 2)],
        # moment c * area + s^2 (G(a) - G(b)), u = (z - c) / s.
        uab = (np.stack((a, b)) - c_win) / s_win  # (2, N, P)
        cdf = erf(_SQRT_HALF * uab)
        gauss = np.exp(-0.5 * (uab * uab))
        area_g = (_SQRT_HALF_PI * s_win) * (cdf[1] - cdf[0])
        moment_g = c_win * area_g + (s_win * s_win) * (gauss[0] - gauss[1])
        # Flat pieces: area w (b - a), moment w (b^2 - a^2) / 2 = area * mid.
        area_f = w_win * width
        area = np.where(flat, area_f, area_g).sum(axis=1)
        moment = np.where(flat, area_f * mid, moment_g).sum(axis=1)
        all_dead = dead.all(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(all_dead | ~(area > 0.0), 0.0, moment / area)

    def __call__(
        self, error_n: np.ndarray | float, rate_n_per_s: np.ndarray | float
    ) -> np.ndarray | float:
        """K = alpha_k z* (Eq. 8) for force errors [N] and their rates [N/s]."""
        if (
            self.equal_widths
            and type(error_n) in _SCALARS
            and type(rate_n_per_s) in _SCALARS
        ):
            e, r = float(error_n), float(rate_n_per_s)
            if e != e or r != r:
                raise ValueError("error_n and rate_n_per_s must not be NaN")
            w = self._activations_scalar(e, r)
            return self.params.alpha_k * self._centroid_scalar(w)
        e, r = self._clip_inputs(error_n, rate_n_per_s)
        shape = e.shape
        if self.equal_widths and e.size <= 4:  # a few inputs: the plain-Python path is faster
            alpha = self.params.alpha_k
            out = np.array(
                [
                    alpha * self._centroid_scalar(self._activations_scalar(float(x), float(y)))
                    for x, y in zip(e.ravel(), r.ravel(), strict=True)
                ]
            ).reshape(shape)
            return float(out) if out.ndim == 0 else out
        w = self._activations(e.reshape(-1), r.reshape(-1))
        if self.equal_widths:
            z = self._centroid_thresholds(w)
        else:
            z = self._centroid_general(w)
        out = (self.params.alpha_k * z).reshape(shape)
        return float(out) if out.ndim == 0 else out


def mamdani_k(
    error_n: np.ndarray | float,
    rate_n_per_s: np.ndarray | float,
    params: MamdaniParams | None = None,
) -> np.ndarray:
    """K of the FIS of Sec. 3.4 (Table 3 rules, Eq. 8 centroid) for one-off use.

    Build a `MamdaniFis` once instead when calling in a loop.
    """
    return MamdaniFis(params)(error_n, rate_n_per_s)


# ----- Algorithm 3: adaptive shifting of the "close" output labels -----------------------
def adaptive_shift(
    target_n: float,
    mean_force_n: float,
    mse_n2: float,
    sd_force_n: float,
    *,
    delta_f: float = 0.1,
    low_threshold_n: float = 0.05,
    high_threshold_n: float = 0.05,
    mse_threshold_n2: float = 0.005,
    sd_threshold_n: float = 0.2,
) -> float:
    """The shift of the "close" centres that Algorithm 3 of the exploration paper makes.

    +delta_f when the force was too low on average (F_d - mu_f > low_threshold_n,
    theta_1), -delta_f when too high (mu_f - F_d > high_threshold_n, theta_2), 0
    otherwise; either shift also needs MSE > mse_threshold_n2 (theta_e: the error is
    large) and sigma_f < sd_threshold_n (theta_sigma: the run was not too noisy for its
    mean to be trusted). Algorithm 3 prints both conditions as abs(F_d - mu_f) compared
    with theta_1 / theta_2; Sec. 4.2's text says the right shift is for a mean "too much
    smaller than the target" and the left shift for one "too much larger", which is the
    signed reading used here (the literal abs() would shift left when the mean is close
    to the target). The thresholds are our choices (the paper gives none): 0.05 N of mean
    offset, an MSE of 0.005 N^2 (about the paper's Table 4 average), and a noise guard of
    0.2 N SD, above the largest SD of Table 4 (0.13 N), so that only a run that went
    wrong (lost contact, slipped off) is not adapted on.
    """
    values = {
        "target_n": target_n, "mean_force_n": mean_force_n, "mse_n2": mse_n2,
        "sd_force_n": sd_force_n, "delta_f": delta_f, "low_threshold_n": low_threshold_n,
        "high_threshold_n": high_threshold_n, "mse_threshold_n2": mse_threshold_n2,
        "sd_threshold_n": sd_threshold_n,
    }  # fmt: skip
    for name, value in values.items():
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
    for name in ("mse_n2", "sd_force_n", "delta_f", "low_threshold_n", "high_threshold_n"):
        if values[name] < 0.0:
            raise ValueError(f"{name} must be >= 0, got {values[name]!r}")
    if mse_n2 <= mse_threshold_n2 or sd_force_n >= sd_threshold_n:
        return 0.0
    if target_n - mean_force_n > low_threshold_n:
        return delta_f
    if mean_force_n - target_n > high_threshold_n:
        return -delta_f
    return 0.0


def adapt_params(
    params: MamdaniParams,
    target_n: float,
    mean_force_n: float,
    mse_n2: float,
    sd_force_n: float,
    **thresholds: float,
) -> MamdaniParams:
    """One step of Algorithm 3 of the exploration paper: params for the next exploration.

    Moves the centres of CLOSE_LABELS by `adaptive_shift(...)` (keyword `thresholds` are
    passed on: delta_f, low_threshold_n, high_threshold_n, mse_threshold_n2,
    sd_threshold_n). A shift that would put "close_small" at or below "stay", or
    "close_large" beyond the output universe's upper end plus delta_f, is not made:
    the params come back unchanged (the adaptation has reached its limit).
    """
    if not isinstance(params, MamdaniParams):
        raise TypeError(f"params must be MamdaniParams, got {type(params).__name__}")
    shift = adaptive_shift(target_n, mean_force_n, mse_n2, sd_force_n, **thresholds)
    if shift == 0.0:
        return params
    stay = params.output_centre("stay")
    new_small = params.output_centre("close_small") + shift
    new_large = params.output_centre("close_large") + shift
    if new_small <= stay or new_large > params.output_range[1] + abs(shift) + 1e-12:
        return params
    return params.shift_outputs(CLOSE_LABELS, shift)
