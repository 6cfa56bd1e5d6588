"""Golden trials: small bench grids of every system give the pinned metrics bit for bit.

The pinned files (tests/golden/<system>.json) were written on main before the redesign
of issue 10 moved the code; a refactor that changes no arithmetic must keep every
metric of every trial exactly (floats compared with ==, NaN with NaN). A metric added
later is not compared; a pinned one that disappears or changes fails the test.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
from grids import GRIDS, golden_path, run_grid  # noqa: E402


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


@pytest.mark.parametrize("system", sorted(GRIDS))
def test_bench_grid_matches_golden_metrics(system, tmp_path):
    pinned = json.loads(golden_path(system).read_text())
    got = run_grid(system, tmp_path)
    assert sorted(got) == sorted(pinned), "the grid's trial keys changed"
    differences = [f"{key} {name}: pinned {value!r}, now {got[key].get(name)!r}"
                   for key, metrics in pinned.items() for name, value in metrics.items()
                   if name not in got[key] or not _same(value, got[key][name])]
    assert not differences, f"{len(differences)} metric(s) changed:\n" + "\n".join(differences[:20])
