"""The RML glove experiment of Sec. III-B of the grasp-prediction paper, in simulation.

Data set. The paper recorded the five MCP angles (potentiometers, 20 Hz, U(-6.3, 6.3) deg
noise) of four healthy subjects wearing the glove with its SEAs disconnected, each doing five
grasps (medium cylinder, ring, tripod, quadpod, ventral = Feix 3, 31, 14, 27, 32; see
`hapticsim.human.wearer.GLOVE_GRASPS`) on three objects, ten times each. `generate_glove_dataset`
records the same protocol from the **MuJoCo glove model** (`GloveMujocoPlant` with
``sea_connected=False``, 1 kHz physics, the plant's own potentiometer model) driven by the
simulated wearer (`SimulatedWearer`, the plant's hand: minimum-jerk reach tracked by joint
torques), the motors held at 0 through the glove's one loop (`GloveAssistLoop`). Every trial
runs the full physics; nothing is drawn from a shortcut. **The recordings are synthetic**: the
wearer and the spread between subjects, objects and trials are our modelling choices
(`GloveDatasetParams`), not measurements.

Accuracy. `evaluate_glove` runs the trajectory-based predictor (Sec. II-C, Eq. 10-17) per
subject on the recordings as they are (their own potentiometer noise; no Eq. 20 noise is
added), leave-one-trial-out by default or on the paper's split (first five trials of each
object train, last five test). The PCA (Eq. 1-4) keeps 5 components: each recording is first
expanded by the glove's coupling (Eq. 21: PIP = MCP / 1.02, DIP = MCP / 1.15; thumb IP = MCP /
1.167, the model's thumb coupling), 14 angles of rank 5, so the PCs beyond the fifth are zero
as the paper reports. Accuracy at 25, 75 and 100 % of the motion and the 5x5 confusion matrix
(Fig. 11: rows normalised per subject, mean and SD over subjects) come from the shared
`hapticsim.prediction.evaluate.TrajectoryEvaluation`.

The streaming predictor and its training live in `systems/glove/predictor.py`
(`GlovePredictor`, `expand_eq21` are re-exported here). This module needs MuJoCo (the plant);
`hapticsim.prediction` does not import it. The true MCP angles of a `GloveTrial` come from the
plant's `truth`: recording needs a simulating plant.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.human.wearer import GLOVE_GRASP_NAMES, GLOVE_GRASPS, MOTOR_RANGE_DEG, SimulatedWearer, \
    WearerParams, glove_mcp_target_rad
from hapticsim.prediction.evaluate import EvaluationParams, TrajectoryEvaluation, evaluate_trajectory
from hapticsim.prediction.pca import PcaModel, fit_pca
from hapticsim.prediction.trajectory import GpParams, TrajectoryParams
from hapticsim.systems.glove.frames import GLOVE_DIGITS, GloveCommand
from hapticsim.systems.glove.loop import GloveAssistLoop
from hapticsim.systems.glove.plant import POT_NOISE_DEG, POT_RATE_HZ, GloveMujocoPlant
from hapticsim.systems.glove.predictor import GlovePredictor, expand_eq21, fit_glove_predictor

__all__ = [
    "GLOVE_FEIX",
    "GLOVE_SHORT_NAMES",
    "GLOVE_EXPANDED_NAMES",
    "PAPER_GLOVE_ACCURACY",
    "PAPER_FIG_11_MEAN",
    "PAPER_FIG_11_SD",
    "GloveDatasetParams",
    "GloveTrial",
    "GloveDataset",
    "GloveEvaluationParams",
    "GlovePredictor",
    "expand_eq21",
    "generate_glove_dataset",
    "evaluate_glove",
    "glove_pca_spectrum",
    "train_glove_predictor",
]

#: Feix numbers of the glove grasps, in `GLOVE_GRASP_NAMES` order (the class order everywhere here).
GLOVE_FEIX: tuple[int, ...] = tuple(GLOVE_GRASPS[n] for n in GLOVE_GRASP_NAMES)
#: Fig. 11's labels.
GLOVE_SHORT_NAMES: dict[str, str] = {"medium_cylinder": "cyl", "ring": "ring", "tripod": "tri", "quadpod": "qd",
                                     "ventral": "ven"}  # fmt: skip
#: The 14 angles of `expand_eq21`.
GLOVE_EXPANDED_NAMES: tuple[str, ...] = ("thumb_mcp", "thumb_ip") + tuple(
    f"{d}_{j}" for d in GLOVE_DIGITS[1:] for j in ("mcp", "pip", "dip")
)

#: Sec. III-B: accuracy [%] of the trajectory predictor on the glove at 25 / 75 / 100 % of the
#: motion, (mean, SD); the paper gives an SD only at 25 %.
PAPER_GLOVE_ACCURACY: dict[float, tuple[float, float]] = {0.25: (68.45, 6.21), 0.75: (87.86, math.nan),
                                                          1.0: (90.00, math.nan)}  # fmt: skip
#: Fig. 11 (at 25 % of the motion), re-ordered to `GLOVE_GRASP_NAMES` (cyl, ring, tri, qd, ven):
#: row = true grasp, column = predicted; mean and (SD) over the experiment.
PAPER_FIG_11_MEAN = np.array([
    [0.98, 0.01, 0.01, 0.00, 0.00],
    [0.03, 0.57, 0.21, 0.06, 0.12],
    [0.07, 0.16, 0.65, 0.04, 0.07],
    [0.04, 0.06, 0.01, 0.83, 0.06],
    [0.07, 0.31, 0.11, 0.13, 0.38],
])  # fmt: skip
PAPER_FIG_11_SD = np.array([
    [0.03, 0.01, 0.01, 0.00, 0.00],
    [0.04, 0.15, 0.15, 0.08, 0.18],
    [0.06, 0.11, 0.12, 0.03, 0.06],
    [0.03, 0.04, 0.01, 0.10, 0.08],
    [0.05, 0.22, 0.09, 0.19, 0.22],
])  # fmt: skip
for _a in (PAPER_FIG_11_MEAN, PAPER_FIG_11_SD):
    _a.setflags(write=False)

@dataclass(frozen=True)
class GloveDatasetParams:
    """Knobs of the simulated glove recordings (sizes as in Sec. III-B; the rest our choices).

    Sizes: ``n_subjects`` 4, 3 objects per grasp, ``n_trials`` 10 per object, the five grasps.
    A trial's MCP targets [deg] = the grasp's nominal targets (`glove_mcp_target_rad`) + a
    subject offset per digit (glove fit and hand: the paper's "mapping ... different depending
    on the fit of the glove") + a subject-grasp offset (personal style) + an object offset
    (drawn once per grasp and object, shared by subjects, who used the same objects) + a trial
    offset, clipped to the glove's range (`MOTOR_RANGE_DEG`). FACTS-grasps Sec. 4 gives
    within-subject final-posture SDs of 3-10 deg; the defaults sit at its low end, as in
    `SyntheticDatasetParams`.

    Timing and motor behaviour come from the wearer model (`WearerParams`): each subject
    scales the reach-duration range (1.0-1.6 s) by 1 + N(0, ``subject_duration_sd``) and the
    torque gains by 1 + N(0, ``subject_gain_sd``); each trial draws its duration in that range
    and its movement onset 0.1 s after reset plus a U(0, 1 / ``sample_rate_hz``) phase against
    the potentiometer clock. A recording runs from the first potentiometer sample at or
    after the onset (time 0, "the start of motion") to the first sample after the minimum-jerk
    path's end at which every true MCP speed is below ``settle_speed_deg_s`` (at most
    ``max_settle_s`` later): "the completion of the grasp". ``impairment``: of the recorded
    wearers (0: the paper's healthy subjects).
    """

    n_subjects: int = 4
    grasps: tuple[str, ...] = GLOVE_GRASP_NAMES
    n_objects: int = 3
    n_trials: int = 10
    sample_rate_hz: float = POT_RATE_HZ
    pot_noise_deg: float = POT_NOISE_DEG
    subject_offset_sd_deg: float = 3.0
    subject_grasp_offset_sd_deg: float = 3.0
    object_offset_sd_deg: float = 3.0
    trial_offset_sd_deg: float = 2.0
    subject_duration_sd: float = 0.1
    subject_gain_sd: float = 0.1
    settle_speed_deg_s: float = 10.0
    max_settle_s: float = 0.5
    impairment: float = 0.0
    wearer: WearerParams = field(default_factory=WearerParams)

    def __post_init__(self) -> None:
        object.__setattr__(self, "grasps", tuple(self.grasps))
        for name in ("n_subjects", "n_objects", "n_trials"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise ConfigError(f"{name} must be an integer >= 1, got {value!r}")
        bad = [g for g in self.grasps if g not in GLOVE_GRASP_NAMES]
        if bad or not self.grasps or len(set(self.grasps)) != len(self.grasps):
            raise ConfigError(f"grasps must be distinct glove grasps; invalid {bad}; "
                              f"valid: {', '.join(GLOVE_GRASP_NAMES)}")
        period_ms = 1000.0 / self.sample_rate_hz if self.sample_rate_hz > 0 else math.nan
        if not (math.isfinite(period_ms) and abs(period_ms - round(period_ms)) < 1e-9):
            raise ConfigError(f"sample_rate_hz must give a whole number of 1 ms physics steps, "
                              f"got {self.sample_rate_hz}")
        for name in ("pot_noise_deg", "subject_offset_sd_deg", "subject_grasp_offset_sd_deg", "object_offset_sd_deg",
                     "trial_offset_sd_deg", "subject_duration_sd", "subject_gain_sd", "max_settle_s"):  # fmt: skip
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"{name} must be >= 0, got {value!r}")
        if not self.settle_speed_deg_s > 0:
            raise ConfigError(f"settle_speed_deg_s must be > 0, got {self.settle_speed_deg_s!r}")
        if not (math.isfinite(self.impairment) and 0.0 <= self.impairment < 1.0):
            raise ConfigError(f"impairment must lie in [0, 1), got {self.impairment!r}")


def _frozen(values) -> np.ndarray:
    array = np.array(values, dtype=np.float64, copy=True)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class GloveTrial:
    """One recorded reach: ``mcp_deg`` (n, 5) the potentiometer readings at ``time_s`` (n,)
    (0 = the first sample of the motion, 1 / 20 Hz apart), ``true_mcp_deg`` the physics' MCP
    angles at the same instants, ``target_deg`` (5,) what the wearer aimed at, ``duration_s``
    the wearer's minimum-jerk duration T. Digits in `GLOVE_DIGITS` order."""

    subject: int
    grasp: str
    object: int
    trial: int
    time_s: np.ndarray
    mcp_deg: np.ndarray
    true_mcp_deg: np.ndarray
    target_deg: np.ndarray
    duration_s: float

    def __post_init__(self) -> None:
        for name in ("time_s", "mcp_deg", "true_mcp_deg", "target_deg"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        n = self.time_s.size
        if self.time_s.ndim != 1 or n < 2 or np.any(np.diff(self.time_s) <= 0):
            raise ConfigError(f"{self.key}: time_s must be 1-D, increasing, with >= 2 samples")
        if self.mcp_deg.shape != (n, 5) or self.true_mcp_deg.shape != (n, 5) or self.target_deg.shape != (5,):
            raise ConfigError(f"{self.key}: mcp_deg and true_mcp_deg must be ({n}, 5) and target_deg (5,)")
        if self.grasp not in GLOVE_GRASPS:
            raise ConfigError(f"unknown grasp {self.grasp!r}; valid: {', '.join(GLOVE_GRASP_NAMES)}")

    @property
    def key(self) -> tuple[int, str, int, int]:
        return (self.subject, self.grasp, self.object, self.trial)

    @property
    def feix(self) -> int:
        """The Feix grasp number (`GLOVE_GRASPS`)."""
        return GLOVE_GRASPS[self.grasp]


@dataclass(frozen=True)
class GloveDataset:
    """Recorded glove trials; ``synthetic`` is True for `generate_glove_dataset`'s output."""

    trials: tuple[GloveTrial, ...]
    synthetic: bool = True
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "trials", tuple(self.trials))
        if not self.trials:
            raise ConfigError("a GloveDataset needs at least one trial")
        keys = [t.key for t in self.trials]
        if len(set(keys)) != len(keys):
            raise ConfigError("duplicate (subject, grasp, object, trial) keys in the glove data set")

    @property
    def subjects(self) -> tuple[int, ...]:
        return tuple(sorted({t.subject for t in self.trials}))

    @property
    def grasps(self) -> tuple[str, ...]:
        """Grasps present, in `GLOVE_GRASP_NAMES` order."""
        present = {t.grasp for t in self.trials}
        return tuple(g for g in GLOVE_GRASP_NAMES if g in present)

    def select(self, subject: int | None = None, grasp: str | None = None) -> tuple[GloveTrial, ...]:
        return tuple(t for t in self.trials
                     if (subject is None or t.subject == subject) and (grasp is None or t.grasp == grasp))  # fmt: skip

    def __len__(self) -> int:
        return len(self.trials)


def _record(loop: GloveAssistLoop, wearer: SimulatedWearer, p: GloveDatasetParams, grasp: str,
            target_deg: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run one reach in the plant; the potentiometer samples from the motion onset to its end."""
    frame = loop.reset(seed=int(rng.integers(2**31)))
    truth = loop.plant.truth
    phase_s = float(rng.uniform(0.0, 1.0 / p.sample_rate_hz))
    wearer.start(grasp, truth.mcp_rad(), rng=rng, start_time_s=frame.time_s + phase_s,
                 target_rad=np.radians(target_deg))  # fmt: skip
    path_end_s = wearer.onset_s + wearer.duration_s
    motors = GloveCommand(np.zeros(5))
    settle_rad_s = math.radians(p.settle_speed_deg_s)
    times, pots, trues = [], [], []
    while True:
        frame = loop.step(motors).frame
        t = frame.pot_sample_time_s
        if t >= wearer.onset_s - 1e-9:
            times.append(t)
            pots.append(frame.mcp_rad)
            trues.append(truth.mcp_rad())
        if t >= path_end_s - 1e-9 and (np.max(np.abs(truth.mcp_vel_rad_s())) < settle_rad_s
                                       or t >= path_end_s + p.max_settle_s - 1e-9):  # fmt: skip
            break
    time_s = np.array(times)
    return time_s - time_s[0], np.degrees(np.array(pots)), np.degrees(np.array(trues))


def generate_glove_dataset(
    params: GloveDatasetParams = GloveDatasetParams(),
    *,
    rng: np.random.Generator,
    subjects: Sequence[int] | None = None,
) -> GloveDataset:
    """Record the glove experiment in the MuJoCo model (see the module docstring and
    `GloveDatasetParams`); deterministic per ``rng`` seed.

    Subjects are numbered 1..n. Each subject, and each grasp within a subject, draws from its
    own child generator, so subject s, grasp g is the same whatever ``n_subjects``, ``grasps``
    or ``subjects`` (record only those, e.g. one per worker process) are.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got {type(rng).__name__}")
    p = params
    wanted = tuple(range(1, p.n_subjects + 1)) if subjects is None else tuple(int(s) for s in subjects)
    if not wanted or any(not 1 <= s <= p.n_subjects for s in wanted):
        raise ConfigError(f"subjects {list(wanted)}: valid 1..{p.n_subjects}")
    n_all = len(GLOVE_GRASP_NAMES)
    object_rng, subjects_rng = rng.spawn(2)
    object_offsets = object_rng.normal(0.0, p.object_offset_sd_deg, size=(n_all, p.n_objects, 5))
    low, high = np.array(MOTOR_RANGE_DEG).T
    plant = GloveMujocoPlant(control_dt_s=1.0 / p.sample_rate_hz, pot_rate_hz=p.sample_rate_hz,
                             pot_noise_deg=p.pot_noise_deg, sea_connected=False)  # fmt: skip
    loop = GloveAssistLoop(plant)
    trials: list[GloveTrial] = []
    for s_index, s_rng in enumerate(subjects_rng.spawn(p.n_subjects)):
        subject = s_index + 1
        if subject not in wanted:
            continue
        subject_offset = s_rng.normal(0.0, p.subject_offset_sd_deg, size=5)
        speed = max(0.5, 1.0 + p.subject_duration_sd * s_rng.standard_normal())
        gain = max(0.5, 1.0 + p.subject_gain_sd * s_rng.standard_normal())
        w = p.wearer
        wearer_params = dataclasses.replace(
            w, kp_nm_per_rad=w.kp_nm_per_rad * gain, tau_max_nm=w.tau_max_nm * gain,
            duration_s=(w.duration_s[0] * speed, w.duration_s[1] * speed))  # fmt: skip
        wearer = SimulatedWearer(p.impairment, wearer_params)
        plant.hand = wearer
        grasp_rngs = s_rng.spawn(n_all)
        for g_index, name in enumerate(GLOVE_GRASP_NAMES):
            if name not in p.grasps:
                continue
            g_rng = grasp_rngs[g_index]
            style = g_rng.normal(0.0, p.subject_grasp_offset_sd_deg, size=5)
            nominal = np.degrees(glove_mcp_target_rad(name))
            for obj in range(p.n_objects):
                for rep in range(p.n_trials):
                    offset = subject_offset + style + object_offsets[g_index, obj]
                    target = np.clip(nominal + offset + g_rng.normal(0.0, p.trial_offset_sd_deg, 5), low, high)
                    time_s, pot, true = _record(loop, wearer, p, name, target, g_rng)
                    trials.append(GloveTrial(subject, name, obj + 1, rep + 1, time_s, pot, true, target,
                                             wearer.duration_s))  # fmt: skip
    description = (
        f"SYNTHETIC glove recordings: {len(wanted)} of {p.n_subjects} simulated subjects x {len(p.grasps)} grasps x "
        f"{p.n_objects} objects x {p.n_trials} trials, MuJoCo RML glove (SEAs disconnected), MCP potentiometers at "
        f"{p.sample_rate_hz:g} Hz with U(-{p.pot_noise_deg:g}, {p.pot_noise_deg:g}) deg noise "
        "(hapticsim.systems.glove.experiment.generate_glove_dataset)"
    )
    return GloveDataset(tuple(trials), synthetic=True, description=description)


@dataclass(frozen=True)
class GloveEvaluationParams:
    """Sec. III-B evaluation. ``n_components``: 5 (the paper: "only five PCs"); ``eq21_expansion``:
    PCA on the 14 Eq. 21-coupled angles (True) or on the 5 MCPs; ``split``: "leave_one_out" or
    "half" (the paper's five training and five test trials per object); ``time_stretch``: 1 (the
    x1.5 of Sec. III-A was for the HUST simulation; recordings keep their own timing);
    ``report_fractions``: the paper's 25 / 75 / 100 %."""

    fractions: tuple[float, ...] = EvaluationParams().fractions
    report_fractions: tuple[float, ...] = (0.25, 0.75, 1.0)
    n_components: int = 5
    eq21_expansion: bool = True
    split: str = "leave_one_out"
    time_stretch: float = 1.0
    pca_postures: str = "final"
    gp: GpParams = field(default_factory=GpParams)
    trajectory: TrajectoryParams = field(default_factory=TrajectoryParams)

    def __post_init__(self) -> None:
        missing = [f for f in self.report_fractions if not np.any(np.isclose(self.fractions, f))]
        if missing:
            raise ConfigError(f"report_fractions {missing} must be among fractions {self.fractions}")
        limit = 14 if self.eq21_expansion else 5
        if not 1 <= self.n_components <= limit:
            raise ConfigError(f"n_components must lie in 1..{limit}, got {self.n_components!r}")


def _angles(trial: GloveTrial, expand: bool) -> np.ndarray:
    return expand_eq21(trial.mcp_deg) if expand else trial.mcp_deg


def evaluate_glove(dataset: GloveDataset, params: GloveEvaluationParams = GloveEvaluationParams()
                   ) -> TrajectoryEvaluation:  # fmt: skip
    """Accuracy of the trajectory predictor on glove recordings (Sec. III-B; see the module
    docstring). Classes are the Feix numbers of the grasps present, in `GLOVE_GRASP_NAMES` order."""
    trials = dataset.trials
    grasps = dataset.grasps
    return evaluate_trajectory(
        [t.subject for t in trials], [t.feix for t in trials], [t.time_s for t in trials],
        [_angles(t, params.eq21_expansion) for t in trials],
        classes=[GLOVE_GRASPS[g] for g in grasps], class_names=grasps, trial_number=[t.trial for t in trials],
        split=params.split, fractions=params.fractions, time_stretch=params.time_stretch,
        n_components=params.n_components, pca_postures=params.pca_postures, gp=params.gp,
        trajectory=params.trajectory, description=dataset.description,
    )  # fmt: skip


def glove_pca_spectrum(dataset: GloveDataset, eq21_expansion: bool = True) -> PcaModel:
    """PCA (Eq. 1-4) of all final postures of ``dataset`` with every component kept: with the
    Eq. 21 expansion, 14 components of which those beyond the fifth have zero variance."""
    finals = np.stack([_angles(t, eq21_expansion)[-1] for t in dataset.trials])
    return fit_pca(finals, finals.shape[1])


def train_glove_predictor(dataset: GloveDataset, params: GloveEvaluationParams = GloveEvaluationParams(),
                          max_history: int = 60) -> GlovePredictor:  # fmt: skip
    """A `GlovePredictor` trained on every trial of ``dataset`` (PCA of Eq. 1-4 on the final
    postures, GP table of Eq. 10-13), with the streaming history capped at ``max_history``."""
    grasps = dataset.grasps
    labels = np.array([grasps.index(t.grasp) for t in dataset.trials])
    angles = [_angles(t, params.eq21_expansion) for t in dataset.trials]
    trajectory = dataclasses.replace(params.trajectory, max_history=max_history)
    return fit_glove_predictor([t.time_s for t in dataset.trials], angles, labels, grasps, params.n_components,
                               params.gp, trajectory, params.eq21_expansion)


def one_blas_thread():
    """One BLAS thread per worker: the trials run in parallel processes and their matrices are
    small; multithreaded BLAS on a busy machine made the predictors several times slower (as in
    `controllers.glisp`). Uses threadpoolctl when installed; otherwise changes nothing."""
    try:
        from threadpoolctl import threadpool_limits  # optional dependency
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


@functools.lru_cache(maxsize=4)
def assist_predictor(seed: int, trials_per_object: int) -> GlovePredictor:
    """The assist's predictor (`bench glove`'s assist part, `run glove`, their replays),
    trained on glove subject 1's recordings with ``trials_per_object`` trials (once per
    process), always on one BLAS thread: the fit's last bits depend on the thread count, and
    the cached predictor must be the same whichever caller trains it first."""
    with one_blas_thread():
        data = generate_glove_dataset(GloveDatasetParams(n_subjects=1, n_trials=trials_per_object),
                                      rng=np.random.default_rng(seed))  # fmt: skip
        return train_glove_predictor(data)
