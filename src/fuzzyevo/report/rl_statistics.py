"""Statistics of runs as the reinforcement-learning field reports them.

The aggregate, its uncertainty and the comparisons follow rliable's practice (Agarwal
et al. 2021, "Deep reinforcement learning at the edge of the statistical precipice"):
the interquartile mean (IQM) with a stratified bootstrap interval, performance
profiles, and the probability of improvement. Time to an effective controller is a
Kaplan-Meier survival curve (Kaplan and Meier 1958), so that runs that never get
there count as censored rather than dropping out.

Everything here is numpy and scipy, whatever is installed: rliable's bootstrap
(``rliable.library``) imports ``arch``, which fails with pandas 3, and lifelines pins
pandas below 3; so the code does not depend on either, and
``tests/unit/report/test_rl_statistics.py`` holds each estimator to their definitions
(and to the libraries themselves where they import).

Scores of one method are given by task (a stratum): a ``(runs x tasks)`` matrix as
rliable takes it, or a mapping from a task's name to its runs' scores (tasks may then
have different numbers of runs). Every random draw comes from the
:class:`numpy.random.Generator` passed in: nothing reads a global seed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

#: One method's scores by task: ``(runs x tasks)``, or task name -> that task's runs.
TaskScores = Mapping[str, ArrayLike] | np.ndarray
#: A statistic of the strata, vectorised: each stratum is ``(..., runs)`` (bootstrap
#: resamples on the leading axes), and the result has those leading axes (and maybe
#: one more, such as a profile's thresholds).
Statistic = Callable[[Sequence[np.ndarray]], np.ndarray]


@dataclass(frozen=True)
class Interval:
    """A point estimate and its percentile bootstrap interval."""

    point: float
    low: float
    high: float


@dataclass(frozen=True)
class Profile:
    """A performance profile: at each ``tau``, the fraction of runs scoring above it,
    and the pointwise percentile bootstrap interval."""

    taus: np.ndarray
    fraction: np.ndarray
    low: np.ndarray
    high: np.ndarray


def strata(scores: TaskScores) -> tuple[np.ndarray, ...]:
    """The scores of each task as 1D float arrays: a matrix's columns, or the mapping's
    values in its order. A task with no runs is an error (it has nothing to resample)."""
    if isinstance(scores, Mapping):
        out = tuple(np.asarray(v, dtype=float).ravel() for v in scores.values())
    else:
        matrix = np.asarray(scores, dtype=float)
        if matrix.ndim == 1:  # one task
            matrix = matrix[:, None]
        if matrix.ndim != 2:
            raise ValueError(f"scores must be (runs x tasks), not of shape {matrix.shape}")
        out = tuple(matrix[:, t] for t in range(matrix.shape[1]))
    if not out or any(s.size == 0 for s in out):
        raise ValueError("every task needs at least one run")
    return out


def iqm(scores: ArrayLike | TaskScores) -> float:
    """The interquartile mean of all the runs of all the tasks, pooled.

    With the ``n`` scores sorted, ``k = floor(n / 4)`` are dropped at each end and the
    rest averaged: ``IQM = mean(x_(k+1), ..., x_(n-k))``. This is
    ``scipy.stats.trim_mean(x, 0.25)`` and rliable's ``aggregate_iqm``. A plain
    sequence of numbers is one task's runs.
    """
    if isinstance(scores, Mapping):
        return float(pooled_iqm(strata(scores)))
    x = np.asarray(scores, dtype=float).ravel()
    if x.size == 0:
        return float("nan")
    return float(stats.trim_mean(x, 0.25))


def pooled_iqm(per_task: Sequence[np.ndarray]) -> np.ndarray:
    """The IQM of the strata pooled, over the last axis (the :data:`Statistic` form)."""
    return np.asarray(stats.trim_mean(np.concatenate(per_task, axis=-1), 0.25, axis=-1))


def _resample(per_task: Sequence[np.ndarray], reps: int, rng: np.random.Generator) -> list:
    """``reps`` stratified resamples: within each task, its ``n`` runs drawn ``n`` times
    with replacement, independently of the other tasks (rliable's
    ``StratifiedBootstrap`` without task resampling). Each result is ``(reps, n)``."""
    return [s[rng.integers(0, s.size, size=(reps, s.size))] for s in per_task]


def _percentiles(samples: np.ndarray, confidence: float) -> tuple[np.ndarray, np.ndarray]:
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), not {confidence}")
    tail = (1 - confidence) / 2
    low, high = np.quantile(samples, [tail, 1 - tail], axis=0)
    return low, high


def stratified_bootstrap_ci(
    scores_by_task: TaskScores,
    statistic: Statistic = pooled_iqm,
    *,
    rng: np.random.Generator,
    reps: int = 10_000,
    confidence: float = 0.95,
) -> Interval:
    """``statistic`` of the scores and its stratified percentile bootstrap interval.

    Each of ``reps`` resamples draws, within every task independently, as many runs as
    the task has, with replacement (tasks are never resampled: they are fixed, the runs
    are the random part). The interval is the ``(1 - c) / 2`` and ``(1 + c) / 2``
    quantiles of the resampled statistic (numpy's linear interpolation), ``c`` the
    confidence. The default statistic is the pooled IQM.
    """
    per_task = strata(scores_by_task)
    point = float(statistic([s[None, :] for s in per_task])[0])
    samples = statistic(_resample(per_task, reps, rng))
    low, high = _percentiles(samples, confidence)
    return Interval(point, float(low), float(high))


def _fraction_above(per_task: Sequence[np.ndarray], taus: np.ndarray) -> np.ndarray:
    """The fraction of all runs (pooled over the tasks) scoring strictly above each tau:
    ``(..., runs) -> (..., taus)``."""
    pooled = np.concatenate(per_task, axis=-1)
    return (pooled[..., None] > taus).mean(axis=-2)


def performance_profile(
    scores: TaskScores,
    taus: ArrayLike,
    *,
    rng: np.random.Generator,
    reps: int = 2_000,
    confidence: float = 0.95,
) -> Profile:
    """The run-score distribution: ``F(tau) = (1 / N) sum_i [x_i > tau]`` over all ``N``
    runs of all tasks (rliable's ``run_score_deviation``, its default profile; with
    unequal runs per task, a task weighs by its runs), with a pointwise stratified
    bootstrap interval at each tau (``reps`` as rliable's default, 2000)."""
    grid = np.asarray(taus, dtype=float).ravel()
    per_task = strata(scores)
    fraction = _fraction_above([s[None, :] for s in per_task], grid)[0]
    low, high = _percentiles(_fraction_above(_resample(per_task, reps, rng), grid), confidence)
    return Profile(grid, fraction, low, high)


def _task_names(x: TaskScores, y: TaskScores) -> tuple[tuple[np.ndarray, ...], ...]:
    """x's and y's strata in the same task order (by name for mappings)."""
    if isinstance(x, Mapping) and isinstance(y, Mapping):
        if set(x) != set(y):
            raise ValueError(f"x and y have different tasks: {sorted(x)} and {sorted(y)}")
        return strata(x), strata({task: y[task] for task in x})
    sx, sy = strata(x), strata(y)
    if len(sx) != len(sy):
        raise ValueError(f"x has {len(sx)} tasks and y {len(sy)}")
    return sx, sy


def _improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``U / (n m)`` over the last axis: U the Mann-Whitney statistic of x against y,
    ``U = sum_i R_i - n (n + 1) / 2``, R the ranks of x in x and y pooled (ties share
    their mean rank, which counts a tie one half)."""
    n, m = x.shape[-1], y.shape[-1]
    ranks = stats.rankdata(np.concatenate([x, y], axis=-1), axis=-1)
    u = ranks[..., :n].sum(axis=-1) - n * (n + 1) / 2
    return np.asarray(u / (n * m))


def probability_of_improvement(
    x: TaskScores,
    y: TaskScores,
    *,
    rng: np.random.Generator,
    reps: int = 10_000,
    confidence: float = 0.95,
) -> Interval:
    """The probability that a run of X scores above a run of Y, averaged over tasks.

    Per task ``t`` with runs ``x_1..x_n`` and ``y_1..y_m``:
    ``P_t = (1 / (n m)) sum_i sum_j ([x_i > y_j] + [x_i = y_j] / 2)``, the Mann-Whitney
    ``U / (n m)``; ``P(X > Y) = mean_t P_t`` (rliable's ``probability_of_improvement``).
    The interval resamples x's and y's runs independently within each task (rliable's
    ``StratifiedIndependentBootstrap``).
    """
    sx, sy = _task_names(x, y)

    def statistic(rx: Sequence[np.ndarray], ry: Sequence[np.ndarray]) -> np.ndarray:
        return np.mean([_improvement(a, b) for a, b in zip(rx, ry, strict=True)], axis=0)

    point = float(statistic([s[None, :] for s in sx], [s[None, :] for s in sy])[0])
    # x's draws first, then y's: the same generator state gives the same interval
    samples = statistic(_resample(sx, reps, rng), _resample(sy, reps, rng))
    low, high = _percentiles(samples, confidence)
    return Interval(point, float(low), float(high))


def improvement_matrix(
    methods: Mapping[str, TaskScores],
    *,
    rng: np.random.Generator,
    reps: int = 10_000,
    confidence: float = 0.95,
) -> dict[tuple[str, str], Interval]:
    """:func:`probability_of_improvement` of every ordered pair of distinct methods,
    keyed ``(x, y)``; each pair draws from ``rng`` in the mapping's order."""
    return {
        (a, b): probability_of_improvement(
            methods[a], methods[b], rng=rng, reps=reps, confidence=confidence
        )
        for a in methods
        for b in methods
        if a != b
    }


@dataclass(frozen=True)
class Survival:
    """A Kaplan-Meier curve of the time to an event, with censoring.

    ``times`` are the distinct event times, ``survival[k]`` the estimate of
    ``S(t) = P(T > t)`` for ``times[k] <= t < times[k + 1]`` (1 before the first), and
    ``low``/``high`` its pointwise interval there. ``median`` is the first time with
    ``S <= 1/2``: ``inf`` when the curve never gets there (the median lies beyond the
    longest run, not reached, as lifelines reports it); ``median_low``/``median_high``
    bound it (``inf`` too when their band never reaches 1/2).
    """

    times: np.ndarray
    at_risk: np.ndarray
    events: np.ndarray
    survival: np.ndarray
    low: np.ndarray
    high: np.ndarray
    censored: np.ndarray  # the censored durations, sorted (for the curve's marks)
    median: float
    median_low: float
    median_high: float
    confidence: float

    def at(self, t: ArrayLike) -> np.ndarray:
        """``S`` at each of ``t`` (right-continuous: the step at an event time is in)."""
        index = np.searchsorted(self.times, np.asarray(t, dtype=float), side="right") - 1
        steps = np.r_[1.0, self.survival]  # 1 before the first event (or with none)
        return steps[index + 1]


#: ``S <= 1/2`` with this slack: S is a product of fractions, and a curve exactly at
#: one half must count as there whatever its rounding.
_HALF = 0.5 + 1e-12


def _first_at_or_below_half(times: np.ndarray, curve: np.ndarray) -> float:
    below = np.flatnonzero(curve <= _HALF)
    return float(times[below[0]]) if below.size else float("inf")


def kaplan_meier(durations: ArrayLike, observed: ArrayLike, confidence: float = 0.95) -> Survival:
    """The product-limit estimate of the survival of ``durations``.

    ``observed[i]`` is true when run i reached the event at ``durations[i]`` and false
    when it was censored there (it stopped without reaching it). At each distinct
    event time ``t_k``, ``n_k`` runs are at risk (duration ``>= t_k``: a run censored
    at ``t_k`` is still at risk there) and ``d_k`` have the event;
    ``S(t) = prod_{t_k <= t} (1 - d_k / n_k)``.

    The pointwise interval is the log-log one on Greenwood's variance (lifelines'
    default, and scipy's ``method="log-log"``): with
    ``V = sum_{t_k <= t} d_k / (n_k (n_k - d_k))`` and ``z`` the normal quantile,
    ``S^exp(z sqrt(V) / log S)`` to ``S^exp(-z sqrt(V) / log S)``; ``[0, 0]`` where
    ``S = 0``. The median's interval inverts that band (Brookmeyer and Crowley's
    construction on the log-log band, as lifelines' ``median_survival_times`` of the
    interval and R's ``survfit`` do): its low end is the first time the band's low
    edge is at or below 1/2, its high end the first time the high edge is.
    """
    t = np.asarray(durations, dtype=float).ravel()
    hit = np.asarray(observed, dtype=bool).ravel()
    if t.size == 0 or t.shape != hit.shape:
        raise ValueError("durations and observed must be non-empty and of the same length")
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ValueError("durations must be finite and non-negative")
    times, events = np.unique(t[hit], return_counts=True)
    at_risk = np.array([np.count_nonzero(t >= time) for time in times], dtype=int)
    survival = np.cumprod(1.0 - events / at_risk)
    with np.errstate(divide="ignore", invalid="ignore"):
        greenwood = np.cumsum(events / (at_risk * (at_risk - events)))
        z = float(stats.norm.ppf(0.5 + confidence / 2))
        spread = z * np.sqrt(greenwood) / np.log(survival)  # negative: log S < 0
        low = survival ** np.exp(-spread)
        high = survival ** np.exp(spread)
    # S = 0 once the last runs at risk all had the event: nothing is left uncertain
    low = np.where(survival > 0, low, 0.0)
    high = np.where(survival > 0, high, 0.0)
    return Survival(
        times=times,
        at_risk=at_risk,
        events=events,
        survival=survival,
        low=low,
        high=high,
        censored=np.sort(t[~hit]),
        median=_first_at_or_below_half(times, survival),
        median_low=_first_at_or_below_half(times, low),
        median_high=_first_at_or_below_half(times, high),
        confidence=confidence,
    )
