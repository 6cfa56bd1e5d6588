"""`hapticsim tune glisp`: GLISp tuning of the fuzzy controller's M (Sec. III-B, Phase 2 of Sec. V-A).

Each query is one experiment of the paper's GUI: round 1 with the best parameters so
far, round 2 with GLISp's proposal, then the answer better / equal / worse (Eq. 17).
The session (optimizer state, answers, costs, the answerer's counters) is written to a
JSON file after every answer, atomically (a temporary file, then `os.replace`), so
Ctrl-C or a crash loses at most the round in progress and ``--resume`` continues with
exactly the query that was next. At the end the best FuzzyParams go to ``--out``, which
``hapticsim bench ar10 --controllers fuzzy:PATH`` loads.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim.errors import ConfigError

__all__ = [
    "TuneGlispConfig",
    "GlispSession",
    "atomic_write_json",
    "run_glisp_session",
    "add_tune_arguments",
    "tune_command",
]

SESSION_SCHEMA = 1
SESSION_KIND = "hapticsim.tune.glisp"
EXIT_INTERRUPTED = 130
_ANSWER_WORDS = {1: "better", 0: "equal", -1: "worse"}


@dataclass(frozen=True)
class TuneGlispConfig:
    """What one tuning session runs (stored in the session file).

    Attributes:
        queries: experiments (preferences) in the session, 20 in the paper's example.
        object_name: AR10 object of every round.
        user: simulated user preset (sets the judgment noise, and the rounds' person).
        seed: base seed of the optimizer, of the rounds and of the judgment noise.
        duration_s: length of each round [s] (30 s in the paper).
        targets_n: force reference staircase [N].
        finger_reference: how index/middle errors are referenced (see bench ar10).
    """

    queries: int = 20
    object_name: str = "sphere"
    user: str = "typical"
    seed: int = 0
    duration_s: float = 30.0
    targets_n: tuple[float, ...] = (0.8, 1.0, 1.2)
    finger_reference: str = "thumb"

    def __post_init__(self) -> None:
        from hapticsim.systems.ar10.task import FINGER_REFERENCE_MODES
        from hapticsim.human import USER_PRESETS
        from hapticsim.systems.ar10.plant import AR10_OBJECTS

        object.__setattr__(self, "targets_n", tuple(float(t) for t in self.targets_n))
        if not (isinstance(self.queries, int) and self.queries >= 1):
            raise ConfigError(f"--queries must be an integer >= 1, got {self.queries!r}")
        if self.object_name not in AR10_OBJECTS:
            raise ConfigError(f"unknown object {self.object_name!r}; valid: {', '.join(AR10_OBJECTS)}")
        if self.user not in USER_PRESETS:
            raise ConfigError(f"unknown user {self.user!r}; valid: {', '.join(USER_PRESETS)}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"--seed must be an integer >= 0, got {self.seed!r}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ConfigError(f"--duration must be > 0 s, got {self.duration_s}")
        if not self.targets_n or not all(math.isfinite(t) and t > 0 for t in self.targets_n):
            raise ConfigError(f"targets must be positive forces in N, got {list(self.targets_n)}")
        if self.finger_reference not in FINGER_REFERENCE_MODES:
            raise ConfigError(f"unknown finger reference {self.finger_reference!r}; "
                              f"valid: {', '.join(FINGER_REFERENCE_MODES)}")

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["targets_n"] = list(self.targets_n)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TuneGlispConfig:
        valid = {f.name for f in fields(cls)}
        unknown = set(data) - valid
        if unknown:
            raise ConfigError(f"unknown session config keys {sorted(unknown)}; valid: {sorted(valid)}")
        return cls(**data)

    def round_cost(self):
        from hapticsim.tuning.preferences import Ar10RoundCost

        return Ar10RoundCost(object_name=self.object_name, user=self.user, duration_s=self.duration_s,
                             targets_n=self.targets_n, finger_reference=self.finger_reference)


def atomic_write_json(path: str | Path, data: Any) -> None:
    """Write JSON so that `path` always holds either the old or the new complete file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "w") as stream:
            json.dump(data, stream, indent=1)
            stream.write("\n")
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


class GlispSession:
    """A tuning session: config, GLISp optimizer, the answerer's counters and the log."""

    def __init__(self, config: TuneGlispConfig, optimizer, history: list[dict[str, Any]] | None = None,
                 source_state: dict[str, Any] | None = None) -> None:
        self.config = config
        self.optimizer = optimizer
        self.history = history or []
        self.source_state = source_state or {}

    @classmethod
    def start(cls, config: TuneGlispConfig, settings=None) -> GlispSession:
        """A new session; the first incumbent is the default FuzzyParams (the paper's
        "current fuzzy parameters" of the first round)."""
        from hapticsim.controllers.fuzzy import FuzzyParams
        from hapticsim.tuning.glisp import GlispOptimizer, GlispSettings

        settings = settings or GlispSettings(max_queries=config.queries)
        rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0]))
        optimizer = GlispOptimizer(FuzzyParams.bounds(), settings, rng, x0=FuzzyParams().to_vector(),
                                   repair=FuzzyParams.repair, feasible=FuzzyParams.is_valid)
        return cls(config, optimizer)

    @classmethod
    def load(cls, path: str | Path) -> GlispSession:
        from hapticsim.controllers.fuzzy import FuzzyParams
        from hapticsim.tuning.glisp import GlispOptimizer

        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"session file {str(path)!r} does not exist (drop --resume to start one)")
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise ConfigError(f"session file {str(path)!r} is not valid JSON: {exc}") from None
        if not isinstance(data, dict) or data.get("kind") != SESSION_KIND:
            raise ConfigError(f"{str(path)!r} is not a GLISp tuning session (kind {SESSION_KIND!r})")
        if data.get("schema") != SESSION_SCHEMA:
            raise ConfigError(f"session schema {data.get('schema')!r} is not supported (this is {SESSION_SCHEMA})")
        try:
            config = TuneGlispConfig.from_dict(data["config"])
            optimizer = GlispOptimizer.from_dict(data["optimizer"], repair=FuzzyParams.repair,
                                                 feasible=FuzzyParams.is_valid)
        except KeyError as exc:
            raise ConfigError(f"session file {str(path)!r} lacks {exc}") from None
        except ValueError as exc:
            raise ConfigError(f"session file {str(path)!r}: {exc}") from None
        return cls(config, optimizer, list(data.get("history", [])), dict(data.get("source", {})))

    def to_dict(self) -> dict[str, Any]:
        from hapticsim.controllers.fuzzy import FuzzyParams

        return {
            "schema": SESSION_SCHEMA,
            "kind": SESSION_KIND,
            "config": self.config.to_dict(),
            "optimizer": self.optimizer.to_dict(),
            "source": self.source_state,
            "history": self.history,
            "best": {"index": self.optimizer.best_index, "cost": self.best_cost,
                     "params": FuzzyParams.from_vector(self.optimizer.best).to_dict()},
        }

    def save(self, path: str | Path) -> None:
        atomic_write_json(path, self.to_dict())

    @property
    def best_cost(self) -> float | None:
        """The incumbent's cost in the latest round it ran (None if never measured)."""
        best = self.optimizer.best_index
        for entry in reversed(self.history):
            if entry.get("cost_best") is not None and entry["best_index_before"] == best:
                return entry["cost_best"]
            if entry.get("cost_new") is not None and entry["new_index"] == best:
                return entry["cost_new"]
        return None

    def best_params(self):
        from hapticsim.controllers.fuzzy import FuzzyParams

        return FuzzyParams.from_vector(self.optimizer.best)


def _format_cost(cost: float | None) -> str:
    return "-" if cost is None else f"{cost:.4f} N"


def run_glisp_session(session: GlispSession, source, session_path: str | Path | None,
                      report: Callable[[str], None] = print) -> GlispSession:
    """Ask until `session.config.queries` preferences are in; save after every answer.

    `source.compare(x_best, x_new)` answers each query (Eq. 17); if it has
    `last_costs`, the two rounds' costs go to the log and to the progress line.
    """
    opt = session.optimizer
    if hasattr(source, "load_state") and session.source_state:
        source.load_state(session.source_state)
    if session_path is not None:
        session.save(session_path)
    total = session.config.queries
    while opt.n_queries < total:
        k = opt.n_queries + 1
        x_best = opt.best
        best_before = opt.best_index
        phase = "initial design" if opt.in_initial_design else "GLISp"
        x_new = opt.ask()
        answer = int(source.compare(x_best, x_new))
        costs = getattr(source, "last_costs", None)
        opt.tell(x_new, answer)
        session.history.append({
            "query": k,
            "best_index_before": best_before,
            "new_index": len(opt.samples) - 1,
            "preference": answer,
            "cost_best": None if costs is None else float(costs[0]),
            "cost_new": None if costs is None else float(costs[1]),
            "x_best": x_best.tolist(),
            "x_new": x_new.tolist(),
        })
        if hasattr(source, "state_dict"):
            session.source_state = source.state_dict()
        if session_path is not None:
            session.save(session_path)
        rounds = ""
        if costs is not None:
            rounds = f"round 1 (best) {_format_cost(costs[0])}, round 2 {_format_cost(costs[1])}; "
        report(f"query {k}/{total} [{phase}]: {rounds}round 2 was {_ANSWER_WORDS[answer]}; "
               f"best RMSE so far {_format_cost(session.best_cost)} (sample {opt.best_index})")
    return session


# ----- command line --------------------------------------------------------------------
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


_OPTION_FIELDS = {"object": "object_name", "user": "user", "seed": "seed", "duration": "duration_s"}


def _config_from_args(args: argparse.Namespace, stored: TuneGlispConfig | None) -> TuneGlispConfig:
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


class _RoundPresenter:
    """Runs both rounds of an interactive query in the simulator and summarises them
    (with `evaluate`, a stand-in cost replaces the AR10 rounds)."""

    def __init__(self, config: TuneGlispConfig, evaluate: Callable[[np.ndarray, int], float] | None = None) -> None:
        from hapticsim.tuning.preferences import SimulatedUserPreference

        self.cost = config.round_cost()
        self.evaluate = evaluate
        self.seeds = SimulatedUserPreference(evaluate=self.cost, seed=config.seed, user=config.user)
        self.comparisons = 0
        self.last_costs: tuple[float, float] | None = None

    def _round(self, x: np.ndarray, seed: int) -> tuple[float, str]:
        if self.evaluate is not None:
            cost = float(self.evaluate(x, seed))
            return cost, f"cost {cost:.4f}"
        metrics = self.cost.run(x, seed)
        text = (f"RMSE {metrics['rmse_n']:.4f} N, overshoot {metrics['overshoot_n']:.3f} N, "
                f"time in band {metrics['time_in_band']:.0%}" + (", DROPPED" if metrics.get("dropped") else ""))
        return self.cost.cost(metrics), text

    def __call__(self, x_a: np.ndarray, x_b: np.ndarray) -> str:
        seed = self.seeds.trial_seed(self.comparisons)
        lines, costs = [], []
        for label, x in (("round 1 (best so far)", x_a), ("round 2 (new)", x_b)):
            cost, text = self._round(x, seed)
            costs.append(cost)
            lines.append(f"  {label}: {text}")
        self.comparisons += 1
        self.last_costs = (costs[0], costs[1])
        return "\n".join(lines)


class _InteractiveWithCosts:
    """InteractivePreference whose rounds are simulated; exposes their costs."""

    def __init__(self, config: TuneGlispConfig, evaluate=None, input_fn=None, output_fn=None) -> None:
        from hapticsim.tuning.preferences import InteractivePreference

        self.presenter = _RoundPresenter(config, evaluate)
        self.inner = InteractivePreference(input_fn, output_fn, present=self.presenter)

    @property
    def last_costs(self):
        return self.presenter.last_costs

    def compare(self, x_a: np.ndarray, x_b: np.ndarray) -> int:
        return self.inner.compare(x_a, x_b)

    def state_dict(self) -> dict[str, Any]:
        return {"comparisons": self.presenter.comparisons}

    def load_state(self, state: dict[str, Any]) -> None:
        self.presenter.comparisons = int(state.get("comparisons", 0))


def make_source(config: TuneGlispConfig, interactive: bool, evaluate=None):
    """The answerer of a session: the simulated user, or the person at the terminal."""
    from hapticsim.tuning.preferences import SimulatedUserPreference

    if interactive:
        return _InteractiveWithCosts(config, evaluate)
    return SimulatedUserPreference(evaluate=evaluate or config.round_cost(), seed=config.seed, user=config.user)


def tune_command(args: argparse.Namespace, evaluate: Callable[[np.ndarray, int], float] | None = None) -> int:
    """Run `hapticsim tune glisp`; `evaluate(x, seed)` replaces the AR10 rounds (tests)."""
    if args.target != "glisp":
        raise ConfigError("tune needs a TARGET; valid: glisp")
    session_path, out_path = Path(args.session), Path(args.out)
    if args.queries is not None and args.queries < 1:
        raise ConfigError(f"--queries must be >= 1, got {args.queries}")
    if args.resume:
        session = GlispSession.load(session_path)
        session = GlispSession(_config_from_args(args, session.config), session.optimizer, session.history,
                               session.source_state)
        print(f"resuming {session_path}: {session.optimizer.n_queries} of {session.config.queries} "
              "queries answered")
    else:
        if session_path.exists():
            raise ConfigError(f"session file {str(session_path)!r} exists: pass --resume to continue it "
                              "or choose another --session")
        session = GlispSession.start(_config_from_args(args, None))
    config = session.config
    source = make_source(config, args.interactive, evaluate)
    print(f"GLISp tuning of the fuzzy M (11 parameters, Eq. 16): {config.queries} queries, object "
          f"{config.object_name}, user {config.user}, {config.duration_s:g} s rounds, seed {config.seed}; "
          f"session {session_path}")
    print("cost of a round = thumb-force RMSE [N], + 1 N if the object dropped")
    try:
        run_glisp_session(session, source, session_path, report=lambda line: print(line, flush=True))
    except (KeyboardInterrupt, EOFError):
        print(f"\nhapticsim: interrupted; {session.optimizer.n_queries} answers kept in {session_path} "
              "(continue with --resume)", file=sys.stderr)
        return EXIT_INTERRUPTED
    params = session.best_params()
    atomic_write_json(out_path, params.to_dict())
    print(f"best: sample {session.optimizer.best_index}, RMSE {_format_cost(session.best_cost)} in its latest round")
    print(f"params: {out_path} (hapticsim bench ar10 --controllers fuzzy:{out_path})")
    print(f"session: {session_path}")
    return 0
