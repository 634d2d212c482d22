"""Tasks: a registry of what an agent must do, and the state each controller sees.

A :class:`Task` names its worlds (obstacles, hazards, the environment generator), its
behavior hierarchy (for the composite controllers) or the primitive it evolves, and
its controllers. Tasks are registered by name with :func:`register_task` (in
:data:`REGISTRY`, a :class:`~fuzzyevo.registry.Registry`); another package adds its
own through the entry-point group ``fuzzyevo.tasks`` (an entry point is a callable
that returns its tasks), and the shipped tasks are registered exactly
that way (:mod:`fuzzyevo.behaviors.shipped_tasks`). Nothing in the package branches
on a task's name.

Controllers: ``monolithic`` (one ruleset over every primitive's state, giving motor
commands), the composite levels ``full``, ``large``, ``medium``, ``small`` (the
hierarchy's evolved composite over an abstraction of its children's state; paper,
section 6), ``primitive`` (a primitive task's ruleset: motor commands) and
``primitive-priority`` (the same, and rules for its dynamic priority, so that it can
serve a Small composite when reused).

Fitness is the world's (Table 2's terms, :class:`~fuzzyevo.world.params.WorldParams`)
for every task; a task's worlds decide which terms can apply (no hazards: no runaway
term). ``Task.fitness`` says which, for the documentation.
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Iterable
from dataclasses import dataclass, replace

from fuzzyevo.behaviors.abstractions import LEVELS
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.primitives import Primitive, shipped_primitive
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.behaviors.variables import variables
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.compiled import Schema
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.fuzzy.variables import Variable
from fuzzyevo.registry import Registry, did_you_mean
from fuzzyevo.world.environment_files import EnvironmentSet, check_fits
from fuzzyevo.world.environments import Environment
from fuzzyevo.world.features import PRIORITIES, features, motors
from fuzzyevo.world.generators import generate_environments, task_world
from fuzzyevo.world.params import MAX_AGENTS, WorldParams
from fuzzyevo.world.standard import standard_environments
from fuzzyevo.world.teams import TeamError

PRIMITIVE_CONTROLLERS = ("primitive", "primitive-priority")
CONTROLLERS = ("monolithic", *LEVELS, *PRIMITIVE_CONTROLLERS)
#: The paper's behaviors, for the joint schema of its tasks.
PAPER_BEHAVIORS = ("collision-avoidance", "goal-seek", "runaway")

__all__ = ["CONTROLLERS", "LEVELS", "REGISTRY", "Task", "get_task", "register_task", "task_names"]


class TaskError(FuzzyevoError):
    """An unknown task, a task registered twice, or a bad task definition."""


@dataclass(frozen=True)
class Task:
    """What an agent must do.

    name: the registry key (and the seed of its standard environments).
    controllers: which of :data:`CONTROLLERS` it offers.
    obstacles, hazards: whether its worlds have them.
    hierarchy: for composite (and monolithic) controllers, a shipped hierarchy's name
        or a hierarchy file; its primitives are the task's.
    evolves: for a primitive task, the shipped primitive (or a definition) it evolves.
    generator: the registered environment generator of its standard environments
        (``standard``; see :mod:`fuzzyevo.world.generators`).
    fitness: the Table 2 terms that apply (documentation: the world computes them).
    """

    name: str
    controllers: tuple[str, ...]
    obstacles: bool
    hazards: bool
    hierarchy: str | None = None
    evolves: str | Primitive | None = None
    description: str = ""
    generator: str = "standard"
    fitness: tuple[str, ...] = ("distance", "collision", "goal")
    #: Generator settings of the task's worlds, over the world's (e.g. the primitive
    #: tasks start every agent heading at the goal, so their obstacles or hazards,
    #: placed along the start-goal segment, lie ahead of it).
    generator_settings: tuple[tuple[str, float], ...] = ()
    #: Fitness weights of the task, over the world's (Table 2's terms; e.g. the runaway
    #: task scores only the hazards' push). Applied wherever the task's controllers run.
    fitness_settings: tuple[tuple[str, float], ...] = ()
    #: The team size of its worlds by default: 1, a single-agent task; 2 or more, a
    #: multi-agent task (docs/multi-agent/model.md), whose world parameter ``agents``
    #: may be any team size from 2 (``--agents K``).
    agents: int = 1

    def scored(self, params: WorldParams) -> WorldParams:
        """The world as the task scores it."""
        if not self.fitness_settings:
            return params
        return replace(params, **dict(self.fitness_settings))  # type: ignore[arg-type]

    def __post_init__(self) -> None:
        for controller in self.controllers:
            if controller not in CONTROLLERS:
                raise TaskError(
                    f"task {self.name}: unknown controller {controller!r}"
                    f"{did_you_mean(str(controller), CONTROLLERS)} "
                    f"(controllers: {', '.join(CONTROLLERS)})"
                )
        composite = any(c not in PRIMITIVE_CONTROLLERS for c in self.controllers)
        if composite and self.hierarchy is None:
            raise TaskError(f"task {self.name}: its controllers need a hierarchy")
        if any(c in PRIMITIVE_CONTROLLERS for c in self.controllers) and self.evolves is None:
            raise TaskError(f"task {self.name}: a primitive controller needs evolves = PRIMITIVE")

    @property
    def multi_agent(self) -> bool:
        return self.agents > 1

    def team_world(self, params: WorldParams, agents: object = None) -> WorldParams:
        """``params`` with the task's team size: ``agents`` if given (2 to 16, a
        multi-agent task only), else the world's, else a multi-agent task's default
        where ``params`` leaves it at 1; refused (:class:`TeamError`) if the sizes
        cannot go together."""
        if agents is not None:
            if not self.multi_agent:
                raise TeamError(f"the {self.name} task is a single-agent task")
            try:  # a whole number, numpy's too; not True, 2.5 or "4"
                k = None if isinstance(agents, bool) else operator.index(agents)  # type: ignore[arg-type]
            except TypeError:
                k = None
            if k is None or not 2 <= k <= MAX_AGENTS:
                raise TeamError(
                    f"the {self.name} task is multi-agent: 2 to {MAX_AGENTS} agents, not {agents!r}"
                )
            params = replace(params, agents=k)
        if not self.multi_agent:
            if params.agents != 1:
                raise TaskError(
                    f"the {self.name} task is a single-agent task: agents must be 1, "
                    f"not {params.agents}"
                )
            return params
        if params.agents == 1:
            return replace(params, agents=self.agents)
        return params

    def default_hierarchy(self) -> Hierarchy:
        if self.hierarchy is None:
            raise TaskError(f"task {self.name} has no hierarchy (its controllers: primitive)")
        return resolve_hierarchy(self.hierarchy)

    def evolved_primitive(self) -> Primitive:
        if self.evolves is None:
            raise TaskError(f"task {self.name} evolves no primitive")
        if isinstance(self.evolves, Primitive):
            return self.evolves
        return shipped_primitive(self.evolves)

    @property
    def primitives(self) -> tuple[str, ...]:
        """The names of the task's primitives (its hierarchy's leaves, or the evolved one)."""
        if self.hierarchy is not None:
            return tuple(p.name for p in self.default_hierarchy().primitives())
        return (self.evolved_primitive().name,)

    @property
    def has_hierarchy(self) -> bool:
        return self.hierarchy is not None


# ------------------------------------------------------------------ the registry

SHIPPED_ENTRY = "fuzzyevo.behaviors.shipped_tasks:tasks"


def _checked(name: str, task: object) -> Task:
    if not isinstance(task, Task):
        raise TaskError(f"{task!r} is not a fuzzyevo Task")
    return task


def _provided(entry: str, provider: object) -> Iterable[tuple[str, Task]]:
    """An entry point of ``fuzzyevo.tasks`` is a callable that returns its tasks."""
    if not callable(provider):
        raise TaskError(f"entry point {entry} (fuzzyevo.tasks) is not callable: {provider!r}")
    return [(getattr(task, "name", repr(task)), task) for task in provider()]


#: Every task by name: the shipped ones and the entry points of ``fuzzyevo.tasks``
#: (read on the first lookup), then those given to :func:`register_task`. Tests
#: register one for a block with ``REGISTRY.temporarily(name, task)``.
REGISTRY: Registry[Task] = Registry(
    "task",
    "fuzzyevo.tasks",
    check=_checked,
    provider=_provided,
    shipped=(SHIPPED_ENTRY,),
    error=TaskError,
)


def register_task(task: Task, origin: str = "register_task") -> Task:
    """Add a task; a name registered twice is an error."""
    return REGISTRY.register(_checked("", task).name, task, origin)


def task_names() -> tuple[str, ...]:
    return REGISTRY.names()


def get_task(name: str) -> Task:
    return REGISTRY.get(name)


def check_dims(dims: int) -> int:
    if dims not in (2, 3):
        raise FuzzyevoError(f"dims must be 2 or 3, not {dims}")
    return dims


# ------------------------------------------------------------------ variables


def _variables(names: tuple[str, ...] | list[str]) -> tuple[Variable, ...]:
    return variables(tuple(names))


def schema(dims: int) -> Schema:
    """The joint schema of single-ruleset controllers: the sensed features as inputs;
    motor commands, the paper's priorities and DOAs as outputs."""
    outputs = (*motors(dims), *PRIORITIES, *(f"{b}-doa" for b in PAPER_BEHAVIORS))
    return Schema(_variables(features(dims)), _variables(outputs))


def primitive_state(behavior: str, dims: int) -> tuple[str, ...]:
    """The unabstracted state of a shipped primitive."""
    return shipped_primitive(behavior).state(check_dims(dims))


def _hierarchy(task: Task, hierarchy: Hierarchy | None) -> Hierarchy:
    return hierarchy if hierarchy is not None else task.default_hierarchy()


def controller_variables(
    task: Task, dims: int, controller: str, hierarchy: Hierarchy | None = None
) -> tuple[tuple[Variable, ...], tuple[Variable, ...]]:
    """(inputs, outputs) of the ruleset that a controller evolves (``hierarchy``: the
    run's, if not the task's)."""
    check_dims(dims)
    if controller not in task.controllers:
        raise TaskError(
            f"task {task.name} has no controller {controller!r}"
            f"{did_you_mean(controller, task.controllers)} (it has: {', '.join(task.controllers)})"
        )
    if controller in PRIMITIVE_CONTROLLERS:
        primitive = task.evolved_primitive()
        outputs = list(motors(dims))
        if controller == "primitive-priority":
            if primitive.priority is None:
                raise TaskError(f"primitive {primitive.name} has no priority to evolve")
            outputs.append(primitive.priority)
        return _variables(primitive.state(dims)), _variables(outputs)
    tree = _hierarchy(task, hierarchy)
    if controller == "monolithic":
        return _variables(tree.monolithic_state(dims)), _variables(motors(dims))
    evolved = tree.evolved()
    if evolved is None:
        raise TaskError(f"{tree.source}: every composite has rules: nothing to evolve")
    return tree.composite_variables(evolved.name, dims, controller)


def composite_inputs(task: Task, dims: int, hierarchy: Hierarchy | None = None) -> tuple:
    """Every input any composite level of the task may read."""
    tree = _hierarchy(task, hierarchy)
    evolved = tree.evolved() or tree.root
    return tree.any_level_inputs(evolved.name, dims)


def primitive_ruleset(behavior: str, dims: int) -> Ruleset:
    """A shipped hand-designed primitive (motor commands and its priority)."""
    return shipped_primitive(behavior).ruleset(check_dims(dims))


def motor_part(behavior: str, dims: int) -> Ruleset:
    return shipped_primitive(behavior).motor_part(check_dims(dims))


def priority_part(behavior: str, dims: int) -> Ruleset:
    return shipped_primitive(behavior).priority_part(check_dims(dims))


def example_composite(task: Task, dims: int, hierarchy: Hierarchy | None = None) -> Ruleset:
    """The hierarchy's example composite (its evolved node's ``example`` file)."""
    tree = _hierarchy(task, hierarchy)
    node = tree.evolved()
    text = dict(node.example).get(dims) if node is not None else None
    if node is None or text is None:
        raise TaskError(f"{tree.source}: no {dims}D example composite (give --rules)")
    return _example(tree, node.name, dims, text)


@functools.cache
def _example(tree: Hierarchy, name: str, dims: int, text: str) -> Ruleset:
    inputs, outputs = tree.composite_variables(name, dims, "full")
    source = f"examples/{tree.name}-{dims}d.rules"
    return parse_ruleset(text, source, inputs=inputs, outputs=outputs)


def task_environments(
    task: Task,
    dims: int,
    params: WorldParams | None = None,
    environments: EnvironmentSet | None = None,
) -> list[Environment]:
    """The task's 40 standard environments (those of its registered generator, if not
    ``standard``), or ``environments`` (a set from a file or a generator, checked to
    fit the task: :mod:`fuzzyevo.world.environment_files`)."""
    params = params or WorldParams()
    if environments is None and task.generator != "standard":
        environments = generate_environments(task.generator, task, dims, params)
    if environments is not None:
        check_fits(environments, task, check_dims(dims), params)
        return environments.environments()
    return standard_environments(
        task.name, check_dims(dims), task_world(task, params), task.hazards
    )
