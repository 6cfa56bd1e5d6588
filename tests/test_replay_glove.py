"""Glove streams and replay: codec, exact reproduction, other modes, interrupted runs, CLI, env backends."""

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
from hapticsim.systems.finger.protocol import ExplorationSetup, explore
from hapticsim.systems.glove.bench import TRUTH_METRICS, assist_case, assist_stream_name, run_assist_trial
from hapticsim.systems.glove.frames import GloveCommand, GloveFrame
from hapticsim.systems.glove.plant import GloveMujocoPlant
from hapticsim.systems.glove.replay_bench import run_glove_replay_trial
from hapticsim.systems.glove.specs import AssistSpec, parse_assist_mode, parse_trial_spec
from hapticsim.systems.glove.stream import GLOVE_CODEC, GLOVE_SIGNAL_UNITS, GloveReplayPlant

CASE = assist_case("tripod", 0.5, 1.0, 10.0, 0, 1)


def assist_trial(mode="assisted", seed=3):
    return make_trials("glove", [mode], [CASE], [seed])[0]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A 1 s assisted reach's stream and its metrics."""
    path = tmp_path_factory.mktemp("glove") / "assisted_tripod.npz"
    result = run_assist_trial(assist_trial(), AssistSpec(True), want_signals=False, stream_out=path)
    return path, result.metrics


def replay_trial(path, mode):
    trial = make_trials("glove", [mode], [{"part": "replay", "recording": str(path)}], [0])[0]
    return run_glove_replay_trial(trial, want_signals=False).metrics


def test_codec_round_trips_frames_and_commands_exactly():
    frame = GloveFrame(0.35, np.linspace(0, 1, 5), np.linspace(0.1, 0.9, 5), np.linspace(-0.1, 0.1, 5),
                       np.linspace(0.2, -0.2, 5), 0.3, faults=("physics_diverged",))
    back = GLOVE_CODEC.decode_frame({k: np.asarray(v) for k, v in GLOVE_CODEC.encode_frame(frame).items()})
    assert (back.time_s, back.pot_sample_time_s, back.faults) == (frame.time_s, frame.pot_sample_time_s, frame.faults)
    for name in ("mcp_rad", "motor_rad", "sea_rad", "sea_torque_nm"):
        assert np.array_equal(getattr(back, name), getattr(frame, name)), name
    command = GloveCommand(np.array([0.1, 0.2, 0.3, 0.4, 0.5]))
    assert np.array_equal(GLOVE_CODEC.decode_command(GLOVE_CODEC.encode_command(command)).motor_ref_rad,
                          command.motor_ref_rad)


def test_the_stream_holds_every_tick_with_the_prediction_and_the_target(recorded):
    path, _ = recorded
    stream = read_stream(path, system="glove")
    meta = stream.meta
    assert meta["complete"] and stream.n_ticks == 20  # 1 s at 20 Hz
    assert meta["provenance"]["mode"] == "assisted" and meta["provenance"]["grasp"] == "tripod"
    assert meta["provenance"]["predictor"] == {"kind": "glove_recordings", "seed": 0, "train_trials": 1}
    assert set(stream.signals) == set(GLOVE_SIGNAL_UNITS)
    assert stream.frames["mcp_rad"].shape == (21, 5) and stream.commands["motor_ref_rad"].shape == (20, 5)
    assert stream.signals["probabilities"].shape == (20, len(meta["device"]["grasps"]))
    k = stream.signals["predicted"].astype(int)
    assert np.array_equal(stream.signals["probability"], stream.signals["probabilities"][np.arange(20), k])
    assert np.array_equal(stream.signals["w"], stream.signals["probability"])  # assisted: w = P(k*)
    assert np.all(np.isfinite(stream.signals["target_rad"]))


def test_saving_a_stream_changes_no_metric(recorded):
    _, metrics = recorded
    assert run_assist_trial(assist_trial(), AssistSpec(True), want_signals=False).metrics == metrics


def test_same_mode_replayed_reproduces_the_recorded_commands_and_frame_metrics_bit_for_bit(recorded):
    path, sim_metrics = recorded
    metrics = replay_trial(path, "assisted")
    assert metrics["identical_ticks"] == 1.0 and metrics["motor_max_diff_rad"] == 0.0
    assert metrics["same_prediction"] == 1.0 and metrics["ticks"] == 20
    # The trial itself on the replay plant: the frame metrics are the sim's, truth ones absent.
    plant = GloveReplayPlant.from_file(path)
    assert isinstance(plant, Plant) and plant.truth is None
    replayed = run_assist_trial(assist_trial(), AssistSpec(True), want_signals=False,
                                make_plant=lambda control_dt_s, hand: plant)
    for name in ("peak_sea_torque_nm", "mean_w", "prediction_correct", "measured_final_error_deg"):
        assert replayed.metrics[name] == sim_metrics[name], name
    assert set(TRUTH_METRICS) <= set(sim_metrics) and not set(TRUTH_METRICS) & set(replayed.metrics)


def test_other_modes_and_gains_give_other_commands_on_the_same_frames(recorded):
    path, _ = recorded
    unassisted = replay_trial(path, "unassisted")
    assert unassisted["replayed_w_mean"] == 0.0 and unassisted["recorded_w_mean"] > 0.0
    assert unassisted["identical_ticks"] < 0.5 and unassisted["motor_rms_diff_rad"] > 1e-3
    assert unassisted["same_prediction"] == 1.0  # the predictor reads the same frames
    gain = replay_trial(path, "assisted:4")
    assert 0 < gain["motor_rms_diff_rad"] and gain["w_rms_diff"] == 0.0


def test_assist_modes_parse_with_gains():
    assert parse_assist_mode("assisted:4") == AssistSpec(True, 4.0) and str(AssistSpec(True, 4.0)) == "assisted:4"
    assert parse_trial_spec("unassisted").amplification == 1.0 and AssistSpec(False, 2.5).amplification == 2.5
    for bad, match in (("assisted:x", "bad assist gain"), ("assisted:-1", "within 0..10"),
                       ("predict_hust", "unknown assist mode"), ("manual", "unknown glove bench trial kind")):
        with pytest.raises(ConfigError, match=match):
            parse_assist_mode(bad)


def test_an_interrupted_reach_keeps_its_finished_ticks(tmp_path):
    def interrupted_plant(control_dt_s, hand):
        plant = GloveMujocoPlant(control_dt_s=control_dt_s, hand=hand)
        step, calls = plant.step, []

        def step_then_interrupt():
            calls.append(1)
            if len(calls) == 13:
                raise KeyboardInterrupt
            return step()

        plant.step = step_then_interrupt
        return plant

    with pytest.raises(KeyboardInterrupt):
        run_assist_trial(assist_trial(), AssistSpec(True), False, make_plant=interrupted_plant,
                         stream_out=tmp_path / "cut.npz")
    cut = read_stream(tmp_path / "cut.npz")
    assert cut.meta["complete"] is False and cut.n_ticks == 12
    run_assist_trial(assist_trial(), AssistSpec(True), False, stream_out=tmp_path / "full.npz")
    full = read_stream(tmp_path / "full.npz")
    assert np.array_equal(cut.commands["motor_ref_rad"], full.commands["motor_ref_rad"][:12])


def test_a_stream_of_another_system_is_one_clear_error(tmp_path, capsys):
    finger = tmp_path / "finger.npz"
    explore(ExplorationSetup(object="bulb", target_force_n=0.4, stage="fixed", max_steps=5), 0, stream_out=finger)
    with pytest.raises(ConfigError, match="holds a 'finger' stream; expected 'glove'"):
        GloveReplayPlant.from_file(finger)
    assert main(["bench", "glove", "--backend", "replay", "--recording", str(finger), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hapticsim: error:") and "expected 'glove'" in err[0]


def test_cli_run_saves_a_stream_and_bench_replays_it_as_resumable_trials(tmp_path, capsys):
    stream = tmp_path / "run.npz"
    assert main(["run", "glove", "--mode", "unassisted", "--grasp", "ring", "--episode", "1", "--train-trials", "1",
                 "--save-stream", str(stream)]) == 0
    assert f"stream: {stream}" in capsys.readouterr().out
    out = tmp_path / "replay.jsonl"
    args = ["bench", "glove", "--backend", "replay", "--recording", str(stream), "--modes",
            "assisted,unassisted,unassisted:2.5", "--out", str(out), "--jobs", "1", "--no-progress"]
    assert main(args) == 0
    table = capsys.readouterr().out
    assert "Glove replay of" in table and "recorded with unassisted" in table and "unassisted:2.5" in table
    records = {r["controller"]: r["metrics"] for r in read_results(out)}
    assert records["unassisted"]["identical_ticks"] == 1.0
    assert records["assisted"]["identical_ticks"] < 1.0 and records["assisted"]["replayed_w_mean"] > 0
    assert records["unassisted:2.5"]["motor_rms_diff_rad"] > 0
    assert main([*args, "--resume"]) == 0
    capsys.readouterr()
    assert len(read_results(out)) == 3


@pytest.mark.parametrize("args, match", [
    (["--backend", "replay"], "needs --recording"),
    (["--backend", "replay", "--recording", "absent.npz"], "does not exist"),
    (["--recording", "x.npz"], "needs --backend replay"),
    (["--modes", "assisted"], "--modes needs --backend replay"),
])
def test_bench_replay_errors_are_one_line(args, match, capsys):
    assert main(["bench", "glove", *args, "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hapticsim: error:") and match in err[0]


def test_bench_save_streams_writes_one_file_per_assist_trial_and_changes_no_metric(tmp_path, capsys):
    grid = ["bench", "glove", "--parts", "assist", "--grasps", "ring", "--impairments", "0.5", "--episode", "0.5",
            "--assist-train-trials", "1", "--seeds", "2", "--no-figures", "--jobs", "1", "--no-progress"]
    assert main([*grid, "--out", str(tmp_path / "plain.jsonl")]) == 0
    assert main([*grid, "--out", str(tmp_path / "saved.jsonl"), "--save-streams", str(tmp_path / "s")]) == 0
    capsys.readouterr()
    plain = {r["key"]: r["metrics"] for r in read_results(tmp_path / "plain.jsonl")}
    saved = {r["key"]: r["metrics"] for r in read_results(tmp_path / "saved.jsonl")}
    assert plain == saved and len(saved) == 4
    names = {assist_stream_name(make_trials("glove", [r["controller"]], [r["case"]], [r["seed"]])[0])
             for r in read_results(tmp_path / "saved.jsonl")}
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == sorted(names) and len(names) == 4
    one = read_stream(tmp_path / "s" / sorted(names)[0])
    assert json.loads(json.dumps(one.meta["provenance"]["case"])) == one.meta["provenance"]["case"]


def test_env_replay_backend_reproduces_the_recorded_commands_of_the_same_actions(tmp_path):
    out = tmp_path / "ep.npz"
    env = gym.make("hapticsim/RMLGlove-v0", grasp="ring", observe_prediction=True, episode_s=0.5,
                   stream_out=str(out))
    actions = []
    for seed in (0, 1):
        env.reset(seed=seed)
        done = False
        while not done:
            actions.append(env.action_space.sample())
            _, _, _, truncated, info = env.step(actions[-1])
            done = truncated
        assert "true_mcp_rad" in info
    env.close()
    first, second = read_stream(out), read_stream(tmp_path / "ep_1.npz")
    assert first.n_ticks == second.n_ticks == 10 and first.meta["provenance"]["seed"] == 0
    assert np.all(np.isnan(first.signals["u_p_rad"]))  # the agent's commands: no Eq. 22 terms
    env = gym.make("hapticsim/RMLGlove-v0", backend="replay", stream=str(out), observe_prediction=True,
                   stream_out=str(tmp_path / "re.npz"))
    _, info = env.reset(seed=9)
    assert info["grasp"] == "ring" and "true_mcp_rad" not in info
    done, k = False, 0
    while not done:
        _, _, _, done, info = env.step(actions[k])
        k += 1
    env.close()
    again = read_stream(tmp_path / "re.npz")
    assert k == 10 and np.array_equal(again.commands["motor_ref_rad"], first.commands["motor_ref_rad"])
    assert np.array_equal(again.signals["probabilities"], first.signals["probabilities"])


@pytest.mark.parametrize("kwargs, match", [
    (dict(backend="replay"), "needs stream="),
    (dict(stream="x.npz"), "use stream_out="),
    (dict(backend="replay", stream="absent.npz"), "does not exist"),
    (dict(backend="hardware"), "not available"),
])
def test_env_backend_errors_name_the_fix(kwargs, match):
    from hapticsim.systems.glove.env import RmlGloveEnv

    with pytest.raises(ValueError, match=match):
        RmlGloveEnv(**kwargs)
