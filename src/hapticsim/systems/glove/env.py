"""`hapticsim/RMLGlove-v0`: assist a (possibly impaired) wearer of the RML glove into a grasp."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hapticsim.errors import ConfigError
from hapticsim.validation import render_size
from hapticsim.human.wearer import GLOVE_GRASP_NAMES, SimulatedWearer, WearerParams
from hapticsim.mujoco_io import OffscreenCamera
from hapticsim.recording import EpisodeRecording
from hapticsim.replay import END_OF_RECORDING, ENV_BACKENDS, env_replays
from hapticsim.systems.glove.frames import GLOVE_DIGITS, SEA_ARM_M, GloveCommand, GloveFrame
from hapticsim.systems.glove.loop import GloveAssistLoop
from hapticsim.systems.glove.plant import GloveMujocoPlant
from hapticsim.systems.glove.predictor import make_glove_predictor
from hapticsim.systems.glove.stream import GloveReplayPlant

__all__ = ["RmlGloveEnv", "make_glove_predictor"]

BACKENDS = ENV_BACKENDS
#: Default weight of the interaction force against the MCP error [rad per N]: 2 deg per N,
#: the completion tolerance (10 deg) over the transparent glove's peak force (about 5 N).
FORCE_WEIGHT_RAD_PER_N = math.radians(10.0) / 5.0


class RmlGloveEnv(gym.Env):
    """Drive the five SEAs of the RML glove so that the wearer reaches the intended grasp.

    ## Description
    A MuJoCo hand wears the RML glove (`assets/rml_glove`, Sec. III-B and Eq. 21 of the
    grasp-prediction paper): per digit a position-servoed motor drives the coupled MCP/PIP/DIP
    chain through a series elastic spring. A simulated wearer (`hapticsim.human.wearer`)
    reaches from the open hand toward one of the glove's five grasps (medium cylinder, ring,
    tripod, quadpod, ventral) along a minimum-jerk path, with joint torques scaled by
    (1 - `impairment`). The agent commands the motors; `hapticsim.controllers.assist` is the
    built-in Eq. 22 shifting-authority controller that can play this role. A trajectory
    predictor (Eq. 10-17) trained on synthetic glove data runs on the noisy MCP readings.
    Each step is one tick of the glove's loop (`systems/glove/loop.py`) with the agent's
    command: action -> `GloveCommand` -> plant -> frame -> predictor; observation and reward
    come from the frame (`GloveFrame`), the wearer is the plant's `HandTorqueSource`.

    ## Action Space
    `Box(-1, 1, (5,), float32)`: motor position references, a -> (a + 1) / 2 * max

    | index | meaning | min | max | maps to | unit |
    |---|---|---|---|---|---|
    | 0 | thumb motor | -1 | 1 | 0 .. 0.9599 (55 deg) | rad |
    | 1 | index motor | -1 | 1 | 0 .. 1.3963 (80 deg) | rad |
    | 2 | middle motor | -1 | 1 | 0 .. 1.3963 | rad |
    | 3 | ring motor | -1 | 1 | 0 .. 1.3963 | rad |
    | 4 | little motor | -1 | 1 | 0 .. 1.3963 | rad |

    ## Observation Space
    `Box(float32, (10,))`, or `(15,)` with `observe_prediction=True` (values clipped)

    | index | meaning | min | max | unit |
    |---|---|---|---|---|
    | 0 | thumb MCP potentiometer (20 Hz, U(-6.3, 6.3) deg noise) | -1.0 | 1.8 | rad |
    | 1 | index MCP potentiometer | -1.0 | 1.8 | rad |
    | 2 | middle MCP potentiometer | -1.0 | 1.8 | rad |
    | 3 | ring MCP potentiometer | -1.0 | 1.8 | rad |
    | 4 | little MCP potentiometer | -1.0 | 1.8 | rad |
    | 5 | thumb SEA deflection (mcp - motor) | -1.0 | 1.0 | rad |
    | 6 | index SEA deflection | -1.0 | 1.0 | rad |
    | 7 | middle SEA deflection | -1.0 | 1.0 | rad |
    | 8 | ring SEA deflection | -1.0 | 1.0 | rad |
    | 9 | little SEA deflection | -1.0 | 1.0 | rad |
    | 10 | P(medium_cylinder) (softmax of Eq. 16's L'_k) | 0 | 1 | 1 |
    | 11 | P(ring) | 0 | 1 | 1 |
    | 12 | P(tripod) | 0 | 1 | 1 |
    | 13 | P(quadpod) | 0 | 1 | 1 |
    | 14 | P(ventral) | 0 | 1 | 1 |

    ## Rewards
    `reward = grasp + force`, from the frame only (as a real glove measures it): grasp =
    -mean |q_pot - q*| [rad] of the MCP potentiometers against the intended grasp's targets;
    force = -`force_weight_rad_per_n` * mean |tau_SEA| / `SEA_ARM_M` [N], the interaction
    force between glove and finger at the SEA's 15 mm arm, on the scale of the bench's
    ``peak_force_n``. The default weight, 2 deg (0.0349 rad) per N, puts each term over its
    bench scale: the MCP error over the bench's completion tolerance (10 deg, what counts as
    reached), the force over what the wearer alone pushes moving the transparent glove (about
    5 N peak, the bench's unassisted rows); so doubling the wearer's own interaction force
    costs as much as missing the grasp by the completion tolerance. Both terms are in `info`;
    so is ``true_mcp_rad`` (the plant's `truth`, absent when it has none).

    ## Starting State
    Keyframe `open` (hand straight, motors at 0); the wearer starts moving 0.1 s later with a
    reach duration drawn in 1.0-1.6 s; the grasp is `grasp` or, if None, drawn per episode.

    ## Episode End
    No termination; truncated after `episode_s` (default 3 s = 60 steps at 20 Hz), or, on the
    replay backend, when the recording ends.

    ## Arguments
    grasp (None | "medium_cylinder" | "ring" | "tripod" | "quadpod" | "ventral"), impairment
    in [0, 1), observe_prediction (bool), episode_s, force_weight_rad_per_n, render_mode
    (None | "rgb_array"), width, height, recording (None | a Rerun ``.rrd`` path: per episode
    ``glove/episode_<k>/`` the MCP potentiometers, the target, the SEA deflection and the motor
    [rad] per digit, and with ``observe_prediction`` w and the predicted grasp's index).
    backend: "sim" (MuJoCo) or "replay": the recorded frames of `stream` (an .npz of a glove
    run's stream, `systems.glove.stream`) are played back open loop (a recording cannot
    react to the agent's motor commands); grasp, impairment and the grasp's target come from
    the recording, `truth` is None (``true_mcp_rad`` absent) and `render_mode` needs "sim".
    stream: the recording to replay (backend "replay" only).
    stream_out: save each episode's stream (frames, applied motor commands, the prediction
    and its probability, the target) to this .npz; episode k > 0 goes to `<stem>_<k>.npz`.

    ## Version History
    v0: first version. Since issue 10 the grasp term of the reward reads the potentiometers
    (it read the true MCP angles), and ``recording=``, ``backend``, ``stream`` and
    ``stream_out`` exist. Since issue 12 the force term is in newtons at the SEA arm
    (``force_weight_rad_per_n``, default 2 deg per N; it was ``force_weight=1`` per N m of
    SEA torque, 0.86 deg per N, under which a PPO policy pushed 20 N to reach faster).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, grasp: str | None = None, impairment: float = 0.5, observe_prediction: bool = False,
                 episode_s: float = 3.0, force_weight_rad_per_n: float = FORCE_WEIGHT_RAD_PER_N, render_mode: str | None = None,
                 width: int = 320, height: int = 240, recording: str | Path | None = None,
                 backend: str = "sim", stream: str | Path | None = None, stream_out: str | Path | None = None) -> None:
        replay = None
        if env_replays(backend, stream, render_mode):
            replay = GloveReplayPlant.from_file(stream)
            grasp = replay.protocol.get("grasp", grasp)
            impairment = float(replay.protocol.get("impairment", impairment))
        if grasp is not None and grasp not in GLOVE_GRASP_NAMES:
            raise ConfigError(f"unknown grasp {grasp!r}; valid: None, {', '.join(GLOVE_GRASP_NAMES)}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"unknown render_mode {render_mode!r}; valid: None, 'rgb_array'")
        if not (math.isfinite(episode_s) and episode_s > 0):
            raise ConfigError(f"episode_s must be > 0, got {episode_s}")
        if not (math.isfinite(force_weight_rad_per_n) and force_weight_rad_per_n >= 0):
            raise ConfigError(f"force_weight_rad_per_n must be >= 0, got {force_weight_rad_per_n}")
        self.wearer = SimulatedWearer(impairment, WearerParams())  # validates impairment
        self.impairment = self.wearer.impairment
        self.grasp = grasp
        self.observe_prediction = bool(observe_prediction)
        self.force_weight_rad_per_n = float(force_weight_rad_per_n)
        self.backend = backend
        self.stream_out = None if stream_out is None else Path(stream_out)
        self._episode = -1
        self.plant = replay or GloveMujocoPlant(control_dt_s=0.05, hand=self.wearer)
        self.loop = GloveAssistLoop(self.plant, make_glove_predictor() if self.observe_prediction else None)
        self.max_steps = int(round(episode_s / self.plant.control_dt_s))
        self.render_mode = render_mode
        self._size = render_size(width, height)
        self._renderer = None
        self.recording = EpisodeRecording(recording, "glove", {k: GLOVE_DIGITS for k in (
            "mcp_rad", "target_rad", "sea_rad", "motor_rad")})  # fmt: skip
        self.action_space = spaces.Box(-1.0, 1.0, (5,), np.float32)
        n = 15 if self.observe_prediction else 10
        low = np.array([-1.0] * 5 + [-1.0] * 5 + [0.0] * 5, dtype=np.float32)[:n]
        high = np.array([1.8] * 5 + [1.0] * 5 + [1.0] * 5, dtype=np.float32)[:n]
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._frame: GloveFrame = self.loop.reset(0)

    @property
    def predictor(self):
        """The env's `GlovePredictor` (None unless ``observe_prediction``)."""
        return self.loop.predictor

    # -- helpers ---------------------------------------------------------------------
    def action_to_motor_rad(self, action: np.ndarray) -> np.ndarray:
        return self.plant.ctrl_low + (np.asarray(action) + 1.0) * 0.5 * (self.plant.ctrl_high - self.plant.ctrl_low)

    def motor_rad_to_action(self, motor_rad: np.ndarray) -> np.ndarray:
        a = 2.0 * (np.asarray(motor_rad) - self.plant.ctrl_low) / (self.plant.ctrl_high - self.plant.ctrl_low) - 1.0
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def _observation(self) -> np.ndarray:
        parts = [self._frame.mcp_rad, self._frame.sea_rad]
        if self.observe_prediction:
            parts.append(self.loop.probabilities)
        obs = np.concatenate(parts)
        return np.clip(obs, self.observation_space.low, self.observation_space.high).astype(np.float32)

    def _info(self, **extra: Any) -> dict[str, Any]:
        info = {"time_s": self._frame.time_s, "grasp": self.wearer.grasp_name,
                "target_mcp_rad": self.wearer.target_rad.copy(), "motor_rad": self._frame.motor_rad.copy(),
                "sea_torque_nm": self._frame.sea_torque_nm.copy()}
        if self.plant.truth is not None:
            info["true_mcp_rad"] = self.plant.truth.mcp_rad()
        if self.observe_prediction:
            k = self.loop.predicted
            info.update(grasp_probabilities=self.loop.probabilities.copy(), predicted_grasp=GLOVE_GRASP_NAMES[k],
                        predicted_target_mcp_rad=self.loop.predicted_target_rad.copy(),
                        confidence=float(self.loop.probabilities[k]))
        info.update(extra)
        return info

    def _record(self) -> None:
        frame = self._frame
        signals = dict(mcp_rad=frame.mcp_rad, target_rad=self.wearer.target_rad, sea_rad=frame.sea_rad,
                       motor_rad=frame.motor_rad)
        if self.observe_prediction:
            k = self.loop.predicted
            signals.update(w=float(self.loop.probabilities[k]), predicted_grasp=float(k))
        self.recording.add(frame.time_s, **signals)

    # -- gym API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        plant_seed = int(self.np_random.integers(2**31))
        grasp = self.grasp or GLOVE_GRASP_NAMES[int(self.np_random.integers(len(GLOVE_GRASP_NAMES)))]
        self._episode += 1
        self.loop.stream_out = self._stream_path()
        self.loop.provenance = {
            "backend": self.backend, "seed": seed, "grasp": grasp, "impairment": self.impairment, "mode": "agent",
            "controller": "RMLGlove-v0 agent",
            "predictor": {"kind": "synthetic", "seed": 0, "trials_per_grasp": 5} if self.observe_prediction else None}
        self._frame = self.loop.reset(plant_seed)
        if isinstance(self.plant, GloveReplayPlant):  # the recorded wearer's intent; it applies no torque here
            target = self.plant.target_rad
            self.wearer.start(grasp, self._frame.mcp_rad, duration_s=self.wearer.params.duration_s[0],
                              start_time_s=self._frame.time_s, target_rad=target if np.all(np.isfinite(target)) else None)
        else:
            self.wearer.start(grasp, self.plant.truth.mcp_rad(), rng=self.np_random, start_time_s=self._frame.time_s)
        self.loop.target_rad = self.wearer.target_rad
        self._steps = 0
        self.recording.next_episode()
        self._record()
        return self._observation(), self._info()

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action contains NaN or inf: {action}")
        action = np.clip(action, -1.0, 1.0)
        self._frame = self.loop.step(GloveCommand(self.action_to_motor_rad(action))).frame
        self._steps += 1
        self._record()
        grasp_term = -float(np.mean(np.abs(self._frame.mcp_rad - self.wearer.target_rad)))
        force_term = -self.force_weight_rad_per_n * float(np.mean(np.abs(self._frame.sea_torque_nm))) / SEA_ARM_M
        truncated = self._steps >= self.max_steps or END_OF_RECORDING in self.plant.status().faults
        if truncated:
            self.loop.close_stream()
        info = self._info(reward_grasp=grasp_term, reward_force=force_term)
        return self._observation(), grasp_term + force_term, False, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = OffscreenCamera(self.plant.model, *self._size, distance=0.4,
                                             azimuth=150.0, elevation=-25.0)
        return self._renderer.render(self.plant.data, self.plant.truth.palm_pos_m() + np.array([0.06, 0.0, 0.0]))

    def _stream_path(self) -> Path | None:
        if self.stream_out is None or self._episode == 0:
            return self.stream_out
        return self.stream_out.with_name(f"{self.stream_out.stem}_{self._episode}{self.stream_out.suffix}")

    def close(self):
        self.loop.close_stream()
        self.recording.close()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
