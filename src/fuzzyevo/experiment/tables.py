"""An experiment file's tables checked: unknown keys (with the nearest name, in the
table or in a subtable a key may have been meant for), numbers, lists of names and
seeds, and the ``[ge]`` and ``[world]`` tables made parameters. Every error names the
file and the key (:class:`~fuzzyevo.errors.ExperimentError`)."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from fuzzyevo.errors import ExperimentError, FuzzyevoError
from fuzzyevo.experiment.parameters import GEParams
from fuzzyevo.registry import did_you_mean, nearest_name
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.presets import PresetError, world_preset

#: Generations per work item unless the file's ``[ge] generations_per_task`` says.
DEFAULT_GENERATIONS_PER_ITEM = 5
#: The file's key for it (a ``[ge]`` key since before it left the GE parameters).
GENERATIONS_PER_ITEM_KEY = "generations_per_task"


#: The keys of the tables an experiment file and its blocks have, by table.
_TABLE_KEYS = {
    "ge": (*(f.name for f in fields(GEParams)), GENERATIONS_PER_ITEM_KEY),
    "world": (*(f.name for f in fields(WorldParams)), "preset"),
}


def table_error(source: str, where: str, message: str) -> ExperimentError:
    return ExperimentError(f"{source}: {where}: {message}")


def check_keys(
    source: str, where: str, table: dict, allowed: set[str], tables: tuple[str, ...] = ()
) -> None:
    """Every key of ``table`` is in ``allowed``. ``tables``: its subtables ("ge",
    "world"), whose keys a user may have put a level too high (``population = 50``
    before any table), named for an unknown key near one of theirs."""
    for key in table:
        if key not in allowed:
            near = did_you_mean(key, allowed)
            found = None if near else nearest_name(key, (k for t in tables for k in _TABLE_KEYS[t]))
            if found is not None:
                name = next(t for t in tables if found in _TABLE_KEYS[t])  # no key is in two
                near = f" (did you mean {found!r} in [{'block.' * (where != 'top level')}{name}]?)"
            raise table_error(
                source, where, f"unknown key {key!r}{near} (allowed: {', '.join(sorted(allowed))})"
            )


def parameters(
    source: str, where: str, table: Any, cls: type, base: Any, also: frozenset[str] = frozenset()
) -> Any:
    """``cls`` from ``base`` with the fields of ``table`` (``also``: other keys the
    table may have had, named in the error for an unknown key)."""
    if not isinstance(table, dict):
        raise table_error(source, where, "must be a table")
    allowed = {f.name for f in fields(cls)}
    check_keys(source, where, table, allowed | also)
    for key, value in table.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise table_error(source, f"{where}.{key}", f"must be a number, not {value!r}")
    try:
        return cls(**{**base.as_dict(), **table})
    except FuzzyevoError as error:
        raise table_error(source, where, str(error)) from None


def execution_table(source: str, table: Any) -> tuple[Any, int]:
    """The top-level ``[ge]`` table without the grid's generations per item, and that
    number (an execution setting: no GE parameter, no part of a run's key)."""
    if not isinstance(table, dict) or GENERATIONS_PER_ITEM_KEY not in table:
        return table, DEFAULT_GENERATIONS_PER_ITEM
    rest = {k: v for k, v in table.items() if k != GENERATIONS_PER_ITEM_KEY}
    value = table[GENERATIONS_PER_ITEM_KEY]
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise table_error(
            source, f"ge.{GENERATIONS_PER_ITEM_KEY}", f"must be a whole number >= 1, not {value!r}"
        )
    return rest, value


def world_table(source: str, where: str, table: Any, base: WorldParams) -> WorldParams:
    """A ``[world]`` table: ``preset = NAME`` (else ``base``), then single fields."""
    if isinstance(table, dict) and "preset" in table:
        table = dict(table)
        try:
            base = world_preset(table.pop("preset"))
        except PresetError as error:  # the message --world-preset's would be
            raise table_error(source, f"{where}.preset", str(error)) from None
    return parameters(source, where, table, WorldParams, base, frozenset({"preset"}))


def string_list(source: str, where: str, value: Any, choices: tuple | None = None) -> list:
    if isinstance(value, str | int) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list) or not value:
        raise table_error(source, where, "must be a non-empty list")
    for item in value:
        if choices is not None and item not in choices:
            near = did_you_mean(item, map(str, choices)) if isinstance(item, str) else ""
            raise table_error(
                source,
                where,
                f"unknown value {item!r}{near} (choose from {', '.join(map(str, choices))})",
            )
    return value


def seed_list(source: str, where: str, value: Any) -> list[int]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise table_error(source, where, f"must be at least 1, not {value}")
        return list(range(value))
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)
    ):
        if len(set(value)) != len(value):
            raise table_error(source, where, "lists a seed twice")
        return value
    raise table_error(source, where, "must be a count (e.g. 30) or a list of whole numbers >= 0")
