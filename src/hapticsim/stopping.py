"""How a run stops on a signal: SIGINT, SIGTERM and SIGHUP become one `Interrupted`.

`stop_signals()` installs handlers in the main process for the duration of a command.
The first signal raises `Interrupted` (a KeyboardInterrupt, so existing ``except
KeyboardInterrupt`` blocks keep working) at the point the program is at, unless that
point is inside `deferred()` (writing a result line, shutting a pool down), where it is
raised as the section ends. Every later signal is only counted: a second Ctrl-C cannot
break the clean-up the first one started, which is what hung ``--jobs 2`` before.

Exit codes are 128 + the signal's number: 130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP
(also what a closed terminal sends). A signal that was ignored when the process started
(SIGINT of a background job of a non-interactive shell, SIGHUP under ``nohup``) stays
ignored, as POSIX tools do; SIGTERM is always handled.

Worker processes call `ignore_in_worker()` first: SIGINT and SIGHUP sent to the whole
process group (Ctrl-C, a closed terminal) reach only the parent, which stops them; SIGTERM
still ends a worker; and on Linux a worker is sent SIGTERM if its parent dies (so a
SIGKILLed parent leaves no orphan computing on).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from dataclasses import dataclass, field
from typing import Iterator

__all__ = ["Interrupted", "StopState", "deferred", "ignore_in_worker", "stop_signals"]

#: The signals that stop a run, in the order their handlers are installed.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A stop signal arrived; `exit_code` is 128 + its number."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def signal_name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


@dataclass
class StopState:
    """What the installed handlers have seen: the first signal, how many, and deferral depth."""

    signum: int | None = None
    count: int = 0
    defer_depth: int = 0
    pending: bool = False
    previous: dict[int, object] = field(default_factory=dict)

    def handle(self, signum: int, _frame: object) -> None:
        self.count += 1
        if self.signum is not None:
            return  # already stopping: later signals must not break the clean-up
        self.signum = signum
        if self.defer_depth > 0:
            self.pending = True
            return
        raise Interrupted(signum)


_state: StopState | None = None  # the handlers of the running command (one per process)


@contextlib.contextmanager
def stop_signals() -> Iterator[StopState]:
    """Handle SIGINT, SIGTERM and SIGHUP as `Interrupted` inside the block (main thread only).

    The previous handlers come back when the block ends, unless a signal arrived: then
    the stop signals are ignored from there on, so the exit that follows cannot be cut
    short (in the block, later signals are only counted).

    Outside the main thread (signals cannot be handled there) the block runs unchanged.
    """
    global _state
    if threading.current_thread() is not threading.main_thread():
        yield StopState()
        return
    state = StopState()
    for signum in STOP_SIGNALS:
        previous = signal.getsignal(signum)
        if previous == signal.SIG_IGN and signum != signal.SIGTERM:
            continue  # ignored by whoever started us (nohup, a background job): keep it so
        state.previous[signum] = previous
        signal.signal(signum, state.handle)
    outer, _state = _state, state
    try:
        yield state
    finally:
        _state = outer
        for signum, previous in state.previous.items():
            if state.signum is None:
                signal.signal(signum, previous if previous is not None else signal.SIG_DFL)
            else:
                # The process is on its way out. Python's finalisation resets every Python
                # handler to SIG_DFL, so a late Ctrl-C (the second of a double press,
                # delivered late on a loaded machine) would kill the exit with SIGINT
                # instead of our exit code; SIG_IGN is left alone there.
                signal.signal(signum, signal.SIG_IGN)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """A section a stop signal must not cut in two; the signal is raised when it ends."""
    state = _state
    if state is None:
        yield
        return
    state.defer_depth += 1
    try:
        yield
    finally:
        state.defer_depth -= 1
    if state.defer_depth == 0 and state.pending:  # reached only when the block did not raise
        state.pending = False
        raise Interrupted(state.signum)


def ignore_in_worker() -> None:
    """Signal set-up for a worker process (a `ProcessPoolExecutor` initializer)."""
    global _state
    _state = None
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        _die_with_parent()


def _die_with_parent() -> None:
    """prctl(PR_SET_PDEATHSIG, SIGTERM): the kernel ends this worker when its parent dies."""
    import ctypes  # optional: Linux only, and only in workers

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # no prctl: the parent still stops its workers on every signal it handles
