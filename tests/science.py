"""What a run found, without what it cost: a run's records compared across processes
or orders of tests must leave out ``simulated_steps``, which counts the agent-steps
this process simulated and so shrinks when the fitness cache already holds a
phenotype (a cost figure, like a run's seconds). And two simulations' results held
equal to the bit."""

import dataclasses

import numpy as np

from fuzzyevo.experiment.evolution import GenerationRecord


def science(records: list[GenerationRecord]) -> list[GenerationRecord]:
    """The records with the cost figures (what the process's fitness cache saved it)
    zeroed."""
    return [dataclasses.replace(r, simulated_steps=0, validation_steps=0) for r in records]


def assert_same_results(a, b) -> None:
    """Two SimulationResults, to the bit (the paths too, NaN after each end)."""
    assert np.array_equal(a.outcome, b.outcome)
    assert np.array_equal(a.steps, b.steps)
    assert np.array_equal(a.fitness, b.fitness)
    assert np.array_equal(a.trajectories, b.trajectories, equal_nan=True)
