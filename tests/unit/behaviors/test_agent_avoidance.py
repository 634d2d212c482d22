"""AGENTAVOIDANCE (issue 23) and the hierarchies that use it: the shipped files parse
and are found by name, the primitive's rules follow the convention their header
states (keep right: steer RIGHT, positive, for an agent ahead on a collision course;
no opinion when the collision is DISTANT), the hierarchies compile with example
composites that read the agent sensors, and in hand-built team scenarios (not any
task's standard environments) the GS-AA example brings every agent to its goal where
GOALSEEK alone collides."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import SHIPPED as SHIPPED_HIERARCHIES
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy, shipped_hierarchy
from fuzzyevo.behaviors.primitives import SHIPPED, shipped_primitive
from fuzzyevo.behaviors.tasks import Task, example_composite
from fuzzyevo.fuzzy.inference import infer
from fuzzyevo.fuzzy.rules import Ruleset, used_inputs
from fuzzyevo.world.environments import Environment, EnvironmentBatch
from fuzzyevo.world.features import motors
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES

AA = "agent-avoidance"
HIERARCHIES = {
    "gs-aa": ("goal-seek", AA),
    "ca-gs-aa": ("collision-avoidance", "goal-seek", AA),
    "ca-gs-ra-aa": ("collision-avoidance", "goal-seek", "runaway", AA),
}


def turn(dims: int) -> str:
    return "steer-dir" if dims == 2 else "steer-dir-theta"


def sensed(dims: int, ttc: float, direction: float, gap: float = 1.0, phi: float = 0.0) -> dict:
    """The primitive's state: the agent on a course at ``direction`` (left negative)."""
    if dims == 2:
        where = {"agent-dir": direction}
    else:
        where = {"agent-dir-theta": direction, "agent-dir-phi": phi}
    return {**where, "agent-time-till-collision": ttc, "agent-distance": gap}


@pytest.mark.parametrize("dims", [2, 3])
def test_the_primitive_is_shipped_and_parses(dims):
    assert AA in SHIPPED
    primitive = shipped_primitive(AA)
    assert primitive.name == AA and primitive.priority == "agent-avoidance-priority"
    assert primitive.dims() == (2, 3)
    ruleset = primitive.ruleset(dims)
    assert [v.name for v in ruleset.outputs] == [*motors(dims), "agent-avoidance-priority"]
    reads = primitive.state(dims)
    assert set(used_inputs(ruleset)) == set(reads)
    assert "agent-time-till-collision" in reads and "agent-distance" in reads
    assert ("agent-dir" in reads) == (dims == 2)
    assert ("agent-dir-phi" in reads) == (dims == 3)
    assert primitive.motor_part(dims).rules and primitive.priority_part(dims).rules


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("ttc", [0.05, 0.15, 0.3, 0.6])
@pytest.mark.parametrize("gap", [1.0, 0.6, 0.25])
def test_an_agent_dead_ahead_on_a_course_makes_it_turn_right(dims, ttc, gap):
    """Keep right: steer RIGHT is positive (the simulator turns by -steer * max_turn in
    yaw, LEFT negative), near or far, soon or late; the sooner, the slower."""
    out = infer(shipped_primitive(AA).ruleset(dims), sensed(dims, ttc, 0.0, gap))
    assert out.fired[turn(dims)] and out.values[turn(dims)] > 0.3
    if ttc < 0.25:
        assert out.values["steer-speed"] < 0.0


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("direction", [-0.9, -0.3, -0.1, 0.0, 0.1, 0.3, 0.9])
def test_no_collision_course_no_opinion(dims, direction):
    """agent-time-till-collision DISTANT (1: no agent on a course): no motor rule fires,
    and the priority is ZERO."""
    out = infer(shipped_primitive(AA).ruleset(dims), sensed(dims, 1.0, direction, 0.5))
    assert not any(out.fired[m] for m in motors(dims))
    assert out.values["agent-avoidance-priority"] < 0.1
    now = infer(shipped_primitive(AA).ruleset(dims), sensed(dims, 0.0, direction, 0.5))
    assert now.values["agent-avoidance-priority"] > 0.6


@pytest.mark.parametrize("dims", [2, 3])
def test_the_convention_side_by_side(dims):
    """Far: on the right give way (turn right), on the left stand on (no turn to speak
    of). Near: turn away from its side. Priority to the right: the one that has the
    other on its right slows down, the one that has it on its left speeds up."""
    rules = shipped_primitive(AA).ruleset(dims)

    def out(direction, gap, ttc=0.3):
        return infer(rules, sensed(dims, ttc, direction, gap)).values

    assert out(0.3, 1.0)[turn(dims)] > 0.3  # on the right, far: behind it
    assert abs(out(-0.3, 1.0)[turn(dims)]) < 0.05  # on the left, far: stand on
    assert out(0.3, 0.25)[turn(dims)] < -0.3  # on the right, near: away, left
    assert out(-0.3, 0.25)[turn(dims)] > 0.3  # on the left, near: away, right
    assert out(0.5, 0.2, 0.0)["steer-speed"] < 0.0  # beside, on the right: yield
    assert out(-0.5, 0.2, 0.0)["steer-speed"] > 0.0  # beside, on the left: the way


def test_in_3d_the_lower_yields_and_each_keeps_to_its_side():
    rules = shipped_primitive(AA).ruleset(3)
    above = infer(rules, sensed(3, 0.0, 0.0, 0.2, phi=0.8)).values  # the other above
    below = infer(rules, sensed(3, 0.0, 0.0, 0.2, phi=-0.8)).values  # the other below
    assert above["steer-dir-phi"] < -0.3 and below["steer-dir-phi"] > 0.3
    assert above["steer-speed"] < 0.0 < below["steer-speed"]


@pytest.mark.parametrize("name", sorted(HIERARCHIES))
@pytest.mark.parametrize("dims", [2, 3])
def test_the_hierarchies_load_by_name_and_compile(name, dims):
    assert name in SHIPPED_HIERARCHIES
    tree = shipped_hierarchy(name)
    assert resolve_hierarchy(name) is tree
    assert tuple(p.name for p in tree.primitives()) == HIERARCHIES[name]
    example = hand_made(name, dims)
    assert {v.name for v in example.outputs} == {f"{b}-doa" for b in HIERARCHIES[name]}
    assert "agent-time-till-collision" in used_inputs(example)  # reads the agent sensors
    if "collision-avoidance" in HIERARCHIES[name]:
        assert "time-till-collision" in used_inputs(example)
    for needs in (False, True):
        layout = tree.layout(dims, needs)
        assert len(layout.tree.node_ruleset) == 1 + len(HIERARCHIES[name])
    pack, _, first = controller(name, dims).compiled([example])
    assert pack.size == first + 1


@pytest.mark.parametrize("name", sorted(HIERARCHIES))
@pytest.mark.parametrize("dims", [2, 3])
def test_the_example_weighs_agent_avoidance_by_the_agent_collision(name, dims):
    """The sooner an agent collision, the more AGENTAVOIDANCE and the less GOALSEEK."""
    example = hand_made(name, dims)
    free = {v.name: 1.0 for v in example.inputs}  # every time DISTANT, every gap FAR
    free.update({v.name: 0.0 for v in example.inputs if v.name.endswith(("-dir", "-strength"))})
    free.update({v.name: 0.0 for v in example.inputs if "-dir-" in v.name})
    far = infer(example, free).values
    soon = infer(example, {**free, "agent-time-till-collision": 0.15}).values
    now = infer(example, {**free, "agent-time-till-collision": 0.0}).values
    assert far[f"{AA}-doa"] < 0.05 and far["goal-seek-doa"] > 0.9
    assert far[f"{AA}-doa"] < soon[f"{AA}-doa"] < now[f"{AA}-doa"]
    assert far["goal-seek-doa"] > soon["goal-seek-doa"] > now["goal-seek-doa"]


# ------------------------------------------------------------------ team scenarios


def hand_made(name: str, dims: int) -> Ruleset:
    tree = shipped_hierarchy(name)
    return example_composite(task(name), dims, tree)


def task(name: str) -> Task:
    """A throwaway task over the hierarchy (the multi-agent tasks are not registered
    here; the scenarios are hand-built)."""
    return Task(f"scenario-{name}", ("full",), obstacles=True, hazards=True, hierarchy=name)


def controller(name: str, dims: int) -> Controller:
    return Controller(task(name), dims, "hierarchy", shipped_hierarchy(name))


def agent(dims: int, start, goal) -> Environment:
    """An agent from ``start`` heading straight at ``goal``; no obstacles or hazards."""
    start, goal = np.array(start, float), np.array(goal, float)
    d = goal - start
    pitch = math.atan2(d[2], math.hypot(d[0], d[1])) if dims == 3 else 0.0
    empty = np.zeros((0, 3))
    return Environment(
        dims, start, math.atan2(d[1], d[0]), pitch, goal, empty, np.zeros(0), empty, np.zeros(0)
    )


def run_team(name: str, dims: int, agents: list[Environment], composite: Ruleset | None = None):
    """One team episode (agent ``a`` in environment ``a``): outcomes, closest approach."""
    composite = composite or hand_made(name, dims)
    params = WorldParams(agents=len(agents), max_steps=1000)
    result = controller(name, dims).run(
        [composite], EnvironmentBatch.of(agents), params, record=True
    )
    path = result.trajectories
    closest = min(
        np.nanmin(np.linalg.norm(path[i] - path[j], axis=1))
        for i in range(len(agents))
        for j in range(i)
    )
    return [OUTCOMES[o] for o in result.outcome], closest


def goal_seek_only(name: str, dims: int) -> Ruleset:
    """GOALSEEK at FULL whatever the state: the agents do not avoid each other."""
    text = (
        "IF agent-distance IS FAR THEN goal-seek-doa IS FULL\n"
        "IF agent-distance IS NOT FAR THEN goal-seek-doa IS FULL\n"
    )
    return shipped_hierarchy(name).composite_ruleset("coordinate", dims, text, "gs-only")


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("offset", [0.0, 0.5])
def test_two_agents_head_on_both_reach_their_goals(dims, offset):
    """Head-on, 40 apart (their lanes ``offset`` apart): GOALSEEK alone collides; with
    the GS-AA example both keep right, pass each other and arrive."""
    team = [
        agent(dims, (-20, 0, 0), (20, 0, 0)),
        agent(dims, (20, offset, 0), (-20, offset, 0)),
    ]
    blind, _ = run_team("gs-aa", dims, team, goal_seek_only("gs-aa", dims))
    assert blind == ["agent-collision", "agent-collision"]
    outcomes, closest = run_team("gs-aa", dims, team)
    assert outcomes == ["goal", "goal"]
    assert closest > 2.0  # agent_radius 0.5: they met nowhere near


@pytest.mark.parametrize("dims", [2, 3])
def test_four_agents_crossing_at_a_point_all_arrive(dims):
    """A circle of four (radius 25), each heading for the antipode."""
    team = []
    for k in range(4):
        a = math.pi / 2 * k
        p = np.array([25 * math.cos(a), 25 * math.sin(a), 0.0])
        team.append(agent(dims, p, -p))
    outcomes, _ = run_team("gs-aa", dims, team)
    assert outcomes == ["goal"] * 4


def test_two_agents_one_above_the_other_part_in_3d():
    """Mirror images in z, each with its goal beyond the other: only a rule that is not
    mirror-symmetric (the lower yields) can part them; they do, and arrive."""
    team = [agent(3, (-14, -14, 14), (14, 14, -14)), agent(3, (-14, -14, -14), (14, 14, 14))]
    outcomes, closest = run_team("gs-aa", 3, team)
    assert outcomes == ["goal", "goal"] and closest > 1.0
