"""The small bench grids whose metrics the golden test pins (see test_golden.py).

Each grid is a `hapticsim bench <system>` command line, small enough to run in seconds,
that touches every trial kind of the system's bench. Regenerate the pinned metrics with
``python tests/golden/grids.py --write`` only when a change of the arithmetic is
intended, and say why in the commit.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).parent

GRIDS: dict[str, list[str]] = {
    "ar10": ["bench", "ar10", "--controllers", "heuristic,fuzzy,nn,pid", "--objects", "sphere,cube",
             "--users", "typical", "--duration", "3", "--seeds", "1"],
    "finger": ["bench", "finger", "--parts", "fidelity,table4,adaptive,fig5,table6",
               "--objects", "smooth_plate,bulb", "--targets", "0.4", "--explorations", "2",
               "--max-steps", "150", "--pid-grid", "4/4/0.02", "--fig5-seeds", "1",
               "--table6-objects", "sponge", "--table6-targets", "0.4", "--table6-steps", "0.45",
               "--table6-velocities", "4", "--seeds", "1"],
    "glove": ["bench", "glove", "--parts", "hust,glove,assist", "--hust-subjects", "2",
              "--hust-objects", "2", "--hust-trials", "2", "--glove-subjects", "1", "--glove-objects", "2",
              "--glove-trials", "2", "--grasps", "tripod,ring", "--impairments", "0.5", "--episode", "1",
              "--assist-train-trials", "1", "--seeds", "1", "--no-figures"],
}

#: Metrics that measure this machine, not the model (left out of the comparison).
TIMING_METRICS = ("wall", "time_ms", "_ms", "update_s")


def is_timing(name: str) -> bool:
    return any(part in name for part in TIMING_METRICS)


def run_grid(system: str, workdir: Path) -> dict[str, dict[str, float]]:
    """Run one grid in-process, one job; return trial key -> metrics (timing left out)."""
    from hapticsim.bench.runner import read_results
    from hapticsim.cli import main

    out = workdir / f"{system}.jsonl"
    code = main([*GRIDS[system], "--jobs", "1", "--no-progress", "--out", str(out)])
    if code != 0:
        raise RuntimeError(f"bench {system} exited with {code}")
    records = read_results(out)
    return {r["key"]: {k: v for k, v in sorted(r["metrics"].items()) if not is_timing(k)} for r in records}


def golden_path(system: str) -> Path:
    return HERE / f"{system}.json"


if __name__ == "__main__":
    if "--write" not in sys.argv:
        sys.exit("usage: python tests/golden/grids.py --write [system ...]")
    systems = [a for a in sys.argv[1:] if not a.startswith("--")] or list(GRIDS)
    for name in systems:
        with tempfile.TemporaryDirectory() as tmp:
            metrics = run_grid(name, Path(tmp))
        golden_path(name).write_text(json.dumps(metrics, indent=1, sort_keys=True) + "\n")
        print(f"{golden_path(name)}: {len(metrics)} trials")
