"""A simulated wearer of the RML glove: moves the five MCP joints toward an intended grasp.

The five grasps the glove was tested with (Sec. III-B of the grasp-prediction paper): medium
cylinder, ring, tripod, quadpod and ventral, i.e. Feix grasps 3 (Medium Wrap), 31, 14, 27
and 32. MCP targets come from `hapticsim.prediction.grasps` postures (finger MCP from
`Grasp.mcp_deg`, thumb MCP from `Grasp.thumb_rule_deg`), clipped to the glove's motor range
(fingers 0..80 deg, thumb 0..55 deg) so the glove can follow them.

Motor model (our choices; the paper gives no wearer model). A desired path
q_d(t) = q0 + (q* - q0) s((t - onset) / T) with the minimum-jerk profile s (Flash & Hogan
1985, `prediction.dataset.minimum_jerk`), tracked by a saturated PD law plus a feedforward
of the hand's passive tissue stiffness; `impairment` in [0, 1) scales the wearer's active
torque by (1 - impairment), the passive tissue torque is not scaled:

    tau = (1 - impairment) clip(kp (q_d - q) + kd (dq_d - dq) + k_t (q_d - q_rest), +-tau_max)
          - k_t (q - q_rest)

`SimulatedWearer` is a `HandTorqueSource` (`hapticsim.systems.glove.frames`): a glove plant
is given it at construction and asks `torque(time_s, mcp_rad, mcp_vel_rad_s)` every physics
substep (the MuJoCo plant applies it through `qfrc_applied`). A healthy wearer (impairment 0)
without the glove ends on q*; an impaired one settles short of it. This module needs neither
MuJoCo nor a system package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.prediction.grasps import grasp

#: Glove grasp name -> Feix grasp number (Sec. III-B of the grasp-prediction paper).
GLOVE_GRASPS: dict[str, int] = {"medium_cylinder": 3, "ring": 31, "tripod": 14, "quadpod": 27, "ventral": 32}
GLOVE_GRASP_NAMES: tuple[str, ...] = tuple(GLOVE_GRASPS)
#: Motor range of the glove [deg] (thumb, index, middle, ring, little).
MOTOR_RANGE_DEG = ((0.0, 55.0),) + ((0.0, 80.0),) * 4


def glove_mcp_target_rad(name: str) -> np.ndarray:
    """MCP targets [rad] of a glove grasp, thumb first, clipped to the motor range."""
    if name not in GLOVE_GRASPS:
        raise ConfigError(f"unknown grasp {name!r}; valid: {', '.join(GLOVE_GRASP_NAMES)}")
    g = grasp(GLOVE_GRASPS[name])
    deg = np.array([g.thumb_rule_deg[1], *g.mcp_deg])
    low, high = np.array(MOTOR_RANGE_DEG).T
    return np.radians(np.clip(deg, low, high))


#: (5, 5) table of MCP targets [rad], rows in `GLOVE_GRASP_NAMES` order.
GLOVE_TARGETS_RAD: np.ndarray = np.stack([glove_mcp_target_rad(n) for n in GLOVE_GRASP_NAMES])


@dataclass(frozen=True)
class WearerParams:
    """Wearer motor parameters (our choices). ``duration_s``: range of the reach duration T,
    drawn per episode; ``onset_s``: movement onset after reset."""

    kp_nm_per_rad: float = 0.5
    kd_nms_per_rad: float = 0.002
    tau_max_nm: float = 0.4
    tissue_stiffness_nm_per_rad: float = 0.1
    duration_s: tuple[float, float] = (1.0, 1.6)
    onset_s: float = 0.1

    def __post_init__(self) -> None:
        if min(self.kp_nm_per_rad, self.kd_nms_per_rad, self.tau_max_nm, self.tissue_stiffness_nm_per_rad) < 0:
            raise ConfigError("wearer gains, tau_max and tissue stiffness must be >= 0")
        lo, hi = self.duration_s
        if not 0 < lo <= hi:
            raise ConfigError(f"duration_s must satisfy 0 < low <= high, got {self.duration_s}")


class SimulatedWearer:
    """The wearer's MCP torques toward one grasp (see the module docstring for the law); `start`
    begins a reach, `torque` is the `HandTorqueSource` call."""

    def __init__(self, impairment: float = 0.0, params: WearerParams = WearerParams()) -> None:
        impairment = float(impairment)
        if not (math.isfinite(impairment) and 0.0 <= impairment < 1.0):
            raise ConfigError(f"impairment must lie in [0, 1), got {impairment}")
        self.impairment = impairment
        self.params = params
        self.start("medium_cylinder", np.zeros(5), duration_s=params.duration_s[0])

    def start(self, grasp_name: str, q0_rad: np.ndarray, duration_s: float | None = None,
              rng: np.random.Generator | None = None, start_time_s: float = 0.0,
              target_rad: np.ndarray | None = None) -> None:
        """Begin a reach from ``q0_rad`` to ``grasp_name``; T drawn from ``duration_s`` range
        with ``rng`` unless given. ``target_rad`` (5,) replaces the grasp's nominal MCP
        targets (a person's own version of the grasp, e.g. for a data set)."""
        self.grasp_name = grasp_name
        nominal = glove_mcp_target_rad(grasp_name)
        if target_rad is None:
            self.target_rad = nominal
        else:
            target = np.array(target_rad, dtype=np.float64)
            if target.shape != nominal.shape or not np.all(np.isfinite(target)):
                raise ConfigError(f"target_rad must be 5 finite MCP angles, got {target_rad!r}")
            self.target_rad = target
        self.q0 = np.array(q0_rad, dtype=np.float64)
        self.q_rest = self.q0.copy()
        if duration_s is None:
            lo, hi = self.params.duration_s
            duration_s = float((rng or np.random.default_rng()).uniform(lo, hi))
        self.duration_s = float(duration_s)
        self.onset_s = start_time_s + self.params.onset_s
        p = self.params
        self._gain = 1.0 - self.impairment
        self._kp, self._kd, self._kt, self._tmax = (p.kp_nm_per_rad, p.kd_nms_per_rad,
                                                    p.tissue_stiffness_nm_per_rad, p.tau_max_nm)

    def desired(self, time_s: float) -> tuple[np.ndarray, np.ndarray]:
        """q_d and dq_d of the minimum-jerk path at ``time_s``."""
        tau = (time_s - self.onset_s) / self.duration_s
        delta = self.target_rad - self.q0
        # minimum_jerk() on a scalar, in plain floats (the same operations, 3x cheaper per substep).
        x = min(max(tau, 0.0), 1.0)
        s = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
        ds = 30.0 * x * x * (1.0 - x) ** 2 / self.duration_s
        return self.q0 + delta * s, delta * ds

    def torque(self, time_s: float, mcp_rad: np.ndarray, mcp_vel_rad_s: np.ndarray) -> np.ndarray:
        q_d, dq_d = self.desired(time_s)
        active = self._kp * (q_d - mcp_rad) + self._kd * (dq_d - mcp_vel_rad_s) + self._kt * (q_d - self.q_rest)
        np.minimum(active, self._tmax, out=active)  # = np.clip, without its Python-level overhead
        np.maximum(active, -self._tmax, out=active)
        return self._gain * active - self._kt * (mcp_rad - self.q_rest)
