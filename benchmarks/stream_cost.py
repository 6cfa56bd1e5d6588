"""What saving a stream costs the finger and the glove, as ratios measured in one run (shared machine).

For each system one trial is run without a stream and with it written to an .npz
(`hapticsim.replay`), each the best of `--repeats`; printed: the wall times, the ratio to
the run without a stream, the ticks and the file's size. Then the replay of that file with
the recorded controller (open loop on the recorded frames, no MuJoCo plant), and the
bench's replay trial (which also keeps the replayed stream and compares the commands).

  * finger: one exploration of Algorithm 2 (`protocol.explore`), bulb, 0.4 N, handheld
    stage, `--finger-steps` periods (default 1000 = 10 s at 100 Hz), reset's approach included;
  * glove: one assisted reach (`bench.run_assist_trial`), tripod, impairment 0.5, 3 s
    (60 ticks at 20 Hz); its predictor is trained once before timing.

Run: python benchmarks/stream_cost.py [--repeats 3] [--finger-steps 1000]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from hapticsim.bench.runner import make_trials
from hapticsim.replay import read_stream
from hapticsim.systems.finger.protocol import ExplorationSetup, explore
from hapticsim.systems.finger.replay_bench import run_finger_replay_trial
from hapticsim.systems.finger.task import ExplorationTask, ExplorationTaskParams
from hapticsim.systems.finger.stream import FingerReplayPlant
from hapticsim.systems.glove.bench import assist_case, run_assist_trial
from hapticsim.systems.glove.replay_bench import run_glove_replay_trial
from hapticsim.systems.glove.specs import AssistSpec
from timing import best_of


def finger(repeats: int, steps: int, tmp: Path) -> list[list[str]]:
    setup = ExplorationSetup(object="bulb", target_force_n=0.4, stage="handheld", max_steps=steps)
    path = tmp / "finger.npz"

    plain = best_of(repeats, lambda: explore(setup, 0))
    written = best_of(repeats, lambda: explore(setup, 0, stream_out=path))
    ticks = read_stream(path).n_ticks
    replay_task = lambda: ExplorationTask(FingerReplayPlant.from_file(path),  # noqa: E731
                                          ExplorationTaskParams(target_force_n=0.4), keep_stream=True)
    replayed = best_of(repeats, lambda: explore(setup, 0, task=replay_task()))
    trial = make_trials("finger", ["fuzzy"], [{"part": "replay", "recording": str(path)}], [0])[0]
    compared = best_of(repeats, lambda: run_finger_replay_trial(trial, False))
    kb = path.stat().st_size / 1024
    return [["finger", "sim, no stream", f"{plain:.3f}", "1.00", str(ticks), "-"],
            ["finger", "sim, stream written", f"{written:.3f}", f"{written / plain:.2f}", str(ticks), f"{kb:.0f}"],
            ["finger", "replay (recorded law, explore)", f"{replayed:.3f}", f"{replayed / plain:.2f}", str(ticks), "-"],
            ["finger", "bench replay trial (kept + compared)", f"{compared:.3f}", f"{compared / plain:.2f}",
             str(ticks), "-"]]


def glove(repeats: int, tmp: Path) -> list[list[str]]:
    case = assist_case("tripod", 0.5, 3.0, 10.0, 0, 2)
    trial = make_trials("glove", ["assisted"], [case], [0])[0]
    path = tmp / "glove.npz"
    run_assist_trial(trial, AssistSpec(True), False)  # trains and caches the predictor
    plain = best_of(repeats, lambda: run_assist_trial(trial, AssistSpec(True), False))
    written = best_of(repeats, lambda: run_assist_trial(trial, AssistSpec(True), False, stream_out=path))
    ticks = read_stream(path).n_ticks
    replay = make_trials("glove", ["assisted"], [{"part": "replay", "recording": str(path)}], [0])[0]
    compared = best_of(repeats, lambda: run_glove_replay_trial(replay, False))
    kb = path.stat().st_size / 1024
    return [["glove", "sim, no stream", f"{plain:.3f}", "1.00", str(ticks), "-"],
            ["glove", "sim, stream written", f"{written:.3f}", f"{written / plain:.2f}", str(ticks), f"{kb:.0f}"],
            ["glove", "bench replay trial (kept + compared)", f"{compared:.3f}", f"{compared / plain:.2f}",
             str(ticks), "-"]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--finger-steps", type=int, default=1000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rows = finger(args.repeats, args.finger_steps, Path(tmp)) + glove(args.repeats, Path(tmp))
    head = ["system", "run", "best wall [s]", "ratio", "ticks", "file [kB]"]
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    for row in [head] + rows:
        print("  ".join(str(c).ljust(w) for c, w in zip(row, widths)))


if __name__ == "__main__":
    main()
