"""Timing helpers the benchmark scripts share (run them as `python benchmarks/<name>.py`)."""

from __future__ import annotations

import time
from typing import Callable


def best_of(repeats: int, fn: Callable[[], object]) -> float:
    """The shortest wall time [s] of `repeats` calls of fn (the least disturbed on a shared machine)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)
