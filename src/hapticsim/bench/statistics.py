"""Paired comparisons of controllers: mean difference, bootstrap CI, Wilcoxon p, power.

A bench runs every controller on the same cells (object, user, target, mode, ...) with
the same seeds, so two controllers' trials pair up by (case, seed). For each pair of
controllers A, B and a metric m, the paired differences d_i = m_A,i - m_B,i give:

- the mean difference and its 95 % percentile-bootstrap CI: `n_resamples` resamples
  (default 10,000) of the n differences with replacement, drawn from
  ``numpy.random.default_rng(seed)`` (default seed 0) as one (n_resamples, n) index
  array, the CI the 2.5th and 97.5th percentiles of the resampled means (numpy's linear
  interpolation). This is what ``scipy.stats.bootstrap(method="percentile")`` computes;
  tests/test_statistics.py checks the two agree;
- the two-sided Wilcoxon signed-rank p-value of ``scipy.stats.wilcoxon`` (zero
  differences dropped, scipy's default "wilcox"; exact for small n without ties). All
  differences zero: p = 1;
- a power estimate: the number of pairs a paired test at two-sided alpha = 0.05 needs to
  detect, with power 0.8, a mean difference of `effect` (default 10 %) of the pair's mean
  metric, given the measured SD of the differences:
  n = (pi / 3) * ((z_0.975 + z_0.8) * sd_d / delta)^2, the normal-approximation sample
  size of the paired t-test divided by the Wilcoxon test's asymptotic relative efficiency
  under normal differences (3 / pi), and at least 6 (below 6 pairs the exact two-sided
  test cannot reach p < 0.05: its smallest p is 2 / 2^n). It is an approximation from
  our own measured SDs: with few pairs the t-distribution needs one or two pairs more.

A pair where either trial failed or has a non-finite metric is left out; the caller
decides which trials count (the AR10 bench leaves out trials that dropped the object,
whose RMSE covers a shorter round).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import numpy as np
from scipy import stats

from hapticsim.bench.report import format_table

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "PairedComparison",
    "bootstrap_mean_ci",
    "case_key",
    "compare",
    "compare_controllers",
    "format_comparisons",
    "pairs_needed",
    "power_summary",
    "seeds_for_effect",
    "paired_table",
    "wilcoxon_p",
]

#: Default bootstrap resamples and seed (documented in the module docstring).
BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 0
#: Significance level and power of the comparisons and of the power estimate.
ALPHA = 0.05
POWER = 0.8
#: Fewest pairs at which the exact two-sided Wilcoxon test can reach p < 0.05 (2 / 2^6).
MIN_WILCOXON_PAIRS = 6


def bootstrap_mean_ci(values: Sequence[float], confidence: float = 0.95, n_resamples: int = BOOTSTRAP_RESAMPLES,
                      seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile-bootstrap CI of the mean of `values` (see the module docstring).

    One value gives (value, value); no values give (nan, nan).
    """
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"values must be one-dimensional, got shape {x.shape}")
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if x.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, (n_resamples, x.size))].mean(axis=-1)
    tail = (1.0 - confidence) / 2.0
    low, high = np.percentile(means, [100.0 * tail, 100.0 * (1.0 - tail)])
    return float(low), float(high)


def wilcoxon_p(differences: Sequence[float]) -> float:
    """Two-sided Wilcoxon signed-rank p-value of paired differences (scipy.stats.wilcoxon).

    All differences zero (identical controllers): 1.0; no differences: nan.
    """
    d = np.asarray(differences, dtype=np.float64)
    if d.size == 0:
        return math.nan
    if not np.any(d != 0.0):
        return 1.0
    return float(stats.wilcoxon(d, zero_method="wilcox", alternative="two-sided").pvalue)


def pairs_needed(sd_difference: float, delta: float, alpha: float = ALPHA, power: float = POWER) -> int:
    """Pairs a Wilcoxon signed-rank test needs to detect a mean difference `delta`.

    n = (pi / 3) ((z_{1 - alpha/2} + z_power) sd_d / delta)^2, rounded up (module docstring).
    """
    if not (delta > 0):
        raise ValueError(f"delta must be > 0, got {delta}")
    if not np.isfinite(sd_difference):
        return 0
    z = stats.norm.ppf(1.0 - alpha / 2.0) + stats.norm.ppf(power)
    return max(MIN_WILCOXON_PAIRS, math.ceil(math.pi / 3.0 * (z * sd_difference / delta) ** 2))


@dataclass(frozen=True)
class PairedComparison:
    """A minus B over the pairs they share.

    Attributes:
        a, b: controller names; differences are a - b.
        n: number of pairs.
        mean_a, mean_b: means of the metric over the pairs.
        mean_diff: mean of a - b; ci_low, ci_high: its bootstrap CI.
        sd_diff: SD of the differences (ddof 1; nan for one pair).
        p_value: two-sided Wilcoxon signed-rank p.
        pairs_for_effect: pairs needed to detect `effect` x the pair's mean (see
            `pairs_needed`), 0 where sd_diff is unknown.
        effect: the relative difference the power estimate is for (0.1 = 10 %).
    """

    a: str
    b: str
    n: int
    mean_a: float
    mean_b: float
    mean_diff: float
    ci_low: float
    ci_high: float
    sd_diff: float
    p_value: float
    pairs_for_effect: int
    effect: float

    @property
    def relative_diff(self) -> float:
        """Mean difference as a fraction of B's mean."""
        return self.mean_diff / self.mean_b if self.mean_b else math.nan

    @property
    def significant(self) -> bool:
        """p < 0.05 (two-sided)."""
        return bool(self.p_value < ALPHA)


def compare(a: str, b: str, values_a: Sequence[float], values_b: Sequence[float], effect: float = 0.1,
            n_resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED) -> PairedComparison:
    """`PairedComparison` of two aligned arrays of paired values."""
    va, vb = np.asarray(values_a, dtype=np.float64), np.asarray(values_b, dtype=np.float64)
    if va.shape != vb.shape or va.ndim != 1:
        raise ValueError(f"paired values must be aligned 1-D arrays, got {va.shape} and {vb.shape}")
    d = va - vb
    low, high = bootstrap_mean_ci(d, n_resamples=n_resamples, seed=seed)
    sd = float(np.std(d, ddof=1)) if d.size > 1 else math.nan
    scale = 0.5 * (float(va.mean()) + float(vb.mean())) if d.size else math.nan
    needed = pairs_needed(sd, effect * abs(scale)) if d.size > 1 and scale else 0
    return PairedComparison(a, b, int(d.size), float(va.mean()) if d.size else math.nan,
                            float(vb.mean()) if d.size else math.nan, float(d.mean()) if d.size else math.nan,
                            low, high, sd, wilcoxon_p(d), needed, effect)


def case_key(record: dict[str, Any]) -> str:
    """A record's case as canonical JSON: tuples and lists alike (records read back from a
    results file hold lists where freshly run ones hold tuples)."""
    return json.dumps(record.get("case", {}), sort_keys=True, default=str)


def _pair_key(record: dict[str, Any]) -> Hashable:
    return (case_key(record), record.get("seed"))


def compare_controllers(records: Iterable[dict[str, Any]], metric: str,
                        keep: Callable[[dict[str, Any]], bool] = lambda r: True,
                        controllers: Sequence[str] | None = None, effect: float = 0.1,
                        pair_key: Callable[[dict[str, Any]], Hashable] = _pair_key) -> list[PairedComparison]:
    """Every pair of controllers (in first-seen order), paired by (case, seed).

    Only records with status ok, `keep(record)` true and a finite `metric` take part; a
    pair counts where both controllers have such a record.
    """
    values: dict[str, dict[Hashable, float]] = {}
    for record in records:
        if record.get("status") != "ok" or not keep(record):
            continue
        value = record["metrics"].get(metric, math.nan)
        if value is None or not np.isfinite(value):
            continue
        values.setdefault(record["controller"], {})[pair_key(record)] = float(value)
    names = list(controllers) if controllers is not None else list(values)
    out = []
    for a, b in combinations([n for n in names if n in values], 2):
        shared = [k for k in values[a] if k in values[b]]
        out.append(compare(a, b, [values[a][k] for k in shared], [values[b][k] for k in shared], effect))
    return out


def seeds_for_effect(comparisons: Sequence[PairedComparison], n_cells: int) -> int:
    """Seeds per cell so that every pair in `comparisons` reaches its `pairs_for_effect`.

    Each seed adds `n_cells` pairs (one per object/user/... cell); 0 when unknown.
    """
    needed = max((c.pairs_for_effect for c in comparisons), default=0)
    return math.ceil(needed / n_cells) if needed and n_cells > 0 else 0


def power_summary(comparisons: Sequence[PairedComparison], n_cells: int, seeds_run: int, cell: str = "cell",
                  labels: Sequence[str] | None = None) -> str:
    """One paragraph: which pairs this run's seeds can resolve to 10 %, and what the rest need.

    With `n_cells` cells per seed, pair A - B is covered when `seeds_run` x `n_cells` >=
    its `pairs_for_effect`; the others are listed with the seeds per cell they need.
    `labels` name the comparisons (default "A - B").
    """
    names = list(labels) if labels is not None else [f"{c.a} - {c.b}" for c in comparisons]
    known = [(name, c) for name, c in zip(names, comparisons) if c.pairs_for_effect]
    if not known or n_cells <= 0:
        return ""
    effect = f"{known[0][1].effect:.0%}"
    have = seeds_run * n_cells
    covered = [name for name, c in known if c.pairs_for_effect <= have]
    short = [f"{name} {math.ceil(c.pairs_for_effect / n_cells)}" for name, c in known if c.pairs_for_effect > have]
    text = (f"Power (a {effect} difference of the pair's mean, power 0.8, two-sided p < 0.05, from the measured SD "
            f"of the paired differences): {seeds_run} seed(s) x {n_cells} {cell}(s) = {have} pairs resolve "
            f"{len(covered)} of {len(known)} pairs" + (f" ({', '.join(covered)})" if covered else ""))
    if short:
        text += f"; seeds per {cell} the others need: {', '.join(short)}"
    return text + "."


def _p(p: float) -> str:
    if not np.isfinite(p):
        return "-"
    return f"{p:.2g}" if p >= 1e-4 else "<1e-4"


def paired_table(comparisons: Sequence[PairedComparison], unit: str, digits: int = 4,
                 extra: Sequence[tuple[str, Sequence[str]]] = ()) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a comparison table; `extra` = leading (column, values) pairs."""
    header = [name for name, _ in extra] + [
        "A - B", "pairs", "mean A", "mean B", f"mean diff [{unit}] (95 % CI)", "diff / B", "Wilcoxon p",
        "significant", f"pairs for {comparisons[0].effect:.0%}" if comparisons else "pairs for 10%"]
    rows = []
    for i, c in enumerate(comparisons):
        lead = [values[i] for _, values in extra]
        if c.n == 0:
            rows.append(lead + [f"{c.a} - {c.b}", "0"] + ["-"] * 7)
            continue
        rows.append(lead + [
            f"{c.a} - {c.b}", str(c.n), f"{c.mean_a:.{digits}f}", f"{c.mean_b:.{digits}f}",
            f"{c.mean_diff:+.{digits}f} ({c.ci_low:+.{digits}f}, {c.ci_high:+.{digits}f})",
            f"{c.relative_diff:+.0%}" if np.isfinite(c.relative_diff) else "-", _p(c.p_value),
            "yes" if c.significant else "no", str(c.pairs_for_effect) if c.pairs_for_effect else "-"])
    return header, rows


def format_comparisons(comparisons: Sequence[PairedComparison], unit: str, title: str, digits: int = 4,
                       extra: Sequence[tuple[str, Sequence[str]]] = ()) -> str:
    """A titled comparison table (`paired_table`), or the title and 'no pairs'."""
    if not comparisons:
        return f"{title}\n(no pairs of controllers with shared trials)"
    header, rows = paired_table(comparisons, unit, digits, extra)
    return format_table(header, rows, title=title)
