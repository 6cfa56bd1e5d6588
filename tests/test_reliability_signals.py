"""Every way a run is stopped: finished rows kept, no worker left, one message, 128 + signal.

Each test waits on conditions it controls, never on timing: the toy grid has `FREE`
trials that finish at once and trials that block until the run is stopped, and the
test sends its signal only once the free rows are on disk and every worker sits in a
blocked trial. So exactly `FREE` rows must survive, however loaded the machine is.

Why the old `test_interrupt_keeps_finished_trials` failed ("assert 200 < 200"): a
process started with SIGINT ignored (a background job of a non-interactive shell, as
some CI runners start pytest) passes SIG_IGN on to its children, and Python then
installs no KeyboardInterrupt handler: the test's SIGINT was ignored and all 200 toy
trials ran to the end. The children here are started with SIGINT and SIGHUP at their
defaults (`_default_signals`), as a terminal's foreground job has them.
"""

from __future__ import annotations

import fcntl
import json
import os
import pty
import signal
import subprocess
import sys
import termios
import textwrap
import time
from pathlib import Path

import pytest

from hapticsim.bench.runner import read_results

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="uses /proc and Linux signals")

FREE = 4  # trials that finish; every later one blocks until the run is stopped
N_TRIALS = 40

SCRIPT = textwrap.dedent(f"""
    import os, sys, time
    from pathlib import Path
    from hapticsim.bench.runner import TrialResult, make_trials, run_trials
    from hapticsim.cli import guarded

    out, marks, jobs = sys.argv[1], Path(sys.argv[2]), int(sys.argv[3])

    def gated(trial, want_signals):
        (marks / f"pid-{{os.getpid()}}").touch()
        if trial.seed >= {FREE}:
            (marks / f"blocked-{{trial.seed}}").touch()
            while True:  # blocks until the run is stopped
                time.sleep(0.02)
        return TrialResult(metrics={{"seed": float(trial.seed)}})

    def command():
        run_trials(make_trials("toy", ["a"], [{{"x": 1}}], range({N_TRIALS})), gated, out=out,
                   jobs=jobs, progress=False)
        return 0

    if __name__ == "__main__":
        sys.exit(guarded(command, where=out))
""")


def _default_signals() -> None:
    """In the child before exec: SIGINT and SIGHUP at their defaults, whatever pytest inherited."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


def _wait_for(condition, what: str, timeout_s: float = 120.0) -> None:
    """Poll `condition` (a generous bound, only so that a broken run fails instead of hanging)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


def _alive(pid: int) -> bool:
    """True if `pid` runs and is not a zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state != "Z"


class Run:
    """The toy script in its own session, with marks telling the test where it stands."""

    def __init__(self, tmp_path: Path, jobs: int, **popen) -> None:
        self.out = tmp_path / "r.jsonl"
        self.marks = tmp_path / "marks"
        self.marks.mkdir()
        script = tmp_path / "gated.py"
        script.write_text(SCRIPT)
        self.jobs = jobs
        popen.setdefault("stdout", subprocess.PIPE)
        popen.setdefault("stderr", subprocess.PIPE)
        self.proc = subprocess.Popen([sys.executable, str(script), str(self.out), str(self.marks), str(jobs)],
                                     start_new_session=True, preexec_fn=popen.pop("preexec_fn", _default_signals),
                                     text=True, **popen)

    def workers(self) -> set[int]:
        return {int(p.name.split("-")[1]) for p in self.marks.glob("pid-*")} - {self.proc.pid}

    def wait_until_blocked(self) -> None:
        """The condition every test waits on: FREE rows written, every worker in a blocked trial."""
        _wait_for(lambda: len(read_results(self.out)) >= FREE and len(list(self.marks.glob("blocked-*"))) >= self.jobs
                  or self.proc.poll() is not None, "the free trials and the blocked workers")
        assert self.proc.poll() is None, self.proc.communicate()

    def finish(self, timeout_s: float = 60.0) -> tuple[int, str]:
        try:
            _, err = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError("the run hung after the signal") from None
        return self.proc.returncode, err or ""

    def kill(self) -> None:
        for pid in [self.proc.pid, *self.workers()]:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.proc.communicate()

    def check_stopped_cleanly(self, code: int, err: str, signum: int) -> list[dict]:
        assert code == 128 + signum, err
        assert "Traceback" not in err and "Exception ignored" not in err, err
        assert err.count("interrupted") == 1, err
        records = read_results(self.out)
        assert sorted(r["metrics"]["seed"] for r in records) == [float(s) for s in range(FREE)]
        assert all(r["status"] == "ok" for r in records)
        lines = self.out.read_text().splitlines()
        assert len(lines) == FREE and all(json.loads(line)["key"] for line in lines)  # every line whole
        workers = self.workers()
        assert len(workers) == self.jobs if self.jobs > 1 else workers == set()
        _wait_for(lambda: not any(_alive(pid) for pid in workers), "the workers to be gone", timeout_s=10)
        return records


SIGNALS = [
    pytest.param([signal.SIGINT], id="SIGINT"),
    pytest.param([signal.SIGINT, signal.SIGINT], id="SIGINT-twice"),
    pytest.param([signal.SIGINT] * 3, id="SIGINT-thrice"),
    pytest.param([signal.SIGTERM], id="SIGTERM"),
    pytest.param([signal.SIGHUP], id="SIGHUP"),
]


@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("signals", SIGNALS)
def test_signal_to_the_process_group_keeps_finished_rows(tmp_path, jobs, signals):
    """As a terminal sends them: to the whole group (Ctrl-C), repeated with no pause."""
    run = Run(tmp_path, jobs)
    try:
        run.wait_until_blocked()
        for signum in signals:
            os.killpg(run.proc.pid, signum)
        code, err = run.finish()
    except BaseException:
        run.kill()
        raise
    records = run.check_stopped_cleanly(code, err, signals[0])
    assert len(records) == FREE and code == 128 + signals[0]


@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_to_the_main_process_only_leaves_no_worker(tmp_path, jobs, signum):
    """`Popen.terminate()` and a scheduler's SIGTERM reach only the main process."""
    run = Run(tmp_path, jobs)
    try:
        run.wait_until_blocked()
        os.kill(run.proc.pid, signum)
        code, err = run.finish()
    except BaseException:
        run.kill()
        raise
    records = run.check_stopped_cleanly(code, err, signum)
    assert len(records) == FREE and code == 128 + signum


@pytest.mark.parametrize("jobs", [1, 2])
def test_closed_terminal_stops_like_sighup(tmp_path, jobs):
    """The run's controlling terminal is a pty; closing its master side hangs the line up."""
    master, slave = pty.openpty()

    def controlling_terminal() -> None:
        _default_signals()
        fcntl.ioctl(0, termios.TIOCSCTTY, 0)  # the new session's controlling terminal

    run = Run(tmp_path, jobs, stdin=slave, stdout=slave, stderr=slave, preexec_fn=controlling_terminal)
    os.close(slave)
    try:
        run.wait_until_blocked()
        os.close(master)  # the terminal goes away: SIGHUP to the session
        code, _ = run.finish()
    except BaseException:
        run.kill()
        raise
    assert code == 128 + signal.SIGHUP
    assert sorted(r["metrics"]["seed"] for r in read_results(run.out)) == [float(s) for s in range(FREE)]
    workers = run.workers()
    _wait_for(lambda: not any(_alive(pid) for pid in workers), "the workers to be gone", timeout_s=10)
