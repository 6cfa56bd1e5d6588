"""The exploration paper's experiment protocols on the finger task: Algorithms 2 and 3.

`explore` is one exploration of Algorithm 2 on `task.ExplorationTask` (the loop that
FingerExplore-v0 runs too): reset (random initial contact position, contact confirmed by
the force threshold), then each 100 Hz period `ExplorationController` (the force law,
the Mamdani FIS of Sec. 3.4 or the PID baseline, gives K from the sensed normal force;
the step source, fixed S_v or the velocity PID of Algorithm 1, gives S_v; Table 2 the
next position) and the task's inverse kinematics and plant step. The exploration ends when the finger has crossed the
object (leaves the workspace or loses contact: "until the finger finished contacting the
object", Sec. 4.1) or after `max_steps`. The normal force and velocity of every period
are stored and Algorithm 2's statistics computed (`exploration_metrics`, rising period
excluded, `smooth_window`-point smoothing of line 14).

`adaptive_session` is Sec. 4.2: 9 explorations per setup (3 "arm angles" x 3) with S_v
drawn from {0.35, 0.45, 0.55} mm, Algorithm 3 shifting the "close" output labels after
each exploration (`adapt_params`). Platform-b turned the finger 0/30/60 deg with the UR3 to
explore other areas of the object; our finger is planar and fixed, so each "angle" is a
different area of the object along the sliding direction (`AREA_X_MM`, plus the env's
random -5..5 mm start), an analogue we chose, not the paper's motion.

With `stream_out`, an exploration's stream (every tick from reset, `systems.finger.stream`)
is written there; a session writes exploration j (1-based) to `session_stream_path`.
Saving streams changes no metric.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hapticsim.controllers.exploration import (
    ExplorationController,
    FuzzyForceLaw,
    OpenLoopStep,
    PidForceLaw,
    VelocityStepController,
    exploration_metrics,
)
from hapticsim.controllers.mamdani import MamdaniParams, adapt_params
from hapticsim.controllers.pid import PidGains
from hapticsim.controllers.policy import FINGER_ENV_ID, PolicyForceLaw, default_policy_dir
from hapticsim.errors import ConfigError
from hapticsim.systems.finger.plant import FingerMujocoPlant
from hapticsim.systems.finger.stream import FingerReplayPlant
from hapticsim.systems.finger.task import ExplorationTask, ExplorationTaskParams

__all__ = [
    "AREA_X_MM",
    "SESSION_STEPS_MM",
    "ExplorationSetup",
    "ExplorationRun",
    "explore",
    "adaptive_session",
    "exploration_provenance",
    "session_stream_path",
]

#: Sec. 4.2: S_v drawn for each exploration from these [mm].
SESSION_STEPS_MM = (0.35, 0.45, 0.55)
#: Our stand-in for platform-b's 0/30/60 deg: the area explored, as a stage offset [mm].
AREA_X_MM = (-8.0, 0.0, 8.0)
FORCE_LAW_NAMES = ("fuzzy", "pid", "rl")
#: An exploration counts (Table 4 averages, Algorithm 3) only with this much stable data [s]:
#: one that never settles or ends within a second of settling (it started off the object,
#: or slid off at once) has no stable data to speak of ("only the data when the force
#: became stable were used", Sec. 4.1). Our rule; such runs are counted, not hidden.
MIN_STABLE_S = 1.0


@dataclass(frozen=True)
class ExplorationSetup:
    """One exploration's conditions.

    Attributes:
        object: a `FINGER_OBJECTS` name.
        target_force_n: F_d [N].
        stage: "fixed" | "random" | "handheld" (Sec. 4.1: the objects were held by hand).
        force_law: "fuzzy" (Sec. 3.4), "pid" (the baseline of Fig. 5) or "rl" (a policy
            of `hapticsim train rl` as the law, `controllers.policy.PolicyForceLaw`).
        policy_dir: the "rl" law's policy directory (None: the packaged one).
        step_mm: fixed S_v [mm] (open loop), used when `target_velocity_mm_per_s` is None.
        target_velocity_mm_per_s: v_d of Algorithm 1, or None for open-loop S_v.
        area_x_mm: which area of the object (stage offset, see the module docstring).
        max_steps: the most periods (100 Hz) an exploration may last.
        smooth_window: Algorithm 2 line 14's filter length (see `exploration_metrics`).
        normal_angle: the env's theta_c method ("radial" = Table 2, or "surface").
        alpha_k: the FIS output scale of Sec. 4.2 (1 in the paper), used when no
            fuzzy_params are given.
    """

    object: str = "smooth_plate"
    target_force_n: float = 0.6
    stage: str = "handheld"
    force_law: str = "fuzzy"
    policy_dir: str | None = None
    step_mm: float = 0.45
    target_velocity_mm_per_s: float | None = None
    area_x_mm: float = 0.0
    max_steps: int = 1000
    smooth_window: int = 10
    normal_angle: str = "radial"
    alpha_k: float = 1.0

    def __post_init__(self) -> None:
        if self.force_law not in FORCE_LAW_NAMES:
            raise ConfigError(f"unknown force law {self.force_law!r}; valid: {', '.join(FORCE_LAW_NAMES)}")
        if not (math.isfinite(self.step_mm) and 0.05 <= self.step_mm <= 1.5):
            raise ConfigError(f"S_v must be within 0.05..1.5 mm (the env's step range), got {self.step_mm!r}")
        v = self.target_velocity_mm_per_s
        if v is not None and not (math.isfinite(v) and 0.0 < v <= 20.0):
            raise ConfigError(f"target velocity must be within 0..20 mm/s, got {v!r}")
        if not (math.isfinite(self.alpha_k) and 0.0 < self.alpha_k <= 10.0):
            raise ConfigError(f"alpha_k must be within 0..10, got {self.alpha_k!r}")
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise ConfigError(f"max_steps must be an int >= 1, got {self.max_steps!r}")


@dataclass
class ExplorationRun:
    """What one exploration returns: Algorithm 2's statistics and the stored vectors.

    `metrics` holds valid (at least MIN_STABLE_S of stable data), stable_s,
    mean_force_n, sd_force_n, mse_n2 (smoothed, rising excluded),
    sd_force_raw_n (the same without smoothing), mean/sd velocity [mm/s], explored_mm
    (net distance along X_O), duration_s, settled, steps, end ("left", "lost", "steps").
    `signals` (if asked) are per-period arrays for Rerun.
    """

    metrics: dict[str, float]
    time_s: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)


def sim_task(setup: ExplorationSetup) -> ExplorationTask:
    """The task of `setup` on a fresh MuJoCo finger (the env's defaults: 100 Hz, default servos)."""
    plant = FingerMujocoPlant(setup.object, control_dt_s=0.01, stage_mode=setup.stage)
    return ExplorationTask(plant, ExplorationTaskParams(target_force_n=setup.target_force_n,
                                                        normal_angle=setup.normal_angle))


def make_controller(setup: ExplorationSetup, task: ExplorationTask, fuzzy_params: MamdaniParams | None = None,
                    pid_gains: PidGains | None = None) -> ExplorationController:
    """The exploration controller of `setup`: its force law and its S_v source (Sec. 3.4-3.5)."""
    dt = task.dt_s
    if fuzzy_params is None:
        fuzzy_params = MamdaniParams(alpha_k=setup.alpha_k)
    if setup.force_law == "rl":
        law = PolicyForceLaw.from_dir(setup.policy_dir or default_policy_dir(FINGER_ENV_ID), dt_s=dt)
    elif setup.force_law == "fuzzy":
        law = FuzzyForceLaw(fuzzy_params, dt_s=dt)
    else:
        law = PidForceLaw(pid_gains, dt_s=dt)
    if setup.target_velocity_mm_per_s is None:
        steps_src = OpenLoopStep(setup.step_mm)
    else:
        steps_src = VelocityStepController(setup.target_velocity_mm_per_s, dt_s=dt, min_step_mm=0.05,
                                           max_step_mm=1.5)
    return ExplorationController(task.controller_params, law, steps_src)


def exploration_provenance(setup: ExplorationSetup, seed: int, controller: ExplorationController,
                           backend: str, extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """What a finger stream's ``provenance`` holds: the setup, the seed and the effective
    force law (its text, the FIS parameters or the PID gains it ran with), enough to run
    the same controller again on the recorded frames."""
    law = controller.force_law
    provenance: dict[str, Any] = {"backend": backend, "seed": seed, "setup": asdict(setup),
                                  "law": law.name, "fuzzy_params": None, "pid_gains": None}
    if isinstance(law, FuzzyForceLaw):
        provenance["fuzzy_params"] = law.params.to_dict()
    elif isinstance(law, PidForceLaw):
        g = law.gains
        provenance["law"] = f"pid:{g.kp:g}/{g.ki:g}/{g.kd:g}"
        provenance["pid_gains"] = [g.kp, g.ki, g.kd]
    provenance.update(extra or {})
    return provenance


def _backend(task: ExplorationTask) -> str:
    if isinstance(task.plant, FingerMujocoPlant):
        return "sim"
    return "replay" if isinstance(task.plant, FingerReplayPlant) else type(task.plant).__name__


def explore(setup: ExplorationSetup, seed: int, fuzzy_params: MamdaniParams | None = None,
            pid_gains: PidGains | None = None, want_signals: bool = False,
            task: ExplorationTask | None = None, stream_out: str | Path | None = None,
            provenance: Mapping[str, Any] | None = None) -> ExplorationRun:
    """One exploration of Algorithm 2 (see the module docstring); `task` may be reused.

    The stored force and velocity vectors are the env's float32 observation values
    (`ContactState.observation`), as the paper's software stored its DAQ readings.
    Signals from the plant's sim truth (true_force_n, pose/object) are left out when the
    plant has none. With `stream_out` the exploration's stream is written there
    (`provenance`: extra entries for its metadata, e.g. the bench trial); an interrupted
    exploration leaves the ticks it finished, marked incomplete.
    """
    own_task = task is None
    if own_task:
        task = sim_task(setup)
    elif (getattr(task.plant, "object_name", setup.object), task.params.target_force_n) != (
            setup.object, setup.target_force_n):  # a plant other than the sim may not name its object
        raise ValueError("the task passed to explore() was made for another object or target")
    controller = make_controller(setup, task, fuzzy_params, pid_gains)
    truth = task.plant.truth
    task.stream_out = stream_out
    if stream_out is not None or task.keep_stream:
        task.provenance = exploration_provenance(setup, seed, controller, _backend(task), provenance)
    try:
        run = _explore(setup, seed, task, controller, truth, want_signals)
    except BaseException:
        task.close_stream(complete=False)  # what finished is kept, marked incomplete
        raise
    finally:
        if own_task:
            task.plant.close()
    task.close_stream()
    return run


def _explore(setup: ExplorationSetup, seed: int, task: ExplorationTask, controller: ExplorationController,
             truth: Any, want_signals: bool) -> ExplorationRun:
    dt = task.dt_s
    state, _ = task.reset(seed, setup.area_x_mm)
    controller.reset()
    n = setup.max_steps
    force, velocity, time_s = np.zeros(n), np.zeros(n), np.zeros(n)
    sig = None
    if want_signals:
        sig = {"k": np.zeros(n), "step_mm": np.zeros(n), "contact_position_mm": np.zeros((n, 2)),
               "contact_tip_mm": np.zeros((n, 2)), "joint_rad": np.zeros((n, 2)), "joint_cmd_rad": np.zeros((n, 2))}
        if truth is not None:
            sig.update({"true_force_n": np.zeros(n), "pose/object": np.zeros((n, 7))})
    end, steps = "steps", 0
    x0 = float(state.position_mm[0])
    t0 = float(state.frame.time_s)
    obs = state.observation()
    for i in range(n):
        command = controller(state.reading(obs))  # out of contact F_N = 0: the law closes in
        tick = task.tick(command)
        state = tick.state
        obs = state.observation()
        force[i], velocity[i], time_s[i] = obs[0], obs[7], state.frame.time_s - t0
        steps = i + 1
        if sig is not None:
            sig["k"][i], sig["step_mm"][i] = command.k, command.step_mm
            sig["contact_position_mm"][i] = state.position_mm
            sig["contact_tip_mm"][i] = state.contact_tip_mm
            sig["joint_rad"][i] = obs[5:7]
            sig["joint_cmd_rad"][i] = tick.applied.joint_ref_rad
            if truth is not None:
                contact = truth.contact()
                sig["true_force_n"][i] = float(np.linalg.norm(contact.contact_force_world_n))
                sig["pose/object"][i, :3] = contact.stage_pos_m
                sig["pose/object"][i, 3] = 1.0
        if tick.terminated:
            end = "lost" if tick.contact_lost else "left"
            break
    x1 = float(state.position_mm[0])
    warnings = task.plant.status().warnings
    sl = slice(0, steps)
    m = exploration_metrics(force[sl], setup.target_force_n, velocity[sl], smooth_window=setup.smooth_window)
    raw = exploration_metrics(force[sl], setup.target_force_n, velocity[sl], smooth_window=1)
    duration = float(time_s[steps - 1]) if steps else 0.0
    stable = m.samples if m.settled else 0
    metrics = {"valid": float(stable * dt >= MIN_STABLE_S), "stable_s": stable * dt,
               "mean_force_n": m.mean_force_n, "sd_force_n": m.sd_force_n, "mse_n2": m.mse_n2,
               "sd_force_raw_n": raw.sd_force_n, "mse_raw_n2": raw.mse_n2,
               "mean_velocity_mm_s": m.mean_velocity_mm_per_s, "sd_velocity_mm_s": m.sd_velocity_mm_per_s,
               "explored_mm": abs(x1 - x0), "duration_s": duration,
               "net_velocity_mm_s": abs(x1 - x0) / duration if duration > 0 else 0.0,
               "settled": float(m.settled), "rising_s": m.first_stable_index * dt, "steps": float(steps),
               "left": float(end == "left"), "lost": float(end == "lost"),
               "warnings": float(warnings)}
    signals = {}
    if sig is not None:
        signals = {"normal_force_n": force[sl], "target_force_n": np.full(steps, setup.target_force_n),
                   "velocity_mm_s": velocity[sl], **{k: v[sl] for k, v in sig.items()}}
    return ExplorationRun(metrics, time_s[sl], signals)


def session_stream_path(path: str | Path, j: int) -> Path:
    """Where a session's exploration `j` (1-based) writes its stream: ``<stem>_exploration<j>.npz``."""
    path = Path(path)
    return path.with_name(f"{path.stem}_exploration{j}{path.suffix or '.npz'}")


def adaptive_session(setup: ExplorationSetup, seed: int, adapt: bool = True, explorations: int = 9,
                     fuzzy_params: MamdaniParams | None = None, want_signals: bool = False,
                     stream_out: str | Path | None = None, provenance: Mapping[str, Any] | None = None):
    """Sec. 4.2's 9 explorations with Algorithm 3 between them (adapt=False: fixed FIS).

    Returns (runs, params_used): the ExplorationRun of each exploration and the
    MamdaniParams each one ran with. Algorithm 3 adapts only after a valid exploration
    (`MIN_STABLE_S`). Exploration j uses area AREA_X_MM[j // 3] and S_v
    drawn from SESSION_STEPS_MM by an rng seeded with `seed`. With `stream_out`,
    exploration j's stream goes to `session_stream_path(stream_out, j)`.
    """
    if setup.force_law != "fuzzy":
        raise ConfigError("Algorithm 3 adapts the fuzzy controller; use force_law='fuzzy'")
    rng = np.random.default_rng(seed)
    params = fuzzy_params or MamdaniParams(alpha_k=setup.alpha_k)
    task = sim_task(setup)
    runs, used = [], []
    try:
        for j in range(explorations):
            per_area = max(1, explorations // len(AREA_X_MM))
            area = AREA_X_MM[min(j // per_area, len(AREA_X_MM) - 1)]
            this = replace(setup, step_mm=float(rng.choice(SESSION_STEPS_MM)), area_x_mm=area)
            path = None if stream_out is None else session_stream_path(stream_out, j + 1)
            extra = {**(provenance or {}), "exploration": j + 1, "explorations": explorations, "adaptive": adapt}
            run = explore(this, int(rng.integers(2**31)), fuzzy_params=params, want_signals=want_signals, task=task,
                          stream_out=path, provenance=extra)
            runs.append(run)
            used.append(params)
            if adapt and run.metrics["valid"]:
                m = run.metrics
                params = adapt_params(params, setup.target_force_n, m["mean_force_n"], m["mse_n2"], m["sd_force_n"])
    finally:
        task.plant.close()
    return runs, used
