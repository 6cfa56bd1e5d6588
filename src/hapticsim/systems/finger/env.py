"""`hapticsim/FingerExplore-v0`: normal-force-controlled surface exploration with the 2-DoF finger."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hapticsim.controllers.exploration import (NORMAL_ANGLE_METHODS, contact_detected, next_position,
                                               normal_angle_rad)
from hapticsim.mujoco_io import OffscreenCamera
from hapticsim.errors import ConfigError
from hapticsim.sensing.finger_kinematics import FingerGeometry, forward_kinematics, inverse_kinematics
from hapticsim.sensing.ics import IntrinsicContactSensor
from hapticsim.systems.finger.plant import (FINGER_OBJECTS, STAGE_MODES, FingerFrame, FingerMujocoPlant,
                                        JointServoParams)

#: The most force the finger can push (exploration paper Sec. 4.1: "less than 1.1 N").
MAX_TARGET_FORCE_N = 1.1
K_MAX = 1.0  # |K| at action +-1: the FIS output universe [-1, 1] (Fig. 8), alpha_k = 1
STEP_RANGE_MM = (0.05, 1.5)  # S_v at action -1 / +1 (Table 6 spans 0.15-0.95 mm open loop; v_d 10 mm/s needs more)


class FingerExploreEnv(gym.Env):
    """Keep the normal force at a target while the finger slides over an object's surface.

    ## Description
    The planar 2-DoF contact-sensing finger (platform-a of the exploration paper,
    `assets/finger2dof_mjcf`) explores one object of Fig. 9 at 100 Hz (Sec. 2, Fig. 3).
    Each period (Sec. 3.1): the F/T reading (Nano17-like, `sim/finger_plant.py`) gives
    the contact point on the ellipsoid tip by the ICS (Eq. 1, Sec. 3.2), hence the normal
    force F_N, tangential force F_T and the normal angle theta_N = theta_12 - theta_c
    (Table 2); the agent picks the correcting coefficient K (the FIS output of Sec. 3.4,
    Eq. 7-8) and the step S_v (Sec. 3.5, Algorithm 1); the next position follows Table 2 /
    Eq. 12-14, P_next = P_now + S_v [cos alpha, sin alpha], with P_now from the forward
    kinematics (Eq. 2-6) at the measured joint angles, and the joints go there by inverse
    kinematics (Algorithm 2, line 8). The joint servos are emulated Maxon position loops
    (`sim.finger_plant.JointServoParams`): a first-order lag of `servo_time_constant_s`
    (0.095 s, identified from the open-loop rows of Table 6: the tip covers about a tenth
    of each commanded step per period) plus an integral of the tracking error
    (`servo_ki`, default 20 /s; ours), so that a step into a rigid surface builds force
    instead of stalling in the servo's compliance. While out of contact the last
    contact point and normal angle are kept (F_N = F_T = 0), so K > 0 returns the finger
    to the surface. `stage` moves the object ("fixed", "random" 2-4 mm displacements of the
    Fig. 10 guide, or "handheld" 1-3 mm drift and tremor; Sec. 4.1).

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
    -`leave_penalty` on the step the episode terminates early; both terms are in `info`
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
    exploration length, default 1000 = 10 s).

    ## Info
    time_s [s]; in_contact (ICS found a contact this period); normal_force_n and
    target_force_n [N]; contact_position_mm (P_now in {O}) and contact_tip_mm ((y_c, z_c)
    in {E}) [mm]; true_contact_force_n: magnitude of MuJoCo's total tip-object contact
    force, normal plus friction (about 1.1 F_N when sliding on the smooth plate; not a
    normal force: compare F_d with normal_force_n); stage_pos_m (stage_x, y, z) [m]; after
    reset approach_steps; after step k, step_mm, alpha_rad, left_workspace,
    contact_lost, reward_force, reward_leave.

    ## Arguments
    object (one of `sim.finger_plant.FINGER_OBJECTS`, default "smooth_plate"),
    target_force (F_d [N], 0 < F_d <= 1.1, default 0.5), stage ("fixed" | "random" |
    "handheld"), max_steps, workspace_x_mm, max_no_contact_s, leave_penalty, servo_ki,
    servo_time_constant_s, normal_angle ("radial": theta_c = atan2(z_c, y_c) as in Table 2;
    "surface": the tip's true surface normal at the contact point; they differ off the
    tip's axes: at the tip's end, where this finger touches a plate, radial is about 7 deg
    off, which biases the force upward), render_mode (None | "rgb_array"), width, height.

    ## Version History
    v0: first version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, object: str = "smooth_plate", target_force: float = 0.5, stage: str = "fixed",
                 max_steps: int = 1000, workspace_x_mm: tuple[float, float] = (30.0, 100.0),
                 max_no_contact_s: float = 1.0, leave_penalty: float = 10.0, servo_ki: float = 20.0,
                 servo_time_constant_s: float = 0.095, normal_angle: str = "radial",
                 render_mode: str | None = None,
                 width: int = 320, height: int = 240) -> None:
        if object not in FINGER_OBJECTS:
            raise ConfigError(f"unknown object {object!r}; valid: {', '.join(FINGER_OBJECTS)}")
        if stage not in STAGE_MODES:
            raise ConfigError(f"unknown stage {stage!r}; valid: {', '.join(STAGE_MODES)}")
        if normal_angle not in NORMAL_ANGLE_METHODS:
            raise ConfigError(f"unknown normal_angle {normal_angle!r}; valid: {', '.join(NORMAL_ANGLE_METHODS)}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"unknown render_mode {render_mode!r}; valid: None, 'rgb_array'")
        if isinstance(target_force, bool) or not isinstance(target_force, (int, float)) or not (
                math.isfinite(target_force) and 0.0 < target_force <= MAX_TARGET_FORCE_N):
            raise ConfigError(f"target_force {target_force!r} N is not what the finger can push; "
                              f"valid: 0 < target_force <= {MAX_TARGET_FORCE_N} N (paper Sec. 4.1)")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ConfigError(f"max_steps must be an int >= 1, got {max_steps!r}")
        lo, hi = (float(v) for v in workspace_x_mm)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"workspace_x_mm must be (low, high) with low < high, got {workspace_x_mm!r}")
        for name, value in (("max_no_contact_s", max_no_contact_s), ("leave_penalty", leave_penalty),
                            ("servo_ki", servo_ki), ("servo_time_constant_s", servo_time_constant_s)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name} must be >= 0, got {value!r}")
        self.object = object
        self.target_force_n = float(target_force)
        self.max_steps = max_steps
        self.workspace_x_mm = (lo, hi)
        self.max_no_contact_s = float(max_no_contact_s)
        self.leave_penalty = float(leave_penalty)
        self.servo_ki = float(servo_ki)
        self.servo_time_constant_s = float(servo_time_constant_s)
        self.normal_angle_method = normal_angle
        self.render_mode = render_mode
        self._size = (height, width)
        self._renderer = None
        servo = JointServoParams(time_constant_s=self.servo_time_constant_s, integral_gain_per_s=self.servo_ki)
        self.plant = FingerMujocoPlant(object, control_dt_s=0.01, stage_mode=stage, servo=servo)
        self.dt_s = self.plant.control_dt_s
        self.geometry = FingerGeometry()
        self.ics = IntrinsicContactSensor()
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        low = np.array([0, 0, -5, -100, -3.15, -1.6, -2.4, 0], dtype=np.float32)
        high = np.array([5, 5, 5, 100, 3.15, 1.6, 0.1, 100], dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)

    # -- helpers -------------------------------------------------------------------------
    @staticmethod
    def action_to_physical(action: np.ndarray) -> tuple[float, float]:
        """(K, S_v [mm]) for a normalised action in [-1, 1]^2 (the Action Space table)."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        step = STEP_RANGE_MM[0] + (a[1] + 1.0) * 0.5 * (STEP_RANGE_MM[1] - STEP_RANGE_MM[0])
        return float(a[0]) * K_MAX, float(step)

    def _sense(self, frame: FingerFrame) -> None:
        """ICS on the frame: contact flag, F_N, abs(F_T), contact point, theta_N, P_now."""
        self.frame = frame
        theta = frame.joint_pos_rad
        estimate = None
        if contact_detected(frame.force_n):
            try:
                estimate = self.ics.estimate(frame.force_n, frame.torque_n_m)
            except ValueError:
                estimate = None
        if estimate is not None and estimate.normal_force_n > 0.0:
            self.in_contact = True
            self.normal_force_n = float(estimate.normal_force_n)
            self.tangential_force_n = float(np.linalg.norm(estimate.tangential_force_n))
            self.contact_tip_mm = estimate.point_tip_mm[1:].copy()
            self._no_contact_s = 0.0
        else:
            self.in_contact = False
            self.normal_force_n = 0.0
            self.tangential_force_n = 0.0
            self.ics.reset()
            self._no_contact_s += self.dt_s
        self.normal_angle = normal_angle_rad(float(theta[0] + theta[1]), self.contact_tip_mm,
                                             self.normal_angle_method)
        position = forward_kinematics(theta, self.contact_tip_mm, self.geometry)
        if self._position_mm is not None:
            self.velocity_mm_per_s = float(np.hypot(*(position - self._position_mm))) / self.dt_s
        self._position_mm = position
        error = self.normal_force_n - self.target_force_n
        self.error_rate_n_per_s = 0.0 if self._error is None else (error - self._error) / self.dt_s
        self._error = error

    def _observation(self) -> np.ndarray:
        theta = self.frame.joint_pos_rad
        obs = np.array([self.normal_force_n, self.tangential_force_n, self._error,
                        self.error_rate_n_per_s, self.normal_angle, theta[0], theta[1],
                        self.velocity_mm_per_s])
        return np.clip(obs, self.observation_space.low, self.observation_space.high).astype(np.float32)

    def _info(self, **extra: Any) -> dict[str, Any]:
        truth = self.plant.truth()
        return {"time_s": self.frame.time_s, "in_contact": self.in_contact,
                "normal_force_n": self.normal_force_n, "target_force_n": self.target_force_n,
                "contact_position_mm": self._position_mm.copy(),
                "contact_tip_mm": self.contact_tip_mm.copy(),
                "true_contact_force_n": float(np.linalg.norm(truth.contact_force_world_n)),
                "stage_pos_m": truth.stage_pos_m, **extra}

    # -- gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31))
        rng = np.random.default_rng(seed)
        area_mm = float((options or {}).get("area_x_mm", 0.0))
        if not (math.isfinite(area_mm) and abs(area_mm) <= 30.0):
            raise ConfigError(f"options['area_x_mm'] must be within -30..30 mm (the stage's travel), "
                              f"got {area_mm!r}")
        offset = area_mm * 1e-3 + float(rng.uniform(-5e-3, 5e-3))
        frame = self.plant.reset(seed=int(rng.integers(2**31)), keyframe="hover", stage_x_offset_m=offset)
        self.ics.reset()
        self.frame = frame
        self._no_contact_s, self._position_mm, self._error = 0.0, None, None
        self.velocity_mm_per_s = 0.0
        self.contact_tip_mm = np.array([0.0, 9.5])  # the tip's bottom point in {E}
        ref = self.plant.data.ctrl[:2].copy()
        approach_steps = 0
        while approach_steps < 500 and not contact_detected(frame.force_n):
            ref[0] -= 1e-3
            self.plant.apply(ref)
            frame = self.plant.step()
            approach_steps += 1
        self._joint_cmd = ref
        self._sense(frame)
        self._no_contact_s = 0.0
        self.steps = 0
        return self._observation(), self._info(approach_steps=approach_steps)

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action contains NaN or inf: {action}")
        k, step_mm = self.action_to_physical(action)
        nxt = next_position(self._position_mm, self.normal_angle, k, self.normal_force_n,
                            self.target_force_n, self.tangential_force_n, step_mm)
        left = False
        try:
            cmd = inverse_kinematics(nxt.position_mm, self.contact_tip_mm, self.geometry,
                                     near_rad=self.frame.joint_pos_rad)
        except ValueError:
            left, cmd = True, self._joint_cmd
        self._joint_cmd = cmd
        self.plant.apply(cmd)
        self._sense(self.plant.step())
        self.steps += 1
        x = float(self._position_mm[0])
        left = left or not (self.workspace_x_mm[0] <= x <= self.workspace_x_mm[1])
        lost = self._no_contact_s > self.max_no_contact_s
        terminated = left or lost
        truncated = self.steps >= self.max_steps and not terminated
        reward_force = -abs(self.normal_force_n - self.target_force_n)
        reward_leave = -self.leave_penalty if terminated else 0.0
        info = self._info(k=k, step_mm=step_mm, alpha_rad=nxt.alpha_rad, left_workspace=left,
                          contact_lost=lost, reward_force=reward_force, reward_leave=reward_leave)
        return self._observation(), reward_force + reward_leave, terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = OffscreenCamera(self.plant.model, *self._size, distance=0.25,
                                             azimuth=90.0, elevation=-15.0)
        return self._renderer.render(self.plant.data, np.array([0.05, 0.0, 0.07]))

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
