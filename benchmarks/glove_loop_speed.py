"""Cost of one tick of the glove's loop (predict -> assist -> plant, `GloveAssistLoop`), and of its parts.

    .venv/bin/python benchmarks/glove_loop_speed.py [--ticks 60] [--repeats 5]

Prints the best-of-``repeats`` time per 20 Hz tick of an assisted 3 s reach (60 ticks): the whole
tick, the plant's step alone (50 MuJoCo substeps with the wearer's torques each), the predictor's
update and the Eq. 22 command. The loop must stay well inside the 50 ms control period.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hapticsim.controllers.assist import AssistParams, ShiftingAuthorityAssist
from hapticsim.human.wearer import SimulatedWearer
from hapticsim.systems.glove.bench import one_blas_thread
from hapticsim.systems.glove.frames import GloveCommand
from hapticsim.systems.glove.loop import GloveAssistLoop
from hapticsim.systems.glove.plant import GloveMujocoPlant
from hapticsim.systems.glove.predictor import make_glove_predictor


def episode_times_s(ticks: int) -> dict[str, float]:
    """Total wall time [s] of each part over one reach of ``ticks`` ticks."""
    wearer = SimulatedWearer(0.5)
    plant = GloveMujocoPlant(hand=wearer)
    assist = ShiftingAuthorityAssist(AssistParams(), plant.ctrl_low, plant.ctrl_high)
    loop = GloveAssistLoop(plant, make_glove_predictor(), assist)
    rng = np.random.default_rng(0)
    frame = loop.reset(seed=0)
    wearer.start("tripod", plant.truth.mcp_rad(), rng=rng, start_time_s=frame.time_s)
    total = {"tick": 0.0, "plant.step": 0.0, "predictor.update": 0.0, "assist.command": 0.0}
    for _ in range(ticks):
        t0 = time.perf_counter()
        loop.step()
        total["tick"] += time.perf_counter() - t0
    # The parts on the same state, one at a time.
    loop.predictor.reset()
    for _ in range(ticks):
        t0 = time.perf_counter()
        blend = loop.assist_command()
        t1 = time.perf_counter()
        plant.apply(GloveCommand(blend.u))
        t2 = time.perf_counter()
        frame = plant.step()
        t3 = time.perf_counter()
        loop.predictor.update(frame.pot_sample_time_s, np.degrees(frame.mcp_rad))
        t4 = time.perf_counter()
        loop.frame = frame
        total["assist.command"] += t1 - t0
        total["plant.step"] += t3 - t2
        total["predictor.update"] += t4 - t3
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=60)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with one_blas_thread():
        runs = [episode_times_s(args.ticks) for _ in range(args.repeats)]
    print(f"glove loop, {args.ticks} ticks of 50 ms, best of {args.repeats} (ms per tick):")
    for part in runs[0]:
        best = min(r[part] for r in runs) / args.ticks * 1e3
        print(f"  {part:18s} {best:7.3f} ms  ({100 * best / 50.0:.1f} % of the period)")


if __name__ == "__main__":
    main()
