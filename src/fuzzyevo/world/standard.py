"""The standard environments of each task, shipped as data: the same on every machine.

The 40 standard environments of a (task, dims) are what every run trains, validates
and tests on, so their bytes must not depend on the processor, the BLAS library or
the platform's libm. The generator (:func:`~fuzzyevo.world.environments.generate`)
is written to be exact, but libm's ``cos`` and ``sin`` may still differ across
platforms; so the environments of the default generator settings ship as JSON files
(``world/data/environments/<task>-<dims>d.json``, in the format of
:mod:`fuzzyevo.world.environment_files`, which keeps every float exactly) and are read
from there, and so do those of the world presets with other generator settings
(``<task>-<dims>d-<preset>.json``; which ones, the task registry says). A file is
used when its generator settings are those asked for, whatever its name. Other
generator settings (``--world`` overrides of the generator's fields) are generated on
the fly. A test holds the shipped files equal to the generator's output, bit for
bit; after a deliberate change to the generator, write them again with
``python -m fuzzyevo.behaviors.shipped_tasks``.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import NamedTuple

from fuzzyevo.world.environment_files import (
    EnvironmentFile,
    environment_set,
    format_environment_file,
    read_environment_file,
)
from fuzzyevo.world.environments import (
    GENERATOR_FIELDS,
    STANDARD_COUNT,
    Environment,
    generate_standard,
)
from fuzzyevo.world.params import WorldParams

DATA = Path(__file__).resolve().parent / "data" / "environments"


class ShippedEntry(NamedTuple):
    """What ships as data, one file each: a task's environments for one generator
    setting. The list is the task registry's (``fuzzyevo.behaviors.shipped_tasks``,
    whose ``python -m`` writes the files); this layer only reads and writes them."""

    task: str
    dims: int
    params: WorldParams  # the task's world (its generator fields are what count)
    hazards: bool
    variant: str = ""  # the file name's suffix: "" for the default world, else a preset


def generator_settings(params: WorldParams, hazards: bool) -> dict[str, float | int | bool]:
    """What the generator reads: its fields of ``params`` (as stored: without a later
    field at its neutral value, :meth:`~fuzzyevo.world.params.WorldParams.record`), and
    whether there are hazards."""
    values = params.record()
    return {**{k: values[k] for k in GENERATOR_FIELDS if k in values}, "hazards": hazards}


def standard_environments(
    task: str, dims: int, params: WorldParams | None = None, hazards: bool = False
) -> list[Environment]:
    """The task's 40 standard environments (10 folds of 4: fold k is 4k .. 4k + 3):
    the shipped ones when the generator's settings are those they were made with."""
    params = params or WorldParams()
    wanted = generator_settings(params, hazards)
    for settings, environments in _shipped(task, dims):
        if settings == wanted:
            return list(environments)
    return generate_standard(task, dims, params, hazards)


def _path(task: str, dims: int, variant: str = "", directory: Path = DATA) -> Path:
    return directory / (f"{task}-{dims}d" + (f"-{variant}" if variant else "") + ".json")


@functools.cache
def _shipped(task: str, dims: int) -> tuple[tuple[dict | None, tuple[Environment, ...]], ...]:
    """The generator settings and environments of every shipped file of (task, dims)."""
    found = []
    for path in sorted(DATA.glob(f"{task}-{dims}d*.json")):
        file = read_environment_file(path)
        if file.task != task or file.environments.dims != dims:
            continue  # another task whose name starts with this one's
        settings = (file.generator or {}).get("settings")
        found.append((settings, tuple(file.environments.environments())))
    return tuple(found)


def write_shipped(entries: list[ShippedEntry], directory: Path = DATA) -> list[Path]:
    """Generate each entry's environments and write its file."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for task, dims, params, hazards, variant in entries:
        environments = generate_standard(task, dims, params, hazards)
        assert len(environments) == STANDARD_COUNT
        file = EnvironmentFile(
            environment_set(environments, f"{task} {dims}D"),
            task,
            {"name": "standard", "seed": 0, "settings": generator_settings(params, hazards)},
        )
        path = _path(task, dims, variant, directory)
        path.write_text(format_environment_file(file), encoding="utf-8")
        written.append(path)
    _shipped.cache_clear()
    return written
