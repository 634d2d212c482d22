"""What a run found, without what it cost: a run's records compared across processes
or orders of tests must leave out ``simulated_steps``, which counts the agent-steps
this process simulated and so shrinks when the fitness cache already holds a
phenotype (a cost figure, like a run's seconds)."""

import dataclasses

from fuzzyevo.experiment.evolution import GenerationRecord


def science(records: list[GenerationRecord]) -> list[GenerationRecord]:
    """The records with the cost figures (what the process's fitness cache saved it)
    zeroed."""
    return [dataclasses.replace(r, simulated_steps=0, validation_steps=0) for r in records]
