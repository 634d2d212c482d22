"""The decision rule the multi-agent widening steps share (studies/multi-agent/
widening.py's ``decide``, docs/multi-agent/criteria.md): a step qualifies only when
some task meets every criterion for every team size in 2D and some task does in 3D,
and says that it has not measured enough when a team size is missing."""

from __future__ import annotations

import importlib.util
import itertools
from types import ModuleType

import pytest
from repo import REPO

TASKS = ("task-a", "task-b")


@pytest.fixture(scope="module")
def widening() -> ModuleType:
    path = REPO / "studies" / "multi-agent" / "widening.py"
    spec = importlib.util.spec_from_file_location("widening_under_test", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
