"""Tests of the simulated person: sEMG, myocontrol (Eq. 2-4), cues (Eq. 11), operator."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy import signal

from hapticsim.human import (
    USER_PRESETS,
    CalibrationPhase,
    Cue,
    EmgParams,
    MyocontrolCalibration,
    MyocontrolParams,
    MyocontrolPipeline,
    Operator,
    OperatorParams,
    SimulatedPerson,
    SyntheticEmg,
    VibrationMotor,
    VibrotactileParams,
    calibrate,
    nmf,
    screen_cue,
    user_preset,
    vibration_intensity,
)
from hapticsim.human._dsp import ParallelSosFilters, RunningRms, StreamingSosFilter

FS = 1000.0


def _random_blocks(rng: np.random.Generator, total: int, sizes=(1, 7, 20, 20, 20, 200, 333)):
    edges = [0]
    while edges[-1] < total:
        edges.append(min(total, edges[-1] + int(rng.choice(sizes))))
    return list(zip(edges[:-1], edges[1:]))


@pytest.fixture(scope="module")
def calibrated_person() -> SimulatedPerson:
    person = SimulatedPerson(user_preset("typical"), np.random.default_rng(7))
    person.calibrate()
    return person


# -- streaming filters ---------------------------------------------------------------------


def test_streaming_sos_equals_offline_filtering():
    rng = np.random.default_rng(0)
    x = rng.standard_normal((5000, 2)) * 1e-3 + 2e-3  # with an offset, as electrodes have
    sos = MyocontrolParams().sos()
    for steady in (False, True):
        filt = StreamingSosFilter(sos, 2, steady_state_start=steady)
        zi = filt.initial_state(x[0])
        offline, _ = signal.sosfilt(sos, x, axis=0, zi=zi)
        streamed = np.concatenate([filt.process(x[a:b]) for a, b in _random_blocks(rng, len(x))])
        np.testing.assert_allclose(streamed, offline, rtol=0, atol=1e-10)


def test_parallel_bank_equals_separate_filters():
    rng = np.random.default_rng(1)
    sos_a = signal.butter(4, [20, 450], btype="bandpass", fs=FS, output="sos")
    sos_b = signal.butter(2, 5, fs=FS, output="sos")
    xa, xb = rng.standard_normal((3000, 2)), rng.standard_normal((3000, 2))
    bank = ParallelSosFilters([sos_a, sos_b], 2)
    summed = ParallelSosFilters([sos_a, sos_b], 2, groups=[[0, 1]])
    ya, yb, ys = [], [], []
    for a, b in _random_blocks(rng, 3000):
        n = b - a
        out = bank.run(xa[a:b], xb[a:b])
        ya.append(out[:n])
        yb.append(out[n:])
        ys.append(summed.run(xa[a:b], xb[a:b]))
    ref_a, ref_b = signal.sosfilt(sos_a, xa, axis=0), signal.sosfilt(sos_b, xb, axis=0)
    np.testing.assert_allclose(np.concatenate(ya), ref_a, atol=1e-10)
    np.testing.assert_allclose(np.concatenate(yb), ref_b, atol=1e-10)
    np.testing.assert_allclose(np.concatenate(ys), ref_a + ref_b, atol=1e-10)


def _direct_rms(x: np.ndarray, window: int) -> np.ndarray:
    padded = np.concatenate((np.zeros((window - 1, x.shape[1])), x), axis=0)
    return np.array([np.sqrt(np.mean(padded[i : i + window] ** 2, axis=0)) for i in range(len(x))])


def test_running_rms_equals_direct_computation():
    rng = np.random.default_rng(2)
    x = rng.standard_normal((4000, 2)) * np.linspace(0.1, 3.0, 4000)[:, None]
    rms = RunningRms(200, 2, resync_n=500)  # resync often to exercise it
    streamed = np.concatenate([rms.process(x[a:b]) for a, b in _random_blocks(rng, len(x))])
    np.testing.assert_allclose(streamed, _direct_rms(x, 200), rtol=1e-10, atol=1e-12)
    # The last-value fast path keeps the same state.
    fast = RunningRms(200, 2)
    lasts = [fast.run_last(x[i : i + 20]) for i in range(0, 4000, 20)]
    np.testing.assert_allclose(lasts, _direct_rms(x, 200)[19::20], rtol=1e-10)


def test_pipeline_streaming_equals_offline():
    rng = np.random.default_rng(3)
    emg = SyntheticEmg(EmgParams(), np.random.default_rng(4))
    act = np.clip(0.3 + 0.2 * np.sin(np.arange(6000) / 700.0), 0, 1)
    raw = emg.generate(act, act[::-1].copy())
    pipe = MyocontrolPipeline()
    streamed = np.concatenate([pipe.process(raw[a:b]) for a, b in _random_blocks(rng, len(raw))])
    zi = pipe.filter.initial_state(raw[0])
    filtered, _ = signal.sosfilt(pipe.params.sos(), raw, axis=0, zi=zi)
    np.testing.assert_allclose(streamed, _direct_rms(filtered, 200), rtol=1e-9, atol=1e-12)
    assert np.array_equal(pipe.latest, streamed[-1])


def _gain_db(sos: np.ndarray, freq_hz: float, steady: bool = True) -> float:
    t = np.arange(int(4 * FS)) / FS
    x = np.sin(2 * np.pi * freq_hz * t)[:, None].repeat(2, axis=1)
    y = StreamingSosFilter(sos, 2, steady_state_start=steady).process(x)
    tail = slice(int(2 * FS), None)  # after the transient
    return 20 * np.log10(np.std(y[tail, 0]) / np.std(x[tail, 0]))


def test_notch_and_highpass_responses():
    params = MyocontrolParams()
    sos = params.sos()
    assert _gain_db(sos, 50.0) < -30.0  # notch removes the mains
    assert _gain_db(sos, 5.0) < -40.0  # high-pass: 4th-order Butterworth at 20 Hz
    assert abs(_gain_db(sos, 120.0)) < 1.0  # the EMG band passes
    assert -4.0 < _gain_db(sos, 20.0) < -2.0  # -3 dB at the cut-off (notch adds a little)


# -- synthetic sEMG ------------------------------------------------------------------------


def test_emg_amplitude_crosstalk_and_blocks():
    params = EmgParams(powerline_amplitude_v=0.0)
    n = 8000
    emg = SyntheticEmg(params, np.random.default_rng(5))
    raw = emg.generate(np.full(n, 0.5), np.zeros(n))
    filtered = MyocontrolPipeline().filter.process(raw)[1000:]
    flexor_rms, extensor_rms = np.sqrt(np.mean(filtered**2, axis=0))
    # 0.5 MVC of 2 mV RMS, minus the little power the 20 Hz high-pass takes from the band edge.
    assert 0.9e-3 < flexor_rms < 1.05e-3
    assert extensor_rms / flexor_rms == pytest.approx(params.crosstalk, abs=0.02)
    # Generated in blocks: same random numbers, same filters -> same signal to rounding.
    whole = SyntheticEmg(EmgParams(), np.random.default_rng(6))
    one = whole.generate(np.full(n, 0.2), np.full(n, 0.1))
    pieces = SyntheticEmg(EmgParams(), np.random.default_rng(6))
    blocks = [pieces.generate(np.full(b - a, 0.2), np.full(b - a, 0.1))
              for a, b in _random_blocks(np.random.default_rng(0), n)]
    np.testing.assert_allclose(np.concatenate(blocks), one, rtol=0, atol=1e-12)


def test_emg_spectrum_is_band_limited():
    emg = SyntheticEmg(EmgParams(powerline_amplitude_v=0.0, offset_sd_v=0.0, drift_sd_v=0.0),
                       np.random.default_rng(8))
    raw = emg.generate(np.full(20000, 0.5), np.full(20000, 0.5))
    f, pxx = signal.welch(raw[:, 0], fs=FS, nperseg=1024)
    in_band = pxx[(f >= 20) & (f <= 450)].sum()
    assert in_band / pxx.sum() > 0.95
    assert pxx[f < 5].mean() < 1e-3 * pxx[(f > 50) & (f < 200)].mean()


def test_emg_rejects_bad_activations():
    emg = SyntheticEmg(EmgParams(), np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        emg.generate(np.array([0.2, 1.2]), np.array([0.1, 0.1]))
    with pytest.raises(ValueError, match="differ in length"):
        emg.generate(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="crosstalk"):
        EmgParams(crosstalk=1.5)


# -- NMF and calibration (Eq. 2-4) ---------------------------------------------------------


def test_nmf_reconstruction_matches_sklearn():
    sklearn_nmf = pytest.importorskip("sklearn.decomposition").NMF
    rng = np.random.default_rng(9)
    x = rng.random((8, 3)) @ rng.random((3, 400)) + 0.05 * rng.random((8, 400))
    w, h = nmf(x, 3, rng=np.random.default_rng(0), max_iter=2000, tol=1e-10)
    ours = np.linalg.norm(x - w @ h)
    model = sklearn_nmf(n_components=3, init="nndsvda", solver="cd", max_iter=5000,
                        tol=1e-8, random_state=0)
    theirs = np.linalg.norm(x - model.fit_transform(x) @ model.components_)
    assert ours <= 1.03 * theirs
    assert np.all(w >= 0) and np.all(h >= 0)
    np.testing.assert_allclose(np.linalg.norm(w, axis=0), 1.0)


def _match_columns(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest cosine similarity between the columns of a and b, best permutation."""
    an, bn = a / np.linalg.norm(a, axis=0), b / np.linalg.norm(b, axis=0)
    cos = an.T @ bn
    return max(min(cos[0, 0], cos[1, 1]), min(cos[0, 1], cos[1, 0]))


def test_nmf_recovers_exact_factors_like_sklearn():
    sklearn_nmf = pytest.importorskip("sklearn.decomposition").NMF
    rng = np.random.default_rng(10)
    w_true = np.array([[1.0, 0.1], [0.8, 0.0], [0.3, 0.4], [0.0, 1.0], [0.1, 0.7], [0.5, 0.5]])
    h_true = rng.random((2, 300))
    h_true[0, :40] = 0.0  # pure columns make the factorization unique up to scale/order
    h_true[1, 40:80] = 0.0
    x = w_true @ h_true
    w, h = nmf(x, 2, rng=np.random.default_rng(1), max_iter=5000, tol=1e-14)
    assert np.linalg.norm(x - w @ h) / np.linalg.norm(x) < 1e-3
    assert _match_columns(w, w_true) > 0.999
    assert _match_columns(h.T, h_true.T) > 0.999
    model = sklearn_nmf(n_components=2, init="nndsvda", solver="cd", max_iter=5000,
                        tol=1e-14, random_state=0)
    w_sk = model.fit_transform(x)
    assert _match_columns(w, w_sk) > 0.999


def test_nmf_errors():
    with pytest.raises(ValueError, match="non-negative"):
        nmf(-np.ones((2, 3)), 1, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        nmf(np.ones((2, 3)), 1)


def test_calibration_maps_range_and_flexion_closes(calibrated_person):
    cal = calibrated_person.calibration
    rms, phase = calibrated_person.calibration_record
    sigma = cal.sigma_unclipped(rms)
    assert sigma.min() == pytest.approx(-0.5) and sigma.max() == pytest.approx(0.5)
    assert cal.c_scale < 0  # flexion raises u_f, so c_scale < 0 makes it close the hand
    assert sigma[phase == CalibrationPhase.CLOSE].mean() > 0.25
    assert sigma[phase == CalibrationPhase.OPEN].mean() < -0.25
    assert abs(np.median(sigma[phase == CalibrationPhase.REST])) < 0.1  # rest: hand dead zone
    # S_M columns: extensor drive (mostly channel 1), flexor drive (mostly channel 0).
    assert cal.synergy_matrix[1, 0] > cal.synergy_matrix[0, 0]
    assert cal.synergy_matrix[0, 1] > cal.synergy_matrix[1, 1]
    np.testing.assert_allclose(cal.synergy_pinv @ cal.synergy_matrix, np.eye(2), atol=1e-12)
    # Scalar fast path = array path; clipping to [-0.5, 0.5].
    for e in rms[::997]:
        assert cal.sigma_input_scalar(e[0], e[1]) == pytest.approx(float(cal.sigma_input(e)))
    assert cal.sigma_input(np.array([1.0, 0.0])) == 0.5
    # Serializable round trip.
    again = MyocontrolCalibration.from_dict(json.loads(json.dumps(cal.to_dict())))
    np.testing.assert_array_equal(again.synergy_matrix, cal.synergy_matrix)
    assert again.c_scale == cal.c_scale and again.c_offset == cal.c_offset
    with pytest.raises(ValueError, match="unknown calibration keys"):
        MyocontrolCalibration.from_dict({**cal.to_dict(), "gain": 1.0})


def test_calibration_needs_both_phases():
    rms = np.abs(np.random.default_rng(0).standard_normal((100, 2)))
    with pytest.raises(ValueError, match="CLOSE and OPEN"):
        calibrate(rms, np.zeros(100, dtype=int))


# -- cues (Eq. 11) -------------------------------------------------------------------------


def test_eq11_piecewise_values_at_boundaries():
    # Binary-exact numbers so that the boundaries are hit exactly.
    b, c = 0.25, 0.5
    assert vibration_intensity(1.0, 1.0, b, c) == 0.0
    assert vibration_intensity(1.25, 1.0, b, c) == 0.0  # err = beta: still off (<=)
    assert vibration_intensity(0.75, 1.0, b, c) == 0.0
    assert vibration_intensity(1.25 + 1e-12, 1.0, b, c) == pytest.approx(0.5)  # jump to b/c
    assert vibration_intensity(1.5, 1.0, b, c) == 1.0  # err = c_norm: err / c_norm = 1
    assert vibration_intensity(1.375, 1.0, b, c) == 0.75
    assert vibration_intensity(3.0, 1.0, b, c) == 1.0
    # Paper values: beta = 0.03 N, our c_norm = 0.3 N; |f_T| is used.
    beta, c_norm, ref = 0.03, 0.3, 1.0
    assert vibration_intensity(1.02, ref, beta, c_norm) == 0.0
    assert vibration_intensity(0.96, ref, beta, c_norm) == pytest.approx(0.04 / 0.3)
    assert vibration_intensity(-1.15, ref, beta, c_norm) == pytest.approx(0.5)
    assert vibration_intensity(1.5, ref, beta, c_norm) == 1.0
    forces = np.array([1.0, 1.02, 1.0301, 1.15, 1.3, 2.0, 0.85])
    vec = vibration_intensity(forces, 1.0, beta, c_norm)
    np.testing.assert_allclose(vec, [vibration_intensity(float(f), 1.0, beta, c_norm)
                                     for f in forces])
    with pytest.raises(ValueError, match="beta_n < c_norm_n"):
        VibrotactileParams(beta_n=0.3, c_norm_n=0.1)


def test_screen_cue_direction():
    assert screen_cue(0.9, 1.0) == Cue.CLOSE_A_BIT  # below the band: close a bit
    assert screen_cue(1.1, 1.0) == Cue.OPEN_A_BIT
    assert screen_cue(1.02, 1.0) == Cue.NONE


def test_pwm_duty_cycle_and_erm_lag():
    motor = VibrationMotor()
    times = np.arange(0.0, 10.0, 0.001)
    for nu in (0.0, 0.1, 0.37, 0.8, 1.0):
        motor.command(nu)
        on = np.mean([motor.is_on(t) for t in times])
        assert on == pytest.approx(nu, abs=2e-3)
    motor.reset()
    motor.command(1.0)
    assert motor.advance(0.18) == pytest.approx(0.95, abs=0.01)  # ~180 ms to full
    motor.reset()
    motor.command(0.5)
    amps = [motor.advance(t) for t in np.arange(0.02, 3.0, 0.02)]
    assert max(amps) > 0.99 and min(amps[60:]) < 0.01  # on half a second, off the other half
    with pytest.raises(ValueError, match=r"nu must be in \[0, 1\]"):
        motor.command(1.5)


# -- presets and parameters ----------------------------------------------------------------


def test_presets_differ_and_unknown_name_lists_valid():
    typical, elderly, novice = (user_preset(n) for n in ("typical", "elderly", "novice"))
    assert typical != elderly and typical != novice and elderly != novice
    assert elderly.emd_s > typical.emd_s and elderly.tau_deact_s > typical.tau_deact_s
    assert elderly.visual_feedback_delay_s > typical.visual_feedback_delay_s
    assert novice.dead_zone_n == pytest.approx(2 * typical.dead_zone_n, rel=1e-3)
    assert novice.emg_crosstalk > typical.emg_crosstalk
    assert 0.06 < typical.dead_zone_n < 0.08  # 0.8 deg at 0.5 m on a 0.1 m/N plot
    with pytest.raises(ValueError) as err:
        user_preset("athlete")
    for name in USER_PRESETS:
        assert name in str(err.value)


def test_operator_params_validate():
    with pytest.raises(ValueError, match="emd_s"):
        OperatorParams(emd_s=-0.01)
    with pytest.raises(ValueError, match="co_contraction"):
        OperatorParams(co_contraction=0.7, full_scale_activation=0.5)


# -- the person ----------------------------------------------------------------------------


def _closed_loop(person: SimulatedPerson, steps: int, plant_gain: float = 2.0,
                 force0: float = 0.6, ref: float = 1.0):
    """Hand whose force integrates sigma through the Eq. 6 dead zone (+-0.1)."""
    force, sigmas, forces = force0, [], []
    for k in range(steps):
        s = person.step(ref, force, k * person.control_dt_s)
        s_dz = s - 0.1 if s > 0.1 else (s + 0.1 if s < -0.1 else 0.0)
        force = max(0.0, force + plant_gain * s_dz * person.control_dt_s)
        sigmas.append(s)
        forces.append(force)
    return np.array(sigmas), np.array(forces)


def test_determinism_per_seed():
    def trace(seed):
        person = SimulatedPerson(user_preset("typical"), np.random.default_rng(seed))
        person.calibrate()
        return _closed_loop(person, 300)[0]

    a, b, c = trace(11), trace(11), trace(12)
    assert np.array_equal(a, b)  # bit for bit
    assert not np.array_equal(a, c)


def test_reset_reproduces_trial(calibrated_person):
    calibrated_person.reset(np.random.default_rng(3))
    first = _closed_loop(calibrated_person, 200)[0]
    calibrated_person.reset(np.random.default_rng(3))
    assert np.array_equal(first, _closed_loop(calibrated_person, 200)[0])


def test_ideal_operator_closes_loop_on_first_order_plant():
    """Zero delays, noise, lags and refractory: an integrating plant settles in the dead zone."""
    ideal = OperatorParams(
        visual_feedback_delay_s=0.0, visual_reaction_time_s=0.0,
        vibrotactile_reaction_time_s=0.0, refractory_s=0.0, dead_zone_deg=0.05,
        small_correction_command=0.0, tau_act_s=0.0, tau_deact_s=0.0, emd_s=0.0,
        tremor_modulation=0.0, force_cv=0.0, co_contraction=0.0,
    )
    op = Operator(ideal, np.random.default_rng(0))
    dt, force, ref, errors = 0.02, 0.5, 1.0, []
    for _ in range(250):  # 5 s
        act = op.step(ref, force)
        drive = (act[:, 0] - act[:, 1]).mean() / ideal.full_scale_activation  # in [-1, 1]
        force += 1.0 * drive * dt  # dF/dt = 1 N/s at full command
        errors.append(ref - force)
    assert abs(errors[-1]) < 0.01  # dead zone here is ~0.004 N
    assert abs(errors[50]) < 0.1  # within 1 s the 0.5 N error is mostly gone


def test_typical_person_tracks_with_integrating_hand(calibrated_person):
    calibrated_person.reset(np.random.default_rng(5))
    _, forces = _closed_loop(calibrated_person, 500)  # 10 s, from 0.4 N below the target
    late = forces[250:] - 1.0
    assert abs(forces[0] - 1.0) > 0.35
    assert np.sqrt(np.mean(late**2)) < 0.15
    signals = calibrated_person.last_signals()
    assert {"sigma_input", "nu", "cue", "activation_flexor", "rms_flexor_v", "u_e"} <= set(signals)


def test_person_input_errors(calibrated_person):
    person = SimulatedPerson(user_preset("typical"), np.random.default_rng(0), warmup_s=0.0)
    with pytest.raises(RuntimeError, match="calibrate"):
        person.step(1.0, 1.0, 0.0)
    with pytest.raises(TypeError, match="Generator"):
        SimulatedPerson(user_preset("typical"), 42)
    with pytest.raises(ValueError, match="finite"):
        calibrated_person.step(1.0, float("nan"), 0.0)


def test_end_to_end_latency_of_a_command_step():
    """sigma after a command step lags by about EMD + part of the RMS window."""
    params = dataclasses.replace(user_preset("typical"), force_cv=0.0, tremor_modulation=0.0)
    responses = []
    for seed in range(4):
        person = SimulatedPerson(params, np.random.default_rng(seed))
        person.calibrate()
        pre = [person.step_command(0.0) for _ in range(25)]
        post = [person.step_command(1.0) for _ in range(25)]
        trace = np.array(pre + post)
        responses.append((trace - np.mean(pre[-10:])) / (np.mean(post[-5:]) - np.mean(pre[-10:])))
    s = np.mean(responses, axis=0)[24:]  # s[0]: last period before the step
    t = np.arange(len(s)) * 0.02  # sigma at t is the RMS after the block ending at t
    emd, window = params.emd_s, 0.2
    onset = np.interp(0.1, s, t)  # 10 % of the rise
    mean_delay = float(np.sum(1.0 - np.clip(s[1:], 0, 1)) * 0.02)  # centroid of the rise
    assert emd < onset < emd + 0.06
    assert emd + window / 4 < mean_delay < emd + window / 2 + 0.05


def test_cue_prompts_small_correction_below_visual_dead_zone():
    params = user_preset("typical")
    error = 0.05  # outside the 0.03 N band, inside the ~0.07 N visual dead zone
    assert 0.03 < error < params.dead_zone_n

    def commands(cue, vibration):
        op = Operator(params, np.random.default_rng(0))
        return [op.decide(1.0, 1.0 - error, vibration, cue) for _ in range(30)]

    assert set(commands(Cue.NONE, 0.0)) == {0.0}  # nothing seen, nothing felt: no action
    with_cue = commands(Cue.CLOSE_A_BIT, 0.0)
    lag = round(params.visual_cue_latency_s / 0.02)
    assert set(with_cue[:lag]) == {0.0}
    assert with_cue[lag] == params.small_correction_command
    felt = commands(Cue.NONE, 1.0)  # vibration only: direction from the seen error
    assert felt[round(params.vibrotactile_latency_s / 0.02)] == params.small_correction_command


def test_calibration_protocol_shape():
    params = user_preset("typical")
    rec = Operator(params, np.random.default_rng(0)).calibration_activations(
        np.random.default_rng(1))
    # 2 x (2 s rest, 2 s close, 2 s rest, 2 s open) + 2 s rest
    assert rec.activations.shape == (18000, 2)
    assert np.sum(rec.phase == CalibrationPhase.CLOSE) == 4000
    close = rec.activations[rec.phase == CalibrationPhase.CLOSE]
    assert close[-1000:, 0].mean() == pytest.approx(
        params.co_contraction + params.full_scale_activation, rel=0.05)
    assert np.all((rec.activations >= 0) & (rec.activations <= 1))
    assert rec.phase[-1] == CalibrationPhase.REST


def test_trial_starts_at_rest_after_calibration():
    person = SimulatedPerson(user_preset("typical"), np.random.default_rng(21))
    person.calibrate()
    first = [person.step_command(0.0) for _ in range(5)]
    assert max(abs(s) for s in first) < 0.1  # inside the Eq. 6 dead zone of the hand
