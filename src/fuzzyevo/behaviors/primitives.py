"""Primitive behaviors as data: a ruleset file per dimension, the state it reads, the
commands and the dynamic priority it gives.

A primitive definition is a small TOML file (the shipped ones are in
``behaviors/data/primitives/``)::

    name = "collision-avoidance"
    description = "turn away from the obstacle ahead; slow down the sooner the collision"
    rules = "collision-avoidance-{dims}d.rules"   # relative to this file; {dims} is 2 or 3
    priority = "collision-avoidance-priority"      # optional: the priority its rules may set
    [reads]                                        # its state (the Full abstraction), per dims
    2 = ["collision-dir", "time-till-collision"]
    3 = ["collision-dir-theta", "collision-dir-phi", "time-till-collision"]

Its ruleset's outputs are the motor commands of the dimension and, if it has one, its
priority; its inputs are exactly what it reads. The same fields may be written inline
in a hierarchy file's node (:mod:`fuzzyevo.behaviors.tree`), and a primitive evolved by
a run (its Best-of-Run ruleset) is one too (:func:`evolved_primitive`).
"""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from fuzzyevo.behaviors.variables import variables
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Rule, Ruleset
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.features import motors

DIMS = (2, 3)


class DefinitionError(FuzzyevoError):
    """A malformed primitive or hierarchy definition (the message names file and key)."""


@dataclass(frozen=True)
class Primitive:
    """A primitive behavior. ``rules`` and ``reads`` are per dimension, as (dims, value)
    pairs, so the definition is hashable and can travel inside a run's spec."""

    name: str
    rules: tuple[tuple[int, str], ...]  # (dims, ruleset text)
    reads: tuple[tuple[int, tuple[str, ...]], ...]  # (dims, feature names)
    priority: str | None
    source: str = "<primitive>"
    description: str = ""
    files: tuple[tuple[int, str], ...] = ()  # (dims, rule file), for messages

    def file(self, dims: int) -> str:
        return dict(self.files).get(dims, self.source)

    def dims(self) -> tuple[int, ...]:
        return tuple(d for d, _ in self.rules)

    def state(self, dims: int) -> tuple[str, ...]:
        """What it reads (its Full state) in ``dims`` dimensions."""
        for d, names in self.reads:
            if d == dims:
                return names
        raise DefinitionError(f"{self.source}: primitive {self.name} has no {dims}D state")

    def text(self, dims: int) -> str:
        for d, text in self.rules:
            if d == dims:
                return text
        raise DefinitionError(f"{self.source}: primitive {self.name} has no {dims}D rules")

    def outputs(self, dims: int) -> tuple[str, ...]:
        return (*motors(dims), *((self.priority,) if self.priority else ()))

    def ruleset(self, dims: int) -> Ruleset:
        """Its whole ruleset (motor commands and priority)."""
        return _ruleset(self, dims)

    def motor_part(self, dims: int) -> Ruleset:
        """The rules without what only sets the priority: each rule keeps its motor
        consequents, and rules left with none go. When no composite reads priorities
        this is all a hierarchy needs, and it gives the same motor sums to the last
        bit (the same rules add the same terms to each motor output, in order)."""
        return _part(self, dims, frozenset(motors(dims)))

    def priority_part(self, dims: int) -> Ruleset:
        """The rules that set the dynamic priority, with only that consequent: what a
        Small composite needs before it runs."""
        return _part(self, dims, frozenset((self.priority,) if self.priority else ()))

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "rules": {str(d): t for d, t in self.rules},
            "reads": {str(d): list(r) for d, r in self.reads},
            "priority": self.priority,
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Primitive:
        return cls(
            data["name"],
            tuple((int(d), t) for d, t in data["rules"].items()),
            tuple((int(d), tuple(r)) for d, r in data["reads"].items()),
            data["priority"],
            data.get("source", "<primitive>"),
        )


@functools.cache
def _ruleset(primitive: Primitive, dims: int) -> Ruleset:
    inputs = variables(primitive.state(dims), f"{primitive.source}: reads")
    outputs = variables(primitive.outputs(dims), primitive.source)
    return parse_ruleset(primitive.text(dims), primitive.file(dims), inputs=inputs, outputs=outputs)


@functools.cache
def _part(primitive: Primitive, dims: int, names: frozenset[str]) -> Ruleset:
    whole = _ruleset(primitive, dims)
    rules = []
    for rule in whole.rules:
        kept = tuple(c for c in rule.consequents if c.variable in names)
        if kept:
            rules.append(Rule(rule.antecedent, kept))
    return Ruleset(whole.inputs, whole.outputs, tuple(rules), whole.implication)


# ------------------------------------------------------------------ reading definitions


def _fail(source: str, key: str, message: str) -> DefinitionError:
    return DefinitionError(f"{source}: {key}: {message}")


def _read(path: Path, source: str, key: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise _fail(source, key, f"no such file {str(path)!r}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise _fail(source, key, f"cannot read {str(path)!r} ({error})") from None


def primitive_from_table(
    table: dict[str, Any],
    name: str,
    source: str,
    where: str,
    directory: Path | None,
    instead: tuple[str, ...] = (),
) -> Primitive:
    """A primitive from its TOML fields (a definition file, or a hierarchy node's
    inline fields under ``where``); rule file names are relative to ``directory``
    (``None``: the shipped primitives' directory). ``instead``: the keys a table in
    its place could have had instead (a node's ``children``, ``primitive``), suggested
    for an unknown key as well."""
    allowed = sorted({"name", "description", "rules", "reads", "priority"})
    for key in table:
        if key not in allowed:
            others = f"; or {', '.join(instead)}" if instead else ""
            raise _fail(
                source,
                f"{where}{key}",
                f"unknown key{did_you_mean(key, (*allowed, *instead))} "
                f"(allowed: {', '.join(allowed)}{others})",
            )
    for key in ("rules", "reads"):
        if key not in table:
            raise _fail(source, f"{where}{key}", "missing")
    pattern = table["rules"]
    if not isinstance(pattern, str) or not pattern:
        raise _fail(source, f"{where}rules", "must be a file name (with {dims} for 2 or 3)")
    reads = table["reads"]
    if isinstance(reads, list):  # the same state for each dims that has a rule file
        reads = {
            str(d): reads
            for d in DIMS
            if directory is None or (directory / pattern.replace("{dims}", str(d))).is_file()
        } or {"2": reads}
    if not isinstance(reads, dict) or not reads:
        raise _fail(source, f"{where}reads", "must be a list or a table of lists by dims (2, 3)")
    priority = table.get("priority")
    if priority is not None and (
        not isinstance(priority, str) or not priority.endswith("-priority")
    ):
        raise _fail(source, f"{where}priority", "must be a name ending in -priority")
    texts: list[tuple[int, str]] = []
    files: list[tuple[int, str]] = []
    states: list[tuple[int, tuple[str, ...]]] = []
    for key, names in reads.items():
        if key not in ("2", "3"):
            raise _fail(source, f"{where}reads.{key}", "dims must be 2 or 3")
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise _fail(source, f"{where}reads.{key}", "must be a non-empty list of names")
        dims = int(key)
        try:  # every name is sensed
            variables(tuple(names), f"{source}: {where}reads.{key}")
        except FuzzyevoError as error:
            raise DefinitionError(str(error)) from None
        file_name = pattern.replace("{dims}", str(dims))
        if directory is None:
            text = _shipped_text(file_name, source, f"{where}rules")
        else:
            text = _read(directory / file_name, source, f"{where}rules")
        texts.append((dims, text))
        files.append(
            (dims, f"primitives/{file_name}" if directory is None else str(directory / file_name))
        )
        states.append((dims, tuple(names)))
    description = table.get("description", "")
    primitive = Primitive(
        name, tuple(texts), tuple(states), priority, source, str(description), tuple(files)
    )
    for dims in primitive.dims():
        try:
            primitive.ruleset(dims)  # a bad rule file fails here, naming it
        except DefinitionError:
            raise
        except FuzzyevoError as error:
            raise DefinitionError(str(error)) from None
    return primitive


def _shipped_text(file_name: str, source: str, key: str) -> str:
    resource = resources.files("fuzzyevo.behaviors").joinpath("data", "primitives", file_name)
    try:
        return resource.read_text("utf-8")
    except FileNotFoundError:
        raise _fail(source, key, f"no shipped rule file {file_name!r}") from None


def _load_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise DefinitionError(f"{source}: {error}") from None


#: The primitives shipped with the package, by name.
SHIPPED = ("collision-avoidance", "goal-seek", "runaway", "agent-avoidance")


@functools.cache
def shipped_primitive(name: str) -> Primitive:
    """A shipped primitive definition (``behaviors/data/primitives/NAME.toml``)."""
    if name not in SHIPPED:
        raise DefinitionError(
            f"no shipped primitive {name!r}{did_you_mean(name, SHIPPED)} "
            f"(there are: {', '.join(SHIPPED)}; "
            "or give a definition file, NAME.toml)"
        )
    source = f"primitives/{name}.toml"
    text = (
        resources.files("fuzzyevo.behaviors")
        .joinpath("data", "primitives", f"{name}.toml")
        .read_text("utf-8")
    )
    table = _load_toml(text, source)
    return primitive_from_table(table, table.get("name", name), source, "", None)


def load_primitive(reference: str, base: Path | None = None, source: str = "") -> Primitive:
    """A primitive by shipped name, or from a definition file (``.toml``, relative to
    ``base``), or a bare ruleset file (``.rules``/``.json``: then the name, state and
    priority are those of the shipped primitive it replaces, see :func:`replaced`)."""
    if reference in SHIPPED:
        return shipped_primitive(reference)
    path = Path(reference)
    if base is not None and not path.is_absolute():
        path = base / path
    where = source or str(path)
    if path.suffix != ".toml":
        raise DefinitionError(
            f"{where}: {reference!r} is neither a shipped primitive"
            f"{did_you_mean(reference, SHIPPED)} ({', '.join(SHIPPED)}) "
            "nor a definition file (.toml)"
        )
    text = _read(path, where, "file")
    table = _load_toml(text, str(path))
    name = table.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise _fail(str(path), "name", "must be a non-empty string")
    return primitive_from_table(table, name, str(path), "", path.parent)


def replaced(original: Primitive, text: str, dims: int, source: str) -> Primitive:
    """``original`` with its ``dims``-dimensional rules replaced by ``text`` (same name,
    state and priority): swapping one primitive's rules, as ``--primitive`` does, or
    putting an evolved Best-of-Run in its place."""
    rules = tuple((d, text if d == dims else t) for d, t in original.rules)
    if dims not in original.dims():
        raise DefinitionError(f"{source}: primitive {original.name} has no {dims}D state")
    primitive = Primitive(
        original.name,
        tuple((d, t) for d, t in rules if d == dims),
        tuple((d, r) for d, r in original.reads if d == dims),
        original.priority,
        source,
        original.description,
        ((dims, source),),
    )
    primitive.ruleset(dims)
    return primitive
