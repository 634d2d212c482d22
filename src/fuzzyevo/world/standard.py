"""The standard environments of each task, shipped as data: the same on every machine.

The 40 standard environments of a (task, dims) are what every run trains, validates
and tests on, so their bytes must not depend on the processor, the BLAS library or
the platform's libm. The generator (:func:`~fuzzyevo.world.environments.generate`)
is written to be exact, but libm's ``cos`` and ``sin`` may still differ across
platforms; so the environments of the default generator settings ship as JSON files
(``world/data/environments/<task>-<dims>d.json``, in the format of
:mod:`fuzzyevo.world.environment_files`, which keeps every float exactly) and are read
from there. Other generator settings (``--world`` overrides of the
generator's fields) are generated on the fly. A test holds the shipped files equal to
the generator's output, bit for bit; after a deliberate change to the generator,
write them again with ``python -m fuzzyevo.behaviors.shipped_tasks``.
"""

from __future__ import annotations

import functools
from pathlib import Path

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

#: What ships as data: (task, dims, generator parameters, hazards), one file each. The
#: list of tasks is the task registry's (``fuzzyevo.behaviors.shipped_tasks``, whose
#: ``python -m`` writes the files); this layer only reads and writes them.
ShippedEntry = tuple[str, int, WorldParams, bool]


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
    shipped = _shipped(task, dims)
    if shipped is not None and shipped[0] == generator_settings(params, hazards):
        return list(shipped[1])
    return generate_standard(task, dims, params, hazards)


def _path(task: str, dims: int) -> Path:
    return DATA / f"{task}-{dims}d.json"


@functools.cache
def _shipped(task: str, dims: int) -> tuple[dict | None, tuple[Environment, ...]] | None:
    path = _path(task, dims)
    if not path.exists():
        return None
    file = read_environment_file(path)
    settings = (file.generator or {}).get("settings")
    return settings, tuple(file.environments.environments())


def write_shipped(entries: list[ShippedEntry], directory: Path = DATA) -> list[Path]:
    """Generate each entry's environments and write its file."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for task, dims, params, hazards in entries:
        environments = generate_standard(task, dims, params, hazards)
        assert len(environments) == STANDARD_COUNT
        file = EnvironmentFile(
            environment_set(environments, f"{task} {dims}D"),
            task,
            {"name": "standard", "seed": 0, "settings": generator_settings(params, hazards)},
        )
        path = directory / f"{task}-{dims}d.json"
        path.write_text(format_environment_file(file), encoding="utf-8")
        written.append(path)
    _shipped.cache_clear()
    return written
