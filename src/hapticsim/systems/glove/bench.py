"""`hapticsim bench glove`: the grasp-prediction paper's results, and assisted grasping with the glove.

Three parts (``--parts``), all run as trials of the shared runner (parallel, resumable, one
JSON line each):

* ``hust``: Sec. III-A on the **synthetic** HUST-like data set (`prediction.dataset`): one trial
  per subject runs the leave-one-trial-out evaluation of both predictors (Eq. 20 noise, PCA
  Eq. 1-4, regression Eq. 5-9, trajectory Eq. 10-17). Printed: Table I beside the paper's and
  the accuracy against the percentage of motion completed (Fig. 6 layout).
* ``glove``: Sec. III-B on recordings made in the MuJoCo glove model (`systems.glove.experiment`:
  SEAs disconnected, simulated healthy wearers, 20 Hz potentiometers with U(-6.3, 6.3) deg
  noise): one trial per subject records its trials and runs the trajectory predictor with
  5 PCs. Printed: accuracy at 25 / 75 / 100 % beside the paper's, and Fig. 11's 5x5 matrix.
* ``assist``: the Eq. 22 shifting-authority assist (`controllers.assist`) against a transparent
  glove (``unassisted``: the motor follows the finger, w = 0) for impaired wearers, per grasp x
  impairment x seed, through the one loop `systems.glove.loop.GloveAssistLoop`: time to
  completion (mean true MCP error within ``--completion-tol``), final posture error (true and
  measured), peak interaction (SEA) torque and force. The assisted glove's w is the top
  probability of a `GlovePredictor` trained on glove recordings of a healthy subject.

Trial kinds are typed specs (`systems.glove.specs`) stored in `Trial.controller` as
``predict_hust``, ``predict_glove``, ``assisted`` and ``unassisted``.

Also: the trajectory predictor's time per update with all 33 grasps (one 20 Hz sample), and
PNG figures (confusion matrices, accuracy vs motion) in ``--figures`` (written by `summarize`).

Streams: ``--save-streams DIR`` writes every assist trial's stream (`systems.glove.stream`) to
DIR, named from the trial key (`hapticsim.replay.stream_file_name`); the prediction trials
(hust, glove) run no control loop and write none. ``--backend replay --recording FILE.npz
--modes ...`` evaluates assist modes open loop on a recorded reach (`systems.glove.replay_bench`).
"""

from __future__ import annotations

import argparse
import functools
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from hapticsim.bench.figures import plot_accuracy_vs_motion, plot_confusions
from hapticsim.bench.options import csv_list, positive_int
from hapticsim.bench.report import format_table, group, metric_values
from hapticsim.bench.runner import Trial, TrialResult, make_trials
from hapticsim.controllers.assist import AssistParams, ShiftingAuthorityAssist
from hapticsim.errors import ConfigError
from hapticsim.human.wearer import GLOVE_GRASP_NAMES, SimulatedWearer
from hapticsim.prediction import SyntheticDatasetParams, TrajectoryParams, generate_dataset, run_evaluation
from hapticsim.prediction.evaluate import PAPER_TABLE_I, SPLITS, EvaluationParams, train_models
from hapticsim.systems.glove.experiment import GLOVE_SHORT_NAMES, PAPER_FIG_11_MEAN, PAPER_FIG_11_SD, \
    PAPER_GLOVE_ACCURACY, GloveDatasetParams, GloveEvaluationParams, assist_predictor, evaluate_glove, \
    generate_glove_dataset, glove_pca_spectrum, one_blas_thread
from hapticsim.systems.glove.frames import GLOVE_DIGITS, SEA_ARM_M
from hapticsim.systems.glove.loop import GloveAssistLoop
from hapticsim.systems.glove.plant import GloveMujocoPlant
from hapticsim.replay import stream_file_name
from hapticsim.systems.glove.predictor import GlovePredictor
from hapticsim.controllers.policy import default_policy_dir
from hapticsim.systems.glove.policy_assist import GLOVE_ENV_ID, PolicyAssist
from hapticsim.systems.glove.replay_bench import replay_trials, run_glove_replay_trial, summarize_replay
from hapticsim.systems.glove.specs import ASSIST_MODES, AssistSpec, GlovePrediction, HustPrediction, \
    PolicyAssistSpec, is_assist_trial, parse_assist_mode, parse_trial_spec

PARTS: tuple[str, ...] = ("hust", "glove", "assist")
#: Rows of the accuracy-vs-motion table.
TABLE_PERCENTS: tuple[int, ...] = (10, 20, 25, 30, 40, 50, 60, 70, 75, 80, 90, 100)
DIGITS = GLOVE_DIGITS  # former name, kept importable
#: Signals of an assist trial, in degrees per digit, and their column labels.
SIGNAL_LABELS: dict[str, tuple[str, ...]] = {k: DIGITS for k in ("mcp_deg", "mcp_pot_deg", "target_deg",
                                                                 "sea_deflection_deg", "motor_deg")}  # fmt: skip


def _f(fraction: float) -> str:
    return f"{fraction:.2f}"


# ----- trials --------------------------------------------------------------------------------
def run_hust_subject(trial: Trial) -> TrialResult:
    """Sec. III-A for one subject of the synthetic HUST-like set (as in `run_evaluation`)."""
    case = trial.case_dict
    subject = int(case["subject"])
    data = SyntheticDatasetParams(n_subjects=subject, n_objects=case["objects"], n_trials=case["trials"])
    r = run_evaluation(trial.seed, data, subjects=[subject])
    metrics: dict[str, float] = {"n_trials": float(r.true_grasp.size)}
    for method, short in (("trajectory", "traj"), ("regression", "reg")):
        for kind, k in (("absolute", "abs"), ("heuristic", "heur")):
            row = r.accuracy_by_fraction(method, kind)[0]
            metrics.update({f"{short}_{k}@{_f(f)}": float(v) for f, v in zip(r.fractions, row)})
        counts = r.confusion(method)
        for i, j in zip(*np.nonzero(counts)):
            metrics[f"conf_{short}/{i + 1}/{j + 1}"] = float(counts[i, j])
    t1 = r.table_i()["regression"]
    metrics.update(reg_first_heur=t1["heuristic_mean"], reg_first_abs=t1["absolute_mean"],
                   reg_motion_required=t1["motion_required_mean"], reg_converged=t1["converged_percent"])
    return TrialResult(metrics)


def run_glove_subject(trial: Trial) -> TrialResult:
    """Sec. III-B for one simulated subject: record the glove trials in MuJoCo, then evaluate."""
    case = trial.case_dict
    subject = int(case["subject"])
    params = GloveDatasetParams(n_subjects=subject, n_objects=case["objects"], n_trials=case["trials"])
    data = generate_glove_dataset(params, rng=np.random.default_rng(trial.seed), subjects=[subject])
    prm = GloveEvaluationParams(split=case["split"])
    result = evaluate_glove(data, prm)
    metrics: dict[str, float] = {"n_trials": float(len(data))}
    row = result.accuracy_by_fraction()[0]
    metrics.update({f"acc@{_f(f)}": float(v) for f, v in zip(result.fractions, row)})
    rates, _ = result.confusion_rates(0.25)
    for i in range(rates.shape[0]):
        for j in range(rates.shape[1]):
            metrics[f"rate@0.25/{i}/{j}"] = float(rates[i, j])
    for i, v in enumerate(glove_pca_spectrum(data).explained_variance_ratio):
        metrics[f"pca_evr/{i + 1}"] = float(v)
    noise = np.concatenate([t.mcp_deg - t.true_mcp_deg for t in data.trials])
    metrics.update(noise_sd_deg=float(noise.std()), noise_max_abs_deg=float(np.abs(noise).max()),
                   sample_period_s=float(np.median(np.concatenate([np.diff(t.time_s) for t in data.trials]))),
                   recording_s=float(np.mean([t.time_s[-1] for t in data.trials])),
                   final_error_deg=float(np.mean([np.abs(t.true_mcp_deg[-1] - t.target_deg).mean()
                                                  for t in data.trials])))  # fmt: skip
    return TrialResult(metrics)


#: The assist's predictor, trained on glove subject 1's recordings (former name, kept importable).
_assist_predictor = assist_predictor


#: Assist metrics computed from the plant's `truth` (true MCP angles): absent when it has none.
TRUTH_METRICS: tuple[str, ...] = ("completed", "completion_time_s", "final_error_deg")


def assist_provenance(trial: Trial, spec: AssistSpec | PolicyAssistSpec, backend: str) -> dict[str, Any]:
    """What an assist trial's stream ``provenance`` holds: enough to rebuild its predictor
    and assist on the recorded frames (`replay_bench`)."""
    case = trial.case_dict
    controller = ({"policy": spec.policy or "packaged default"} if isinstance(spec, PolicyAssistSpec) else
                  {"amplification": spec.amplification, "prediction_authority": spec.assisted})
    return {"backend": backend, "trial": trial.key, "seed": trial.seed, "mode": str(spec), **controller,
            "case": case, "grasp": case["grasp"], "impairment": case["impairment"],
            "predictor": {"kind": "glove_recordings", "seed": int(case["predictor_seed"]),
                          "train_trials": int(case["train_trials"])}}


def run_assist_trial(trial: Trial, spec: AssistSpec | PolicyAssistSpec, want_signals: bool,
                     make_plant: Callable[..., Any] = GloveMujocoPlant,
                     stream_out: str | Path | None = None) -> TrialResult:
    """One reach of an impaired wearer in the glove (SEAs connected), assisted by Eq. 22 or not.

    Per 20 Hz tick of `GloveAssistLoop`: the predictor reads the potentiometers and gives
    P(grasp); the assist commands u = w u_p + (1 - w) u_u (Eq. 22) with u_p toward the
    predicted grasp's MCP targets and w its probability (``assisted``), or w = 0 and
    u_u = m + 1 x lpf(SEA deflection), a glove that follows the finger (``unassisted``). The
    same seed gives both modes the same wearer duration and sensor noise.

    Metrics from frames: peak SEA torque and force, mean w, whether the final prediction is
    right, `measured_final_error_deg` (potentiometers at the last tick). From the plant's
    `truth`, `TRUTH_METRICS` (absent without one): `completed`, `completion_time_s` (mean true
    MCP error within the tolerance, from motion onset) and `final_error_deg` (true MCP angles at
    the end); their names predate the truth split and are pinned by the golden test.
    A `PolicyAssistSpec` runs the same reach with a trained policy commanding the motors
    from the frame and P(grasp) (`policy_assist.PolicyAssist`; its w is logged as 0).
    ``make_plant(control_dt_s=, hand=)`` builds the glove plant (a `Plant[GloveFrame,
    GloveCommand]` with ``ctrl_low``/``ctrl_high``; default the MuJoCo one). With
    `stream_out` the episode's stream (`systems.glove.stream`) is written there; an
    interrupted trial leaves the ticks it finished, marked incomplete.
    """
    case = trial.case_dict
    wearer = SimulatedWearer(float(case["impairment"]))
    plant = make_plant(control_dt_s=0.05, hand=wearer)
    predictor = assist_predictor(int(case["predictor_seed"]), int(case["train_trials"]))
    if isinstance(spec, PolicyAssistSpec):
        policy = PolicyAssist.from_dir(spec.policy or default_policy_dir(GLOVE_ENV_ID), plant.ctrl_low, plant.ctrl_high)
        loop = GloveAssistLoop(plant, predictor, stream_out=stream_out)
    else:
        policy = None
        assist = ShiftingAuthorityAssist(AssistParams(amplification=spec.amplification, dt_s=plant.control_dt_s),
                                         plant.ctrl_low, plant.ctrl_high)  # fmt: skip
        loop = GloveAssistLoop(plant, predictor, assist, prediction_authority=spec.assisted, stream_out=stream_out)
    backend = "sim" if isinstance(plant, GloveMujocoPlant) else type(plant).__name__
    loop.provenance = assist_provenance(trial, spec, backend)
    try:
        return _assist_episode(loop, wearer, case, trial.seed, want_signals, policy)
    except BaseException:
        loop.close_stream(complete=False)  # what finished is kept, marked incomplete
        raise
    finally:
        loop.close_stream()


def _assist_episode(loop: GloveAssistLoop, wearer: SimulatedWearer, case: dict[str, Any], seed: int,
                    want_signals: bool, policy: PolicyAssist | None = None) -> TrialResult:
    plant, predictor = loop.plant, loop.predictor
    rng = np.random.default_rng(seed)
    frame = loop.reset(seed=int(rng.integers(2**31)))
    truth = plant.truth
    q0_rad = frame.mcp_rad if truth is None else truth.mcp_rad()
    wearer.start(case["grasp"], q0_rad, rng=rng, start_time_s=frame.time_s)
    loop.target_rad = wearer.target_rad
    n = int(round(float(case["episode_s"]) / plant.control_dt_s))
    tol = float(case["completion_tol_deg"])
    time_s = np.zeros(n)
    mcp, pot, sea, motor, torque = (np.zeros((n, 5)) for _ in range(5))
    w_log, predicted = np.zeros(n), np.zeros(n, dtype=np.int64)
    done_s = math.nan
    for i in range(n):
        tick = loop.step(None if policy is None else policy.command(loop.frame, loop.probabilities))
        frame = tick.frame
        time_s[i], pot[i], sea[i], motor[i] = frame.time_s, frame.mcp_rad, frame.sea_rad, frame.motor_rad
        torque[i], w_log[i], predicted[i] = frame.sea_torque_nm, tick.w, tick.predicted
        if truth is not None:
            mcp[i] = truth.mcp_rad()
            error_deg = float(np.degrees(np.abs(mcp[i] - wearer.target_rad)).mean())
            if math.isnan(done_s) and error_deg <= tol:
                done_s = frame.time_s - wearer.onset_s
    peak_nm = float(np.max(np.abs(torque)))
    metrics = {
        "peak_sea_torque_nm": peak_nm,
        "peak_force_n": peak_nm / SEA_ARM_M,
        "mean_w": float(w_log.mean()),
        "prediction_correct": float(predictor.grasps[predicted[-1]] == case["grasp"]),
        "measured_final_error_deg": float(np.degrees(np.abs(pot[-1] - wearer.target_rad)).mean()),
        "warnings": float(plant.status().warnings),
    }
    if truth is not None:
        metrics.update(completed=float(not math.isnan(done_s)), completion_time_s=done_s,
                       final_error_deg=float(np.degrees(np.abs(mcp[-1] - wearer.target_rad)).mean()))
    signals = None
    if want_signals:
        target = np.broadcast_to(np.degrees(wearer.target_rad), (n, 5))
        signals = {"mcp_pot_deg": np.degrees(pot), "target_deg": target, "sea_deflection_deg": np.degrees(sea),
                   "motor_deg": np.degrees(motor), "w": w_log, "predicted_grasp": predicted.astype(np.float64)}
        if truth is not None:
            signals["mcp_deg"] = np.degrees(mcp)
    return TrialResult(metrics, signals, time_s, SIGNAL_LABELS)


def run_glove_bench_trial(trial: Trial, want_signals: bool, stream_dir: str | None = None) -> TrialResult:
    """The runner's entry point: parse the trial's spec (``trial.controller``) once, dispatch on its type.
    With `stream_dir`, an assist trial's stream goes there (named from the trial key)."""
    spec = parse_trial_spec(trial.controller)
    with one_blas_thread():
        if isinstance(spec, HustPrediction):
            return run_hust_subject(trial)
        if isinstance(spec, GlovePrediction):
            return run_glove_subject(trial)
        stream_out = None if stream_dir is None else Path(stream_dir) / assist_stream_name(trial)
        return run_assist_trial(trial, spec, want_signals, stream_out=stream_out)


def assist_stream_name(trial: Trial) -> str:
    """An assist trial's stream file name: `hapticsim.replay.stream_file_name` of its key
    without the system."""
    return stream_file_name(trial.key.removeprefix(f"{trial.system}|"))


def run_replay_trial(trial: Trial, want_signals: bool, stream_dir: str | None = None) -> TrialResult:
    """`replay_bench.run_glove_replay_trial` (one BLAS thread), writing the replayed stream to
    `stream_dir` when given."""
    stream_out = None
    if stream_dir is not None:
        stream_out = Path(stream_dir) / f"replay_{stream_file_name(trial.key.removeprefix('glove|'))}"
    with one_blas_thread():
        return run_glove_replay_trial(trial, want_signals, stream_out)


# ----- the predictor's cost per update ---------------------------------------------------------
def best_update_times_ms(make_predictor: Callable[[], Any], time_s: np.ndarray, angles: np.ndarray,
                         repeats: int) -> np.ndarray:  # fmt: skip
    """Best-of-``repeats`` wall time [ms] of each `update` of a fresh predictor fed ``angles``
    (n, d) at ``time_s`` (n,): element j is the cost with j + 1 samples of history."""
    best = np.full(len(time_s), np.inf)
    for _ in range(repeats):
        predictor = make_predictor()
        for j in range(len(time_s)):
            t0 = time.perf_counter()
            predictor.update(time_s[j], angles[j])
            best[j] = min(best[j], time.perf_counter() - t0)
    return best * 1e3


def synthetic_stream(seed: int = 0, n: int = 200, rate_hz: float = 20.0):
    """Models trained on one synthetic HUST-like subject (all 33 grasps) and an ``n``-sample
    20 Hz stream to time them with: a held-out reach with Eq. 20 noise, then the grasp held."""
    data = generate_dataset(SyntheticDatasetParams(n_subjects=1), rng=np.random.default_rng(seed))
    test = data.trials[0]
    models = train_models(data.trials[1:])
    angles = np.repeat(test.angles_deg[-1:], n, axis=0)
    m = min(n, len(test.angles_deg))
    angles[:m] = test.angles_deg[:m]
    angles = angles + np.random.default_rng(seed + 1).uniform(-5.0, 5.0, angles.shape)
    return models, np.arange(n) / rate_hz, angles


def update_timing(repeats: int = 3, history: int = 200, seed: int = 0) -> dict[str, float]:
    """Time per update of the trajectory predictor (scalar rho, Eq. 14-17; vectorised over the
    33 grasps) on a 20 Hz stream: at 1 s of history (20 samples) and at ``history`` samples."""
    with one_blas_thread():  # as benchmarks/glove_prediction_speed.py (one BLAS thread by default)
        models, time_s, angles = synthetic_stream(seed, history)
        best = best_update_times_ms(
            lambda: models.trajectory_predictor(TrajectoryParams(time_scaling="scalar", max_history=history)),
            time_s, angles, repeats)  # fmt: skip
    return {"grasps": float(len(models.table.grasps)), "at_1s_ms": float(best[19]), "at_cap_ms": float(best[-1]),
            "worst_ms": float(best.max()), "history": float(history), "period_ms": 50.0}  # fmt: skip


# ----- the bench ----------------------------------------------------------------------------
def check_assist_options(grasps: list[str], impairments: list[float], episode_s: float,
                         completion_tol_deg: float) -> None:
    """ConfigError naming the valid values for bad assist options (`bench glove`, `run glove`)."""
    for name in grasps:
        if name not in GLOVE_GRASP_NAMES:
            raise ConfigError(f"unknown grasp {name!r}; valid: {', '.join(GLOVE_GRASP_NAMES)}")
    for value in impairments:
        if not (math.isfinite(value) and 0.0 <= value < 1.0):
            raise ConfigError(f"impairment {value} is out of range; valid: [0, 1)")
    if not (math.isfinite(episode_s) and 0.1 <= episode_s <= 3600.0):
        raise ConfigError(f"--episode must be in [0.1, 3600] s, got {episode_s}")
    if not (math.isfinite(completion_tol_deg) and completion_tol_deg > 0):
        raise ConfigError(f"--completion-tol must be > 0 deg, got {completion_tol_deg}")


def assist_case(grasp: str, impairment: float, episode_s: float, completion_tol_deg: float, predictor_seed: int,
                train_trials: int) -> dict[str, Any]:
    """The case dict of an assist trial (its keys are part of the results' trial keys)."""
    return {"grasp": grasp, "impairment": float(impairment), "episode_s": float(episode_s),
            "completion_tol_deg": float(completion_tol_deg), "predictor_seed": predictor_seed,
            "train_trials": train_trials}


@dataclass
class GloveBench:
    help: str = "grasp prediction (Table I, Figs. 6 and 11) and Eq. 22 assist of the RML glove"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--parts", type=csv_list(str), default=list(PARTS),
                            help=f"what to run (default: {','.join(PARTS)})")
        parser.add_argument("--data-seed", type=int, default=0,
                            help="seed of the synthetic data sets (hust, glove, the assist's predictor; default 0); "
                                 "--seeds applies to the assist trials")
        parser.add_argument("--hust-subjects", type=positive_int, default=10,
                            help="subjects of the synthetic HUST-like set (default 10; HUST has 30)")
        parser.add_argument("--hust-objects", type=positive_int, default=3, help="objects per grasp (default 3)")
        parser.add_argument("--hust-trials", type=positive_int, default=3, help="trials per object (default 3)")
        parser.add_argument("--glove-subjects", type=positive_int, default=4,
                            help="simulated glove wearers (default 4, as the paper)")
        parser.add_argument("--glove-objects", type=positive_int, default=3, help="objects per grasp (default 3)")
        parser.add_argument("--glove-trials", type=positive_int, default=10,
                            help="trials per object (default 10, as the paper)")
        parser.add_argument("--glove-split", default="leave_one_out",
                            help="leave_one_out (default) or half (the paper's 5 training / 5 test trials)")
        parser.add_argument("--grasps", type=csv_list(str), default=list(GLOVE_GRASP_NAMES),
                            help=f"assist grasps (default: {','.join(GLOVE_GRASP_NAMES)})")
        parser.add_argument("--impairments", type=csv_list(float), default=[0.3, 0.5, 0.7],
                            help="wearer impairments in [0, 1) for the assist (default 0.3,0.5,0.7)")
        parser.add_argument("--episode", type=float, default=3.0, help="assist episode length in s (default 3)")
        parser.add_argument("--completion-tol", type=float, default=10.0,
                            help="a grasp is complete once the mean MCP error is within this [deg] (default 10)")
        parser.add_argument("--assist-train-trials", type=positive_int, default=2,
                            help="recordings per object of the healthy subject the assist's predictor "
                                 "is trained on (default 2)")
        parser.add_argument("--rl", type=csv_list(str), default=[], metavar="SPEC",
                            help="trained policies run in the assist part beside the Eq. 22 modes: rl (the "
                                 "packaged policy) | rl:DIR (from `hapticsim train rl`); default: none")
        parser.add_argument("--figures", default=None, metavar="DIR",
                            help="directory for the PNG figures (default: beside --out, else ./bench_glove_figures)")
        parser.add_argument("--no-figures", action="store_true", help="write no figures")
        parser.add_argument("--backend", choices=("sim", "replay"), default="sim",
                            help="sim (default) or replay: evaluate --modes open loop on the recorded assist "
                                 "reach --recording (its predictor and protocol come from it)")
        parser.add_argument("--recording", default=None, metavar="FILE.npz",
                            help="stream file to replay (from --save-streams or run glove --save-stream)")
        parser.add_argument("--modes", type=csv_list(str), default=None,
                            help="assist modes to replay: assisted, unassisted, or mode:K with another gain K "
                                 f"(default: {','.join(ASSIST_MODES)}; --backend replay only)")
        parser.add_argument("--save-streams", default=None, metavar="DIR",
                            help="write every assist trial's stream of frames, applied motor commands and loop "
                                 "signals to DIR (one .npz per trial; see hapticsim.replay)")
        parser.set_defaults(seeds=3)

    def build(self, args: argparse.Namespace) -> tuple[list[Trial], Callable[[Trial, bool], TrialResult]]:
        stream_dir = getattr(args, "save_streams", None)
        if getattr(args, "backend", "sim") == "replay":
            trials = replay_trials(args.recording, list(args.modes or ASSIST_MODES))
            trial_fn, with_streams = run_replay_trial, run_replay_trial
        else:
            if getattr(args, "recording", None):
                raise ConfigError("--recording needs --backend replay")
            if getattr(args, "modes", None):
                raise ConfigError("--modes needs --backend replay (the assist part runs both modes)")
            trials, trial_fn = self._build_sim(args)
            with_streams = run_glove_bench_trial
        if stream_dir is None:
            return trials, trial_fn
        Path(stream_dir).mkdir(parents=True, exist_ok=True)
        return trials, functools.partial(with_streams, stream_dir=str(stream_dir))

    def _build_sim(self, args: argparse.Namespace) -> tuple[list[Trial], Callable[[Trial, bool], TrialResult]]:
        bad = [p for p in args.parts if p not in PARTS]
        if bad or len(set(args.parts)) != len(args.parts):
            raise ConfigError(f"unknown or repeated part(s) {bad or args.parts}; valid: {', '.join(PARTS)}")
        check_assist_options(args.grasps, args.impairments, args.episode, args.completion_tol)
        for text in getattr(args, "rl", []):
            spec = parse_trial_spec(text)
            if not isinstance(spec, PolicyAssistSpec):
                raise ConfigError(f"--rl {text!r}: expected rl or rl:DIR")
            PolicyAssist.from_dir(spec.policy or default_policy_dir(GLOVE_ENV_ID), np.zeros(5), np.ones(5))
        if args.glove_split not in SPLITS:
            raise ConfigError(f"unknown --glove-split {args.glove_split!r}; valid: {', '.join(SPLITS)}")
        if args.hust_objects * args.hust_trials < 2:
            raise ConfigError("--hust-objects x --hust-trials must be >= 2 (leave-one-trial-out)")
        if args.glove_objects * args.glove_trials < 2:
            raise ConfigError("--glove-objects x --glove-trials must be >= 2 (leave-one-trial-out)")
        if args.glove_split == "half" and args.glove_trials < 2:
            raise ConfigError("--glove-split half needs --glove-trials >= 2")
        trials: list[Trial] = []
        # Longest first, so the pool's last jobs are short ones.
        if "glove" in args.parts:
            cases = [{"subject": s, "objects": args.glove_objects, "trials": args.glove_trials,
                      "split": args.glove_split} for s in range(1, args.glove_subjects + 1)]
            trials += make_trials("glove", [str(GlovePrediction())], cases, [args.data_seed])
        if "hust" in args.parts:
            cases = [{"subject": s, "objects": args.hust_objects, "trials": args.hust_trials}
                     for s in range(1, args.hust_subjects + 1)]
            trials += make_trials("glove", [str(HustPrediction())], cases, [args.data_seed])
        if "assist" in args.parts:
            cases = [assist_case(g, i, args.episode, args.completion_tol, args.data_seed, args.assist_train_trials)
                     for i in args.impairments for g in args.grasps]  # fmt: skip
            modes = [str(AssistSpec(False)), str(AssistSpec(True))] + [str(parse_trial_spec(t)) for t in args.rl]
            trials += make_trials("glove", modes, cases, range(args.seeds))
        return trials, run_glove_bench_trial

    def summarize(self, records: list[dict], args: argparse.Namespace) -> str:
        """The tables (and, unless --no-figures, the PNGs, whose paths end the text)."""
        if getattr(args, "backend", "sim") == "replay":
            order = {str(parse_assist_mode(m)): k for k, m in enumerate(args.modes or ASSIST_MODES)}
            return summarize_replay(sorted(records, key=lambda r: order.get(r["controller"], len(order))),
                                    args.recording)
        parts = ["Data: the HUST-like set and the glove recordings are SYNTHETIC (simulated subjects; the HUST "
                 "data and the paper's glove recordings are not available). See README, 'hapticsim bench glove'."]
        hust = [r for r in records if r.get("controller") == str(HustPrediction()) and r.get("status") == "ok"]
        glove = [r for r in records if r.get("controller") == str(GlovePrediction()) and r.get("status") == "ok"]
        assist = [r for r in records if is_assist_trial(r.get("controller"))]
        if hust:
            parts.append(table_i_text(hust))
        if hust or glove:
            parts.append(motion_table_text(hust, glove))
        if glove:
            parts.append(glove_text(glove))
        if assist:
            parts.append(assist_text(assist))
        timing = update_timing()
        parts.append(
            f"\nTrajectory predictor cost (scalar rho, Eq. 14-17, {timing['grasps']:.0f} grasps, one 20 Hz sample; "
            f"best of 3 on this machine): {timing['at_1s_ms']:.3f} ms per update at 1 s of history, "
            f"{timing['at_cap_ms']:.3f} ms at {timing['history']:.0f} samples (worst {timing['worst_ms']:.3f} ms "
            f"= {100 * timing['worst_ms'] / timing['period_ms']:.1f} % of the 50 ms period)")  # fmt: skip
        if not args.no_figures:
            for path in write_figures(hust, glove, figures_dir(args)):
                parts.append(f"figure: {path}")
        return "\n".join(parts)


def figures_dir(args: argparse.Namespace) -> Path:
    if args.figures:
        return Path(args.figures)
    if args.out:
        out = Path(args.out)
        return out.with_name(out.stem + "_figures")
    return Path("bench_glove_figures")


# ----- text ------------------------------------------------------------------------------------
def _ms(values: np.ndarray, digits: int = 2) -> str:
    if values.size == 0:
        return "-"
    sd = values.std(ddof=1) if values.size > 1 else 0.0
    return f"{values.mean():.{digits}f} ± {sd:.{digits}f}"


def _paper(mean: float, sd: float = math.nan) -> str:
    return f"{mean:.2f}" + ("" if math.isnan(sd) else f" ± {sd:.2f}")


def table_i_text(hust: list[dict]) -> str:
    reg, traj = PAPER_TABLE_I["regression"], PAPER_TABLE_I["trajectory"]
    v = lambda name: metric_values(hust, name)  # noqa: E731
    n_subjects = len(hust)
    converged = v("reg_converged")
    rows = [
        ["regression (Eq. 5-9), first converged", _ms(v("reg_first_heur")),
         _paper(reg["heuristic_mean"], reg["heuristic_std"]), _ms(v("reg_first_abs")),
         _paper(reg["absolute_mean"], reg["absolute_std"]),
         f"{_ms(v('reg_motion_required'))} (converged {converged.mean():.1f} %)",
         _paper(reg["motion_required_mean"], reg["motion_required_std"])],
        ["trajectory (Eq. 10-17), at 25 %", _ms(v("traj_heur@0.25")),
         _paper(traj["heuristic_mean"], traj["heuristic_std"]), _ms(v("traj_abs@0.25")),
         _paper(traj["absolute_mean"], traj["absolute_std"]), "-", "-"],
    ]  # fmt: skip
    return format_table(
        ["predictor", "heuristic [%] ours", "paper", "absolute [%] ours", "paper", "motion required [%] ours", "paper"],
        rows, title=f"\nTable I: synthetic HUST-like set, {n_subjects} subjects x 33 grasps (mean ± SD over "
                    "subjects; paper: HUST, 30 subjects)")  # fmt: skip


def motion_table_text(hust: list[dict], glove: list[dict]) -> str:
    rows = []
    for pct in TABLE_PERCENTS:
        f = _f(pct / 100)
        row = [f"{pct}"]
        if hust:
            row += [_ms(metric_values(hust, f"traj_abs@{f}"), 1), _ms(metric_values(hust, f"traj_heur@{f}"), 1),
                    _ms(metric_values(hust, f"reg_abs@{f}"), 1), _ms(metric_values(hust, f"reg_heur@{f}"), 1)]
            paper = PAPER_TABLE_I["trajectory"]
            row.append(f"{paper['absolute_mean']:.2f} / {paper['heuristic_mean']:.2f}" if pct == 25 else "")
        if glove:
            row.append(_ms(metric_values(glove, f"acc@{f}"), 1))
            paper_g = PAPER_GLOVE_ACCURACY.get(pct / 100)
            row.append(f"{paper_g[0]:.2f}" if paper_g else "")
        rows.append(row)
    header = ["motion [%]"]
    if hust:
        header += ["HUST-like traj. abs", "traj. heur", "regr. abs", "regr. heur", "paper traj. abs / heur"]
    if glove:
        header += ["glove traj. abs", "paper glove"]
    title = ("\nAccuracy [%] vs motion completed (Fig. 6 layout; mean ± SD over subjects; regression: its "
             "prediction at that point, none before convergence)")
    return format_table(header, rows, title=title)


def glove_text(glove: list[dict]) -> str:
    n = int(sum(metric_values(glove, "n_trials")))
    rows = []
    for f, (pm, ps) in PAPER_GLOVE_ACCURACY.items():
        rows.append([f"{100 * f:.0f}", _ms(metric_values(glove, f"acc@{_f(f)}")), _paper(pm, ps)])
    parts = [format_table(["motion [%]", "glove accuracy [%] ours", "paper (Sec. III-B)"], rows,
                          title=f"\nGlove experiment (Sec. III-B): {len(glove)} simulated subjects, {n} recordings in "
                                "the MuJoCo glove model; trajectory predictor, 5 PCs, mean ± SD over subjects")]
    mean, sd = glove_rates(glove)
    short = [GLOVE_SHORT_NAMES[g] for g in GLOVE_GRASP_NAMES]
    paper_m, paper_s = PAPER_FIG_11_MEAN, PAPER_FIG_11_SD
    rows = [[short[i]] + [f"{mean[i, j]:.2f} ± {sd[i, j]:.2f} ({paper_m[i, j]:.2f} ± {paper_s[i, j]:.2f})"
                          for j in range(5)] for i in range(5)]  # fmt: skip
    parts.append(format_table(["true \\ predicted"] + short, rows,
                              title="\nFig. 11 at 25 % of the motion: ours (paper), rows normalised, "
                                    "mean ± SD over subjects"))  # fmt: skip
    evr = np.array([[r["metrics"].get(f"pca_evr/{i}", np.nan) for i in range(1, 15)] for r in glove])
    noise_sd = metric_values(glove, "noise_sd_deg")
    parts.append(
        f"PCA of the Eq. 21-expanded recordings (14 angles): PC1-5 explain {100 * np.nanmean(evr[:, :5].sum(1)):.2f} % "
        f"(PC1 {100 * np.nanmean(evr[:, 0]):.1f} %, PC2 {100 * np.nanmean(evr[:, 1]):.1f} %); PCs 6-14 at most "
        f"{np.nanmax(evr[:, 5:]):.1e}, zero as the paper found.\n"
        f"Recordings: {np.mean(metric_values(glove, 'recording_s')):.2f} s long on average, sampled every "
        f"{np.mean(metric_values(glove, 'sample_period_s')) * 1e3:.0f} ms; potentiometer error SD "
        f"{noise_sd.mean():.2f} deg, max |error| {np.max(metric_values(glove, 'noise_max_abs_deg')):.2f} deg "
        f"(U(-6.3, 6.3): SD {6.3 / math.sqrt(3):.2f}); final posture error "
        f"{np.mean(metric_values(glove, 'final_error_deg')):.2f} deg.")  # fmt: skip
    return "\n".join(parts)


def glove_rates(glove: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """Fig. 11: mean and SD over subject records of the row-normalised 5x5 matrix at 25 %."""
    stack = np.array([[[r["metrics"].get(f"rate@0.25/{i}/{j}", np.nan) for j in range(5)] for i in range(5)]
                      for r in glove])  # fmt: skip
    sd = np.nanstd(stack, axis=0, ddof=1) if len(glove) > 1 else np.zeros((5, 5))
    return np.nanmean(stack, axis=0), sd


def assist_text(assist: list[dict]) -> str:
    rows = []
    by = group(assist, lambda r: (r["case"]["impairment"], r["controller"]))
    modes = [*ASSIST_MODES, *sorted({r["controller"] for r in assist} - set(ASSIST_MODES))]
    for (impairment, mode), recs in sorted(by.items(), key=lambda kv: (kv[0][0], modes.index(kv[0][1]))):
        done = metric_values(recs, "completed")
        rows.append([f"{impairment:g}", mode, f"{100 * done.mean():.0f} % ({int(done.sum())}/{done.size})",
                     _ms(metric_values(recs, "completion_time_s")), _ms(metric_values(recs, "final_error_deg"), 1),
                     _ms(metric_values(recs, "peak_force_n"), 2), _ms(metric_values(recs, "mean_w")),
                     f"{100 * metric_values(recs, 'prediction_correct').mean():.0f} %"])  # fmt: skip
    errors = sum(r.get("status") != "ok" for r in assist)
    tol = assist[0]["case"].get("completion_tol_deg", float("nan"))
    parts = [format_table(
        ["impairment", "glove", "completed", "time to completion [s]", "final MCP error [deg]",
         "peak interaction force [N]", "mean w", "final prediction right"], rows,
        title=f"\nAssisted (Eq. 22, K = 2.5, w = P(predicted grasp)) vs unassisted (transparent glove) grasping, "
              f"impaired wearers; complete = mean MCP error <= {tol:g} deg; time from motion onset; force = SEA torque "
              f"/ {SEA_ARM_M * 1e3:.0f} mm (mean ± SD over grasps x seeds)")]  # fmt: skip
    rows = []
    for (grasp, impairment), recs in group(assist, lambda r: (r["case"]["grasp"], r["case"]["impairment"])).items():
        cells = {m: metric_values([r for r in recs if r["controller"] == m], "final_error_deg") for m in modes}
        rows.append([grasp, f"{impairment:g}"] + [_ms(cells[m], 1) for m in modes])
    parts.append(format_table(["grasp", "impairment"] + [f"final error [deg] {m}" for m in modes], rows,
                              title="\nPer grasp"))
    if errors:
        parts.append(f"{errors} assist trial(s) failed")
    return "\n".join(parts)


# ----- figures ---------------------------------------------------------------------------------
def write_figures(hust: list[dict], glove: list[dict], directory: Path) -> list[str]:
    """Confusion matrices (33x33 HUST-like: regression and trajectory; 5x5 glove: ours and the
    paper's Fig. 11) and accuracy vs motion (Fig. 6) as PNGs in ``directory``."""
    paths = []
    if hust:
        labels = [str(k) for k in range(1, 34)]
        panels = []
        for short, title in (("reg", "regression (Eq. 5-9), first converged prediction"),
                             ("traj", "trajectory (Eq. 10-17), at 25 % of the motion")):
            counts = np.zeros((33, 33))
            for r in hust:
                for key, value in r["metrics"].items():
                    if key.startswith(f"conf_{short}/"):
                        _, i, j = key.split("/")
                        counts[int(i) - 1, int(j) - 1] += value
            panels.append({"title": f"{title}\nsynthetic HUST-like, {len(hust)} subjects (counts)", "matrix": counts,
                           "labels": labels, "colorbar": "trials"})  # fmt: skip
        paths.append(plot_confusions(panels, directory / "hust_confusion.png"))
    if glove:
        mean, sd = glove_rates(glove)
        short = [GLOVE_SHORT_NAMES[g] for g in GLOVE_GRASP_NAMES]
        cell = lambda m, s: [[f"{m[i, j]:.2f}\n({s[i, j]:.2f})" for j in range(5)] for i in range(5)]  # noqa: E731
        panels = [{"title": f"ours: MuJoCo glove, {len(glove)} simulated subjects, 25 % of the motion", "matrix": mean,
                   "labels": short, "cells": cell(mean, sd), "colorbar": "fraction of the true grasp's trials"},
                  {"title": "paper, Fig. 11 (hardware, 25 % of the motion)", "matrix": PAPER_FIG_11_MEAN,
                   "labels": short, "cells": cell(PAPER_FIG_11_MEAN, PAPER_FIG_11_SD),
                   "colorbar": "fraction of the true grasp's trials"}]  # fmt: skip
        paths.append(plot_confusions(panels, directory / "glove_confusion.png"))
    if hust or glove:
        fractions = EvaluationParams().fractions
        series = []
        for records, metric, label in ((hust, "traj_abs", "HUST-like, trajectory absolute"),
                                       (hust, "traj_heur", "HUST-like, trajectory heuristic"),
                                       (glove, "acc", "glove, trajectory absolute")):
            if not records:
                continue
            values = np.array([[r["metrics"].get(f"{metric}@{_f(f)}", np.nan) for f in fractions] for r in records])
            sd = np.nanstd(values, axis=0, ddof=1) if len(records) > 1 else np.zeros(len(fractions))
            series.append({"label": label, "percent": 100 * np.array(fractions), "mean": np.nanmean(values, axis=0),
                           "sd": sd})  # fmt: skip
        paths.append(plot_accuracy_vs_motion(series, directory / "accuracy_vs_motion.png",
                                             "Fig. 6 layout (synthetic data)"))
    return [str(p) for p in paths]


BENCH = GloveBench()
