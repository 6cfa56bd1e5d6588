"""Four-bar synthesis for the RML glove model: link lengths that reproduce Eq. 21.

The RML glove (grasp-prediction paper, Sec. III-B, Fig. 8) couples each finger's joints with a
dual four-bar linkage so that ``theta_MCP = 1.02 theta_PIP = 1.15 theta_DIP`` (Eq. 21); the
thumb has a single four-bar. The paper gives no link lengths, so we synthesise them here.

Planar model, in each digit's sagittal plane (x along the bone, y dorsal, millimetres):

* four-bar 1 (MCP -> PIP): ground pivot ``A`` fixed to the palm, crank = proximal phalanx
  (MCP to PIP, the user's own bone), follower point ``B`` fixed to the middle phalanx; the
  complementary link (Fig. 8's C_1) is the rod ``A-B`` whose length is ``|A - B|`` in the
  straight pose. Given theta_MCP the rod closes the loop and fixes theta_PIP.
* four-bar 2 (PIP -> DIP): the same with ground = proximal phalanx, crank = middle phalanx,
  follower = distal phalanx (rod C_2 from ``C`` to ``D``).

The glove's phalanx links (Fig. 8's L_i) are taken as rigidly strapped to the phalanges with
their pivots on the finger's joint axes (an ideal fit). `synthesize` chooses the two pivots
of each four-bar (4 numbers) by `scipy.optimize.differential_evolution` (seeded, so it is
deterministic) to minimise the largest error of the output angle against the Eq. 21 line over the
design range, with a penalty keeping the transmission angle within 30..150 deg and pivots at
least 8 mm off the bone line. The pivots come out on the volar side of the bone line: with
joint-aligned links no dorsal four-bar gives the same-sense ~1:1 coupling (see
`synthesize_four_bar` and the model README), a documented deviation from Fig. 8. `glove_hand_xml` writes the MJCF from the
result (``assets/rml_glove/glove_hand.xml``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import differential_evolution

__all__ = [
    "EQ21_MCP_PIP",
    "EQ21_MCP_DIP",
    "THUMB_MCP_IP",
    "DESIGN_RANGE_DEG",
    "HAND_LENGTH_MM",
    "PHALANX_MM",
    "FourBar",
    "DigitLinkage",
    "four_bar_output",
    "synthesize_four_bar",
    "synthesize",
    "DESIGN_MM",
    "design",
    "coupling_table",
    "SEA_STIFFNESS_NM_PER_RAD",
    "MOTOR_TORQUE_NM",
    "glove_hand_xml",
]

#: Eq. 21: theta_MCP = 1.02 theta_PIP = 1.15 theta_DIP.
EQ21_MCP_PIP = 1.02
EQ21_MCP_DIP = 1.15
#: Thumb MCP/IP ratio (our choice: Hume 1990 mean functional flexion, MCP 21 deg / IP 18 deg,
#: FACTS-grasps Sec. 4; the paper gives no thumb coupling).
THUMB_MCP_IP = 21.0 / 18.0
#: Input ranges [deg] over which the coupling is synthesised: finger MCP 0..80 (the brief's
#: check range, inside Eaton's 0..90), thumb MCP 0..55 (Eaton active ROM).
DESIGN_RANGE_DEG = {"finger": 80.0, "thumb": 55.0}
#: 50th-percentile adult male hand length (wrist crease to middle tip), mm. Our choice.
HAND_LENGTH_MM = 189.0
#: Phalanx lengths as fractions of hand length (Buchholz, Armstrong & Goldstein 1992, as
#: commonly quoted; the table was not re-read here, treat as approximate):
#: (metacarpal, proximal, middle, distal); the thumb has no middle phalanx.
_BUCHHOLZ = {
    "thumb": (0.251, 0.196, 0.0, 0.158),
    "index": (0.463, 0.245, 0.143, 0.097),
    "middle": (0.446, 0.266, 0.170, 0.108),
    "ring": (0.421, 0.244, 0.165, 0.107),
    "little": (0.414, 0.204, 0.117, 0.093),
}
PHALANX_MM: dict[str, tuple[float, float, float, float]] = {
    digit: tuple(round(f * HAND_LENGTH_MM, 1) for f in fr) for digit, fr in _BUCHHOLZ.items()
}
_MIN_TRANSMISSION_DEG = 30.0


def _rot(angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate 2-vector ``v`` by ``-angle`` (flexion turns x toward -y, the volar side)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[0] + s * v[1], -s * v[0] + c * v[1]], axis=-1)


@dataclass(frozen=True)
class FourBar:
    """One coupling four-bar, millimetres, in the ground link's frame (crank pivot at 0).

    ``ground`` is the rod's pivot on the ground link, ``crank_mm`` the crank (phalanx) length,
    ``follower`` the rod's pivot on the output link in that link's frame (origin at the joint
    at the crank's end). ``rod_mm`` is fixed by the straight pose.
    """

    ground: tuple[float, float]
    crank_mm: float
    follower: tuple[float, float]

    @property
    def rod_mm(self) -> float:
        b0 = np.array([self.crank_mm + self.follower[0], self.follower[1]])
        return float(np.linalg.norm(b0 - np.asarray(self.ground)))

    def output_deg(self, theta_in_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(output joint angle, transmission angle) in degrees; NaN where the loop cannot close."""
        return four_bar_output(np.radians(np.asarray(theta_in_deg, float)), self)


def four_bar_output(theta_in: np.ndarray, fb: FourBar) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form loop closure: output angle [deg] and transmission angle [deg] per input [rad]."""
    a = np.asarray(fb.ground, float)
    b = np.asarray(fb.follower, float)
    lb, r = float(np.hypot(*b)), fb.rod_mm
    p = _rot(theta_in, np.array([fb.crank_mm, 0.0]))  # crank end (the driven joint)
    ap = a - p
    d = np.linalg.norm(ap, axis=-1)
    u = ap / d[:, None]
    n = np.stack([-u[:, 1], u[:, 0]], axis=-1)
    along = (lb**2 - r**2 + d**2) / (2 * d)
    h2 = lb**2 - along**2
    # Branch: the sign of the triangle (P, A, B) in the straight pose, kept along the motion.
    p0, b0 = np.array([fb.crank_mm, 0.0]), np.array([fb.crank_mm + b[0], b[1]])
    e, f = a - p0, b0 - p0
    branch = 1.0 if e[0] * f[1] - e[1] * f[0] >= 0 else -1.0
    h = np.sqrt(np.where(h2 >= 0, h2, np.nan))
    bw = p + along[:, None] * u + branch * h[:, None] * n
    bp = bw - p
    # total flexion of the output link = angle(b) - angle(B - P)
    phi = np.arctan2(b[1], b[0]) - np.arctan2(bp[:, 1], bp[:, 0])
    rel = np.mod(phi - theta_in + np.pi, 2 * np.pi) - np.pi
    out = np.degrees(np.unwrap(rel))
    cos_mu = np.einsum("ij,ij->i", bw - a, bp) / (r * lb)
    mu = np.degrees(np.arccos(np.clip(cos_mu, -1, 1)))
    return out, mu


def _cost(x: np.ndarray, crank_mm: float, grid_deg: np.ndarray, target_deg: np.ndarray) -> float:
    fb = FourBar((x[0], x[1]), crank_mm, (x[2], x[3]))
    out, mu = fb.output_deg(grid_deg)
    if not np.all(np.isfinite(out)) or fb.rod_mm < 8.0:
        return 1e3
    trans = np.clip(_MIN_TRANSMISSION_DEG - np.minimum(mu, 180.0 - mu), 0.0, None)
    return float(np.max(np.abs(out - target_deg)) + np.mean(trans))


def synthesize_four_bar(crank_mm: float, next_mm: float, input_deg: np.ndarray,
                        target_deg: np.ndarray, seed: int = 0, restarts: int = 4) -> FourBar:
    """Pivots of one four-bar whose output best matches ``target_deg`` at ``input_deg`` (minimax).

    Bounds: ground pivot x from two crank lengths behind the crank pivot to one past it,
    follower x from two crank lengths behind its joint to the output link's end (a lever
    reaching back over the crank), both 8..35 mm off the bone line on the volar side of the
    planar model. Dorsal pivots with joint-aligned links cannot give same-sense coupling: the
    coupler's instant centre must sit between MCP and PIP (omega_out/omega_in = |OP|/|IP| = 2
    puts it at the crank's midpoint) and a dorsal rod toggles within a few degrees of flexion
    (see the README). The rod length is at least 8 mm.
    """
    bounds = [(-2 * crank_mm, crank_mm), (-35.0, -8.0), (-2 * crank_mm, next_mm), (-35.0, -8.0)]
    args = (crank_mm, np.asarray(input_deg, float), np.asarray(target_deg, float))
    # The cost is multimodal: keep the best of a few seeded runs.
    res = min((differential_evolution(_cost, bounds, args=args, seed=seed + k, tol=1e-8,
                                      maxiter=300, popsize=15, polish=True)
               for k in range(restarts)), key=lambda r: r.fun)
    x = np.round(res.x, 2)  # manufacturable to 0.01 mm; the reported ratios use these values
    return FourBar((float(x[0]), float(x[1])), crank_mm, (float(x[2]), float(x[3])))


@dataclass(frozen=True)
class DigitLinkage:
    """One digit's glove linkage: ``pip`` (MCP->PIP) and ``dip`` (PIP->DIP); thumb: ``ip`` only."""

    digit: str
    bars: dict[str, FourBar] = field(default_factory=dict)

    def coupled_deg(self, mcp_deg: np.ndarray) -> dict[str, np.ndarray]:
        """Joint angles [deg] implied by the linkage for the given MCP angles."""
        mcp_deg = np.asarray(mcp_deg, float)
        if self.digit == "thumb":
            return {"mcp": mcp_deg, "ip": self.bars["ip"].output_deg(mcp_deg)[0]}
        pip = self.bars["pip"].output_deg(mcp_deg)[0]
        return {"mcp": mcp_deg, "pip": pip, "dip": self.bars["dip"].output_deg(pip)[0]}


def synthesize(seed: int = 0) -> dict[str, DigitLinkage]:
    """Link geometry for all five digits (about three minutes of one CPU core)."""
    out: dict[str, DigitLinkage] = {}
    for digit, (_, prox, mid, dist) in PHALANX_MM.items():
        if digit == "thumb":
            mcp = np.linspace(0.0, DESIGN_RANGE_DEG["thumb"], 41)
            bars = {"ip": synthesize_four_bar(prox, dist, mcp, mcp / THUMB_MCP_IP, seed)}
        else:
            # Stage 2 is fitted to the PIP angles stage 1 actually gives, against the Eq. 21
            # DIP target, so its error does not add to stage 1's.
            mcp = np.linspace(0.0, DESIGN_RANGE_DEG["finger"], 41)
            pip_bar = synthesize_four_bar(prox, mid, mcp, mcp / EQ21_MCP_PIP, seed)
            pip = pip_bar.output_deg(mcp)[0]
            bars = {"pip": pip_bar,
                    "dip": synthesize_four_bar(mid, dist, pip, mcp / EQ21_MCP_DIP, seed)}
        out[digit] = DigitLinkage(digit, bars)
    return out


#: The synthesis result frozen in the model: ``synthesize(seed=0)`` output, (ground, follower)
#: pivots in mm per four-bar. `benchmarks/glove_model_checks.py` re-runs the synthesis and
#: checks it still gives these numbers; ``python -m hapticsim.systems.glove.linkage_design`` rewrites
#: ``glove_hand.xml`` from them (``--resynthesize`` to run the optimiser first).
DESIGN_MM: dict[str, dict[str, tuple[tuple[float, float], tuple[float, float]]]] = {
    'thumb': {'ip': ((16.85, -8.0), (-11.3, -28.29))},
    'index': {'pip': ((13.34, -20.86), (-23.91, -8.0)), 'dip': ((12.66, -8.0), (-8.82, -13.8))},
    'middle': {'pip': ((13.81, -22.83), (-25.95, -8.0)), 'dip': ((15.17, -8.0), (-11.89, -14.21))},
    'ring': {'pip': ((13.32, -20.76), (-23.81, -8.0)), 'dip': ((14.75, -8.0), (-11.23, -14.07))},
    'little': {'pip': ((12.42, -16.97), (-19.86, -8.0)), 'dip': ((9.62, -8.0), (-6.65, -15.23))},
}


def design() -> dict[str, DigitLinkage]:
    """The frozen linkage of the model (`DESIGN_MM`), without re-running the optimiser."""
    out = {}
    for digit, bars in DESIGN_MM.items():
        prox, mid = PHALANX_MM[digit][1], PHALANX_MM[digit][2]
        cranks = {"pip": prox, "dip": mid, "ip": prox}
        out[digit] = DigitLinkage(digit, {k: FourBar(g, cranks[k], f) for k, (g, f) in bars.items()})
    return out



def coupling_table(linkage: DigitLinkage, n: int = 10, lo_deg: float = 8.0,
                   hi_deg: float | None = None) -> np.ndarray:
    """Rows (mcp, pip|ip, dip|nan, mcp/pip, mcp/dip) [deg, -] at ``n`` MCP angles.

    Starts at 8 deg, not 0: the ratios are 0/0 at the straight pose.
    """
    hi = hi_deg if hi_deg is not None else DESIGN_RANGE_DEG["thumb" if linkage.digit == "thumb" else "finger"]
    mcp = np.linspace(lo_deg, hi, n)
    q = linkage.coupled_deg(mcp)
    second = q["ip"] if linkage.digit == "thumb" else q["pip"]
    dip = q.get("dip", np.full(n, np.nan))
    return np.column_stack([mcp, second, dip, mcp / second, mcp / dip])


# -- MJCF ---------------------------------------------------------------------------------

#: SEA torsional spring [N m/rad] (our choice: 0.3 N m peak output deflects it ~11 deg, well
#: above the potentiometer's U(-6.3, 6.3) deg noise).
SEA_STIFFNESS_NM_PER_RAD = 1.5
#: Motor output torque limit [N m]: Maxon RE10 1.55 mN m nominal (FACTS) x an assumed 256:1
#: gearhead x 0.75 efficiency ~= 0.30 N m. The gear ratio is our assumption.
MOTOR_TORQUE_NM = 0.30
#: MCP knuckle positions in the palm frame [mm] (x distal, y toward the little finger).
_KNUCKLE_MM = {"index": (88.0, -27.0), "middle": (84.0, -8.0), "ring": (80.0, 10.0),
               "little": (72.0, 26.0)}
_RADIUS_MM = {"proximal": 9.0, "middle": 8.0, "distal": 7.0}


def _v(*xs_mm: float) -> str:
    return " ".join(f"{x / 1000.0:.5g}" for x in xs_mm)


def _rod(d: str, i: int, fb: FourBar, lengths: list[float], ind: str) -> str:
    """Rod ``i`` (Fig. 8's C_{i+1}) as a body hinged at its ground pivot."""
    offset = 0.0 if i == 0 else lengths[i - 1]  # ground body origin -> crank pivot
    gx, gy = fb.ground
    ex, ey = lengths[i] + fb.follower[0] - gx, fb.follower[1] - gy
    return (f'{ind}<body name="{d}_rod{i + 1}" pos="{_v(offset + gx, 0, gy)}">'
            f'<joint name="{d}_rod{i + 1}" class="rod"/>'
            f'<geom class="glove" fromto="0 0 0 {_v(ex, 0, ey)}"/></body>')


def _rod_anchor(fb: FourBar, crank_mm: float) -> str:
    return _v(crank_mm + fb.follower[0] - fb.ground[0], 0, fb.follower[1] - fb.ground[1])


def _chain(d: str, segs: list[str], lengths: list[float], joints: list[str],
           bars: list[FourBar], k: int, ind: str) -> list[str]:
    """Nested phalanx bodies from segment ``k``; rod i+1 hangs in segment i."""
    cls = f"thumb_{joints[k]}" if d == "thumb" else joints[k]
    pos = "0 0 0" if k == 0 else _v(lengths[k - 1], 0, 0)
    out = [f'{ind}<body name="{d}_{segs[k]}" pos="{pos}">',
           f'{ind}  <joint name="{d}_{joints[k]}" class="{cls}"/>',
           f'{ind}  <geom name="{d}_{segs[k]}" class="bone" fromto="0 0 0 {_v(lengths[k], 0, 0)}" '
           f'size="{_RADIUS_MM[segs[k]] / 1000:.4g}"/>']
    if k + 1 < len(bars):
        out.append(_rod(d, k + 1, bars[k + 1], lengths, ind + "  "))
    if k + 1 < len(segs):
        out += _chain(d, segs, lengths, joints, bars, k + 1, ind + "  ")
    else:
        out.append(f'{ind}  <site name="{d}_tip" pos="{_v(lengths[k], 0, 0)}"/>')
    out.append(f"{ind}</body>")
    return out


def _sea(d: str, ind: str) -> list[str]:
    """Motor rotor (position servo) and the spring's output arm, coaxial with the MCP."""
    return [f'{ind}<body name="{d}_motor">',
            f'{ind}  <joint name="{d}_motor" class="motor"/>',
            f'{ind}  <geom class="glove" type="cylinder" size=".006 .003" quat="0.7071 0.7071 0 0"/>',
            f'{ind}  <body name="{d}_sea_out">',
            f'{ind}    <joint name="{d}_sea" class="sea"/>',
            f'{ind}    <geom class="glove" fromto="0 0 0 .015 0 0"/>',
            f'{ind}  </body>',
            f'{ind}</body>']


def glove_hand_xml(linkages: dict[str, DigitLinkage]) -> str:
    """MJCF text of the user's hand wearing the glove (see ``assets/rml_glove/README.md``)."""
    L = PHALANX_MM
    body: list[str] = []
    eq: list[str] = []
    for d in ("index", "middle", "ring", "little"):
        kx, ky = _KNUCKLE_MM[d]
        bars = [linkages[d].bars["pip"], linkages[d].bars["dip"]]
        lengths = [L[d][1], L[d][2], L[d][3]]
        body.append(f'      <body name="{d}_base" pos="{_v(kx, ky, 0)}">')
        body += _chain(d, ["proximal", "middle", "distal"], lengths, ["mcp", "pip", "dip"], bars, 0, "        ")
        body.append(_rod(d, 0, bars[0], lengths, "        "))
        body += _sea(d, "        ")
        body.append("      </body>")
        for i, seg in enumerate(("middle", "distal")):
            eq.append(f'    <connect name="{d}_rod{i + 1}_close" body1="{d}_rod{i + 1}" body2="{d}_{seg}" '
                      f'anchor="{_rod_anchor(bars[i], lengths[i])}"/>')
    tb = linkages["thumb"].bars["ip"]
    lengths = [L["thumb"][1], L["thumb"][3]]
    body += ['      <body name="thumb_metacarpal" pos="0.015 -0.03 -0.012" euler="0 0.35 -0.6">',
             '        <joint name="thumb_cmc_rot" class="thumb_cmc" axis="1 0 0" range="-0.349 1.222"/>',
             '        <joint name="thumb_abd" class="thumb_cmc" axis="0 0 1" range="-0.7 0.87"/>',
             f'        <geom name="thumb_metacarpal" class="bone" fromto="0 0 0 {_v(L["thumb"][0], 0, 0)}" size=".011"/>',
             f'        <body name="thumb_base" pos="{_v(L["thumb"][0], 0, 0)}">']
    body += _chain("thumb", ["proximal", "distal"], lengths, ["mcp", "ip"], [tb], 0, "          ")
    body.append(_rod("thumb", 0, tb, lengths, "          "))
    body += _sea("thumb", "          ")
    body += ["        </body>", "      </body>"]
    eq.append(f'    <connect name="thumb_rod1_close" body1="thumb_rod1" body2="thumb_distal" '
              f'anchor="{_rod_anchor(tb, lengths[0])}"/>')
    act: list[str] = []
    sen: list[str] = []
    for d in ("thumb", "index", "middle", "ring", "little"):
        eq.append(f'    <connect name="{d}_sea_link" body1="{d}_sea_out" body2="{d}_proximal" anchor=".015 0 0"/>')
        cls = "thumb_motor" if d == "thumb" else "finger_motor"
        act.append(f'    <position name="{d}_motor_act" class="{cls}" joint="{d}_motor"/>')
        sen += [f'    <jointpos name="{d}_mcp_pos" joint="{d}_mcp"/>',
                f'    <jointpos name="{d}_motor_pos" joint="{d}_motor"/>',
                f'    <jointpos name="{d}_sea_pos" joint="{d}_sea"/>']
    fr = np.radians(DESIGN_RANGE_DEG["finger"])
    th = np.radians(DESIGN_RANGE_DEG["thumb"])
    k, tq = SEA_STIFFNESS_NM_PER_RAD, MOTOR_TORQUE_NM
    head = [
        "<!-- Generated by hapticsim.systems.glove.linkage_design.glove_hand_xml (python -m",
        "     hapticsim.systems.glove.linkage_design); do not edit by hand. -->",
        '<mujoco model="rml_glove_hand">',
        '  <compiler angle="radian" autolimits="true"/>',
        '  <option timestep="0.001" integrator="implicitfast"/>',
        "",
        "  <default>",
        '    <equality solref="0.002 1" solimp="0.99 0.999 0.001"/>',
        '    <default class="hand">',
        '      <joint type="hinge" axis="0 1 0" damping="0.02" armature="1e-5"/>',
        '      <geom type="capsule" density="1100" contype="2" conaffinity="1" rgba="0.87 0.72 0.6 1"/>',
        '      <site size="0.003" rgba="1 0 0 1"/>',
        '      <default class="bone"/>',
        '      <default class="mcp"><joint range="-0.785 1.571"/></default>',
        '      <default class="pip"><joint range="-0.175 1.745"/></default>',
        '      <default class="dip"><joint range="-0.175 1.396"/></default>',
        '      <default class="thumb_mcp"><joint range="-0.175 0.960"/></default>',
        '      <default class="thumb_ip"><joint range="-0.262 1.396"/></default>',
        '      <default class="thumb_cmc"><joint stiffness="0.5" damping="0.05"/></default>',
        '      <default class="glove">',
        '        <geom type="capsule" size="0.002" density="1200" contype="0" conaffinity="0" rgba="0.2 0.3 0.8 1"/>',
        "      </default>",
        '      <default class="rod"><joint damping="1e-4" armature="1e-6"/></default>',
        '      <default class="motor"><joint damping="0.01" armature="5e-4"/></default>',
        f'      <default class="sea"><joint stiffness="{k:g}" damping="0.005" armature="1e-6"/></default>',
        "    </default>",
        f'    <default class="finger_motor"><position kp="3" kv="0.05" ctrlrange="0 {fr:.4f}" forcerange="{-tq:g} {tq:g}"/></default>',
        f'    <default class="thumb_motor"><position kp="3" kv="0.05" ctrlrange="0 {th:.4f}" forcerange="{-tq:g} {tq:g}"/></default>',
        "  </default>",
        "",
        "  <worldbody>",
        '    <body name="palm" childclass="hand">',
        '      <geom name="palm" type="box" pos="0.04 0 0" size="0.045 0.042 0.012"/>',
    ]
    tail = ["    </body>", "  </worldbody>", "", "  <equality>", *eq, "  </equality>", "",
            "  <actuator>", *act, "  </actuator>", "", "  <sensor>", *sen, "  </sensor>", "</mujoco>"]
    return "\n".join(head + body + tail) + "\n"


def main() -> None:
    """Re-run the synthesis, print the link table and rewrite ``glove_hand.xml``."""
    linkages = synthesize() if "--resynthesize" in sys.argv else design()
    for d, lk in linkages.items():
        for name, fb in lk.bars.items():
            print(f"{d:7s} {name:3s} ground {fb.ground} follower {fb.follower} rod {fb.rod_mm:.2f} mm")
    path = asset_path("rml_glove") / "glove_hand.xml"
    path.write_text(glove_hand_xml(linkages))
    print("wrote", path)


if __name__ == "__main__":
    main()
