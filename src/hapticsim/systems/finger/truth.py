"""MuJoCo's true fingertip contact, in the ICS tip frame {E}: the reference ICS is checked against.

The intrinsic contact sensor (`sensing/ics.py`) solves Eq. 1 of the exploration paper for
a *point* contact on the *surface* of the rigid ellipsoid tip S(p) = 0. MuJoCo's contacts
are neither: the tip sinks into the object (about 1.5 mm at 0.5 N on a rigid plate with the
soft-start impedance of `assets/finger2dof_mjcf`), and each `data.contact[i].pos` is the
**middle of the penetration**, half a depth inside the tip, where MuJoCo applies that
contact's force to both bodies. So there are two "true" points:

  * `point_mid_mm`: the force-weighted mean of `contact.pos` (where the force acts);
  * `point_surface_mm`: the force-weighted mean of the tip-side witness points
    `pos + |dist|/2 n_out` (n_out = the tip's outward normal there, i.e. MuJoCo's contact
    normal when the tip is geom1 and its negative when the tip is geom2: MuJoCo orders a
    pair by geom type, so the tip (ellipsoid) is geom1 against a box or cylinder but
    geom2 against a sphere or capsule). This is the point of the tip's undeformed
    surface that touches the object: the paper's P_c^E = [x_e, y_e, z_e] (Sec. 3.2).

What ICS returns, for one contact: the F/T wrench is a force f applied at `pos`, so Eq. 1
finds where f's line of action through `pos` enters the ellipsoid. Without friction that
line runs along n_out and enters exactly at the witness point (the collider puts `pos`
on the segment between the witness points, along the normal), so ICS = `point_surface_mm`.
With friction the line is tilted by the friction angle: going back out along -f from
`pos`, it crosses the surface after |dist|/2 along n_out and (|dist|/2) |f_t| / |f_n|
along the tangent, *against* the friction force f_t on the tip. So ICS lies
(|dist|/2) |f_t| / |f_n| from the witness point, up to (|dist|/2) mu when sliding: about
0.37 mm for a 1.5 mm deep contact sliding on the smooth plate (mu = 0.5). ICS is never
near `point_mid_mm`: that point is |dist|/2 inside the surface and S(p) = 0 is a
constraint of Eq. 1. Several contacts (the rough plate's ridges) sum to one wrench; ICS
then returns the entry point of the resultant's line of action (the normal-torque term
k grad S of Eq. 1 absorbs what is left), which is near, not at, the force-weighted mean:
`spread_mm` says how far apart the contacts are.

Measured over explorations of FingerExplore-v0 at F_d = 0.5 N
(`benchmarks/finger_ics_accuracy.py`, noise-free F/T, mean / max over ~2000 periods per
object): smooth rigid objects 0.21 mm (bulb, bottle; mu = 0.3) to 0.40 mm (cup, mu =
0.6), max < 0.5 mm, all of it the friction shift; the black-rubber plate (mu = 1.2)
0.71 mm; patterned and multi-contact objects 0.28-0.37 mm, max 0.6-1.5 mm (the concave
pattern's groove edges); soft objects, where the tip sinks 2.8-4.2 mm, 0.77-1.06 mm /
1.2-1.45 mm. The distance to `contact.pos` is 0.73-0.85 mm on rigid objects (about
|dist|/2) and up to 2.3 mm on the sponge. A second, smaller term is the tip's inertia:
the F/T site reads the contact force less m_tip a_tip (5 g), which matters only in
impacts (a few periods on the rough plate's ridges; once 1.7 mm on the rubber plate).

Frames: {E} is the tip geom's own frame (`finger_tip_geom`: origin at the ellipsoid
centre, axes along its semi-axes a, b, c = x, y, z), in mm. `ContactEstimate.point_tip_mm`
is meant to be the same thing: the sensor-frame point less `TipEllipsoid.centre_mm`.
That holds only if the F/T site's axes are the geom's and the site sits at
-centre_mm in the geom frame; `ft_site_in_tip_frame` returns that pose so a test can
check it (the shipped MJCF: identity axes, site at (0, 0, -5) mm).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["TipContact", "TipContactProbe", "ft_site_in_tip_frame"]

_MM = 1000.0


@dataclass(frozen=True)
class TipContact:
    """The fingertip's contacts at one instant, reduced to one point, in {E} [mm].

    Attributes:
        count: contacts of the tip geom with a positive normal force.
        normal_force_n: sum of their normal forces [N].
        tangential_force_n: magnitude of the summed friction forces on the tip [N].
        force_tip_n: (3,) total force the environment applies to the tip, {E} axes [N].
        torque_centre_n_mm: (3,) moment of the contact forces (applied at each
            `contact.pos`, plus any torsional/rolling torque) about the ellipsoid centre,
            {E} axes [N mm]: with `force_tip_n`, the wrench an ideal F/T sensor would read
            (see `wrench_about`).
        point_mid_mm: (3,) force-weighted mean of `contact.pos` (mid-penetration).
        point_surface_mm: (3,) force-weighted mean of the tip-side witness points (on the
            undeformed tip surface); the reference for ICS.
        normal_tip: (3,) force-weighted mean outward normal of the tip (unit), {E}.
        penetration_mm: force-weighted mean penetration depth -dist (>= 0 when touching).
        spread_mm: largest distance of one contact's surface point from
            `point_surface_mm` (0 for a single contact).
        other_contacts: contacts between the object and finger geoms other than the tip
            (a link touching the object: its force bypasses the F/T sensor).
    """

    count: int
    normal_force_n: float
    tangential_force_n: float
    force_tip_n: np.ndarray
    torque_centre_n_mm: np.ndarray
    point_mid_mm: np.ndarray
    point_surface_mm: np.ndarray
    normal_tip: np.ndarray
    penetration_mm: float
    spread_mm: float
    other_contacts: int

    def wrench_about(self, origin_tip_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(force [N], torque [N m]) of the contacts about a point given in {E} [mm], {E} axes.

        With origin = the F/T site (`ft_site_in_tip_frame`, (0, 0, -5) mm) this is the
        reading of an ideal, massless F/T sensor in the ICS convention (environment on
        the tip, Eq. 1 of the exploration paper): m_o = m_c + (c - o) x f with c = 0.
        """
        o = np.asarray(origin_tip_mm, dtype=np.float64)
        return self.force_tip_n.copy(), (self.torque_centre_n_mm - np.cross(o, self.force_tip_n)) / _MM


def ft_site_in_tip_frame(model: mujoco.MjModel, data: mujoco.MjData, tip_geom: str = "finger_tip_geom",
                         site: str = "finger_tip_ft") -> tuple[np.ndarray, np.ndarray]:
    """(position [mm], rotation) of the F/T site in {E}; needs kinematics computed in `data`."""
    g, s = model.geom(tip_geom).id, model.site(site).id
    rot_g = data.geom_xmat[g].reshape(3, 3)
    pos = rot_g.T @ (data.site_xpos[s] - data.geom_xpos[g]) * _MM
    return pos, rot_g.T @ data.site_xmat[s].reshape(3, 3)


class TipContactProbe:
    """Reads the tip's contacts from `data.contact` (after `mj_step` or `mj_forward`).

    Args:
        model: a finger scene (`assets/finger2dof_mjcf/scene_<object>.xml`).
        tip_geom: the ellipsoid tip geom.
        object_body: the body whose geoms count as the object (and, with other finger
            geoms, as `other_contacts`).
    """

    def __init__(self, model: mujoco.MjModel, tip_geom: str = "finger_tip_geom",
                 object_body: str = "object") -> None:
        self.model = model
        self.tip = int(model.geom(tip_geom).id)
        obj = int(model.body(object_body).id)
        self._object_geoms = frozenset(int(i) for i in np.flatnonzero(model.geom_bodyid == obj))
        base = int(model.body("finger_base").id)
        finger = [b for b in range(model.nbody) if self._descends(b, base)]
        self._finger_geoms = frozenset(int(i) for i in np.flatnonzero(np.isin(model.geom_bodyid, finger)))
        self._f6 = np.zeros(6)

    def _descends(self, body: int, ancestor: int) -> bool:
        while body != ancestor and body != 0:
            body = int(self.model.body_parentid[body])
        return body == ancestor

    def read(self, data: mujoco.MjData) -> TipContact | None:
        """The tip's contact reduced to one point, or None when no contact pushes on the tip."""
        m, tip = self.model, self.tip
        rot = data.geom_xmat[tip].reshape(3, 3)
        centre = data.geom_xpos[tip]
        weights, mids, surfaces, normals, depths = [], [], [], [], []
        force_world = np.zeros(3)
        torque_world = np.zeros(3)  # about the ellipsoid centre [N m]
        other = 0
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if tip not in (g1, g2):
                if (g1 in self._object_geoms and g2 in self._finger_geoms) or (
                        g2 in self._object_geoms and g1 in self._finger_geoms):
                    other += 1
                continue
            if c.efc_address < 0:  # excluded or beyond the margin: no force
                continue
            mujoco.mj_contactForce(m, data, i, self._f6)
            fn = float(self._f6[0])
            if fn <= 0.0:
                continue
            frame = c.frame.reshape(3, 3)  # rows: normal (geom1 -> geom2), tangent 1, tangent 2
            on_geom2 = frame.T @ self._f6[:3]  # the contact force acts on geom2 along +normal
            sign = 1.0 if g1 == tip else -1.0  # n_out: from the tip towards the object
            n_out = sign * frame[0]
            on_tip = -sign * on_geom2  # the force on the tip
            force_world += on_tip
            torque_world += np.cross(c.pos - centre, on_tip) - sign * (frame.T @ self._f6[3:])
            mids.append(c.pos.copy())
            surfaces.append(c.pos - 0.5 * c.dist * n_out)
            normals.append(n_out)
            depths.append(-float(c.dist))
            weights.append(fn)
        if not weights:
            return None
        w = np.asarray(weights)
        w_unit = w / w.sum()

        def to_tip(points: list[np.ndarray]) -> np.ndarray:
            return (np.asarray(points) - centre) @ rot * _MM  # rows: R^T (p - c)

        surf = to_tip(surfaces)
        point_surface = w_unit @ surf
        n = (w_unit @ np.asarray(normals)) @ rot
        n /= np.linalg.norm(n)
        force_tip = rot.T @ force_world
        fn_total = float(w.sum())
        tangential = force_tip - float(force_tip @ n) * n
        return TipContact(
            count=len(weights),
            normal_force_n=fn_total,
            tangential_force_n=float(np.linalg.norm(tangential)),
            force_tip_n=force_tip,
            torque_centre_n_mm=rot.T @ torque_world * _MM,
            point_mid_mm=w_unit @ to_tip(mids),
            point_surface_mm=point_surface,
            normal_tip=n,
            penetration_mm=float(w_unit @ np.asarray(depths)) * _MM,
            spread_mm=float(np.max(np.linalg.norm(surf - point_surface, axis=1))),
            other_contacts=other,
        )
