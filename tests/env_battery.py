"""Helpers shared by the env test files (dm_control-style battery run over every env)."""

import numpy as np


def rollout(env, seed, steps, action_seed=123):
    """Observations and rewards of `steps` random actions after `reset(seed)`, flattened."""
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    rng = np.random.default_rng(action_seed)
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        trace.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return np.concatenate(trace)
