"""The evolved teams beside ORCA (docs/multi-agent/orca-comparison.md): the measures of
per-agent results, rule O1, the runs it reads, and the replay control that stops the
comparison when a Best-of-Run does not give its stored testing fitness."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from repo import REPO, load_script

from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL, TIMEOUT

RUNS_K4 = REPO / "docs" / "multi-agent" / "study-wta-runs" / "runs.csv"


@pytest.fixture(scope="module")
def comparison():
    return load_script(
        REPO / "studies" / "multi-agent" / "orca_comparison.py", "orca_comparison_under_test"
    )


def test_the_measures_of_two_team_worlds_by_hand(comparison):
    # team 0: both at goal (steps 100, 120); team 1: one at goal (80), one met an agent (50)
    outcome = np.array([GOAL, GOAL, GOAL, AGENT_COLLISION])
    steps = np.array([100, 120, 80, 50])
    fitness = np.array([140.0, 138.0, 141.0, -50.0])
    got = comparison.outcomes(outcome, steps, fitness, 2)
    assert got.fitness == pytest.approx((139.0 + 45.5) / 2)
    assert (got.at_goal, got.agent_collisions) == (0.75, 0.25)
    assert (got.obstacle_collisions, got.timeouts) == (0.0, 0.0)
    assert got.makespan == 100.0  # (120 + 80) / 2: a world ends with its last agent
    assert (got.completed, got.completed_makespan, got.worlds) == (1, 120.0, 2)


def test_no_completed_world_has_no_completed_makespan(comparison):
    outcome = np.array([COLLISION, TIMEOUT])
    got = comparison.outcomes(outcome, np.array([10, 600]), np.array([-100.0, 0.0]), 2)
    assert got.completed == 0 and math.isnan(got.completed_makespan)
    assert (got.obstacle_collisions, got.timeouts, got.makespan) == (0.5, 0.5, 600.0)


def test_rule_o1_says_above_below_equivalent_and_undecided(comparison):
    rng = np.random.default_rng(0)
    orca = rng.uniform(0.4, 0.6, 30)
    values = {
        "far above": orca + 0.3 + rng.normal(0, 0.01, 30),
        "far below": orca - 0.3 + rng.normal(0, 0.01, 30),
        "the same": orca + rng.normal(0, 0.001, 30),
        "noisy": orca + rng.normal(0, 0.5, 30),
    }
    got = comparison.o1(values, orca, 0.10, "above")
    assert got == {
        "far above": "above ORCA (better)",
        "far below": "below ORCA (worse)",
        "the same": "equivalent (within +-0.1)",
        "noisy": "undecided",
    }
    # for collisions the smaller is the better
    assert comparison.o1({"x": values["far below"]}, orca, 0.05, "below") == {
        "x": "below ORCA (better)"
    }


def test_it_reads_the_2d_runs_of_the_studys_seeds(comparison, tmp_path):
    with RUNS_K4.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    runs = comparison.read_runs(RUNS_K4, 4)
    expected = [r for r in rows if r["dims"] == "2"]
    assert len(runs) == len(expected) == 300
    row = expected[0]
    stored, phenotype, folds = runs[(row["task"], row["controller"], int(row["seed"]))]
    assert stored == float(row["bor_test"]) and phenotype == row["bor_phenotype"]
    assert folds == tuple(int(row[k]) for k in ("train_fold", "validation_fold", "test_fold"))


def _outcome(comparison, at_goal, agent_collisions, fitness, completed=0, makespan=500.0):
    return comparison.Outcomes(
        fitness,
        at_goal,
        agent_collisions,
        0.0,
        1.0 - at_goal - agent_collisions,
        makespan,
        makespan if completed else math.nan,
        completed,
        4,
    )


def test_the_case_table_applies_each_measures_margin_and_direction(comparison):
    seeds = range(30, 60)
    rng = np.random.default_rng(1)
    noise = {s: rng.normal(0, 0.005) for s in seeds}
    orca = {s: _outcome(comparison, 0.5 + noise[s], 0.02, 80.0 + 10 * noise[s], 1) for s in seeds}
    # every evolved configuration: more at goal, more agent collisions, fitness +-1 about ORCA's
    evolved = {
        s: _outcome(
            comparison, 0.9 + noise[s], 0.2 + noise[s], 80.0 + 10 * noise[s] + (-1) ** s, 2, 700.0
        )
        for s in seeds
    }
    found = {c: dict(evolved) for c in comparison.EVOLVED}
    found["hand-made"] = dict(orca)
    found["best constant"] = {s: _outcome(comparison, 0.0, 0.0, -30.0) for s in seeds}
    found["ORCA"] = orca
    lines = comparison.case_lines("case", found, {s: s % 10 for s in seeds})
    text = "\n".join(lines)
    assert lines[0] == "## case: 30 seeds"
    at_goal = text.split("O1, at goal (margin +-0.1):")[1].split("O1,")[0]
    collisions = text.split("O1, agent collisions (margin +-0.05):")[1].split("O1,")[0]
    fitness = text.split("O1, fitness (margin +-21.9):")[1]
    assert "- full: above ORCA (better)" in at_goal
    assert "- full: above ORCA (worse)" in collisions  # more collisions is the worse
    assert "- full: equivalent (within +-21.9)" in fitness
    assert "- hand-made: equivalent (within +-0.1); pseudo-replicated (10 folds)" in at_goal
    assert "best constant" not in at_goal  # shown, not judged
    row = next(line for line in lines if line.startswith("| full |"))
    assert "| 90% |" in row and "(700; 30 seeds, 60 of 120 worlds) |" in row
    none = next(line for line in lines if line.startswith("| best constant |"))
    assert none.endswith("| - (0 seeds, 0 of 120 worlds) |")


@pytest.mark.slow
def test_the_replays_give_the_stored_fitness_and_a_tampered_one_stops_it(comparison, monkeypatch):
    runs = {
        key: value
        for key, value in comparison.read_runs(RUNS_K4, 4).items()
        if key[0] == "ca-gs-ma" and key[2] == 30
    }
    assert len(runs) == 5
    monkeypatch.setattr(comparison, "SEEDS", (30,))
    found = comparison.measure_case("ca-gs-ma", 4, runs)
    for controller in comparison.EVOLVED:
        assert found[controller][30].fitness == pytest.approx(runs[("ca-gs-ma", controller, 30)][0])
    orca = found["ORCA"][30]
    assert 0.0 <= orca.at_goal <= 1.0 and orca.makespan > 0
    key = ("ca-gs-ma", "small", 30)
    stored, phenotype, folds = runs[key]
    runs[key] = (stored + 1e-6, phenotype, folds)
    with pytest.raises(SystemExit, match="the replay gives"):
        comparison.measure_case("ca-gs-ma", 4, runs)


@pytest.mark.parametrize("argv", [[], ["--agents", "5", "x.csv"], ["no-such-file.csv"]])
def test_bad_arguments_are_one_line_and_status_two(comparison, capsys, argv):
    assert comparison.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("orca_comparison.py: ")
