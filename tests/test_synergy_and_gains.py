"""Synergy hand law (Eq. 5-9), heuristic gains (Eq. 10) and the PID laws."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hapticsim.controllers import (
    FORCE_CONTROLLERS,
    ForceController,
    HeuristicController,
    HeuristicParams,
    PidGains,
    PidGainScheduler,
    PidLaw,
    PidSigmaController,
    SynergyHandLaw,
    SynergyParams,
    activation_direction,
    dead_zone,
    expand_finger_gains,
    heuristic_gain,
    make_force_controller,
)
from hapticsim.controllers.synergy import DEFAULT_TRIPOD_DIRECTION

LOWER = np.full(10, -0.2)
UPPER = np.full(10, 1.6)


# ----- Eq. 6: dead zone ---------------------------------------------------------------------
def test_dead_zone_is_eq6_at_and_around_the_thresholds():
    s1, s2 = -0.1, 0.1
    x = np.array([-0.5, -0.3, -0.1, -0.0999, 0.0, 0.0999, 0.1, 0.3, 0.5])
    expected = np.array([-0.4, -0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.4])
    np.testing.assert_allclose(dead_zone(x, s1, s2), expected, atol=1e-15)
    # Exactly at a threshold the outer branch applies and gives exactly 0 (continuous).
    assert dead_zone(s1, s1, s2) == 0.0 and dead_zone(s2, s1, s2) == 0.0
    # Just outside: linear with slope 1.
    eps = 1e-9
    assert dead_zone(s2 + eps, s1, s2) == pytest.approx(eps, abs=1e-15)
    assert dead_zone(s1 - eps, s1, s2) == pytest.approx(-eps, abs=1e-15)
    # Asymmetric thresholds.
    assert dead_zone(-0.25, -0.05, 0.2) == pytest.approx(-0.2)
    assert dead_zone(0.15, -0.05, 0.2) == 0.0


# ----- Eq. 7 and 9 ---------------------------------------------------------------------------
def test_alpha_v_has_unit_norm():
    rng = np.random.default_rng(0)
    for _ in range(100):
        a_open, a_closed = rng.normal(size=3), rng.normal(size=3)
        alpha = activation_direction(a_open, a_closed)
        assert np.linalg.norm(alpha) == pytest.approx(1.0, abs=1e-12)
        assert np.dot(alpha, a_closed - a_open) > 0.0
    np.testing.assert_allclose(SynergyParams.tripod().alpha_v, np.ones(3) / np.sqrt(3.0))
    with pytest.raises(ValueError, match="differ"):
        activation_direction(np.ones(3), np.ones(3))


def test_finger_gains_expand_to_their_joints():
    k = expand_finger_gains(np.array([0.1, 0.2, 0.3]), ring_pinky_gain=0.05)
    np.testing.assert_array_equal(k, [0.1, 0.1, 0.2, 0.2, 0.3, 0.3, 0.05, 0.05, 0.05, 0.05])
    np.testing.assert_array_equal(expand_finger_gains(np.ones(3))[6:], 0.0)


# ----- Eq. 5 and 8 ---------------------------------------------------------------------------
def test_integration_matches_eq5_and_eq8():
    rng = np.random.default_rng(1)
    s_p = rng.normal(size=(10, 3))
    params = SynergyParams(s_p, rng.normal(size=3), rng.normal(size=3), ring_pinky_gain=0.3)
    dt = 0.02
    law = SynergyHandLaw(params, np.full(10, -50.0), np.full(10, 50.0), dt)
    q = law.reset(rng.uniform(-0.1, 0.1, 10))
    for _ in range(50):
        sigma_input = rng.uniform(-0.5, 0.5)
        gains = rng.uniform(0.0, 1.0, 3)
        k_gain = np.diag(np.concatenate((np.repeat(gains, 2), np.full(4, 0.3))))
        sigma = dead_zone(sigma_input, -0.1, 0.1)
        expected = q + k_gain @ s_p @ params.alpha_v * sigma * dt
        q = law.step(sigma_input, gains)
        np.testing.assert_allclose(q, expected, atol=1e-12)


def test_tripod_moves_only_thumb_index_middle_and_dead_zone_holds_still():
    params = SynergyParams.tripod()
    law = SynergyHandLaw(params, LOWER, UPPER, 0.02)
    q0 = law.reset(np.zeros(10))
    np.testing.assert_array_equal(law.step(0.05, np.ones(3)), q0)  # inside the dead zone
    q = law.step(0.5, np.ones(3))
    moved = q - q0
    assert np.all(moved[:6] > 0.0) and np.all(moved[6:] == 0.0)
    direction = np.asarray(DEFAULT_TRIPOD_DIRECTION)
    np.testing.assert_allclose(moved[:6], direction[:6] / np.sqrt(3.0) * 0.4 * 0.02)


def test_references_are_clipped_to_the_joint_limits():
    params = SynergyParams.tripod()
    law = SynergyHandLaw(params, LOWER, UPPER, 0.02)
    law.reset(np.zeros(10))
    for _ in range(2000):
        q = law.step(0.5, np.ones(3))
    np.testing.assert_array_equal(q[:6], UPPER[:6])
    assert np.all(q <= UPPER) and np.all(q >= LOWER)
    for _ in range(4000):
        q = law.step(-0.5, np.ones(3))
    np.testing.assert_array_equal(q[:6], LOWER[:6])
    # A measured start slightly outside the limits is clipped.
    np.testing.assert_array_equal(law.reset(np.full(10, 2.0)), UPPER)


def test_hand_law_rejects_bad_inputs():
    params = SynergyParams.tripod()
    law = SynergyHandLaw(params, LOWER, UPPER, 0.02)
    with pytest.raises(RuntimeError, match="reset"):
        law.step(0.3, np.ones(3))
    law.reset(np.zeros(10))
    with pytest.raises(ValueError, match=">= 0"):
        law.step(0.3, np.array([1.0, -0.1, 1.0]))
    with pytest.raises(ValueError, match="shape"):
        law.step(0.3, np.ones(10))
    with pytest.raises(ValueError, match="joint_lower must be < joint_upper"):
        SynergyHandLaw(params, UPPER, LOWER, 0.02)
    with pytest.raises(ValueError, match="dt_s"):
        SynergyHandLaw(params, LOWER, UPPER, 0.0)


def test_synergy_params_validate_and_round_trip():
    params = SynergyParams.tripod(np.linspace(0.1, 1.0, 10), ring_pinky_gain=0.2)
    assert SynergyParams.from_dict(json.loads(json.dumps(params.to_dict()))) == params
    assert not params.synergy_matrix.flags.writeable
    with pytest.raises(ValueError, match="sigma_1 <= 0 <= sigma_2"):
        SynergyParams.tripod(sigma_1=0.05)
    with pytest.raises(ValueError, match=r"shape \(10, n_S\)"):
        SynergyParams(np.zeros((9, 3)), np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match="alpha_open"):
        SynergyParams(np.zeros((10, 3)), np.zeros(2), np.ones(3))


# ----- Eq. 10: heuristic gains --------------------------------------------------------------
def test_heuristic_gain_is_eq10_and_continuous_at_the_threshold():
    p = HeuristicParams(k_bar=1.0, gamma=10.0, f_bar_n=0.1)
    assert heuristic_gain(0.0, p) == pytest.approx(1.0)
    assert heuristic_gain(0.1, p) == pytest.approx(0.1)
    assert heuristic_gain(0.05, p) == pytest.approx(1.0 * ((1 - 10) / 10 * 0.5 + 1))
    eps = 1e-9
    assert heuristic_gain(0.1 - eps, p) == pytest.approx(p.k_bar / p.gamma, abs=1e-7)
    assert heuristic_gain(5.0, p) == pytest.approx(0.1)
    f = np.linspace(0.0, 2.0, 2001)
    k = heuristic_gain(f, p)
    assert np.all(np.diff(k) <= 1e-15)  # non-increasing
    assert k.min() == pytest.approx(p.contact_gain) and k.max() == pytest.approx(p.k_bar)
    assert heuristic_gain(np.nan, p) == 0.0  # Eq. 10's "otherwise"
    assert heuristic_gain(-0.05, p) == heuristic_gain(0.05, p)  # |f|


def test_heuristic_params_and_controller():
    for bad in ({"k_bar": 0.0}, {"gamma": 0.5}, {"f_bar_n": -0.1}, {"k_bar": float("inf")}):
        with pytest.raises(ValueError):
            HeuristicParams(**bad)
    p = HeuristicParams(2.0, 4.0, 0.2)
    assert HeuristicParams.from_dict(p.to_dict()) == p
    c = HeuristicController(p, 0.02)
    assert isinstance(c, ForceController) and c.name == "heuristic"
    np.testing.assert_allclose(c(np.ones(3), np.array([0.0, 0.1, 0.3])), [2.0, 1.25, 0.5])


# ----- PID -----------------------------------------------------------------------------------
def test_pid_gains_reject_negatives():
    for bad in (
        {"kp": -1.0},
        {"kp": 1.0, "ki": -0.1},
        {"kp": 1.0, "kd": -1e-9},
        {"kp": float("nan")},
    ):
        with pytest.raises(ValueError, match=">= 0"):
            PidGains(**bad)
    with pytest.raises(TypeError):
        PidGains(kp=True)
    assert PidGains.from_dict(PidGains(1.0, 0.5, 0.1).to_dict()) == PidGains(1.0, 0.5, 0.1)


def test_pid_anti_windup_bounds_the_integrator_and_recovers_fast():
    dt = 0.02
    law = PidLaw(PidGains(kp=0.5, ki=2.0), dt, -1.0, 1.0, shape=(3,), derivative_cutoff_hz=None)
    # A plant that cannot respond: error stays +1 for 10 s, the output saturates.
    for _ in range(500):
        u = law.update(np.ones(3), np.zeros(3))
        assert np.all(np.abs(law.integral) <= 1.0)
    np.testing.assert_allclose(u, 1.0, atol=1e-12)
    # A naive integrator would hold ki * 10 s = 20 and need ~50 s to unwind at e = -0.2.
    assert np.all(law.integral <= 0.5 + 1e-12)
    steps_to_leave = None
    for k in range(100):
        u = law.update(np.full(3, -0.2), np.zeros(3))
        if np.all(u < 1.0):
            steps_to_leave = k + 1
            break
    assert steps_to_leave is not None and steps_to_leave <= 2


def test_pid_integrates_normally_when_not_saturated():
    law = PidLaw(PidGains(kp=0.0, ki=1.0), 0.01, -1.0, 1.0, shape=(), derivative_cutoff_hz=None)
    for _ in range(50):
        u = law.update(0.2, 0.0)
    assert u == pytest.approx(0.2 * 0.5)


def test_pid_derivative_acts_on_measurement_not_reference():
    law = PidLaw(PidGains(kp=0.0, kd=1.0), 0.02, -10.0, 10.0, shape=(), derivative_cutoff_hz=None)
    law.update(0.0, 0.5)
    assert law.update(1.0, 0.5) == 0.0  # reference step: no kick
    assert law.update(1.0, 0.52) == pytest.approx(-1.0)  # rising force: -kd df/dt


def test_pid_gain_scheduler():
    c = PidGainScheduler(dt_s=0.02, k0=0.1, k_max=1.0)
    assert isinstance(c, ForceController) and c.name == "pid_gains"
    np.testing.assert_allclose(c(np.ones(3), np.ones(3)), 0.1)  # zero error -> K0
    c.reset()
    for _ in range(300):
        k = c(np.ones(3), np.array([0.0, 1.0, 2.0]))
        assert np.all(k >= 0.0) and np.all(k <= 1.0)
    assert k[0] == pytest.approx(1.0) and k[2] == pytest.approx(0.0)
    assert c(np.ones(3), np.array([np.nan, 1.0, 1.0]))[0] == 0.0
    with pytest.raises(ValueError, match="k0"):
        PidGainScheduler(k0=2.0, k_max=1.0)


def test_pid_sigma_controller_closes_below_and_opens_above_the_reference():
    c = PidSigmaController(dt_s=0.02)
    assert c(1.0, np.array([0.0, 5.0, 5.0])) > 0.0  # thumb below: close
    c.reset()
    assert c(np.ones(3), np.array([2.0, 0.0, 0.0])) < 0.0  # thumb above: open
    c.reset()
    for _ in range(500):
        sigma = c(1.0, np.zeros(3))
        assert -0.5 <= sigma <= 0.5
    assert sigma == 0.5
    assert c(1.0, np.array([np.nan, 0.0, 0.0])) == 0.0


def test_pid_sigma_inverts_the_dead_zone():
    c = PidSigmaController(PidGains(kp=1.0), dt_s=0.02)
    sigma = c(1.0, np.array([0.95, 0.5, 0.5]))  # u = 0.05 -> 0.05 + 0.1
    assert sigma == pytest.approx(0.15)
    assert float(dead_zone(sigma, -0.1, 0.1)) == pytest.approx(0.05)


# ----- factory ---------------------------------------------------------------------------------
def test_factory_builds_every_registered_controller_and_rejects_unknown(tmp_path):
    for name in FORCE_CONTROLLERS:
        controller = make_force_controller(name, 0.02)
        assert controller.name == name
        out = np.asarray(controller(np.ones(3), np.zeros(3)))
        if getattr(controller, "drives_sigma", False):
            assert out.shape == () and out > 0  # sigma_input: below the reference, close
        else:
            assert isinstance(controller, ForceController) and out.shape == (3,)
    with pytest.raises(ValueError, match=r"valid: \['fuzzy', 'heuristic', 'nn', 'pid', 'pid_gains', 'rl'\]"):
        make_force_controller("neural", 0.02)
    path = tmp_path / "h.json"
    path.write_text(json.dumps(HeuristicParams(gamma=5.0).to_dict()))
    assert make_force_controller(f"heuristic:{path}", 0.02).params.gamma == 5.0
    with pytest.raises(ValueError, match="takes no parameter file"):
        make_force_controller(f"pid:{path}", 0.02)
