"""The grid runner every benchmark uses: trials in parallel, results kept as they finish.

A benchmark is a list of `Trial`s (controller x case x seed) and a picklable function
that runs one and returns a `TrialResult`. `run_trials` runs them in a process pool,
appends one JSON line per finished trial to the results file (flushed and fsynced, so
a stop signal or a crash loses no finished trial), holds the file under an exclusive
lock, skips trials already in the file when resuming (same key and same fingerprint,
see `hapticsim.bench.fingerprint`), and shows a progress bar. On a stop signal no
worker is left running (`hapticsim.stopping`). Signals a trial returns go to the Rerun recorder
in the parent process, so there is one recording for the whole run. A caller that needs
more than metrics from each trial (e.g. the rows of a training data set) passes
`on_result`, which receives each finished trial's `TrialResult` in the parent process.
"""

from __future__ import annotations

import fcntl
import json
import os
import sys
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from tqdm import tqdm

from hapticsim._version import __version__
from hapticsim.errors import ConfigError
from hapticsim.recording import Recorder
from hapticsim.stopping import deferred, ignore_in_worker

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


#: The largest grid `make_trials` builds (controllers x cases x seeds); larger is a ConfigError.
MAX_TRIALS = 1_000_000


def make_trials(system: str, controllers: Iterable[str], cases: Iterable[dict[str, Any]],
                seeds: Iterable[int]) -> list[Trial]:
    """The grid, controller-major, in a deterministic order, each cell once.

    Repeated controllers, cases or seeds (``--controllers pid,,pid``) are dropped, keeping
    the first. A grid of more than `MAX_TRIALS` cells is refused before it is built.
    """
    controllers = list(dict.fromkeys(controllers))
    cases = list(dict.fromkeys(tuple(sorted(c.items())) for c in cases))
    seeds = seeds if isinstance(seeds, range) else list(dict.fromkeys(seeds))
    size = len(controllers) * len(cases) * len(seeds)
    if size > MAX_TRIALS:
        raise ConfigError(f"the grid has {size} trials ({len(controllers)} controllers x {len(cases)} "
                          f"cases x {len(seeds)} seeds); the limit is {MAX_TRIALS}")
    return [Trial(system, ctrl, case, seed) for ctrl in controllers for case in cases for seed in seeds]


@dataclass(frozen=True)
class ResultsContent:
    """What `scan_results` found in a results file: our records and the lines it skipped."""

    records: list[dict[str, Any]]
    #: (line number, why) of every line that is not a record of ours (a torn line included).
    skipped: list[tuple[int, str]]
    #: Byte offset just past the last complete line (where a torn tail starts), or None.
    torn_tail_at: int | None = None


def _is_record(value: Any) -> str | None:
    """Why `value` is not one of our result records, or None when it is."""
    if not isinstance(value, dict):
        return f"a JSON {type(value).__name__}, not a result record"
    for name, kind in (("key", str), ("status", str), ("metrics", dict)):
        if not isinstance(value.get(name), kind):
            return f"no {kind.__name__} field {name!r}"
    return None


def scan_results(data: bytes) -> ResultsContent:
    """Parse a results file's bytes: records in file order, and every line skipped and why."""
    records, skipped = [], []
    torn_tail_at = None
    lines = data.split(b"\n")
    offset = 0
    for number, raw in enumerate(lines, start=1):
        last = number == len(lines)
        line_start = offset
        offset += len(raw) + 1
        if not raw.strip():
            continue
        try:
            value = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            if last:  # no newline after it: an append cut short by a crash
                torn_tail_at = line_start
                skipped.append((number, "a line torn by a crash (incomplete JSON at the end)"))
            else:
                skipped.append((number, "not JSON"))
            continue
        why = _is_record(value)
        if why is not None:
            skipped.append((number, why))
            continue
        records.append(value)
    return ResultsContent(records, skipped, torn_tail_at)


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """The records of a results file, the last one of each key; torn and foreign lines are skipped."""
    path = Path(path)
    if not path.exists():
        return []
    by_key: dict[str, dict] = {}
    for record in scan_results(path.read_bytes()).records:
        by_key.pop(record["key"], None)
        by_key[record["key"]] = record
    return list(by_key.values())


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
    """The results file, held under an exclusive lock for the whole run.

    A new run creates it (refusing an existing one); a resume opens it for appending and
    first cuts a torn last line away. A second run on the same file is refused while the
    first holds the lock (`fcntl.flock`, released by the kernel even if we crash).
    """

    def __init__(self, path: Path | None, resume: bool) -> None:
        self.path = path
        self._fh = None
        self.content = ResultsContent([], [])
        if path is None:
            return
        if path.exists() and not path.is_file():
            raise ConfigError(f"--out {str(path)!r} is not a regular file")
        if path.exists() and not resume:
            raise FileExistsError(f"{path} exists: pass --resume to continue it or choose another --out")
        try:
            self._fh = path.open("a+b" if resume else "x+b")
        except FileExistsError:
            raise FileExistsError(f"{path} exists: pass --resume to continue it or choose another --out") from None
        try:
            fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._fh.close()
            self._fh = None
            raise ConfigError(f"{path} is being written by another hapticsim run (it holds the file's lock); "
                              "wait for it or choose another --out") from None
        self._fh.seek(0)
        self.content = scan_results(self._fh.read())
        if self.content.torn_tail_at is not None:  # cut the torn tail so new records start whole
            self._fh.truncate(self.content.torn_tail_at)
            self._fh.flush()
            os.fsync(self._fh.fileno())
        self._fh.seek(0, os.SEEK_END)
        if self._fh.tell() > 0:
            self._fh.seek(-1, os.SEEK_END)
            ends_whole = self._fh.read(1) == b"\n"
            self._fh.seek(0, os.SEEK_END)
            if not ends_whole:
                self._fh.write(b"\n")

    def append(self, record: dict) -> None:
        if self._fh is None:
            return
        with deferred():  # a stop signal waits until the line is whole and on disk
            self._fh.write((json.dumps(record) + "\n").encode())
            self._fh.flush()
            os.fsync(self._fh.fileno())

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()  # closing releases the lock
            self._fh = None


def _warn(message: str) -> None:
    try:
        print(f"hapticsim: warning: {message}", file=sys.stderr, flush=True)
    except OSError:  # a closed terminal must not turn a warning into a crash
        pass


def _kept_records(content: ResultsContent, path: Path, trials: Sequence[Trial],
                  fingerprint: Callable[[Trial], str] | None, warn: Callable[[str], None]) -> list[dict]:
    """The ok records of `content` that this run may reuse, one per key; the rest reported."""
    for number, why in content.skipped:
        warn(f"{path}:{number}: skipped, {why}")
    wanted = {t.key: t for t in trials}
    latest: dict[str, dict] = {}
    duplicates = 0
    for record in content.records:
        if record["key"] in latest:
            duplicates += 1
            del latest[record["key"]]
        latest[record["key"]] = record
    if duplicates:
        warn(f"{path}: {duplicates} repeated row(s) of one trial; the last of each is used")
    foreign = [r for r in latest.values() if r["key"] not in wanted]
    if foreign:
        systems = sorted({str(r.get("system")) for r in foreign})
        warn(f"{path}: {len(foreign)} row(s) of another system or grid ({', '.join(systems)}) are "
             "kept in the file but left out of this run and its summary")
    kept, stale = [], 0
    for key, record in latest.items():
        if key not in wanted or record.get("status") != "ok":
            continue
        if fingerprint is not None and record.get("fingerprint") != fingerprint(wanted[key]):
            stale += 1
            continue
        kept.append(record)
    if stale:
        warn(f"{path}: {stale} finished trial(s) were run with other parameter files, options or "
             f"hapticsim version (their fingerprint differs); they run again")
    return kept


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
    fingerprint: Callable[[Trial], str] | None = None,
    warn: Callable[[str], None] = _warn,
) -> list[dict[str, Any]]:
    """Run `trials`; return the records of this run plus, with `resume`, those kept.

    `trial_fn(trial, want_signals)` must be picklable (a module-level function, or a
    `functools.partial` of one): it is sent to worker processes. A trial that raises is
    recorded with ``status="error"`` and run again on resume. `on_result(trial, result)`
    is called in this process for every trial that finished without error, in order of
    completion. `description` labels the progress bar. `fingerprint(trial)` is stored in
    each record; a resume re-runs rows whose fingerprint differs (and `warn`s about them,
    as about torn, foreign, repeated and other-grid lines). Repeated trials run once.

    A stop signal (`hapticsim.stopping`) or KeyboardInterrupt ends the workers (none is
    left running), after the finished trials are written, then propagates.
    """
    out_path = Path(out) if out is not None else None
    if resume and out_path is None:
        raise ConfigError("--resume needs --out (the results file to continue)")
    trials = list({t.key: t for t in trials}.values())
    results_file = _ResultsFile(out_path, resume)
    try:
        kept = (_kept_records(results_file.content, out_path, trials, fingerprint, warn)
                if out_path is not None else [])
        done = {r["key"] for r in kept}
        todo = [t for t in trials if t.key not in done]
        want_signals = recorder is not None and recorder.enabled
        jobs = max(1, min(jobs or os.cpu_count() or 1, len(todo) or 1))
        bar = tqdm(total=len(trials), initial=len(trials) - len(todo), disable=not progress,
                   unit="trial", dynamic_ncols=True, desc=description)
        records: list[dict] = []

        def finish(trial, result, error, wall_s):
            with deferred():  # a stop signal must not land inside tqdm's or Rerun's locks
                _finish(trial, result, error, wall_s)

        def _finish(trial, result, error, wall_s):
            record = _record(trial, result, error, wall_s)
            if fingerprint is not None:
                record["fingerprint"] = fingerprint(trial)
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
                _run_pool(todo, trial_fn, want_signals, jobs, finish)
        finally:
            try:
                bar.close()
            except OSError:  # the terminal went away (SIGHUP): the results file matters, not the bar
                pass
    finally:
        results_file.close()
    return kept + records


def _run_pool(todo: Sequence[Trial], trial_fn, want_signals: bool, jobs: int, finish) -> None:
    """Run `todo` in `jobs` worker processes; on any exit path no worker is left running.

    Workers ignore SIGINT and SIGHUP (`ignore_in_worker`): Ctrl-C reaches the whole
    process group, and only this process may decide what is kept. On an exception
    (a stop signal included) the queued trials are cancelled and the workers are
    terminated, not waited for: a trial half done is not a result.
    """
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=ignore_in_worker)
    clean = False
    try:
        # The executor's own locks must never be cut by a signal (a condition left acquired
        # hangs its manager thread, and the shutdown after it): the signal waits for the
        # end of each short, deferred wait instead.
        with deferred():
            pending = {pool.submit(_run_one, trial_fn, t, want_signals) for t in todo}
        while pending:
            with deferred():  # a signal lands after the trials that finished are written
                finished, pending = wait(pending, timeout=0.1, return_when=FIRST_COMPLETED)
                for future in finished:
                    try:
                        outcome = future.result()
                    except BrokenProcessPool:
                        raise RuntimeError("a worker process died (killed, or out of memory); finished "
                                           "trials are kept, run again with --resume") from None
                    finish(*outcome)
        clean = True
    finally:
        with deferred():
            if clean:
                pool.shutdown(wait=True)
            else:
                _terminate(pool)


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Cancel what is queued, end every worker now, and reap them (no orphan, no zombie)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    # shutdown(wait=False) forgets the executor's manager thread, so a later
    # shutdown(wait=True) cannot join it; left running, it races the interpreter's exit
    # hook (concurrent.futures' _python_exit writes to the wakeup pipe the thread is
    # closing: "Exception ignored ... Bad file descriptor"). Keep it and join it here.
    manager = getattr(pool, "_executor_manager_thread", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5)
        if process.is_alive():
            process.kill()
            process.join(timeout=5)
    if manager is not None:
        manager.join(timeout=10)
    pool.shutdown(wait=True)


def _entity(trial: Trial) -> str:
    parts = [trial.controller.replace("/", "_").replace(":", "_")]
    parts += [f"{k}_{v}" for k, v in trial.case]
    parts.append(f"seed_{trial.seed}")
    return "/".join(str(p).replace(" ", "_") for p in parts)

