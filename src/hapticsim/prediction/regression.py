"""Regression-based grasp prediction: Eq. 5-9 of the grasp-prediction paper (Sec. II-B).

Per sample, in the PC space of Eq. 4, vectorised over PCs and grasps:

    beta_i(t)        least-squares slope of PC i over its last tau^-_i seconds
    psi(t)         = phi(t) + beta(t) (tau^+ - t)                                 (Eq. 5)
    tau^-_i(t+1)   = tau0^- (1 + |1 - zeta beta_i(t)|)                             (Eq. 6)
    tau^+(t+1)     = mean_j argmin_tau sum_i |beta_i tau - phi_ij + b_ij| / (p sqrt(beta_i^2 + 1))  (Eq. 7)
    s_k(t)         = sum_i lambda_i |phi_ik - psi_i(t)|^gamma / |phi_ik|           (Eq. 8)
    c_k(t)         = int_0^t alpha (1 - s_k - mu)^sigma dt                         (Eq. 9)

Our reading where the paper is ambiguous (stated so that it can be changed):

* Eq. 7: b_ij is grasp j's initial pose and phi_ij its final pose, so each term is the
  distance from (tau, phi_ij) to the line through (0, b_ij) with slope beta_i; tau^+ is
  therefore the completion time counted from the motion start, and Eq. 5 extrapolates over
  the time left, tau^+ - t (never negative). The argmin of a sum of absolute values is the
  weighted median of the per-PC roots (phi_ij - b_ij) / beta_i, computed in closed form;
  each grasp's argmin is constrained to [t, ``max_completion_time_s``].
* Eq. 8: lambda_i are the eigenvalues normalised over the p PCs, the power applies to the
  magnitude, and |phi_ik| is floored at ``score_floor_deg`` (a PC whose final value is near 0
  would otherwise dominate).
* Eq. 9: (x)^sigma is sign(x) |x|^sigma, so the confidence falls while s_k > 1 - mu (the
  paper's penalty); it is integrated with the sample period. The predicted grasp is the
  most confident one once any c_k >= ``confidence_threshold``; before that, none.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.prediction.grasps import HandCoupling
from hapticsim.prediction.pca import PcaModel

__all__ = [
    "RegressionParams",
    "RegressionModel",
    "RegressionPrediction",
    "RegressionPredictor",
    "completion_time_s",
    "windowed_slopes",
]


@dataclass(frozen=True)
class RegressionParams:
    """Tuning parameters of Eq. 6-9 of the grasp-prediction paper (the paper chose its values empirically and does not give
    them; these are ours). ``window_base_s`` tau0^-, ``zeta_s_per_deg`` zeta (beta is in PC
    degrees per second), ``gamma``, ``alpha_per_s``, ``sigma``, ``mu``, ``confidence_threshold``
    c_k_min, ``initial_completion_time_s`` tau^+ before the first estimate,
    ``max_completion_time_s`` its cap, ``score_floor_deg`` (Eq. 8 denominator floor),
    ``search_grasps`` the Eq. 7 search set (None: every modelled grasp; the paper suggests
    the 8 seminal grasps), ``max_history`` samples kept.

    How the defaults were chosen: on one synthetic subject of a tuning seed (123, not the
    seed the evaluation reports), with the Eq. 20 noise, we compared tau0 in {0.1, 0.2, 0.3,
    0.5} s, mu in {0.3 .. 0.7} and thresholds {0.02, 0.05, 0.1, 0.2} and kept the most accurate
    setting that converges in about 90 % of trials. A lower mu or threshold converges
    earlier and less accurately (the speed-accuracy trade of Sec. III-A)."""

    window_base_s: float = 0.3
    zeta_s_per_deg: float = 0.01
    gamma: float = 1.0
    alpha_per_s: float = 1.0
    sigma: float = 1.0
    mu: float = 0.4
    confidence_threshold: float = 0.05
    initial_completion_time_s: float = 1.0
    max_completion_time_s: float = 5.0
    score_floor_deg: float = 10.0
    search_grasps: tuple[int, ...] | None = None
    max_history: int = 200

    def __post_init__(self) -> None:
        positive = ("window_base_s", "gamma", "alpha_per_s", "sigma", "initial_completion_time_s",
                    "max_completion_time_s", "score_floor_deg")  # fmt: skip
        for name in positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if self.zeta_s_per_deg < 0 or self.confidence_threshold < 0 or self.max_history < 2:
            raise ConfigError("zeta_s_per_deg and confidence_threshold must be >= 0, max_history >= 2")


@dataclass(frozen=True)
class RegressionModel:
    """What Eq. 7-8 of the grasp-prediction paper need per grasp: ``final_pc`` phi_k (G, p),
    ``initial_pc`` b_k (G, p), and the PCA (for Eq. 4 and the lambda_i of Eq. 8)."""

    grasps: tuple[int, ...]
    final_pc: np.ndarray
    initial_pc: np.ndarray
    pca: PcaModel

    def __post_init__(self) -> None:
        for name in ("final_pc", "initial_pc"):
            array = np.array(getattr(self, name), dtype=np.float64, copy=True)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        shape = (len(self.grasps), self.pca.n_components)
        if self.final_pc.shape != shape or self.initial_pc.shape != shape:
            raise ConfigError(f"final_pc and initial_pc must have shape {shape}")

    @classmethod
    def from_trials(
        cls, pca: PcaModel, labels: Sequence[int], first_12: np.ndarray, last_12: np.ndarray, grasps: Sequence[int]
    ) -> RegressionModel:
        """Mean initial and final pose per grasp of training trials (12-DOF rows)."""
        labels = np.asarray(labels)
        first = pca.project(first_12)
        last = pca.project(last_12)
        missing = [k for k in grasps if not np.any(labels == k)]
        if missing:
            raise ConfigError(f"no training trial for grasp(s) {missing}")
        final = np.stack([last[labels == k].mean(axis=0) for k in grasps])
        initial = np.stack([first[labels == k].mean(axis=0) for k in grasps])
        return cls(tuple(int(k) for k in grasps), final, initial, pca)


def windowed_slopes(time_s: np.ndarray, phi: np.ndarray, windows_s: np.ndarray) -> np.ndarray:
    """beta_i of Eq. 5-6 of the grasp-prediction paper: least-squares slope of each column of
    ``phi`` (n, p) over the samples within ``windows_s[i]`` seconds of the newest one (always at
    least the newest two)."""
    t = np.asarray(time_s, dtype=np.float64)
    n = t.shape[0]
    if n < 2:
        return np.zeros(phi.shape[1])
    w = (t[:, None] >= t[-1] - windows_s[None, :] - 1e-12).astype(np.float64)
    w[-2:] = 1.0
    sw = w.sum(axis=0)
    t_mean = (w * t[:, None]).sum(axis=0) / sw
    y_mean = (w * phi).sum(axis=0) / sw
    dt = t[:, None] - t_mean
    return (w * dt * (phi - y_mean)).sum(axis=0) / (w * dt * dt).sum(axis=0)


def completion_time_s(beta: np.ndarray, final_pc: np.ndarray, initial_pc: np.ndarray) -> np.ndarray:
    """The inner argmin of Eq. 7 of the grasp-prediction paper, per grasp: the weighted median of
    (phi_ij - b_ij) / beta_i with weights |beta_i| / (p sqrt(beta_i^2 + 1)). ``beta`` (p,),
    poses (G, p) -> (G,); NaN for a grasp when every slope is zero (the objective is then flat)."""
    beta = np.asarray(beta, dtype=np.float64)
    p = beta.shape[0]
    moving = beta != 0.0
    if not moving.any():
        return np.full(final_pc.shape[0], np.nan)
    b = beta[moving]
    roots = (final_pc[:, moving] - initial_pc[:, moving]) / b
    weights = np.abs(b) / (p * np.sqrt(b * b + 1.0))
    order = np.argsort(roots, axis=1)
    sorted_roots = np.take_along_axis(roots, order, axis=1)
    cum = np.cumsum(weights[order], axis=1)
    first = np.argmax(cum >= 0.5 * weights.sum() - 1e-15, axis=1)
    return sorted_roots[np.arange(roots.shape[0]), first]


@dataclass(frozen=True)
class RegressionPrediction:
    """``grasp``: the predicted grasp or None before any confidence reaches the threshold;
    ``score`` s_k and ``confidence`` c_k per grasp of ``grasps``; ``completion_time_s``
    tau^+ used in Eq. 5; ``extrapolated_pc`` psi."""

    grasp: int | None
    grasps: tuple[int, ...]
    score: np.ndarray
    confidence: np.ndarray
    completion_time_s: float
    extrapolated_pc: np.ndarray


class RegressionPredictor:
    """Streaming regression-based prediction (Eq. 5-9 of the grasp-prediction paper; see the
    module docstring for our reading): call `update` once per sample; the first sample after
    `reset` is the motion start."""

    def __init__(
        self, model: RegressionModel, params: RegressionParams = RegressionParams(),
        coupling: HandCoupling = HandCoupling(),
    ) -> None:  # fmt: skip
        self.model = model
        self.params = params
        self.coupling = coupling
        grasps = np.asarray(model.grasps)
        if params.search_grasps is None:
            self._search = np.arange(len(grasps))
        else:
            unknown = [k for k in params.search_grasps if k not in model.grasps]
            if unknown:
                raise ConfigError(f"search_grasps {unknown} are not modelled; valid: {list(model.grasps)}")
            self._search = np.array([model.grasps.index(k) for k in params.search_grasps])
        self._lambda = model.pca.normalized_eigenvalues
        self._denominator = np.maximum(np.abs(model.final_pc), params.score_floor_deg)
        p = model.pca.n_components
        self._phi = np.empty((params.max_history, p))
        self._t = np.empty(params.max_history)
        self.reset()

    def reset(self) -> None:
        p = self.model.pca.n_components
        self._n = 0
        self._start_s = 0.0
        self._windows_s = np.full(p, 2.0 * self.params.window_base_s)  # Eq. 6 at beta = 0
        self._tau_plus_s = self.params.initial_completion_time_s
        self._confidence = np.zeros(len(self.model.grasps))
        self._last_t = None

    def update(self, time_s: float, angles_deg: np.ndarray) -> RegressionPrediction:
        prm = self.params
        a = np.asarray(angles_deg, dtype=np.float64)
        if a.shape == (16,):
            a = self.coupling.reduce(a)
        elif a.shape != (self.model.pca.components.shape[0],):
            n_dof = self.model.pca.components.shape[0]
            raise ConfigError(f"angles_deg must have 16 joints or {n_dof} DOF, got {a.shape}")
        phi = self.model.pca.project(a)
        time_s = float(time_s)
        if self._last_t is not None and time_s <= self._last_t:
            raise ConfigError(f"time_s must increase: {time_s} after {self._last_t}")
        if self._n == 0:
            self._start_s = time_s
        if self._n == prm.max_history:
            self._phi[:-1], self._t[:-1] = self._phi[1:].copy(), self._t[1:].copy()
            self._n -= 1
        self._phi[self._n], self._t[self._n] = phi, time_s - self._start_s
        self._n += 1
        t_rel = self._t[self._n - 1]
        beta = windowed_slopes(self._t[: self._n], self._phi[: self._n], self._windows_s)
        horizon = max(self._tau_plus_s - t_rel, 0.0)
        psi = phi + beta * horizon  # Eq. 5
        err = np.abs(self.model.final_pc - psi[None, :]) ** prm.gamma / self._denominator
        score = err @ self._lambda  # Eq. 8
        dt = 0.0 if self._last_t is None else time_s - self._last_t
        x = 1.0 - score - prm.mu
        self._confidence = self._confidence + prm.alpha_per_s * np.sign(x) * np.abs(x) ** prm.sigma * dt  # Eq. 9
        tau_used = self._tau_plus_s
        # Eq. 6 and 7 for the next sample.
        self._windows_s = prm.window_base_s * (1.0 + np.abs(1.0 - prm.zeta_s_per_deg * beta))
        per_grasp = completion_time_s(beta, self.model.final_pc[self._search], self.model.initial_pc[self._search])
        if np.all(np.isfinite(per_grasp)):  # each argmin constrained to [t, max] (convex: a clip)
            self._tau_plus_s = float(np.clip(per_grasp, t_rel, prm.max_completion_time_s).mean())
        self._last_t = time_s
        best = int(np.argmax(self._confidence))
        grasp = int(self.model.grasps[best]) if self._confidence[best] >= prm.confidence_threshold else None
        return RegressionPrediction(grasp, self.model.grasps, score, self._confidence.copy(), tau_used, psi)
