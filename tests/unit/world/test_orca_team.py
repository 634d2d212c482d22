"""ORCA driving fuzzyevo's agents (world.orca_team): the commands that steer toward a
velocity, and a team that crosses without meeting."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.orca_team import commands_toward, run_orca
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.step import AGENT_COLLISION, GOAL
from fuzzyevo.world.teams import crossing

OPEN = SimpleNamespace(name="orca-test", obstacles=False, hazards=False)


def test_the_commands_turn_toward_the_velocity_and_meet_its_speed():
    p = WorldParams()
    # straight ahead at the same speed: no command
    assert commands_toward(np.array([p.initial_speed, 0.0]), 0.0, p.initial_speed, p) == (0, 0)
    # to the left (positive yaw) by less than one step's turn: exactly that turn
    # (act turns by -turn * max_turn, so a left turn is a negative command)
    small = 0.5 * p.max_turn
    turn, _ = commands_toward(np.array([math.cos(small), math.sin(small)]), 0.0, 0.1, p)
    assert turn == pytest.approx(-0.5)
    # straight behind on the right: a full right turn; slower than min_speed: min_speed
    turn, faster = commands_toward(np.array([-0.01, -1e-3]), 0.0, p.min_speed, p)
    assert turn == 1.0 and faster == 0.0
    # much faster than max_speed: full speed-up
    assert commands_toward(np.array([5.0, 0.0]), 0.0, p.min_speed, p)[1] == 1.0


def test_orca_crosses_the_circle_without_meeting():
    p = WorldParams(agents=4, heading_spread=0.0)
    envs = crossing(OPEN, 2, p, np.random.default_rng(5))[: 4 * 3]
    outcome, steps, fitness = run_orca(EnvironmentBatch.of(envs), p)
    assert not (outcome == AGENT_COLLISION).any()
    assert (outcome == GOAL).all()
    assert (fitness > 0).all() and (steps < p.max_steps).all()


def test_orca_is_two_dimensional_and_takes_whole_teams():
    p = WorldParams(agents=4)
    envs = crossing(OPEN, 3, p, np.random.default_rng(0))[:4]
    with pytest.raises(FuzzyevoError, match="ORCA is 2D"):
        run_orca(EnvironmentBatch.of(envs), p)
    envs = crossing(OPEN, 2, p, np.random.default_rng(0))[:6]
    with pytest.raises(FuzzyevoError, match="not whole teams of 4"):
        run_orca(EnvironmentBatch.of(envs), p)


def test_a_recorded_orca_run_is_the_same_run_and_its_paths_follow_the_motion():
    from fuzzyevo.world.orca_team import orca_paths

    params = WorldParams(agents=4, max_steps=300)
    batch = EnvironmentBatch.of(crossing(OPEN, 2, params, np.random.default_rng(3))[:8])
    plain = run_orca(batch, params)
    paths = orca_paths(len(batch), params)
    recorded = run_orca(batch, params, record=paths)
    for a, b in zip(plain, recorded, strict=True):
        assert np.array_equal(a, b)
    steps = recorded[1]
    t = np.arange(params.max_steps + 1)[None, :]
    assert np.array_equal(np.isfinite(paths.path[:, :, 0]), t <= steps[:, None])
    assert np.array_equal(np.isfinite(paths.commands[:, :, 0]), t < steps[:, None])
    for a in range(len(batch)):
        p = paths.path[a, : steps[a] + 1]
        assert np.array_equal(p[0, :2], batch.start[a, :2])
        # each step moves the agent by its new speed along its new heading
        move = p[1:, :2] - p[:-1, :2]
        heading = np.stack([np.cos(p[1:, 3]), np.sin(p[1:, 3])], axis=1)
        np.testing.assert_allclose(move, heading * p[1:, 5:6], rtol=0, atol=1e-9)
