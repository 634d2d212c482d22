"""The checks of the ``fuzzyevo-environments`` format (documented in
:mod:`fuzzyevo.world.environment_files`, which reads and writes it): JSON values in,
normalized values out (floats, points of ``dims`` numbers), or one line naming the
source and the place of the first fault.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from fuzzyevo.errors import SourceError
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.environments import FOLDS, norm

FORMAT = "fuzzyevo-environments"
VERSION = 1
TOP_KEYS = ("format", "version", "dims", "task", "generator", "description", "environments")
ENVIRONMENT_KEYS = ("start", "yaw", "pitch", "goal", "obstacles", "hazards")
POINT_KEYS = ("center", "radius")


class EnvironmentFileError(SourceError):
    """A malformed environment file, or a set that does not fit its use."""


def fail(source: str, where: str, message: str) -> EnvironmentFileError:
    return EnvironmentFileError(f"{where}: {message}" if where else message, source)


def unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    seen: dict[str, Any] = {}
    for key, value in pairs:
        if key in seen:
            raise DuplicateKey(key)
        seen[key] = value
    return seen


class DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        self.key = key


def keys(
    value: Any, source: str, where: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
) -> dict:
    if not isinstance(value, dict):
        raise fail(source, where, f"must be an object, not {kind_of(value)}")
    for key in value:
        if key not in allowed:
            raise fail(
                source,
                where,
                f"unknown key {key!r}{did_you_mean(key, allowed)} (allowed: {', '.join(allowed)})",
            )
    for key in required:
        if key not in value:
            raise fail(source, where, f"missing key {key!r}")
    return value


def kind_of(value: Any) -> str:
    """How a message names a JSON value: ``null``, ``true``, ``a list``, ``3``."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a string"
    return repr(value)


def number(value: Any, source: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise fail(source, where, f"must be a number, not {kind_of(value)}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise fail(source, where, "must be a finite number")
    return number


def point(value: Any, dims: int, source: str, where: str) -> list[float]:
    if not isinstance(value, list) or len(value) != dims:
        got = f"a list of {len(value)}" if isinstance(value, list) else kind_of(value)
        raise fail(source, where, f"must be a list of {dims} numbers (dims is {dims}), not {got}")
    return [number(x, source, f"{where}[{i}]") for i, x in enumerate(value)]


def dims_value(value: Any, source: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value not in (2, 3):
        raise fail(source, "dims", f"must be 2 or 3, not {kind_of(value)}")
    return int(value)


def _circles(value: Any, dims: int, source: str, where: str) -> list[dict[str, Any]]:
    if not isinstance(value, list):
        raise fail(source, where, f"must be a list, not {kind_of(value)}")
    circles = []
    for i, item in enumerate(value):
        here = f"{where}[{i}]"
        keys(item, source, here, POINT_KEYS, POINT_KEYS)
        center = point(item["center"], dims, source, f"{here}.center")
        radius = number(item["radius"], source, f"{here}.radius")
        if radius <= 0:
            raise fail(source, f"{here}.radius", f"must be > 0, not {radius!r}")
        circles.append({"center": center, "radius": radius})
    return circles


def _distance(a: list[float], b: list[float]) -> float:
    return norm(np.array([*a, 0.0][:3]) - np.array([*b, 0.0][:3]))


def _environment(value: Any, dims: int, source: str, where: str) -> dict[str, Any]:
    allowed = ENVIRONMENT_KEYS if dims == 3 else tuple(k for k in ENVIRONMENT_KEYS if k != "pitch")
    required = ("start", "yaw", "goal", "pitch") if dims == 3 else ("start", "yaw", "goal")
    if isinstance(value, dict) and dims == 2 and "pitch" in value:
        raise fail(source, f"{where}.pitch", "2D environments have no pitch")
    keys(value, source, where, allowed, required)
    environment: dict[str, Any] = {"start": point(value["start"], dims, source, f"{where}.start")}
    environment["yaw"] = number(value["yaw"], source, f"{where}.yaw")
    if dims == 3:
        pitch = number(value["pitch"], source, f"{where}.pitch")
        if abs(pitch) > math.pi / 2:
            raise fail(source, f"{where}.pitch", f"must be in [-pi/2, pi/2], not {pitch!r}")
        environment["pitch"] = pitch
    environment["goal"] = point(value["goal"], dims, source, f"{where}.goal")
    for kinds in ("obstacles", "hazards"):
        environment[kinds] = _circles(value.get(kinds, []), dims, source, f"{where}.{kinds}")
    for i, obstacle in enumerate(environment["obstacles"]):
        for end in ("start", "goal"):
            if _distance(environment[end], obstacle["center"]) <= obstacle["radius"]:
                raise fail(source, f"{where}.obstacles[{i}]", f"the {end} lies inside it")
    return environment


def environment_list(value: Any, dims: int, source: str) -> list[dict[str, Any]]:
    if not isinstance(value, list):
        raise fail(source, "environments", f"must be a list, not {kind_of(value)}")
    if not value:
        raise fail(source, "environments", "at least one environment is required (10 or more)")
    environments = [
        _environment(e, dims, source, f"environments[{i}]") for i, e in enumerate(value)
    ]
    if len(environments) % FOLDS:
        raise fail(
            source,
            "environments",
            f"{len(environments)} environments do not make {FOLDS} equal folds "
            f"(give a multiple of {FOLDS})",
        )
    return environments


def canonical(environments: list[dict[str, Any]]) -> str:
    return json.dumps(environments, separators=(",", ":"), allow_nan=False)
