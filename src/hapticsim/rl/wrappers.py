"""The policy's view of an env: a subset of the observation and some actions held fixed.

A controller protocol sees less than the env does (an AR10 `ForceController` does not
see the person's sigma_input; a finger force law picks K but not the step S_v), so a
policy meant to run as that controller is trained on exactly what the controller can
supply: `PolicyView` passes `obs_indices` of the observation and fills the actions in
`fixed_actions` (index -> normalised value in [-1, 1]) itself.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hapticsim.errors import ConfigError


class PolicyView(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Observation entries `obs_indices` of `env`; the actions not in `fixed_actions`.

    Observation space: `Box(low[obs_indices], high[obs_indices])` of the env's.
    Action space: `Box(-1, 1, (n_free,))`, the free entries in index order.
    Rewards, termination and info are the env's.
    """

    def __init__(self, env: gym.Env, obs_indices: Sequence[int] | None = None,
                 fixed_actions: Mapping[int, float] | None = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, obs_indices=obs_indices, fixed_actions=fixed_actions)
        gym.Wrapper.__init__(self, env)
        obs_space, act_space = env.observation_space, env.action_space
        if not isinstance(obs_space, spaces.Box) or not isinstance(act_space, spaces.Box):
            raise ConfigError("PolicyView needs Box observation and action spaces")
        n_obs, n_act = obs_space.shape[0], act_space.shape[0]
        self.obs_indices = list(range(n_obs)) if obs_indices is None else [int(i) for i in obs_indices]
        self.fixed_actions = {int(k): float(v) for k, v in (fixed_actions or {}).items()}
        if not self.obs_indices or any(not 0 <= i < n_obs for i in self.obs_indices):
            raise ConfigError(f"obs_indices {self.obs_indices} outside the observation's 0..{n_obs - 1}")
        if any(not 0 <= i < n_act for i in self.fixed_actions) or any(abs(v) > 1 for v in self.fixed_actions.values()):
            raise ConfigError(f"fixed_actions {self.fixed_actions}: indices in 0..{n_act - 1}, values in [-1, 1]")
        self.free_actions = [i for i in range(n_act) if i not in self.fixed_actions]
        if not self.free_actions:
            raise ConfigError("fixed_actions fixes every action: nothing left to learn")
        self._n_act = n_act
        self.observation_space = spaces.Box(obs_space.low[self.obs_indices], obs_space.high[self.obs_indices],
                                            dtype=obs_space.dtype)
        self.action_space = spaces.Box(-1.0, 1.0, (len(self.free_actions),), np.float32)

    def full_action(self, action: np.ndarray) -> np.ndarray:
        full = np.zeros(self._n_act, dtype=np.float32)
        full[self.free_actions] = np.asarray(action, dtype=np.float32).reshape(-1)
        for i, v in self.fixed_actions.items():
            full[i] = v
        return full

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs[self.obs_indices], info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(self.full_action(action))
        return obs[self.obs_indices], reward, terminated, truncated, info
