"""PCA of hand postures: Eq. 1-4 of the grasp-prediction paper.

    theta = [theta_1 .. theta_12]                 (Eq. 1, one 12-DOF pose)
    X = [theta_1 .. theta_N]^T, mean-centred       (Eq. 2, N poses, final poses by default)
    W = [PC_1 .. PC_p], eigenvectors of X^T X      (Eq. 3, ordered by eigenvalue, p = 6)
    phi = theta W                                  (Eq. 4)

Eigenvalues are those of the sample covariance X^T X / (N - 1), as sklearn reports them.
Each PC's sign is fixed so that its largest-magnitude loading is positive (deterministic;
PCs are defined only up to sign).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hapticsim.errors import ConfigError

__all__ = ["PcaModel", "fit_pca", "DEFAULT_N_COMPONENTS"]

#: p = 6 PCs (Sec. II-A).
DEFAULT_N_COMPONENTS = 6


@dataclass(frozen=True)
class PcaModel:
    """``components`` W (n_dof, p); ``eigenvalues`` lambda_1 >= .. >= lambda_p (deg^2);
    ``explained_variance_ratio`` lambda_i / trace(cov); ``mean_deg`` the mean pose of X."""

    mean_deg: np.ndarray
    components: np.ndarray
    eigenvalues: np.ndarray
    explained_variance_ratio: np.ndarray

    def __post_init__(self) -> None:
        for name in ("mean_deg", "components", "eigenvalues", "explained_variance_ratio"):
            array = np.array(getattr(self, name), dtype=np.float64, copy=True)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @property
    def n_components(self) -> int:
        return self.components.shape[1]

    @property
    def normalized_eigenvalues(self) -> np.ndarray:
        """lambda_i / sum of the p kept eigenvalues (the weights of Eq. 8)."""
        return self.eigenvalues / self.eigenvalues.sum()

    def project(self, theta_deg: np.ndarray) -> np.ndarray:
        """Eq. 4 of the grasp-prediction paper as written, phi = theta W (no centring); last axis n_dof -> p."""
        return np.asarray(theta_deg, dtype=np.float64) @ self.components

    def transform(self, theta_deg: np.ndarray) -> np.ndarray:
        """(theta - mean) W, the centred scores (what sklearn's ``transform`` returns)."""
        return (np.asarray(theta_deg, dtype=np.float64) - self.mean_deg) @ self.components

    def reconstruct(self, phi: np.ndarray) -> np.ndarray:
        """Inverse of `project` restricted to the PC subspace: theta ~= phi W^T."""
        return np.asarray(phi, dtype=np.float64) @ self.components.T


def fit_pca(postures_deg: np.ndarray, n_components: int = DEFAULT_N_COMPONENTS) -> PcaModel:
    """Eq. 2-3 of the grasp-prediction paper: eigen-decompose the covariance of the mean-centred design matrix
    ``postures_deg`` (N, n_dof) and keep the ``n_components`` largest PCs."""
    x = np.asarray(postures_deg, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 2:
        raise ConfigError(f"postures must be an (N >= 2, n_dof) array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ConfigError("postures contain non-finite values")
    n_dof = x.shape[1]
    if not 1 <= n_components <= n_dof:
        raise ConfigError(f"n_components must lie in 1..{n_dof}, got {n_components!r}")
    mean = x.mean(axis=0)
    centred = x - mean
    cov = centred.T @ centred / (x.shape[0] - 1)
    eigenvalues, vectors = np.linalg.eigh(cov)
    order = np.argsort(eigenvalues)[::-1]
    eigenvalues = np.clip(eigenvalues[order], 0.0, None)
    vectors = vectors[:, order]
    signs = np.sign(vectors[np.argmax(np.abs(vectors), axis=0), np.arange(n_dof)])
    vectors = vectors * np.where(signs == 0, 1.0, signs)
    total = eigenvalues.sum()
    ratio = eigenvalues / total if total > 0 else np.zeros_like(eigenvalues)
    return PcaModel(mean, vectors[:, :n_components], eigenvalues[:n_components], ratio[:n_components])
