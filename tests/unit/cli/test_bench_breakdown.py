"""bench --breakdown: a piece done twice is done twice (and gives the same result), the
figures are derived as documented, and a doubled copy of the step loop runs the same
episodes as the loop. No timing here."""

import numba as nb
import numpy as np
import pytest

from fuzzyevo import bench, cli
from fuzzyevo.bench_breakdown import derive, doubled_source, format_breakdown, twice


@nb.njit(inline="always")
def _bump(counter):
    counter[0] += 1.0
    return counter[0]


@nb.njit(inline="always")
def _halve(x, i):
    return 0.5 * x + i


def test_a_doubled_piece_runs_twice_and_returns_the_second_result():
    doubled = twice(_bump)

    @nb.njit
    def call(counter):
        return doubled(counter)

    counter = np.zeros(1)
    assert call(counter) == 2.0 and counter[0] == 2.0


def _call_twice(doubled):
    @nb.njit
    def call(x, i):
        return doubled(x, i)

    return call


def test_a_pure_piece_is_doubled_through_an_argument_with_the_same_value():
    assert doubled_source(("x", "i"), "x", "r") == (
        "def doubled(x, i):\n    r = piece(x, i)\n    return piece(x + 0.0 * r, i)\n"
    )
    assert "piece(x, i + int(0.0 * r))" in doubled_source(("x", "i"), "i", "r")
    for through in ("x", "i"):
        assert _call_twice(twice(_halve, through, "r"))(3.0, 2) == _halve(3.0, 2) == 3.5
    with pytest.raises(ValueError, match="no argument 'y'"):
        doubled_source(("x",), "y", "r")


def test_the_figures_are_the_copies_less_the_loop():
    ns = {
        "whole": 100.0,
        "sensing": 120.0,
        "control": 160.0,
        "inference": 140.0,
        "placement": 110.0,
        "commands": 101.0,
        "acting": 105.0,
    }
    figures = derive(ns)
    assert figures["sensing"] == 20.0 and figures["control"] == 60.0
    assert figures["control bookkeeping"] == 20.0  # control 60 less inference 40
    assert figures["unnamed"] == 100.0 - (20 + 60 + 1 + 5)
    text = format_breakdown("case", figures, reference=5e6)  # 200 ns a step
    assert text.splitlines()[0] == (
        "case, batch 200, one core: 100 ns per agent-step (2.00 of the reference loop, 200 ns)"
    )
    assert "  sensing                   20.0 ns    20.0%" in text


def test_the_parser_knows_the_bench_cases_without_importing_them():
    assert cli.BENCH_CASES == bench.SIMULATOR_CASES


def test_an_unknown_case_is_refused_with_exit_2(capsys):
    assert cli.main(["bench", "--breakdown", "hierarchy_ca_gs_2d"]) == 2
    assert "(did you mean 'hierarchy_ca_gs_ra_2d'?)" in capsys.readouterr().err


@pytest.mark.slow
def test_a_loop_with_a_piece_doubled_runs_the_same_episodes():
    from fuzzyevo.bench_breakdown import kernel_with
    from fuzzyevo.world.simulator import run_kernel

    controller, rulesets, envs, params = bench.bench_case("hierarchy_ca_gs_ra_2d", 40)
    job = controller._job(rulesets, envs, params)
    args = (job.pack, job.tree, envs, job.params, job.agent_env, job.agent_ruleset, 0, False)
    (outcome, steps, fitness), _ = run_kernel(*args)
    (outcome2, steps2, fitness2), _ = run_kernel(*args, kernel=kernel_with("placement"))
    assert steps.sum() > 1000
    assert np.array_equal(fitness, fitness2) and np.array_equal(steps, steps2)
    assert np.array_equal(outcome, outcome2)
