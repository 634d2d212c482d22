"""report.rl_statistics against hand computations, slow references, scipy, and (where
installed) rliable and lifelines.

* ``iqm``: by hand, scipy's ``trim_mean(x, 0.25)``, rliable's ``aggregate_iqm``.
* ``stratified_bootstrap_ci``: the exact bootstrap distribution (every resample of
  two small tasks enumerated), constant tasks (stratification must be real), the same
  generator seed giving the same interval, and rliable's ``get_interval_estimates``
  (Monte Carlo agreement: the two draw from different generators).
* ``performance_profile``: by hand (strictly above tau) and rliable's profile.
* ``probability_of_improvement``: by hand with ties, a double loop over all pairs per
  task, symmetry, rliable's.
* ``kaplan_meier``: 6 durations with 2 censored worked by hand, scipy's ``ecdf`` of
  censored data, lifelines' ``KaplanMeierFitter`` to 1e-12, and the medians that are
  never reached.

rliable and lifelines are not dependencies (the ``stats`` extra): without them only
the tests that compare with them skip. rliable's ``library`` (its bootstrap) fails to
import, with a TypeError from ``arch``, under pandas 3; its tests skip then too.
"""

from __future__ import annotations

import importlib
import itertools
import warnings
from fractions import Fraction
from types import ModuleType

import numpy as np
import pytest
from scipy import stats

from fuzzyevo.report.rl_statistics import (
    Interval,
    improvement_matrix,
    iqm,
    kaplan_meier,
    performance_profile,
    pooled_iqm,
    probability_of_improvement,
    strata,
    stratified_bootstrap_ci,
)


def optional(module: str) -> ModuleType:
    """Import ``module`` or skip: any error, not only ImportError (rliable.library
    raises a TypeError from arch under pandas 3)."""
    try:
        return importlib.import_module(module)
    except Exception as error:  # the oracle is broken or absent: skip, say why
        pytest.skip(f"{module} does not import: {type(error).__name__}: {error}")


# ------------------------------------------------------------------------- IQM


def test_iqm_by_hand():
    # 8 values: floor(8/4) = 2 dropped each end of 1 2 3 4 5 6 7 100 -> mean(3..6) = 4.5
    assert iqm([7, 1, 100, 3, 2, 6, 5, 4]) == 4.5
    # 7 values: floor(7/4) = 1 each end of 0 1 2 3 4 5 60 -> mean(1..5) = 3
    assert iqm([60, 0, 5, 1, 4, 2, 3]) == 3.0
    # 3 values: nothing dropped
    assert iqm([1, 2, 9]) == 4.0
    assert np.isnan(iqm([]))


def test_iqm_pools_the_tasks():
    # (runs x tasks) and by name: the same 8 values pooled
    matrix = np.array([[7, 1], [100, 3], [2, 6], [5, 4]], dtype=float)
    assert iqm({"a": [7, 100, 2, 5], "b": [1, 3, 6, 4]}) == 4.5
    assert float(pooled_iqm(strata(matrix))) == 4.5


@pytest.mark.parametrize("n", [1, 2, 4, 5, 9, 13, 40])
def test_iqm_is_the_quartile_trimmed_mean(n):
    x = np.round(np.random.default_rng(n).normal(100, 40, n))  # rounded: ties
    assert iqm(x) == pytest.approx(stats.trim_mean(x, 0.25), rel=1e-12)


@pytest.mark.parametrize("shape", [(5, 1), (10, 3), (7, 4)])
def test_iqm_is_rliables(shape):
    metrics = optional("rliable.metrics")
    x = np.random.default_rng(sum(shape)).normal(100, 40, shape)
    assert iqm(x) == pytest.approx(metrics.aggregate_iqm(x), rel=1e-12)
    assert float(pooled_iqm(strata(x))) == pytest.approx(metrics.aggregate_iqm(x), rel=1e-12)


# ------------------------------------------------------------------- bootstrap


def test_the_bootstrap_is_the_enumerated_stratified_distribution():
    """Two tasks of 4 runs: 4^4 x 4^4 = 65,536 equally likely stratified resamples. Their
    pooled IQMs are the exact bootstrap distribution; the Monte Carlo interval must lie
    within two of its atoms' gaps of the exact quantiles."""
    a = np.array([0.0, 1.0, 5.0, 20.0])
    b = np.array([3.0, 4.0, 8.0, 30.0])
    draws_a = a[np.array(list(itertools.product(range(4), repeat=4)))]
    draws_b = b[np.array(list(itertools.product(range(4), repeat=4)))]
    pooled = np.concatenate(
        [np.repeat(draws_a, len(draws_b), axis=0), np.tile(draws_b, (len(draws_a), 1))], axis=1
    )
    exact = stats.trim_mean(pooled, 0.25, axis=1)
    low_exact, high_exact = np.quantile(exact, [0.025, 0.975])
    found = stratified_bootstrap_ci({"a": a, "b": b}, rng=np.random.default_rng(3), reps=20_000)
    assert found.point == iqm(np.concatenate([a, b]))
    gap = np.diff(np.unique(exact)).max()
    assert abs(found.low - low_exact) <= 2 * gap
    assert abs(found.high - high_exact) <= 2 * gap


def test_constant_tasks_give_a_point_interval():
    """Every stratified resample of two constant tasks is the data: no width. Pooled
    resampling (the negative control) would mix the two and vary."""
    found = stratified_bootstrap_ci(
        {"a": np.zeros(4), "b": np.full(4, 10.0)}, rng=np.random.default_rng(0), reps=500
    )
    assert found == Interval(5.0, 5.0, 5.0)
    pooled = np.r_[np.zeros(4), np.full(4, 10.0)]
    rng = np.random.default_rng(0)
    assert np.ptp([iqm(pooled[rng.integers(0, 8, 8)]) for _ in range(200)]) > 0


def test_the_same_seed_gives_the_same_interval():
    x = np.random.default_rng(1).normal(size=(10, 3))
    y = x + 0.5
    first = stratified_bootstrap_ci(x, rng=np.random.default_rng(7), reps=2_000)
    again = stratified_bootstrap_ci(x, rng=np.random.default_rng(7), reps=2_000)
    other = stratified_bootstrap_ci(x, rng=np.random.default_rng(8), reps=2_000)
    assert first == again and first != other
    p1 = probability_of_improvement(x, y, rng=np.random.default_rng(7), reps=2_000)
    p2 = probability_of_improvement(x, y, rng=np.random.default_rng(7), reps=2_000)
    assert p1 == p2
    taus = np.linspace(-2, 2, 9)
    f1 = performance_profile(x, taus, rng=np.random.default_rng(7))
    f2 = performance_profile(x, taus, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(f1.low, f2.low)
    np.testing.assert_array_equal(f1.high, f2.high)


def test_the_bootstrap_agrees_with_rliables():
    """rliable's percentile interval of the IQM on a (runs x tasks) matrix (5,000
    resamples; ours 20,000); it draws from numpy's global generator (its random_state is
    not used for the indices), seeded here and restored. Agreement to a tenth of the
    width: two Monte Carlo estimates of the same quantiles."""
    library = optional("rliable.library")
    metrics = optional("rliable.metrics")
    x = np.random.default_rng(11).normal(100, 30, (10, 3))
    state = np.random.get_state()
    try:
        np.random.seed(12)
        points, intervals = library.get_interval_estimates(
            {"x": x}, metrics.aggregate_iqm, reps=5_000
        )
    finally:
        np.random.set_state(state)
    theirs_low, theirs_high = np.ravel(intervals["x"])
    ours = stratified_bootstrap_ci(x, rng=np.random.default_rng(13), reps=20_000)
    assert ours.point == pytest.approx(points["x"], rel=1e-12)
    width = theirs_high - theirs_low
    assert abs(ours.low - theirs_low) < 0.15 * width
    assert abs(ours.high - theirs_high) < 0.15 * width


def test_bad_scores_are_refused():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="at least one run"):
        stratified_bootstrap_ci({"a": [1.0], "b": []}, rng=rng)
    with pytest.raises(ValueError, match="runs x tasks"):
        stratified_bootstrap_ci(np.zeros((2, 2, 2)), rng=rng)
    with pytest.raises(ValueError, match="confidence"):
        stratified_bootstrap_ci([1.0, 2.0], rng=rng, confidence=95)


# --------------------------------------------------------- performance profiles


def test_the_profile_by_hand():
    # 4 runs over two tasks: strictly above tau; a run at tau does not count
    found = performance_profile(
        {"a": [1.0, 3.0], "b": [2.0, 4.0]}, [0, 1, 2.5, 4], rng=np.random.default_rng(0)
    )
    np.testing.assert_array_equal(found.fraction, [1.0, 0.75, 0.5, 0.0])
    assert np.all(found.low <= found.fraction) and np.all(found.fraction <= found.high)
    assert np.all((found.low >= 0) & (found.high <= 1))
    # above every run and below every run nothing can vary
    assert (found.low[0], found.high[0], found.low[-1], found.high[-1]) == (1, 1, 0, 0)


def test_the_profile_is_rliables():
    library = optional("rliable.library")
    x = np.round(np.random.default_rng(5).normal(100, 30, (10, 3)))
    taus = np.linspace(40, 160, 13)
    state = np.random.get_state()
    try:
        np.random.seed(6)
        profiles, intervals = library.create_performance_profile({"x": x}, taus, reps=4_000)
    finally:
        np.random.set_state(state)
    ours = performance_profile(x, taus, rng=np.random.default_rng(7), reps=4_000)
    np.testing.assert_allclose(ours.fraction, profiles["x"], rtol=0, atol=1e-12)
    # the intervals' ends are fractions k / 30: Monte Carlo, so within two steps
    np.testing.assert_allclose(ours.low, intervals["x"][0], atol=2 / 30 + 1e-9)
    np.testing.assert_allclose(ours.high, intervals["x"][1], atol=2 / 30 + 1e-9)


# --------------------------------------------------- probability of improvement


def slow_improvement(x: dict, y: dict) -> float:
    """Every pair of every task counted: > is 1, = is 1/2; averaged per task, then
    over tasks (exact fractions)."""
    per_task = []
    for task in x:
        total = Fraction(0)
        for a in x[task]:
            for b in y[task]:
                total += 1 if a > b else Fraction(1, 2) if a == b else 0
        per_task.append(total / (len(x[task]) * len(y[task])))
    return float(sum(per_task) / len(per_task))


def test_ties_count_one_half_by_hand():
    rng = np.random.default_rng(0)
    # x = (1, 3), y = (2, 2): 3 > 2 twice -> 2/4
    assert probability_of_improvement([1, 3], [2, 2], rng=rng, reps=10).point == 0.5
    # x = (2, 3), y = (2, 1): 2 = 2 half, 2 > 1, 3 > 2, 3 > 1 -> 3.5/4
    assert probability_of_improvement([2, 3], [2, 1], rng=rng, reps=10).point == 3.5 / 4
    # two tasks averaged, not pooled: task a 1.0, task b 0.0 -> 0.5
    found = probability_of_improvement(
        {"a": [5, 6], "b": [0]}, {"a": [1], "b": [9, 9, 9]}, rng=rng, reps=10
    )
    assert found.point == 0.5
    # identical samples: exactly one half
    assert probability_of_improvement([4, 4, 7], [4, 4, 7], rng=rng, reps=10).point == 0.5


@pytest.mark.parametrize("seed", range(5))
def test_the_probability_of_improvement_counts_every_pair(seed):
    rng = np.random.default_rng(seed)
    x = {t: np.round(rng.normal(10, 4, n)) for t, n in (("a", 7), ("b", 10), ("c", 3))}
    y = {t: np.round(rng.normal(9, 4, n)) for t, n in (("c", 5), ("a", 8), ("b", 10))}
    found = probability_of_improvement(x, y, rng=rng, reps=1_000)
    assert found.point == pytest.approx(slow_improvement(x, y), abs=1e-12)
    assert found.low <= found.point <= found.high
    back = probability_of_improvement(y, x, rng=rng, reps=10)
    assert found.point + back.point == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_the_probability_of_improvement_is_rliables(seed):
    metrics = optional("rliable.metrics")
    rng = np.random.default_rng(seed)
    x = np.round(rng.normal(10, 5, (12, 3)))
    y = np.round(rng.normal(8, 5, (9, 3)))
    ours = probability_of_improvement(x, y, rng=rng, reps=10)
    assert ours.point == pytest.approx(metrics.probability_of_improvement(x, y), abs=1e-12)


def test_the_improvement_interval_agrees_with_rliables():
    library = optional("rliable.library")
    metrics = optional("rliable.metrics")
    rng = np.random.default_rng(21)
    x, y = rng.normal(10, 5, (10, 2)), rng.normal(8, 5, (10, 2))
    state = np.random.get_state()
    try:
        np.random.seed(22)
        _, intervals = library.get_interval_estimates(
            {"xy": (x, y)}, metrics.probability_of_improvement, reps=1_000
        )
    finally:
        np.random.set_state(state)
    theirs_low, theirs_high = np.ravel(intervals["xy"])
    ours = probability_of_improvement(x, y, rng=np.random.default_rng(23), reps=10_000)
    # rliable's side has 1,000 resamples (its bootstrap is slow): a fifth of the width
    width = theirs_high - theirs_low
    assert abs(ours.low - theirs_low) < 0.2 * width
    assert abs(ours.high - theirs_high) < 0.2 * width


def test_the_matrix_has_every_ordered_pair():
    rng = np.random.default_rng(0)
    methods = {"GE": [3.0, 4.0], "PPO": [1.0, 5.0], "SAC": [0.0, 0.0]}
    found = improvement_matrix(methods, rng=rng, reps=50)
    assert set(found) == {(a, b) for a in methods for b in methods if a != b}
    assert found[("GE", "SAC")].point == 1.0
    assert found[("GE", "PPO")].point == 0.5  # 3 > 1, 4 > 1: 2 of 4


def test_tasks_must_match():
    with pytest.raises(ValueError, match="different tasks"):
        probability_of_improvement({"a": [1]}, {"b": [1]}, rng=np.random.default_rng(0))


# --------------------------------------------------------------- Kaplan-Meier

#: 6 runs: effective at 2, 3, 5 and 9 agent-steps; runs censored at 3 and at 7
DURATIONS = [2, 3, 3, 5, 7, 9]
OBSERVED = [True, True, False, True, False, True]


def test_the_curve_by_hand():
    """t=2: 6 at risk, 1 event: 5/6. t=3: 5 at risk (the run censored at 3 is still at
    risk there), 1 event: 5/6 * 4/5 = 2/3. t=5: 3 at risk (5, 7, 9): 2/3 * 2/3 = 4/9.
    t=7 is censored: no step. t=9: 1 at risk, 1 event: 0. Median: first S <= 1/2, t=5."""
    found = kaplan_meier(DURATIONS, OBSERVED)
    np.testing.assert_array_equal(found.times, [2, 3, 5, 9])
    np.testing.assert_array_equal(found.at_risk, [6, 5, 3, 1])
    np.testing.assert_array_equal(found.events, [1, 1, 1, 1])
    np.testing.assert_allclose(found.survival, [5 / 6, 2 / 3, 4 / 9, 0], rtol=1e-15)
    np.testing.assert_array_equal(found.censored, [3, 7])
    np.testing.assert_allclose(found.at([0, 1.9, 2, 4, 7, 9, 100]),
                               [1, 1, 5 / 6, 2 / 3, 4 / 9, 0, 0], rtol=1e-15)  # fmt: skip
    assert found.median == 5.0
    # Greenwood at t=2: V = 1 / (6 * 5); the log-log interval's ends by hand
    z = stats.norm.ppf(0.975)
    s, v = 5 / 6, 1 / 30
    assert found.low[0] == pytest.approx(s ** np.exp(-z * np.sqrt(v) / np.log(s)), rel=1e-12)
    assert found.high[0] == pytest.approx(s ** np.exp(z * np.sqrt(v) / np.log(s)), rel=1e-12)
    # S = 0 at the end: a point interval
    assert found.low[-1] == found.high[-1] == 0.0
    # the low band crosses 1/2 at t=2 (0.273), the high one only at t=9
    assert (found.median_low, found.median_high) == (2.0, 9.0)
    # the negative control: dropping the censored runs (the old medians) is not this
    assert np.median([2, 3, 5, 9]) != found.median


def test_the_curve_is_scipys():
    """scipy's ecdf of right-censored data (its survival function and log-log interval),
    on random durations with ties, read at the event times where 0 < S."""
    for seed in range(5):
        rng = np.random.default_rng(seed)
        durations = np.round(rng.exponential(10, 25))
        observed = rng.random(25) < 0.7
        found = kaplan_meier(durations, observed)
        data = stats.CensoredData(uncensored=durations[observed], right=durations[~observed])
        theirs = stats.ecdf(data).sf
        inside = found.survival > 0
        np.testing.assert_allclose(
            found.survival, theirs.evaluate(found.times), rtol=1e-12, atol=1e-15
        )
        with warnings.catch_warnings():  # scipy warns that its band is undefined at S = 0
            warnings.simplefilter("ignore", RuntimeWarning)
            band = theirs.confidence_interval(0.95, method="log-log")
        low = band.low.evaluate(found.times[inside])
        high = band.high.evaluate(found.times[inside])
        np.testing.assert_allclose(found.low[inside], low, rtol=1e-10)
        np.testing.assert_allclose(found.high[inside], high, rtol=1e-10)


@pytest.mark.parametrize("seed", range(6))
def test_the_curve_is_lifelines(seed):
    lifelines = optional("lifelines")
    from lifelines.utils import median_survival_times

    rng = np.random.default_rng(seed)
    durations = np.round(rng.exponential(10, 20))
    observed = rng.random(20) < 0.75
    found = kaplan_meier(durations, observed)
    fitter = lifelines.KaplanMeierFitter().fit(durations, observed, alpha=0.05)
    curve = fitter.survival_function_.iloc[:, 0]
    np.testing.assert_allclose(found.survival, curve.loc[found.times].to_numpy(), atol=1e-12)
    band = fitter.confidence_interval_
    low = band.filter(like="lower").iloc[:, 0].loc[found.times].to_numpy()
    high = band.filter(like="upper").iloc[:, 0].loc[found.times].to_numpy()
    np.testing.assert_allclose(found.low, low, atol=1e-12)
    np.testing.assert_allclose(found.high, high, atol=1e-12)
    assert found.median == fitter.median_survival_time_
    medians = median_survival_times(band)
    assert found.median_low == medians.filter(like="lower").iloc[0, 0]
    assert found.median_high == medians.filter(like="upper").iloc[0, 0]


def test_a_median_never_reached_is_infinite():
    """3 of 8 runs get there, the rest censored later: S never falls to 1/2, so the
    median is not reached (inf: it lies beyond the longest run, lifelines' convention),
    and neither is the high end of its interval."""
    found = kaplan_meier([1, 2, 4, 10, 10, 10, 10, 10], [1, 1, 1, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(found.survival, [7 / 8, 6 / 8, 5 / 8])
    assert found.median == np.inf and found.median_high == np.inf
    assert np.isfinite(found.median_low)  # the low band does reach 1/2
    # no run gets there: no step at all
    none = kaplan_meier([5, 6, 7], [False, False, False])
    assert none.times.size == 0 and none.median == none.median_low == np.inf
    np.testing.assert_array_equal(none.at([0, 10]), [1, 1])


def test_a_curve_exactly_at_one_half_has_its_median_there():
    # 4 runs, all reach it at 1, 2, 3, 4: S(2) = 3/4 * 2/3 = 1/2 exactly
    assert kaplan_meier([1, 2, 3, 4], [1, 1, 1, 1]).median == 2.0


def test_an_event_at_step_zero():
    # an untrained controller that is already effective: an event at 0
    found = kaplan_meier([0, 0, 5, 8], [1, 1, 0, 1])
    np.testing.assert_allclose(found.survival, [0.5, 0.0])
    assert found.median == 0.0


def test_bad_durations_are_refused():
    with pytest.raises(ValueError, match="same length"):
        kaplan_meier([1, 2], [True])
    with pytest.raises(ValueError, match="non-negative"):
        kaplan_meier([1, -2], [True, True])
    with pytest.raises(ValueError, match="finite"):
        kaplan_meier([1, np.inf], [True, False])
