"""The `passage` sensor of the fourth multi-agent widening step
(docs/multi-agent/widening-4.md; studies/multi-agent/passage/): its gaps at the
points the statement gives, by hand, in the corridor's geometry; the compiled gap
equals the definition computed obstacle by obstacle; its terms are a partition."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pytest
from repo import REPO, load_script

from fuzzyevo.world.params import WorldParams

PATH = REPO / "studies" / "multi-agent" / "passage" / "passage_sensor.py"
passage = load_script(PATH)

AGENT_RADIUS = WorldParams().agent_radius
S = 9.0  # the corridor's lattice spacing: WALL_RADIUS 6 + WIDTH 6 / 2
SIDE_X = (-9.0, -4.5, 0.0, 4.5, 9.0)  # the corridor's sides and the plate's inner pair


class Obstacles(NamedTuple):
    obstacle_centers: np.ndarray
    obstacle_radii: np.ndarray
    obstacle_count: np.ndarray


def corridor_2d() -> Obstacles:
    centers = [(x, y, 0.0) for x in SIDE_X for y in (S, -S)]
    return Obstacles(np.array([centers]), np.full((1, len(centers)), 6.0), np.array([len(centers)]))


def gap(env: Obstacles, position, direction) -> float:
    return passage._gap(*position, *direction, 0, env, AGENT_RADIUS)


LEFT, RIGHT = (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)  # heading +x


def test_the_corridor_reads_as_the_statement_says():
    env = corridor_2d()
    assert AGENT_RADIUS == 0.5
    # on the axis, at a side obstacle's plane: 9 - 6 - 0.5 exactly
    assert gap(env, (0.0, 0.0, 0.0), LEFT) == 2.5 == gap(env, (0.0, 0.0, 0.0), RIGHT)
    # y off the axis: 2.5 - y on the near side, 2.5 + y on the far side
    for y in (0.5, 1.0, 1.5, 2.0):
        assert gap(env, (0.0, y, 0.0), LEFT) == pytest.approx(2.5 - y, abs=1e-12)
        assert gap(env, (0.0, y, 0.0), RIGHT) == pytest.approx(2.5 + y, abs=1e-12)
    # halfway between two side obstacles the agent can move 9 - sqrt(6.5^2 - 2.25^2)
    halfway = 9.0 - math.sqrt(6.5**2 - 2.25**2)
    assert gap(env, (2.25, 0.0, 0.0), LEFT) == pytest.approx(halfway, abs=1e-12)
    assert 2.90 < halfway < 2.91
    # within an obstacle's reach: 0; outside the corridor, parallel to the plate: none
    assert gap(env, (0.0, 2.6, 0.0), LEFT) == 0.0
    assert gap(env, (-16.0, 0.0, 0.0), LEFT) == math.inf
    # a side ray meeting the end obstacle at (-9, 9) head on: 20 - 9 - 6.5
    assert gap(env, (-20.0, 9.0, 0.0), (1.0, 0.0, 0.0)) == pytest.approx(4.5, abs=1e-12)


def test_exactly_at_the_range_a_side_reads_one_and_just_inside_less():
    """An obstacle whose reach is 6 (the range) to the left, then a little nearer."""
    from fuzzyevo.world.step import Agent

    for y, expected in ((12.5, 1.0), (12.5 - 1e-9, (6.0 - 1e-9) / 6.0)):
        env = Obstacles(np.array([[(0.0, y, 0.0)]]), np.array([[6.0]]), np.array([1]))
        row = np.zeros(2)
        agent = Agent(0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0)
        passage.passage_clearances(row, 0, False, agent, 0, env, World(AGENT_RADIUS))
        assert row[0] == pytest.approx(expected, abs=1e-15) and row[1] == 1.0
        assert (row[0] == 1.0) == (y == 12.5)


def test_the_compiled_gap_is_the_definition():
    env = corridor_2d()
    rng = np.random.default_rng(4)
    for _ in range(2000):
        position = np.append(rng.uniform(-20, 20, 2), 0.0)
        angle = rng.uniform(-math.pi, math.pi)
        direction = np.array([math.cos(angle), math.sin(angle), 0.0])
        expected = passage.gap_by_hand(
            position, direction, env.obstacle_centers[0], env.obstacle_radii[0], AGENT_RADIUS
        )
        found = gap(env, tuple(position), tuple(direction))
        if math.isinf(expected):
            assert math.isinf(found)
        else:
            assert found == pytest.approx(expected, rel=1e-12, abs=1e-12)


def tube_3d() -> Obstacles:
    """The 3D corridor's sides: the eight spheres round the axis per ring."""
    rings = [(i * S, j * S) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)]
    centers = [(x, y, z) for x in SIDE_X for y, z in rings]
    return Obstacles(np.array([centers]), np.full((1, len(centers)), 6.0), np.array([len(centers)]))


class World(NamedTuple):
    agent_radius: float


def test_the_tube_reads_close_on_all_four_sides_and_the_frame_turns_with_the_agent():
    from fuzzyevo.world.step import Agent

    env = tube_3d()
    for direction in (LEFT, RIGHT, (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)):
        assert gap(env, (0.0, 0.0, 0.0), direction) == 2.5
    rng = np.random.default_rng(9)
    for _ in range(300):
        yaw, pitch = rng.uniform(-math.pi, math.pi), rng.uniform(-1.4, 1.4)
        p = rng.uniform(-12, 12, 3)
        agent = Agent(
            *p, yaw, pitch, math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch), 1.0, 0.0
        )
        row = np.full(6, np.nan)
        passage.passage_clearances(row, 1, True, agent, 0, env, World(AGENT_RADIUS))
        forward = np.array(
            [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]
        )
        left = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        up = np.cross(forward, left)
        expected = [
            min(
                1.0,
                passage.gap_by_hand(
                    p, e, env.obstacle_centers[0], env.obstacle_radii[0], AGENT_RADIUS
                )
                / 6.0,
            )
            for e in (left, -left, up, -up)
        ]
        np.testing.assert_allclose(row[1:5], expected, rtol=0, atol=1e-12)
        assert np.isnan(row[0]) and np.isnan(row[5])  # its own columns only
    flat = np.full(4, np.nan)
    agent = Agent(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0)
    passage.passage_clearances(flat, 1, False, agent, 0, corridor_2d(), World(AGENT_RADIUS))
    assert flat[1:3].tolist() == [1.5 / 6.0, 3.5 / 6.0] and np.isnan(flat[3])


def test_the_terms_are_a_partition_with_the_stated_breakpoints():
    variable = passage.clearance_variable("left")
    assert variable.name == "clearance-left" and (variable.low, variable.high) == (0.0, 1.0)
    names = [t.name for t in variable.terms]
    assert names == ["TIGHT", "CLOSE", "OPEN"]
    for length in np.linspace(0.0, passage.CLEARANCE_RANGE, 601):
        x = length / passage.CLEARANCE_RANGE
        degrees = {t.name: t.membership(x) for t in variable.terms}
        assert sum(degrees.values()) == pytest.approx(1.0, abs=1e-12)
    at = {
        length: {t.name: t.membership(length / 6.0) for t in variable.terms}
        for length in (0.5, 1.0, 2.5, 4.5, 5.5, 6.0)
    }
    assert at[0.5]["TIGHT"] == 1.0 and at[1.0]["CLOSE"] == pytest.approx(1.0)
    assert at[2.5]["CLOSE"] == 1.0 and at[4.5]["CLOSE"] == pytest.approx(1.0)
    assert at[5.5]["OPEN"] == pytest.approx(1.0) and at[6.0]["OPEN"] == 1.0


def test_the_sensor_declares_two_sides_in_2d_and_four_in_3d():
    sensor = passage.passage_sensor()
    assert [f.name for f in sensor.features[2]] == ["clearance-left", "clearance-right"]
    assert [f.name for f in sensor.features[3]] == [
        "clearance-left",
        "clearance-right",
        "clearance-up",
        "clearance-down",
    ]


# ------------------------------------------------------ in the kernel, step by step


def forward_of(move: np.ndarray) -> np.ndarray:
    return move / np.linalg.norm(move)


def by_hand(dims: int, position, previous, env) -> list[float]:
    """The clearances at ``position`` for the heading of the last move, computed from
    the definition (the frame of fuzzyevo.world.simulator: l horizontal, u = f x l)."""
    f = forward_of(np.asarray(position) - np.asarray(previous))
    horizontal = math.hypot(f[0], f[1])
    cy, sy = f[0] / horizontal, f[1] / horizontal
    left = np.array([-sy, cy, 0.0])
    sides = [left, -left]
    if dims == 3:
        up = np.cross(f, left)
        sides += [up, -up]
    centers = np.asarray(env.obstacle_centers, float)
    radii = np.asarray(env.obstacle_radii, float)
    values = []
    for e in sides:
        s = passage.gap_by_hand(np.asarray(position, float), e, centers, radii, AGENT_RADIUS)
        values.append(min(1.0, s / passage.CLEARANCE_RANGE))
    return values


@pytest.mark.slow  # the kernel compiled anew for the sensor, and a plain-Python team
@pytest.mark.parametrize(("dims", "steps"), [(2, 260), (3, 60)])
def test_the_kernel_reads_the_clearances_as_the_reference_and_the_definition(dims, steps):
    """A corridor team of 4 under the passage hand-made composite: the kernel's
    episodes are the plain-Python reference's, agent by agent and step by step, and
    every clearance the reference sensed is the definition's, computed by hand from
    where the agent was and the heading of its last move. The paths agree to 1e-6,
    not test_team_kernel's 1e-9: over 260 steps the two part by rounding (1.2e-9 by
    the end in 2D), as its docstring says random teams do. In 3D the 331-rule
    composite's commands part by 1e-12 to 1e-10 from step 27 on and the paths by more
    than 1e-9 from step 73 (0.04 to 0.23 by step 260, every agent timing out in both),
    with every clearance still the definition's: so 3D is held for 60 steps, and its
    frame in every direction by the fast test above."""
    from test_hierarchies import reference_tree
    from test_team_kernel import kernel

    from fuzzyevo.behaviors.controllers import Controller
    from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
    from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
    from fuzzyevo.world import sensors
    from fuzzyevo.world.reference_team import run_team_episode
    from fuzzyevo.world.simulator import OUTCOMES

    sensor = passage.passage_sensor()
    with sensors.REGISTRY.temporarily(sensor.name, sensor):
        task = get_task("ca-gs-ma-corridor")
        tree = resolve_hierarchy(PATH.parent / "ca-gs-aa-passage.toml")
        params = task.scored(WorldParams(agents=4, max_steps=steps))
        team = task_environments(task, dims, params)[:4]
        controller = Controller(task, dims, "hierarchy", tree)
        composite = example_composite(task, dims, tree)
        needs = controller.needs_priorities([composite])
        result = kernel(controller, [composite], [team], params)
        reference = run_team_episode(reference_tree(tree, dims, composite), team, params, needs)
        outcome, steps, fitness, path, _ = result
        for a, expected in enumerate(reference.agents):
            assert (OUTCOMES[outcome[a]], steps[a]) == (expected.outcome, expected.steps)
            assert fitness[a] == pytest.approx(expected.fitness, abs=1e-6)
            where = path[a, : expected.steps + 1]
            np.testing.assert_allclose(where, expected.positions, rtol=0, atol=1e-6)
        names = [f"clearance-{s}" for s in passage.SIDES[dims]]
        seen = []
        for episode in reference.agents:
            for t in range(1, len(episode.states)):
                sensed = [episode.states[t][name] for name in names]
                expected = by_hand(dims, episode.positions[t], episode.positions[t - 1], team[0])
                np.testing.assert_allclose(sensed, expected, rtol=0, atol=1e-9)
                seen.append(max(sensed))
        assert max(seen) == 1.0
        if dims == 2:  # some steps in the corridor (no side open), some outside
            assert min(seen) < 0.75
