"""Resumable GLISp tuning sessions (Sec. III-B and Phase 2 of Sec. V-A of the AR10 paper).

Each query is one experiment of the paper's GUI: round 1 with the best parameters so
far, round 2 with GLISp's proposal, then the answer better / equal / worse (Eq. 17).
The session (optimizer state, answers, costs, the answerer's counters) is written to a
JSON file after every answer, atomically (a temporary file, then `os.replace`), so
Ctrl-C or a crash loses at most the round in progress and a resumed session continues
with exactly the query that was next.

Nothing here knows a system: a session tunes any `TunableParams` class (e.g.
`FuzzyParams`) under any `SessionConfig`; `hapticsim.systems.ar10.tuning` holds the
AR10's config, round cost and `hapticsim tune glisp`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.recording import Recorder, SignalBuffer
from hapticsim.tuning.glisp import GlispOptimizer, GlispSettings
from hapticsim.validation import (LoadError, Where, expect_int, expect_mapping, expect_numbers, read_json,
                                  typed_fields)

__all__ = [
    "SessionConfig",
    "TunableParams",
    "GlispSession",
    "atomic_write_json",
    "run_glisp_session",
    "format_cost",
]

SESSION_SCHEMA = 1
SESSION_KIND = "hapticsim.tune.glisp"
ANSWER_WORDS = {1: "better", 0: "equal", -1: "worse"}


class SessionConfig(Protocol):
    """What a session stores about itself: the number of queries, a base seed, and a dict form."""

    queries: int
    seed: int

    def to_dict(self) -> dict[str, Any]: ...

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SessionConfig: ...


class TunableParams(Protocol):
    """A parameter dataclass GLISp can search (`hapticsim.controllers.fuzzy.FuzzyParams` is
    one): defaults from ``cls()``, the box, a vector form, and a repair to the nearest
    valid vector with its validity check, all callable on the class."""

    @staticmethod
    def bounds() -> tuple[np.ndarray, np.ndarray]: ...

    @classmethod
    def from_vector(cls, x: np.ndarray) -> TunableParams: ...

    @classmethod
    def repair(cls, x: np.ndarray) -> np.ndarray: ...

    @classmethod
    def is_valid(cls, x: np.ndarray) -> bool: ...

    def to_vector(self) -> np.ndarray: ...

    def to_dict(self) -> dict[str, Any]: ...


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
    """A tuning session: config, GLISp optimizer over `params_type`, the answerer's counters
    and the log (one entry per answered query)."""

    def __init__(self, config: SessionConfig, optimizer: GlispOptimizer, params_type: type[TunableParams],
                 history: list[dict[str, Any]] | None = None,
                 source_state: dict[str, Any] | None = None) -> None:
        self.config = config
        self.optimizer = optimizer
        self.params_type = params_type
        self.history = history or []
        self.source_state = source_state or {}

    @classmethod
    def start(cls, config: SessionConfig, params_type: type[TunableParams],
              settings: GlispSettings | None = None) -> GlispSession:
        """A new session; the first incumbent is ``params_type()``, the defaults (the AR10
        paper's "current fuzzy parameters" of the first round)."""
        settings = settings or GlispSettings(max_queries=config.queries)
        rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0]))
        optimizer = GlispOptimizer(params_type.bounds(), settings, rng, x0=params_type().to_vector(),
                                   repair=params_type.repair, feasible=params_type.is_valid)
        return cls(config, optimizer, params_type)

    @classmethod
    def load(cls, path: str | Path, config_type: type[SessionConfig],
             params_type: type[TunableParams]) -> GlispSession:
        """Read a session file written by `save`; ConfigError names the file and the fault."""
        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"session file {str(path)!r} does not exist (drop --resume to start one)")
        where = Where(f"session file {str(path)!r}")
        data = read_json(path)
        if not isinstance(data, dict) or data.get("kind") != SESSION_KIND:
            raise LoadError(f"{str(path)!r} is not a GLISp tuning session (kind {SESSION_KIND!r})")
        if data.get("schema") != SESSION_SCHEMA:
            raise LoadError(f"session file {str(path)!r}: schema {data.get('schema')!r} is not supported "
                            f"(this is {SESSION_SCHEMA})")
        for name in ("config", "optimizer"):
            if name not in data:
                raise where.error(name, "a JSON object", "nothing (the field is missing)")
        history = data.get("history", [])
        if not isinstance(history, list) or not all(isinstance(entry, dict) for entry in history):
            raise where.error("history", "a list of JSON objects", history)
        source = data.get("source", {})
        expect_mapping(where, source, "source")
        _check_optimizer_state(where, data["optimizer"], len(params_type.bounds()[0]))
        try:
            raw_config = (typed_fields(where, config_type, data["config"], "config.")
                          if dataclasses.is_dataclass(config_type) else expect_mapping(where, data["config"], "config"))
            config = config_type.from_dict(dict(raw_config))
            optimizer = GlispOptimizer.from_dict(data["optimizer"], repair=params_type.repair,
                                                 feasible=params_type.is_valid)
        except KeyError as exc:
            raise LoadError(f"session file {str(path)!r} lacks {exc}") from None
        except (TypeError, ValueError, OverflowError) as exc:
            raise LoadError(f"session file {str(path)!r}: {exc}") from None
        return cls(config, optimizer, params_type, list(history), dict(source))

    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": SESSION_SCHEMA,
            "kind": SESSION_KIND,
            "config": self.config.to_dict(),
            "optimizer": self.optimizer.to_dict(),
            "source": self.source_state,
            "history": self.history,
            "best": {"index": self.optimizer.best_index, "cost": self.best_cost,
                     "params": self.best_params().to_dict()},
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

    def best_params(self) -> TunableParams:
        return self.params_type.from_vector(self.optimizer.best)


def _check_optimizer_state(where: Where, state: Any, dim: int) -> None:
    """The shapes and types of a saved `GlispOptimizer` (its own checks then test consistency)."""
    state = expect_mapping(where, state, "optimizer")
    for name in ("settings", "lower", "upper", "samples", "design_scaled", "preferences", "best_index", "rng"):
        if name not in state:
            raise where.error(f"optimizer.{name}", "a value", "nothing (the field is missing)")
    typed_fields(where, GlispSettings, state["settings"], "optimizer.settings.")
    expect_numbers(where, state["lower"], "optimizer.lower", dim)
    expect_numbers(where, state["upper"], "optimizer.upper", dim)
    for name in ("samples", "design_scaled"):
        rows = state[name]
        if not isinstance(rows, list) or not rows:
            raise where.error(f"optimizer.{name}", f"a non-empty list of lists of {dim} finite numbers", rows)
        for k, row in enumerate(rows):
            expect_numbers(where, row, f"optimizer.{name}[{k}]", dim)
    prefs = state["preferences"]
    if not isinstance(prefs, list) or not all(
            isinstance(p, list) and len(p) == 3 and all(isinstance(v, int) and not isinstance(v, bool) for v in p)
            for p in prefs):
        raise where.error("optimizer.preferences", "a list of [sample, rival, label] integer triples", prefs)
    expect_int(where, state["best_index"], "optimizer.best_index", 0, 10**6)
    rng = expect_mapping(where, state["rng"], "optimizer.rng")
    if not isinstance(rng.get("bit_generator"), str) or not isinstance(rng.get("state"), dict):
        raise where.error("optimizer.rng", "a numpy bit generator state", rng)


def format_cost(cost: float | None) -> str:
    """A round's cost for the progress lines ("-" when the answerer reported none)."""
    return "-" if cost is None else f"{cost:.4f} N"


#: Column labels of the Rerun log of a session (`run_glisp_session(recorder=...)`).
RERUN_SIGNALS = ("query", "cost_candidate", "cost_incumbent", "best_cost_so_far", "preference")


def run_glisp_session(session: GlispSession, source, session_path: str | Path | None,
                      report: Callable[[str], None] = print, recorder: Recorder | None = None,
                      prefix: str = "tune/glisp") -> GlispSession:
    """Ask until `session.config.queries` preferences are in; save after every answer.

    `source.compare(x_best, x_new)` answers each query (Eq. 17); if it has
    `last_costs`, the two rounds' costs go to the log and to the progress line. With an
    enabled `recorder`, each query of this run is logged to Rerun under ``prefix/<signal>``
    (`RERUN_SIGNALS`; time = wall seconds since this run started, NaN where the answerer
    gave no cost); the log is sent when the loop ends, also on Ctrl-C or an error.
    """
    opt = session.optimizer
    if hasattr(source, "load_state") and session.source_state:
        source.load_state(session.source_state)
    if session_path is not None:
        session.save(session_path)
    total = session.config.queries
    log = SignalBuffer()
    start_s = time.perf_counter()
    try:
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
            best_cost = session.best_cost
            log.add(time.perf_counter() - start_s, query=k,
                    cost_candidate=math.nan if costs is None else costs[1],
                    cost_incumbent=math.nan if costs is None else costs[0],
                    best_cost_so_far=math.nan if best_cost is None else best_cost, preference=answer)
            rounds = ""
            if costs is not None:
                rounds = f"round 1 (best) {format_cost(costs[0])}, round 2 {format_cost(costs[1])}; "
            report(f"query {k}/{total} [{phase}]: {rounds}round 2 was {ANSWER_WORDS[answer]}; "
                   f"best RMSE so far {format_cost(best_cost)} (sample {opt.best_index})")
    finally:
        if recorder is not None:
            recorder.send_buffer(prefix, log)
    return session
