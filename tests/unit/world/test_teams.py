"""Team worlds (docs/multi-agent/model.md): the crossing generator's geometry, its
determinism, the team checks, and per-team outcomes."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from fuzzyevo.world.environments import STANDARD_COUNT, norm
from fuzzyevo.world.params import WorldParameterError, WorldParams
from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL, TIMEOUT
from fuzzyevo.world.teams import (
    CENTRAL_SHARE,
    TeamError,
    check_team,
    crossing,
    crossing_world,
    team_outcomes,
)

OPEN = SimpleNamespace(name="t", obstacles=False, hazards=False)
CLUTTERED = SimpleNamespace(name="t", obstacles=True, hazards=True)


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("k", [2, 5, 8])
def test_agents_start_on_a_circle_and_head_for_the_antipode(dims, k):
    world = WorldParams(agents=k, heading_spread=0.0)
    team = crossing_world(np.random.default_rng(k), dims, world, k, False, False)
    assert len(team) == k
    radius = norm(team[0].start)
    assert world.goal_distance_min <= 2 * radius <= world.goal_distance_max
    for e in team:
        assert norm(e.start) == pytest.approx(radius, rel=1e-12)
        assert np.allclose(e.goal, -e.start, atol=1e-12)  # the antipode
        d = e.goal - e.start
        assert math.atan2(d[1], d[0]) == pytest.approx(e.yaw, abs=1e-12)
        if dims == 2:
            assert e.start[2] == 0.0 and e.pitch == 0.0
        else:
            assert math.sin(e.pitch) == pytest.approx(d[2] / norm(d), abs=1e-12)
    for m in range(k):  # spread out: no two starts closer than a fraction of the spacing
        for n in range(m):
            assert norm(team[m].start - team[n].start) > 0.2 * radius * (
                2 * math.pi / k if dims == 2 else 1 / k
            )


def test_obstacles_lie_in_the_centre_clear_of_every_start_and_goal():
    world = WorldParams(agents=6)
    for seed in range(20):
        team = crossing_world(np.random.default_rng(seed), 2, world, 6, True, True)
        radius = norm(team[0].start)
        first = team[0]
        assert world.obstacles_min - 1 <= len(first.obstacle_radii) <= world.obstacles_max
        assert world.hazards_min <= len(first.hazard_radii) <= world.hazards_max
        for c, r in zip(first.obstacle_centers, first.obstacle_radii, strict=True):
            assert norm(c) <= CENTRAL_SHARE * radius
            keep = r + world.agent_radius + world.clearance + world.goal_radius
            for e in team:
                assert norm(c - e.start) > keep and norm(c - e.goal) > keep
        for c in first.hazard_centers:
            assert norm(c) <= CENTRAL_SHARE * radius
        for e in team[1:]:  # one world: the same obstacles and hazards
            assert np.array_equal(e.obstacle_centers, first.obstacle_centers)
            assert np.array_equal(e.hazard_radii, first.hazard_radii)


def test_the_generator_is_team_major_and_the_same_for_the_same_draws():
    world = WorldParams(agents=4)
    a = crossing(CLUTTERED, 2, world, np.random.default_rng(3))
    b = crossing(CLUTTERED, 2, world, np.random.default_rng(3))
    assert len(a) == STANDARD_COUNT * 4
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.start, y.start) and np.array_equal(x.goal, y.goal)
        assert np.array_equal(x.obstacle_centers, y.obstacle_centers)
    check_team(a, world, "crossing")  # whole teams sharing their worlds
    assert not np.array_equal(a[0].obstacle_centers, a[4].obstacle_centers)
    assert not len(crossing(OPEN, 2, world, np.random.default_rng(3))[0].obstacle_radii)


def test_a_team_needs_two_agents_and_at_most_sixteen():
    with pytest.raises(TeamError, match="at least 2 agents"):
        crossing(OPEN, 2, WorldParams(), np.random.default_rng(0))
    with pytest.raises(WorldParameterError, match="1 to 16"):
        WorldParams(agents=17)
    with pytest.raises(WorldParameterError, match="positive"):
        WorldParams(agents=0)
    with pytest.raises(WorldParameterError, match="whole number"):
        WorldParams(agents=2.5)


def test_check_team_refuses_split_teams_different_worlds_and_overlapping_starts():
    world = WorldParams(agents=3)
    team = crossing_world(np.random.default_rng(0), 2, world, 3, True, False)
    with pytest.raises(TeamError, match="not whole teams of 3"):
        check_team(team[:2], world, "f.json")
    moved = replace(team[1], obstacle_radii=team[1].obstacle_radii + 1.0)
    with pytest.raises(TeamError, match=r"f.json: environments\[1\].*differ"):
        check_team([team[0], moved, team[2]], world, "f.json")
    touching = replace(team[2], start=team[0].start + np.array([0.99, 0.0, 0.0]))
    with pytest.raises(TeamError, match=r"environments\[2\]: its agent starts overlapping"):
        check_team([team[0], team[1], touching], world, "f.json")
    apart = replace(team[2], start=team[0].start + np.array([1.0, 0.0, 0.0]))
    check_team([team[0], team[1], apart], world, "f.json")  # two radii exactly: not closer


def test_team_outcomes_count_each_ending_and_take_the_makespan():
    outcome = np.array([GOAL, AGENT_COLLISION, GOAL, COLLISION, TIMEOUT, GOAL])
    steps = np.array([10, 7, 12, 3, 1500, 20])
    fitness = np.array([0.1, 0.2, 0.3, 1.0, 2.0, 3.0])
    first, second = team_outcomes(outcome, steps, fitness, 3)
    assert (first.goal, first.agent_collision, first.collision, first.timeout) == (2, 1, 0, 0)
    assert first.makespan == 12 and second.makespan == 1500
    assert first.fitness == math.fsum([0.1, 0.2, 0.3]) / 3  # order-free
    assert second.fitness == 2.0


def test_the_kernel_refuses_teams_whose_agents_are_in_different_worlds():
    from fuzzyevo.behaviors.controllers import Controller
    from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
    from fuzzyevo.errors import FuzzyevoError
    from fuzzyevo.world.environments import EnvironmentBatch

    task = get_task("ca-gs")
    single = task_environments(task, 2, WorldParams())[:4]  # four different worlds
    controller = Controller(task, 2, "hierarchy")
    rules = example_composite(task, 2)
    with pytest.raises(FuzzyevoError, match="shares one world"):
        controller.run([rules], EnvironmentBatch.of(single), WorldParams(agents=2))
    team = crossing_world(np.random.default_rng(0), 2, WorldParams(agents=2), 2, True, False)
    controller.run([rules], EnvironmentBatch.of(team), WorldParams(agents=2))  # one world


def test_the_tasks_generator_settings_hold_their_agents_heading_at_their_goals():
    """A multi-agent task's generator_settings (heading_spread 0) reach its worlds."""
    from fuzzyevo.behaviors.tasks import get_task, task_environments

    task = get_task("crossing")
    world = task.team_world(WorldParams())
    assert world.heading_spread > 0  # the world's own spread, which the task overrides
    for e in task_environments(task, 2, world)[:16]:
        d = e.goal - e.start
        assert math.atan2(d[1], d[0]) == pytest.approx(e.yaw, abs=1e-12)
