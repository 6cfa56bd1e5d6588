"""Synthetic two-channel surface EMG from flexor and extensor activations.

Each muscle's signal is zero-mean Gaussian noise shaped to the sEMG band and scaled by the
muscle's activation, the usual synthetic-sEMG model (Furui et al. 2017 PLOS ONE e0180112;
BioSPPy ``synth_gaussian``): its standard deviation, and so its variance, depends on the
drive. The two electrodes see each muscle with some crosstalk and add what a real armband
adds: an amplifier noise floor, 50 Hz power-line interference, and a slow electrode offset
and drift. These are what the notch and the high-pass of Sec. II-B of the AR10 paper are
there to remove.

Channel 0 is the flexor electrode, channel 1 the extensor electrode. Output is in volts.
Figures are from /work/shared/FACTS-person-and-devices.md (Sec. 3); "ASSUMPTION" marks
values without a source.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from hapticsim.human._dsp import NormalStream, ParallelSosFilters, ar1_sos

N_CHANNELS = 2


@dataclass(frozen=True)
class EmgParams:
    """Parameters of the synthetic sEMG armband.

    Attributes:
        sample_rate_hz: sampling rate; the OYMotion armband of the AR10 paper samples at
            1 kHz (Sec. II-A).
        mvc_rms_v: RMS of one muscle's signal at full activation. Skin sEMG spans a few
            µV to 2-3 mV (Konrad 2005, ABC of EMG); 2 mV is the FACTS default.
        band_low_hz, band_high_hz: band of the shaping Butterworth band-pass. sEMG power
            lies in 10-500 Hz, mostly 20-200 Hz (FACTS Sec. 3); 20-450 Hz is the FACTS default.
        band_order: order of the Butterworth prototype (the band-pass has twice this).
        crosstalk: fraction of the other muscle's signal each electrode picks up;
            typically <= 10-15 % (Konrad 2005; Lowery 2003). 10 % default.
        noise_floor_rms_v: white amplifier/electrode noise per channel, 1-5 µV RMS
            (ASSUMPTION: FACTS gives "few µV", no number); 3 µV.
        powerline_hz: mains frequency (50 Hz where the AR10 study ran, Sec. II-B notch).
        powerline_amplitude_v: amplitude of the mains sinusoid per channel. ASSUMPTION:
            FACTS has no amplitude (Mewett et al. 2004 only call it the largest extraneous
            noise); 50 µV, i.e. well above the resting signal.
        offset_sd_v: SD of the constant electrode offset drawn per channel at reset
            (ASSUMPTION, 0.5 mV).
        drift_sd_v: stationary SD of the slow drift, an Ornstein-Uhlenbeck process
            (ASSUMPTION, 0.2 mV).
        drift_time_constant_s: correlation time of the drift (ASSUMPTION, 2 s).
    """

    sample_rate_hz: float = 1000.0
    mvc_rms_v: float = 2.0e-3
    band_low_hz: float = 20.0
    band_high_hz: float = 450.0
    band_order: int = 4
    crosstalk: float = 0.10
    noise_floor_rms_v: float = 3.0e-6
    powerline_hz: float = 50.0
    powerline_amplitude_v: float = 50.0e-6
    offset_sd_v: float = 0.5e-3
    drift_sd_v: float = 0.2e-3
    drift_time_constant_s: float = 2.0

    def __post_init__(self) -> None:
        nyquist = self.sample_rate_hz / 2.0
        if self.sample_rate_hz <= 0:
            raise ValueError(f"sample_rate_hz must be > 0, got {self.sample_rate_hz}")
        if not 0 < self.band_low_hz < self.band_high_hz < nyquist:
            raise ValueError(
                "need 0 < band_low_hz < band_high_hz < sample_rate_hz/2, got "
                f"{self.band_low_hz}, {self.band_high_hz}, Nyquist {nyquist}"
            )
        if self.band_order < 1:
            raise ValueError(f"band_order must be >= 1, got {self.band_order}")
        if not 0.0 <= self.crosstalk < 1.0:
            raise ValueError(f"crosstalk must be in [0, 1), got {self.crosstalk}")
        if not 0 < self.powerline_hz < nyquist:
            raise ValueError(f"powerline_hz must be in (0, {nyquist}), got {self.powerline_hz}")
        if self.drift_time_constant_s <= 0:
            raise ValueError(
                f"drift_time_constant_s must be > 0, got {self.drift_time_constant_s}"
            )
        for name in (
            "mvc_rms_v",
            "noise_floor_rms_v",
            "powerline_amplitude_v",
            "offset_sd_v",
            "drift_sd_v",
        ):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")


def _check_activation(a: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D (n,), got shape {arr.shape}")
    if arr.size and not (0.0 <= arr.min() and arr.max() <= 1.0):  # False for NaN too
        raise ValueError(
            f"{name} must be finite and lie in [0, 1] (fraction of MVC), "
            f"got [{arr.min()}, {arr.max()}]"
        )
    return arr


class SyntheticEmg:
    """Streaming generator of two-channel sEMG [V] from two activations in [0, 1].

    ``generate`` may be called with blocks of any length; because all random numbers are
    taken as one (n, 6) array per call in row order (from a `NormalStream`, which draws
    them ahead in blocks) and every filter keeps its state, generating 1000 samples at
    once or in fifty blocks of 20 gives the same signal (to rounding; the same block
    sizes give the same bits).
    """

    def __init__(self, params: EmgParams, rng: np.random.Generator) -> None:
        self.params = params
        fs = params.sample_rate_hz
        sos = signal.butter(
            params.band_order,
            [params.band_low_hz, params.band_high_hz],
            btype="bandpass",
            fs=fs,
            output="sos",
        )
        # Scale so the shaped noise has unit variance: var = sum of the squared impulse response.
        impulse = np.zeros(int(20 * fs / params.band_low_hz) + 1024)
        impulse[0] = 1.0
        h = signal.sosfilt(sos, impulse)
        self._unit_gain = 1.0 / np.sqrt(np.sum(h * h))
        c = params.crosstalk
        # Rows: sources (flexor, extensor); columns: electrodes. Includes the MVC scale.
        self._mixing = params.mvc_rms_v * self._unit_gain * np.array([[1.0, c], [c, 1.0]])
        self._pli_omega = 2.0 * np.pi * params.powerline_hz / fs  # rad per sample
        period = fs / params.powerline_hz
        self._pli_period_n = int(round(period)) if abs(period - round(period)) < 1e-9 else 0
        self._drift_alpha = float(np.exp(-1.0 / (fs * params.drift_time_constant_s)))
        # One linear system for the noise: group 0 is the band-limited carrier; group 1
        # the Ornstein-Uhlenbeck drift plus the white noise floor.
        self._filters = ParallelSosFilters(
            [
                sos,
                ar1_sos(self._drift_alpha, params.drift_sd_v * np.sqrt(1.0 - self._drift_alpha**2)),
                ar1_sos(0.0, params.noise_floor_rms_v),
            ],
            N_CHANNELS,
            groups=[[0], [1, 2]],
        )
        self.reset(rng)

    def reset(self, rng: np.random.Generator) -> None:
        """Restart the stream with a new generator: new offsets, mains phase, drift state."""
        p = self.params
        self._rng = rng
        self._filters.reset()
        self._normals = None  # drawn ahead once the offsets etc. below are drawn
        self._k = 0
        self._offset_v = rng.normal(0.0, p.offset_sd_v, size=N_CHANNELS)
        self._pli_phase = rng.uniform(0.0, 2.0 * np.pi, size=N_CHANNELS)
        self._pli_cache: dict[tuple[int, int], np.ndarray] = {}
        drift0 = rng.normal(0.0, p.drift_sd_v, size=N_CHANNELS)
        # Start the Ornstein-Uhlenbeck drift in its stationary distribution.
        self._filters.set_zi(1, np.stack((self._drift_alpha * drift0, np.zeros(N_CHANNELS)))[None])
        # The block noise (6 normals per sample) from here on, drawn ahead in blocks.
        self._normals = NormalStream(rng)

    def generate(self, act_flexor: np.ndarray, act_extensor: np.ndarray) -> np.ndarray:
        """Return the next ``n`` samples, shape (n, 2) [V], for activations of shape (n,)."""
        a_f = _check_activation(act_flexor, "act_flexor")
        a_e = _check_activation(act_extensor, "act_extensor")
        if a_f.shape != a_e.shape:
            raise ValueError(
                f"act_flexor and act_extensor differ in length: {a_f.shape} vs {a_e.shape}"
            )
        if a_f.shape[0] == 0:
            return np.zeros((0, N_CHANNELS))
        return self.generate_block(np.column_stack((a_f, a_e)))

    def _powerline_and_offset(self, n: int) -> np.ndarray:
        """Mains interference plus electrode offset for samples _k .. _k + n - 1 [V].

        When the mains period is a whole number of samples (20 at 50 Hz, 1 kHz) a block
        depends only on its length and on _k modulo the period, and is cached.
        """
        key = (n, self._k % self._pli_period_n) if self._pli_period_n else None
        if key is not None:
            cached = self._pli_cache.get(key)
            if cached is not None:
                return cached
        t = self._k + np.arange(n)
        if self._pli_period_n:
            t = t % self._pli_period_n
        block = self.params.powerline_amplitude_v * np.sin(
            self._pli_omega * t[:, None] + self._pli_phase
        ) + self._offset_v
        if key is not None and len(self._pli_cache) < 64:
            block.setflags(write=False)
            self._pli_cache[key] = block
        return block

    def generate_block(self, activations: np.ndarray) -> np.ndarray:
        """`generate` for activations already stacked as (n, 2) flexor/extensor in [0, 1].

        Not checked (the fast path of `SimulatedPerson`); use `generate` for outside input.
        """
        n = activations.shape[0]
        p = self.params
        z = self._normals.take(n, 6)
        noise = self._filters.run(z[:, 0:2], z[:, 4:6], z[:, 2:4])
        out = (noise[:n] * activations).dot(self._mixing)
        out += noise[n:]
        out += self._powerline_and_offset(n)
        self._k += n
        return out
