"""report.rl_claims: the study plan's claim rules C-R1 to C-R3, each held to a slow,
obvious reference or to hand-made cases whose verdict is known, and the worlds a
report names (two experiments of one task and dims in two worlds stay two)."""

import itertools
import json
import warnings

import numpy as np
import pytest
from scipy import stats

from fuzzyevo.report import rl_claims as C
from fuzzyevo.report.rl import Configuration, Curve, world_name
from fuzzyevo.report.rl_field import bor_scores, floor_seeds, floors
from fuzzyevo.report.statistics import holm
from fuzzyevo.store.queries import BaselineRow
from fuzzyevo.world.presets import PRESETS


def reference_log_rank(first, second):
    """The log-rank z by its textbook sums, one distinct event time at a time."""
    (d1, o1), (d2, o2) = first, second
    durations = np.concatenate([d1, d2])
    observed = np.concatenate([o1, o2])
    group = np.r_[np.zeros(len(d1)), np.ones(len(d2))]
    o_minus_e = variance = 0.0
    for t in sorted(set(durations[observed].tolist())):
        at_risk = durations >= t
        n, n1 = at_risk.sum(), (at_risk & (group == 0)).sum()
        events = (durations == t) & observed
        d, d_first = events.sum(), (events & (group == 0)).sum()
        o_minus_e += d_first - d * n1 / n
        if n > 1:
            variance += d * (n1 / n) * (1 - n1 / n) * (n - d) / (n - 1)
    return o_minus_e / np.sqrt(variance)


def sample(rng, size):
    durations = rng.choice([0.0, 100.0, 200.0, 300.0, 400.0], size=size)  # ties on purpose
    observed = rng.random(size) < 0.6
    return durations, observed


def test_the_log_rank_test_is_its_textbook_sums():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(200):
        a, b = sample(rng, 10), sample(rng, 8)
        if not (a[1].any() or b[1].any()):
            continue
        z, p = C.log_rank(a, b)
        want = reference_log_rank(a, b)
        if not np.isfinite(want):
            continue
        assert z == pytest.approx(want, rel=1e-9)
        assert p == pytest.approx(2 * stats.norm.sf(abs(want)), rel=1e-9)
        checked += 1
    assert checked > 150


def test_sooner_is_the_method_whose_runs_get_there_first():
    early = (np.array([0.0, 100, 100, 200, 300]), np.ones(5, dtype=bool))
    late = (np.array([400.0, 500, 600, 900, 900]), np.array([True, True, True, False, False]))
    found = C.speed({"w": {"A": early, "B": late}})
    assert [(s.first, s.second, s.verdict) for s in found] == [("A", "B", C.SOONER)]
    assert found[0].statistic > 0
    found = C.speed({"w": {"B": late, "A": early}})
    assert found[0].verdict == C.LATER and found[0].statistic < 0


def test_no_run_of_either_getting_there_is_no_difference():
    never = (np.array([500.0, 500.0]), np.zeros(2, dtype=bool))
    assert C.log_rank(never, never) == (0.0, 1.0)
    (found,) = C.speed({"w": {"A": never, "B": never}})
    assert found.verdict == C.NO_DIFFERENCE and found.p == 1.0


def test_speed_corrects_over_the_worlds_pairs_by_holm():
    rng = np.random.default_rng(3)
    methods = {m: sample(rng, 10) for m in "ABCD"}
    found = C.speed({"w": methods})
    assert len(found) == 6
    np.testing.assert_allclose([s.p_holm for s in found], holm([s.p for s in found]))
    for s in found:
        assert (s.verdict == C.NO_DIFFERENCE) == (s.p_holm >= 0.05)
    # a pair decided on its own p but not on Holm's: the rule is Holm's
    a = (np.array([100.0] * 6 + [900.0] * 4), np.array([True] * 6 + [False] * 4))
    b = (np.array([300.0] * 3 + [900.0] * 7), np.array([True] * 3 + [False] * 7))
    raw = C.log_rank(a, b)[1]
    many = {"A": a, "B": b, **{f"x{k}": b for k in range(3)}}
    pair = next(s for s in C.speed({"w": many}) if (s.first, s.second) == ("A", "B"))
    assert pair.p == raw and pair.p_holm > pair.p


def test_final_performance_decides_by_the_interval_of_p():
    rng = np.random.default_rng(0)
    high = {"w1": np.arange(140.0, 150.0), "w2": np.arange(140.0, 150.0)}
    low = {"w1": np.arange(0.0, 10.0), "w2": np.arange(0.0, 10.0)}
    mixed = {"w1": np.arange(0.0, 150.0, 15.0), "w2": np.arange(5.0, 155.0, 15.0)}
    found = C.final_performance({"H": high, "L": low, "M": mixed}, rng=rng, reps=2000)
    verdicts = {(v.first, v.second, v.world): v.verdict for v in found}
    assert verdicts[("H", "L", "w1")] == C.BETTER and verdicts[("H", "L", C.ALL_WORLDS)] == C.BETTER
    assert verdicts[("L", "M", "w2")] == C.WORSE
    # H against a copy of itself shifted by half a point: P = 0.45, no difference shown
    near = C.final_performance(
        {"H": high, "N": {w: v + 0.5 for w, v in high.items()}}, rng=rng, reps=2000
    )
    assert [(v.world, v.improvement.point, v.verdict) for v in near] == [
        ("w1", 0.45, C.NO_DIFFERENCE),
        ("w2", 0.45, C.NO_DIFFERENCE),
        (C.ALL_WORLDS, 0.45, C.NO_DIFFERENCE),
    ]
    # one pair each way round only, every shared world and then all of them
    assert [(v.first, v.second) for v in found] == [
        p for p in itertools.combinations("HLM", 2) for _ in range(3)
    ]
    same = C.final_performance(
        {"A": {"w": np.ones(10)}, "B": {"w": np.ones(10)}}, rng=rng, reps=500
    )
    assert [(v.world, v.improvement.point, v.verdict) for v in same] == [
        ("w", 0.5, C.NO_DIFFERENCE)
    ]  # one world: no "all worlds" row


def test_a_floor_is_paired_with_the_runs_of_its_seed():
    floor = {"equal": {"w": {s: 10.0 * s for s in range(10)}}}
    # just above the floor at every seed (no two differences tied: the exact test),
    # listed in another order
    above = {s: 10.0 * s + 1 + s / 100 for s in range(10)}
    method = {"M": {"w": {s: above[s] for s in reversed(range(10))}}}
    (found,) = C.against_floors(method, floor)
    assert found.pairs == 10 and found.median_difference == pytest.approx(1.045)
    assert found.p == pytest.approx(1 / 1024) and found.verdict == C.ABOVE
    # by position instead of by seed, the same numbers would not be above
    shuffled = {"M": {"w": dict(zip(range(10), [above[s] for s in reversed(range(10))]))}}
    (mispaired,) = C.against_floors(shuffled, floor)
    assert mispaired.verdict == C.NOT_SHOWN
    # seeds that only one of the two has are left out
    partial = {"M": {"w": {s: 10.0 * s + 1 for s in range(4, 14)}}}
    assert C.against_floors(partial, floor)[0].pairs == 6


def test_the_floor_test_is_holm_corrected_over_the_methods():
    floor = {"f": {"w": {s: 0.0 for s in range(6)}}}
    # 6 positive differences: exact one-sided p = 1/64, under 0.05 alone
    methods = {name: {"w": {s: 1.0 + s for s in range(6)}} for name in "ABCD"}
    found = C.against_floors(methods, floor)
    assert all(f.p == pytest.approx(1 / 64) for f in found)
    assert all(f.p_holm == pytest.approx(4 / 64) and f.verdict == C.NOT_SHOWN for f in found)
    (alone,) = C.against_floors({"A": methods["A"]}, floor)
    assert alone.verdict == C.ABOVE


def baseline(kind, seed, test, experiment):
    return BaselineRow(
        "ca-gs-ra", 2, kind, seed, 0, 1, 2, "", 0.0, test, test, 0.5, "[]", experiment
    )


def test_two_worlds_of_one_task_and_dims_stay_two():
    paper = world_name("ca-gs-ra", 2, json.dumps({"world": {}}))
    hazardous = world_name("ca-gs-ra", 2, json.dumps({"world": PRESETS["hazardous"].as_dict()}))
    assert paper == "ca-gs-ra 2D paper"
    assert hazardous == "ca-gs-ra 2D hazardous"
    rows = [baseline("equal", s, 100.0 + s, 1) for s in (1, 0)]
    rows += [baseline("equal", s, 50.0 + s, 2) for s in (0, 1)]
    worlds = {(1, "ca-gs-ra", 2): paper, (2, "ca-gs-ra", 2): hazardous}
    by_world = floors(rows, worlds)["equal-DOA composite"]["test"]
    np.testing.assert_array_equal(by_world[paper], [100.0, 101.0])  # in seed order
    np.testing.assert_array_equal(by_world[hazardous], [50.0, 51.0])
    assert floor_seeds(rows, worlds)["equal-DOA composite"][hazardous] == {0: 50.0, 1: 51.0}
    # without the map the two merge under the task and dims
    assert list(floors(rows)["equal-DOA composite"]["test"]) == ["ca-gs-ra 2D"]


def test_the_claims_part_names_every_rule(tmp_path):
    def config(name, where, tests, reach):
        curves = tuple(
            Curve(s, np.array([0.0, 1000.0]), np.array([0.0, 140.0 if r else 0.0]), t, 1.0)
            for s, (t, r) in enumerate(zip(tests, reach, strict=True))
        )
        return Configuration(name, "ca-gs-ra", 2, curves, where)

    configs = [
        config("GE full", "w", [140.0 + s for s in range(6)], [True] * 6),
        config("PPO doa", "w", [10.0 + s for s in range(6)], [False] * 6),
    ]
    floors_ = {"equal-DOA composite": {"w": {s: 100.0 for s in range(6)}}}
    final = C.final_performance(bor_scores(configs), rng=np.random.default_rng(0), reps=500)
    text = "\n".join(C.claims_part(configs, floors_, final, note="*tuning favors the learners*"))
    assert text.count("*tuning favors the learners*") == 3  # under each rule's table
    assert "| GE full | PPO doa | w | 1.00 [1.00, 1.00] | better |" in text
    assert "| GE full | PPO doa | w | +" in text and "| sooner |" in text
    assert "| GE full | equal-DOA composite | w | 6 | +42.5 |" in text
    assert "| PPO doa | equal-DOA composite | w | 6 | -87.5 | 1 |" in text


def test_a_zero_variance_comparison_is_no_difference_without_a_warning():
    one = (np.array([100.0]), np.array([True]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert C.log_rank(one, one) == (0.0, 1.0)
