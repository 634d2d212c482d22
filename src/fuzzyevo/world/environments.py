"""Environments, the random generator, and the standard environments of each task.

An environment is a start position and heading, a goal, obstacles (circles in 2D,
spheres in 3D) and hazards (points with a sensing radius; the agent cannot collide
with them). Positions are stored as 3-vectors; in 2D the third coordinate is 0.

The generator places obstacles and hazards where they matter: their centres lie
along the start-goal segment, offset sideways by up to ``lateral_spread`` of their
radii, so most environments block the straight path (with ``obstacle_scatter`` > 0
obstacles are scattered across the region between start and goal instead, offset
by up to that fraction of the start-goal distance). Obstacles that would overlap
the start or the goal area are drawn again.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.params import WorldParams

#: Environments per task and dimension, and how they are split for cross-validation.
STANDARD_COUNT = 40
FOLDS = 10
FOLD_SIZE = 4

#: The seed of the standard environments; each (task, dims) derives its own stream.
STANDARD_SEED = 20_260_000


@dataclass(frozen=True)
class Environment:
    dims: int
    start: np.ndarray  # (3,)
    yaw: float
    pitch: float
    goal: np.ndarray  # (3,)
    obstacle_centers: np.ndarray  # (n, 3)
    obstacle_radii: np.ndarray  # (n,)
    hazard_centers: np.ndarray  # (m, 3)
    hazard_radii: np.ndarray  # (m,)


@dataclass(frozen=True)
class EnvironmentBatch:
    """Environments as padded arrays for the kernel (``*_count`` give the real sizes)."""

    dims: int
    start: np.ndarray  # (E, 3)
    heading: np.ndarray  # (E, 2): yaw, pitch
    goal: np.ndarray  # (E, 3)
    obstacle_centers: np.ndarray  # (E, max_n, 3)
    obstacle_radii: np.ndarray  # (E, max_n)
    obstacle_count: np.ndarray  # (E,)
    hazard_centers: np.ndarray  # (E, max_m, 3)
    hazard_radii: np.ndarray  # (E, max_m)
    hazard_count: np.ndarray  # (E,)

    def __len__(self) -> int:
        return len(self.start)

    @classmethod
    def of(cls, environments: list[Environment]) -> EnvironmentBatch:
        if not environments:
            raise FuzzyevoError("an environment batch needs at least one environment")
        dims = environments[0].dims
        n = max(1, max(len(e.obstacle_radii) for e in environments))
        m = max(1, max(len(e.hazard_radii) for e in environments))
        count = len(environments)
        obstacle_centers = np.zeros((count, n, 3))
        obstacle_radii = np.zeros((count, n))
        hazard_centers = np.zeros((count, m, 3))
        hazard_radii = np.zeros((count, m))
        for i, e in enumerate(environments):
            obstacle_centers[i, : len(e.obstacle_radii)] = e.obstacle_centers
            obstacle_radii[i, : len(e.obstacle_radii)] = e.obstacle_radii
            hazard_centers[i, : len(e.hazard_radii)] = e.hazard_centers
            hazard_radii[i, : len(e.hazard_radii)] = e.hazard_radii
        return cls(
            dims,
            np.array([e.start for e in environments], float),
            np.array([[e.yaw, e.pitch] for e in environments], float),
            np.array([e.goal for e in environments], float),
            obstacle_centers,
            obstacle_radii,
            np.array([len(e.obstacle_radii) for e in environments], np.int64),
            hazard_centers,
            hazard_radii,
            np.array([len(e.hazard_radii) for e in environments], np.int64),
        )

    def subset(self, indices: np.ndarray | list[int]) -> EnvironmentBatch:
        idx = np.asarray(indices, dtype=np.int64)
        return EnvironmentBatch(
            self.dims,
            self.start[idx],
            self.heading[idx],
            self.goal[idx],
            self.obstacle_centers[idx],
            self.obstacle_radii[idx],
            self.obstacle_count[idx],
            self.hazard_centers[idx],
            self.hazard_radii[idx],
            self.hazard_count[idx],
        )


# Small-vector arithmetic written out, in a fixed order: ``ndarray.dot`` and
# ``np.linalg.norm`` go to BLAS, whose kernels (and so the last bits of the result)
# differ between processors, and the standard environments must be the same bytes
# on every machine.


def dot(a: np.ndarray, b: np.ndarray) -> float:
    """``a . b`` for 3-vectors, summed left to right (no BLAS)."""
    return float(a[0]) * float(b[0]) + float(a[1]) * float(b[1]) + float(a[2]) * float(b[2])


def norm(a: np.ndarray) -> float:
    """Euclidean length of a 3-vector (no BLAS)."""
    return math.sqrt(dot(a, a))


def _unit(rng: np.random.Generator, dims: int, params: WorldParams) -> np.ndarray:
    yaw = rng.uniform(-math.pi, math.pi)
    pitch = rng.uniform(-params.max_elevation, params.max_elevation) if dims == 3 else 0.0
    return np.array(
        [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]
    )


def _perpendicular(rng: np.random.Generator, axis: np.ndarray, dims: int) -> np.ndarray:
    if dims == 2:
        side = np.array([-axis[1], axis[0], 0.0])
        return side if rng.random() < 0.5 else -side
    while True:
        v = rng.normal(size=3)
        v -= dot(v, axis) * axis
        length = norm(v)
        if length > 1e-9:
            return v / length


def segment_distance(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from ``point`` to the segment ``a``-``b``."""
    ab = b - a
    t = min(1.0, max(0.0, dot(point - a, ab) / dot(ab, ab)))
    return norm(point - (a + t * ab))


#: The world parameters :func:`generate` reads (a test holds it to what it reads).
GENERATOR_FIELDS = (
    "agent_radius",
    "goal_distance_min",
    "goal_distance_max",
    "goal_radius",
    "obstacles_min",
    "obstacles_max",
    "obstacle_radius_min",
    "obstacle_radius_max",
    "hazards_min",
    "hazards_max",
    "hazard_radius_min",
    "hazard_radius_max",
    "lateral_spread",
    "obstacle_scatter",
    "heading_spread",
    "max_elevation",
    "clearance",
)


def generate(
    rng: np.random.Generator, dims: int, params: WorldParams, hazards: bool
) -> Environment:
    """One random environment; ``hazards`` adds the RUNAWAY task's hazards."""
    if dims not in (2, 3):
        raise FuzzyevoError(f"dims must be 2 or 3, not {dims}")
    start = np.zeros(3)
    direction = _unit(rng, dims, params)
    distance = rng.uniform(params.goal_distance_min, params.goal_distance_max)
    goal = start + direction * distance
    yaw_to_goal = math.atan2(direction[1], direction[0])
    pitch_to_goal = math.asin(max(-1.0, min(1.0, direction[2])))
    yaw = yaw_to_goal + rng.uniform(-params.heading_spread, params.heading_spread)
    pitch = 0.0
    if dims == 3:
        pitch = pitch_to_goal + rng.uniform(-params.heading_spread, params.heading_spread) / 3
        pitch = max(-math.pi / 2, min(math.pi / 2, pitch))
    centers, radii = [], []
    for _ in range(int(rng.integers(params.obstacles_min, params.obstacles_max + 1))):
        for _attempt in range(100):
            radius = rng.uniform(params.obstacle_radius_min, params.obstacle_radius_max)
            along = rng.uniform(0.15, 0.85)
            if params.obstacle_scatter > 0:  # across the region, whatever the radius
                offset = rng.uniform(0.0, params.obstacle_scatter) * distance
            else:  # near the segment (the draw every world before `cluttered` makes)
                offset = rng.uniform(0.0, params.lateral_spread) * radius
            center = start + along * (goal - start) + offset * _perpendicular(rng, direction, dims)
            clear_start = norm(center - start) > radius + params.agent_radius + params.clearance
            clear_goal = norm(center - goal) > radius + params.goal_radius + params.clearance
            if clear_start and clear_goal:
                centers.append(center)
                radii.append(radius)
                break
    hazard_centers, hazard_radii = [], []
    if hazards:
        for _ in range(int(rng.integers(params.hazards_min, params.hazards_max + 1))):
            radius = rng.uniform(params.hazard_radius_min, params.hazard_radius_max)
            along = rng.uniform(0.1, 0.9)
            offset = rng.uniform(0.0, params.lateral_spread) * radius
            hazard_centers.append(
                start + along * (goal - start) + offset * _perpendicular(rng, direction, dims)
            )
            hazard_radii.append(radius)
    return Environment(
        dims,
        start,
        yaw,
        pitch,
        goal,
        np.array(centers, float).reshape(-1, 3),
        np.array(radii, float),
        np.array(hazard_centers, float).reshape(-1, 3),
        np.array(hazard_radii, float),
    )


def standard_seed(task: str, dims: int) -> np.random.SeedSequence:
    """The fixed seed of a task's standard environments (stable across platforms)."""
    digest = hashlib.sha256(f"{task}/{dims}".encode()).digest()
    return np.random.SeedSequence([STANDARD_SEED, int.from_bytes(digest[:8], "little")])


def generate_standard(
    task: str, dims: int, params: WorldParams | None = None, hazards: bool = False
) -> list[Environment]:
    """Generate the task's 40 standard environments from their fixed seed (what
    :func:`fuzzyevo.world.standard.standard_environments` ships, for the defaults)."""
    params = params or WorldParams()
    rng = np.random.default_rng(standard_seed(task, dims))
    return [generate(rng, dims, params, hazards) for _ in range(STANDARD_COUNT)]


def fold_indices(fold: int, count: int = STANDARD_COUNT) -> list[int]:
    """The environments of ``fold`` in a set of ``count`` (10 folds of ``count / 10``,
    in order; the standard sets': 4 each)."""
    if not 0 <= fold < FOLDS:
        raise FuzzyevoError(f"fold must be in 0..{FOLDS - 1}, not {fold}")
    if count < FOLDS or count % FOLDS:
        raise FuzzyevoError(f"{count} environments do not make {FOLDS} equal folds")
    size = count // FOLDS
    return list(range(fold * size, (fold + 1) * size))


def folds_indices(folds: int | Iterable[int], count: int = STANDARD_COUNT) -> list[int]:
    """The environments of one fold, or of several in the order given (a run that
    trains on 8 folds trains on their environments as one batch)."""
    if isinstance(folds, int | np.integer):
        return fold_indices(int(folds), count)
    return [i for fold in folds for i in fold_indices(int(fold), count)]


def blocked(environment: Environment, params: WorldParams) -> bool:
    """An obstacle (inflated by the agent's radius) meets the straight start-goal segment."""
    return any(
        segment_distance(c, environment.start, environment.goal) < r + params.agent_radius
        for c, r in zip(environment.obstacle_centers, environment.obstacle_radii, strict=True)
    )


def hazard_on_path(environment: Environment) -> bool:
    """A hazard's sensing radius reaches the straight start-goal segment."""
    return any(
        segment_distance(c, environment.start, environment.goal) < r
        for c, r in zip(environment.hazard_centers, environment.hazard_radii, strict=True)
    )


def overlaps_start_or_goal(environment: Environment, params: WorldParams) -> bool:
    for c, r in zip(environment.obstacle_centers, environment.obstacle_radii, strict=True):
        if norm(c - environment.start) < r + params.agent_radius:
            return True
        if norm(c - environment.goal) < r + params.goal_radius:
            return True
    return False
