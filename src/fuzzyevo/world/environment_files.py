"""Environment sets as files: the ``fuzzyevo-environments`` JSON format, its reader
(which checks everything) and its writer. The standard environments ship in this
format too (``world/data/environments/``), and ``fuzzyevo environments`` writes any
task's set in it, so a user starts from a valid file.

Format, version 1::

    {
     "format": "fuzzyevo-environments",
     "version": 1,
     "dims": 2,                          # 2 or 3: every point has this many numbers
     "task": "ca-gs",                    # optional, information: what it was made for
     "generator": {"name": "standard"},  # optional, information: what made it
     "description": "...",               # optional
     "environments": [                   # 10 or more, a multiple of 10 (10 folds)
      {
       "start": [0.0, 0.0],
       "yaw": 1.2,                       # the initial heading's azimuth, radians
       "pitch": 0.1,                     # 3D only (and required there): elevation, radians
       "goal": [60.0, 10.0],
       "obstacles": [{"center": [30.0, 5.0], "radius": 3.0}],     # optional, default []
       "hazards": [{"center": [40.0, -2.0], "radius": 10.0}]      # optional, default []
      }
     ]
    }

Obstacles are circles (2D) or spheres (3D) the agent must not touch; hazards are
points with a sensing radius (RUNAWAY's), which the agent cannot collide with.

**Folds.** The runs' cross-validation protocol is the standard set's: 10 folds, a run
with seed ``s`` training on fold ``s mod 10``, validating on ``s + 1`` and testing on
``s + 2`` (mod 10). A file's ``N`` environments form the 10 folds in file order: fold
``k`` is environments ``k N/10`` to ``(k + 1) N/10 - 1``. So ``N`` must be a multiple
of 10; order the environments to choose the folds.

**Checks.** The reader refuses, with one line naming the file and the place
(``walls.json: environments[3].obstacles[1].radius: must be > 0``): text that is not
JSON (with its line and column), a repeated or unknown key, a missing key, a wrong
type (``true`` is not a number), a point of the wrong length, a number that is not
finite (``NaN``, ``Infinity``, ``1e999``), a radius that is not above 0, a pitch outside
[-pi/2, pi/2], a start or goal inside (or on) an obstacle, no environments, a count
that is not a multiple of 10, another format or a newer version. Where a set is used
(:func:`check_fits`), it must also have the run's dims, have obstacles only in a task
that senses them (COLLISIONAVOIDANCE) and hazards only in one with RUNAWAY (a hazard
costs fitness whether sensed or not), and leave room for the agent's radius at the
start.

An :class:`EnvironmentSet` holds the environments as canonical JSON text (the numbers
exactly as read, written back by ``repr``), so it is hashable, picklable and
self-sufficient: a run's spec carries the whole set (its ``as_dict`` stores it, with
its SHA-256), and a worker, a Dask cluster or a replay on another machine needs no
file.
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from fuzzyevo.errors import FuzzyevoError, SourceError
from fuzzyevo.world.environment_schema import (
    FORMAT,
    TOP_KEYS,
    VERSION,
    DuplicateKey,
    EnvironmentFileError,
    canonical,
    dims_value,
    environment_list,
    fail,
    keys,
    kind_of,
    unique_keys,
)
from fuzzyevo.world.environments import FOLDS, Environment, norm
from fuzzyevo.world.params import WorldParams


class TaskLike(Protocol):
    """What :func:`check_fits` and the generators read of a task."""

    @property
    def name(self) -> str: ...

    @property
    def obstacles(self) -> bool: ...  # the task senses obstacles (COLLISIONAVOIDANCE)

    @property
    def hazards(self) -> bool: ...  # the task senses hazards (RUNAWAY)

    @property
    def generator_settings(self) -> tuple[tuple[str, float], ...]: ...  # over the world's


@dataclass(frozen=True)
class EnvironmentSet:
    """A checked set of environments: ``content`` is the canonical JSON of its
    ``environments`` list; ``origin`` (a file, a generator) names it in messages and
    is not part of its identity. Made by the reader, :func:`environment_set` or
    :meth:`from_dict`, which check it; not meant to be built by hand."""

    dims: int
    content: str
    origin: str = field(default="", compare=False)

    @property
    def sha256(self) -> str:
        """The set's identity: the same environments, the same digest."""
        text = f'{{"dims":{self.dims},"environments":{self.content}}}'
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def count(self) -> int:
        return len(_decoded(self.dims, self.content))

    @property
    def fold_size(self) -> int:
        return self.count // FOLDS

    def environments(self) -> list[Environment]:
        return list(_decoded(self.dims, self.content))

    def summary(self) -> str:
        """``20 2D environments, 10 folds of 2, sha256 1f2e3d4c5b6a``"""
        return (
            f"{self.count} {self.dims}D environments, {FOLDS} folds of {self.fold_size}, "
            f"sha256 {self.sha256[:12]}"
        )

    def describe(self) -> str:
        """``walls.json: 20 2D environments, 10 folds of 2, sha256 1f2e3d4c5b6a``"""
        return f"{self.origin or 'environments'}: {self.summary()}"

    def as_dict(self) -> dict[str, Any]:
        """What a run's spec stores: the whole set and its digest."""
        return {
            "dims": self.dims,
            "sha256": self.sha256,
            "environments": json.loads(self.content),
        }

    @classmethod
    def from_dict(cls, data: Any, origin: str = "the run's environments") -> EnvironmentSet:
        """The set :meth:`as_dict` stored, checked again, its digest included."""
        if not isinstance(data, dict) or set(data) != {"dims", "sha256", "environments"}:
            raise EnvironmentFileError("not a stored environment set", origin)
        dims = dims_value(data["dims"], origin)
        try:  # a stored set is canonical already: check each text once per process
            text = json.dumps(data["environments"], separators=(",", ":"), allow_nan=False)
        except (TypeError, ValueError):
            text = None
        content = (
            _checked_content(dims, text, origin)
            if text is not None
            else canonical(environment_list(data["environments"], dims, origin))
        )
        made = cls(dims, content, origin)
        if made.sha256 != data["sha256"]:
            raise EnvironmentFileError(
                "the environments do not match their sha256 (changed after they were stored)",
                origin,
            )
        return made


@dataclass(frozen=True)
class EnvironmentFile:
    """A file's set and what it says about itself (information only)."""

    environments: EnvironmentSet
    task: str | None = None
    generator: dict[str, Any] | None = None
    description: str = ""


# ------------------------------------------------------------ reading


@functools.lru_cache(maxsize=32)
def _checked_content(dims: int, text: str, origin: str) -> str:
    return canonical(environment_list(json.loads(text), dims, origin))


def parse_environment_file(text: str, source: str = "<environments>") -> EnvironmentFile:
    """The environment file in ``text``, checked; errors name ``source``."""
    try:
        data = json.loads(text, object_pairs_hook=unique_keys)
    except json.JSONDecodeError as error:
        raise EnvironmentFileError(error.msg, source, error.lineno, error.colno) from None
    except DuplicateKey as duplicate:
        raise fail(source, "", f"the key {duplicate.key!r} appears twice in an object") from None
    except RecursionError:
        raise fail(source, "", "nested too deeply") from None
    except ValueError:  # Python reads no integer of more than 4300 digits
        raise fail(source, "", "a number of more than 4300 digits") from None
    keys(data, source, "", TOP_KEYS, ("format", "version", "dims", "environments"))
    if data["format"] != FORMAT:
        raise fail(source, "format", f"must be {FORMAT!r}, not {data['format']!r}")
    version = data["version"]
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise fail(source, "version", f"must be a whole number, not {kind_of(version)}")
    if version > VERSION:
        raise fail(source, "version", f"{version} is newer than this fuzzyevo reads ({VERSION})")
    dims = dims_value(data["dims"], source)
    for key, kind, named in (
        ("task", str, "a string"),
        ("description", str, "a string"),
        ("generator", dict, "an object"),
    ):
        if key in data and not isinstance(data[key], kind):
            raise fail(source, key, f"must be {named}, not {kind_of(data[key])}")
    environments = environment_list(data["environments"], dims, source)
    return EnvironmentFile(
        EnvironmentSet(dims, canonical(environments), source),
        data.get("task"),
        data.get("generator"),
        data.get("description", ""),
    )


def read_environment_file(path: str | Path) -> EnvironmentFile:
    """The environment file at ``path``, checked."""
    from fuzzyevo.fuzzy.serialization import read_text

    try:
        text = read_text(path)
    except SourceError as error:  # not UTF-8: say it in this module's terms
        raise EnvironmentFileError(error.reason, str(path), error.line) from None
    return parse_environment_file(text, str(path))


# ------------------------------------------------------------ in memory


def _as_json(environment: Environment) -> dict[str, Any]:
    dims = environment.dims

    def point(vector: np.ndarray) -> list[float]:
        if dims == 2 and float(vector[2]) != 0.0:
            raise FuzzyevoError(f"a 2D environment has a point off the plane: {list(vector)}")
        return [float(x) for x in vector[:dims]]

    def circles(centers: np.ndarray, radii: np.ndarray) -> list[dict[str, Any]]:
        return [
            {"center": point(c), "radius": float(r)} for c, r in zip(centers, radii, strict=True)
        ]

    data: dict[str, Any] = {"start": point(environment.start), "yaw": float(environment.yaw)}
    if dims == 3:
        data["pitch"] = float(environment.pitch)
    elif environment.pitch != 0.0:
        raise FuzzyevoError(f"a 2D environment has a pitch: {environment.pitch}")
    data["goal"] = point(environment.goal)
    data["obstacles"] = circles(environment.obstacle_centers, environment.obstacle_radii)
    data["hazards"] = circles(environment.hazard_centers, environment.hazard_radii)
    return data


def environment_set(environments: Sequence[Environment], origin: str) -> EnvironmentSet:
    """A checked set of in-memory environments (a generator's output, say)."""
    if not environments:
        raise fail(origin, "environments", "at least one environment is required (10 or more)")
    for i, e in enumerate(environments):
        if not isinstance(e, Environment):
            raise fail(origin, f"environments[{i}]", f"not an Environment: {type(e).__name__}")
    dims = dims_value(environments[0].dims, origin)
    for i, e in enumerate(environments):
        if e.dims != dims:
            raise fail(origin, f"environments[{i}]", f"is {e.dims}D, the first is {dims}D")
    try:
        data = [_as_json(e) for e in environments]
    except (FuzzyevoError, IndexError, TypeError, ValueError) as error:
        raise fail(origin, "environments", str(error)) from None
    # Non-finite numbers and bad radii are refused by the same checks as a file's.
    checked = environment_list(data, dims, origin)
    return EnvironmentSet(dims, canonical(checked), origin)


@functools.lru_cache(maxsize=32)
def _decoded(dims: int, content: str) -> tuple[Environment, ...]:
    def circles(items: list[dict]) -> tuple[np.ndarray, np.ndarray]:
        centers = np.zeros((len(items), 3))
        for i, item in enumerate(items):
            centers[i, :dims] = item["center"]
        return centers, np.array([float(item["radius"]) for item in items], float)

    def point(values: list[float]) -> np.ndarray:
        vector = np.zeros(3)
        vector[:dims] = values
        return vector

    environments = []
    for data in json.loads(content):
        obstacle_centers, obstacle_radii = circles(data["obstacles"])
        hazard_centers, hazard_radii = circles(data["hazards"])
        environments.append(
            Environment(
                dims,
                point(data["start"]),
                float(data["yaw"]),
                float(data.get("pitch", 0.0)),
                point(data["goal"]),
                obstacle_centers,
                obstacle_radii,
                hazard_centers,
                hazard_radii,
            )
        )
    return tuple(environments)


# ------------------------------------------------------------ writing


def format_environment_file(file: EnvironmentFile) -> str:
    """The file's text: an environment's scalars and points one to a line, each
    obstacle and hazard on its own line; numbers exactly (``repr``)."""

    def dump(value: Any) -> str:
        return json.dumps(value, allow_nan=False)

    header: dict[str, Any] = {"format": FORMAT, "version": VERSION, "dims": file.environments.dims}
    if file.task is not None:
        header["task"] = file.task
    if file.generator is not None:
        header["generator"] = file.generator
    if file.description:
        header["description"] = file.description
    lines = ["{"] + [f" {dump(k)}: {dump(v)}," for k, v in header.items()]
    lines.append(' "environments": [')
    environments = json.loads(file.environments.content)
    for n, environment in enumerate(environments):
        lines.append("  {")
        for key in ("start", "yaw", "pitch", "goal"):
            if key in environment:
                lines.append(f"   {dump(key)}: {dump(environment[key])},")
        for key in ("obstacles", "hazards"):
            items = [f"    {dump(item)}" for item in environment[key]]
            end = "," if key == "obstacles" else ""
            if items:
                lines += [f"   {dump(key)}: [", ",\n".join(items), f"   ]{end}"]
            else:
                lines.append(f"   {dump(key)}: []{end}")
        lines.append("  }," if n + 1 < len(environments) else "  }")
    lines += [" ]", "}"]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------ using a set


def check_fits(environments: EnvironmentSet, task: TaskLike, dims: int, world: WorldParams) -> None:
    """Refuse a set that a run of ``task`` in ``dims`` and ``world`` cannot use."""
    origin = environments.origin or "the environments"
    if environments.dims != dims:
        raise fail(origin, "dims", f"the environments are {environments.dims}D, not {dims}D")
    for i, e in enumerate(environments.environments()):
        if len(e.obstacle_radii) and not task.obstacles:
            raise fail(
                origin,
                f"environments[{i}].obstacles",
                f"the {task.name} task has no COLLISIONAVOIDANCE to sense obstacles",
            )
        if len(e.hazard_radii) and not task.hazards:
            raise fail(
                origin,
                f"environments[{i}].hazards",
                f"the {task.name} task has no RUNAWAY to sense hazards (they would still "
                "cost fitness)",
            )
        for j, (c, r) in enumerate(zip(e.obstacle_centers, e.obstacle_radii, strict=True)):
            if norm(c - e.start) <= r + world.agent_radius:
                raise fail(
                    origin,
                    f"environments[{i}].obstacles[{j}]",
                    f"the agent (radius {world.agent_radius}) would start touching it",
                )
