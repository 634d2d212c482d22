"""A controller's ruleset read from a file (``simulate --rules``, ``--primitive
NODE=FILE``), and, for a variable the controller does not have, the likely cause when
the context tells it.

Two mistakes are common enough to name: a ruleset of another controller (a monolithic
one, whose outputs are the motor commands, under the default ``--controller
hierarchy``, whose outputs are DOAs) and a ruleset of the other dimension (a 2D one,
reading ``goal-dir``, under ``--dims 3``, where the goal's direction is
``goal-dir-theta`` and ``goal-dir-phi``). The parser alone cannot tell them from a
typo: it knows the names allowed, not which controller or dims they came from.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.primitives import Primitive
from fuzzyevo.behaviors.tasks import example_composite
from fuzzyevo.behaviors.variables import variables
from fuzzyevo.errors import FuzzyevoError, UnknownVariableError
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.fuzzy.serialization import read_text, ruleset_from_json
from fuzzyevo.fuzzy.variables import Variable
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.features import PRIORITIES

__all__ = [
    "load_controller_ruleset",
    "primitive_cause",
    "ruleset_variables",
    "unknown_variable_cause",
]

#: How each kind of ``--controller`` reads in a cause ("a monolithic ruleset?").
_WHAT = {
    "hierarchy": "composite of the hierarchy",
    "monolithic": "monolithic ruleset",
    "primitive": "primitive ruleset",
}


def ruleset_variables(controller: Controller) -> tuple[tuple[Variable, ...], ...]:
    """(inputs, outputs) a ruleset file of ``controller`` may name."""
    inputs, outputs = controller.allowed_variables()
    if controller.kind == "single":  # a primitive's file may also set its priority
        names = dict.fromkeys(PRIORITIES)
        if not controller.task.has_hierarchy and controller.task.evolved_primitive().priority:
            names[str(controller.task.evolved_primitive().priority)] = None
        known = {v.name for v in outputs}
        outputs = (*outputs, *variables(tuple(n for n in names if n not in known)))
    return inputs, outputs


def load_controller_ruleset(path: str | None, controller: Controller, kind: str) -> Ruleset:
    """The ruleset to run: a file (text or .json) restricted to the controller's
    variables, or the shipped one when ``path`` is None. ``kind`` is simulate's
    ``--controller`` (named in the cause of an unknown variable)."""
    if path is None:
        if kind == "hierarchy":
            return example_composite(controller.task, controller.dims, controller.hierarchy)
        if kind == "primitive":
            return controller.task.evolved_primitive().ruleset(controller.dims)
        raise FuzzyevoError("--rules is required for the monolithic controller")
    inputs, outputs = ruleset_variables(controller)
    text = read_text(path)
    if str(path).endswith(".json"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise FuzzyevoError(f"{path}:{error.lineno}:{error.colno}: {error.msg}") from None
        ruleset = ruleset_from_json(data, str(path))
        allowed = [v.name for v in (*inputs, *outputs)]
        for variable in (*ruleset.inputs, *ruleset.outputs):
            if variable.name not in allowed:
                cause = unknown_variable_cause(variable.name, controller, kind)
                raise FuzzyevoError(
                    f"{path}: the {controller.task.name} task has no variable "
                    f"{variable.name} for this controller"
                    + (f": {cause}" if cause else did_you_mean(variable.name, allowed))
                )
    else:
        try:
            ruleset = parse_ruleset(text, str(path), inputs=inputs, outputs=outputs)
        except UnknownVariableError as error:
            cause = unknown_variable_cause(error.name, controller, kind)
            raise (error.because(cause) if cause else error) from None
    if not ruleset.rules:
        raise FuzzyevoError(f"{path}: no rules (an empty controller would only hold its course)")
    return ruleset


def _planar(name: str) -> str:
    """The name with its 3D parts left out: ``goal-dir-theta`` -> ``goal-dir``,
    ``collision-dir-max-abs`` -> ``collision-dir-abs`` (how the sensor table names a
    direction's azimuth, elevation and their largest absolute value)."""
    return re.sub(r"-(?:theta|phi|max)(?=-|$)", "", name.lower())


def _dims_cause(name: str, dims: int, here: Iterable[str]) -> str:
    """A ruleset of the other dims, with ``name``'s counterparts among ``here`` (the
    names allowed in ``dims``), which say what to write instead."""
    other = 5 - dims
    counterparts = [n for n in here if _planar(n) == _planar(name) and n != name.lower()]
    cause = f"a {other}D ruleset under --dims {dims}? use --dims {other}"
    if counterparts:
        plural = "s" if len(counterparts) > 1 else ""
        cause += f", or the {dims}D variable{plural} {', '.join(counterparts)}"
    return cause


def _names(controller: Controller, dims: int, kind: str) -> tuple[str, ...]:
    """Every name a ruleset of ``kind`` ("hierarchy" or "single") of the controller's
    task may use in ``dims`` (none when the task has no such controller)."""
    try:
        other = Controller(controller.task, dims, kind, controller.hierarchy)
        inputs, outputs = ruleset_variables(other)
    except FuzzyevoError:  # no hierarchy, no composite that takes rules, no such dims
        return ()
    return tuple(v.name.lower() for v in (*inputs, *outputs))


def unknown_variable_cause(name: str, controller: Controller, kind: str) -> str | None:
    """Why a ruleset of ``controller`` (simulate's ``--controller kind``) names a
    variable it does not have, when another controller or the other dims has it:
    the cause and what to pass instead. None: not known (a typo, say)."""
    key, dims, other_dims = name.lower(), controller.dims, 5 - controller.dims
    if key in _names(controller, other_dims, controller.kind):
        return _dims_cause(name, dims, _names(controller, dims, controller.kind))
    if controller.kind == "hierarchy":
        other_kind = "single"
        other = "monolithic" if controller.task.has_hierarchy else "primitive"
    else:
        other_kind, other = "hierarchy", "hierarchy"
    if key in _names(controller, dims, other_kind):
        return f"a {_WHAT[other]}? use --controller {other}"
    if key in _names(controller, other_dims, other_kind):
        return f"a {other_dims}D {_WHAT[other]}? use --controller {other} --dims {other_dims}"
    return None


def primitive_cause(name: str, primitive: Primitive, dims: int) -> str | None:
    """Why rules swapped into ``primitive`` in ``dims`` name a variable it does not
    have there: a ruleset of its other dims (None: not known)."""
    try:
        there = {*primitive.state(5 - dims), *primitive.outputs(5 - dims)}
    except FuzzyevoError:  # it has no other dims
        return None
    if name.lower() not in {n.lower() for n in there}:
        return None
    here = (*primitive.state(dims), *primitive.outputs(dims))
    return _dims_cause(name, dims, [n.lower() for n in here])
