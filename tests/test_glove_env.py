"""RMLGlove-v0, the glove plant, the simulated wearer and the Eq. 22 assist."""

import re

import gymnasium as gym
import numpy as np
import pytest

from env_battery import rollout as shared_rollout

import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.controllers.assist import AssistParams, ShiftingAuthorityAssist
from hapticsim.errors import ConfigError
from hapticsim.systems.glove.env import FORCE_WEIGHT_RAD_PER_N, RmlGloveEnv
from hapticsim.human.wearer import GLOVE_GRASP_NAMES, SimulatedWearer
from hapticsim.systems.glove.frames import GloveCommand, GloveFrame
from hapticsim.systems.glove.plant import GloveMujocoPlant


def test_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = RmlGloveEnv(grasp="ring", episode_s=0.5)
    check_env(env, skip_render_check=True)
    env.close()


def test_stable_baselines3_env_checker():
    from stable_baselines3.common.env_checker import check_env

    env = RmlGloveEnv(observe_prediction=True, episode_s=0.5)
    check_env(env, warn=True)
    env.close()


def test_make_by_id():
    env = gym.make("hapticsim/RMLGlove-v0", grasp="tripod", episode_s=0.2)
    assert isinstance(env.unwrapped, RmlGloveEnv)
    env.close()



def rollout(env, seed):
    return shared_rollout(env, seed, steps=20, action_seed=5)


def test_same_seed_same_trajectory_bit_for_bit():
    env = RmlGloveEnv(observe_prediction=True)
    a, b, c = rollout(env, 7), rollout(env, 7), rollout(env, 8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reward_is_sum_of_terms_and_episode_truncates():
    env = RmlGloveEnv(grasp="quadpod", episode_s=1.0)
    env.reset(seed=1)
    steps = 0
    while True:
        _, reward, terminated, truncated, info = env.step(np.zeros(5))
        steps += 1
        assert not terminated
        assert reward == pytest.approx(info["reward_grasp"] + info["reward_force"])
        assert info["reward_grasp"] <= 0 and info["reward_force"] <= 0
        if truncated:
            break
    assert steps == 20  # 1 s at 20 Hz


def test_force_term_is_newtons_times_the_weight():
    """Issue 12: the force term is weight x interaction force [N]; the grasp term ignores it."""
    assert FORCE_WEIGHT_RAD_PER_N == pytest.approx(np.radians(2.0))  # 2 deg per N
    infos = {}
    for weight in (FORCE_WEIGHT_RAD_PER_N, 3 * FORCE_WEIGHT_RAD_PER_N):
        env = RmlGloveEnv(grasp="tripod", episode_s=0.5, force_weight_rad_per_n=weight)
        env.reset(seed=3)
        infos[weight] = [env.step(np.ones(5))[4] for _ in range(10)]
    slow, fast = infos.values()
    assert any(i["reward_force"] < 0 for i in slow)
    for a, b in zip(slow, fast):
        assert b["reward_grasp"] == a["reward_grasp"]
        assert b["reward_force"] == pytest.approx(3 * a["reward_force"])
    with pytest.raises(ConfigError, match="force_weight_rad_per_n"):
        RmlGloveEnv(force_weight_rad_per_n=-1.0)


def _doc_table(section):
    return re.findall(r"^\s*\| (\d+) \| [^|]+\| ([-\d.]+) \| ([-\d.]+) \|", section, re.M)


def test_docstring_tables_match_spaces():
    doc = RmlGloveEnv.__doc__
    obs_doc = doc.split("## Observation Space", 1)[1].split("## Rewards", 1)[0]
    act_doc = doc.split("## Action Space", 1)[1].split("## Observation Space", 1)[0]
    for flag, n in ((False, 10), (True, 15)):
        env = RmlGloveEnv(observe_prediction=flag)
        rows = _doc_table(obs_doc)[:n]
        assert env.observation_space.shape == (n,) and len(rows) >= n
        for index, low, high in rows:
            assert env.observation_space.low[int(index)] == np.float32(low)
            assert env.observation_space.high[int(index)] == np.float32(high)
    acts = _doc_table(act_doc)
    assert len(acts) == env.action_space.shape[0]
    for index, low, high in acts:
        assert env.action_space.low[int(index)] == float(low) and env.action_space.high[int(index)] == float(high)
    # the "maps to" column: a = 1 gives the motor range top
    assert env.action_to_motor_rad(np.ones(5)) == pytest.approx([0.9599, 1.3963, 1.3963, 1.3963, 1.3963])


@pytest.mark.parametrize("kwargs, match", [
    (dict(grasp="fist"), "valid: None, medium_cylinder, ring, tripod, quadpod, ventral"),
    (dict(impairment=1.0), r"\[0, 1\)"),
    (dict(impairment=-0.1), r"\[0, 1\)"),
    (dict(impairment=float("nan")), r"\[0, 1\)"),
    (dict(render_mode="human"), "valid: None, 'rgb_array'"),
    (dict(episode_s=0.0), "episode_s"),
])
def test_bad_arguments_name_the_valid_choices(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RmlGloveEnv(**kwargs)


def test_nan_action_is_rejected():
    env = RmlGloveEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full(5, np.nan))


def test_rgb_array_render_headless():
    env = RmlGloveEnv(render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    env.close()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    assert image.std() > 5


def _random_steps(n):
    env = RmlGloveEnv(episode_s=3.0)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(n):
        obs, reward, _, truncated, info = env.step(rng.uniform(-1, 1, 5))
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        if truncated:
            env.reset()
    assert np.all(np.abs(env.plant.truth.mcp_rad()) < 2.0)
    return env.plant.status().warnings


def test_2000_random_steps_are_stable():
    assert _random_steps(2000) == 0


@pytest.mark.slow
def test_1e5_random_steps_are_stable():
    assert _random_steps(100_000) == 0


def test_plant_frame_and_potentiometer_noise():
    plant = GloveMujocoPlant()
    frame = plant.reset(seed=3)
    assert isinstance(frame, GloveFrame)
    with pytest.raises(ValueError):
        frame.mcp_rad[0] = 1.0  # read-only
    errors = []
    for _ in range(40):
        plant.apply(GloveCommand(np.full(5, 0.5)))
        frame = plant.step()
        errors.append(frame.mcp_rad - plant.truth.mcp_rad())
        assert frame.pot_sample_time_s == pytest.approx(frame.time_s)  # 20 Hz = one sample per 50 ms step
    errors = np.degrees(np.array(errors))
    assert np.abs(errors).max() <= 6.3 + 0.5  # U(-6.3, 6.3) plus motion within the sample
    assert errors.std() > 2.0
    assert np.allclose(frame.sea_torque_nm, -1.5 * frame.sea_rad)


def test_healthy_wearer_reaches_every_grasp_and_impairment_falls_short():
    plant = GloveMujocoPlant()
    assist = ShiftingAuthorityAssist(AssistParams(amplification=1.0), plant.ctrl_low, plant.ctrl_high)
    for impairment, bound in ((0.0, 1.5), (0.7, None)):
        for name in GLOVE_GRASP_NAMES:
            frame = plant.reset(0)
            wearer = SimulatedWearer(impairment)
            plant.hand = wearer
            wearer.start(name, plant.truth.mcp_rad(), duration_s=1.2)
            assist.reset()
            for _ in range(50):
                plant.apply(GloveCommand(assist.command(frame.motor_rad, frame.sea_rad, None, 0.0).u))
                frame = plant.step()
            err = np.degrees(np.abs(plant.truth.mcp_rad() - wearer.target_rad)).mean()
            if bound is None:
                assert err > 8.0, name
            else:
                assert err < bound, name


def test_assist_weights_are_eq22_endpoints():
    a = ShiftingAuthorityAssist(AssistParams(amplification=2.0, max_rate_rad_s=100.0))
    motor, sea, target = np.full(5, 0.2), np.full(5, 0.1), np.full(5, 1.0)
    pure_u = a.command(motor, sea, target, 0.0)
    assert np.array_equal(pure_u.u, pure_u.u_u)
    a.reset()
    pure_p = a.command(motor, sea, target, 1.0)
    assert np.array_equal(pure_p.u, pure_p.u_p) and pure_p.u == pytest.approx(target)
    a.reset()
    half = a.command(motor, sea, target, 0.5)
    assert half.u == pytest.approx(0.5 * half.u_p + 0.5 * half.u_u)
    assert np.all(pure_u.u_u > motor)  # positive feedback: pushes the way the finger deflects
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        a.command(motor, sea, target, 1.5)
    assert a.command(motor, sea, None, 1.0).w == 0.0


#: Mean final MCP error [deg] of an impaired (0.7) wearer, tripod, seed 3, after 3 s.
UNASSISTED_DEG_MIN = 14.0
ASSISTED_DEG_MAX = 13.0


def _final_error_deg(assisted: bool) -> float:
    env = RmlGloveEnv(grasp="tripod", impairment=0.7, observe_prediction=True)
    obs, info = env.reset(seed=3)
    ctrl = ShiftingAuthorityAssist(AssistParams(amplification=2.5 if assisted else 1.0),
                                   env.plant.ctrl_low, env.plant.ctrl_high)
    truncated = False
    while not truncated:
        w = info["confidence"] if assisted else 0.0
        u = ctrl.command(info["motor_rad"], obs[5:10], info["predicted_target_mcp_rad"], w).u
        obs, _, _, truncated, info = env.step(env.motor_rad_to_action(u))
    return float(np.degrees(np.abs(info["true_mcp_rad"] - info["target_mcp_rad"])).mean())


def test_impaired_wearer_gets_closer_with_assist():
    unassisted, assisted = _final_error_deg(False), _final_error_deg(True)
    assert unassisted > UNASSISTED_DEG_MIN
    assert assisted < ASSISTED_DEG_MAX
    assert assisted < unassisted - 3.0
