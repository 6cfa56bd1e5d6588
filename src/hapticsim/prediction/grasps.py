"""The 33 Feix grasps, their Table II groups and a final posture for each in a 16-joint hand.

Joint model (16 DOF, degrees). The grasp-prediction paper (Sec. II-A) reduces the 21-DOF
hand to 16 joints by dropping the digit ab/adductions and then to 12 DOF by coupling each
finger's DIP to its PIP; it never lists the 16 joints. We use the list that
``/work/shared/FACTS-grasps.md`` (Sec. 1) infers from a 22-sensor CyberGlove minus the three
inter-finger abductions, the palm arch and the two wrist sensors: thumb CMC rotation,
thumb abduction, thumb MCP, thumb IP and MCP/PIP/DIP flexion of index, middle, ring and
little fingers. **This list is an inference, not a documented fact about the HUST data.**

Final postures. Finger MCP/PIP and the thumb-index metacarpal angle (``thumb_abd_deg``)
come from the FACTS table's YCB-Affordance-derived means (rounded to 5 deg; static MANO
annotations, a plausibility source, not motion capture). DIP = ``dip_pip_ratio`` x PIP. The
other three thumb joints have no per-grasp source: they follow `THUMB_RULES_DEG`, a rule
keyed by the Feix thumb position and opposition type that we chose inside the ranges of
FACTS Sec. 4. The six grasps with no data (10, 21, 23, 24, 30, 32) are derived from their
nearest relatives; each `Grasp.posture_source` says from which and why.

Types and oppositions marked ``disputed`` (18, 20, 23, 25) are those FACTS flags with a dagger:
the transcriptions disagree and Feix Fig. 4 was not checked.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from hapticsim.errors import ConfigError

__all__ = [
    "JOINT_NAMES_16",
    "JOINT_NAMES_12",
    "FINGERS",
    "JOINT_RANGES_DEG",
    "REST_POSTURE_12_DEG",
    "THUMB_RULES_DEG",
    "DEFAULT_DIP_PIP_RATIO",
    "GROUPS",
    "GROUP_NAMES",
    "Grasp",
    "GRASPS",
    "GRASP_NUMBERS",
    "HandCoupling",
    "grasp",
    "grasp_group",
    "same_group",
    "final_postures_deg",
    "rest_posture_deg",
    "clip_to_ranges",
]

FINGERS: tuple[str, ...] = ("index", "middle", "ring", "little")
_THUMB_16 = ("thumb_cmc_rot", "thumb_abd", "thumb_mcp", "thumb_ip")

#: The 16 measured joints (see the module docstring: an inferred list).
JOINT_NAMES_16: tuple[str, ...] = _THUMB_16 + tuple(
    f"{finger}_{joint}" for finger in FINGERS for joint in ("mcp", "pip", "dip")
)
#: The 12 DOF after the DIP-PIP coupling: the theta of Eq. 1 of the grasp-prediction paper.
JOINT_NAMES_12: tuple[str, ...] = _THUMB_16 + tuple(
    f"{finger}_{joint}" for finger in FINGERS for joint in ("mcp", "pip")
)

_PIP_16 = np.array([JOINT_NAMES_16.index(f"{f}_pip") for f in FINGERS])
_DIP_16 = np.array([JOINT_NAMES_16.index(f"{f}_dip") for f in FINGERS])
_KEEP_16 = np.array([JOINT_NAMES_16.index(name) for name in JOINT_NAMES_12])
_PIP_12 = np.array([JOINT_NAMES_12.index(f"{f}_pip") for f in FINGERS])

#: DIP = ratio x PIP. 2/3 is the rule usually credited to Rijpkema & Girard 1991 (not read
#: here; the ASAPRealizer code uses it). Santello drew 0.30 and a CT study found the ratio
#: depends on object size (FACTS Sec. 4), so it is a parameter everywhere.
DEFAULT_DIP_PIP_RATIO = 2.0 / 3.0

#: Joint ranges [deg] used to clip sampled postures. Finger MCP -45..90 (hyperextension 45),
#: DIP -10..80, thumb MCP -10..55, thumb IP -15..80: Eaton active ROM (FACTS Sec. 4). PIP
#: -10..100: Eaton's 0..100 with -10 to admit the derived -5 deg of grasp 29. Thumb CMC
#: rotation -20..70 (our choice, spanning Santello's ~60 deg rotation excursion) and the
#: thumb-index metacarpal angle 0..90 (our choice; the flat hand is 37 deg): no source gives
#: a range in these two coordinates.
JOINT_RANGES_DEG: dict[str, tuple[float, float]] = {
    "thumb_cmc_rot": (-20.0, 70.0),
    "thumb_abd": (0.0, 90.0),
    "thumb_mcp": (-10.0, 55.0),
    "thumb_ip": (-15.0, 80.0),
    **{f"{f}_mcp": (-45.0, 90.0) for f in FINGERS},
    **{f"{f}_pip": (-10.0, 100.0) for f in FINGERS},
    **{f"{f}_dip": (-10.0, 80.0) for f in FINGERS},
}
_LOWER_16 = np.array([JOINT_RANGES_DEG[n][0] for n in JOINT_NAMES_16])
_UPPER_16 = np.array([JOINT_RANGES_DEG[n][1] for n in JOINT_NAMES_16])

#: Start posture of every reach (12 DOF, deg): a relaxed, slightly flexed open hand. Our
#: choice; no source gives the HUST start posture ("not found" in FACTS). thumb_abd 40 is
#: near the flat hand's 37 deg thumb-index angle.
REST_POSTURE_12_DEG: tuple[float, ...] = (5.0, 40.0, 5.0, 5.0) + (10.0, 15.0) * 4

#: (thumb position, opposition) -> (thumb CMC rotation, thumb MCP, thumb IP) [deg]. No
#: per-grasp thumb data exist (FACTS Sec. 3: the derived thumb values were implausible),
#: so these are our rule. Magnitudes stay inside Santello's excursions (rotation ~60 deg) and
#: near Hume's functional means (thumb MCP 21, IP 18 deg). Reasons: an abducted thumb
#: rotates into opposition (most for pad opposition); a palm wrap flexes the thumb MCP
#: around the object; a side (lateral) grip presses the thumb pad on the index side with the
#: IP flexed; the adducted thumb of Parallel Extension (22) lies flat.
THUMB_RULES_DEG: dict[tuple[str, str], tuple[float, float, float]] = {
    ("abducted", "pad"): (50.0, 15.0, 20.0),
    ("abducted", "palm"): (40.0, 25.0, 20.0),
    ("abducted", "side"): (30.0, 15.0, 25.0),
    ("adducted", "palm"): (15.0, 15.0, 10.0),
    ("adducted", "side"): (10.0, 20.0, 25.0),
    ("adducted", "pad"): (20.0, 10.0, 5.0),
}

#: Table II of the grasp-prediction paper: group code -> grasp numbers (an exact partition of 1..33).
GROUPS: dict[str, tuple[int, ...]] = {
    "CW": (1, 2, 3),
    "SPH": (11, 13, 14, 26, 27, 28),
    "2FP": (9, 24, 31, 33),
    "PSS": (6, 7, 8, 20, 25, 21, 23),
    "IEW": (17, 19, 29, 32),
    "DSK": (10, 12),
    "FLP": (18, 22),
    "ATW": (4, 5, 15, 16, 30),
}
GROUP_NAMES: dict[str, str] = {
    "CW": "Cylindrical Wrap",
    "SPH": "Sphere",
    "2FP": "Two Finger Pinch",
    "PSS": "Prismatic Small Stick",
    "IEW": "Index Extension Wrap",
    "DSK": "Disk",
    "FLP": "Flat Parallel",
    "ATW": "Adducted Thumb Wrap",
}
_GROUP_OF = {k: code for code, members in GROUPS.items() for k in members}

_TYPES = ("power", "precision", "intermediate")
_OPPOSITIONS = ("palm", "pad", "side")
_THUMBS = ("abducted", "adducted")


@dataclass(frozen=True)
class Grasp:
    """One Feix grasp with its final posture parameters (degrees).

    ``mcp_deg``/``pip_deg`` are index, middle, ring, little; ``thumb_abd_deg`` is the angle
    between the thumb and index metacarpals (FACTS "Th angle"). ``posture_source`` says where
    the numbers come from.
    """

    number: int
    name: str
    type: str
    opposition: str
    vf2: str
    thumb: str
    group: str
    mcp_deg: tuple[float, float, float, float]
    pip_deg: tuple[float, float, float, float]
    thumb_abd_deg: float
    posture_source: str
    disputed: bool = False

    def __post_init__(self) -> None:
        for field, value, valid in (
            ("type", self.type, _TYPES),
            ("opposition", self.opposition, _OPPOSITIONS),
            ("thumb", self.thumb, _THUMBS),
            ("group", self.group, tuple(GROUPS)),
        ):
            if value not in valid:
                raise ValueError(f"grasp {self.number}: {field} {value!r}; valid: {', '.join(valid)}")
        if _GROUP_OF.get(self.number) != self.group:
            raise ValueError(f"grasp {self.number} is in Table II group {_GROUP_OF.get(self.number)}, not {self.group}")
        if len(self.mcp_deg) != 4 or len(self.pip_deg) != 4:
            raise ValueError(f"grasp {self.number}: mcp_deg and pip_deg need 4 values (index..little)")

    @property
    def thumb_rule_deg(self) -> tuple[float, float, float]:
        """(CMC rotation, MCP, IP) from `THUMB_RULES_DEG`."""
        return THUMB_RULES_DEG[(self.thumb, self.opposition)]

    def posture_12_deg(self) -> np.ndarray:
        """Final posture in the 12-DOF order `JOINT_NAMES_12`."""
        rot, mcp, ip = self.thumb_rule_deg
        fingers = [v for pair in zip(self.mcp_deg, self.pip_deg, strict=True) for v in pair]
        return np.array([rot, self.thumb_abd_deg, mcp, ip, *fingers], dtype=np.float64)

    def posture_16_deg(self, dip_pip_ratio: float = DEFAULT_DIP_PIP_RATIO) -> np.ndarray:
        """Final posture in the 16-joint order `JOINT_NAMES_16` (DIP = ratio x PIP)."""
        return HandCoupling(dip_pip_ratio).expand(self.posture_12_deg())


_YCB = "YCB-Affordance derived mean (FACTS Sec. 2-3)"


def _g(number, name, type_, opp, vf2, thumb, group, mcp, pip, th, source=_YCB, disputed=False):
    return Grasp(number, name, type_, opp, vf2, thumb, group, tuple(float(v) for v in mcp),
                 tuple(float(v) for v in pip), float(th), source, disputed)  # fmt: skip


def _mean(*rows):
    return tuple(float(np.mean(col)) for col in zip(*rows, strict=True))


# FACTS rows used by the derivations of the six grasps without data.
_MCP = {4: (70, 75, 70, 60), 5: (85, 80, 90, 85), 9: (75, 65, 60, 65), 11: (70, 70, 60, 60),
        12: (40, 50, 45, 45), 13: (60, 65, 65, 70), 15: (80, 80, 85, 70), 16: (80, 80, 90, 85),
        20: (45, 65, 85, 85), 29: (10, 60, 90, 85), 33: (65, 80, 90, 85)}  # fmt: skip
_PIP = {4: (40, 40, 35, 45), 5: (55, 60, 50, 50), 9: (10, 55, 50, 50), 11: (20, 15, 20, 25),
        12: (15, 10, 5, 10), 13: (10, 10, 5, 10), 15: (45, 55, 30, 60), 16: (15, 60, 55, 85),
        20: (5, 35, 55, 70), 29: (-5, 70, 65, 85), 33: (10, 70, 60, 75)}  # fmt: skip
_TH = {4: 30, 5: 60, 9: 50, 11: 60, 12: 70, 13: 80, 15: 30, 16: 25, 20: 35, 29: 5, 33: 65}


def _plus(a, b, c):  # a + (b - c), elementwise
    return tuple(float(x + y - z) for x, y, z in zip(a, b, c, strict=True))


#: The 33 grasps of the GRASP taxonomy (Feix et al. 2016) with Table II groups of the
#: grasp-prediction paper. Type/opposition/VF2/thumb: FACTS Sec. 2 (consensus transcription).
GRASPS: tuple[Grasp, ...] = (
    _g(1, "Large Diameter", "power", "palm", "2-5", "abducted", "CW", (25, 35, 30, 25), (20, 15, 10, 0), 70),
    _g(2, "Small Diameter", "power", "palm", "2-5", "abducted", "CW", (80, 80, 80, 70), (40, 40, 20, 20), 65),
    _g(3, "Medium Wrap", "power", "palm", "2-5", "abducted", "CW", (55, 75, 65, 50), (30, 25, 20, 20), 65),
    _g(4, "Adducted Thumb", "power", "palm", "2-5 (VF3 1)", "adducted", "ATW", _MCP[4], _PIP[4], _TH[4]),
    _g(5, "Light Tool", "power", "palm", "2-5 (VF3 1)", "adducted", "ATW", _MCP[5], _PIP[5], _TH[5]),
    _g(6, "Prismatic 4 Finger", "precision", "pad", "2-5", "abducted", "PSS", (65, 75, 75, 70), (20, 20, 10, 15), 65),
    _g(7, "Prismatic 3 Finger", "precision", "pad", "2-4", "abducted", "PSS", (40, 65, 80, 85), (35, 35, 30, 55), 55),
    _g(8, "Prismatic 2 Finger", "precision", "pad", "2-3", "abducted", "PSS", (45, 75, 85, 85), (40, 35, 50, 70), 40),
    _g(9, "Palmar Pinch", "precision", "pad", "2", "abducted", "2FP", _MCP[9], _PIP[9], _TH[9]),
    _g(10, "Power Disk", "power", "palm", "2-5", "abducted", "DSK",
       _plus(_MCP[12], _MCP[11], _MCP[13]), _plus(_PIP[12], _PIP[11], _PIP[13]), _TH[12] + _TH[11] - _TH[13],
       "no data: Precision Disk (12, the other Disk member) + (Power Sphere 11 - Precision Sphere 13), "
       "the only pair in the table that differs just in power/palm vs precision/pad with the same object shape"),
    _g(11, "Power Sphere", "power", "palm", "2-5", "abducted", "SPH", _MCP[11], _PIP[11], _TH[11]),
    _g(12, "Precision Disk", "precision", "pad", "2-5", "abducted", "DSK", _MCP[12], _PIP[12], _TH[12]),
    _g(13, "Precision Sphere", "precision", "pad", "2-5", "abducted", "SPH", _MCP[13], _PIP[13], _TH[13]),
    _g(14, "Tripod", "precision", "pad", "2-3", "abducted", "SPH", (60, 70, 85, 85), (15, 25, 50, 60), 60),
    _g(15, "Fixed Hook", "power", "palm", "2-5", "adducted", "ATW", _MCP[15], _PIP[15], _TH[15]),
    _g(16, "Lateral", "intermediate", "side", "2", "adducted", "ATW", _MCP[16], _PIP[16], _TH[16]),
    _g(17, "Index Finger Extension", "power", "palm", "3-5 (VF3 2)", "adducted", "IEW", (15, 65, 80, 80),
       (15, 40, 50, 60), 35),
    _g(18, "Extension Type", "power", "pad", "2-5 or 2-4", "abducted", "FLP", (55, 65, 60, 55), (15, 15, 15, 25), 50,
       disputed=True),
    _g(19, "Distal Type", "power", "pad", "2-5", "abducted", "IEW", (55, 20, 45, 85), (0, 60, 60, 60), 40),
    _g(20, "Writing Tripod", "precision", "side", "3 (one says 2)", "abducted", "PSS", _MCP[20], _PIP[20], _TH[20],
       disputed=True),
    _g(21, "Tripod Variation", "intermediate", "side", "3-4", "abducted", "PSS",
       (_MCP[20][0], _MCP[20][1], _MCP[20][1], _MCP[20][3]), (_PIP[20][0], _PIP[20][1], _PIP[20][1], _PIP[20][3]),
       _TH[20],
       "no data: Writing Tripod (20: same group, side opposition, abducted thumb) with the ring finger given the "
       "middle finger's MCP/PIP, because VF2 is 3-4 instead of 3 (the ring finger joins the middle on the object)"),
    _g(22, "Parallel Extension", "precision", "pad", "2-5", "adducted", "FLP", (55, 65, 55, 50), (10, 10, 5, 10), 60),
    _g(23, "Adduction Grip", "intermediate", "side", "2 (one says 3)", "abducted", "PSS", _MCP[29], _PIP[29], _TH[20],
       "no data: fingers of Stick (29), which shares type, opposition and VF2 (intermediate, side, 2) and differs "
       "only in the thumb; the abducted thumb takes the thumb-index angle of Writing Tripod (20), the group's "
       "side-opposition member with an undisputed abducted thumb", disputed=True),
    _g(24, "Tip Pinch", "precision", "pad", "2", "abducted", "2FP", _mean(_MCP[9], _MCP[33]), _mean(_PIP[9], _PIP[33]),
       (_TH[9] + _TH[33]) / 2,
       "no data: mean of Palmar Pinch (9) and Inferior Pincer (33), the members of its Feix cell "
       "(precision, pad, VF2 2, abducted) and of its Table II group that have data"),
    _g(25, "Lateral Tripod", "intermediate", "side", "3", "adducted", "PSS", (50, 80, 85, 85), (50, 70, 70, 85), 55,
       disputed=True),
    _g(26, "Sphere 4 Finger", "power", "pad", "2-4", "abducted", "SPH", (55, 60, 60, 80), (15, 15, 10, 50), 65),
    _g(27, "Quadpod", "precision", "pad", "2-4", "abducted", "SPH", (65, 70, 75, 85), (15, 15, 15, 70), 75),
    _g(28, "Sphere 3 Finger", "power", "pad", "2-3", "abducted", "SPH", (40, 60, 80, 85), (30, 25, 55, 65), 60),
    _g(29, "Stick", "intermediate", "side", "2", "adducted", "IEW", _MCP[29], _PIP[29], _TH[29]),
    _g(30, "Palmar", "power", "palm", "2-5", "adducted", "ATW", _mean(_MCP[4], _MCP[5], _MCP[15]),
       _mean(_PIP[4], _PIP[5], _PIP[15]), (_TH[4] + _TH[5] + _TH[15]) / 3,
       "no data: mean of Adducted Thumb (4), Light Tool (5) and Fixed Hook (15), the members of its Feix cell "
       "(power, palm, VF2 2-5, adducted) and of its Table II group ATW that have data"),
    _g(31, "Ring", "power", "pad", "2", "abducted", "2FP", (25, 60, 90, 85), (25, 40, 50, 55), 70),
    _g(32, "Ventral", "intermediate", "side", "2", "adducted", "IEW", _mean(_MCP[16], _MCP[29]),
       _mean(_PIP[16], _PIP[29]), (_TH[16] + _TH[29]) / 2,
       "no data: mean of Lateral (16) and Stick (29), the members of its Feix cell (intermediate, side, VF2 2, "
       "adducted) that have data; nothing in the sources favours one of them"),
    _g(33, "Inferior Pincer", "precision", "pad", "2", "abducted", "2FP", _MCP[33], _PIP[33], _TH[33]),
)
GRASPS = tuple(sorted(GRASPS, key=lambda g: g.number))
GRASP_NUMBERS: tuple[int, ...] = tuple(g.number for g in GRASPS)
assert GRASP_NUMBERS == tuple(range(1, 34))
_BY_NUMBER = {g.number: g for g in GRASPS}


def grasp(k: int) -> Grasp:
    """The Feix grasp with number ``k`` (1..33)."""
    try:
        return _BY_NUMBER[int(k)]
    except (KeyError, ValueError, TypeError):
        raise ConfigError(f"unknown grasp {k!r}; valid: integers 1..33") from None


def grasp_group(k: int) -> str:
    """Table II group code of grasp ``k`` (one of `GROUPS`: CW, SPH, 2FP, PSS, IEW, DSK, FLP, ATW)."""
    return grasp(k).group


def same_group(a: int, b: int) -> bool:
    """Whether grasps ``a`` and ``b`` share a Table II group (first heuristic of Sec. III-A)."""
    return grasp_group(a) == grasp_group(b)


def final_postures_deg(
    grasps: Iterable[int] | None = None, dip_pip_ratio: float = DEFAULT_DIP_PIP_RATIO, n_dof: int = 16
) -> np.ndarray:
    """Nominal final postures, one row per grasp (default all 33), 16 or 12 columns."""
    numbers = GRASP_NUMBERS if grasps is None else tuple(grasps)
    if n_dof == 16:
        return np.stack([grasp(k).posture_16_deg(dip_pip_ratio) for k in numbers])
    if n_dof == 12:
        return np.stack([grasp(k).posture_12_deg() for k in numbers])
    raise ConfigError(f"n_dof {n_dof!r}; valid: 12, 16")


def rest_posture_deg(dip_pip_ratio: float = DEFAULT_DIP_PIP_RATIO, n_dof: int = 16) -> np.ndarray:
    """The start posture `REST_POSTURE_12_DEG`, in 16 or 12 DOF."""
    rest = np.array(REST_POSTURE_12_DEG, dtype=np.float64)
    if n_dof == 12:
        return rest
    if n_dof == 16:
        return HandCoupling(dip_pip_ratio).expand(rest)
    raise ConfigError(f"n_dof {n_dof!r}; valid: 12, 16")


def clip_to_ranges(angles_16_deg: np.ndarray) -> np.ndarray:
    """Clip 16-joint angles (last axis) to `JOINT_RANGES_DEG`."""
    return np.clip(angles_16_deg, _LOWER_16, _UPPER_16)


@dataclass(frozen=True)
class HandCoupling:
    """The DIP-PIP coupling DIP = ``dip_pip_ratio`` x PIP that reduces 16 joints to 12 DOF
    (Sec. II-A of the grasp-prediction paper, citing Liu & Xiong 2014).

    ``reduce`` keeps the thumb joints and MCPs and, with ``mode="least_squares"``, replaces
    each PIP by the least-squares estimate from its measured PIP and DIP under the coupling,
    (PIP + r DIP) / (1 + r^2), which uses both sensors against noise and returns PIP exactly
    on coupled data; ``mode="drop"`` just drops the DIPs.
    """

    dip_pip_ratio: float = DEFAULT_DIP_PIP_RATIO
    mode: str = "least_squares"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.dip_pip_ratio) and 0.0 <= self.dip_pip_ratio <= 2.0):
            raise ConfigError(f"dip_pip_ratio must lie in [0, 2], got {self.dip_pip_ratio!r}")
        if self.mode not in ("least_squares", "drop"):
            raise ConfigError(f"coupling mode {self.mode!r}; valid: least_squares, drop")

    def reduce(self, angles_16_deg: np.ndarray) -> np.ndarray:
        """16 joints -> 12 DOF (last axis), order `JOINT_NAMES_16` -> `JOINT_NAMES_12`."""
        a = np.asarray(angles_16_deg, dtype=np.float64)
        if a.shape[-1] != 16:
            raise ConfigError(f"expected 16 joint angles on the last axis, got shape {a.shape}")
        out = a[..., _KEEP_16].copy()
        if self.mode == "least_squares":
            r = self.dip_pip_ratio
            out[..., _PIP_12] = (a[..., _PIP_16] + r * a[..., _DIP_16]) / (1.0 + r * r)
        return out

    def expand(self, angles_12_deg: np.ndarray) -> np.ndarray:
        """12 DOF -> 16 joints with DIP = ratio x PIP."""
        a = np.asarray(angles_12_deg, dtype=np.float64)
        if a.shape[-1] != 12:
            raise ConfigError(f"expected 12 DOF on the last axis, got shape {a.shape}")
        out = np.empty(a.shape[:-1] + (16,), dtype=np.float64)
        out[..., _KEEP_16] = a
        out[..., _DIP_16] = self.dip_pip_ratio * a[..., _PIP_12]
        return out
