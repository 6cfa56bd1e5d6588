"""A model of an OptoForce OMD-20-SE-40N fingertip sensor read through its DAQ.

Figures (shared FACTS-person-and-devices.md, section 5): 40 N nominal range, one unit
maps 40 N to 16037 counts (about 2.5 mN per count); the DAQ samples at 1000/333/100/
30/10 Hz with a low-pass of none/500/150/50/15/5/1.5 Hz. Noise and post-tare bias are
not published (NF): the defaults below are ASSUMPTIONS of about one count of noise and
two counts of residual bias after zeroing, stated so they can be varied.

The physics runs at its own timestep; each physics force is held (zero-order hold)
across the DAQ samples it spans, then noise, the DAQ's first-order low-pass and
quantization are applied per sample at the DAQ rate. The frame reports the latest sample.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

#: Low-pass cut-offs the OptoForce DAQ offers [Hz]; None is "no filter".
DAQ_FILTER_HZ = (None, 500.0, 150.0, 50.0, 15.0, 5.0, 1.5)
#: Sampling rates the OptoForce DAQ offers [Hz].
DAQ_RATE_HZ = (1000.0, 333.0, 100.0, 30.0, 10.0)


@dataclass(frozen=True)
class ForceSensorParams:
    """OptoForce-like 3-axis fingertip sensor.

    Attributes:
        rate_hz: DAQ sampling rate; one of DAQ_RATE_HZ.
        filter_hz: DAQ first-order low-pass cut-off; one of DAQ_FILTER_HZ.
        range_n: nominal range per axis; readings saturate there.
        count_n: force per count (40 N / 16037 counts).
        noise_sd_n: white noise per axis per sample (ASSUMPTION: ~1 count).
        bias_sd_n: residual bias per axis after zeroing, drawn at reset (ASSUMPTION: ~2 counts).
    """

    rate_hz: float = 1000.0
    filter_hz: float | None = 50.0
    range_n: float = 40.0
    count_n: float = 40.0 / 16037.0
    noise_sd_n: float = 0.0025
    bias_sd_n: float = 0.005

    def __post_init__(self) -> None:
        if self.rate_hz not in DAQ_RATE_HZ:
            raise ValueError(f"rate_hz {self.rate_hz} is not a DAQ rate; valid: {DAQ_RATE_HZ}")
        if self.filter_hz not in DAQ_FILTER_HZ:
            raise ValueError(f"filter_hz {self.filter_hz} is not a DAQ filter; valid: {DAQ_FILTER_HZ}")
        for name in ("range_n", "count_n"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0")
        for name in ("noise_sd_n", "bias_sd_n"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0")

    @classmethod
    def ideal(cls) -> "ForceSensorParams":
        """No noise, bias, filter or quantization: the physics force itself."""
        return cls(filter_hz=None, noise_sd_n=0.0, bias_sd_n=0.0, count_n=1e-12)

    def to_dict(self) -> dict:
        return asdict(self)


class ForceSensorArray:
    """Several identical 3-axis sensors sampled together (one row per fingertip)."""

    def __init__(self, params: ForceSensorParams, n_sensors: int, physics_dt_s: float,
                 rng: np.random.Generator) -> None:
        self.params = params
        self.n_sensors = n_sensors
        self.sample_dt_s = 1.0 / params.rate_hz
        self.physics_dt_s = physics_dt_s
        self.rng = rng
        if params.filter_hz is None:
            self._alpha = 1.0
        else:  # exact discretization of a first-order low-pass at the DAQ rate
            self._alpha = 1.0 - np.exp(-2.0 * np.pi * params.filter_hz * self.sample_dt_s)
        self.reset(rng)

    def reset(self, rng: np.random.Generator) -> None:
        """New bias draw, filter state cleared, sample clock at zero."""
        self.rng = rng
        self.bias_n = rng.normal(0.0, self.params.bias_sd_n, size=(self.n_sensors, 3))
        self._state = None
        self._weights: dict[int, np.ndarray] = {}
        self._decay_n: dict[int, float] = {}
        self._clock_s = 0.0
        self.last_n = np.zeros((self.n_sensors, 3))

    def _state_after(self, samples: np.ndarray) -> np.ndarray:
        """First-order low-pass run over `samples` in closed form (weights cached per length)."""
        n = samples.shape[0]
        weights = self._weights.get(n)
        if weights is None:
            decay = 1.0 - self._alpha
            weights = self._alpha * decay ** np.arange(n - 1, -1, -1)
            self._weights[n] = weights
            self._decay_n[n] = decay**n
        return self._decay_n[n] * self._state + np.tensordot(weights, samples, axes=1)

    def sample(self, physics_forces_n: np.ndarray) -> np.ndarray:
        """Feed the true forces of consecutive physics steps, shape (k, n_sensors, 3).

        Returns the latest DAQ reading (n_sensors, 3) [N]. DAQ samples fall at multiples
        of 1/rate_hz; each takes the physics force of the step it lands in.
        """
        k = physics_forces_n.shape[0]
        start, stop = self._clock_s, self._clock_s + k * self.physics_dt_s
        first = np.ceil(start / self.sample_dt_s - 1e-9)
        times = np.arange(first, stop / self.sample_dt_s - 1e-9) * self.sample_dt_s
        self._clock_s = stop
        if times.size == 0:
            return self.last_n
        step_index = np.minimum(np.floor((times - start) / self.physics_dt_s + 1e-6).astype(int), k - 1)
        held = physics_forces_n[step_index]
        noisy = held + self.bias_n + self.rng.normal(0.0, self.params.noise_sd_n, size=held.shape)
        if self._state is None:
            self._state = noisy[0]
        state = self._state_after(noisy)
        self._state = state
        counts = np.round(state / self.params.count_n) * self.params.count_n
        self.last_n = np.clip(counts, -self.params.range_n, self.params.range_n)
        return self.last_n
