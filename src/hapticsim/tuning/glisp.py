"""GLISp: global optimization from pairwise preferences, Sec. III-B of the AR10 paper.

The person never reports a number, only whether the second of two rounds was better,
equal or worse (Eq. 17). GLISp (Bemporad & Piga 2021) turns the answers into an RBF
surrogate J (Eq. 19) whose weights satisfy the preferences up to slacks (Eq. 20-21),
and picks the next parameter vector by minimising J normalised by its range over the
samples, minus an inverse-distance exploration bonus (Eq. 23-26). Each new sample is
compared with the best one so far, which it replaces when preferred.

Our choices, where the paper leaves them open:

- Scaling. Every variable is mapped to [-1, 1] by the search box, x_s = 2 (x - lo) /
  (hi - lo) - 1, and d is the squared Euclidean distance ||x_s - y_s||^2 in those
  coordinates, so one lambda fits variables with different units (N, N/s, gains).
- RBF argument. Eq. 19 reads phi(lambda d) with d the squared distance, so the inverse
  quadratic is 1 / (1 + lambda^2 d^2) (``rbf_distance="squared"``, the default). The
  reference implementation (the `glis` package) uses 1 / (1 + lambda^2 ||x - y||^2),
  phi applied to lambda times the Euclidean distance; ``rbf_distance="euclidean"``
  gives that form. Default lambda = 3 / dim, so lambda d = 2 at the mean squared
  distance (2 dim / 3) of two uniform points in the box: one fixed lambda made
  the surrogate far too local in 11-D (benchmarks/glisp_vs_random.py).
- Eq. 21 weighs ||beta||^2 with the same symbol lambda as the RBF scale of Eq. 19; we
  keep the two apart (``rbf_scale``, ``regularization``). Only regularization x
  separation matters (scaling beta, the slacks and Sigma together leaves the problem
  unchanged), and a small value makes the surrogate meet every consistent preference
  with the least ||beta||, as the 1e-6 L1 weight of the reference implementation does.
- The QP of Eq. 21 is solved by `solve_preference_qp`: a dense primal-dual interior
  point method, then an exact active-set polish, with a duality-gap certificate.
- Eq. 25's Delta J is floored (1e-12, or 1e-4 of max |J|) so a flat surrogate (all
  answers "equal") leaves pure exploration instead of a division by zero.
- Eq. 26 is minimised by a seeded multistart: candidates drawn uniformly in the box and
  around the incumbent, the best few refined by L-BFGS-B with analytic gradients; the
  box is exact, other constraints enter through ``repair`` (a map into the valid set)
  and ``feasible`` (a predicate that filters proposals), so the optimizer is general.
  For the fuzzy M the box of `FuzzyParams.bounds` already guarantees a valid FIS.
- Initial design: ``n_initial`` samples (default min(2 d, max(2, max_queries // 3))),
  a maximin Latin hypercube; an optional ``x0`` (e.g. hand-tuned defaults) is the first
  sample and first incumbent. 2 d, the reference implementation's default, would use up
  more than a 20-query budget in 11-D before the surrogate is ever used.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
from scipy.linalg import lu_factor, lu_solve
from scipy.optimize import lsq_linear, minimize

__all__ = [
    "RBF_KINDS",
    "RBF_DISTANCES",
    "GlispSettings",
    "PreferenceFit",
    "Surrogate",
    "GlispOptimizer",
    "rbf_values",
    "idw_exploration",
    "solve_preference_qp",
    "latin_hypercube",
    "preference_rows",
]

#: Radial basis functions of Eq. 19.
RBF_KINDS: tuple[str, ...] = ("inverse_quadratic", "gaussian")
#: What the RBF scale multiplies: the squared distance (Eq. 19 as written) or the distance.
RBF_DISTANCES: tuple[str, ...] = ("squared", "euclidean")

_STATE_VERSION = 1


@dataclass(frozen=True)
class GlispSettings:
    """Hyper-parameters of GLISp (Sec. III-B of the AR10 paper).

    Attributes:
        max_queries: planned number of preferences; sets the default initial design.
        n_initial: samples of the initial design, x0 included (None: min(2 d, max(2,
            max_queries // 3))); at least 2, since the first query needs two samples.
        rbf: phi of Eq. 19, one of RBF_KINDS.
        rbf_scale: lambda > 0 of Eq. 19, on variables scaled to [-1, 1]; None: 3 / dim,
            which makes lambda d = 2 at the mean squared distance 2 dim / 3 of two
            uniform points in the box (see `scale_for`).
        rbf_distance: "squared" (phi(lambda d), d = squared distance, Eq. 19) or
            "euclidean" (phi(lambda sqrt(d)), the `glis` package's form).
        separation: Sigma > 0 of Eq. 20-21.
        regularization: weight of (1/2) ||beta||^2 in Eq. 21 (> 0; the paper writes lambda).
        delta: exploration weight delta >= 0 of Eq. 24.
        candidates: random points scored before the local refinement of Eq. 26.
        local_starts: best candidates refined by L-BFGS-B.
        local_maxiter: iteration cap of each L-BFGS-B run.
        min_distance: smallest squared scaled distance of a new sample to the old ones
            (the paper assumes distinct samples).
        qp_tol: relative duality gap accepted for the QP of Eq. 21.
    """

    max_queries: int = 20
    n_initial: int | None = None
    rbf: str = "inverse_quadratic"
    rbf_scale: float | None = None
    rbf_distance: str = "squared"
    separation: float = 0.05
    regularization: float = 1e-6
    delta: float = 1.0
    candidates: int = 2000
    local_starts: int = 6
    local_maxiter: int = 100
    min_distance: float = 1e-8
    qp_tol: float = 1e-9

    def __post_init__(self) -> None:
        errors = []
        if not (isinstance(self.max_queries, int) and self.max_queries >= 1):
            errors.append(f"max_queries must be an integer >= 1, got {self.max_queries!r}")
        if self.n_initial is not None and not (isinstance(self.n_initial, int) and self.n_initial >= 2):
            errors.append(f"n_initial must be None or an integer >= 2, got {self.n_initial!r}")
        if self.rbf not in RBF_KINDS:
            errors.append(f"rbf {self.rbf!r} is not known; valid: {', '.join(RBF_KINDS)}")
        if self.rbf_distance not in RBF_DISTANCES:
            errors.append(f"rbf_distance {self.rbf_distance!r} is not known; valid: {', '.join(RBF_DISTANCES)}")
        if self.rbf_scale is not None and not (isinstance(self.rbf_scale, (int, float))
                                               and math.isfinite(self.rbf_scale) and self.rbf_scale > 0):
            errors.append(f"rbf_scale must be None or a finite number > 0, got {self.rbf_scale!r}")
        for name in ("separation", "regularization", "qp_tol"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                errors.append(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("delta", "min_distance"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                errors.append(f"{name} must be a finite number >= 0, got {value!r}")
        for name in ("candidates", "local_starts", "local_maxiter"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                errors.append(f"{name} must be an integer >= 1, got {value!r}")
        if errors:
            raise ValueError("invalid GlispSettings: " + "; ".join(errors))

    def initial_samples(self, dim: int) -> int:
        """Size of the initial design for a problem of dimension `dim`."""
        if self.n_initial is not None:
            return self.n_initial
        return min(2 * dim, max(2, self.max_queries // 3))

    def scale_for(self, dim: int) -> float:
        """lambda of Eq. 19 for a problem of dimension `dim`."""
        return float(self.rbf_scale) if self.rbf_scale is not None else 3.0 / dim

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> GlispSettings:
        valid = {f.name for f in fields(cls)}
        unknown = set(data) - valid
        if unknown:
            raise ValueError(f"unknown GlispSettings keys {sorted(unknown)}; valid keys: {sorted(valid)}")
        return cls(**data)


# ----- RBF surrogate (Eq. 19) and exploration (Eq. 23) ---------------------------------
def _squared_distances(x: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """d of Eq. 19/23 between rows of x (n, dim) and centers (N, dim): shape (n, N)."""
    diff = x[:, None, :] - centers[None, :, :]
    return np.einsum("ijk,ijk->ij", diff, diff)


def _phi_of_d(d: np.ndarray, settings: GlispSettings, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """phi(lambda d) of Eq. 19 and its derivative with respect to d (same shape as d)."""
    lam = settings.scale_for(dim)
    # t = argument of phi squared: (lambda d)^2 for "squared", lambda^2 d for "euclidean".
    if settings.rbf_distance == "squared":
        t, dt = (lam * d) ** 2, 2.0 * lam**2 * d
    else:
        t, dt = lam**2 * d, np.full_like(d, lam**2)
    if settings.rbf == "inverse_quadratic":
        phi = 1.0 / (1.0 + t)
        return phi, -(phi**2) * dt
    phi = np.exp(-t)
    return phi, -phi * dt


def rbf_values(x: np.ndarray, centers: np.ndarray, settings: GlispSettings) -> np.ndarray:
    """phi(lambda d(x, M_s)) of Eq. 19 for scaled points x (n, dim), shape (n, N)."""
    centers = np.atleast_2d(centers)
    return _phi_of_d(_squared_distances(np.atleast_2d(x), centers), settings, centers.shape[1])[0]


def idw_exploration(x: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """z of Eq. 23 at scaled points x (n, dim): arctan(1 / sum_s 1/d_s), 0 at a sample."""
    d = _squared_distances(np.atleast_2d(x), np.atleast_2d(centers))
    at_sample = np.any(d == 0.0, axis=1)
    with np.errstate(divide="ignore"):
        inverse_sum = np.sum(1.0 / np.where(d == 0.0, 1.0, d), axis=1)
    return np.where(at_sample, 0.0, np.arctan(1.0 / np.where(at_sample, 1.0, inverse_sum)))


@dataclass(frozen=True)
class Surrogate:
    """J of Eq. 19 on scaled variables: sum_s beta_s phi(lambda d(x, M_s))."""

    centers: np.ndarray
    beta: np.ndarray
    settings: GlispSettings

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """J at scaled points x, shape (n,) for x of shape (n, dim) or (dim,)."""
        return rbf_values(x, self.centers, self.settings) @ self.beta

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """J and dJ/dx at one scaled point x (dim,)."""
        diff = x[None, :] - self.centers
        d = np.einsum("ij,ij->i", diff, diff)
        phi, dphi = _phi_of_d(d, self.settings, self.centers.shape[1])
        return float(phi @ self.beta), 2.0 * (self.beta * dphi) @ diff


# ----- Weights from preferences (Eq. 20-21) -----------------------------------------
def preference_rows(phi_samples: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Row h of Eq. 21: phi(lambda d(M_s(h), .)) - phi(lambda d(M_r(h), .)), shape (E, N)."""
    pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
    return phi_samples[pairs[:, 0]] - phi_samples[pairs[:, 1]]


@dataclass(frozen=True)
class PreferenceFit:
    """Solution of the QP of Eq. 21 with its optimality certificate.

    Attributes:
        beta: RBF weights, shape (N,).
        slack: epsilon_h >= 0, shape (E,), the least that satisfies Eq. 20 given beta.
        dual: multipliers (strict preferences in [0, 1], "equal" ones in [-1, 1]).
        objective: sum_h epsilon_h + (regularization / 2) ||beta||^2.
        gap: primal minus dual objective (>= 0; 0 at the optimum).
        polished: whether the active-set polish produced the answer.
        iterations: interior-point iterations used.
        converged: whether gap <= tol objective + the rounding floor (see
            `solve_preference_qp`).
    """

    beta: np.ndarray
    slack: np.ndarray
    dual: np.ndarray
    objective: float
    gap: float
    polished: bool
    iterations: int
    converged: bool


def _slacks(v: np.ndarray, labels: np.ndarray, separation: float) -> np.ndarray:
    """Least epsilon_h meeting Eq. 20 when J(M_s(h)) - J(M_r(h)) = v_h."""
    return np.where(
        labels == -1, np.maximum(0.0, v + separation),
        np.where(labels == 1, np.maximum(0.0, separation - v), np.maximum(0.0, np.abs(v) - separation)),
    )


def _signed_rows(rows: np.ndarray, labels: np.ndarray) -> np.ndarray:
    # Strict preferences as c_h beta <= -Sigma + epsilon_h with c_h = -b_h g_h; an "equal"
    # one keeps c_h = g_h and stands for the pair of rows +-g_h (multiplier sign).
    return np.where(labels[:, None] != 0, -labels[:, None] * rows, rows)


def _dual_objective(c: np.ndarray, y: np.ndarray, labels: np.ndarray, separation: float, reg: float) -> float:
    w = c.T @ y
    strict = labels != 0
    return float(-(w @ w) / (2.0 * reg) + separation * (np.sum(y[strict]) - np.sum(np.abs(y[~strict]))))


def _primal_objective(beta: np.ndarray, rows: np.ndarray, labels: np.ndarray, separation: float,
                      reg: float) -> tuple[float, np.ndarray]:
    slack = _slacks(rows @ beta, labels, separation)
    return float(np.sum(slack) + 0.5 * reg * beta @ beta), slack


def _active_sets(c: np.ndarray, labels: np.ndarray, beta: np.ndarray, separation: float,
                 tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(tight, violated, sign) of each preference guessed from its margin at beta."""
    strict = labels != 0
    v = c @ beta
    margin = np.where(strict, v + separation, np.abs(v) - separation)
    tight = np.abs(margin) <= tol * separation
    violated = margin > tol * separation
    sign = np.where(strict, 1.0, np.sign(v))
    sign[sign == 0] = 1.0
    return tight, violated, sign


def _polish(c: np.ndarray, labels: np.ndarray, tight: np.ndarray, violated: np.ndarray, sign: np.ndarray,
            separation: float, reg: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Exact solve of Eq. 21 on a guessed active set; None if the KKT check fails.

    Each preference is inactive (multiplier 0), tight (margin 0, multiplier in
    [0, 1]) or violated (multiplier 1, slack > 0); an "equal" one also has the side
    (sign) of its active row. Given that split, stationarity beta = -(1/reg) sum_h
    y_h c_h and the tight equalities are one linear system.
    """
    strict = labels != 0
    sep = separation
    rows = sign[:, None] * c  # constraint rows: rows_h beta <= target_h + epsilon_h
    target = np.where(strict, -sep, sep)
    y_signed = np.zeros(len(labels))
    y_signed[violated] = 1.0
    beta_fixed = -(rows[violated].T @ y_signed[violated]) / reg  # due to the violated ones
    new_beta = beta_fixed
    if np.any(tight):
        # beta = beta_fixed + rt^T u with rt beta = target: a least-norm correction, solved
        # on rt itself (not its Gram matrix, which would square the condition number).
        rt = rows[tight]
        correction, *_ = np.linalg.lstsq(rt, target[tight] - rt @ beta_fixed, rcond=None)
        # Multipliers y_T in [0, 1] with -(1/reg) rt^T y_T = correction; with more tight
        # rows than samples they are not unique, so look for any in the box (bounded
        # least squares on u = y_T / reg, which is of the order of beta).
        scale = max(float(np.max(np.abs(correction))), 1e-300)
        fit = lsq_linear(rt.T, -correction / scale, bounds=(0.0, 1.0 / (reg * scale)), method="bvls",
                         lsmr_tol=None, tol=1e-13)
        if np.max(np.abs(rt.T @ fit.x + correction / scale)) > 1e-8:
            return None
        y_signed[tight] = np.clip(reg * scale * fit.x, 0.0, 1.0)
        new_beta = beta_fixed + correction
    new_margin = np.where(strict, c @ new_beta + sep, np.abs(c @ new_beta) - sep)
    check = 1e-7 * sep
    if np.any(new_margin[~tight & ~violated] > check) or np.any(new_margin[violated] < -check):
        return None
    if np.any(np.abs(new_margin[tight]) > check):
        return None
    return new_beta, y_signed * sign


def _interior_point(p_diag: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray,
                    gap_tol: Callable[[np.ndarray], float],
                    max_iter: int = 100) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """min 1/2 x^T diag(p_diag) x + q^T x s.t. a x <= b: Mehrotra predictor-corrector.

    Stops when the residuals are small (1e-9 of the data) and s^T z <= gap_tol(x), or
    when s^T z reaches rounding level. Returns x, the row slacks s = b - a x >= 0, their
    multipliers z >= 0 and the iterations used. x = 0 must be strictly feasible
    (b > 0), which the caller arranges.
    """
    n, m = a.shape[1], a.shape[0]
    x = np.zeros(n)
    s = b - a @ x
    z = np.ones(m)
    scale = 1.0 + max(float(np.max(np.abs(q))), float(np.max(np.abs(b))))
    iteration = 0
    best: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
    for iteration in range(1, max_iter + 1):
        r_dual = p_diag * x + q + a.T @ z
        r_primal = a @ x + s - b
        mu = float(s @ z) / m
        residual = max(float(np.max(np.abs(r_dual))), float(np.max(np.abs(r_primal))))
        if residual <= 1e-9 * scale and s @ z <= gap_tol(x):
            break
        if best is None or residual + s @ z < best[0]:
            best = (residual + float(s @ z), x.copy(), s.copy(), z.copy())
        elif mu < 1e-25:  # at rounding level without meeting the tolerance: stop here
            break
        d = z / s
        # Newton step on the augmented system [[P, A^T], [A, -S/Z]] (LU with pivoting,
        # plus iterative refinement): better conditioned than the normal equations when
        # the ratios z/s spread over many decades, as they do near an LP-like optimum.
        kkt = np.zeros((n + m, n + m))
        kkt[:n, :n] = np.diag(p_diag)
        kkt[:n, n:] = a.T
        kkt[n:, :n] = a
        kkt[n:, n:] = np.diag(-1.0 / d)
        factor = lu_factor(kkt, check_finite=False)

        def direction(r_comp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            # P dx + A^T dz = -r_dual; A dx + ds = -r_primal; z ds + s dz = r_comp, with
            # ds eliminated: A dx - (s/z) dz = -r_primal - r_comp / z.
            rhs = np.concatenate([-r_dual, -r_primal - r_comp / z])
            solution = lu_solve(factor, rhs, check_finite=False)
            for _ in range(2):  # iterative refinement
                solution += lu_solve(factor, rhs - kkt @ solution, check_finite=False)
            dx, dz = solution[:n], solution[n:]
            ds = -r_primal - a @ dx
            return dx, ds, dz

        def step_to_boundary(ds: np.ndarray, dz: np.ndarray) -> float:
            ratios = [1.0]
            for value, change in ((s, ds), (z, dz)):
                negative = change < 0
                if np.any(negative):
                    ratios.append(float(np.min(-value[negative] / change[negative])))
            return min(ratios)

        dx, ds, dz = direction(-s * z)
        alpha = step_to_boundary(ds, dz)
        mu_affine = float((s + alpha * ds) @ (z + alpha * dz)) / m
        sigma = (mu_affine / mu) ** 3 if mu > 0 else 0.0
        dx, ds, dz = direction(-s * z - ds * dz + sigma * mu)
        alpha = min(1.0, 0.99 * step_to_boundary(ds, dz))
        x += alpha * dx
        s = np.maximum(s + alpha * ds, 1e-300)
        z = np.maximum(z + alpha * dz, 1e-300)
    else:
        if best is not None:  # out of iterations: the best iterate seen
            _, x, s, z = best
    return x, s, z, iteration


def solve_preference_qp(rows: np.ndarray, labels: Sequence[int] | np.ndarray, separation: float,
                        regularization: float, tol: float = 1e-9) -> PreferenceFit:
    """beta of Eq. 21: min sum_h eps_h + (reg/2) ||beta||^2 subject to Eq. 20.

    rows[h] is phi(lambda d(M_s(h), .)) - phi(lambda d(M_r(h), .)), so rows[h] @ beta is
    J(M_s(h)) - J(M_r(h)); labels[h] = b_h = pi(M_s(h), M_r(h)) of Eq. 17-18.

    The QP in (beta, eps) is solved by a primal-dual interior-point method (Mehrotra
    predictor-corrector; dense, N + E variables), then polished: the active set it
    identifies (which preferences hold with margin, are tight, or need slack) turns the
    KKT conditions into one linear system, solved exactly. The answer is certified by
    the duality gap P - D, with D the dual objective (a box-constrained QP in one
    multiplier per preference) at the multipliers found: P - D <= tol P + 1e-12 Sigma E.
    The second term is the rounding floor: a tight preference's margin
    J(M_s) - J(M_r) + Sigma is only known to about 1e-14 Sigma, and E of them add up.
    Interior points cope with the near-singular rows that clustered samples produce.
    """
    rows = np.atleast_2d(np.asarray(rows, dtype=np.float64))
    labels = np.asarray(labels, dtype=int).ravel()
    if rows.shape[0] != len(labels):
        raise ValueError(f"rows has {rows.shape[0]} preferences but labels has {len(labels)}")
    if not set(labels.tolist()) <= {-1, 0, 1}:
        raise ValueError(f"labels must be -1, 0 or 1 (Eq. 17), got {sorted(set(labels.tolist()))}")
    if not (separation > 0 and regularization > 0):
        raise ValueError(f"separation and regularization must be > 0, got {separation}, {regularization}")
    n_pref = len(labels)
    n_beta = rows.shape[1] if n_pref else 0
    if n_pref == 0:
        return PreferenceFit(np.zeros(n_beta), np.zeros(0), np.zeros(0), 0.0, 0.0, True, 0, True)
    sep, reg = float(separation), float(regularization)
    floor = 1e-12 * sep * n_pref
    c = _signed_rows(rows, labels)
    strict = labels != 0
    # Variables (beta_scaled, eps) with beta_scaled = sqrt(reg) beta, so the Hessian is the
    # identity on beta_scaled and 0 on eps. Rows: c_h beta - eps_h <= -Sigma (strict),
    # +-g_h beta - eps_h <= Sigma ("equal"), -eps_h <= 0. The eps of x = 0 is shifted in
    # by starting from eps = Sigma + 1 through the right-hand side (x = eps - Sigma - 1).
    root = math.sqrt(reg)
    blocks, rhs, owner, side = [], [], [], []
    eye = np.eye(n_pref)
    for h in range(n_pref):
        if strict[h]:
            blocks.append(np.concatenate([c[h] / root, -eye[h]]))
            rhs.append(-sep)
            owner.append(h)
            side.append(1.0)
        else:
            for sign in (1.0, -1.0):
                blocks.append(np.concatenate([sign * c[h] / root, -eye[h]]))
                rhs.append(sep)
                owner.append(h)
                side.append(sign)
    for h in range(n_pref):
        blocks.append(np.concatenate([np.zeros(n_beta), -eye[h]]))
        rhs.append(0.0)
        owner.append(-1)
        side.append(0.0)
    a = np.array(blocks)
    shift = np.concatenate([np.zeros(n_beta), np.full(n_pref, sep + 1.0)])
    b = np.array(rhs) - a @ shift  # x = (beta_scaled, eps - shift): x = 0 is strictly feasible
    p_diag = np.concatenate([np.ones(n_beta), np.zeros(n_pref)])
    q = p_diag * shift + np.concatenate([np.zeros(n_beta), np.ones(n_pref)])

    def gap_tol(x: np.ndarray) -> float:
        objective = 0.5 * x[:n_beta] @ x[:n_beta] + float(np.sum(x[n_beta:] + shift[n_beta:]))
        return 1e-3 * (tol * max(objective, 0.0) + floor)

    x, row_slack, z, iterations = _interior_point(p_diag, q, a, b, gap_tol)
    beta = x[:n_beta] / root
    owner_arr, side_arr = np.array(owner), np.array(side)
    y = np.zeros(n_pref)
    np.add.at(y, owner_arr[owner_arr >= 0], (side_arr * z)[owner_arr >= 0])
    y = np.where(strict, np.clip(y, 0.0, 1.0), np.clip(y, -1.0, 1.0))
    primal, slack = _primal_objective(beta, rows, labels, sep, reg)
    gap = max(primal - _dual_objective(c, y, labels, sep, reg), 0.0)
    best = PreferenceFit(beta, slack, y, primal, gap, False, iterations, gap <= tol * primal + floor)
    # Active-set guesses: from the interior point's complementarity (a row is active
    # when its multiplier exceeds its slack), then from the margins at a few tolerances.
    active = z > row_slack
    n_rows = len(owner_arr) - n_pref
    eps_zero = active[n_rows:]
    row_active = np.zeros(n_pref, dtype=bool)
    row_sign = np.ones(n_pref)
    for k in np.flatnonzero(active[:n_rows]):
        row_active[owner_arr[k]] = True
        row_sign[owner_arr[k]] = side_arr[k]
    guesses = [(row_active & eps_zero, row_active & ~eps_zero, row_sign)]
    guesses += [_active_sets(c, labels, beta, sep, t) for t in (1e-6, 1e-4, 1e-2)]
    for tight, violated, sign in guesses:
        polished = _polish(c, labels, tight, violated, sign, sep, reg)
        if polished is None:
            continue
        p_beta, p_y = polished
        p_primal, p_slack = _primal_objective(p_beta, rows, labels, sep, reg)
        p_gap = max(p_primal - _dual_objective(c, p_y, labels, sep, reg), 0.0)
        if p_gap <= best.gap or p_gap <= tol * p_primal + floor:
            return PreferenceFit(p_beta, p_slack, p_y, p_primal, p_gap, True, iterations,
                                 p_gap <= tol * p_primal + floor)
    return best


def _few_blas_threads():
    """One BLAS thread while proposing: these matrices are small (< 200 x 200), and on a
    busy machine multithreaded BLAS made each step several times slower. Uses
    threadpoolctl when it is installed; otherwise changes nothing."""
    try:  # an optional dependency
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


# ----- Initial design -------------------------------------------------------------------
def latin_hypercube(n: int, dim: int, rng: np.random.Generator, tries: int = 20) -> np.ndarray:
    """n points in [-1, 1]^dim, one per stratum in each dimension; the most spread-out
    (largest smallest pairwise distance) of `tries` random Latin hypercubes."""
    if n < 1 or dim < 1:
        raise ValueError(f"need n >= 1 and dim >= 1, got n={n}, dim={dim}")
    best, best_score = None, -1.0
    for _ in range(tries):
        strata = np.stack([rng.permutation(n) for _ in range(dim)], axis=1)
        points = 2.0 * (strata + rng.uniform(size=(n, dim))) / n - 1.0
        if n == 1:
            return points
        d = _squared_distances(points, points)
        score = float(np.min(d[np.triu_indices(n, 1)]))
        if score > best_score:
            best, best_score = points, score
    return best


# ----- The optimizer --------------------------------------------------------------------
def _restore_rng(state: Mapping[str, Any]) -> np.random.Generator:
    name = state.get("bit_generator")
    bit_generator_class = getattr(np.random, str(name), None)
    if bit_generator_class is None or not isinstance(bit_generator_class, type):
        raise ValueError(f"unknown bit generator {name!r} in saved RNG state")
    bit_generator = bit_generator_class()
    bit_generator.state = dict(state)
    return np.random.Generator(bit_generator)


class GlispOptimizer:
    """Preference-based global optimizer of Sec. III-B (GLISp), ask/tell style.

    ``x = opt.ask()`` proposes the next parameter vector (the second round);
    ``opt.tell(x, pref)`` records pref = pi(M_best, x) of Eq. 17 (1: x better than the
    current best, 0: equal, -1: worse), and x becomes the best when pref == 1. The
    first sample (``x0`` or the first design point) is the first incumbent, compared in
    the first query.

    Args:
        bounds: (lower, upper) of the search box, each shape (dim,).
        settings: hyper-parameters.
        rng: source of randomness (initial design and multistart); its state is saved
            (None: an unseeded one).
        x0: optional first sample and incumbent (e.g. hand-tuned parameters).
        repair: optional map of a box point to a valid one (e.g. `FuzzyParams.repair`).
        feasible: optional predicate; proposals failing it are never asked.
    """

    def __init__(self, bounds: tuple[Sequence[float], Sequence[float]], settings: GlispSettings | None = None,
                 rng: np.random.Generator | None = None, x0: Sequence[float] | None = None,
                 repair: Callable[[np.ndarray], np.ndarray] | None = None,
                 feasible: Callable[[np.ndarray], bool] | None = None, *, _design: np.ndarray | None = None) -> None:
        lower, upper = (np.asarray(b, dtype=np.float64).ravel() for b in bounds)
        if lower.shape != upper.shape or lower.size == 0:
            raise ValueError(f"bounds must be two arrays of the same length >= 1, got {lower.shape}, {upper.shape}")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
            raise ValueError(f"bounds must be finite with upper > lower, got {lower.tolist()}, {upper.tolist()}")
        self.lower, self.upper = lower, upper
        self.dim = lower.size
        self.settings = settings or GlispSettings()
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        self.rng = rng if rng is not None else np.random.default_rng()
        self.repair = repair
        self.feasible = feasible
        self._samples: list[np.ndarray] = []  # scaled to [-1, 1]
        self._raw: list[np.ndarray] = []  # the same in box coordinates, as given
        self._pairs: list[tuple[int, int]] = []
        self._labels: list[int] = []
        self.best_index = 0
        self._pending: np.ndarray | None = None
        self._fit_cache: tuple[int, Surrogate, PreferenceFit] | None = None
        if _design is not None:
            self._design = np.asarray(_design, dtype=np.float64)
            return
        n_initial = self.settings.initial_samples(self.dim)
        design = []
        if x0 is not None:
            design.append(self._check_point(x0, "x0"))
        if n_initial > len(design):
            for point in latin_hypercube(n_initial - len(design), self.dim, self.rng):
                design.append(self._make_valid(point))
        self._design = np.array(design)
        first = np.array(x0, dtype=np.float64).ravel() if x0 is not None else self.from_scaled(self._design[0])
        self._add_sample(first)

    def _add_sample(self, x: np.ndarray) -> None:
        # Scaled coordinates are always computed from the box ones, so a resumed session
        # (which stores box coordinates) sees the same numbers as an uninterrupted one.
        x = np.clip(np.asarray(x, dtype=np.float64), self.lower, self.upper)
        self._raw.append(x)
        self._samples.append(np.clip(self.to_scaled(x), -1.0, 1.0))

    # ----- coordinates -------------------------------------------------------------------
    def to_scaled(self, x: np.ndarray) -> np.ndarray:
        """Box coordinates to [-1, 1]."""
        return 2.0 * (np.asarray(x, dtype=np.float64) - self.lower) / (self.upper - self.lower) - 1.0

    def from_scaled(self, xs: np.ndarray) -> np.ndarray:
        """[-1, 1] to box coordinates."""
        return self.lower + (np.asarray(xs, dtype=np.float64) + 1.0) * 0.5 * (self.upper - self.lower)

    def _check_point(self, x: Sequence[float], what: str) -> np.ndarray:
        vector = np.asarray(x, dtype=np.float64).ravel()
        if vector.shape != (self.dim,) or not np.all(np.isfinite(vector)):
            raise ValueError(f"{what} must be {self.dim} finite numbers, got {np.asarray(x).tolist()}")
        span = self.upper - self.lower
        if np.any(vector < self.lower - 1e-9 * span) or np.any(vector > self.upper + 1e-9 * span):
            raise ValueError(f"{what} = {vector.tolist()} lies outside the search box "
                             f"[{self.lower.tolist()}, {self.upper.tolist()}]")
        if self.feasible is not None and not self.feasible(np.clip(vector, self.lower, self.upper)):
            raise ValueError(f"{what} = {vector.tolist()} is not feasible")
        return np.clip(self.to_scaled(vector), -1.0, 1.0)

    def _valid_scaled(self, xs: np.ndarray) -> np.ndarray | None:
        """Repair and check a scaled point; None when it is not feasible."""
        x = self.from_scaled(np.clip(xs, -1.0, 1.0))
        if self.repair is not None:
            x = np.asarray(self.repair(x), dtype=np.float64)
            if x.shape != (self.dim,) or not np.all(np.isfinite(x)):
                return None
            x = np.clip(x, self.lower, self.upper)
        if self.feasible is not None and not self.feasible(x):
            return None
        return np.clip(self.to_scaled(x), -1.0, 1.0)

    def _make_valid(self, xs: np.ndarray) -> np.ndarray:
        point = self._valid_scaled(xs)
        for _ in range(1000):
            if point is not None:
                return point
            point = self._valid_scaled(self.rng.uniform(-1.0, 1.0, self.dim))
        raise RuntimeError("could not draw a feasible point in 1000 tries: check the feasibility callback")

    # ----- state ---------------------------------------------------------------------------
    @property
    def n_queries(self) -> int:
        """Preferences told so far (E of Eq. 18)."""
        return len(self._labels)

    @property
    def samples(self) -> np.ndarray:
        """All samples M_1..M_N in box coordinates, shape (N, dim)."""
        return np.array(self._raw)

    @property
    def preferences(self) -> list[tuple[int, int, int]]:
        """(s(h), r(h), b_h) of Eq. 18 for every preference told."""
        return [(s, r, b) for (s, r), b in zip(self._pairs, self._labels)]

    @property
    def best(self) -> np.ndarray:
        """The incumbent M*_N in box coordinates."""
        return self._raw[self.best_index].copy()

    @property
    def in_initial_design(self) -> bool:
        """Whether the next sample still comes from the initial design."""
        return len(self._samples) < len(self._design)

    # ----- surrogate and acquisition -------------------------------------------------------
    def fit(self) -> tuple[Surrogate, PreferenceFit]:
        """The surrogate J of Eq. 19 with weights from Eq. 21 for the preferences so far."""
        if self._fit_cache is not None and self._fit_cache[0] == self.n_queries:
            return self._fit_cache[1], self._fit_cache[2]
        centers = np.array(self._samples)
        phi = rbf_values(centers, centers, self.settings)
        rows = preference_rows(phi, np.array(self._pairs, dtype=int).reshape(-1, 2))
        fit = solve_preference_qp(rows, np.array(self._labels, dtype=int), self.settings.separation,
                                  self.settings.regularization, tol=self.settings.qp_tol)
        if not fit.converged:
            warnings.warn(f"the QP of Eq. 21 stopped with duality gap {fit.gap:.3g} (objective "
                          f"{fit.objective:.3g}); the surrogate uses the best iterate", RuntimeWarning, stacklevel=2)
        surrogate = Surrogate(centers, fit.beta, self.settings)
        self._fit_cache = (self.n_queries, surrogate, fit)
        return surrogate, fit

    def acquisition(self, xs: np.ndarray) -> np.ndarray:
        """a of Eq. 24-25 at scaled points xs (n, dim): J / Delta J - delta z."""
        surrogate, _ = self.fit()
        centers = surrogate.centers
        delta_j = self._surrogate_range(surrogate)
        return surrogate(xs) / delta_j - self.settings.delta * idw_exploration(xs, centers)

    @staticmethod
    def _surrogate_range(surrogate: Surrogate) -> float:
        values = surrogate(surrogate.centers)
        # Delta J of Eq. 25, floored so a flat surrogate (e.g. all "equal") stays finite.
        return max(float(np.max(values) - np.min(values)), 1e-4 * max(1e-12, float(np.max(np.abs(values)))), 1e-12)

    def _acquisition_value_and_gradient(self, xs: np.ndarray, surrogate: Surrogate,
                                        delta_j: float) -> tuple[float, np.ndarray]:
        j, grad_j = surrogate.value_and_gradient(xs)
        diff = xs[None, :] - surrogate.centers
        d = np.einsum("ij,ij->i", diff, diff)
        delta = self.settings.delta
        if np.any(d == 0.0) or delta == 0.0:
            return j / delta_j, grad_j / delta_j
        inv = 1.0 / d
        s = float(np.sum(inv))
        z = math.atan(1.0 / s)
        # dz/dx = (1 / (1 + s^-2)) (-s^-2) ds/dx, ds/dx = -sum 2 (x - x_s) / d_s^2.
        ds = -2.0 * (inv**2) @ diff
        dz = -ds / (s * s + 1.0)
        return j / delta_j - delta * z, grad_j / delta_j - delta * dz

    def _propose(self) -> np.ndarray:
        """M_{N+1} of Eq. 26: seeded multistart minimisation of the acquisition."""
        surrogate, _ = self.fit()
        delta_j = self._surrogate_range(surrogate)
        st = self.settings
        n_local = max(1, st.candidates // 4)
        best_scaled = self._samples[self.best_index]
        candidates = np.vstack([
            self.rng.uniform(-1.0, 1.0, (st.candidates - n_local, self.dim)),
            np.clip(best_scaled + 0.1 * self.rng.standard_normal((n_local, self.dim)), -1.0, 1.0),
        ])
        values = self.acquisition(candidates)
        order = np.argsort(values, kind="stable")
        bounds = [(-1.0, 1.0)] * self.dim
        results = []
        for index in order[: st.local_starts]:
            result = minimize(self._acquisition_value_and_gradient, candidates[index], args=(surrogate, delta_j),
                              jac=True, method="L-BFGS-B", bounds=bounds,
                              options={"maxiter": st.local_maxiter})
            results.append((float(result.fun), np.clip(result.x, -1.0, 1.0)))
        results.sort(key=lambda item: item[0])
        pool = [x for _, x in results] + [candidates[i] for i in order]
        centers = surrogate.centers
        for xs in pool:
            valid = self._valid_scaled(xs)
            if valid is None:
                continue
            if np.min(_squared_distances(valid[None, :], centers)) <= st.min_distance:
                continue
            return valid
        raise RuntimeError("no feasible point distinct from the samples was found; "
                           "check the feasibility callback or lower min_distance")

    # ----- ask / tell ----------------------------------------------------------------------
    def ask(self) -> np.ndarray:
        """The next parameter vector to compare with `best` (box coordinates).

        Repeated calls without `tell` return the same point.
        """
        if self._pending is None:
            if self.in_initial_design:
                self._pending = self._design[len(self._samples)]
            else:
                with _few_blas_threads():
                    self._pending = self._propose()
        return self.from_scaled(self._pending)

    def tell(self, x_new: Sequence[float], preference_vs_best: int) -> None:
        """Record pi(M_best, x_new) of Eq. 17 (1: x_new better, 0: equal, -1: worse)."""
        if preference_vs_best not in (-1, 0, 1) or isinstance(preference_vs_best, bool):
            raise ValueError(f"preference must be -1 (worse), 0 (equal) or 1 (better), got {preference_vs_best!r}")
        xs = self._check_point(x_new, "x_new")
        d = _squared_distances(xs[None, :], np.array(self._samples))[0]
        if np.min(d) <= 0.0:
            raise ValueError(f"x_new repeats sample {int(np.argmin(d))}; GLISp needs distinct samples")
        self._add_sample(np.asarray(x_new, dtype=np.float64).ravel())
        new_index = len(self._samples) - 1
        self._pairs.append((self.best_index, new_index))
        self._labels.append(int(preference_vs_best))
        if preference_vs_best == 1:
            self.best_index = new_index
        self._pending = None
        self._fit_cache = None

    # ----- persistence ---------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly where this optimizer stands (JSON-safe).

        Proposals are recomputed on resume, so the state is saved between `tell` and
        the next `ask`; a pending proposal is kept only as information.
        """
        return {
            "version": _STATE_VERSION,
            "settings": self.settings.to_dict(),
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "samples": self.samples.tolist(),
            "design_scaled": self._design.tolist(),
            "preferences": [list(p) for p in self.preferences],
            "best_index": self.best_index,
            "rng": _jsonable_rng_state(self.rng),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], repair: Callable[[np.ndarray], np.ndarray] | None = None,
                  feasible: Callable[[np.ndarray], bool] | None = None) -> GlispOptimizer:
        """Inverse of `to_dict` (callbacks are code, so they are passed again)."""
        try:
            if data.get("version") != _STATE_VERSION:
                raise ValueError(f"unsupported GLISp state version {data.get('version')!r} "
                                 f"(this is version {_STATE_VERSION})")
            settings = GlispSettings.from_dict(data["settings"])
            opt = cls((data["lower"], data["upper"]), settings, _restore_rng(data["rng"]), repair=repair,
                      feasible=feasible, _design=np.array(data["design_scaled"], dtype=np.float64))
            for sample in data["samples"]:
                opt._add_sample(np.asarray(sample, dtype=np.float64))
            prefs = [tuple(int(v) for v in p) for p in data["preferences"]]
            opt._pairs = [(s, r) for s, r, _ in prefs]
            opt._labels = [b for _, _, b in prefs]
            opt.best_index = int(data["best_index"])
        except KeyError as exc:
            raise ValueError(f"GLISp state lacks the key {exc}") from None
        n = len(opt._samples)
        if n == 0 or len(opt._labels) != n - 1 or not 0 <= opt.best_index < n:
            raise ValueError(f"inconsistent GLISp state: {n} samples, {len(opt._labels)} preferences, "
                             f"best index {opt.best_index}")
        if any(not (0 <= s < n and 0 <= r < n) for s, r in opt._pairs) or any(
                b not in (-1, 0, 1) for b in opt._labels):
            raise ValueError("inconsistent GLISp state: preference indices or labels out of range")
        return opt


def _jsonable_rng_state(rng: np.random.Generator) -> dict[str, Any]:
    def convert(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: convert(v) for k, v in value.items()}
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, np.integer):
            return int(value)
        return value

    return convert(rng.bit_generator.state)
