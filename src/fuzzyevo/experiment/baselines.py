"""Control baselines: controllers that are not evolved, scored with the runs' folds.

What an evolved controller is worth depends on what it needs no evolution to get.
For each (task, dims) of an experiment and each seed of its runs there, these are
scored with that seed's fold protocol (train on fold ``seed mod 10``, validate on
``seed + 1``, test on ``seed + 2``: the folds of the runs with that seed; where the
runs train on 8 folds, ``ge.training_folds = 8``, the baselines' training folds are
those 8 too), in the world of those runs (their spec's ``world``), so a baseline
pairs with the runs of its seed:

* ``constant``: the best *constant composite*. A constant composite holds one DOA
  term per primitive whatever the state, written in the ruleset language as two
  rules that ignore it (:func:`constant_text`)::

      IF goal-arrival-time IS NOW THEN collision-avoidance-doa IS HIGH AND goal-seek-doa IS LOW
      IF goal-arrival-time IS NOT NOW THEN collision-avoidance-doa IS HIGH AND goal-seek-doa IS LOW

  Their firing strengths are ``m`` and ``1 - m``, so together they always fire in
  full measure and each DOA is the Center of Sums of one set, ``M / A``. In floating
  point ``(m M + (1 - m) M) / (m A + (1 - m) A)`` is that to within a few ulps, not
  always exactly: a constant composite's DOA moves in the last bits between states
  (``tests/unit/experiment/test_baselines.py`` measures it; no more than 1e-15 relative), so it is
  constant for every purpose but bit-identity. Every combination of the DOA
  variables' terms (from the variable catalog: 5 x 5 for CA-GS, 5 x 5 x 5 for
  CA-GS-RA) is a candidate, listed in :func:`constant_terms`'s order. Per seed the
  candidate with the highest mean fitness over the 8 environments of its training
  and validation folds is chosen (36 with 8 training folds; the first in that order
  on ties; the mean is ``math.fsum`` over their count, exactly rounded, so no
  summation order can split a tie) and
  scored on the testing fold: the strongest controller that needs no state. (A DOA
  term's value is its centroid: ZERO is about 0.019, not 0. As the motor commands
  are the Center of Sums of the weighted primitives' sets, a primitive held at a
  small DOA still steers alone wherever the other primitives' rules do not fire.)
* ``equal`` (only when asked: ``equal_doa``; the paper's report has no row for it):
  the *equal-DOA composite*, the constant composite with every DOA at its top term
  (FULL), chosen by nothing: issue 24's floor for the learners, what a policy that
  weighs every primitive alike gets.
* ``example``: the shipped example hierarchy (``behaviors/data/examples``).
* ``collision-avoidance``, ``goal-seek``, ``runaway``: each of the task's shipped
  primitives alone, giving the motor commands itself.

The goalseek task (GOALSEEK evolved alone) has no composite: its only baseline is
the shipped ``goal-seek`` primitive.

An episode's fitness does not depend on the seed, nor on the other agents of a
simulator call, so every candidate is simulated once in all 40 standard
environments of the (task, dims) (one simulator call for all candidates) and each
seed's choice and scores are read from that table. Runs whose spec names an
environment set (a file or a generator: ``RunSpec.environments``) get their
baselines in that set, with its folds of N/10; runs over a hierarchy of their own
(``RunSpec.hierarchy``: a file's, primitives swapped, or another fusion method) get
theirs over that hierarchy, so that a state-free control fuses as the runs do.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fuzzyevo.behaviors.abstractions import LEVELS
from fuzzyevo.behaviors.catalog import catalog
from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.primitives import shipped_primitive
from fuzzyevo.behaviors.tasks import (
    Task,
    controller_variables,
    example_composite,
    get_task,
    primitive_ruleset,
    task_environments,
)
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.folds import DEFAULT_TRAINING_FOLDS, seed_folds, training_folds_of
from fuzzyevo.experiment.parameters import RunSpec
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.store import Store
from fuzzyevo.world.environment_files import EnvironmentSet
from fuzzyevo.world.environments import EnvironmentBatch, fold_indices, folds_indices
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES

#: The input the two rules of a constant composite test: the Full level of every
#: composite task reads it, and NOW and NOT NOW cover every state between them.
CONSTANT_INPUT, CONSTANT_TERM = "goal-arrival-time", "NOW"
GOAL = OUTCOMES.index("goal")


@dataclass(frozen=True)
class BaselineResult:
    """One baseline of one seed: the rows of the ``baselines`` table."""

    task: str
    dims: int
    kind: str
    seed: int
    folds: tuple[int, int, int]  # training (the seed's, nominal), validation, testing
    description: str
    training: float  # mean fitness on the training folds (the runs' training set)
    validation: float
    test: float
    test_per_environment: tuple[float, ...]
    test_goal_share: float  # share of the testing fold's episodes reaching the goal


@dataclass(frozen=True)
class Table:
    """Candidates simulated in all 40 standard environments of a (task, dims)."""

    descriptions: tuple[str, ...]
    fitness: np.ndarray  # (candidates, environments)
    goal: np.ndarray  # (candidates, environments): the episode reached the goal


def composite(task: Task) -> bool:
    """The task evolves composites (goalseek evolves its primitive alone)."""
    return "full" in task.controllers


def baseline_kinds(
    task: Task, hierarchy: Hierarchy | None = None, dims: int | None = None
) -> tuple[str, ...]:
    """The kinds of baseline a task has (over ``hierarchy`` in ``dims``, the runs'
    own, when not the task's), in the order of ``report.data.BASELINE_KINDS``: where
    no example composite fits the hierarchy there is no ``example``."""
    if not composite(task):
        return ("goal-seek",)
    if hierarchy is not None and dims is None:
        raise ValueError("baseline_kinds: a hierarchy's kinds depend on its dims")
    fitting = hierarchy is None or _example(task, int(dims or 2), hierarchy) is not None
    return ("constant", *(("example",) if fitting else ()), *task.primitives)


def _example(task: Task, dims: int, tree: Hierarchy | None) -> tuple[Ruleset, str] | None:
    """The example composite over ``tree`` (None: the task's hierarchy) and the name of
    its file: the hierarchy's own, else the task's where its evolved composite reads
    and weighs what the task's does (a run's stored hierarchy keeps no example: it is
    not part of the run), else None."""
    node = tree.evolved() if tree is not None else None
    if tree is None or (node is not None and dict(node.example).get(dims) is not None):
        return example_composite(task, dims, tree), (tree or task).name
    try:
        same = controller_variables(task, dims, "full", tree) == controller_variables(
            task, dims, "full"
        )
    except FuzzyevoError:
        return None
    return (example_composite(task, dims), task.name) if same else None


# ------------------------------------------------------------ constant composites


def doa_terms(task: Task) -> tuple[tuple[str, ...], ...]:
    """The terms of each of the task's primitives' DOA output, as the catalog has them."""
    table = catalog()
    return tuple(table[f"{b}-doa"].term_names for b in task.primitives)


def constant_terms(task: Task) -> list[tuple[str, ...]]:
    """Every constant composite, one DOA term per primitive (in the task's primitive
    order), the first primitive varying slowest and each in its catalog term order:
    the order in which ties are broken."""
    return list(itertools.product(*doa_terms(task)))


def equal_terms(task: Task) -> tuple[str, ...]:
    """The equal-DOA composite's terms: each primitive's top DOA term (FULL)."""
    return tuple(terms[-1] for terms in doa_terms(task))


def constant_text(task: Task, terms: Sequence[str]) -> str:
    """The two rules of a constant composite, in the ruleset language."""
    consequent = " AND ".join(
        f"{b}-doa IS {t}" for b, t in zip(task.primitives, terms, strict=True)
    )
    return "".join(
        f"IF {CONSTANT_INPUT} IS {hedge}{CONSTANT_TERM} THEN {consequent}\n"
        for hedge in ("", "NOT ")
    )


def constant_ruleset(
    task: Task, dims: int, terms: Sequence[str], hierarchy: Hierarchy | None = None
) -> Ruleset:
    """A constant composite over the evolved composite of ``hierarchy`` (the task's
    when None), whose DOA outputs are the task's primitives' (:func:`check_hierarchy`)."""
    inputs, outputs = controller_variables(task, dims, "full", hierarchy)
    return parse_ruleset(
        constant_text(task, terms), "constant composite", inputs=inputs, outputs=outputs
    )


def fits(task: Task, dims: int, hierarchy: Hierarchy) -> bool:
    """Whether the baselines can be made over ``hierarchy`` (:func:`check_hierarchy`)."""
    try:
        check_hierarchy(task, dims, hierarchy)
    except FuzzyevoError:
        return False
    return True


def check_hierarchy(task: Task, dims: int, hierarchy: Hierarchy) -> None:
    """Refuse a hierarchy the baselines cannot be made over: one whose evolved
    composite does not weigh the task's primitives (the constant composites are
    combinations of their DOA terms) or does not read ``goal-arrival-time``."""
    inputs, outputs = controller_variables(task, dims, "full", hierarchy)
    want = [f"{b}-doa" for b in task.primitives]
    if [v.name for v in outputs] != want or CONSTANT_INPUT not in [v.name for v in inputs]:
        raise FuzzyevoError(
            f"{hierarchy.source}: its evolved composite weighs "
            f"{', '.join(v.name for v in outputs)}; the baselines need {', '.join(want)} and "
            f"the input {CONSTANT_INPUT}"
        )


# ------------------------------------------------------------ simulating


def simulate_table(
    task: Task,
    dims: int,
    kind: str,
    rulesets: Sequence[Ruleset],
    descriptions: Sequence[str],
    world: WorldParams,
    parallel: bool = False,
    environment_set: EnvironmentSet | None = None,
    hierarchy: Hierarchy | None = None,
) -> Table:
    """Every ruleset in every standard environment (or of ``environment_set``), one
    simulator call; ``kind`` is the :class:`Controller` kind (``hierarchy``, over
    ``hierarchy`` or the task's, or ``single``)."""
    environments = EnvironmentBatch.of(task_environments(task, dims, world, environment_set))
    tree = hierarchy if kind == "hierarchy" else None
    result = Controller(task, dims, kind, tree).run(
        rulesets, environments, world, parallel=parallel
    )
    shape = (len(rulesets), len(environments))
    return Table(
        tuple(descriptions), result.fitness.reshape(shape), result.outcome.reshape(shape) == GOAL
    )


def constant_table(
    task: Task,
    dims: int,
    world: WorldParams,
    parallel: bool = False,
    environment_set: EnvironmentSet | None = None,
    hierarchy: Hierarchy | None = None,
) -> Table:
    candidates = constant_terms(task)
    rulesets = [constant_ruleset(task, dims, terms, hierarchy) for terms in candidates]
    descriptions = [", ".join(t) for t in candidates]
    return simulate_table(
        task, dims, "hierarchy", rulesets, descriptions, world, parallel, environment_set, hierarchy
    )


def selection_score(fitness: np.ndarray, environments: Sequence[int]) -> float:
    """The mean fitness over ``environments``, exactly rounded (``math.fsum``)."""
    return math.fsum(float(fitness[e]) for e in environments) / len(environments)


def choose(table: Table, seed: int, training_folds: int = DEFAULT_TRAINING_FOLDS) -> int:
    """The candidate with the highest mean fitness over the seed's training and
    validation environments; the first on ties."""
    _, validation, _ = seed_folds(seed)
    count = table.fitness.shape[1]
    chosen = folds_indices(training_folds_of(seed, training_folds), count) + fold_indices(
        validation, count
    )
    scores = [selection_score(row, chosen) for row in table.fitness]
    return int(np.argmax(scores))  # argmax: the first of equal maxima


def score(
    table: Table,
    candidate: int,
    task: str,
    dims: int,
    kind: str,
    seed: int,
    training_folds: int = DEFAULT_TRAINING_FOLDS,
) -> BaselineResult:
    """One candidate of the table scored with the seed's folds."""
    folds = seed_folds(seed)
    fitness = table.fitness[candidate]
    count = len(fitness)
    sets = (training_folds_of(seed, training_folds), folds[1], folds[2])
    # a mean over a fold as a run's BoR test is computed (evolution.finish): np.mean
    training, validation, test_mean = (
        float(np.mean(fitness[folds_indices(f, count)])) for f in sets
    )
    test = fold_indices(folds[2], count)
    return BaselineResult(
        task,
        dims,
        kind,
        seed,
        folds,
        table.descriptions[candidate],
        training,
        validation,
        test_mean,
        tuple(float(x) for x in fitness[test]),
        float(np.mean(table.goal[candidate][test])),
    )


def baselines_for(
    task_name: str,
    dims: int,
    world: WorldParams,
    seeds: Sequence[int],
    parallel: bool = False,
    environment_set: EnvironmentSet | None = None,
    training_folds: int = DEFAULT_TRAINING_FOLDS,
    hierarchy: Hierarchy | None = None,
    equal_doa: bool = False,
) -> list[BaselineResult]:
    """Every baseline of (task, dims) in ``world`` (and ``environment_set``, if not
    the standard one), for each seed, training on the runs' ``training_folds``, over
    the runs' ``hierarchy`` when it is not the task's: its fusion method, its
    primitives (each alone is the hierarchy's, swapped or not) and its example
    composite (none if it has no example); ``equal_doa``: the ``equal`` kind too."""
    task = get_task(task_name)
    rows: list[BaselineResult] = []
    n = training_folds
    if hierarchy is not None:
        check_hierarchy(task, dims, hierarchy)
    kinds = baseline_kinds(task, hierarchy, dims)
    if composite(task):
        constant = constant_table(task, dims, world, parallel, environment_set, hierarchy)
        rows += [
            score(constant, choose(constant, s, n), task.name, dims, "constant", s, n)
            for s in seeds
        ]
        if equal_doa:
            top = constant_terms(task).index(equal_terms(task))
            rows += [score(constant, top, task.name, dims, "equal", s, n) for s in seeds]
    example_of = _example(task, dims, hierarchy) if "example" in kinds else None
    if example_of is not None:
        ruleset, name = example_of
        example = simulate_table(
            task,
            dims,
            "hierarchy",
            [ruleset],
            [f"the shipped example hierarchy (examples/{name}-{dims}d.rules)"],
            world,
            parallel,
            environment_set,
            hierarchy,
        )
        rows += [score(example, 0, task.name, dims, "example", s, n) for s in seeds]
    alone = simulate_table(
        task,
        dims,
        "single",
        [_primitive(b, dims, hierarchy) for b in task.primitives],
        [_alone(b, dims, hierarchy) for b in task.primitives],
        world,
        parallel,
        environment_set,
    )
    for k, behavior in enumerate(task.primitives):
        if behavior in kinds:
            rows += [score(alone, k, task.name, dims, behavior, s, n) for s in seeds]
    return rows


def _primitive(behavior: str, dims: int, hierarchy: Hierarchy | None) -> Ruleset:
    """The primitive ``behavior`` as the runs' hierarchy has it (swapped or shipped)."""
    if hierarchy is None or behavior not in [p.name for p in hierarchy.primitives()]:
        return primitive_ruleset(behavior, dims)
    return next(p for p in hierarchy.primitives() if p.name == behavior).ruleset(dims)


def _alone(behavior: str, dims: int, hierarchy: Hierarchy | None) -> str:
    shipped = f"{behavior} alone (primitives/{behavior}-{dims}d.rules)"
    if hierarchy is None or behavior not in [p.name for p in hierarchy.primitives()]:
        return shipped
    own = next(p for p in hierarchy.primitives() if p.name == behavior)
    if own.rules == shipped_primitive(behavior).rules:
        return shipped
    return f"{behavior} alone ({own.file(dims)})"


# ------------------------------------------------------------ the experiment


def specs_by_configuration(store: Store, experiment: str) -> dict[tuple[str, int], list[RunSpec]]:
    """The specs of every GE run of the experiment (finished or not), by (task, dims)."""
    grouped: dict[tuple[str, int], list[RunSpec]] = {}
    for stored in store.stored_specs(experiment):
        run = RunSpec.from_dict(stored)
        grouped.setdefault((run.task, run.dims), []).append(run)
    return grouped


def compute_baselines(
    store: Store, experiment: str, parallel: bool = True, equal_doa: bool = False
) -> int:
    """Store the baselines of every (task, dims) of the experiment; rows written
    (``equal_doa``: with the ``equal`` kind, the learners' floor, where a constant
    composite fits).

    The seeds and the world of a (task, dims) are those of its runs. A (task, dims)
    whose baselines are all stored already is skipped (they are a pure function of
    the seeds and the world), so running it again writes nothing and duplicates
    nothing; otherwise its baselines are all made again and replace what it had. A
    (task, dims) whose runs live in more than one world, or more than one environment
    set, or train on more than one number of folds (``ge.training_folds``), or whose
    composite runs have more than one hierarchy (a ``fusions`` axis, or blocks with
    other hierarchies), gets none (and loses any it had): a baseline pairs with runs
    only in their world, their environments, their training folds and their
    hierarchy, fusion method included (the store keeps one baseline per seed and kind,
    so two readings of a seed cannot both have one). Over one hierarchy that is not
    the task's, the baselines are made over it (:func:`baselines_for`), or none when
    its evolved composite does not weigh the task's primitives (:func:`fits`).
    """
    written = 0
    stored = store.baseline_keys(experiment)
    for (task, dims), specs in sorted(specs_by_configuration(store, experiment).items()):
        worlds = {(spec.world, spec.environments, spec.ge.training_folds) for spec in specs}
        # the composites' hierarchy (with its fusion); monolithic runs have none
        trees = {spec.hierarchy for spec in specs if spec.controller in LEVELS}
        if len(worlds) != 1 or len(trees) > 1:
            if any(key[:2] == (task, dims) for key in stored):
                store.replace_baselines(experiment, task, dims, [])
            continue
        tree = trees.pop() if trees else None
        seeds = sorted({spec.seed for spec in specs})
        kinds = baseline_kinds(get_task(task), tree, dims)
        if equal_doa and "constant" in kinds:
            kinds = ("equal", *kinds)
        if all((task, dims, kind, seed) in stored for kind in kinds for seed in seeds):
            continue
        world, environment_set, training_folds = worlds.pop()
        if tree is not None and not fits(get_task(task), dims, tree):
            rows: list[BaselineResult] = []  # no constant composite fits its composite
        else:
            rows = baselines_for(
                task, dims, world, seeds, parallel, environment_set, training_folds, tree, equal_doa
            )
        store.replace_baselines(experiment, task, dims, rows)
        written += len(rows)
    return written
