"""Hand-built team scenarios for the AGENTAVOIDANCE primitive and the hand-made
composites that read the agent sensors (issue 23 item 2): the tables of
docs/multi-agent/primitives.md.

    python studies/multiagent/scenarios.py > /tmp/scenarios.md

These are NOT any task's standard environments (criteria.md is measured there, after
this): two agents head-on, crossing pairs, circles of 4 to 8 agents heading for the
antipode, an agent with a stopped agent in its way, and in 3D tilted circles and the
vertices of an octahedron and a cube; for the hierarchies with COLLISIONAVOIDANCE
(and RUNAWAY) also an obstacle (a hazard) where the paths cross. Every agent starts
heading straight at its goal, at the initial speed, in the default world
(``WorldParams(agents=K)``, 1500 steps). Each scenario runs with the hierarchy's
example composite and with GOALSEEK alone (a composite giving goal-seek-doa FULL
whatever the state), which shows what the scenario asks of the avoidance. "Closest" is
the least centre distance between two agents over the episode (a stopped agent stays
where it stopped; they collide below 2 * agent_radius = 1; the agent sensors' reach is
2 * agent_radius + sensing_margin = 3). The jitter is seeded: the run is reproducible.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import shipped_hierarchy
from fuzzyevo.behaviors.tasks import Task, example_composite
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.world.environments import Environment, EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES

Point = tuple[float, float, float] | np.ndarray
Team = list[Environment]


def agent(
    dims: int, start: Point, goal: Point, obstacles: Iterable = (), hazards: Iterable = ()
) -> Environment:
    """An agent from ``start`` heading straight at ``goal``; ``obstacles`` and
    ``hazards``: (centre, radius) pairs, the same for every agent of a team."""
    start, goal = np.array(start, float), np.array(goal, float)
    d = goal - start
    pitch = math.atan2(d[2], math.hypot(d[0], d[1])) if dims == 3 else 0.0
    obstacles, hazards = list(obstacles), list(hazards)

    def centres(items: list) -> np.ndarray:
        return np.array([c for c, _ in items], float).reshape(-1, 3)

    def radii(items: list) -> np.ndarray:
        return np.array([r for _, r in items], float)

    return Environment(
        dims,
        start,
        math.atan2(d[1], d[0]),
        pitch,
        goal,
        centres(obstacles),
        radii(obstacles),
        centres(hazards),
        radii(hazards),
    )


def circle(
    dims: int,
    k: int,
    radius: float,
    rng: np.random.Generator | None = None,
    jitter: float = 0.0,
    tilt: float = 0.0,
    **things,
) -> Team:
    """``k`` agents on a circle (in 3D tilted by ``tilt`` about the y axis), each
    heading for the antipode of its (jittered) start."""
    team = []
    for i in range(k):
        a = 2 * math.pi * i / k
        p = np.array([radius * math.cos(a), radius * math.sin(a), 0.0])
        if dims == 3:
            p[2] = radius * math.sin(tilt) * math.cos(a)
        if rng is not None and jitter:
            p = p + rng.normal(0.0, jitter, 3) * (1.0 if dims == 3 else np.array([1, 1, 0]))
        team.append(agent(dims, p, -p, **things))
    return team


def solid(points: list[Point], radius: float, rng: np.random.Generator, jitter: float) -> Team:
    """3D: agents at the vertices of a solid (scaled to ``radius``), jittered starts,
    each heading for the antipodal vertex."""
    team = []
    for p in points:
        p = np.array(p, float) / np.linalg.norm(p) * radius
        team.append(agent(3, p + rng.normal(0.0, jitter, 3) * (jitter > 0), -p))
    return team


def crossing(dims: int, angle: float, lag: float) -> Team:
    """Two agents 25 from a common point, their paths ``angle`` degrees apart; the
    second starts ``lag`` further away."""
    a = math.radians(angle)
    d = np.array([math.cos(a), math.sin(a), 0.0])
    return [agent(dims, (-25, 0, 0), (25, 0, 0)), agent(dims, -(25 + lag) * d, (25 - lag) * d)]


def stopped(dims: int, offset: float) -> Team:
    """An agent from (-25, 0) to (25, 0) and, ``offset`` beside its path at the middle, a
    second one that meets a tiny obstacle (radius 0.05, 0.3 beside it, away from the
    mover's right) at its first step: stopped there for the rest of the episode."""
    b = np.array([0.0, offset, 0.0])
    obstacle = [(b + np.array([0.0, 0.3, 0.0]), 0.05)]
    return [
        agent(dims, (-25, 0, 0), (25, 0, 0), obstacle),
        agent(dims, b, b + np.array([10.0, 0.0, 0.0]), obstacle),
    ]


OCTAHEDRON = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
CUBE = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]


def scenarios(dims: int, tree: str) -> dict[str, list[Team]]:
    rng = np.random.default_rng(2026 + dims)
    g: dict[str, list[Team]] = {}
    g["head-on pair, lanes 0 / 0.5 / 1 / 2 apart"] = [
        [agent(dims, (-20, 0, 0), (20, 0, 0)), agent(dims, (20, o, 0), (-20, o, 0))]
        for o in (0, 0.5, 1, 2)
    ]
    if dims == 3:
        g["head-on pair, 0.3 / 1 / 2 apart vertically"] = [
            [agent(3, (-20, 0, 0), (20, 0, 0)), agent(3, (20, 0, o), (-20, 0, o))]
            for o in (0.3, 1, 2)
        ]
    g["crossing pair, 30 to 170 degrees, lag -3 to 3"] = [
        crossing(dims, a, lag)
        for a in (30, 45, 60, 90, 120, 135, 150, 170)
        for lag in (-3, -1, 0, 1, 3)
    ]
    for k in (4, 6, 8):
        g[f"circle of {k}, radius 20 / 25 / 30, exact"] = [circle(dims, k, r) for r in (20, 25, 30)]
        g[f"circle of {k}, radius 20 / 25 / 30, starts jittered (sd 1.5), x10"] = [
            circle(dims, k, r, rng, 1.5) for r in (20, 25, 30) for _ in range(10)
        ]
    if dims == 3:
        g["circle of 4 / 6 / 8 tilted 0.2 / 0.5 rad, radius 25, jittered (sd 1), x5"] = [
            circle(3, k, 25, rng, 1.0, tilt)
            for tilt in (0.2, 0.5)
            for k in (4, 6, 8)
            for _ in range(5)
        ]
        for name, points in (("octahedron (6)", OCTAHEDRON), ("cube (8)", CUBE)):
            g[f"{name}, radius 20 / 25, exact + 4 jittered (sd 1)"] = [
                solid(points, r, rng, 1.0 if s else 0.0) for r in (20, 25) for s in range(5)
            ]
    g["one stopped agent in the way, -2 to 2 beside the path (the mover counted)"] = [
        stopped(dims, o) for o in (-2, -1, -0.5, 0, 0.5, 1, 2)
    ]
    if tree != "gs-aa":
        g["circle of 4 / 8, radius 25, jittered, x5: obstacle of radius 3 at the centre"] = [
            circle(dims, k, 25, rng, 1.5, obstacles=[((0, 0, 0), 3.0)])
            for k in (4, 8)
            for _ in range(5)
        ]
        g["head-on pair: obstacle of radius 2 at the meeting point, 0 / +-2 / +-4 aside"] = [
            [
                agent(dims, (-20, 0, 0), (20, 0, 0), [((0, o, 0), 2.0)]),
                agent(dims, (20, 0, 0), (-20, 0, 0), [((0, o, 0), 2.0)]),
            ]
            for o in (0, 2, -2, 4, -4)
        ]
    if tree == "ca-gs-ra-aa":
        g["circle of 4 / 8, radius 25, jittered, x5: hazard of radius 10 at the centre"] = [
            circle(dims, k, 25, rng, 1.5, hazards=[((0, 0, 0), 10.0)])
            for k in (4, 8)
            for _ in range(5)
        ]
    g["beyond the brief: circles of 12 and 16 (radius 25), of 8 (radius 12)"] = [
        circle(dims, 12, 25),
        circle(dims, 16, 25),
        circle(dims, 8, 12),
    ]
    return g


def controller(tree: str, dims: int) -> tuple[Controller, Task]:
    task = Task(f"scenario-{tree}", ("full",), obstacles=True, hazards=True, hierarchy=tree)
    return Controller(task, dims, "hierarchy", shipped_hierarchy(tree)), task


def goal_seek_only(tree: str, dims: int) -> Ruleset:
    text = (
        "IF agent-distance IS FAR THEN goal-seek-doa IS FULL\n"
        "IF agent-distance IS NOT FAR THEN goal-seek-doa IS FULL\n"
    )
    return shipped_hierarchy(tree).composite_ruleset("coordinate", dims, text, "goal-seek only")


def episode(tree: str, team: Team, composite: Ruleset) -> tuple[list[str], int, float]:
    """The team's outcomes, makespan and closest approach."""
    dims = team[0].dims
    run, _ = controller(tree, dims)
    result = run.run(
        [composite], EnvironmentBatch.of(team), WorldParams(agents=len(team)), record=True
    )
    path = result.trajectories.copy()
    for i, (outcome, steps) in enumerate(zip(result.outcome, result.steps, strict=True)):
        if OUTCOMES[outcome] in ("collision", "agent-collision"):
            path[i, steps + 1 :] = path[i, steps]  # it stays where it stopped
    closest = min(
        float(np.nanmin(np.linalg.norm(path[i] - path[j], axis=1)))
        for i in range(len(team))
        for j in range(i)
    )
    return [OUTCOMES[o] for o in result.outcome], int(result.steps.max()), closest


def tally(
    tree: str, teams: list[Team], composite: Ruleset, counted: Callable[[list[str]], list[str]]
) -> dict[str, float]:
    out = {"agents": 0, "goal": 0, "agent-collision": 0, "timeout": 0, "collision": 0}
    closest, makespan = math.inf, 0
    for team in teams:
        outcomes, span, near = episode(tree, team, composite)
        for o in counted(outcomes):
            out["agents"] += 1
            out[o] += 1
        closest, makespan = min(closest, near), max(makespan, span)
    return {**out, "closest": closest, "makespan": makespan}


def table(tree: str, dims: int) -> list[str]:
    _, task = controller(tree, dims)
    example = example_composite(task, dims, shipped_hierarchy(tree))
    blind = goal_seek_only(tree, dims)
    lines = [
        f"**{tree}, {dims}D** (the example `examples/{tree}-{dims}d.rules`; right: GOALSEEK alone)",
        "",
        "| scenario | agents | at goal | agent collisions | timeouts | obstacle collisions "
        "| closest | longest makespan | GOALSEEK alone: at goal | agent collisions "
        "| obstacle collisions |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, teams in scenarios(dims, tree).items():

        def counted(outcomes: list[str], name: str = name) -> list[str]:
            return outcomes[:1] if name.startswith("one stopped") else outcomes

        ours = tally(tree, teams, example, counted)
        base = tally(tree, teams, blind, counted)
        lines.append(
            f"| {name} | {ours['agents']} | {ours['goal']} | {ours['agent-collision']} "
            f"| {ours['timeout']} | {ours['collision']} | {ours['closest']:.2f} "
            f"| {ours['makespan']} | {base['goal']} | {base['agent-collision']} "
            f"| {base['collision']} |"
        )
    return [*lines, ""]


if __name__ == "__main__":
    for tree in ("gs-aa", "ca-gs-aa", "ca-gs-ra-aa"):
        for dims in (2, 3):
            print("\n".join(table(tree, dims)))
