"""The ``rl`` target of `hapticsim train` (its options and its command)."""

from __future__ import annotations

import argparse
import json
import shlex
import sys

from hapticsim.errors import EXIT_INTERRUPTED, ConfigError
from hapticsim.rl.train import ALGOS, TrainRlConfig, train_rl

#: train-rl options (dest -> default) that `hapticsim train nn` must not be given.
RL_OPTIONS = {"env": None, "algo": "ppo", "timesteps": None, "n_envs": 1, "env_kwargs": [], "algo_kwargs": [], "view": "controller",
              "eval_freq": None, "eval_episodes": 3, "max_minutes": None, "resume": False}


def add_train_rl_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("rl (stable-baselines3; see `hapticsim.rl.train`)")
    group.add_argument("--env", default=None, metavar="ID",
                       help="hapticsim/AR10Tripod-v0 | hapticsim/FingerExplore-v0 | hapticsim/RMLGlove-v0")
    group.add_argument("--algo", default="ppo", choices=ALGOS, help="default: ppo")
    group.add_argument("--timesteps", type=int, default=None, help="total env steps (default: 100000)")
    group.add_argument("--n-envs", type=int, default=1, help="parallel envs, SubprocVecEnv when > 1 (default: 1)")
    group.add_argument("--env-kwargs", action="append", default=[], metavar="KEY=VALUE",
                       help="env argument, repeatable; VALUE is JSON or a plain string (e.g. role=person)")
    group.add_argument("--algo-kwargs", action="append", default=[], metavar="KEY=VALUE",
                       help="SB3 algorithm argument, repeatable (e.g. n_steps=512); default: SB3's")
    group.add_argument("--view", default="controller", choices=("controller", "full"),
                       help="controller: what the system's bench adapter supplies (default); full: the whole env")
    group.add_argument("--eval-freq", type=int, default=None, help="timesteps between evaluations (default: 10000)")
    group.add_argument("--eval-episodes", type=int, default=3, help="held-out episodes per evaluation (default: 3)")
    group.add_argument("--max-minutes", type=float, default=None,
                       help="stop training after this many minutes of wall time (as if finished)")
    group.add_argument("--resume", action="store_true", help="continue the checkpoint in --out DIR")


def parse_env_kwargs(items: list[str], option: str = "--env-kwargs") -> dict:
    """``KEY=VALUE`` items to a dict; VALUE parsed as JSON, else kept as a string."""
    kwargs = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.isidentifier():
            raise ConfigError(f"{option} {item!r}: expected KEY=VALUE")
        try:
            parsed = json.loads(value)
        except ValueError:
            parsed = value
        kwargs[key] = tuple(parsed) if isinstance(parsed, list) else parsed
    return kwargs


def train_rl_command(args: argparse.Namespace) -> int:
    """`hapticsim train rl`: train into ``--out DIR``; Ctrl-C keeps a checkpoint (exit 130)."""
    if args.env is None or args.out is None:
        raise ConfigError("train rl needs --env ID and --out DIR")
    timesteps = 100_000 if args.timesteps is None else args.timesteps
    eval_freq = args.eval_freq or min(10_000, max(1, timesteps // 5))
    config = TrainRlConfig(env_id=args.env, algo=args.algo, timesteps=timesteps, n_envs=args.n_envs,
                           seed=args.seed, env_kwargs=parse_env_kwargs(args.env_kwargs),
                           algo_kwargs=parse_env_kwargs(args.algo_kwargs, "--algo-kwargs"), view=args.view,
                           eval_freq=eval_freq, eval_episodes=args.eval_episodes, checkpoint_freq=eval_freq,
                           max_wall_s=None if args.max_minutes is None else 60.0 * args.max_minutes,
                           command="hapticsim " + shlex.join(sys.argv[1:]) if sys.argv[1:2] == ["train"] else "")
    try:
        state = train_rl(config, args.out, resume=args.resume, progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"\nhapticsim: interrupted; checkpoint kept in {args.out} (continue with --resume)", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"policy: {args.out}/policy.npz, {args.out}/policy.json; curve: {args.out}/learning_curve.png")
    if args.rerun:
        from hapticsim.recording import Recorder, SignalBuffer

        buffer = SignalBuffer()
        for entry in state["history"]:
            buffer.add(entry["wall_s"], timesteps=entry["timesteps"], eval_mean=entry["mean"], eval_sd=entry["sd"],
                       random_mean=state["random"]["mean"])
        recorder = Recorder(args.rerun)
        try:
            recorder.send_buffer("train/rl", buffer)
        finally:
            recorder.close()
        print(f"rerun recording: {args.rerun}")
    return 0
