"""The Sugeno FIS of Sec. III-A of the AR10 paper against simpful, and its parameter space."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hapticsim.controllers import (
    DEFAULT_RULES,
    DF_LABELS,
    EF_LABELS,
    K_LABELS,
    ForceController,
    FuzzyController,
    FuzzyParams,
    RateEstimator,
    SugenoFis,
    make_force_controller,
    sugeno_gain,
)
from hapticsim.controllers.fuzzy import partition_memberships, triangular_membership

simpful = pytest.importorskip("simpful")


# ----- reference implementation: simpful ----------------------------------------------
def _simpful_sets(peaks, labels):
    """Triangles (p_{j-1}, p_j, p_{j+1}); simpful reads a == b (b == c) as a left (right)
    shoulder that stays at 1 beyond the peak, the same partition our module builds."""
    sets = []
    for j, label in enumerate(labels):
        a = peaks[j - 1] if j > 0 else peaks[0]
        c = peaks[j + 1] if j < len(peaks) - 1 else peaks[-1]
        sets.append(simpful.TriangleFuzzySet(a, peaks[j], c, term=label))
    return sets


def _simpful_system(params: FuzzyParams):
    fs = simpful.FuzzySystem(operators=["AND_PRODUCT"], show_banner=False, verbose=False)
    fs.add_linguistic_variable(
        "ef", simpful.LinguisticVariable(_simpful_sets(params.m_ef, EF_LABELS))
    )
    fs.add_linguistic_variable(
        "df", simpful.LinguisticVariable(_simpful_sets(params.m_df, DF_LABELS))
    )
    for label, value in zip(K_LABELS, params.m_k, strict=True):
        fs.set_crisp_output_value(label, value)
    rules = [
        f"IF (ef IS {EF_LABELS[g]}) AND (df IS {DF_LABELS[o]}) THEN (K IS {params.rules[g][o]})"
        for g in range(len(EF_LABELS))
        for o in range(len(DF_LABELS))
    ]
    fs.add_rules(rules)
    return fs


def _simpful_gain(fs, error, rate) -> float:
    fs.set_variable("ef", float(error))
    fs.set_variable("df", float(rate))
    return fs.Sugeno_inference(["K"])["K"]


def _test_inputs(
    params: FuzzyParams, rng: np.random.Generator, n_random: int
) -> tuple[np.ndarray, np.ndarray]:
    """Random inputs, wider than the universes, plus every breakpoint pair and far values."""
    e = list(rng.uniform(-2.5, 2.5, n_random))
    r = list(rng.uniform(-9.0, 9.0, n_random))
    e_special = list(params.m_ef) + [-1e3, 1e3, 0.5 * (params.m_ef[0] + params.m_ef[1])]
    r_special = list(params.m_df) + [-1e3, 1e3, 0.5 * (params.m_df[1] + params.m_df[2])]
    for ev in e_special:
        for rv in r_special:
            e.append(ev)
            r.append(rv)
    return np.array(e), np.array(r)


def _random_rules(rng: np.random.Generator) -> tuple[tuple[str, ...], ...]:
    return tuple(tuple(K_LABELS[i] for i in rng.integers(0, 3, size=3)) for _ in range(5))


def test_default_fis_matches_simpful():
    params = FuzzyParams()
    rng = np.random.default_rng(0)
    e, r = _test_inputs(params, rng, 500)
    fs = _simpful_system(params)
    expected = np.array([_simpful_gain(fs, ev, rv) for ev, rv in zip(e, r, strict=True)])
    np.testing.assert_allclose(sugeno_gain(e, r, params), expected, rtol=0, atol=1e-9)
    assert len(e) >= 500


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_random_valid_fis_matches_simpful(seed):
    rng = np.random.default_rng(seed)
    lower, upper = FuzzyParams.bounds()
    params = FuzzyParams.from_vector(rng.uniform(lower, upper), rules=_random_rules(rng))
    e, r = _test_inputs(params, rng, 120)
    fs = _simpful_system(params)
    expected = np.array([_simpful_gain(fs, ev, rv) for ev, rv in zip(e, r, strict=True)])
    np.testing.assert_allclose(SugenoFis(params)(e, r), expected, rtol=0, atol=1e-9)


# ----- Eq. 12-15 structure ------------------------------------------------------------
def test_memberships_follow_eq12_and_form_a_strong_partition():
    params = FuzzyParams()
    x = np.concatenate((np.linspace(-3.0, 3.0, 2001), params.m_ef, [-np.inf, np.inf]))
    mu = SugenoFis(params).memberships(x, 0.0)[0]
    np.testing.assert_allclose(mu, partition_memberships(x, params.m_ef), atol=1e-12)
    np.testing.assert_allclose(mu.sum(axis=-1), 1.0, atol=1e-12)
    # Interior labels are exactly the triangles of Eq. 12 with the neighbours' peaks.
    p = params.m_ef
    inside = np.linspace(-3.0, 3.0, 2001)
    for j in range(1, len(p) - 1):
        np.testing.assert_allclose(
            mu[:2001, j], triangular_membership(inside, p[j - 1], p[j], p[j + 1]), atol=1e-12
        )
    # Shoulders: 1 at and beyond the outer peaks.
    assert np.all(mu[x <= p[0], 0] == 1.0) and np.all(mu[x >= p[-1], -1] == 1.0)


def test_firing_sum_never_zero_even_far_outside():
    fis = SugenoFis(FuzzyParams())
    e = np.array([-1e9, -5.0, 0.0, 5.0, 1e9, -np.inf, np.inf])
    r = np.array([1e9, -1e9, 0.0, np.inf, -np.inf, 0.0, 3.0])
    w = fis.firing_strengths(e, r)
    assert w.shape == (7, 5, 3)
    np.testing.assert_allclose(w.sum(axis=(-2, -1)), 1.0, atol=1e-12)
    assert np.all(np.isfinite(fis(e, r)))


def test_output_bounded_by_output_peaks_and_vectorised_over_any_shape():
    params = FuzzyParams()
    e = np.linspace(-2.0, 2.0, 41)[:, None]
    r = np.linspace(-8.0, 8.0, 17)[None, :]
    k = sugeno_gain(e, r, params)
    assert k.shape == (41, 17)
    assert k.min() >= min(params.m_k) - 1e-12 and k.max() <= max(params.m_k) + 1e-12
    assert np.ndim(sugeno_gain(0.3, -1.0, params)) == 0


def test_default_rules_give_the_intended_gains():
    params = FuzzyParams()
    very_low, medium, very_high = params.m_k
    # Free air, reference 1 N: far below the target and steady -> approach fast.
    assert sugeno_gain(1.0, 0.0, params) == pytest.approx(very_high)
    # On target -> fine regulation.
    assert sugeno_gain(0.0, 0.0, params) == pytest.approx(very_low)
    # A little below but rising fast -> brake.
    assert sugeno_gain(params.m_ef[3], 5.0, params) == pytest.approx(very_low)
    # Above the target and steady -> medium, so the person can open.
    assert sugeno_gain(params.m_ef[1], 0.0, params) == pytest.approx(medium)


# ----- the parameter vector M of Eq. 16 ---------------------------------------------------
def test_vector_round_trip_and_dict_round_trip():
    params = FuzzyParams()
    assert FuzzyParams.from_vector(params.to_vector()) == params
    m = np.random.default_rng(7).uniform(*FuzzyParams.bounds())
    assert np.array_equal(FuzzyParams.from_vector(m).to_vector(), m)
    restored = FuzzyParams.from_dict(json.loads(json.dumps(params.to_dict())))
    assert restored == params
    assert params.to_vector().shape == (11,)


def test_every_point_of_the_box_is_valid():
    lower, upper = FuzzyParams.bounds()
    assert lower.shape == upper.shape == (11,) and np.all(lower < upper)
    assert FuzzyParams.is_valid(lower) and FuzzyParams.is_valid(upper)
    rng = np.random.default_rng(11)
    for _ in range(200):
        corner = np.where(rng.random(11) < 0.5, lower, upper)
        assert FuzzyParams.is_valid(corner), corner
        assert FuzzyParams.is_valid(rng.uniform(lower, upper))
    assert FuzzyParams.in_bounds(FuzzyParams().to_vector())


def test_repair_always_yields_a_valid_fis():
    rng = np.random.default_rng(3)
    default = FuzzyParams().to_vector()
    for trial in range(500):
        m = rng.normal(0.0, 4.0, 11)
        if trial % 5 == 0:
            m = m[::-1].copy()  # unordered
        if trial % 7 == 0:
            m[rng.integers(0, 11, 3)] = [np.nan, np.inf, -np.inf]
        fixed = FuzzyParams.repair(m)
        assert FuzzyParams.is_valid(fixed) and FuzzyParams.in_bounds(fixed)
        FuzzyParams.from_vector(fixed)  # does not raise
    inside = rng.uniform(*FuzzyParams.bounds())
    assert np.array_equal(FuzzyParams.repair(inside), inside)
    assert np.array_equal(FuzzyParams.repair(np.full(11, np.nan)), default)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"m_ef": (-0.5, 0.0, -0.12, 0.2, 0.8)}, "must exceed"),
        ({"m_ef": (-0.5, -0.12, 0.0, 0.2)}, "must have 5 entries"),
        ({"m_df": (-1.0, 0.0, float("nan"))}, "finite"),
        ({"m_k": (-0.1, 0.3, 1.0)}, ">= 0"),
        ({"m_k": (0.1, 0.1, 1.0)}, "at least"),
        ({"rules": (("fast",) * 3,) * 5}, "valid labels"),
        ({"rules": (("medium",) * 3,) * 4}, "5 x 3"),
    ],
)
def test_invalid_params_are_rejected_with_a_reason(kwargs, message):
    with pytest.raises(ValueError, match=message):
        FuzzyParams(**kwargs)


def test_bad_vector_shapes_and_keys_are_rejected():
    with pytest.raises(ValueError, match="shape"):
        FuzzyParams.from_vector(np.zeros(10))
    with pytest.raises(ValueError, match="valid keys"):
        FuzzyParams.from_dict({"m_ef": [0, 1, 2, 3, 4], "gain": 1})
    assert FuzzyParams.validation_errors(np.zeros(11))  # degenerate: all peaks equal


# ----- the controller -------------------------------------------------------------------
def test_rate_estimate_of_a_ramp():
    dt, slope = 0.02, 2.5  # N/s
    t = np.arange(40) * dt
    raw = RateEstimator(dt, cutoff_hz=None)
    rates = np.array([raw.update(np.full(3, 0.1 + slope * tk)) for tk in t])
    assert np.all(rates[0] == 0.0)
    np.testing.assert_allclose(rates[1:], slope, atol=1e-9)

    filtered = RateEstimator(dt, cutoff_hz=5.0)
    beta = dt / (dt + 1.0 / (2.0 * math.pi * 5.0))
    rates = np.array([filtered.update(np.full(3, 0.1 + slope * tk))[0] for tk in t])
    k = np.arange(40)
    np.testing.assert_allclose(rates, slope * (1.0 - (1.0 - beta) ** k), atol=1e-9)


def test_controller_uses_error_and_estimated_rate():
    params = FuzzyParams()
    controller = FuzzyController(params, dt_s=0.02, rate_cutoff_hz=None)
    assert isinstance(controller, ForceController) and controller.name == "fuzzy"
    reference = np.array([1.0, 0.8, 1.2])
    forces = [np.array([0.0, 0.1, 0.3]), np.array([0.05, 0.2, 0.31])]
    first = controller(reference, forces[0])
    np.testing.assert_allclose(first, sugeno_gain(reference - forces[0], 0.0, params), atol=1e-12)
    second = controller(reference, forces[1])
    rate = (forces[1] - forces[0]) / 0.02
    np.testing.assert_allclose(controller.last_rate_n_per_s, rate, atol=1e-9)
    np.testing.assert_allclose(second, sugeno_gain(reference - forces[1], rate, params), atol=1e-12)
    controller.reset()
    np.testing.assert_allclose(
        controller(reference, forces[1]), sugeno_gain(reference - forces[1], 0.0, params)
    )


def test_controller_freezes_a_finger_with_a_faulty_reading():
    controller = FuzzyController(dt_s=0.02)
    controller(np.ones(3), np.array([0.2, 0.2, 0.2]))
    gains = controller(np.ones(3), np.array([np.nan, 0.3, 0.3]))
    assert gains[0] == 0.0 and np.all(gains[1:] > 0.0)
    assert np.all(np.isfinite(controller.last_rate_n_per_s))
    with pytest.raises(ValueError, match="shape"):
        controller(np.ones(3), np.ones(4))
    with pytest.raises(ValueError, match="finite"):
        controller(np.array([1.0, np.nan, 1.0]), np.ones(3))


def test_factory_loads_saved_fuzzy_params(tmp_path):
    params = FuzzyParams.from_vector(FuzzyParams.repair(np.linspace(-1, 1, 11)))
    path = tmp_path / "fis.json"
    path.write_text(json.dumps(params.to_dict()))
    controller = make_force_controller(f"fuzzy:{path}", 0.02)
    assert isinstance(controller, FuzzyController) and controller.params == params
    assert make_force_controller("fuzzy", 0.02).params == FuzzyParams()
    with pytest.raises(ValueError, match="heuristic"):
        make_force_controller("fuzz", 0.02)
    with pytest.raises(ValueError, match="does not exist"):
        make_force_controller(f"fuzzy:{tmp_path / 'missing.json'}", 0.02)


def test_default_rule_table_covers_every_input_pair():
    assert len(DEFAULT_RULES) == len(EF_LABELS)
    assert all(len(row) == len(DF_LABELS) and set(row) <= set(K_LABELS) for row in DEFAULT_RULES)
