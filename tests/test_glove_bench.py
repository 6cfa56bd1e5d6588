"""The glove experiment (recordings from the MuJoCo glove model, Sec. III-B), the shared accuracy /
confusion machinery, and `hapticsim bench glove` end to end."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest

from conftest import rerun_cli
from hapticsim.errors import ConfigError
from hapticsim.prediction.evaluate import TrajectoryEvaluation, confusion_counts, evaluate_trajectory
from hapticsim.systems.glove.experiment import (
    GLOVE_EXPANDED_NAMES,
    GLOVE_FEIX,
    PAPER_FIG_11_MEAN,
    PAPER_FIG_11_SD,
    PAPER_GLOVE_ACCURACY,
    GloveDatasetParams,
    GloveEvaluationParams,
    evaluate_glove,
    expand_eq21,
    generate_glove_dataset,
    glove_pca_spectrum,
    train_glove_predictor,
)

TINY = GloveDatasetParams(n_subjects=2, grasps=("ring", "tripod"), n_objects=1, n_trials=3)


@pytest.fixture(scope="module")
def tiny_glove():
    return generate_glove_dataset(TINY, rng=np.random.default_rng(3))


# ----- the glove data set -------------------------------------------------------------------
def test_glove_dataset_is_deterministic_per_seed_and_per_subject(tiny_glove):
    assert len(tiny_glove) == 2 * 2 * 1 * 3 and tiny_glove.synthetic and "SYNTHETIC" in tiny_glove.description
    assert tiny_glove.subjects == (1, 2) and tiny_glove.grasps == ("ring", "tripod")
    subject_2 = generate_glove_dataset(TINY, rng=np.random.default_rng(3), subjects=[2])
    assert [t.key for t in subject_2.trials] == [t.key for t in tiny_glove.select(subject=2)]
    for a, b in zip(subject_2.trials, tiny_glove.select(subject=2), strict=True):  # recorded alone = in the full set
        np.testing.assert_array_equal(a.mcp_deg, b.mcp_deg)
        np.testing.assert_array_equal(a.time_s, b.time_s)
    other = generate_glove_dataset(TINY, rng=np.random.default_rng(4), subjects=[2])
    assert not np.array_equal(other.trials[0].mcp_deg[-1], subject_2.trials[0].mcp_deg[-1])
    # Trial durations and targets vary from trial to trial (the wearer model's timing, offsets).
    assert len({t.duration_s for t in tiny_glove.trials}) == len(tiny_glove)
    assert len({len(t.time_s) for t in tiny_glove.trials}) > 1


def test_glove_recordings_are_20_hz_potentiometer_samples_with_uniform_noise(tiny_glove):
    from scipy.stats import kstest

    noise = []
    for t in tiny_glove.trials:
        assert t.time_s[0] == 0.0 and t.mcp_deg.shape == (len(t.time_s), 5)
        np.testing.assert_allclose(np.diff(t.time_s), 0.05, atol=1e-9)  # 20 Hz
        # The reach: from the open glove (0 deg) to the wearer's target.
        assert np.all(np.abs(t.true_mcp_deg[0]) < 3.0)
        np.testing.assert_array_less(np.abs(t.true_mcp_deg[-1] - t.target_deg), 2.0)
        noise.append(t.mcp_deg - t.true_mcp_deg)
    noise = np.concatenate(noise).ravel()
    assert np.abs(noise).max() <= 6.3 + 1e-9
    assert noise.std() == pytest.approx(6.3 / math.sqrt(3.0), rel=0.08)
    assert kstest(noise, "uniform", args=(-6.3, 12.6)).pvalue > 1e-3


def test_recording_glove_has_its_seas_disconnected():
    from hapticsim.human.wearer import SimulatedWearer
    from hapticsim.systems.glove.frames import GloveCommand
    from hapticsim.systems.glove.plant import GloveMujocoPlant

    for connected in (False, True):
        wearer = SimulatedWearer(0.0)
        plant = GloveMujocoPlant(sea_connected=connected, hand=wearer)
        plant.reset(seed=0)
        wearer.start("tripod", plant.truth.mcp_rad(), duration_s=1.0)
        plant.apply(GloveCommand(np.zeros(5)))  # motors hold 0
        for _ in range(30):
            frame = plant.step()
        if connected:  # the spring pulls the finger back toward the motor
            assert np.abs(frame.sea_torque_nm).max() > 0.1
        else:  # no spring force: the finger reaches the target, the spring stays relaxed
            assert np.abs(frame.sea_torque_nm).max() < 0.01
            np.testing.assert_array_less(np.abs(plant.truth.mcp_rad() - wearer.target_rad), math.radians(2.0))


def test_bad_glove_dataset_params_name_the_valid_choices():
    with pytest.raises(ConfigError, match="valid: medium_cylinder, ring, tripod, quadpod, ventral"):
        GloveDatasetParams(grasps=("fist",))
    with pytest.raises(ConfigError, match=r"\[0, 1\)"):
        GloveDatasetParams(impairment=1.0)
    with pytest.raises(ConfigError, match="n_trials"):
        GloveDatasetParams(n_trials=0)
    with pytest.raises(ConfigError, match="valid 1..2"):
        generate_glove_dataset(TINY, rng=np.random.default_rng(0), subjects=[3])


# ----- Eq. 21 expansion and PCA with 5 components ------------------------------------------------
def test_eq21_expansion_and_five_nonzero_pcs(tiny_glove):
    mcp = np.array([[11.67, 10.2, 11.5, 0.0, 20.4]])
    x = expand_eq21(mcp)[0]
    assert x.shape == (14,) and len(GLOVE_EXPANDED_NAMES) == 14
    named = dict(zip(GLOVE_EXPANDED_NAMES, x, strict=True))
    assert named["thumb_ip"] == pytest.approx(10.0, abs=0.01)  # thumb MCP / 1.167
    assert named["index_pip"] == pytest.approx(10.0) and named["middle_dip"] == pytest.approx(10.0)
    assert named["ring_mcp"] == 0.0 and named["little_pip"] == pytest.approx(20.0)
    spectrum = glove_pca_spectrum(tiny_glove)
    assert spectrum.n_components == 14
    assert spectrum.explained_variance_ratio[:5].sum() == pytest.approx(1.0, abs=1e-9)
    assert np.all(spectrum.explained_variance_ratio[5:] < 1e-12)  # "beyond the fifth ... essentially zero"


def test_glove_evaluation_separates_ring_from_tripod_at_full_motion(tiny_glove):
    result = evaluate_glove(tiny_glove)
    assert result.classes == (GLOVE_FEIX[1], GLOVE_FEIX[2]) and result.class_names == ("ring", "tripod")
    assert result.pred.shape == (len(tiny_glove), len(GloveEvaluationParams().fractions))
    assert result.accuracy_at(1.0) == (100.0, 0.0)
    half = evaluate_glove(tiny_glove, GloveEvaluationParams(split="half"))
    assert half.true.size == 2 * 2 * 2  # trial 1 of 3 trains, trials 2 and 3 test
    predictor = train_glove_predictor(tiny_glove)
    test = tiny_glove.select(subject=1, grasp="tripod")[0]
    for time_s, mcp in zip(test.time_s, test.mcp_deg, strict=True):
        out, probs = predictor.update(time_s, mcp)
    assert predictor.grasps[out.grasp] == "tripod" and probs.sum() == pytest.approx(1.0) and probs.max() > 0.5


def test_paper_glove_figures_are_transcribed_consistently():
    # Fig. 11 rows are fractions of a true grasp's trials; its diagonal's mean is Sec. III-B's 68.45 %.
    np.testing.assert_allclose(PAPER_FIG_11_MEAN.sum(axis=1), 1.0, atol=0.015)
    assert 100 * np.trace(PAPER_FIG_11_MEAN) / 5 == pytest.approx(PAPER_GLOVE_ACCURACY[0.25][0], abs=0.5)
    assert PAPER_FIG_11_SD.shape == (5, 5) and np.all(PAPER_FIG_11_SD >= 0)


# ----- accuracy and confusion on constructed cases -----------------------------------------------
def test_confusion_counts_rows_true_columns_predicted_in_class_order():
    true = np.array([1, 1, 2, 2, 3])
    pred = np.array([1, 2, 2, -1, 1])  # -1: no prediction, left out
    np.testing.assert_array_equal(confusion_counts(true, pred, (1, 2, 3)), [[1, 1, 0], [0, 1, 0], [1, 0, 0]])
    np.testing.assert_array_equal(confusion_counts(true, pred, (3, 1, 2)), [[0, 1, 0], [0, 1, 1], [0, 0, 1]])
    with pytest.raises(ConfigError, match="not among the classes"):
        confusion_counts(true, pred, (1, 2))


def test_trajectory_evaluation_accuracy_and_fig11_rates_by_hand():
    # Two subjects, classes 7 and 9, two fractions.
    subject = np.array([1, 1, 1, 1, 2, 2, 2, 2])
    true = np.array([7, 7, 9, 9, 7, 7, 9, 9])
    pred = np.array([[7, 7], [9, 7], [9, 9], [9, 9],
                     [9, 7], [9, 7], [7, 9], [9, 9]])  # fmt: skip
    r = TrajectoryEvaluation(np.array([0.25, 1.0]), (7, 9), ("a", "b"), (1, 2), subject, true, pred)
    np.testing.assert_allclose(r.accuracy_by_fraction(), [[75.0, 100.0], [25.0, 100.0]])
    assert r.accuracy_at(0.25) == pytest.approx((50.0, np.std([75.0, 25.0], ddof=1)))
    np.testing.assert_array_equal(r.confusion(0.25), [[1, 3], [1, 3]])
    mean, sd = r.confusion_rates(0.25)
    # subject 1: [[.5, .5], [0, 1]]; subject 2: [[0, 1], [.5, .5]]
    np.testing.assert_allclose(mean, [[0.25, 0.75], [0.25, 0.75]])
    np.testing.assert_allclose(sd, np.full((2, 2), np.std([0.5, 0.0], ddof=1)))
    with pytest.raises(ConfigError, match="was not evaluated"):
        r.accuracy_at(0.5)


def test_evaluate_trajectory_on_distinct_noiseless_paths():
    # Three grasps in 5 DOF, straight minimum-jerk-free ramps to different targets: leave-one-out
    # predicts every one at full motion, the half split too.
    targets = {1: [10, 60, 60, 60, 60], 2: [40, 10, 70, 20, 30], 3: [20, 30, 10, 80, 80]}
    subject, labels, times, angles, numbers = [], [], [], [], []
    for s in (1, 2):
        for k, target in targets.items():
            for rep in range(1, 5):
                n = 18 + 2 * rep
                t = np.arange(n) * 0.05
                path = np.linspace(0.0, 1.0, n)[:, None] * (np.array(target) + rep + s)
                subject.append(s), labels.append(k), times.append(t), angles.append(path), numbers.append(rep)
    for split in ("leave_one_out", "half"):
        r = evaluate_trajectory(subject, labels, times, angles, classes=(1, 2, 3), trial_number=numbers,
                                split=split, fractions=(0.5, 1.0), n_components=3)  # fmt: skip
        assert r.accuracy_at(1.0) == (100.0, 0.0)
        np.testing.assert_array_equal(r.confusion(1.0), np.diag([r.true.size // 3] * 3))
    with pytest.raises(ConfigError, match="valid: leave_one_out, half"):
        evaluate_trajectory(subject, labels, times, angles, classes=(1, 2, 3), split="thirds")


# ----- hapticsim bench glove ------------------------------------------------------------------
TINY_BENCH = ["bench", "glove", "--hust-subjects", "1", "--hust-objects", "1", "--hust-trials", "2",
              "--glove-subjects", "1", "--glove-objects", "1", "--glove-trials", "2", "--grasps", "ring",
              "--impairments", "0.6", "--seeds", "1", "--episode", "1.5", "--assist-train-trials", "1",
              "--jobs", "2", "--no-progress"]  # fmt: skip


def run_cli(args, capsys):
    from hapticsim.cli import main

    try:
        code = main(args)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_bench_glove_end_to_end_tables_figures_results_and_rerun(tmp_path, capsys):
    out, rrd, figures = tmp_path / "r.jsonl", tmp_path / "r.rrd", tmp_path / "figs"
    args = TINY_BENCH + ["--out", str(out), "--rerun", str(rrd), "--figures", str(figures)]
    code, stdout, stderr = run_cli(args, capsys)
    assert code == 0, stderr
    for text in ("Table I", "78.76 ± 10.79", "71.38 ± 6.33",  # Table I, the paper beside ours
                 "vs motion completed", "| 100 ",  # Fig. 6 layout
                 "68.45 ± 6.21", "87.86", "90.00",  # glove accuracies
                 "Fig. 11", "0.98 ± 0.03",  # the paper's cylinder row
                 "unassisted", "assisted", "peak interaction force",
                 "33 grasps", "ms per update", "SYNTHETIC"):  # fmt: skip
        assert text in stdout, text
    names = ("hust_confusion.png", "glove_confusion.png", "accuracy_vs_motion.png")
    for name in names:
        assert f"figure: {figures / name}" in stdout
        assert (figures / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    records = [json.loads(line) for line in out.read_text().splitlines()]
    kinds = sorted(r["controller"] for r in records)
    assert kinds == ["assisted", "predict_glove", "predict_hust", "unassisted"]
    assert all(r["status"] == "ok" for r in records)
    by_kind = {r["controller"]: r["metrics"] for r in records}
    assert 0.0 <= by_kind["predict_glove"]["acc@1.00"] <= 100.0
    assert by_kind["assisted"]["final_error_deg"] < by_kind["unassisted"]["final_error_deg"]
    assert by_kind["unassisted"]["mean_w"] == 0.0 and by_kind["assisted"]["mean_w"] > 0.2
    # --resume runs nothing again and prints the same tables.
    code, again, _ = run_cli(TINY_BENCH + ["--out", str(out), "--resume", "--no-figures"], capsys)
    assert code == 0 and len(out.read_text().splitlines()) == 4 and "68.45 ± 6.21" in again
    assert "figure:" not in again
    rerun = rerun_cli()
    assert rerun is not None, "rerun-sdk installs the rerun CLI"
    printed = subprocess.run([rerun, "rrd", "print", "-v", str(rrd)], capture_output=True, text=True)
    assert printed.returncode == 0, printed.stderr
    for entity in ("mcp_deg/index", "target_deg/thumb", "sea_deflection_deg/ring", "seed_0/w"):
        assert entity in printed.stdout, entity


@pytest.mark.parametrize("args, match", [
    (["--grasps", "fist"], "unknown grasp 'fist'; valid: medium_cylinder, ring, tripod, quadpod, ventral"),
    (["--impairments", "1.5"], r"impairment 1.5 is out of range; valid: \[0, 1\)"),
    (["--impairments", "0.3,abc"], "bad value"),
    (["--parts", "hust,dance"], "valid: hust, glove, assist"),
    (["--glove-split", "thirds"], "valid: leave_one_out, half"),
    (["--glove-trials", "0"], "positive integer"),
    (["--hust-objects", "1", "--hust-trials", "1"], "must be >= 2"),
    (["--episode", "-1"], "--episode"),
])
def test_bench_glove_bad_options_are_one_line(args, match, capsys):
    code, stdout, stderr = run_cli(["bench", "glove", *args], capsys)
    assert code == 2
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hapticsim") and "error" in lines[0]
    assert __import__("re").search(match, lines[0]), lines[0]


def test_default_bench_glove_grid():
    from hapticsim.registry import load_system
    from hapticsim.cli import build_parser

    args = build_parser().parse_args(["bench", "glove"])
    trials, _ = load_system("glove").build(args)
    kinds = [t.controller for t in trials]
    assert kinds.count("predict_glove") == 4 and kinds.count("predict_hust") == 10
    assert kinds.count("assisted") == kinds.count("unassisted") == 5 * 3 * 3  # grasps x impairments x seeds
    assert kinds[0] == "predict_glove"  # the longest trials go first
    glove_case = next(t.case_dict for t in trials if t.controller == "predict_glove")
    assert glove_case["objects"] == 3 and glove_case["trials"] == 10  # the paper's protocol
