"""The hand-made composites of the fourth multi-agent widening step
(docs/multi-agent/widening-4.md; studies/multi-agent/passage/): the committed files
are what make_composites.py writes; with the passage sensor registered they load over
their hierarchies and read the clearances; COLLISIONAVOIDANCE there is the shipped
one (its rules, hence its commands) with the clearances declared in its state; and
the composites conclude what the design says, region by region."""

from __future__ import annotations

import itertools
from types import ModuleType

import pytest
from repo import REPO, load_script

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.primitives import load_primitive, shipped_primitive
from fuzzyevo.behaviors.tasks import example_composite, get_task
from fuzzyevo.fuzzy.inference import infer
from fuzzyevo.world import sensors

PASSAGE = REPO / "studies" / "multi-agent" / "passage"
HIERARCHIES = {
    "ca-gs-ma-corridor": "ca-gs-aa-passage",
    "ca-gs-ra-ma-corridor": "ca-gs-ra-aa-passage",
}


def load(name: str) -> ModuleType:
    return load_script(PASSAGE / f"{name}.py")


@pytest.fixture
def registered():
    sensor = load("passage_sensor").passage_sensor()
    with sensors.REGISTRY.temporarily(sensor.name, sensor):
        yield sensor


def test_the_committed_files_are_what_the_script_writes():
    for name, text in load("make_composites").FILES.items():
        assert (PASSAGE / name).read_text() == text, name


def composite(task: str, dims: int):
    tree = resolve_hierarchy(PASSAGE / f"{HIERARCHIES[task]}.toml")
    return example_composite(get_task(task), dims, tree)


@pytest.mark.parametrize("dims", [2, 3])
def test_the_composites_load_and_read_every_side(registered, dims):
    sides = {2: 2, 3: 4}[dims]
    for task in HIERARCHIES:
        ruleset = composite(task, dims)
        clearances = {v.name for v in ruleset.inputs if v.name.startswith("clearance-")}
        assert len(clearances) == sides


@pytest.mark.parametrize("dims", [2, 3])
def test_collision_avoidance_there_is_the_shipped_one(registered, dims):
    mine = load_primitive(str(PASSAGE / "collision-avoidance-passage.toml"))
    shipped = shipped_primitive("collision-avoidance")
    assert mine.ruleset(dims).rules == shipped.ruleset(dims).rules
    clearances = {f"clearance-{s}" for s in load("passage_sensor").SIDES[dims]}
    assert set(mine.state(dims)) == set(shipped.state(dims)) | clearances


def state(dims: int, clearance: float, agent_ttc: float, ttc: float = 1.0) -> dict[str, float]:
    sides = load("passage_sensor").SIDES[dims]
    values = {f"clearance-{s}": clearance for s in sides}
    return {**values, "agent-time-till-collision": agent_ttc, "time-till-collision": ttc}


def doas(ruleset, values: dict[str, float]) -> dict[str, float]:
    known = {v.name for v in ruleset.inputs}
    full = {name: 0.0 for name in known} | {k: v for k, v in values.items() if k in known}
    return infer(ruleset, full).values


@pytest.mark.parametrize(("dims", "task"), list(itertools.product([2, 3], HIERARCHIES)))
def test_outside_yields_and_inside_goes_on_keeping_right(registered, dims, task):
    ruleset = composite(task, dims)
    soon = 0.3  # agent-time-till-collision REAL_SOON or SOON (collision horizon 320)
    open_, close, tight = 1.0, 2.5 / 6.0, 0.2 / 6.0
    outside = doas(ruleset, state(dims, open_, soon))
    inside = doas(ruleset, state(dims, close, soon))
    hemmed = doas(ruleset, state(dims, tight, soon))
    # outside: AGENTAVOIDANCE FULL, GOALSEEK ZERO (yield)
    assert outside["agent-avoidance-doa"] > inside["agent-avoidance-doa"] > 0.5
    assert outside["goal-seek-doa"] < inside["goal-seek-doa"]
    # inside: the walls as sides (COLLISIONAVOIDANCE LOW), until a side is TIGHT
    assert inside["collision-avoidance-doa"] < 0.4 < hemmed["collision-avoidance-doa"]
    # no agent on a course: inside and outside alike, the shipped obstacle weights
    calm_in = doas(ruleset, state(dims, close, 1.0, ttc=0.05))
    calm_out = doas(ruleset, state(dims, open_, 1.0, ttc=0.05))
    assert calm_in["collision-avoidance-doa"] == pytest.approx(calm_out["collision-avoidance-doa"])


@pytest.mark.parametrize("dims", [2, 3])
def test_runaway_only_outside_a_passage_with_room_and_no_agent_on_a_course(registered, dims):
    """The review found the first composites without RUNAWAY ZERO inside a passage (at
    the mouths an outside rule firing a little then gave RUNAWAY its whole weight)."""
    ruleset = composite("ca-gs-ra-ma-corridor", dims)
    hazard = {"runaway-strength": 0.9}
    outside = doas(ruleset, {**state(dims, 1.0, 1.0, ttc=1.0), **hazard})
    inside = doas(ruleset, {**state(dims, 2.5 / 6.0, 1.0, ttc=1.0), **hazard})
    mouth = doas(ruleset, {**state(dims, 5.2 / 6.0, 1.0, ttc=1.0), **hazard})  # OPEN 0.7
    assert outside["runaway-doa"] > 0.7 > 0.3 > inside["runaway-doa"]
    assert inside["runaway-doa"] < mouth["runaway-doa"] < outside["runaway-doa"]
    courses = doas(ruleset, {**state(dims, 1.0, 0.3, ttc=1.0), **hazard})
    assert courses["runaway-doa"] < 0.3  # an agent on a course: ZERO
