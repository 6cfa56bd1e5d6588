"""`hapticsim calibrate`, `hapticsim train` and `hapticsim tune` (the AR10 testbed's person,
NN controller and GLISp tuning).

Each command is a pair: `add_<name>_arguments(parser)` and `<name>_command(args) -> int`
(an exit code of `hapticsim.errors`). User mistakes raise ValueError/ConfigError, which
the CLI prints as one line.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hapticsim.bench.options import csv_list, positive_int
from hapticsim.controllers.nn import NnTrainConfig, default_model_path, train_nn
from hapticsim.controllers.nn_dataset import NnDataset
from hapticsim.errors import EXIT_INTERRUPTED, ConfigError
from hapticsim.human import SimulatedPerson, user_preset
from hapticsim.recording import Recorder, SignalBuffer
from hapticsim.rl.command import RL_OPTIONS, add_train_rl_arguments, train_rl_command
from hapticsim.systems.ar10.nn_data import config_from_counts, generate_nn_dataset
from hapticsim.systems.ar10.tuning import TuneGlispConfig, load_session, make_source, start_session
from hapticsim.tuning.session import GlispSession, atomic_write_json, format_cost, run_glisp_session


def _add_rerun_option(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument("--rerun", default=None, metavar="FILE.rrd",
                        help=f"save a Rerun recording of {what} (no viewer needed)")


# ----- calibrate -----------------------------------------------------------------------------
def add_calibrate_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("what", choices=["myocontrol"], help="what to calibrate")
    parser.add_argument("--user", default="typical", help="simulated user preset (default: typical)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, metavar="FILE.json", help="save the calibration")


def calibrate_command(args: argparse.Namespace) -> int:
    """Phase 1 of Sec. V-A: two open/close cycles, NMF (Eq. 2), c_scale and c_offset (Eq. 4)."""
    person = SimulatedPerson(user_preset(args.user), np.random.default_rng(args.seed))
    calibration = person.calibrate()
    data = calibration.to_dict()
    print(json.dumps(data, indent=2, default=float))
    if args.out:
        Path(args.out).write_text(json.dumps(data, indent=2, default=float))
        print(f"calibration: {args.out}")
    return 0


# ----- train nn ------------------------------------------------------------------------------
def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    defaults = NnTrainConfig()
    parser.add_argument("target", choices=["nn", "rl"],
                        help="what to train: nn, the NN force controller (Sec. IV); rl, an SB3 policy on an env")
    parser.add_argument("--data", default=None, metavar="FILE.npz",
                        help="train on this data set; without it one is generated with --controller "
                             "and saved to --data-out")
    parser.add_argument("--data-out", default=None, metavar="FILE.npz",
                        help="where a generated data set is saved (default: beside --out, as "
                             "<out>_data.npz; in the current directory when --out is in the package)")
    parser.add_argument("--controller", default=None, metavar="SPEC",
                        help="teacher that generates the data: fuzzy | fuzzy:PATH.json (default: fuzzy)")
    parser.add_argument("--seeds", type=positive_int, default=None,
                        help="episode seeds per object and user when generating (default: 2)")
    parser.add_argument("--first-seed", type=int, default=None,
                        help="first episode seed (default: 1000, away from the bench's seeds 0..N-1)")
    parser.add_argument("--objects", type=csv_list(str), default=None,
                        help="objects, comma-separated (default: cube,cylinder,sphere)")
    parser.add_argument("--users", type=csv_list(str), default=None,
                        help="user presets, comma-separated (default: typical,elderly,novice)")
    parser.add_argument("--duration", type=float, default=None, help="round duration [s] (default: 30)")
    parser.add_argument("--target-sets", type=_target_sets, default=None, metavar="F,F,F;F,F,F",
                        help="force staircases [N] when generating, ';' between rounds (default: five "
                             "spanning 0.5-12 N, the model's envelope; see NnDataConfig)")
    parser.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1,
                        help="parallel trials when generating (default: all cores)")
    parser.add_argument("--epochs", type=positive_int, default=defaults.epochs,
                        help=f"training epochs (Table I: {defaults.epochs})")
    parser.add_argument("--seed", type=int, default=defaults.seed,
                        help="seed of the train/test split, initial weights and batch order "
                             f"(default: {defaults.seed})")
    parser.add_argument("--out", default=None, metavar="FILE.npz | DIR",
                        help="nn: model file to write (default: ./nn_model.npz; the packaged default is "
                             "regenerated with --out src/hapticsim/data/nn_default.npz); rl: the run's folder")
    _add_rerun_option(parser, "the learning curve (nn: train and test loss per epoch, train/nn/*; "
                              "rl: evaluation reward, train/rl/*)")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    add_train_rl_arguments(parser)


def _target_sets(text: str) -> tuple[tuple[float, ...], ...]:
    """'0.8,1.0,1.2;0.5,0.65,0.8' -> ((0.8, 1.0, 1.2), (0.5, 0.65, 0.8))."""
    try:
        sets = tuple(tuple(float(v) for v in part.split(",") if v.strip()) for part in text.split(";"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected force levels like 0.8,1.0,1.2;0.5,0.65,0.8, got {text!r}") from None
    if not sets or not all(sets):
        raise argparse.ArgumentTypeError(f"every staircase needs at least one force level, got {text!r}")
    return sets


def data_path_for(model_path: Path) -> Path:
    """Where `hapticsim train nn` saves a generated data set without --data-out.

    Beside the model as ``<stem>_data.npz``, except when the model goes into the package's
    own data folder (regenerating the packaged default): everything there ships in the
    wheel, so the data set goes to the current directory instead.
    """
    name = model_path.stem + "_data.npz"
    if model_path.parent.resolve() == default_model_path().parent.resolve():
        return Path(name)
    return model_path.with_name(name)


def send_training_history(recorder: Recorder, history: dict[str, list[float]], prefix: str = "train/nn") -> None:
    """Log `NnTrainResult.history` to Rerun: ``prefix/{epoch,train_mse_std,test_mse_std}``
    over the wall time of each epoch (the ``step`` sequence counts epochs from 0)."""
    log = SignalBuffer()
    for epoch, (wall_s, train, test) in enumerate(zip(history["wall_s"], history["train_mse_std"],
                                                      history["test_mse_std"]), start=1):
        log.add(wall_s, epoch=epoch, train_mse_std=train, test_mse_std=test)
    recorder.send_buffer(prefix, log)


def train_command(args: argparse.Namespace) -> int:
    """`hapticsim train nn`: generate (or load) the data set of Sec. IV, train, save the model.
    (`hapticsim train rl`: `hapticsim.rl.command`.)

    Both files are written atomically: Ctrl-C leaves no half-written file, and an
    interruption during training keeps the finished data set (exit 130).
    """
    if args.target == "rl":
        return train_rl_command(args)
    given = [f"--{k.replace('_', '-')}" for k, v in RL_OPTIONS.items() if getattr(args, k, v) != v]
    if given:
        raise ConfigError(f"{', '.join(given)}: options of `train rl`, not of `train nn`")
    out = Path(args.out or "nn_model.npz")
    for option, path in (("--out", out), ("--data-out", Path(args.data_out or out)),
                         ("--rerun", Path(args.rerun or out))):
        if not path.parent.is_dir():
            raise ValueError(f"{option} {str(path)!r}: folder {str(path.parent)!r} does not exist")
    config = NnTrainConfig(epochs=args.epochs, seed=args.seed)
    generation = {"--data-out": args.data_out, "--controller": args.controller, "--seeds": args.seeds,
                  "--first-seed": args.first_seed, "--objects": args.objects, "--users": args.users,
                  "--duration": args.duration, "--target-sets": args.target_sets}
    written: list[str] = []
    start_all = time.perf_counter()
    try:
        if args.data is not None:
            given = [name for name, value in generation.items() if value is not None]
            if given:
                raise ValueError(f"{', '.join(given)} describe data generation; --data {args.data!r} "
                                 "already holds a data set")
            dataset = NnDataset.load(args.data)
            print(f"data: {args.data} ({dataset.n_samples} samples, teacher {dataset.provenance.get('controller')})")
        else:
            data_config = config_from_counts(
                controller=args.controller or "fuzzy", n_seeds=args.seeds or 2,
                first_seed=1000 if args.first_seed is None else args.first_seed,
                objects=args.objects, users=args.users,
                round_duration_s=30.0 if args.duration is None else args.duration,
                target_sets=args.target_sets)
            n_trials = len(data_config.trials())
            print(f"generating data: {n_trials} trials with {data_config.controller} "
                  f"({len(data_config.objects)} objects x {len(data_config.target_sets)} staircases x "
                  f"{len(data_config.users)} users x "
                  f"{len(data_config.seeds)} seeds, {data_config.round_duration_s:g} s rounds), {args.jobs} jobs")
            start = time.perf_counter()
            dataset = generate_nn_dataset(data_config, jobs=args.jobs, progress=not args.no_progress)
            data_file = dataset.save(Path(args.data_out) if args.data_out else data_path_for(out))
            written.append(str(data_file))
            print(f"data: {data_file} ({dataset.n_samples} samples in {time.perf_counter() - start:.1f} s)")
        result = train_nn(dataset, config, progress=not args.no_progress)
        mse = result.model.metadata["mse"]
        print(f"trained {config.epochs} epochs in {result.train_wall_s:.1f} s: "
              f"MSE train {mse['train_mse_std']:.5f} / test {mse['test_mse_std']:.5f} (standardised), "
              f"train {mse['train_mse']:.3g} / test {mse['test_mse']:.3g} (rad/s per unit sigma)^2")
        result.model.save(out)
        print(f"model: {out} (total wall time {time.perf_counter() - start_all:.1f} s)")
        if args.rerun:
            recorder = Recorder(args.rerun)
            try:
                send_training_history(recorder, result.history)
            finally:
                recorder.close()
            print(f"rerun recording: {args.rerun}")
    except KeyboardInterrupt:
        kept = f"; kept {', '.join(written)}" if written else "; nothing was written"
        print(f"\nhapticsim: interrupted{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


# ----- tune glisp ----------------------------------------------------------------------------
def add_tune_arguments(parser: argparse.ArgumentParser) -> None:
    """`hapticsim tune glisp ...` (the TARGET subcommands of `tune`)."""
    targets = parser.add_subparsers(dest="target", metavar="TARGET", parser_class=type(parser))
    help_text = "tune the fuzzy controller's M (Eq. 16) from pairwise preferences (GLISp, Sec. III-B)"
    glisp = targets.add_parser("glisp", help=help_text, description=help_text)
    glisp.add_argument("--queries", type=int, default=None, help="preferences to collect (default: 20)")
    glisp.add_argument("--object", default=None, help="cube | cylinder | sphere (default: sphere)")
    glisp.add_argument("--user", default=None, help="simulated user preset (default: typical)")
    glisp.add_argument("--seed", type=int, default=None, help="base seed (default: 0)")
    glisp.add_argument("--duration", type=float, default=None, help="round duration in s (default: 30)")
    glisp.add_argument("--session", default="glisp_session.json", metavar="FILE.json",
                       help="session file, rewritten after every answer (default: glisp_session.json)")
    glisp.add_argument("--resume", action="store_true", help="continue the session in --session")
    glisp.add_argument("--interactive", action="store_true",
                       help="answer each query yourself at the terminal (b/e/w) after seeing both rounds")
    glisp.add_argument("--out", default="glisp_params.json", metavar="PARAMS.json",
                       help="where the best FuzzyParams go (default: glisp_params.json)")
    _add_rerun_option(glisp, "each query's costs, the best cost so far and the answer (entities tune/glisp/*)")


_OPTION_FIELDS = {"object": "object_name", "user": "user", "seed": "seed", "duration": "duration_s"}


def tune_config_from_args(args: argparse.Namespace, stored: TuneGlispConfig | None) -> TuneGlispConfig:
    """The session's config: from the options (new session), or the stored one (resume),
    where an option that differs from the stored value is an error and --queries may grow it."""
    if stored is None:
        values = {"queries": 20 if args.queries is None else args.queries}
        for option, name in _OPTION_FIELDS.items():
            if getattr(args, option) is not None:
                values[name] = getattr(args, option)
        return TuneGlispConfig(**values)
    for option, name in _OPTION_FIELDS.items():
        given = getattr(args, option)
        if given is not None and given != getattr(stored, name):
            raise ConfigError(f"--{option} {given} differs from the session's {getattr(stored, name)!r}; "
                              "drop it to resume, or start a new --session")
    if args.queries is None:
        return stored
    return TuneGlispConfig(**{**stored.to_dict(), "queries": args.queries})


def tune_command(args: argparse.Namespace, evaluate: Callable[[np.ndarray, int], float] | None = None) -> int:
    """Run `hapticsim tune glisp`; `evaluate(x, seed)` replaces the AR10 rounds (tests).

    At the end the best FuzzyParams go to ``--out``, which
    ``hapticsim bench ar10 --controllers fuzzy:PATH`` loads.
    """
    if args.target != "glisp":
        raise ConfigError("tune needs a TARGET; valid: glisp")
    session_path, out_path = Path(args.session), Path(args.out)
    if args.queries is not None and args.queries < 1:
        raise ConfigError(f"--queries must be >= 1, got {args.queries}")
    if args.resume:
        session = load_session(session_path)
        session = GlispSession(tune_config_from_args(args, session.config), session.optimizer,
                               session.params_type, session.history, session.source_state)
        if session.config.queries < session.optimizer.n_queries:
            raise ConfigError(f"--queries {session.config.queries} is fewer than the {session.optimizer.n_queries} "
                              f"answers already in {session_path}; give at least {session.optimizer.n_queries}")
        print(f"resuming {session_path}: {session.optimizer.n_queries} of {session.config.queries} "
              "queries answered")
    else:
        if session_path.exists():
            raise ConfigError(f"session file {str(session_path)!r} exists: pass --resume to continue it "
                              "or choose another --session")
        session = start_session(tune_config_from_args(args, None))
    config = session.config
    source = make_source(config, args.interactive, evaluate)
    print(f"GLISp tuning of the fuzzy M (11 parameters, Eq. 16): {config.queries} queries, object "
          f"{config.object_name}, user {config.user}, {config.duration_s:g} s rounds, seed {config.seed}; "
          f"session {session_path}")
    print("cost of a round = thumb-force RMSE [N], + 1 N if the object dropped")
    recorder = Recorder(args.rerun)
    try:
        run_glisp_session(session, source, session_path, report=lambda line: print(line, flush=True),
                          recorder=recorder)
    except (KeyboardInterrupt, EOFError):
        print(f"\nhapticsim: interrupted; {session.optimizer.n_queries} answers kept in {session_path} "
              "(continue with --resume)", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        recorder.close()
    params = session.best_params()
    atomic_write_json(out_path, params.to_dict())
    print(f"best: sample {session.optimizer.best_index}, RMSE {format_cost(session.best_cost)} in its latest round")
    print(f"params: {out_path} (hapticsim bench ar10 --controllers fuzzy:{out_path})")
    print(f"session: {session_path}")
    if args.rerun:
        print(f"rerun recording: {args.rerun}")
    return 0
