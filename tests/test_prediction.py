"""Grasp prediction core: grasps, synthetic data, PCA (Eq. 1-4), GP (Eq. 10-13), both
predictors (Eq. 5-9, Eq. 14-19 / Algorithm 1), the evaluation protocol and the file loader."""

from __future__ import annotations

import numpy as np
import pytest

from hapticsim.errors import ConfigError
from hapticsim.prediction import (
    FILE_COLUMNS,
    GRASPS,
    GROUPS,
    EvaluationParams,
    HandCoupling,
    SyntheticDatasetParams,
    TrajectoryParams,
    evaluate_dataset,
    final_postures_deg,
    fit_pca,
    generate_dataset,
    gp_posterior,
    grasp,
    grasp_group,
    load_trajectories,
    run_evaluation,
    same_group,
    save_trajectories,
)
from hapticsim.prediction.dataset import ANGLE_COLUMNS, TrajectoryDataset, Trial
from hapticsim.prediction.evaluate import train_models
from hapticsim.prediction.grasps import JOINT_RANGES_DEG, JOINT_NAMES_16, rest_posture_deg
from hapticsim.prediction.regression import completion_time_s
from hapticsim.prediction.trajectory import predict_prefixes

SMALL_GRASPS = (1, 9, 13, 17, 22, 31)


@pytest.fixture(scope="module")
def small_dataset() -> TrajectoryDataset:
    params = SyntheticDatasetParams(n_subjects=2, grasps=SMALL_GRASPS, n_objects=2, n_trials=2)
    return generate_dataset(params, rng=np.random.default_rng(7))


# ----- grasps ------------------------------------------------------------------------------
def test_the_33_grasps_and_table_ii_groups():
    assert [g.number for g in GRASPS] == list(range(1, 34))
    members = sorted(k for group in GROUPS.values() for k in group)
    assert members == list(range(1, 34))  # Table II is a partition
    assert grasp(17).name == "Index Finger Extension" and grasp_group(17) == "IEW"
    assert same_group(2, 3) and same_group(24, 31) and not same_group(2, 13)
    with pytest.raises(ConfigError, match="valid: integers 1..33"):
        grasp(34)
    for k in (10, 21, 23, 24, 30, 32):  # the grasps without YCB data name their derivation
        assert grasp(k).posture_source.startswith("no data:")


def test_final_postures_lie_in_the_joint_ranges_and_differ():
    postures = final_postures_deg()
    assert postures.shape == (33, 16)
    low = np.array([JOINT_RANGES_DEG[n][0] for n in JOINT_NAMES_16])
    high = np.array([JOINT_RANGES_DEG[n][1] for n in JOINT_NAMES_16])
    assert np.all(postures >= low) and np.all(postures <= high)
    distance = np.abs(postures[:, None] - postures[None]).mean(axis=2)
    assert np.all(distance[~np.eye(33, dtype=bool)] > 1.0)
    # DIP follows the coupling ratio.
    p = grasp(2).posture_16_deg(0.5)
    assert p[JOINT_NAMES_16.index("index_dip")] == pytest.approx(0.5 * p[JOINT_NAMES_16.index("index_pip")])


def test_coupling_reduces_16_to_12_dof():
    coupling = HandCoupling(2.0 / 3.0)
    rng = np.random.default_rng(0)
    x12 = rng.uniform(0, 60, size=(5, 12))
    x16 = coupling.expand(x12)
    assert x16.shape == (5, 16)
    np.testing.assert_allclose(coupling.reduce(x16), x12, atol=1e-12)
    assert HandCoupling(mode="drop").reduce(x16).shape == (5, 12)
    with pytest.raises(ConfigError, match="16 joint angles"):
        coupling.reduce(x12)
    with pytest.raises(ConfigError, match="valid: least_squares, drop"):
        HandCoupling(mode="average")


# ----- PCA: Eq. 1-4 against sklearn -----------------------------------------------------
def test_pca_matches_sklearn(small_dataset):
    from sklearn.decomposition import PCA

    coupling = HandCoupling()
    x = np.stack([coupling.reduce(t.angles_deg[-1]) for t in small_dataset.trials])
    ours = fit_pca(x, 6)
    ref = PCA(n_components=6, svd_solver="full").fit(x)
    signs = np.sign(np.sum(ours.components * ref.components_.T, axis=0))
    np.testing.assert_allclose(ours.components * signs, ref.components_.T, atol=1e-8)
    np.testing.assert_allclose(ours.eigenvalues, ref.explained_variance_, rtol=1e-10)
    np.testing.assert_allclose(ours.explained_variance_ratio, ref.explained_variance_ratio_, rtol=1e-10)
    np.testing.assert_allclose(ours.transform(x) * signs, ref.transform(x), atol=1e-8)
    np.testing.assert_allclose(ours.project(x), x @ ours.components)  # Eq. 4 as written


# ----- synthetic data ----------------------------------------------------------------------
def test_trajectories_start_at_rest_and_end_at_the_final_posture_at_rest():
    params = SyntheticDatasetParams.noiseless(n_subjects=1, grasps=(2, 16), n_objects=1, n_trials=1,
                                              sample_rate_hz=1000.0)  # fmt: skip
    data = generate_dataset(params, rng=np.random.default_rng(0))
    for trial in data.trials:
        np.testing.assert_allclose(trial.angles_deg[0], rest_posture_deg(), atol=1e-9)
        np.testing.assert_allclose(trial.angles_deg[-1], grasp(trial.grasp).posture_16_deg(), atol=1e-9)
    # With jitter too: the last sample is the target; the speed falls to ~0 at both ends.
    jittered_params = SyntheticDatasetParams(n_subjects=1, grasps=(2, 16, 29), n_objects=1, sample_rate_hz=1000.0)
    jittered = generate_dataset(jittered_params, rng=np.random.default_rng(1))
    for trial in jittered.trials:
        np.testing.assert_allclose(trial.angles_deg[-1], trial.target_deg, atol=1e-9)
        speed = np.abs(np.diff(trial.angles_deg, axis=0)) / np.diff(trial.time_s)[:, None]
        peak = speed.max(axis=0)
        assert np.all(speed[-1] <= 0.01 * peak + 1e-9)
        assert np.all(speed[0] <= 0.01 * peak + 1e-9)
        assert trial.angles_12_deg().shape == (len(trial.time_s), 12)


def test_dataset_shape_and_determinism_per_seed(small_dataset):
    assert small_dataset.synthetic and "SYNTHETIC" in small_dataset.description
    assert len(small_dataset) == 2 * len(SMALL_GRASPS) * 2 * 2
    again = generate_dataset(SyntheticDatasetParams(n_subjects=2, grasps=SMALL_GRASPS, n_objects=2, n_trials=2),
                             rng=np.random.default_rng(7))  # fmt: skip
    for a, b in zip(small_dataset.trials, again.trials, strict=True):
        assert a.key == b.key
        np.testing.assert_array_equal(a.angles_deg, b.angles_deg)
        np.testing.assert_array_equal(a.time_s, b.time_s)
    other = generate_dataset(SyntheticDatasetParams(n_subjects=2, grasps=SMALL_GRASPS, n_objects=2, n_trials=2),
                             rng=np.random.default_rng(8))  # fmt: skip
    assert not np.array_equal(other.trials[0].angles_deg[-1], small_dataset.trials[0].angles_deg[-1])
    assert SyntheticDatasetParams.hust_size().n_subjects == 30
    with pytest.raises(ConfigError, match="valid: 1..33"):
        SyntheticDatasetParams(grasps=(0, 1))


# ----- GP: Eq. 10-13 against sklearn ----------------------------------------------------
def test_gp_posterior_matches_sklearn():
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, WhiteKernel
    from sklearn.gaussian_process.kernels import ConstantKernel as C

    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 25)
    y = 20.0 * np.sin(3.0 * t) + rng.normal(0.0, 1.0, t.size)
    tq = np.linspace(0.0, 1.0, 101)
    sigma_f, length, noise = 30.0, 0.1, 2.5
    kernel = C(sigma_f**2, "fixed") * RBF(length, "fixed") + WhiteKernel(noise, "fixed")
    gp = GaussianProcessRegressor(kernel, alpha=0.0, optimizer=None, normalize_y=False).fit(t[:, None], y)
    mean_ref, std_ref = gp.predict(tq[:, None], return_std=True)
    mean, var = gp_posterior(t, y, noise, tq, sigma_f, length)
    np.testing.assert_allclose(mean, mean_ref, atol=1e-6)
    np.testing.assert_allclose(var, std_ref**2, atol=1e-6)
    # Batched over (grasp, PC) as the table uses it.
    mean_b, var_b = gp_posterior(t, np.stack([y, 2 * y]), np.full((2, t.size), noise), tq, sigma_f, length)
    np.testing.assert_allclose(mean_b[1], 2 * mean_ref, atol=1e-6)
    np.testing.assert_allclose(var_b[1], std_ref**2, atol=1e-6)


# ----- regression: Eq. 7 -----------------------------------------------------------------
def test_completion_time_is_the_argmin_of_eq7():
    rng = np.random.default_rng(4)
    beta = rng.normal(0.0, 50.0, 6)
    final, initial = rng.normal(60.0, 30.0, (5, 6)), rng.normal(10.0, 5.0, (5, 6))
    tau = completion_time_s(beta, final, initial)
    grid = np.linspace(-5.0, 5.0, 200001)
    objective = np.abs(beta[None, None, :] * grid[:, None, None] - final[None] + initial[None])
    objective = (objective / (6 * np.sqrt(beta**2 + 1.0))).sum(axis=2)  # (grid, G)
    for g in range(5):
        assert objective[np.argmin(np.abs(grid - tau[g])), g] <= objective[:, g].min() + 1e-3


# ----- predictors and the evaluation protocol --------------------------------------------
def test_both_predictors_identify_the_grasp_at_full_motion_on_noiseless_data():
    params = SyntheticDatasetParams.noiseless(n_subjects=1, grasps=SMALL_GRASPS, n_objects=2, n_trials=2,
                                              trial_offset_sd_deg=1.0, trial_duration_sd=0.05)  # fmt: skip
    data = generate_dataset(params, rng=np.random.default_rng(0))
    for scaling in ("scalar", "algorithm1"):
        prm = EvaluationParams(noise_half_width_deg=0.0, trajectory=TrajectoryParams(time_scaling=scaling))
        result = evaluate_dataset(data, prm, rng=np.random.default_rng(0))
        np.testing.assert_array_equal(result.trajectory_pred[:, -1], result.true_grasp)
    np.testing.assert_array_equal(result.regression_pred[:, -1], result.true_grasp)
    assert result.accuracy_at(1.0, "trajectory", "absolute") == (100.0, 0.0)
    confusion = result.confusion("trajectory")
    assert confusion.shape == (33, 33) and confusion.sum() == len(data)


def test_streaming_trajectory_predictor_matches_the_batch_form(small_dataset):
    trials = small_dataset.select(subject=1)
    models = train_models(trials[1:])
    test = trials[0]
    rng = np.random.default_rng(5)
    noisy = test.angles_deg + rng.uniform(-5, 5, test.angles_deg.shape)
    time_s = 1.5 * test.time_s
    phi = models.pca.project(models.coupling.reduce(noisy))
    lengths = np.arange(1, len(time_s) + 1)
    for scaling in ("scalar", "algorithm1"):
        prm = TrajectoryParams(time_scaling=scaling)
        batch_pred, batch_scores = predict_prefixes(models.table, phi, time_s, lengths, prm)
        predictor = models.trajectory_predictor(prm)
        for j in range(len(time_s)):
            out = predictor.update(time_s[j], noisy[j])  # 16 joints in, reduced inside
            assert out.grasp == batch_pred[j]
            np.testing.assert_allclose(out.log_likelihood, batch_scores[j], rtol=1e-9, atol=1e-9)
    with pytest.raises(ConfigError, match="16 joints or 12 DOF"):
        predictor.update(10.0, np.zeros(5))
    with pytest.raises(ConfigError, match="valid: scalar, algorithm1"):
        TrajectoryParams(time_scaling="dtw")


def test_algorithm1_window_ignores_a_held_start_posture():
    """Algorithm 1 closes its window at the grasp's start, so a long hold at rest before the
    motion neither enters L' nor changes the prediction."""
    params = SyntheticDatasetParams.noiseless(n_subjects=1, grasps=SMALL_GRASPS, n_objects=1, n_trials=3,
                                              trial_offset_sd_deg=1.0)  # fmt: skip
    data = generate_dataset(params, rng=np.random.default_rng(2))
    for k in SMALL_GRASPS:
        trials = [t for t in data.trials if not (t.grasp == k and t.trial == 1)]
        test = next(t for t in data.trials if t.grasp == k and t.trial == 1)
        models = train_models(trials)
        hold = np.repeat(test.angles_deg[:1], 20, axis=0)
        angles = np.concatenate([hold, test.angles_deg[1:]])
        time_s = np.arange(len(angles)) * 0.05
        predictor = models.trajectory_predictor(TrajectoryParams(time_scaling="algorithm1"))
        for j in range(len(angles)):
            out = predictor.update(time_s[j], angles[j])
        assert out.grasp == k
        assert out.n_used.max() < len(angles)


def test_evaluation_is_deterministic_per_seed():
    small = SyntheticDatasetParams(n_subjects=1, grasps=(2, 9, 17), n_objects=2, n_trials=2)
    prm = EvaluationParams(fractions=(0.25, 0.5, 1.0))
    a, b = run_evaluation(3, small, prm), run_evaluation(3, small, prm)
    np.testing.assert_array_equal(a.trajectory_pred, b.trajectory_pred)
    np.testing.assert_array_equal(a.regression_pred, b.regression_pred)
    assert a.table_i() == b.table_i()
    assert "Table I" in a.summary()
    with pytest.raises(ConfigError, match="report_fraction"):
        EvaluationParams(fractions=(0.5, 1.0))


def test_per_subject_evaluations_concatenate_to_the_full_one():
    # What `hapticsim bench glove` relies on to run subjects in parallel.
    small = SyntheticDatasetParams(n_subjects=2, grasps=(2, 9, 17), n_objects=2, n_trials=2)
    prm = EvaluationParams(fractions=(0.25, 0.5, 1.0))
    full = run_evaluation(5, small, prm)
    parts = [run_evaluation(5, small, prm, subjects=[s]) for s in (1, 2)]
    assert [p.subjects for p in parts] == [(1,), (2,)]
    for name in ("trajectory_pred", "regression_pred", "regression_first_fraction", "trajectory_heuristic_hit"):
        np.testing.assert_array_equal(np.concatenate([getattr(p, name) for p in parts]), getattr(full, name))
    np.testing.assert_array_equal(parts[0].confusion("trajectory") + parts[1].confusion("trajectory"),
                                  full.confusion("trajectory"))  # fmt: skip
    per_subject = [p.accuracy_at(0.25, "trajectory", "absolute")[0] for p in parts]
    assert full.accuracy_at(0.25, "trajectory", "absolute") == pytest.approx(
        (np.mean(per_subject), np.std(per_subject, ddof=1)))
    with pytest.raises(ConfigError, match="valid: 1, 2"):
        run_evaluation(5, small, prm, subjects=[3])


# ----- loader -------------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_loader_round_trip(tmp_path, small_dataset, suffix):
    trials = small_dataset.select(subject=2)[:5]
    path = save_trajectories(trials, tmp_path / f"trials{suffix}")
    loaded = load_trajectories(path)
    assert not loaded.synthetic and len(loaded) == 5
    by_key = {t.key: t for t in loaded.trials}
    for t in trials:
        np.testing.assert_array_equal(by_key[t.key].time_s, t.time_s)
        np.testing.assert_array_equal(by_key[t.key].angles_deg, t.angles_deg)


def test_loader_errors_name_the_file_and_column(tmp_path, small_dataset):
    path = save_trajectories(small_dataset.trials[:2], tmp_path / "ok.csv")
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    drop = header.index("index_pip_deg")
    bad = tmp_path / "missing.csv"
    bad.write_text("\n".join(",".join(f for i, f in enumerate(line.split(",")) if i != drop) for line in lines))
    with pytest.raises(ConfigError, match=r"missing\.csv: missing column\(s\) 'index_pip_deg'; expected columns"):
        load_trajectories(bad)
    word = tmp_path / "word.csv"
    row = lines[1].split(",")
    row[header.index("time_s")] = "soon"
    word.write_text("\n".join([lines[0], ",".join(row)] + lines[2:]))
    with pytest.raises(ConfigError, match=r"word\.csv: column 'time_s', data row 1: 'soon' is not a number"):
        load_trajectories(word)
    wrong = tmp_path / "grasp.npz"
    cols = {c: np.zeros(3) for c in FILE_COLUMNS}
    cols["grasp"] = np.array([1, 1, 40])
    cols["time_s"] = np.arange(3.0)
    np.savez(wrong, **cols)
    with pytest.raises(ConfigError, match=r"column 'grasp', data row 3: 40 is not a Feix grasp; valid: 1..33"):
        load_trajectories(wrong)
    text = tmp_path / "trials.txt"
    text.write_text(path.read_text())
    with pytest.raises(ConfigError, match=r"trials\.txt: unknown file type '\.txt'; valid: \.csv, \.npz"):
        load_trajectories(text)
    assert len(ANGLE_COLUMNS) == 16


def test_trial_validation_names_the_trial():
    with pytest.raises(ConfigError, match=r"\(1, 2, 1, 1\): time_s must be strictly increasing"):
        Trial(1, 2, 1, 1, np.array([0.0, 0.0, 1.0]), np.zeros((3, 16)))
