"""The CLI contract: help, version, and one-line errors with exit code 2."""

import json
import subprocess
import sys

import pytest

import hapticsim
from hapticsim.cli import main
from hapticsim.human import MyocontrolCalibration


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "hapticsim.cli", *args],
                          capture_output=True, text=True, timeout=120)


def test_help_lists_every_subcommand():
    result = run_cli("--help")
    assert result.returncode == 0
    for command in ("bench", "tune", "train", "run", "calibrate"):
        assert command in result.stdout


def test_version_matches_package():
    result = run_cli("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"hapticsim {hapticsim.__version__}"


@pytest.mark.parametrize("args", [
    ["--bogus"],
    ["bench", "nosuchsystem"],
    ["frobnicate"],
])
def test_bad_input_is_one_line_and_exit_2(args):
    result = run_cli(*args)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("hapticsim")
    assert "error" in lines[0]


def test_main_returns_usage_code_without_command(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_run_ar10_prints_metrics_and_saves_a_figure(tmp_path):
    figure = tmp_path / "trial.png"
    result = run_cli("run", "ar10", "--controller", "heuristic", "--duration", "2", "--figure", str(figure))
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout[: result.stdout.rindex("}") + 1])
    assert metrics["dropped"] == 0.0 and metrics["rmse_n"] > 0
    assert figure.stat().st_size > 10_000 and figure.read_bytes()[:4] == b"\x89PNG"


def test_calibrate_saves_a_calibration_file(tmp_path):
    out = tmp_path / "cal.json"
    result = run_cli("calibrate", "myocontrol", "--user", "novice", "--out", str(out))
    assert result.returncode == 0, result.stderr
    data = json.loads(out.read_text())
    assert data["c_scale"] < 0  # flexion (closing) maps to positive sigma_input
    MyocontrolCalibration.from_dict(data)
