"""ORCA, Optimal Reciprocal Collision Avoidance, in 2D: a non-learned multi-agent
navigation baseline (issue 23).

The algorithm is the one of van den Berg, Guy, Lin and Manocha, "Reciprocal n-body
collision avoidance" (ISRR 2009), as its authors' RVO2 library computes it
(``Agent::computeNewVelocity``, ``linearProgram1/2/3``). It is written here from the
algorithm, as plain numpy and Python, so that it is the reference against which a
compiled loop is checked later; the loops run over scalars (no vectorised tricks) so that
they read like the published algorithm and a numba port can follow them line by line.
One deliberate difference from RVO2: a 1D interval empty by rounding only counts as a
point (see :data:`~fuzzyevo.world.orca_linear_programs.EPSILON`), which RVO2 declares
infeasible. The linear programs are in :mod:`fuzzyevo.world.orca_linear_programs`.

Conventions
-----------
A *half-plane* (an ORCA line) is a point ``p`` and a unit direction ``d``; its admissible
velocities are those on the left of ``d``::

    { v : det(d, v - p) >= 0 },   det(a, b) = a_x b_y - a_y b_x

so ``det(d, p - v) > 0`` means that ``v`` violates it (RVO2's test). A set of ``n`` lines
is two ``(n, 2)`` float arrays, ``points`` and ``directions``.

Velocity obstacle of a neighbour B for agent A, with time horizon ``tau``: relative
position ``x = p_B - p_A``, relative velocity ``v = v_A - v_B``, combined radius
``R = r_A + r_B``::

    VO_tau = { v : exists t in (0, tau] with |v t - x| < R }

a cone with apex at the origin and legs tangent to the disc ``D(x, R)``, cut off near
the apex by the disc ``D(x / tau, R / tau)``. It is convex, so the half-plane tangent to
it at the boundary point ``v + u`` nearest to ``v`` excludes all of it. Agent A takes the
share ``alpha`` (the *responsibility*) of the change ``u``: its ORCA half-plane is the one
through ``v_A + alpha u`` whose normal ``n`` is the obstacle's outward normal at
``v + u`` (along ``u`` when ``v`` is inside the obstacle, against ``u`` when outside),
admitting ``{v_A' : (v_A' - (v_A + alpha u)) . n >= 0}``. With ``alpha = 1/2`` on both
sides, ``v_A' - v_B'`` lies outside ``VO_tau`` whenever each agent picks a velocity in its
own half-plane: that is the reciprocal guarantee.

The guarantee (collision-free motion over the next ``tau``, hence over each step
``dt <= tau``) holds under the paper's assumptions: holonomic agents that move exactly
with the velocity they chose (``p += v dt``, no acceleration limit, no noise), every
agent running the same algorithm on the same observed positions and velocities, and the
linear program being feasible (``linear_program_2`` succeeds). When it is infeasible
(a dense crowd, or a neighbour too close to avoid within ``max_speed``),
``linear_program_3`` returns the velocity that violates the worst constraint least, and
nothing is guaranteed. The argument is pairwise: two agents that saw each other (the
same positions and velocities, so that their ``u`` are exact opposites) and whose two
programs were both feasible do not collide during the step, whatever the others did.

ORCA promises no progress. Agents converging symmetrically can stop in a ring, each
one's optimum being velocity 0 (RVO2 does the same on the same input); RVO2's examples
perturb the preferred velocities slightly for that reason.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzyevo.world.orca_linear_programs import det, linear_program_2, linear_program_3

__all__ = [
    "orca_half_planes",
    "orca_step",
    "orca_velocity",
    "preferred_velocities",
]

FloatArray = NDArray[np.float64]


def orca_half_planes(
    position: ArrayLike,
    velocity: ArrayLike,
    neighbours_pos: ArrayLike,
    neighbours_vel: ArrayLike,
    radius: float,
    neighbour_radii: ArrayLike,
    time_horizon: float,
    time_step: float,
    responsibility: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """The ORCA half-plane of each neighbour, as ``(points, directions)``, ``(m, 2)``.

    For neighbour ``j``, with ``x = p_j - p``, ``v = velocity - v_j``, ``R = radius +
    r_j`` and ``alpha = responsibility[j]``:

    *Not colliding* (``|x| > R``). ``w = v - x / tau`` is the vector from the cut-off
    centre ``x / tau`` to ``v``.

    - If ``w . x < 0`` and ``(w . x)^2 > R^2 |w|^2``, the nearest boundary point is on the
      cut-off circle (``v`` is on the apex side, inside the angle the circle subtends):
      ``u = (R / tau - |w|) w_hat``, line direction ``(w_hat_y, -w_hat_x)`` (so the
      admissible side is ``+w_hat``, away from the centre).
    - Otherwise it is on a leg. With ``l = sqrt(|x|^2 - R^2)``, the left leg's direction
      is ``(x_x l - x_y R, x_x R + x_y l) / |x|^2`` (``x`` turned left by
      ``asin(R / |x|)``), the right leg's ``(x_x l + x_y R, -x_x R + x_y l) / |x|^2``;
      ``v`` projects on the left leg when ``det(x, w) > 0``. The line runs along the
      left leg, or against the right one (so that the admissible side is always the
      outside of the cone), and ``u = (v . d) d - v`` is the projection of ``v`` on it
      minus ``v``.

    *Colliding* (``|x| <= R``). No velocity avoids a collision that has already
    happened, so the cone is replaced by the disc of velocities that would still overlap
    after one step: ``w = v - x / dt``, ``u = (R / dt - |w|) w_hat``, the line tangent
    at ``w`` projected on the circle of radius ``R / dt``; this asks the pair to be apart
    by the end of the step.

    The line passes through ``velocity + alpha u``. ``alpha = 1/2`` is the reciprocal
    share (the neighbour runs ORCA too and takes the other half); ``alpha = 1`` is for a
    neighbour that does not avoid (a static obstacle, velocity 0): the agent takes the
    whole change.

    Degenerate cases the published code leaves undefined (a division by ``|w| = 0``) are
    given a direction: ``w = 0`` in the colliding case means ``v dt = x`` exactly; the
    relative velocity is then pushed straight away from the neighbour (``w_hat = -x /
    |x|``, opposite for the two agents of a pair, so the pair stays reciprocal), or
    along ``+x`` of the world frame if the centres coincide too.
    """
    p = np.asarray(position, dtype=np.float64)
    vel = np.asarray(velocity, dtype=np.float64)
    others = np.asarray(neighbours_pos, dtype=np.float64).reshape(-1, 2)
    others_vel = np.asarray(neighbours_vel, dtype=np.float64).reshape(-1, 2)
    m = others.shape[0]
    radii = np.broadcast_to(np.asarray(neighbour_radii, dtype=np.float64), (m,))
    share = np.broadcast_to(np.asarray(responsibility, dtype=np.float64), (m,))
    points = np.empty((m, 2), dtype=np.float64)
    directions = np.empty((m, 2), dtype=np.float64)
    inv_tau = 1.0 / time_horizon
    inv_dt = 1.0 / time_step
    vx, vy = float(vel[0]), float(vel[1])
    for j in range(m):
        xx = float(others[j, 0] - p[0])
        xy = float(others[j, 1] - p[1])
        rvx = vx - float(others_vel[j, 0])
        rvy = vy - float(others_vel[j, 1])
        dist_sq = xx * xx + xy * xy
        big_r = radius + float(radii[j])
        big_r_sq = big_r * big_r
        if dist_sq > big_r_sq:
            wx = rvx - inv_tau * xx
            wy = rvy - inv_tau * xy
            w_len_sq = wx * wx + wy * wy
            dot = wx * xx + wy * xy
            if dot < 0.0 and dot * dot > big_r_sq * w_len_sq:
                # Nearest boundary point on the cut-off circle (w_len > 0: dot < 0).
                w_len = math.sqrt(w_len_sq)
                ux_hat, uy_hat = wx / w_len, wy / w_len
                dx, dy = uy_hat, -ux_hat
                scale = big_r * inv_tau - w_len
                ux, uy = scale * ux_hat, scale * uy_hat
            else:
                leg = math.sqrt(dist_sq - big_r_sq)
                if det(xx, xy, wx, wy) > 0.0:
                    dx = (xx * leg - xy * big_r) / dist_sq
                    dy = (xx * big_r + xy * leg) / dist_sq
                else:
                    dx = -(xx * leg + xy * big_r) / dist_sq
                    dy = -(-xx * big_r + xy * leg) / dist_sq
                along = rvx * dx + rvy * dy
                ux, uy = along * dx - rvx, along * dy - rvy
        else:
            wx = rvx - inv_dt * xx
            wy = rvy - inv_dt * xy
            w_len = math.sqrt(wx * wx + wy * wy)
            if w_len > 0.0:
                ux_hat, uy_hat = wx / w_len, wy / w_len
            elif dist_sq > 0.0:
                d = math.sqrt(dist_sq)
                ux_hat, uy_hat = -xx / d, -xy / d
            else:
                ux_hat, uy_hat = 1.0, 0.0
            dx, dy = uy_hat, -ux_hat
            scale = big_r * inv_dt - w_len
            ux, uy = scale * ux_hat, scale * uy_hat
        alpha = float(share[j])
        points[j, 0] = vx + alpha * ux
        points[j, 1] = vy + alpha * uy
        directions[j, 0] = dx
        directions[j, 1] = dy
    return points, directions


def _orca_velocity(
    position: ArrayLike,
    velocity: ArrayLike,
    preferred: ArrayLike,
    neighbours_pos: ArrayLike,
    neighbours_vel: ArrayLike,
    radius: float,
    neighbour_radii: ArrayLike,
    max_speed: float,
    time_horizon: float,
    time_step: float,
    responsibility: ArrayLike,
) -> tuple[FloatArray, bool]:
    """:func:`orca_velocity`, and whether its 2D program was feasible."""
    share = np.asarray(responsibility, dtype=np.float64)
    others = np.asarray(neighbours_pos, dtype=np.float64).reshape(-1, 2)
    m = others.shape[0]
    share = np.broadcast_to(share, (m,))
    radii = np.broadcast_to(np.asarray(neighbour_radii, dtype=np.float64), (m,))
    others_vel = np.asarray(neighbours_vel, dtype=np.float64).reshape(-1, 2)
    # Hard (non-reciprocal) neighbours first, each group in the order given.
    order = np.argsort(share < 1.0, kind="stable")
    n_hard = int(np.count_nonzero(share >= 1.0))
    points, directions = orca_half_planes(
        position,
        velocity,
        others[order],
        others_vel[order],
        radius,
        radii[order],
        time_horizon,
        time_step,
        share[order],
    )
    pref = np.asarray(preferred, dtype=np.float64)
    result, fail = linear_program_2(points, directions, max_speed, pref)
    if fail < m:
        # fail < n_hard: the hard lines alone are infeasible (lines are met in order).
        hard = n_hard if fail >= n_hard else 0
        result = linear_program_3(points, directions, hard, fail, max_speed, result)
    return result, fail == m


def orca_velocity(
    position: ArrayLike,
    velocity: ArrayLike,
    preferred: ArrayLike,
    neighbours_pos: ArrayLike,
    neighbours_vel: ArrayLike,
    radius: float,
    neighbour_radii: ArrayLike,
    max_speed: float,
    time_horizon: float,
    time_step: float,
    responsibility: ArrayLike,
) -> FloatArray:
    """One agent's ORCA velocity: the admissible velocity nearest to ``preferred``.

    The half-planes of :func:`orca_half_planes` (one per neighbour), the speed disc
    ``|v| <= max_speed``, then ``linear_program_2`` toward ``preferred``; if that is
    infeasible, ``linear_program_3`` (the least worst violation).

    ``responsibility[j]`` is 0.5 for a reciprocal agent (it runs ORCA too) and 1.0 for a
    static obstacle. Static circular obstacles are non-reciprocal neighbours: velocity 0,
    their own radius, and full responsibility (RVO2 models obstacles as polygons with
    their own half-planes; a circle as an agent that does not move is the usual
    simplification, and ``time_horizon`` serves for them as well). Neighbours with
    responsibility ``>= 1`` (they do not avoid) are put first and kept as hard
    constraints in ``linear_program_3``, as RVO2 keeps its obstacle lines: the crowd's
    violations then fall on the agent pairs, never on a wall. If those hard lines alone
    have no common velocity in the disc (the agent already overlaps an obstacle it cannot
    leave within one step at ``max_speed``), every line is treated as soft instead, so
    the agent still gets the least worst velocity rather than an arbitrary one.
    """
    return _orca_velocity(
        position,
        velocity,
        preferred,
        neighbours_pos,
        neighbours_vel,
        radius,
        neighbour_radii,
        max_speed,
        time_horizon,
        time_step,
        responsibility,
    )[0]


def preferred_velocities(
    positions: ArrayLike, goals: ArrayLike, max_speed: float, time_step: float
) -> FloatArray:
    """Straight to the goal at ``max_speed``; within one step of it, the velocity that
    lands on it, ``(goal - p) / dt``, so that an agent stops at its goal instead of
    oscillating around it."""
    to_goal = np.asarray(goals, dtype=np.float64) - np.asarray(positions, dtype=np.float64)
    dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
    far = dist > max_speed * time_step
    safe = np.where(dist > 0.0, dist, 1.0)
    return np.where(far, to_goal / safe * max_speed, to_goal / time_step)


def orca_step(
    positions: ArrayLike,
    velocities: ArrayLike,
    goals: ArrayLike,
    radius: float | ArrayLike,
    max_speed: float,
    time_horizon: float,
    time_step: float,
    *,
    neighbour_distance: float = math.inf,
    max_neighbours: int | None = None,
    obstacle_positions: ArrayLike | None = None,
    obstacle_radii: ArrayLike | None = None,
    preferred: ArrayLike | None = None,
    feasible: NDArray[np.bool_] | None = None,
) -> FloatArray:
    """New velocities, ``(n, 2)``, for a team of holonomic agents, all computed from the
    same current state (as RVO2's ``doStep`` does before it moves anyone).

    Each agent's preferred velocity is :func:`preferred_velocities`; its neighbours are
    the other agents closer than ``neighbour_distance`` (centre to centre), nearest first
    (ties by index), at most ``max_neighbours`` of them, each with responsibility 1/2,
    and the static circular obstacles whose surface is closer than
    ``neighbour_distance``, with responsibility 1. The caller moves the agents,
    ``p += v dt``.

    ``radius`` is one radius for all or one per agent. ``preferred``, if given, replaces
    the preferred velocities (``(n, 2)``; e.g. perturbed ones, as RVO2's examples perturb
    theirs to leave a symmetric deadlock). ``feasible``, if given, an ``(n,)`` bool
    array, is filled with whether each agent's 2D program was feasible: the guarantee
    covers a pair only when both of theirs were (see the module docstring).
    """
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    vel = np.asarray(velocities, dtype=np.float64).reshape(-1, 2)
    n = pos.shape[0]
    radii = np.broadcast_to(np.asarray(radius, dtype=np.float64), (n,))
    if preferred is None:
        pref = preferred_velocities(pos, goals, max_speed, time_step)
    else:
        pref = np.asarray(preferred, dtype=np.float64).reshape(n, 2)
    if obstacle_positions is None:
        obs = np.zeros((0, 2))
        obs_r = np.zeros(0)
    else:
        obs = np.asarray(obstacle_positions, dtype=np.float64).reshape(-1, 2)
        obs_r = np.broadcast_to(
            np.asarray(0.0 if obstacle_radii is None else obstacle_radii, dtype=np.float64),
            (obs.shape[0],),
        )
    out = np.empty((n, 2), dtype=np.float64)
    range_sq = neighbour_distance * neighbour_distance
    for i in range(n):
        dist_sq = np.sum((pos - pos[i]) ** 2, axis=1)
        candidates = np.flatnonzero((dist_sq < range_sq) & (np.arange(n) != i))
        near = candidates[np.argsort(dist_sq[candidates], kind="stable")]
        if max_neighbours is not None:
            near = near[:max_neighbours]
        obs_gap = np.sqrt(np.sum((obs - pos[i]) ** 2, axis=1)) - obs_r
        seen = np.flatnonzero(obs_gap < neighbour_distance)
        out[i], ok = _orca_velocity(
            pos[i],
            vel[i],
            pref[i],
            np.concatenate([pos[near], obs[seen]]),
            np.concatenate([vel[near], np.zeros((seen.size, 2))]),
            float(radii[i]),
            np.concatenate([radii[near], obs_r[seen]]),
            max_speed,
            time_horizon,
            time_step,
            np.concatenate([np.full(near.size, 0.5), np.ones(seen.size)]),
        )
        if feasible is not None:
            feasible[i] = ok
    return out
