"""Grasp trajectories: a **synthetic** HUST-like generator and a loader for real recordings.

The HUST data set (30 subjects x 33 Feix grasps x 3 objects x 3 trials, 16 joint angles
from the start of motion to grasp completion "at regular intervals", Sec. II-A of the
grasp-prediction paper) was not obtainable. `generate_dataset` makes data of the same shape
from the nominal postures of `hapticsim.prediction.grasps`. **Everything it returns is
synthetic**: the per-subject spread, object and trial perturbations, durations and profiles
are modelling choices documented on `SyntheticDatasetParams`, not measurements.

File format (`load_trajectories` / `save_trajectories`): one row per sample, long format,
as CSV with a header row or as NPZ with one 1-D array per column. Columns:
``subject, grasp, object, trial`` (integers; grasp is the Feix number 1..33),
``time_s`` (seconds, strictly increasing within a trial) and the 16 joint angles in degrees
named ``<joint>_deg`` for each joint of `JOINT_NAMES_16` (``thumb_cmc_rot_deg``,
``thumb_abd_deg``, ..., ``little_dip_deg``). Extra columns are ignored. A trial is the set
of rows sharing (subject, grasp, object, trial); rows need not be contiguous or sorted.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.prediction.grasps import (
    DEFAULT_DIP_PIP_RATIO,
    FINGERS,
    GRASP_NUMBERS,
    JOINT_NAMES_12,
    JOINT_NAMES_16,
    HandCoupling,
    clip_to_ranges,
    final_postures_deg,
    rest_posture_deg,
)

__all__ = [
    "ID_COLUMNS",
    "TIME_COLUMN",
    "ANGLE_COLUMNS",
    "FILE_COLUMNS",
    "Trial",
    "TrajectoryDataset",
    "SyntheticDatasetParams",
    "minimum_jerk",
    "generate_dataset",
    "load_trajectories",
    "save_trajectories",
]

ID_COLUMNS: tuple[str, ...] = ("subject", "grasp", "object", "trial")
TIME_COLUMN = "time_s"
ANGLE_COLUMNS: tuple[str, ...] = tuple(f"{name}_deg" for name in JOINT_NAMES_16)
FILE_COLUMNS: tuple[str, ...] = ID_COLUMNS + (TIME_COLUMN,) + ANGLE_COLUMNS


def _frozen_array(values, dtype=np.float64) -> np.ndarray:
    array = np.array(values, dtype=dtype, copy=True)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Trial:
    """One reach-to-grasp: ``angles_deg`` (n, 16) sampled at ``time_s`` (n,), from the start
    of motion (time 0) to grasp completion. ``target_deg`` is the final posture the
    generator aimed at (None for loaded data)."""

    subject: int
    grasp: int
    object: int
    trial: int
    time_s: np.ndarray
    angles_deg: np.ndarray
    target_deg: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "time_s", _frozen_array(self.time_s))
        object.__setattr__(self, "angles_deg", _frozen_array(self.angles_deg))
        if self.target_deg is not None:
            object.__setattr__(self, "target_deg", _frozen_array(self.target_deg))
        n = self.time_s.shape[0]
        if self.time_s.ndim != 1 or n < 2:
            raise ConfigError(f"{self.key}: time_s must be 1-D with >= 2 samples, got shape {self.time_s.shape}")
        if self.angles_deg.shape != (n, 16):
            raise ConfigError(f"{self.key}: angles_deg must have shape ({n}, 16), got {self.angles_deg.shape}")
        if np.any(np.diff(self.time_s) <= 0.0):
            raise ConfigError(f"{self.key}: time_s must be strictly increasing")

    @property
    def key(self) -> tuple[int, int, int, int]:
        return (self.subject, self.grasp, self.object, self.trial)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    def angles_12_deg(self, coupling: HandCoupling | None = None) -> np.ndarray:
        """The trial reduced to 12 DOF with `HandCoupling` (default ratio 2/3)."""
        return (coupling or HandCoupling()).reduce(self.angles_deg)


@dataclass(frozen=True)
class TrajectoryDataset:
    """A set of trials; ``synthetic`` says whether the generator made them."""

    trials: tuple[Trial, ...]
    synthetic: bool
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "trials", tuple(self.trials))
        if not self.trials:
            raise ConfigError("a TrajectoryDataset needs at least one trial")
        keys = [t.key for t in self.trials]
        if len(set(keys)) != len(keys):
            raise ConfigError("duplicate (subject, grasp, object, trial) keys in the dataset")

    @property
    def subjects(self) -> tuple[int, ...]:
        return tuple(sorted({t.subject for t in self.trials}))

    @property
    def grasps(self) -> tuple[int, ...]:
        return tuple(sorted({t.grasp for t in self.trials}))

    def select(self, subject: int | None = None, grasp: int | None = None) -> tuple[Trial, ...]:
        """Trials of one subject and/or grasp, in dataset order."""
        if subject is not None and subject not in self.subjects:
            raise ConfigError(f"no subject {subject!r}; valid: {', '.join(map(str, self.subjects))}")
        return tuple(
            t for t in self.trials
            if (subject is None or t.subject == subject) and (grasp is None or t.grasp == grasp)
        )  # fmt: skip

    def __len__(self) -> int:
        return len(self.trials)


def minimum_jerk(tau: np.ndarray) -> np.ndarray:
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1], clipped outside (Flash & Hogan 1985)."""
    x = np.clip(tau, 0.0, 1.0)
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def _preshape_bump(tau: np.ndarray) -> np.ndarray:
    """tau^4 (1 - tau)^2 scaled to peak 1 at tau = 2/3 (peak aperture about two-thirds into the
    reach, Hu et al. 2005); zero value and slope at both ends."""
    x = np.clip(tau, 0.0, 1.0)
    return x**4 * (1.0 - x) ** 2 / ((2.0 / 3.0) ** 4 * (1.0 / 3.0) ** 2)


@dataclass(frozen=True)
class SyntheticDatasetParams:
    """Knobs of the **synthetic** HUST-like generator (all our modelling choices).

    Sizes: HUST has 30 subjects; the default 10 keeps evaluation quick (`hust_size` gives 30).
    3 objects per grasp and 3 trials per object as in HUST.

    Postures (degrees, 16 joints, clipped to `JOINT_RANGES_DEG`). Final posture of a trial =
    rest + hand-size-scaled (nominal - rest) + subject offset (one per joint, all grasps) +
    subject-grasp offset (personal style) + object offset (drawn once per grasp and object,
    shared by all subjects, as HUST used the same objects) + trial offset. FACTS Sec. 4 gives
    within-subject final-posture SDs of 3-10 deg (Santello 1998) and no between-subject SD per
    grasp ("not found"); the defaults sit at the low end. ``hand_size_sd``: SD of a subject's
    hand-size factor (1 = average); a smaller hand flexes more for the same object, by
    ``hand_size_flexion_gain`` x (1 - size) of the excursion (our assumption).

    Timing. Duration = subject mean (``mean_duration_s`` x (1 + N(0, subject_duration_sd)))
    x lognormal(0, ``trial_duration_sd``); 0.9-1 s matches Santello's ~900 ms movement time.
    Each joint follows a minimum-jerk profile over its own window [onset, end] inside the
    trial, onset ~ U(0, ``onset_jitter``) and end ~ 1 - U(0, ``end_jitter``) (fractions of
    the duration), so every joint starts at rest and ends at the target with zero velocity.
    Finger MCPs first extend by ``preshape_open_deg`` (hand opening, peak at 2/3 of the
    joint's window) before closing, as Santello and Jeannerod describe (FACTS Sec. 5).
    Samples at ``sample_rate_hz`` (HUST's rate is not given; 20 Hz is the RML glove's) from
    0 to the duration rounded to a whole number of periods.

    DIP: ratio x PIP with the ratio per subject = ``dip_pip_ratio`` x (1 + N(0, dip_ratio_sd)).
    """

    n_subjects: int = 10
    grasps: tuple[int, ...] = GRASP_NUMBERS
    n_objects: int = 3
    n_trials: int = 3
    sample_rate_hz: float = 20.0
    mean_duration_s: float = 1.0
    subject_duration_sd: float = 0.1
    trial_duration_sd: float = 0.1
    hand_size_sd: float = 0.07
    hand_size_flexion_gain: float = 1.0
    subject_offset_sd_deg: float = 3.0
    subject_grasp_offset_sd_deg: float = 3.0
    object_offset_sd_deg: float = 3.0
    trial_offset_sd_deg: float = 2.0
    rest_offset_sd_deg: float = 2.0
    onset_jitter: float = 0.1
    end_jitter: float = 0.1
    preshape_open_deg: float = 8.0
    dip_pip_ratio: float = DEFAULT_DIP_PIP_RATIO
    dip_ratio_sd: float = 0.05

    def __post_init__(self) -> None:
        for name in ("n_subjects", "n_objects", "n_trials"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        bad = [k for k in self.grasps if k not in GRASP_NUMBERS]
        if bad or not self.grasps or len(set(self.grasps)) != len(self.grasps):
            raise ConfigError(f"grasps must be distinct Feix numbers; invalid {bad}; valid: 1..33")
        if not self.sample_rate_hz > 0 or not self.mean_duration_s > 0:
            raise ConfigError("sample_rate_hz and mean_duration_s must be > 0")
        if not (0.0 <= self.onset_jitter < 0.5 and 0.0 <= self.end_jitter < 0.5):
            raise ConfigError("onset_jitter and end_jitter must lie in [0, 0.5)")
        for name in ("subject_duration_sd", "trial_duration_sd", "hand_size_sd", "subject_offset_sd_deg",
                     "subject_grasp_offset_sd_deg", "object_offset_sd_deg", "trial_offset_sd_deg",
                     "rest_offset_sd_deg", "dip_ratio_sd", "preshape_open_deg"):  # fmt: skip
            if getattr(self, name) < 0:
                raise ConfigError(f"{name} must be >= 0, got {getattr(self, name)!r}")

    @classmethod
    def hust_size(cls, **overrides) -> SyntheticDatasetParams:
        """HUST's size: 30 subjects (3 objects x 3 trials per grasp as by default)."""
        return cls(**{"n_subjects": 30, **overrides})

    @classmethod
    def noiseless(cls, **overrides) -> SyntheticDatasetParams:
        """No posture spread and no timing jitter (every trial of a grasp is the same path
        up to its duration): for tests."""
        zero = dict(subject_duration_sd=0.0, trial_duration_sd=0.0, hand_size_sd=0.0,
                    subject_offset_sd_deg=0.0, subject_grasp_offset_sd_deg=0.0, object_offset_sd_deg=0.0,
                    trial_offset_sd_deg=0.0, rest_offset_sd_deg=0.0, onset_jitter=0.0, end_jitter=0.0,
                    dip_ratio_sd=0.0)  # fmt: skip
        return cls(**{**zero, **overrides})


_FINGER_MCP_16 = np.array([JOINT_NAMES_16.index(f"{f}_mcp") for f in FINGERS])
_PIP_16 = np.array([JOINT_NAMES_16.index(f"{f}_pip") for f in FINGERS])
_DIP_16 = np.array([JOINT_NAMES_16.index(f"{f}_dip") for f in FINGERS])
_is_flexion_12 = np.array([n.endswith(("_mcp", "_pip", "_ip")) for n in JOINT_NAMES_12])


def _trajectory(rest, target, time_s, duration_s, onsets, ends, preshape_deg) -> np.ndarray:
    """Per-joint minimum-jerk paths rest -> target over each joint's [onset, end] window."""
    u = time_s[:, None] / duration_s
    tau = (u - onsets[None, :]) / (ends - onsets)[None, :]
    angles = rest[None, :] + (target - rest)[None, :] * minimum_jerk(tau)
    angles[:, _FINGER_MCP_16] -= preshape_deg * _preshape_bump(tau[:, _FINGER_MCP_16])
    return angles


def generate_dataset(
    params: SyntheticDatasetParams = SyntheticDatasetParams(), *, rng: np.random.Generator
) -> TrajectoryDataset:
    """A **synthetic** HUST-like data set (see `SyntheticDatasetParams`), deterministic per ``rng`` seed.

    Subjects are numbered 1..n, objects and trials 1..3; each subject draws from its own
    child generator, so subject s is the same whatever ``n_subjects`` is.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got {type(rng).__name__}")
    p = params
    grasps = tuple(p.grasps)
    object_rng, subjects_rng = rng.spawn(2)
    nominal = final_postures_deg(grasps, p.dip_pip_ratio)  # (G, 16)
    object_offsets = object_rng.normal(0.0, p.object_offset_sd_deg, size=(len(grasps), p.n_objects, 12))
    dt_s = 1.0 / p.sample_rate_hz
    trials: list[Trial] = []
    for s_index, s_rng in enumerate(subjects_rng.spawn(p.n_subjects)):
        subject = s_index + 1
        size = 1.0 + p.hand_size_sd * s_rng.standard_normal()
        flex_gain = 1.0 + p.hand_size_flexion_gain * (1.0 - size)
        dip_ratio = p.dip_pip_ratio * (1.0 + p.dip_ratio_sd * s_rng.standard_normal())
        coupling = HandCoupling(float(np.clip(dip_ratio, 0.0, 2.0)))
        subject_offset = s_rng.normal(0.0, p.subject_offset_sd_deg, size=12)
        mean_duration_s = p.mean_duration_s * max(0.5, 1.0 + p.subject_duration_sd * s_rng.standard_normal())
        rest_nominal = rest_posture_deg(n_dof=12)
        for g_index, k in enumerate(grasps):
            style = s_rng.normal(0.0, p.subject_grasp_offset_sd_deg, size=12)
            nominal_12 = np.delete(nominal[g_index], _DIP_16)
            for obj in range(p.n_objects):
                for rep in range(p.n_trials):
                    rest_12 = rest_nominal + s_rng.normal(0.0, p.rest_offset_sd_deg, size=12)
                    excursion = nominal_12 - rest_nominal
                    excursion_scale = np.where(_is_flexion_12, flex_gain, 1.0)
                    trial_offset = s_rng.normal(0.0, p.trial_offset_sd_deg, 12)
                    target_12 = (rest_nominal + excursion * excursion_scale + subject_offset + style
                                 + object_offsets[g_index, obj] + trial_offset)  # fmt: skip
                    rest = clip_to_ranges(coupling.expand(rest_12))
                    target = clip_to_ranges(coupling.expand(target_12))
                    duration_s = mean_duration_s * math.exp(p.trial_duration_sd * s_rng.standard_normal())
                    n_periods = max(2, round(duration_s / dt_s))
                    duration_s = n_periods * dt_s
                    time_s = np.arange(n_periods + 1) * dt_s
                    onsets = s_rng.uniform(0.0, p.onset_jitter, size=16) if p.onset_jitter > 0 else np.zeros(16)
                    ends = 1.0 - (s_rng.uniform(0.0, p.end_jitter, size=16) if p.end_jitter > 0 else np.zeros(16))
                    # A DIP moves with its PIP (coupled in time as in posture).
                    onsets[_DIP_16], ends[_DIP_16] = onsets[_PIP_16], ends[_PIP_16]
                    angles = _trajectory(rest, target, time_s, duration_s, onsets, ends, p.preshape_open_deg)
                    angles[-1] = target
                    trials.append(Trial(subject, k, obj + 1, rep + 1, time_s, angles, target))
    description = (
        f"SYNTHETIC HUST-like data: {p.n_subjects} subjects x {len(grasps)} grasps x {p.n_objects} objects x "
        f"{p.n_trials} trials at {p.sample_rate_hz:g} Hz (hapticsim.prediction.dataset.generate_dataset)"
    )
    return TrajectoryDataset(tuple(trials), synthetic=True, description=description)


# ----- files -------------------------------------------------------------------------------
def _read_columns(path: Path) -> dict[str, np.ndarray]:
    suffix = path.suffix.lower()
    if suffix == ".npz":
        with np.load(path, allow_pickle=False) as data:
            return {name: np.asarray(data[name]) for name in data.files}
    if suffix == ".csv":
        with path.open(newline="") as f:
            reader = csv.reader(f)
            try:
                header = [h.strip() for h in next(reader)]
            except StopIteration:
                raise ConfigError(f"{path}: empty file; expected a header row with {', '.join(FILE_COLUMNS)}") from None
            rows = [row for row in reader if row]
        columns: dict[str, list[str]] = {h: [] for h in header}
        for line_no, row in enumerate(rows, start=2):
            if len(row) != len(header):
                raise ConfigError(f"{path}: line {line_no} has {len(row)} fields, the header has {len(header)}")
            for h, value in zip(header, row, strict=True):
                columns[h].append(value.strip())
        return {h: np.array(v, dtype=object) for h, v in columns.items()}
    raise ConfigError(f"{path}: unknown file type {suffix!r}; valid: .csv, .npz")


def _numeric(path: Path, name: str, values: np.ndarray, integer: bool) -> np.ndarray:
    try:
        out = values.astype(np.float64)
    except (TypeError, ValueError):
        for row, v in enumerate(values):
            try:
                float(v)
            except (TypeError, ValueError):
                raise ConfigError(f"{path}: column {name!r}, data row {row + 1}: {v!r} is not a number") from None
        raise
    if out.ndim != 1:
        raise ConfigError(f"{path}: column {name!r} must be 1-D, got shape {out.shape}")
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        raise ConfigError(f"{path}: column {name!r}, data row {bad[0] + 1}: value is not finite")
    if integer:
        frac = np.flatnonzero(out != np.round(out))
        if frac.size:
            raise ConfigError(f"{path}: column {name!r}, data row {frac[0] + 1}: {values[frac[0]]!r} is not an integer")
    return out


def load_trajectories(path: str | Path) -> TrajectoryDataset:
    """Read trials from a CSV or NPZ file in the module's format (``synthetic=False``).

    Raises `ConfigError` naming the file and the column (and row or trial) for a missing
    column, a non-numeric or non-finite value, a grasp outside 1..33, columns of unequal
    length, or repeated times within a trial.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    raw = _read_columns(path)
    missing = [c for c in FILE_COLUMNS if c not in raw]
    if missing:
        raise ConfigError(
            f"{path}: missing column(s) {', '.join(repr(c) for c in missing)}; "
            f"expected columns: {', '.join(FILE_COLUMNS)}"
        )
    lengths = {c: len(raw[c]) for c in FILE_COLUMNS}
    if len(set(lengths.values())) != 1:
        raise ConfigError(f"{path}: columns have different lengths: {lengths}")
    if lengths[TIME_COLUMN] == 0:
        raise ConfigError(f"{path}: no data rows")
    ids = np.stack([_numeric(path, c, raw[c], integer=True) for c in ID_COLUMNS], axis=1).astype(np.int64)
    time_s = _numeric(path, TIME_COLUMN, raw[TIME_COLUMN], integer=False)
    angles = np.stack([_numeric(path, c, raw[c], integer=False) for c in ANGLE_COLUMNS], axis=1)
    bad_grasp = np.flatnonzero(~np.isin(ids[:, 1], GRASP_NUMBERS))
    if bad_grasp.size:
        raise ConfigError(
            f"{path}: column 'grasp', data row {bad_grasp[0] + 1}: {ids[bad_grasp[0], 1]} is not a Feix grasp; "
            "valid: 1..33"
        )
    keys, inverse = np.unique(ids, axis=0, return_inverse=True)
    trials = []
    for t_index, key in enumerate(keys):
        rows = np.flatnonzero(inverse.ravel() == t_index)
        rows = rows[np.argsort(time_s[rows], kind="stable")]
        t = time_s[rows]
        name = "subject {}, grasp {}, object {}, trial {}".format(*key.tolist())
        if t.size < 2:
            raise ConfigError(f"{path}: {name} has {t.size} sample; a trial needs at least 2")
        if np.any(np.diff(t) <= 0.0):
            raise ConfigError(f"{path}: {name}: column 'time_s' repeats a time")
        trials.append(Trial(*(int(v) for v in key), t, angles[rows]))
    return TrajectoryDataset(tuple(trials), synthetic=False, description=f"loaded from {path}")


def save_trajectories(dataset: TrajectoryDataset | Iterable[Trial], path: str | Path) -> Path:
    """Write trials in the module's format; the suffix (.csv or .npz) picks the container."""
    path = Path(path)
    trials: Sequence[Trial] = dataset.trials if isinstance(dataset, TrajectoryDataset) else tuple(dataset)
    n = sum(len(t.time_s) for t in trials)
    ids = np.empty((n, 4), dtype=np.int64)
    data = np.empty((n, 17), dtype=np.float64)
    row = 0
    for t in trials:
        m = len(t.time_s)
        ids[row : row + m] = t.key
        data[row : row + m, 0] = t.time_s
        data[row : row + m, 1:] = t.angles_deg
        row += m
    suffix = path.suffix.lower()
    if suffix == ".npz":
        columns = {c: ids[:, i] for i, c in enumerate(ID_COLUMNS)}
        columns.update({c: data[:, i] for i, c in enumerate((TIME_COLUMN,) + ANGLE_COLUMNS)})
        np.savez_compressed(path, **columns)
    elif suffix == ".csv":
        with path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(FILE_COLUMNS)
            for i in range(n):
                writer.writerow([*ids[i].tolist(), *(repr(float(v)) for v in data[i])])
    else:
        raise ConfigError(f"{path}: unknown file type {suffix!r}; valid: .csv, .npz")
    return path
