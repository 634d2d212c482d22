"""A GE run counts its validation agent-steps apart from its training ones (issue 24:
every simulated step counted, each kind given separately): each generation's
``validation_steps`` are those of its Best of Generation's episodes on the validation
fold, simulated again here, or 0 where that ruleset was validated before in the run
(its fitness comes from the cache, simulating nothing); they are part of
``simulated_steps``, and a cost figure that no digest reads."""

from __future__ import annotations

from fuzzyevo.experiment import evolution
from fuzzyevo.experiment.parameters import GEParams, RunSpec
from fuzzyevo.store import COST_COLUMNS


def test_each_generations_validation_steps_are_its_best_episodes_own():
    spec = RunSpec("ca-gs", 2, "full", 3, GEParams(population=8, generations=6))
    ctx = evolution.context(spec)
    # the process's fitness caches, shared by every run of this configuration: emptied,
    # so that what this run validates is simulated here (another test may have run it)
    ctx.training_cache.clear()
    ctx.validation_cache.clear()
    state = evolution.start(spec)
    state, records = evolution.advance(spec, state, spec.ge.generations, ctx=ctx)
    validated: set[str] = set()
    counted_some = False
    for record in records:
        assert 0 <= record.validation_steps <= record.simulated_steps
        if record.bog_phenotype in validated:
            assert record.validation_steps == 0
            continue
        validated.add(record.bog_phenotype)
        ruleset = evolution.phenotype_ruleset(spec, record.bog_phenotype)
        again = ctx.controller.run([ruleset], ctx.validation, ctx.world)
        assert record.validation_steps == int(again.steps.sum()) > 0
        counted_some = True
    assert counted_some


def test_the_count_is_a_cost_no_digest_reads():
    assert "validation_steps" in COST_COLUMNS["generations"]
