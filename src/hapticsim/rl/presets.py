"""Per env: the policy's view (`PolicyView`) and default env kwargs, so that a trained
policy runs as that system's controller in its bench.

| env | view "controller" | env kwargs (defaults) | runs in the bench as |
|---|---|---|---|
| AR10Tripod-v0, role force_controller | obs 0-6 (no sigma_input) | role=force_controller, max_gain=0.2 | `--controllers rl` (a `ForceController`) |
| AR10Tripod-v0, role person | all 8 obs | role=person | (train only: the person has no bench row) |
| FingerExplore-v0 | obs 0, 2, 3 (F_N, eps, d eps/dt); S_v fixed at 0.45 mm | object=bulb, target_force=0.6, stage=handheld (fig5) | fig5's force law `rl` |
| RMLGlove-v0 | all 15 obs (with the prediction) | observe_prediction=True | assist trial `rl` |

View "full" trains on the env's whole observation and action (no bench adapter).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hapticsim.controllers.policy import AR10_CONTROLLER_OBS, FINGER_LAW_OBS
from hapticsim.errors import ConfigError
from hapticsim.systems.finger.task import K_MAX, STEP_RANGE_MM

VIEWS = ("controller", "full")
FINGER_BENCH_STEP_MM = 0.45  # the fig5 trials' open-loop S_v (systems/finger/bench.py)


def finger_step_action(step_mm: float) -> float:
    """The normalised action of FingerExplore-v0 that gives S_v = `step_mm` (its inverse map)."""
    lo, hi = STEP_RANGE_MM
    return 2.0 * (step_mm - lo) / (hi - lo) - 1.0


@dataclass(frozen=True)
class PolicyPreset:
    """obs_indices / fixed_actions of the view (None: all / none), default env kwargs,
    and extra metadata the bench adapter reads."""

    obs_indices: tuple[int, ...] | None = None
    fixed_actions: dict[int, float] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)


def preset_for(env_id: str, env_kwargs: dict[str, Any], view: str) -> PolicyPreset:
    """The preset of `env_id` under `view`, with the user's `env_kwargs` over the defaults."""
    if view not in VIEWS:
        raise ConfigError(f"unknown --view {view!r}; valid: {', '.join(VIEWS)}")
    name = env_id.split("/")[-1]
    if name == "AR10Tripod-v0":
        role = env_kwargs.get("role", "force_controller")
        # The fuzzy controller's gains stay within 0.03-0.12 (a 30 s round); with the env's
        # max_gain 1 the initial policy (a ~ 0: K ~ 0.5) and most random gains drop the object
        # within 12 s, with 0.2 they hold it, so learning starts from a held grasp.
        kwargs = {"role": role, **({"max_gain": 0.2} if role == "force_controller" else {}), **env_kwargs}
        obs = tuple(AR10_CONTROLLER_OBS) if kwargs["role"] == "force_controller" and view == "controller" else None
        return PolicyPreset(obs, {}, kwargs)
    if name == "FingerExplore-v0":
        kwargs = {"object": "bulb", "target_force": 0.6, "stage": "handheld", **env_kwargs}
        if view == "full":
            return PolicyPreset(None, {}, kwargs, {"k_max": K_MAX})
        return PolicyPreset(tuple(FINGER_LAW_OBS), {1: finger_step_action(FINGER_BENCH_STEP_MM)}, kwargs,
                            {"k_max": K_MAX, "step_mm": FINGER_BENCH_STEP_MM})
    if name == "RMLGlove-v0":
        return PolicyPreset(None, {}, {"observe_prediction": True, **env_kwargs})
    return PolicyPreset(None, {}, dict(env_kwargs))
