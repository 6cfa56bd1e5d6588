"""Every output, size and construction argument is checked before any work starts."""

from __future__ import annotations

import os
import re
import subprocess
import time

import gymnasium as gym
import numpy as np
import pytest

import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.bench.options import check_output_file, figure_path
from hapticsim.cli import guarded, main
from hapticsim.errors import ConfigError
from hapticsim.recording import VIEWER_BIND, viewer_command

BENCH = ["bench", "ar10", "--controllers", "pid", "--objects", "sphere", "--users", "typical", "--seeds", "1",
         "--duration", "1", "--jobs", "1", "--no-progress"]


def one_error_line(capsys, argv) -> str:
    """Run the CLI in-process; it must exit 2 with one ``hapticsim: error:`` line and no result."""
    start = time.perf_counter()
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("hapticsim: error: "), err
    assert "RMSE" not in out  # no trial ran
    assert time.perf_counter() - start < 60  # generous: only that it did not run the grid
    return lines[0]


@pytest.mark.parametrize("option", ["--out", "--rerun"])
def test_folder_as_output_is_refused_before_any_trial(tmp_path, capsys, option):
    line = one_error_line(capsys, BENCH + [option, str(tmp_path)])
    assert option in line and "is a folder" in line


def test_device_as_output_is_refused(capsys):
    line = one_error_line(capsys, BENCH + ["--out", os.devnull])
    assert "not a regular file" in line and os.devnull in line


@pytest.mark.parametrize("option, name", [("--out", "r.jsonl"), ("--rerun", "r.rrd"), ("--figure", "f.png")])
def test_missing_parent_folder_is_refused(tmp_path, capsys, option, name):
    missing = tmp_path / "no" / "such"
    line = one_error_line(capsys, BENCH + [option, str(missing / name)])
    assert "does not exist" in line and str(missing) in line
    assert not missing.exists()  # nothing was created


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_read_only_folder_is_refused(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        line = one_error_line(capsys, BENCH + ["--out", str(folder / "r.jsonl")])
    finally:
        folder.chmod(0o755)
    assert "not writable" in line


def test_figure_format_matplotlib_cannot_write_is_refused(tmp_path, capsys):
    line = one_error_line(capsys, BENCH + ["--figure", str(tmp_path / "fig.xyz")])
    assert "matplotlib cannot write '.xyz'" in line and "png" in line


def test_figure_without_suffix_is_the_png_savefig_writes(tmp_path):
    assert figure_path("--figure", tmp_path / "fig") == tmp_path / "fig.png"
    assert figure_path("--figure", tmp_path / "fig.pdf") == tmp_path / "fig.pdf"


def test_glove_figures_folder_that_is_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    line = one_error_line(capsys, ["bench", "glove", "--parts", "hust", "--figures", str(tmp_path / "f")])
    assert "--figures" in line and "is not a folder" in line


def test_resume_without_out_is_refused(capsys):
    assert "--resume needs --out" in one_error_line(capsys, BENCH + ["--resume"])


def test_calibrate_out_into_a_bad_place_is_refused(tmp_path, capsys):
    line = one_error_line(capsys, ["calibrate", "myocontrol", "--out", str(tmp_path / "missing" / "c.json")])
    assert "--out" in line and "does not exist" in line


@pytest.mark.parametrize("duration", ["inf", "1e300", "1e-6", "nan", "0.01"])
def test_duration_must_be_finite_and_at_least_one_control_period_per_target(capsys, duration):
    argv = [a if a != "1" or i != BENCH.index("--duration") + 1 else duration for i, a in enumerate(BENCH)]
    assert "duration must be" in one_error_line(capsys, argv)


def test_huge_seed_count_is_refused_before_the_grid_is_built(capsys):
    argv = [a if a != "1" or i != BENCH.index("--seeds") + 1 else str(10**9) for i, a in enumerate(BENCH)]
    assert "the limit is" in one_error_line(capsys, argv)


def test_os_errors_at_the_boundary_are_one_line_naming_the_path(capsys):
    def denied() -> int:
        raise PermissionError(13, "Permission denied", "/some/where/r.jsonl")

    assert guarded(denied) == 2
    assert capsys.readouterr().err.strip() == "hapticsim: error: /some/where/r.jsonl: Permission denied"


def test_check_output_file_creates_nothing_and_accepts_a_fresh_name(tmp_path):
    assert check_output_file("--out", tmp_path / "new.jsonl") == tmp_path / "new.jsonl"
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ConfigError, match="exists"):
        (tmp_path / "old").write_text("")
        check_output_file("--out", tmp_path / "old", must_be_new=True)


# ----- env construction --------------------------------------------------------------------------------
def test_ar10_person_role_with_an_autonomous_controller_is_refused_at_make():
    with pytest.raises(ConfigError, match="drives sigma_input itself"):
        gym.make("hapticsim/AR10Tripod-v0", role="person", controller="pid")
    env = gym.make("hapticsim/AR10Tripod-v0", role="person", controller="fuzzy", round_duration_s=0.2)
    env.reset(seed=0)
    _, reward, *_ = env.step(np.zeros(1, dtype=np.float32))  # a gain-scheduling controller works
    assert np.isfinite(reward)
    env.close()


@pytest.mark.parametrize("kwargs, match", [
    ({"drop_penalty": float("nan")}, "drop_penalty"),
    ({"drop_penalty": -1.0}, "drop_penalty"),
    ({"round_duration_s": 0.01}, "round duration"),
    ({"round_duration_s": float("inf")}, "round duration"),
    ({"width": 0}, "width"),
    ({"height": -5}, "height"),
    ({"width": 2.5}, "width"),
])
def test_ar10_env_refuses_at_make(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        gym.make("hapticsim/AR10Tripod-v0", **kwargs)


@pytest.mark.parametrize("env_id", ["hapticsim/FingerExplore-v0", "hapticsim/RMLGlove-v0"])
@pytest.mark.parametrize("size", [{"width": 0}, {"height": 0}, {"width": -1}])
def test_finger_and_glove_envs_refuse_an_empty_render_size(env_id, size):
    with pytest.raises(ConfigError, match="width|height"):
        gym.make(env_id, render_mode="rgb_array", **size)


# ----- Rerun viewer --------------------------------------------------------------------------------------
def test_spawned_viewer_listens_on_loopback_only(tmp_path):
    """Run the exact command `Recorder(spawn=True)` starts; the viewer logs the address it
    bound before it looks for a display (which this machine has none of)."""
    port = 19000 + os.getpid() % 1000
    command = viewer_command(port)
    if not os.path.exists(command[0]):
        pytest.skip("no rerun executable")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    env["RERUN_APP_ONLY"] = "true"
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                            start_new_session=True)
    try:
        output, _ = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:  # a display was found after all: the log is what we have
        os.killpg(proc.pid, 9)
        output, _ = proc.communicate()
    listening = re.findall(r"Listening for gRPC connections on ([0-9.:]+):(\d+)", output)
    assert listening == [(VIEWER_BIND, str(port))], output[-2000:]
