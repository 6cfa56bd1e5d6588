"""Export a stable-baselines3 actor to the pickle-free policy files of `controllers.policy`.

The deterministic actor only: PPO's `mlp_extractor.policy_net` + `action_net` (the
Gaussian mean, clipped to the action bounds at use), SAC's `latent_pi` + `mu` (squashed
by tanh), TD3's `actor.mu` (ends in tanh). The observation statistics come from the
VecNormalize wrapper (or identity without one). `export_policy` checks that the numpy
network reproduces SB3's `predict(..., deterministic=True)` on the observations given.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim.controllers.policy import POLICY_FORMAT, POLICY_JSON, POLICY_NPZ, NumpyPolicy
from hapticsim.errors import ConfigError


def _linear_layers(modules) -> tuple[list[tuple[np.ndarray, np.ndarray]], set[str]]:
    import torch.nn as nn  # optional at import time: only an export needs torch

    layers, activations = [], set()
    for m in modules:
        if isinstance(m, nn.Linear):
            layers.append((m.weight.detach().cpu().numpy().T.copy(), m.bias.detach().cpu().numpy().copy()))
        elif isinstance(m, nn.Tanh):
            activations.add("tanh")
        elif isinstance(m, nn.ReLU):
            activations.add("relu")
    return layers, activations


def actor_layers(model) -> tuple[list[tuple[np.ndarray, np.ndarray]], str, str]:
    """(layers [(W, b)], activation, output) of an SB3 PPO, SAC or TD3 model's actor."""
    name = type(model).__name__
    if name == "PPO":
        hidden, acts = _linear_layers(model.policy.mlp_extractor.policy_net)
        out, _ = _linear_layers([model.policy.action_net])
        output = "clip"
    elif name == "SAC":
        hidden, acts = _linear_layers(model.actor.latent_pi)
        out, _ = _linear_layers([model.actor.mu])
        output = "tanh"
    elif name == "TD3":
        layers, acts = _linear_layers(model.actor.mu)
        hidden, out = layers[:-1], layers[-1:]
        if len(acts) > 1:  # the final Tanh is the output squashing, not a hidden activation
            acts.discard("tanh")
        output = "tanh"
    else:
        raise ConfigError(f"cannot export a {name} model; valid: PPO, SAC, TD3")
    if len(acts) > 1:
        raise ConfigError(f"the {name} actor mixes activations {sorted(acts)}")
    return hidden + out, (acts.pop() if acts else "tanh"), output


def export_policy(model, vecnormalize, out_dir: str | Path, metadata: dict[str, Any],
                  check_obs: np.ndarray | None = None) -> NumpyPolicy:
    """Write ``policy.npz`` and ``policy.json`` into `out_dir` (atomically) and return the
    loaded `NumpyPolicy`; `check_obs` (n, obs_dim): raw observations to compare on."""
    out_dir = Path(out_dir)
    layers, activation, output = actor_layers(model)
    obs_dim = layers[0][0].shape[0]
    if vecnormalize is not None:
        mean, var = vecnormalize.obs_rms.mean, vecnormalize.obs_rms.var
        clip_obs, eps = float(vecnormalize.clip_obs), float(vecnormalize.epsilon)
    else:
        mean, var, clip_obs, eps = np.zeros(obs_dim), np.ones(obs_dim) - 1e-8, 1e30, 1e-8
    arrays = {f"w{i}": w for i, (w, _) in enumerate(layers)}
    arrays.update({f"b{i}": b for i, (_, b) in enumerate(layers)})
    arrays.update(obs_mean=np.asarray(mean, dtype=np.float64), obs_var=np.asarray(var, dtype=np.float64))
    meta = {"format": POLICY_FORMAT, **metadata, "obs_dim": int(obs_dim), "action_dim": int(layers[-1][0].shape[1]),
            "activation": activation, "output": output, "clip_obs": clip_obs, "epsilon": eps,
            "algo": type(model).__name__.lower()}
    tmp_npz, tmp_json = out_dir / (POLICY_NPZ + ".tmp.npz"), out_dir / (POLICY_JSON + ".tmp")
    np.savez(tmp_npz, **arrays)
    tmp_json.write_text(json.dumps(meta, indent=2, default=float) + "\n")
    os.replace(tmp_npz, out_dir / POLICY_NPZ)
    os.replace(tmp_json, out_dir / POLICY_JSON)
    policy = NumpyPolicy.load(out_dir)
    if check_obs is not None:
        check_obs = np.asarray(check_obs, dtype=np.float32)
        normed = vecnormalize.normalize_obs(check_obs) if vecnormalize is not None else check_obs
        expected, _ = model.predict(normed, deterministic=True)
        ours = np.stack([policy(o) for o in check_obs])
        if not np.allclose(ours, expected, atol=1e-4):
            raise RuntimeError(f"exported policy differs from SB3's by {np.max(np.abs(ours - expected)):.3g}")
    return policy
