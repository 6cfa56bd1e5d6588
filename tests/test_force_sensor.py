"""The OptoForce sensor model: DAQ filter equals scipy's, quantization, sampling count."""

import numpy as np
import pytest
from scipy.signal import lfilter

from hapticsim.sensing.force_sensor import ForceSensorArray, ForceSensorParams


def test_closed_form_filter_matches_scipy_lfilter():
    params = ForceSensorParams(filter_hz=50.0, noise_sd_n=0.0, bias_sd_n=0.0, count_n=1e-12)
    sensor = ForceSensorArray(params, 3, physics_dt_s=0.002, rng=np.random.default_rng(0))
    rng = np.random.default_rng(1)
    physics = rng.normal(1.0, 0.2, size=(200, 3, 3))
    outputs = [sensor.sample(physics[k:k + 10]) for k in range(0, 200, 10)]
    # Reference: 1 kHz samples, each physics value held for two samples, filtered by lfilter.
    held = np.repeat(physics, 2, axis=0).reshape(400, 9)
    alpha = 1 - np.exp(-2 * np.pi * 50.0 / 1000.0)
    expected, _ = lfilter([alpha], [1, alpha - 1], held, axis=0, zi=np.full((1, 9), (1 - alpha) * held[0]))
    np.testing.assert_allclose(outputs[-1].ravel(), expected[-1], atol=1e-9)
    np.testing.assert_allclose(outputs[4].ravel(), expected[99], atol=1e-9)


def test_readings_are_quantized_to_counts_and_saturate():
    params = ForceSensorParams(filter_hz=None, noise_sd_n=0.0, bias_sd_n=0.0)
    sensor = ForceSensorArray(params, 1, 0.002, np.random.default_rng(0))
    reading = sensor.sample(np.full((10, 1, 3), 1.00123))
    counts = reading / params.count_n
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert abs(reading[0, 0] - 1.00123) <= params.count_n / 2
    assert sensor.sample(np.full((10, 1, 3), 100.0))[0, 0] == pytest.approx(params.range_n)


def test_noise_and_bias_magnitudes():
    params = ForceSensorParams(filter_hz=None, noise_sd_n=0.01, bias_sd_n=0.0, count_n=1e-9)
    sensor = ForceSensorArray(params, 1, 0.001, np.random.default_rng(0))
    samples = np.array([sensor.sample(np.zeros((1, 1, 3)))[0] for _ in range(4000)])
    assert samples.std() == pytest.approx(0.01, rel=0.05)
    biased = ForceSensorArray(ForceSensorParams(bias_sd_n=0.005, noise_sd_n=0.0, filter_hz=None,
                                                count_n=1e-9), 200, 0.001, np.random.default_rng(2))
    assert biased.bias_n.std() == pytest.approx(0.005, rel=0.1)


def test_invalid_daq_settings_list_the_valid_ones():
    with pytest.raises(ValueError, match="valid"):
        ForceSensorParams(rate_hz=777.0)
    with pytest.raises(ValueError, match="valid"):
        ForceSensorParams(filter_hz=42.0)


def test_sample_clock_does_not_drift_and_noise_matches_one_draw():
    """60 s of 20 ms calls at 2 ms physics take exactly 60 000 DAQ samples (a clock summed in
    floats slipped one after about 42 s), and the noise is the generator's stream in order."""
    params = ForceSensorParams(filter_hz=None, bias_sd_n=0.0, count_n=1e-12, noise_sd_n=0.01)
    sensor = ForceSensorArray(params, 3, 0.002, np.random.default_rng(5))
    for _ in range(3000):
        reading = sensor.sample(np.zeros((10, 3, 3)))
    stream = np.random.default_rng(5)
    stream.normal(0.0, 0.0, size=(3, 3))  # the bias draw at reset
    noise = 0.01 * stream.standard_normal((60_000, 3, 3))
    np.testing.assert_allclose(reading, noise[-1], atol=1e-11)  # the last sample's noise


@pytest.mark.parametrize("physics_dt_s, steps", [(0.001, 20), (0.002, 10), (0.004, 5)])
def test_whole_multiple_and_general_paths_agree(physics_dt_s, steps):
    """The broadcast hold (physics dt a whole number of DAQ periods) equals the general
    sample-time path, here forced by clearing `samples_per_step`."""
    params = ForceSensorParams(noise_sd_n=0.003)
    fast = ForceSensorArray(params, 3, physics_dt_s, np.random.default_rng(2))
    general = ForceSensorArray(params, 3, physics_dt_s, np.random.default_rng(2))
    assert fast.samples_per_step == round(physics_dt_s * 1000)
    general.samples_per_step = 0
    rng = np.random.default_rng(3)
    for _ in range(200):
        forces = rng.normal(1.0, 0.3, size=(steps, 3, 3))
        np.testing.assert_array_equal(fast.sample(forces), general.sample(forces))
