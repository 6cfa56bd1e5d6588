"""Replaying recorded AR10 trials: exact reproduction, other controllers, CLI, env backends."""

import json
import subprocess

import gymnasium as gym
import numpy as np
import pytest

from conftest import rerun_cli
import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.bench.runner import make_trials, read_results
from hapticsim.cli import main
from hapticsim.plant import Plant
from hapticsim.replay import read_stream
from hapticsim.systems.ar10.bench import run_ar10_trial, run_protocol
from hapticsim.systems.ar10.plant import Ar10Plant
from hapticsim.systems.ar10.task import Ar10TripodTask

CASE = {"object": "cube", "user": "typical", "finger_reference": "thumb", "targets": (0.8, 1.0, 1.2),
        "duration": 2.0}
RERUN = rerun_cli()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A 2 s fuzzy trial's stream and its metrics."""
    path = tmp_path_factory.mktemp("stream") / "fuzzy_cube.npz"
    trial = make_trials("ar10", ["fuzzy"], [CASE], [4])[0]
    result = run_ar10_trial(trial, want_signals=False, stream_out=path)
    return path, result.metrics


def replay(path, controller):
    task = Ar10TripodTask.from_recording(path, controller, keep_stream=True)
    result = run_protocol(task, 0, want_signals=False)
    return task, task.finished_stream.arrays(), result.metrics


def test_the_stream_holds_every_tick_from_reset(recorded):
    path, metrics = recorded
    stream = read_stream(path, system="ar10")
    assert stream.meta["complete"] and stream.meta["provenance"]["controller"] == "fuzzy"
    assert stream.meta["provenance"]["seed"] == 4 and stream.meta["provenance"]["object"] == "cube"
    round_ticks = int(round(CASE["duration"] / stream.control_dt_s))
    grasp_ticks = int(round((metrics["grasp_time_s"] + 1.0) / stream.control_dt_s))  # + settle
    assert stream.n_ticks == grasp_ticks + round_ticks
    assert stream.frames["fingertip_force_n"].shape == (stream.n_ticks + 1, 3, 3)
    assert stream.commands["joint_ref_rad"].shape == (stream.n_ticks, 10)
    assert set(stream.signals) == {"force_ref_n", "sigma_input", "gains", "vibration", "cue"}


def test_same_controller_reproduces_the_recorded_commands_and_frame_metrics_exactly(recorded):
    path, sim_metrics = recorded
    stream = read_stream(path)
    task, arrays, metrics = replay(path, "fuzzy")
    assert isinstance(task.plant, Ar10Plant) and isinstance(task.plant, Plant)
    assert np.array_equal(arrays["command/joint_ref_rad"], stream.commands["joint_ref_rad"])
    assert np.array_equal(arrays["signal/gains"], stream.signals["gains"])
    assert np.array_equal(arrays["signal/sigma_input"], stream.signals["sigma_input"])
    assert task.plant.events == [(int(round(sim_metrics["grasp_time_s"] / stream.control_dt_s)),
                                  "release_object_support")]
    # Frame-based metrics are the sim's, bit for bit; the truth ones are absent, not faked.
    for name in ("rmse_n", "error_sd_n", "overshoot_n", "time_in_band", "dropped", "grasp_time_s"):
        assert metrics[name] == sim_metrics[name], name
    assert "rmse_true_n" in sim_metrics and "truth_dropped" in sim_metrics
    assert not {"rmse_true_n", "truth_dropped", "truth_max_drop_m"} & set(metrics)


def test_another_controller_gives_other_commands_on_the_same_frames(recorded):
    path, _ = recorded
    stream = read_stream(path)
    _, arrays, _ = replay(path, "heuristic")
    assert len(arrays["command/joint_ref_rad"]) == stream.n_ticks
    assert not np.array_equal(arrays["signal/gains"], stream.signals["gains"])
    assert np.abs(arrays["command/joint_ref_rad"] - stream.commands["joint_ref_rad"]).max() > 1e-3
    # open loop: the frames and the recorded person's sigma_input are the recording's
    assert np.array_equal(arrays["frame/fingertip_force_n"], stream.frames["fingertip_force_n"])
    assert np.array_equal(arrays["signal/sigma_input"], stream.signals["sigma_input"])


def test_cli_run_saves_a_stream_and_bench_replays_it_with_two_controllers(tmp_path, capsys):
    stream = tmp_path / "trial.npz"
    assert main(["run", "ar10", "--controller", "fuzzy", "--object", "sphere", "--duration", "1",
                 "--save-stream", str(stream)]) == 0
    assert f"stream: {stream}" in capsys.readouterr().out
    out = tmp_path / "replay.jsonl"
    assert main(["bench", "ar10", "--backend", "replay", "--recording", str(stream), "--controllers",
                 "fuzzy,heuristic", "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    table = capsys.readouterr().out
    assert "AR10 replay of" in table and "recorded with fuzzy" in table
    records = {r["controller"]: r["metrics"] for r in read_results(out)}
    assert records["fuzzy"]["identical_ticks"] == 1.0 and records["fuzzy"]["gain_max_diff_thumb"] == 0.0
    assert records["heuristic"]["identical_ticks"] < 0.5
    assert records["heuristic"]["joint_ref_rms_diff_rad"] > 0 and 0 <= records["heuristic"]["gains_within_tol"] <= 1
    assert records["fuzzy"]["ticks"] == records["heuristic"]["ticks"] == read_stream(stream).n_ticks


@pytest.mark.parametrize("args, match", [
    (["--backend", "replay"], "needs --recording"),
    (["--backend", "replay", "--recording", "absent.npz"], "does not exist"),
    (["--recording", "x.npz"], "needs --backend replay"),
])
def test_bench_replay_errors_are_one_line(args, match, capsys):
    assert main(["bench", "ar10", *args, "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hapticsim: error:") and match in err[0]


def test_bench_replay_rejects_a_corrupt_or_other_system_file(tmp_path, recorded, capsys):
    path, _ = recorded
    cut = tmp_path / "cut.npz"
    cut.write_bytes(path.read_bytes()[:1000])
    assert main(["bench", "ar10", "--backend", "replay", "--recording", str(cut), "--no-progress"]) == 2
    assert "not a readable hapticsim stream file" in capsys.readouterr().err
    arrays = dict(np.load(path))
    meta = json.loads(str(arrays["meta"]))
    meta["system"] = "finger"
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "finger.npz", **arrays)
    assert main(["bench", "ar10", "--backend", "replay", "--recording", str(tmp_path / "finger.npz"),
                 "--no-progress"]) == 2
    assert "holds a 'finger' stream; expected 'ar10'" in capsys.readouterr().err


def test_bench_save_streams_writes_one_file_per_trial_and_changes_no_metric(tmp_path, capsys):
    grid = ["bench", "ar10", "--controllers", "fuzzy", "--objects", "cube", "--users", "typical",
            "--duration", "1", "--seeds", "2", "--jobs", "1", "--no-progress"]
    assert main([*grid, "--out", str(tmp_path / "plain.jsonl")]) == 0
    assert main([*grid, "--out", str(tmp_path / "saved.jsonl"), "--save-streams", str(tmp_path / "s")]) == 0
    capsys.readouterr()
    files = sorted(p.name for p in (tmp_path / "s").iterdir())
    assert files == ["fuzzy_cube_typical_thumb_seed0.npz", "fuzzy_cube_typical_thumb_seed1.npz"]
    plain = {r["key"]: r["metrics"] for r in read_results(tmp_path / "plain.jsonl")}
    saved = {r["key"]: r["metrics"] for r in read_results(tmp_path / "saved.jsonl")}
    assert {k: {m: v for m, v in ms.items() if m != "wall_s"} for k, ms in plain.items()} == saved
    assert read_stream(tmp_path / "s" / files[1]).meta["provenance"]["seed"] == 1


def test_env_replay_backend_and_stream_out(tmp_path, recorded):
    path, _ = recorded
    stream = read_stream(path)
    env = gym.make("hapticsim/AR10Tripod-v0", backend="replay", stream=str(path), controller="fuzzy")
    obs, info = env.reset(seed=0)
    assert "truth_force_n" not in info and "truth_object_drop_m" not in info
    steps, truncated = 0, False
    while not truncated:
        obs, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        steps += 1
        assert not terminated
    assert env.unwrapped.task.round_done and steps == int(round(CASE["duration"] / 0.02))
    env.close()
    out = tmp_path / "ep.npz"
    env = gym.make("hapticsim/AR10Tripod-v0", object="cube", round_duration_s=0.2, stream_out=str(out))
    for seed in (0, 1):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            done = terminated or truncated
        assert "truth_force_n" in info
    env.close()
    first, second = read_stream(out), read_stream(tmp_path / "ep_1.npz")
    assert first.meta["provenance"]["seed"] == 0 and second.meta["provenance"]["seed"] == 1
    assert first.meta["complete"] and first.meta["provenance"]["backend"] == "sim"
    assert stream.meta["provenance"]["backend"] == "sim"


@pytest.mark.parametrize("kwargs, match", [
    (dict(backend="replay"), "needs stream="),
    (dict(stream="x.npz"), "use stream_out="),
    (dict(backend="replay", stream="absent.npz"), "does not exist"),
])
def test_env_backend_errors_name_the_fix(kwargs, match):
    from hapticsim.systems.ar10.env import Ar10TripodEnv

    with pytest.raises(ValueError, match=match):
        Ar10TripodEnv(**kwargs)


@pytest.mark.skipif(RERUN is None, reason="rerun CLI not on PATH")
def test_env_recording_writes_a_readable_rrd(tmp_path):
    path = tmp_path / "env.rrd"
    env = gym.make("hapticsim/AR10Tripod-v0", object="sphere", round_duration_s=0.2, recording=str(path))
    for seed in (0, 1):
        env.reset(seed=seed)
        for _ in range(5):
            env.step(env.action_space.sample())
    env.close()
    verify = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run([RERUN, "rrd", "print", "-v", str(path)], capture_output=True, text=True).stdout
    for entity in ("ar10/episode_0/force_n/thumb", "ar10/episode_0/force_ref_n", "ar10/episode_0/gains/middle",
                   "ar10/episode_1/sigma_input"):
        assert entity in printed, entity
