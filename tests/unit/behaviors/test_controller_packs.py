"""A ruleset given to a controller several times is compiled once (one composite over
many copies of the environments: the bench, the replays), and runs as if each copy
were its own ruleset, to the bit (roles: tests/unit/world/test_team_roles.py)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from science import assert_same_results

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.experiment.baselines import constant_ruleset
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams

TASK = get_task("ca-gs-ra")


same = assert_same_results


@pytest.mark.parametrize("dims", [2, 3])
def test_a_ruleset_given_many_times_is_compiled_once_and_runs_as_its_copies(dims):
    controller = Controller(TASK, dims, "hierarchy")
    example = example_composite(TASK, dims)
    constant = constant_ruleset(TASK, dims, ["FULL", "LOW", "ZERO"])
    params = WorldParams(max_steps=150)
    batch = EnvironmentBatch.of(task_environments(TASK, dims, params)[:5])
    repeated = [example, constant, example, example, constant]
    copies = [copy.deepcopy(r) for r in repeated]  # equal rulesets, distinct objects
    fixed = controller._job([], batch, params).pack.size
    assert controller._job(repeated, batch, params).pack.size == fixed + 2
    assert controller._job(copies, batch, params).pack.size == fixed + 5
    once = controller.run(repeated, batch, params, record=True)
    same(once, controller.run(copies, batch, params, record=True))
    # and each agent ran its own: agent i * E + j is ruleset i in environment j
    for i, ruleset in enumerate(repeated):
        alone = controller.run([ruleset], batch, params)
        part = slice(i * len(batch), (i + 1) * len(batch))
        assert np.array_equal(once.fitness[part], alone.fitness)
        assert np.array_equal(once.steps[part], alone.steps)
    assert not np.array_equal(once.fitness[: len(batch)], once.fitness[len(batch) : 2 * len(batch)])
