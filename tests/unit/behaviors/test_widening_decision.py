"""The decision rule the multi-agent widening steps share (studies/multi-agent/
widening.py's ``decide``, docs/multi-agent/criteria.md): a step qualifies only when
some task meets every criterion for every team size in 2D and some task does in 3D,
and says that it has not measured enough when a team size is missing."""

from __future__ import annotations

import itertools
from types import ModuleType

import pytest
from repo import REPO, load_script

TASKS = ("task-a", "task-b")


def load_study(name: str) -> ModuleType:
    """studies/multi-agent/NAME.py, under a name of its own (the studies import one
    another by their file names)."""
    return load_script(REPO / "studies" / "multi-agent" / f"{name}.py", f"{name}_under_test")


@pytest.fixture(scope="module")
def widening() -> ModuleType:
    return load_study("widening")


def results(widening: ModuleType, failing: set[tuple[str, int, int]]) -> dict:
    """Every (task, dims, K) measured; those in ``failing`` miss criterion 4."""
    found = {}
    for name, dims, k in itertools.product(TASKS, (2, 3), widening.TEAM_SIZES):
        missed = (name, dims, k) in failing
        found[name, dims, k] = {"verdicts": {"1 line": True, "4 hand-made": not missed}}
    return found


def verdict(lines: list[str]) -> str:
    return lines[-1]


def test_a_step_qualifies_when_a_task_passes_in_each_dims(widening):
    small, large = widening.TEAM_SIZES
    # task-a passes only in 2D, task-b only in 3D: one of each is enough
    failing = {("task-a", 3, small), ("task-b", 2, large)}
    lines = widening.decide(results(widening, failing), TASKS, " NEXT")
    assert verdict(lines) == "Qualifying tasks: task-a 2D, task-b 3D; the step qualifies."
    assert f"| task-a | 3 | {small} | no | 4 hand-made |" in lines


def test_one_team_size_missing_in_a_dims_means_it_does_not_qualify(widening):
    small, large = widening.TEAM_SIZES
    failing = {("task-a", 3, large), ("task-b", 3, small)}  # no task passes 3D at both K
    lines = widening.decide(results(widening, failing), TASKS, " (the next step.)")
    assert verdict(lines) == (
        "Qualifying tasks: task-a 2D, task-b 2D; the step does not qualify (the next step.)"
    )


def test_with_a_team_size_unmeasured_it_decides_nothing(widening):
    small, _ = widening.TEAM_SIZES
    measured = {key: r for key, r in results(widening, set()).items() if key[2] == small}
    lines = widening.decide(measured, TASKS, " NEXT")
    assert verdict(lines).startswith(f"Measured here: K = {small} only")
    assert not any("qualif" in line for line in lines)


@pytest.fixture(scope="module")
def widening5() -> ModuleType:
    return load_study("widening5")


def role_results(widening5: ModuleType, passing: set[tuple[str, int]]) -> dict:
    """Every (design, task, dims, K); those whose (design, dims) is in ``passing``
    meet every criterion for the first task, the others miss criterion 4."""
    found = {}
    for design, name, dims, k in itertools.product(
        widening5.DESIGNS, widening5.HIERARCHIES, (2, 3), widening5.TEAM_SIZES
    ):
        first = name == next(iter(widening5.HIERARCHIES))
        met = first and (design, dims) in passing
        found[design, name, dims, k] = {"1 line": True, "4 role team": met}
    return found


@pytest.mark.parametrize(
    ("passing", "says"),
    [
        ({("a", 2), ("a", 3), ("b", 2), ("b", 3)}, "design A is chosen"),
        ({("b", 2), ("b", 3), ("a", 2)}, "design B is chosen"),
        ({("a", 2), ("b", 2)}, "candidate 6, the 3D tube's mouths"),
        ({("a", 2), ("b", 3)}, "a review of the five steps as a whole"),  # not mixed
        ({("b", 3)}, "a review of the five steps as a whole"),
        (set(), "a review of the five steps as a whole"),
    ],
)
def test_the_role_steps_rule_chooses_a_design_or_names_the_next_step(widening5, passing, says):
    lines = widening5.decide(role_results(widening5, passing), (2, 3))
    assert says in lines[-1]
    if "chosen" not in says:
        assert "does not qualify" in lines[-1]


def test_the_role_step_decides_nothing_on_one_dims(widening5):
    found = {key: v for key, v in role_results(widening5, set()).items() if key[2] == 2}
    lines = widening5.decide(found, (2,))
    assert lines[-1].startswith("Measured here:") and "dims 2;" in lines[-1]


class Scored:
    """A stand-in for the kernel: a role team (its members' constants) scores
    ``table[first, second]``; it records every call's teams."""

    def __init__(self, table: dict[tuple[int, int], float], measure: type, k: int) -> None:
        self.table, self.measure, self.k, self.calls = table, measure, k, []

    def __call__(self, teams):
        self.calls.append(teams)
        half = (self.k + 1) // 2
        found = []
        for team in teams:
            assert len(team) == self.k and len(set(map(id, team[:half]))) == 1
            first, second = team[0], team[-1]
            score = self.table.get((first, second), -100.0)
            found.append(self.measure(0.0, 0.0, 0.0, score))
        return found


def ascend(widening5, table, start, k=4):
    scored = Scored(table, widening5.Measure, k)
    return widening5.role_constants(scored, k, list(range(5)), start), scored


def test_the_ascent_takes_second_then_first_and_stops_after_a_round_without_change(widening5):
    table = {(2, 2): 1.0, (2, 4): 3.0, (1, 4): 5.0}
    (first, second, best, rounds), scored = ascend(widening5, table, start=2)
    assert (first, second, best.team_fitness) == (1, 4, 5.0)
    assert rounds == 2 and len(scored.calls) == 4  # round 2 changed nothing
    # the first call varies SECOND with FIRST fixed at the start
    assert [team[-1] for team in scored.calls[0]] == list(range(5))
    assert {team[0] for team in scored.calls[0]} == {2}


def test_ties_go_to_the_earlier_constant_even_from_the_one_in_place(widening5):
    table = {(3, 3): 2.0, (3, 1): 2.0}  # SECOND: 1 ties with 3, which is in place
    (first, second, _, _), _ = ascend(widening5, table, start=3)
    assert (first, second) == (3, 1)


def test_the_ascent_stops_after_three_rounds(widening5):
    # a staircase: each half-round climbs one step, (i, i) -> (i, i + 1) -> (i + 1, i + 1)
    table = {(i, i): 2.0 * i for i in range(5)} | {(i, i + 1): 2.0 * i + 1 for i in range(4)}
    (first, second, best, rounds), scored = ascend(widening5, table, start=0)
    assert rounds == 3 and len(scored.calls) == 6
    assert (first, second, best.team_fitness) == (3, 3, 6.0)  # (4, 4) was not reached


def test_the_decision_over_two_outputs_reads_every_summary_row(widening5):
    """K = 4 and K = 8 run apart: --decide reads both Summary tables."""
    rows = []
    for k in widening5.TEAM_SIZES:
        rows += ["## Summary\n", "| design | task | dims | K | every criterion | missed |"]
        for design, name, dims in itertools.product(
            widening5.DESIGNS, widening5.HIERARCHIES, (2, 3)
        ):
            every = "yes" if design == "b" and name == "ca-gs-ma-corridor" else "no"
            rows.append(f"| {design.upper()} | {name} | {dims} | {k} | {every} | - |")
    assert "design B is chosen" in widening5.decide_from("\n".join(rows))[-1]
    one_k = "\n".join(rows[: len(rows) // 2])
    assert widening5.decide_from(one_k)[-1].startswith("Measured here:")


def test_a_steps_team_sizes_come_from_its_command_line_or_are_refused(widening, capsys):
    """widening.team_sizes, the K argument of widening3/4/6.py: none given means every
    team size of the criteria; a size outside them, or not a number, is one line on
    stderr and exit status 2."""
    small, large = widening.TEAM_SIZES
    assert widening.team_sizes([], "step.py") == (small, large)
    assert widening.team_sizes([str(large)], "step.py") == (large,)
    for bad in (["5"], ["four"], [str(small), "16"]):
        with pytest.raises(SystemExit) as stop:
            widening.team_sizes(bad, "step.py")
        assert stop.value.code == 2
        said = capsys.readouterr().err
        assert said.startswith("step.py: K must be among") and said.count("\n") == 1
