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
    [world]                            # optional: world parameters for every block
    preset = "paper"                   # a named world (world/presets.py); the default
    max_steps = 1500                   # single fields override the preset

    [[block]]                          # one or more
    tasks = ["ca-gs", "ca-gs-ra"]
    dims = [2, 3]
    controllers = ["monolithic", "full", "large", "medium", "small"]
    seeds = 30                         # 0 .. 29; or a list, e.g. [0, 5, 9]
    skip = [{ dims = 2, controller = "medium" }]   # optional: combinations left out
    generator = { name = "resampled", seed = 1 }   # optional: as at the top level
    [block.ge]                         # optional overrides for this block
    [block.world]                      # likewise (preset = "compact", fields)

Unknown keys and bad values are errors naming the file and the key.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from fuzzyevo.behaviors.tasks import TASKS, controller_variables, get_task
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.environment_choice import KEYS as CHOICE_KEYS
from fuzzyevo.experiment.environment_choice import EnvironmentResolver, parse_choice
from fuzzyevo.experiment.parameters import GEParams, RunSpec
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.presets import PRESETS as WORLD_PRESETS
from fuzzyevo.world.presets import world_preset


class ExperimentError(FuzzyevoError):
    """A malformed experiment file."""


@dataclass(frozen=True)
class Experiment:
    name: str
    description: str
    source: str
    config: dict
    specs: tuple[RunSpec, ...]
    skipped: tuple[str, ...]  # combinations left out, for the report


def _fail(source: str, where: str, message: str) -> ExperimentError:
    return ExperimentError(f"{source}: {where}: {message}")


def _check_keys(source: str, where: str, table: dict, allowed: set[str]) -> None:
    for key in table:
        if key not in allowed:
            raise _fail(
                source, where, f"unknown key {key!r} (allowed: {', '.join(sorted(allowed))})"
            )


def _params(
    source: str, where: str, table: Any, cls: type, base: Any, also: frozenset[str] = frozenset()
) -> Any:
    """``cls`` from ``base`` with the fields of ``table`` (``also``: other keys the
    table may have had, named in the error for an unknown key)."""
    if not isinstance(table, dict):
        raise _fail(source, where, "must be a table")
    allowed = {f.name for f in fields(cls)}
    _check_keys(source, where, table, allowed | also)
    for key, value in table.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _fail(source, f"{where}.{key}", f"must be a number, not {value!r}")
    try:
        return cls(**{**base.as_dict(), **table})
    except FuzzyevoError as error:
        raise _fail(source, where, str(error)) from None


def _world(source: str, where: str, table: Any, base: WorldParams) -> WorldParams:
    """A ``[world]`` table: ``preset = NAME`` (else ``base``), then single fields."""
    if isinstance(table, dict) and "preset" in table:
        table = dict(table)
        name = table.pop("preset")
        if name not in WORLD_PRESETS:
            raise _fail(
                source,
                f"{where}.preset",
                f"unknown world preset {name!r} (choose from {', '.join(WORLD_PRESETS)})",
            )
        base = world_preset(name)
    return _params(source, where, table, WorldParams, base, frozenset({"preset"}))


def _string_list(source: str, where: str, value: Any, choices: tuple | None = None) -> list:
    if isinstance(value, str | int) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list) or not value:
        raise _fail(source, where, "must be a non-empty list")
    for item in value:
        if choices is not None and item not in choices:
            raise _fail(
                source,
                where,
                f"unknown value {item!r} (choose from {', '.join(map(str, choices))})",
            )
    return value


def _seeds(source: str, where: str, value: Any) -> list[int]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise _fail(source, where, f"must be at least 1, not {value}")
        return list(range(value))
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)
    ):
        if len(set(value)) != len(value):
            raise _fail(source, where, "lists a seed twice")
        return value
    raise _fail(source, where, "must be a count (e.g. 30) or a list of whole numbers >= 0")


def parse_experiment(
    text: str,
    source: str = "<experiment>",
    world: WorldParams | None = None,
    directory: Path | None = None,
) -> Experiment:
    """The experiment in ``text``; ``world`` replaces the default world (the ``paper``
    preset) that the file's ``[world]`` tables start from; ``directory`` is where the
    file's relative environment paths start (default: the working directory)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ExperimentError(f"{source}: {error}") from None
    _check_keys(
        source, "top level", data, {"name", "description", "ge", "world", "block", *CHOICE_KEYS}
    )
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise _fail(source, "name", "a non-empty string is required")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise _fail(source, "description", "must be a string")
    ge = _params(source, "ge", data.get("ge", {}), GEParams, GEParams())
    world = _world(source, "world", data.get("world", {}), world or WorldParams())

    def fail(where: str, message: str) -> ExperimentError:
        return _fail(source, where, message)

    choice = parse_choice(data, "", directory, None, fail)
    resolver = EnvironmentResolver(fail)
    blocks = data.get("block")
    if not isinstance(blocks, list) or not blocks:
        raise _fail(source, "block", "at least one [[block]] is required")
    specs: list[RunSpec] = []
    skipped: list[str] = []
    seen: set[str] = set()
    for b, block in enumerate(blocks):
        where = f"block[{b}]"
        if not isinstance(block, dict):
            raise _fail(source, where, "must be a table")
        _check_keys(
            source,
            where,
            block,
            {"tasks", "dims", "controllers", "seeds", "skip", "ge", "world", *CHOICE_KEYS},
        )
        block_choice = parse_choice(block, where, directory, choice, fail)
        for key in ("tasks", "dims", "controllers", "seeds"):
            if key not in block:
                raise _fail(source, where, f"missing key {key!r}")
        tasks = _string_list(source, f"{where}.tasks", block["tasks"], tuple(TASKS))
        dims = _string_list(source, f"{where}.dims", block["dims"], (2, 3))
        controllers = _string_list(
            source,
            f"{where}.controllers",
            block["controllers"],
            ("monolithic", "full", "large", "medium", "small", "primitive"),
        )
        seeds = _seeds(source, f"{where}.seeds", block["seeds"])
        block_ge = _params(source, f"{where}.ge", block.get("ge", {}), GEParams, ge)
        block_world = _world(source, f"{where}.world", block.get("world", {}), world)
        skips = block.get("skip", [])
        if not isinstance(skips, list) or not all(isinstance(s, dict) for s in skips):
            raise _fail(source, f"{where}.skip", "must be a list of tables")
        for k, skip in enumerate(skips):
            _check_keys(source, f"{where}.skip[{k}]", skip, {"task", "dims", "controller"})
        for task in tasks:
            for d in dims:
                for controller in controllers:
                    combination = {"task": task, "dims": d, "controller": controller}
                    if any(all(combination[k] == v for k, v in s.items()) for s in skips):
                        skipped.append(f"{task} {d}D {controller}")
                        continue
                    try:
                        controller_variables(get_task(task), d, controller)
                    except FuzzyevoError as error:
                        raise _fail(source, where, str(error)) from None
                    sets = resolver.resolve(block_choice, get_task(task), d, block_world)
                    for seed in seeds:
                        spec = RunSpec(
                            task, d, controller, seed, block_ge, block_world, environments=sets
                        )
                        if spec.key() in seen:
                            raise _fail(source, where, f"run {spec.label} appears twice")
                        seen.add(spec.key())
                        specs.append(spec)
    return Experiment(name, description, source, data, tuple(specs), tuple(skipped))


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
