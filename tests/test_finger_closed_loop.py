"""Closed loop: the Mamdani force law (Sec. 3.4) holds the normal force in FingerExplore-v0.

The agent is the paper's own: K = FIS(eps_t, d eps_t / dt) from `FuzzyForceLaw` on the
measured normal force (`info["normal_force_n"]`, the ICS estimate the env reports), and a
fixed step S_v = 0.45 mm (the middle of the paper's 0.35 / 0.45 / 0.55 mm, Sec. 4.1); the
env turns (K, S_v) into the next position by Table 2. Only the public API is used
(`gymnasium.make`, the env's `action_to_physical` map, `info` keys), so the test
holds whatever the joint-servo model inside the env.

Criterion (`holds_target`), over a 6 s exploration on the smooth plate with the rising
period left out as Algorithm 2 does (`exploration_metrics`): no early termination, the
force reaches the target within 1 s, |mu_f - F_d| < 0.15 N and sigma_f < 0.12 N. Table 4
of the paper reports, at F_d = 0.5 N, sigma_f 0.047-0.086 N (0.068 N on plate 1, the
smooth one) and MSE <= 0.008 N^2: 0.15 N is twice the average sigma_f, 0.12 N is 40 %
over the worst sigma_f. The same criterion must reject broken laws (K of the wrong
sign, K = 0).
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.controllers.exploration import ExplorationMetrics, FuzzyForceLaw, exploration_metrics

STEP_MM = 0.45
STEPS = 600  # 6 s at 100 Hz (the smooth plate's workspace lasts about that long)
MU_SMOOTH_PLATE = 0.5  # friction of `smooth_plate` (assets/finger2dof_mjcf/README.md)


def step_action(env: gym.Env, step_mm: float) -> float:
    """The action entry giving S_v = step_mm, by inverting the env's affine map
    (`action_to_physical`, the Action Space table) from its two ends."""
    lo = env.unwrapped.action_to_physical(np.array([0.0, -1.0]))[1]
    hi = env.unwrapped.action_to_physical(np.array([0.0, 1.0]))[1]
    return -1.0 + 2.0 * (step_mm - lo) / (hi - lo)


def explore(target_n: float, k_map: Callable[[float], float] = lambda k: k, seed: int = 0) -> dict:
    """One exploration with the fuzzy law; `k_map` turns the law's K into the action's K."""
    env = gym.make("hapticsim/FingerExplore-v0", object="smooth_plate", target_force=target_n,
                   max_steps=STEPS)
    _, info = env.reset(seed=seed)
    assert info["in_contact"]
    law = FuzzyForceLaw(dt_s=0.01)
    a_step = step_action(env, STEP_MM)
    forces, true_forces = [], []
    while True:
        k = float(np.clip(k_map(law(info["normal_force_n"], target_n)), -1.0, 1.0))
        _, _, terminated, truncated, info = env.step(np.array([k, a_step]))
        assert info["step_mm"] == pytest.approx(STEP_MM, abs=1e-6)
        forces.append(info["normal_force_n"])
        true_forces.append(info["true_contact_force_n"])
        if terminated or truncated:
            break
    env.close()
    forces = np.array(forces)
    return {"metrics": exploration_metrics(forces, target_n), "forces": forces,
            "true_forces": np.array(true_forces), "terminated": terminated,
            "contact_lost": bool(info["contact_lost"])}


def holds_target(run: dict, target_n: float) -> bool:
    m: ExplorationMetrics = run["metrics"]
    return (not run["terminated"] and m.settled and m.first_stable_index < 100
            and abs(m.mean_force_n - target_n) < 0.15 and m.sd_force_n < 0.12)


@pytest.fixture(scope="module")
def nominal() -> dict:
    return explore(0.5)


def test_fuzzy_law_holds_half_a_newton_on_the_smooth_plate(nominal):
    m = nominal["metrics"]
    assert holds_target(nominal, 0.5), m
    stable = nominal["forces"][m.first_stable_index:]
    assert np.mean(np.abs(stable - 0.5) < 0.25) > 0.9  # no excursions to 0.25 or 0.75 N
    assert stable.min() > 0.1  # never close to losing the surface


def test_sensed_force_agrees_with_the_physical_contact_force(nominal):
    """The law acts on the ICS estimate; MuJoCo's contact force magnitude |F| (normal and
    friction) must lie between F_N and F_N sqrt(1 + mu^2) (mu = 0.5): 1 to 1.118, with
    5 % for the sensor noise and the 50 Hz filter."""
    start = nominal["metrics"].first_stable_index
    ratio = nominal["true_forces"][start:].mean() / nominal["forces"][start:].mean()
    assert 0.95 < ratio < np.hypot(1.0, MU_SMOOTH_PLATE) + 0.05, ratio


def test_mean_force_follows_the_target():
    """0.3 and 0.7 N (inside the paper's 0.2-0.7 N): the mean rises by 0.4 +- 0.15 N, so the
    loop tracks F_d rather than sitting at a force of its own."""
    low, high = explore(0.3), explore(0.7)
    for run in (low, high):
        assert not run["terminated"] and run["metrics"].settled
    rise = high["metrics"].mean_force_n - low["metrics"].mean_force_n
    assert 0.25 < rise < 0.55, (low["metrics"], high["metrics"])


@pytest.mark.parametrize("name, k_map", [
    ("K of the wrong sign", lambda k: -k),
    ("K = 0 (no force correction)", lambda k: 0.0),
    ("only ever closing (K >= 0)", lambda k: abs(k)),
])
def test_broken_force_laws_fail_the_criterion(name, k_map):
    run = explore(0.5, k_map)
    assert not holds_target(run, 0.5), (name, run["metrics"])
