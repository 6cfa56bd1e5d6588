"""Trajectory-based grasp prediction: Sec. II-C of the grasp-prediction paper.

Offline, per grasp k and PC i (Sec. II-C-1): the training trials, projected on the PCs
(Eq. 4), are time-normalised to 0..1 and resampled at m points; their mean and variance at
each point are the data of a Gaussian process with the kernel of Eq. 10, evaluated at m'
table points by Eq. 11-13 (`fit_gp_table`). Online (Sec. II-C-2), each measurement's
log-likelihood against every table point (Eq. 14) is read from that look-up table (Eq. 15)
and the measurement times are scaled per grasp to fit its curve:

* ``time_scaling="scalar"``: one factor rho_k per grasp, maximising Eq. 14 over a grid
  (Eq. 16); times are measured from the motion start (the first sample after `reset`).
* ``time_scaling="algorithm1"``: a factor per measurement (the vector rho_k), found in
  reverse order from the newest measurement, the window closing once the matched curve time
  reaches the grasp's start within epsilon; points closer than r to the previous counted
  one along the curve are skipped (Eq. 18) and the sum is divided by the number of counted
  points (Eq. 19): Algorithm 1.

The prediction is the grasp with the largest (normalised) log-likelihood (Eq. 17).
Everything is vectorised over grasps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.prediction.grasps import HandCoupling
from hapticsim.prediction.pca import PcaModel

__all__ = [
    "GpParams",
    "GpTable",
    "TrajectoryParams",
    "TrajectoryPrediction",
    "TrajectoryPredictor",
    "TIME_SCALINGS",
    "rbf_kernel",
    "gp_posterior",
    "resample_normalized",
    "fit_gp_table",
    "loglik_rows",
    "match_scalar",
    "match_algorithm1",
    "step_distances",
    "predict_prefixes",
]

TIME_SCALINGS: tuple[str, ...] = ("scalar", "algorithm1")
_LOG_2PI = math.log(2.0 * math.pi)


def rbf_kernel(t: np.ndarray, t_prime: np.ndarray, sigma_f: float, length_scale: float) -> np.ndarray:
    """The squared-exponential part of Eq. 10 of the grasp-prediction paper: sigma_f^2 exp(-(t -
    t')^2 / (2 l^2))."""
    d = np.asarray(t, dtype=np.float64)[:, None] - np.asarray(t_prime, dtype=np.float64)[None, :]
    return sigma_f * sigma_f * np.exp(-0.5 * (d / length_scale) ** 2)


def gp_posterior(
    t_train: np.ndarray,
    y_train: np.ndarray,
    noise_var: np.ndarray | float,
    t_query: np.ndarray,
    sigma_f: float,
    length_scale: float,
    noise_var_query: np.ndarray | float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 10-13 of the grasp-prediction paper (zero prior mean), batched over leading axes.

    K = k(t, t) + diag(sigma_phi^2) with the kernel of Eq. 10; K_* (Eq. 11) and
    K_** = sigma_f^2 + sigma_phi^2(t_*) (Eq. 12: the Kronecker delta is 1 at t = t');
    mean = K_* K^-1 y and var = K_** - K_* K^-1 K_*^T (Eq. 13). ``y_train`` (..., m);
    ``noise_var`` scalar or (..., m); ``noise_var_query`` (..., m') defaults to
    ``noise_var`` interpolated linearly in t (the paper's sigma_phi^2 "at the time t").
    """
    t = np.asarray(t_train, dtype=np.float64)
    tq = np.asarray(t_query, dtype=np.float64)
    y = np.asarray(y_train, dtype=np.float64)
    m = t.shape[0]
    noise = np.broadcast_to(np.asarray(noise_var, dtype=np.float64), y.shape)
    if noise_var_query is None:
        interp = np.stack([np.interp(tq, t, column) for column in np.eye(m)], axis=1)  # (m', m)
        noise_q = noise @ interp.T
    else:
        noise_q = np.broadcast_to(np.asarray(noise_var_query, dtype=np.float64), y.shape[:-1] + tq.shape)
    k = rbf_kernel(t, t, sigma_f, length_scale) + noise[..., :, None] * np.eye(m)
    k_star = rbf_kernel(tq, t, sigma_f, length_scale)  # (m', m), Eq. 11
    k_inv = np.linalg.inv(k)
    batch = k_inv.shape[:-2]
    # (K_* K^-1)^T = K^-1 K_*^T (K is symmetric), as one matrix product over the batch.
    a_t = (k_inv.reshape(-1, m) @ k_star.T).reshape(batch + (m, tq.shape[0]))
    mean = np.einsum("...mq,...m->...q", a_t, y)
    var = sigma_f * sigma_f + noise_q - np.einsum("...mq,qm->...q", a_t, k_star)
    return mean, var


@dataclass(frozen=True)
class GpParams:
    """Hyperparameters of Eq. 10 of the grasp-prediction paper and the table sizes.
    ``sigma_f_deg``: sqrt of the process covariance (PC units are degrees); ``length_scale``: l
    in normalised time (0..1); ``n_resample``: m points per normalised training trial;
    ``n_table``: m' table points on t_s in [0, 1]; ``variance_floor_deg2``: the least
    sigma_phi^2 (nine nearly equal trials otherwise give a near-zero variance). The paper tuned
    sigma_f and l by eye for smooth curves; these values are ours. A constant prior mean per
    grasp and PC (the mean of mu_phi over the trial) is subtracted before Eq. 13 and added back."""

    sigma_f_deg: float = 30.0
    length_scale: float = 0.1
    n_resample: int = 25
    n_table: int = 101
    variance_floor_deg2: float = 1.0

    def __post_init__(self) -> None:
        if not (self.sigma_f_deg > 0 and self.length_scale > 0 and self.variance_floor_deg2 > 0):
            raise ConfigError("sigma_f_deg, length_scale and variance_floor_deg2 must be > 0")
        if self.n_resample < 2 or self.n_table < 2:
            raise ConfigError("n_resample and n_table must be >= 2")


@dataclass(frozen=True)
class GpTable:
    """The look-up table of Eq. 13 and 15 of the grasp-prediction paper: mean and variance (G, p,
    m') at ``t_s`` (m',)."""

    grasps: tuple[int, ...]
    t_s: np.ndarray
    mean: np.ndarray
    var: np.ndarray

    def __post_init__(self) -> None:
        for name in ("t_s", "mean", "var"):
            array = np.array(getattr(self, name), dtype=np.float64, copy=True)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        g, _p, m = self.mean.shape
        if self.var.shape != self.mean.shape or len(self.grasps) != g or self.t_s.shape != (m,):
            raise ConfigError("GpTable: grasps, t_s, mean and var shapes disagree")


def resample_normalized(time_s: np.ndarray, values: np.ndarray, n_points: int) -> np.ndarray:
    """Scale a trial's time to 0..1 and resample ``values`` (n, d) at ``n_points`` evenly
    spaced points by linear interpolation (Sec. II-C-1)."""
    t = np.asarray(time_s, dtype=np.float64)
    u = (t - t[0]) / (t[-1] - t[0])
    grid = np.linspace(0.0, 1.0, n_points)
    v = np.asarray(values, dtype=np.float64)
    return np.stack([np.interp(grid, u, v[:, j]) for j in range(v.shape[1])], axis=1)


def fit_gp_table(
    curves_pc: np.ndarray, labels: Sequence[int], grasps: Sequence[int], params: GpParams = GpParams()
) -> GpTable:
    """Fit the GP of every grasp and PC (Eq. 10-13 of the grasp-prediction paper) and tabulate
    it at m' points (the look-up table of Eq. 15).

    ``curves_pc`` (N, m, p): N trials resampled on the normalised time grid and projected;
    ``labels`` (N,) their grasp numbers; ``grasps`` the grasps to model (each needs >= 1 trial).
    """
    curves = np.asarray(curves_pc, dtype=np.float64)
    labels = np.asarray(labels)
    n, m, p = curves.shape
    if m != params.n_resample:
        raise ConfigError(f"curves have {m} points, GpParams.n_resample is {params.n_resample}")
    grasps = tuple(int(k) for k in grasps)
    members = [np.flatnonzero(labels == k) for k in grasps]
    missing = [k for k, rows in zip(grasps, members, strict=True) if rows.size == 0]
    if missing:
        raise ConfigError(f"no training trial for grasp(s) {missing}; grasps present: {sorted(set(labels.tolist()))}")
    # Per-grasp mean and sample variance (two-pass) as plain reductions: a one-hot matrix product
    # here went to multithreaded BLAS and was many times slower on a busy machine.
    flat = curves.reshape(n, m * p)
    mu_flat = np.stack([flat[rows].mean(axis=0) for rows in members])
    var_flat = np.stack([flat[rows].var(axis=0, ddof=1) if rows.size > 1 else np.zeros(m * p) for rows in members])
    mu_arr = mu_flat.reshape(-1, m, p).transpose(0, 2, 1)  # (G, p, m)
    var_arr = np.maximum(var_flat.reshape(-1, m, p).transpose(0, 2, 1), params.variance_floor_deg2)
    prior = mu_arr.mean(axis=-1, keepdims=True)
    t_train = np.linspace(0.0, 1.0, m)
    t_s = np.linspace(0.0, 1.0, params.n_table)
    mean, post_var = gp_posterior(t_train, mu_arr - prior, var_arr, t_s, params.sigma_f_deg, params.length_scale)
    return GpTable(grasps, t_s, mean + prior, np.maximum(post_var, params.variance_floor_deg2))


def loglik_rows(mean: np.ndarray, var: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Eq. 14 of the grasp-prediction paper, term by term: ln N(phi_j | mu, sigma^2) summed over
    PCs, for each measurement j, grasp and table point. ``mean``/``var`` (G, p, m'), ``phi`` (n,
    p) -> (n, G, m')."""
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    g, p, m = mean.shape
    inv = 1.0 / var
    const = -0.5 * (np.log(var) + _LOG_2PI + mean * mean * inv).sum(axis=1)  # (G, m')
    # sum_i (phi_i - mu)^2 / v = phi^2 . (1/v) - 2 phi . (mu/v) + sum mu^2/v, as two matmuls.
    quad = (phi * phi) @ inv.transpose(1, 0, 2).reshape(p, g * m) - 2.0 * phi @ (mean * inv).transpose(
        1, 0, 2
    ).reshape(p, g * m)
    return const[None] - 0.5 * quad.reshape(-1, g, m)


def match_scalar(
    rows: np.ndarray, elapsed_s: np.ndarray, rho_grid_per_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 16 of the grasp-prediction paper with a scalar rho_k per grasp, by grid search,
    reading Eq. 14 from the look-up table of Eq. 15.

    ``rows`` (n, G, m') from `loglik_rows`; ``elapsed_s`` (n,) time since the motion start.
    Curve time rho t beyond 1 reads the last table point. Returns L'_k (Eq. 14 / n, Eq. 19)
    and rho_k (G,).
    """
    n, g, m = rows.shape
    idx = np.clip(np.rint(np.outer(rho_grid_per_s, elapsed_s) * (m - 1)), 0, m - 1).astype(np.intp)
    by_grasp = rows.transpose(1, 0, 2)  # (G, n, m')
    gathered = by_grasp[:, np.arange(n)[None, :], idx]  # (G, n_rho, n)
    total = gathered.sum(axis=2)
    best = total.argmax(axis=1)
    return total[np.arange(g), best] / n, np.asarray(rho_grid_per_s)[best]


def step_distances(table_mean: np.ndarray) -> np.ndarray:
    """(G, m', m') l2 distances in PC space between the table means of every two points of a
    grasp's curve: the left side of Eq. 18 of the grasp-prediction paper, for `match_algorithm1`."""
    means = np.asarray(table_mean, dtype=np.float64).transpose(0, 2, 1)  # (G, m', p)
    sq = (means * means).sum(axis=2)
    d2 = sq[:, :, None] + sq[:, None, :] - 2.0 * means @ means.transpose(0, 2, 1)
    return np.sqrt(np.maximum(d2, 0.0))


def match_algorithm1(
    rows: np.ndarray,
    time_s: np.ndarray,
    table_mean: np.ndarray,
    rate_bounds_per_s: tuple[float, float],
    epsilon: float,
    r_deg: float,
    distances: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 1 of the grasp-prediction paper with the vector rho_k, Eq. 15, 18 and 19,
    vectorised over grasps.

    The newest measurement is matched to its most likely table point; each older one, in
    reverse order, to its most likely point behind the previous match by between
    ``rate_bounds_per_s`` x (time step) of normalised curve time (rho_kj in those bounds; a
    lower bound of 0 lets the hand hold a pose). A grasp's window closes once its matched
    time is below ``epsilon`` (the start of the grasp). A point enters L_k only if its table
    mean lies at least ``r_deg`` (l2, PC space) from the previous counted point's (Eq. 18;
    ``distances`` from `step_distances`, computed here when not given).
    Returns L'_k = L_k / l_k (Eq. 19), l_k and the matched time of the oldest point used.
    """
    n, g, m = rows.shape
    if distances is None:
        distances = step_distances(table_mean)
    flat_rows = rows.reshape(n, g * m)
    flat_dist = distances.reshape(-1)
    base = np.arange(g) * m  # offset of each grasp in a flattened (G, m') row
    base_dist = np.arange(g) * m * m
    lo_rate, hi_rate = rate_bounds_per_s
    start_index = epsilon * (m - 1)
    s = rows[n - 1].argmax(axis=1)
    total = flat_rows[n - 1, base + s].copy()
    count = np.ones(g, dtype=np.int64)
    last = s.copy()
    open_ = s >= start_index
    offsets: dict[tuple[int, int], np.ndarray] = {}
    for j in range(n - 2, -1, -1):
        if not open_.any():
            break
        dt = time_s[j + 1] - time_s[j]
        back_min = math.floor(lo_rate * dt * (m - 1) + 1e-9)
        back_max = max(math.ceil(hi_rate * dt * (m - 1) - 1e-9), back_min)
        back = offsets.get((back_min, back_max))
        if back is None:
            back = offsets.setdefault((back_min, back_max), np.arange(back_min, back_max + 1))
        # Candidates s - back for back in [back_min, back_max], clipped at the curve start.
        candidates = s[:, None] - back[None, :]
        np.maximum(candidates, 0, out=candidates)
        row = flat_rows[j]
        best = row[base[:, None] + candidates].argmax(axis=1)
        new_s = np.where(open_, candidates[np.arange(g), best], s)
        counted = open_ & (flat_dist[base_dist + new_s * m + last] >= r_deg)
        total += row[base + new_s] * counted
        count += counted
        last = np.where(counted, new_s, last)
        s = new_s
        open_ &= s >= start_index
    return total / count, count, s / (m - 1)


@dataclass(frozen=True)
class TrajectoryParams:
    """Online matching of Sec. II-C-2 of the grasp-prediction paper. ``time_scaling``:
    "scalar" (Eq. 16) or "algorithm1" (Algorithm 1 with Eq. 18-19).
    ``rho_bounds_per_s``: normalised curve time per second of measurement time, the grid
    range of the scalar rho (``n_rho`` geometric steps) and the per-step bounds of the vector
    rho (its lower bound is 0: a held pose). 0.25-2.5 /s spans grasps of 0.4-4 s.
    ``epsilon``: window-closing tolerance (normalised time); ``r_deg``: Eq. 18 distance;
    ``measurement_variance_deg2``: added to the table variance (0: the paper's Eq. 14);
    ``max_history``: samples kept by the streaming predictor. Values are our choices."""

    time_scaling: str = "scalar"
    rho_bounds_per_s: tuple[float, float] = (0.25, 2.5)
    n_rho: int = 48
    epsilon: float = 0.02
    r_deg: float = 0.5
    measurement_variance_deg2: float = 0.0
    max_history: int = 200

    def __post_init__(self) -> None:
        if self.time_scaling not in TIME_SCALINGS:
            raise ConfigError(f"time_scaling {self.time_scaling!r}; valid: {', '.join(TIME_SCALINGS)}")
        lo, hi = self.rho_bounds_per_s
        if not 0.0 < lo < hi:
            raise ConfigError(f"rho_bounds_per_s must satisfy 0 < low < high, got {self.rho_bounds_per_s}")
        if self.n_rho < 1 or self.max_history < 2:
            raise ConfigError("n_rho must be >= 1 and max_history >= 2")
        if self.epsilon < 0 or self.r_deg < 0 or self.measurement_variance_deg2 < 0:
            raise ConfigError("epsilon, r_deg and measurement_variance_deg2 must be >= 0")

    @property
    def rho_grid_per_s(self) -> np.ndarray:
        return np.geomspace(*self.rho_bounds_per_s, self.n_rho)


def predict_prefixes(
    table: GpTable, phi: np.ndarray, time_s: np.ndarray, prefix_lengths: Sequence[int], params: TrajectoryParams
) -> tuple[np.ndarray, np.ndarray]:
    """Predicted grasp (Eq. 17 of the grasp-prediction paper) and L' for each prefix of one
    measured trial (``phi`` (n, p) projected, ``time_s`` (n,) with the motion starting at
    ``time_s[0]``): the batch form of `TrajectoryPredictor`, computing the Eq. 14 rows once."""
    var = table.var + params.measurement_variance_deg2
    rows = loglik_rows(table.mean, var, phi)
    elapsed = np.asarray(time_s, dtype=np.float64) - time_s[0]
    grasps = np.asarray(table.grasps)
    rho_grid = params.rho_grid_per_s
    distances = step_distances(table.mean) if params.time_scaling == "algorithm1" else None
    preds, scores = [], []
    for n in prefix_lengths:
        if params.time_scaling == "scalar":
            score, _ = match_scalar(rows[:n], elapsed[:n], rho_grid)
        else:
            lo_hi = (0.0, params.rho_bounds_per_s[1])
            score, _, _ = match_algorithm1(
                rows[:n], elapsed[:n], table.mean, lo_hi, params.epsilon, params.r_deg, distances
            )
        preds.append(grasps[int(np.argmax(score))])
        scores.append(score)
    return np.asarray(preds), np.stack(scores)


@dataclass(frozen=True)
class TrajectoryPrediction:
    """``grasp``: Eq. 17's argmax; ``log_likelihood``: L'_k per grasp of ``grasps``;
    ``n_used``: l_k (points counted per grasp)."""

    grasp: int
    grasps: tuple[int, ...]
    log_likelihood: np.ndarray
    n_used: np.ndarray


class TrajectoryPredictor:
    """Streaming trajectory-based prediction (Sec. II-C-2 of the grasp-prediction paper,
    Eq. 14-19 and Algorithm 1): call `update` once per sample.

    Each update projects the sample (16 joints reduced by ``coupling``, or 12 DOF) with
    Eq. 4, appends its Eq. 14 row (G x m') to the history and re-runs the matching of
    ``params.time_scaling`` (Eq. 16, or Algorithm 1), then takes Eq. 17's argmax. Cost grows
    with the history, capped at ``max_history`` samples; past the cap the oldest kept sample
    stands in for the motion start of the scalar time scaling.
    """

    def __init__(
        self,
        table: GpTable,
        pca: PcaModel,
        params: TrajectoryParams = TrajectoryParams(),
        coupling: HandCoupling = HandCoupling(),
    ) -> None:
        self.table = table
        self.pca = pca
        self.params = params
        self.coupling = coupling
        self._var = table.var + params.measurement_variance_deg2
        self._inv_var = 1.0 / self._var
        self._const = -0.5 * (np.log(self._var) + _LOG_2PI).sum(axis=1)  # (G, m')
        g, _p, m = table.mean.shape
        cap = 2 * params.max_history
        self._rows = np.empty((cap, g, m))
        self._times = np.empty(cap)
        self._grasps = np.asarray(table.grasps)
        self._rho_grid = params.rho_grid_per_s
        self._distances = step_distances(table.mean) if params.time_scaling == "algorithm1" else None
        self.reset()

    def reset(self) -> None:
        """Forget the history; the next sample is the motion start (scalar time scaling)."""
        self._start = 0
        self._end = 0

    def _append(self, time_s: float, row: np.ndarray) -> None:
        cap = self._rows.shape[0]
        if self._end == cap:
            keep = self.params.max_history - 1
            self._rows[:keep] = self._rows[self._end - keep : self._end]
            self._times[:keep] = self._times[self._end - keep : self._end]
            self._start, self._end = 0, keep
        if self._end > self._start and time_s <= self._times[self._end - 1]:
            raise ConfigError(f"time_s must increase: {time_s} after {self._times[self._end - 1]}")
        self._rows[self._end] = row
        self._times[self._end] = time_s
        self._end += 1
        if self._end - self._start > self.params.max_history:
            self._start = self._end - self.params.max_history

    def update(self, time_s: float, angles_deg: np.ndarray) -> TrajectoryPrediction:
        a = np.asarray(angles_deg, dtype=np.float64)
        if a.shape == (16,):
            a = self.coupling.reduce(a)
        elif a.shape != (self.pca.components.shape[0],):
            raise ConfigError(f"angles_deg must have 16 joints or {self.pca.components.shape[0]} DOF, got {a.shape}")
        phi = a @ self.pca.components
        d = phi[None, :, None] - self.table.mean
        self._append(float(time_s), self._const - 0.5 * (d * d * self._inv_var).sum(axis=1))
        rows = self._rows[self._start : self._end]
        times = self._times[self._start : self._end]
        if self.params.time_scaling == "scalar":
            score, _ = match_scalar(rows, times - times[0], self._rho_grid)
            n_used = np.full(len(self._grasps), rows.shape[0])
        else:
            lo_hi = (0.0, self.params.rho_bounds_per_s[1])
            score, n_used, _ = match_algorithm1(
                rows, times, self.table.mean, lo_hi, self.params.epsilon, self.params.r_deg, self._distances
            )
        return TrajectoryPrediction(int(self._grasps[int(np.argmax(score))]), tuple(self.table.grasps), score, n_used)
