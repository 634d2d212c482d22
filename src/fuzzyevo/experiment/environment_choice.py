"""Which environments an experiment file's runs use.

At the top level (for every block) or in a ``[[block]]`` (for that block, replacing
the top level's), one of::

    environments = "walls.json"                      # a file; relative to the experiment file
    generator = "resampled"                          # a registered generator, seed 0
    generator = { name = "resampled", seed = 3 }     # ... with another seed
    generator = { name = "resampled", count = 120 }  # ... 120 of them: folds of 12

Neither means the standard environments, and so does ``generator = "standard"`` (the
runs are then the same runs, with the same keys, as without it). ``count`` (a
positive multiple of 10) is passed to the generator only when given: without it the
generator makes what it always made (``resampled``: 40), and as a run's spec carries
the set, not how it was asked for, ``count = 40`` gives ``resampled`` the same runs
and keys as no count. A file is read once;
a generator is called once per (task, dims, world) of the block; each run's spec
carries the set (:class:`~fuzzyevo.world.environment_files.EnvironmentSet`), so the
workers need neither the file nor the generator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.environment_files import (
    EnvironmentSet,
    TaskLike,
    check_fits,
    read_environment_file,
)
from fuzzyevo.world.generators import check_count, generate_environments
from fuzzyevo.world.params import WorldParams

KEYS = ("environments", "generator")


@dataclass(frozen=True)
class EnvironmentChoice:
    """A file or a generator (with its seed), and where the file said so."""

    declared: str  # "environments", "block[1].generator": for messages
    file: Path | None = None
    generator: str | None = None
    seed: int = 0
    count: int | None = None  # None: what the generator makes by default


def parse_choice(
    table: dict[str, Any],
    where: str,
    directory: Path | None,
    inherited: EnvironmentChoice | None,
    fail: Callable[[str, str], Exception],
) -> EnvironmentChoice | None:
    """The choice of ``table`` (the top level or a block; ``where`` its prefix, "" for
    the top level), else ``inherited``; ``fail(where, message)`` makes the error."""
    given = [k for k in KEYS if k in table]
    prefix = f"{where}." if where else ""
    if len(given) == 2:
        raise fail(where or "top level", "give environments or generator, not both")
    if not given:
        return inherited
    key = given[0]
    declared = prefix + key
    value = table[key]
    if key == "environments":
        if not isinstance(value, str) or not value.strip():
            raise fail(declared, "must be the path of an environment file (a string)")
        path = Path(value)
        if directory is not None and not path.is_absolute():
            path = directory / path
        return EnvironmentChoice(declared, file=path)
    seed: Any = 0
    count: Any = None
    if isinstance(value, dict):
        unknown = set(value) - {"name", "seed", "count"}
        if unknown or "name" not in value:
            raise fail(declared, "a table needs name and may have seed and count, nothing else")
        value, seed, count = value["name"], value.get("seed", 0), value.get("count")
    if not isinstance(value, str) or not value.strip():
        raise fail(declared, 'must be a generator\'s name, or { name = "NAME", seed = N }')
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail(f"{declared}.seed", f"must be a whole number >= 0, not {seed!r}")
    if count is not None:
        try:
            check_count(count)
        except FuzzyevoError as error:
            raise fail(f"{declared}.count", str(error)) from None
    if value == "standard" and (seed or count is not None):
        raise fail(
            declared,
            f"the standard environments have no {'seed' if seed else 'count'} (generator "
            '"resampled" draws new ones)',
        )
    return EnvironmentChoice(declared, generator=value, seed=seed, count=count)


@dataclass
class EnvironmentResolver:
    """The set of each (choice, task, dims, world): files read once, generators called
    once."""

    fail: Callable[[str, str], Exception]
    files: dict[Path, EnvironmentSet] = field(default_factory=dict)
    made: dict[tuple, EnvironmentSet | None] = field(default_factory=dict)

    def resolve(
        self, choice: EnvironmentChoice | None, task: TaskLike, dims: int, world: WorldParams
    ) -> EnvironmentSet | None:
        if choice is None or choice.generator == "standard":
            return None
        key = (choice.file, choice.generator, choice.seed, choice.count, task.name, dims, world)
        if key not in self.made:
            try:
                self.made[key] = self._make(choice, task, dims, world)
            except FuzzyevoError as error:
                raise self.fail(choice.declared, str(error)) from None
        return self.made[key]

    def _make(
        self, choice: EnvironmentChoice, task: TaskLike, dims: int, world: WorldParams
    ) -> EnvironmentSet:
        if choice.file is not None:
            if choice.file not in self.files:
                self.files[choice.file] = read_environment_file(choice.file).environments
            environments = self.files[choice.file]
        else:
            assert choice.generator is not None
            environments = generate_environments(
                choice.generator, task, dims, world, choice.seed, choice.count
            )
        check_fits(environments, task, dims, world)
        return environments
