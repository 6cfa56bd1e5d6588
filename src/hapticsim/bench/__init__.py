"""Benchmarks: protocols of the papers run as grids of trials (see `runner`).

Each system module (e.g. `hapticsim.bench.ar10`) exposes a `BENCH` object with
`add_arguments(parser)`, `build(args) -> (trials, trial_fn)` and
`summarize(records, args) -> str`. Systems are listed here and imported only when used.
"""

from __future__ import annotations

import importlib
from typing import Any

#: bench system name -> module exposing BENCH. Only systems that exist are listed.
SYSTEMS: dict[str, str] = {"ar10": "hapticsim.bench.ar10", "finger": "hapticsim.bench.finger",
                           "glove": "hapticsim.bench.glove"}


def load_system(name: str) -> Any:
    """The BENCH object of a system; ValueError listing the valid names otherwise."""
    if name not in SYSTEMS:
        valid = ", ".join(sorted(SYSTEMS)) or "(none yet)"
        raise ValueError(f"unknown bench system {name!r}; valid: {valid}")
    return importlib.import_module(SYSTEMS[name]).BENCH
