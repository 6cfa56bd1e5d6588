"""Intrinsic contact sensing (ICS): the contact point on an ellipsoid tip from a 6-axis F/T reading.

Eq. 1 of the exploration paper (after Liu et al. 2015, Bicchi et al. 1993): for a contact
force f applied at the point p of the tip surface S(p) = 0, with a torque about the
surface normal (a soft-finger contact), the moment read at the sensor origin is
m = p x f + k grad S(p). The unknowns x = [p, k] solve

    g(x) = [ k dS/dp + p x f - m ;  S(p) ] = 0          (Eq. 1 of the exploration paper)

(the paper's third row prints "- f_y z_e + f_y x_e"; the cross product's z component is
x f_y - y f_x, which is what we solve). S is the ellipsoid
((x - o_x)/a)^2 + ((y - o_y)/b)^2 + ((z - o_z)/c)^2 - 1 with semi-axes a = b = 15 mm,
c = 9.5 mm along the sensor axes (Sec. 3.2) and centre o in the sensor frame.

Conventions: f [N] is the force the environment applies to the tip and m [N m] its
moment about the sensor origin, both in the sensor frame (tare the tip's weight first:
see FACTS-mujoco-contact.md). Lengths are in mm, as in the paper. A line of action
crosses the ellipsoid twice; the physical contact is where the force pushes *into* the
tip, f . n < 0 for the outward normal n.

Solver: Levenberg-Marquardt (the paper's method), MINPACK's lmder through
`scipy.optimize.leastsq` or `scipy.optimize.least_squares(method="lm")` (same code, same
answer; leastsq has less overhead), with the analytic Jacobian. Starts: the first call,
and any call whose warm start lands on the other root, starts from the entry point of the
force's line of action with k = 0 (exact for a contact without normal torque); later
calls are warm-started from the previous solution: its k and, for the point, the line of
action of the moment less the previous normal torque (`warm_guess`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares, leastsq

__all__ = [
    "SOLVERS",
    "TipEllipsoid",
    "ContactEstimate",
    "IntrinsicContactSensor",
    "wrench_from_contact",
]

#: N m -> N mm.
_MM_PER_M = 1000.0
#: LM's tolerances on the cost and the gradient (the step tolerance xtol is an argument).
_FTOL = 1e-12
_GTOL = 1e-12
#: The two front ends of MINPACK's lmder that `IntrinsicContactSensor` can call.
SOLVERS: tuple[str, ...] = ("leastsq", "least_squares")


def _vec3(name: str, value: object) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=np.float64).ravel()
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class TipEllipsoid:
    """The tip surface in the sensor frame: axis-aligned ellipsoid.

    Attributes:
        semi_axes_mm: (a, b, c) along the sensor x, y, z axes; the paper's 15, 15, 9.5 mm.
        centre_mm: ellipsoid centre in the sensor frame. Default (0, 0, 5): the sensing
            origin sits 5 mm behind the centre along -z, inside the tip, towards the finger
            link (our choice; the paper does not give it). An off-centre origin makes the
            torque informative even for forces through the centre.
    """

    semi_axes_mm: tuple[float, float, float] = (15.0, 15.0, 9.5)
    centre_mm: tuple[float, float, float] = (0.0, 0.0, 5.0)

    def __post_init__(self) -> None:
        axes = _vec3("semi_axes_mm", self.semi_axes_mm)
        if min(axes) <= 0.0:
            raise ValueError(f"semi_axes_mm must all be > 0, got {axes}")
        object.__setattr__(self, "semi_axes_mm", axes)
        object.__setattr__(self, "centre_mm", _vec3("centre_mm", self.centre_mm))

    def surface(self, point_mm: np.ndarray) -> np.ndarray:
        """S(p) of Eq. 1: 0 on the surface, < 0 inside; broadcasts over (..., 3)."""
        d = (np.asarray(point_mm, dtype=np.float64) - self.centre_mm) / self.semi_axes_mm
        return np.sum(d * d, axis=-1) - 1.0

    def gradient(self, point_mm: np.ndarray) -> np.ndarray:
        """grad S(p) [1/mm], (..., 3)."""
        axes = np.asarray(self.semi_axes_mm)
        return 2.0 * (np.asarray(point_mm, dtype=np.float64) - self.centre_mm) / (axes * axes)

    def normal(self, point_mm: np.ndarray) -> np.ndarray:
        """Outward unit normal at a surface point, (..., 3)."""
        g = self.gradient(point_mm)
        return g / np.linalg.norm(g, axis=-1, keepdims=True)

    def point_at(self, direction: np.ndarray) -> np.ndarray:
        """The surface point along `direction` from the centre (radial projection), (..., 3)."""
        d = np.asarray(direction, dtype=np.float64)
        scale = np.sqrt(np.sum((d / self.semi_axes_mm) ** 2, axis=-1, keepdims=True))
        return np.asarray(self.centre_mm) + d / scale


def wrench_from_contact(
    tip: TipEllipsoid, point_mm: np.ndarray, force_n: np.ndarray, normal_torque_n_mm: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """The F/T reading (force [N], torque [N m]) for a contact at `point_mm` (Eq. 1 forward).

    `normal_torque_n_mm` is the soft-finger torque about the outward normal (k |grad S|).
    For tests and for checking a simulator's sensor against the model.
    """
    p = np.asarray(point_mm, dtype=np.float64)
    f = np.asarray(force_n, dtype=np.float64)
    m_n_mm = np.cross(p, f) + normal_torque_n_mm * tip.normal(p)
    return f.copy(), m_n_mm / _MM_PER_M


@dataclass(frozen=True)
class ContactEstimate:
    """One ICS solution (Sec. 3.2); points in mm in the sensor frame unless stated.

    Attributes:
        point_mm: contact point p in the sensor frame.
        point_tip_mm: the same point relative to the ellipsoid centre, i.e. [x_e, y_e, z_e]
            of the tip frame {E} used by the forward kinematics (Eq. 2-6).
        k: the scalar k of Eq. 1 [N mm^2] (k grad S is the torque about the normal).
        normal: outward unit normal n at p.
        normal_force_n: -f . n, >= 0 for a valid contact (the pressing force).
        tangential_force_n: f - (f . n) n, the friction force in the sensor frame [N].
        normal_torque_n_mm: k |grad S|, the torque about n.
        residual: |g(x)| at the solution (torque rows [N mm] and the S row scaled by
            |f| max(a, b, c), also N mm).
        nfev: residual evaluations LM used (all attempts together).
        warm_started: whether the accepted solution came from the previous one.
    """

    point_mm: np.ndarray
    point_tip_mm: np.ndarray
    k: float
    normal: np.ndarray
    normal_force_n: float
    tangential_force_n: np.ndarray
    normal_torque_n_mm: float
    residual: float
    nfev: int
    warm_started: bool


class IntrinsicContactSensor:
    """Solves Eq. 1 for the contact point each control period, warm-started.

    ``estimate(force_n, torque_n_m)`` returns a `ContactEstimate`, or None when
    |f| < min_force_n (no contact to locate: the torque is then mostly noise). A solution
    is accepted when f . n < 0 and |S(p)| < 1e-6; if neither start gives one, ValueError.

    Arguments:
        tip: the ellipsoid (default: the paper's 15/15/9.5 mm with our centre offset).
        min_force_n: below this |f| no estimate is made (default 0.02 N, ~3 counts of the
            Nano17's 1/160 N resolution; our choice).
        xtol: LM step tolerance (relative), default 1e-10.
        solver: "leastsq" (default) or "least_squares": both run MINPACK's lmder (the
            Levenberg-Marquardt code `least_squares(method="lm")` wraps) with the same
            tolerances and give the same answer; `leastsq` skips least_squares' input
            checking, about 3-4x less time per call here.
    """

    def __init__(
        self,
        tip: TipEllipsoid | None = None,
        min_force_n: float = 0.02,
        xtol: float = 1e-10,
        solver: str = "leastsq",
    ) -> None:
        self.tip = TipEllipsoid() if tip is None else tip
        if not isinstance(self.tip, TipEllipsoid):
            raise TypeError(f"tip must be TipEllipsoid, got {type(self.tip).__name__}")
        if not (math.isfinite(min_force_n) and min_force_n > 0.0):
            raise ValueError(f"min_force_n must be > 0 N, got {min_force_n!r}")
        if not (math.isfinite(xtol) and 0.0 < xtol < 1e-2):
            raise ValueError(f"xtol must be in (0, 0.01), got {xtol!r}")
        if solver not in SOLVERS:
            raise ValueError(f"unknown solver {solver!r}; valid: {SOLVERS}")
        self.solver = solver
        self.min_force_n = float(min_force_n)
        self.xtol = float(xtol)
        self._centre = np.asarray(self.tip.centre_mm)
        axes = np.asarray(self.tip.semi_axes_mm)
        self._inv_axes2 = 1.0 / (axes * axes)
        self._o = self._centre.tolist()
        self._ia2 = self._inv_axes2.tolist()
        self._scale_len = float(axes.max())
        self.reset()

    def reset(self) -> None:
        """Forget the warm start (e.g. after contact is lost)."""
        self._previous: np.ndarray | None = None

    # ----- Eq. 1 and its Jacobian (scalar arithmetic: np.cross costs more than LM) ----
    def _residual(self, x: np.ndarray, f: np.ndarray, m_n_mm: np.ndarray) -> np.ndarray:
        """g(x) of Eq. 1, the S row scaled by |f| max(a, b, c) so all rows are N mm."""
        x0, x1, x2, k = x.tolist()
        fx, fy, fz = self._f
        mx, my, mz = self._m
        ox, oy, oz = self._o
        ix, iy, iz = self._ia2
        dx, dy, dz = x0 - ox, x1 - oy, x2 - oz
        return np.array(
            [
                2.0 * k * dx * ix + x1 * fz - x2 * fy - mx,
                2.0 * k * dy * iy + x2 * fx - x0 * fz - my,
                2.0 * k * dz * iz + x0 * fy - x1 * fx - mz,
                (dx * dx * ix + dy * dy * iy + dz * dz * iz - 1.0) * self._row_scale,
            ]
        )

    def _jacobian(self, x: np.ndarray, f: np.ndarray, m_n_mm: np.ndarray) -> np.ndarray:
        x0, x1, x2, k = x.tolist()
        fx, fy, fz = self._f
        ox, oy, oz = self._o
        ix, iy, iz = self._ia2
        gx, gy, gz = 2.0 * (x0 - ox) * ix, 2.0 * (x1 - oy) * iy, 2.0 * (x2 - oz) * iz
        s = self._row_scale
        # d(p x f)/dp = -[f]x ; d(k grad S)/dp = 2 k diag(1/axes^2)
        return np.array(
            [
                [2.0 * k * ix, fz, -fy, gx],
                [-fz, 2.0 * k * iy, fx, gy],
                [fy, -fx, 2.0 * k * iz, gz],
                [gx * s, gy * s, gz * s, 0.0],
            ]
        )

    # ----- starting point --------------------------------------------------------------
    def line_of_action_guess(self, f: np.ndarray, m_n_mm: np.ndarray) -> np.ndarray:
        """x0 = [p0, k0]: where the force's line of action enters the ellipsoid, k0 = 0.

        The line p = f x m / |f|^2 + lambda f (exact when there is no normal torque) meets
        S = 0 at two lambdas; the smaller is where f points inward. If the line misses the
        ellipsoid (noise), its closest approach is projected radially onto the surface.
        """
        fx, fy, fz = (float(v) for v in f)
        mx, my, mz = (float(v) for v in m_n_mm)
        ff = fx * fx + fy * fy + fz * fz
        p0 = ((fy * mz - fz * my) / ff, (fz * mx - fx * mz) / ff, (fx * my - fy * mx) / ff)
        ax, ay, az = self.tip.semi_axes_mm
        ox, oy, oz = self._o
        d = ((p0[0] - ox) / ax, (p0[1] - oy) / ay, (p0[2] - oz) / az)
        g = (fx / ax, fy / ay, fz / az)
        qa = g[0] * g[0] + g[1] * g[1] + g[2] * g[2]
        qb = 2.0 * (d[0] * g[0] + d[1] * g[1] + d[2] * g[2])
        qc = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - 1.0
        disc = qb * qb - 4.0 * qa * qc
        x0 = np.zeros(4)
        if disc >= 0.0:
            lam = (-qb - math.sqrt(disc)) / (2.0 * qa)
            x0[:3] = (p0[0] + lam * fx, p0[1] + lam * fy, p0[2] + lam * fz)
        else:
            lam = -qb / (2.0 * qa)
            closest = np.array(
                [p0[0] + lam * fx - ox, p0[1] + lam * fy - oy, p0[2] + lam * fz - oz]
            )
            x0[:3] = self.tip.point_at(closest)
        return x0

    def warm_guess(self, f: np.ndarray, m_n_mm: np.ndarray) -> np.ndarray:
        """x0 from the previous solution x_prev = [p_prev, k_prev].

        The previous normal torque k_prev grad S(p_prev) is taken off the new moment,
        and the line of action of the remainder gives the new point, with k = k_prev:
        exact when the contact keeps its normal torque and normal direction, and far
        closer than p_prev itself once the contact has slid (LM then needs 1-2
        evaluations instead of 4-5).
        """
        assert self._previous is not None
        p_prev, k_prev = self._previous[:3], self._previous[3]
        grad = 2.0 * (p_prev - self._centre) * self._inv_axes2
        x0 = self.line_of_action_guess(f, m_n_mm - k_prev * grad)
        x0[3] = k_prev
        return x0

    # ----- solve -----------------------------------------------------------------------
    def _solve(self, x0: np.ndarray, f: np.ndarray, m_n_mm: np.ndarray) -> tuple[np.ndarray, int]:
        """LM from x0; returns (x, residual evaluations)."""
        if self.solver == "least_squares":
            result = least_squares(
                self._residual,
                x0,
                jac=self._jacobian,
                method="lm",
                args=(f, m_n_mm),
                xtol=self.xtol,
                ftol=_FTOL,
                gtol=_GTOL,
            )
            return result.x, int(result.nfev)
        x, _, info, _, _ = leastsq(
            self._residual,
            x0,
            args=(f, m_n_mm),
            Dfun=self._jacobian,
            full_output=True,
            xtol=self.xtol,
            ftol=_FTOL,
            gtol=_GTOL,
        )
        return x, int(info["nfev"])

    def _acceptable(self, x: np.ndarray, f: np.ndarray) -> bool:
        d = x[:3] - self._centre
        on_surface = abs(float(np.dot(d * d, self._inv_axes2)) - 1.0) < 1e-6
        return bool(on_surface and np.dot(f, 2.0 * d * self._inv_axes2) < 0.0)

    def estimate(self, force_n: np.ndarray, torque_n_m: np.ndarray) -> ContactEstimate | None:
        """Contact point and forces from one F/T reading (sensor frame; see module docstring)."""
        f = np.asarray(force_n, dtype=np.float64)
        m = np.asarray(torque_n_m, dtype=np.float64)
        if f.shape != (3,) or m.shape != (3,):
            raise ValueError(
                f"force_n and torque_n_m must have shape (3,), got {f.shape} and {m.shape}"
            )
        self._f = f.tolist()
        m_n_mm = m * _MM_PER_M
        self._m = m_n_mm.tolist()
        if not all(math.isfinite(v) for v in self._f + self._m):
            raise ValueError(f"force_n and torque_n_m must be finite, got {f} and {m}")
        magnitude = math.sqrt(sum(v * v for v in self._f))
        if magnitude < self.min_force_n:
            return None
        self._row_scale = magnitude * self._scale_len
        nfev = 0
        warm = self._previous is not None
        x = None
        if warm:
            x, used = self._solve(self.warm_guess(f, m_n_mm), f, m_n_mm)
            nfev += used
            if not self._acceptable(x, f):
                warm, x = False, None
        if x is None:
            x, used = self._solve(self.line_of_action_guess(f, m_n_mm), f, m_n_mm)
            nfev += used
            if not self._acceptable(x, f):
                self._previous = None
                raise ValueError(
                    f"no contact point with the force pushing into the tip for f = {f} N, "
                    f"m = {m} N m (residual {np.linalg.norm(self._residual(x, f, m_n_mm)):.3g} "
                    "N mm)"
                )
        self._previous = x
        residual = float(np.linalg.norm(self._residual(x, f, m_n_mm)))
        p = x[:3].copy()
        grad = 2.0 * (p - self._centre) * self._inv_axes2
        grad_norm = math.sqrt(float(grad @ grad))
        n = grad / grad_norm
        fn = float(f @ n)
        return ContactEstimate(
            point_mm=p,
            point_tip_mm=p - self._centre,
            k=float(x[3]),
            normal=n,
            normal_force_n=-fn,
            tangential_force_n=f - fn * n,
            normal_torque_n_mm=float(x[3]) * grad_norm,
            residual=residual,
            nfev=int(nfev),
            warm_started=warm,
        )
