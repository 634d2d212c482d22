"""The `passage` sensor of the fourth widening step (docs/multi-agent/widening-4.md):
the free space beside the agent, so that a composite can tell a passage (walls close
on both sides) from a wall (one side) and from the open.

A registered sensor (``fuzzyevo.world.sensors.register_sensor``): nothing in the
package changes, and while it is not registered every shipped task is as it was.
Its features, per side direction ``e`` of the agent's frame (2D: left ``l`` and
right ``-l``; 3D: those, up ``u`` and down ``-u``; ``l`` horizontal, ``u = f x l``):

    s = the least s >= 0 with |p + s e - c_j| = r_j + agent_radius, over obstacles j
        (0 if p is already within r_j + agent_radius of one; no hit: infinity)
    clearance = min(1, s / CLEARANCE_RANGE)

so ``s`` is the gap between the agent's surface and an obstacle's surface along
``e`` (not inflated by the sensing margin, unlike COLLISIONAVOIDANCE's ray).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from fuzzyevo.fuzzy.variables import Term, Variable
from fuzzyevo.world import sensors

#: Beyond this gap (in units of length) a side reads 1, open.
CLEARANCE_RANGE = 6.0

#: The terms, in units of length (the variable is normalized by CLEARANCE_RANGE): a
#: partition. TIGHT: within 0.5 of a surface, fading by 1; CLOSE: 1 to 4.5, the
#: sides of a passage; OPEN: from 5.5 on.
TERMS_IN_LENGTH = {
    "TIGHT": ((0.0, 1.0), (0.5, 1.0), (1.0, 0.0)),
    "CLOSE": ((0.5, 0.0), (1.0, 1.0), (4.5, 1.0), (5.5, 0.0)),
    "OPEN": ((4.5, 0.0), (5.5, 1.0), (CLEARANCE_RANGE, 1.0)),
}

SIDES = {2: ("left", "right"), 3: ("left", "right", "up", "down")}


def clearance_variable(side: str) -> Variable:
    """``clearance-SIDE`` over [0, 1] with the terms of :data:`TERMS_IN_LENGTH`."""
    terms = tuple(
        Term(name, tuple((x / CLEARANCE_RANGE, mu) for x, mu in points))
        for name, points in TERMS_IN_LENGTH.items()
    )
    return Variable(f"clearance-{side}", 0.0, 1.0, terms)


@numba.njit(inline="always")
def _gap(px, py, pz, ex, ey, ez, e, env, agent_radius):
    """The least gap ``s`` along the unit vector ``(ex, ey, ez)`` from ``p``, over the
    obstacles of environment ``e`` where they are at this step (see the module)."""
    nearest = math.inf
    for j in range(env.obstacle_count[e]):
        dx = env.obstacle_centers[e, j, 0] - px
        dy = env.obstacle_centers[e, j, 1] - py
        dz = env.obstacle_centers[e, j, 2] - pz
        reach = env.obstacle_radii[e, j] + agent_radius
        outside = dx * dx + dy * dy + dz * dz - reach * reach
        if outside <= 0.0:
            return 0.0
        along = dx * ex + dy * ey + dz * ez
        discriminant = along * along - outside
        if along > 0.0 and discriminant >= 0.0:
            s = along - math.sqrt(discriminant)
            if s < nearest:
                nearest = s
    return nearest


@numba.njit
def passage_clearances(state, first, three, agent, e, env, world):
    """Write clearance-left, -right (and in 3D -up, -down) to ``state[first:]``."""
    # left: horizontal, perpendicular to the heading (yaw grows to the left)
    lx, ly = -agent.sy, agent.cy
    r = world.agent_radius
    left = _gap(agent.px, agent.py, agent.pz, lx, ly, 0.0, e, env, r)
    right = _gap(agent.px, agent.py, agent.pz, -lx, -ly, 0.0, e, env, r)
    state[first] = min(1.0, left / CLEARANCE_RANGE)
    state[first + 1] = min(1.0, right / CLEARANCE_RANGE)
    if three:
        # up = forward x left = (-sp cy, -sp sy, cp)
        ux, uy, uz = -agent.sp * agent.cy, -agent.sp * agent.sy, agent.cp
        up = _gap(agent.px, agent.py, agent.pz, ux, uy, uz, e, env, r)
        down = _gap(agent.px, agent.py, agent.pz, -ux, -uy, -uz, e, env, r)
        state[first + 2] = min(1.0, up / CLEARANCE_RANGE)
        state[first + 3] = min(1.0, down / CLEARANCE_RANGE)


def passage_sensor() -> sensors.Sensor:
    """The sensor, to register (``sensors.REGISTRY.temporarily(s.name, s)``)."""
    features = {
        dims: tuple(
            sensors.Feature(f"clearance-{side}", clearance_variable(side)) for side in sides
        )
        for dims, sides in SIDES.items()
    }
    return sensors.Sensor("passage", features, passage_clearances)


def gap_by_hand(
    position: np.ndarray,
    direction: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    agent_radius: float,
) -> float:
    """The definition in plain Python, obstacle by obstacle (the tests' reference):
    the least root s >= 0 of |p + s e - c|^2 = (r + agent_radius)^2."""
    best = math.inf
    for center, radius in zip(centers, radii, strict=True):
        reach = float(radius) + agent_radius
        offset = np.asarray(position, float) - np.asarray(center, float)
        if float(offset @ offset) <= reach * reach:
            return 0.0
        # s^2 + 2 s (e . offset) + |offset|^2 - reach^2 = 0
        b = float(np.asarray(direction, float) @ offset)
        c = float(offset @ offset) - reach * reach
        roots = [-b - math.sqrt(b * b - c), -b + math.sqrt(b * b - c)] if b * b >= c else []
        best = min([best, *(s for s in roots if s >= 0.0)])
    return best
