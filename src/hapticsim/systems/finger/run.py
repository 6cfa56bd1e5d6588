"""`hapticsim run finger`: one exploration of Algorithm 2 on the simulated finger, metrics as JSON.

The metrics are Algorithm 2's (mean, SD and MSE of the normal force with the rising
period left out, mean and SD of the exploration velocity; `protocol.explore`) plus the
path speed of Sec. 4.5 (`bench.path_velocity_mm_s`). `--figure` draws the normal force
against F_d and the contact point's trajectory in {O}; `--rerun` records every signal;
`--save-stream` writes the exploration's stream (`systems.finger.stream`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hapticsim.controllers.exploration import NORMAL_ANGLE_METHODS
from hapticsim.errors import ConfigError
from hapticsim.recording import Recorder
from hapticsim.systems.finger.bench import SIGNAL_LABELS, path_velocity_mm_s
from hapticsim.systems.finger.plant import FINGER_OBJECTS, STAGE_MODES
from hapticsim.systems.finger.protocol import ExplorationRun, ExplorationSetup, explore
from hapticsim.systems.finger.specs import FORCE_LAW_HELP, parse_force_law
from hapticsim.systems.finger.task import ExplorationTaskParams


class FingerRun:
    help = "one surface exploration of the 2-DoF finger at a target force (Algorithm 2)"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--object", default="smooth_plate",
                            help=f"one of {', '.join(FINGER_OBJECTS)} (default: smooth_plate)")
        parser.add_argument("--target", type=float, default=0.6, help="target normal force F_d [N] (default: 0.6)")
        parser.add_argument("--law", default="fuzzy", help=f"force law: {FORCE_LAW_HELP} (default: fuzzy)")
        speed = parser.add_mutually_exclusive_group()
        speed.add_argument("--step", type=float, default=0.45,
                           help="fixed step S_v [mm], open-loop velocity (default: 0.45)")
        speed.add_argument("--velocity", type=float, default=None,
                           help="target velocity v_d [mm/s] for the velocity PID of Algorithm 1 (instead of --step)")
        parser.add_argument("--stage", default="handheld",
                            help=f"object motion: {', '.join(STAGE_MODES)} (default: handheld, Sec. 4.1)")
        parser.add_argument("--seed", type=int, default=0)
        parser.add_argument("--max-steps", type=int, default=1000,
                            help="the longest exploration in 100 Hz periods (default: 1000 = 10 s)")
        parser.add_argument("--area", type=float, default=0.0,
                            help="which area of the object, as a stage offset [mm] (default: 0)")
        parser.add_argument("--normal-angle", default="radial",
                            help=f"theta_c of Table 2: {' | '.join(NORMAL_ANGLE_METHODS)} (default: radial)")
        parser.add_argument("--alpha-k", type=float, default=1.0,
                            help="FIS output scale alpha_k of Sec. 4.2 (default: 1)")
        parser.add_argument("--figure", default=None, metavar="FILE.png",
                            help="save the normal force against F_d and the contact trajectory")
        parser.add_argument("--save-stream", default=None, metavar="FILE.npz",
                            help="save the exploration's stream of frames, applied commands and loop signals "
                                 "(replay it with bench finger --backend replay --recording FILE.npz)")

    def setup(self, args: argparse.Namespace) -> ExplorationSetup:
        """The exploration the arguments ask for; ConfigError naming what is valid."""
        if args.object not in FINGER_OBJECTS:
            raise ConfigError(f"unknown object {args.object!r}; valid: {', '.join(FINGER_OBJECTS)}")
        if args.stage not in STAGE_MODES:
            raise ConfigError(f"unknown stage {args.stage!r}; valid: {', '.join(STAGE_MODES)}")
        if args.normal_angle not in NORMAL_ANGLE_METHODS:
            raise ConfigError(f"unknown normal angle {args.normal_angle!r}; valid: {', '.join(NORMAL_ANGLE_METHODS)}")
        if not 1 <= args.max_steps <= 100_000:
            raise ConfigError(f"--max-steps must be within 1..100000 periods, got {args.max_steps}")
        if not abs(args.area) <= 30.0:
            raise ConfigError(f"--area must be within -30..30 mm (the stage's travel), got {args.area}")
        self.law = parse_force_law(args.law)
        ExplorationTaskParams(target_force_n=args.target)  # checks F_d before the model loads
        return ExplorationSetup(object=args.object, target_force_n=args.target, stage=args.stage,
                                force_law=self.law.law, policy_dir=self.law.policy, step_mm=args.step,
                                target_velocity_mm_per_s=args.velocity,
                                area_x_mm=args.area, max_steps=args.max_steps, normal_angle=args.normal_angle,
                                alpha_k=args.alpha_k)

    def run(self, args: argparse.Namespace) -> int:
        setup = self.setup(args)
        run = explore(setup, args.seed, pid_gains=self.law.gains, want_signals=True, stream_out=args.save_stream,
                      provenance={"controller": str(self.law)})
        speed = f"v_d {setup.target_velocity_mm_per_s:g} mm/s" if setup.target_velocity_mm_per_s is not None \
            else f"S_v {setup.step_mm:g} mm"
        title = f"{self.law}, {speed}, {setup.object} at {setup.target_force_n:g} N, {setup.stage}, seed {args.seed}"
        metrics = {"trial": title, **run.metrics,
                   "path_velocity_mm_s": path_velocity_mm_s(run.signals["contact_position_mm"],
                                                            run.metrics["duration_s"])}
        print(json.dumps(metrics, indent=2))
        if args.save_stream:
            print(f"stream: {args.save_stream}")
        recorder = Recorder(args.rerun, spawn=args.rerun_spawn)
        recorder.send_signals(f"finger/{self.law}", run.time_s, run.signals, SIGNAL_LABELS)
        recorder.close()
        if args.rerun:
            print(f"rerun recording: {args.rerun}")
        if args.figure:
            print(f"figure: {plot_exploration(run, setup.target_force_n, title, args.figure)}")
        return 0


def plot_exploration(run: ExplorationRun, target_force_n: float, title: str, path: str | Path) -> Path:
    """Normal force against F_d over time (top) and the contact point's path in {O} (bottom)."""
    import matplotlib  # start-up cost: pyplot takes ~0.6 s to import, needed only for --figure

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5))
    top.plot(run.time_s, run.signals["normal_force_n"], color="tab:blue", lw=0.8, label="F_N (ICS)")
    top.axhline(target_force_n, color="k", ls="--", lw=0.8, label="F_d")
    top.set(xlabel="time [s]", ylabel="normal force [N]",
            title=f"{title}: SD {run.metrics['sd_force_n']:.3f} N, MSE {run.metrics['mse_n2']:.4f} N^2")
    top.title.set_fontsize(9)
    top.legend(fontsize=8)
    top.grid(alpha=0.3)
    p = run.signals["contact_position_mm"]
    bottom.plot(p[:, 0], p[:, 1], color="tab:orange", lw=0.8)
    bottom.set(xlabel="x_O [mm]", ylabel="y_O [mm]", title="contact point in {O}")
    bottom.title.set_fontsize(9)
    bottom.set_aspect("equal", adjustable="datalim")
    bottom.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


RUN = FingerRun()
