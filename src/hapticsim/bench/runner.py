"""The grid runner every benchmark uses: trials in parallel, results kept as they finish.

A benchmark is a list of `Trial`s (controller x case x seed) and a picklable function
that runs one and returns a `TrialResult`. `run_trials` runs them in a process pool,
appends one JSON line per finished trial to the results file (flushed and fsynced, so
Ctrl-C or a crash loses no finished trial), skips trials already in the file when
resuming, and shows a progress bar. Signals a trial returns go to the Rerun recorder
in the parent process, so there is one recording for the whole run. A caller that needs
more than metrics from each trial (e.g. the rows of a training data set) passes
`on_result`, which receives each finished trial's `TrialResult` in the parent process.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from tqdm import tqdm

from hapticsim._version import __version__
from hapticsim.recording import Recorder

#: Version of the JSON Lines schema documented in the README ("Results file").
RESULTS_SCHEMA = 1


@dataclass(frozen=True)
class Trial:
    """One cell of a benchmark grid. `case` holds the protocol's own factors."""

    system: str
    controller: str
    case: tuple[tuple[str, Any], ...]
    seed: int

    @property
    def key(self) -> str:
        """Stable identifier used for resume and for Rerun entity paths."""
        case = ",".join(f"{k}={v}" for k, v in self.case)
        return f"{self.system}|{self.controller}|{case}|seed={self.seed}"

    @property
    def case_dict(self) -> dict[str, Any]:
        return dict(self.case)


@dataclass
class TrialResult:
    """What one trial returns: scalar metrics, optionally signals for Rerun, and optionally
    `data` for the caller's `on_result` (any picklable value; not written to the results file)."""

    metrics: dict[str, float]
    signals: dict[str, np.ndarray] | None = None
    time_s: np.ndarray | None = None
    labels: dict[str, Sequence[str]] = field(default_factory=dict)
    data: Any = None


def make_trials(system: str, controllers: Iterable[str], cases: Iterable[dict[str, Any]],
                seeds: Iterable[int]) -> list[Trial]:
    """The full grid, controller-major, in a deterministic order."""
    cases = [tuple(sorted(c.items())) for c in cases]
    return [Trial(system, ctrl, case, seed) for ctrl in controllers for case in cases for seed in seeds]


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """All complete records of a results file; a torn last line (a crash mid-write) is skipped."""
    path = Path(path)
    if not path.exists():
        return []
    records = []
    with path.open() as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return records


def _run_one(trial_fn: Callable[[Trial, bool], TrialResult], trial: Trial, want_signals: bool):
    start = time.perf_counter()
    try:
        result = trial_fn(trial, want_signals)
        return trial, result, None, time.perf_counter() - start
    except Exception as exc:  # recorded, not raised: one bad trial must not end the run
        message = f"{type(exc).__name__}: {exc}"
        return trial, None, message + "\n" + traceback.format_exc(limit=3), time.perf_counter() - start


def _record(trial: Trial, result: TrialResult | None, error: str | None, wall_s: float) -> dict:
    record = {
        "schema": RESULTS_SCHEMA,
        "key": trial.key,
        "system": trial.system,
        "controller": trial.controller,
        "case": trial.case_dict,
        "seed": trial.seed,
        "status": "ok" if error is None else "error",
        "metrics": {k: float(v) for k, v in (result.metrics if result else {}).items()},
        "wall_s": round(wall_s, 4),
        "finished_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "hapticsim_version": __version__,
    }
    if error is not None:
        record["error"] = error
    return record


class _ResultsFile:
    def __init__(self, path: Path | None) -> None:
        self.path = path
        self._fh = None
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            torn = path.exists() and path.stat().st_size > 0 and not path.read_bytes().endswith(b"\n")
            self._fh = path.open("a")
            if torn:  # a crash mid-write left a partial line: end it so new records stay whole
                self._fh.write("\n")

    def append(self, record: dict) -> None:
        if self._fh is None:
            return
        self._fh.write(json.dumps(record) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()


def run_trials(
    trials: Sequence[Trial],
    trial_fn: Callable[[Trial, bool], TrialResult],
    out: str | Path | None = None,
    jobs: int | None = None,
    resume: bool = False,
    recorder: Recorder | None = None,
    progress: bool = True,
    on_result: Callable[[Trial, TrialResult], None] | None = None,
    description: str | None = None,
) -> list[dict[str, Any]]:
    """Run `trials`; return the records of this run plus, with `resume`, those kept.

    `trial_fn(trial, want_signals)` must be picklable (a module-level function, or a
    `functools.partial` of one): it is sent to worker processes. A trial that raises is
    recorded with ``status="error"`` and run again on resume. `on_result(trial, result)`
    is called in this process for every trial that finished without error, in order of
    completion. `description` labels the progress bar. KeyboardInterrupt stops the pool
    after the finished trials are written, then propagates.
    """
    out_path = Path(out) if out is not None else None
    kept: list[dict] = []
    if out_path is not None and out_path.exists() and not resume:
        raise FileExistsError(f"{out_path} exists: pass --resume to continue it or choose another --out")
    if resume and out_path is not None:
        kept = [r for r in read_results(out_path) if r.get("status") == "ok"]
    done = {r["key"] for r in kept}
    todo = [t for t in trials if t.key not in done]
    wanted = {t.key for t in trials}
    kept = [r for r in kept if r["key"] in wanted]
    want_signals = recorder is not None and recorder.enabled
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo) or 1))

    bar = tqdm(total=len(trials), initial=len(trials) - len(todo), disable=not progress,
               unit="trial", dynamic_ncols=True, desc=description)
    results_file = _ResultsFile(out_path)
    records: list[dict] = []

    def finish(trial, result, error, wall_s):
        record = _record(trial, result, error, wall_s)
        results_file.append(record)
        records.append(record)
        if result is not None and on_result is not None:
            on_result(trial, result)
        if result is not None and want_signals and result.signals:
            recorder.send_signals(f"{trial.system}/{_entity(trial)}", result.time_s,
                                  result.signals, result.labels)
        bar.set_postfix_str(trial.controller, refresh=False)
        bar.update(1)

    try:
        if jobs == 1:
            for trial in todo:
                finish(*_run_one(trial_fn, trial, want_signals))
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                pending = {pool.submit(_run_one, trial_fn, t, want_signals) for t in todo}
                try:
                    while pending:
                        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for future in finished:
                            finish(*future.result())
                except BaseException:
                    for future in pending:
                        future.cancel()
                    raise
    finally:
        bar.close()
        results_file.close()
    return kept + records


def _entity(trial: Trial) -> str:
    parts = [trial.controller.replace("/", "_").replace(":", "_")]
    parts += [f"{k}_{v}" for k, v in trial.case]
    parts.append(f"seed_{trial.seed}")
    return "/".join(str(p).replace(" ", "_") for p in parts)

