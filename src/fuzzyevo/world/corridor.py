"""The ``corridor`` team-world generator (docs/multi-agent/widening-3.md).

The bottleneck's swap (:mod:`fuzzyevo.world.bottleneck`: two groups facing each other
across the plane ``x = 0``, each agent's goal the reflection of its start, so every
straight start-goal line goes through the origin), with a longer and wider passage: a
corridor :data:`WIDTH` wide and ``2 HALF_LENGTH`` long through a plate of obstacles.

- **The plate**, ``x = 0``: 2D, circles of :data:`WALL_RADIUS` at ``y = ±s, .., ±n
  s``, ``s = WALL_RADIUS + WIDTH / 2``, ``n = ceil(0.5 D / s)``; 3D, spheres at
  ``(0, i s, j s)``, ``|i|, |j| <= n``, ``(i, j) != (0, 0)``, ``n = ceil(0.25 D / s)``.
- **The corridor's sides**: the plate's innermost obstacles (2D the two at ``±s``, 3D
  the eight round the axis) repeated along the axis every :data:`RING_SPACING` out to
  ``x = ±HALF_LENGTH``.

Why 6 wide (the page says it in full): every side obstacle's surface is at least
``WIDTH / 2 = 3`` from the axis, more than the obstacle sensor's inflation
(``agent_radius + sensing_margin`` = 2.5), so an agent on the axis heading along it
reads no wall; and the strip that reads no wall, ``WIDTH - 5 = 1`` wide, is narrower
than the agent sensors' reach (3), so two agents cannot pass each other in it.

Team-major like :func:`~fuzzyevo.world.teams.crossing`, and deterministic from the
``numpy`` Generator it is given; the starts, goals, headings and hazards are drawn as
the bottleneck draws them (:func:`~fuzzyevo.world.bottleneck.swap_world`).
"""

from __future__ import annotations

import math

import numpy as np

from fuzzyevo.world.bottleneck import swap_generator, swap_world
from fuzzyevo.world.environments import Environment
from fuzzyevo.world.params import WorldParams

#: The radius of the walls' obstacles (the default world's largest obstacle radius).
WALL_RADIUS = 6.0
#: The corridor's width at its narrowest, surface to surface.
WIDTH = 6.0
#: Centre to centre of the plate's neighbouring obstacles; the sides' distance from
#: the axis.
SPACING = WALL_RADIUS + WIDTH / 2
#: The corridor's side obstacles are this far apart along the axis ...
RING_SPACING = 4.5
#: ... out to this far from the plate, each way.
HALF_LENGTH = 9.0
#: The plate's half-extent, as a share of the start-goal distance D (2D, 3D).
EXTENT = {2: 0.5, 3: 0.25}


def rings() -> list[float]:
    """Where along the axis the corridor's side obstacles are (0 is the plate)."""
    n = round(HALF_LENGTH / RING_SPACING)
    return [i * RING_SPACING for i in range(-n, n + 1)]


def lattice(dims: int, n: int) -> list[tuple[int, int]]:
    """The lattice sites ``(i, j)`` (``y = i s``, ``z = j s``) within ``n`` of the
    axis but the axis itself: 2D along ``y`` only."""
    if dims == 2:
        return [(i, 0) for i in range(-n, n + 1) if i]
    return [(i, j) for i in range(-n, n + 1) for j in range(-n, n + 1) if i or j]


def walls(dims: int, distance: float) -> tuple[np.ndarray, np.ndarray]:
    """The plate's and the corridor's obstacle centres and radii for a start-goal
    distance ``distance``: the plate first, then the sides off the plate, ring by
    ring along the axis."""
    n = math.ceil(EXTENT[dims] * distance / SPACING)
    sites = [(0.0, i * SPACING, j * SPACING) for i, j in lattice(dims, n)]
    sites += [(x, i * SPACING, j * SPACING) for x in rings() if x for i, j in lattice(dims, 1)]
    centers = np.array(sites, float).reshape(-1, 3)
    return centers, np.full(len(centers), WALL_RADIUS)


def corridor_world(
    rng: np.random.Generator, dims: int, world: WorldParams, k: int, hazards: bool
) -> list[Environment]:
    """One team world of ``k`` agents (see the module)."""
    return swap_world(rng, dims, world, k, hazards, walls)


def corridor(
    task: object, dims: int, world: WorldParams, rng: np.random.Generator
) -> list[Environment]:
    """The ``corridor`` generator: 40 team worlds of ``world.agents`` agents, flat
    (team-major); hazards if the task senses them. The walls are obstacles, so the
    task must sense obstacles."""
    return swap_generator(task, dims, world, rng, walls)
