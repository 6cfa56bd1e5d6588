"""`hapticsim/FingerExplore-v0`: normal-force-controlled surface exploration with the 2-DoF finger."""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hapticsim.controllers.exploration import NORMAL_ANGLE_METHODS, ExplorationController
from hapticsim.errors import ConfigError
from hapticsim.validation import render_size
from hapticsim.recording import EpisodeRecording
from hapticsim.replay import END_OF_RECORDING, ENV_BACKENDS, ReplayEnded, env_replays
from hapticsim.systems.finger.plant import FINGER_OBJECTS, STAGE_MODES, FingerMujocoPlant, JointServoParams
from hapticsim.systems.finger.protocol import ExplorationSetup
from hapticsim.systems.finger.stream import FingerReplayPlant
from hapticsim.systems.finger.task import (K_MAX, MAX_TARGET_FORCE_N, OBS_HIGH, OBS_LOW, STEP_RANGE_MM,
                                           ContactState, ExplorationTask, ExplorationTaskParams)

__all__ = ["FingerExploreEnv", "MAX_TARGET_FORCE_N", "K_MAX", "STEP_RANGE_MM", "RECORDING_LABELS"]

#: Column names of the vector signals an env recording holds.
RECORDING_LABELS = {"contact_position_mm": ("x_O", "y_O")}
BACKENDS = ENV_BACKENDS


class FingerExploreEnv(gym.Env):
    """Keep the normal force at a target while the finger slides over an object's surface.

    ## Description
    The planar 2-DoF contact-sensing finger (platform-a of the exploration paper,
    `assets/finger2dof_mjcf`) explores one object of Fig. 9 at 100 Hz (Sec. 2, Fig. 3).
    Each period (Sec. 3.1): the F/T reading (Nano17-like, `systems/finger/plant.py`) gives
    the contact point on the ellipsoid tip by the ICS (Eq. 1, Sec. 3.2), hence the normal
    force F_N, tangential force F_T and the normal angle theta_N = theta_12 - theta_c
    (Table 2); the agent picks the correcting coefficient K (the FIS output of Sec. 3.4,
    Eq. 7-8) and the step S_v (Sec. 3.5, Algorithm 1); the next position follows Table 2 /
    Eq. 12-14, P_next = P_now + S_v [cos alpha, sin alpha], with P_now from the forward
    kinematics (Eq. 2-6) at the measured joint angles, and the joints go there by inverse
    kinematics (Algorithm 2, line 8). The joint servos are emulated Maxon position loops
    (`systems.finger.plant.JointServoParams`): a first-order lag of `servo_time_constant_s`
    (0.095 s, identified from the open-loop rows of Table 6: the tip covers about a tenth
    of each commanded step per period) plus an integral of the tracking error
    (`servo_ki`, default 20 /s; ours), so that a step into a rigid surface builds force
    instead of stalling in the servo's compliance. While out of contact the last
    contact point and normal angle are kept (F_N = F_T = 0), so K > 0 returns the finger
    to the surface. `stage` moves the object ("fixed", "random" 2-4 mm displacements of the
    Fig. 10 guide, or "handheld" 1-3 mm drift and tremor; Sec. 4.1). The period itself
    is `systems.finger.task.ExplorationTask` (sensing, inverse kinematics, the episode's
    end) with Table 2 from `ExplorationController.steer`: the same loop the bench and
    `hapticsim run finger` run with the paper's controller in the agent's place.

    ## Action Space
    `Box(-1, 1, (2,), float32)`

    | index | meaning | min | max | maps to | unit |
    |---|---|---|---|---|---|
    | 0 | correcting coefficient K (Table 2) | -1 | 1 | K = a (K > 0 closes in, K < 0 leaves) | 1 |
    | 1 | step size S_v (Eq. 14) | -1 | 1 | S_v = 0.05 + (a + 1) / 2 * 1.45 | mm |

    ## Observation Space
    `Box(float32, (8,))`, clipped to these bounds.

    | index | meaning | min | max | unit |
    |---|---|---|---|---|
    | 0 | normal force F_N (ICS, Sec. 3.2) | 0 | 5 | N |
    | 1 | tangential force magnitude abs(F_T) | 0 | 5 | N |
    | 2 | force error eps_t = F_N - F_d (Table 1) | -5 | 5 | N |
    | 3 | error rate d(eps_t)/dt, backward difference | -100 | 100 | N/s |
    | 4 | contact (normal) angle theta_N in {O} (Table 2) | -3.15 | 3.15 | rad |
    | 5 | joint angle theta_1 (Eq. 2-6) | -1.6 | 1.6 | rad |
    | 6 | joint angle theta_2 | -2.4 | 0.1 | rad |
    | 7 | exploration velocity v = abs(P_t' - P_t) / dt (Algorithm 1) | 0 | 100 | mm/s |

    ## Rewards
    `reward = force + leave` with force = -abs(F_N - F_d) [N] each step (the measured
    normal force, the sensed value the paper's MSE uses, Algorithm 2) and leave =
    -`leave_penalty` - F_d x (periods left of `max_steps`) on the step the episode
    terminates early: the force term of the rest of the exploration with the contact gone
    (F_N = 0), so that leaving early never pays (with the penalty alone it did: 10 N
    against about 0.05 N per period for 1000 periods). Both terms are in `info`
    (`reward_force`, `reward_leave`).

    ## Starting State
    The finger starts from keyframe `hover` over the object, the stage shifted along x by
    a random -5..5 mm (a random initial contact position, Sec. 4.1) plus
    `options["area_x_mm"]` (default 0: which area of the object to explore), and is lowered
    (joint 1 at 1 mrad per period) until contact is detected (abs(f) > 0.05 N, Sec. 3.1;
    Algorithm 2 line 4): every episode starts in contact.

    ## Episode End
    Terminated when the finger leaves the workspace: the next position is out of reach
    or outside the joint ranges (Algorithm 2 line 5), the contact point leaves
    x in `workspace_x_mm` (default 30..100 mm in {O}), or contact is lost for longer than
    `max_no_contact_s` (default 1 s). Truncated after `max_steps` periods (the fixed
    exploration length, default 1000 = 10 s), or, on the replay backend, when the
    recording ends.

    ## Info
    time_s [s]; in_contact (ICS found a contact this period); normal_force_n and
    target_force_n [N]; contact_position_mm (P_now in {O}) and contact_tip_mm ((y_c, z_c)
    in {E}) [mm]; joint_cmd_rad: the joint references the plant applied (after clamping);
    from the plant's sim truth (absent on a plant without one): true_contact_force_n,
    magnitude of MuJoCo's total tip-object contact force, normal plus friction (about
    1.1 F_N when sliding on the smooth plate; not a normal force: compare F_d with
    normal_force_n), and stage_pos_m (stage_x, y, z) [m]; after reset approach_steps;
    after step k, step_mm, alpha_rad, left_workspace, contact_lost, reward_force,
    reward_leave.

    ## Arguments
    object (one of `systems.finger.plant.FINGER_OBJECTS`, default "smooth_plate"),
    target_force (F_d [N], 0 < F_d <= 1.1, default 0.5), stage ("fixed" | "random" |
    "handheld"), max_steps, workspace_x_mm, max_no_contact_s, leave_penalty, servo_ki,
    servo_time_constant_s, normal_angle ("radial": theta_c = atan2(z_c, y_c) as in Table 2;
    "surface": the tip's true surface normal at the contact point; they differ off the
    tip's axes: at the tip's end, where this finger touches a plate, radial is about 7 deg
    off, which biases the force upward), render_mode (None | "rgb_array"), width, height,
    recording (a Rerun `.rrd` path, default None: each episode is written as
    `finger/episode_<k>/` with normal_force_n, target_force_n, k, step_mm and
    contact_position_mm (x_O, y_O) on the `time` timeline, when the next episode starts
    or the env closes).
    backend: "sim" (MuJoCo) or "replay": the recorded frames of `stream` (an .npz of a
    finger run's stream, `systems.finger.stream`) are played back open loop, the
    recorded approach included; the agent's K and S_v go through Table 2 and the inverse
    kinematics against them (a recording cannot react). object, target_force and
    normal_angle then come from the recording; `truth` is None, so the truth entries of
    `info` are absent.
    stream: the recording to replay (backend "replay" only).
    stream_out: save each episode's stream (every tick from reset: frames, applied joint
    references, F_d, K, S_v, the ICS's contact point and normal angle) to this .npz;
    episode k > 0 goes to `<stem>_<k>.npz`.

    ## Version History
    v0: first version; backend, stream and stream_out added with issue 10; the leave term
        charges the rest of the exploration (issue 12).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, object: str = "smooth_plate", target_force: float = 0.5, stage: str = "fixed",
                 max_steps: int = 1000, workspace_x_mm: tuple[float, float] = (30.0, 100.0),
                 max_no_contact_s: float = 1.0, leave_penalty: float = 10.0, servo_ki: float = 20.0,
                 servo_time_constant_s: float = 0.095, normal_angle: str = "radial",
                 render_mode: str | None = None, width: int = 320, height: int = 240,
                 recording: str | Path | None = None, backend: str = "sim", stream: str | Path | None = None,
                 stream_out: str | Path | None = None) -> None:
        replay = None
        if env_replays(backend, stream, render_mode):
            replay = FingerReplayPlant.from_file(stream)
            setup = replay.setup
            object, target_force = setup.get("object"), setup.get("target_force_n")
            normal_angle, stage = setup.get("normal_angle", "radial"), setup.get("stage", stage)
        if object not in FINGER_OBJECTS:
            raise ConfigError(f"unknown object {object!r}; valid: {', '.join(FINGER_OBJECTS)}")
        if stage not in STAGE_MODES:
            raise ConfigError(f"unknown stage {stage!r}; valid: {', '.join(STAGE_MODES)}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"unknown render_mode {render_mode!r}; valid: None, 'rgb_array'")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ConfigError(f"max_steps must be an int >= 1, got {max_steps!r}")
        for name, value in (("leave_penalty", leave_penalty), ("servo_ki", servo_ki),
                            ("servo_time_constant_s", servo_time_constant_s)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name} must be >= 0, got {value!r}")
        params = ExplorationTaskParams(target_force_n=target_force, workspace_x_mm=tuple(workspace_x_mm),
                                       max_no_contact_s=max_no_contact_s, normal_angle=normal_angle)
        self.object = object
        self.stage = stage
        self.backend = backend
        self.stream_out = None if stream_out is None else Path(stream_out)
        self._episode = -1
        self.target_force_n = params.target_force_n
        self.max_steps = max_steps
        self.leave_penalty = float(leave_penalty)
        self.render_mode = render_mode
        self._size = render_size(width, height)
        servo = JointServoParams(time_constant_s=float(servo_time_constant_s), integral_gain_per_s=float(servo_ki))
        self.plant = replay or FingerMujocoPlant(object, control_dt_s=0.01, stage_mode=stage, servo=servo)
        self.task = ExplorationTask(self.plant, params)
        self.controller = ExplorationController(self.task.controller_params)
        self.dt_s = self.task.dt_s
        self.recording = EpisodeRecording(recording, "finger", RECORDING_LABELS)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)

    @staticmethod
    def action_to_physical(action: np.ndarray) -> tuple[float, float]:
        """(K, S_v [mm]) for a normalised action in [-1, 1]^2 (the Action Space table)."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        step = STEP_RANGE_MM[0] + (a[1] + 1.0) * 0.5 * (STEP_RANGE_MM[1] - STEP_RANGE_MM[0])
        return float(a[0]) * K_MAX, float(step)

    @property
    def frame(self):
        """The last `FingerFrame` read."""
        return self.task.state.frame

    def _info(self, state: ContactState, **extra: Any) -> dict[str, Any]:
        info = {"time_s": state.frame.time_s, "in_contact": state.in_contact,
                "normal_force_n": state.normal_force_n, "target_force_n": self.target_force_n,
                "contact_position_mm": state.position_mm.copy(), "contact_tip_mm": state.contact_tip_mm.copy(),
                "joint_cmd_rad": self.task.applied.joint_ref_rad}
        truth = self.plant.truth
        if truth is not None:
            contact = truth.contact()
            info["true_contact_force_n"] = float(np.linalg.norm(contact.contact_force_world_n))
            info["stage_pos_m"] = contact.stage_pos_m
        return {**info, **extra}

    # -- gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31))
        area_mm = (options or {}).get("area_x_mm", 0.0)
        if isinstance(area_mm, bool) or not isinstance(area_mm, (int, float)):
            raise ConfigError(f"options['area_x_mm'] must be a number of mm, got {area_mm!r}")
        self._episode += 1
        self.task.stream_out = self._stream_path()
        if self.stream_out is not None:
            setup = ExplorationSetup(object=self.object, target_force_n=self.target_force_n, stage=self.stage,
                                     area_x_mm=float(area_mm), max_steps=self.max_steps,
                                     normal_angle=self.task.params.normal_angle)
            self.task.provenance = {"backend": self.backend, "seed": seed, "setup": asdict(setup), "law": "agent",
                                    "step_source": "agent", "fuzzy_params": None, "pid_gains": None,
                                    "controller": "FingerExplore-v0 agent"}
        try:
            state, approach_steps = self.task.reset(seed, float(area_mm))
        except ReplayEnded:
            raise ConfigError(f"{self.plant.stream.path} ends before the finger touched the object") from None
        self.steps = 0
        self.recording.next_episode()
        self._observation = state.observation()
        return self._observation.copy(), self._info(state, approach_steps=approach_steps)

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action contains NaN or inf: {action}")
        k, step_mm = self.action_to_physical(action)
        command = self.controller.steer(k, step_mm, self.task.state.reading(self._observation))
        tick = self.task.tick(command)
        self.steps += 1
        terminated = tick.terminated
        ended = self.steps >= self.max_steps or END_OF_RECORDING in self.plant.status().faults
        truncated = ended and not terminated
        if terminated or truncated:
            self.task.close_stream()
        state = tick.state
        reward_force = -abs(state.normal_force_n - self.target_force_n)
        reward_leave = -self.leave_penalty - self.target_force_n * (self.max_steps - self.steps) if terminated else 0.0
        self.recording.add(state.frame.time_s, normal_force_n=state.normal_force_n,
                           target_force_n=self.target_force_n, k=command.k, step_mm=command.step_mm,
                           contact_position_mm=state.position_mm)
        info = self._info(state, k=k, step_mm=step_mm, alpha_rad=command.alpha_rad,
                          left_workspace=tick.left_workspace, contact_lost=tick.contact_lost,
                          reward_force=reward_force, reward_leave=reward_leave)
        self._observation = state.observation()
        return self._observation.copy(), reward_force + reward_leave, terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self.plant.render(*self._size)

    def _stream_path(self) -> Path | None:
        if self.stream_out is None or self._episode == 0:
            return self.stream_out
        return self.stream_out.with_name(f"{self.stream_out.stem}_{self._episode}{self.stream_out.suffix}")

    def close(self):
        self.task.close_stream()
        self.plant.close()
        self.recording.close()
