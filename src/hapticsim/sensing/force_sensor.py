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
    """Several identical 3-axis sensors sampled together (one row per fingertip).

    When the physics timestep is a whole number r of DAQ sample periods (2 ms physics at
    1 kHz: r = 2; 4 ms: r = 4), every physics step holds exactly r samples, the first at
    the step's start, so `sample` holds each force for r samples by broadcasting;
    otherwise it places the sample times on the clock. The clock counts physics steps
    (no drift); both ways give the same samples. The white noise is drawn from ``rng``
    in blocks of several calls (the same numbers, in the same order, as drawing per call).
    """

    #: Noise values drawn at a time (about 45 control periods of 20 samples x 9 axes).
    _NOISE_BLOCK = 8192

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
        ratio = physics_dt_s * params.rate_hz
        #: DAQ samples per physics step when that is a whole number (the fast path), else 0.
        self.samples_per_step = int(round(ratio)) if abs(ratio - round(ratio)) < 1e-9 and ratio >= 0.5 else 0
        self._shape = (n_sensors, 3)
        self._n_axes = 3 * n_sensors
        self._count_n = params.count_n
        self._range_n = params.range_n
        self._noise_sd_n = params.noise_sd_n
        self.reset(rng)

    def reset(self, rng: np.random.Generator) -> None:
        """New bias draw, filter state cleared, sample clock at zero."""
        self.rng = rng
        self.bias_n = rng.normal(0.0, self.params.bias_sd_n, size=(self.n_sensors, 3))
        self._state = None  # filter state, flat (n_sensors * 3,)
        self._weights: dict[int, np.ndarray] = {}
        self._decay_n: dict[int, float] = {}
        self._clock_s = 0.0
        self._steps = 0  # physics steps fed since reset (the clock)
        self._noise = np.empty(0)  # drawn, scaled noise not used yet
        self._noise_at = 0
        self.last_n = np.zeros((self.n_sensors, 3))

    def _filter_weights(self, n: int) -> tuple[np.ndarray, float]:
        """alpha (1 - alpha)^(n-1-j) for j < n and (1 - alpha)^n, cached per block length."""
        weights = self._weights.get(n)
        if weights is None:
            decay = 1.0 - self._alpha
            weights = self._alpha * decay ** np.arange(n - 1, -1, -1)
            self._weights[n] = weights
            self._decay_n[n] = decay**n
        return weights, self._decay_n[n]

    def _state_after(self, samples: np.ndarray) -> np.ndarray:
        """First-order low-pass over `samples` (n, n_axes) in closed form, flat state out."""
        weights, decay_n = self._filter_weights(samples.shape[0])
        # One vector-matrix product over the n samples of all sensor axes.
        return decay_n * self._state + np.dot(weights, samples)

    def _next_noise(self, size: int) -> np.ndarray:
        """The next `size` values of white noise, sd * N(0, 1), drawn in blocks."""
        at = self._noise_at
        if at + size > self._noise.size:
            fresh = self.rng.standard_normal(max(self._NOISE_BLOCK, size))
            fresh *= self._noise_sd_n  # normal(0, sd) is sd * standard normal
            self._noise = np.concatenate((self._noise[at:], fresh))
            at = 0
        self._noise_at = at + size
        return self._noise[at:at + size]

    def sample(self, physics_forces_n: np.ndarray) -> np.ndarray:
        """Feed the true forces of consecutive physics steps, shape (k, n_sensors, 3).

        Returns the latest DAQ reading (n_sensors, 3) [N]. DAQ samples fall at multiples
        of 1/rate_hz; each takes the physics force of the step it lands in.
        """
        k = physics_forces_n.shape[0]
        r = self.samples_per_step
        # The clock counts physics steps, so it does not drift (a clock summed in floats
        # slipped one sample after about 42 s of 2 ms steps).
        steps = self._steps
        self._steps = steps + k
        self._clock_s = self._steps * self.physics_dt_s
        if k == 0:
            return self.last_n
        n_axes = self._n_axes
        if r:
            # Step j of this call spans samples r j .. r j + r - 1, so each force is held
            # for r samples: noise of the k r samples as (k, r, axes), plus the force.
            noisy = self._next_noise(k * r * n_axes).reshape(k, r, n_axes)
            noisy = noisy + (physics_forces_n + self.bias_n).reshape(k, 1, n_axes)
            return self._filter_and_quantize(noisy.reshape(k * r, n_axes))
        start, stop = steps * self.physics_dt_s, self._clock_s
        first = np.ceil(start / self.sample_dt_s - 1e-9)
        times = np.arange(first, stop / self.sample_dt_s - 1e-9) * self.sample_dt_s
        if times.size == 0:
            return self.last_n
        step_index = np.minimum(np.floor((times - start) / self.physics_dt_s + 1e-6).astype(int), k - 1)
        held = (physics_forces_n[step_index] + self.bias_n).reshape(-1, n_axes)
        noisy = self._next_noise(held.size).reshape(held.shape) + held
        return self._filter_and_quantize(noisy)

    def _filter_and_quantize(self, noisy: np.ndarray) -> np.ndarray:
        """DAQ low-pass over the noisy samples (n, n_axes), then counts and range."""
        if self._state is None:
            self._state = noisy[0]
        state = self._state_after(noisy)
        self._state = state
        # Quantize to counts (rint is np.round with 0 decimals), then saturate at the range.
        counts = state / self._count_n
        np.rint(counts, out=counts)
        counts *= self._count_n
        # Saturation at +-range, in place; np.minimum/np.maximum give np.clip's result
        # with public API and without np.clip's Python-level argument handling.
        np.minimum(counts, self._range_n, out=counts)
        np.maximum(counts, -self._range_n, out=counts)
        self.last_n = counts.reshape(self._shape)
        return self.last_n
