"""Experiment files (TOML): a grid of tasks x dims x controllers x seeds.

Layout::

    name = "paper"                     # names the experiment in the database
    description = "..."                # optional
    environments = "walls.json"        # optional: an environment file (relative to this
                                       # file), or generator = "NAME" (both: see
                                       # experiment/environment_choice.py); a block's own
                                       # replaces it
    [ge]                               # optional: GE parameters for every block
    population = 50
    training_folds = 8                 # optional: train on the 8 folds other than the
                                       # validation and testing folds (default 1: the
                                       # seed's fold; experiment/folds.py); learner
                                       # blocks follow it unless [block.rl] says
    generations_per_task = 5           # optional: generations per work item between
                                       # checkpoints (how the grid is executed, not what
                                       # a run is: no part of a run's key; top level only)
    [world]                            # optional: world parameters for every block
    preset = "paper"                   # a named world (world/presets.py); the default
    max_steps = 1500                   # single fields override the preset

    [[block]]                          # one or more
    tasks = ["ca-gs", "ca-gs-ra"]
    dims = [2, 3]
    controllers = ["monolithic", "full", "large", "medium", "small"]
    seeds = 30                         # 0 .. 29; or a list, e.g. [0, 5, 9]
    skip = [{ dims = 2, controller = "medium" }]   # optional: combinations left out
    name = "hand-made"                 # optional: names the block (for dependencies)
    experiment = "paper-cluttered"     # optional: store the block's runs as another
                                       # experiment of the database (default: the file's
                                       # name); a study of several worlds gives each world
                                       # its own, so each has its baselines and claims
    hierarchy = "my-tree.toml"         # optional: a behavior hierarchy file (relative to
                                       # this file) or a shipped name, instead of the task's
    fusions = ["center-of-sums", "threshold"]   # optional: each composite run once per
    fusion_cut = 0.25                  # fusion method (experiment/fusions.py); the cut
                                       # of "threshold"
    generator = { name = "resampled", seed = 1 }   # optional: as at the top level
    [block.ge]                         # optional overrides for this block
    [block.world]                      # likewise (preset = "compact", fields)
    [block.primitives]                 # optional: swap primitives of the hierarchy
    goal-seek = "my-goal-seek-{dims}d.rules"      # a ruleset (or definition .toml) file
    collision-avoidance = { block = "evolve-ca" }  # the Best-of-Run of block evolve-ca's
                                       # run with the same dims and seed

A block that uses another block's Best-of-Run runs once that run has finished: the
grid runs the blocks in dependency order, and resuming resolves the same runs again
from the stored results. Unknown keys and bad values are errors naming the file and
the key.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from fuzzyevo.behaviors.abstractions import LEVELS
from fuzzyevo.behaviors.tasks import (
    CONTROLLERS,
    PRIMITIVE_CONTROLLERS,
    controller_variables,
    get_task,
    task_names,
)
from fuzzyevo.errors import ExperimentError, FuzzyevoError
from fuzzyevo.experiment.environment_choice import KEYS as CHOICE_KEYS
from fuzzyevo.experiment.environment_choice import EnvironmentResolver, parse_choice
from fuzzyevo.experiment.fusions import FUSION_KEYS, block_fusions, with_fusion
from fuzzyevo.experiment.learners import RLSpec, learners
from fuzzyevo.experiment.parameters import GEParams, RunSpec
from fuzzyevo.experiment.reuse import (
    Planned,
    block_hierarchy,
    check_dependencies,
    resolve_runs,
)
from fuzzyevo.experiment.rl_blocks import RL_KEYS, is_learner_block, learner_specs
from fuzzyevo.experiment.tables import (
    DEFAULT_GENERATIONS_PER_ITEM,
    GENERATIONS_PER_ITEM_KEY,
    check_keys,
    execution_table,
    parameters,
    seed_list,
    string_list,
    table_error,
    world_table,
)
from fuzzyevo.world.params import WorldParams


@dataclass(frozen=True)
class Experiment:
    name: str
    description: str
    source: str
    config: dict
    specs: tuple[RunSpec, ...]  # runs that need nothing else
    skipped: tuple[str, ...]  # combinations left out, for the report
    planned: tuple[Planned, ...] = ()
    block_runs: tuple[tuple[str, tuple[RunSpec, ...]], ...] = ()  # named blocks' own runs
    learner_runs: tuple[RLSpec, ...] = ()  # learner blocks' runs (experiment/rl_blocks.py)
    # spec key -> the experiment its block stores it under, where a block names one
    stored_as: tuple[tuple[str, str], ...] = ()
    #: generations one work item advances a GE run between checkpoints (a crash loses
    #: at most these): how the grid is executed, so no part of any run's key
    generations_per_item: int = DEFAULT_GENERATIONS_PER_ITEM

    @property
    def run_count(self) -> int:
        return len(self.specs) + len(self.planned) + len(self.learner_runs)

    def parts(self) -> list[Experiment]:
        """The experiments the file's runs are stored as, in the order their runs first
        name them (GE runs, then the learners'): itself when no block names another
        (``experiment = ...``). A learner block may store its runs in another experiment
        too, such as the one a study's GE part ran in."""
        if not self.stored_as:
            return [self]
        part_of = dict(self.stored_as)
        every: list[RunSpec | RLSpec] = [*self.specs, *(p.spec for p in self.planned)]
        every += self.learner_runs
        order = list(dict.fromkeys(part_of.get(s.key(), self.name) for s in every))

        def mine(spec: RunSpec | RLSpec, part: str) -> bool:
            return part_of.get(spec.key(), self.name) == part

        return [
            replace(
                self,
                name=part,
                specs=tuple(s for s in self.specs if mine(s, part)),
                planned=tuple(p for p in self.planned if mine(p.spec, part)),
                block_runs=tuple(
                    (block, runs)
                    for block, runs in self.block_runs
                    if all(mine(s, part) for s in runs)
                ),
                learner_runs=tuple(r for r in self.learner_runs if mine(r, part)),
                stored_as=(),
            )
            for part in order
        ]

    def resolve(self, finished: dict[str, str]) -> list[RunSpec | RLSpec]:
        """Every run that can be specified now: those that need nothing, and those whose
        primitives' runs are in ``finished`` (spec key -> Best-of-Run ruleset text)."""
        return [
            *resolve_runs(self.specs, self.planned, self.block_runs, finished),
            *self.learner_runs,
        ]


def parse_experiment(
    text: str,
    source: str = "<experiment>",
    world: WorldParams | None = None,
    directory: Path | None = None,
) -> Experiment:
    """The experiment in ``text``; ``world`` replaces the default world (the ``paper``
    preset) that the file's ``[world]`` tables start from; ``directory`` is where the
    file's relative paths (environments, hierarchies, primitives) start (default: the
    working directory)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ExperimentError(f"{source}: {error}") from None
    check_keys(
        source,
        "top level",
        data,
        {"name", "description", "ge", "world", "block", *CHOICE_KEYS},
        ("ge", "world"),
    )
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise table_error(source, "name", "a non-empty string is required")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise table_error(source, "description", "must be a string")
    ge_table, generations_per_item = execution_table(source, data.get("ge", {}))
    ge = parameters(source, "ge", ge_table, GEParams, GEParams())
    world = world_table(source, "world", data.get("world", {}), world or WorldParams())

    def fail(where: str, message: str) -> ExperimentError:
        return table_error(source, where, message)

    choice = parse_choice(data, "", directory, None, fail)
    resolver = EnvironmentResolver(fail)
    blocks = data.get("block")
    if not isinstance(blocks, list) or not blocks:
        raise table_error(source, "block", "at least one [[block]] is required")
    specs: list[RunSpec] = []
    learner_runs: list[RLSpec] = []
    planned: list[Planned] = []
    skipped: list[str] = []
    seen: set[str] = set()
    names: dict[str, int] = {}
    for b, block in enumerate(blocks):
        if isinstance(block, dict) and "name" in block:
            label = block["name"]
            if not isinstance(label, str) or not label:
                raise table_error(source, f"block[{b}].name", "must be a non-empty string")
            if label in names:
                raise table_error(source, f"block[{b}].name", f"two blocks are named {label!r}")
            names[label] = b
    block_runs: dict[str, list[RunSpec]] = {}
    stored_as: dict[str, str] = {}
    depends: dict[str, set[str]] = {}
    for b, block in enumerate(blocks):
        where = f"block[{b}]"
        if not isinstance(block, dict):
            raise table_error(source, where, "must be a table")
        check_keys(
            source,
            where,
            block,
            {"tasks", "dims", "controllers", "seeds", "skip", "ge", "world", "name"}
            | {"hierarchy", "primitives", "experiment", *CHOICE_KEYS}
            | FUSION_KEYS
            | RL_KEYS,
            ("ge", "world"),
        )
        block_name = block.get("name", where)
        stored_under = block.get("experiment", name)
        if not isinstance(stored_under, str) or not stored_under.strip():
            raise table_error(source, f"{where}.experiment", "must be a non-empty string")
        if stored_under != name and "primitives" in block:
            raise table_error(
                source,
                f"{where}.experiment",
                "a block that reuses Best-of-Runs is stored with the file's experiment",
            )
        block_choice = parse_choice(block, where, directory, choice, fail)
        for key in ("tasks", "dims", "controllers", "seeds"):
            if key not in block:
                raise table_error(source, where, f"missing key {key!r}")
        tasks = string_list(source, f"{where}.tasks", block["tasks"], task_names())
        dims = string_list(source, f"{where}.dims", block["dims"], (2, 3))
        controllers = string_list(
            source,
            f"{where}.controllers",
            block["controllers"],
            (*CONTROLLERS, *sorted(learners())),
        )
        seeds = seed_list(source, f"{where}.seeds", block["seeds"])
        if is_learner_block(controllers):
            block_world = world_table(source, f"{where}.world", block.get("world", {}), world)
            for learner_spec in learner_specs(
                block,
                where,
                tasks,
                dims,
                controllers,
                seeds,
                block_world,
                block_choice,
                resolver,
                fail,
                ge.training_folds,
            ):
                if learner_spec.key() in seen:
                    raise table_error(source, where, f"run {learner_spec.label} appears twice")
                seen.add(learner_spec.key())
                learner_runs.append(learner_spec)
                if stored_under != name:  # e.g. beside the GE runs of its world
                    stored_as[learner_spec.key()] = stored_under
            continue
        for key in RL_KEYS:
            if key in block:
                raise table_error(source, f"{where}.{key}", "is for learner blocks (ppo, sac, ...)")
        fusions = block_fusions(source, where, block, table_error)
        if "fusions" in block and not any(c in LEVELS for c in controllers):
            raise table_error(source, f"{where}.fusions", "needs a composite controller (a level)")
        if isinstance(block.get("ge"), dict) and GENERATIONS_PER_ITEM_KEY in block["ge"]:
            raise table_error(
                source,
                f"{where}.ge.{GENERATIONS_PER_ITEM_KEY}",
                "is how the whole grid is executed, not what a run is: set it in the "
                "top-level [ge] table",
            )
        block_ge = parameters(source, f"{where}.ge", block.get("ge", {}), GEParams, ge)
        block_world = world_table(source, f"{where}.world", block.get("world", {}), world)
        skips = block.get("skip", [])
        if not isinstance(skips, list) or not all(isinstance(s, dict) for s in skips):
            raise table_error(source, f"{where}.skip", "must be a list of tables")
        for k, skip in enumerate(skips):
            check_keys(source, f"{where}.skip[{k}]", skip, {"task", "dims", "controller"})
        for task in tasks:
            for d in dims:
                for controller in controllers:
                    combination = {"task": task, "dims": d, "controller": controller}
                    if any(all(combination[k] == v for k, v in s.items()) for s in skips):
                        skipped.append(f"{task} {d}D {controller}")
                        continue
                    if controller in PRIMITIVE_CONTROLLERS and (
                        "hierarchy" in block or "primitives" in block
                    ):
                        raise table_error(
                            source, where, "hierarchy and primitives need composite controllers"
                        )
                    tree, needs = block_hierarchy(
                        source, where, block, task, d, directory, names, table_error
                    )
                    try:
                        controller_variables(get_task(task), d, controller, tree)
                        # a multi-agent task's team size, unless the world gives one
                        task_world = get_task(task).team_world(block_world)
                    except FuzzyevoError as error:
                        raise table_error(source, where, str(error)) from None
                    for _target_node, target in needs:
                        depends.setdefault(block_name, set()).add(target)
                    sets = resolver.resolve(block_choice, get_task(task), d, task_world)
                    composite = controller in LEVELS
                    methods = fusions if composite else fusions[:1]
                    cut = block.get("fusion_cut")
                    for method, seed in ((m, seed) for m in methods for seed in seeds):
                        spec = RunSpec(
                            task,
                            d,
                            controller,
                            seed,
                            block_ge,
                            task_world,
                            with_fusion(tree, task, method, cut) if composite else tree,
                            environments=sets,
                        )
                        if needs:
                            planned.append(Planned(spec, needs))
                        elif spec.key() in seen:
                            raise table_error(source, where, f"run {spec.label} appears twice")
                        else:
                            seen.add(spec.key())
                            specs.append(spec)
                        block_runs.setdefault(block_name, []).append(spec)
                        if stored_under != name:
                            stored_as[spec.key()] = stored_under
    check_dependencies(source, planned, block_runs, depends, names, table_error)
    return Experiment(
        name,
        description,
        source,
        data,
        tuple(specs),
        tuple(skipped),
        tuple(planned),
        tuple((k, tuple(v)) for k, v in block_runs.items()),
        tuple(learner_runs),
        tuple(stored_as.items()),
        generations_per_item,
    )


def load_experiment(path: str | Path) -> Experiment:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except IsADirectoryError:
        raise ExperimentError(f"{path}: is a directory, not an experiment file") from None
    except OSError as error:
        raise ExperimentError(f"{path}: cannot read ({error.strerror})") from None
    except UnicodeDecodeError:
        raise ExperimentError(f"{path}: not UTF-8 text") from None
    return parse_experiment(text, str(path), directory=path.parent)


#: Experiments shipped with the package (``experiments/`` in the repository holds
#: the same files, to read and copy).
PRESETS = ("paper", "quick")


def load_preset(name: str, world: WorldParams | None = None) -> Experiment:
    """A shipped experiment; ``world`` replaces its default world (``--world-preset``)."""
    from importlib.resources import files

    if name not in PRESETS:
        raise ExperimentError(f"no shipped experiment {name!r} (there are: {', '.join(PRESETS)})")
    resource = files("fuzzyevo.experiment") / "presets" / f"{name}.toml"
    return parse_experiment(resource.read_text(encoding="utf-8"), f"{name}.toml", world)
