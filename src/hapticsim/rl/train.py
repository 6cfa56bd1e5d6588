"""`hapticsim train rl`: PPO / SAC / TD3 (stable-baselines3) on a hapticsim env.

Files in ``--out DIR``:

- ``policy.npz`` + ``policy.json``: the best actor so far, pickle-free (`controllers.policy`),
  rewritten at every new best evaluation; what the benches load.
- ``best_model.zip`` + ``best_vecnormalize.pkl``: the same as SB3 files.
- ``checkpoint.zip`` + ``checkpoint_vecnormalize.pkl`` + ``train_state.json``: the latest
  checkpoint, which ``--resume`` continues (also written on Ctrl-C).
- ``learning_curve.png``: evaluation reward against timesteps, with the random policy's.

SB3's zip and pkl files hold pickled Python objects: they are trusted-only, loaded by
``--resume`` from the ``--out`` the user names and by nothing else.

Evaluation: every ``eval_freq`` timesteps, ``eval_episodes`` deterministic episodes on the
held-out seeds ``EVAL_SEED0 + i`` (above the 0 .. 2^31 - 1 range that training episodes
draw from, and away from the benches' seeds 0 .. N-1), with the observation statistics
frozen; the best mean is kept. A uniform random policy is evaluated once on the same seeds.
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

from hapticsim.errors import ConfigError
from hapticsim.registry import ENV_ENTRY_POINTS, register_envs
from hapticsim.rl.export import export_policy
from hapticsim.rl.presets import preset_for
from hapticsim.rl.wrappers import PolicyView

ALGOS = ("ppo", "sac", "td3")
EVAL_SEED0 = 2**31
STATE_FILE = "train_state.json"


@dataclass(frozen=True)
class TrainRlConfig:
    """One training run (all of it is stored in ``train_state.json`` and the metadata).

    Attributes:
        env_id: a registered hapticsim env ("hapticsim/AR10Tripod-v0", ...).
        algo: "ppo" | "sac" | "td3".
        timesteps: total environment steps (over all envs).
        n_envs: parallel envs (SubprocVecEnv when > 1).
        seed: seed of the model and of the training envs (env k starts at seed + k).
        env_kwargs: passed to `gymnasium.make` over the preset's defaults.
        algo_kwargs: passed to the SB3 algorithm (e.g. n_steps, batch_size); {}: SB3's defaults.
        view: "controller" (what the bench adapter supplies, `rl.presets`) or "full".
        eval_freq: timesteps between evaluations; eval_episodes: episodes per evaluation.
        checkpoint_freq: timesteps between checkpoints.
        normalize: VecNormalize observations and rewards (statistics saved with the model).
        max_wall_s: stop (as if finished) once training has run this long [s], None: no
            limit; the metadata records the timesteps reached, which ``--timesteps`` then
            reproduces without the limit.
        torch_threads: torch's intra-op threads (1: the small MLPs gain nothing from more
            and the env steps compete with them on a shared machine).
        command: the command line, for the metadata.
    """

    env_id: str
    algo: str = "ppo"
    timesteps: int = 100_000
    n_envs: int = 1
    seed: int = 0
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    view: str = "controller"
    eval_freq: int = 10_000
    eval_episodes: int = 3
    checkpoint_freq: int = 10_000
    normalize: bool = True
    max_wall_s: float | None = None
    torch_threads: int = 1
    command: str = ""

    def __post_init__(self) -> None:
        if self.env_id not in ENV_ENTRY_POINTS:
            raise ConfigError(f"unknown env {self.env_id!r}; valid: {', '.join(ENV_ENTRY_POINTS)}")
        if self.algo not in ALGOS:
            raise ConfigError(f"unknown --algo {self.algo!r}; valid: {', '.join(ALGOS)}")
        for name in ("timesteps", "n_envs", "eval_freq", "eval_episodes", "checkpoint_freq"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"{name} must be an int >= 1, got {value!r}")
        if self.max_wall_s is not None and not (math.isfinite(self.max_wall_s) and self.max_wall_s > 0):
            raise ConfigError(f"the wall-time limit must be > 0 s, got {self.max_wall_s!r}")

    def comparable(self) -> dict[str, Any]:
        """The fields a resumed run must share with the stored one."""
        return {k: v for k, v in asdict(self).items() if k in ("env_id", "algo", "n_envs", "seed", "env_kwargs",
                                                                 "algo_kwargs", "view", "normalize")}


def make_env(env_id: str, env_kwargs: dict[str, Any], obs_indices, fixed_actions) -> gym.Env:
    """One env of the run: `gymnasium.make(env_id, **env_kwargs)` seen through `PolicyView`."""
    from stable_baselines3.common.monitor import Monitor  # SB3 is imported by training only (start-up)

    register_envs()
    return Monitor(PolicyView(gym.make(env_id, **env_kwargs), obs_indices, fixed_actions))


def evaluate(act: Callable[[np.ndarray], np.ndarray], env: gym.Env, episodes: int) -> np.ndarray:
    """Returns of `episodes` episodes on the held-out seeds EVAL_SEED0 + i."""
    returns = np.zeros(episodes)
    for i in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED0 + i)
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(act(obs))
            returns[i] += float(reward)
            done = terminated or truncated
    return returns


def random_actor(env: gym.Env, seed: int) -> Callable[[np.ndarray], np.ndarray]:
    rng = np.random.default_rng(seed)
    shape = env.action_space.shape
    return lambda obs: rng.uniform(-1.0, 1.0, shape).astype(np.float32)


def _atomic_json(path: Path, data: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=float) + "\n")
    os.replace(tmp, path)


def plot_learning_curve(history: list[dict], random_mean: float | None, path: Path, title: str) -> None:
    """Evaluation mean +- SD against timesteps (and the random policy's mean) as a PNG."""
    import matplotlib  # optional at import time: only the end of a run draws

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    if history:
        t = np.array([h["timesteps"] for h in history])
        m = np.array([h["mean"] for h in history])
        s = np.array([h["sd"] for h in history])
        ax.plot(t, m, marker="o", label="policy (deterministic)")
        ax.fill_between(t, m - s, m + s, alpha=0.25)
    if random_mean is not None:
        ax.axhline(random_mean, color="gray", linestyle="--", label="random policy")
    ax.set_xlabel("timesteps")
    ax.set_ylabel("evaluation return (held-out seeds)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


class _Run:
    """State of one training run: envs, model, evaluation history, files."""

    def __init__(self, config: TrainRlConfig, out: Path, resume: bool, progress: bool) -> None:
        self.config, self.out, self.progress = config, out, progress
        preset = preset_for(config.env_id, config.env_kwargs, config.view)
        self.preset = preset
        self.env_kwargs = preset.env_kwargs
        self.state: dict[str, Any] = {"config": asdict(config), "timesteps": 0, "wall_s": 0.0, "history": [],
                                      "best": None, "random": None}
        if resume:
            state_file = out / STATE_FILE
            if not (out / "checkpoint.zip").is_file() or not state_file.is_file():
                raise ConfigError(f"--resume: {str(out)!r} holds no checkpoint.zip and {STATE_FILE}")
            stored = json.loads(state_file.read_text())
            stored_cfg = TrainRlConfig(**stored["config"])
            if stored_cfg.comparable() != config.comparable():
                diff = {k: (v, config.comparable()[k]) for k, v in stored_cfg.comparable().items()
                        if config.comparable()[k] != v}
                raise ConfigError(f"--resume: the options differ from the stored run's (stored, given): {diff}")
            self.state = {**stored, "config": asdict(config)}
        elif (out / "checkpoint.zip").exists():
            raise ConfigError(f"{str(out)!r} already holds a run (checkpoint.zip): pass --resume or choose another --out")

    def build(self, resume: bool):
        from stable_baselines3 import PPO, SAC, TD3  # SB3 + torch: imported by training only (start-up cost)
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

        import torch  # with SB3, training only

        cfg = self.config
        torch.set_num_threads(cfg.torch_threads)
        factory = functools.partial(make_env, cfg.env_id, self.env_kwargs, self.preset.obs_indices,
                                    self.preset.fixed_actions)
        venv = SubprocVecEnv([factory] * cfg.n_envs) if cfg.n_envs > 1 else DummyVecEnv([factory])
        venv.seed(cfg.seed)
        algo = {"ppo": PPO, "sac": SAC, "td3": TD3}[cfg.algo]
        if resume:
            if cfg.normalize:
                venv = VecNormalize.load(str(self.out / "checkpoint_vecnormalize.pkl"), venv)
            model = algo.load(self.out / "checkpoint.zip", env=venv, device="cpu")  # trusted: the user's --out
        else:
            if cfg.normalize:
                venv = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=10.0)
            try:
                model = algo("MlpPolicy", venv, seed=cfg.seed, device="cpu", verbose=0, **cfg.algo_kwargs)
            except TypeError as exc:
                raise ConfigError(f"--algo-kwargs: {exc}") from None
        self.venv, self.model = venv, model
        self.vecnorm = venv if cfg.normalize else None
        self.eval_env = make_env(cfg.env_id, self.env_kwargs, self.preset.obs_indices, self.preset.fixed_actions)

    def actor(self) -> Callable[[np.ndarray], np.ndarray]:
        def act(obs):
            x = obs if self.vecnorm is None else self.vecnorm.normalize_obs(obs)
            return self.model.predict(x, deterministic=True)[0]
        return act

    def metadata(self) -> dict[str, Any]:
        cfg = self.config
        return {"env_id": cfg.env_id, "env_kwargs": self.env_kwargs, "view": cfg.view,
                "obs_indices": list(self.preset.obs_indices or range(self.eval_env.observation_space.shape[0])),
                "fixed_actions": {str(k): v for k, v in self.preset.fixed_actions.items()},
                **self.preset.metadata,
                "observation_space": {"low": self.eval_env.observation_space.low.tolist(),
                                      "high": self.eval_env.observation_space.high.tolist()},
                "action_space": {"low": self.eval_env.action_space.low.tolist(),
                                 "high": self.eval_env.action_space.high.tolist()},
                "training": {"command": cfg.command, "algo": cfg.algo, "seed": cfg.seed, "n_envs": cfg.n_envs,
                             "timesteps": self.state["timesteps"], "wall_s": round(self.state["wall_s"], 1),
                             "eval_seeds": [EVAL_SEED0 + i for i in range(cfg.eval_episodes)],
                             "best_eval": self.state["best"], "random_eval": self.state["random"],
                             "history": self.state["history"]}}

    def save_checkpoint(self) -> None:
        self.model.save(self.out / "checkpoint.zip")
        if self.vecnorm is not None:
            self.vecnorm.save(str(self.out / "checkpoint_vecnormalize.pkl"))
        _atomic_json(self.out / STATE_FILE, self.state)

    def evaluate_now(self, timesteps: int) -> dict[str, float]:
        returns = evaluate(self.actor(), self.eval_env, self.config.eval_episodes)
        entry = {"timesteps": int(timesteps), "wall_s": round(self.state["wall_s"], 1),
                 "mean": float(returns.mean()), "sd": float(returns.std(ddof=1)) if len(returns) > 1 else 0.0}
        self.state["history"].append(entry)
        best = self.state["best"]
        if best is None or entry["mean"] > best["mean"]:
            self.state["best"] = entry
            self.model.save(self.out / "best_model.zip")
            if self.vecnorm is not None:
                self.vecnorm.save(str(self.out / "best_vecnormalize.pkl"))
            sample = np.stack([self.eval_env.observation_space.sample() for _ in range(16)])
            export_policy(self.model, self.vecnorm, self.out, self.metadata(), check_obs=sample)
        return entry


def train_rl(config: TrainRlConfig, out: str | Path, resume: bool = False, progress: bool = True,
             report: Callable[[str], None] = print) -> dict[str, Any]:
    """Train (or resume) a run into `out` (see the module docstring); returns the final state.

    KeyboardInterrupt: a checkpoint is written first, then it propagates.
    """
    from stable_baselines3.common.callbacks import BaseCallback  # SB3: training only (start-up cost)
    from tqdm import tqdm

    out = Path(out)
    if not out.parent.is_dir():
        raise ConfigError(f"--out {str(out)!r}: folder {str(out.parent)!r} does not exist")
    out.mkdir(exist_ok=True)
    run = _Run(config, out, resume, progress)
    run.build(resume)
    if run.state["random"] is None:
        rand = evaluate(random_actor(run.eval_env, config.seed), run.eval_env, config.eval_episodes)
        run.state["random"] = {"mean": float(rand.mean()), "sd": float(rand.std(ddof=1)) if len(rand) > 1 else 0.0}
        report(f"random policy on the eval seeds: {run.state['random']['mean']:.2f} "
               f"+- {run.state['random']['sd']:.2f}")
    done = int(run.state["timesteps"])
    remaining = config.timesteps - done
    bar = tqdm(total=config.timesteps, initial=done, unit="step", disable=not progress, dynamic_ncols=True)

    class Hook(BaseCallback):
        def _on_training_start(self) -> None:
            self.last_eval = self.last_ckpt = self.num_timesteps
            self.clock = time.perf_counter()

        def _tick_wall(self) -> None:
            now = time.perf_counter()
            run.state["wall_s"] += now - self.clock
            self.clock = now

        def _on_step(self) -> bool:
            bar.update(self.model.n_envs)
            run.state["timesteps"] = int(self.num_timesteps)
            if config.max_wall_s is not None and \
                    run.state["wall_s"] + time.perf_counter() - self.clock >= config.max_wall_s:
                report(f"\nwall-time limit {config.max_wall_s:g} s reached at {self.num_timesteps} timesteps")
                return False
            if self.num_timesteps - self.last_eval >= config.eval_freq:
                self.last_eval = self.num_timesteps
                self._tick_wall()
                entry = run.evaluate_now(self.num_timesteps)
                bar.set_postfix(eval=f"{entry['mean']:.1f}", best=f"{run.state['best']['mean']:.1f}")
            if self.num_timesteps - self.last_ckpt >= config.checkpoint_freq:
                self.last_ckpt = self.num_timesteps
                self._tick_wall()
                run.save_checkpoint()
            return True

    hook = Hook()
    try:
        if remaining > 0:
            run.model.learn(total_timesteps=remaining, callback=hook, reset_num_timesteps=not resume,
                            progress_bar=False)
        hook._tick_wall()
        run.state["timesteps"] = int(run.model.num_timesteps)
        last = run.state["history"][-1]["timesteps"] if run.state["history"] else -1
        if last != run.state["timesteps"]:
            entry = run.evaluate_now(run.state["timesteps"])
            bar.set_postfix(eval=f"{entry['mean']:.1f}", best=f"{run.state['best']['mean']:.1f}")
    except KeyboardInterrupt:
        if hasattr(hook, "clock"):
            hook._tick_wall()
        run.save_checkpoint()
        raise
    finally:
        bar.close()
        run.venv.close()
    run.save_checkpoint()
    best = run.state["best"]
    # the metadata's training record: rewrite it with the final history (weights: the best's)
    meta_file = out / "policy.json"
    meta = json.loads(meta_file.read_text())
    meta["training"] = run.metadata()["training"]
    _atomic_json(meta_file, meta)
    plot_learning_curve(run.state["history"], run.state["random"]["mean"], out / "learning_curve.png",
                        f"{config.env_id} {config.algo} seed {config.seed}")
    report(f"best eval {best['mean']:.2f} +- {best['sd']:.2f} at {best['timesteps']} timesteps; random "
           f"{run.state['random']['mean']:.2f}; {run.state['timesteps']} timesteps in {run.state['wall_s']:.0f} s")
    return run.state
