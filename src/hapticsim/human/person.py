"""The simulated person of the AR10 setup: operator + sEMG armband + myocontrol pipeline.

Per 50 Hz control period, `SimulatedPerson.step` computes the wristband's nu (Eq. 11 of
the AR10 paper) and the on-screen cue from the thumb force and F_ref, lets the `Operator`
perceive and decide, renders the resulting activations as 20 samples of two-channel sEMG,
runs them through the Sec. II-B pipeline and returns the latest sigma_input (Eq. 3-4),
> 0 to close the hand. Everything is vectorized per 20-sample block.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hapticsim.human.emg import EmgParams, SyntheticEmg
from hapticsim.human.myocontrol import (
    MyocontrolCalibration,
    MyocontrolParams,
    MyocontrolPipeline,
    calibrate,
)
from hapticsim.human.operator import Operator, OperatorParams
from hapticsim.human.vibrotactile import (
    Cue,
    VibrationMotor,
    VibrotactileParams,
    screen_cue,
    vibration_intensity,
)


def _spawn(rng: np.random.Generator) -> list[np.random.Generator]:
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"rng must be a numpy.random.Generator (e.g. np.random.default_rng(seed)), "
            f"got {type(rng).__name__}"
        )
    return rng.spawn(3)


class SimulatedPerson:
    """A person driving the AR10 hand through sEMG myocontrol.

    Args:
        params: the person (see `OperatorParams`, presets in `USER_PRESETS`).
        rng: all randomness; split with ``rng.spawn`` into operator, sEMG and calibration
            streams so that each is independent of how often the others draw.
        control_dt_s: control period (0.02 s, the 50 Hz loop of Sec. V-A).
        emg_rate_hz: sEMG sampling rate (1 kHz, Sec. II-A).
        emg_device: armband parameters; its ``mvc_rms_v``, ``noise_floor_rms_v`` and
            ``crosstalk`` are replaced by the person's ``emg_*`` fields and its rate by
            ``emg_rate_hz``.
        myocontrol: pipeline parameters (rate replaced by ``emg_rate_hz``).
        vibrotactile: Eq. 11 and motor parameters.
        vibration_enabled, screen_cue_enabled: switch the two feedback channels off for
            ablations (the person then receives no vibration / no cue).
        warmup_s: rest before each trial (after `reset`) so that filters and the RMS window
            hold rest-level values when the trial starts.

    Call `calibrate()` once (or `set_calibration`) before `step`.
    """

    def __init__(
        self,
        params: OperatorParams,
        rng: np.random.Generator,
        control_dt_s: float = 0.02,
        emg_rate_hz: float = 1000.0,
        *,
        emg_device: EmgParams | None = None,
        myocontrol: MyocontrolParams | None = None,
        vibrotactile: VibrotactileParams | None = None,
        vibration_enabled: bool = True,
        screen_cue_enabled: bool = True,
        warmup_s: float = 0.5,
    ) -> None:
        self.params = params
        self.control_dt_s = float(control_dt_s)
        self.emg_rate_hz = float(emg_rate_hz)
        self.emg_params = dataclasses.replace(
            emg_device if emg_device is not None else EmgParams(),
            sample_rate_hz=self.emg_rate_hz,
            mvc_rms_v=params.emg_mvc_rms_v,
            noise_floor_rms_v=params.emg_noise_floor_rms_v,
            crosstalk=params.emg_crosstalk,
        )
        self.myocontrol_params = dataclasses.replace(
            myocontrol if myocontrol is not None else MyocontrolParams(),
            sample_rate_hz=self.emg_rate_hz,
        )
        self.vibrotactile_params = (
            vibrotactile if vibrotactile is not None else VibrotactileParams()
        )
        self.vibration_enabled = bool(vibration_enabled)
        self.screen_cue_enabled = bool(screen_cue_enabled)
        if warmup_s < 0:
            raise ValueError(f"warmup_s must be >= 0, got {warmup_s}")
        self.warmup_s = float(warmup_s)
        op_rng, emg_rng, cal_rng = _spawn(rng)
        self.operator = Operator(params, op_rng, self.control_dt_s, self.emg_rate_hz,
                                 screen_cue_available=self.screen_cue_enabled)
        self.samples_per_step = self.operator.samples_per_step
        self.emg = SyntheticEmg(self.emg_params, emg_rng)
        self.pipeline = MyocontrolPipeline(self.myocontrol_params)
        self.motor = VibrationMotor(self.vibrotactile_params)
        self._cal_rng = cal_rng
        self._calibration: MyocontrolCalibration | None = None
        self._calibration_record: tuple[np.ndarray, np.ndarray] | None = None
        self._clear_trial_state()
        self._warm_up()

    # -- state ---------------------------------------------------------------------------

    def _clear_trial_state(self) -> None:
        self._time_s: float | None = None
        self._nu = 0.0
        self._cue = Cue.NONE
        self._activations = np.full((1, 2), self.params.co_contraction)
        self._rms = np.zeros(2)
        self._sigma = 0.0
        self._command = 0.0

    def _warm_up(self) -> None:
        n = int(round(self.warmup_s * self.emg_rate_hz))
        if n == 0:
            return
        act = self.operator.chain.run_constant(0.0, n)
        self._rms = self.pipeline.process(self.emg.generate_block(act))[-1]
        self._activations = act[-1:]

    def reset(self, rng: np.random.Generator) -> None:
        """New trial with fresh randomness; keeps the calibration."""
        op_rng, emg_rng, cal_rng = _spawn(rng)
        self.operator.reset(op_rng)
        self.emg.reset(emg_rng)
        self.pipeline.reset()
        self.motor.reset()
        self._cal_rng = cal_rng
        self._clear_trial_state()
        self._warm_up()

    # -- calibration ---------------------------------------------------------------------

    def calibrate(self) -> MyocontrolCalibration:
        """Phase 1 of Sec. V-A: two open/close cycles through sEMG and the pipeline (Eq. 2-4)."""
        record = self.operator.calibration_activations(self._cal_rng)
        raw = self.emg.generate(record.activations[:, 0], record.activations[:, 1])
        rms = self.pipeline.process(raw)
        self._calibration = calibrate(rms, record.phase)
        rms.setflags(write=False)
        self._calibration_record = (rms, record.phase)
        return self._calibration

    def set_calibration(self, calibration: MyocontrolCalibration) -> None:
        """Use a stored calibration instead of running `calibrate`."""
        if not isinstance(calibration, MyocontrolCalibration):
            raise TypeError(f"expected MyocontrolCalibration, got {type(calibration).__name__}")
        self._calibration = calibration

    @property
    def calibration(self) -> MyocontrolCalibration | None:
        """The calibration in use, or None before `calibrate`."""
        return self._calibration

    @property
    def calibration_record(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(E_offline as (n, 2) RMS [V], phase (n,)) of the last `calibrate`, read-only."""
        return self._calibration_record

    # -- stepping ------------------------------------------------------------------------

    def _require_calibration(self) -> MyocontrolCalibration:
        if self._calibration is None:
            raise RuntimeError("SimulatedPerson is not calibrated: call calibrate() first")
        return self._calibration

    def _render(self, activations: np.ndarray) -> float:
        cal = self._require_calibration()
        self._rms = self.pipeline.process_last_unchecked(self.emg.generate_block(activations))
        self._activations = activations
        self._sigma = cal.sigma_input_scalar(float(self._rms[0]), float(self._rms[1]))
        return self._sigma

    def step(self, force_ref_n: float, thumb_force_n: float, time_s: float) -> float:
        """One 50 Hz period: cues, decision, 20 sEMG samples, pipeline; returns sigma_input."""
        self._require_calibration()
        force_ref_n, thumb_force_n, time_s = float(force_ref_n), float(thumb_force_n), float(time_s)
        if not (math.isfinite(force_ref_n) and math.isfinite(thumb_force_n)
                and math.isfinite(time_s)):
            raise ValueError(
                f"step inputs must be finite, got force_ref_n={force_ref_n}, "
                f"thumb_force_n={thumb_force_n}, time_s={time_s}"
            )
        if self._time_s is not None and time_s < self._time_s:
            raise ValueError(f"time_s went backwards: {time_s} < {self._time_s}")
        if self._time_s is None:
            self.motor.reset(time_s)
        self._time_s = time_s
        vp = self.vibrotactile_params
        self._nu = (vibration_intensity(thumb_force_n, force_ref_n, vp.beta_n, vp.c_norm_n)
                    if self.vibration_enabled else 0.0)
        self.motor.command(self._nu)
        amplitude = self.motor.advance(time_s + self.control_dt_s)
        self._cue = screen_cue(thumb_force_n, force_ref_n, vp.beta_n) \
            if self.screen_cue_enabled else Cue.NONE
        activations = self.operator.step(force_ref_n, thumb_force_n, amplitude, self._cue)
        self._command = self.operator.command
        return self._render(activations)

    def step_command(self, command: float) -> float:
        """One period with a scripted closure command in [-1, 1], bypassing perception."""
        if not -1.0 <= command <= 1.0:
            raise ValueError(f"command must be in [-1, 1], got {command}")
        self._command = float(command)
        activations = self.operator.chain.run_constant(command, self.samples_per_step)
        return self._render(activations)

    # -- logging -------------------------------------------------------------------------

    @property
    def last_nu(self) -> float:
        """nu of Eq. 11 sent to the motor at the last step."""
        return self._nu

    @property
    def last_cue(self) -> Cue:
        """On-screen cue at the last step."""
        return self._cue

    def last_signals(self) -> dict[str, float]:
        """Scalars of the last step, for logging (end of the 20-sample block).

        Keys: command (plan, [-1, 1]), perceived_error_n, alerted (0/1),
        activation_flexor/extensor, rms_flexor_v/rms_extensor_v (pipeline RMS), u_e/u_f
        (Eq. 3), sigma_input (Eq. 4), nu (Eq. 11 duty cycle), vibration_on (PWM drive,
        0/1), vibration_amplitude (ERM, 0..1), cue (`Cue` value: +1 close a bit,
        -1 open a bit, 0 none; `last_cue` gives the enum).
        """
        u_e, u_f = (self._calibration.neural_drives(self._rms).tolist()
                    if self._calibration is not None else (0.0, 0.0))
        act_flexor, act_extensor = self._activations[-1].tolist()
        rms_flexor, rms_extensor = self._rms.tolist()
        return {
            "command": self._command,
            "perceived_error_n": self.operator.perceived_error_n,
            "alerted": float(self.operator.alerted),
            "activation_flexor": act_flexor,
            "activation_extensor": act_extensor,
            "rms_flexor_v": rms_flexor,
            "rms_extensor_v": rms_extensor,
            "u_e": u_e,
            "u_f": u_f,
            "sigma_input": self._sigma,
            "nu": self._nu,
            "vibration_on": float(self._time_s is not None
                                  and self.motor.is_on(self._time_s + self.control_dt_s)),
            "vibration_amplitude": self.motor.amplitude,
            "cue": float(int(self._cue)),
        }
