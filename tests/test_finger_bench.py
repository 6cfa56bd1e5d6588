"""`hapticsim bench finger` and the protocols behind it (Algorithms 2 and 3 on the env)."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest

from hapticsim.systems.finger.bench import path_velocity_mm_s, summarize_finger
from hapticsim.systems.finger.protocol import ExplorationSetup, adaptive_session, explore
from hapticsim.cli import main
from hapticsim.controllers.mamdani import MamdaniParams, adapt_params
from hapticsim.errors import ConfigError
from hapticsim.systems.finger.fidelity import calibrate_depth, load, slide


def test_exploration_is_deterministic_per_seed_and_crosses_the_object():
    setup = ExplorationSetup(object="smooth_plate", target_force_n=0.4, stage="handheld", max_steps=400)
    a, b = explore(setup, seed=3), explore(setup, seed=3)
    c = explore(setup, seed=4)
    assert a.metrics == b.metrics
    assert a.metrics != c.metrics
    m = a.metrics
    assert m["settled"] == 1.0 and m["lost"] == 0.0 and m["warnings"] == 0.0
    assert 0.2 < m["mean_force_n"] < 0.6
    assert m["explored_mm"] > 5.0  # it slides, it does not just press


def test_servo_lag_gives_about_ten_s_v_per_second_and_scales_with_s_v():
    """The one identified number (tau, Table 6 at S_v 0.45 mm) and the law it implies."""
    speeds = {}
    for step in (0.3, 0.9):
        run = explore(ExplorationSetup(object="smooth_plate", target_force_n=0.4, stage="fixed", step_mm=step,
                                       max_steps=300), seed=0, want_signals=True)
        speeds[step] = path_velocity_mm_s(run.signals["contact_position_mm"], run.metrics["duration_s"])
    assert 5.0 < speeds[0.3] / 0.3 < 12.0, speeds
    assert 2.3 < speeds[0.9] / speeds[0.3] < 3.5, speeds  # close to linear (Fig. 17)


def test_algorithm3_session_applies_the_shift_after_each_exploration():
    setup = ExplorationSetup(object="bulb", target_force_n=0.6, stage="fixed", max_steps=250)
    runs, used = adaptive_session(setup, seed=1, adapt=True, explorations=3)
    fixed_runs, fixed_used = adaptive_session(setup, seed=1, adapt=False, explorations=3)
    assert runs[0].metrics == fixed_runs[0].metrics  # same seed, same first exploration
    assert all(p == MamdaniParams() for p in fixed_used)
    for j in range(2):
        m = runs[j].metrics
        assert used[j + 1] == adapt_params(used[j], 0.6, m["mean_force_n"], m["mse_n2"], m["sd_force_n"])
    with pytest.raises(ConfigError, match="fuzzy"):
        adaptive_session(ExplorationSetup(force_law="pid"), seed=0)


def test_alpha_k_and_normal_angle_reach_the_exploration():
    base = ExplorationSetup(object="smooth_plate", target_force_n=0.4, stage="fixed", max_steps=150)
    runs = {name: explore(setup, seed=0).metrics for name, setup in (
        ("paper", base), ("alpha3", replace(base, alpha_k=3.0)), ("surface", replace(base, normal_angle="surface")))}
    assert runs["alpha3"] != runs["paper"] and runs["surface"] != runs["paper"]
    with pytest.raises(ConfigError, match="alpha_k"):
        ExplorationSetup(alpha_k=-1.0)


def test_sliding_fidelity_ours_is_quiet_and_mujoco_default_is_not():
    sds = {}
    for contacts in ("ours", "default"):
        model, data = load("smooth_plate", default_contacts=contacts == "default")
        depth = calibrate_depth(model, data, 0.2)
        sds[contacts] = slide(model, data, depth, 10.0, slide_s=1.0, window_s=0.8)["sd"]
    assert sds["ours"] < 0.01, sds
    assert sds["default"] > 10 * sds["ours"], sds


def test_path_velocity_ignores_jitter_that_a_per_period_sum_would_count():
    t = np.arange(101) * 0.01
    clean = np.c_[5.0 * t, np.zeros_like(t)]  # 5 mm/s along x
    jitter = clean + np.random.default_rng(0).normal(0.0, 0.02, clean.shape)
    per_period = np.hypot(*np.diff(jitter, axis=0).T).sum() / 1.0
    assert path_velocity_mm_s(clean, 1.0) == pytest.approx(5.0)
    assert abs(path_velocity_mm_s(jitter, 1.0) - 5.0) < 0.3
    assert per_period > 5.5


def test_bench_cli_small_run_prints_every_part_and_resumes(tmp_path, capsys):
    out = tmp_path / "finger.jsonl"
    argv = ["bench", "finger", "--parts", "table4,adaptive,fig5,table6", "--objects", "smooth_plate",
            "--targets", "0.6", "--explorations", "2", "--table6-objects", "smooth_plate", "--table6-targets",
            "0.4", "--table6-steps", "0.45", "--table6-velocities", "5", "--fig5-seeds", "1",
            "--stage", "fixed", "--pid-grid", "2/2/0.01", "--max-steps", "200", "--jobs", "2",
            "--no-progress", "--out", str(out)]
    assert main(argv + ["--seeds", "1"]) == 0
    text = capsys.readouterr().out
    for heading in ("Table 4 layout", "Adaptive tuning", "Fig. 5", "Table 6 layout, open-loop",
                    "Table 6 layout, velocity-pid", "Avg. (paper, 25 objects)", "0.076 / 0.0072"):
        assert heading in text, heading
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert all(r["status"] == "ok" for r in records)
    assert {r["case"]["part"] for r in records} == {"session", "fig5", "table6"}
    assert len(records) == len({r["key"] for r in records})
    # resume: nothing left to run, same summary
    assert main(argv + ["--seeds", "1", "--resume"]) == 0
    assert summarize_finger(records).split("\n")[0] in capsys.readouterr().out


def test_bench_rerun_records_force_contact_trajectory_and_object(tmp_path, capsys):
    import subprocess

    from conftest import rerun_cli

    rrd = tmp_path / "finger.rrd"
    argv = ["bench", "finger", "--parts", "fig5", "--pid-grid", "2/2/0.01", "--fig5-seeds", "1",
            "--max-steps", "80", "--jobs", "1", "--no-progress", "--rerun", str(rrd)]
    assert main(argv) == 0
    assert "rerun recording" in capsys.readouterr().out
    rerun = rerun_cli()
    assert rerun is not None, "rerun-sdk installs the rerun CLI"
    printed = subprocess.run([rerun, "rrd", "print", "-v", str(rrd)], capture_output=True, text=True)
    assert printed.returncode == 0, printed.stderr
    for entity in ("normal_force_n", "target_force_n", "contact_position_mm/x_O", "contact_tip_mm/z_E",
                   "bodies/object", "k", "step_mm"):
        assert entity in printed.stdout, entity


@pytest.mark.parametrize("extra, message", [
    (["--objects", "teapot"], "unknown object 'teapot'"),
    (["--targets", "1.5"], "beyond what the finger can push"),
    (["--parts", "table9"], "unknown part 'table9'"),
    (["--stage", "wobbly"], "unknown stage 'wobbly'"),
    (["--table6-steps", "3"], "step range"),
    (["--pid-grid", "1/2"], "bad PID gain set"),
    (["--alpha-k", "0"], "--alpha-k must be within 0..10"),
    (["--normal-angle", "tilted"], "valid: radial, surface"),
])
def test_bench_bad_options_give_one_line_and_exit_2(extra, message, capsys):
    try:
        code = main(["bench", "finger", *extra])
    except SystemExit as exc:  # argparse-level errors exit from inside main
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_explorations_without_a_second_of_stable_force_are_not_adapted_on():
    """MIN_STABLE_S: too short to settle -> invalid, counted, and Algorithm 3 leaves the FIS alone."""
    short = ExplorationSetup(object="bulb", target_force_n=0.6, stage="fixed", max_steps=60)
    run = explore(short, seed=0)
    assert run.metrics["valid"] == 0.0 and run.metrics["stable_s"] < 1.0
    runs, used = adaptive_session(short, seed=0, adapt=True, explorations=3)
    assert all(p == MamdaniParams() for p in used)
    long = explore(replace(short, max_steps=300), seed=0)
    assert long.metrics["valid"] == 1.0


def test_fidelity_summary_lists_ours_first_by_force_and_speed():
    from hapticsim.systems.finger.bench import FIDELITY_SPEEDS_MM_S, summarize_fidelity

    def record(contacts, target, sd):
        metrics = {}
        for v in FIDELITY_SPEEDS_MM_S:
            metrics.update({f"mean_n@{v:g}": target, f"sd_n@{v:g}": sd, f"sd_detrended_n@{v:g}": sd,
                            f"lost@{v:g}": 0.0})
        return {"status": "ok", "case": {"part": "fidelity", "contacts": contacts, "target": target},
                "metrics": metrics}

    text = summarize_fidelity([record("default", 0.2, 0.03), record("ours", 0.7, 4e-5), record("ours", 0.2, 5e-6)])
    rows = [line.split("|")[1:3] for line in text.splitlines()[3:]]
    assert [(c.strip(), f.strip()) for c, f in rows[::len(FIDELITY_SPEEDS_MM_S)]] == [
        ("ours", "0.2"), ("ours", "0.7"), ("default", "0.2")]
    assert "3.0e-02" in text and len(rows) == 3 * len(FIDELITY_SPEEDS_MM_S)


# ----- typed controller specs ----------------------------------------------------------------------
def test_controller_specs_print_back_to_the_bench_texts_and_dispatch_by_type():
    from hapticsim.controllers.pid import PidGains
    from hapticsim.systems.finger.specs import (ForceLawSpec, FuzzySession, NoController, VelocityMode,
                                                parse_controller)

    expected = {"none": NoController(), "fuzzy-adaptive": FuzzySession(True), "fuzzy-fixed": FuzzySession(False),
                "fuzzy": ForceLawSpec("fuzzy"), "pid": ForceLawSpec("pid"),
                "pid:4/4/0.02": ForceLawSpec("pid", PidGains(4.0, 4.0, 0.02)),
                "open-loop": VelocityMode(False), "velocity-pid": VelocityMode(True)}
    for text, spec in expected.items():
        assert parse_controller(text) == spec
        assert str(spec) == text
    assert str(parse_controller("pid:4.0/4/2e-2")) == "pid:4/4/0.02"  # canonical :g form


@pytest.mark.parametrize("text, message", [
    ("fuzzy-adaptve", "valid: none, fuzzy-adaptive, fuzzy-fixed"),
    ("pid:1/2", "bad PID gain set '1/2'"),
    ("pid:1/-2/0", "bad PID gain set"),
    ("pid:a/b/c", "bad PID gain set"),
])
def test_bad_controller_texts_name_the_valid_forms(text, message):
    from hapticsim.systems.finger.specs import parse_controller

    with pytest.raises(ConfigError, match=re.escape(message)):
        parse_controller(text)


def test_trial_whose_controller_does_not_fit_its_part_is_refused():
    from hapticsim.bench.runner import make_trials
    from hapticsim.systems.finger.bench import run_finger_trial

    trial = make_trials("finger", ["open-loop"], [{"part": "fig5", "object": "bulb", "stage": "fixed",
                                                   "max_steps": 50}], [0])[0]
    with pytest.raises(ConfigError, match="runs part 'table6', not 'fig5'"):
        run_finger_trial(trial, want_signals=False)


class _NoTruthPlant:
    """The MuJoCo finger seen through the Plant protocol only, as a hardware plant would be."""

    truth = None

    def __init__(self, plant):
        self._plant, self.control_dt_s = plant, plant.control_dt_s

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

    @property
    def command(self):
        return self._plant.command


def test_exploration_runs_on_a_plant_without_truth_and_leaves_truth_signals_out():
    from hapticsim.plant import Plant
    from hapticsim.systems.finger.plant import FingerMujocoPlant
    from hapticsim.systems.finger.task import ExplorationTask, ExplorationTaskParams

    setup = ExplorationSetup(object="smooth_plate", target_force_n=0.4, stage="fixed", max_steps=200)
    plant = _NoTruthPlant(FingerMujocoPlant("smooth_plate"))
    assert isinstance(plant, Plant) and isinstance(plant._plant, Plant)
    task = ExplorationTask(plant, ExplorationTaskParams(target_force_n=0.4))
    blind = explore(setup, seed=1, want_signals=True, task=task)
    sim = explore(setup, seed=1, want_signals=True)
    assert "true_force_n" in sim.signals and "pose/object" in sim.signals
    assert "true_force_n" not in blind.signals and "pose/object" not in blind.signals
    assert set(blind.metrics) == set(sim.metrics)
    assert blind.metrics["settled"] == 1.0 and 0.2 < blind.metrics["mean_force_n"] < 0.6
    # the applied commands are what the plant clamped to its joint ranges
    low, high = plant._plant.joint_low, plant._plant.joint_high
    assert ((low <= blind.signals["joint_cmd_rad"]) & (blind.signals["joint_cmd_rad"] <= high)).all()
