"""The paper's tasks, their variables, and the state each controller sees.

* ``ca-gs``: COLLISIONAVOIDANCE + GOALSEEK, obstacles, no hazards.
* ``ca-gs-ra``: adds RUNAWAY and hazards.
* ``goalseek``: the GOALSEEK primitive evolved alone (the paper's Figure 7), in
  environments without obstacles or hazards.

Controllers: ``monolithic`` (one ruleset over the joint state, giving motor
commands), the composite levels ``full``, ``large``, ``medium``, ``small`` (a
ruleset giving each primitive's DOA, over an abstraction of the state; paper,
section 6), and ``primitive`` (the goalseek task's ruleset).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from importlib import resources

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.catalog import catalog
from fuzzyevo.fuzzy.compiled import Schema
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Rule, Ruleset
from fuzzyevo.fuzzy.variables import Variable
from fuzzyevo.world.environment_files import EnvironmentSet, check_fits
from fuzzyevo.world.environments import Environment
from fuzzyevo.world.features import PRIORITIES, features, motors
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.standard import standard_environments

LEVELS = ("full", "large", "medium", "small")
CONTROLLERS = ("monolithic", *LEVELS, "primitive")
BEHAVIOR_PREFIX = {"collision-avoidance": "collision", "goal-seek": "goal", "runaway": "runaway"}


@dataclass(frozen=True)
class Task:
    name: str
    primitives: tuple[str, ...]
    obstacles: bool
    hazards: bool
    controllers: tuple[str, ...]


TASKS = {
    "ca-gs": Task(
        "ca-gs", ("collision-avoidance", "goal-seek"), True, False, ("monolithic", *LEVELS)
    ),
    "ca-gs-ra": Task(
        "ca-gs-ra",
        ("collision-avoidance", "goal-seek", "runaway"),
        True,
        True,
        ("monolithic", *LEVELS),
    ),
    "goalseek": Task("goalseek", ("goal-seek",), False, False, ("primitive",)),
}


def get_task(name: str) -> Task:
    try:
        return TASKS[name]
    except KeyError:
        raise FuzzyevoError(f"unknown task {name!r} (tasks: {', '.join(TASKS)})") from None


def check_dims(dims: int) -> int:
    if dims not in (2, 3):
        raise FuzzyevoError(f"dims must be 2 or 3, not {dims}")
    return dims


def _variables(names: tuple[str, ...] | list[str]) -> tuple[Variable, ...]:
    table = catalog()
    return tuple(table[n] for n in names)


def schema(dims: int) -> Schema:
    """The joint schema of every ruleset in a task: the simulator's features as inputs;
    motor commands, priorities and DOAs as outputs."""
    outputs = (*motors(dims), *PRIORITIES, *(f"{b}-doa" for b in BEHAVIOR_PREFIX))
    return Schema(_variables(features(dims)), _variables(outputs))


def primitive_state(behavior: str, dims: int) -> tuple[str, ...]:
    """The unabstracted state of one primitive task."""
    prefix = BEHAVIOR_PREFIX[behavior]
    directions = (f"{prefix}-dir",) if dims == 2 else (f"{prefix}-dir-theta", f"{prefix}-dir-phi")
    other = {
        "collision-avoidance": "time-till-collision",
        "goal-seek": "goal-arrival-time",
        "runaway": "runaway-strength",
    }[behavior]
    return (*directions, other)


def abstracted_state(behavior: str, dims: int, level: str) -> tuple[str, ...]:
    """A primitive's state as a composite at ``level`` sees it (paper, section 6)."""
    prefix = BEHAVIOR_PREFIX[behavior]
    if level == "full":
        return primitive_state(behavior, dims)
    if level == "small":
        return (f"{behavior}-priority",)
    other = primitive_state(behavior, dims)[-1]
    if dims == 2:  # Medium is Large in 2D
        return (f"{prefix}-dir-abs", other)
    if level == "large":
        return (f"{prefix}-dir-theta-abs", f"{prefix}-dir-phi-abs", other)
    if level == "medium":
        return (f"{prefix}-dir-max-abs", other)
    raise FuzzyevoError(f"unknown abstraction level {level!r}")


def controller_variables(
    task: Task, dims: int, controller: str
) -> tuple[tuple[Variable, ...], tuple[Variable, ...]]:
    """(inputs, outputs) of the ruleset that a controller evolves."""
    check_dims(dims)
    if controller not in task.controllers:
        raise FuzzyevoError(
            f"task {task.name} has no controller {controller!r} "
            f"(it has: {', '.join(task.controllers)})"
        )
    if controller in ("monolithic", "primitive"):
        names = [n for b in task.primitives for n in primitive_state(b, dims)]
        return _variables(names), _variables(motors(dims))
    names = [n for b in task.primitives for n in abstracted_state(b, dims, controller)]
    return _variables(names), _variables([f"{b}-doa" for b in task.primitives])


def composite_inputs(task: Task, dims: int) -> tuple[Variable, ...]:
    """Every input any composite level of the task may read."""
    names: dict[str, None] = {}
    for level in LEVELS:
        for b in task.primitives:
            names.update(dict.fromkeys(abstracted_state(b, dims, level)))
    return _variables(list(names))


def _data(*parts: str) -> str:
    return resources.files("fuzzyevo.behaviors").joinpath("data", *parts).read_text("utf-8")


@functools.cache
def primitive_ruleset(behavior: str, dims: int) -> Ruleset:
    """The shipped hand-designed primitive (motor commands and its priority)."""
    check_dims(dims)
    inputs = _variables(primitive_state(behavior, dims))
    outputs = _variables([*motors(dims), f"{behavior}-priority"])
    name = f"{behavior}-{dims}d.rules"
    return parse_ruleset(
        _data("primitives", name), f"primitives/{name}", inputs=inputs, outputs=outputs
    )


@functools.cache
def motor_part(behavior: str, dims: int) -> Ruleset:
    """The primitive without what only sets its priority: each rule keeps its motor
    consequents, and rules left with none go. When no composite reads priorities this
    is all a hierarchy needs, and it gives the same motor sums to the last bit (the
    same rules add the same terms to each motor output, in the same order)."""
    whole = primitive_ruleset(behavior, dims)
    names = set(motors(dims))
    rules = []
    for rule in whole.rules:
        kept = tuple(c for c in rule.consequents if c.variable in names)
        if kept:
            rules.append(Rule(rule.antecedent, kept))
    return Ruleset(whole.inputs, whole.outputs, tuple(rules), whole.implication)


@functools.cache
def priority_part(behavior: str, dims: int) -> Ruleset:
    """The primitive's rules that set its dynamic priority, with only that consequent:
    what a Small composite needs before it runs. With :func:`motor_part` it gives the
    primitive's priority and motor sums to the last bit."""
    whole = primitive_ruleset(behavior, dims)
    name = f"{behavior}-priority"
    rules = []
    for rule in whole.rules:
        kept = tuple(c for c in rule.consequents if c.variable == name)
        if kept:
            rules.append(Rule(rule.antecedent, kept))
    return Ruleset(whole.inputs, whole.outputs, tuple(rules), whole.implication)


def example_composite(task: Task, dims: int) -> Ruleset:
    """The shipped hand-written composite ruleset (Full state) of a task."""
    inputs, outputs = controller_variables(task, dims, "full")
    name = f"{task.name}-{dims}d.rules"
    return parse_ruleset(
        _data("examples", name), f"examples/{name}", inputs=inputs, outputs=outputs
    )


def task_environments(
    task: Task,
    dims: int,
    params: WorldParams | None = None,
    environments: EnvironmentSet | None = None,
) -> list[Environment]:
    """The task's 40 standard environments, or ``environments`` (a set from a file or
    a generator, checked to fit the task: :mod:`fuzzyevo.world.environment_files`)."""
    params = params or WorldParams()
    if environments is not None:
        check_fits(environments, task, check_dims(dims), params)
        return environments.environments()
    if not task.obstacles:
        params = replace(params, obstacles_min=0, obstacles_max=0)
    return standard_environments(task.name, check_dims(dims), params, task.hazards)
