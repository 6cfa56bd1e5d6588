"""A policy of `hapticsim train rl` on RMLGlove-v0 as the glove's assist (bench trial ``rl``).

It sees what the env's observation holds with ``observe_prediction=True`` (entries 0-14):
the MCP potentiometers and SEA deflections of the frame and the predictor's P(grasp), both
clipped to the env's bounds, and maps its action to the motor references as the env does,
m = low + (a + 1) / 2 (high - low) over the plant's control range.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hapticsim.controllers.policy import NumpyPolicy, PolicyFileError, POLICY_JSON
from hapticsim.systems.glove.frames import GloveCommand, GloveFrame

GLOVE_ENV_ID = "hapticsim/RMLGlove-v0"
GLOVE_POLICY_OBS = list(range(15))
_LOW = np.array([-1.0] * 5 + [-1.0] * 5 + [0.0] * 5, dtype=np.float32)
_HIGH = np.array([1.8] * 5 + [1.0] * 5 + [1.0] * 5, dtype=np.float32)


class PolicyAssist:
    """``command(frame, probabilities) -> GloveCommand`` from a trained policy."""

    def __init__(self, policy: NumpyPolicy, ctrl_low: np.ndarray, ctrl_high: np.ndarray) -> None:
        self.policy = policy
        self.ctrl_low = np.asarray(ctrl_low, dtype=np.float64)
        self.ctrl_high = np.asarray(ctrl_high, dtype=np.float64)

    @classmethod
    def from_dir(cls, directory: str | Path, ctrl_low: np.ndarray, ctrl_high: np.ndarray) -> "PolicyAssist":
        policy = NumpyPolicy.load(directory, GLOVE_ENV_ID, GLOVE_POLICY_OBS, 5)
        if not policy.metadata.get("env_kwargs", {}).get("observe_prediction", False):
            raise PolicyFileError(f"{Path(directory) / POLICY_JSON}: trained without observe_prediction; "
                                  "the assist supplies the 15 entries with the prediction")
        return cls(policy, ctrl_low, ctrl_high)

    def observation(self, frame: GloveFrame, probabilities: np.ndarray) -> np.ndarray:
        obs = np.concatenate([frame.mcp_rad, frame.sea_rad, probabilities])
        return np.clip(obs, _LOW, _HIGH).astype(np.float32)

    def command(self, frame: GloveFrame, probabilities: np.ndarray) -> GloveCommand:
        action = self.policy(self.observation(frame, probabilities))
        return GloveCommand(self.ctrl_low + (action + 1.0) * 0.5 * (self.ctrl_high - self.ctrl_low))
