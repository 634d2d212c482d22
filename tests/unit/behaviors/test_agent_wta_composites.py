"""The sixth multi-agent widening step (docs/multi-agent/widening-6.md,
studies/multi-agent/wta/): its hierarchies are the shipped ones fused by
winner-take-all over the shipped primitives; their hand-made composites load as their
examples and give the priority order the statement says, state by state; the
measurement's control reads the fusion-free rows of the committed criteria output."""

from __future__ import annotations

import itertools

import pytest
from repo import REPO, load_script

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import example_composite, get_task
from fuzzyevo.fuzzy.inference import infer

WTA = REPO / "studies" / "multi-agent" / "wta"
TASKS = {"crossing": "gs-aa", "ca-gs-ma": "ca-gs-aa", "ca-gs-ra-ma": "ca-gs-ra-aa"}
#: a value in the middle of each time term (over the collision horizon)
TIME = {"NOW": 0.04, "REAL_SOON": 0.16, "SOON": 0.32, "LONG_TIME": 0.62, "DISTANT": 0.95}
PUSH = {"ZERO": 0.0, "MEDIUM": 0.52}


@pytest.mark.parametrize("name", TASKS)
def test_the_hierarchies_are_the_shipped_ones_fused_by_winner_take_all(name):
    task = get_task(name)
    wta = resolve_hierarchy(WTA / f"{TASKS[name]}.toml")
    shipped = task.default_hierarchy()
    assert wta.fusion == "winner-take-all" and shipped.fusion == "center-of-sums"
    assert [p.name for p in wta.primitives()] == [p.name for p in shipped.primitives()]
    for mine, theirs, dims in itertools.product(wta.primitives(), shipped.primitives(), (2, 3)):
        if mine.name == theirs.name:
            assert mine.ruleset(dims).rules == theirs.ruleset(dims).rules


def expected(obstacle: str, agent: str, push: str, name: str) -> str:
    """The statement's priority order for one state."""
    soon = ("NOW", "REAL_SOON", "SOON")
    if name != "crossing" and obstacle == "NOW":
        return "collision-avoidance"
    if agent in ("NOW", "REAL_SOON"):
        return "agent-avoidance"
    if name != "crossing" and obstacle in ("REAL_SOON", "SOON"):
        return "collision-avoidance"  # ties with an agent SOON go to it, first in pre-order
    if agent == "SOON":
        return "agent-avoidance"
    if name == "ca-gs-ra-ma" and push != "ZERO":
        return "runaway"
    assert obstacle not in soon and agent not in soon
    return "goal-seek"


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("name", TASKS)
def test_the_hand_made_composites_are_the_stated_priority_order(name, dims):
    task = get_task(name)
    composite = example_composite(task, dims, resolve_hierarchy(WTA / f"{TASKS[name]}.toml"))
    obstacles = TIME if name != "crossing" else {"-": 0.0}
    pushes = PUSH if name == "ca-gs-ra-ma" else {"ZERO": 0.0}
    for (obstacle, o), (agent, a), (push, p) in itertools.product(
        obstacles.items(), TIME.items(), pushes.items()
    ):
        state = {v.name: 0.5 for v in composite.inputs} | {"agent-time-till-collision": a}
        if name != "crossing":
            state["time-till-collision"] = o
        if name == "ca-gs-ra-ma":
            state["runaway-strength"] = p
        doas = infer(composite, state).values
        ranked = sorted(doas, key=lambda n: -doas[n])
        want = expected(obstacle, agent, push, name)
        top = doas[ranked[0]]
        # a stated tie (an obstacle and an agent both SOON) goes to the first in pre-order
        tied = [n for n in ranked if doas[n] > top - 1e-9]
        assert f"{want}-doa" == tied[0], (obstacle, agent, push, doas)
        if not (obstacle == "SOON" and agent == "SOON"):
            assert len(tied) == 1 and doas[ranked[1]] < top - 0.05, (obstacle, agent, push)


def test_the_control_reads_the_fusion_free_rows_of_the_committed_output():
    study = load_script(REPO / "studies" / "multi-agent" / "widening6.py", "widening6_under_test")
    text = (REPO / "docs" / "multi-agent" / "criteria-output.md").read_text()
    rows = study.rows_of(text, "ca-gs-ra-ma", 2, 4)
    assert [r.split(" | ")[0] for r in rows] == [
        "| straight line",
        "| single-agent composite",
        "| collision-avoidance alone",
        "| goal-seek alone",
        "| runaway alone",
        "| agent-avoidance alone",
    ]
    assert rows[0] == "| straight line | 0% | 48% | 75% | -157.5 |"


@pytest.mark.parametrize("dims", [2, 3])
def test_a_felt_push_puts_runaway_first_wherever_no_collision_is_soon(dims):
    """Item 4 over the whole region, not only at the terms' middles: both collision
    times at or beyond 0.5 (no membership in SOON or sooner, LONG_TIME and DISTANT
    overlapping between 0.75 and 0.85) and a push from LOW's core up. The first
    version of the file missed this between 0.77 and 0.83 (review, after the first
    run): its 'NOT DISTANT AND NOT LONG_TIME' rules fired at 0.5 in the overlap."""
    task = get_task("ca-gs-ra-ma")
    composite = example_composite(task, dims, resolve_hierarchy(WTA / "ca-gs-ra-aa.toml"))
    times = [0.5 + 0.02 * i for i in range(26)]
    for o, a, push in itertools.product(times, times, (0.15, 0.3, 0.52, 0.85)):
        state = {v.name: 0.5 for v in composite.inputs} | {
            "time-till-collision": o,
            "agent-time-till-collision": a,
            "runaway-strength": push,
        }
        doas = infer(composite, state).values
        assert max(doas, key=lambda n: doas[n]) == "runaway-doa", (o, a, push, doas)
