"""Team worlds: K agents in one environment (docs/multi-agent/model.md).

A team world is K :class:`~fuzzyevo.world.environments.Environment` s that share
their obstacles and hazards, one per agent (its start, heading and goal). A set of
team worlds is stored flat, team-major: environments ``t * K .. t * K + K - 1`` are
team world ``t``. So a fold of four team worlds is ``4 K`` consecutive environments
(:func:`~fuzzyevo.world.environments.fold_indices` over ``40 K`` of them), and the
step loop, which takes a team as K consecutive agents, runs a fold's teams as it
runs single agents.

The ``crossing`` generator places the agents as in ORCA/RVO2's circle scenario: on a
circle (2D) or a sphere (3D) about the origin, each heading for its antipode, so
every path crosses every other near the centre. Its diameter is a start-goal
distance of the world (``goal_distance_min`` .. ``goal_distance_max``); the tasks
that add obstacles or hazards put them inside the central disc (ball), where the
paths cross.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.environments import STANDARD_COUNT, Environment, norm
from fuzzyevo.world.params import WorldParams

#: Obstacles and hazards lie within this share of the circle's radius.
CENTRAL_SHARE = 0.6
#: A start's angle on the circle is off its even spacing by up to this share of
#: half the spacing (so no two team worlds are the same up to rotation).
SPACING_JITTER = 0.3
#: Draws per obstacle before it is left out (it kept touching a start or a goal).
TRIES = 100


class TeamError(FuzzyevoError):
    """A team that cannot be: a size out of range, starts that overlap."""


def team_size(world: WorldParams) -> int:
    """The world's team size, for a multi-agent generator (at least 2)."""
    k = int(world.agents)
    if k < 2:
        raise TeamError(f"a team world needs at least 2 agents (world parameter agents), not {k}")
    return k


def _directions(rng: np.random.Generator, dims: int, k: int) -> list[np.ndarray]:
    """K unit vectors spread evenly: on the circle, evenly spaced from a random angle
    with a little jitter; on the sphere, a Fibonacci lattice turned by a uniformly
    random rotation (Shoemake's quaternion)."""
    if dims == 2:
        base = rng.uniform(-math.pi, math.pi)
        spacing = 2.0 * math.pi / k
        out = []
        for i in range(k):
            angle = base + i * spacing + rng.uniform(-1.0, 1.0) * SPACING_JITTER * spacing / 2
            out.append(np.array([math.cos(angle), math.sin(angle), 0.0]))
        return out
    u1, u2, u3 = rng.random(), rng.random(), rng.random()
    a, b = math.sqrt(1.0 - u1), math.sqrt(u1)
    qw, qx = a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2)
    qy, qz = b * math.sin(2 * math.pi * u3), b * math.cos(2 * math.pi * u3)
    rotation = (
        (1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)),
        (2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)),
        (2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)),
    )
    golden = math.pi * (3.0 - math.sqrt(5.0))
    out = []
    for i in range(k):
        z = 1.0 - 2.0 * (i + 0.5) / k
        r = math.sqrt(max(0.0, 1.0 - z * z))
        p = (r * math.cos(golden * i), r * math.sin(golden * i), z)
        out.append(np.array([row[0] * p[0] + row[1] * p[1] + row[2] * p[2] for row in rotation]))
    return out


def _inside(rng: np.random.Generator, dims: int, radius: float) -> np.ndarray:
    """A point uniform in the disc (ball) of ``radius`` about the origin."""
    while True:
        p = np.array([rng.uniform(-radius, radius) for _ in range(3)])
        if dims == 2:
            p[2] = 0.0
        if norm(p) <= radius:
            return p


def crossing_world(
    rng: np.random.Generator,
    dims: int,
    world: WorldParams,
    k: int,
    obstacles: bool,
    hazards: bool,
) -> list[Environment]:
    """One team world of ``k`` agents (see the module): starts on the circle
    (sphere), goals antipodal, each agent's heading at its goal off by up to
    ``heading_spread`` in yaw (a third of it in pitch); obstacles and hazards, if
    the task has them, inside the central disc, an obstacle kept ``clearance`` clear
    of every start and goal."""
    radius = 0.5 * rng.uniform(world.goal_distance_min, world.goal_distance_max)
    starts = [radius * d for d in _directions(rng, dims, k)]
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
    centers: list[np.ndarray] = []
    radii: list[float] = []
    if obstacles:
        for _ in range(int(rng.integers(world.obstacles_min, world.obstacles_max + 1))):
            for _ in range(TRIES):
                c = _inside(rng, dims, CENTRAL_SHARE * radius)
                r = rng.uniform(world.obstacle_radius_min, world.obstacle_radius_max)
                keep = r + world.agent_radius + world.clearance + world.goal_radius
                if all(norm(c - p) > keep for p in (*starts, *goals)):
                    centers.append(c)
                    radii.append(r)
                    break
    hazard_centers: list[np.ndarray] = []
    hazard_radii: list[float] = []
    if hazards:
        for _ in range(int(rng.integers(world.hazards_min, world.hazards_max + 1))):
            hazard_centers.append(_inside(rng, dims, CENTRAL_SHARE * radius))
            hazard_radii.append(rng.uniform(world.hazard_radius_min, world.hazard_radius_max))
    return team_world(dims, starts, goals, headings, centers, radii, hazard_centers, hazard_radii)


def team_world(
    dims: int,
    starts: Sequence[np.ndarray],
    goals: Sequence[np.ndarray],
    headings: Sequence[tuple[float, float]],
    centers: Any,
    radii: Any,
    hazard_centers: Any,
    hazard_radii: Any,
) -> list[Environment]:
    """One team world as its agents' environments: each its own start, heading and
    goal, all the same obstacles and hazards (each agent a copy of them)."""
    shared = (
        np.array(centers, float).reshape(-1, 3),
        np.array(radii, float),
        np.array(hazard_centers, float).reshape(-1, 3),
        np.array(hazard_radii, float),
    )
    return [
        Environment(dims, start, yaw, pitch, goal, *(a.copy() for a in shared))
        for start, goal, (yaw, pitch) in zip(starts, goals, headings, strict=True)
    ]


def crossing(
    task: object, dims: int, world: WorldParams, rng: np.random.Generator
) -> list[Environment]:
    """The ``crossing`` generator: 40 team worlds of ``world.agents`` agents, flat
    (team-major); obstacles and hazards as the task senses them."""
    k = team_size(world)
    # the task's own generator settings (its agents head at their goals), as
    # generators.task_world applies them for the shipped generators
    settings = dict(getattr(task, "generator_settings", ()))
    if settings:
        world = replace(world, **settings)
    obstacles = bool(getattr(task, "obstacles", False))
    hazards = bool(getattr(task, "hazards", False))
    return [
        e
        for _ in range(STANDARD_COUNT)
        for e in crossing_world(rng, dims, world, k, obstacles, hazards)
    ]


@dataclass(frozen=True)
class TeamOutcome:
    """One team world's episode: how many of its agents ended how, the team fitness
    (the agents' mean, summed by ``math.fsum``, so in any order the same) and the
    makespan (the step at which its last agent finished)."""

    goal: int
    collision: int
    agent_collision: int
    timeout: int
    fitness: float
    makespan: int


def team_outcomes(
    outcome: np.ndarray, steps: np.ndarray, fitness: np.ndarray, k: int
) -> list[TeamOutcome]:
    """Per team world, of per-agent results in team-major order (teams of ``k``)."""
    from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL, TIMEOUT

    teams = []
    for t in range(len(outcome) // k):
        o = outcome[t * k : (t + 1) * k]
        teams.append(
            TeamOutcome(
                int(np.sum(o == GOAL)),
                int(np.sum(o == COLLISION)),
                int(np.sum(o == AGENT_COLLISION)),
                int(np.sum(o == TIMEOUT)),
                math.fsum(float(f) for f in fitness[t * k : (t + 1) * k]) / k,
                int(np.max(steps[t * k : (t + 1) * k])),
            )
        )
    return teams


def check_roles(roles: int, k: int) -> None:
    """Refuse ``roles`` rulesets for a heterogeneous team of ``k`` agents (member ``m``
    runs role ``m % roles``): none, or more than ``k`` (a role no member would run)."""
    if roles < 1:
        raise TeamError("roles: a team needs at least one ruleset (one per role)")
    if roles > k:
        agents = "one agent" if k == 1 else f"teams of {k} agents"
        raise TeamError(
            f"roles: {roles} rulesets for {agents}: at most one role per team member "
            "(member m runs role m mod R)"
        )


def check_team(environments: list[Environment], world: WorldParams, origin: str) -> None:
    """Refuse a set the world's teams cannot run: not whole teams, team members whose
    obstacles or hazards differ, or starts closer than two agent radii."""
    k = int(world.agents)
    if k == 1:
        return
    if len(environments) % k:
        raise TeamError(
            f"{origin}: {len(environments)} environments are not whole teams of {k} agents"
        )
    for t in range(len(environments) // k):
        team = environments[t * k : (t + 1) * k]
        first = team[0]
        for m, e in enumerate(team):
            same = (
                np.array_equal(e.obstacle_centers, first.obstacle_centers)
                and np.array_equal(e.obstacle_radii, first.obstacle_radii)
                and np.array_equal(e.hazard_centers, first.hazard_centers)
                and np.array_equal(e.hazard_radii, first.hazard_radii)
            )
            if not same:
                raise TeamError(
                    f"{origin}: environments[{t * k + m}]: a team's agents share one world, "
                    f"but its obstacles or hazards differ from environments[{t * k}]'s"
                )
            for n in range(m):
                if norm(e.start - team[n].start) < 2.0 * world.agent_radius:
                    raise TeamError(
                        f"{origin}: environments[{t * k + m}]: its agent starts overlapping "
                        f"the agent of environments[{t * k + n}] (closer than two radii, "
                        f"{2.0 * world.agent_radius})"
                    )


@dataclass(frozen=True)
class NearMiss:
    """Two agents of a team world that came closer than ``2 r + gap`` (centre to
    centre, ``r`` the agent radius) without meeting: in one unbroken stretch of steps
    neither met the other (never closer than ``2 r``). ``step`` is the closest
    approach of the stretch, ``clearance`` the gap between their surfaces there
    (``distance - 2 r``, in ``[0, gap)``) and ``point`` the midpoint of the two
    centres (for drawing)."""

    team: int
    first: int  # the agents' places in the team, first < second
    second: int
    step: int
    clearance: float
    point: tuple[float, float, float]


def near_misses(
    position: np.ndarray,
    steps: np.ndarray,
    outcome: np.ndarray,
    k: int,
    radius: float,
    gap: float | None = None,
) -> list[NearMiss]:
    """The near misses of recorded team episodes (team-major, teams of ``k``):
    ``position`` (agents, max_steps + 1, 3) is the state after each step.

    Who is in the world follows the model: after its last step an agent that reached
    its goal is gone, one that collided stays where it stopped. A pair counts at a
    state where both are in the world and at least one of them moved into it (``t <=
    steps``: the state a step ends in, before anyone leaves, is where meetings are
    decided); a stopped agent is an obstacle like any other. ``gap`` defaults to one
    agent radius: surfaces closer than an agent's own radius."""
    from fuzzyevo.world.step import GOAL

    gap = radius if gap is None else gap
    found: list[NearMiss] = []
    for t in range(len(steps) // k):
        team = slice(t * k, (t + 1) * k)
        last = steps[team].astype(np.int64)
        span = int(last.max()) + 1
        times = np.arange(span)
        # where each agent is at every state of the episode (held after its end)
        held = np.minimum(times[None, :], last[:, None])
        where = position[team][np.arange(k)[:, None], held]
        moved = times[None, :] <= last[:, None]  # into this state, by its own step
        present = moved | (outcome[team] != GOAL)[:, None]
        for a in range(k):
            for b in range(a + 1, k):
                distance = np.linalg.norm(where[a] - where[b], axis=1)
                counted = present[a] & present[b] & (moved[a] | moved[b])
                near = counted & (distance < 2.0 * radius + gap)
                edges = np.flatnonzero(np.diff(np.concatenate([[0], near.astype(np.int8), [0]])))
                for start, stop in zip(edges[::2], edges[1::2], strict=True):
                    stretch = distance[start:stop]
                    if stretch.min() < 2.0 * radius:  # they met: a collision, not a miss
                        continue
                    closest = int(start + np.argmin(stretch))
                    mid = (where[a, closest] + where[b, closest]) / 2.0
                    found.append(
                        NearMiss(
                            t,
                            a,
                            b,
                            closest,
                            float(distance[closest] - 2.0 * radius),
                            (float(mid[0]), float(mid[1]), float(mid[2])),
                        )
                    )
    return found
