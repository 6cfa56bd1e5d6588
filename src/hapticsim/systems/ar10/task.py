"""The AR10 tripod force-regulation task: the closed loop of Fig. 1 of the AR10 paper.

One control period (50 Hz, Sec. V-A): the person sees F_ref and |f_T| and feels the
vibrotactile cue (Eq. 11), and produces sigma_input through myocontrol (Eq. 2-4); the
force controller schedules the finger gains K_i (Eq. 9-10, 12-15); the synergy hand
law integrates the joint references (Eq. 5-8); the plant steps and returns a frame.

Either side may be replaced from outside, which is how the Gymnasium env gives the
agent the role of the force controller or of the person: pass `gains` or `sigma_input`
to `step` and the built-in one is bypassed.

Protocol (Sec. V-A, Phase 3): a grasp phase in which the person closes the hand on the
first target until the thumb force is in the +-beta band (or a timeout), after which
the object's support is released (`Ar10Plant.release_object_support`) and the grasp
settles; then a round of `round_duration_s` in which F_ref steps through `targets` in
equal parts (a staircase).

The task uses frames only, so it runs unchanged on the simulation, hardware and a
replayed recording (`Ar10ReplayPlant`: the recorded person's sigma_input then drives the
loop, open loop). A lost grasp is detected from the fingertip forces (`grasp_lost`),
not from the simulator's object pose. With `stream_out` set, each episode's stream of
(frame, applied command, loop signals) is written (`hapticsim.replay`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hapticsim.controllers import (HeuristicParams, SynergyHandLaw, SynergyParams, heuristic_gain,
                                   make_force_controller)
from hapticsim.controllers.fuzzy import RateEstimator
from hapticsim.errors import ConfigError
from hapticsim.human import SimulatedPerson, user_preset
from hapticsim.replay import StreamWriter
from hapticsim.systems.ar10.frames import HandCommand, SensorFrame
from hapticsim.systems.ar10.plant import AR10_OBJECTS, Ar10MujocoPlant, Ar10Plant
from hapticsim.systems.ar10.stream import (Ar10ReplayPlant, RecordedPerson, ar10_stream_writer,
                                           task_provenance)

#: How each finger's force error is referenced (see `finger_references`).
FINGER_REFERENCE_MODES: tuple[str, ...] = ("thumb", "share", "literal")

#: The tripod closure direction of the model (README of assets/ar10_mjcf), per joint.
TRIPOD_DIRECTION = np.array([-0.3401, 0.9404, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])


def finger_references(force_ref_n: float, force_n: np.ndarray, mode: str) -> np.ndarray:
    """Per-finger force references for the controller's errors e_fi = ref_i - |f_i|.

    - "literal": ref_i = F_ref for every finger (Sec. III-A read literally). In a tripod
      the index and middle fingers each carry about half the thumb's force, so their
      errors stay near +F_ref/2 and their gains never leave "very high".
    - "thumb": every finger is driven by the thumb's error, ref_i - |f_i| = F_ref - |f_T|
      (the thumb stands for the internal grasp force, Sec. II-E).
    - "share": ref_i = F_ref for the thumb and F_ref/2 for index and middle, the share
      each carries when the two balance the thumb in a symmetric tripod.
    """
    if mode == "literal":
        return np.full(3, force_ref_n)
    if mode == "thumb":
        return force_n + (force_ref_n - force_n[0])
    if mode == "share":
        return force_ref_n * np.array([1.0, 0.5, 0.5])
    raise ConfigError(f"unknown finger reference mode {mode!r}; valid: {', '.join(FINGER_REFERENCE_MODES)}")


#: The longest round the task accepts [s] (a day; longer is a typo, and its arrays would not fit).
MAX_ROUND_S = 86_400.0


@dataclass(frozen=True)
class Ar10TaskParams:
    """Protocol settings (defaults follow Sec. V-A of the AR10 paper where it gives them).

    Attributes:
        targets_n: F_ref levels of the staircase [N] (paper: 0.8, 1.0, 1.2).
        round_duration_s: one round, split equally among the targets (paper: 30 s).
        control_dt_s: control period (paper: 50 Hz).
        band_n: tolerance band beta of Eq. 11 and of the time-in-band metric [N].
        grasp_timeout_s: longest grasp phase before the round starts anyway.
        settle_s: time after the support is lowered before the round starts.
        drop_threshold_m: truth metric only: the simulated object counts as dropped
            when it sinks this far below its height at support release.
        finger_reference: see `finger_references`.
        sensor_range_n: the fingertip sensors' range; targets must lie inside it.
        grasp_loss_force_n, grasp_loss_hold_s: the grasp counts as lost when, after
            the support is released, the sum of the three tip force magnitudes stays
            below `grasp_loss_force_n` for `grasp_loss_hold_s`. 0.1 N is a quarter of
            the lightest object's weight (sphere, 0.032 kg: 0.32 N), which the tips
            must carry through friction, and three times the sensors' floor of noise
            plus tare bias (about 0.03 N summed, `ForceSensorParams`); a held object
            never came below 0.67 N over full rounds of every default grid kind. The
            0.1 s hold rides out single-sample dips; a falling object loses all tip
            contact, so detection follows the truth's 2 cm drop by 0.04-0.14 s
            (tests/test_ar10_grasp_loss.py).
    """

    targets_n: tuple[float, ...] = (0.8, 1.0, 1.2)
    round_duration_s: float = 30.0
    control_dt_s: float = 0.02
    band_n: float = 0.03
    grasp_timeout_s: float = 8.0
    settle_s: float = 1.0
    drop_threshold_m: float = 0.02
    finger_reference: str = "thumb"
    sensor_range_n: float = 40.0
    grasp_loss_force_n: float = 0.1
    grasp_loss_hold_s: float = 0.1

    def __post_init__(self) -> None:
        if not self.targets_n:
            raise ConfigError("targets_n must name at least one force level")
        for target in self.targets_n:
            if not (np.isfinite(target) and 0.0 < target < self.sensor_range_n):
                raise ConfigError(f"target {target} N is outside the sensor's range (0, {self.sensor_range_n}) N")
        if not (np.isfinite(self.control_dt_s) and self.control_dt_s > 0):
            raise ConfigError(f"control_dt_s must be finite and > 0, got {self.control_dt_s}")
        shortest_s = self.control_dt_s * len(self.targets_n)  # one control period per target
        if not (np.isfinite(self.round_duration_s) and shortest_s <= self.round_duration_s <= MAX_ROUND_S):
            raise ConfigError(f"round duration must be finite, in [{shortest_s:g}, {MAX_ROUND_S:g}] s (at least "
                              f"one {self.control_dt_s:g} s control period per target), got {self.round_duration_s}")
        if not (self.grasp_loss_force_n > 0 and self.grasp_loss_hold_s > 0):
            raise ConfigError("grasp_loss_force_n and grasp_loss_hold_s must be > 0")
        if self.finger_reference not in FINGER_REFERENCE_MODES:
            raise ConfigError(f"unknown finger reference mode {self.finger_reference!r}; "
                              f"valid: {', '.join(FINGER_REFERENCE_MODES)}")

    @property
    def grasp_loss_ticks(self) -> int:
        return max(1, int(round(self.grasp_loss_hold_s / self.control_dt_s)))

    @property
    def round_steps(self) -> int:
        return int(round(self.round_duration_s / self.control_dt_s))

    def reference_at(self, step: int) -> float:
        """F_ref at control step `step` of the round (staircase over targets)."""
        level = min(len(self.targets_n) - 1, step * len(self.targets_n) // self.round_steps)
        return float(self.targets_n[level])


@dataclass
class StepRecord:
    """What one control period produced (for observations, metrics and logs)."""

    frame: SensorFrame
    force_ref_n: float
    sigma_input: float
    gains: np.ndarray
    rate_n_per_s: np.ndarray
    vibration: float = 0.0
    cue: int = 0  # +1 "close a bit", -1 "open a bit", 0 none
    extra: dict = field(default_factory=dict)


class Ar10TripodTask:
    """Plant + hand law + force controller + person, stepped at the control rate.

    Args:
        object_name, user, controller: the object (AR10_OBJECTS), the simulated user
            preset and the force controller spec (`make_force_controller`).
        params: protocol settings.
        plant: any `Ar10Plant` (default: an `Ar10MujocoPlant` of `object_name`); an
            `Ar10ReplayPlant` replaces the simulated person by the recorded one.
        stream_out: write each episode's stream to this .npz (see `hapticsim.replay`);
            may be changed between episodes.
        keep_stream: record each episode's stream in memory (`stream`) even without
            `stream_out` (a replay compares it with its recording).
    """

    def __init__(self, object_name: str = "sphere", user: str = "typical", controller: str = "fuzzy",
                 params: Ar10TaskParams | None = None, plant: Ar10Plant | None = None,
                 stream_out: str | Path | None = None, keep_stream: bool = False) -> None:
        if object_name not in AR10_OBJECTS:
            raise ConfigError(f"unknown object {object_name!r}; valid: {', '.join(AR10_OBJECTS)}")
        self.params = params or Ar10TaskParams()
        self.object_name = object_name
        self.user_params = user_preset(user)
        self.user = user
        self.controller_spec = controller
        self.controller = make_force_controller(controller, self.params.control_dt_s)
        self.plant: Ar10Plant = plant or Ar10MujocoPlant(object_name, control_dt_s=self.params.control_dt_s)
        self.stream_out = stream_out
        self.keep_stream = keep_stream
        self.stream: StreamWriter | None = None
        self.finished_stream: StreamWriter | None = None
        self.seed: int | None = None
        self.support_released = False
        self.grasp_lost = False
        self.grasp_lost_time_s: float | None = None
        self._low_force_ticks = 0
        self.hand_law = SynergyHandLaw(SynergyParams.tripod(TRIPOD_DIRECTION), self.plant.joint_low,
                                       self.plant.joint_high, self.params.control_dt_s)
        #: Finger gains for autonomous (sigma-driving) controllers: Eq. 10 with defaults.
        self.contact_gain_law = HeuristicParams()
        self.rates = RateEstimator(self.params.control_dt_s, cutoff_hz=5.0, shape=(3,))
        self.person: SimulatedPerson | RecordedPerson | None = None

    @classmethod
    def from_recording(cls, recording: str | Path, controller: str, keep_stream: bool = False) -> "Ar10TripodTask":
        """A task on an `Ar10ReplayPlant` of `recording` with `controller`, under the
        recorded protocol (object, user preset, task parameters of its provenance)."""
        plant = Ar10ReplayPlant.from_file(recording)
        protocol = plant.protocol
        try:
            fields = {k: tuple(v) if isinstance(v, list) else v for k, v in protocol["params"].items()}
            params = Ar10TaskParams(**fields)
            object_name, user = protocol["object"], protocol["user"]
        except (KeyError, TypeError) as exc:
            raise ConfigError(f"{recording}: provenance lacks the AR10 protocol ({exc})") from None
        if abs(params.control_dt_s - plant.control_dt_s) > 1e-12:
            raise ConfigError(f"{recording}: control_dt_s {plant.control_dt_s} differs from the "
                              f"protocol's {params.control_dt_s}")
        return cls(object_name, user=user, controller=controller, params=params, plant=plant,
                   keep_stream=keep_stream)

    # -- episode -----------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> StepRecord:
        """Reset everything from `seed`, calibrate the person, run the grasp phase."""
        root = np.random.SeedSequence(seed)
        person_seed, plant_seed = root.spawn(2)
        self.close_stream()
        self.seed = seed
        frame = self.plant.reset(seed=int(plant_seed.generate_state(1)[0]))
        if isinstance(self.plant, Ar10ReplayPlant):
            self.person = RecordedPerson(self.plant)
        else:
            self.person = SimulatedPerson(self.user_params, np.random.default_rng(person_seed),
                                          control_dt_s=self.params.control_dt_s)
        self.person.calibrate()
        self.support_released = False
        self.grasp_lost = False
        self.grasp_lost_time_s = None
        self._low_force_ticks = 0
        if self.stream_out is not None or self.keep_stream:
            self.stream = self.open_stream(self.stream_out)
            self.stream.start(frame)
        self.controller.reset()
        self.rates.reset()
        self.hand_law.reset(frame.joint_pos_rad)
        self.round_step = -1  # negative while in the grasp phase
        self.last = StepRecord(frame, self.params.targets_n[0], 0.0, np.zeros(3), np.zeros(3))
        self.grasp_record = self._grasp_phase()
        self.round_step = 0
        return self.last

    def _grasp_phase(self) -> dict:
        """Sec. V-A "Start Grasp": close on the first target, lower the support, settle."""
        p = self.params
        target = p.targets_n[0]
        steps_max = int(round(p.grasp_timeout_s / p.control_dt_s))
        in_band_for = 0
        grasp_steps = 0
        for grasp_steps in range(1, steps_max + 1):
            record = self.step()
            in_band = abs(record.frame.force_magnitude_n[0] - target) <= p.band_n
            in_band_for = in_band_for + 1 if in_band else 0
            if in_band_for >= int(0.2 / p.control_dt_s):
                break
        self.plant.release_object_support()
        self.support_released = True
        for _ in range(int(round(p.settle_s / p.control_dt_s))):
            self.step()
        return {"grasp_time_s": grasp_steps * p.control_dt_s,
                "grasp_reached": float(in_band_for > 0)}

    @property
    def force_ref_n(self) -> float:
        if self.round_step < 0:
            return float(self.params.targets_n[0])
        return self.params.reference_at(min(self.round_step, self.params.round_steps - 1))

    @property
    def round_done(self) -> bool:
        return self.round_step >= self.params.round_steps

    def dropped(self) -> bool:
        """Whether the grasp was lost (`grasp_lost`, from the frames; ends a round)."""
        return self.grasp_lost

    def open_stream(self, path: str | Path | None) -> StreamWriter:
        """A stream writer for this task's episode (`path=None`: kept in memory)."""
        backend = "replay" if isinstance(self.plant, Ar10ReplayPlant) else \
            ("sim" if isinstance(self.plant, Ar10MujocoPlant) else type(self.plant).__name__)
        return ar10_stream_writer(path, self.plant, task_provenance(
            self.object_name, self.user, self.controller_spec, self.seed, self.params, backend))

    def close_stream(self, complete: bool = True) -> StreamWriter | None:
        """Write the episode's stream, if one is recorded (called by reset and at the
        caller's end; `complete=False` marks an interrupted run); return its writer,
        which stays readable as `finished_stream` until the next episode's ends."""
        stream, self.stream = self.stream, None
        if stream is not None:
            stream.close(complete=complete)
            self.finished_stream = stream
        return stream

    def _watch_grasp(self, frame: SensorFrame) -> None:
        """The frame-based grasp-loss detector (see `Ar10TaskParams.grasp_loss_force_n`)."""
        if not self.support_released or self.grasp_lost:
            return
        force = frame.force_magnitude_n
        if float(force[0] + force[1] + force[2]) < self.params.grasp_loss_force_n:
            self._low_force_ticks += 1
            if self._low_force_ticks >= self.params.grasp_loss_ticks:
                self.grasp_lost = True
                self.grasp_lost_time_s = frame.time_s
        else:
            self._low_force_ticks = 0

    def step(self, sigma_input: float | None = None, gains: np.ndarray | None = None) -> StepRecord:
        """One control period; `sigma_input` / `gains` override the person / controller."""
        force_ref = self.force_ref_n
        frame = self.last.frame
        force = frame.force_magnitude_n
        vibration, cue = 0.0, 0
        autonomous = getattr(self.controller, "drives_sigma", False)
        if sigma_input is None and autonomous:
            sigma_input = self.controller(np.full(3, force_ref), force)
            if gains is None:
                gains = heuristic_gain(force, self.contact_gain_law)
        elif sigma_input is None:
            sigma_input = self.person.step(force_ref, float(force[0]), frame.time_s)
            signals = self.person.last_signals()
            vibration, cue = float(signals["nu"]), int(signals["cue"])
        if gains is None:
            references = finger_references(force_ref, force, self.params.finger_reference)
            gains = self.controller(references, force)
        gains = np.asarray(gains, dtype=np.float64)
        q_ref = self.hand_law.step(float(sigma_input), gains)
        applied = self.plant.apply(HandCommand(q_ref))
        new_frame = self.plant.step()
        rates = self.rates.update(new_frame.force_magnitude_n)
        self._watch_grasp(new_frame)
        if self.stream is not None:
            self.stream.tick(applied, new_frame, force_ref_n=force_ref, sigma_input=float(sigma_input),
                             gains=gains, vibration=vibration, cue=cue)
        if self.round_step >= 0:
            self.round_step += 1
        self.last = StepRecord(new_frame, force_ref, float(sigma_input), gains, rates, vibration, cue)
        return self.last
