"""`hapticsim calibrate` and `hapticsim train` (the AR10 testbed's person and NN controller)."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path


def add_calibrate_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("what", choices=["myocontrol"], help="what to calibrate")
    parser.add_argument("--user", default="typical", help="simulated user preset (default: typical)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, metavar="FILE.json", help="save the calibration")


def calibrate_command(args: argparse.Namespace) -> int:
    """Phase 1 of Sec. V-A: two open/close cycles, NMF (Eq. 2), c_scale and c_offset (Eq. 4)."""
    import numpy as np

    from hapticsim.human import SimulatedPerson, user_preset

    person = SimulatedPerson(user_preset(args.user), np.random.default_rng(args.seed))
    calibration = person.calibrate()
    data = calibration.to_dict()
    print(json.dumps(data, indent=2, default=float))
    if args.out:
        Path(args.out).write_text(json.dumps(data, indent=2, default=float))
        print(f"calibration: {args.out}")
    return 0


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    from hapticsim.bench.options import positive_int
    from hapticsim.controllers.nn import NnTrainConfig

    defaults = NnTrainConfig()
    parser.add_argument("target", choices=["nn"], help="what to train: nn, the NN force controller (Sec. IV)")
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
    parser.add_argument("--objects", default=None, help="objects, comma-separated (default: cube,cylinder,sphere)")
    parser.add_argument("--users", default=None,
                        help="user presets, comma-separated (default: typical,elderly,novice)")
    parser.add_argument("--duration", type=float, default=None, help="round duration [s] (default: 30)")
    parser.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1,
                        help="parallel trials when generating (default: all cores)")
    parser.add_argument("--epochs", type=positive_int, default=defaults.epochs,
                        help=f"training epochs (Table I: {defaults.epochs})")
    parser.add_argument("--seed", type=int, default=defaults.seed,
                        help="seed of the train/test split, initial weights and batch order "
                             f"(default: {defaults.seed})")
    parser.add_argument("--out", default="nn_model.npz", metavar="FILE.npz",
                        help="model file to write (default: ./nn_model.npz; the packaged default is "
                             "regenerated with --out src/hapticsim/data/nn_default.npz)")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bars")


def _names(text: str | None) -> tuple[str, ...] | None:
    if text is None:
        return None
    names = tuple(t.strip() for t in text.split(",") if t.strip())
    if not names:
        raise ValueError(f"expected a comma-separated list of names, got {text!r}")
    return names


def data_path_for(model_path: Path) -> Path:
    """Where `hapticsim train nn` saves a generated data set without --data-out.

    Beside the model as ``<stem>_data.npz``, except when the model goes into the package's
    own data folder (regenerating the packaged default): everything there ships in the
    wheel, so the data set goes to the current directory instead.
    """
    from hapticsim.controllers.nn import default_model_path

    name = model_path.stem + "_data.npz"
    if model_path.parent.resolve() == default_model_path().parent.resolve():
        return Path(name)
    return model_path.with_name(name)


def train_command(args: argparse.Namespace) -> int:
    """`hapticsim train nn`: generate (or load) the data set of Sec. IV, train, save the model.

    Both files are written atomically: Ctrl-C leaves no half-written file, and an
    interruption during training keeps the finished data set (exit 130).
    """
    import sys
    import time

    from hapticsim.cli import EXIT_INTERRUPTED
    from hapticsim.controllers.nn import NnTrainConfig, train_nn
    from hapticsim.systems.ar10.nn_data import NnDataset, config_from_counts, generate_nn_dataset

    out = Path(args.out)
    for option, path in (("--out", out), ("--data-out", Path(args.data_out or out))):
        if not path.parent.is_dir():
            raise ValueError(f"{option} {str(path)!r}: folder {str(path.parent)!r} does not exist")
    config = NnTrainConfig(epochs=args.epochs, seed=args.seed)
    generation = {"--data-out": args.data_out, "--controller": args.controller, "--seeds": args.seeds,
                  "--first-seed": args.first_seed, "--objects": args.objects, "--users": args.users,
                  "--duration": args.duration}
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
                objects=_names(args.objects), users=_names(args.users),
                round_duration_s=30.0 if args.duration is None else args.duration)
            n_trials = len(data_config.trials())
            print(f"generating data: {n_trials} trials with {data_config.controller} "
                  f"({len(data_config.objects)} objects x {len(data_config.users)} users x "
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
    except KeyboardInterrupt:
        kept = f"; kept {', '.join(written)}" if written else "; nothing was written"
        print(f"\nhapticsim: interrupted{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
