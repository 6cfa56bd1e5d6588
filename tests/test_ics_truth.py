"""ICS (Eq. 1 of the exploration paper) against MuJoCo's true contact point on the fingertip.

The finger presses on an object and holds the force while the Fig. 10 guide moves the
object 2-4 mm (stage "random"), at several tip poses (joint 2 turned from the keyframe,
so the contact sits at different places on the tip) and stage offsets. Each control
period, ICS runs on three wrenches: the wrench of the contacts themselves (an ideal,
massless sensor), the plant's noise-free F/T (`plant.truth.true_wrench`) and the Nano17-like frame.
The reference is `systems/finger/truth.py`: the tip-side witness point on the undeformed
surface; see that module for why ICS is off it by (|dist|/2) |f_t| / |f_n| against the
friction force, and why the mid-penetration `contact.pos` is the wrong reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from hapticsim.sensing.finger_kinematics import forward_kinematics
from hapticsim.sensing.ics import IntrinsicContactSensor, TipEllipsoid
from hapticsim.systems.finger.frames import FingerCommand, FingerStart
from hapticsim.systems.finger.plant import FingerMujocoPlant
from hapticsim.systems.finger.truth import TipContactProbe, ft_site_in_tip_frame

TARGET_N = 0.5
#: Below this true normal force samples are not scored: 0.2 N is the bottom of the
#: paper's controlled range (0.2-0.7 N, Sec. 4.1); lower, the sensor noise dominates.
MIN_FORCE_N = 0.2
#: (object, joint-2 turn from `hover` [rad], stage x offset [m]); turning joint 2 up
#: moves the contact from the tip's end (y_e ~ 15 mm) towards its bottom (z_e = 9.5 mm);
#: on the bulb the offset also moves the contact round the sphere.
CASES = [
    ("smooth_plate", -0.2, 0.0), ("smooth_plate", 0.3, 0.004), ("smooth_plate", 1.0, -0.004),
    ("smooth_plate", 1.4, 0.0),
    ("bulb", 0.0, -0.012), ("bulb", 0.0, 0.0), ("bulb", 0.6, 0.008), ("bulb", 1.2, 0.012),
    ("rough_plate", -0.2, 0.0), ("rough_plate", 0.3, 0.003), ("rough_plate", 1.0, -0.004),
    ("rough_plate", 1.4, 0.0),
]
#: A sample is quasi-static when the tip's inertial force m_tip |a_tip| is under this
#: fraction of the normal force (the F/T then reads the contact force to 2 %); the
#: others are the few periods of an impact on a ridge or a jerk of the guide.
QUASI_STATIC = 0.02


@dataclass
class Run:
    truth: list  # TipContact per scored sample
    ideal: np.ndarray  # ICS on the contacts' own wrench, {E} [mm]
    true_ft: np.ndarray  # ICS on plant.true_wrench()
    noisy_ft: np.ndarray  # ICS on the noisy, quantised frame
    stage_travel_m: float
    other_contacts: int
    ft_minus_contact_n: np.ndarray  # plant.true_wrench() force less the contacts' force
    minus_m_a_n: np.ndarray  # -m_tip a_tip, {E} axes

    def quasi_static(self) -> np.ndarray:
        fn = np.array([t.normal_force_n for t in self.truth])
        return np.linalg.norm(self.minus_m_a_n, axis=1) < QUASI_STATIC * fn

    def surface(self) -> np.ndarray:
        return np.array([t.point_surface_mm for t in self.truth])

    def mid(self) -> np.ndarray:
        return np.array([t.point_mid_mm for t in self.truth])

    def friction_shift(self) -> np.ndarray:
        """-(|dist|/2) f_t / |f_n| per sample [mm] (the module docstring's prediction)."""
        out = []
        for t in self.truth:
            f_t = t.force_tip_n - (t.force_tip_n @ t.normal_tip) * t.normal_tip
            out.append(-0.5 * t.penetration_mm * f_t / t.normal_force_n)
        return np.array(out)


def start_pose(theta2: float, gap_mm: float = 2.0) -> np.ndarray:
    """(theta_1, theta_2) with the tip's lowest point gap_mm above Y_O = -35 mm (the plate
    top and the bulb's top at zero stage offset), from Eq. 2-6 and the tip's support
    height sqrt(b^2 sin^2 theta_12 + c^2 cos^2 theta_12) of the ellipse (b, c) = (15, 9.5) mm."""
    grid = np.linspace(-0.6, 1.2, 3601)
    theta = np.stack([grid, np.full_like(grid, theta2)], axis=1)
    t12 = grid + theta2
    lowest = forward_kinematics(theta, np.zeros((grid.size, 2)))[:, 1] - np.hypot(15.0 * np.sin(t12), 9.5 * np.cos(t12))
    return theta[np.argmin(np.abs(lowest - (-35.0 + gap_mm)))]


def press_and_hold(obj: str, dtheta2: float, offset_m: float, seconds: float = 2.6) -> Run:
    """Lower joint 1 until TARGET_N, then hold it (a slow integral loop on the true force)
    while the random stage slides the object; score every period above MIN_FORCE_N."""
    plant = FingerMujocoPlant(obj, stage_mode="random", start=FingerStart("hover", offset_m))
    plant.reset(seed=4)
    m, d = plant.truth.model, plant.truth.data
    probe = TipContactProbe(m)
    site_mm, _ = ft_site_in_tip_frame(m, d)
    ref = start_pose(float(d.qpos[1]) + dtheta2)
    plant.apply(FingerCommand(ref))
    for _ in range(20):
        plant.step()
    tip_body = m.body("finger_tip").id
    tip_mass = float(m.body_mass[tip_body])
    acc = np.zeros(6)
    sensors = [IntrinsicContactSensor() for _ in range(3)]
    truth, points, inertia = [], ([], [], []), ([], [])
    pressing, other = True, 0
    stage = []
    for _ in range(int(seconds / plant.control_dt_s)):
        frame = plant.step()
        t = probe.read(d)
        stage.append(plant.truth.stage_pos_m()[0])
        fn = 0.0 if t is None else t.normal_force_n
        pressing = pressing and fn < TARGET_N
        # approach at 1 mrad per period (0.5 in contact), then integral force hold
        ref[0] -= (1e-3 if fn < 0.05 else 5e-4) if pressing else 1e-3 * (TARGET_N - fn)
        plant.apply(FingerCommand(ref))
        if t is None or fn < MIN_FORCE_N:
            for s in sensors:
                s.reset()
            continue
        other = max(other, t.other_contacts)
        wrenches = (t.wrench_about(site_mm), plant.truth.true_wrench(), (frame.force_n, frame.torque_n_m))
        estimates = [s.estimate(*w) for s, w in zip(sensors, wrenches)]
        truth.append(t)
        for store, e in zip(points, estimates):
            store.append(e.point_tip_mm)
        # the tip body's origin is the ellipsoid centre = its centre of mass; local = {E}
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, tip_body, acc, 1)
        gravity_local = d.xmat[tip_body].reshape(3, 3).T @ m.opt.gravity
        inertia[0].append(wrenches[1][0] - t.force_tip_n)
        inertia[1].append(-tip_mass * (acc[3:] + gravity_local))  # cacc holds a - g
    ideal, true_ft, noisy_ft = (np.array(p) for p in points)
    return Run(truth, ideal, true_ft, noisy_ft, float(np.ptp(stage)), other,
               np.array(inertia[0]), np.array(inertia[1]))


@pytest.fixture(scope="module")
def runs() -> dict[tuple, Run]:
    return {case: press_and_hold(*case) for case in CASES}


def test_ft_site_and_tip_geom_frames_agree_with_the_ics_convention():
    """{E} (the ellipsoid's own frame) = sensor frame shifted by TipEllipsoid.centre_mm."""
    plant = FingerMujocoPlant("smooth_plate")
    tip = TipEllipsoid()
    for keyframe in ("hover", "touch"):
        plant.set_start(FingerStart(keyframe))
        plant.reset()
        pos, rot = ft_site_in_tip_frame(plant.truth.model, plant.truth.data)
        np.testing.assert_allclose(pos, -np.array(tip.centre_mm), atol=1e-9)
        np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(plant.model.geom("finger_tip_geom").size * 1e3, tip.semi_axes_mm)


def test_scenarios_cover_the_tip_slide_and_touch_only_with_the_tip(runs):
    yz = np.concatenate([r.surface()[:, 1:] for r in runs.values()])
    assert np.ptp(yz[:, 0]) > 10.0 and np.ptp(yz[:, 1]) > 8.0  # y_e 2-15 mm, z_e 0.5-9.4 mm
    for case, r in runs.items():
        assert len(r.truth) > 100, case  # held in contact above 0.2 N most of the 2.6 s
        assert r.stage_travel_m > 2e-3, case  # the guide slid the object under the tip
        assert r.other_contacts == 0, case  # no link touched the object (F/T sees it all)
    counts = [t.count for t in runs[("rough_plate", 0.3, 0.003)].truth]
    assert max(counts) >= 3  # several ridges at once: the multi-contact case


def test_ics_on_the_contact_wrench_is_the_witness_point_shifted_by_friction(runs):
    """The contact model, without the sensor: ICS = surface point - (|dist|/2) f_t / f_n.

    A single contact: exact but for the tip's curvature over the 0.2-0.4 mm shift
    (bound 0.02 mm). Several ridges of the rough plate: the resultant's line of action
    is not the mean contact's (normals differ by up to 25 deg): bound 0.25 mm.
    """
    for (obj, *_), r in ((c, runs[c]) for c in CASES):
        residual = np.linalg.norm(r.ideal - (r.surface() + r.friction_shift()), axis=1)
        assert residual.max() < (0.25 if obj == "rough_plate" else 0.02), (obj, residual.max())


def test_noise_free_ft_differs_from_the_contacts_only_by_the_tips_inertia(runs):
    """The F/T sits between link 2 and the 5 g tip: it reads the contact force minus
    m_tip a_tip (the plant removes the weight). Mostly a few mN; on a ridge impact tens
    of mN (a few percent of the periods)."""
    for case, r in runs.items():
        np.testing.assert_allclose(r.ft_minus_contact_n, r.minus_m_a_n, atol=1e-7, err_msg=str(case))
    quasi = np.concatenate([r.quasi_static() for r in runs.values()])
    assert quasi.mean() > 0.9, quasi.mean()


def test_noise_free_ft_error_is_well_under_a_millimetre(runs):
    """Noise-free F/T, quasi-static periods: the friction shift (half of a <= 1.7 mm depth
    x |f_t|/|f_n| <= mu <= 0.6: <= 0.5 mm, about 0.2 mm on average) plus <= 2 % of
    inertial force on a ~16 mm lever (<= 0.3 mm): max < 0.75 mm, mean < 0.3 mm. All
    periods, impacts included: max < 2 mm (the 5 g tip at up to ~30 m/s^2)."""
    quasi, every = [], []
    for r in runs.values():
        err = np.linalg.norm(r.true_ft - r.surface(), axis=1)
        quasi.append(err[r.quasi_static()])
        every.append(err)
    quasi, every = np.concatenate(quasi), np.concatenate(every)
    assert quasi.max() < 0.75 and quasi.mean() < 0.3, (quasi.mean(), quasi.max())
    assert every.max() < 2.0, every.max()


def test_mid_penetration_point_is_the_wrong_reference(runs):
    """contact.pos is half a depth inside the tip; ICS's point is on S(p) = 0."""
    for case, r in runs.items():
        to_mid = np.linalg.norm(r.ideal - r.mid(), axis=1)
        to_surface = np.linalg.norm(r.ideal - r.surface(), axis=1)
        half_depth = np.array([t.penetration_mm for t in r.truth]) / 2.0
        assert np.mean(to_surface) < 0.6 * np.mean(to_mid), case
        assert np.all(to_mid > 0.8 * half_depth), case  # at least the half depth away


def test_noisy_ft_error_bound(runs):
    """Nano17-like frame (noise 0.003 N / 1.5e-5 N m, 1/160 N and 1/32 N mm counts, 50 Hz
    filter), quasi-static periods. Bounds for the worst case of one DAQ sample per period
    (averaging `FtSensorParams.samples_per_period` samples only shrinks the noise): a
    force error of ~0.0035 N per axis moves the line of action by |p| df / |f|, about
    0.3 mm at 0.2 N with a 16 mm lever (plus 0.09 mm from the 0.0175 N mm torque error);
    3 SD plus the 0.5 mm friction shift: < 1.6 mm. Mean, mostly at 0.5 N (noise ~0.15 mm)
    plus the ~0.2 mm mean friction shift: < 0.45 mm."""
    errors = np.concatenate([np.linalg.norm(r.noisy_ft - r.surface(), axis=1)[r.quasi_static()]
                             for r in runs.values()])
    assert errors.max() < 1.6 and errors.mean() < 0.45, (errors.mean(), errors.max())
