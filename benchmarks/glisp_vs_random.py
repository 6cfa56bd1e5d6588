"""GLISp (hapticsim.tuning.glisp) against random search on synthetic preference problems.

Each run asks a synthetic judge, never the function value: the judge compares the
incumbent with the new sample (Eq. 17 of the AR10 paper) from the true cost, either
exactly ("noiseless") or with probit noise ("probit 19 %": P(new better) =
Phi((J_a - J_b) / (0.19 J_ref)), J_ref the mean of the two normalised costs, as the
simulated user of hapticsim.tuning.preferences). Reported: the true cost of the
final incumbent after the budget of queries, median and interquartile range over seeds.
Random search spends the same queries on uniform samples, each compared with its
incumbent by the same judge.

Problems: six-hump camel on [-2, 2] x [-1, 1] (f* = -1.0316, the GLISp paper's box) and
an 11-D shifted, rotated ellipsoid on [-1, 1]^11 (axis weights 1..100, f* = 0), the
dimension of the fuzzy parameters M of Eq. 16. Costs are normalised for the judge as
u = (f - f*) / (median_f - f*), median_f over uniform points.

With --glis, the `glis` package (Bemporad & Zhu; optional, benchmark only: pip install
glis "pyswarm<1.0") runs on the same problems, budgets, judges and seeds. Its pitfalls,
handled here: glis 2.0.2 imports `pyDOE` while current releases of that project install
the module `pydoe`; its Latin hypercube and PSO draw from unseeded generators, so both
are wrapped with per-run seeds; its default n_initial_random = 2 d = 22 exceeds a
20-query budget in 11-D, so it gets our initial-design size.

    python benchmarks/glisp_vs_random.py                 # ours vs random, ~2 min
    python benchmarks/glisp_vs_random.py --glis          # also glis (several minutes more)
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small dense algebra: threads only cost here

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402

import numpy as np  # noqa: E402

from hapticsim.tuning.glisp import GlispOptimizer, GlispSettings  # noqa: E402
from hapticsim.tuning.preferences import probit_preference  # noqa: E402


@dataclass(frozen=True)
class Problem:
    name: str
    lower: np.ndarray
    upper: np.ndarray
    f: Callable[[np.ndarray], float]
    f_min: float

    def __post_init__(self) -> None:
        points = np.random.default_rng(12345).uniform(self.lower, self.upper, (4000, self.lower.size))
        object.__setattr__(self, "f_median", float(np.median([self.f(p) for p in points])))

    def normalised(self, x: np.ndarray) -> float:
        return (self.f(x) - self.f_min) / (self.f_median - self.f_min)


def camel(x: np.ndarray) -> float:
    x1, x2 = float(x[0]), float(x[1])
    return (4.0 - 2.1 * x1**2 + x1**4 / 3.0) * x1**2 + x1 * x2 + (-4.0 + 4.0 * x2**2) * x2**2


def make_ellipsoid(dim: int = 11) -> Callable[[np.ndarray], float]:
    rng = np.random.default_rng(2024)
    rotation, _ = np.linalg.qr(rng.standard_normal((dim, dim)))
    centre = rng.uniform(-0.6, 0.6, dim)
    weights = np.logspace(0.0, 2.0, dim)

    def ellipsoid(x: np.ndarray) -> float:
        y = rotation @ (np.asarray(x, dtype=np.float64) - centre)
        return float(weights @ (y * y))

    return ellipsoid


PROBLEMS = {
    "camel": Problem("camel", np.array([-2.0, -1.0]), np.array([2.0, 1.0]), camel, -1.031628453489877),
    "ellipsoid11": Problem("ellipsoid11", -np.ones(11), np.ones(11), make_ellipsoid(11), 0.0),
}


class Judge:
    """pi(x_a, x_b) of Eq. 17 from the true cost, with optional probit noise."""

    def __init__(self, problem: Problem, noise_rel: float, seed: int) -> None:
        self.problem, self.noise_rel = problem, noise_rel
        self.rng = np.random.default_rng(np.random.SeedSequence([seed, 7]))

    def __call__(self, x_a: np.ndarray, x_b: np.ndarray) -> int:
        return probit_preference(self.problem.normalised(x_a), self.problem.normalised(x_b),
                                 self.noise_rel, 0.0, self.rng)


def run_ours(problem: Problem, budget: int, judge: Judge, seed: int, settings: dict) -> np.ndarray:
    opt = GlispOptimizer((problem.lower, problem.upper), GlispSettings(max_queries=budget, **settings),
                         np.random.default_rng(seed))
    for _ in range(budget):
        x = opt.ask()
        opt.tell(x, judge(opt.best, x))
    return opt.best


def run_random(problem: Problem, budget: int, judge: Judge, seed: int, settings: dict) -> np.ndarray:
    rng = np.random.default_rng(np.random.SeedSequence([seed, 3]))
    best = rng.uniform(problem.lower, problem.upper)
    for _ in range(budget):
        x = rng.uniform(problem.lower, problem.upper)
        if judge(best, x) == 1:
            best = x
    return best


def _import_glis():
    """The reference GLISp implementation (the optional `glis` package), or None."""
    try:
        import pyDOE  # noqa: F401
    except ImportError:
        try:
            import pydoe
        except ImportError:
            return None
        sys.modules["pyDOE"] = pydoe  # glis 2.0.2 imports the old module name
    try:
        import glis.solvers as solvers
    except ImportError:
        return None
    return solvers


def run_glis(problem: Problem, budget: int, judge: Judge, seed: int, settings: dict) -> np.ndarray:
    solvers = _import_glis()
    rng = np.random.default_rng(np.random.SeedSequence([seed, 11]))
    lhs, pso = solvers.lhs, solvers.pso
    solvers.lhs = lambda *args, **kwargs: lhs(*args, seed=rng, **kwargs)
    solvers.pso = lambda *args, **kwargs: pso(*args, seed=int(rng.integers(2**31)), **kwargs)
    try:
        n_initial = GlispSettings(max_queries=budget).initial_samples(problem.lower.size)
        solver = solvers.GLISp(bounds=(problem.lower, problem.upper), n_initial_random=n_initial, display=0)
        with contextlib.redirect_stdout(io.StringIO()):
            # glis asks pref(x, x_best) = -1 when x is better: that is pi(x, x_best) of Eq. 17.
            return np.asarray(solver.solve(lambda x, x_best: judge(x, x_best), budget))
    finally:
        solvers.lhs, solvers.pso = lhs, pso


METHODS = {"GLISp (ours)": run_ours, "random search": run_random, "glis package": run_glis}


def quartiles(values: list[float]) -> tuple[float, float, float]:
    q1, q2, q3 = np.percentile(values, [25, 50, 75])
    return float(q1), float(q2), float(q3)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--budgets", default="20,50", help="query budgets, comma-separated")
    parser.add_argument("--problems", default=",".join(PROBLEMS), help=f"of {', '.join(PROBLEMS)}")
    parser.add_argument("--noise", default="0,0.19", help="probit SDs relative to J_ref (0: noiseless)")
    parser.add_argument("--glis", action="store_true", help="also run the glis package (if importable)")
    parser.add_argument("--setting", action="append", default=[], metavar="NAME=VALUE",
                        help="override a GlispSettings field of ours, e.g. delta=2")
    args = parser.parse_args(argv)
    settings = {}
    for item in args.setting:
        name, _, value = item.partition("=")
        settings[name] = value if name in ("rbf", "rbf_distance") else (int(value) if value.isdigit() else float(value))
    methods = ["GLISp (ours)", "random search"]
    if args.glis:
        if _import_glis() is None:
            print("glis is not importable (pip install glis \"pyswarm<1.0\"): skipped", file=sys.stderr)
        else:
            methods.append("glis package")
    budgets = [int(b) for b in args.budgets.split(",")]
    noises = [float(n) for n in args.noise.split(",")]
    print(f"| problem | judge | queries | method | median f | IQR f | median f - f* | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for name in args.problems.split(","):
        problem = PROBLEMS[name]
        for noise in noises:
            judge_name = "noiseless" if noise == 0 else f"probit {noise:.0%}"
            for budget in budgets:
                for method in methods:
                    start = time.perf_counter()
                    values = []
                    for seed in range(args.seeds):
                        judge = Judge(problem, noise, seed)
                        best = METHODS[method](problem, budget, judge, seed, settings)
                        values.append(problem.f(best))
                    q1, q2, q3 = quartiles(values)
                    print(f"| {name} | {judge_name} | {budget} | {method} | {q2:.4g} | {q1:.4g} .. {q3:.4g} | "
                          f"{q2 - problem.f_min:.3g} | {time.perf_counter() - start:.1f} |", flush=True)
    print(f"\n{args.seeds} seeds per cell; f is the true cost of the final incumbent; "
          f"f* = {', '.join(f'{PROBLEMS[n].f_min:g} ({n})' for n in args.problems.split(','))}.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
