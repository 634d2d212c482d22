"""``fuzzyevo bench``: throughput figures, measured as medians of repeated runs.

Figures are agent-steps or inferences per second; each is the median over
``repeats`` timed calls after one untimed call that compiles (or loads) the kernel.
Everything runs in the ``compact`` world (:data:`BENCH_WORLD`), so the figures stay
comparable with those measured before the ``paper`` preset became the default
(``paper`` episodes are about five times longer; docs/performance.md compares the cost
of a step in the two reference grids).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np

from fuzzyevo.behaviors.catalog import catalog
from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import (
    controller_variables,
    example_composite,
    get_task,
    task_environments,
)
from fuzzyevo.fuzzy.batch import infer_batch
from fuzzyevo.fuzzy.compiled import compile_rulesets
from fuzzyevo.fuzzy.expressions import Atom, conjoin
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Consequent, Rule, Ruleset
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.presets import world_preset

#: The world of every figure (see the module's docstring).
BENCH_WORLD = "compact"

#: The benchmark ruleset: 10 rules over 2 inputs, in the style of the paper's rules.
TEN_RULES = """
IF goal-dir IS LEFT AND time-till-collision IS NOW THEN steer-dir IS RIGHT
IF goal-dir IS SMALL_LEFT AND time-till-collision IS SOON THEN steer-dir IS SMALL_RIGHT
IF goal-dir IS CENTER AND time-till-collision IS DISTANT THEN steer-dir IS CENTER
IF goal-dir IS SMALL_RIGHT THEN steer-dir IS SMALL_LEFT
IF goal-dir IS RIGHT AND time-till-collision IS NOT NOW THEN steer-dir IS LEFT
IF goal-dir IS BACK_LEFT THEN steer-dir IS VERY LEFT
IF goal-dir IS BACK_RIGHT THEN steer-dir IS RIGHT
IF time-till-collision IS REAL_SOON THEN steer-dir IS LEFT
IF time-till-collision IS LONG_TIME AND goal-dir IS VERY CENTER THEN steer-dir IS CENTER
IF goal-dir IS NOT CENTER AND time-till-collision IS SOON THEN steer-dir IS RIGHT
"""


#: The workloads (module constants, so that a test can run the command on small ones).
INFERENCE_STATES = 1_000_000
SIMULATOR_BATCHES = (200, 10_000)
EVOLUTION_GENERATIONS = 50  # and the population, the paper's (Table 1)
EVOLUTION_POPULATION = 50


def median_rate(work: Callable[[], Any], items: int, repeats: int) -> float:
    """Items per second: the median of ``repeats`` timed calls (after one warm-up call)."""
    work()
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        work()
        times.append(time.perf_counter() - started)
    return items / float(np.median(times))


#: The key suffix of an agent-step figure's share of the reference loop, paired.
SHARE = "_share_of_reference"


def paired_rate(work: Callable[[], Any], items: int, repeats: int) -> tuple[float, float]:
    """``(rate, share)``: items per second of ``work`` (the median of ``repeats`` timed
    calls, after an untimed one), and its share of the reference loop's rate: the
    median, over the repeats, of the ratio of the two rates, each timed call of
    ``work`` right after a timed call of the reference loop. Paired so: the speed of
    these shared machines drifts within a minute (by a third, measured), and a share
    against a reference measured once at the start would carry the drift."""
    reference, reference_items = reference_work()
    work()
    reference()
    rates, shares = [], []
    for _ in range(repeats):
        started = time.perf_counter()
        reference()
        middle = time.perf_counter()
        work()
        stopped = time.perf_counter()
        rate = items / (stopped - middle)
        rates.append(rate)
        shares.append(rate / (reference_items / (middle - started)))
    return float(np.median(rates)), float(np.median(shares))


def _paired(
    figures: dict[str, float], key: str, work: Callable[[], Any], items: int, repeats: int
) -> None:
    figures[key], figures[key + SHARE] = paired_rate(work, items, repeats)


def inference_figures(n_states: int | None = None, repeats: int = 5) -> dict[str, float]:
    n_states = INFERENCE_STATES if n_states is None else n_states
    ruleset = parse_ruleset(TEN_RULES, "bench", known=catalog())
    pack = compile_rulesets([ruleset])
    rng = np.random.default_rng(0)
    states = np.column_stack([rng.uniform(v.low, v.high, n_states) for v in ruleset.inputs])
    figures = {
        "inference_10_rules_2_inputs_one_core_per_s": median_rate(
            lambda: infer_batch(pack, states), n_states, repeats
        ),
        "inference_10_rules_2_inputs_per_state_kernel_one_core_per_s": median_rate(
            lambda: infer_batch(pack, states, per_state=True), n_states, repeats
        ),
    }
    if nb.config.NUMBA_NUM_THREADS > 1:
        figures["inference_10_rules_2_inputs_all_cores_per_s"] = median_rate(
            lambda: infer_batch(pack, states, parallel=True), n_states, repeats
        )
    return figures


def _thirty_rules(dims: int) -> Ruleset:
    """A fixed, random 30-rule monolithic ruleset over the joint CA-GS-RA state."""
    rng = np.random.default_rng(30)
    inputs, outputs = controller_variables(get_task("ca-gs-ra"), dims, "monolithic")
    rules = []
    for _ in range(30):
        conditions = []
        for variable in rng.choice(np.array(inputs, dtype=object), size=2, replace=False):
            conditions.append(Atom(variable.name, str(rng.choice(variable.term_names))))
        consequents = [Consequent(v.name, str(rng.choice(v.term_names))) for v in outputs]
        rules.append(Rule(conjoin(*conditions), tuple(consequents)))
    return Ruleset(inputs, outputs, tuple(rules))


#: The simulator figures' cases: hierarchical CA-GS-RA (the shipped example
#: composite) in 2D and 3D, and a 30-rule monolithic ruleset in 2D.
SIMULATOR_CASES = ("hierarchy_ca_gs_ra_2d", "hierarchy_ca_gs_ra_3d", "monolithic_30_rules_2d")


def bench_case(
    name: str, batch: int
) -> tuple[Controller, list[Ruleset], EnvironmentBatch, WorldParams]:
    """One simulator case of :data:`SIMULATOR_CASES` at ``batch`` agents: the
    controller, its rulesets (copies of one, spread over the standard environments:
    agent ``i * E + j`` runs copy ``i`` in environment ``j``), the environments and
    the world."""
    params = world_preset(BENCH_WORLD)
    task = get_task("ca-gs-ra")
    if name not in SIMULATOR_CASES:
        raise ValueError(f"no bench case {name!r}; the cases are {', '.join(SIMULATOR_CASES)}")
    if name.startswith("hierarchy"):
        dims = 3 if name.endswith("3d") else 2
        controller, ruleset = Controller(task, dims, "hierarchy"), example_composite(task, dims)
    else:
        controller, ruleset = Controller(task, 2, "single"), _thirty_rules(2)
    envs = EnvironmentBatch.of(task_environments(task, controller.dims, params))
    return controller, [ruleset] * max(1, batch // len(envs)), envs, params


def simulator_figures(repeats: int = 5, batches: tuple[int, ...] | None = None) -> dict[str, float]:
    """Agent-steps per second of each case of :data:`SIMULATOR_CASES`, in the standard
    environments, at each of ``batches`` agents."""
    batches = SIMULATOR_BATCHES if batches is None else batches
    figures: dict[str, float] = {}
    for name in SIMULATOR_CASES:
        for batch in batches:
            controller, rulesets, envs, params = bench_case(name, batch)
            for parallel, cores in ((False, "one_core"), (True, "all_cores")):
                if parallel and nb.config.NUMBA_NUM_THREADS < 2:
                    continue
                steps = int(controller.run(rulesets, envs, params, parallel=parallel).steps.sum())
                _paired(
                    figures,
                    f"{name}_batch_{batch}_{cores}_agent_steps_per_s",
                    functools.partial(controller.run, rulesets, envs, params, parallel=parallel),
                    steps,
                    repeats,
                )
    figures.update(_generation_figures(repeats))
    return figures


#: Team sizes of the multi-agent figures (issue 23: agent-agent sensing is quadratic).
TEAM_SIZES = (4, 8, 16)


def team_figures(repeats: int = 5) -> dict[str, float]:
    """Agent-steps per second of teams, one core: the crossing task's hand-made
    composite (GOALSEEK, AGENTAVOIDANCE) in its 40 team worlds, 2D, K = 4, 8, 16
    (beside the single-agent figures: what sensing each other costs)."""
    from dataclasses import replace

    task = get_task("crossing")
    controller = Controller(task, 2, "hierarchy")
    ruleset = example_composite(task, 2)
    figures: dict[str, float] = {}
    for k in TEAM_SIZES:
        params = replace(world_preset(BENCH_WORLD), agents=k)
        envs = EnvironmentBatch.of(task_environments(task, 2, task.team_world(params)))
        steps = int(controller.run([ruleset], envs, params).steps.sum())
        _paired(
            figures,
            f"team_crossing_2d_k{k}_one_core_agent_steps_per_s",
            functools.partial(controller.run, [ruleset], envs, params),
            steps,
            repeats,
        )
    return figures


def _generation_figures(repeats: int) -> dict[str, float]:
    """A generation's work as evolution sees it: 50 random Full composites of the
    paper's grammar (from 50 to 200 codons) in 4 environments each, one call."""
    from fuzzyevo.behaviors.grammars import controller_grammar
    from fuzzyevo.experiment.evolution import phenotype_ruleset
    from fuzzyevo.experiment.parameters import RunSpec
    from fuzzyevo.ge.mapping import map_genome

    params = world_preset(BENCH_WORLD)
    figures: dict[str, float] = {}
    for dims in (2, 3):
        spec = RunSpec("ca-gs-ra", dims, "full", 0, world=params)
        grammar = controller_grammar("ca-gs-ra", dims, "full")
        rng = np.random.default_rng(50 + dims)
        rulesets = [
            phenotype_ruleset(spec, map_genome(grammar, rng.integers(0, 256, n)).phenotype)
            for n in rng.integers(50, 201, 50)
        ]
        controller = Controller.for_evolution("ca-gs-ra", dims, "full")
        task = get_task("ca-gs-ra")
        envs = EnvironmentBatch.of(task_environments(task, dims, params)[:4])
        steps = int(controller.run(rulesets, envs, params).steps.sum())
        _paired(
            figures,
            f"generation_ca_gs_ra_{dims}d_50_random_full_x4_one_core_agent_steps_per_s",
            functools.partial(controller.run, rulesets, envs, params),
            steps,
            repeats,
        )
    return figures


#: Whole runs with the paper's parameters (Table 1): the cost of one grid cell.
EVOLUTION_CASES = (("ca-gs-ra", 3, "full"), ("ca-gs", 2, "small"), ("ca-gs", 3, "monolithic"))


def evolution_figures(repeats: int = 3) -> dict[str, float]:
    """Seconds per evolution run (50 x 50, one kernel thread), the median over seeds
    0 .. repeats - 1, after a short untimed run that compiles the kernels."""
    from fuzzyevo.experiment.evolution import evolve
    from fuzzyevo.experiment.parameters import GEParams, RunSpec

    figures = {}
    for task, dims, controller in EVOLUTION_CASES:
        world = world_preset(BENCH_WORLD)
        evolve(RunSpec(task, dims, controller, 99, GEParams(population=10, generations=2), world))
        times = []
        for seed in range(repeats):
            started = time.perf_counter()
            ge = GEParams(population=EVOLUTION_POPULATION, generations=EVOLUTION_GENERATIONS)
            evolve(RunSpec(task, dims, controller, seed, ge, world))
            times.append(time.perf_counter() - started)
        key = f"evolution_run_{task.replace('-', '_')}_{dims}d_{controller}_seconds"
        figures[key] = float(np.median(times))
    return figures


#: The sketch's workload per timed call: agents times steps.
SKETCH_AGENTS = 200
SKETCH_STEPS = 1000


@functools.cache
def reference_work() -> tuple[Callable[[], Any], int]:
    """One timed call of the reference loop, and its agent-steps."""
    from fuzzyevo.bench_sketch import sketch_steps, sketch_tables

    work = functools.partial(sketch_steps, SKETCH_AGENTS, SKETCH_STEPS, *sketch_tables())
    return work, SKETCH_AGENTS * SKETCH_STEPS


def reference_figures(repeats: int = 5) -> dict[str, float]:
    """The fixed plain loop of :mod:`fuzzyevo.bench_sketch`: this machine's speed now."""
    work, items = reference_work()
    return {
        "reference_sketch_hierarchy_2d_one_core_agent_steps_per_s": median_rate(
            work, items, repeats
        )
    }


#: The mapping workload (as in the speed issue's comparison with PonyGE2): random
#: genomes of 50 to 200 8-bit codons, standard mapping, no wraps.
MAPPING_GENOMES = 20_000

#: A grammar of the shape of PonyGE2's ``letter.bnf`` (a recursive string of letters
#: through several levels), written here for the mapping figure.
LETTERS = """
<string> ::= <letter> | <letter> <string>
<letter> ::= <vowel> | <consonant> | <mark>
<mark> ::= "," | "." | "!" | "?"
<vowel> ::= "a" | "e" | "i" | "o" | "u" | "A" | "E" | "I" | "O" | "U"
<consonant> ::= <lower> | <upper>
<lower> ::= "b" | "c" | "d" | "f" | "g" | "h" | "k" | "l" | "m" | "n" | "p" | "r" | "s" | "t"
<upper> ::= "B" | "C" | "D" | "F" | "G" | "H" | "K" | "L" | "M" | "N" | "P" | "R" | "S" | "T"
"""


def mapping_figures(repeats: int = 5) -> dict[str, float]:
    """Genomes mapped per second by the compiled mapping, one call per population."""
    from fuzzyevo.behaviors.grammars import controller_grammar
    from fuzzyevo.ge.compiled import compile_grammar, map_population
    from fuzzyevo.ge.grammar import parse_grammar

    rng = np.random.default_rng(7)
    genomes = [rng.integers(0, 256, rng.integers(50, 201)) for _ in range(MAPPING_GENOMES)]
    figures = {}
    for name, grammar in (
        ("paper_figure_3", controller_grammar("ca-gs", 2, "monolithic")),
        ("letters", parse_grammar(LETTERS, "letters")),
    ):
        compiled = compile_grammar(grammar)
        figures[f"mapping_{name}_genomes_per_s"] = median_rate(
            functools.partial(map_population, compiled, genomes, 0, None),
            len(genomes),
            repeats,
        )
    return figures


def run_benchmarks(repeats: int = 5, evolution: bool = False) -> dict[str, Any]:
    from fuzzyevo.experiment.executors import machine

    return {
        "machine": {**machine(), "numba_threads": nb.config.NUMBA_NUM_THREADS},
        **reference_figures(repeats),
        **simulator_figures(repeats),
        **team_figures(repeats),
        **inference_figures(repeats=repeats),
        **mapping_figures(repeats),
        **(evolution_figures(repeats) if evolution else {}),
    }


REFERENCE = "reference_sketch_hierarchy_2d_one_core_agent_steps_per_s"


def format_report(figures: dict[str, Any]) -> str:
    """One line per figure; agent-step rates also as a share of the reference loop:
    the paired share (:func:`paired_rate`) where it was measured, else the rate over
    the reference figure of the same run."""
    lines = [f"machine: {figures['machine']}"]
    reference = figures.get(REFERENCE)
    for key, value in figures.items():
        if key == "machine" or key.endswith(SHARE):
            continue
        if key.endswith("_seconds"):
            lines.append(f"{key:<72} {value:8.2f} s")
            continue
        share = ""
        if key.endswith("agent_steps_per_s") and key != REFERENCE:
            if key + SHARE in figures:
                share = f"   ({figures[key + SHARE]:.2f} of the reference, paired)"
            elif reference:
                share = f"   ({value / reference:.2f} of the reference)"
        lines.append(f"{key:<72} {value / 1e6:8.2f} M{share}")
    return "\n".join(lines)
