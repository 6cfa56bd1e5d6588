"""Paired controller comparisons (hapticsim.bench.statistics) against scipy and brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import stats

from hapticsim.bench.statistics import (
    BOOTSTRAP_RESAMPLES,
    MIN_WILCOXON_PAIRS,
    bootstrap_mean_ci,
    compare,
    compare_controllers,
    pairs_needed,
    seeds_for_effect,
    wilcoxon_p,
)
from hapticsim.systems.ar10.bench import summarize_ar10_statistics


def test_bootstrap_ci_is_scipy_percentile_bootstrap_with_the_same_draws():
    x = np.random.default_rng(5).normal(0.01, 0.02, 27)
    ours = bootstrap_mean_ci(x, seed=3)
    theirs = stats.bootstrap((x,), np.mean, n_resamples=BOOTSTRAP_RESAMPLES, method="percentile",
                             rng=np.random.default_rng(3), vectorized=True).confidence_interval
    np.testing.assert_allclose(ours, (theirs.low, theirs.high), rtol=1e-12, atol=0)


def test_bootstrap_ci_agrees_with_scipy_bca_on_other_draws_within_resampling_error():
    x = np.random.default_rng(8).gamma(2.0, 0.01, 40)
    low, high = bootstrap_mean_ci(x, seed=11)
    ref = stats.bootstrap((x,), np.mean, n_resamples=20_000, method="BCa",
                          rng=np.random.default_rng(99)).confidence_interval
    width = ref.high - ref.low
    assert abs(low - ref.low) < 0.1 * width and abs(high - ref.high) < 0.1 * width
    # and it brackets the mean, with about the normal-theory width
    se = x.std(ddof=1) / np.sqrt(x.size)
    assert low < x.mean() < high
    assert 0.8 < (high - low) / (2 * 1.96 * se) < 1.2


def test_bootstrap_ci_is_seeded_and_handles_tiny_inputs():
    x = np.random.default_rng(0).normal(0.0, 1.0, 15)
    assert bootstrap_mean_ci(x, seed=1) == bootstrap_mean_ci(x, seed=1)
    assert bootstrap_mean_ci(x, seed=1) != bootstrap_mean_ci(x, seed=2)
    assert bootstrap_mean_ci([0.25]) == (0.25, 0.25)
    assert all(np.isnan(bootstrap_mean_ci([])))
    with pytest.raises(ValueError):
        bootstrap_mean_ci(np.zeros((2, 2)))


def _exact_signed_rank_p(d: np.ndarray) -> float:
    """Two-sided exact p of the signed-rank statistic by enumerating all 2^n sign flips."""
    ranks = stats.rankdata(np.abs(d))
    observed = ranks[d > 0].sum()
    total = ranks.sum()
    w = np.array([ranks[list(s)].sum() for k in range(len(d) + 1) for s in itertools.combinations(range(len(d)), k)])
    extreme = min(observed, total - observed)
    return min(1.0, float(np.mean((w <= extreme) | (w >= total - extreme))))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wilcoxon_p_equals_brute_force_enumeration(seed):
    d = np.random.default_rng(seed).normal(0.3, 1.0, 11)
    assert wilcoxon_p(d) == pytest.approx(_exact_signed_rank_p(d), rel=1e-12)
    assert wilcoxon_p(d) == pytest.approx(stats.wilcoxon(d).pvalue, rel=1e-12)


def test_wilcoxon_p_identical_controllers_and_no_pairs():
    assert wilcoxon_p(np.zeros(10)) == 1.0
    assert np.isnan(wilcoxon_p([]))
    # the smallest exact p with n pairs is 2 / 2^n: 5 pairs can never reach 0.05, 6 can
    assert wilcoxon_p(np.arange(1, 6)) > 0.05 and wilcoxon_p(np.arange(1, 7)) < 0.05
    assert MIN_WILCOXON_PAIRS == 6


def test_pairs_needed_gives_about_80_percent_power_by_simulation():
    sd, delta = 0.01, 0.005
    n = pairs_needed(sd, delta)
    assert 30 <= n <= 36  # (pi/3) (2.80 * 2)^2 = 32.9
    rng = np.random.default_rng(0)
    hits = [stats.wilcoxon(rng.normal(delta, sd, n)).pvalue < 0.05 for _ in range(1000)]
    assert 0.74 < np.mean(hits) < 0.88
    assert pairs_needed(sd, 10 * delta) == MIN_WILCOXON_PAIRS
    with pytest.raises(ValueError):
        pairs_needed(sd, 0.0)


def _records(rmse_by_controller, users=("typical", "elderly"), seeds=range(8), drop=()):
    """Synthetic AR10 result records: rmse = base + per-cell offset + noise, paired by cell."""
    rng = np.random.default_rng(42)
    out = []
    for user in users:
        for obj in ("cube", "sphere"):
            for seed in seeds:
                cell = rng.normal(0, 0.005)
                for controller, base in rmse_by_controller.items():
                    case = {"object": obj, "user": user, "finger_reference": "thumb", "targets": [0.8, 1.0, 1.2],
                            "duration": 30.0}
                    dropped = (controller, user, obj, seed) in drop
                    out.append({"status": "ok", "controller": controller, "case": case, "seed": seed,
                                "metrics": {"rmse_n": base + cell + rng.normal(0, 0.001), "dropped": float(dropped)}})
    return out


def test_compare_controllers_pairs_by_case_and_seed_and_leaves_out_drops():
    records = _records({"a": 0.05, "b": 0.04}, drop={("a", "typical", "cube", 3)})
    records.append({"status": "error", "controller": "b", "case": records[0]["case"], "seed": 99, "metrics": {}})
    (c,) = compare_controllers(records, "rmse_n", keep=lambda r: not r["metrics"]["dropped"])
    assert (c.a, c.b, c.n) == ("a", "b", 2 * 2 * 8 - 1)
    assert c.mean_diff == pytest.approx(0.01, abs=0.001) and c.ci_low < 0.01 < c.ci_high
    assert c.significant and c.relative_diff == pytest.approx(0.25, abs=0.03)
    # the pairing removes the shared cell effect: the SD of differences is the trial noise only
    assert c.sd_diff < 0.002
    # same values, same result (seeded bootstrap)
    assert compare_controllers(records, "rmse_n", keep=lambda r: not r["metrics"]["dropped"]) == [c]


def test_compare_matches_direct_statistics():
    a, b = np.array([0.05, 0.06, 0.055, 0.07, 0.052, 0.061, 0.058]), np.array([0.04, 0.05, 0.05, 0.06, 0.05, 0.05, 0.05])
    c = compare("a", "b", a, b)
    d = a - b
    assert c.mean_diff == pytest.approx(d.mean()) and c.sd_diff == pytest.approx(d.std(ddof=1))
    assert c.p_value == pytest.approx(stats.wilcoxon(d).pvalue)
    assert (c.ci_low, c.ci_high) == bootstrap_mean_ci(d)
    with pytest.raises(ValueError):
        compare("a", "b", a, b[:-1])


def test_seeds_for_effect_covers_the_most_demanding_pair():
    cs = [compare("a", "b", [1.0, 1.1, 0.9, 1.05], [1.0, 1.0, 1.0, 1.0]),
          compare("a", "c", [1.0, 1.3, 0.7, 1.2], [1.0, 1.0, 1.0, 1.0])]
    worst = max(c.pairs_for_effect for c in cs)
    assert seeds_for_effect(cs, 4) == -(-worst // 4)
    assert seeds_for_effect([], 4) == 0


def test_ar10_summary_prints_paired_tables_overall_and_per_user():
    text = summarize_ar10_statistics(_records({"fuzzy": 0.05, "nn": 0.05, "pid": 0.03}))
    assert "Paired comparisons of RMSE" in text and "Per user" in text and "Power (" in text
    lines = {line.split("|")[1].strip(): line for line in text.splitlines() if line.startswith("| fuzzy - ")}
    assert "| yes " in lines["fuzzy - pid"]  # a 67 % difference over 32 pairs
    assert "| no " in lines["fuzzy - nn"]  # no true difference (seeded noise: p = 0.11)
    assert sum(line.startswith("| elderly ") for line in text.splitlines()) == 3
    assert summarize_ar10_statistics(_records({"fuzzy": 0.05})) == ""


def test_finger_summary_pairs_adaptive_with_fixed_and_fuzzy_with_the_bulb_tuned_pid():
    from hapticsim.systems.finger.bench import (ADAPTIVE, ADAPTIVE_TARGET_N, FIG5_TEST_OBJECT, FIG5_TRAIN_OBJECT,
                                                FIXED, summarize_finger_statistics)
    from hapticsim.systems.finger.specs import ForceLawSpec, parse_force_law

    rng = np.random.default_rng(3)
    records = []
    for k, obj in enumerate(("bulb", "cup", "sponge", "spring", "bottle", "smooth_plate", "convex_pattern", "cube")):
        base = 0.05 + 0.005 * k
        for controller, factor in ((FIXED, 1.0), (ADAPTIVE, 0.8)):  # adaptive: 20 % lower SD everywhere
            sd = base * factor + rng.normal(0, 0.001)
            records.append({"status": "ok", "controller": controller, "seed": 0,
                            "case": {"part": "session", "object": obj, "target": ADAPTIVE_TARGET_N},
                            "metrics": {"sd_force_n": sd, "mse_n2": sd ** 2}})
    fuzzy, good, bad = (str(ForceLawSpec("fuzzy")), str(parse_force_law("pid:2/2/0.01")),
                        str(parse_force_law("pid:1/1/0")))
    for seed in range(3):
        for controller, train_mse, test_sd in ((fuzzy, 0.006, 0.09), (good, 0.005, 0.11), (bad, 0.02, 0.2)):
            for obj, sd in ((FIG5_TRAIN_OBJECT, np.sqrt(train_mse)), (FIG5_TEST_OBJECT, test_sd)):
                records.append({"status": "ok", "controller": controller, "seed": seed,
                                "case": {"part": "fig5", "object": obj},
                                "metrics": {"sd_force_n": sd + 0.003 * seed, "mse_n2": (sd + 0.003 * seed) ** 2,
                                            "valid": 1.0}})
    text = summarize_finger_statistics(records)
    rows = [line for line in text.splitlines() if line.startswith("| sd_force_n")]
    assert "adaptive - fixed" in rows[0] and "| 8 " in rows[0] and "| yes " in rows[0]
    assert f"fuzzy - {good}" in rows[1] and "| 3 " in rows[1]
    assert "| no " in rows[1]  # 3 pairs: the exact Wilcoxon test cannot reach 0.05 (smallest p 0.25)
    assert bad not in text and text.count("Power (") == 2


def test_power_summary_names_the_pairs_this_run_resolves_and_what_the_rest_need():
    from hapticsim.bench.statistics import power_summary

    quiet = compare("a", "b", [1.0, 1.01, 0.99, 1.0, 1.02, 0.98], [0.8] * 6)  # sd 0.014 on a 0.9 mean
    noisy = compare("a", "c", [1.0, 1.5, 0.5, 1.2, 0.8, 1.0], [0.8] * 6)
    text = power_summary([quiet, noisy], n_cells=3, seeds_run=2)
    assert "resolve 1 of 2 pairs (a - b)" in text
    assert f"a - c {-(-noisy.pairs_for_effect // 3)}" in text
    assert power_summary([], 3, 2) == ""


def test_records_read_back_from_a_file_pair_with_fresh_ones():
    """A resumed run mixes records from the results file (lists) with fresh ones (tuples)."""
    records = _records({"a": 0.05, "b": 0.04}, users=("typical",), seeds=range(3))
    for r in records:
        if r["controller"] == "b":
            r["case"] = {**r["case"], "targets": tuple(r["case"]["targets"])}
    (c,) = compare_controllers(records, "rmse_n")
    assert c.n == 2 * 3
