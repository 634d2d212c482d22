"""The bottleneck team worlds (docs/multi-agent/widening-2.md): the generator is
deterministic and team-major, its starts and goals are clear of the wall, the gap is
there (every straight start-goal segment clears every obstacle by an agent radius),
the sets pass check_team; the tasks over it run from the command line, and the
hand-made composites written for it load over the tasks' hierarchies."""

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
from fuzzyevo.world.bottleneck import GAP, SPACING, WALL_RADIUS, bottleneck, wall
from fuzzyevo.world.environments import STANDARD_COUNT, norm
from fuzzyevo.world.generators import generate_environments, generator_rng
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.teams import check_team

TASKS = ("ca-gs-ma-gap", "ca-gs-ra-ma-gap")
STUDY = REPO / "studies" / "multi-agent" / "bottleneck"
HIERARCHIES = {"ca-gs-ma-gap": "ca-gs-aa-gap", "ca-gs-ra-ma-gap": "ca-gs-ra-aa-gap"}


def made(task: str, dims: int, k: int):
    world = get_task(task).team_world(replace(WorldParams(), agents=k))
    rng = generator_rng("bottleneck", task, dims, 0)
    return bottleneck(get_task(task), dims, world, rng), world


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
    check_team(first, world, "bottleneck")
    for t in range(STANDARD_COUNT):
        team = first[t * k : (t + 1) * k]
        sides = [math.copysign(1.0, float(e.start[0])) for e in team]
        assert sides == [-1.0] * ((k + 1) // 2) + [1.0] * (k // 2)  # the two groups
        for e in team:
            assert np.allclose(e.goal, -e.start)  # the other side, through the gap
            assert np.array_equal(e.obstacle_centers, team[0].obstacle_centers)
            if dims == 2:
                assert e.start[2] == 0.0 and not e.obstacle_centers[:, 2].any()
    # the generator through the registry gives the same set (the tasks' standard worlds)
    registered = generate_environments("bottleneck", get_task(task), dims, world)
    assert [tuple(e.start) for e in registered.environments()] == [tuple(e.start) for e in first]
    assert all(len(e.hazard_radii) == 0 for e in first) == (task == "ca-gs-ma-gap")


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("dims", [2, 3])
def test_starts_and_goals_are_clear_of_the_wall_and_the_gap_is_open(task, dims):
    environments, world = made(task, dims, 8)
    for e in environments:
        assert np.all(e.obstacle_radii == WALL_RADIUS)
        for c, r in zip(e.obstacle_centers, e.obstacle_radii, strict=True):
            assert c[0] == 0.0  # the wall is the plane x = 0
            keep = r + world.clearance
            assert norm(c - e.start) > keep + world.agent_radius
            assert norm(c - e.goal) > keep + world.goal_radius
            # the straight segment through the gap clears every obstacle by a radius
            clear = segment_clearance(e.start, e.goal, c, r)
            assert clear >= 2.0 * world.agent_radius, clear


@pytest.mark.parametrize("dims", [2, 3])
def test_the_wall_has_one_gap_and_no_other_way_through(dims):
    centers, radii = wall(dims, 90.0)
    nearest = sorted(norm(c) - r for c, r in zip(centers, radii, strict=True))
    assert nearest[0] == pytest.approx(GAP / 2)  # the gap: 2.5 wide at the origin
    assert len(centers) == (18 if dims == 2 else 120)
    if dims == 2:  # neighbours overlap
        assert SPACING < 2 * WALL_RADIUS
    else:  # every other lattice cell is closed to an agent of radius 0.5
        assert SPACING / math.sqrt(2) < WALL_RADIUS + 0.5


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
