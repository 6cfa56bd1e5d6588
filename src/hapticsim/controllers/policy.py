"""Learned policies as controllers: a numpy MLP read from an npz, no pickle, no torch.

A policy directory (written by `hapticsim train rl`, see `hapticsim.rl.export`) holds

- ``policy.npz``: arrays ``w0, b0, w1, b1, ...`` (layer k maps ``x @ w_k + b_k``), and the
  observation normalisation ``obs_mean``, ``obs_var`` (VecNormalize's running statistics);
- ``policy.json``: metadata: ``format`` (`POLICY_FORMAT`), ``env_id``, ``env_kwargs``,
  ``obs_indices`` (which entries of the env's observation the network reads), ``obs_dim``,
  ``action_dim``, ``fixed_actions`` (action entries held constant in training),
  ``activation`` ("tanh" | "relu"), ``output`` ("clip": a Gaussian mean clipped to [-1, 1]
  as SB3's PPO does; "tanh": squashed as SAC/TD3 do), ``clip_obs``, ``epsilon``, and the
  training record (command, timesteps, seed, wall time, evaluation rewards).

`NumpyPolicy.load(dir)` checks every array's shape against the metadata and raises
`PolicyFileError` with one line naming the file and the mismatch. The network is the
deterministic actor: a = out(W_L h_{L-1} + b_L), h_k = act(W_k h_{k-1} + b_k),
h_0 = clip((o - mean) / sqrt(var + eps), -clip_obs, clip_obs).

Adapters to the controller protocols of the systems live next to those protocols:
`PolicyForceController` (AR10, `ForceController`) and `PolicyForceLaw` (finger,
`controllers.exploration.ForceLaw`) here; the glove's in `systems/glove/policy_assist.py`.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim.controllers.base import tripod_inputs
from hapticsim.controllers.fuzzy import RateEstimator
from hapticsim.errors import ConfigError

POLICY_FORMAT = "hapticsim-policy-v1"
POLICY_NPZ, POLICY_JSON = "policy.npz", "policy.json"
_ACTIVATIONS = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, 0.0)}


class PolicyFileError(ConfigError):
    """A policy file that is missing, corrupted or made for another env (one line)."""


def _default_root() -> Path:
    return Path(__file__).resolve().parent.parent / "data" / "rl"


def default_policy_dir(env_id: str) -> Path:
    """Where the shipped policy of `env_id` ("hapticsim/AR10Tripod-v0") lives."""
    return _default_root() / env_id.split("/")[-1]


def resolve_policy_dir(spec: str, env_id: str) -> Path:
    """The directory an ``rl`` / ``rl:DIR`` controller spec names (``rl``: the shipped one)."""
    name, sep, path = spec.partition(":")
    if name != "rl":
        raise ConfigError(f"not an rl spec: {spec!r}")
    return Path(path) if sep and path else default_policy_dir(env_id)


@dataclass(frozen=True)
class NumpyPolicy:
    """The deterministic actor of a trained policy (see the module docstring)."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    obs_mean: np.ndarray
    obs_var: np.ndarray
    metadata: dict[str, Any]

    @property
    def obs_dim(self) -> int:
        return int(self.weights[0].shape[0])

    @property
    def action_dim(self) -> int:
        return int(self.weights[-1].shape[1])

    @property
    def obs_indices(self) -> list[int]:
        return list(self.metadata["obs_indices"])

    @property
    def env_id(self) -> str:
        return str(self.metadata["env_id"])

    @classmethod
    def load(cls, directory: str | Path, env_id: str | None = None,
             obs_indices: list[int] | None = None, action_dim: int | None = None) -> "NumpyPolicy":
        """Read and check a policy directory; the optional arguments are what the caller
        needs (its env, the observation entries it can supply, its action size)."""
        directory = Path(directory)
        npz, meta_file = directory / POLICY_NPZ, directory / POLICY_JSON
        if not directory.is_dir():
            raise PolicyFileError(f"policy directory {str(directory)!r} does not exist")
        if not npz.is_file() or not meta_file.is_file():
            zips = sorted(p.name for p in directory.glob("*.zip"))
            hint = (f"; it holds SB3 zip files ({', '.join(zips)}), which contain pickled data and are "
                    "loaded only by `hapticsim train rl --resume` on the --out you name; `hapticsim train rl` "
                    "writes the policy files beside them at every new best evaluation" if zips else "")
            raise PolicyFileError(f"{str(directory)!r}: no {POLICY_NPZ} and {POLICY_JSON}{hint}")
        try:
            meta = json.loads(meta_file.read_text())
            if not isinstance(meta, dict):
                raise ValueError("not a JSON object")
        except (ValueError, UnicodeDecodeError) as exc:
            raise PolicyFileError(f"{meta_file}: not valid policy metadata ({exc})") from None
        if meta.get("format") != POLICY_FORMAT:
            raise PolicyFileError(f"{meta_file}: format {meta.get('format')!r}, expected {POLICY_FORMAT!r}")
        try:
            with np.load(npz, allow_pickle=False) as data:
                arrays = {k: np.asarray(data[k], dtype=np.float64) for k in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise PolicyFileError(f"{npz}: unreadable ({type(exc).__name__}: {exc})") from None
        n_layers = sum(1 for k in arrays if k.startswith("w"))
        try:
            weights = tuple(arrays[f"w{i}"] for i in range(n_layers))
            biases = tuple(arrays[f"b{i}"] for i in range(n_layers))
            obs_mean, obs_var = arrays["obs_mean"], arrays["obs_var"]
            obs_dim, act_dim = int(meta["obs_dim"]), int(meta["action_dim"])
            meta_indices = [int(i) for i in meta["obs_indices"]]
            activation, output = meta["activation"], meta["output"]
        except KeyError as exc:
            raise PolicyFileError(f"{npz}: missing entry {exc.args[0]!r}") from None
        if n_layers == 0:
            raise PolicyFileError(f"{npz}: no layers (w0, b0, ...)")
        if activation not in _ACTIVATIONS or output not in ("clip", "tanh"):
            raise PolicyFileError(f"{meta_file}: unknown activation {activation!r} or output {output!r}")
        width = obs_dim
        for i, (w, b) in enumerate(zip(weights, biases)):
            if w.ndim != 2 or w.shape[0] != width or b.shape != (w.shape[1],):
                raise PolicyFileError(f"{npz}: layer {i} has w {w.shape}, b {b.shape}; expected w ({width}, n), b (n,)")
            width = w.shape[1]
        if width != act_dim:
            raise PolicyFileError(f"{npz}: the network outputs {width} actions, {meta_file.name} says {act_dim}")
        if obs_mean.shape != (obs_dim,) or obs_var.shape != (obs_dim,) or len(meta_indices) != obs_dim:
            raise PolicyFileError(f"{npz}: observation size mismatch: network {obs_dim}, obs_mean "
                                  f"{obs_mean.shape}, obs_var {obs_var.shape}, obs_indices {len(meta_indices)}")
        if not all(np.all(np.isfinite(a)) for a in (*weights, *biases, obs_mean, obs_var)) or np.any(obs_var < 0):
            raise PolicyFileError(f"{npz}: non-finite weights or negative variances")
        if env_id is not None and meta.get("env_id") != env_id:
            raise PolicyFileError(f"{meta_file}: policy for env {meta.get('env_id')!r}, not {env_id!r}")
        if obs_indices is not None and meta_indices != list(obs_indices):
            raise PolicyFileError(f"{meta_file}: the policy reads observation entries {meta_indices} "
                                  f"({obs_dim} values); this controller supplies {list(obs_indices)}")
        if action_dim is not None and act_dim != action_dim:
            raise PolicyFileError(f"{meta_file}: the policy outputs {act_dim} actions; this controller needs {action_dim}")
        return cls(weights, biases, obs_mean, obs_var, meta)

    def normalise(self, obs: np.ndarray) -> np.ndarray:
        clip = float(self.metadata.get("clip_obs", 10.0))
        eps = float(self.metadata.get("epsilon", 1e-8))
        return np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + eps), -clip, clip)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The action in [-1, 1]^action_dim for one observation (the `obs_indices` entries)."""
        x = np.asarray(obs, dtype=np.float64).reshape(-1)
        if x.shape != (self.obs_dim,):
            raise ValueError(f"policy expects {self.obs_dim} observation values, got {x.shape}")
        h = self.normalise(x)
        act = _ACTIVATIONS[self.metadata["activation"]]
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            h = act(h @ w + b)
        out = h @ self.weights[-1] + self.biases[-1]
        return np.tanh(out) if self.metadata["output"] == "tanh" else np.clip(out, -1.0, 1.0)


#: AR10Tripod-v0 observation entries a force controller can compute itself: F_ref, the
#: three force magnitudes and their 5 Hz rates (entry 7, sigma_input, is the person's).
AR10_CONTROLLER_OBS = [0, 1, 2, 3, 4, 5, 6]
AR10_ENV_ID = "hapticsim/AR10Tripod-v0"


class PolicyForceController:
    """A policy trained on AR10Tripod-v0 (role force_controller) as a `ForceController`.

    Each call rebuilds the env's observation entries `AR10_CONTROLLER_OBS` from what a
    force controller sees: F_ref = reference_n[0] (the thumb's reference in every
    `finger_references` mode), ‖f_i‖, and d‖f_i‖/dt from the same 5 Hz `RateEstimator`
    the task uses, fed the same samples: the task's estimator starts with the first frame
    after reset, so the reset frame (the first call) gives rate 0 and is not a sample. The
    action maps to gains as the env does, K = (a + 1) / 2 * max_gain.
    """

    name = "rl"

    def __init__(self, policy: NumpyPolicy, dt_s: float) -> None:
        self.policy = policy
        self.max_gain = float(policy.metadata.get("env_kwargs", {}).get("max_gain", 1.0))
        self.rates = RateEstimator(dt_s, cutoff_hz=5.0, shape=(3,))
        self._reset_frame = True

    @classmethod
    def from_dir(cls, directory: str | Path, dt_s: float) -> "PolicyForceController":
        policy = NumpyPolicy.load(directory, AR10_ENV_ID, AR10_CONTROLLER_OBS, 3)
        role = policy.metadata.get("env_kwargs", {}).get("role", "force_controller")
        if role != "force_controller":
            raise PolicyFileError(f"{Path(directory) / POLICY_JSON}: trained in role {role!r}; "
                                  "a force controller needs role 'force_controller'")
        return cls(policy, dt_s)

    def reset(self) -> None:
        self.rates.reset()
        self._reset_frame = True

    def __call__(self, reference_n: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        reference, force = tripod_inputs(reference_n, force_n)
        ref = float(reference if reference.shape == () else reference[0])
        if self._reset_frame:
            self._reset_frame, rates = False, np.zeros(3)
        else:
            rates = self.rates.update(force)
        obs = np.clip(np.concatenate([[ref], force, rates]), [0, 0, 0, 0, -100, -100, -100],
                      [40, 70, 70, 70, 100, 100, 100]).astype(np.float32)
        return (self.policy(obs) + 1.0) * 0.5 * self.max_gain


#: FingerExplore-v0 observation entries a force law can compute: F_N, eps = F_N - F_d and
#: d(eps)/dt (the fuzzy law's inputs, Sec. 3.4).
FINGER_LAW_OBS = [0, 2, 3]
FINGER_ENV_ID = "hapticsim/FingerExplore-v0"


class PolicyForceLaw:
    """A policy trained on FingerExplore-v0 as the force law K(F_N, F_d) of Sec. 3.4.

    Trained with the step S_v held at the bench's 0.45 mm (`fixed_actions`), it reads
    F_N, eps_t and its backward difference (env observation entries 0, 2, 3, clipped as
    the env clips them) and returns K = a * k_max (the env's mapping).
    """

    def __init__(self, policy: NumpyPolicy, dt_s: float = 0.01) -> None:
        self.policy = policy
        self.dt_s = float(dt_s)
        self.k_max = float(policy.metadata.get("k_max", 1.0))
        self.reset()

    @classmethod
    def from_dir(cls, directory: str | Path, dt_s: float = 0.01) -> "PolicyForceLaw":
        return cls(NumpyPolicy.load(directory, FINGER_ENV_ID, FINGER_LAW_OBS, 1), dt_s)

    def reset(self) -> None:
        self._previous_error: float | None = None

    def __call__(self, normal_force_n: float, target_force_n: float) -> float:
        error = float(normal_force_n) - float(target_force_n)
        rate = 0.0 if self._previous_error is None else (error - self._previous_error) / self.dt_s
        self._previous_error = error
        obs = np.clip([normal_force_n, error, rate], [0.0, -5.0, -100.0], [5.0, 5.0, 100.0]).astype(np.float32)
        return float(self.policy(obs)[0]) * self.k_max
