"""The AGENTAVOIDANCE whose rules always fire (docs/multi-agent/widening.md, the first
widening step of the multi-agent search; files in studies/multi-agent/always/): the
variant is the shipped primitive plus one steering rule where the shipped one is
silent; it fires (and keeps right) where the shipped one has no opinion, and in every
state; its six hierarchies (designs A and B) load as hierarchies the multi-agent
tasks' controllers accept, with the same composite variables as the tasks' own; the
hand-made composites silence it when no agent is on a course."""

from __future__ import annotations

import itertools

import pytest
from repo import REPO

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.primitives import load_primitive, shipped_primitive
from fuzzyevo.behaviors.tasks import controller_variables, example_composite, get_task
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.fuzzy.inference import infer
from fuzzyevo.fuzzy.rules import used_inputs
from fuzzyevo.world.features import motors

ALWAYS = REPO / "studies" / "multi-agent" / "always"
AA = "agent-avoidance"
#: hierarchy (without its design's suffix) -> the multi-agent task that runs it
TASKS = {"gs-aa": "crossing", "ca-gs-aa": "ca-gs-ma", "ca-gs-ra-aa": "ca-gs-ra-ma"}
FAMILY_5_GOAL_SEEK = REPO / "studies" / "coordination" / "always" / "goal-seek.toml"


def variant():
    return load_primitive(str(ALWAYS / "agent-avoidance.toml"))


def turn(dims: int) -> str:
    return "steer-dir" if dims == 2 else "steer-dir-theta"


def sensed(dims: int, ttc: float, direction: float, gap: float, phi: float = 0.0) -> dict:
    where = {"agent-dir": direction} if dims == 2 else {"agent-dir-theta": direction}
    if dims == 3:
        where["agent-dir-phi"] = phi
    return {**where, "agent-time-till-collision": ttc, "agent-distance": gap}


def hierarchy(name: str, design: str) -> Hierarchy:
    return resolve_hierarchy(ALWAYS / f"{name}-{design}.toml")


@pytest.mark.parametrize("dims", [2, 3])
def test_the_variant_is_the_shipped_primitive_and_one_rule(dims):
    """The same name, state and priority; the shipped rules, and one more: DISTANT
    concludes steering RIGHT and nothing else (no yield: see widening.md)."""
    shipped, mine = shipped_primitive(AA), variant()
    assert (mine.name, mine.priority) == (shipped.name, shipped.priority)
    assert mine.state(dims) == shipped.state(dims)
    old, new = shipped.ruleset(dims).rules, mine.ruleset(dims).rules
    extra = [r for r in new if r not in old]
    assert len(new) == len(old) + 1 and all(r in new for r in old) and len(extra) == 1
    (consequent,) = extra[0].consequents
    assert (consequent.variable, consequent.term) == (turn(dims), "RIGHT")
    assert set(used_inputs(mine.ruleset(dims))) == set(mine.state(dims))


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("direction", [-0.9, -0.3, 0.0, 0.3, 0.9])
def test_it_keeps_right_where_the_shipped_one_is_silent(dims, direction):
    """No agent on a course (DISTANT): the shipped primitive fires no motor rule; the
    variant turns right (RIGHT's centroid is about 0.54), and says nothing of speed."""
    state = sensed(dims, 1.0, direction, 0.5)
    shipped = infer(shipped_primitive(AA).ruleset(dims), state)
    assert not any(shipped.fired[m] for m in motors(dims))
    out = infer(variant().ruleset(dims), state)
    assert out.fired[turn(dims)] and out.values[turn(dims)] > 0.4
    assert not out.fired["steer-speed"]


@pytest.mark.parametrize("dims", [2, 3])
def test_some_steering_rule_fires_in_every_state(dims):
    """Its rules always fire: over a grid of times, directions, gaps (and in 3D
    elevations), including the terms' crossings, the azimuth is always concluded."""
    rules = variant().ruleset(dims)
    times = (0.0, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 0.9, 1.0)
    directions = (-1.0, -0.5, -0.3, -0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15, 0.3, 0.5, 1.0)
    gaps = (0.0, 0.1, 0.25, 0.45, 0.6, 0.8, 1.0)
    phis = (-0.8, -0.15, 0.0, 0.15, 0.8) if dims == 3 else (0.0,)
    for ttc, direction, gap, phi in itertools.product(times, directions, gaps, phis):
        out = infer(rules, sensed(dims, ttc, direction, gap, phi))
        assert out.fired[turn(dims)], (ttc, direction, gap, phi)


@pytest.mark.parametrize("name", sorted(TASKS))
@pytest.mark.parametrize("design", ["a", "b"])
@pytest.mark.parametrize("dims", [2, 3])
def test_the_hierarchies_load_and_the_tasks_controllers_accept_them(name, design, dims):
    """Each design's hierarchy has the task's primitives by name (the variant in place
    of AGENTAVOIDANCE; in B, family 5's GOALSEEK), the same composite variables as the
    task's own hierarchy (so the constant composites and grammars fit), and its
    hand-made composite compiles under the task's controller."""
    tree, task = hierarchy(name, design), get_task(TASKS[name])
    assert tuple(p.name for p in tree.primitives()) == task.primitives
    by_name = {p.name: p.ruleset(dims).rules for p in tree.primitives()}
    assert by_name[AA] == variant().ruleset(dims).rules
    goal_seek = load_primitive(str(FAMILY_5_GOAL_SEEK)) if design == "b" else None
    expected = goal_seek or shipped_primitive("goal-seek")
    assert by_name["goal-seek"] == expected.ruleset(dims).rules
    if design == "b":
        assert by_name["goal-seek"] != shipped_primitive("goal-seek").ruleset(dims).rules
    for other in set(by_name) - {AA, "goal-seek"}:
        assert by_name[other] == shipped_primitive(other).ruleset(dims).rules
    controller = Controller.for_evolution(task, dims, "full", tree)
    assert controller.tree_spec is tree
    assert controller_variables(task, dims, "full", tree) == controller_variables(
        task, dims, "full"
    )
    example = example_composite(task, dims, tree)
    pack, _, first = controller.compiled([example])
    assert pack.size == first + 1


@pytest.mark.parametrize("name", sorted(TASKS))
@pytest.mark.parametrize("dims", [2, 3])
def test_the_hand_made_composite_silences_the_variant_when_no_one_is_near(name, dims):
    tree, task = hierarchy(name, "a"), get_task(TASKS[name])
    example = example_composite(task, dims, tree)
    assert example == example_composite(task, dims, hierarchy(name, "b"))
    free = {v.name: 1.0 for v in example.inputs}  # every time DISTANT
    free.update({v.name: 0.0 for v in example.inputs if v.name.endswith("-strength")})
    far = infer(example, free).values
    now = infer(example, {**free, "agent-time-till-collision": 0.0}).values
    assert far[f"{AA}-doa"] < 0.05 and far["goal-seek-doa"] > 0.9
    assert now[f"{AA}-doa"] > 0.9 and now["goal-seek-doa"] < 0.05
