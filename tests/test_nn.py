"""The NN force controller of Sec. IV of the AR10 paper: inference, file format, training, data."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hapticsim.cli import main
from hapticsim.controllers import (
    ForceController,
    FuzzyController,
    NnForceController,
    NnModel,
    make_force_controller,
)
from hapticsim.controllers.nn import (
    LAYER_SIZES,
    MODEL_FORMAT,
    NnTrainConfig,
    default_model_path,
    save_npz_atomic,
    train_nn,
)
from conftest import rerun_cli
from hapticsim.commands import data_path_for
from hapticsim.controllers.nn_dataset import DATA_FORMAT, NnDataset
from hapticsim.systems.ar10 import nn_data
from hapticsim.systems.ar10.nn_data import NnDataConfig, generate_nn_dataset, run_data_trial
from hapticsim.systems.ar10.task import finger_references

torch = pytest.importorskip("torch")


def random_model(seed: int = 0) -> NnModel:
    """A model of Table I with random weights and scalers (gain range wide enough not to bind)."""
    rng = np.random.default_rng(seed)
    sizes = LAYER_SIZES
    weights = {}
    for i, (w, b) in enumerate((("W1", "b1"), ("W2", "b2"), ("W_out", "b_out"))):
        weights[w] = rng.normal(0, 1 / np.sqrt(sizes[i]), (sizes[i + 1], sizes[i]))
        weights[b] = rng.normal(0, 0.1, sizes[i + 1])
    metadata = {"format": MODEL_FORMAT, "architecture": {"layers": list(sizes), "activation": "relu",
                "output": "linear", "inputs": ["F_ref", "f_T", "f_I", "f_M"], "outputs": ["K_T", "K_I", "K_M"]},
                "note": "random", "envelope": {"reference_n": [-1e9, 1e9]}}
    return NnModel(**weights, x_mean=rng.uniform(0.3, 1.0, 4), x_scale=rng.uniform(0.1, 0.5, 4),
                   y_mean=rng.uniform(0.1, 0.5, 3), y_scale=rng.uniform(0.05, 0.3, 3),
                   gain_min=np.zeros(3), gain_max=np.full(3, 100.0), metadata=metadata)


def torch_gains(model: NnModel, x: np.ndarray) -> np.ndarray:
    net = model.to_torch(torch.float64)
    with torch.no_grad():
        z = net(torch.from_numpy((x - model.x_mean) / model.x_scale)).numpy()
    return np.clip(z * model.y_scale + model.y_mean, model.gain_min, model.gain_max)


def synthetic_dataset(n: int = 400, seed: int = 0) -> NnDataset:
    """Gains a smooth function of the force errors, like a fuzzy schedule without the rate."""
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.choice([0.8, 1.0, 1.2], n), rng.uniform(0.0, 1.5, (n, 3))])
    y = 0.05 + 0.9 / (1.0 + np.exp(-8.0 * (x[:, :1] - x[:, 1:] - 0.4)))
    return NnDataset(x, y, np.zeros(n, int), np.ones(n, bool), {"format": DATA_FORMAT, "synthetic": True})


# ----- inference ------------------------------------------------------------------------------
def test_numpy_inference_equals_torch_forward():
    model = random_model(1)
    x = np.random.default_rng(2).uniform(-0.5, 2.0, (200, 4))
    expected = torch_gains(model, x)
    np.testing.assert_allclose(model.predict(x), expected, rtol=0, atol=1e-6)
    controller = NnForceController(model, 0.02)
    calls = np.array([controller(np.full(3, row[0]), row[1:]) for row in x])
    np.testing.assert_allclose(calls, expected, rtol=0, atol=1e-6)
    assert isinstance(controller, ForceController) and controller.name == "nn"


def test_controller_clips_to_training_range_and_freezes_nonfinite_fingers():
    model = random_model(3)
    arrays = model.arrays()
    arrays.pop("metadata")
    narrow = NnModel(**{**arrays, "gain_min": np.full(3, 0.2), "gain_max": np.full(3, 0.21)},
                     metadata=model.metadata)
    controller = NnForceController(narrow)
    for force in np.random.default_rng(0).uniform(0, 2, (20, 3)):
        gains = controller(np.full(3, 1.0), force)
        assert np.all(gains >= 0.2) and np.all(gains <= 0.21)
    controller = NnForceController(model)
    good = controller(np.full(3, 1.0), np.array([0.9, 0.4, 0.5]))
    held = controller(np.full(3, 1.0), np.array([0.9, np.nan, 0.5]))
    assert held[1] == 0.0 and held[0] == good[0] and held[2] == good[2]  # last finite reading used
    with pytest.raises(ValueError, match="finite"):
        controller(np.full(3, np.nan), np.zeros(3))
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        controller(np.ones(3), np.zeros(4))


# ----- file format ----------------------------------------------------------------------------
def test_model_file_round_trips(tmp_path):
    model = random_model(4)
    path = model.save(tmp_path / "m.npz")
    loaded = NnModel.load(path)
    for name, array in model.arrays().items():
        if name != "metadata":
            assert np.array_equal(getattr(loaded, name), array), name
    assert loaded.metadata == model.metadata
    with np.load(path, allow_pickle=False) as data:  # plain arrays, no pickle needed
        assert json.loads(str(data["metadata"][()]))["format"] == MODEL_FORMAT
    x = np.random.default_rng(0).uniform(0, 1.5, (10, 4))
    assert np.array_equal(NnForceController(loaded)(np.full(3, x[0, 0]), x[0, 1:]),
                          NnForceController(model)(np.full(3, x[0, 0]), x[0, 1:]))


def _write(path, arrays):
    np.savez(path, **arrays)
    return path


def test_bad_model_files_name_the_file_and_the_problem(tmp_path):
    missing = tmp_path / "nope.npz"
    with pytest.raises(ValueError, match=r"nope\.npz.*does not exist"):
        NnModel.load(missing)
    with pytest.raises(ValueError, match=r"nope\.npz.*does not exist"):
        make_force_controller(f"nn:{missing}", 0.02)

    arrays = random_model().arrays()
    bad_shape = _write(tmp_path / "shape.npz", {**arrays, "W2": np.zeros((64, 32))})
    with pytest.raises(ValueError, match=r"shape\.npz.*W2 has shape \(64, 32\), expected \(64, 64\)"):
        NnModel.load(bad_shape)

    no_scalers = _write(tmp_path / "noscale.npz",
                        {k: v for k, v in arrays.items() if k not in ("x_mean", "x_scale", "y_mean", "y_scale")})
    with pytest.raises(ValueError, match=r"noscale\.npz.*lacks scalers.*x_mean"):
        make_force_controller(f"nn:{no_scalers}", 0.02)

    metadata = json.loads(str(arrays["metadata"][()]))
    metadata["architecture"]["layers"] = [4, 32, 32, 3]
    wrong_arch = _write(tmp_path / "arch.npz", {**arrays, "metadata": np.array(json.dumps(metadata))})
    with pytest.raises(ValueError, match=r"arch\.npz.*architecture layers"):
        NnModel.load(wrong_arch)

    not_npz = tmp_path / "text.npz"
    not_npz.write_text("hello")
    with pytest.raises(ValueError, match=r"text\.npz.*not a readable \.npz"):
        NnModel.load(not_npz)


def test_interrupted_save_leaves_nothing(tmp_path, monkeypatch):
    target = tmp_path / "model.npz"

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", interrupted)
    with pytest.raises(KeyboardInterrupt):
        save_npz_atomic(target, {"a": np.zeros(3)})
    assert list(tmp_path.iterdir()) == []


# ----- training -------------------------------------------------------------------------------
def test_training_reduces_test_mse_and_is_bit_for_bit_deterministic():
    data = synthetic_dataset()
    config = NnTrainConfig(epochs=15, seed=3)
    first = train_nn(data, config, progress=False)
    again = train_nn(data, config, progress=False)
    history = first.history["test_mse_std"]
    assert history[-1] < 0.5 * history[0]
    assert first.model.metadata["mse"]["test_mse_std"] < 0.1  # predicting the mean scores ~1
    for name, array in first.model.arrays().items():
        if name != "metadata":
            assert np.array_equal(array, getattr(again.model, name)), name
    other = train_nn(data, NnTrainConfig(epochs=1, seed=4), progress=False)
    assert not np.array_equal(other.model.W1, first.model.W1)
    meta = first.model.metadata
    assert meta["training"]["batch_size"] == 32 and meta["training"]["learning_rate"] == 1e-3
    assert meta["training"]["n_train"] == 320 and meta["training"]["n_test"] == 80
    assert meta["data"]["synthetic"] is True


def test_train_command_twice_gives_identical_weights(tmp_path, capsys):
    data = synthetic_dataset(200).save(tmp_path / "data.npz")
    outs = [tmp_path / "a.npz", tmp_path / "b.npz"]
    for out in outs:
        assert main(["train", "nn", "--data", str(data), "--epochs", "3", "--out", str(out),
                     "--no-progress"]) == 0
    assert "test" in capsys.readouterr().out
    a, b = NnModel.load(outs[0]), NnModel.load(outs[1])
    for name in ("W1", "b1", "W2", "b2", "W_out", "b_out", "x_mean", "x_scale", "y_mean", "y_scale"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert main(["train", "nn", "--data", str(data), "--controller", "fuzzy", "--out", str(outs[0])]) == 2
    assert "--controller" in capsys.readouterr().err


def test_train_cli_logs_the_loss_per_epoch_to_rerun(tmp_path, capsys):
    data = synthetic_dataset(200).save(tmp_path / "data.npz")
    rrd = tmp_path / "train.rrd"
    assert main(["train", "nn", "--data", str(data), "--epochs", "4", "--out", str(tmp_path / "m.npz"),
                 "--rerun", str(rrd), "--no-progress"]) == 0
    assert f"rerun recording: {rrd}" in capsys.readouterr().out
    rerun = rerun_cli()
    assert rerun is not None, "rerun-sdk installs the rerun CLI"
    verify = subprocess.run([rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run([rerun, "rrd", "print", "-v", str(rrd)], capture_output=True, text=True).stdout
    for entity in ("train_mse_std", "test_mse_std", "epoch"):
        assert re.search(rf"with 4 rows .* - /train/nn/{entity} ", printed), (entity, printed)


def test_generated_data_goes_beside_the_model_but_never_into_the_package(tmp_path):
    assert data_path_for(tmp_path / "m.npz") == tmp_path / "m_data.npz"
    assert data_path_for(default_model_path()) == Path("nn_default_data.npz")


# ----- packaged default -----------------------------------------------------------------------
def test_packaged_default_loads_and_gives_nonnegative_gains():
    assert default_model_path().is_file()
    controller = make_force_controller("nn", 0.02)
    assert isinstance(controller, NnForceController) and controller.name == "nn"
    for force in ([0.0, 0.0, 0.0], [0.8, 0.4, 0.4], [1.5, 0.9, 0.9]):
        gains = controller(np.full(3, 1.0), np.array(force))
        assert gains.shape == (3,) and np.all(np.isfinite(gains)) and np.all(gains >= 0)
    meta = controller.model.metadata
    assert meta["architecture"]["layers"] == [4, 64, 64, 3]
    assert meta["training"]["epochs"] == 200 and meta["data"]["controller"].startswith("fuzzy")


def test_inference_does_not_import_torch():
    code = ("import sys, numpy as np; from hapticsim.controllers import make_force_controller; "
            "c = make_force_controller('nn', 0.02); c(np.ones(3), np.zeros(3)); "
            "print('torch' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


# ----- data generation ------------------------------------------------------------------------
def test_data_generator_tiny_run(tmp_path):
    config = NnDataConfig(objects=("sphere",), users=("typical",), target_sets=((0.8, 1.0, 1.2),), seeds=(0,),
                          round_duration_s=3.0)
    data = generate_nn_dataset(config, jobs=1)
    assert data.x.shape[1] == 4 and data.y.shape == (data.n_samples, 3) and data.n_samples > 150
    assert int(data.in_round.sum()) == 150  # 3 s at 50 Hz
    assert np.all(data.x[data.in_round, 0] == np.repeat([0.8, 1.0, 1.2], 50))
    prov = data.provenance
    assert prov["controller"] == "fuzzy" and prov["controller_params"]["m_k"] == [0.03, 0.12, 1.0]
    assert prov["seeds"] == [0] and prov["objects"] == ["sphere"] and prov["users"] == ["typical"]
    assert prov["n_samples"] == data.n_samples and "hapticsim_version" in prov and "created_utc" in prov
    # X and Y belong to the same controller call: replaying the fuzzy controller on X gives Y.
    replay = FuzzyController(dt_s=0.02)
    gains = [replay(finger_references(row[0], row[1:], "thumb"), row[1:]) for row in data.x]
    np.testing.assert_allclose(gains, data.y, rtol=0, atol=1e-12)
    loaded = NnDataset.load(data.save(tmp_path / "d.npz"))
    assert np.array_equal(loaded.x, data.x) and np.array_equal(loaded.y, data.y)
    assert loaded.provenance == prov


def test_data_set_through_the_runner_equals_the_trials_run_one_by_one():
    """`generate_nn_dataset` runs its trials through `bench.runner.run_trials`; whatever the
    number of jobs, the samples are those of `run_data_trial` over `config.trials()`, in order
    (what the generator did before it used the runner)."""
    config = NnDataConfig(objects=("sphere", "cube"), users=("typical",), target_sets=((0.8, 1.0, 1.2),),
                          seeds=(3, 4), round_duration_s=1.0)
    runs = [run_data_trial(config, trial) for trial in config.trials()]
    rows = np.concatenate([r[0] for r in runs])
    for jobs in (1, 2):
        data = generate_nn_dataset(config, jobs=jobs)
        assert data.x.tobytes() == rows[:, :4].tobytes() and data.y.tobytes() == rows[:, 4:].tobytes()
        assert np.array_equal(data.trial, np.concatenate([np.full(len(r[0]), i) for i, r in enumerate(runs)]))
        assert np.array_equal(data.in_round, np.concatenate([r[1] for r in runs]))
        assert data.provenance["trials"] == [r[2] for r in runs]
    # the container moved down into controllers; the old import path still names it
    assert nn_data.NnDataset is NnDataset and nn_data.DATA_FORMAT == DATA_FORMAT


def test_data_config_rejects_bad_input():
    with pytest.raises(ValueError, match="unknown object 'mug'"):
        NnDataConfig(objects=("mug",))
    with pytest.raises(ValueError, match="cannot be 'nn'"):
        NnDataConfig(controller="nn")
    with pytest.raises(ValueError, match="drives sigma_input"):
        NnDataConfig(controller="pid")
