"""The glove's streaming grasp predictor and the one place its models are trained.

`fit_glove_predictor` fits the trajectory-based predictor of Sec. II-C of the grasp-prediction
paper (PCA of Eq. 1-4 on the final postures, the GP table of Eq. 10-13, streaming Eq. 14-17)
on any set of glove reaches; `train_glove_predictor` (`experiment.py`) feeds it MuJoCo
recordings, `make_glove_predictor` minimum-jerk reaches drawn without MuJoCo. `GlovePredictor`
wraps the result for the control loop: P(grasp) = softmax of Eq. 16's L'_k, whose top value
is the confidence w of Eq. 22.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.human.wearer import GLOVE_GRASP_NAMES, GLOVE_TARGETS_RAD
from hapticsim.prediction.dataset import minimum_jerk
from hapticsim.prediction.pca import fit_pca
from hapticsim.prediction.trajectory import GpParams, TrajectoryParams, TrajectoryPrediction, \
    TrajectoryPredictor, fit_gp_table, resample_normalized
from hapticsim.systems.glove.linkage_design import EQ21_MCP_DIP, EQ21_MCP_PIP, THUMB_MCP_IP
from hapticsim.systems.glove.plant import POT_NOISE_DEG

_EXPAND = np.zeros((14, 5))
_EXPAND[0, 0], _EXPAND[1, 0] = 1.0, 1.0 / THUMB_MCP_IP
for _i in range(4):
    _EXPAND[2 + 3 * _i : 5 + 3 * _i, 1 + _i] = (1.0, 1.0 / EQ21_MCP_PIP, 1.0 / EQ21_MCP_DIP)


def expand_eq21(mcp_deg: np.ndarray) -> np.ndarray:
    """Five MCP angles (last axis, `GLOVE_DIGITS` order) -> the 14 glove-coupled joint angles of
    `GLOVE_EXPANDED_NAMES` by Eq. 21 (PIP = MCP / 1.02, DIP = MCP / 1.15; thumb IP = MCP / 1.167)."""
    a = np.asarray(mcp_deg, dtype=np.float64)
    if a.shape[-1] != 5:
        raise ConfigError(f"expected 5 MCP angles on the last axis, got shape {a.shape}")
    return a @ _EXPAND.T


class GlovePredictor:
    """Streaming trajectory prediction on the glove's five MCP readings: `update` expands them
    by Eq. 21 (when trained so), runs `TrajectoryPredictor` (Eq. 14-17) and returns the
    prediction with P(grasp) = softmax of the L'_k (the confidence w of Eq. 22 is its top value).
    Classes are indices into ``grasps``."""

    def __init__(self, predictor: TrajectoryPredictor, grasps: tuple[str, ...], eq21_expansion: bool) -> None:
        unknown = [g for g in grasps if g not in GLOVE_GRASP_NAMES]
        if unknown:
            raise ConfigError(f"unknown grasp(s) {unknown}; valid: {', '.join(GLOVE_GRASP_NAMES)}")
        self.predictor = predictor
        self.grasps = tuple(grasps)
        self.eq21_expansion = eq21_expansion

    def reset(self) -> None:
        self.predictor.reset()

    def update(self, time_s: float, mcp_deg: np.ndarray) -> tuple[TrajectoryPrediction, np.ndarray]:
        a = np.asarray(mcp_deg, dtype=np.float64)
        out = self.predictor.update(time_s, expand_eq21(a) if self.eq21_expansion else a)
        score = out.log_likelihood - np.max(out.log_likelihood)
        e = np.exp(score)
        return out, e / e.sum()


def fit_glove_predictor(time_s: Sequence[np.ndarray], angles: Sequence[np.ndarray], labels: Sequence[int],
                        grasps: tuple[str, ...], n_components: int, gp: GpParams,
                        trajectory: TrajectoryParams, eq21_expansion: bool) -> GlovePredictor:
    """Fit a `GlovePredictor` on reaches: ``angles[i]`` (n_i, d) sampled at ``time_s[i]`` (n_i,),
    already Eq. 21-expanded when ``eq21_expansion``; ``labels[i]`` indexes ``grasps``. PCA (Eq. 1-4)
    of the final postures with ``n_components``, GP table (Eq. 10-13) of the time-normalised
    curves projected on it, streaming parameters ``trajectory`` (Eq. 14-17)."""
    pca = fit_pca(np.stack([a[-1] for a in angles]), n_components)
    curves = np.stack([resample_normalized(t, a, gp.n_resample) for t, a in zip(time_s, angles, strict=True)])
    table = fit_gp_table(curves @ pca.components, labels, tuple(range(len(grasps))), gp)
    return GlovePredictor(TrajectoryPredictor(table, pca, trajectory), grasps, eq21_expansion)


def make_glove_predictor(seed: int = 0, trials_per_grasp: int = 5) -> GlovePredictor:
    """Trajectory predictor (Eq. 10-17) over the five MCP angles (no Eq. 21 expansion, 3 PCs),
    trained on **synthetic** glove reaches drawn without MuJoCo: per grasp ``trials_per_grasp``
    minimum-jerk reaches from the open hand, 1.0-1.6 s, 20 Hz, with the potentiometer's
    U(-6.3, 6.3) deg noise. Classes: `GLOVE_GRASP_NAMES`."""
    rng = np.random.default_rng(seed)
    times, paths, labels = [], [], []
    for k, target in enumerate(np.degrees(GLOVE_TARGETS_RAD)):
        for _ in range(trials_per_grasp):
            duration = rng.uniform(1.0, 1.6)
            t = np.arange(0.0, duration + 1e-9, 0.05)
            path = target * minimum_jerk(t / duration)[:, None]
            paths.append(path + rng.uniform(-POT_NOISE_DEG, POT_NOISE_DEG, path.shape))
            times.append(t)
            labels.append(k)
    trajectory = TrajectoryParams(measurement_variance_deg2=POT_NOISE_DEG**2 / 3.0, max_history=60)
    return fit_glove_predictor(times, paths, labels, GLOVE_GRASP_NAMES, 3, GpParams(n_resample=25), trajectory,
                               eq21_expansion=False)

