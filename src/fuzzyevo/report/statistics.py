"""The report's statistics, as small pure functions over arrays (tests use them directly).

Tests of significance come from scipy; Holm's correction, Vargha and Delaney's A12 and
the two one-sided tests of equivalence are a few lines each, written here and checked
against slow references, scipy or a hand computation. Each docstring gives the formula.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats

from fuzzyevo.report import rl_statistics

#: The paper's "effective" level is about 140; 130 leaves room for noise.
EFFECTIVE = 130.0
ALPHA = 0.05
Alternative = Literal["two-sided", "greater", "less"]
#: What the tests take: a list or an array of numbers.
Values = Sequence[float] | np.ndarray
#: A test episode reaches the goal when its fitness is at least this: +150 for the goal
#: less the dense per-step costs (a timeout scores at most 0, a collision at most -150).
#: The same level as the report's tables (``markdown.GOAL_LEVEL``).
GOAL_LEVEL = 100.0


@dataclass(frozen=True)
class Summary:
    count: int
    mean: float
    sd: float  # sample standard deviation (n - 1)
    median: float

    @classmethod
    def of(cls, values: Sequence[float]) -> Summary:
        x = np.asarray(values, dtype=float)
        if x.size == 0:
            return cls(0, float("nan"), float("nan"), float("nan"))
        sd = float(np.std(x, ddof=1)) if x.size > 1 else 0.0
        return cls(int(x.size), float(np.mean(x)), sd, float(np.median(x)))


def interquartile_range(values: Values) -> float:
    """``q75 - q25``, numpy's percentiles (linear interpolation between order
    statistics); NaN for no values."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return float("nan")
    low, high = np.percentile(x, [25, 75])
    return float(high - low)


def mean_band(curves: np.ndarray, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Mean over runs (rows) per generation and the half-width of its confidence
    interval, ``t(1 - (1 - c) / 2, n - 1) * s / sqrt(n)``; zero width for one run."""
    curves = np.asarray(curves, dtype=float)
    mean = curves.mean(axis=0)
    n = curves.shape[0]
    if n < 2:
        return mean, np.zeros_like(mean)
    half = stats.t.ppf(0.5 + confidence / 2, n - 1) * curves.std(axis=0, ddof=1) / np.sqrt(n)
    return mean, half


def a12(x: Sequence[float], y: Sequence[float]) -> float:
    """Vargha and Delaney's A12: P(X > Y) + P(X = Y) / 2 over all pairs; 0.5 means no
    effect, 0.71 and above is conventionally "large" (0.29 and below, in reverse)."""
    column = np.asarray(x, dtype=float)[:, None]
    row = np.asarray(y, dtype=float)[None, :]
    if column.size == 0 or row.size == 0:
        return float("nan")
    return float(np.mean((column > row) + 0.5 * (column == row)))


def a12_magnitude(value: float) -> str:
    """Vargha and Delaney's thresholds on |A12 - 0.5|: 0.06, 0.14, 0.21."""
    distance = abs(value - 0.5)
    if distance < 0.06:
        return "negligible"
    if distance < 0.14:
        return "small"
    if distance < 0.21:
        return "medium"
    return "large"


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values: sort ascending, multiply the k-th smallest
    (k from 0) by ``m - k``, make the sequence non-decreasing, cap at 1."""
    p = np.asarray(p_values, dtype=float)
    m = p.size
    order = np.argsort(p, kind="stable")
    adjusted = np.empty(m)
    running = 0.0
    for rank, index in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[index]))
        adjusted[index] = running
    return adjusted


def kruskal(groups: Sequence[Sequence[float]]) -> tuple[float, float]:
    """Kruskal-Wallis H and p across groups; ``(0, 1)`` when every value is equal."""
    arrays = [np.asarray(g, dtype=float) for g in groups if len(g)]
    if len(arrays) < 2:
        return float("nan"), float("nan")
    if np.ptp(np.concatenate(arrays)) == 0:
        return 0.0, 1.0
    result = stats.kruskal(*arrays)
    return float(result.statistic), float(result.pvalue)


def mann_whitney(
    x: Values, y: Values, alternative: Alternative = "two-sided"
) -> tuple[float, float]:
    """Mann-Whitney U of x against y and its p (two-sided, or "greater": x tends to be
    larger); ``(n*m/2, 1)`` if all values are equal."""
    xs = np.asarray(x, dtype=float)
    ys = np.asarray(y, dtype=float)
    if xs.size == 0 or ys.size == 0:
        return float("nan"), float("nan")
    if np.ptp(np.concatenate([xs, ys])) == 0:
        return xs.size * ys.size / 2, 1.0
    result = stats.mannwhitneyu(xs, ys, alternative=alternative)
    return float(result.statistic), float(result.pvalue)


def first_reaching(curve: np.ndarray, level: float = EFFECTIVE) -> int | None:
    """The first generation (from 0) at which ``curve`` is at least ``level``."""
    hits = np.flatnonzero(np.asarray(curve) >= level)
    return int(hits[0]) if hits.size else None


def share_at_least(values: Sequence[float], level: float = EFFECTIVE) -> float:
    x = np.asarray(values, dtype=float)
    return float(np.mean(x >= level)) if x.size else float("nan")


@dataclass(frozen=True)
class Comparison:
    """One group against a baseline: Mann-Whitney U and p, Holm's p over the groups
    compared together, and A12 (the probability that the group beats the baseline)."""

    name: str
    u: float
    p: float
    p_holm: float
    a12: float


def against_baseline(
    groups: dict[str, Sequence[float]], baseline: Sequence[float]
) -> list[Comparison]:
    tests = [mann_whitney(values, baseline) for values in groups.values()]
    adjusted: np.ndarray | list[float] = holm([p for _, p in tests]) if tests else []
    return [
        Comparison(name, u, p, float(q), a12(values, baseline))
        for (name, values), (u, p), q in zip(groups.items(), tests, adjusted, strict=True)
    ]


@dataclass(frozen=True)
class Paired:
    """A Wilcoxon signed-rank test of the paired differences ``x - y``."""

    pairs: int  # all pairs
    n: int  # pairs with a nonzero difference, the ones the test ranks
    w_plus: float  # the sum of the ranks of |d| over the positive differences
    p: float
    rank_biserial: float  # (W+ - W-) / (W+ + W-): +1 when every nonzero d is positive
    median_difference: float  # over all pairs, zeros included


def wilcoxon_paired(x: Values, y: Values, alternative: Alternative = "two-sided") -> Paired:
    """Wilcoxon's signed-rank test of ``d = x - y`` (x and y paired by position).

    Pairs with ``d = 0`` are dropped (Wilcoxon's zero method); the remaining ``n`` are
    ranked by ``|d|``, ties sharing their mean rank, and ``W+`` is the sum of the ranks
    of the positive differences. Under H0 (d symmetric about 0) ``E[W+] = n(n+1)/4`` and
    ``Var[W+] = n(n+1)(2n+1)/24 - sum(t^3 - t)/48`` over groups of ``t`` tied ranks. The
    p-value comes from the exact null distribution when ``n <= 50`` and nothing is tied,
    else from the normal approximation ``z = (W+ - E) / sqrt(Var)`` without continuity
    correction (chosen here, not by scipy's "auto", so the method is the one stated).
    ``alternative="greater"``: x tends to exceed y. No nonzero difference: p = 1.
    The effect size is the matched-pairs rank-biserial correlation (Kerby 2014),
    ``r = (W+ - W-) / (n(n+1)/2)``.
    """
    d = np.asarray(x, dtype=float) - np.asarray(y, dtype=float)
    if d.size == 0:
        return Paired(0, 0, float("nan"), float("nan"), float("nan"), float("nan"))
    median = float(np.median(d))
    nonzero = d[d != 0]
    n = int(nonzero.size)
    if n == 0:
        return Paired(int(d.size), 0, 0.0, 1.0, 0.0, median)
    ranks = stats.rankdata(np.abs(nonzero))
    w_plus = float(ranks[nonzero > 0].sum())
    total = n * (n + 1) / 2
    groups = np.unique(np.abs(nonzero), return_counts=True)[1]
    if n <= 50 and groups.max() == 1:
        p = float(stats.wilcoxon(nonzero, alternative=alternative, method="exact").pvalue)
    else:
        variance = n * (n + 1) * (2 * n + 1) / 24 - float(np.sum(groups**3 - groups)) / 48
        z = (w_plus - total / 2) / np.sqrt(variance)
        if alternative == "greater":
            p = float(stats.norm.sf(z))
        elif alternative == "less":
            p = float(stats.norm.cdf(z))
        else:
            p = float(min(1.0, 2 * stats.norm.sf(abs(z))))
    return Paired(int(d.size), n, w_plus, p, (2 * w_plus - total) / total, median)


@dataclass(frozen=True)
class Equivalence:
    """Two one-sided tests (TOST) that the mean paired difference lies within a margin."""

    n: int
    mean_difference: float
    low: float  # the (1 - 2 alpha) confidence interval of the mean difference
    high: float
    margin: float
    p: float  # the larger of the two one-sided p-values

    @property
    def equivalent(self) -> bool:
        return bool(self.p < ALPHA)


def tost_paired(x: Values, y: Values, margin: float, alpha: float = ALPHA) -> Equivalence:
    """Schuirmann's two one-sided paired t tests of ``|mean(x - y)| < margin``.

    With ``d = x - y``, mean ``m``, sample sd ``s`` and ``se = s / sqrt(n)``:
    ``p_low = P(T >= (m + margin) / se)`` tests H0 ``mean <= -margin``,
    ``p_high = P(T <= (m - margin) / se)`` tests H0 ``mean >= margin``, T Student's t
    with ``n - 1`` degrees of freedom; ``p = max(p_low, p_high)``. Equivalence at
    ``alpha`` (``p < alpha``) is the same as the ``1 - 2 alpha`` interval
    ``m -+ t(1 - alpha, n - 1) se`` lying inside ``(-margin, margin)``. When every
    difference is the same (se = 0), p is 0 inside the margin and 1 outside.
    """
    d = np.asarray(x, dtype=float) - np.asarray(y, dtype=float)
    n = int(d.size)
    if n < 2:
        nan = float("nan")
        return Equivalence(n, float(d.mean()) if n else nan, nan, nan, margin, nan)
    m = float(d.mean())
    se = float(d.std(ddof=1) / np.sqrt(n))
    if se == 0:
        return Equivalence(n, m, m, m, margin, 0.0 if abs(m) < margin else 1.0)
    p_low = float(stats.t.sf((m + margin) / se, n - 1))
    p_high = float(stats.t.cdf((m - margin) / se, n - 1))
    half = float(stats.t.ppf(1 - alpha, n - 1)) * se
    return Equivalence(n, m, m - half, m + half, margin, max(p_low, p_high))


def fisher_exact(
    hits_a: int, n_a: int, hits_b: int, n_b: int, alternative: Alternative = "greater"
) -> tuple[float, float]:
    """Fisher's exact test of the table ``[[hits_a, n_a - hits_a], [hits_b, n_b - hits_b]]``:
    the sample odds ratio and p. With the margins fixed, ``hits_a`` is hypergeometric
    (``N = n_a + n_b`` items, ``K = hits_a + hits_b`` hits, ``n_a`` drawn); "greater"
    (a's share is the larger) sums ``P(X >= hits_a)``, "two-sided" the probabilities of
    the tables no more likely than the one seen."""
    if n_a == 0 or n_b == 0:
        return float("nan"), float("nan")
    table = np.array([[hits_a, n_a - hits_a], [hits_b, n_b - hits_b]])
    result = stats.fisher_exact(table, alternative=alternative)
    return float(result.statistic), float(result.pvalue)


def iqm(values: Values) -> float:
    """The interquartile mean: the mean of the values left after dropping the lowest
    and the highest ``floor(n / 4)`` (scipy's ``trim_mean(x, 0.25)``; Agarwal et al.
    2021, rliable's aggregate). One definition: :func:`fuzzyevo.report.rl_statistics.iqm`."""
    return rl_statistics.iqm(values)


def stratified_bootstrap(
    strata: Sequence[Values],
    statistic: rl_statistics.Statistic = rl_statistics.pooled_iqm,
    rng: np.random.Generator | None = None,
    resamples: int = 10_000,
    confidence: float = 0.95,
) -> tuple[float, float, float]:
    """``statistic`` of all the values pooled, and its percentile bootstrap confidence
    interval, resampling with replacement within each stratum (a task: each keeps its
    number of runs, as rliable does). Returns (point, low, high); the estimator is
    :func:`fuzzyevo.report.rl_statistics.stratified_bootstrap_ci`, ``statistic`` in its
    vectorised form."""
    rng = rng if rng is not None else np.random.default_rng(0)
    by_task = {str(k): np.asarray(s, dtype=float) for k, s in enumerate(strata)}
    found = rl_statistics.stratified_bootstrap_ci(
        by_task, statistic, rng=rng, reps=resamples, confidence=confidence
    )
    return found.point, found.low, found.high
