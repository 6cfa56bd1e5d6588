"""Finger streams and replay: codec, exact reproduction, other laws, interrupted runs, CLI, env backends."""

import json

import gymnasium as gym
import numpy as np
import pytest

import hapticsim  # noqa: F401  (registers the envs)
from hapticsim.bench.runner import make_trials, read_results
from hapticsim.cli import main
from hapticsim.errors import ConfigError
from hapticsim.plant import Plant
from hapticsim.replay import read_stream
from hapticsim.systems.ar10.bench import run_ar10_trial
from hapticsim.systems.finger.bench import stream_file_name
from hapticsim.systems.finger.frames import FingerCommand, FingerFrame
from hapticsim.systems.finger.protocol import (ExplorationSetup, adaptive_session, explore, session_stream_path,
                                               sim_task)
from hapticsim.systems.finger.replay_bench import run_finger_replay_trial
from hapticsim.systems.finger.stream import FINGER_CODEC, FINGER_SIGNAL_UNITS, FingerReplayPlant
from hapticsim.systems.finger.task import ExplorationTask, ExplorationTaskParams

SETUP = ExplorationSetup(object="bulb", target_force_n=0.4, stage="handheld", max_steps=150)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A 1.5 s fuzzy exploration's stream and its metrics."""
    path = tmp_path_factory.mktemp("finger") / "fuzzy_bulb.npz"
    run = explore(SETUP, 4, stream_out=path, provenance={"controller": "fuzzy"})
    return path, run.metrics


def replay_trial(path, law):
    trial = make_trials("finger", [law], [{"part": "replay", "recording": str(path)}], [0])[0]
    return run_finger_replay_trial(trial, want_signals=False).metrics


def test_codec_round_trips_frames_and_commands_exactly():
    frame = FingerFrame(1.25, np.array([0.1, -0.2, 0.3]), np.array([1e-3, 2e-3, -3e-3]), np.array([0.5, -1.0]),
                        np.array([0.01, -0.02]), faults=("sensor_timeout", "physics_diverged"))
    back = FINGER_CODEC.decode_frame({k: np.asarray(v) for k, v in FINGER_CODEC.encode_frame(frame).items()})
    assert back.time_s == frame.time_s and back.faults == frame.faults
    for name in ("force_n", "torque_n_m", "joint_pos_rad", "joint_vel_rad_s"):
        assert np.array_equal(getattr(back, name), getattr(frame, name)), name
    healthy = FINGER_CODEC.decode_frame(FINGER_CODEC.encode_frame(FingerFrame(0.0, *(np.zeros(n) for n in (3, 3, 2, 2)))))
    assert healthy.faults == ()
    command = FingerCommand(np.array([0.3, -1.2]))
    assert np.array_equal(FINGER_CODEC.decode_command(FINGER_CODEC.encode_command(command)).joint_ref_rad,
                          command.joint_ref_rad)


def test_the_stream_holds_every_tick_from_reset_with_the_loop_signals(recorded):
    path, metrics = recorded
    stream = read_stream(path, system="finger")
    meta = stream.meta
    assert meta["complete"] and meta["provenance"]["seed"] == 4 and meta["provenance"]["law"] == "fuzzy"
    assert meta["provenance"]["setup"]["object"] == "bulb" and meta["provenance"]["backend"] == "sim"
    assert set(stream.signals) == set(FINGER_SIGNAL_UNITS)
    exploring = stream.signals["exploring"] == 1.0
    assert exploring.sum() == metrics["steps"] and not exploring[0]  # the approach comes first
    approach = int((~exploring).sum())
    assert approach > 0 and np.all(exploring[approach:])
    assert np.all(np.isnan(stream.signals["k"][:approach])) and np.all(np.isfinite(stream.signals["k"][approach:]))
    assert np.all(stream.signals["target_force_n"] == 0.4)
    assert stream.frames["force_n"].shape == (stream.n_ticks + 1, 3)
    assert stream.commands["joint_ref_rad"].shape == (stream.n_ticks, 2)
    assert stream.signals["contact_tip_mm"].shape == (stream.n_ticks, 2)
    assert meta["fields"]["signal/normal_angle_rad"]["unit"] == "rad"
    # the approach lowers joint 1 by 1 mrad a tick from the recorded start references
    start = np.array(meta["device"]["start_joint_ref_rad"])
    assert np.allclose(stream.commands["joint_ref_rad"][:approach, 0], start[0] - 1e-3 * np.arange(1, approach + 1))


def test_saving_a_stream_changes_no_metric(recorded):
    _, metrics = recorded
    assert explore(SETUP, 4).metrics == metrics


def test_same_law_replayed_reproduces_every_recorded_command_and_signal_bit_for_bit(recorded):
    path, sim_metrics = recorded
    stream = read_stream(path)
    plant = FingerReplayPlant(stream)
    assert isinstance(plant, Plant) and plant.truth is None
    task = ExplorationTask(plant, ExplorationTaskParams(target_force_n=0.4), keep_stream=True)
    run = explore(SETUP, 0, task=task)
    arrays = task.finished_stream.arrays()
    assert np.array_equal(arrays["command/joint_ref_rad"], stream.commands["joint_ref_rad"])
    for name in FINGER_SIGNAL_UNITS:
        assert np.array_equal(arrays[f"signal/{name}"], stream.signals[name], equal_nan=True), name
    assert run.metrics == sim_metrics  # Algorithm 2's metrics come from the frames alone
    assert task.finished_stream.provenance["backend"] == "replay"
    metrics = replay_trial(path, "fuzzy")
    assert metrics["identical_ticks"] == 1.0 and metrics["k_max_diff"] == 0.0 and metrics["ticks"] == stream.n_ticks


def test_another_law_gives_other_commands_on_the_same_frames(recorded):
    path, _ = recorded
    stream = read_stream(path)
    pid = replay_trial(path, "pid:4/4/0.02")
    assert pid["ticks"] == stream.n_ticks and pid["exploring_ticks"] == (stream.signals["exploring"] == 1).sum()
    assert pid["identical_ticks"] < 0.9 and pid["k_rms_diff"] > 0.01 and pid["joint_ref_max_diff_rad"] > 1e-4
    assert pid["step_max_diff_mm"] == 0.0  # the recorded S_v source (fixed 0.45 mm) is kept
    assert 0.0 <= pid["k_within_tol"] < 1.0


def test_a_pid_recording_is_reproduced_by_its_own_gains_and_a_velocity_loop_by_its_own(tmp_path):
    setup = ExplorationSetup(object="sponge", target_force_n=0.4, stage="fixed", force_law="pid",
                             target_velocity_mm_per_s=4.0, max_steps=80)
    from hapticsim.controllers.pid import PidGains

    explore(setup, 1, pid_gains=PidGains(4.0, 4.0, 0.02), stream_out=tmp_path / "pid.npz")
    assert read_stream(tmp_path / "pid.npz").meta["provenance"]["law"] == "pid:4/4/0.02"
    assert replay_trial(tmp_path / "pid.npz", "pid:4/4/0.02")["identical_ticks"] == 1.0
    fuzzy = replay_trial(tmp_path / "pid.npz", "fuzzy")
    assert fuzzy["identical_ticks"] < 1.0 and fuzzy["k_rms_diff"] > 0.01
    # Algorithm 1's S_v varies, and depends on the recorded positions only: the same for any law
    steps = read_stream(tmp_path / "pid.npz").signals["step_mm"]
    assert np.nanmax(steps) - np.nanmin(steps) > 0.05 and fuzzy["step_max_diff_mm"] == 0.0


def test_a_session_writes_one_stream_per_exploration_with_the_fis_it_ran(tmp_path):
    runs, used = adaptive_session(SETUP, 2, explorations=2, stream_out=tmp_path / "session.npz")
    for j, params in enumerate(used, start=1):
        stream = read_stream(session_stream_path(tmp_path / "session.npz", j))
        assert stream.meta["provenance"]["exploration"] == j
        assert stream.meta["provenance"]["fuzzy_params"] == json.loads(json.dumps(params.to_dict()))
        assert (stream.signals["exploring"] == 1).sum() == runs[j - 1].metrics["steps"]
    assert replay_trial(session_stream_path(tmp_path / "session.npz", 2), "fuzzy")["identical_ticks"] == 1.0


def test_an_interrupted_exploration_keeps_its_finished_ticks(tmp_path):
    task = sim_task(SETUP)
    step, calls = task.plant.step, []

    def step_then_interrupt():
        calls.append(1)
        if len(calls) == 130:
            raise KeyboardInterrupt
        return step()

    task.plant.step = step_then_interrupt
    with pytest.raises(KeyboardInterrupt):
        explore(SETUP, 4, task=task, stream_out=tmp_path / "cut.npz")
    stream = read_stream(tmp_path / "cut.npz")
    assert stream.meta["complete"] is False and stream.n_ticks == 129
    # the ticks kept are those of an uninterrupted run of the same seed
    explore(SETUP, 4, stream_out=tmp_path / "full.npz")
    full = read_stream(tmp_path / "full.npz")
    assert np.array_equal(stream.commands["joint_ref_rad"], full.commands["joint_ref_rad"][:129])


def test_an_ar10_stream_given_to_the_finger_is_one_clear_error(tmp_path, capsys):
    ar10 = tmp_path / "ar10.npz"
    case = {"object": "sphere", "user": "typical", "finger_reference": "thumb", "targets": (0.8,), "duration": 0.1}
    run_ar10_trial(make_trials("ar10", ["fuzzy"], [case], [0])[0], want_signals=False, stream_out=ar10)
    with pytest.raises(ConfigError, match="holds a 'ar10' stream; expected 'finger'"):
        FingerReplayPlant.from_file(ar10)
    assert main(["bench", "finger", "--backend", "replay", "--recording", str(ar10), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hapticsim: error:") and "expected 'finger'" in err[0]
    with pytest.raises(ConfigError, match="expected 'finger'"):
        gym.make("hapticsim/FingerExplore-v0", backend="replay", stream=str(ar10))


def test_cli_run_saves_a_stream_and_bench_replays_it_as_resumable_trials(tmp_path, capsys):
    stream = tmp_path / "run.npz"
    assert main(["run", "finger", "--law", "pid:4/4/0.02", "--object", "bulb", "--target", "0.4", "--max-steps",
                 "120", "--seed", "2", "--save-stream", str(stream)]) == 0
    assert f"stream: {stream}" in capsys.readouterr().out
    out = tmp_path / "replay.jsonl"
    args = ["bench", "finger", "--backend", "replay", "--recording", str(stream), "--laws", "fuzzy,pid:4/4/0.02",
            "--out", str(out), "--jobs", "1", "--no-progress"]
    assert main(args) == 0
    table = capsys.readouterr().out
    assert "Finger replay of" in table and "recorded with pid:4/4/0.02" in table
    records = {r["controller"]: r for r in read_results(out)}
    assert records["pid:4/4/0.02"]["metrics"]["identical_ticks"] == 1.0
    assert records["fuzzy"]["metrics"]["identical_ticks"] < 1.0 and records["fuzzy"]["metrics"]["k_rms_diff"] > 0
    assert main([*args, "--resume"]) == 0  # nothing left to run: the finished trials are kept
    capsys.readouterr()
    assert len(read_results(out)) == 2


@pytest.mark.parametrize("args, match", [
    (["--backend", "replay"], "needs --recording"),
    (["--backend", "replay", "--recording", "absent.npz"], "does not exist"),
    (["--recording", "x.npz"], "needs --backend replay"),
    (["--laws", "fuzzy"], "--laws needs --backend replay"),
])
def test_bench_replay_errors_are_one_line(args, match, capsys):
    assert main(["bench", "finger", *args, "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hapticsim: error:") and match in err[0]


def test_a_bad_law_is_one_error_line(recorded, capsys):
    path, _ = recorded
    assert main(["bench", "finger", "--backend", "replay", "--recording", str(path), "--laws", "lqr",
                 "--no-progress"]) == 2
    assert "valid: fuzzy | pid | pid:kp/ki/kd" in capsys.readouterr().err


def test_bench_save_streams_writes_one_file_per_exploration_and_changes_no_metric(tmp_path, capsys):
    grid = ["bench", "finger", "--parts", "fidelity,table4,fig5", "--objects", "bulb", "--targets", "0.4",
            "--explorations", "2", "--max-steps", "60", "--pid-grid", "4/4/0.02", "--fig5-seeds", "1",
            "--jobs", "1", "--no-progress"]
    assert main([*grid, "--out", str(tmp_path / "plain.jsonl")]) == 0
    assert main([*grid, "--out", str(tmp_path / "saved.jsonl"), "--save-streams", str(tmp_path / "s")]) == 0
    capsys.readouterr()
    plain = {r["key"]: r["metrics"] for r in read_results(tmp_path / "plain.jsonl")}
    saved = {r["key"]: r["metrics"] for r in read_results(tmp_path / "saved.jsonl")}
    assert plain == saved
    records = read_results(tmp_path / "saved.jsonl")
    expected = set()
    for r in records:
        trial = make_trials("finger", [r["controller"]], [r["case"]], [r["seed"]])[0]
        assert trial.key == r["key"]
        if r["case"]["part"] == "session":
            expected |= {session_stream_path(stream_file_name(trial), j).name for j in (1, 2)}
        elif r["case"]["part"] == "fig5":
            expected.add(stream_file_name(trial))
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == sorted(expected)  # fidelity: no plant, no file
    assert len(expected) == 2 + 4 and all(len(name) < 200 and "|" not in name for name in expected)


def test_env_replay_backend_reproduces_the_recorded_commands_of_the_same_actions(tmp_path):
    out = tmp_path / "ep.npz"
    env = gym.make("hapticsim/FingerExplore-v0", object="bulb", target_force=0.4, max_steps=40, stream_out=str(out))
    actions = []
    for seed in (0, 1):
        env.reset(seed=seed)
        rng, done = np.random.default_rng(seed), False
        while not done:
            actions.append(rng.uniform(-1, 1, 2).astype(np.float32))
            _, _, terminated, truncated, info = env.step(actions[-1])
            done = terminated or truncated
        assert "true_contact_force_n" in info
    env.close()
    first, second = read_stream(out), read_stream(tmp_path / "ep_1.npz")
    assert first.meta["provenance"]["seed"] == 0 and second.meta["provenance"]["seed"] == 1
    assert first.meta["complete"] and first.meta["provenance"]["law"] == "agent"
    env = gym.make("hapticsim/FingerExplore-v0", backend="replay", stream=str(out), stream_out=str(tmp_path / "re.npz"))
    _, info = env.reset(seed=5)
    assert "true_contact_force_n" not in info and "stage_pos_m" not in info
    done, k = False, 0
    while not done:
        _, _, terminated, truncated, info = env.step(actions[k])
        k += 1
        done = terminated or truncated
    env.close()
    again = read_stream(tmp_path / "re.npz")
    assert np.array_equal(again.commands["joint_ref_rad"], first.commands["joint_ref_rad"])
    assert np.array_equal(again.frames["force_n"], first.frames["force_n"])
    # a law replayed on an agent's recording takes the agent's S_v tick by tick
    assert replay_trial(out, "fuzzy")["step_max_diff_mm"] == 0.0


@pytest.mark.parametrize("kwargs, match", [
    (dict(backend="replay"), "needs stream="),
    (dict(stream="x.npz"), "use stream_out="),
    (dict(backend="replay", stream="absent.npz"), "does not exist"),
    (dict(backend="hardware"), "not available"),
])
def test_env_backend_errors_name_the_fix(kwargs, match):
    from hapticsim.systems.finger.env import FingerExploreEnv

    with pytest.raises(ValueError, match=match):
        FingerExploreEnv(**kwargs)
