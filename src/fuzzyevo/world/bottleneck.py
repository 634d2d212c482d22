"""The ``bottleneck`` team-world generator (docs/multi-agent/widening-2.md).

Two groups of agents face each other across a wall of static obstacles, the plane
``x = 0``, with one gap at the origin a little wider than two agent diameters; each
agent's goal is the point reflection of its start, on the other side, so the groups
swap sides and every straight start-goal line goes through the centre of the gap,
where they meet head-on.

- 2D: circles of :data:`WALL_RADIUS` at ``y = ±s, ±2s, .., ±n s``, ``s = WALL_RADIUS +
  GAP / 2``, ``n = ceil(0.5 D / s)``: the circles at ``±s`` leave :data:`GAP` between
  their surfaces; neighbours overlap.
- 3D: spheres at ``(0, i s, j s)``, ``|i|, |j| <= n``, ``(i, j) != (0, 0)``, ``n =
  ceil(0.25 D / s)``: the hole at the origin is bounded by the four axial spheres;
  every other lattice cell is closed (its centre is ``s / sqrt 2`` from four sphere
  centres, under ``WALL_RADIUS + agent_radius``).

Team-major like :func:`~fuzzyevo.world.teams.crossing`, and deterministic from the
``numpy`` Generator it is given.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from fuzzyevo.world.environments import STANDARD_COUNT, Environment, norm
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.teams import CENTRAL_SHARE, _inside, team_size, team_world

#: The radius of the wall's obstacles.
WALL_RADIUS = 4.0
#: The width of the gap, surface to surface (the agent diameter is 1 by default).
GAP = 2.5
#: Centre to centre of the wall's neighbouring obstacles.
SPACING = WALL_RADIUS + GAP / 2
#: The wall's half-extent, as a share of the start-goal distance D (2D, 3D).
EXTENT = {2: 0.5, 3: 0.25}
#: Neighbouring agents of a group start this far apart sideways.
LATERAL_SPACING = 4.0
#: A group's shift sideways (2D) and each agent's jitter, uniform up to these.
GROUP_SHIFT = 1.0
JITTER = 0.5
#: Each agent starts up to this much farther from the wall than D / 2.
STAGGER = 2.0


def wall(dims: int, distance: float) -> tuple[np.ndarray, np.ndarray]:
    """The wall's obstacle centres and radii for a start-goal distance ``distance``."""
    n = math.ceil(EXTENT[dims] * distance / SPACING)
    if dims == 2:
        sites = [(0.0, i * SPACING, 0.0) for i in range(-n, n + 1) if i]
    else:
        sites = [
            (0.0, i * SPACING, j * SPACING)
            for i in range(-n, n + 1)
            for j in range(-n, n + 1)
            if i or j
        ]
    centers = np.array(sites, float).reshape(-1, 3)
    return centers, np.full(len(sites), WALL_RADIUS)


def _group(rng: np.random.Generator, dims: int, m: int) -> list[np.ndarray]:
    """Sideways offsets (y, z) of a group of ``m`` agents about the gap's axis."""
    if dims == 2:
        shift = rng.uniform(-GROUP_SHIFT, GROUP_SHIFT)
        return [
            np.array(
                [
                    0.0,
                    (i - (m - 1) / 2) * LATERAL_SPACING + shift + rng.uniform(-JITTER, JITTER),
                    0.0,
                ]
            )
            for i in range(m)
        ]
    radius = 0.0 if m == 1 else LATERAL_SPACING / (2.0 * math.sin(math.pi / m))
    base = rng.uniform(-math.pi, math.pi)
    out = []
    for i in range(m):
        angle = base + 2.0 * math.pi * i / m
        y = radius * math.cos(angle) + rng.uniform(-JITTER, JITTER)
        z = radius * math.sin(angle) + rng.uniform(-JITTER, JITTER)
        out.append(np.array([0.0, y, z]))
    return out


#: The walls of a swap world for its dims and start-goal distance: centres, radii.
Walls = Callable[[int, float], tuple[np.ndarray, np.ndarray]]


def swap_world(
    rng: np.random.Generator,
    dims: int,
    world: WorldParams,
    k: int,
    hazards: bool,
    walls: Walls,
) -> list[Environment]:
    """One team world of ``k`` agents swapping sides across the plane ``x = 0``:
    ``ceil(k / 2)`` agents on the side ``x < 0``, the rest on ``x > 0``, goals the
    reflections of the starts, the obstacles ``walls(dims, D)``. Shared by the
    bottleneck and the corridor (docs/multi-agent/widening-3.md), which differ only
    in their walls, so that both draw their random numbers alike."""
    distance = rng.uniform(world.goal_distance_min, world.goal_distance_max)
    first = (k + 1) // 2
    starts = []
    for side, m in ((-1.0, first), (1.0, k - first)):
        for offset in _group(rng, dims, m):
            x = side * (0.5 * distance + rng.uniform(0.0, STAGGER))
            starts.append(offset + np.array([x, 0.0, 0.0]))
    goals = [-s for s in starts]
    headings = []
    for start, goal in zip(starts, goals, strict=True):
        d = goal - start
        yaw = math.atan2(float(d[1]), float(d[0])) + rng.uniform(-1, 1) * world.heading_spread
        pitch = 0.0
        if dims == 3:
            pitch = math.asin(max(-1.0, min(1.0, float(d[2]) / norm(d))))
            pitch += rng.uniform(-1, 1) * world.heading_spread / 3
            pitch = max(-0.5 * math.pi, min(0.5 * math.pi, pitch))
        headings.append((yaw, pitch))
    centers, radii = walls(dims, distance)
    hazard_centers: list[np.ndarray] = []
    hazard_radii: list[float] = []
    if hazards:
        for _ in range(int(rng.integers(world.hazards_min, world.hazards_max + 1))):
            hazard_centers.append(_inside(rng, dims, CENTRAL_SHARE * 0.5 * distance))
            hazard_radii.append(rng.uniform(world.hazard_radius_min, world.hazard_radius_max))
    return team_world(dims, starts, goals, headings, centers, radii, hazard_centers, hazard_radii)


def bottleneck_world(
    rng: np.random.Generator, dims: int, world: WorldParams, k: int, hazards: bool
) -> list[Environment]:
    """One team world of ``k`` agents (see the module): ``ceil(k / 2)`` agents on the
    side ``x < 0``, the rest on ``x > 0``, goals the reflections of the starts."""
    return swap_world(rng, dims, world, k, hazards, wall)


def swap_generator(
    task: object, dims: int, world: WorldParams, rng: np.random.Generator, walls: Walls
) -> list[Environment]:
    """40 swap worlds of ``world.agents`` agents, flat (team-major), with the task's
    generator settings; hazards if the task senses them."""
    k = team_size(world)
    settings = dict(getattr(task, "generator_settings", ()))
    if settings:
        world = replace(world, **settings)
    hazards = bool(getattr(task, "hazards", False))
    return [
        e for _ in range(STANDARD_COUNT) for e in swap_world(rng, dims, world, k, hazards, walls)
    ]


def bottleneck(
    task: object, dims: int, world: WorldParams, rng: np.random.Generator
) -> list[Environment]:
    """The ``bottleneck`` generator: 40 team worlds of ``world.agents`` agents, flat
    (team-major); hazards if the task senses them. The wall is obstacles, so the
    task must sense obstacles."""
    return swap_generator(task, dims, world, rng, wall)
