"""Training data for the NN force controller of Sec. IV of the AR10 paper.

The data set T = [X, Y] (n_s x 7) is recorded from grasp-regulation runs of the
simulated AR10 testbed with a teacher controller, by default the fuzzy controller of
Sec. III-A (default parameters, or GLISp-tuned ones from "fuzzy:PATH.json"):

- X = [F_ref, f_T, f_I, f_M]: the force reference and the three sensor force
  magnitudes [N] the teacher received at a control step;
- Y = [K_T, K_I, K_M]: the gains (Eq. 15) the teacher returned at that step.

Each pair is taken at the controller call itself (a recording wrapper around the
teacher), so X and Y belong to the same step. Every call of a trial is kept: the grasp
phase (free-air closing and first contact), the settling after the support is lowered,
and the round of Sec. V-A; `in_round` marks the round's samples. A trial stops early if
the object drops, as in `hapticsim bench ar10`.

The fuzzy teacher's inputs are the force error and the force *rate* (Eq. 12-15); X
holds no rate (the paper's choice), so the network must infer it from the current
forces, in effect learning the gain averaged over the rates seen at each (F_ref, f).

Trials run over objects x target staircases x users x seeds, in the process pool of
`hapticsim.bench.runner.run_trials`. The default seeds start at 1000, away from the seeds
0..N-1 the bench uses, so a bench run evaluates the network on episodes it was not
trained on. The container and its file format are `hapticsim.controllers.nn_dataset`
(re-exported here).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from typing import Any

import numpy as np

from hapticsim._version import __version__
from hapticsim.bench.runner import Trial, TrialResult, run_trials
from hapticsim.controllers import make_force_controller
from hapticsim.controllers.nn_dataset import DATA_FORMAT, DATA_FORMAT_VERSION, NN_INPUTS, NN_OUTPUTS, NnDataset
from hapticsim.human import user_preset
from hapticsim.systems.ar10.plant import AR10_OBJECTS
from hapticsim.systems.ar10.task import FINGER_REFERENCE_MODES, Ar10TaskParams, Ar10TripodTask

__all__ = [
    "DATA_FORMAT",
    "DEFAULT_TARGET_SETS",
    "DEFAULT_USERS",
    "NnDataConfig",
    "NnDataTrial",
    "NnDataset",
    "config_from_counts",
    "generate_nn_dataset",
    "run_data_trial",
]

#: User presets of the default data set.
DEFAULT_USERS: tuple[str, ...] = ("typical", "elderly", "novice")
#: Force staircases [N] of the default data set: the paper's (0.8, 1.0, 1.2) and four more
#: spanning 0.5-12 N, the range where the fuzzy teacher grasps, holds and tracks every
#: default object (reference sweep with one user, 10 s rounds: it drops the cube and the
#: cylinder at 0.3 N, holds from 0.5 N up, and tracks to RMSE <= 0.025 N up to 12 N;
#: at 16 N its RMSE on the sphere reaches 0.9 N, at 20 N the hand saturates). The last
#: one steps down as well as up. A network trained on these saw whole approaches from
#: free air at 0.5-8 N (its envelope, `hapticsim.controllers.nn.training_envelope`); 10
#: and 12 N only after a step from 8 N. Outside it `NnForceController` hands over to
#: the teacher.
DEFAULT_TARGET_SETS: tuple[tuple[float, ...], ...] = (
    (0.8, 1.0, 1.2), (0.5, 0.65, 0.8), (1.2, 2.0, 3.0), (3.0, 5.0, 8.0), (8.0, 12.0, 10.0))


@dataclass(frozen=True)
class NnDataTrial:
    """One recording run: an object, a target staircase, a user preset and a seed."""

    object_name: str
    targets_n: tuple[float, ...]
    user: str
    seed: int


@dataclass(frozen=True)
class NnDataConfig:
    """What to record (the grid of trials and the protocol settings).

    Attributes:
        controller: teacher spec, "fuzzy" or "fuzzy:PATH.json" (any registered
            gain-scheduling controller works; the paper uses the GLISp-tuned fuzzy one).
        objects: AR10 objects (default: cube, cylinder, sphere).
        users: simulated user presets (default: typical, elderly, novice).
        target_sets: force staircases [N], each one round (default: `DEFAULT_TARGET_SETS`,
            0.5-12 N; the packaged model before issue 14 used only (0.8, 1.0, 1.2)).
        seeds: episode seeds (default: 1000, 1001).
        round_duration_s: length of each round [s] (Sec. V-A: 30 s).
        control_dt_s: control period [s] (Sec. V-A: 50 Hz).
        finger_reference: how the task references the index and middle errors
            (see `hapticsim.systems.ar10.task.finger_references`).
    """

    controller: str = "fuzzy"
    objects: tuple[str, ...] = ("cube", "cylinder", "sphere")
    users: tuple[str, ...] = DEFAULT_USERS
    target_sets: tuple[tuple[float, ...], ...] = DEFAULT_TARGET_SETS
    seeds: tuple[int, ...] = (1000, 1001)
    round_duration_s: float = 30.0
    control_dt_s: float = 0.02
    finger_reference: str = "thumb"

    def __post_init__(self) -> None:
        for name in ("objects", "users", "seeds"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "target_sets", tuple(tuple(float(t) for t in ts) for ts in self.target_sets))
        for name in ("objects", "users", "target_sets", "seeds"):
            if not getattr(self, name):
                raise ValueError(f"NnDataConfig.{name} must not be empty")
        for obj in self.objects:
            if obj not in AR10_OBJECTS:
                raise ValueError(f"unknown object {obj!r}; valid: {', '.join(AR10_OBJECTS)}")
        for user in self.users:
            user_preset(user)
        if self.finger_reference not in FINGER_REFERENCE_MODES:
            raise ValueError(f"unknown finger reference {self.finger_reference!r}; "
                             f"valid: {', '.join(FINGER_REFERENCE_MODES)}")
        if not all(isinstance(s, (int, np.integer)) for s in self.seeds):
            raise ValueError(f"seeds must be integers, got {self.seeds!r}")
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))
        for targets in self.target_sets:
            Ar10TaskParams(targets_n=targets, round_duration_s=self.round_duration_s,
                           control_dt_s=self.control_dt_s)
        if self.controller.partition(":")[0] == "nn":
            raise ValueError("the teacher controller cannot be 'nn' itself; use 'fuzzy' or 'fuzzy:PATH.json'")
        teacher = make_force_controller(self.controller, self.control_dt_s)
        if getattr(teacher, "drives_sigma", False):
            raise ValueError(f"teacher {self.controller!r} drives sigma_input instead of scheduling gains; "
                             "use 'fuzzy' or 'fuzzy:PATH.json'")

    def trials(self) -> list[NnDataTrial]:
        """The grid, object-major, in a fixed order (the order of the samples in the file)."""
        return [NnDataTrial(o, t, u, s) for o in self.objects for t in self.target_sets
                for u in self.users for s in self.seeds]

    def teacher_params(self) -> dict[str, Any] | None:
        """The teacher's parameters as a dict (None if it has none)."""
        params = getattr(make_force_controller(self.controller, self.control_dt_s), "params", None)
        to_dict = getattr(params, "to_dict", None)
        return to_dict() if to_dict else None


class _RecordingController:
    """Forwards to the teacher and keeps each call's (F_ref, |f|) and gains."""

    def __init__(self, teacher) -> None:
        self.teacher = teacher
        self.name = teacher.name
        self.rows: list[np.ndarray] = []

    def reset(self) -> None:
        self.teacher.reset()

    def __call__(self, reference_n: np.ndarray, force_n: np.ndarray) -> np.ndarray:
        gains = np.asarray(self.teacher(reference_n, force_n), dtype=np.float64)
        row = np.empty(len(NN_INPUTS) + len(NN_OUTPUTS))
        row[0] = np.asarray(reference_n, dtype=np.float64).flat[0]  # the thumb's reference is F_ref
        row[1:4] = force_n
        row[4:] = gains
        self.rows.append(row)
        return gains


def run_data_trial(config: NnDataConfig, trial: NnDataTrial) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Run one trial with the teacher; returns (rows (n, 7) = [X, Y], in_round (n,), summary)."""
    params = Ar10TaskParams(targets_n=trial.targets_n, round_duration_s=config.round_duration_s,
                            control_dt_s=config.control_dt_s, finger_reference=config.finger_reference)
    task = Ar10TripodTask(trial.object_name, user=trial.user, controller=config.controller, params=params)
    recorder = _RecordingController(task.controller)
    task.controller = recorder
    task.reset(trial.seed)
    before_round = len(recorder.rows)
    dropped = False
    while not task.round_done:
        task.step()
        if task.dropped():
            dropped = True
            break
    rows = np.array(recorder.rows) if recorder.rows else np.zeros((0, 7))
    in_round = np.arange(len(rows)) >= before_round
    keep = np.all(np.isfinite(rows), axis=1)  # a non-finite sensor reading is not a training pair
    summary = {"object": trial.object_name, "targets_n": list(trial.targets_n), "user": trial.user,
               "seed": trial.seed, "samples": int(keep.sum()), "round_samples": int((keep & in_round).sum()),
               "dropped_nonfinite": int((~keep).sum()), "object_dropped": dropped,
               **{k: float(v) for k, v in task.grasp_record.items()}}
    return rows[keep], in_round[keep], summary


def _runner_trial(trial: NnDataTrial) -> Trial:
    """The runner's `Trial` of a data trial (its key names the cell in progress and errors)."""
    case = {"object": trial.object_name, "targets": trial.targets_n, "user": trial.user}
    return Trial("ar10-nn-data", "teacher", tuple(sorted(case.items())), trial.seed)


def _run_runner_trial(config: NnDataConfig, trial: Trial, want_signals: bool) -> TrialResult:
    """`run_trials`'s trial function: one `run_data_trial`, its arrays as the result's data."""
    case = trial.case_dict
    rows, in_round, summary = run_data_trial(config, NnDataTrial(case["object"], case["targets"], case["user"],
                                                                 trial.seed))
    return TrialResult(metrics={"samples": float(len(rows))}, data=(rows, in_round, summary))


def generate_nn_dataset(config: NnDataConfig | None = None, jobs: int = 1, progress: bool = False) -> NnDataset:
    """Record the data set of Sec. IV over the grid of `config`, `jobs` trials at a time.

    The trials run through `hapticsim.bench.runner.run_trials`. The result does not
    depend on `jobs`: samples are concatenated in the order of `config.trials()`. A
    trial that fails raises RuntimeError naming it and its error; Ctrl-C cancels pending
    trials and raises KeyboardInterrupt; nothing is written (saving is `NnDataset.save`,
    which is atomic).
    """
    config = config or NnDataConfig()
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    trials = [_runner_trial(t) for t in config.trials()]
    start = time.perf_counter()
    finished: dict[str, tuple[np.ndarray, np.ndarray, dict[str, Any]]] = {}
    records = run_trials(trials, functools.partial(_run_runner_trial, config), jobs=jobs, progress=progress,
                         on_result=lambda trial, result: finished.__setitem__(trial.key, result.data),
                         description="nn data")
    failed = [r for r in records if r.get("status") != "ok"]
    if failed:
        raise RuntimeError(f"{len(failed)} data trial(s) failed; first {failed[0]['key']}: "
                           f"{failed[0]['error'].splitlines()[0]}")
    wall_s = time.perf_counter() - start
    results = [finished[t.key] for t in trials]
    rows = [r[0] for r in results]
    data = np.concatenate(rows) if rows else np.zeros((0, 7))
    trial_index = np.concatenate([np.full(len(r), i) for i, r in enumerate(rows)])
    provenance = {
        "format": DATA_FORMAT,
        "format_version": DATA_FORMAT_VERSION,
        "columns_x": list(NN_INPUTS),
        "columns_y": list(NN_OUTPUTS),
        "controller": config.controller,
        "controller_params": config.teacher_params(),
        "objects": list(config.objects),
        "users": list(config.users),
        "target_sets_n": [list(t) for t in config.target_sets],
        "seeds": list(config.seeds),
        "round_duration_s": config.round_duration_s,
        "control_dt_s": config.control_dt_s,
        "finger_reference": config.finger_reference,
        "n_samples": int(len(data)),
        "trials": [r[2] for r in results],
        "generation_wall_s": round(wall_s, 3),
        "jobs": jobs,
        "hapticsim_version": __version__,
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "note": "X = [F_ref, f_T, f_I, f_M] and Y = the teacher's gains at the same controller call; "
                "the teacher also used the force rate, which X does not hold (Sec. IV).",
    }
    return NnDataset(data[:, :4], data[:, 4:], trial_index, np.concatenate([r[1] for r in results]), provenance)


def config_from_counts(controller: str = "fuzzy", n_seeds: int = 2, first_seed: int = 1000,
                       objects: Sequence[str] | None = None, users: Sequence[str] | None = None,
                       round_duration_s: float = 30.0,
                       target_sets: Sequence[Sequence[float]] | None = None) -> NnDataConfig:
    """`NnDataConfig` with seeds first_seed .. first_seed + n_seeds - 1 (what the CLI builds)."""
    if not (isinstance(n_seeds, int) and n_seeds >= 1):
        raise ValueError(f"n_seeds must be a positive integer, got {n_seeds!r}")
    kwargs: dict[str, Any] = {"controller": controller, "seeds": tuple(range(first_seed, first_seed + n_seeds)),
                              "round_duration_s": round_duration_s}
    if objects is not None:
        kwargs["objects"] = tuple(objects)
    if users is not None:
        kwargs["users"] = tuple(users)
    if target_sets is not None:
        kwargs["target_sets"] = tuple(tuple(t) for t in target_sets)
    return NnDataConfig(**kwargs)
