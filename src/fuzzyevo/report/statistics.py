"""The report's statistics, as small pure functions over arrays (tests use them directly).

Tests of significance come from scipy; Holm's correction and Vargha and Delaney's
A12 are a few lines each, written here and checked against slow references.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: The paper's "effective" level is about 140; 130 leaves room for noise.
EFFECTIVE = 130.0
ALPHA = 0.05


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


def mann_whitney(x: Sequence[float], y: Sequence[float]) -> tuple[float, float]:
    """Two-sided Mann-Whitney U of x against y and its p; ``(n*m/2, 1)`` if all equal."""
    xs = np.asarray(x, dtype=float)
    ys = np.asarray(y, dtype=float)
    if xs.size == 0 or ys.size == 0:
        return float("nan"), float("nan")
    if np.ptp(np.concatenate([xs, ys])) == 0:
        return xs.size * ys.size / 2, 1.0
    result = stats.mannwhitneyu(xs, ys, alternative="two-sided")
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
