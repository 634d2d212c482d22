"""The standard environments of each task, shipped as data: the same on every machine.

The 40 standard environments of a (task, dims) are what every run trains, validates
and tests on, so their bytes must not depend on the processor, the BLAS library or
the platform's libm. The generator (:func:`~fuzzyevo.world.environments.generate`)
is written to be exact, but libm's ``cos`` and ``sin`` may still differ across
platforms; so the environments of the default generator settings ship as JSON files
(``world/data/environments/<task>-<dims>d.json``; JSON keeps every float exactly) and
are read from there. Other generator settings (``--world`` overrides of the
generator's fields) are generated on the fly. A test holds the shipped files equal to
the generator's output, bit for bit; after a deliberate change to the generator,
write them again with ``python -m fuzzyevo.behaviors.shipped_tasks``.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np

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
    """What the generator reads: its fields of ``params``, and whether there are hazards."""
    values = params.as_dict()
    return {**{name: values[name] for name in GENERATOR_FIELDS}, "hazards": hazards}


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
def _shipped(task: str, dims: int) -> tuple[dict, tuple[Environment, ...]] | None:
    path = _path(task, dims)
    if not path.exists():
        return None
    data = json.loads(path.read_text(encoding="utf-8"))
    return data["generator"], tuple(_environment(dims, e) for e in data["environments"])


def _environment(dims: int, data: dict) -> Environment:
    def points(rows: list[list[float]]) -> tuple[np.ndarray, np.ndarray]:
        array = np.array(rows, float).reshape(-1, 4)
        return np.ascontiguousarray(array[:, :3]), np.ascontiguousarray(array[:, 3])

    obstacle_centers, obstacle_radii = points(data["obstacles"])
    hazard_centers, hazard_radii = points(data["hazards"])
    return Environment(
        dims,
        np.array(data["start"], float),
        float(data["yaw"]),
        float(data["pitch"]),
        np.array(data["goal"], float),
        obstacle_centers,
        obstacle_radii,
        hazard_centers,
        hazard_radii,
    )


def _as_json(environment: Environment) -> dict:
    def rows(centers: np.ndarray, radii: np.ndarray) -> list[list[float]]:
        return [[*map(float, c), float(r)] for c, r in zip(centers, radii, strict=True)]

    return {
        "start": [float(x) for x in environment.start],
        "yaw": float(environment.yaw),
        "pitch": float(environment.pitch),
        "goal": [float(x) for x in environment.goal],
        "obstacles": rows(environment.obstacle_centers, environment.obstacle_radii),
        "hazards": rows(environment.hazard_centers, environment.hazard_radii),
    }


def write_shipped(entries: list[ShippedEntry], directory: Path = DATA) -> list[Path]:
    """Generate each entry's environments and write its file."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for task, dims, params, hazards in entries:
        environments = generate_standard(task, dims, params, hazards)
        assert len(environments) == STANDARD_COUNT
        text = json.dumps(
            {
                "format": "fuzzyevo-standard-environments",
                "task": task,
                "dims": dims,
                "generator": generator_settings(params, hazards),
                "environments": [_as_json(e) for e in environments],
            },
            indent=1,
        )
        path = directory / f"{task}-{dims}d.json"
        path.write_text(text + "\n", encoding="utf-8")
        written.append(path)
    _shipped.cache_clear()
    return written
