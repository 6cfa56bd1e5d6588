"""`hapticsim run finger`: one exploration end to end, in-process and as a subprocess."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from hapticsim.cli import main
from hapticsim.systems.finger.protocol import ExplorationSetup, explore


def _metrics(stdout: str) -> dict:
    return json.loads(stdout[: stdout.rindex("}") + 1])


def test_run_prints_the_same_metrics_as_the_protocol(capsys):
    code = main(["run", "finger", "--object", "bulb", "--target", "0.4", "--stage", "fixed", "--max-steps", "200",
                 "--seed", "3"])
    assert code == 0
    metrics = _metrics(capsys.readouterr().out)
    expected = explore(ExplorationSetup(object="bulb", target_force_n=0.4, stage="fixed", max_steps=200), seed=3)
    assert metrics["trial"] == "fuzzy, S_v 0.45 mm, bulb at 0.4 N, fixed, seed 3"
    for name, value in expected.metrics.items():
        assert metrics[name] == pytest.approx(value, nan_ok=True), name
    assert metrics["steps"] > 50 and metrics["settled"] == 1.0
    assert 0.2 < metrics["mean_force_n"] < 0.6
    assert metrics["path_velocity_mm_s"] > 1.0


def test_run_with_pid_and_the_velocity_loop_reaches_the_target_velocity_roughly(capsys):
    code = main(["run", "finger", "--law", "pid:4/4/0.02", "--velocity", "4", "--stage", "fixed",
                 "--max-steps", "400"])
    assert code == 0
    metrics = _metrics(capsys.readouterr().out)
    assert metrics["trial"].startswith("pid:4/4/0.02, v_d 4 mm/s")
    assert 2.0 < metrics["mean_velocity_mm_s"] < 6.0, metrics


@pytest.mark.parametrize("extra, message", [
    (["--law", "lqr"], "valid: fuzzy | pid | pid:kp/ki/kd"),
    (["--law", "pid:1/2"], "bad PID gain set '1/2'"),
    (["--object", "banana"], "valid: smooth_plate,"),
    (["--target", "2"], "0 < target_force <= 1.1 N"),
    (["--step", "3"], "S_v must be within 0.05..1.5 mm"),
    (["--velocity", "50"], "target velocity must be within 0..20 mm/s"),
    (["--stage", "shaky"], "valid: fixed, random, handheld"),
    (["--max-steps", "0"], "--max-steps must be within 1..100000"),
    (["--normal-angle", "tilted"], "valid: radial, surface"),
    (["--area", "40"], "--area must be within -30..30 mm"),
])
def test_bad_values_give_one_error_line_and_exit_2(extra, message, capsys):
    code = main(["run", "finger", *extra])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hapticsim: error: ") and message in err[0], err


def test_run_as_a_subprocess_writes_the_figure_and_the_recording(tmp_path):
    figure, recording = tmp_path / "exploration.png", tmp_path / "exploration.rrd"
    result = subprocess.run([sys.executable, "-m", "hapticsim.cli", "run", "finger", "--max-steps", "150",
                             "--figure", str(figure), "--rerun", str(recording)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    metrics = _metrics(result.stdout)
    assert metrics["steps"] == 150.0 and metrics["warnings"] == 0.0
    assert figure.stat().st_size > 10_000 and figure.read_bytes()[:4] == b"\x89PNG"
    assert recording.stat().st_size > 10_000
