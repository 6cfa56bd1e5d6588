"""The exploration task of Algorithm 2 on any finger plant: sensing, one tick, the episode's end.

One control period (100 Hz, Sec. 2 / Fig. 3 of the exploration paper), the one loop that
FingerExplore-v0, the bench and `hapticsim run finger` all run:

  frame -> `sense` (ICS, Eq. 1 / Sec. 3.2: F_N, F_T, contact point; theta_N of Table 2;
  P_now by the forward kinematics, Eq. 2-6) -> `ContactState` -> `ExplorationController`
  (force law K, step S_v, next position by Table 2) -> `ExplorationTask.tick` (inverse
  kinematics, Algorithm 2 line 8 -> `FingerCommand` -> `plant.apply` -> `plant.step`).

The task reads frames and what `apply` returned, never the simulator, so it runs on any
`FingerPlant` (a replayed recording too: `stream.FingerReplayPlant`). While out of contact
the last contact point and normal angle are kept (F_N = F_T = 0), so K > 0 returns the
finger to the surface. With `stream_out` (or `keep_stream`) set, each exploration's stream
of (frame, applied command, loop signals) from reset, the approach included, is recorded
(`systems.finger.stream`, `hapticsim.replay`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hapticsim.controllers.exploration import (NORMAL_ANGLE_METHODS, ContactReading, ExplorationCommand,
                                               ExplorationParams, contact_detected, normal_angle_rad)
from hapticsim.errors import ConfigError
from hapticsim.plant import Plant
from hapticsim.replay import StreamWriter
from hapticsim.sensing.finger_kinematics import FingerGeometry, forward_kinematics, inverse_kinematics
from hapticsim.sensing.ics import IntrinsicContactSensor
from hapticsim.systems.finger.frames import FingerCommand, FingerFrame, FingerStart
from hapticsim.systems.finger.stream import approach_signals, finger_stream_writer

__all__ = ["MAX_TARGET_FORCE_N", "K_MAX", "STEP_RANGE_MM", "OBS_LOW", "OBS_HIGH", "FingerPlant",
           "ExplorationTaskParams", "ContactState", "Tick", "ExplorationTask"]

#: The most force the finger can push (exploration paper Sec. 4.1: "less than 1.1 N").
MAX_TARGET_FORCE_N = 1.1
K_MAX = 1.0  # |K| at action +-1: the FIS output universe [-1, 1] (Fig. 8), alpha_k = 1
STEP_RANGE_MM = (0.05, 1.5)  # S_v at action -1 / +1 (Table 6 spans 0.15-0.95 mm open loop; v_d 10 mm/s needs more)
#: Bounds of the observation (FingerExplore-v0's Observation Space table).
OBS_LOW = np.array([0, 0, -5, -100, -3.15, -1.6, -2.4, 0], dtype=np.float32)
OBS_HIGH = np.array([5, 5, 5, 100, 3.15, 1.6, 0.1, 100], dtype=np.float32)
#: The tip's bottom point (y_c, z_c) in {E} [mm]: the contact point assumed before the first contact.
TIP_BOTTOM_MM = (0.0, 9.5)


class FingerPlant(Plant[FingerFrame, FingerCommand], Protocol):
    """A finger `Plant` that also says which joint references it holds (after reset: its
    start pose), from which the task's approach starts."""

    @property
    def command(self) -> FingerCommand: ...


@dataclass(frozen=True)
class ExplorationTaskParams:
    """The task's settings (Algorithm 2 and Sec. 4.1 of the exploration paper).

    Attributes:
        target_force_n: F_d [N], 0 < F_d <= MAX_TARGET_FORCE_N.
        workspace_x_mm: the contact point must stay within this x range in {O} [mm].
        max_no_contact_s: contact lost for longer than this ends the episode [s].
        normal_angle: theta_c method, one of NORMAL_ANGLE_METHODS.
        approach_step_rad: joint 1 is lowered by this per period until contact [rad].
        max_approach_steps: the most periods the approach may take.
    """

    target_force_n: float = 0.5
    workspace_x_mm: tuple[float, float] = (30.0, 100.0)
    max_no_contact_s: float = 1.0
    normal_angle: str = "radial"
    approach_step_rad: float = 1e-3
    max_approach_steps: int = 500

    def __post_init__(self) -> None:
        f = self.target_force_n
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not (
                math.isfinite(f) and 0.0 < f <= MAX_TARGET_FORCE_N):
            raise ConfigError(f"target_force {f!r} N is not what the finger can push; "
                              f"valid: 0 < target_force <= {MAX_TARGET_FORCE_N} N (paper Sec. 4.1)")
        if self.normal_angle not in NORMAL_ANGLE_METHODS:
            raise ConfigError(f"unknown normal_angle {self.normal_angle!r}; valid: {', '.join(NORMAL_ANGLE_METHODS)}")
        lo, hi = (float(v) for v in self.workspace_x_mm)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"workspace_x_mm must be (low, high) with low < high, got {self.workspace_x_mm!r}")
        object.__setattr__(self, "workspace_x_mm", (lo, hi))
        object.__setattr__(self, "target_force_n", float(f))
        if not (math.isfinite(self.max_no_contact_s) and self.max_no_contact_s >= 0.0):
            raise ConfigError(f"max_no_contact_s must be >= 0, got {self.max_no_contact_s!r}")


@dataclass(frozen=True)
class ContactState:
    """What the task senses in one period, from the frame alone.

    Attributes:
        frame: the plant's frame.
        in_contact: the ICS found a contact (|f| > theta_n and a positive F_N).
        normal_force_n, tangential_force_n: |F_N| and |F_T| [N] (0 out of contact).
        contact_tip_mm: (2,) (y_c, z_c) in {E} [mm] (the last one while out of contact).
        normal_angle_rad: theta_N in {O} (Table 2).
        position_mm: (2,) P_now in {O} [mm] (forward kinematics, Eq. 2-6).
        velocity_mm_s: |P_t' - P_t| / dt (Algorithm 1) [mm/s].
        error_n: eps_t = F_N - F_d [N]; error_rate_n_per_s: its backward difference.
        no_contact_s: how long contact has been lost [s].
    """

    frame: FingerFrame
    in_contact: bool
    normal_force_n: float
    tangential_force_n: float
    contact_tip_mm: np.ndarray
    normal_angle_rad: float
    position_mm: np.ndarray
    velocity_mm_s: float
    error_n: float
    error_rate_n_per_s: float
    no_contact_s: float

    def observation(self) -> np.ndarray:
        """FingerExplore-v0's observation (8,) float32, clipped to OBS_LOW..OBS_HIGH."""
        theta = self.frame.joint_pos_rad
        obs = np.array([self.normal_force_n, self.tangential_force_n, self.error_n, self.error_rate_n_per_s,
                        self.normal_angle_rad, theta[0], theta[1], self.velocity_mm_s])
        return np.clip(obs, OBS_LOW, OBS_HIGH).astype(np.float32)

    def reading(self, observation: np.ndarray | None = None) -> ContactReading:
        """The controller's input; its force law reads F_N as the float32 observation does."""
        obs = self.observation() if observation is None else observation
        return ContactReading(self.normal_force_n, self.tangential_force_n, self.normal_angle_rad,
                              self.position_mm, self.frame.time_s, law_force_n=float(obs[0]))


@dataclass(frozen=True)
class Tick:
    """The outcome of one control period.

    Attributes:
        state: the state sensed at the period's end.
        applied: the `FingerCommand` the plant applied (after its clamping).
        left_workspace: the next position was out of reach or the contact point left
            `workspace_x_mm` (Algorithm 2 line 5).
        contact_lost: contact lost for longer than `max_no_contact_s`.
    """

    state: ContactState
    applied: FingerCommand
    left_workspace: bool
    contact_lost: bool

    @property
    def terminated(self) -> bool:
        return self.left_workspace or self.contact_lost


class ExplorationTask:
    """Algorithm 2 on a `FingerPlant`: `reset` approaches the object, `tick` runs one period.

    Args:
        plant: the finger (sim, hardware or replay).
        params: the task's settings.
        stream_out: write each exploration's stream to this .npz (may be changed between
            explorations; `close_stream` writes it).
        keep_stream: record each exploration's stream in memory (`finished_stream`) even
            without `stream_out` (a replay compares it with its recording).

    `provenance` (a JSON-serialisable dict) is stored in the next stream's metadata: the
    caller says there what protocol runs (`protocol.explore` does).
    """

    def __init__(self, plant: FingerPlant, params: ExplorationTaskParams | None = None,
                 stream_out: str | Path | None = None, keep_stream: bool = False) -> None:
        self.plant = plant
        self.stream_out = stream_out
        self.keep_stream = keep_stream
        self.provenance: dict[str, Any] = {}
        self.stream: StreamWriter | None = None
        self.finished_stream: StreamWriter | None = None
        self.params = params or ExplorationTaskParams()
        self.dt_s = float(plant.control_dt_s)
        self.geometry = FingerGeometry()
        self.ics = IntrinsicContactSensor()
        self.controller_params = ExplorationParams(
            target_force_n=self.params.target_force_n, dt_s=self.dt_s,
            normal_angle_method=self.params.normal_angle, k_limit=K_MAX, step_range_mm=STEP_RANGE_MM)
        self.state: ContactState | None = None
        self.applied: FingerCommand | None = None

    def reset(self, seed: int, area_x_mm: float = 0.0) -> tuple[ContactState, int]:
        """A new exploration: random start, then lowered until contact (Algorithm 2 line 4).

        The stage of a simulated plant is shifted along x by `area_x_mm` plus a random
        -5..5 mm (a random initial contact position, Sec. 4.1); a real rig's object is
        where the person put it. Returns the first state and the approach's periods.
        """
        if not (math.isfinite(area_x_mm) and abs(area_x_mm) <= 30.0):
            raise ConfigError(f"area_x_mm must be within -30..30 mm (the stage's travel), got {area_x_mm!r}")
        rng = np.random.default_rng(seed)
        offset = area_x_mm * 1e-3 + float(rng.uniform(-5e-3, 5e-3))
        set_start = getattr(self.plant, "set_start", None)  # only a simulated stage can be moved
        if set_start is not None:
            set_start(FingerStart("hover", offset))
        self.close_stream()
        frame = self.plant.reset(seed=int(rng.integers(2**31)))
        if self.stream_out is not None or self.keep_stream:
            self.stream = finger_stream_writer(self.stream_out, self.plant, self.provenance)
            self.stream.start(frame)
        self.ics.reset()
        self._previous: ContactState | None = None
        ref = self.plant.command.joint_ref_rad.copy()
        applied = self.plant.command
        approach = 0
        while approach < self.params.max_approach_steps and not contact_detected(frame.force_n):
            ref[0] -= self.params.approach_step_rad
            applied = self.plant.apply(FingerCommand(ref))
            frame = self.plant.step()
            approach += 1
            if self.stream is not None:
                self.stream.tick(applied, frame, **approach_signals(self.params.target_force_n))
        self.applied = applied
        state = self.sense(frame)
        self.state = self._previous = replace(state, no_contact_s=0.0)  # the approach's time does not count
        return self.state, approach

    def sense(self, frame: FingerFrame) -> ContactState:
        """ICS on the frame: contact flag, F_N, |F_T|, contact point, theta_N, P_now, rates."""
        prev = self._previous
        theta = frame.joint_pos_rad
        estimate = None
        if contact_detected(frame.force_n):
            try:
                estimate = self.ics.estimate(frame.force_n, frame.torque_n_m)
            except ValueError:
                estimate = None
        if estimate is not None and estimate.normal_force_n > 0.0:
            in_contact = True
            normal = float(estimate.normal_force_n)
            tangential = float(np.linalg.norm(estimate.tangential_force_n))
            tip = estimate.point_tip_mm[1:].copy()
            no_contact = 0.0
        else:
            in_contact, normal, tangential = False, 0.0, 0.0
            self.ics.reset()
            tip = np.array(TIP_BOTTOM_MM) if prev is None else prev.contact_tip_mm
            no_contact = (0.0 if prev is None else prev.no_contact_s) + self.dt_s
        angle = normal_angle_rad(float(theta[0] + theta[1]), tip, self.params.normal_angle)
        position = forward_kinematics(theta, tip, self.geometry)
        velocity = 0.0 if prev is None else float(np.hypot(*(position - prev.position_mm))) / self.dt_s
        error = normal - self.params.target_force_n
        rate = 0.0 if prev is None else (error - prev.error_n) / self.dt_s
        return ContactState(frame, in_contact, normal, tangential, tip, angle, position, velocity, error, rate,
                            no_contact)

    def tick(self, command: ExplorationCommand) -> Tick:
        """Go to `command.next_position_mm` by inverse kinematics (Algorithm 2 line 8), one period."""
        state = self.state
        left = False
        try:
            ref = inverse_kinematics(command.next_position_mm, state.contact_tip_mm, self.geometry,
                                     near_rad=state.frame.joint_pos_rad)
            target = FingerCommand(ref)
        except ValueError:  # out of reach: hold the references, the episode ends
            left, target = True, self.applied
        self.applied = self.plant.apply(target)
        frame = self.plant.step()
        if self.stream is not None:
            self.stream.tick(self.applied, frame, exploring=1.0, target_force_n=self.params.target_force_n,
                             in_contact=float(state.in_contact), normal_force_n=state.normal_force_n,
                             tangential_force_n=state.tangential_force_n, contact_tip_mm=state.contact_tip_mm,
                             contact_position_mm=state.position_mm, normal_angle_rad=state.normal_angle_rad,
                             k=command.k, step_mm=command.step_mm, alpha_rad=command.alpha_rad,
                             next_position_mm=command.next_position_mm)
        self.state = self._previous = self.sense(frame)
        x = float(self.state.position_mm[0])
        lo, hi = self.params.workspace_x_mm
        left = left or not (lo <= x <= hi)
        lost = self.state.no_contact_s > self.params.max_no_contact_s
        return Tick(self.state, self.applied, left, lost)

    def close_stream(self, complete: bool = True) -> StreamWriter | None:
        """Write the exploration's stream, if one is recorded (called by `reset` and at
        the caller's end; `complete=False` marks an interrupted run); return its writer,
        readable as `finished_stream` until the next exploration's is closed."""
        stream, self.stream = self.stream, None
        if stream is not None:
            stream.close(complete=complete)
            self.finished_stream = stream
        return stream
