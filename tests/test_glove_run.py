"""The glove seam (Plant protocol, truth apart, the hand as a torque source), its one loop,
the typed bench specs, the env's recording= option, and `hapticsim run glove`."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import rerun_cli
from hapticsim.controllers.assist import AssistParams, ShiftingAuthorityAssist
from hapticsim.errors import ConfigError
from hapticsim.human.wearer import GLOVE_GRASP_NAMES, SimulatedWearer, glove_mcp_target_rad
from hapticsim.plant import Plant, PlantStatus
from hapticsim.systems.glove.env import RmlGloveEnv
from hapticsim.systems.glove.frames import GloveCommand, GloveFrame, GloveTruth, HandTorqueSource
from hapticsim.systems.glove.loop import GloveAssistLoop
from hapticsim.systems.glove.plant import GloveMujocoPlant
from hapticsim.systems.glove.predictor import make_glove_predictor
from hapticsim.systems.glove.specs import SPECS, AssistSpec, GlovePrediction, HustPrediction, parse_trial_spec

RERUN = rerun_cli()


# ----- the Plant seam ----------------------------------------------------------------------------
def test_mujoco_plant_conforms_to_the_plant_protocol_and_clamps_what_it_sends():
    plant = GloveMujocoPlant()
    assert isinstance(plant, Plant) and isinstance(plant.truth, GloveTruth)
    frame = plant.reset(seed=1)
    assert isinstance(frame, GloveFrame) and frame.faults == ()
    assert not any("true" in name for name in GloveFrame.__dataclass_fields__)  # truth stays out of the frame
    sent = plant.apply(GloveCommand(np.array([-1.0, 0.5, 9.0, 0.2, 0.3])))
    np.testing.assert_array_equal(sent.motor_ref_rad, [0.0, 0.5, plant.ctrl_high[2], 0.2, 0.3])
    with pytest.raises(ValueError):
        sent.motor_ref_rad[0] = 1.0  # read-only, like the frame's arrays
    for _ in range(20):
        frame = plant.step()
    assert frame.time_s == pytest.approx(20 * plant.control_dt_s)
    np.testing.assert_allclose(frame.motor_rad, sent.motor_ref_rad, atol=0.05)  # the servos reached the command
    status = plant.status()
    assert isinstance(status, PlantStatus) and status.healthy and status.warnings == 0
    plant.close()


def test_command_of_wrong_shape_is_rejected():
    with pytest.raises(ValueError, match="5 angles"):
        GloveCommand(np.zeros(4))


class ConstantTorque:
    """A HandTorqueSource that flexes every MCP with the same torque."""

    def __init__(self, torque_nm: float) -> None:
        self.torque_nm = torque_nm
        self.calls = 0

    def torque(self, time_s, mcp_rad, mcp_vel_rad_s):
        self.calls += 1
        return np.full(5, self.torque_nm)


def test_the_hand_is_a_torque_source_called_every_substep():
    assert isinstance(SimulatedWearer(0.2), HandTorqueSource)
    hand = ConstantTorque(0.05)
    plant = GloveMujocoPlant(sea_connected=False, hand=hand)
    passive = GloveMujocoPlant(sea_connected=False)
    for p in (plant, passive):
        p.reset(seed=0)
        p.apply(GloveCommand(np.zeros(5)))
        for _ in range(10):
            p.step()
    assert hand.calls == 10 * plant.substeps  # 1 kHz, not once per 20 Hz step
    assert np.all(plant.truth.mcp_rad() > passive.truth.mcp_rad() + math.radians(5.0))
    with pytest.raises(ConfigError, match="torque"):
        GloveMujocoPlant(hand=object())


# ----- the one loop ------------------------------------------------------------------------------
class ScriptedPlant:
    """A Plant[GloveFrame, GloveCommand] with no MuJoCo and no truth: the motor follows the
    command, the MCPs follow a fixed reach; proves the loop needs frames only."""

    control_dt_s = 0.05
    truth = None

    def __init__(self, target_rad):
        self.target_rad = np.asarray(target_rad)
        self.sent: list[np.ndarray] = []

    def reset(self, seed=None):
        self.k, self.motor = 0, np.zeros(5)
        return self._frame()

    def apply(self, command):
        self.motor = np.clip(command.motor_ref_rad, 0.0, 1.3963)
        self.sent.append(self.motor)
        return GloveCommand(self.motor)

    def step(self):
        self.k += 1
        return self._frame()

    def status(self):
        return PlantStatus()

    def close(self):
        pass

    def _frame(self):
        t = self.k * self.control_dt_s
        mcp = self.target_rad * min(t / 1.2, 1.0)
        return GloveFrame(time_s=t, mcp_rad=mcp, motor_rad=self.motor, sea_rad=mcp - self.motor,
                          sea_torque_nm=-1.5 * (mcp - self.motor), pot_sample_time_s=t)


def test_loop_runs_predict_assist_on_any_plant_and_reports_what_was_sent():
    target = glove_mcp_target_rad("medium_cylinder")
    plant = ScriptedPlant(target)
    assert isinstance(plant, Plant)
    assist = ShiftingAuthorityAssist(AssistParams(amplification=2.5), np.zeros(5), np.full(5, 1.3963))
    loop = GloveAssistLoop(plant, make_glove_predictor(), assist)
    loop.reset(seed=0)
    ticks = [loop.step() for _ in range(30)]
    assert [t.frame.time_s for t in ticks] == pytest.approx(np.arange(1, 31) * 0.05)
    for tick, sent in zip(ticks, plant.sent, strict=True):
        np.testing.assert_array_equal(tick.applied.motor_ref_rad, sent)
        assert 0.0 < tick.w <= 1.0 and 0 <= tick.predicted < 5
    assert GLOVE_GRASP_NAMES[ticks[-1].predicted] == "medium_cylinder"
    assert ticks[-1].w > 0.5  # the prediction is confident by the end of the reach


def test_loop_without_authority_or_with_a_given_command_has_w_zero():
    target = glove_mcp_target_rad("ring")
    assist = ShiftingAuthorityAssist(AssistParams(amplification=1.0), np.zeros(5), np.full(5, 1.3963))
    loop = GloveAssistLoop(ScriptedPlant(target), make_glove_predictor(), assist, prediction_authority=False)
    loop.reset(0)
    assert all(loop.step().w == 0.0 for _ in range(10))
    given = loop.step(GloveCommand(np.full(5, 0.3)))
    assert given.w == 0.0 and np.all(given.applied.motor_ref_rad == 0.3)
    bare = GloveAssistLoop(ScriptedPlant(target))
    bare.reset(0)
    assert bare.step(GloveCommand(np.zeros(5))).predicted == -1
    with pytest.raises(ConfigError, match="no assist"):
        bare.step()


# ----- typed specs -------------------------------------------------------------------------------
def test_specs_print_to_and_parse_from_the_results_strings():
    assert [str(s) for s in (HustPrediction(), GlovePrediction(), AssistSpec(False), AssistSpec(True))] == \
        ["predict_hust", "predict_glove", "unassisted", "assisted"]
    for text in SPECS:
        assert str(parse_trial_spec(text)) == text
    assert parse_trial_spec("assisted").amplification == 2.5 and parse_trial_spec("unassisted").amplification == 1.0
    with pytest.raises(ConfigError, match="valid: predict_hust, predict_glove, unassisted, assisted"):
        parse_trial_spec("open-loop")


# ----- the env: reward from frames, recording= ---------------------------------------------------
def test_env_reward_reads_the_potentiometers_and_truth_is_labelled():
    env = RmlGloveEnv(grasp="tripod", episode_s=0.5)
    env.reset(seed=2)
    _, reward, _, _, info = env.step(np.zeros(5))
    measured = env.loop.frame.mcp_rad
    assert info["reward_grasp"] == -float(np.mean(np.abs(measured - info["target_mcp_rad"])))
    assert not np.array_equal(measured, info["true_mcp_rad"])  # truth is in info, named so, not in the reward
    env.close()


@pytest.mark.skipif(RERUN is None, reason="rerun CLI not installed")
def test_env_recording_writes_an_rrd_per_episode(tmp_path):
    path = tmp_path / "glove.rrd"
    env = RmlGloveEnv(grasp="ring", episode_s=0.3, observe_prediction=True, recording=str(path))
    for seed in (0, 1):
        env.reset(seed=seed)
        truncated = False
        while not truncated:
            *_, truncated, _ = env.step(np.zeros(5))
    env.close()
    assert path.stat().st_size > 0
    printed = subprocess.run([RERUN, "rrd", "print", "-v", str(path)], capture_output=True, text=True)
    assert printed.returncode == 0, printed.stderr
    for entity in ("glove/episode_0/mcp_rad/thumb", "glove/episode_1/target_rad/little",
                   "glove/episode_0/sea_rad/ring", "glove/episode_1/motor_rad/index",
                   "glove/episode_0/w", "glove/episode_1/predicted_grasp"):
        assert entity in printed.stdout, entity


def test_env_without_recording_writes_nothing(tmp_path):
    env = RmlGloveEnv(episode_s=0.2)
    env.reset(seed=0)
    env.step(np.zeros(5))
    env.close()
    assert not env.recording.enabled and list(tmp_path.iterdir()) == []


# ----- hapticsim run glove -----------------------------------------------------------------------
def run_cli(args, capsys):
    from hapticsim.cli import main

    try:
        code = main(args)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_run_glove_end_to_end_metrics_figure_and_rerun(tmp_path, capsys):
    figure, rrd = tmp_path / "reach.png", tmp_path / "reach.rrd"
    code, out, err = run_cli(["run", "glove", "--grasp", "tripod", "--impairment", "0.6", "--episode", "1.5",
                              "--train-trials", "1", "--figure", str(figure), "--rerun", str(rrd)], capsys)
    assert code == 0, err
    text, _, figure_line = out.rpartition("figure: ")
    result = json.loads(text)
    assert result["trial"].startswith("glove|assisted|") and "grasp=tripod" in result["trial"]
    for name in ("completed", "completion_time_s", "final_error_deg", "measured_final_error_deg",
                 "peak_force_n", "mean_w", "prediction_correct"):
        assert name in result, name
    assert 0.0 < result["mean_w"] <= 1.0 and result["final_prediction"] in GLOVE_GRASP_NAMES
    assert figure_line.strip() == str(figure) and figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert rrd.stat().st_size > 0


@pytest.mark.parametrize("args, match", [
    (["--grasp", "fist"], "unknown grasp 'fist'; valid: medium_cylinder, ring, tripod, quadpod, ventral"),
    (["--impairment", "1.0"], r"valid: \[0, 1\)"),
    (["--mode", "open-loop"], "valid: predict_hust, predict_glove, unassisted, assisted"),
    (["--mode", "predict_glove"], "valid: unassisted, assisted"),
    (["--episode", "0"], "--episode"),
    (["--train-trials", "0"], "positive integer"),
])
def test_run_glove_bad_values_are_one_line(args, match, capsys):
    code, out, err = run_cli(["run", "glove", *args], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("hapticsim") and "error" in lines[0]
    assert __import__("re").search(match, lines[0]), lines[0]


def test_run_glove_as_a_subprocess():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    done = subprocess.run([sys.executable, "-m", "hapticsim.cli", "run", "glove", "--mode", "unassisted",
                           "--episode", "0.5", "--train-trials", "1"],
                          capture_output=True, text=True, env=env, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["mean_w"] == 0.0 and result["trial"].startswith("glove|unassisted|")


class WithoutTruth:
    """The MuJoCo glove seen through the Plant protocol only: `truth` is None, as on hardware."""

    truth = None

    def __init__(self, **kwargs):
        self._plant = GloveMujocoPlant(**kwargs)
        self.control_dt_s = self._plant.control_dt_s
        self.ctrl_low, self.ctrl_high = self._plant.ctrl_low, self._plant.ctrl_high

    def reset(self, seed=None):
        return self._plant.reset(seed)

    def apply(self, command):
        return self._plant.apply(command)

    def step(self):
        return self._plant.step()

    def status(self):
        return self._plant.status()

    def close(self):
        self._plant.close()


def test_assist_metrics_that_need_truth_are_absent_without_it():
    from hapticsim.bench.runner import make_trials
    from hapticsim.systems.glove.bench import TRUTH_METRICS, assist_case, run_assist_trial

    case = assist_case("ring", 0.5, 1.0, 10.0, 0, 1)
    trial = make_trials("glove", ["assisted"], [case], [0])[0]
    spec = parse_trial_spec(trial.controller)
    with_truth = run_assist_trial(trial, spec, want_signals=True)
    without = run_assist_trial(trial, spec, want_signals=True, make_plant=WithoutTruth)
    assert isinstance(WithoutTruth(), Plant)
    assert set(TRUTH_METRICS) <= set(with_truth.metrics)
    assert not set(TRUTH_METRICS) & set(without.metrics) and "mcp_deg" not in without.signals
    # Every other metric comes from frames and is there either way (the wearer starts from the
    # potentiometer reading instead of the true angles, so the numbers differ a little).
    assert set(without.metrics) == set(with_truth.metrics) - set(TRUTH_METRICS)
    assert all(math.isfinite(v) for v in without.metrics.values())
    assert without.metrics["peak_force_n"] == pytest.approx(with_truth.metrics["peak_force_n"], rel=0.3)
