"""ORCA (fuzzyevo.world.orca) against its geometry, its linear programs against brute
force, the circle scenario against the published guarantee, and one step against RVO2
itself (the ``pyrvo`` bindings, skipped when they are not installed).

The guarantee tested is the paper's, pairwise: two agents that see each other, are not
overlapping, and whose 2D programs are both feasible are not closer than the sum of
their radii after the step. When a program is infeasible (``linear_program_3``), nothing
is promised, and RVO2 lets agents overlap on the same inputs (see the circle test)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzyevo.world.orca import (
    orca_half_planes,
    orca_step,
    orca_velocity,
    preferred_velocities,
)
from fuzzyevo.world.orca_linear_programs import linear_program_2, linear_program_3

TAU = 30.0  # time horizon, in steps of dt = 1
DT = 1.0
VMAX = 0.19
R = 0.5


def closest_approach(x: np.ndarray, w: np.ndarray, horizon: float) -> float:
    """min over t in [0, horizon] of |x - w t|: how near B (relative position x) comes
    when A moves with relative velocity w."""
    ww = float(w @ w)
    t = 0.0 if ww == 0.0 else min(max(float(x @ w) / ww, 0.0), horizon)
    return float(np.linalg.norm(x - w * t))


def violations(points: np.ndarray, directions: np.ndarray, v: np.ndarray) -> np.ndarray:
    """det(d, p - v) for each line (positive: v violates it); v is (2,) or (k, 2)."""
    v = np.atleast_2d(v)
    px, py = points[None, :, 0], points[None, :, 1]
    dx, dy = directions[None, :, 0], directions[None, :, 1]
    return dx * (py - v[:, None, 1]) - dy * (px - v[:, None, 0])


def disc_grid(radius: float, h: float) -> np.ndarray:
    """The points of a square grid of spacing h inside the disc |v| <= radius."""
    axis = np.arange(-radius, radius + h / 2, h)
    gx, gy = np.meshgrid(axis, axis)
    grid = np.c_[gx.ravel(), gy.ravel()]
    return grid[np.hypot(grid[:, 0], grid[:, 1]) <= radius]


def random_lines(rng: np.random.Generator, n: int, spread: float):
    """n lines with random unit directions through random points of the square
    [-spread, spread]^2."""
    angles = rng.uniform(0.0, 2.0 * math.pi, n)
    directions = np.c_[np.cos(angles), np.sin(angles)]
    points = rng.uniform(-spread, spread, (n, 2))
    return points, directions


def feasible_lines(rng: np.random.Generator, n: int, radius: float, margin: float):
    """n lines that all admit a ball of radius ``margin`` around a point well inside the
    disc, so the program is feasible and its region is not a sliver."""
    centre = rng.uniform(-0.5, 0.5, 2) * radius
    angles = rng.uniform(0.0, 2.0 * math.pi, n)
    directions = np.c_[np.cos(angles), np.sin(angles)]
    normals = np.c_[-directions[:, 1], directions[:, 0]]  # the admissible side
    offsets = rng.uniform(margin, 0.8 * radius, n)
    points = centre - offsets[:, None] * normals
    return points, directions


def tight_lines(rng: np.random.Generator, n: int):
    """n lines that shut out a small disc around c, |c| < 0.5, of radius about rho
    (each admits only the far side of a tangent to it): infeasible whenever their
    normals surround c, with a least worst violation of the order of rho, 0.001 to 0.05,
    the scale at which a fallback that stops short of the optimum would show."""
    centre = rng.uniform(-0.35, 0.35, 2)
    rho = float(rng.uniform(0.001, 0.05))
    angles = rng.uniform(0.0, 2.0 * math.pi, n)
    normals = np.c_[np.cos(angles), np.sin(angles)]
    directions = np.c_[normals[:, 1], -normals[:, 0]]  # so that n is on the left
    # tangent to slightly different circles, so that not every bisector passes
    # through the centre (that degenerate case is kept by half of the draws)
    wobble = rng.uniform(0.5, 1.5, (n, 1)) if rng.random() < 0.5 else np.ones((n, 1))
    return centre + rho * wobble * normals, directions


# scipy's LP (HiGHS) meets its constraints to about 1e-7, so its optimum is that good
LP_TOL = 1e-7


def minimax_by_linprog(points, directions, n_hard, radius, sides=1000):
    """min over |v| <= radius of the largest violation of lines n_hard.. (the first
    n_hard met), by scipy's LP over (v_x, v_y, s) with the disc replaced by a regular
    polygon: the one around the disc (inradius ``radius``) gives a lower bound, the one
    inside it (circumradius ``radius``) an upper bound; they differ by about
    radius (pi / sides)^2 / 2, 5e-6 here. Returns (lower, upper)."""
    from scipy.optimize import linprog

    # det(d, p - v) <= s  <=>  d_y v_x - d_x v_y - s <= d_y p_x - d_x p_y (s = 0: hard)
    soft = (np.arange(len(points)) >= n_hard).astype(float)
    a_lines = np.c_[directions[:, 1], -directions[:, 0], -soft]
    b_lines = directions[:, 1] * points[:, 0] - directions[:, 0] * points[:, 1]
    angles = 2.0 * math.pi * np.arange(sides) / sides
    a_disc = np.c_[np.cos(angles), np.sin(angles), np.zeros(sides)]
    bounds = []
    for inradius in (radius, radius * math.cos(math.pi / sides)):
        res = linprog(
            [0.0, 0.0, 1.0],
            A_ub=np.r_[a_lines, a_disc],
            b_ub=np.r_[b_lines, np.full(sides, inradius)],
            bounds=[(None, None)] * 3,
            method="highs",
        )
        assert res.status == 0
        bounds.append(float(res.fun))
    return bounds[0], bounds[1]


def infeasible_draw(rng: np.random.Generator, draw):
    """Lines from ``draw()`` until the unit-disc program on them is infeasible, with the
    partial result and the line it failed on."""
    for _ in range(1000):
        points, directions = draw()
        v, fail = linear_program_2(points, directions, 1.0, rng.uniform(-1.0, 1.0, 2))
        if fail < len(points):
            return points, directions, v, fail
    raise AssertionError("no infeasible draw")


# -- the half-planes --------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(20))
def test_half_plane_excludes_the_truncated_velocity_obstacle(seed):
    """With full responsibility, the boundary point v + u lies on the boundary of
    VO_tau (its closest approach is exactly R within tau), and no velocity on the
    admissible side brings the pair closer than R within tau (VO_tau is convex)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-4.0, 4.0, 2)
    while np.linalg.norm(x) <= 1.2:
        x = rng.uniform(-4.0, 4.0, 2)
    v_self, v_other = rng.uniform(-0.3, 0.3, (2, 2))
    tau = float(rng.uniform(2.0, 40.0))
    points, directions = orca_half_planes(
        [0.0, 0.0], v_self, [x], [v_other], 0.5, [0.5], tau, DT, [1.0]
    )
    boundary = points[0] - v_other  # relative velocity at the line's point
    assert closest_approach(x, boundary, tau) == pytest.approx(1.0, abs=1e-9)
    samples = rng.uniform(-1.0, 1.0, (4000, 2))
    admissible = samples[violations(points, directions, samples)[:, 0] <= 0.0]
    for v in admissible:
        assert closest_approach(x, v - v_other, tau) >= 1.0 - 1e-9


@pytest.mark.parametrize("seed", range(20))
def test_half_plane_when_overlapping_asks_to_be_apart_after_one_step(seed):
    """Already overlapping (|x| <= R): with full responsibility the line's point, as a
    relative velocity, ends the step exactly touching (|x - v dt| = R), and every
    admissible velocity ends it at least R apart."""
    rng = np.random.default_rng(500 + seed)
    x = rng.uniform(-1.0, 1.0, 2)
    while not 0.05 < np.linalg.norm(x) < 1.0:
        x = rng.uniform(-1.0, 1.0, 2)
    v_self, v_other = rng.uniform(-0.3, 0.3, (2, 2))
    dt = float(rng.uniform(0.5, 2.0))
    points, directions = orca_half_planes(
        [0.0, 0.0], v_self, [x], [v_other], 0.5, [0.5], TAU, dt, [1.0]
    )
    boundary = points[0] - v_other
    assert np.linalg.norm(x - boundary * dt) == pytest.approx(1.0, abs=1e-9)
    samples = rng.uniform(-2.0, 2.0, (4000, 2))
    admissible = samples[violations(points, directions, samples)[:, 0] <= 0.0]
    for v in admissible:
        assert np.linalg.norm(x - (v - v_other) * dt) >= 1.0 - 1e-9


def test_half_planes_of_a_pair_are_mirror_images():
    """Agent A's change u and agent B's are exact opposites (the inputs are negated, and
    every operation is odd in them), so each takes half of the same avoidance."""
    pa, pb = np.array([-0.3, 0.2]), np.array([1.4, -0.9])
    va, vb = np.array([0.15, -0.05]), np.array([-0.1, 0.12])
    pts_a, dirs_a = orca_half_planes(pa, va, [pb], [vb], R, [R], TAU, DT, [0.5])
    pts_b, dirs_b = orca_half_planes(pb, vb, [pa], [va], R, [R], TAU, DT, [0.5])
    u_a = 2.0 * (pts_a[0] - va)
    u_b = 2.0 * (pts_b[0] - vb)
    np.testing.assert_array_equal(u_a, -u_b)
    np.testing.assert_array_equal(dirs_a, -dirs_b)


def test_static_obstacle_takes_the_whole_change():
    """Responsibility 1 moves the line to v + u, 1/2 to v + u / 2: same direction."""
    args = ([0.0, 0.0], [0.19, 0.0], [[3.0, 0.2]], [[0.0, 0.0]], R, [1.0], TAU, DT)
    full, d_full = orca_half_planes(*args, [1.0])
    half, d_half = orca_half_planes(*args, [0.5])
    np.testing.assert_array_equal(d_full, d_half)
    np.testing.assert_allclose(full[0] - [0.19, 0.0], 2.0 * (half[0] - [0.19, 0.0]), atol=1e-15)


# -- one agent ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("preferred", "expected"),
    [((0.1, -0.05), (0.1, -0.05)), ((3.0, 4.0), (0.6, 0.8)), ((0.0, 0.0), (0.0, 0.0))],
)
def test_no_neighbours_gets_the_preferred_velocity_capped(preferred, expected):
    v = orca_velocity(
        [2.0, 3.0], [0.3, 0.3], preferred, np.zeros((0, 2)), np.zeros((0, 2)), R, [], 1.0,
        TAU, DT, [],
    )  # fmt: skip
    np.testing.assert_allclose(v, expected, rtol=1e-15, atol=1e-15)


def test_head_on_pair_sidesteps_reciprocally():
    """Two agents on one line, heading at each other at full speed: both turn (the
    same way round, opposite velocities by symmetry), neither exceeds max speed, and
    the new relative velocity just clears the pair over the horizon: each took half of
    the change, so together they reach the velocity obstacle's boundary exactly."""
    pa, pb = np.array([-3.0, 0.0]), np.array([3.0, 0.0])
    va, vb = np.array([VMAX, 0.0]), np.array([-VMAX, 0.0])
    new_a = orca_velocity(pa, va, va, [pb], [vb], R, [R], VMAX, TAU, DT, [0.5])
    new_b = orca_velocity(pb, vb, vb, [pa], [va], R, [R], VMAX, TAU, DT, [0.5])
    np.testing.assert_array_equal(new_a, -new_b)
    # orca_step gives each agent of the team the same, with responsibility 1/2 each
    goals = np.array([[6.0, 0.0], [-6.0, 0.0]])  # beyond each other: preferred = current
    team = orca_step([pa, pb], [va, vb], goals, R, VMAX, TAU, DT)
    np.testing.assert_array_equal(team, [new_a, new_b])
    assert abs(new_a[1]) > 0.01  # a real sidestep, not a brake alone
    assert np.linalg.norm(new_a) <= VMAX + 1e-12
    assert closest_approach(pb - pa, new_a - new_b, TAU) == pytest.approx(2 * R, abs=1e-9)


def test_head_on_pair_passes_and_arrives():
    """From rest, a little off one line: they pass each other, never closer than 2R,
    and stop on their goals."""
    positions = np.array([[-6.0, 0.05], [6.0, -0.05]])
    goals = np.array([[6.0, 0.0], [-6.0, 0.0]])
    velocities = np.zeros((2, 2))
    for _ in range(200):
        velocities = orca_step(positions, velocities, goals, R, VMAX, TAU, DT)
        positions = positions + velocities * DT
        assert np.linalg.norm(positions[0] - positions[1]) >= 2 * R - 1e-9
    np.testing.assert_allclose(positions, goals, atol=1e-9)


def test_exactly_collinear_pair_from_rest_stops_face_to_face():
    """Exactly on one line and from rest, nothing breaks the symmetry: each one's
    change u is along the line, so both brake and stop touching (ORCA promises safety,
    not progress; RVO2 does the same)."""
    positions = np.array([[-6.0, 0.0], [6.0, 0.0]])
    goals = positions[::-1].copy()
    velocities = np.zeros((2, 2))
    for _ in range(400):
        velocities = orca_step(positions, velocities, goals, R, VMAX, TAU, DT)
        positions = positions + velocities * DT
        assert np.linalg.norm(positions[0] - positions[1]) >= 2 * R - 1e-9
    np.testing.assert_array_equal(positions[:, 1], [0.0, 0.0])
    assert np.linalg.norm(positions[0] - positions[1]) < 2 * R + 1e-3


def test_overlapping_pair_is_apart_after_one_step():
    """Already overlapping (distance 0.8 < 1): the time-step cut-off asks the pair to be
    apart by the end of the step, which is feasible here."""
    pa, pb = np.array([0.0, 0.0]), np.array([0.8, 0.1])
    va, vb = np.array([0.05, 0.0]), np.array([-0.05, 0.0])
    new_a = orca_velocity(pa, va, va, [pb], [vb], R, [R], VMAX, TAU, DT, [0.5])
    new_b = orca_velocity(pb, vb, vb, [pa], [va], R, [R], VMAX, TAU, DT, [0.5])
    after = (pb + new_b * DT) - (pa + new_a * DT)
    assert np.linalg.norm(after) >= 2 * R - 1e-9


def test_agent_goes_round_a_static_obstacle():
    """A circular obstacle (radius 1) straight in the way: the agent never touches it
    and still reaches its goal behind it."""
    position = np.array([[-8.0, 0.01]])
    goal = np.array([[8.0, 0.0]])
    velocity = np.zeros((1, 2))
    obstacle, obstacle_r = np.array([[0.0, 0.0]]), np.array([1.0])
    feasible = np.zeros(1, dtype=bool)
    for _ in range(400):
        velocity = orca_step(
            position, velocity, goal, R, VMAX, TAU, DT,
            obstacle_positions=obstacle, obstacle_radii=obstacle_r, feasible=feasible,
        )  # fmt: skip
        assert feasible.all()
        position = position + velocity * DT
        assert np.linalg.norm(position[0] - obstacle[0]) >= R + 1.0 - 1e-9
    np.testing.assert_allclose(position, goal, atol=1e-9)


# -- the linear programs -----------------------------------------------------------------


@pytest.mark.parametrize("seed", range(30))
def test_linear_program_2_meets_every_line_when_feasible(seed):
    rng = np.random.default_rng(seed)
    radius = float(rng.uniform(0.2, 2.0))
    points, directions = feasible_lines(rng, int(rng.integers(1, 25)), radius, 1e-3)
    preferred = rng.uniform(-2.0, 2.0, 2) * radius
    v, fail = linear_program_2(points, directions, radius, preferred)
    assert fail == len(points)
    assert violations(points, directions, v).max() <= 1e-9
    assert np.linalg.norm(v) <= radius + 1e-12


@pytest.mark.parametrize("seed", range(25))
def test_linear_program_2_agrees_with_brute_force(seed):
    """Dense sampling of the disc (spacing h), keeping the feasible samples: none is
    nearer the preferred velocity p than the program's v (to 1e-9), every one satisfies
    the projection's optimality condition (x - v) . (p - v) <= 0, and the best sample is
    within the sampling resolution of v's distance to p (it may lie further from v
    itself, along a boundary nearly tangent to the circle around p through v)."""
    rng = np.random.default_rng(1000 + seed)
    radius = 1.0
    h = 0.004
    points, directions = feasible_lines(rng, int(rng.integers(2, 12)), radius, 0.1)
    preferred = rng.uniform(-1.6, 1.6, 2)
    v, fail = linear_program_2(points, directions, radius, preferred)
    assert fail == len(points)
    grid = disc_grid(radius, h)
    inside = grid[violations(points, directions, grid).max(axis=1) <= 0.0]
    gaps = np.linalg.norm(inside - preferred, axis=1)
    assert np.linalg.norm(v - preferred) <= gaps.min() + 1e-9
    assert ((inside - v) @ (preferred - v)).max() <= 1e-9
    assert gaps.min() - np.linalg.norm(v - preferred) <= 2 * h


@pytest.mark.parametrize("tight", [False, True])
@pytest.mark.parametrize("seed", range(25))
def test_linear_program_3_minimises_the_worst_violation(seed, tight):
    """Infeasible programs: the fallback's largest violation is no more than any disc
    sample's (to 1e-9), and no more than h below the best sample's (the largest
    violation is 1-Lipschitz in v, and some sample is within h of the optimum)."""
    rng = np.random.default_rng(2000 + seed)
    radius = 1.0
    h = 0.01
    points, directions, v2, fail = infeasible_draw(
        rng, (lambda: tight_lines(rng, 6)) if tight else (lambda: random_lines(rng, 8, 2.0))
    )
    v = linear_program_3(points, directions, 0, fail, radius, v2)
    assert np.linalg.norm(v) <= radius + 1e-12
    worst = violations(points, directions, v).max()
    grid_worst = violations(points, directions, disc_grid(radius, h)).max(axis=1).min()
    assert worst <= grid_worst + 1e-9
    assert worst >= grid_worst - h
    # and against scipy's LP over polygons just inside and just outside the disc
    lower, upper = minimax_by_linprog(points, directions, 0, radius)
    assert lower - LP_TOL <= worst <= upper + LP_TOL


@pytest.mark.parametrize("angle", [0.0, 0.5, 2.0])
def test_linear_program_3_on_an_empty_strip_by_hand(angle):
    """Two antiparallel lines admit nothing between them: y >= 0.3 and y <= 0.1, in a
    frame turned by ``angle``; a third asks x >= 0.5. Least worst: on the strip's middle
    line (y = 0.2), 0.1 from both, with the third line met or violated by less: the
    answer's worst violation is 0.1 exactly."""
    c, s = math.cos(angle), math.sin(angle)

    def turn(x, y):
        return [c * x - s * y, s * x + c * y]

    points = np.array([turn(0.5, 0.0), turn(0.3, 0.3), turn(-0.4, 0.1)])
    directions = np.array([turn(0.0, -1.0), turn(1.0, 0.0), turn(-1.0, 0.0)])
    v2, fail = linear_program_2(points, directions, 1.0, turn(0.9, 0.3))
    assert fail == 2
    v = linear_program_3(points, directions, 0, fail, 1.0, v2)
    assert violations(points, directions, v).max() == pytest.approx(0.1, abs=1e-12)
    assert -s * v[0] + c * v[1] == pytest.approx(0.2, abs=1e-12)  # y in the turned frame


@pytest.mark.parametrize("seed", range(10))
def test_linear_program_3_keeps_hard_lines(seed):
    """With hard lines first (that admit a region of the disc), the fallback meets them
    and minimises the worst violation of the soft ones among the velocities that do."""
    rng = np.random.default_rng(3000 + seed)
    radius = 1.0
    h = 0.01
    hard_p, hard_d = feasible_lines(rng, 2, radius, 0.1)

    def draw():
        soft_p, soft_d = random_lines(rng, 8, 2.0)
        return np.r_[hard_p, soft_p], np.r_[hard_d, soft_d]

    points, directions, v2, fail = infeasible_draw(rng, draw)
    soft_p, soft_d = points[2:], directions[2:]
    assert fail >= 2
    v = linear_program_3(points, directions, 2, fail, radius, v2)
    assert violations(hard_p, hard_d, v).max() <= 1e-9
    grid = disc_grid(radius, h)
    grid = grid[violations(hard_p, hard_d, grid).max(axis=1) <= 0.0]
    worst = violations(soft_p, soft_d, v).max()
    # (no lower bound from the grid: the hard lines may leave a sliver it samples coarsely)
    assert worst <= violations(soft_p, soft_d, grid).max(axis=1).min() + 1e-9
    lower, upper = minimax_by_linprog(points, directions, 2, radius)
    assert lower - LP_TOL <= worst <= upper + LP_TOL


def crowd_with_obstacle(rng: np.random.Generator):
    """An agent at the origin, a static obstacle (radius 1) near it, and five agents
    around it, random velocities: the obstacle is given last, as orca_step gives it."""
    angle = rng.uniform(0.0, 2.0 * math.pi)
    obstacle = rng.uniform(1.6, 2.2) * np.array([math.cos(angle), math.sin(angle)])
    others = []
    while len(others) < 5:
        p = rng.uniform(-2.5, 2.5, 2)
        if (
            np.linalg.norm(p) > 1.05
            and np.linalg.norm(p - obstacle) > 1.55
            and all(np.linalg.norm(p - q) > 1.0 for q in others)
        ):
            others.append(p)
    positions = np.r_[np.array(others), [obstacle]]
    velocities = np.r_[rng.uniform(-VMAX, VMAX, (5, 2)), np.zeros((1, 2))]
    radii = np.r_[np.full(5, R), 1.0]
    share = np.r_[np.full(5, 0.5), 1.0]
    return positions, velocities, radii, share


def test_static_obstacle_lines_stay_hard_when_the_crowd_is_infeasible():
    """When the program is infeasible but the obstacle's line alone is not, the
    fallback meets the obstacle's line and minimises the worst violation of the agents'
    lines among the velocities that do (scipy's LP as the judge)."""
    rng = np.random.default_rng(77)
    found = 0
    while found < 10:
        positions, velocities, radii, share = crowd_with_obstacle(rng)
        v_self = rng.uniform(-VMAX, VMAX, 2)
        preferred = rng.uniform(-VMAX, VMAX, 2)
        points, directions = orca_half_planes(
            [0.0, 0.0], v_self, positions, velocities, R, radii, TAU, DT, share
        )
        if linear_program_2(points, directions, VMAX, preferred)[1] == len(points):
            continue
        found += 1
        v = orca_velocity(
            [0.0, 0.0], v_self, preferred, positions, velocities, R, radii, VMAX, TAU, DT,
            share,
        )  # fmt: skip
        assert violations(points[5:], directions[5:], v).max() <= 1e-9
        hard_first_p, hard_first_d = (
            np.r_[points[5:], points[:5]],
            np.r_[directions[5:], directions[:5]],
        )
        lower, upper = minimax_by_linprog(hard_first_p, hard_first_d, 1, VMAX)
        worst = violations(points[:5], directions[:5], v).max()
        assert lower - LP_TOL <= worst <= upper + LP_TOL


def test_overlapping_an_obstacle_it_cannot_leave_makes_every_line_soft():
    """Deep inside an obstacle and too slow to leave it in one step: the obstacle's line
    alone is infeasible, so all lines are soft and the answer minimises the worst
    violation of all of them (instead of keeping an arbitrary partial result)."""
    rng = np.random.default_rng(78)
    for _ in range(10):
        positions, velocities, radii, share = crowd_with_obstacle(rng)
        positions[5] = rng.uniform(-0.3, 0.3, 2)  # overlapping by over 1.2: too deep
        v_self = rng.uniform(-VMAX, VMAX, 2)
        preferred = rng.uniform(-VMAX, VMAX, 2)
        v = orca_velocity(
            [0.0, 0.0], v_self, preferred, positions, velocities, R, radii, VMAX, TAU, DT,
            share,
        )  # fmt: skip
        points, directions = orca_half_planes(
            [0.0, 0.0], v_self, positions, velocities, R, radii, TAU, DT, share
        )
        assert linear_program_2(points[5:], directions[5:], VMAX, preferred)[1] == 0
        lower, upper = minimax_by_linprog(points, directions, 0, VMAX)
        worst = violations(points, directions, v).max()
        assert lower - LP_TOL <= worst <= upper + LP_TOL


# -- a team: the circle ------------------------------------------------------------------


def circle_run(k: int, budget: int, jitter: float = 0.1, seed: int = 0):
    """K agents on a circle of radius 30, goals antipodal, starts moved by up to
    ``jitter`` (exactly symmetric starts jam in a ring at the centre, in RVO2 too).
    Returns the per-step positions and feasibility, and the step all arrived on."""
    rng = np.random.default_rng(seed)
    angles = 2.0 * math.pi * np.arange(k) / k
    start = 30.0 * np.c_[np.cos(angles), np.sin(angles)]
    goals = -start
    positions = start + rng.uniform(-jitter, jitter, start.shape)
    velocities = np.zeros((k, 2))
    trail, feasible_trail = [positions], []
    arrived = None
    for step in range(1, budget + 1):
        feasible = np.zeros(k, dtype=bool)
        velocities = orca_step(
            positions, velocities, goals, R, VMAX, TAU, DT,
            neighbour_distance=10.0, feasible=feasible,
        )  # fmt: skip
        positions = positions + velocities * DT
        trail.append(positions)
        feasible_trail.append(feasible)
        if np.all(np.linalg.norm(positions - goals, axis=1) < 2.0):
            arrived = step
            break
    return np.array(trail), np.array(feasible_trail), goals, arrived


def pair_distances(positions: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    d[np.diag_indices(len(positions))] = np.inf
    return d


def check_circle(k: int, budget: int) -> tuple[int, float]:
    """Every agent within 2.0 of its goal within ``budget`` steps, and the pairwise
    guarantee on every step: a pair apart at the start of a step, both of whose
    programs were feasible, is still apart (to 1e-9) at its end. Returns the number of
    infeasible agent-steps and the smallest distance minus 2R over the run."""
    trail, feasible, _, arrived = circle_run(k, budget)
    assert arrived is not None, f"not all {k} agents arrived in {budget} steps"
    smallest = np.inf
    for step in range(len(feasible)):
        before, after = pair_distances(trail[step]), pair_distances(trail[step + 1])
        both = feasible[step][:, None] & feasible[step][None, :]
        covered = both & (before >= 2 * R) & (before < 10.0)
        assert np.all(after[covered] >= 2 * R - 1e-9), f"step {step + 1}"
        smallest = min(smallest, float(after.min()))
    return int((~feasible).sum()), smallest - 2 * R


def test_circle_of_8_is_collision_free_and_arrives():
    """K = 8: every program on every step is feasible, so no pair is ever closer than
    2R (to 1e-9); all arrive within 1000 steps (straight at full speed: about 305)."""
    infeasible, margin = check_circle(8, 1000)
    assert infeasible == 0
    assert margin >= -1e-9


@pytest.mark.parametrize("k", [16, 24])
def test_circle_of_16_and_24_keeps_the_pairwise_guarantee_and_arrives(k):
    """K = 16 and 24: all arrive within 1000 steps and every pair the guarantee covers
    stays apart. Near the centre some programs are infeasible (agents at full speed
    squeezed from both sides), and there pairs do overlap: by 0.0005 (K = 16) and 0.015
    (K = 24) when this was written. RVO2 overlaps by as much on the same input (checked
    with the pyrvo bindings): ORCA's documented limit, not a defect of this port."""
    check_circle(k, 1000)


# -- against RVO2 (the pyrvo bindings of its C++ code, single precision) -----------------


def rvo2_step(pyrvo, positions, velocities, preferred, radius, max_speed, tau, dt):
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(dt)
    n = len(positions)
    sim.set_agent_defaults(1e6, n, tau, tau, radius, max_speed)
    for p in positions:
        sim.add_agent(tuple(map(float, p)))
    for i in range(n):
        sim.set_agent_velocity(i, tuple(map(float, velocities[i])))
        sim.set_agent_pref_velocity(i, tuple(map(float, preferred[i])))
    sim.do_step()
    return np.array([sim.get_agent_velocity(i).to_tuple() for i in range(n)])


@pytest.mark.parametrize("seed", range(20))
def test_one_step_agrees_with_rvo2(seed):
    """Random crowds (some pairs within reach, some overlapping), all neighbours seen:
    the new velocities agree with RVO2's to single precision. The inputs are rounded to
    float32 first, as RVO2 stores them."""
    pyrvo = pytest.importorskip("pyrvo", reason="pyrvo (RVO2's Python bindings) is not installed")
    rng = np.random.default_rng(4000 + seed)
    n = int(rng.integers(2, 12))
    positions = rng.uniform(-3.0, 3.0, (n, 2)).astype(np.float32).astype(np.float64)
    velocities = rng.uniform(-VMAX, VMAX, (n, 2)).astype(np.float32).astype(np.float64)
    goals = rng.uniform(-10.0, 10.0, (n, 2))
    preferred = (
        preferred_velocities(positions, goals, VMAX, DT).astype(np.float32).astype(np.float64)
    )
    ours = orca_step(positions, velocities, goals, R, VMAX, TAU, DT, preferred=preferred)
    theirs = rvo2_step(pyrvo, positions, velocities, preferred, R, VMAX, TAU, DT)
    np.testing.assert_allclose(ours, theirs, atol=2e-5)


def test_circle_of_8_follows_rvo2():
    """The K = 8 circle run step by step beside RVO2's: positions agree to 0.02 (of a
    30-unit circle) on every step; single precision is what they differ by (0.0035 at
    most when this was written)."""
    pyrvo = pytest.importorskip("pyrvo", reason="pyrvo (RVO2's Python bindings) is not installed")
    trail, _, goals, _ = circle_run(8, 1000)
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(DT)
    sim.set_agent_defaults(10.0, 8, TAU, TAU, R, VMAX)
    for p in trail[0]:
        sim.add_agent(tuple(map(float, p)))
    for step in range(1, len(trail)):
        now = np.array([sim.get_agent_position(i).to_tuple() for i in range(8)])
        for i, pref in enumerate(preferred_velocities(now, goals, VMAX, DT)):
            sim.set_agent_pref_velocity(i, tuple(map(float, pref)))
        sim.do_step()
        theirs = np.array([sim.get_agent_position(i).to_tuple() for i in range(8)])
        np.testing.assert_allclose(trail[step], theirs, atol=0.02, err_msg=f"step {step}")
