"""The corridor team worlds (docs/multi-agent/widening-3.md): the generator is
deterministic and team-major, its starts and goals are clear of the walls, every
straight start-goal segment passes the corridor without touching a wall, the
corridor's geometry is the one the page states (open to the obstacle sensor: every
wall obstacle at least WIDTH / 2 from the axis; the plate and the sides closed), the
sets pass check_team; the tasks over it run from the command line, and the hand-made
composites written for it load over the tasks' hierarchies."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from repo import REPO

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.primitives import shipped_primitive
from fuzzyevo.behaviors.tasks import controller_variables, example_composite, get_task
from fuzzyevo.cli import main
from fuzzyevo.world.bottleneck import bottleneck
from fuzzyevo.world.corridor import (
    HALF_LENGTH,
    RING_SPACING,
    SPACING,
    WALL_RADIUS,
    WIDTH,
    corridor,
    rings,
    walls,
)
from fuzzyevo.world.environments import STANDARD_COUNT, norm
from fuzzyevo.world.generators import generate_environments, generator_rng
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.teams import check_team

TASKS = ("ca-gs-ma-corridor", "ca-gs-ra-ma-corridor")
STUDY = REPO / "studies" / "multi-agent" / "corridor"
HIERARCHIES = {
    "ca-gs-ma-corridor": "ca-gs-aa-corridor",
    "ca-gs-ra-ma-corridor": "ca-gs-ra-aa-corridor",
}


def made(task: str, dims: int, k: int):
    world = get_task(task).team_world(replace(WorldParams(), agents=k))
    rng = generator_rng("corridor", task, dims, 0)
    return corridor(get_task(task), dims, world, rng), world


def segment_clearance(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: float) -> float:
    """The least distance from the segment a-b to the surface of the ball (c, r)."""
    d = b - a
    t = min(1.0, max(0.0, float(np.dot(c - a, d) / np.dot(d, d))))
    return norm(a + t * d - c) - r


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("k", [4, 5, 8])
def test_the_worlds_are_deterministic_team_major_and_pass_the_team_checks(task, dims, k):
    first, world = made(task, dims, k)
    again, _ = made(task, dims, k)
    assert len(first) == STANDARD_COUNT * k
    for e, f in zip(first, again, strict=True):
        assert np.array_equal(e.start, f.start) and np.array_equal(e.goal, f.goal)
        assert (e.yaw, e.pitch) == (f.yaw, f.pitch)
        assert np.array_equal(e.obstacle_centers, f.obstacle_centers)
        assert np.array_equal(e.hazard_centers, f.hazard_centers)
    check_team(first, world, "corridor")
    for t in range(STANDARD_COUNT):
        team = first[t * k : (t + 1) * k]
        sides = [math.copysign(1.0, float(e.start[0])) for e in team]
        assert sides == [-1.0] * ((k + 1) // 2) + [1.0] * (k // 2)  # the two groups
        for e in team:
            assert np.allclose(e.goal, -e.start)  # the other side, through the corridor
            assert np.array_equal(e.obstacle_centers, team[0].obstacle_centers)
            if dims == 2:
                assert e.start[2] == 0.0 and not e.obstacle_centers[:, 2].any()
    # the generator through the registry gives the same set (the tasks' standard worlds)
    registered = generate_environments("corridor", get_task(task), dims, world)
    assert [tuple(e.start) for e in registered.environments()] == [tuple(e.start) for e in first]
    assert all(len(e.hazard_radii) == 0 for e in first) == (task == "ca-gs-ma-corridor")


@pytest.mark.parametrize("dims", [2, 3])
def test_the_starts_goals_and_headings_are_the_bottlenecks(dims):
    """The corridor draws its random numbers as the bottleneck does; only the walls
    differ."""
    world = get_task("ca-gs-ma-corridor").team_world(replace(WorldParams(), agents=4))
    ours = corridor(get_task("ca-gs-ma-corridor"), dims, world, np.random.default_rng(7))
    theirs = bottleneck(get_task("ca-gs-ma-gap"), dims, world, np.random.default_rng(7))
    for e, f in zip(ours, theirs, strict=True):
        assert np.array_equal(e.start, f.start) and np.array_equal(e.goal, f.goal)
        assert (e.yaw, e.pitch) == (f.yaw, f.pitch)


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("dims", [2, 3])
def test_starts_and_goals_are_clear_of_the_walls_and_the_corridor_is_on_the_way(task, dims):
    environments, world = made(task, dims, 8)
    for e in environments:
        assert np.all(e.obstacle_radii == WALL_RADIUS)
        for c, r in zip(e.obstacle_centers, e.obstacle_radii, strict=True):
            keep = r + world.clearance
            assert norm(c - e.start) > keep + world.agent_radius
            assert norm(c - e.goal) > keep + world.goal_radius
            # the straight segment passes the corridor without touching a wall
            clear = segment_clearance(e.start, e.goal, c, r)
            assert clear > world.agent_radius, clear


@pytest.mark.parametrize("dims", [2, 3])
def test_the_corridor_is_open_to_the_obstacle_sensor_and_closed_elsewhere(dims):
    world = WorldParams()
    centers, radii = walls(dims, 90.0)
    assert len(centers) == (18 if dims == 2 else 80)
    assert len(walls(dims, 60.0)[0]) == (16 if dims == 2 else 56)
    assert rings() == [-HALF_LENGTH, -RING_SPACING, 0.0, RING_SPACING, HALF_LENGTH]
    # every wall obstacle's surface is at least WIDTH / 2 from the axis (the x axis),
    # and WIDTH / 2 exactly at the side obstacles: more than the sensor's inflation
    axis = [math.hypot(c[1], c[2]) - r for c, r in zip(centers, radii, strict=True)]
    assert min(axis) == pytest.approx(WIDTH / 2)
    inflation = world.agent_radius + world.sensing_margin
    assert inflation < WIDTH / 2
    # ... yet the strip that reads no wall is narrower than the agent sensors' reach
    assert WIDTH - 2 * inflation < 2 * world.agent_radius + world.sensing_margin
    assert SPACING < 2 * WALL_RADIUS  # the plate's neighbours overlap
    assert RING_SPACING < 2 * WALL_RADIUS  # so do the sides' along the axis
    if dims == 3:
        # the plate's cells off the axis, and the squares of the sides, are closed to
        # an agent
        assert SPACING / math.sqrt(2) < WALL_RADIUS + world.agent_radius
        assert math.hypot(RING_SPACING / 2, SPACING / 2) < WALL_RADIUS + world.agent_radius


def test_an_agent_on_the_axis_reads_no_wall_and_one_off_it_does():
    """The ray along the axis clears every inflated wall obstacle; 1 off the axis it
    meets the next side obstacle within the ring spacing (the page's reason)."""
    world = WorldParams()
    reach = WALL_RADIUS + world.agent_radius + world.sensing_margin
    centers, _ = walls(2, 90.0)

    def hit(y: float, x0: float) -> float:
        """How far along +x from (x0, y) the ray meets an inflated obstacle (inf if
        none) whose centre is ahead."""
        best = math.inf
        for c in centers:
            dy = c[1] - y
            if abs(dy) < reach and c[0] > x0:
                best = min(best, c[0] - x0 - math.sqrt(reach * reach - dy * dy))
        return best

    assert all(hit(y, -20.0) == math.inf for y in (-0.49, 0.0, 0.49))
    for x0 in np.linspace(-HALF_LENGTH, HALF_LENGTH - 0.01, 37):
        assert hit(1.0, float(x0)) <= RING_SPACING


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("dims", [2, 3])
def test_the_hand_made_composites_load_over_the_tasks_hierarchies(task, dims):
    tree, t = resolve_hierarchy(STUDY / f"{HIERARCHIES[task]}.toml"), get_task(task)
    assert tuple(p.name for p in tree.primitives()) == t.primitives
    for p in tree.primitives():  # the shipped primitives, unchanged
        assert p.ruleset(dims).rules == shipped_primitive(p.name).ruleset(dims).rules
    assert controller_variables(t, dims, "full", tree) == controller_variables(t, dims, "full")
    example = example_composite(t, dims, tree)
    assert example.rules != example_composite(t, dims).rules
    pack, _, first = Controller.for_evolution(t, dims, "full", tree).compiled([example])
    assert pack.size == first + 1


@pytest.mark.parametrize("task", TASKS)
def test_simulate_runs_the_tasks(capsys, task):
    assert main(["simulate", task, "--agents", "4", "--envs", "0"]) == 0
    assert task in capsys.readouterr().out
