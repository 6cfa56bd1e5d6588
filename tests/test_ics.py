"""Intrinsic contact sensing (Eq. 1) and finger kinematics (Eq. 2-6) of the exploration paper."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hapticsim.sensing.finger_kinematics import (
    FingerGeometry,
    _flat_surface_samples,
    base_vector_to_tip,
    flat_surface_contact,
    flat_surface_travel_mm,
    forward_kinematics,
    ik_solutions,
    inverse_kinematics,
    jacobian,
    tip_vector_to_base,
)
from hapticsim.sensing.ics import (
    SOLVERS,
    IntrinsicContactSensor,
    TipEllipsoid,
    wrench_from_contact,
)


def _random_contact(rng: np.random.Generator, tip: TipEllipsoid, mu: float = 0.8):
    """A point anywhere on the ellipsoid, a force pushing into it inside a friction cone
    of coefficient mu, and a soft-finger torque about the normal."""
    p = tip.point_at(rng.normal(size=3))
    n = tip.normal(p)
    t = rng.normal(size=3)
    t -= t.dot(n) * n
    t /= np.linalg.norm(t)
    fn = rng.uniform(0.2, 1.0)  # the paper's 0.2-0.7 N and a little more
    f = -fn * n + rng.uniform(0.0, mu) * fn * t
    tau = rng.uniform(-0.3, 0.3)  # N mm about the normal
    return p, f, tau


# ----- ICS ------------------------------------------------------------------------------------
def test_recovers_exact_contacts_anywhere_on_the_tip():
    tip = TipEllipsoid()
    sensor = IntrinsicContactSensor(tip)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(300):
        p, f, tau = _random_contact(rng, tip)
        force, torque = wrench_from_contact(tip, p, f, tau)
        sensor.reset()
        est = sensor.estimate(force, torque)
        worst = max(worst, float(np.linalg.norm(est.point_mm - p)))
        assert est.normal_torque_n_mm == pytest.approx(tau, abs=1e-8)
    assert worst < 1e-6


def test_recovers_contacts_under_torque_noise_to_a_tenth_of_a_millimetre():
    """Torque noise SD 5e-6 N m (0.005 N mm, about 1/6 of a Nano17 torque count)."""
    tip = TipEllipsoid()
    sensor = IntrinsicContactSensor(tip)
    rng = np.random.default_rng(2)
    errors = []
    for _ in range(300):
        p, f, tau = _random_contact(rng, tip)
        force, torque = wrench_from_contact(tip, p, f, tau)
        est = sensor.estimate(force, torque + rng.normal(0.0, 5e-6, 3))  # warm-started chain
        errors.append(float(np.linalg.norm(est.point_mm - p)))
        assert tip.surface(est.point_mm) == pytest.approx(0.0, abs=1e-9)
    errors = np.array(errors)
    assert errors.max() < 0.1, f"mean {errors.mean():.4f} mm, max {errors.max():.4f} mm"


def test_force_decomposition():
    tip = TipEllipsoid()
    p = tip.point_at(np.array([0.2, -0.4, 1.0]))
    n = tip.normal(p)
    t = np.cross(n, [1.0, 0.0, 0.0])
    t /= np.linalg.norm(t)
    est = IntrinsicContactSensor(tip).estimate(*wrench_from_contact(tip, p, -0.5 * n + 0.2 * t))
    assert est.normal_force_n == pytest.approx(0.5, abs=1e-9)
    assert np.allclose(est.tangential_force_n, 0.2 * t, atol=1e-9)
    assert np.allclose(est.normal, n, atol=1e-9)
    assert np.allclose(est.point_tip_mm, p - np.array(tip.centre_mm), atol=1e-9)


def test_solvers_agree_and_warm_start_saves_work():
    tip = TipEllipsoid()
    sensors = {name: IntrinsicContactSensor(tip, solver=name) for name in SOLVERS}
    # a contact sliding along the tip's bottom, as during an exploration
    nfev = {name: [] for name in SOLVERS}
    for angle in np.linspace(-0.6, 0.6, 40):
        p = tip.point_at(np.array([0.0, math.sin(angle), math.cos(angle)]))
        n = tip.normal(p)
        f = -0.6 * n + 0.3 * np.cross(n, [1.0, 0.0, 0.0])
        force, torque = wrench_from_contact(tip, p, f, 0.05)
        estimates = {name: s.estimate(force, torque) for name, s in sensors.items()}
        a, b = (estimates[name] for name in SOLVERS)
        assert np.allclose(a.point_mm, b.point_mm, atol=1e-8)
        for name, est in estimates.items():
            nfev[name].append(est.nfev)
    for name in SOLVERS:
        cold = IntrinsicContactSensor(tip, solver=name)
        cold_nfev = cold.estimate(force, torque).nfev
        assert np.mean(nfev[name][1:]) < cold_nfev  # warm starts take fewer evaluations


def test_warm_start_on_the_wrong_root_falls_back_to_the_valid_one():
    tip = TipEllipsoid()
    sensor = IntrinsicContactSensor(tip)
    p = tip.point_at(np.array([0.1, 0.3, 1.0]))
    f = -0.7 * tip.normal(p)
    force, torque = wrench_from_contact(tip, p, f)
    # the other end of the line of action, where the same force would pull outwards, is
    # an exact root of Eq. 1 too; make the warm start land there
    far = sensor.line_of_action_guess(-force, torque * 1000.0)
    assert far[:3] @ tip.normal(far[:3]) > 0.0 and np.linalg.norm(far[:3] - p) > 5.0
    sensor.estimate(force, torque)
    sensor.warm_guess = lambda f, m: far.copy()
    est = sensor.estimate(force, torque)
    assert not est.warm_started
    assert np.allclose(est.point_mm, p, atol=1e-7)
    assert est.normal_force_n > 0.0


def test_no_estimate_without_contact_and_validation():
    sensor = IntrinsicContactSensor()
    assert sensor.estimate(np.array([0.0, 0.001, 0.01]), np.zeros(3)) is None
    with pytest.raises(ValueError, match="shape"):
        sensor.estimate(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="valid"):
        IntrinsicContactSensor(solver="newton")
    with pytest.raises(ValueError, match="> 0"):
        TipEllipsoid(semi_axes_mm=(15.0, 0.0, 9.5))


# ----- finger kinematics ----------------------------------------------------------------------
def _eq3_to_6(theta, contact, g: FingerGeometry) -> np.ndarray:
    """Eq. 2-6 written out as the paper's 4x4 matrices."""
    t1, t2 = theta
    y_e, z_e = contact
    c1, s1, c2, s2 = math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2)
    t1m = np.array(
        [
            [c1, -s1, 0, c1 * g.l1_mm],
            [s1, c1, 0, s1 * g.l1_mm + g.l0_mm],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
        ]
    )
    t2m = np.array(
        [[c2, -s2, 0, c2 * g.l2_mm], [s2, c2, 0, s2 * g.l2_mm], [0, 0, 1, 0], [0, 0, 0, 1]]
    )
    t3m = np.array([[1, 0, 0, y_e], [0, 1, 0, -(g.l3_mm + z_e)], [0, 0, 1, 0], [0, 0, 0, 1]])
    return (t1m @ t2m @ t3m @ np.array([0.0, 0.0, 0.0, 1.0]))[:2]


def _random_configuration(rng, g: FingerGeometry):
    theta = np.array([rng.uniform(*g.theta1_range_rad), rng.uniform(*g.theta2_range_rad)])
    angle = rng.uniform(0.2, math.pi - 0.2)  # outer half of the tip section
    contact = np.array([15.0 * math.cos(angle), 9.5 * math.sin(angle)])
    return theta, contact


def test_forward_kinematics_is_eq_2_to_6():
    g = FingerGeometry()
    rng = np.random.default_rng(4)
    for _ in range(50):
        theta, contact = _random_configuration(rng, g)
        assert np.allclose(forward_kinematics(theta, contact, g), _eq3_to_6(theta, contact, g))
    # batched
    thetas = np.stack([_random_configuration(rng, g)[0] for _ in range(5)])
    out = forward_kinematics(thetas, np.array([0.0, 9.5]), g)
    assert out.shape == (5, 2)
    assert np.allclose(out[3], _eq3_to_6(thetas[3], (0.0, 9.5), g))


def test_jacobian_matches_finite_differences():
    g = FingerGeometry()
    rng = np.random.default_rng(5)
    h = 1e-6
    for _ in range(30):
        theta, contact = _random_configuration(rng, g)
        numeric = np.empty((2, 2))
        for j in range(2):
            d = np.zeros(2)
            d[j] = h
            plus = forward_kinematics(theta + d, contact, g)
            minus = forward_kinematics(theta - d, contact, g)
            numeric[:, j] = (plus - minus) / (2 * h)
        assert np.allclose(jacobian(theta, contact, g), numeric, atol=1e-6)


def test_inverse_kinematics_round_trip():
    g = FingerGeometry()
    rng = np.random.default_rng(6)
    for _ in range(200):
        theta, contact = _random_configuration(rng, g)
        p = forward_kinematics(theta, contact, g)
        solved = inverse_kinematics(p, contact, g, near_rad=theta)
        assert np.allclose(forward_kinematics(solved, contact, g), p, atol=1e-9)
        assert np.allclose(solved, theta, atol=1e-7)  # the branch nearest the reference
        assert g.within_limits(solved)
    # both elbow branches reach the point; near_rad picks between them
    theta = np.array([-0.4, -1.0])
    p = forward_kinematics(theta, (0.0, 9.5), g)
    a, b = ik_solutions(p, (0.0, 9.5), g)
    assert not np.allclose(a, b)
    for s in (a, b):
        assert np.allclose(forward_kinematics(s, (0.0, 9.5), g), p, atol=1e-9)
        assert np.allclose(
            inverse_kinematics(p, (0.0, 9.5), g, near_rad=s, check_limits=False), s
        )


def test_inverse_kinematics_errors_name_the_problem():
    g = FingerGeometry()
    with pytest.raises(ValueError, match="out of reach"):
        inverse_kinematics(np.array([500.0, 0.0]), (0.0, 9.5), g)
    # above the finger: one branch bends joint 2 backwards, the other needs joint 1 > 90 deg
    p = forward_kinematics(np.array([0.5, 1.5]), (0.0, 9.5), g)
    with pytest.raises(ValueError, match="joint ranges"):
        inverse_kinematics(p, (0.0, 9.5), g)


def test_frames_and_the_tip_section():
    theta = np.array([-0.3, -0.5])
    v = np.array([2.0, -1.5])
    assert np.allclose(base_vector_to_tip(theta, tip_vector_to_base(theta, v)), v)
    # Z_E points away from link 2: at theta = 0 it is -Y_O
    assert np.allclose(tip_vector_to_base(np.zeros(2), np.array([0.0, 1.0])), [0.0, -1.0])
    # a plate below a level finger touches the tip's bottom
    assert np.allclose(flat_surface_contact(0.0), [0.0, 9.5])
    # the contact point in {E} moves to where the section's normal is -Y_O
    y, z = flat_surface_contact(-0.5)
    normal = tip_vector_to_base(np.array([-0.5, 0.0]), np.array([y / 15.0**2, z / 9.5**2]))
    assert math.atan2(normal[1], normal[0]) == pytest.approx(-math.pi / 2, abs=1e-12)


def test_default_finger_travels_about_60_mm_on_a_plate():
    lo, hi = flat_surface_travel_mm(-35.0)
    assert 55.0 < hi - lo < 65.0
    # the feasible contacts form one stretch, not scattered pieces
    x = np.sort(_flat_surface_samples(-35.0, FingerGeometry(), 15.0, 9.5, 2001)[:, 1])
    assert np.diff(x).max() < 1.0
