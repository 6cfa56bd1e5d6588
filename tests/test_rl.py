"""RL baselines (issue 12): `hapticsim train rl`, the pickle-free policy files, and policies as
controllers in the three benches.

Training runs here are short (a few thousand steps on short episodes) and seeded, so
their numbers are the same on every run (SB3 + torch on CPU are deterministic per seed).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from hapticsim.cli import main
from hapticsim.controllers import make_force_controller
from hapticsim.controllers.policy import (AR10_CONTROLLER_OBS, FINGER_LAW_OBS, POLICY_FORMAT, NumpyPolicy,
                                          PolicyFileError, PolicyForceLaw, default_policy_dir)
from hapticsim.errors import ConfigError
from hapticsim.registry import register_envs
from hapticsim.rl.export import export_policy
from hapticsim.rl.presets import finger_step_action
from hapticsim.rl.train import EVAL_SEED0, TrainRlConfig, evaluate, make_env, train_rl
from hapticsim.rl.wrappers import PolicyView

FINGER_SHORT = {"max_steps": 100, "stage": "fixed", "object": "smooth_plate"}
SMALL_PPO = {"n_steps": 256, "batch_size": 64}


@pytest.fixture(scope="module")
def finger_run(tmp_path_factory) -> tuple[Path, dict]:
    """PPO, 3072 steps on 1 s finger explorations of the smooth plate (K learned, S_v fixed)."""
    out = tmp_path_factory.mktemp("rl") / "finger"
    config = TrainRlConfig(env_id="hapticsim/FingerExplore-v0", timesteps=3072, seed=0, env_kwargs=FINGER_SHORT,
                           eval_freq=10**9, eval_episodes=3, checkpoint_freq=10**9, algo_kwargs=SMALL_PPO)
    return out, train_rl(config, out, progress=False, report=lambda _: None)


@pytest.fixture(scope="module")
def ar10_policy(tmp_path_factory) -> Path:
    """A barely trained AR10 force-controller policy (one 128-step PPO update, 1 s rounds)."""
    out = tmp_path_factory.mktemp("rl") / "ar10"
    config = TrainRlConfig(env_id="hapticsim/AR10Tripod-v0", timesteps=128, seed=0,
                           env_kwargs={"round_duration_s": 1.0, "object": "sphere"}, eval_freq=10**9,
                           eval_episodes=1, checkpoint_freq=10**9, algo_kwargs={"n_steps": 128, "batch_size": 64})
    train_rl(config, out, progress=False, report=lambda _: None)
    return out


def _copy_policy(src: Path, dst: Path) -> Path:
    dst.mkdir(parents=True, exist_ok=True)
    for name in ("policy.npz", "policy.json"):
        shutil.copy(src / name, dst / name)
    return dst


# ----- learning ------------------------------------------------------------------------------
def test_short_ppo_run_beats_a_random_policy_by_a_stated_margin(finger_run):
    """3072 PPO steps: the deterministic policy's return on the held-out seeds beats the uniform
    random policy's by at least 10 (0.1 N of mean |F_N - F_d| over the 100 periods); measured
    with this seed: about -23 against -47."""
    out, state = finger_run
    assert state["timesteps"] == 3072
    assert state["best"]["mean"] > state["random"]["mean"] + 10.0
    # the exported numpy actor, alone, on the same held-out seeds, beats random by the same margin
    policy = NumpyPolicy.load(out, "hapticsim/FingerExplore-v0", FINGER_LAW_OBS, 1)
    meta = policy.metadata
    env = make_env(meta["env_id"], meta["env_kwargs"], meta["obs_indices"],
                   {int(k): v for k, v in meta["fixed_actions"].items()})
    returns = evaluate(policy, env, 3)
    assert returns.mean() > state["random"]["mean"] + 10.0
    assert meta["training"]["eval_seeds"] == [EVAL_SEED0 + i for i in range(3)]
    assert meta["fixed_actions"] == {"1": pytest.approx(finger_step_action(0.45))}
    for name in ("learning_curve.png", "checkpoint.zip", "best_model.zip", "train_state.json"):
        assert (out / name).is_file(), name


def test_numpy_actor_equals_sb3_predict_for_ppo_sac_td3(tmp_path):
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    register_envs()
    rng = np.random.default_rng(0)
    for algo in (PPO, SAC, TD3):
        venv = VecNormalize(DummyVecEnv([lambda: PolicyView(gym.make("hapticsim/RMLGlove-v0", episode_s=0.2))]))
        venv.obs_rms.mean = rng.normal(size=10)
        venv.obs_rms.var = rng.uniform(0.5, 2.0, size=10)
        model = algo("MlpPolicy", venv, seed=1, device="cpu")
        obs = rng.uniform(-1, 1, size=(32, 10)).astype(np.float32)
        meta = {"env_id": "hapticsim/RMLGlove-v0", "obs_indices": list(range(10))}
        policy = export_policy(model, venv, tmp_path, meta)
        expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
        ours = np.stack([policy(o) for o in obs])
        np.testing.assert_allclose(ours, expected, atol=1e-5, err_msg=algo.__name__)
        assert policy.metadata["algo"] == algo.__name__.lower()
        venv.close()


def test_policy_view_passes_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    register_envs()
    env = PolicyView(gym.make("hapticsim/FingerExplore-v0", max_steps=20).unwrapped, FINGER_LAW_OBS, {1: -0.5})
    check_env(env, skip_render_check=True)
    assert env.observation_space.shape == (3,) and env.action_space.shape == (1,)
    assert env.full_action(np.array([0.25]))[1] == pytest.approx(-0.5)


# ----- checkpoints and resume ---------------------------------------------------------------
def test_resume_continues_the_checkpoint_and_refuses_other_options(tmp_path):
    config = TrainRlConfig(env_id="hapticsim/RMLGlove-v0", timesteps=128, seed=3, env_kwargs={"episode_s": 0.5},
                           eval_freq=64, eval_episodes=1, checkpoint_freq=64,
                           algo_kwargs={"n_steps": 64, "batch_size": 32})
    out = tmp_path / "run"
    train_rl(config, out, progress=False, report=lambda _: None)
    with pytest.raises(ConfigError, match="pass --resume"):
        train_rl(config, out, progress=False, report=lambda _: None)
    longer = TrainRlConfig(**{**config.__dict__, "timesteps": 256})
    state = train_rl(longer, out, resume=True, progress=False, report=lambda _: None)
    assert state["timesteps"] == 256
    assert [h["timesteps"] for h in state["history"]] == [64, 128, 192, 256]
    other = TrainRlConfig(**{**config.__dict__, "seed": 4, "timesteps": 512})
    with pytest.raises(ConfigError, match="differ from the stored run"):
        train_rl(other, out, resume=True, progress=False, report=lambda _: None)
    with pytest.raises(ConfigError, match="holds no checkpoint"):
        train_rl(config, tmp_path / "empty", resume=True, progress=False, report=lambda _: None)


def test_interrupted_run_keeps_a_checkpoint_that_resume_finishes(tmp_path, monkeypatch):
    from hapticsim.rl import train as train_module

    config = TrainRlConfig(env_id="hapticsim/RMLGlove-v0", timesteps=192, seed=5, env_kwargs={"episode_s": 0.5},
                           eval_freq=64, eval_episodes=1, checkpoint_freq=10**9,
                           algo_kwargs={"n_steps": 64, "batch_size": 32})
    calls = {"n": 0}
    real = train_module._Run.evaluate_now

    def interrupt_second(self, timesteps):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(self, timesteps)

    monkeypatch.setattr(train_module._Run, "evaluate_now", interrupt_second)
    with pytest.raises(KeyboardInterrupt):
        train_rl(config, tmp_path / "run", progress=False, report=lambda _: None)
    stored = json.loads((tmp_path / "run" / "train_state.json").read_text())
    assert stored["timesteps"] == 128 and len(stored["history"]) == 1
    monkeypatch.setattr(train_module._Run, "evaluate_now", real)
    state = train_rl(config, tmp_path / "run", resume=True, progress=False, report=lambda _: None)
    assert state["timesteps"] == 192


# ----- policies in the benches --------------------------------------------------------------
def test_saved_ar10_policy_runs_in_bench_ar10(ar10_policy, capsys):
    code = main(["bench", "ar10", "--controllers", f"fuzzy,rl:{ar10_policy}", "--objects", "sphere", "--users",
                 "typical", "--seeds", "1", "--duration", "1", "--jobs", "1", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0, out
    rows = [line for line in out.splitlines() if line.startswith(f"| rl:{ar10_policy} ")]
    assert rows, out  # (a policy this short-trained may drop the sphere: its RMSE cell is then "-")


def test_ar10_policy_controller_sees_what_the_env_observes(ar10_policy):
    """At every call (grasp phase included) the adapter's observation equals AR10Tripod-v0's
    entries 0-6 built from the task's last record: F_ref, |f_i| and the task's 5 Hz rates."""
    from hapticsim.systems.ar10.task import Ar10TaskParams, Ar10TripodTask

    task = Ar10TripodTask("sphere", controller=f"rl:{ar10_policy}", params=Ar10TaskParams(round_duration_s=0.5))
    policy, seen = task.controller.policy, []

    def spy(obs):
        record = task.last
        env_obs = np.concatenate([[task.force_ref_n], record.frame.force_magnitude_n, record.rate_n_per_s])
        seen.append((np.asarray(obs, dtype=np.float64), np.clip(env_obs, -100, 100)))
        return policy(obs)

    task.controller.policy = spy
    task.reset(seed=3)
    for _ in range(10):
        task.step()
    assert len(seen) > 50
    for obs, env_obs in seen:
        np.testing.assert_allclose(obs, env_obs.astype(np.float32), rtol=1e-6, atol=1e-5)


def _linear_policy(directory: Path, env_id: str, obs_indices: list[int], weights: np.ndarray, **meta) -> Path:
    """A hand-written one-layer policy file in the `controllers.policy` format."""
    directory.mkdir(parents=True, exist_ok=True)
    n_obs, n_act = weights.shape
    np.savez(directory / "policy.npz", w0=weights, b0=np.zeros(n_act), obs_mean=np.zeros(n_obs),
             obs_var=np.ones(n_obs))
    (directory / "policy.json").write_text(json.dumps({
        "format": POLICY_FORMAT, "env_id": env_id, "obs_indices": obs_indices, "obs_dim": n_obs,
        "action_dim": n_act, "activation": "tanh", "output": "clip", "clip_obs": 1e9, "epsilon": 0.0, **meta}))
    return directory


def test_finger_policy_law_is_a_p_law_when_written_as_one(tmp_path):
    """A linear policy a = -2 eps (obs 0, 2, 3) gives K = -2 (F_N - F_d), clipped to [-1, 1]."""
    d = _linear_policy(tmp_path / "p", "hapticsim/FingerExplore-v0", FINGER_LAW_OBS,
                       np.array([[0.0], [-2.0], [0.0]]), k_max=1.0)
    law = PolicyForceLaw.from_dir(d)
    assert law(0.5, 0.6) == pytest.approx(0.2, abs=1e-6)
    assert law(0.0, 0.6) == pytest.approx(1.0)
    assert law(1.6, 0.6) == pytest.approx(-1.0)


def test_finger_and_glove_benches_run_policies(tmp_path, capsys):
    finger = _linear_policy(tmp_path / "finger", "hapticsim/FingerExplore-v0", FINGER_LAW_OBS,
                            np.array([[0.0], [-2.0], [0.0]]), k_max=1.0)
    code = main(["bench", "finger", "--parts", "fig5", "--pid-grid", "2/4/0", "--fig5-seeds", "1", "--max-steps",
                 "150", "--rl", f"rl:{finger}", "--jobs", "1", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert any(line.startswith(f"| rl:{finger} ") for line in out.splitlines()), out
    glove = _linear_policy(tmp_path / "glove", "hapticsim/RMLGlove-v0", list(range(15)), np.zeros((15, 5)),
                           env_kwargs={"observe_prediction": True})
    code = main(["bench", "glove", "--parts", "assist", "--grasps", "tripod", "--impairments", "0.5", "--seeds", "1",
                 "--episode", "0.5", "--rl", f"rl:{glove}", "--no-figures", "--jobs", "1", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert any(f"| rl:{glove} " in line for line in out.splitlines()), out


# ----- bad policy files ---------------------------------------------------------------------
def _bench_ar10(spec: str) -> list[str]:
    return ["bench", "ar10", "--controllers", spec, "--objects", "sphere", "--users", "typical", "--seeds", "1",
            "--duration", "1", "--jobs", "1", "--no-progress"]


def test_bad_policy_files_give_one_line_naming_file_and_mismatch(ar10_policy, finger_run, tmp_path, capsys):
    finger_dir, _ = finger_run
    corrupt = _copy_policy(ar10_policy, tmp_path / "corrupt")
    data = (corrupt / "policy.npz").read_bytes()
    (corrupt / "policy.npz").write_bytes(data[: len(data) // 2])
    wrong_size = _copy_policy(ar10_policy, tmp_path / "wrong_size")
    meta = json.loads((wrong_size / "policy.json").read_text())
    arrays = dict(np.load(wrong_size / "policy.npz"))
    arrays["w0"], arrays["obs_mean"], arrays["obs_var"] = arrays["w0"][:5], arrays["obs_mean"][:5], arrays["obs_var"][:5]
    np.savez(wrong_size / "policy.npz", **arrays)
    (wrong_size / "policy.json").write_text(json.dumps({**meta, "obs_dim": 5, "obs_indices": [0, 1, 2, 3, 4]}))
    cases = {
        corrupt: ["policy.npz", "unreadable"],
        wrong_size: ["policy.json", "observation entries [0, 1, 2, 3, 4]", "supplies [0, 1, 2, 3, 4, 5, 6]"],
        finger_dir: ["policy.json", "'hapticsim/FingerExplore-v0'", "not 'hapticsim/AR10Tripod-v0'"],
        tmp_path / "absent": ["does not exist"],
    }
    for directory, fragments in cases.items():
        code = main(_bench_ar10(f"rl:{directory}"))
        err = capsys.readouterr().err
        assert code == 2, directory
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("hapticsim: error:"), err
        for fragment in fragments:
            assert fragment in lines[0], (fragment, lines[0])
        assert str(directory) in lines[0]


def test_sb3_zip_files_are_never_loaded_by_the_benches(ar10_policy, tmp_path, capsys, monkeypatch):
    """A folder with only SB3 zips is refused with a pointer to the export; with both, the bench
    reads the npz and no SB3 loader is ever called."""
    from stable_baselines3.common.base_class import BaseAlgorithm

    def forbidden(*args, **kwargs):
        raise AssertionError("an SB3 zip was loaded")

    monkeypatch.setattr(BaseAlgorithm, "load", classmethod(forbidden))
    zips = tmp_path / "zips"
    zips.mkdir()
    shutil.copy(ar10_policy / "best_model.zip", zips / "best_model.zip")
    code = main(_bench_ar10(f"rl:{zips}"))
    err = capsys.readouterr().err
    assert code == 2 and "SB3 zip files (best_model.zip)" in err and "pickled" in err, err
    assert main(_bench_ar10(f"rl:{ar10_policy}")) == 0
    capsys.readouterr()


def test_train_options_of_the_other_target_are_refused(capsys):
    assert main(["train", "nn", "--timesteps", "10"]) == 2
    assert "--timesteps: options of `train rl`" in capsys.readouterr().err
    assert main(["train", "rl", "--env", "hapticsim/Nope-v0", "--out", "x"]) == 2
    assert "unknown env 'hapticsim/Nope-v0'" in capsys.readouterr().err
    assert main(["train", "rl", "--env", "hapticsim/RMLGlove-v0", "--out", "x", "--env-kwargs", "nokey"]) == 2
    assert "expected KEY=VALUE" in capsys.readouterr().err


def test_shipped_policies_load_for_their_controllers():
    """The packaged defaults exist and fit the adapters (`--controllers rl` after install)."""
    from hapticsim.systems.glove.policy_assist import GLOVE_ENV_ID, PolicyAssist

    make_force_controller("rl", 0.02)
    PolicyForceLaw.from_dir(default_policy_dir("hapticsim/FingerExplore-v0"))
    PolicyAssist.from_dir(default_policy_dir(GLOVE_ENV_ID), np.zeros(5), np.ones(5))
    for env in ("AR10Tripod-v0", "FingerExplore-v0", "RMLGlove-v0"):
        meta = json.loads((default_policy_dir(f"hapticsim/{env}") / "policy.json").read_text())
        assert meta["training"]["command"].startswith("hapticsim train rl")
        assert meta["training"]["best_eval"]["mean"] > meta["training"]["random_eval"]["mean"]
