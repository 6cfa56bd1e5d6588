"""What a trial's result depends on, as one hash per trial: the resume key's second half.

A trial's key (`Trial.key`) names its cell of the grid; its fingerprint covers the rest:
the results schema and hapticsim version, every option of the command that is not a
run option (jobs, output files, progress) and not a grid factor already in the key,
and the content (SHA-256) of every file a controller spec, case value or option names.
Editing ``e.json`` behind ``fuzzy:e.json`` changes the fingerprints of those trials,
so ``--resume`` runs them again instead of reporting the old result.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path
from typing import Any, Callable, Sequence

from hapticsim._version import __version__
from hapticsim.bench.runner import RESULTS_SCHEMA, Trial

__all__ = ["RUN_OPTIONS", "trial_fingerprints"]

#: Options that change how a run goes, never what a trial computes.
RUN_OPTIONS = frozenset({"command", "system", "seeds", "jobs", "out", "resume", "rerun", "rerun_spawn",
                         "no_progress", "figure", "figures", "no_figures"})


def _file_digest(text: str, cache: dict[str, str]) -> str | None:
    """SHA-256 of the file `text` names (itself, or after a ``name:`` prefix), or None."""
    for candidate in (text, text.partition(":")[2]):
        if candidate and candidate not in cache:
            path = Path(candidate)
            try:
                cache[candidate] = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""
            except OSError:
                cache[candidate] = ""
        if candidate and cache[candidate]:
            return cache[candidate]
    return None


def _strings(value: Any):
    if isinstance(value, str):
        yield value
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from _strings(item)


def _grid_values(trials: Sequence[Trial]) -> set:
    """Every value the trials' keys show: controllers, case values and their items."""
    seen: set = set()
    for trial in trials:
        seen.add(trial.controller)
        for _, value in trial.case:
            seen.add(value)
            if isinstance(value, (list, tuple)):
                seen.update(value)
    return seen


def trial_fingerprints(args: argparse.Namespace, trials: Sequence[Trial]) -> Callable[[Trial], str]:
    """`fingerprint(trial)` for `run_trials`: a hex digest of all a trial's result depends on.

    A list-valued option whose every item is a controller or case value of some trial is a
    grid factor (the key holds it) and is left out, so growing a grid keeps the finished
    cells; any other option is in the fingerprint. Every file is read here, once.
    """
    shown = _grid_values(trials)
    protocol: dict[str, Any] = {}
    for name, value in sorted(vars(args).items()):
        if name in RUN_OPTIONS or callable(value):
            continue
        if isinstance(value, list) and value and all(_hashable(v) and v in shown for v in value):
            continue
        protocol[name] = value
    cache: dict[str, str] = {}
    files = {text: digest for text in _strings(list(protocol.values()))
             if (digest := _file_digest(text, cache)) is not None}
    base = json.dumps({"schema": RESULTS_SCHEMA, "version": __version__, "protocol": protocol,
                       "files": files}, sort_keys=True, default=repr)

    def compute(trial: Trial) -> str:
        named = [trial.controller, *(_strings([v for _, v in trial.case]))]
        digests = {text: digest for text in named if (digest := _file_digest(text, cache)) is not None}
        blob = base + json.dumps(digests, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    # Files are read now, once: the fingerprints are those of the files as the run starts.
    known = {trial.key: compute(trial) for trial in trials}
    return lambda trial: known.get(trial.key) or compute(trial)


def _hashable(value: Any) -> bool:
    try:
        hash(value)
    except TypeError:
        return False
    return True
