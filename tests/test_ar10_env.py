"""AR10Tripod-v0: env checkers, determinism, documented spaces, errors, rendering."""

import re
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from env_battery import rollout as shared_rollout

import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.systems.ar10.env import Ar10TripodEnv

FAST = dict(round_duration_s=1.0)


@pytest.fixture(scope="module")
def env():
    env = gym.make("hapticsim/AR10Tripod-v0", object="sphere", **FAST)
    yield env
    env.close()


def test_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = Ar10TripodEnv(object="cube", **FAST)
    check_env(env, skip_render_check=True)
    env.close()


def test_stable_baselines3_env_checker():
    from stable_baselines3.common.env_checker import check_env

    env = Ar10TripodEnv(object="cylinder", role="person", **FAST)
    check_env(env, warn=True)
    env.close()



def rollout(env, seed):
    return shared_rollout(env, seed, steps=30, action_seed=123)


def test_same_seed_same_trajectory_bit_for_bit(env):
    a = rollout(env, seed=7)
    b = rollout(env, seed=7)
    c = rollout(env, seed=8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reward_is_sum_of_terms_and_round_truncates(env):
    env.reset(seed=1)
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
        steps += 1
        assert reward == pytest.approx(info["reward_tracking"] + info["reward_drop"])
        # obs[0] already shows the next period's reference; the reward scores the last one.
        assert info["reward_tracking"] == pytest.approx(-abs(obs[1] - info["force_ref_n"]), abs=1e-5)
        if terminated or truncated:
            break
    assert truncated and steps == 50  # 1 s at 50 Hz


def test_reset_starts_from_a_held_object(env):
    obs, info = env.reset(seed=3)
    assert info["grasp_reached"] == 1.0
    assert 0.5 < obs[1] < 1.1, obs  # thumb force near the first target (0.8 N)
    assert info["truth_object_drop_m"] < 0.005 and not info["grasp_lost"]


def _doc_table(doc, heading):
    section = doc.split(heading, 1)[1]
    rows = re.findall(r"^\s*\| (\d+) \| [^|]+\| ([-\d.]+) \| ([-\d.]+) \|", section, re.M)
    return rows


def test_docstring_tables_match_spaces():
    doc = Ar10TripodEnv.__doc__
    env = Ar10TripodEnv(**FAST)
    obs_rows = _doc_table(doc, "## Observation Space")
    assert len(obs_rows) == env.observation_space.shape[0]
    for index, low, high in obs_rows:
        assert env.observation_space.low[int(index)] == float(low)
        assert env.observation_space.high[int(index)] == float(high)
    act_rows = _doc_table(doc, "role=\"force_controller\": `Box")
    assert len(act_rows[:3]) == env.action_space.shape[0]
    env.close()


@pytest.mark.parametrize("kwargs, match", [
    (dict(object="banana"), "valid: cube, cylinder, sphere"),
    (dict(user="superman"), "valid"),
    (dict(targets=(0.8, 55.0)), "outside the sensor's range"),
    (dict(role="robot"), "valid: force_controller, person"),
    (dict(backend="hw"), "valid: sim"),
    (dict(controller="magic"), "valid"),
])
def test_bad_arguments_name_the_valid_choices(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Ar10TripodEnv(**FAST, **kwargs)


def test_nan_action_is_rejected(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full(env.action_space.shape, np.nan))


def test_rgb_array_render_headless():
    env = Ar10TripodEnv(render_mode="rgb_array", **FAST)
    env.reset(seed=0)
    image = env.render()
    env.close()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    assert image.std() > 5  # not a blank frame


def test_make_without_importing_hapticsim_first():
    code = ("import gymnasium as gym; env = gym.make('hapticsim:hapticsim/AR10Tripod-v0', round_duration_s=0.2);"
            "print(type(env.unwrapped).__name__)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "Ar10TripodEnv" in result.stdout
