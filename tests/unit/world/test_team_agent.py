"""A team stepped one step at a time (world.team_agent) goes where the step loop's
teams go and scores their fitness, to the bit, given the commands the same fuzzy
controller gives in each state."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import example_composite, get_task
from fuzzyevo.world.control import tree_commands
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.episode import env_arrays
from fuzzyevo.world.features import angle_bits, features, motors
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.step import RUNNING, empty_agents
from fuzzyevo.world.team_agent import team_reset, team_step
from fuzzyevo.world.teams import crossing


@pytest.mark.parametrize(("dims", "k"), [(2, 4), (3, 3), (2, 8)])
def test_a_team_stepped_by_hand_is_the_step_loops_to_the_bit(dims, k):
    task = get_task("ca-gs")  # obstacles in the centre, agents blind to each other
    params = WorldParams(agents=k, heading_spread=0.0, max_steps=900)
    envs = crossing(task, dims, params, np.random.default_rng(dims * 10 + k))[: 5 * k]
    batch = EnvironmentBatch.of(envs)
    controller = Controller(task, dims, "hierarchy")
    rules = example_composite(task, dims)
    loop = controller.run([rules], batch, params)
    assert (loop.outcome == 3).any()  # agents met each other: the team rules were at work
    pack, tree, first_ruleset = controller.compiled([rules])
    env = env_arrays(batch)
    world = task.scored(params).kernel_record()
    wanted = 0
    for bits in angle_bits(dims):
        wanted |= bits
    width = len(features(dims))
    n_motor = len(motors(dims))
    for team in range(len(envs) // k):
        agents = empty_agents(k)
        presence = np.zeros(k, np.int64)
        ended = np.zeros(k, np.int64)
        steps = np.zeros(k, np.int64)
        rows = np.zeros((k, width))
        terminal = np.zeros(k)
        step_term = np.zeros(k)
        first = team * k
        team_reset(
            agents, presence, ended, steps, rows, dims == 3, first, env, world, wanted, step_term
        )
        returns = step_term.copy()
        while (ended == RUNNING).any():
            commands = np.zeros((k, n_motor))
            tree_commands(
                pack.arrays, tree, first_ruleset, rows, np.zeros((k, 0)), commands, np.zeros((k, 2))
            )
            team_step(
                agents,
                presence,
                ended,
                steps,
                rows,
                commands,
                dims == 3,
                first,
                env,
                world,
                wanted,
                terminal,
                step_term,
            )
            returns += terminal + step_term
        block = slice(first, first + k)
        assert np.array_equal(ended, loop.outcome[block])
        assert np.array_equal(steps, loop.steps[block])
        assert np.array_equal(agents["score"], loop.fitness[block])  # the bits
        assert np.allclose(returns, loop.fitness[block], rtol=0, atol=1e-9)
