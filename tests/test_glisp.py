"""GLISp (Sec. III-B of the AR10 paper): the QP of Eq. 21, the surrogate and exploration of
Eq. 19/23, the optimizer loop, persistence, the preference sources and `hapticsim tune glisp`."""

import json
import re
import subprocess
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.special import ndtr

from hapticsim.cli import build_parser, main
from hapticsim.controllers import make_force_controller
from hapticsim.controllers.fuzzy import FuzzyParams
from hapticsim.tuning.glisp import (
    GlispOptimizer,
    GlispSettings,
    Surrogate,
    idw_exploration,
    latin_hypercube,
    preference_rows,
    rbf_values,
    solve_preference_qp,
)
from hapticsim.tuning.preferences import (
    InteractivePreference,
    SimulatedUserPreference,
    probit_preference,
)
from hapticsim.commands import tune_command, tune_config_from_args
from hapticsim.systems.ar10.tuning import load_session, start_session
from hapticsim.tuning.session import RERUN_SIGNALS, GlispSession, run_glisp_session
from conftest import rerun_cli


# ----- the QP of Eq. 21 ----------------------------------------------------------------
def _random_problem(seed, n=20, dim=3, equal_every=5, duplicate=False):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (n, dim))
    if duplicate:
        x[3] = x[2]
    f = np.sum((x - 0.2) ** 2, axis=1) + 0.3 * rng.standard_normal(n)  # noisy: inconsistent answers
    pairs, labels = [], []
    for _ in range(2 * n):
        s, r = rng.choice(n, 2, replace=False)
        pairs.append((s, r))
        labels.append(0 if len(labels) % equal_every == 0 else (1 if f[r] < f[s] else -1))
    phi = rbf_values(x, x, GlispSettings())
    return preference_rows(phi, np.array(pairs)), np.array(labels)


def _objective(beta, rows, labels, sep, reg):
    v = rows @ beta
    slack = np.where(labels == -1, np.maximum(0, v + sep),
                     np.where(labels == 1, np.maximum(0, sep - v), np.maximum(0, np.abs(v) - sep)))
    return slack.sum() + 0.5 * reg * beta @ beta, slack


@pytest.mark.parametrize("seed,reg,duplicate", [(0, 1e-6, False), (1, 1e-3, False), (2, 1e-2, True)])
def test_qp_meets_eq21_and_kkt(seed, reg, duplicate):
    rows, labels = _random_problem(seed, duplicate=duplicate)
    sep = 0.05
    fit = solve_preference_qp(rows, labels, sep, reg)
    assert fit.converged
    v = rows @ fit.beta
    tol = 1e-9
    # Eq. 20/21 with the returned slacks.
    assert np.all(fit.slack >= 0)
    assert np.all(v[labels == -1] <= -sep + fit.slack[labels == -1] + tol)
    assert np.all(v[labels == 1] >= sep - fit.slack[labels == 1] - tol)
    assert np.all(np.abs(v[labels == 0]) <= sep + fit.slack[labels == 0] + tol)
    # KKT: stationarity beta = -(1/reg) sum_h y_h c_h, multipliers in their boxes,
    # complementary slackness (inactive -> y = 0, slack > 0 -> |y| = 1).
    c = np.where(labels[:, None] != 0, -labels[:, None] * rows, rows)
    np.testing.assert_allclose(fit.beta, -(c.T @ fit.dual) / reg, rtol=1e-6, atol=1e-9 * np.abs(fit.beta).max())
    strict = labels != 0
    assert np.all((fit.dual[strict] >= 0) & (fit.dual[strict] <= 1))
    assert np.all(np.abs(fit.dual[~strict]) <= 1)
    margin = np.where(strict, c @ fit.beta + sep, np.abs(rows @ fit.beta) - sep)
    assert np.all(np.abs(fit.dual[margin < -1e-6 * sep]) <= 1e-9)
    assert np.allclose(np.abs(fit.dual[fit.slack > 1e-6 * sep]), 1.0, rtol=0, atol=1e-9)
    # Certificate: the duality gap.
    assert fit.gap <= 1e-9 * fit.objective + 1e-12 * sep * len(labels)


def test_qp_objective_not_beaten_by_feasible_perturbations():
    rows, labels = _random_problem(3)
    sep, reg = 0.05, 1e-3
    fit = solve_preference_qp(rows, labels, sep, reg)
    best, _ = _objective(fit.beta, rows, labels, sep, reg)
    assert best == pytest.approx(fit.objective, rel=1e-12)
    rng = np.random.default_rng(0)
    scale = np.abs(fit.beta).max()
    for size in (1e-1, 1e-3, 1e-6):
        for _ in range(200):
            # Any beta with its least slacks is feasible for Eq. 21.
            trial = fit.beta + size * scale * rng.standard_normal(fit.beta.size)
            value, _ = _objective(trial, rows, labels, sep, reg)
            assert value >= best - 1e-12 * max(best, 1.0)


def test_qp_agrees_with_slsqp_on_a_small_problem():
    rows, labels = _random_problem(4, n=8, dim=2, equal_every=4)
    sep, reg = 0.1, 1e-2
    fit = solve_preference_qp(rows, labels, sep, reg)
    e, n = rows.shape
    cons = []
    for h in range(e):
        if labels[h] == -1:
            cons.append(lambda z, h=h: -sep + z[n + h] - rows[h] @ z[:n])
        elif labels[h] == 1:
            cons.append(lambda z, h=h: rows[h] @ z[:n] - sep + z[n + h])
        else:
            cons.append(lambda z, h=h: sep + z[n + h] - rows[h] @ z[:n])
            cons.append(lambda z, h=h: sep + z[n + h] + rows[h] @ z[:n])
    result = minimize(lambda z: z[n:].sum() + 0.5 * reg * z[:n] @ z[:n], np.r_[np.zeros(n), np.ones(e)],
                      constraints=[{"type": "ineq", "fun": f} for f in cons],
                      bounds=[(None, None)] * n + [(0, None)] * e, method="SLSQP",
                      options={"ftol": 1e-14, "maxiter": 1000})
    assert fit.objective <= result.fun + 1e-9
    assert fit.objective == pytest.approx(result.fun, rel=1e-5)


def test_qp_rejects_bad_labels():
    with pytest.raises(ValueError, match="-1, 0 or 1"):
        solve_preference_qp(np.ones((1, 2)), [2], 0.1, 1e-3)


# ----- surrogate (Eq. 19) and exploration (Eq. 23) ----------------------------------------
def test_surrogate_ranks_a_1d_toy_like_the_preferences():
    f = lambda x: (x - 0.3) ** 2  # noqa: E731
    x = np.linspace(-1, 1, 9)[:, None]
    pairs = [(s, r) for s in range(9) for r in range(s + 1, 9)]
    labels = [1 if f(x[r, 0]) < f(x[s, 0]) else -1 for s, r in pairs]
    settings = GlispSettings(rbf_scale=1.0)
    fit = solve_preference_qp(preference_rows(rbf_values(x, x, settings), np.array(pairs)), labels,
                              settings.separation, settings.regularization)
    surrogate = Surrogate(x, fit.beta, settings)
    values = surrogate(x)
    # Every (consistent) preference is met with margin, so the ranking is f's.
    assert np.all(fit.slack <= 1e-12)
    assert list(np.argsort(values)) == list(np.argsort(f(x[:, 0])))
    grid = np.linspace(-1, 1, 401)[:, None]
    assert abs(grid[np.argmin(surrogate(grid)), 0] - 0.3) < 0.15


@pytest.mark.parametrize("rbf", ["inverse_quadratic", "gaussian"])
@pytest.mark.parametrize("distance", ["squared", "euclidean"])
def test_surrogate_gradient_matches_finite_differences(rbf, distance):
    rng = np.random.default_rng(1)
    settings = GlispSettings(rbf=rbf, rbf_distance=distance)
    surrogate = Surrogate(rng.uniform(-1, 1, (6, 3)), rng.standard_normal(6), settings)
    x = rng.uniform(-1, 1, 3)
    value, gradient = surrogate.value_and_gradient(x)
    assert value == pytest.approx(surrogate(x)[0])
    numeric = [(surrogate(x + h)[0] - surrogate(x - h)[0]) / 2e-6 for h in 1e-6 * np.eye(3)]
    np.testing.assert_allclose(gradient, numeric, rtol=1e-5, atol=1e-8)


def test_rbf_forms_of_eq19():
    x, y = np.zeros((1, 2)), np.array([[1.0, 1.0]])  # d = 2 (squared distance)
    lam = 0.5
    assert rbf_values(x, y, GlispSettings(rbf_scale=lam))[0, 0] == pytest.approx(1 / (1 + (lam * 2) ** 2))
    gaussian = rbf_values(x, y, GlispSettings(rbf_scale=lam, rbf="gaussian"))[0, 0]
    assert gaussian == pytest.approx(np.exp(-(lam * 2) ** 2))
    assert rbf_values(x, y, GlispSettings(rbf_scale=lam, rbf_distance="euclidean"))[0, 0] == pytest.approx(
        1 / (1 + lam**2 * 2))


def test_idw_exploration_is_zero_at_samples_and_positive_elsewhere():
    rng = np.random.default_rng(2)
    centers = rng.uniform(-1, 1, (7, 4))
    np.testing.assert_array_equal(idw_exploration(centers, centers), np.zeros(7))
    others = rng.uniform(-1, 1, (500, 4))
    z = idw_exploration(others, centers)
    assert np.all(z > 0) and np.all(z < np.pi / 2)
    # Grows away from the samples: arctan of the harmonic mean-like distance.
    assert idw_exploration(centers[:1] + 1e-3, centers)[0] < idw_exploration(centers[:1] + 0.3, centers)[0]


def test_acquisition_gradient_matches_finite_differences():
    opt = _run_quadratic(seed=0, queries=8)
    surrogate, _ = opt.fit()
    delta_j = opt._surrogate_range(surrogate)
    x = np.array([0.2, -0.4])
    value, gradient = opt._acquisition_value_and_gradient(x, surrogate, delta_j)
    assert value == pytest.approx(opt.acquisition(x[None, :])[0])
    numeric = [(opt.acquisition((x + h)[None, :])[0] - opt.acquisition((x - h)[None, :])[0]) / 2e-7
               for h in 1e-7 * np.eye(2)]
    np.testing.assert_allclose(gradient, numeric, rtol=1e-4, atol=1e-6)


# ----- the optimizer ------------------------------------------------------------------------
CENTRE = np.array([0.3, -0.5])


def quadratic(x):
    return float(np.sum((np.asarray(x) - CENTRE) ** 2))


def oracle(x_a, x_b):
    """pi(x_a, x_b) of Eq. 17 from the true cost, noiseless."""
    fa, fb = quadratic(x_a), quadratic(x_b)
    return 1 if fb < fa else (-1 if fb > fa else 0)


def _run_quadratic(seed, queries, settings=None):
    opt = GlispOptimizer(([-1, -1], [1, 1]), settings or GlispSettings(max_queries=queries),
                         np.random.default_rng(seed))
    for _ in range(queries):
        x = opt.ask()
        opt.tell(x, oracle(opt.best, x))
    return opt


def _random_search(seed, queries):
    rng = np.random.default_rng(seed + 1000)
    best = rng.uniform(-1, 1, 2)
    for _ in range(queries):
        x = rng.uniform(-1, 1, 2)
        if oracle(best, x) == 1:
            best = x
    return quadratic(best)


def test_glisp_finds_the_minimum_of_a_2d_quadratic_and_beats_random_search():
    queries = 25
    ours = [quadratic(_run_quadratic(seed, queries).best) for seed in range(5)]
    random = [_random_search(seed, queries) for seed in range(5)]
    assert max(ours) < 1e-3  # within ~0.03 of the minimiser in a box of side 2
    assert np.median(ours) < np.median(random) / 10


def test_ask_is_idempotent_and_samples_are_distinct_and_in_the_box():
    opt = _run_quadratic(seed=3, queries=12)
    x = opt.ask()
    np.testing.assert_array_equal(x, opt.ask())
    samples = opt.samples
    assert np.all(samples >= -1) and np.all(samples <= 1)
    d = np.sum((samples[:, None] - samples[None]) ** 2, axis=-1)
    assert np.all(d[np.triu_indices(len(samples), 1)] > 0)
    assert opt.n_queries == 12 and len(opt.preferences) == 12


def test_each_query_compares_with_the_incumbent():
    opt = GlispOptimizer(([-1, -1], [1, 1]), GlispSettings(max_queries=10), np.random.default_rng(0))
    for _ in range(10):
        best_before = opt.best_index
        x = opt.ask()
        answer = oracle(opt.best, x)
        opt.tell(x, answer)
        s, r, b = opt.preferences[-1]
        assert (s, r, b) == (best_before, len(opt.samples) - 1, answer)
        assert opt.best_index == (r if answer == 1 else best_before)


def test_initial_design_size_and_x0():
    assert GlispSettings(max_queries=20).initial_samples(11) == 6
    assert GlispSettings(max_queries=25).initial_samples(2) == 4
    assert GlispSettings(max_queries=3).initial_samples(11) == 2
    x0 = FuzzyParams().to_vector()
    opt = GlispOptimizer(FuzzyParams.bounds(), GlispSettings(max_queries=20), np.random.default_rng(0), x0=x0)
    np.testing.assert_array_equal(opt.best, x0)  # exactly, no round trip through the scaling
    design = latin_hypercube(6, 3, np.random.default_rng(0))
    for column in design.T:  # one point per stratum
        assert sorted(np.floor((column + 1) / 2 * 6).astype(int)) == list(range(6))


def test_feasibility_callback_is_respected():
    feasible = lambda x: x[0] + x[1] <= 0.0  # noqa: E731
    opt = GlispOptimizer(([-1, -1], [1, 1]), GlispSettings(max_queries=12), np.random.default_rng(1),
                         feasible=feasible)
    for _ in range(12):
        x = opt.ask()
        assert feasible(x)
        opt.tell(x, oracle(opt.best, x))


def test_fuzzy_box_proposals_are_valid_fis():
    opt = GlispOptimizer(FuzzyParams.bounds(), GlispSettings(max_queries=8), np.random.default_rng(0),
                         x0=FuzzyParams().to_vector(), repair=FuzzyParams.repair, feasible=FuzzyParams.is_valid)
    target = FuzzyParams.bounds()[0]
    for _ in range(8):
        x = opt.ask()
        FuzzyParams.from_vector(x)  # raises if not a valid FIS
        assert FuzzyParams.is_valid(x) and FuzzyParams.in_bounds(x)
        opt.tell(x, 1 if np.sum((x - target) ** 2) < np.sum((opt.best - target) ** 2) else -1)


@pytest.mark.parametrize("stop_after", [2, 9])  # inside the initial design, and after it
def test_save_and_resume_gives_the_same_next_query(stop_after):
    total = 12
    straight = _run_quadratic(seed=5, queries=stop_after)
    state = json.loads(json.dumps(straight.to_dict()))  # through JSON, like a session file
    resumed = GlispOptimizer.from_dict(state)
    for _ in range(stop_after, total):
        x_straight, x_resumed = straight.ask(), resumed.ask()
        np.testing.assert_array_equal(x_straight, x_resumed)
        answer = oracle(straight.best, x_straight)
        straight.tell(x_straight, answer)
        resumed.tell(x_resumed, answer)
    assert straight.to_dict() == resumed.to_dict()


def test_bad_inputs_are_clear_errors():
    with pytest.raises(ValueError, match="rbf 'cubic' is not known; valid: inverse_quadratic, gaussian"):
        GlispSettings(rbf="cubic")
    with pytest.raises(ValueError, match="n_initial"):
        GlispSettings(n_initial=1)
    with pytest.raises(ValueError, match="upper > lower"):
        GlispOptimizer(([0, 1], [1, 1]))
    opt = GlispOptimizer(([-1, -1], [1, 1]), rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="outside the search box"):
        opt.tell([2.0, 0.0], 1)
    with pytest.raises(ValueError, match="preference must be"):
        opt.tell(opt.ask(), 2)
    with pytest.raises(ValueError, match="repeats sample 0"):
        opt.tell(opt.best, 1)
    state = opt.to_dict()
    state["best_index"] = 5
    with pytest.raises(ValueError, match="inconsistent"):
        GlispOptimizer.from_dict(state)


# ----- preference sources ---------------------------------------------------------------------
def test_probit_preference_band_sign_and_noise():
    assert probit_preference(1.0, 1.1, 0.0, 0.19, None) == 0  # within the JND: equal
    assert probit_preference(1.0, 0.5, 0.0, 0.19, None) == 1  # round 2 clearly better
    assert probit_preference(0.5, 1.0, 0.0, 0.0, None) == -1
    rng = np.random.default_rng(0)
    a, b, sigma = 1.0, 0.9, 0.19  # P(b better) = Phi(0.1 / (0.19 * 0.95))
    answers = [probit_preference(a, b, sigma, 0.0, rng) for _ in range(4000)]
    p = ndtr((a - b) / (sigma * 0.5 * (a + b)))
    assert np.mean(np.array(answers) == 1) == pytest.approx(p, abs=3 * np.sqrt(p * (1 - p) / 4000))


def test_simulated_user_runs_both_rounds_of_a_pair_with_one_seed():
    calls = []

    def evaluate(x, seed):
        calls.append(seed)
        return float(np.sum(np.asarray(x) ** 2)) + 0.01

    user = SimulatedUserPreference(evaluate=evaluate, seed=3, user="typical")
    assert user.noise_rel == pytest.approx(0.19) and user.jnd_rel == pytest.approx(0.19)
    assert user.compare(np.array([1.0, 1.0]), np.array([0.1, 0.0])) == 1
    assert user.compare(np.array([0.1, 0.0]), np.array([1.0, 1.0])) == -1
    assert calls[0] == calls[1] and calls[2] == calls[3] and calls[0] != calls[2]
    assert user.last_costs == pytest.approx((0.02, 2.01))
    assert SimulatedUserPreference(evaluate=evaluate, user="novice").noise_rel == pytest.approx(0.34)


def test_interactive_preference_parses_and_reasks():
    answers = iter(["x", "", "B"])
    shown = []
    source = InteractivePreference(input_fn=lambda prompt: next(answers), output_fn=shown.append,
                                   present=lambda a, b: "round summaries")
    assert source.compare(np.zeros(2), np.ones(2)) == 1
    assert shown[0] == "round summaries"
    assert sum("please answer" in line for line in shown) == 2
    for text, value in (("e", 0), ("w", -1), ("worse", -1), ("better", 1), (" equal ", 0)):
        assert InteractivePreference(input_fn=lambda prompt, t=text: t, output_fn=lambda s: None).compare(
            np.zeros(2), np.ones(2)) == value
    with pytest.raises(ValueError, match="no valid answer"):
        InteractivePreference(input_fn=lambda prompt: "?", output_fn=lambda s: None, max_attempts=3).compare(
            np.zeros(2), np.ones(2))
    assert InteractivePreference.PROMPT.startswith("Was round 2 better, equal or worse? [b/e/w]")


# ----- hapticsim tune glisp ---------------------------------------------------------------------
def cheap_cost(x, seed):
    """A stand-in for an AR10 round: distance of M to a point inside the box [N]."""
    lower, upper = FuzzyParams.bounds()
    target = lower + 0.3 * (upper - lower)
    rng = np.random.default_rng(seed)
    return 0.03 + float(np.sum(((np.asarray(x) - target) / (upper - lower)) ** 2)) + 0.001 * rng.uniform()


def _tune(tmp_path, *options, evaluate=cheap_cost):
    args = build_parser().parse_args(["tune", "glisp", "--session", str(tmp_path / "session.json"),
                                      "--out", str(tmp_path / "params.json"), *options])
    return tune_command(args, evaluate=evaluate)


def test_tune_glisp_writes_a_session_and_loadable_params(tmp_path, capsys):
    assert _tune(tmp_path, "--queries", "8") == 0
    out = capsys.readouterr().out
    assert "query 8/8" in out and "best RMSE so far" in out
    session = json.loads((tmp_path / "session.json").read_text())
    assert session["kind"] == "hapticsim.tune.glisp" and len(session["history"]) == 8
    controller = make_force_controller(f"fuzzy:{tmp_path / 'params.json'}", 0.02)
    np.testing.assert_array_equal(controller.params.to_vector(),
                                  load_session(tmp_path / "session.json").optimizer.best)


def test_tune_glisp_logs_each_query_to_rerun(tmp_path, capsys):
    rrd = tmp_path / "tune.rrd"
    assert _tune(tmp_path, "--queries", "5", "--rerun", str(rrd)) == 0
    assert f"rerun recording: {rrd}" in capsys.readouterr().out
    rerun = rerun_cli()
    assert rerun is not None, "rerun-sdk installs the rerun CLI"
    verify = subprocess.run([rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run([rerun, "rrd", "print", "-v", str(rrd)], capture_output=True, text=True).stdout
    for entity in RERUN_SIGNALS:
        assert re.search(rf"with 5 rows .* - /tune/glisp/{entity} ", printed), (entity, printed)


def test_session_is_generic_over_the_tuned_parameters(tmp_path):
    """tuning/ knows no system: a session tunes any parameter class with a box and a vector form."""

    @dataclass(frozen=True)
    class Quadratic:
        a: float = 0.9
        b: float = -0.9

        @staticmethod
        def bounds():
            return np.array([-1.0, -1.0]), np.array([1.0, 1.0])

        @classmethod
        def from_vector(cls, x):
            return cls(float(x[0]), float(x[1]))

        def to_vector(self):
            return np.array([self.a, self.b])

        @staticmethod
        def repair(x):
            return np.asarray(x, dtype=np.float64)

        @staticmethod
        def is_valid(x):
            return True

        def to_dict(self):
            return {"a": self.a, "b": self.b}

    @dataclass(frozen=True)
    class Config:
        queries: int = 12
        seed: int = 1

        def to_dict(self):
            return {"queries": self.queries, "seed": self.seed}

        @classmethod
        def from_dict(cls, data):
            return cls(**data)

    def cost(x, seed):
        return float(np.sum((np.asarray(x) - 0.25) ** 2)) + 0.01

    path = tmp_path / "session.json"
    session = GlispSession.start(Config(), Quadratic)
    run_glisp_session(session, SimulatedUserPreference(evaluate=cost, seed=1, noise_rel=0.0, jnd_rel=0.0),
                      path, report=lambda line: None)
    kept = GlispSession.load(path, Config, Quadratic)
    assert kept.config == Config() and len(kept.history) == 12
    assert json.loads(path.read_text())["best"]["params"] == kept.best_params().to_dict()
    assert cost(kept.best_params().to_vector(), 0) < cost(Quadratic().to_vector(), 0)


def test_tune_glisp_ctrl_c_then_resume_continues_exactly(tmp_path, capsys):
    straight, split = tmp_path / "straight", tmp_path / "split"
    straight.mkdir(), split.mkdir()
    assert _tune(straight, "--queries", "9") == 0
    calls = []

    def interrupted(x, seed):
        calls.append(seed)
        if len(calls) == 2 * 5 + 1:  # Ctrl-C during round 1 of query 6
            raise KeyboardInterrupt
        return cheap_cost(x, seed)

    assert _tune(split, "--queries", "9", evaluate=interrupted) == 130
    assert "continue with --resume" in capsys.readouterr().err
    assert len(json.loads((split / "session.json").read_text())["history"]) == 5
    assert not (split / "params.json").exists()
    assert _tune(split, "--resume") == 0
    a = json.loads((straight / "session.json").read_text())
    b = json.loads((split / "session.json").read_text())
    assert a["history"] == b["history"] and a["optimizer"] == b["optimizer"]
    assert (straight / "params.json").read_text() == (split / "params.json").read_text()
    assert "resuming" in capsys.readouterr().out


def test_tune_glisp_interrupt_keeps_the_session(tmp_path):
    config_args = build_parser().parse_args(["tune", "glisp", "--queries", "6"])
    session = start_session(tune_config_from_args(config_args, None))

    class Flaky:
        def __init__(self):
            self.inner = SimulatedUserPreference(evaluate=cheap_cost, seed=0)

        def compare(self, a, b):
            if self.inner.comparisons == 3:
                raise KeyboardInterrupt
            return self.inner.compare(a, b)

    path = tmp_path / "session.json"
    with pytest.raises(KeyboardInterrupt):
        run_glisp_session(session, Flaky(), path, report=lambda line: None)
    kept = load_session(path)
    assert kept.optimizer.n_queries == 3 and len(kept.history) == 3


@pytest.mark.parametrize("options,message", [
    (["--queries", "0"], "--queries must be >= 1"),
    (["--object", "teapot"], "unknown object 'teapot'"),
    (["--user", "robot"], "unknown user 'robot'"),
    (["--resume"], "does not exist"),
])
def test_tune_glisp_bad_input_is_one_line_exit_2(tmp_path, capsys, options, message):
    code = main(["tune", "glisp", "--session", str(tmp_path / "s.json"), "--out", str(tmp_path / "p.json"),
                 *options])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("hapticsim: error:") and message in err[0]


def test_tune_glisp_refuses_to_overwrite_or_mix_sessions(tmp_path, capsys):
    assert _tune(tmp_path, "--queries", "2") == 0
    capsys.readouterr()
    base = ["tune", "glisp", "--session", str(tmp_path / "session.json"), "--out", str(tmp_path / "p.json")]
    assert main(base) == 2
    assert "exists: pass --resume" in capsys.readouterr().err
    assert main([*base, "--resume", "--object", "cube"]) == 2
    assert "differs from the session's 'sphere'" in capsys.readouterr().err


def test_tune_glisp_cli_runs_real_ar10_rounds(tmp_path, capsys):
    code = main(["tune", "glisp", "--queries", "1", "--duration", "2", "--session", str(tmp_path / "s.json"),
                 "--out", str(tmp_path / "p.json")])
    assert code == 0
    assert "query 1/1" in capsys.readouterr().out
    make_force_controller(f"fuzzy:{tmp_path / 'p.json'}", 0.02)


def test_tune_glisp_interactive_uses_the_typed_answers(tmp_path, capsys, monkeypatch):
    typed = iter(["maybe", "b", "w", "e"])
    prompts = []
    monkeypatch.setattr("builtins.input", lambda prompt: prompts.append(prompt) or next(typed))
    assert _tune(tmp_path, "--queries", "3", "--interactive") == 0
    out = capsys.readouterr().out
    assert "round 1 (best so far): cost" in out and "please answer b (better)" in out
    assert all(p.startswith("Was round 2 better, equal or worse? [b/e/w]") for p in prompts)
    history = json.loads((tmp_path / "session.json").read_text())["history"]
    assert [entry["preference"] for entry in history] == [1, -1, 0]
