"""The claim rules on made-up data: for each rule, a ReportData that must make it hold
and one that must make it fail, and the state-free check, which sets nothing aside."""

import itertools
from pathlib import Path

import numpy as np
import pytest

from fuzzyevo.report.claims import (
    INCONCLUSIVE,
    NOT_SUPPORTED,
    NOT_TESTED,
    PARTLY,
    SUPPORTED,
    check_claims,
    composites_beat_monolithic,
    composites_immediately,
    evolution_beats_constant,
    evolved_goalseek,
    generalization_loss_2d_ca_gs_ra,
    initial_population_3d,
    monolithic_no_traction,
    no_difference_between_abstractions,
)
from fuzzyevo.report.data import Baseline, ReportData, Run

_ids = itertools.count(1)


def _run(controller, dims, curve, test, seed, task="ca-gs", validation=None, per_env=None,
         initial_share=None):  # fmt: skip
    curve = np.asarray(curve, dtype=float)
    folds = (seed % 10, (seed + 1) % 10, (seed + 2) % 10)
    per_env = tuple(per_env) if per_env is not None else (test,) * 4
    validation = float(curve.max()) if validation is None else validation
    run = Run(next(_ids), "x", task, dims, controller, seed, folds, 1.0, 0, validation, test,
              per_env, "", curve, curve, 0)  # fmt: skip
    if initial_share is not None:
        # the survey's count of effective rulesets, not (yet) loaded by report.data
        object.__setattr__(run, "initial_effective_share", initial_share)
    return run


def _baseline(task, dims, kind, seed, test, goal=1.0):
    folds = (seed % 10, (seed + 1) % 10, (seed + 2) % 10)
    return Baseline(task, dims, kind, seed, folds, "", test, test, test, goal)


def _data(runs, baselines=()):
    return ReportData(Path("x.db"), (("x", "", {}),), tuple(runs), 0, (), {}, {}, {},
                      tuple(baselines))  # fmt: skip


def _constant(task, dims, test, seeds=range(30)):
    return [_baseline(task, dims, "constant", s, test) for s in seeds]


# ------------------------------------------------------------------ 1: no traction


def _flat(k):
    # wanders about -35 with no trend: the last five generations are not higher
    return [-35 + 5 * np.sin(k + g) for g in range(12)]


def test_no_traction_holds_for_flat_runs_that_never_reach_the_goal():
    runs = [_run("monolithic", 3, _flat(k), -30, k) for k in range(12)]
    claim = monolithic_no_traction(_data(runs))
    assert claim.verdict == SUPPORTED
    assert "0% of the BoR test episodes reach the goal" in claim.measured


def test_no_traction_fails_for_climbing_runs():
    climbing = [_run("monolithic", 2, np.linspace(-40, 90, 12) + k, 140, k) for k in range(12)]
    claim = monolithic_no_traction(_data(climbing))
    assert claim.verdict == NOT_SUPPORTED
    assert "does not hold: (a), (b), (c)" in claim.measured
    flat = [_run("monolithic", 3, _flat(k), -30, 20 + k) for k in range(12)]
    assert monolithic_no_traction(_data(flat + climbing)).verdict == PARTLY
    assert monolithic_no_traction(_data([])).verdict == NOT_TESTED


def test_no_traction_fails_on_the_per_run_trend_alone():
    # every run climbs from -100 to 60: the mean never reaches 70, no goal is reached,
    # but each run improves, which the mean curve alone would not call traction
    runs = [_run("monolithic", 2, np.linspace(-100, 60, 12) - k, -20, k) for k in range(12)]
    claim = monolithic_no_traction(_data(runs))
    assert claim.verdict == NOT_SUPPORTED
    assert "does not hold: (b)" in claim.measured and "(a)" not in claim.measured


def test_a_significant_gain_below_the_smallest_effect_is_no_traction():
    """Issue 22's review: a trend test counted +6.9 points as traction. Every run gains
    4.5 points between its first and last windows (significant by Wilcoxon) and stays
    flat by the effect-size rule; runs that gain 12.7 have traction."""
    small = [_run("monolithic", 2, np.linspace(-40, -33, 12) + k, -30, k) for k in range(12)]
    claim = monolithic_no_traction(_data(small))
    assert "Wilcoxon p 0.00027" in claim.measured and "median change +4.5" in claim.measured
    assert claim.verdict == SUPPORTED
    gain = [_run("monolithic", 2, np.linspace(-40, -20, 12) + k, -30, k) for k in range(12)]
    assert monolithic_no_traction(_data(gain)).verdict == NOT_SUPPORTED
    assert "a median gain below 10 points" in claim.rule


def test_no_traction_fails_on_the_goal_share_alone():
    # flat and low on validation, yet a quarter of the test episodes reach the goal
    runs = [_run("monolithic", 3, _flat(k), -30, k, per_env=(148, -40, -40, -40))
            for k in range(12)]  # fmt: skip
    claim = monolithic_no_traction(_data(runs))
    assert claim.verdict == NOT_SUPPORTED
    assert "25% of the BoR test episodes" in claim.measured
    assert "does not hold: (c)" in claim.measured


# ------------------------------------------------------------------ 2: immediately


def test_a_few_collisions_do_not_sink_immediate_success():
    # 9 runs effective from generation 0, one colliding throughout: the mean curve is
    # (9 * 148 - 150) / 10 = 118 < 130, but 90% of runs and the median are effective
    runs = [_run("full", 2, [148] * 10, 148, k) for k in range(9)]
    runs.append(_run("full", 2, [-150] * 10, -150, 9))
    claim = composites_immediately(_data(runs))
    assert claim.verdict == SUPPORTED
    assert "90% of runs effective by generation 4" in claim.measured
    assert "mean curve at never" in claim.measured


def test_late_success_is_not_immediate():
    late = [_run("full", 2, [0] * 6 + [148] * 4, 148, k) for k in range(7)]
    early = [_run("full", 2, [148] * 10, 148, 7 + k) for k in range(3)]
    claim = composites_immediately(_data(late + early))
    assert claim.verdict == NOT_SUPPORTED
    assert "30% of runs" in claim.measured
    # 80% of runs effective by generation 4, but each at a different one (two runs per
    # generation 0 to 3, back to 0 after): the median curve reaches 130 only at 6
    spiky = []
    for k in range(10):
        curve = [0.0] * 6 + [148.0] * 4
        if k < 8:
            curve[k // 2] = 148.0
        spiky.append(_run("full", 2, curve, 148, k))
    claim = composites_immediately(_data(spiky))
    assert claim.verdict == NOT_SUPPORTED
    assert "80% of runs" in claim.measured and "median curve first at 6" in claim.measured


def test_immediate_success_is_decided_by_its_own_measure_whatever_the_constant_does():
    """Claim 2 says how fast evolution finds an effective composite, not whether the
    composite needs the state: a state-free composite as good sets nothing aside."""
    runs = [_run("full", 2, [148] * 10, 148, k) for k in range(30)]
    same = composites_immediately(_data(runs, _constant("ca-gs", 2, 148)))
    assert same.verdict == SUPPORTED
    assert "uninformative" not in same.measured
    late = [_run("full", 2, [0] * 8 + [148] * 2, 148, k) for k in range(30)]
    assert composites_immediately(_data(late, _constant("ca-gs", 2, 148))).verdict == NOT_SUPPORTED
    assert "Decided by its own measure" in composites_immediately(_data(runs)).rule


def test_every_level_is_decided_beside_a_constant_baseline_as_good():
    better = [_run("full", 2, [148] * 10, 148, k) for k in range(30)]
    constant_like = [_run("small", 2, [0] * 9 + [148], 100, k) for k in range(30)]
    claim = composites_immediately(_data(better + constant_like, _constant("ca-gs", 2, 100)))
    assert claim.verdict == PARTLY  # small, as slow as it is, is decided too


# ------------------------------------------------------------------ 3: against monolithic


def test_beating_the_monolithic_controller_needs_both_tests_and_a_large_effect():
    mono = [_run("monolithic", 2, [0, 0], -30 + k, k) for k in range(10)]
    good = [_run("full", 2, [140, 140], 148 - k, k) for k in range(10)]
    same = [_run("small", 2, [0, 0], -30 + k, k) for k in range(10)]
    assert composites_beat_monolithic(_data(mono + good)).verdict == SUPPORTED
    assert composites_beat_monolithic(_data(mono + same)).verdict == NOT_SUPPORTED
    assert composites_beat_monolithic(_data(mono + good + same)).verdict == PARTLY


def test_beating_the_monolithic_controller_needs_paired_seeds():
    # the unpaired test is clear, but only 3 seeds pair: the one-sided signed-rank p of
    # three positive differences is 1/8, not significant
    mono = [_run("monolithic", 2, [0, 0], -30 + k, k) for k in range(10)]
    good = [_run("full", 2, [140, 140], 148 - k, k if k < 3 else 100 + k) for k in range(10)]
    claim = composites_beat_monolithic(_data(mono + good))
    assert claim.verdict == NOT_SUPPORTED
    assert "paired over 3 seeds" in claim.measured


# ------------------------------------------------------------------ 4: initial population


def _gen0(controller, dims, effective, seed, share=None, task="ca-gs"):
    return _run(controller, dims, [148 if effective else 20, 148], 148, seed, task=task,
                initial_share=share)  # fmt: skip


def test_the_initial_population_rule_counts_the_best_of_generation_zero():
    runs = [_gen0("full", 3, k < 9, k) for k in range(10)]  # 90%
    claim = initial_population_3d(_data(runs))
    assert claim.verdict == SUPPORTED
    assert "no 2D runs of this level, (b) does not apply" in claim.measured
    with_2d = _data(runs + [_gen0("full", 2, True, k) for k in range(10)])
    claim = initial_population_3d(with_2d)
    assert claim.verdict == SUPPORTED  # the base rate is not in the data: (a) alone
    assert "(b) was not applied" in claim.measured
    fewer = [_gen0("full", 3, k < 8, k) for k in range(10)]  # 80%
    assert initial_population_3d(_data(fewer)).verdict == NOT_SUPPORTED


def test_the_initial_population_rule_contrasts_3d_with_2d():
    three = [_gen0("full", 3, True, k, share=0.15 + 0.01 * k) for k in range(10)]
    richer_2d = [_gen0("full", 2, True, k, share=0.02 + 0.001 * k) for k in range(10)]
    as_rich_2d = [_gen0("full", 2, True, k, share=0.15 + 0.01 * k) for k in range(10)]
    claim = initial_population_3d(_data(three + richer_2d))
    assert claim.verdict == SUPPORTED
    assert "random rulesets effective" in claim.measured
    assert initial_population_3d(_data(three + as_rich_2d)).verdict == PARTLY


def test_the_survey_of_all_fifty_is_shown_but_does_not_decide():
    runs = [_gen0("full", 3, False, k) for k in range(10)]
    runs = [
        Run(**{**r.__dict__, "initial_best_validation": 149.0})  # the survey found one
        for r in runs
    ]
    claim = initial_population_3d(_data(runs))
    assert claim.verdict == NOT_SUPPORTED
    assert "(survey) in 100%" in claim.measured


def test_the_initial_population_rule_is_decided_beside_constants_as_good():
    runs = [_gen0("full", 3, True, k) for k in range(30)]
    claim = initial_population_3d(_data(runs, _constant("ca-gs", 3, 148)))
    assert claim.verdict == SUPPORTED
    none = [_gen0("full", 3, False, k) for k in range(30)]
    assert initial_population_3d(_data(none, _constant("ca-gs", 3, 148))).verdict == NOT_SUPPORTED


# ------------------------------------------------------------------ 5: no difference


def _level(controller, tests, first=0, task="ca-gs", dims=3):
    curve = [20] * first + [148] * (12 - first)
    return [_run(controller, dims, curve, t, k, task=task) for k, t in enumerate(tests)]


def test_equal_levels_are_shown_equivalent():
    rng = np.random.default_rng(3)
    tests = 148 + rng.normal(0, 2, 30)
    runs = _level("full", tests) + _level("small", tests + rng.normal(0, 2, 30))
    claim = no_difference_between_abstractions(_data(runs))
    assert claim.verdict == SUPPORTED
    assert "equivalent within +-21.9 points (holds)" in claim.measured  # 30 seeds' margin


def test_no_significant_difference_is_not_equivalence():
    # the same three-valued distribution in both levels, paired differently: the
    # Kruskal-Wallis p is 1, yet the 90% interval of the mean difference is wide
    full = [148.0] * 21 + [-150.0] * 9
    small = [-150.0] * 9 + [148.0] * 21
    claim = no_difference_between_abstractions(_data(_level("full", full) + _level("small", small)))
    assert claim.verdict == INCONCLUSIVE  # neither a difference nor equivalence is shown
    assert "Kruskal-Wallis p 1.000" in claim.measured
    assert "neither a difference (Kruskal-Wallis) nor equivalence" in claim.measured
    assert "in testing fitness shown (inconclusive)" in claim.measured


def test_levels_that_differ_or_evolve_at_different_speeds_are_not_equivalent():
    differ = _level("full", [148.0] * 30) + _level("small", [-100.0 + k for k in range(30)])
    claim = no_difference_between_abstractions(_data(differ))
    assert claim.verdict == NOT_SUPPORTED and "the levels differ" in claim.measured
    slow = _level("full", [148.0] * 30) + _level("small", [148.0] * 30, first=10)
    claim = no_difference_between_abstractions(_data(slow))
    assert claim.verdict == NOT_SUPPORTED
    assert "the levels differ in speed" in claim.measured
    assert "equivalence not shown in speed" in claim.measured


def test_no_difference_is_decided_whatever_the_constant_baseline_does():
    """Claim 5 stands on its own test: a state-free composite as good sets nothing
    aside (the gate was added after data had been seen, and claim 8 says it alone)."""
    runs = _level("full", [148.0] * 30) + _level("small", [148.0] * 30)
    for constant in (148, 0):
        claim = no_difference_between_abstractions(_data(runs, _constant("ca-gs", 3, constant)))
        assert claim.verdict == SUPPORTED
        assert "uninformative" not in claim.measured + claim.rule


# ------------------------------------------------------------------ 6: generalization


def _world(task, dims, lost, n=20, controller="full"):
    """n runs of which ``lost`` are effective on validation but not on testing."""
    return [_run(controller, dims, [148, 148], -150 if k < lost else 148, k, task=task,
                 validation=148) for k in range(n)]  # fmt: skip


def test_2d_ca_gs_ra_generalizing_worse_is_a_significant_difference():
    claim = generalization_loss_2d_ca_gs_ra(
        _data(_world("ca-gs-ra", 2, 10) + _world("ca-gs-ra", 3, 0))
    )
    assert claim.verdict == SUPPORTED
    assert "10 of 20 runs (50%)" in claim.measured
    alike = _data(_world("ca-gs-ra", 2, 3) + _world("ca-gs-ra", 3, 2))
    assert generalization_loss_2d_ca_gs_ra(alike).verdict == NOT_SUPPORTED
    # against every other task and dims: CA-GS 2D loses as often
    three = _world("ca-gs-ra", 2, 10) + _world("ca-gs-ra", 3, 0) + _world("ca-gs", 2, 9)
    assert generalization_loss_2d_ca_gs_ra(_data(three)).verdict == PARTLY
    assert generalization_loss_2d_ca_gs_ra(_data(_world("ca-gs", 2, 9))).verdict == NOT_TESTED


def test_runs_that_share_seeds_are_not_counted_as_independent():
    """Four levels lose together on the same two seeds (their folds): 8 of 120 runs
    against 0 of 120 pass a test that pools runs (Fisher exact p < 0.01), but two
    seeds of 30 are not enough, paired by seed (Wilcoxon, normal approximation for
    the tied differences, p 0.079)."""
    levels = ("full", "large", "medium", "small")
    together = [
        _run(c, 2, [148, 148], -150 if k < 2 else 148, k, task="ca-gs-ra", validation=148)
        for c in levels
        for k in range(30)
    ]
    other = [r for c in levels for r in _world("ca-gs-ra", 3, 0, n=30, controller=c)]
    claim = generalization_loss_2d_ca_gs_ra(_data(together + other))
    assert claim.verdict == NOT_SUPPORTED
    assert "8 of 120 runs" in claim.measured and "over 30 seeds p (Holm) 0.079" in claim.measured
    from fuzzyevo.report.statistics import fisher_exact

    assert fisher_exact(8, 120, 0, 120)[1] < 0.01  # what pooling the runs would have said


def test_folds_the_example_hierarchy_fails_are_set_apart():
    runs = _world("ca-gs-ra", 2, 10) + _world("ca-gs-ra", 3, 0)
    # the example hierarchy fails exactly the testing folds of the lost 2D runs
    examples = [
        _baseline("ca-gs-ra", 2, "example", k, 20.0 if k < 10 else 148.0) for k in range(20)
    ]
    examples += [_baseline("ca-gs-ra", 3, "example", k, 148.0) for k in range(20)]
    claim = generalization_loss_2d_ca_gs_ra(_data(runs, examples))
    assert claim.verdict == PARTLY  # significant over all runs, not on the folds it passes
    assert "fails the testing fold of 10 of 20 seeds" in claim.measured
    assert "ca-gs-ra 2D 0 of 10" in claim.measured
    assert "nan" not in claim.measured  # 3D: no failed fold, no empty group's mean


# ------------------------------------------------------------------ 7: GOALSEEK


def _goalseek(test, bog, n=30):
    return [_run("primitive", 2, [bog] * 5, test, k, task="goalseek") for k in range(n)]


def test_the_evolved_goalseek_is_about_139_either_way():
    assert evolved_goalseek(_data(_goalseek(139.0, 145.0))).verdict == SUPPORTED
    higher = evolved_goalseek(_data(_goalseek(148.9, 145.0)))
    assert higher.verdict == PARTLY and "above 134 to 144" in higher.measured
    assert evolved_goalseek(_data(_goalseek(120.0, 120.0))).verdict == NOT_SUPPORTED
    assert evolved_goalseek(_data([])).verdict == NOT_TESTED


def test_the_evolved_goalseek_is_shown_beside_the_shipped_one():
    shipped = [_baseline("goalseek", 2, "goal-seek", k, 146.0, goal=0.9) for k in range(30)]
    claim = evolved_goalseek(_data(_goalseek(139.0, 145.0), shipped))
    assert "the shipped GOALSEEK: mean testing fitness 146.0, 90%" in claim.measured
    assert "median -7.0" in claim.measured


# ------------------------------------------------------------------ 8: the state-free composite


def test_evolution_beating_the_state_free_composite_decides_both_ways():
    composites = _level("full", [148.0] * 30) + _level("small", [147.0] * 30)
    monolithic = _level("monolithic", [0.0] * 30)
    beaten = evolution_beats_constant(_data(composites + monolithic, _constant("ca-gs", 3, 0)))
    # the monolithic controller does not beat it either, but it is shown, not counted
    assert beaten.verdict == SUPPORTED
    assert "monolithic (for comparison)" in beaten.measured
    between = evolution_beats_constant(_data(composites, _constant("ca-gs", 3, 147.5)))
    assert between.verdict == PARTLY  # full (148) beats it, small (147) does not
    assert "full difference" in between.measured and ": better;" in between.measured
    assert between.measured.count(": worse") == 1
    worse = evolution_beats_constant(_data(composites, _constant("ca-gs", 3, 149)))
    assert worse.verdict == NOT_SUPPORTED
    assert "an effective composite needs no state" in worse.measured


def test_the_state_free_check_is_symmetric_equivalent_or_undecided():
    """As good as the constant within the margin is shown equivalent (the claim does not
    hold there); differences too spread to tell either way are undecided."""
    rng = np.random.default_rng(11)
    near = 148.0 + rng.normal(0, 2, 30)
    near -= near.mean() - 148.0  # no drift either way
    same = evolution_beats_constant(_data(_level("full", near), _constant("ca-gs", 3, 148)))
    assert same.verdict == NOT_SUPPORTED and ": equivalent" in same.measured
    spread = [148.0 + (100.0 if k % 2 else -100.0) for k in range(30)]
    wide = evolution_beats_constant(_data(_level("full", spread), _constant("ca-gs", 3, 148)))
    assert wide.verdict == INCONCLUSIVE and ": undecided" in wide.measured


def test_without_baselines_the_state_free_check_cannot_tell_and_nothing_crashes():
    runs = _level("full", [148.0] * 30) + _level("small", [148.0] * 30)
    claims = check_claims(_data(runs))
    assert len(claims) == 8
    last = claims[-1]
    assert last.verdict == NOT_TESTED and "cannot be told" in last.measured
    assert [c.verdict for c in check_claims(_data([]))] == [NOT_TESTED] * 8


@pytest.mark.parametrize("kind", ["example", "goal-seek"])
def test_other_baselines_alone_do_not_make_the_state_free_check(kind):
    runs = _level("full", [148.0] * 30)
    data = _data(runs, [_baseline("ca-gs", 3, kind, k, 0.0) for k in range(30)])
    assert evolution_beats_constant(data).verdict == NOT_TESTED


def test_the_rule_the_report_applies_is_the_rule_the_protocol_freezes():
    """The protocol writes each rule from an empty database; with data the report must
    apply that same text, or a changed rule could hide behind a not-tested branch (claim
    6's did: its protocol held only what it needs)."""
    from fuzzyevo.report.protocol import claim_rules

    runs = (
        _world("ca-gs-ra", 2, 5) + _world("ca-gs-ra", 3, 0) + _level("full", [148.0] * 30)
        + _level("small", [140.0] * 30) + _level("monolithic", [0.0] * 30)
        + _goalseek(139.0, 145.0)
    )  # fmt: skip
    data = _data(runs, _constant("ca-gs", 3, 100))
    claims = check_claims(data)
    assert [c.verdict for c in claims].count(NOT_TESTED) <= 1  # the rules are applied here
    for frozen, claim in zip(claim_rules(), claims, strict=True):
        assert claim.rule == frozen["rule"], frozen["claim"]
