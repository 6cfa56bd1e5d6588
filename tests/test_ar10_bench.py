"""`hapticsim bench ar10` end to end, its metrics, and the per-finger reference modes."""

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import rerun_cli
from hapticsim.systems.ar10.bench import tracking_metrics
from hapticsim.systems.ar10.task import Ar10TaskParams, finger_references


def test_tracking_metrics_on_a_known_signal():
    t = np.arange(300) * 0.02
    ref = np.where(t < 3.0, 0.8, 1.0)
    force = ref + 0.02  # constant offset inside the band
    force[150:155] = 1.1  # overshoot of 0.1 N right after the step up
    m = tracking_metrics(t, ref, force, force, band_n=0.03, dropped=False)
    error = force - ref
    assert m["rmse_n"] == pytest.approx(np.sqrt(np.mean(error**2)))
    assert m["overshoot_n"] == pytest.approx(0.1)
    assert m["time_in_band"] == pytest.approx(295 / 300)
    assert m["dropped"] == 0.0


def test_staircase_splits_the_round_equally():
    p = Ar10TaskParams(targets_n=(0.8, 1.0, 1.2), round_duration_s=3.0)
    refs = [p.reference_at(k) for k in range(p.round_steps)]
    assert refs.count(0.8) == refs.count(1.0) == refs.count(1.2) == 50


def test_finger_reference_modes():
    force = np.array([1.0, 0.5, 0.45])
    np.testing.assert_allclose(finger_references(1.2, force, "literal") - force, [0.2, 0.7, 0.75])
    np.testing.assert_allclose(finger_references(1.2, force, "thumb") - force, [0.2, 0.2, 0.2])
    np.testing.assert_allclose(finger_references(1.2, force, "share"), [1.2, 0.6, 0.6])
    with pytest.raises(ValueError, match="valid: thumb, share, literal"):
        finger_references(1.0, force, "median")


def hapticsim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "hapticsim.cli", *args], capture_output=True,
                          text=True, timeout=600, cwd=cwd)


def test_bench_cli_writes_results_rerun_and_table(tmp_path):
    out, rrd = tmp_path / "r.jsonl", tmp_path / "r.rrd"
    args = ["bench", "ar10", "--controllers", "heuristic,pid", "--objects", "sphere", "--users", "typical", "--seeds", "1",
            "--duration", "3", "--jobs", "2", "--out", str(out), "--rerun", str(rrd), "--no-progress"]
    result = hapticsim(*args)
    assert result.returncode == 0, result.stderr
    assert "0.0525 (Model-Based)" in result.stdout  # the paper's figure printed beside ours
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert {r["controller"] for r in records} == {"heuristic", "pid"}
    for r in records:
        assert r["status"] == "ok" and r["metrics"]["dropped"] == 0.0
        assert 0.0 < r["metrics"]["rmse_n"] < 0.3
    again = hapticsim(*args[:-5], "--out", str(out), "--resume", "--no-progress")
    assert again.returncode == 0 and len(out.read_text().splitlines()) == 2  # nothing re-run
    rerun = rerun_cli()
    assert rerun is not None, "rerun-sdk installs the rerun CLI"
    verify = subprocess.run([rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run([rerun, "rrd", "print", "-v", str(rrd)], capture_output=True, text=True)
    for entity in ("force_n/thumb", "force_ref_n", "sigma_input", "gains/index", "vibration",
                   "bodies/object"):
        assert entity in printed.stdout


@pytest.mark.parametrize("args, match", [
    (["--objects", "banana"], "valid: cube, cylinder, sphere"),
    (["--controllers", "magic"], "valid"),
    (["--users", "superman"], "valid"),
    (["--targets", "0.8,99"], "outside the sensor's range"),
    (["--seeds", "0"], "positive integer"),
])
def test_bench_bad_values_are_one_line(args, match):
    result = hapticsim("bench", "ar10", *args)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert match in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_default_bench_grid_is_the_documented_one():
    from hapticsim.registry import load_system
    from hapticsim.cli import build_parser

    args = build_parser().parse_args(["bench", "ar10"])
    trials, _ = load_system("ar10").build(args)
    assert args.seeds == 3
    assert {t.controller for t in trials} == {"heuristic", "fuzzy", "nn", "pid"}
    assert len(trials) == 4 * 3 * 3 * 3  # controllers x objects x users x seeds
