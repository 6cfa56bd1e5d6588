"""FingerExplore-v0: env checkers, determinism, documented spaces, errors, rendering, stability."""

import re

import gymnasium as gym
import numpy as np
import pytest

from env_battery import rollout as shared_rollout

import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.systems.finger.env import FingerExploreEnv
from hapticsim.systems.finger.frames import FingerStart
from hapticsim.systems.finger.plant import FINGER_OBJECTS, FingerFrame, FingerMujocoPlant, FtSensorParams

FAST = dict(max_steps=50)


@pytest.fixture(scope="module")
def env():
    env = gym.make("hapticsim/FingerExplore-v0", object="smooth_plate", **FAST)
    yield env
    env.close()


def test_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = FingerExploreEnv(object="sponge", **FAST)
    check_env(env, skip_render_check=True)
    env.close()


def test_stable_baselines3_env_checker():
    from stable_baselines3.common.env_checker import check_env

    env = FingerExploreEnv(object="bulb", stage="handheld", **FAST)
    check_env(env, warn=True)
    env.close()



def rollout(env, seed):
    return shared_rollout(env, seed, steps=40, action_seed=123)


@pytest.mark.parametrize("stage", ["fixed", "random", "handheld"])
def test_same_seed_same_trajectory_bit_for_bit(stage):
    env = FingerExploreEnv(stage=stage, **FAST)
    a = rollout(env, seed=7)
    b = rollout(env, seed=7)
    c = rollout(env, seed=8)
    env.close()
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reset_starts_in_contact_and_reward_is_sum_of_terms(env):
    obs, info = env.reset(seed=1)
    assert info["in_contact"] and obs[0] > 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.array([0.5, -0.8]))
        assert reward == pytest.approx(info["reward_force"] + info["reward_leave"])
        assert info["reward_force"] == pytest.approx(-abs(obs[2]), abs=1e-5)
        assert obs[2] == pytest.approx(obs[0] - 0.5, abs=1e-5)
        if terminated or truncated:
            break
    assert truncated and not terminated


def test_stage_modes_move_the_object():
    for stage, axes in (("fixed", []), ("random", [0]), ("handheld", [1, 2])):
        plant = FingerMujocoPlant("smooth_plate", stage_mode=stage)
        plant.reset(seed=3)
        peak = np.zeros(3)
        for _ in range(300):  # 3 s
            frame = plant.step()
            peak = np.maximum(peak, np.abs(plant.truth.stage_pos_m()))
        assert isinstance(frame, FingerFrame)
        for axis in range(3):
            if axis in axes:
                assert 0.5e-3 < peak[axis] < 5e-3, (stage, peak)
            else:
                assert peak[axis] < 2e-4, (stage, peak)


def test_frame_is_frozen_and_quantised():
    """One DAQ sample per period is on the Nano17 grid; 72 averaged resolve below a count."""
    touch = FingerStart(keyframe="touch")
    plant = FingerMujocoPlant("smooth_plate", sensor=FtSensorParams(samples_per_period=1), start=touch)
    frame = plant.reset(seed=0)
    with pytest.raises(AttributeError):
        frame.time_s = 1.0
    counts = frame.force_n * 160.0
    assert np.allclose(counts, np.round(counts), atol=1e-9)
    readings = {}
    for n in (1, 72):
        plant = FingerMujocoPlant("smooth_plate", sensor=FtSensorParams(samples_per_period=n), start=touch)
        plant.reset(seed=0)
        readings[n] = np.array([plant.step().force_n - plant.truth.true_wrench()[0] for _ in range(200)])
    # averaging 72 dithered samples cuts the per-period error SD several-fold
    assert readings[72].std(axis=0).max() < 0.4 * readings[1].std(axis=0).max()
    counts = readings[72][:, 2] * 160.0
    assert not np.allclose(counts, np.round(counts), atol=1e-6)


def _doc_table(doc, heading):
    section = doc.split(heading, 1)[1].split("##", 1)[0]
    return re.findall(r"^\s*\| (\d+) \| [^|]+\| ([-\d.]+) \| ([-\d.]+) \|", section, re.M)


def test_docstring_tables_match_spaces():
    doc = FingerExploreEnv.__doc__
    env = FingerExploreEnv(**FAST)
    obs_rows = _doc_table(doc, "## Observation Space")
    assert len(obs_rows) == env.observation_space.shape[0]
    for index, low, high in obs_rows:
        assert env.observation_space.low[int(index)] == np.float32(low)
        assert env.observation_space.high[int(index)] == np.float32(high)
    act_rows = _doc_table(doc, "## Action Space")
    assert len(act_rows) == env.action_space.shape[0]
    for index, low, high in act_rows:
        assert env.action_space.low[int(index)] == np.float32(low)
        assert env.action_space.high[int(index)] == np.float32(high)
    # the documented maps: K = a, S_v = 0.05 + (a + 1) / 2 * 1.45 mm
    assert env.action_to_physical(np.array([-1.0, -1.0])) == pytest.approx((-1.0, 0.05))
    assert env.action_to_physical(np.array([1.0, 1.0])) == pytest.approx((1.0, 1.5))
    assert env.action_to_physical(np.array([0.5, 0.0])) == pytest.approx((0.5, 0.775))
    env.close()


@pytest.mark.parametrize("kwargs, match", [
    (dict(object="banana"), "valid: " + ", ".join(FINGER_OBJECTS)),
    (dict(target_force=2.0), "target_force <= 1.1"),
    (dict(target_force=0.0), "valid: 0 < target_force"),
    (dict(target_force=float("nan")), "valid: 0 < target_force"),
    (dict(stage="shaky"), "valid: fixed, random, handheld"),
    (dict(render_mode="human"), "valid: None, 'rgb_array'"),
    (dict(max_steps=0), "max_steps"),
    (dict(normal_angle="tilted"), "valid: radial, surface"),
    (dict(servo_time_constant_s=-1.0), "servo_time_constant_s must be >= 0"),
])
def test_bad_arguments_name_the_valid_choices(kwargs, match):
    """Bad constructor values raise one ValueError that names what is valid."""
    with pytest.raises(ValueError, match=re.escape(match)):
        FingerExploreEnv(**kwargs)


def test_nan_action_is_rejected(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full(env.action_space.shape, np.nan))


def test_rgb_array_render_headless():
    env = FingerExploreEnv(render_mode="rgb_array", **FAST)
    env.reset(seed=0)
    image = env.render()
    env.close()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    assert image.std() > 5  # not a blank frame


def _random_run(env, steps, seed=0):
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    episodes = 0
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2))
        assert env.observation_space.contains(obs)
        assert np.isfinite(reward)
        if terminated or truncated:
            episodes += 1
            obs, _ = env.reset()
    return episodes


@pytest.mark.parametrize("obj, stage", [("smooth_plate", "random"), ("concave_pattern", "handheld")])
def test_2000_random_steps_stable(obj, stage):
    env = FingerExploreEnv(object=obj, stage=stage)
    episodes = _random_run(env, 2000)
    assert episodes >= 1
    assert env.plant.status().warnings == 0
    env.close()


@pytest.mark.slow
def test_1e5_random_steps_stable():
    env = FingerExploreEnv(object="spring", stage="handheld")
    assert _random_run(env, 100_000, seed=5) >= 1
    assert env.plant.status().warnings == 0
    env.close()


def test_surface_normal_removes_the_radial_angle_bias_on_a_plate():
    """On a flat plate the surface normal points straight down (theta_N = -90 deg) in {O};
    Table 2's radial angle is off by several degrees at the tip's end, where this finger
    touches."""
    angles = {}
    for method in ("radial", "surface"):
        env = FingerExploreEnv(object="smooth_plate", stage="fixed", normal_angle=method)
        obs, _ = env.reset(seed=0)
        for _ in range(60):
            obs, *_ = env.step(np.array([0.3, -0.5]))
        angles[method] = np.degrees(obs[4])
        env.close()
    assert abs(angles["surface"] + 90.0) < 2.5, angles
    assert abs(angles["radial"] + 90.0) > 4.0, angles


def test_recording_option_writes_each_episode_to_a_rerun_file(tmp_path):
    """gymnasium.make(..., recording=FILE.rrd) logs normal force, target, K, S_v and the contact point."""
    import subprocess

    from conftest import rerun_cli

    path = tmp_path / "episodes.rrd"
    env = gym.make("hapticsim/FingerExplore-v0", object="bulb", max_steps=30, recording=str(path))
    for seed in (0, 1):
        env.reset(seed=seed)
        for _ in range(30):
            *_, terminated, truncated, _ = env.step(np.array([0.3, -0.5]))
            if terminated or truncated:
                break
    env.close()
    assert path.stat().st_size > 5_000
    rerun = rerun_cli()
    if rerun is None:
        return
    printed = subprocess.run([rerun, "rrd", "print", "-v", str(path)], capture_output=True, text=True)
    assert printed.returncode == 0, printed.stderr
    for episode in (0, 1):
        for signal in ("normal_force_n", "target_force_n", "k", "step_mm", "contact_position_mm/x_O",
                       "contact_position_mm/y_O"):
            assert f"finger/episode_{episode}/{signal}" in printed.stdout


def test_no_recording_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    env = FingerExploreEnv(**FAST)
    env.reset(seed=0)
    env.step(np.array([0.3, -0.5]))
    env.close()
    assert not env.recording.enabled and list(tmp_path.iterdir()) == []


def test_info_has_the_applied_command_and_truth_only_from_the_sim_truth(env):
    _, info = env.reset(seed=2)
    _, _, _, _, info = env.step(np.array([0.2, 0.0]))
    plant = env.unwrapped.plant
    low, high = plant.joint_low, plant.joint_high
    assert np.all(low <= info["joint_cmd_rad"]) and np.all(info["joint_cmd_rad"] <= high)
    np.testing.assert_array_equal(info["joint_cmd_rad"], plant.command.joint_ref_rad)
    assert info["stage_pos_m"].shape == (3,) and info["true_contact_force_n"] >= 0.0


def test_plant_conforms_to_the_plant_protocol_and_apply_returns_the_clamped_command():
    from hapticsim.plant import Plant
    from hapticsim.systems.finger.frames import FingerCommand

    plant = FingerMujocoPlant("smooth_plate")
    assert isinstance(plant, Plant)
    frame = plant.reset(seed=0)
    assert isinstance(frame, FingerFrame) and frame.faults == ()
    with pytest.raises(ValueError):
        frame.force_n[0] = 1.0  # frames are read-only
    applied = plant.apply(FingerCommand(np.array([10.0, -10.0])))
    np.testing.assert_array_equal(applied.joint_ref_rad, [plant.joint_high[0], plant.joint_low[1]])
    np.testing.assert_array_equal(plant.command.joint_ref_rad, applied.joint_ref_rad)
    with pytest.raises(TypeError, match="FingerCommand"):
        plant.apply(np.zeros(2))
    with pytest.raises(ValueError, match="NaN"):
        FingerCommand(np.array([0.0, np.nan]))
    plant.step()
    assert plant.status().healthy and plant.status().warnings == 0
    with pytest.raises(ValueError, match="valid: hover, touch"):
        FingerStart(keyframe="above")


def test_sim_truth_agrees_with_the_contact_probe_and_the_encoders():
    """The truth's contact force is MuJoCo's tip contact force; its joints are the frame's."""
    from hapticsim.controllers.exploration import ExplorationController
    from hapticsim.systems.finger.task import ExplorationTask

    plant = FingerMujocoPlant("smooth_plate")
    task = ExplorationTask(plant)
    state, _ = task.reset(seed=0)
    controller = ExplorationController(task.controller_params)
    for _ in range(50):
        state = task.tick(controller(state.reading())).state
    contact, tip = plant.truth.contact(), plant.truth.tip_contact()
    assert contact.in_contact and tip is not None and tip.count >= 1
    assert np.linalg.norm(contact.contact_force_world_n) == pytest.approx(np.linalg.norm(tip.force_tip_n), rel=1e-9)
    assert tip.normal_force_n == pytest.approx(state.normal_force_n, abs=0.05)  # ICS on the noisy F/T
    # the encoders are sampled at the start of the last 2 ms physics step: one step of motion behind qpos
    lag = np.abs(plant.truth.joint_pos_rad() - state.frame.joint_pos_rad)
    assert np.all(lag <= 1.5 * np.abs(state.frame.joint_vel_rad_s) * plant.truth.model.opt.timestep + 1e-9), lag
    np.testing.assert_allclose(plant.truth.true_wrench()[0], state.frame.force_n, atol=0.02)
