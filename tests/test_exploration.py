"""Next-position determination (Table 2), force laws and velocity control (Algorithm 1) of the
exploration paper, with numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hapticsim.controllers.exploration import (
    ContactReading,
    ExplorationController,
    ExplorationParams,
    FuzzyForceLaw,
    MovingAverage,
    OpenLoopStep,
    PidForceLaw,
    VelocityStepController,
    contact_detected,
    exploration_metrics,
    make_force_law,
    next_position,
    normal_angle_rad,
    rising_end_index,
)
from hapticsim.controllers.mamdani import MamdaniParams, adapt_params
from hapticsim.controllers.pid import PidGains
from hapticsim.sensing.finger_kinematics import (
    FingerGeometry,
    flat_surface_contact,
    forward_kinematics,
)

DOWN = -math.pi / 2  # theta_N of a plate below the finger: the finger pushes along -Y_O


# ----- contact and angles ------------------------------------------------------------------
def test_contact_threshold():
    assert not contact_detected(np.array([0.03, 0.0, 0.03]), 0.05)  # |f| = 0.042 N
    assert contact_detected(np.array([0.04, 0.0, 0.04]), 0.05)  # |f| = 0.057 N
    assert contact_detected(0.06) and not contact_detected(0.05)


def test_normal_angle_points_from_the_tip_centre_through_the_contact():
    g = FingerGeometry()
    theta = np.array([-0.7, -0.4])
    contact = np.array([6.0, 8.0])
    centre = forward_kinematics(theta, np.zeros(2), g)
    direction = forward_kinematics(theta, contact, g) - centre
    assert normal_angle_rad(theta.sum(), contact) == pytest.approx(
        math.atan2(direction[1], direction[0]), abs=1e-12
    )
    # on the tip's axes the radial angle (Table 2) is the true normal; off them it is not
    assert normal_angle_rad(-0.5, (0.0, 9.5), "surface") == pytest.approx(
        normal_angle_rad(-0.5, (0.0, 9.5), "radial"), abs=1e-12
    )
    assert abs(normal_angle_rad(0.0, contact, "surface") - normal_angle_rad(0.0, contact)) > 0.1
    with pytest.raises(ValueError, match="valid"):
        normal_angle_rad(0.0, contact, "gradient")


def test_level_finger_on_a_plate_pushes_straight_down():
    # theta_12 = 0 touches with the bottom of the tip: theta_N = 0 - atan2(9.5, 0) = -90 deg
    assert normal_angle_rad(0.0, flat_surface_contact(0.0)) == pytest.approx(DOWN)
    # tilted, the surface normal method still finds the plate's normal
    contact = flat_surface_contact(-0.6)
    assert normal_angle_rad(-0.6, contact, "surface") == pytest.approx(DOWN, abs=1e-12)


# ----- Table 2 --------------------------------------------------------------------------------
@pytest.mark.parametrize("k", [-0.8, -0.1, 0.0, 0.3, 1.0])
def test_guiding_direction_is_tangent_at_zero_error(k):
    nxt = next_position(np.array([50.0, -30.0]), DOWN, k, 0.6, 0.6, 0.25, 0.45)
    assert nxt.correcting_force_n == 0.0
    assert nxt.beta_rad == pytest.approx(-math.pi / 2)
    assert np.allclose(nxt.position_mm, [50.0 - 0.45, -30.0], atol=1e-12)  # along the plate
    flipped = next_position(np.array([50.0, -30.0]), DOWN, k, 0.6, 0.6, 0.25, 0.45, tangent_sign=1)
    assert np.allclose(flipped.position_mm, [50.0 + 0.45, -30.0], atol=1e-12)


def test_correcting_term_pushes_in_below_target_and_out_above():
    fis = FuzzyForceLaw()
    k_low = fis(0.4, 0.6)  # 0.2 N too light
    assert k_low > 0.0
    below = next_position(np.zeros(2), DOWN, k_low, 0.4, 0.6, 0.2, 0.45)
    assert -math.pi / 2 < below.beta_rad < 0.0
    assert below.position_mm[1] < 0.0  # into the plate
    fis.reset()
    k_high = fis(0.8, 0.6)
    assert k_high < 0.0
    above = next_position(np.zeros(2), DOWN, k_high, 0.8, 0.6, 0.2, 0.45)
    assert above.position_mm[1] > 0.0  # away from the plate
    assert above.position_mm[0] < 0.0 and below.position_mm[0] < 0.0  # both still advance


def test_table2_numbers():
    # K = 0.5, F_N = 0.4, F_d = 0.6: |F'_N| = 0.1 N; |F_T| = 0.1 N with K_P = -1:
    # beta' = atan2(-0.1, 0.1) = -45 deg, alpha = theta_N - 45 deg
    nxt = next_position(np.array([1.0, 2.0]), 0.3, 0.5, 0.4, 0.6, 0.1, 0.5)
    assert nxt.correcting_force_n == pytest.approx(0.1)
    assert nxt.tangential_force_n == pytest.approx(0.1)
    assert nxt.beta_rad == pytest.approx(-math.pi / 4)
    assert nxt.alpha_rad == pytest.approx(0.3 - math.pi / 4)
    expected = np.array([1.0, 2.0]) + 0.5 * np.array([math.cos(0.3 - math.pi / 4),
                                                      math.sin(0.3 - math.pi / 4)])  # fmt: skip
    assert np.allclose(nxt.position_mm, expected)
    # K < 0 mirrors the normal part: beta' = atan2(-0.1, -0.1) = -135 deg
    assert next_position(np.zeros(2), 0.3, -0.5, 0.8, 0.6, 0.1, 0.5).beta_rad == pytest.approx(
        -3 * math.pi / 4
    )
    # S_v = 0: no motion; a tangential floor starts a tip at rest
    assert np.allclose(next_position(np.zeros(2), 0.3, 0.5, 0.4, 0.6, 0.1, 0.0).position_mm, 0.0)
    rest = next_position(np.zeros(2), DOWN, 0.0, 0.6, 0.6, 0.0, 0.4, min_tangential_force_n=0.05)
    assert np.allclose(rest.position_mm, [-0.4, 0.0], atol=1e-12)


# ----- force laws -----------------------------------------------------------------------------
def test_fuzzy_law_rate_is_the_change_of_error_per_period():
    law = FuzzyForceLaw(dt_s=0.01)
    law(0.50, 0.6)
    assert law.last_rate_n_per_s == 0.0  # no history yet
    law(0.52, 0.6)
    assert law.last_error_n == pytest.approx(-0.08)
    assert law.last_rate_n_per_s == pytest.approx(2.0)  # +0.02 N in 10 ms


def test_pid_law_sign_saturation_and_anti_windup():
    law = PidForceLaw(PidGains(kp=2.0, ki=2.0), dt_s=0.01, derivative_cutoff_hz=None)
    assert law(0.4, 0.6) == pytest.approx(0.4 + 0.004)  # kp e + ki e dt, e = +0.2 N
    law.reset()
    for _ in range(500):  # 0.6 N too light for 5 s: saturates at +1, integrator held
        k = law(0.0, 0.6)
    assert k == 1.0
    assert float(law.law.integral) <= 1.0
    assert law(0.9, 0.6) < 1.0  # leaves saturation as soon as the error turns
    assert make_force_law("pid").name == "pid" and make_force_law("fuzzy").name == "fuzzy"
    with pytest.raises(ValueError, match="valid"):
        make_force_law("lqr")


# ----- velocity control (Algorithm 1) --------------------------------------------------------
def test_moving_average():
    avg = MovingAverage(10)
    assert avg.update(1.0) == 1.0
    assert avg.update(3.0) == 2.0  # mean of what is there until the window fills
    for x in range(10):
        out = avg.update(float(x))
    assert out == pytest.approx(4.5)  # the last 10: 0..9
    with pytest.raises(ValueError):
        MovingAverage(0)


def _toy_plant(step_source, steps=800, gain_per_s=10.0, tau_s=0.1, dt_s=0.01):
    """First-order toy plant: the tip's speed follows gain * S_v with time constant tau
    (the paper's Table 6 has about 10 S_v per second)."""
    x = v = 0.0
    speeds = []
    for n in range(steps):
        s = step_source.update(np.array([x, 0.0]), n * dt_s)
        v += dt_s / tau_s * (gain_per_s * s - v)
        x += v * dt_s
        speeds.append(v)
    return np.array(speeds)


def test_velocity_pid_converges_on_a_first_order_plant():
    ctl = VelocityStepController(target_velocity_mm_per_s=4.0)
    speeds = _toy_plant(ctl)
    assert speeds[-1] == pytest.approx(4.0, rel=1e-3)
    assert ctl.filtered_velocity_mm_per_s == pytest.approx(4.0, rel=1e-3)
    assert ctl.step_mm == pytest.approx(0.4, rel=1e-3)  # S_v = v_d / gain
    assert speeds.max() < 4.0 * 1.25  # no large overshoot
    # open loop: S_v fixed, the speed goes to gain * S_v
    assert _toy_plant(OpenLoopStep(0.45))[-1] == pytest.approx(4.5, rel=1e-3)


def test_velocity_pid_starts_bumpless_and_checks_time():
    ctl = VelocityStepController(target_velocity_mm_per_s=5.0)
    assert ctl.update(np.zeros(2), 0.0) == 0.45  # Algorithm 1, line 1
    second = ctl.update(np.array([0.045, 0.0]), 0.01)  # 4.5 mm/s: 0.5 mm/s slow
    assert second == pytest.approx(0.45 + 0.02 * 0.5 + 0.2 * 0.5 * 0.01)
    with pytest.raises(ValueError, match="increase"):
        ctl.update(np.zeros(2), 0.01)


# ----- closed loop on a toy surface -----------------------------------------------------------
@pytest.mark.parametrize("law", ["fuzzy", "pid"])
def test_closed_loop_holds_the_force_on_a_spring_plate(law):
    """Ideal position servo on a plate of stiffness 1 N/mm with friction 0.5: the finger
    advances along the plate while the force settles at the target."""
    params = ExplorationParams(target_force_n=0.6)
    ctl = ExplorationController(params, make_force_law(law), OpenLoopStep(0.05))
    p = np.array([0.0, 0.0])
    forces = []
    for n in range(1500):
        fn = 1.0 * max(0.0, -p[1])
        cmd = ctl(ContactReading(max(fn, 0.06), 0.5 * fn, DOWN, p, n * 0.01))
        p = cmd.next_position_mm
        forces.append(fn)
    metrics = exploration_metrics(np.array(forces), 0.6)
    assert metrics.settled
    assert abs(metrics.mean_force_n - 0.6) < 0.03
    assert metrics.sd_force_n < 0.02
    assert p[0] < -70.0  # travelled along the plate, S_v 0.05 mm x 1500 = 75 mm at most


# ----- metrics and Algorithm 3 ----------------------------------------------------------------
def test_metrics_leave_out_the_rising_period():
    rng = np.random.default_rng(0)
    rise = np.linspace(0.06, 0.5, 50)
    held = 0.6 + rng.normal(0.0, 0.01, 200)
    force = np.concatenate((rise, held))
    start = rising_end_index(force, 0.6, 0.05)
    assert start == 50 + int(np.flatnonzero(np.abs(held - 0.6) <= 0.05)[0])
    m = exploration_metrics(force, 0.6, velocity_mm_per_s=np.full(250, 4.0))
    assert m.first_stable_index == start and m.settled
    assert m.samples == 250 - start
    assert m.mean_force_n == pytest.approx(force[start:].mean())
    assert m.mse_n2 == pytest.approx(np.mean((force[start:] - 0.6) ** 2))
    assert m.mse_n2 < 2e-4  # the rise alone would add ~0.07 N^2 x 50/250
    assert m.mean_velocity_mm_per_s == 4.0 and m.sd_velocity_mm_per_s == 0.0
    # never reaches the band: every sample counts, so Algorithm 3 sees the deficit
    weak = exploration_metrics(np.full(100, 0.4), 0.6)
    assert not weak.settled and weak.samples == 100
    assert weak.mse_n2 == pytest.approx(0.04)
    shifted = adapt_params(MamdaniParams(), 0.6, weak.mean_force_n, weak.mse_n2, weak.sd_force_n)
    assert shifted.output_centre("close_large") == pytest.approx(1.1)


def test_params_validation():
    with pytest.raises(ValueError, match="valid"):
        ExplorationParams(normal_angle_method="exact")
    with pytest.raises(ValueError, match="tangent_sign"):
        ExplorationParams(tangent_sign=0)
    with pytest.raises(ValueError, match="> 0"):
        ExplorationParams(target_force_n=0.0)
