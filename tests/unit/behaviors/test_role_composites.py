"""The role composites of the fifth multi-agent widening step
(docs/multi-agent/widening-5.md; studies/multi-agent/roles/): the committed files are
what make_roles.py writes; with the passage sensor registered they load over the
passage hierarchies; and they conclude what the design says. FIRST and SECOND differ
only outside a passage with an agent on a course (FIRST goes on, SECOND gives way,
from LONG_TIME); designs A and B only inside a passage with one (the walls as sides,
or by their time); everywhere else every role composite is the fourth step's."""

from __future__ import annotations

import itertools
from types import ModuleType

import pytest
from repo import REPO, load_script

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import example_composite, get_task
from fuzzyevo.fuzzy.inference import infer
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.world import sensors

STUDY = REPO / "studies" / "multi-agent"
ROLES = STUDY / "roles"
PASSAGE = STUDY / "passage"
TASKS = {"ca-gs-aa": "ca-gs-ma-corridor", "ca-gs-ra-aa": "ca-gs-ra-ma-corridor"}
#: agent-time-till-collision (steps / 320) in the middle of each term
TIMES = {"NOW": 0.04, "REAL_SOON": 0.16, "SOON": 0.32, "LONG_TIME": 0.62, "DISTANT": 0.95}
#: a clearance (normalized by 6) in the middle of each term
CLEARANCES = {"TIGHT": 0.2 / 6, "CLOSE": 2.5 / 6, "OPEN": 1.0}


def load(path) -> ModuleType:
    return load_script(path)


@pytest.fixture(scope="module")
def registered():
    sensor = load(PASSAGE / "passage_sensor.py").passage_sensor()
    with sensors.REGISTRY.temporarily(sensor.name, sensor):
        yield sensor


def test_the_committed_files_are_what_the_script_writes():
    written = load(ROLES / "make_roles.py").files()
    assert len(written) == 16
    for name, text in written.items():
        assert (ROLES / name).read_text() == text, name
    assert {p.name for p in ROLES.glob("*.rules")} == set(written)


def role(design: str, which: str, hierarchy: str, dims: int):
    """The role composite, parsed over its passage hierarchy's composite variables."""
    tree = resolve_hierarchy(PASSAGE / f"{hierarchy}-passage.toml")
    example = example_composite(get_task(TASKS[hierarchy]), dims, tree)
    path = ROLES / f"{design}-{which}-{hierarchy}-{dims}d.rules"
    return parse_ruleset(
        path.read_text(), str(path), inputs=example.inputs, outputs=example.outputs
    ), example


def doas(ruleset, values: dict[str, float]) -> dict[str, float]:
    known = {v.name for v in ruleset.inputs}
    full = {name: 0.0 for name in known} | {k: v for k, v in values.items() if k in known}
    return infer(ruleset, full).values


def states(dims: int):
    """Every (clearance term, agent time, obstacle time) at the terms' middles, with
    a hazard near: (inside a passage?, agent on a course?, the input values)."""
    sides = ("left", "right") if dims == 2 else ("left", "right", "up", "down")
    for clearance, agent, obstacle in itertools.product(CLEARANCES, TIMES, TIMES):
        values = {f"clearance-{s}": CLEARANCES[clearance] for s in sides}
        values |= {
            "agent-time-till-collision": TIMES[agent],
            "time-till-collision": TIMES[obstacle],
            "runaway-strength": 0.9,
        }
        yield clearance != "OPEN", agent, values


@pytest.mark.parametrize(("dims", "hierarchy"), list(itertools.product([2, 3], TASKS)))
def test_roles_and_designs_differ_only_where_the_design_says(registered, dims, hierarchy):
    a_first, fourth = role("a", "first", hierarchy, dims)
    a_second, _ = role("a", "second", hierarchy, dims)
    b_first, _ = role("b", "first", hierarchy, dims)
    b_second, _ = role("b", "second", hierarchy, dims)
    differed = {"roles": 0, "designs": 0}
    for inside, agent, values in states(dims):
        on_course = agent in ("NOW", "REAL_SOON", "SOON")
        first, second = doas(a_first, values), doas(a_second, values)
        if inside or agent == "DISTANT":  # the roles agree, with widening 4 in design A
            assert first == pytest.approx(second)
            assert doas(b_first, values) == pytest.approx(doas(b_second, values))
        else:
            differed["roles"] += first != pytest.approx(second)
        if not (inside and on_course):  # the designs agree
            assert doas(b_first, values) == pytest.approx(first)
            assert doas(b_second, values) == pytest.approx(second)
        else:
            differed["designs"] += doas(b_first, values) != pytest.approx(first)
        if inside or not on_course:
            # FIRST, but outside with an agent on a course, is the fourth step's
            assert first == pytest.approx(doas(fourth, values))
    assert differed["roles"] > 0 and differed["designs"] > 0


@pytest.mark.parametrize(("dims", "hierarchy"), list(itertools.product([2, 3], TASKS)))
def test_outside_first_goes_on_and_second_gives_way_from_long_time(registered, dims, hierarchy):
    first, _ = role("a", "first", hierarchy, dims)
    second, _ = role("a", "second", hierarchy, dims)
    sides = ("left", "right") if dims == 2 else ("left", "right", "up", "down")
    open_ = {f"clearance-{s}": 1.0 for s in sides}
    for agent in ("REAL_SOON", "SOON", "LONG_TIME"):
        values = open_ | {"agent-time-till-collision": TIMES[agent], "time-till-collision": 0.95}
        go, wait = doas(first, values), doas(second, values)
        assert wait["agent-avoidance-doa"] > 0.9 and wait["goal-seek-doa"] < 0.1, agent
        if agent != "LONG_TIME":  # FIRST: AGENTAVOIDANCE HIGH, GOALSEEK LOW
            assert 0.5 < go["agent-avoidance-doa"] < 0.9 and 0.1 < go["goal-seek-doa"] < 0.5
        else:  # FIRST: no course yet (AGENTAVOIDANCE LOW, GOALSEEK HIGH)
            assert go["agent-avoidance-doa"] < 0.5 < go["goal-seek-doa"]
        if hierarchy == "ca-gs-ra-aa":  # neither flees a hazard with an agent on a course
            hazard = values | {"runaway-strength": 0.9}
            assert doas(second, hazard)["runaway-doa"] < 0.1
            if agent != "LONG_TIME":
                assert doas(first, hazard)["runaway-doa"] < 0.1


@pytest.mark.parametrize("dims", [2, 3])
def test_design_b_weighs_the_walls_by_their_time_inside(registered, dims):
    a, _ = role("a", "first", "ca-gs-aa", dims)
    b, _ = role("b", "first", "ca-gs-aa", dims)
    sides = ("left", "right") if dims == 2 else ("left", "right", "up", "down")
    close = {f"clearance-{s}": 2.5 / 6 for s in sides} | {"agent-time-till-collision": 0.32}
    now, distant = close | {"time-till-collision": 0.04}, close | {"time-till-collision": 0.95}
    # A: the walls as sides, LOW whatever their time; B: FULL at NOW, ZERO when DISTANT
    assert doas(a, now)["collision-avoidance-doa"] == pytest.approx(
        doas(a, distant)["collision-avoidance-doa"]
    )
    assert (
        doas(b, now)["collision-avoidance-doa"]
        > 0.9
        > 0.1
        > doas(b, distant)["collision-avoidance-doa"]
    )
