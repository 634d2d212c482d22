"""One evolution run, as explicit state passed in and out.

``start(spec)`` gives the initial :class:`RunState`; ``advance(spec, state, n)``
evaluates and breeds up to ``n`` generations and returns the new state with one
:class:`GenerationRecord` per generation; ``finish(spec, state)`` tests the
Best-of-Run ruleset. The state (genomes, the generator's exact state, the best so
far) is all a run needs to continue, so a run split into pieces, on any worker,
resumed after a crash, equals the same run done in one go, bit for bit.

Per generation: every genome is mapped (limits on, so every genome is a valid
ruleset); identical phenotypes are evaluated once, all in one simulator call, on
the training environments (the four of the seed's fold, or with
``ge.training_folds = 8`` the 32 of the eight folds besides validation and testing:
``RunSpec.train_folds``); the Best-of-Generation (highest mean training fitness, the
first on ties) is evaluated on the four validation environments (a set from a file
or generator, ``spec.environments``, has folds of N/10).
Best of Run is the BoG with the highest validation fitness (the earliest on ties).
"""

from __future__ import annotations

import functools
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.grammars import controller_grammar
from fuzzyevo.behaviors.tasks import controller_variables, get_task, task_environments
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.experiment.parameters import RunSpec
from fuzzyevo.fuzzy.language import format_ruleset, parse_phenotype
from fuzzyevo.fuzzy.phenotype_parser import PhenotypeParser
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.ge.compiled import CompiledGrammar, MappedPopulation, compile_grammar, map_population
from fuzzyevo.ge.mapping import MappingLimits
from fuzzyevo.ge.operators import breed, random_population
from fuzzyevo.world.environment_files import EnvironmentSet
from fuzzyevo.world.environments import EnvironmentBatch, folds_indices
from fuzzyevo.world.params import WorldParams


@dataclass(frozen=True)
class GenerationRecord:
    generation: int
    best: float
    mean: float
    median: float
    distinct: float  # share of distinct phenotypes in the population
    evaluations: int  # distinct phenotypes, each evaluated once (or taken from the cache)
    bog_training: float
    bog_validation: float
    bog_phenotype: str
    bog_ruleset: str  # readable text form
    bog_rules: int
    # agent-steps this process simulated for the generation (cache hits cost none): a
    # cost figure, like a run's seconds, not a result; it depends on the executor
    simulated_steps: int = 0
    # of which the Best of Generation's validation episodes (a cost figure too)
    validation_steps: int = 0


@dataclass(frozen=True)
class RunState:
    generation: int  # the next generation to evaluate
    genomes: tuple[np.ndarray, ...]
    rng_state: Mapping[str, Any]  # the bit generator's state, as numpy gives it
    bor_generation: int = -1
    bor_validation: float = float("-inf")
    bor_phenotype: str = ""
    bor_ruleset: str = ""

    def to_json(self) -> dict:
        return {
            "generation": self.generation,
            "genomes": [g.tolist() for g in self.genomes],
            "rng_state": self.rng_state,
            "bor_generation": self.bor_generation,
            "bor_validation": self.bor_validation if self.bor_generation >= 0 else None,
            "bor_phenotype": self.bor_phenotype,
            "bor_ruleset": self.bor_ruleset,
        }

    @classmethod
    def from_json(cls, data: dict) -> RunState:
        return cls(
            data["generation"],
            tuple(np.array(g, np.int64) for g in data["genomes"]),
            data["rng_state"],
            data["bor_generation"],
            float("-inf") if data["bor_validation"] is None else data["bor_validation"],
            data["bor_phenotype"],
            data["bor_ruleset"],
        )


@dataclass(frozen=True)
class RunResult:
    bor_generation: int
    bor_validation: float
    bor_test: float
    bor_test_per_environment: tuple[float, ...]
    bor_phenotype: str
    bor_ruleset: str


@dataclass
class RunContext:
    """A run's spec resolved once: what a process needs to evaluate its configuration
    (the task looked up, the controller, its compiled grammar and variables, the
    folds' environments), built once per process and configuration (:func:`context`)
    and passed down the run's path instead of the spec's names."""

    controller: Controller
    grammar: CompiledGrammar
    inputs: tuple
    outputs: tuple
    world: WorldParams
    train: EnvironmentBatch
    validation: EnvironmentBatch
    test: EnvironmentBatch
    limits: MappingLimits
    parser: PhenotypeParser
    training_cache: OrderedDict = field(default_factory=OrderedDict)
    validation_cache: OrderedDict = field(default_factory=OrderedDict)

    def ruleset(self, phenotype: str) -> Ruleset:
        """The ruleset a phenotype of this run's grammar stands for."""
        return parse_phenotype(phenotype, self.inputs, self.outputs)


#: Phenotypes whose fitness a process remembers per configuration (an optimization
#: only: a fitness is a pure function of the phenotype and the environments).
CACHE_SIZE = 20_000


@functools.lru_cache(maxsize=64)
def _context(
    task_name: str,
    dims: int,
    controller: str,
    world: WorldParams,
    folds: tuple[tuple[int, ...], int, int],  # training folds, validation, testing
    max_expansions: int,
    max_rules: int,
    hierarchy: Hierarchy | None = None,
    environment_set: EnvironmentSet | None = None,
) -> RunContext:
    task = get_task(task_name)  # the one lookup by name of the run's task
    environments = task_environments(task, dims, world, environment_set)
    train, validation, test = (
        EnvironmentBatch.of([environments[i] for i in folds_indices(f, len(environments))])
        for f in folds
    )
    inputs, outputs = controller_variables(task, dims, controller, hierarchy)
    return RunContext(
        Controller.for_evolution(task, dims, controller, hierarchy),
        compile_grammar(
            controller_grammar(task_name, dims, controller, hierarchy, (inputs, outputs))
        ),
        inputs,
        outputs,
        world,
        train,
        validation,
        test,
        MappingLimits(max_expansions=max_expansions, max_count=max_rules),
        PhenotypeParser(inputs, outputs),
    )


def context(spec: RunSpec) -> RunContext:
    """The run's :class:`RunContext` (the same object for every spec of one
    configuration and folds in this process, with its fitness caches)."""
    return _context(
        spec.task,
        spec.dims,
        spec.controller,
        spec.world,
        (spec.train_folds, spec.folds[1], spec.folds[2]),
        spec.ge.max_expansions,
        spec.ge.max_rules,
        spec.hierarchy,
        spec.environments,
    )


def start(spec: RunSpec) -> RunState:
    rng = spec.rng()
    genomes = random_population(
        rng, spec.ge.population, spec.ge.min_codons, spec.ge.max_codons, spec.ge.codon_bits
    )
    return RunState(0, tuple(genomes), rng.bit_generator.state)


class _Rulesets(dict):
    """Phenotype -> ruleset, read on first use only (most phenotypes of a later
    generation have a cached fitness and are never read), from the derivation's
    terminals rather than the text."""

    def __init__(self, ctx: RunContext, mapped: MappedPopulation, phenotypes: list[str]) -> None:
        super().__init__()
        self.ctx = ctx
        self.mapped = mapped
        self.genome_of = {p: i for i, p in reversed(list(enumerate(phenotypes)))}

    def __missing__(self, phenotype: str) -> Ruleset:
        terminals = self.mapped.terminal_ids(self.genome_of[phenotype])
        ruleset = self.ctx.parser.parse_terminals(self.ctx.grammar.terminals, terminals)
        self[phenotype] = ruleset
        return ruleset


def _remember(cache: OrderedDict, key: str, value: float) -> None:
    cache[key] = value
    if len(cache) > CACHE_SIZE:
        cache.popitem(last=False)


def _fitness(
    ctx: RunContext,
    cache: OrderedDict,
    phenotypes: list[str],
    rulesets: dict[str, Ruleset],
    environments: EnvironmentBatch,
    parallel: bool,
) -> tuple[list[float], int]:
    """Mean fitness of each phenotype (the uncached ones in one simulator call), and the
    agent-steps simulated."""
    missing = [p for p in dict.fromkeys(phenotypes) if p not in cache]
    steps = 0
    if missing:
        result = ctx.controller.run(
            [rulesets[p] for p in missing], environments, ctx.world, parallel=parallel
        )
        fitness = result.fitness.reshape(len(missing), len(environments))
        steps = int(result.steps.sum())
        for p, row in zip(missing, fitness, strict=True):
            _remember(cache, p, float(np.mean(row)))
    return [cache[p] for p in phenotypes], steps


def advance(
    spec: RunSpec,
    state: RunState,
    generations: int,
    parallel: bool = False,
    ctx: RunContext | None = None,
) -> tuple[RunState, list[GenerationRecord]]:
    """Evaluate and breed up to ``generations`` generations (``ctx``: the spec's
    :func:`context`, when the caller has it)."""
    ctx = context(spec) if ctx is None else ctx
    ge = spec.ge
    rng = np.random.default_rng()
    rng.bit_generator.state = state.rng_state
    genomes = list(state.genomes)
    records: list[GenerationRecord] = []
    bor = (state.bor_generation, state.bor_validation, state.bor_phenotype, state.bor_ruleset)
    generation = state.generation
    stop = min(ge.generations, generation + generations)
    while generation < stop:
        mapped = map_population(ctx.grammar, genomes, ge.max_wraps, ctx.limits)
        phenotypes = [mapped.phenotype(i) for i in range(len(genomes))]
        rulesets = _Rulesets(ctx, mapped, phenotypes)
        fitness, training_steps = _fitness(
            ctx, ctx.training_cache, phenotypes, rulesets, ctx.train, parallel
        )
        values = np.array(fitness)
        best = int(np.argmax(values))
        bog = phenotypes[best]
        (validation,), validation_steps = _fitness(
            ctx, ctx.validation_cache, [bog], rulesets, ctx.validation, parallel
        )
        text = format_ruleset(rulesets[bog])
        records.append(
            GenerationRecord(
                generation,
                float(values.max()),
                float(values.mean()),
                float(np.median(values)),
                len(set(phenotypes)) / len(phenotypes),
                len(set(phenotypes)),
                float(values[best]),
                validation,
                bog,
                text,
                len(rulesets[bog].rules),
                training_steps + validation_steps,
                validation_steps,
            )
        )
        if validation > bor[1]:
            bor = (generation, validation, bog, text)
        generation += 1
        if generation < ge.generations:
            genomes = breed(
                rng,
                genomes,
                values,
                tournament_size=ge.tournament_size,
                crossover_probability=ge.crossover_probability,
                mutation_probability=ge.mutation_probability,
                elite_count=ge.elite_count,
                codon_bits=ge.codon_bits,
            )
    new_state = RunState(generation, tuple(genomes), rng.bit_generator.state, *bor)
    return new_state, records


def phenotype_ruleset(spec: RunSpec, phenotype: str) -> Ruleset:
    """The ruleset a phenotype of this run's grammar stands for (over its variables)."""
    inputs, outputs = controller_variables(
        get_task(spec.task), spec.dims, spec.controller, spec.hierarchy
    )
    return parse_phenotype(phenotype, inputs, outputs)


def finish(
    spec: RunSpec, state: RunState, parallel: bool = False, ctx: RunContext | None = None
) -> RunResult:
    """Test the Best-of-Run ruleset on the testing fold."""
    ctx = context(spec) if ctx is None else ctx
    ruleset = ctx.ruleset(state.bor_phenotype)
    per_environment = ctx.controller.fitness([ruleset], ctx.test, ctx.world, parallel=parallel)[0]
    return RunResult(
        state.bor_generation,
        state.bor_validation,
        float(np.mean(per_environment)),
        tuple(float(x) for x in per_environment),
        state.bor_phenotype,
        state.bor_ruleset,
    )


def evolve(
    spec: RunSpec, parallel: bool = False, on_generation=None
) -> tuple[list[GenerationRecord], RunResult]:
    """A whole run in this process (``on_generation(record)`` after each generation)."""
    ctx = context(spec)
    state = start(spec)
    records: list[GenerationRecord] = []
    while state.generation < spec.ge.generations:
        state, new = advance(spec, state, 1, parallel, ctx)
        records += new
        for record in new:
            if on_generation:
                on_generation(record)
    return records, finish(spec, state, parallel, ctx)
