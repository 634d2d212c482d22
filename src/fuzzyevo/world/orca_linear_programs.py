"""The linear programs of ORCA (:mod:`fuzzyevo.world.orca`), as RVO2 solves them
(``linearProgram1/2/3``): the velocity nearest the preferred one inside every
half-plane and the speed disc, and when there is none, the one that violates the worst
half-plane least. Half-planes follow :mod:`fuzzyevo.world.orca`'s convention: a point
``p`` and a unit direction ``d``, admitting ``{ v : det(d, v - p) >= 0 }``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["EPSILON", "det", "linear_program_2", "linear_program_3"]

FloatArray = NDArray[np.float64]

# Two unit directions whose determinant is at most this are treated as parallel. RVO2
# uses 1e-5 in single precision; in double precision the intersection parameter of two
# lines stays finite and accurate far closer to parallel, so a much smaller bound. It is
# also the rounding allowed, in velocity units, before a 1D interval counts as empty
# (RVO2 allows none): an admissible set that is a single point (lines through one
# point) is then found, not declared infeasible by a 1e-16 difference.
EPSILON = 1e-12


def det(ax: float, ay: float, bx: float, by: float) -> float:
    """``det(a, b) = a_x b_y - a_y b_x``: positive when ``b`` is to the left of ``a``."""
    return ax * by - ay * bx


def _linear_program_1(
    points: FloatArray,
    directions: FloatArray,
    line_no: int,
    radius: float,
    opt_x: float,
    opt_y: float,
    direction_opt: bool,
) -> tuple[bool, float, float]:
    """The optimum on line ``line_no`` subject to lines ``0 .. line_no - 1`` and the
    disc ``|v| <= radius``: ``(feasible, x, y)``.

    On the line ``v(t) = p + t d``; the disc leaves ``t`` in
    ``[-p.d - sqrt(D), -p.d + sqrt(D)]`` with ``D = (p.d)^2 + radius^2 - |p|^2`` (no
    point if ``D < 0``). Each earlier line ``i`` asks ``det(d_i, p - p_i) + t det(d_i, d)
    >= 0``: with ``den = det(d, d_i)`` and ``num = det(d_i, p - p_i)`` that is ``t <= num
    / den`` when ``den > 0`` and ``t >= num / den`` when ``den < 0``; a parallel line
    (``|den| <= EPSILON``) either admits the whole line (``num >= 0``) or none of it.

    The optimum is the ``t`` nearest to the projection of ``opt`` on the line, or, with
    ``direction_opt`` (``opt`` a unit direction to go furthest along), the end of the
    interval that lies furthest along ``opt``.
    """
    px, py = float(points[line_no, 0]), float(points[line_no, 1])
    dx, dy = float(directions[line_no, 0]), float(directions[line_no, 1])
    dot = px * dx + py * dy
    discriminant = dot * dot + radius * radius - (px * px + py * py)
    if discriminant < 0.0:
        # The speed disc does not reach this line at all.
        return False, 0.0, 0.0
    sqrt_disc = math.sqrt(discriminant)
    t_left = -dot - sqrt_disc
    t_right = -dot + sqrt_disc
    for i in range(line_no):
        dix, diy = float(directions[i, 0]), float(directions[i, 1])
        denominator = det(dx, dy, dix, diy)
        numerator = det(dix, diy, px - float(points[i, 0]), py - float(points[i, 1]))
        if abs(denominator) <= EPSILON:
            if numerator < -EPSILON:
                # Parallel, and line line_no lies wholly outside line i.
                return False, 0.0, 0.0
            continue
        t = numerator / denominator
        if denominator >= 0.0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right + EPSILON:
            return False, 0.0, 0.0
    if t_left > t_right:
        # Empty by rounding only: several lines through one point (common in ORCA: after
        # a step on the boundaries, every u is ~0 and every line passes through the
        # agent's velocity). RVO2 would call this infeasible; the point is the answer.
        t_left = t_right = 0.5 * (t_left + t_right)
    if direction_opt:
        t = t_right if opt_x * dx + opt_y * dy > 0.0 else t_left
    else:
        t = dx * (opt_x - px) + dy * (opt_y - py)
        t = min(max(t, t_left), t_right)
    return True, px + t * dx, py + t * dy


def _linear_program_2(
    points: FloatArray,
    directions: FloatArray,
    n: int,
    radius: float,
    opt_x: float,
    opt_y: float,
    direction_opt: bool,
) -> tuple[float, float, int]:
    """``linear_program_2`` over the first ``n`` lines, on scalars: ``(x, y, fail)``."""
    if direction_opt:
        # opt is a unit direction: start at the disc's furthest point along it.
        rx, ry = opt_x * radius, opt_y * radius
    else:
        norm_sq = opt_x * opt_x + opt_y * opt_y
        if norm_sq > radius * radius:
            norm = math.sqrt(norm_sq)
            rx, ry = opt_x / norm * radius, opt_y / norm * radius
        else:
            rx, ry = opt_x, opt_y
    for i in range(n):
        violation = det(
            float(directions[i, 0]),
            float(directions[i, 1]),
            float(points[i, 0]) - rx,
            float(points[i, 1]) - ry,
        )
        if violation > 0.0:
            # The optimum so far violates line i, so the new optimum lies on line i.
            ok, x, y = _linear_program_1(points, directions, i, radius, opt_x, opt_y, direction_opt)
            if not ok:
                return rx, ry, i
            rx, ry = x, y
    return rx, ry, n


def linear_program_2(
    points: ArrayLike,
    directions: ArrayLike,
    radius: float,
    optimum: ArrayLike,
    direction_opt: bool = False,
) -> tuple[FloatArray, int]:
    """The velocity in every half-plane and in ``|v| <= radius`` nearest to ``optimum``.

    Seidel-style incremental 2D linear programming, in the given line order (RVO2's
    ``linearProgram2``): start from ``optimum`` clipped to the disc; whenever the current
    result violates line ``i``, the new optimum lies on line ``i``, found by the 1D
    program on it against lines ``0 .. i-1`` and the disc. Minimising ``|v - optimum|``
    over a convex set has one answer, so when the program is feasible the result does not
    depend on the order.

    With ``direction_opt``, ``optimum`` is a unit direction and the result is the
    admissible point furthest along it (used by ``linear_program_3``).

    Returns ``(velocity, fail)``: ``fail == len(points)`` when every line was met;
    otherwise lines ``0 .. fail`` have no common point in the disc, and ``velocity`` is
    the optimum over lines ``0 .. fail - 1``.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    dirs = np.asarray(directions, dtype=np.float64).reshape(-1, 2)
    opt = np.asarray(optimum, dtype=np.float64)
    x, y, fail = _linear_program_2(
        pts, dirs, pts.shape[0], radius, float(opt[0]), float(opt[1]), direction_opt
    )
    return np.array([x, y]), fail


def linear_program_3(
    points: ArrayLike,
    directions: ArrayLike,
    n_hard: int,
    begin_line: int,
    radius: float,
    velocity: ArrayLike,
) -> FloatArray:
    """When ``linear_program_2`` fails: the velocity in ``|v| <= radius`` that minimises
    the largest violation ``max_i det(d_i, p_i - v)`` of the soft lines ``n_hard ..``,
    keeping the first ``n_hard`` lines as hard constraints (RVO2's ``linearProgram3``).

    It is a 3D linear program (``v`` and the violation ``s``) solved incrementally from
    ``begin_line`` (the line ``linear_program_2`` failed on; ``velocity`` is its partial
    result, which meets the lines before it). Whenever line ``i`` is violated by more than
    the current ``s``, the new optimum has line ``i`` violated by exactly ``s``, i.e. it
    lies where ``i`` and each earlier soft line ``j`` are violated equally: on the
    bisector through their intersection with direction ``normalize(d_j - d_i)`` (for
    antiparallel lines, the mid-line through ``(p_i + p_j) / 2``; parallel ones in the
    same direction add nothing, since ``i`` is then the stricter). A 2D program over
    those bisectors (and the hard lines) going as far as possible along ``i``'s inward
    normal ``(-d_i_y, d_i_x)`` finds it. If rounding makes that program fail, the
    previous result is kept, as RVO2 does.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    dirs = np.asarray(directions, dtype=np.float64).reshape(-1, 2)
    n = pts.shape[0]
    v = np.asarray(velocity, dtype=np.float64)
    rx, ry = float(v[0]), float(v[1])
    proj_points = np.empty((n, 2), dtype=np.float64)
    proj_dirs = np.empty((n, 2), dtype=np.float64)
    proj_points[:n_hard] = pts[:n_hard]
    proj_dirs[:n_hard] = dirs[:n_hard]
    distance = 0.0
    for i in range(begin_line, n):
        dix, diy = float(dirs[i, 0]), float(dirs[i, 1])
        pix, piy = float(pts[i, 0]), float(pts[i, 1])
        if det(dix, diy, pix - rx, piy - ry) <= distance:
            continue
        count = n_hard
        for j in range(n_hard, i):
            djx, djy = float(dirs[j, 0]), float(dirs[j, 1])
            pjx, pjy = float(pts[j, 0]), float(pts[j, 1])
            determinant = det(dix, diy, djx, djy)
            if abs(determinant) <= EPSILON:
                if dix * djx + diy * djy > 0.0:
                    continue
                qx, qy = 0.5 * (pix + pjx), 0.5 * (piy + pjy)
            else:
                t = det(djx, djy, pix - pjx, piy - pjy) / determinant
                qx, qy = pix + t * dix, piy + t * diy
            bx, by = djx - dix, djy - diy
            b_len = math.sqrt(bx * bx + by * by)
            proj_points[count, 0] = qx
            proj_points[count, 1] = qy
            proj_dirs[count, 0] = bx / b_len
            proj_dirs[count, 1] = by / b_len
            count += 1
        x, y, fail = _linear_program_2(proj_points, proj_dirs, count, radius, -diy, dix, True)
        if fail >= count:
            rx, ry = x, y
        distance = det(dix, diy, pix - rx, piy - ry)
    return np.array([rx, ry])
