"""All environment registrations, in one place (ids under the ``hapticsim/`` namespace).

gymnasium 1.4 no longer loads plugin entry points, so either ``import hapticsim`` first
or name the module in the id: ``gymnasium.make("hapticsim:hapticsim/AR10Tripod-v0")``.
"""

from __future__ import annotations

import gymnasium

#: env id -> entry point. Only environments that exist are listed.
ENV_ENTRY_POINTS: dict[str, str] = {
    "hapticsim/RMLGlove-v0": "hapticsim.envs.rml_glove:RmlGloveEnv",
    "hapticsim/AR10Tripod-v0": "hapticsim.envs.ar10_tripod:Ar10TripodEnv",
    "hapticsim/FingerExplore-v0": "hapticsim.envs.finger_explore:FingerExploreEnv",
}


def register_envs() -> None:
    """Register every hapticsim env with gymnasium (idempotent)."""
    for env_id, entry_point in ENV_ENTRY_POINTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point)
