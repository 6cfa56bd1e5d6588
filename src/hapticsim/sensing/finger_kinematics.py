"""Planar 2-DoF contact-sensing finger: forward kinematics (Eq. 2-6), Jacobian, inverse kinematics.

Eq. 2-6 of the exploration paper give the contact point in the base frame {O}(X_O, Y_O):

    P_now = T1 T2 T3 R1,   T1 = Rot(theta_1) Trans(l1, 0) after a base offset (0, l0),
                           T2 = Rot(theta_2) Trans(l2, 0),
                           T3 = Trans(y_e, -(l3 + z_e)),  R1 = [0, 0, 0, 1]^T,

i.e. P = (0, l0) + l1 u(theta_1) + l2 u(theta_12) + R(theta_12) [y_e, -(l3 + z_e)],
with u(a) = [cos a, sin a], theta_12 = theta_1 + theta_2 (Table 2). (The paper writes
Eq. 2 as "P_c^E . [T1 T2 T3] . R1"; the contact point enters through T3.) So the tip frame
{E}(Y_E, Z_E) has its origin, the ellipsoid centre, l3 below the end of link 2 (along
-y of link 2), with Y_E along link 2 and Z_E pointing away from it; [y_e, z_e] is the
contact point in {E}, the last two entries of `ContactEstimate.point_tip_mm`.

Dimensions (our choice; the paper gives no numbers): l0 = 10 mm (joint 1 above the base
origin), l1 = l2 = 50 mm, l3 = 10 mm, joint 1 in [-90, 90] deg (the paper's baffles stop
the joints at 90 deg), joint 2 in [-135, 0] deg (flexion negative). On a flat plate at
Y_O = -35 mm (45 mm below joint 1), touched by the outer half of the tip (z_e > 0), the
contact point can travel about 62 mm along X_O (58 mm at -40 mm): the paper's "average
travelling length of 60 mm" (Sec. 4.4); see `flat_surface_travel_mm`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "FingerGeometry",
    "rotate",
    "forward_kinematics",
    "jacobian",
    "ik_solutions",
    "inverse_kinematics",
    "tip_vector_to_base",
    "base_vector_to_tip",
    "flat_surface_contact",
    "flat_surface_travel_mm",
]


@dataclass(frozen=True)
class FingerGeometry:
    """Link lengths of Eq. 3-5 [mm] and joint ranges [rad] of the 2-DoF finger.

    Attributes:
        l0_mm: height of joint 1 above the base origin (the l0 of Eq. 3).
        l1_mm, l2_mm: lengths of links 1 and 2.
        l3_mm: offset from the end of link 2 to the ellipsoid centre, along -y of link 2.
        theta1_range_rad, theta2_range_rad: joint ranges (lower, upper).
    """

    l0_mm: float = 10.0
    l1_mm: float = 50.0
    l2_mm: float = 50.0
    l3_mm: float = 10.0
    theta1_range_rad: tuple[float, float] = (-math.pi / 2, math.pi / 2)
    theta2_range_rad: tuple[float, float] = (-3.0 * math.pi / 4, 0.0)

    def __post_init__(self) -> None:
        for name in ("l0_mm", "l1_mm", "l2_mm", "l3_mm"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"FingerGeometry.{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"FingerGeometry.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("l1_mm", "l2_mm"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"FingerGeometry.{name} must be > 0 mm, got {getattr(self, name)}")
        if self.l3_mm < 0.0:
            raise ValueError(f"FingerGeometry.l3_mm must be >= 0 mm, got {self.l3_mm}")
        for name in ("theta1_range_rad", "theta2_range_rad"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"FingerGeometry.{name} must be (lower, upper), lower < upper")
            object.__setattr__(self, name, (lo, hi))

    def within_limits(self, theta_rad: np.ndarray, tol_rad: float = 1e-9) -> bool:
        """True when both joint angles lie in their ranges (to tol_rad)."""
        t1, t2 = np.asarray(theta_rad, dtype=np.float64)
        (a1, b1), (a2, b2) = self.theta1_range_rad, self.theta2_range_rad
        return bool(a1 - tol_rad <= t1 <= b1 + tol_rad and a2 - tol_rad <= t2 <= b2 + tol_rad)


#: The documented default finger (frozen, so one shared instance is safe).
_DEFAULT = FingerGeometry()


def rotate(angle_rad: np.ndarray | float, v: np.ndarray) -> np.ndarray:
    """R(angle) v for planar vectors v (..., 2)."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    v = np.asarray(v, dtype=np.float64)
    return np.stack((c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]), axis=-1)


def _split(theta_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    theta = np.asarray(theta_rad, dtype=np.float64)
    if theta.shape[-1:] != (2,):
        raise ValueError(
            f"theta_rad must have shape (..., 2) (theta_1, theta_2), got {theta.shape}"
        )
    return theta[..., 0], theta[..., 1]


def _tip_offset(geometry: FingerGeometry, contact_tip_mm: np.ndarray) -> np.ndarray:
    """[l2 + y_e, -(l3 + z_e)]: link 2 plus T3 of Eq. 5, in the link-2 frame (..., 2)."""
    c = np.asarray(contact_tip_mm, dtype=np.float64)
    if c.shape[-1:] != (2,):
        raise ValueError(f"contact_tip_mm must be (..., 2) = (y_e, z_e) in {{E}}, got {c.shape}")
    return np.stack((geometry.l2_mm + c[..., 0], -(geometry.l3_mm + c[..., 1])), axis=-1)


def forward_kinematics(
    theta_rad: np.ndarray, contact_tip_mm: np.ndarray, geometry: FingerGeometry | None = None
) -> np.ndarray:
    """P_now of Eq. 2-6 of the exploration paper [mm], shape (..., 2).

    theta_rad (..., 2) = (theta_1, theta_2); contact_tip_mm (..., 2) = (y_e, z_e) in {E}.
    """
    g = _DEFAULT if geometry is None else geometry
    t1, t2 = _split(theta_rad)
    link1 = g.l1_mm * np.stack((np.cos(t1), np.sin(t1)), axis=-1)
    base = np.array([0.0, g.l0_mm])
    return base + link1 + rotate(t1 + t2, _tip_offset(g, contact_tip_mm))


def jacobian(
    theta_rad: np.ndarray, contact_tip_mm: np.ndarray, geometry: FingerGeometry | None = None
) -> np.ndarray:
    """dP/dtheta [mm/rad] of Eq. 2-6 at a fixed contact point in {E}, shape (..., 2, 2)."""
    g = _DEFAULT if geometry is None else geometry
    t1, t2 = _split(theta_rad)
    r2 = rotate(t1 + t2, _tip_offset(g, contact_tip_mm))  # joint 2 -> contact point
    r1 = g.l1_mm * np.stack((np.cos(t1), np.sin(t1)), axis=-1) + r2  # joint 1 -> contact
    # d/dtheta of R(a) v is R(a + pi/2) v = [-v_y, v_x]
    col1 = np.stack((-r1[..., 1], r1[..., 0]), axis=-1)
    col2 = np.stack((-r2[..., 1], r2[..., 0]), axis=-1)
    return np.stack((col1, col2), axis=-1)


def ik_solutions(
    position_mm: np.ndarray, contact_tip_mm: np.ndarray, geometry: FingerGeometry | None = None
) -> list[np.ndarray]:
    """Both elbow solutions (theta_1, theta_2) [rad] putting (y_e, z_e) at `position_mm`.

    Link 2 and T3 form one rigid link of length L = |[l2 + y_e, l3 + z_e]| at a fixed
    angle phi to link 2, so the 2R law of cosines gives the two solutions (equal at the
    edge of the workspace), angles wrapped into (-pi, pi]. Joint ranges are not checked.
    Raises ValueError when the point is out of reach, giving the reachable distances.
    """
    g = _DEFAULT if geometry is None else geometry
    p = np.asarray(position_mm, dtype=np.float64)
    if p.shape != (2,):
        raise ValueError(f"position_mm must have shape (2,), got {p.shape}")
    offset = _tip_offset(g, contact_tip_mm)
    if offset.shape != (2,):
        raise ValueError("inverse kinematics takes one contact point (y_e, z_e)")
    length = float(np.hypot(*offset))
    phi = math.atan2(offset[1], offset[0])
    q = p - np.array([0.0, g.l0_mm])
    d = float(np.hypot(*q))
    l1 = g.l1_mm
    cos_beta = (d * d - l1 * l1 - length * length) / (2.0 * l1 * length)
    if not -1.0 - 1e-12 <= cos_beta <= 1.0 + 1e-12:
        raise ValueError(
            f"position {p.tolist()} mm is out of reach: its distance from joint 1 is {d:.3f} mm,"
            f" reachable {abs(l1 - length):.3f}..{l1 + length:.3f} mm for this contact point"
        )
    beta = math.acos(min(1.0, max(-1.0, cos_beta)))
    solutions = []
    for b in (beta, -beta):
        t1 = math.atan2(q[1], q[0]) - math.atan2(length * math.sin(b), l1 + length * math.cos(b))
        t2 = b - phi
        solutions.append(
            np.array([math.remainder(t1, 2.0 * math.pi), math.remainder(t2, 2.0 * math.pi)])
        )
    return solutions


def inverse_kinematics(
    position_mm: np.ndarray,
    contact_tip_mm: np.ndarray,
    geometry: FingerGeometry | None = None,
    near_rad: np.ndarray | None = None,
    check_limits: bool = True,
) -> np.ndarray:
    """Joint angles that put the contact point (y_e, z_e) of {E} at `position_mm` (analytic).

    Of the two `ik_solutions`, the one within the joint ranges (when `check_limits`)
    closest to `near_rad` (default: the middle of the ranges; pass the current angles
    to stay on the current elbow branch). Raises ValueError when the point is out of
    reach or no solution is within the ranges; the message gives the ranges and the
    solutions.
    """
    g = _DEFAULT if geometry is None else geometry
    solutions = ik_solutions(position_mm, contact_tip_mm, g)
    if check_limits:
        valid = [s for s in solutions if g.within_limits(s)]
        if not valid:
            raise ValueError(
                f"no solution for {np.asarray(position_mm).tolist()} mm within the joint "
                f"ranges theta1 {g.theta1_range_rad} rad, theta2 {g.theta2_range_rad} rad; "
                f"solutions: {[s.round(4).tolist() for s in solutions]} rad"
            )
    else:
        valid = solutions
    if near_rad is None:
        near = np.array([sum(g.theta1_range_rad) / 2.0, sum(g.theta2_range_rad) / 2.0])
    else:
        near = np.asarray(near_rad, dtype=np.float64)
    return min(valid, key=lambda s: float(np.sum((s - near) ** 2)))


def tip_vector_to_base(theta_rad: np.ndarray, v_tip: np.ndarray) -> np.ndarray:
    """A vector given as (y, z) components in {E} expressed in {O}: R(theta_12) [v_y, -v_z]."""
    t1, t2 = _split(theta_rad)
    v = np.asarray(v_tip, dtype=np.float64)
    return rotate(t1 + t2, np.stack((v[..., 0], -v[..., 1]), axis=-1))


def base_vector_to_tip(theta_rad: np.ndarray, v_base: np.ndarray) -> np.ndarray:
    """Inverse of `tip_vector_to_base`: (y, z) components in {E} of a vector in {O}."""
    t1, t2 = _split(theta_rad)
    w = rotate(-(t1 + t2), v_base)
    return np.stack((w[..., 0], -w[..., 1]), axis=-1)


def _ellipse_point_with_normal(normal_tip: np.ndarray, b_mm: float, c_mm: float) -> np.ndarray:
    """The point (y, z) of the tip's planar section y^2/b^2 + z^2/c^2 = 1 with outward normal n."""
    ny, nz = normal_tip
    scale = math.sqrt((b_mm * ny) ** 2 + (c_mm * nz) ** 2)
    return np.array([b_mm * b_mm * ny / scale, c_mm * c_mm * nz / scale])


def flat_surface_contact(
    theta12_rad: float,
    b_mm: float = 15.0,
    c_mm: float = 9.5,
) -> np.ndarray:
    """(y_e, z_e) where a plate below the finger (outward normal of the tip along -Y_O) touches.

    The tip's section in the finger plane is the ellipse of semi-axes b (along Y_E) and
    c (along Z_E) of Sec. 3.2.
    """
    normal_tip = base_vector_to_tip(np.array([theta12_rad, 0.0]), np.array([0.0, -1.0]))
    return _ellipse_point_with_normal(normal_tip, b_mm, c_mm)


def _flat_surface_samples(
    plate_y_mm: float, geometry: FingerGeometry, b_mm: float, c_mm: float, samples: int
) -> np.ndarray:
    """Feasible (theta_12, x) pairs for a plate at plate_y_mm, shape (K, 2), by theta_12."""
    g = geometry
    out = []
    lo = g.theta1_range_rad[0] + g.theta2_range_rad[0]
    hi = g.theta1_range_rad[1] + g.theta2_range_rad[1]
    for t12 in np.linspace(lo, hi, samples):
        contact = flat_surface_contact(float(t12), b_mm, c_mm)
        if contact[1] <= 0.0:
            continue  # the plate would touch the link side of the tip
        tail = rotate(t12, _tip_offset(g, contact))  # joint 2 -> contact point
        # height: l0 + l1 sin(t1) + tail_y = plate_y
        s = (plate_y_mm - g.l0_mm - tail[1]) / g.l1_mm
        if abs(s) > 1.0:
            continue
        for t1 in (math.asin(s), math.pi - math.asin(s)):
            t1 = math.remainder(t1, 2.0 * math.pi)
            if g.within_limits(np.array([t1, t12 - t1])):
                out.append((float(t12), g.l1_mm * math.cos(t1) + float(tail[0])))
    return np.array(out).reshape(-1, 2)


def flat_surface_travel_mm(
    plate_y_mm: float = -35.0,
    geometry: FingerGeometry | None = None,
    b_mm: float = 15.0,
    c_mm: float = 9.5,
    samples: int = 721,
) -> tuple[float, float]:
    """The x-range [mm] the contact point can cover on a plate at Y_O = plate_y_mm.

    For each orientation theta_12 the contact point on the tip is fixed by the plate's
    normal (it must lie on the outer half of the tip, z_e > 0), and theta_1 follows from
    the contact point's height; the feasible (within-range) orientations give the
    x-range (min, max). Sampled in theta_12.
    """
    g = _DEFAULT if geometry is None else geometry
    pairs = _flat_surface_samples(plate_y_mm, g, b_mm, c_mm, samples)
    if pairs.size == 0:
        raise ValueError(f"the finger cannot touch a plate at y = {plate_y_mm} mm")
    return float(pairs[:, 1].min()), float(pairs[:, 1].max())
