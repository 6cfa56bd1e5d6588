"""The `hapticsim` command line: bench | tune | train | run | calibrate.

User mistakes (unknown options, bad values, missing or unwritable files) print one line
starting with ``hapticsim: error:`` and exit with status 2, before any trial runs; set
HAPTICSIM_DEBUG=1 for a traceback. A stop signal ends the command after finished work
has been written, with one message and exit status 128 + the signal: 130 for SIGINT
(Ctrl-C, once or repeatedly), 143 for SIGTERM, 129 for SIGHUP (a closed terminal).
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, Sequence

from hapticsim._version import __version__
from hapticsim.bench.options import check_output_file, check_output_folder, figure_path, positive_int
from hapticsim.bench.fingerprint import trial_fingerprints
from hapticsim.bench.runner import run_trials
from hapticsim.commands import (add_calibrate_arguments, add_train_arguments, add_tune_arguments,
                                calibrate_command, train_command, tune_command)
from hapticsim.errors import EXIT_INTERRUPTED, EXIT_USAGE, ConfigError
from hapticsim.recording import Recorder
from hapticsim.registry import SYSTEMS, load_run, load_system, systems_with
from hapticsim.stopping import Interrupted, stop_signals


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, not usage plus a message."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    """Options every grid-running command shares: seeds, jobs, results file, Rerun."""
    parser.add_argument("--seeds", type=positive_int, default=None,
                        help="number of seeds per cell (seeds 0..N-1)")
    parser.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1,
                        help="parallel worker processes (default: all cores)")
    parser.add_argument("--out", default=None, metavar="FILE.jsonl",
                        help="results file, one JSON line per trial, appended as trials finish")
    parser.add_argument("--resume", action="store_true",
                        help="skip trials already in --out and append the rest")
    parser.add_argument("--rerun", default=None, metavar="FILE.rrd",
                        help="save a Rerun recording of every trial (no viewer needed)")
    parser.add_argument("--rerun-spawn", action="store_true",
                        help="open the Rerun viewer and stream to it (where one exists)")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hapticsim", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"hapticsim {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    bench = commands.add_parser("bench", help="compare controllers by the papers' metrics")
    systems = bench.add_subparsers(dest="system", metavar="SYSTEM", parser_class=_Parser)
    for name in sorted(SYSTEMS):
        system = load_system(name)
        sub = systems.add_parser(name, help=system.help, description=system.help)
        _add_run_options(sub)
        system.add_arguments(sub)  # after the shared options, so its set_defaults win

    run = commands.add_parser("run", help="run one simulated trial of a system and show it")
    run_systems = run.add_subparsers(dest="system", metavar="SYSTEM", parser_class=_Parser)
    for name in systems_with("run"):
        runner = load_run(name)
        sub = run_systems.add_parser(name, help=runner.help, description=runner.help)
        sub.add_argument("--rerun", default=None, metavar="FILE.rrd", help="save a Rerun recording")
        sub.add_argument("--rerun-spawn", action="store_true", help="stream to a Rerun viewer")
        runner.add_arguments(sub)

    add_calibrate_arguments(commands.add_parser("calibrate", help="calibrate a user's myocontrol (NMF)"))
    train_help = "train a learned controller (nn: the NN force controller of Sec. IV)"
    add_train_arguments(commands.add_parser("train", help=train_help, description=train_help))
    add_tune_arguments(commands.add_parser("tune", help="tune a controller from preferences (GLISp)"))
    return parser


def check_outputs(args: argparse.Namespace) -> None:
    """Every output path of a grid command checked before any work; --figure gets its suffix."""
    if getattr(args, "resume", False) and not getattr(args, "out", None):
        raise ConfigError("--resume needs --out (the results file to continue)")
    if getattr(args, "out", None):
        check_output_file("--out", args.out)
    if getattr(args, "rerun", None):
        check_output_file("--rerun", args.rerun)
    if getattr(args, "figure", None):
        args.figure = str(figure_path("--figure", args.figure))
    if getattr(args, "figures", None):
        check_output_folder("--figures", args.figures)


def _run_bench(args: argparse.Namespace) -> int:
    check_outputs(args)
    system = load_system(args.system)
    trials, trial_fn = system.build(args)
    recorder = Recorder(args.rerun, spawn=args.rerun_spawn)
    try:
        records = run_trials(trials, trial_fn, out=args.out, jobs=args.jobs, resume=args.resume,
                             recorder=recorder, progress=not args.no_progress,
                             fingerprint=trial_fingerprints(args, trials))
    finally:
        recorder.close()
    print(system.summarize(records, args))
    for figure in getattr(system, "figures", lambda _: [])(args):
        print(f"figure: {figure}")
    if args.out:
        print(f"results: {args.out}")
    if args.rerun:
        print(f"rerun recording: {args.rerun}")
    errors = [r for r in records if r.get("status") != "ok"]
    if errors:
        print(f"hapticsim: {len(errors)} trial(s) failed; first: {errors[0]['error'].splitlines()[0]}",
              file=sys.stderr)
        return 1
    return 0


def _dispatch(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    if args.command == "bench":
        if args.system is None:
            parser.error("bench needs a SYSTEM")
        return _run_bench(args)
    if args.command == "run":
        if args.system is None:
            parser.error("run needs a SYSTEM")
        if args.rerun:
            check_output_file("--rerun", args.rerun)
        return load_run(args.system).run(args)
    if args.command == "calibrate":
        if args.out:
            check_output_file("--out", args.out)
        return calibrate_command(args)
    if args.command == "tune":
        for option, path in (("--out", getattr(args, "out", None)), ("--rerun", getattr(args, "rerun", None)),
                             ("--session", getattr(args, "session", None))):
            if path:
                check_output_file(option, path)
        return tune_command(args)
    if args.command == "train":
        for option, path in (("--out", getattr(args, "out", None)), ("--data-out", getattr(args, "data_out", None)),
                             ("--rerun", getattr(args, "rerun", None))):
            if path:
                check_output_file(option, path)
        return train_command(args)
    parser.error(f"unknown command {args.command!r}")
    return EXIT_USAGE


def _say(line: str) -> None:
    try:
        print(line, file=sys.stderr, flush=True)
    except OSError:  # the terminal is gone (SIGHUP): the exit status still tells
        pass


def guarded(command: Callable[[], int], where: str | None = None) -> int:
    """Run `command` at the CLI's boundary: stop signals, user errors and OS errors handled.

    A stop signal ends it with one message and 128 + the signal's number (`where` names
    the results file that keeps the finished trials). ConfigError, ValueError and OSError
    (a path that cannot be read or written, named in the message) give one
    ``hapticsim: error:`` line and `EXIT_USAGE`.
    """
    with stop_signals() as stop:
        try:
            code = command()
        except Interrupted as exc:
            kept = f"; finished trials are kept in {where}" if where else "; finished work is kept"
            _say(f"\nhapticsim: interrupted by {exc.signal_name}{kept}")
            return exc.exit_code
        except KeyboardInterrupt:
            _say("\nhapticsim: interrupted; finished work is kept")
            return EXIT_INTERRUPTED
        except (ValueError, OSError) as exc:
            if os.environ.get("HAPTICSIM_DEBUG"):
                raise
            _say(f"hapticsim: error: {_describe(exc)}")
            return EXIT_USAGE
        if code == EXIT_INTERRUPTED and stop.signum is not None:
            return 128 + stop.signum  # a command that reported the stop itself (train, tune)
        return code


def _describe(exc: BaseException) -> str:
    """The error's message; for an OSError of the system, the path it is about and why."""
    if isinstance(exc, OSError) and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or exc}"
    return str(exc)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    return guarded(lambda: _dispatch(parser, args), where=getattr(args, "out", None)
                   if args.command == "bench" else None)


if __name__ == "__main__":
    sys.exit(main())
