"""The operator: a person watching the force plot, feeling the wristband, and squeezing.

Every 50 Hz control period the operator

1. sees the displayed thumb force |f_T| and F_ref as they were ``visual_feedback_delay_s``
   ago, and the vibration and the on-screen cue after their own reaction latencies;
2. may start a new motor plan, at most one per ``refractory_s`` (intermittent control,
   Miall et al. 1993; van de Kamp et al. 2013). A plan is a closure command in [-1, 1]
   held until the next plan: proportional to the perceived error with saturation when
   the error is beyond the visual dead zone; a fixed small correction ("close a bit" /
   "open a bit") when only the vibration or the cue says the force is out of the band;
   zero (relax) otherwise;
3. turns the command into flexor (closing) and extensor (opening) drives over a
   co-contraction baseline, delays them by the electromechanical delay and passes them
   through first-order activation/deactivation dynamics, at the EMG rate (1 kHz);
4. adds signal-dependent noise (SD proportional to the activation, Harris & Wolpert
   1998) and a small physiological-tremor modulation (narrow-band noise around the
   tremor peak, which is largely a mechanical resonance, Lakie et al. 2015).

Numbers come from /work/shared/FACTS-person-and-devices.md ("FACTS"); every value without
a source there is marked ASSUMPTION. Parameters are set from physiology and are not tuned to
reproduce any result of the AR10 paper.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields

import numpy as np
from scipy import signal

from hapticsim.human._dsp import NormalStream, ParallelSosFilters, ar1_sos
from hapticsim.human.myocontrol import CalibrationPhase
from hapticsim.human.vibrotactile import Cue


@dataclass(frozen=True)
class OperatorParams:
    """Everything that describes one simulated person (defaults: "typical" adult).

    Perception and decision
        visual_feedback_delay_s: delay of the seen force plot, 0.14 s (feedback delay of
            the intermittent-control model of van de Kamp et al. 2013). Taken as sensory +
            central; the EMD below is added after it.
        visual_reaction_time_s: simple visual RT, 230 ms (Woods et al. 2015, 213-231 ms).
            Used for the on-screen cue and calibration instructions. An RT ends in a
            movement, so the latency to the motor plan is RT - emd_s.
        vibrotactile_reaction_time_s: simple vibrotactile RT; no absolute value found, so
            = visual SRT for the typical adult (no modality difference with accurate timing,
            josam.org 2021); shifted per preset by the Bao et al. 2019 ranges.
        refractory_s: least interval between motor plans. 0.25 / 0.35 / 0.55 s for
            0th/1st/2nd-order plants (van de Kamp et al. 2013); sigma drives the hand's
            velocity (Eq. 5, 8 of the AR10 paper), an integrating (1st-order) plant: 0.35 s.
        dead_zone_deg: perceptual error dead zone, 0.8 deg visual angle (Miall, Weir & Stein
            1993; 0.8 deg ~ 0.7 cm, i.e. about 0.5 m viewing distance).
        viewing_distance_m: eye to screen, 0.5 m (ASSUMPTION, consistent with Miall's
            0.8 deg ~ 0.7 cm).
        display_scale_m_per_n: force-plot scale on screen, 0.10 m per N (ASSUMPTION: a
            1.5 N axis drawn over about 15 cm). With the two above, dead zone ~ 0.07 N.
        command_gain_per_n: closure command per newton of perceived error (ASSUMPTION, 2.5,
            i.e. full effort for a 0.4 N error; crossover-model values not found).
        small_correction_command: size of a "close/open a bit" correction, and the least
            command of any correction (ASSUMPTION, 0.35 of full effort: the person learns
            in the familiarization phase of Sec. V-A which effort moves the hand at all).
        vibration_detect_fraction: ERM amplitude (fraction of full) felt as "on"
            (ASSUMPTION, 0.5; absolute forearm thresholds not found).
        alert_memory_s: how long a felt vibration keeps the person alerted when there is no
            on-screen cue, one PWM period, 1 s (ASSUMPTION).

    Neuromuscular
        tau_act_s, tau_deact_s: first-order activation/deactivation time constants,
            10 / 40 ms (OpenSim first-order model; MuJoCo muscle default 0.01 / 0.04 s).
        emd_s: electromechanical delay, 65 ms (Vint et al. 2001: 60-66 ms from a 25-50 %
            baseline, cross-correlation). Applied between the plan and the sEMG envelope,
            as the neuromotor lag of the chain. Physiologically the EMD is the lag of force
            behind the EMG; using it for plan -> sEMG is a modelling choice (the lag from
            decision to EMG onset is of the same order), and reaction times are reduced
            by it (see visual_reaction_time_s) so that stimulus -> output stays one RT.
        tremor_hz: physiological tremor peak, 10 Hz below 40 y (J-STAGE jsma1939 50:28;
            6-12 Hz, Lakie et al. 2015).
        tremor_modulation: RMS relative modulation of the drive by tremor (ASSUMPTION, 0.02;
            FACTS gives 0.01 g of hand acceleration, which has no direct EMG mapping). It
            grows with the drive, as the 8-12 Hz force component does (Novak & Newell 2017).
        tremor_quality: Q of the resonance that shapes the tremor noise (ASSUMPTION, 2.5:
            about 4 Hz wide at 10 Hz, inside the 6-12 Hz band of Lakie et al. 2015).
        force_cv: coefficient of variation of the drive, 4.5 % (Baweja et al. 2009, 4.47 %
            with vision); noise SD = force_cv x drive (Harris & Wolpert 1998).
        motor_noise_time_constant_s: correlation time of that noise (ASSUMPTION, 0.1 s:
            force fluctuations are mostly below a few Hz).
        co_contraction: resting drive of both muscles, fraction of MVC (ASSUMPTION, 0.05).
        full_scale_activation: drive of the agonist at command +-1, and the effort of the
            calibration contractions (ASSUMPTION, 0.4 MVC: a comfortable open/close).

    sEMG of this person (used by `SimulatedPerson` to build the `EmgParams`)
        emg_mvc_rms_v: 2 mV at MVC (Konrad 2005).
        emg_noise_floor_rms_v: 3 µV (ASSUMPTION within the FACTS 1-5 µV).
        emg_crosstalk: 10 % (Konrad 2005; typically <= 10-15 %).

    Judgments (carried for the preference model; not used by `Operator`)
        vibration_weber_fraction: amplitude JND as a Weber fraction; 2.5 dB ~ 0.33 (Israr,
            Tan & Reed 2006).
        preference_noise_rel: probit noise of a pairwise judgment relative to the judged
            metric, 0.19 (ASSUMPTION from the viscosity Weber fraction, Jones et al. 1997).

    Calibration protocol (Phase 1, Sec. V-A: open and close twice)
        calibration_rest_s, calibration_hold_s: 2 s rest, 2 s close, 2 s rest, 2 s open
            per cycle, then 2 s rest (ASSUMPTION: the paper gives no timing).
        calibration_cycles: 2 (Sec. II-B).
    """

    visual_feedback_delay_s: float = 0.14
    visual_reaction_time_s: float = 0.23
    vibrotactile_reaction_time_s: float = 0.23
    refractory_s: float = 0.35
    dead_zone_deg: float = 0.8
    viewing_distance_m: float = 0.5
    display_scale_m_per_n: float = 0.10
    command_gain_per_n: float = 2.5
    small_correction_command: float = 0.35
    vibration_detect_fraction: float = 0.5
    alert_memory_s: float = 1.0
    tau_act_s: float = 0.010
    tau_deact_s: float = 0.040
    emd_s: float = 0.065
    tremor_hz: float = 10.0
    tremor_modulation: float = 0.02
    tremor_quality: float = 2.5
    force_cv: float = 0.045
    motor_noise_time_constant_s: float = 0.1
    co_contraction: float = 0.05
    full_scale_activation: float = 0.4
    emg_mvc_rms_v: float = 2.0e-3
    emg_noise_floor_rms_v: float = 3.0e-6
    emg_crosstalk: float = 0.10
    vibration_weber_fraction: float = 0.33
    preference_noise_rel: float = 0.19
    calibration_rest_s: float = 2.0
    calibration_hold_s: float = 2.0
    calibration_cycles: int = 2

    def __post_init__(self) -> None:
        non_negative = (
            "visual_feedback_delay_s", "visual_reaction_time_s", "vibrotactile_reaction_time_s",
            "refractory_s", "dead_zone_deg", "command_gain_per_n", "alert_memory_s",
            "tau_act_s", "tau_deact_s", "emd_s", "tremor_hz", "tremor_modulation", "force_cv",
            "co_contraction", "emg_mvc_rms_v", "emg_noise_floor_rms_v", "emg_crosstalk",
            "vibration_weber_fraction", "preference_noise_rel", "calibration_rest_s",
        )
        for name in non_negative:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"OperatorParams.{name} must be finite and >= 0, got {value}")
        positive = (
            "viewing_distance_m", "display_scale_m_per_n", "motor_noise_time_constant_s",
            "tremor_quality",
            "full_scale_activation", "calibration_hold_s",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"OperatorParams.{name} must be finite and > 0, got {value}")
        for name in ("small_correction_command", "vibration_detect_fraction"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"OperatorParams.{name} must be in [0, 1], got {value}")
        if self.co_contraction + self.full_scale_activation > 1.0:
            raise ValueError(
                "co_contraction + full_scale_activation must be <= 1 (fraction of MVC), got "
                f"{self.co_contraction} + {self.full_scale_activation}"
            )
        if self.emg_crosstalk >= 1.0:
            raise ValueError(f"emg_crosstalk must be < 1, got {self.emg_crosstalk}")
        if self.dead_zone_deg >= 180.0:
            raise ValueError(f"dead_zone_deg must be < 180, got {self.dead_zone_deg}")
        if self.calibration_cycles < 1:
            raise ValueError(f"calibration_cycles must be >= 1, got {self.calibration_cycles}")

    @property
    def dead_zone_n(self) -> float:
        """The visual dead zone as a force error on the plot [N]."""
        size_m = 2.0 * self.viewing_distance_m * math.tan(math.radians(self.dead_zone_deg) / 2.0)
        return size_m / self.display_scale_m_per_n

    @property
    def visual_cue_latency_s(self) -> float:
        """Cue onset to motor plan: visual RT less the EMD added downstream."""
        return max(self.visual_reaction_time_s - self.emd_s, 0.0)

    @property
    def vibrotactile_latency_s(self) -> float:
        """Vibration onset to motor plan: vibrotactile RT less the EMD added downstream."""
        return max(self.vibrotactile_reaction_time_s - self.emd_s, 0.0)


#: The "Suggested defaults" table of FACTS. Elderly (~70 y) and novice values marked there
#: as ASSUMPTION stay assumptions: SRT 230 + 0.55 ms/y x 30 y ~ 250 ms (Woods 2015 slope,
#: extrapolated); vibrotactile RT + 70 ms (middle of Bao's 20-120 ms) for the elderly and
#: + 130 ms (dual task, Bao 2019) for the novice; tremor 7.5 Hz at 70 y (J-STAGE);
#: force CV 6.5 % (elderly, 6-7 %) and 7.6 % (novice, mean + 1 SD of Baweja); crosstalk
#: 15 % for the novice (top of the 10-15 % range); vibration Weber 0.58 (top of range).
USER_PRESETS: dict[str, OperatorParams] = {
    "typical": OperatorParams(),
    "elderly": OperatorParams(
        visual_feedback_delay_s=0.23,
        visual_reaction_time_s=0.25,
        vibrotactile_reaction_time_s=0.32,
        refractory_s=0.55,
        tau_act_s=0.015,
        tau_deact_s=0.060,
        emd_s=0.084,
        tremor_hz=7.5,
        force_cv=0.065,
        vibration_weber_fraction=0.58,
        preference_noise_rel=0.34,
    ),
    "novice": OperatorParams(
        vibrotactile_reaction_time_s=0.36,
        refractory_s=0.55,
        dead_zone_deg=1.6,
        force_cv=0.076,
        emg_crosstalk=0.15,
        preference_noise_rel=0.34,
    ),
}


def user_preset(name: str) -> OperatorParams:
    """The `OperatorParams` of a named preset; ValueError lists the valid names."""
    try:
        return USER_PRESETS[name]
    except KeyError:
        raise ValueError(
            f"unknown user preset {name!r}; valid presets: {', '.join(sorted(USER_PRESETS))}"
        ) from None


def preset_differences(a: OperatorParams, b: OperatorParams) -> dict[str, tuple[float, float]]:
    """Fields whose values differ between two parameter sets, as (a, b)."""
    return {
        f.name: (getattr(a, f.name), getattr(b, f.name))
        for f in fields(OperatorParams)
        if getattr(a, f.name) != getattr(b, f.name)
    }


class NeuromotorChain:
    """Closure command -> flexor/extensor activations at the EMG rate.

    1. Drives: flexor = co + A max(c, 0), extensor = co + A max(-c, 0), with A the
       full-scale activation and c the command in [-1, 1].
    2. A pure delay of emd_s (the neuromotor lag of the chain).
    3. First-order activation dynamics, time constant tau_act while the activation rises
       and tau_deact while it falls. Commands are piecewise constant (plans are held), so
       each constant piece is solved in closed form, a_k = u + (a_0 - u) exp(-k dt / tau),
       which is the exact solution of the per-sample recursion.
    4. Fluctuations of the drive that set the sEMG amplitude: the activation times
       (1 + cv z + m r), clipped to [0, 1]. z is unit-variance AR(1) noise, so the SD is
       proportional to the activation (signal-dependent noise, Harris & Wolpert 1998);
       r is unit-variance noise through a resonance at tremor_hz
       (``scipy.signal.iirpeak``). With z's 0.1 s correlation time the CV is what the
       force would show (Baweja et al. 2009).

    All randomness comes from ``rng``.
    """

    _TABLE_N = 256  # longest constant piece served from the cached decay tables

    def __init__(self, params: OperatorParams, rng: np.random.Generator,
                 sample_rate_hz: float = 1000.0) -> None:
        self.params = params
        self.sample_rate_hz = float(sample_rate_hz)
        self._dt_s = 1.0 / self.sample_rate_hz
        self._emd_n = int(round(params.emd_s * self.sample_rate_hz))
        alpha = math.exp(-self._dt_s / params.motor_noise_time_constant_s)
        self._noise_alpha = alpha
        sos_list = [ar1_sos(alpha, params.force_cv * math.sqrt(1.0 - alpha * alpha))]
        if params.tremor_modulation > 0.0:
            if not 0.0 < params.tremor_hz < self.sample_rate_hz / 2.0:
                raise ValueError(
                    f"tremor_hz must be in (0, {self.sample_rate_hz / 2}), got {params.tremor_hz}"
                )
            b, a = signal.iirpeak(params.tremor_hz, params.tremor_quality, fs=self.sample_rate_hz)
            sos = signal.tf2sos(b, a)
            impulse = np.zeros(int(50 * self.sample_rate_hz / params.tremor_hz))
            impulse[0] = 1.0
            h = signal.sosfilt(sos, impulse)
            sos[0, :3] *= params.tremor_modulation / math.sqrt(float(np.sum(h * h)))
            sos_list.append(sos)
        self._with_tremor = len(sos_list) == 2
        # Motor noise and tremor, summed: (1 + this) multiplies the activation.
        self._fluctuation = ParallelSosFilters(sos_list, 2, groups=[list(range(len(sos_list)))])
        self._decay_tables = {
            (rise_f, rise_e): np.column_stack(
                (self._decay(rise_f, self._TABLE_N), self._decay(rise_e, self._TABLE_N))
            )
            for rise_f in (False, True)
            for rise_e in (False, True)
        }
        self._decay_lists = {key: table.tolist() for key, table in self._decay_tables.items()}
        self._pair = np.empty(2)  # scratch for `_run`
        self.reset(rng)

    def _decay(self, rising: bool, n: int) -> np.ndarray:
        """exp(-k dt / tau) for k = 1..n, tau = tau_act if rising else tau_deact."""
        tau = self.params.tau_act_s if rising else self.params.tau_deact_s
        if tau <= 0.0:
            return np.zeros(n)
        return np.exp(-np.arange(1, n + 1) * (self._dt_s / tau))

    def reset(self, rng: np.random.Generator) -> None:
        """Rest state (co-contraction) and fresh noise state from ``rng``."""
        p = self.params
        self._rng = rng
        # Motor noise starts in its stationary distribution; tremor starts at rest.
        z0 = p.force_cv * rng.standard_normal(2)
        self._fluctuation.reset()
        self._fluctuation.set_zi(0, np.stack((self._noise_alpha * z0, np.zeros(2)))[None])
        self._normals = NormalStream(rng)  # the per-sample noise from here on
        rest = (p.co_contraction, p.co_contraction)
        self._k = 0
        self._pending: deque[tuple[int, tuple[float, float]]] = deque()
        self._last_scheduled = rest
        self._delayed = rest  # drive in effect after the delay
        self._act = rest  # noise-free activation after the dynamics, as floats
        self._last_output = np.array(rest)

    @property
    def activation(self) -> tuple[float, float]:
        """(flexor, extensor) activation last sent to the sEMG, fluctuations included."""
        return float(self._last_output[0]), float(self._last_output[1])

    def _drive(self, command: float) -> tuple[float, float]:
        p = self.params
        c = min(max(command, -1.0), 1.0)
        return (p.co_contraction + p.full_scale_activation * max(c, 0.0),
                p.co_contraction + p.full_scale_activation * max(-c, 0.0))

    def run_constant(self, command: float, n: int) -> np.ndarray:
        """Activations (n, 2), flexor/extensor, for a command held over ``n`` samples."""
        if not math.isfinite(command):
            raise ValueError(f"command must be finite, got {command}")
        return self._run([(0, self._drive(float(command)))], int(n))

    def run(self, command: np.ndarray) -> np.ndarray:
        """Activations (n, 2), flexor/extensor, for a command per sample (n,)."""
        c = np.asarray(command, dtype=np.float64)
        if c.ndim != 1 or not np.all(np.isfinite(c)):
            raise ValueError(f"command must be a finite 1-D array, got shape {c.shape}")
        n = c.shape[0]
        if n == 0:
            return np.zeros((0, 2))
        starts = np.concatenate(([0], np.flatnonzero(np.diff(c) != 0.0) + 1))
        return self._run([(int(i), self._drive(float(c[i]))) for i in starts], n)

    def _run(self, pieces: list[tuple[int, tuple[float, float]]], n: int) -> np.ndarray:
        """``pieces``: (first sample in block, drive) of each constant part of the input."""
        k0 = self._k
        for start, drive in pieces:
            if drive != self._last_scheduled:
                self._pending.append((k0 + start + self._emd_n, drive))
                self._last_scheduled = drive
        # The delayed input, as constant parts within this block.
        parts: list[tuple[int, int, tuple[float, float]]] = []
        current, begin = self._delayed, 0
        pending = self._pending
        while pending and pending[0][0] < k0 + n:
            at, drive = pending.popleft()
            if at - k0 > begin:
                parts.append((begin, at - k0, current))
                begin = at - k0
            current = drive
        parts.append((begin, n, current))
        self._delayed = current
        self._k = k0 + n
        a0, a1 = self._act
        if len(parts) == 1 and n <= self._TABLE_N:
            u0, u1 = current
            key = (u0 > a0, u1 > a1)
            d0, d1 = a0 - u0, a1 - u1
            # table * (d0, d1) + (u0, u1), with the pairs in reused arrays.
            pair = self._pair
            pair[0], pair[1] = d0, d1
            out = self._decay_tables[key][:n] * pair
            pair[0], pair[1] = u0, u1
            out += pair
            t0, t1 = self._decay_lists[key][n - 1]
            a0, a1 = u0 + d0 * t0, u1 + d1 * t1
        else:
            out = np.empty((n, 2))
            for begin, end, drive in parts:
                length = end - begin
                rise = (drive[0] > a0, drive[1] > a1)
                if length <= self._TABLE_N:
                    table = self._decay_tables[rise][:length]
                else:
                    table = np.column_stack((self._decay(rise[0], length),
                                             self._decay(rise[1], length)))
                out[begin:end] = table * (a0 - drive[0], a1 - drive[1]) + drive
                a0, a1 = float(out[end - 1, 0]), float(out[end - 1, 1])
        self._act = (a0, a1)
        if self._with_tremor:
            z = self._normals.take(n, 4)
            gain = self._fluctuation.run(z[:, 0:2], z[:, 2:4])
        else:
            gain = self._fluctuation.run(self._normals.take(n, 2))
        gain += 1.0
        gain *= out
        np.minimum(np.maximum(gain, 0.0, out=gain), 1.0, out=gain)
        self._last_output = gain[-1].copy()
        return gain


@dataclass(frozen=True)
class CalibrationRecording:
    """Activations of the calibration cycles and the instruction shown at each sample."""

    activations: np.ndarray  # (n, 2), flexor/extensor
    phase: np.ndarray  # (n,) CalibrationPhase values
    sample_rate_hz: float


def calibration_activations(
    params: OperatorParams, rng: np.random.Generator, sample_rate_hz: float = 1000.0
) -> CalibrationRecording:
    """Two open/close cycles (Phase 1, Sec. V-A of the AR10 paper) as activations.

    Each cycle: rest, close (full-scale effort), rest, open, each phase
    calibration_rest_s / calibration_hold_s long, and a final rest so the person ends
    relaxed (18 s with the defaults). The person follows each on-screen
    instruction after ``visual_cue_latency_s``; the command then goes through a fresh
    `NeuromotorChain` (noise, tremor, EMD, activation dynamics) seeded from ``rng``.
    """
    fs = float(sample_rate_hz)
    n_rest = int(round(params.calibration_rest_s * fs))
    n_hold = int(round(params.calibration_hold_s * fs))
    phases: list[np.ndarray] = []
    commands: list[np.ndarray] = []
    for _ in range(params.calibration_cycles):
        for phase, command, n in (
            (CalibrationPhase.REST, 0.0, n_rest),
            (CalibrationPhase.CLOSE, 1.0, n_hold),
            (CalibrationPhase.REST, 0.0, n_rest),
            (CalibrationPhase.OPEN, -1.0, n_hold),
        ):
            phases.append(np.full(n, int(phase), dtype=np.int8))
            commands.append(np.full(n, command))
    # End relaxed, so that the RMS window holds rest when the task starts.
    phases.append(np.full(n_rest, int(CalibrationPhase.REST), dtype=np.int8))
    commands.append(np.zeros(n_rest))
    phase_arr = np.concatenate(phases)
    instructed = np.concatenate(commands)
    lag = int(round(params.visual_cue_latency_s * fs))
    performed = np.concatenate((np.zeros(lag), instructed))[: instructed.size]
    chain = NeuromotorChain(params, rng, fs)
    activations = chain.run(performed)
    activations.setflags(write=False)
    phase_arr.setflags(write=False)
    return CalibrationRecording(activations=activations, phase=phase_arr, sample_rate_hz=fs)


class Operator:
    """The decision-making person of the module docstring, stepped once per control period.

    Args:
        params: the person.
        rng: source of all its randomness (motor noise, tremor).
        control_dt_s: control period (0.02 s: the 50 Hz loop of Sec. V-A).
        sample_rate_hz: rate of the activations it returns (1 kHz sEMG).
        screen_cue_available: whether the GUI shows the "close/open a bit" cue (Sec. V-A).

    Delays are quantised to whole control periods (error <= control_dt_s / 2).
    """

    def __init__(self, params: OperatorParams, rng: np.random.Generator,
                 control_dt_s: float = 0.02, sample_rate_hz: float = 1000.0, *,
                 screen_cue_available: bool = True) -> None:
        if control_dt_s <= 0:
            raise ValueError(f"control_dt_s must be > 0, got {control_dt_s}")
        n = control_dt_s * sample_rate_hz
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise ValueError(
                f"control_dt_s x sample_rate_hz must be a whole number of samples, got {n}"
            )
        self.params = params
        self.control_dt_s = float(control_dt_s)
        self.sample_rate_hz = float(sample_rate_hz)
        self.samples_per_step = int(round(n))
        self.screen_cue_available = bool(screen_cue_available)
        frames = lambda s: int(round(s / self.control_dt_s))  # noqa: E731
        self._d_visual = frames(params.visual_feedback_delay_s)
        self._d_cue = frames(params.visual_cue_latency_s)
        self._d_vib = frames(params.vibrotactile_latency_s)
        self._history_n = max(self._d_visual, self._d_cue, self._d_vib) + 1
        self._dead_zone_n = params.dead_zone_n
        self._refractory_frames = params.refractory_s / self.control_dt_s - 1e-9
        self._memory_frames = params.alert_memory_s / self.control_dt_s
        self.chain = NeuromotorChain(params, rng, sample_rate_hz)
        self.reset(rng)

    def reset(self, rng: np.random.Generator) -> None:
        """Forget what was seen and planned; restart the neuromotor chain from rest."""
        self.chain.reset(rng)
        h = self._history_n
        self._ref = [0.0] * h
        self._force = [0.0] * h
        self._vib = [0.0] * h
        self._cue = [0] * h
        self._frame = 0
        self._plan_command = 0.0
        self._plan_frame: int | None = None
        self._last_felt_frame: int | None = None
        self._last_perceived_error_n = 0.0
        self._last_alert = False

    @property
    def command(self) -> float:
        """Closure command of the current plan, in [-1, 1] (> 0 closes)."""
        return self._plan_command

    @property
    def perceived_error_n(self) -> float:
        """F_ref - |f_T| as last seen through the visual delay [N]."""
        return self._last_perceived_error_n

    @property
    def alerted(self) -> bool:
        """Whether vibration or cue said "out of band" at the last decision."""
        return self._last_alert

    def decide(self, force_ref_n: float, thumb_force_n: float,
               vibration_amplitude: float = 0.0, cue: Cue | int = Cue.NONE) -> float:
        """Record this frame's stimuli and return the (possibly new) plan command.

        Out of band ("alerted") means: the cue, seen after its latency, is lit; or the
        vibration is felt now (after its latency); or, when there is no on-screen cue
        to say the force is back in the band, a vibration was felt within alert_memory_s
        (the motor is silent in the low phase of its 1 s PWM period). An alerted person
        whose visual error is inside the dead zone makes a small correction in the
        direction of the cue, or without a cue in the direction of the seen error.
        """
        p = self.params
        h = self._history_n
        frame = self._frame
        slot = frame % h
        self._ref[slot] = float(force_ref_n)
        self._force[slot] = abs(float(thumb_force_n))
        self._vib[slot] = float(vibration_amplitude)
        self._cue[slot] = int(cue)
        i_vis = max(frame - self._d_visual, 0) % h
        error = self._ref[i_vis] - self._force[i_vis]
        # Before the trial there was no cue and no vibration; the plot is taken as steady.
        vib = self._vib[(frame - self._d_vib) % h] if frame >= self._d_vib else 0.0
        felt_now = vib > 0.0 and vib >= p.vibration_detect_fraction
        if felt_now:
            self._last_felt_frame = frame
        seen_cue = self._cue[(frame - self._d_cue) % h] if frame >= self._d_cue else 0
        alert = felt_now or seen_cue != 0
        if not alert and not self.screen_cue_available and self._last_felt_frame is not None:
            alert = frame - self._last_felt_frame < self._memory_frames
        if self._plan_frame is None or frame - self._plan_frame >= self._refractory_frames:
            if abs(error) > self._dead_zone_n:
                size = min(max(p.command_gain_per_n * abs(error), p.small_correction_command), 1.0)
                desired = math.copysign(size, error)
            elif alert:
                if seen_cue != 0:
                    direction = float(seen_cue)
                else:
                    direction = 0.0 if error == 0.0 else math.copysign(1.0, error)
                desired = direction * p.small_correction_command
            else:
                desired = 0.0
            if desired != self._plan_command:
                self._plan_command = desired
                self._plan_frame = frame
        self._last_perceived_error_n = float(error)
        self._last_alert = bool(alert)
        self._frame = frame + 1
        return self._plan_command

    def step(self, force_ref_n: float, thumb_force_n: float,
             vibration_amplitude: float = 0.0, cue: Cue | int = Cue.NONE) -> np.ndarray:
        """One control period: perceive, decide, and return activations (n, 2) at 1 kHz."""
        command = self.decide(force_ref_n, thumb_force_n, vibration_amplitude, cue)
        return self.chain.run_constant(command, self.samples_per_step)

    def calibration_activations(self, rng: np.random.Generator) -> CalibrationRecording:
        """This person's calibration cycles (see `calibration_activations`)."""
        return calibration_activations(self.params, rng, self.sample_rate_hz)
