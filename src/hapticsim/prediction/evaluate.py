"""The evaluation of Sec. III-A of the grasp-prediction paper, on any `TrajectoryDataset`.

Protocol (per subject, models are per subject as in the paper: nine trials per grasp):
for every trial of the subject, train on the subject's other trials (leave the test trial
out: PCA of Eq. 1-4, the GP table of Eq. 10-13, the regression poses of Eq. 7-8), add
U(-5 deg, 5 deg) to every joint angle of the test trial (Eq. 20), reduce it to 12 DOF, and
run both predictors; the trajectory predictor sees the time indexes stretched x1.5 ("to
necessitate the use of (15)"), the regression predictor the original ones.

Metrics. A prediction is *absolutely* right when it names the test grasp and
*heuristically* right when it is absolutely right, in the same Table II group, or within a
mean joint error of 20 deg (mean |difference| over the 16 joints of the subject's mean final
postures of the two grasps). Table I: trajectory prediction at 25 % of the motion;
regression prediction when its confidence first crosses the threshold, with the percentage
of motion that took (a trial that never converges counts as wrong). Accuracy against the
percentage of motion completed (Fig. 6) for both, and 33x33 confusion matrices (Fig. 4;
rows: test grasp, columns: predicted). Mean and standard deviation are over subjects.

The trajectory-only evaluation of the glove experiment (Sec. III-B, Fig. 11) shares the
pieces: `fit_trajectory_models` (PCA + GP table of one fold), `predict_trial_prefixes`,
`confusion_counts`, `percent_by_subject`, and `evaluate_trajectory` runs them on any
measured trials (any number of DOF, any grasp labels, leave-one-out or a train/test half
split, no added noise) into a `TrajectoryEvaluation`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.prediction.dataset import SyntheticDatasetParams, TrajectoryDataset, Trial, generate_dataset
from hapticsim.prediction.grasps import DEFAULT_DIP_PIP_RATIO, HandCoupling, same_group
from hapticsim.prediction.pca import DEFAULT_N_COMPONENTS, PcaModel, fit_pca
from hapticsim.prediction.regression import RegressionModel, RegressionParams, RegressionPredictor
from hapticsim.prediction.trajectory import (
    GpParams,
    GpTable,
    TrajectoryParams,
    TrajectoryPredictor,
    fit_gp_table,
    predict_prefixes,
    resample_normalized,
)

__all__ = [
    "PAPER_TABLE_I",
    "SPLITS",
    "EvaluationParams",
    "EvaluationResult",
    "TrainedModels",
    "TrajectoryEvaluation",
    "train_models",
    "fit_trajectory_models",
    "predict_trial_prefixes",
    "confusion_counts",
    "percent_by_subject",
    "evaluate_dataset",
    "evaluate_trajectory",
    "run_evaluation",
]

#: Table I of the grasp-prediction paper (HUST, 30 subjects), for comparison only.
PAPER_TABLE_I: dict[str, dict[str, float]] = {
    "regression": {"heuristic_mean": 78.76, "heuristic_std": 10.79, "absolute_mean": 29.29,
                   "absolute_std": 7.23, "motion_required_mean": 26.29, "motion_required_std": 4.21},
    "trajectory": {"heuristic_mean": 76.45, "heuristic_std": 6.13, "absolute_mean": 71.38,
                   "absolute_std": 6.33},
}  # fmt: skip

PCA_POSTURES = ("final", "all")
#: Train/test splits of `evaluate_trajectory`: leave one trial out (as Sec. III-A), or train on
#: the first half of each (subject, grasp, object)'s trials and test on the rest (Sec. III-B:
#: "Five of those ten trials were used to formulate the Gaussian processes ... The remaining
#: five were used for the testing").
SPLITS = ("leave_one_out", "half")


@dataclass(frozen=True)
class EvaluationParams:
    """Sec. III-A of the grasp-prediction paper. ``noise_half_width_deg``: Eq. 20's 5 deg;
    ``time_stretch``: 1.5; ``fractions``: the motion percentages evaluated (as fractions; must
    include ``report_fraction``); ``geometric_threshold_deg``: 20 deg; ``pca_postures``: "final"
    (Eq. 2) or "all" samples; the predictors' own parameters in ``gp``, ``trajectory``,
    ``regression``."""

    noise_half_width_deg: float = 5.0
    time_stretch: float = 1.5
    fractions: tuple[float, ...] = tuple(round(0.05 * k, 2) for k in range(1, 21))
    report_fraction: float = 0.25
    geometric_threshold_deg: float = 20.0
    n_components: int = DEFAULT_N_COMPONENTS
    pca_postures: str = "final"
    dip_pip_ratio: float = DEFAULT_DIP_PIP_RATIO
    gp: GpParams = field(default_factory=GpParams)
    trajectory: TrajectoryParams = field(default_factory=TrajectoryParams)
    regression: RegressionParams = field(default_factory=RegressionParams)

    def __post_init__(self) -> None:
        if self.noise_half_width_deg < 0 or not self.time_stretch > 0:
            raise ConfigError("noise_half_width_deg must be >= 0 and time_stretch > 0")
        if not self.fractions or any(not 0.0 < f <= 1.0 for f in self.fractions):
            raise ConfigError(f"fractions must lie in (0, 1], got {self.fractions}")
        if self.report_fraction not in self.fractions:
            raise ConfigError(f"report_fraction {self.report_fraction} must be one of fractions {self.fractions}")
        if self.pca_postures not in PCA_POSTURES:
            raise ConfigError(f"pca_postures {self.pca_postures!r}; valid: {', '.join(PCA_POSTURES)}")


@dataclass(frozen=True)
class TrainedModels:
    """What both predictors need, trained on one subject's trials: the PCA (Eq. 1-4), the GP
    look-up table (Eq. 10-13) and the regression poses (Eq. 7-8)."""

    pca: PcaModel
    table: GpTable
    regression: RegressionModel
    coupling: HandCoupling

    def trajectory_predictor(self, params: TrajectoryParams = TrajectoryParams()) -> TrajectoryPredictor:
        return TrajectoryPredictor(self.table, self.pca, params, self.coupling)

    def regression_predictor(self, params: RegressionParams = RegressionParams()) -> RegressionPredictor:
        return RegressionPredictor(self.regression, params, self.coupling)


def fit_trajectory_models(
    labels: np.ndarray,
    curves: np.ndarray,
    last: np.ndarray,
    samples: Sequence[np.ndarray],
    grasps: Sequence[int],
    n_components: int,
    pca_postures: str = "final",
    gp: GpParams = GpParams(),
) -> tuple[PcaModel, GpTable]:
    """One fold's trajectory models: the PCA of Eq. 1-4 on the final postures ``last`` (N, d)
    (Eq. 2; ``pca_postures="all"``: on every sample of ``samples``), then the GP table of
    Eq. 10-13 from the resampled ``curves`` (N, m, d) projected with Eq. 4."""
    if pca_postures == "final":
        pca = fit_pca(last, n_components)
    elif pca_postures == "all":
        pca = fit_pca(np.concatenate(samples), n_components)
    else:
        raise ConfigError(f"pca_postures {pca_postures!r}; valid: {', '.join(PCA_POSTURES)}")
    return pca, fit_gp_table(curves @ pca.components, labels, grasps, gp)


def predict_trial_prefixes(
    pca: PcaModel,
    table: GpTable,
    time_s: np.ndarray,
    angles: np.ndarray,
    fractions: np.ndarray,
    time_stretch: float,
    params: TrajectoryParams,
) -> np.ndarray:
    """Eq. 17's predicted grasp after each fraction of one measured trial (``angles`` (n, d) at
    ``time_s``): project with Eq. 4 and match the prefixes (Eq. 14-16 or Algorithm 1) with the
    times scaled by ``time_stretch`` (Sec. III-A's 1.5)."""
    elapsed = np.asarray(time_s, dtype=np.float64) - time_s[0]
    lengths = _prefix_lengths(elapsed, np.asarray(fractions, dtype=np.float64))
    pred, _ = predict_prefixes(table, pca.project(angles), elapsed * time_stretch, lengths, params)
    return pred


def _fit(labels, curves, first, last, samples, grasps, prm: EvaluationParams, coupling) -> TrainedModels:
    pca, table = fit_trajectory_models(labels, curves, last, samples, grasps, prm.n_components,
                                       prm.pca_postures, prm.gp)  # fmt: skip
    regression = RegressionModel.from_trials(pca, labels, first, last, grasps)
    return TrainedModels(pca, table, regression, coupling)


def _arrays_of(trials: Sequence[Trial], coupling: HandCoupling, n_resample: int):
    labels = np.array([t.grasp for t in trials])
    clean = [coupling.reduce(t.angles_deg) for t in trials]
    curves = np.stack([resample_normalized(t.time_s, a, n_resample) for t, a in zip(trials, clean, strict=True)])
    first = np.stack([a[0] for a in clean])
    last = np.stack([a[-1] for a in clean])
    return labels, clean, curves, first, last


def train_models(trials: Sequence[Trial], params: EvaluationParams = EvaluationParams()) -> TrainedModels:
    """Train both predictors on ``trials`` (one subject's, as in the paper), modelling every
    grasp present."""
    if not trials:
        raise ConfigError("train_models needs at least one trial")
    coupling = HandCoupling(params.dip_pip_ratio)
    labels, clean, curves, first, last = _arrays_of(trials, coupling, params.gp.n_resample)
    grasps = tuple(sorted(set(labels.tolist())))
    return _fit(labels, curves, first, last, clean, grasps, params, coupling)


def _frozen(a) -> np.ndarray:
    array = np.array(a, copy=True)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class EvaluationResult:
    """Per-trial outcomes (N trials) and the derived metrics. Predictions are Feix numbers,
    -1 where the regression predictor had not converged. ``*_heuristic_hit`` are per trial
    and fraction (bool)."""

    fractions: np.ndarray
    report_fraction: float
    subjects: tuple[int, ...]
    subject: np.ndarray
    true_grasp: np.ndarray
    trajectory_pred: np.ndarray
    trajectory_heuristic_hit: np.ndarray
    regression_pred: np.ndarray
    regression_heuristic_hit: np.ndarray
    regression_first_pred: np.ndarray
    regression_first_heuristic_hit: np.ndarray
    regression_first_fraction: np.ndarray
    synthetic: bool
    description: str

    def __post_init__(self) -> None:
        for name in ("fractions", "subject", "true_grasp", "trajectory_pred", "trajectory_heuristic_hit",
                     "regression_pred", "regression_heuristic_hit", "regression_first_pred",
                     "regression_first_heuristic_hit", "regression_first_fraction"):  # fmt: skip
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def _per_subject(self, hits: np.ndarray) -> np.ndarray:
        return percent_by_subject(hits, self.subject, self.subjects)

    def accuracy_by_fraction(self, method: str, kind: str) -> np.ndarray:
        """(subjects, fractions) accuracy in percent; method "trajectory" or "regression",
        kind "absolute" or "heuristic" (Fig. 6 of the grasp-prediction paper for the
        trajectory predictor; its heuristic uses Table II)."""
        pred, heur = self._arrays(method)
        if kind == "absolute":
            return self._per_subject(pred == self.true_grasp[:, None])
        if kind == "heuristic":
            return self._per_subject(heur)
        raise ConfigError(f"kind {kind!r}; valid: absolute, heuristic")

    def _arrays(self, method: str) -> tuple[np.ndarray, np.ndarray]:
        if method == "trajectory":
            return self.trajectory_pred, self.trajectory_heuristic_hit
        if method == "regression":
            return self.regression_pred, self.regression_heuristic_hit
        raise ConfigError(f"method {method!r}; valid: trajectory, regression")

    def accuracy_at(self, fraction: float, method: str, kind: str) -> tuple[float, float]:
        """Mean and SD over subjects of the accuracy [%] at one evaluated fraction."""
        matches = np.flatnonzero(np.isclose(self.fractions, fraction))
        if matches.size == 0:
            raise ConfigError(f"fraction {fraction} was not evaluated; valid: {self.fractions.tolist()}")
        return _mean_sd(self.accuracy_by_fraction(method, kind)[:, matches[0]])

    def table_i(self) -> dict[str, dict[str, float]]:
        """Table I of the grasp-prediction paper, ours: percentages, mean and SD over subjects
        (regression: at its first converged prediction; trajectory: at ``report_fraction``)."""
        first_abs = self._per_subject(self.regression_first_pred == self.true_grasp)
        first_heur = self._per_subject(self.regression_first_heuristic_hit)
        required = np.array([
            np.nanmean(self.regression_first_fraction[self.subject == s]) * 100.0
            if np.any(np.isfinite(self.regression_first_fraction[self.subject == s])) else np.nan
            for s in self.subjects
        ])  # fmt: skip
        traj_h = self.accuracy_at(self.report_fraction, "trajectory", "heuristic")
        traj_a = self.accuracy_at(self.report_fraction, "trajectory", "absolute")
        reg_h, reg_a, req = _mean_sd(first_heur), _mean_sd(first_abs), _mean_sd(required[np.isfinite(required)])
        return {
            "regression": {"heuristic_mean": reg_h[0], "heuristic_std": reg_h[1], "absolute_mean": reg_a[0],
                           "absolute_std": reg_a[1], "motion_required_mean": req[0], "motion_required_std": req[1],
                           "converged_percent": float(np.isfinite(self.regression_first_fraction).mean() * 100.0)},
            "trajectory": {"heuristic_mean": traj_h[0], "heuristic_std": traj_h[1], "absolute_mean": traj_a[0],
                           "absolute_std": traj_a[1]},
        }  # fmt: skip

    def confusion(self, method: str) -> np.ndarray:
        """Fig. 4 of the grasp-prediction paper as an array: 33x33 counts (row: test grasp,
        column: predicted, index = Feix number - 1):
        trajectory at the report fraction, regression at its first converged prediction
        (unconverged trials are left out)."""
        if method == "trajectory":
            column = int(np.flatnonzero(np.isclose(self.fractions, self.report_fraction))[0])
            pred = self.trajectory_pred[:, column]
        elif method == "regression":
            pred = self.regression_first_pred
        else:
            raise ConfigError(f"method {method!r}; valid: trajectory, regression")
        return confusion_counts(self.true_grasp, pred, range(1, 34))

    def summary(self, fractions: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)) -> str:
        """Table I beside the paper's and the accuracy at some fractions, as text."""
        ours, paper = self.table_i(), PAPER_TABLE_I
        lines = [self.description, "", "Table I (ours | paper), percent, mean +- SD over subjects:"]
        for method in ("regression", "trajectory"):
            o, p = ours[method], paper[method]
            line = (f"  {method:10s} heuristic {o['heuristic_mean']:6.2f} +- {o['heuristic_std']:5.2f} | "
                    f"{p['heuristic_mean']:.2f} +- {p['heuristic_std']:.2f}   absolute {o['absolute_mean']:6.2f} +- "
                    f"{o['absolute_std']:5.2f} | {p['absolute_mean']:.2f} +- {p['absolute_std']:.2f}")  # fmt: skip
            if method == "regression":
                line += (f"   motion required {o['motion_required_mean']:5.2f} +- {o['motion_required_std']:4.2f} | "
                         f"{p['motion_required_mean']:.2f} +- {p['motion_required_std']:.2f}"
                         f" (converged in {o['converged_percent']:.1f} % of trials)")  # fmt: skip
            lines.append(line)
        lines.append("")
        lines.append("Accuracy vs motion completed (absolute / heuristic, mean over subjects):")
        for f in fractions:
            if not np.any(np.isclose(self.fractions, f)):
                continue
            ta, th = (self.accuracy_at(f, "trajectory", k)[0] for k in ("absolute", "heuristic"))
            ra, rh = (self.accuracy_at(f, "regression", k)[0] for k in ("absolute", "heuristic"))
            lines.append(f"  {f * 100:5.1f} %: trajectory {ta:6.2f} / {th:6.2f}   regression {ra:6.2f} / {rh:6.2f}")
        return "\n".join(lines)


def percent_by_subject(hits: np.ndarray, subject: np.ndarray, subjects: Sequence[int]) -> np.ndarray:
    """Per-subject mean of ``hits`` (N, ...) (bool or 0/1) in percent: (len(subjects), ...)."""
    hits = np.asarray(hits)
    subject = np.asarray(subject)
    return np.stack([hits[subject == s].mean(axis=0) for s in subjects]) * 100.0


def confusion_counts(true: np.ndarray, pred: np.ndarray, classes: Sequence[int]) -> np.ndarray:
    """Confusion matrix as counts (C, C): row = true class, column = predicted, in the order of
    ``classes``. Predictions outside ``classes`` (e.g. -1, not converged) are left out."""
    classes = np.asarray(list(classes))
    true, pred = np.asarray(true).ravel(), np.asarray(pred).ravel()
    if true.shape != pred.shape:
        raise ConfigError(f"true and pred must have the same length, got {true.shape} and {pred.shape}")
    index = {int(k): i for i, k in enumerate(classes.tolist())}
    bad = sorted({int(k) for k in true.tolist()} - set(index))
    if bad:
        raise ConfigError(f"true labels {bad} are not among the classes {classes.tolist()}")
    matrix = np.zeros((classes.size, classes.size), dtype=np.int64)
    ok = np.isin(pred, classes)
    rows = np.array([index[int(k)] for k in true[ok].tolist()], dtype=np.intp)
    cols = np.array([index[int(k)] for k in pred[ok].tolist()], dtype=np.intp)
    np.add.at(matrix, (rows, cols), 1)
    return matrix


def _mean_sd(values: np.ndarray) -> tuple[float, float]:
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return float("nan"), float("nan")
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0


def _prefix_lengths(elapsed_s: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    duration = elapsed_s[-1]
    return np.array([max(1, int(np.count_nonzero(elapsed_s <= f * duration + 1e-9 * duration))) for f in fractions])


def evaluate_dataset(
    dataset: TrajectoryDataset,
    params: EvaluationParams = EvaluationParams(),
    *,
    rng: np.random.Generator,
    subjects: Sequence[int] | None = None,
) -> EvaluationResult:
    """Run the Sec. III-A protocol of the grasp-prediction paper on ``dataset`` (see the module
    docstring); ``rng`` draws the Eq. 20 noise, one child generator per subject of the data set.
    ``subjects`` evaluates only those (default all); each keeps the noise it gets in a full
    run, so per-subject runs concatenate to the full one (what a parallel bench does)."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    prm = params
    coupling = HandCoupling(prm.dip_pip_ratio)
    fractions = np.asarray(prm.fractions, dtype=np.float64)
    rows: dict[str, list] = {k: [] for k in ("subject", "true", "traj", "traj_h", "reg", "reg_h", "first",
                                             "first_h", "first_frac")}  # fmt: skip
    all_subjects = dataset.subjects
    chosen = _chosen_subjects(all_subjects, subjects)
    for subject, s_rng in zip(all_subjects, rng.spawn(len(all_subjects)), strict=True):
        if subject not in chosen:
            continue
        trials = dataset.select(subject=subject)
        grasps = tuple(sorted({t.grasp for t in trials}))
        counts = {k: sum(t.grasp == k for t in trials) for k in grasps}
        if min(counts.values()) < 2:
            raise ConfigError(f"subject {subject}: every grasp needs >= 2 trials for leave-one-out; counts {counts}")
        labels, clean, curves, first, last = _arrays_of(trials, coupling, prm.gp.n_resample)
        # Geometric similarity (second heuristic): the subject's mean final 16-joint posture per grasp.
        final16 = np.stack([np.mean([t.angles_deg[-1] for t in trials if t.grasp == k], axis=0) for k in grasps])
        geometric = np.abs(final16[:, None, :] - final16[None, :, :]).mean(axis=2)
        g_index = {k: i for i, k in enumerate(grasps)}

        def heuristic(true_k: int, pred_k: int) -> bool:
            if pred_k < 1:
                return False
            if pred_k == true_k or same_group(true_k, pred_k):
                return True
            return bool(geometric[g_index[true_k], g_index[pred_k]] <= prm.geometric_threshold_deg)

        for q, test in enumerate(trials):
            train = np.arange(len(trials)) != q
            models = _fit(labels[train], curves[train], first[train], last[train],
                          [clean[i] for i in np.flatnonzero(train)], grasps, prm, coupling)  # fmt: skip
            noisy16 = test.angles_deg + s_rng.uniform(-prm.noise_half_width_deg, prm.noise_half_width_deg,
                                                      size=test.angles_deg.shape)  # fmt: skip
            noisy12 = coupling.reduce(noisy16)
            elapsed = test.time_s - test.time_s[0]
            lengths = _prefix_lengths(elapsed, fractions)
            traj_pred = predict_trial_prefixes(models.pca, models.table, test.time_s, noisy12, fractions,
                                               prm.time_stretch, prm.trajectory)  # fmt: skip
            predictor = models.regression_predictor(prm.regression)
            per_sample = np.empty(len(elapsed), dtype=np.int64)
            first_pred, first_frac = -1, np.nan
            for j in range(len(elapsed)):
                out = predictor.update(elapsed[j], noisy12[j])
                per_sample[j] = -1 if out.grasp is None else out.grasp
                if first_pred < 0 and out.grasp is not None:
                    first_pred, first_frac = out.grasp, elapsed[j] / elapsed[-1]
            reg_pred = per_sample[lengths - 1]
            k = test.grasp
            rows["subject"].append(subject)
            rows["true"].append(k)
            rows["traj"].append(traj_pred)
            rows["traj_h"].append([heuristic(k, int(p)) for p in traj_pred])
            rows["reg"].append(reg_pred)
            rows["reg_h"].append([heuristic(k, int(p)) for p in reg_pred])
            rows["first"].append(first_pred)
            rows["first_h"].append(heuristic(k, first_pred))
            rows["first_frac"].append(first_frac)
    return EvaluationResult(
        fractions=fractions,
        report_fraction=prm.report_fraction,
        subjects=chosen,
        subject=np.array(rows["subject"]),
        true_grasp=np.array(rows["true"]),
        trajectory_pred=np.array(rows["traj"]),
        trajectory_heuristic_hit=np.array(rows["traj_h"], dtype=bool),
        regression_pred=np.array(rows["reg"]),
        regression_heuristic_hit=np.array(rows["reg_h"], dtype=bool),
        regression_first_pred=np.array(rows["first"]),
        regression_first_heuristic_hit=np.array(rows["first_h"], dtype=bool),
        regression_first_fraction=np.array(rows["first_frac"], dtype=np.float64),
        synthetic=dataset.synthetic,
        description=dataset.description,
    )


def run_evaluation(
    seed: int = 0,
    dataset_params: SyntheticDatasetParams = SyntheticDatasetParams(),
    params: EvaluationParams = EvaluationParams(),
    subjects: Sequence[int] | None = None,
) -> EvaluationResult:
    """Generate the **synthetic** data set with ``seed`` and evaluate it (deterministic per seed);
    ``subjects``: only those (see `evaluate_dataset`)."""
    data_rng, noise_rng = np.random.default_rng(seed).spawn(2)
    dataset = generate_dataset(dataset_params, rng=data_rng)
    return evaluate_dataset(dataset, params, rng=noise_rng, subjects=subjects)


def _chosen_subjects(available: Sequence[int], subjects: Sequence[int] | None) -> tuple[int, ...]:
    if subjects is None:
        return tuple(available)
    chosen = tuple(int(s) for s in subjects)
    missing = sorted(set(chosen) - set(available))
    if missing or not chosen:
        raise ConfigError(f"subjects {list(chosen)}: not in the data set {missing}; valid: "
                          f"{', '.join(map(str, available))}")  # fmt: skip
    return tuple(s for s in available if s in chosen)


# ----- trajectory prediction only, on measured trials (the glove experiment) -------------------------
@dataclass(frozen=True)
class TrajectoryEvaluation:
    """Outcomes of `evaluate_trajectory`: ``pred`` (N, F) the predicted class of each test trial
    after each fraction of ``fractions``; ``true`` (N,) and ``subject`` (N,) per test trial;
    ``classes`` the grasp labels in matrix order, ``class_names`` their names."""

    fractions: np.ndarray
    classes: tuple[int, ...]
    class_names: tuple[str, ...]
    subjects: tuple[int, ...]
    subject: np.ndarray
    true: np.ndarray
    pred: np.ndarray
    description: str = ""

    def __post_init__(self) -> None:
        for name in ("fractions", "subject", "true", "pred"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        if self.pred.shape != (self.true.size, self.fractions.size) or self.subject.shape != self.true.shape:
            raise ConfigError("TrajectoryEvaluation: subject, true, pred and fractions shapes disagree")
        if len(self.class_names) != len(self.classes):
            raise ConfigError("TrajectoryEvaluation: one name per class")

    def _column(self, fraction: float) -> int:
        matches = np.flatnonzero(np.isclose(self.fractions, fraction))
        if matches.size == 0:
            raise ConfigError(f"fraction {fraction} was not evaluated; valid: {self.fractions.tolist()}")
        return int(matches[0])

    def accuracy_by_fraction(self) -> np.ndarray:
        """(subjects, fractions) absolute accuracy in percent."""
        return percent_by_subject(self.pred == self.true[:, None], self.subject, self.subjects)

    def accuracy_at(self, fraction: float) -> tuple[float, float]:
        """Mean and SD over subjects of the absolute accuracy [%] at one evaluated fraction."""
        return _mean_sd(self.accuracy_by_fraction()[:, self._column(fraction)])

    def confusion(self, fraction: float, subject: int | None = None) -> np.ndarray:
        """Counts (C, C) at ``fraction`` (row: true, column: predicted), all subjects or one."""
        rows = np.ones(self.true.size, dtype=bool) if subject is None else self.subject == subject
        return confusion_counts(self.true[rows], self.pred[rows, self._column(fraction)], self.classes)

    def confusion_rates(self, fraction: float) -> tuple[np.ndarray, np.ndarray]:
        """Fig. 11 of the grasp-prediction paper: each subject's confusion matrix normalised per
        row (fraction of a true class's trials predicted as each class), then the mean and the
        SD over subjects (ddof 1; 0 for one subject), each (C, C)."""
        per = []
        for s in self.subjects:
            counts = self.confusion(fraction, s).astype(np.float64)
            totals = counts.sum(axis=1, keepdims=True)
            per.append(np.divide(counts, totals, out=np.full_like(counts, np.nan), where=totals > 0))
        stack = np.stack(per)
        sd = stack.std(axis=0, ddof=1) if len(per) > 1 else np.zeros_like(stack[0])
        return stack.mean(axis=0), sd


def evaluate_trajectory(
    subject: Sequence[int],
    labels: Sequence[int],
    time_s: Sequence[np.ndarray],
    angles: Sequence[np.ndarray],
    *,
    classes: Sequence[int],
    class_names: Sequence[str] | None = None,
    trial_number: Sequence[int] | None = None,
    split: str = "leave_one_out",
    fractions: Sequence[float] = EvaluationParams().fractions,
    time_stretch: float = 1.0,
    n_components: int = DEFAULT_N_COMPONENTS,
    pca_postures: str = "final",
    gp: GpParams = GpParams(),
    trajectory: TrajectoryParams = TrajectoryParams(),
    description: str = "",
) -> TrajectoryEvaluation:
    """Trajectory-based prediction (Sec. II-C: PCA Eq. 1-4, GP table Eq. 10-13, matching Eq. 14-17)
    evaluated per subject on measured trials, as is (no noise is added: measured data carry
    their own). Models are per subject, as in the paper. Trial q has ``time_s[q]`` (n_q,),
    ``angles[q]`` (n_q, d) and grasp ``labels[q]`` (one of ``classes``).

    ``split="leave_one_out"``: each trial is tested against models trained on the subject's
    other trials. ``split="half"``: per (subject, grasp), trials whose ``trial_number`` is at
    most half the largest are the training set and the rest are tested (needs ``trial_number``).
    """
    subject = np.asarray(subject)
    labels = np.asarray(labels)
    n = labels.size
    if subject.shape != (n,) or len(time_s) != n or len(angles) != n:
        raise ConfigError(f"subject, labels, time_s and angles need one entry per trial ({n})")
    classes = tuple(int(k) for k in classes)
    names = tuple(class_names) if class_names is not None else tuple(str(k) for k in classes)
    if split not in SPLITS:
        raise ConfigError(f"split {split!r}; valid: {', '.join(SPLITS)}")
    if split == "half":
        if trial_number is None:
            raise ConfigError("split 'half' needs trial_number")
        trial_number = np.asarray(trial_number)
    if not time_stretch > 0:
        raise ConfigError(f"time_stretch must be > 0, got {time_stretch}")
    fractions = np.asarray(fractions, dtype=np.float64)
    if fractions.size == 0 or np.any((fractions <= 0.0) | (fractions > 1.0)):
        raise ConfigError(f"fractions must lie in (0, 1], got {fractions.tolist()}")
    m = gp.n_resample
    curves = np.stack([resample_normalized(t, a, m) for t, a in zip(time_s, angles, strict=True)])
    last = np.stack([np.asarray(a)[-1] for a in angles])
    subjects = tuple(sorted(set(subject.tolist())))
    out_subject, out_true, out_pred = [], [], []
    for s in subjects:
        mine = np.flatnonzero(subject == s)
        counts = {k: int(np.sum(labels[mine] == k)) for k in classes}
        if min(counts.values()) < 2:
            raise ConfigError(f"subject {s}: every grasp needs >= 2 trials to train and test; counts {counts}")
        if split == "half":
            top = {k: int(trial_number[mine][labels[mine] == k].max()) for k in classes}
            train_of = np.array([trial_number[i] <= top[int(labels[i])] // 2 for i in mine])
            trained = {int(k) for k in labels[mine[train_of]].tolist()}
            if trained != set(classes) or train_of.all():
                raise ConfigError(f"subject {s}: split 'half' needs trial numbers 1..n with n >= 2 for every grasp")
            folds = [(mine[train_of], mine[~train_of])]
        else:
            folds = [(np.delete(mine, j), mine[j : j + 1]) for j in range(mine.size)]
        for train, test in folds:
            pca, table = fit_trajectory_models(labels[train], curves[train], last[train],
                                               [angles[i] for i in train], classes, n_components,
                                               pca_postures, gp)  # fmt: skip
            for q in test:
                out_subject.append(s)
                out_true.append(int(labels[q]))
                out_pred.append(predict_trial_prefixes(pca, table, time_s[q], angles[q], fractions, time_stretch,
                                                       trajectory))  # fmt: skip
    return TrajectoryEvaluation(fractions, classes, names, subjects, np.array(out_subject), np.array(out_true),
                                np.stack(out_pred), description)  # fmt: skip
