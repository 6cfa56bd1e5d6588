"""The Mamdani FIS of Sec. 3.4 of the exploration paper against scikit-fuzzy, and Algorithm 3."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from hapticsim.controllers.mamdani import (
    CLOSE_LABELS,
    INPUT_LABELS,
    OUTPUT_LABELS,
    TABLE3_RULES,
    MamdaniFis,
    MamdaniParams,
    adapt_params,
    adaptive_shift,
    mamdani_k,
)

fuzz = pytest.importorskip("skfuzzy")
ctrl = pytest.importorskip("skfuzzy.control")

# skfuzzy 0.5 calls np.maximum(a, b, out) positionally, which numpy 2.4 deprecates.
pytestmark = pytest.mark.filterwarnings("ignore:Passing more than 2 positional:DeprecationWarning")

UNEQUAL = (0.10, 0.15, 0.12, 0.08, 0.20, 0.11, 0.13)


# ----- reference: scikit-fuzzy's Mamdani ------------------------------------------------
def _skfuzzy_sim(params: MamdaniParams, step_e: float, step_r: float, step_k: float):
    """skfuzzy.control with the same Gaussians, Table 3 rules, min AND, max aggregation
    and centroid; universes sampled every step_* (skfuzzy evaluates on these samples)."""

    def universe(lo, hi, step):
        return np.linspace(lo, hi, round((hi - lo) / step) + 1)

    e = ctrl.Antecedent(universe(*params.error_range_n, step_e), "e")
    r = ctrl.Antecedent(universe(*params.rate_range_n_per_s, step_r), "r")
    k = ctrl.Consequent(universe(*params.output_range, step_k), "k", defuzzify_method="centroid")
    for label, c, s in zip(INPUT_LABELS, params.error_centres_n, params.error_sigmas_n):
        e[label] = fuzz.gaussmf(e.universe, c, s)
    for label, c, s in zip(INPUT_LABELS, params.rate_centres_n_per_s, params.rate_sigmas_n_per_s):
        r[label] = fuzz.gaussmf(r.universe, c, s)
    for label, c, s in zip(OUTPUT_LABELS, params.output_centres, params.output_sigmas):
        k[label] = fuzz.gaussmf(k.universe, c, s)
    rules = [
        ctrl.Rule(e[INPUT_LABELS[i]] & r[INPUT_LABELS[j]], k[params.rules[i][j]])
        for i in range(3)
        for j in range(3)
    ]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)


def _skfuzzy_k(sim, error: float, rate: float) -> float:
    sim.input["e"] = error
    sim.input["r"] = rate
    sim.compute()
    return float(sim.output["k"])


def _dense_centroid(fis: MamdaniFis, error: float, rate: float, n: int = 400_001) -> float:
    """Eq. 8 by the trapezoid rule on 400k points (error ~1e-10): an independent check."""
    p = fis.params
    w = fis.label_activations(error, rate)
    z = np.linspace(*p.output_range, n)
    g = np.exp(-0.5 * ((z[:, None] - np.array(p.output_centres)) / np.array(p.output_sigmas)) ** 2)
    mu = np.minimum(g, w).max(axis=1)
    return float(np.trapezoid(mu * z, z) / np.trapezoid(mu, z))


# skfuzzy linearly interpolates each sampled Gaussian: a membership value is off by at most
# h^2 / (8 sigma^2) (h the sample step), i.e. 1.25e-5 for the error's 0.1 N label at
# h = 0.001 N and 8.7e-6 for the 0.12-wide output labels at h = 0.001; its centroid is the
# exact one of that piecewise-linear set. Through Eq. 8 (area >= ~0.15 here) this moves K
# by a few 1e-5 at most, so 1e-4 is the tolerance; the test below shows the difference
# shrinks as h^2, i.e. it is skfuzzy's sampling, not a different method.
SKFUZZY_STEP = 0.001
SKFUZZY_TOL = 1e-4


def test_agrees_with_skfuzzy_on_200_random_inputs():
    params = MamdaniParams()
    fis = MamdaniFis(params)
    sim = _skfuzzy_sim(params, SKFUZZY_STEP, 10 * SKFUZZY_STEP, SKFUZZY_STEP)
    rng = np.random.default_rng(20261213)
    errors = rng.uniform(-0.55, 0.55, 200)  # a few beyond the universes: both saturate
    rates = rng.uniform(-11.0, 11.0, 200)
    ours = fis(errors, rates)
    ref = np.array([_skfuzzy_k(sim, e, r) for e, r in zip(errors, rates)])
    diff = np.abs(ours - ref)
    assert diff.max() < SKFUZZY_TOL, f"max |K - K_skfuzzy| = {diff.max():.3g}"
    assert np.ptp(ours) > 1.2  # the inputs span most of the output range


def test_skfuzzy_difference_shrinks_as_step_squared():
    params = MamdaniParams()
    fis = MamdaniFis(params)
    rng = np.random.default_rng(7)
    errors, rates = rng.uniform(-0.5, 0.5, 20), rng.uniform(-10, 10, 20)
    worst = []
    for step in (0.004, 0.008):
        sim = _skfuzzy_sim(params, step, 10 * step, step)
        worst.append(max(abs(_skfuzzy_k(sim, e, r) - fis(e, r)) for e, r in zip(errors, rates)))
    ratio = worst[1] / worst[0]
    assert 2.5 < ratio < 6.5, f"doubling the step scaled the difference by {ratio:.2f}, not ~4"


def test_unequal_widths_agree_with_skfuzzy():
    params = MamdaniParams(output_sigmas=UNEQUAL)
    fis = MamdaniFis(params)
    assert not fis.equal_widths
    sim = _skfuzzy_sim(params, SKFUZZY_STEP, 10 * SKFUZZY_STEP, SKFUZZY_STEP)
    rng = np.random.default_rng(3)
    for e, r in zip(rng.uniform(-0.5, 0.5, 25), rng.uniform(-10, 10, 25)):
        assert fis(e, r) == pytest.approx(_skfuzzy_k(sim, e, r), abs=2 * SKFUZZY_TOL)


@pytest.mark.parametrize("sigmas", [None, UNEQUAL])
def test_centroid_is_exact_against_dense_quadrature(sigmas):
    params = MamdaniParams() if sigmas is None else MamdaniParams(output_sigmas=sigmas)
    fis = MamdaniFis(params)
    rng = np.random.default_rng(11)
    for e, r in zip(rng.uniform(-0.5, 0.5, 8), rng.uniform(-10, 10, 8)):
        assert fis(float(e), float(r)) == pytest.approx(_dense_centroid(fis, e, r), abs=1e-9)


def test_all_exact_paths_agree_on_arbitrary_activations():
    """Equal-width switch points (scalar and array) vs the general breakpoint sweep,
    including labels no rule fires (w = 0), ties and an all-zero row."""
    fis = MamdaniFis()
    rng = np.random.default_rng(5)
    w = rng.uniform(0.0, 1.0, (400, 7))
    w[rng.uniform(size=w.shape) < 0.2] = 0.0
    w[::3, 2] = w[::3, 5]  # ties between labels
    w[::7, :] = 0.4  # all equal
    w[0] = 0.0
    general = fis._centroid_general(w)
    assert np.abs(fis._centroid_thresholds(w) - general).max() < 1e-12
    scalar = np.array([fis._centroid_scalar(list(row)) for row in w])
    assert np.abs(scalar - general).max() < 1e-12
    assert general[0] == 0.0  # no rule fires: K = 0
    assert np.all(np.abs(general) <= 1.0)


def test_shapes_scalars_and_broadcasting():
    fis = MamdaniFis()
    k = fis(0.1, 2.0)
    assert isinstance(k, float)
    assert fis(np.float64(0.1), 2) == pytest.approx(k, abs=1e-15)
    grid = fis(np.linspace(-0.5, 0.5, 5)[:, None], np.linspace(-10, 10, 3))
    assert grid.shape == (5, 3)
    assert grid[1, 2] == pytest.approx(fis(-0.25, 10.0), abs=1e-14)
    big = fis(np.full(50, 0.1), np.full(50, 2.0))
    assert np.allclose(big, k, atol=1e-14)
    assert mamdani_k(0.1, 2.0) == pytest.approx(k, abs=1e-15)
    with pytest.raises(ValueError, match="NaN"):
        fis(float("nan"), 0.0)
    with pytest.raises(ValueError, match="NaN"):
        fis(np.array([0.0, np.nan]), 0.0)


def test_table3_semantics():
    fis = MamdaniFis()
    assert fis(0.0, 0.0) == pytest.approx(0.0, abs=1e-12)  # zero, zero: stay
    assert fis(-0.5, -10.0) > 0.8  # too light and falling: close large
    assert fis(0.5, 10.0) < -0.8  # too hard and rising: leave large
    assert fis(-0.5, 0.0) > 0.4 and fis(0.5, 0.0) < -0.4  # close / leave medium
    assert 0.0 < fis(-0.5, 10.0) < fis(-0.5, 0.0)  # close small < close medium
    assert fis(0.5, 0.0) < fis(0.5, -10.0) < 0.0  # leave medium < leave small
    # at zero rate K falls as the error grows: push less, then leave
    ks = fis(np.linspace(-0.5, 0.5, 41), np.zeros(41))
    assert np.all(np.diff(ks) < 0.0)


def test_alpha_k_scales_output():
    base, scaled = MamdaniFis(), MamdaniFis(MamdaniParams(alpha_k=2.5))
    for e, r in [(0.1, 2.0), (-0.3, -4.0), (0.45, 9.0)]:
        assert scaled(e, r) == pytest.approx(2.5 * base(e, r), rel=1e-12)


def test_params_validation_and_round_trip():
    p = MamdaniParams()
    assert MamdaniParams.from_dict(json.loads(json.dumps(p.to_dict()))) == p
    assert p.rules == TABLE3_RULES
    with pytest.raises(ValueError, match="valid labels"):
        MamdaniParams(rules=(("close_huge",) * 3,) * 3)
    with pytest.raises(ValueError, match="must be above"):
        MamdaniParams(output_centres=(-1.0, -0.7, -0.3, 0.0, 0.7, 0.6, 1.0))
    with pytest.raises(ValueError, match="> 0"):
        MamdaniParams(error_sigmas_n=(0.2, 0.0, 0.2))
    with pytest.raises(ValueError, match="7 entries"):
        MamdaniParams(output_sigmas=(0.1,) * 6)
    with pytest.raises(ValueError, match="valid keys"):
        MamdaniParams.from_dict({"alpha": 1.0})
    with pytest.raises(ValueError, match="valid labels"):
        p.output_centre("closer")


# ----- Algorithm 3 ----------------------------------------------------------------------------
def test_adaptive_shift_conditions():
    # too light on average, large MSE, quiet run: shift "close" right
    assert adaptive_shift(0.6, 0.45, 0.03, 0.05) == pytest.approx(0.1)
    # too hard on average: left
    assert adaptive_shift(0.6, 0.75, 0.03, 0.05) == pytest.approx(-0.1)
    # on target on average: nothing, however large the MSE
    assert adaptive_shift(0.6, 0.62, 0.03, 0.05) == 0.0
    # small MSE, or too noisy to trust the mean: nothing
    assert adaptive_shift(0.6, 0.45, 0.004, 0.05) == 0.0
    assert adaptive_shift(0.6, 0.45, 0.03, 0.2) == 0.0
    assert adaptive_shift(0.6, 0.45, 0.03, 0.05, delta_f=0.05) == pytest.approx(0.05)
    with pytest.raises(ValueError, match="finite"):
        adaptive_shift(0.6, float("nan"), 0.03, 0.05)


def test_adapt_params_moves_only_close_labels_and_pushes_harder():
    p = MamdaniParams()
    q = adapt_params(p, 0.6, 0.45, 0.03, 0.05)
    for label in OUTPUT_LABELS:
        expected = p.output_centre(label) + (0.1 if label in CLOSE_LABELS else 0.0)
        assert q.output_centre(label) == pytest.approx(expected, abs=1e-12)
    # closing actions get larger: the finger pushes more on the next exploration
    assert MamdaniFis(q)(-0.2, 0.0) > MamdaniFis(p)(-0.2, 0.0) + 0.02
    assert MamdaniFis(q).equal_widths  # the fast exact path still applies
    # left shift, then a blocked one (close_small would reach "stay")
    left = adapt_params(p, 0.6, 0.75, 0.03, 0.05)
    assert left.output_centre("close_small") == pytest.approx(0.15)
    blocked = replace(p, output_centres=(-1.0, -0.7, -0.3, 0.0, 0.05, 0.6, 1.0))
    assert adapt_params(blocked, 0.6, 0.75, 0.03, 0.05) is blocked
    assert adapt_params(p, 0.6, 0.62, 0.03, 0.05) is p
