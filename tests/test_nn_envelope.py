"""The NN controller outside its training envelope (issue 14.1): hand-over to the teacher, one warning."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from hapticsim.bench.runner import make_trials, run_trials
from hapticsim.controllers import FuzzyController, FuzzyParams, HeuristicController, NnForceController, NnModel
from hapticsim.controllers.nn import NnEnvelopeWarning, NnTrainConfig, default_model_path, model_envelope, train_nn
from hapticsim.systems.ar10.bench import run_ar10_trial
from hapticsim.systems.ar10.nn_data import DEFAULT_TARGET_SETS

from test_nn import random_model, synthetic_dataset

pytest.importorskip("torch")


def _with_metadata(model: NnModel, **metadata) -> NnModel:
    arrays = {k: v for k, v in model.arrays().items() if k != "metadata"}
    meta = {k: v for k, v in model.metadata.items() if k != "envelope"}
    return NnModel(**arrays, metadata={**meta, **metadata})


def _force_sequence(n: int = 60, seed: int = 0) -> np.ndarray:
    return np.abs(np.random.default_rng(seed).normal(1.0, 0.4, (n, 3)))


def test_inside_the_envelope_the_network_outside_the_teacher_with_one_warning():
    m_k = [0.05, 0.2, 1.0]
    params = FuzzyParams(m_k=m_k).to_dict()
    model = _with_metadata(random_model(3), envelope={"reference_n": [0.8, 1.2]},
                           data={"controller": "fuzzy:tuned.json", "controller_params": params})
    controller = NnForceController(model, 0.02)
    assert controller.envelope_n == (0.8, 1.2) and isinstance(controller.teacher, FuzzyController)
    assert controller.teacher.params == FuzzyParams.from_dict(params)
    forces = _force_sequence()
    inside = [controller(np.full(3, 1.0), f) for f in forces]
    np.testing.assert_allclose(inside, model.predict(np.column_stack([np.ones(len(forces)), forces])),
                               rtol=0, atol=1e-9)
    assert controller.fallback_calls == 0
    teacher = FuzzyController(FuzzyParams.from_dict(params), 0.02)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        outside = [controller(np.full(3, 3.0), f) for f in forces]
        controller(np.full(3, 1.2), forces[0])  # back inside: the network again
        controller(np.full(3, 0.2), forces[0])  # outside again: no second warning
    expected = [teacher(np.full(3, 3.0), f) for f in forces]
    np.testing.assert_allclose(outside, expected, rtol=0, atol=0)
    messages = [str(w.message) for w in caught if issubclass(w.category, NnEnvelopeWarning)]
    assert len(messages) == 1 and "[0.8, 1.2] N" in messages[0] and "fuzzy:tuned.json" in messages[0]
    assert controller.fallback_calls == len(forces) + 1


def test_teacher_state_restarts_at_each_hand_over():
    model = _with_metadata(random_model(4), envelope={"reference_n": [0.8, 1.2]}, data={"controller": "fuzzy"})
    controller = NnForceController(model, 0.02)
    forces = _force_sequence(20, seed=1)
    with pytest.warns(NnEnvelopeWarning):
        first = [controller(np.full(3, 2.0), f) for f in forces]
    controller(np.full(3, 1.0), forces[0])
    second = [controller(np.full(3, 2.0), f) for f in forces]
    np.testing.assert_array_equal(first, second)  # the fuzzy rate estimate starts afresh, as after reset()


def test_heuristic_teacher_and_unknown_teachers():
    model = _with_metadata(random_model(5), envelope={"reference_n": [0.8, 1.2]}, data={"controller": "heuristic"})
    controller = NnForceController(model)
    assert isinstance(controller.teacher, HeuristicController)
    with pytest.raises(ValueError, match="teacher 'pid'"):
        NnForceController(_with_metadata(random_model(5), envelope={"reference_n": [0.8, 1.2]},
                                         data={"controller": "pid"}))
    with pytest.raises(ValueError, match="does not hold them"):
        NnForceController(_with_metadata(random_model(5), envelope={"reference_n": [0.8, 1.2]},
                                         data={"controller": "fuzzy:gone.json"}))


def test_envelope_of_older_files_and_of_models_without_one():
    legacy = _with_metadata(random_model(6), data={"controller": "fuzzy", "target_sets_n": [[0.8, 1.0, 1.2]]})
    assert model_envelope(legacy) == (0.8, 1.2)
    bare = _with_metadata(random_model(6))
    assert model_envelope(bare) is None
    with pytest.warns(NnEnvelopeWarning, match="no training envelope"):
        controller = NnForceController(bare)
    assert controller.teacher is None and not controller.outside_envelope(30.0)


def test_training_stores_the_reference_interval_of_its_data(tmp_path):
    data = synthetic_dataset(200)
    model = train_nn(data, NnTrainConfig(epochs=2), progress=False).model
    envelope = model.metadata["envelope"]
    assert envelope["reference_n"] == [float(data.x[:, 0].min()), float(data.x[:, 0].max())] == [0.8, 1.2]
    assert envelope["force_n_max"] == data.x[:, 1:].max(axis=0).tolist() and envelope["outside"] == "teacher"
    assert model_envelope(NnModel.load(model.save(tmp_path / "m.npz"))) == (0.8, 1.2)


def test_packaged_model_knows_the_envelope_it_was_trained_on():
    """Whole approaches from free air: each staircase's first level, 0.5-8 N; 10-12 N only seen after 8 N."""
    controller = NnForceController(default_model_path())
    first = [targets[0] for targets in DEFAULT_TARGET_SETS]
    assert controller.envelope_n == pytest.approx((min(first), max(first)), abs=1e-12)
    assert controller.envelope_n == pytest.approx((0.5, 8.0), abs=1e-12)
    assert controller.model.metadata["envelope"]["reference_n_seen"] == pytest.approx([0.5, 12.0], abs=1e-12)
    assert controller.model.metadata["data"]["target_sets_n"] == [list(t) for t in DEFAULT_TARGET_SETS]


def _sweep(references, controllers, objects, duration_s):
    cases = [{"object": o, "user": "typical", "finger_reference": "thumb", "targets": (r,), "duration": duration_s}
             for r in references for o in objects]
    records = run_trials(make_trials("ar10", controllers, cases, range(1)), run_ar10_trial, jobs=2)
    assert all(r["status"] == "ok" for r in records)
    return {(r["controller"], r["case"]["targets"][0], r["case"]["object"]): r["metrics"] for r in records}


def _check_sweep(results, references, objects, envelope=(0.5, 8.0)) -> int:
    """Check every cell; return how many the teacher held (and so the NN had to hold)."""
    held = 0
    for ref in references:
        for obj in objects:
            fuzzy, nn = results[("fuzzy", ref, obj)], results[("nn", ref, obj)]
            if not envelope[0] <= ref <= envelope[1]:  # the teacher throughout: the same trial
                assert nn == fuzzy, (ref, obj)
            if not fuzzy["dropped"]:
                assert not nn["dropped"], (ref, obj)
                # inside the envelope the network itself tracks, within a factor of its teacher
                assert nn["rmse_n"] < max(3 * fuzzy["rmse_n"], 0.05), (ref, obj, nn["rmse_n"], fuzzy["rmse_n"])
                held += 1
    return held


def test_reference_sweep_nn_holds_wherever_its_teacher_holds():
    """Single-level rounds of 4 s on the cube: inside 0.5-8 N the network, outside the teacher."""
    references = (0.3, 0.5, 2.0, 6.0, 8.0, 12.0, 20.0)
    results = _sweep(references, ["fuzzy", "nn"], ["cube"], 4.0)
    _check_sweep(results, references, ["cube"])
    assert not results[("fuzzy", 6.0, "cube")]["dropped"]


@pytest.mark.slow
def test_reference_sweep_every_object_over_the_accepted_range():
    references = (0.3, 0.4, 0.5, 0.65, 0.8, 1.0, 1.5, 2.5, 4.0, 6.0, 9.0, 12.0, 16.0, 25.0, 35.0)
    objects = ["cube", "cylinder", "sphere"]
    held = _check_sweep(_sweep(references, ["fuzzy", "nn"], objects, 10.0), references, objects)
    # the teacher holds everywhere but at the lowest references (it drops the cube and cylinder at 0.3 N)
    assert held >= len(references) * len(objects) - 3, held


def test_bench_warns_once_about_references_outside_the_envelope(tmp_path):
    """The bench's own process warns before its workers fork, so they stay quiet (one line)."""
    import os
    import subprocess
    import sys

    argv = [sys.executable, "-m", "hapticsim.cli", "bench", "ar10", "--controllers", "nn,fuzzy", "--objects", "cube",
            "--users", "typical", "--targets", "0.3,20", "--duration", "1", "--seeds", "2", "--jobs", "2",
            "--no-progress", "--out", str(tmp_path / "r.jsonl")]
    result = subprocess.run(argv, capture_output=True, text=True, timeout=300, env={**os.environ})
    assert result.returncode == 0, result.stderr
    assert result.stderr.count("outside its training envelope [0.5, 8] N") == 1, result.stderr
    at = argv.index("--targets") + 1
    inside = subprocess.run(argv[:at] + ["1.0"] + argv[at + 1:-1] + [str(tmp_path / "inside.jsonl")],
                            capture_output=True, text=True, timeout=300)
    assert inside.returncode == 0 and "training envelope" not in inside.stderr, inside.stderr


def test_train_cli_target_sets_set_the_envelope(tmp_path, capsys):
    from hapticsim.cli import main

    out = tmp_path / "m.npz"
    assert main(["train", "nn", "--target-sets", "0.6;0.9,0.7", "--seeds", "1", "--objects", "sphere", "--users",
                 "typical", "--duration", "1", "--epochs", "1", "--jobs", "1", "--out", str(out),
                 "--no-progress"]) == 0
    assert "2 staircases" in capsys.readouterr().out
    model = NnModel.load(out)
    assert model_envelope(model) == pytest.approx((0.6, 0.9), abs=1e-12)
    assert model.metadata["data"]["target_sets_n"] == [[0.6], [0.9, 0.7]]
    for bad, message in (("0.8,x", "expected force levels"), ("0.8;;1.0", "at least one force level"),
                         ("0.8;50", "outside the sensor's range")):
        with pytest.raises(SystemExit) if message != "outside the sensor's range" else _no_raise():
            code = main(["train", "nn", "--target-sets", bad, "--out", str(tmp_path / "x.npz"), "--no-progress"])
            assert code == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err and len(err.strip().splitlines()) <= 3, err


class _no_raise:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False
