"""`hapticsim/AR10Tripod-v0`: grasp-force regulation with the AR10 hand in a tripod grasp."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hapticsim.errors import ConfigError
from hapticsim.mujoco_io import OffscreenCamera
from hapticsim.recording import EpisodeRecording
from hapticsim.replay import END_OF_RECORDING, ENV_BACKENDS, env_replays
from hapticsim.systems.ar10.frames import TRIPOD_FINGERS
from hapticsim.systems.ar10.task import Ar10TaskParams, Ar10TripodTask
from hapticsim.validation import render_size

ROLES = ("force_controller", "person")
BACKENDS = ENV_BACKENDS


class Ar10TripodEnv(gym.Env):
    """Regulate the thumb force of a tripod grasp at a staircase of targets.

    ## Description
    The AR10 hand (MuJoCo model `assets/ar10_mjcf`) holds a cube, cylinder or sphere in
    a tripod. A person drives hand closure through sEMG myocontrol (sigma_input) while a
    force controller schedules each finger's closure gain (Eq. 5-10 of the AR10 paper).
    The agent takes one of the two roles (`role`); the other is the built-in simulated
    person or force controller (`controller`).

    ## Action Space
    role="force_controller": `Box(-1, 1, (3,), float32)`

    | index | meaning | min | max | maps to | unit |
    |---|---|---|---|---|---|
    | 0 | thumb gain K_T | -1 | 1 | (a + 1) / 2 * max_gain | rad/s per unit sigma |
    | 1 | index gain K_I | -1 | 1 | (a + 1) / 2 * max_gain | rad/s per unit sigma |
    | 2 | middle gain K_M | -1 | 1 | (a + 1) / 2 * max_gain | rad/s per unit sigma |

    role="person": `Box(-1, 1, (1,), float32)`

    | index | meaning | min | max | maps to | unit |
    |---|---|---|---|---|---|
    | 0 | closure command sigma_input | -1 | 1 | 0.5 * a | 1 (>0 closes) |

    ## Observation Space
    `Box(float32, (8,))`

    | index | meaning | min | max | unit |
    |---|---|---|---|---|
    | 0 | force reference F_ref | 0 | 40 | N |
    | 1 | thumb force magnitude ‖f_T‖ (sensor, Eq. 1) | 0 | 70 | N |
    | 2 | index force magnitude ‖f_I‖ | 0 | 70 | N |
    | 3 | middle force magnitude ‖f_M‖ | 0 | 70 | N |
    | 4 | d‖f_T‖/dt (5 Hz low-passed) | -100 | 100 | N/s |
    | 5 | d‖f_I‖/dt | -100 | 100 | N/s |
    | 6 | d‖f_M‖/dt | -100 | 100 | N/s |
    | 7 | sigma_input of the last period | -0.5 | 0.5 | 1 |

    ## Rewards
    `reward = tracking + drop` with tracking = -abs(‖f_T‖ - F_ref) [N] each step and, on
    the step the grasp is lost, drop = -`drop_penalty` - sum of F_ref over the rest of the
    round [N]: the tracking term those steps would have had with the object gone (‖f_T‖ = 0),
    so that the return is the bench's whole-round error plus the penalty and ending a round
    early by dropping never pays (with the penalty alone it did: 10 N against about 0.03 N
    per step for 1500 steps). Both terms are in `info`.

    ## Starting State
    `reset` performs the grasp phase of Sec. V-A with the built-in person and
    controller (close on the first target, lower the support, settle), so every episode
    starts from a held object. The person's myocontrol is calibrated (NMF) at reset.

    ## Episode End
    Terminated when the grasp is lost, detected from the fingertip forces (their sum
    below 0.1 N for 0.1 s after the support is released, `Ar10TaskParams`); truncated
    when the round (`round_duration_s`, default 30 s = 1500 steps) ends, or, on the
    replay backend, when the recording ends.

    ## Info
    time_s, force_ref_n, gains, sigma_input, grasp_lost, the reward terms, and (at
    reset) grasp_time_s, grasp_reached. Only where the plant simulates (backend "sim"):
    truth_force_n (|true contact force| per tip [N]) and truth_object_drop_m.

    ## Arguments
    - object ("sphere" | "cube" | "cylinder"), role, user (a preset of
      `hapticsim.human.USER_PRESETS`), controller (force controller spec, see
      `hapticsim.controllers.make_force_controller`), targets (N), round_duration_s,
      finger_reference ("thumb" | "share" | "literal"), max_gain, drop_penalty,
      render_mode (None | "rgb_array", sim only), width, height.
    - backend: "sim" (MuJoCo) or "replay": the recorded frames of `stream` (an .npz
      written by a run's stream, `hapticsim.replay`) are played back open loop; the
      recorded person's sigma_input drives the hand (a recording cannot react) and the
      agent (or `controller`) computes commands against them. object, user, targets,
      round_duration_s and finger_reference then come from the recording.
    - stream: the recording to replay (backend "replay" only).
    - stream_out: save each episode's stream (frames, applied commands, F_ref,
      sigma_input, gains) to this .npz; episode k > 0 goes to `<stem>_<k>.npz`.
    - recording: a Rerun .rrd path; force, F_ref, gains and sigma_input are logged
      per step under ``ar10/episode_<k>/`` and flushed at the next reset and by `close`.

    ## Version History
    v0: first version. The drop term charges the rest of the round (issue 12).
    Episodes now end on the frame-based grasp-loss detector (the
    same trials as the truth's 2 cm drop, about 0.1 s apart); truth entries of `info`
    are renamed truth_* and present only on the sim backend.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, object: str = "sphere", role: str = "force_controller", user: str = "typical",
                 controller: str = "fuzzy", targets: tuple[float, ...] = (0.8, 1.0, 1.2),
                 round_duration_s: float = 30.0, finger_reference: str = "thumb",
                 max_gain: float = 1.0, drop_penalty: float = 10.0, render_mode: str | None = None,
                 backend: str = "sim", width: int = 320, height: int = 240, stream: str | None = None,
                 stream_out: str | None = None, recording: str | None = None) -> None:
        if role not in ROLES:
            raise ConfigError(f"unknown role {role!r}; valid: {', '.join(ROLES)}")
        replays = env_replays(backend, stream, render_mode)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"unknown render_mode {render_mode!r}; valid: None, 'rgb_array'")
        if not (np.isfinite(max_gain) and max_gain > 0):
            raise ConfigError(f"max_gain must be > 0, got {max_gain}")
        if isinstance(drop_penalty, bool) or not (isinstance(drop_penalty, (int, float))
                                                   and math.isfinite(drop_penalty) and drop_penalty >= 0):
            raise ConfigError(f"drop_penalty must be a finite number >= 0, got {drop_penalty!r}")
        self._size = render_size(width, height)
        if replays:
            self.task = Ar10TripodTask.from_recording(stream, controller)
        else:
            params = Ar10TaskParams(targets_n=tuple(float(t) for t in targets),
                                    round_duration_s=float(round_duration_s), finger_reference=finger_reference)
            self.task = Ar10TripodTask(object, user=user, controller=controller, params=params)
        self.backend = backend
        self.stream_out = None if stream_out is None else Path(stream_out)
        self._episode = -1
        labels = {"force_n": TRIPOD_FINGERS, "gains": TRIPOD_FINGERS}
        self._recording = EpisodeRecording(recording, "ar10", labels)
        if role == "person" and getattr(self.task.controller, "drives_sigma", False):
            raise ConfigError(f"role='person' gives the agent sigma_input, but controller {controller!r} drives "
                              "sigma_input itself (autonomous); use a gain-scheduling controller (e.g. 'fuzzy')")
        self.role = role
        self.max_gain = float(max_gain)
        self.drop_penalty = float(drop_penalty)
        self.render_mode = render_mode
        self._renderer = None
        n_act = 3 if role == "force_controller" else 1
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        low = np.array([0, 0, 0, 0, -100, -100, -100, -0.5], dtype=np.float32)
        high = np.array([40, 70, 70, 70, 100, 100, 100, 0.5], dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)

    def _observation(self) -> np.ndarray:
        record = self.task.last
        obs = np.concatenate([[self.task.force_ref_n], record.frame.force_magnitude_n,
                              record.rate_n_per_s, [record.sigma_input]])
        return np.clip(obs, self.observation_space.low, self.observation_space.high).astype(np.float32)

    def _info(self, **extra: Any) -> dict[str, Any]:
        record = self.task.last
        info = {"time_s": record.frame.time_s, "force_ref_n": record.force_ref_n,
                "gains": record.gains.copy(), "sigma_input": record.sigma_input,
                "grasp_lost": self.task.grasp_lost}
        truth = self.task.plant.truth
        if truth is not None:
            info["truth_force_n"] = truth.true_force_magnitude_n()
            info["truth_object_drop_m"] = truth.object_drop_m()
        info.update(extra)
        return info

    def _stream_path(self) -> Path | None:
        if self.stream_out is None or self._episode == 0:
            return self.stream_out
        return self.stream_out.with_name(f"{self.stream_out.stem}_{self._episode}{self.stream_out.suffix}")

    def _log(self) -> None:
        record = self.task.last
        self._recording.add(record.frame.time_s, force_n=record.frame.force_magnitude_n,
                            force_ref_n=record.force_ref_n, gains=np.array(record.gains),
                            sigma_input=record.sigma_input)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31))
        self._episode += 1
        self._recording.next_episode()
        self.task.stream_out = self._stream_path()
        self.task.reset(seed)
        self._log()
        return self._observation(), self._info(**self.task.grasp_record)

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action contains NaN or inf: {action}")
        action = np.clip(action, -1.0, 1.0)
        if self.role == "force_controller":
            record = self.task.step(gains=(action + 1.0) * 0.5 * self.max_gain)
        else:
            record = self.task.step(sigma_input=0.5 * float(action[0]))
        self._log()
        tracking = -abs(float(record.frame.force_magnitude_n[0]) - record.force_ref_n)
        terminated = self.task.dropped()
        drop = 0.0
        if terminated:
            p = self.task.params
            rest = sum(p.reference_at(k) for k in range(max(self.task.round_step, 0), p.round_steps))
            drop = -self.drop_penalty - rest
        ended = self.task.round_done or END_OF_RECORDING in self.task.plant.status().faults
        truncated = ended and not terminated
        if terminated or truncated:
            self.task.close_stream()
        info = self._info(reward_tracking=tracking, reward_drop=drop)
        return self._observation(), tracking + drop, terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = OffscreenCamera(self.task.plant.model, *self._size, distance=0.35,
                                             azimuth=135.0, elevation=-25.0)
        return self._renderer.render(self.task.plant.data, self.task.plant.truth.object_pose()[0])

    def close(self):
        self.task.close_stream()
        self._recording.close()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
