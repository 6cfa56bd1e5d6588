"""Every system of hapticsim, in one place: its Gymnasium env and its bench module.

A fourth system is a new folder under `hapticsim/systems/` plus one line in each of
the two tables below. Entries are import strings, so nothing is imported until used.

gymnasium 1.4 no longer loads plugin entry points, so either ``import hapticsim`` first
or name the module in the id: ``gymnasium.make("hapticsim:hapticsim/AR10Tripod-v0")``.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import Any

import gymnasium

#: env id -> entry point (all `gymnasium.register` calls of the package are here).
ENV_ENTRY_POINTS: dict[str, str] = {
    "hapticsim/AR10Tripod-v0": "hapticsim.systems.ar10.env:Ar10TripodEnv",
    "hapticsim/FingerExplore-v0": "hapticsim.systems.finger.env:FingerExploreEnv",
    "hapticsim/RMLGlove-v0": "hapticsim.systems.glove.env:RmlGloveEnv",
}

#: system name -> its package; `<package>.bench` exposes BENCH (`hapticsim bench`) and
#: `<package>.run` exposes RUN (`hapticsim run`).
SYSTEMS: dict[str, str] = {
    "ar10": "hapticsim.systems.ar10",
    "finger": "hapticsim.systems.finger",
    "glove": "hapticsim.systems.glove",
}


def register_envs() -> None:
    """Register every hapticsim env with gymnasium (idempotent)."""
    for env_id, entry_point in ENV_ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point)


def system_module(name: str, part: str) -> Any:
    """Module `part` ("bench" or "run") of a system; ValueError listing the valid names."""
    if name not in SYSTEMS:
        raise ValueError(f"unknown system {name!r}; valid: {', '.join(sorted(SYSTEMS))}")
    return importlib.import_module(f"{SYSTEMS[name]}.{part}")


def load_system(name: str) -> Any:
    """The BENCH object of a system (see `hapticsim.bench`)."""
    return system_module(name, "bench").BENCH


def systems_with(part: str) -> list[str]:
    """Names of the systems that have module `part` ("bench" or "run"), sorted."""
    return sorted(n for n in SYSTEMS if importlib.util.find_spec(f"{SYSTEMS[n]}.{part}") is not None)


def load_run(name: str) -> Any:
    """The RUN object of a system: `help`, `add_arguments(parser)`, `run(args) -> int`."""
    return system_module(name, "run").RUN
