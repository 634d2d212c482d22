"""Candidate worlds where coordination should matter (issue 22 item 3), built without
editing the package: each candidate is an environment generator registered with
``fuzzyevo.world.generators.register_environment_generator`` and a task registered
with ``fuzzyevo.behaviors.tasks.register_task`` over the paper's hierarchy (``ca-gs``
or ``ca-gs-ra``) with that generator and, where stated, its own fitness weights.

The fitness weights a candidate changes are OURS, not the paper's (Table 2's
``-0.06 x Str_Run`` per step is reported beside: ``RUNAWAY_WEIGHT_PAPER``).

The families, in the order of docs/coordination/criteria.md (the parameters of every
candidate are fixed in :data:`CANDIDATES` before anything is measured in it):

1. ``goal-hazard``: a hazard centred near the goal (RUNAWAY pushes away from the
   goal inside it: it must be ignored near the goal) and two *traps* on the
   start-goal segment: a cup of obstacles open towards the start, whose bottom lies
   across the straight path, marked by a hazard centred in it (RUNAWAY keeps an agent
   out of the cup: it must be heard far from the goal). Optionally obstacles
   scattered across the region (so that a state-free arc meets obstacles too).
2. ``corridor``: pairs of hazards on both sides of the start-goal line leaving a
   corridor of half-width ``corridor``, the paper's obstacles along the segment (in
   the corridor), and the goal hazard of family 1; the task's runaway weight is
   heavier, so that leaving the corridor costs.
3. ``goal-guard``: obstacles beside the goal (a cup of obstacles around the goal,
   open towards the start, without an obstacle straight behind it, at ``guard_gap``
   from the goal's centre to their surface), with the paper's obstacles along the
   segment (and for CA-GS-RA the paper's hazards): COLLISIONAVOIDANCE must yield
   near the goal. Optionally scattered obstacles.
4. ``clutter``: the ``cluttered`` preset's generator (obstacles scattered across the
   region, 0.35 of the start-goal distance) with denser obstacles.

Everything random is drawn from the generator's ``rng`` (seeded by the package from
the generator's name, the task and dims), in a fixed order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from fuzzyevo.behaviors.tasks import LEVELS, Task, get_task, register_task, task_environments
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.environments import Environment, generate, norm
from fuzzyevo.world.generators import (
    environment_generator,
    generator_rng,
    register_environment_generator,
)
from fuzzyevo.world.params import WorldParams

RUNAWAY_WEIGHT_PAPER = 0.06  # Table 2: -0.06 x Str_Run per step
COUNT = 40  # ten folds of four


@dataclass(frozen=True)
class Candidate:
    """One candidate world: its family, its generator's parameters and the fitness
    weights its tasks score with (ours, where they differ from Table 2)."""

    name: str
    family: str
    hierarchies: tuple[str, ...]  # which of ca-gs, ca-gs-ra it is built for
    goal_hazard_radius: float = 0.0  # families 1, 2: a hazard centred near the goal
    traps: tuple[float, ...] = ()  # family 1: along-segment positions of the traps
    trap_hazard_radius: float = 15.0
    scattered: int = 0  # obstacles scattered across the region (0.35 of the distance)
    corridor: float = 0.0  # family 2: the corridor's half-width
    guard_gap: float = 0.0  # family 3: goal centre to the guards' surface
    clutter: tuple[int, int] = (0, 0)  # family 4: obstacles (min, max), scattered
    paper_obstacles: bool = False  # the paper's obstacles along the segment
    paper_hazards: bool = False  # the paper's hazards along the segment (ca-gs-ra)
    runaway_weight: float = RUNAWAY_WEIGHT_PAPER
    #: family 5 (the first widening step): the variant primitives whose rules always
    #: fire (studies/coordination/always/), in place of the shipped ones
    variant: bool = False
    #: the round-1 candidate whose 40 environments this one reuses, to the bit (its
    #: generator's random numbers are drawn as that candidate's were)
    environments_of: str = ""
    #: the second widening step: the fusion method its hierarchy names, with its
    #: hand-made composites (studies/coordination/wta/ for winner-take-all); "" is
    #: the paper's Center of Sums over the hierarchy of rounds 1 and 2
    fusion: str = ""
    #: the third widening step: which COLLISIONAVOIDANCE variant (``wta_ca/vN``) its
    #: 2D hierarchies use in place of the shipped one; -1: none
    ca_variant: int = -1

    def folder(self) -> Path:
        """Where its hierarchies are, if not the shipped ones (round 3's also holds its
        hand-made composites; round 2's are round 1's, in this folder's parent)."""
        if self.ca_variant >= 0:
            return HERE / "wta_ca" / f"v{self.ca_variant}"
        if self.fusion:
            return HERE / FUSION_FOLDERS[self.fusion]
        return HERE / "always" if self.variant else HERE

    def composites(self) -> Path:
        """Where its hand-made composites are: round 3's for a fusion's candidates
        (round 4 keeps them unchanged), round 1's otherwise."""
        return HERE / FUSION_FOLDERS[self.fusion] if self.fusion else HERE

    def generator_name(self) -> str:
        return f"coordination-{self.name}"

    def task_name(self, hierarchy: str) -> str:
        return f"coordination-{self.name}-{hierarchy}"

    def describe(self) -> str:
        fields = []
        if self.goal_hazard_radius:
            fields.append(f"goal hazard r={self.goal_hazard_radius:g}")
        if self.traps:
            fields.append(
                f"traps at {', '.join(f'{a:g}' for a in self.traps)} "
                f"(hazard r={self.trap_hazard_radius:g})"
            )
        if self.corridor:
            fields.append(f"corridor half-width {self.corridor:g}")
        if self.guard_gap:
            fields.append(f"guards {self.guard_gap:g} from the goal")
        if self.clutter != (0, 0):
            fields.append(f"{self.clutter[0]}-{self.clutter[1]} scattered obstacles")
        if self.scattered:
            fields.append(f"{self.scattered} scattered obstacles")
        if self.paper_obstacles:
            fields.append("paper's obstacles")
        if self.paper_hazards:
            fields.append("paper's hazards")
        if self.family == "paper":
            fields.append("the paper task's standard environments")
        if self.variant:
            fields.append("primitives whose rules always fire (always/)")
        if self.fusion:
            fields.append(f"fusion {self.fusion} ({FUSION_FOLDERS[self.fusion]}/)")
        if self.ca_variant >= 0:
            fields.append(
                f"2D COLLISIONAVOIDANCE variant v{self.ca_variant} (wta_ca/v{self.ca_variant}/), "
                "the hand-made composites of wta/"
            )
        weight = self.runaway_weight
        fields.append(
            f"runaway weight {weight:g}" + (" (ours)" if weight != RUNAWAY_WEIGHT_PAPER else "")
        )
        return "; ".join(fields)


#: The candidates, in the search's order (criteria.md's families, then within a
#: family the order below). The choice for a hierarchy is the first candidate built
#: for it that meets every criterion in 2D and 3D.
CANDIDATES: tuple[Candidate, ...] = (
    # 1. goal inside a hazard field, traps marked by hazards on the way: the heavier
    # runaway weight first (so that ignoring RUNAWAY is visible), then the smaller
    # goal hazard, then without scattered obstacles
    *(
        Candidate(
            f"goal-hazard-r{int(r)}-w{int(w * 100):02d}-s{s}",
            "goal-hazard",
            ("ca-gs-ra",),
            goal_hazard_radius=r,
            traps=(0.3, 0.55),
            scattered=s,
            runaway_weight=w,
        )
        for w in (0.15, 0.06)
        for r in (10.0, 14.0)
        for s in (0, 4)
    ),
    # 2. corridors between hazards, obstacles in the corridor, the goal hazard
    *(
        Candidate(
            f"corridor-c{int(c)}",
            "corridor",
            ("ca-gs-ra",),
            goal_hazard_radius=10.0,
            corridor=c,
            paper_obstacles=True,
            runaway_weight=0.3,
        )
        for c in (2.0, 5.0)
    ),
    # 3. obstacles beside the goal: the nearer guards first, then without scatter
    *(
        Candidate(
            f"goal-guard-g{int(g)}-s{s}",
            "goal-guard",
            ("ca-gs", "ca-gs-ra"),
            guard_gap=g,
            scattered=s,
            paper_obstacles=True,
            paper_hazards=True,
        )
        for g in (3.0, 4.0)
        for s in (0, 4)
    ),
    # 4. clutter across the region, denser than `cluttered` (8 to 12)
    *(
        Candidate(
            f"clutter-{low}-{high}",
            "clutter",
            ("ca-gs", "ca-gs-ra"),
            clutter=(low, high),
            paper_hazards=True,
        )
        for low, high in ((14, 18), (18, 24))
    ),
)


#: The first widening step (stated in docs/coordination/search.md before it runs):
#: family 5, the variant primitives whose rules always fire, first in the paper
#: task's standard environments, then in the worlds of families 1 and 3 in their
#: order above (the families whose hand-made composite missed by the least in round
#: 1: a choice made after seeing round 1, said so in search.md).
WIDENED: tuple[Candidate, ...] = (
    Candidate("always-paper", "paper", ("ca-gs", "ca-gs-ra"), variant=True),
    *(
        replace(c, name=f"always-{c.name}", variant=True, environments_of=c.name)
        for c in CANDIDATES
        if c.family in ("goal-hazard", "goal-guard")
    ),
)

#: The second widening step (stated in docs/coordination/search.md before it runs):
#: the shipped primitives and the paper's hierarchies fused by winner-take-all, with
#: hand-made composites written for it, first in the paper tasks' standard
#: environments, then in every round-1 candidate's 40 environments, in round 1's order.
FUSION_FOLDERS = {"winner-take-all": "wta"}
WINNER_TAKE_ALL: tuple[Candidate, ...] = (
    Candidate("wta-paper", "paper", ("ca-gs", "ca-gs-ra"), fusion="winner-take-all"),
    *(
        replace(c, name=f"wta-{c.name}", environments_of=c.name, fusion="winner-take-all")
        for c in CANDIDATES
    ),
)

#: The third widening step (stated in docs/coordination/search.md before it runs):
#: round 3's `paper` candidate with each 2D COLLISIONAVOIDANCE variant of
#: ``wta_ca/make_variants.py`` (v0: the shipped rules, the control), measured in 2D.
CA_VARIANTS: tuple[Candidate, ...] = tuple(
    replace(WINNER_TAKE_ALL[0], name=f"wta-ca-v{n}-paper", ca_variant=n) for n in range(8)
)

HERE = Path(__file__).resolve().parent


# ------------------------------------------------------------------ geometry


def _basis(direction: np.ndarray, dims: int) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to ``direction`` (in 2D the second is 0)."""
    side = np.array([-direction[1], direction[0], 0.0])
    side /= norm(side)
    if dims == 2:
        return side, np.zeros(3)
    up = np.cross(direction, side)
    return side, up / norm(up)


def _random_perpendicular(rng: np.random.Generator, side: np.ndarray, up: np.ndarray, dims: int):
    if dims == 2:
        return side if rng.random() < 0.5 else -side
    angle = rng.uniform(-math.pi, math.pi)
    return math.cos(angle) * side + math.sin(angle) * up


def _cup(
    centre: np.ndarray,
    facing: np.ndarray,
    side: np.ndarray,
    up: np.ndarray,
    dims: int,
    radius: float,
    rings: tuple[tuple[float, int], ...],
    bottom: bool,
) -> list[np.ndarray]:
    """Obstacle centres on a cup around ``centre``: its bottom towards ``facing``, open
    the other way. ``rings`` are (angle from ``facing`` in degrees, count in 3D); in 2D
    each ring is the two points at +-angle."""
    points = [centre + radius * facing] if bottom else []
    for angle, count in rings:
        a = math.radians(angle)
        if dims == 2:
            points += [
                centre + radius * (math.cos(a) * facing + s * math.sin(a) * side) for s in (1, -1)
            ]
            continue
        for k in range(count):
            b = 2 * math.pi * k / count
            across = math.cos(b) * side + math.sin(b) * up
            points.append(centre + radius * (math.cos(a) * facing + math.sin(a) * across))
    return points


TRAP_RADIUS = 6.0  # the trap cup's radius (centre to its obstacles' centres)
TRAP_OBSTACLE = 2.5  # the trap's obstacles' radius: neighbours overlap, a closed wall
TRAP_RINGS = ((40.0, 6), (80.0, 8))
GUARD_OBSTACLE = 2.5
GUARD_RINGS = ((35.0, 5), (75.0, 7))  # no obstacle straight behind the goal
SCATTER = 0.35  # as the `cluttered` preset


def _frame(rng: np.random.Generator, dims: int, world: WorldParams):
    """Start, goal, heading: drawn as the package's generator draws them."""
    start = np.zeros(3)
    yaw = rng.uniform(-math.pi, math.pi)
    elevation = rng.uniform(-world.max_elevation, world.max_elevation) if dims == 3 else 0.0
    direction = np.array(
        [
            math.cos(elevation) * math.cos(yaw),
            math.cos(elevation) * math.sin(yaw),
            math.sin(elevation),
        ]
    )
    distance = rng.uniform(world.goal_distance_min, world.goal_distance_max)
    goal = start + direction * distance
    heading_yaw = yaw + rng.uniform(-world.heading_spread, world.heading_spread)
    pitch = 0.0
    if dims == 3:
        pitch = elevation + rng.uniform(-world.heading_spread, world.heading_spread) / 3
        pitch = max(-math.pi / 2, min(math.pi / 2, pitch))
    return start, goal, direction, distance, heading_yaw, pitch


def _clear(centre, radius, start, goal, world: WorldParams) -> bool:
    return (
        norm(centre - start) > radius + world.agent_radius + world.clearance
        and norm(centre - goal) > radius + world.goal_radius + world.clearance
    )


def make_environment(
    candidate: Candidate, rng: np.random.Generator, dims: int, world: WorldParams, hazards: bool
) -> Environment:
    """One environment of ``candidate`` (``hazards``: the task senses hazards)."""
    if candidate.family == "clutter" or (candidate.paper_obstacles or candidate.paper_hazards):
        # the package's generator for the paper-style parts (obstacles along the
        # segment, or scattered for clutter; hazards along the segment)
        params = world
        if candidate.family == "clutter":
            low, high = candidate.clutter
            params = replace(world, obstacle_scatter=SCATTER, obstacles_min=low, obstacles_max=high)
        elif not candidate.paper_obstacles:
            params = replace(world, obstacles_min=0, obstacles_max=0)
        base = generate(rng, dims, params, hazards and candidate.paper_hazards)
        start, goal = base.start, base.goal
        direction = (goal - start) / norm(goal - start)
        distance = norm(goal - start)
        yaw, pitch = base.yaw, base.pitch
        obstacles = [
            (c, float(r)) for c, r in zip(base.obstacle_centers, base.obstacle_radii, strict=True)
        ]
        hazard_list = [
            (c, float(r)) for c, r in zip(base.hazard_centers, base.hazard_radii, strict=True)
        ]
    else:
        start, goal, direction, distance, yaw, pitch = _frame(rng, dims, world)
        obstacles, hazard_list = [], []
    side, up = _basis(direction, dims)
    if candidate.goal_hazard_radius and hazards:
        r = candidate.goal_hazard_radius
        offset = rng.uniform(0.0, 0.2 * r) * _random_perpendicular(rng, side, up, dims)
        hazard_list.append((goal + offset, r))
    for along in candidate.traps:
        at = along + rng.uniform(-0.05, 0.05)
        centre = start + at * distance * direction
        centre = centre + rng.uniform(0.0, 1.0) * _random_perpendicular(rng, side, up, dims)
        for c in _cup(centre, direction, side, up, dims, TRAP_RADIUS, TRAP_RINGS, bottom=True):
            obstacles.append((c, TRAP_OBSTACLE))
        if hazards:
            hazard_list.append((centre, candidate.trap_hazard_radius))
    if candidate.corridor and hazards:
        for along in (0.25, 0.5, 0.75):
            r = rng.uniform(12.0, 18.0)
            across = _random_perpendicular(rng, side, up, dims)
            centre = start + along * distance * direction
            for sign in (1.0, -1.0):
                hazard_list.append((centre + sign * (candidate.corridor + r) * across, r))
    if candidate.guard_gap:
        ring = GUARD_OBSTACLE + candidate.guard_gap
        for c in _cup(goal, direction, side, up, dims, ring, GUARD_RINGS, bottom=False):
            obstacles.append((c, GUARD_OBSTACLE))
    for _ in range(candidate.scattered):
        for _attempt in range(100):
            radius = rng.uniform(2.0, 4.0)
            along = rng.uniform(0.15, 0.85)
            offset = rng.uniform(0.0, SCATTER) * distance
            centre = start + along * distance * direction
            centre = centre + offset * _random_perpendicular(rng, side, up, dims)
            if _clear(centre, radius, start, goal, world):
                obstacles.append((centre, radius))
                break
    if not hazards:
        hazard_list = []
    return Environment(
        dims,
        start,
        float(yaw),
        float(pitch),
        goal,
        np.array([c for c, _ in obstacles], float).reshape(-1, 3),
        np.array([r for _, r in obstacles], float),
        np.array([c for c, _ in hazard_list], float).reshape(-1, 3),
        np.array([r for _, r in hazard_list], float),
    )


def generator_for(candidate: Candidate):
    def generator(task, dims, world, rng):
        if candidate.family == "paper":  # the shipped task's standard environments
            return task_environments(get_task("ca-gs-ra" if task.hazards else "ca-gs"), dims, world)
        if not task.obstacles:
            raise FuzzyevoError(f"{candidate.generator_name()}: the task must sense obstacles")
        if candidate.environments_of:  # the round-1 candidate's draws, exactly
            hierarchy = "ca-gs-ra" if task.hazards else "ca-gs"
            base = f"coordination-{candidate.environments_of}"
            rng = generator_rng(base, f"{base}-{hierarchy}", dims, 0)
        return [make_environment(candidate, rng, dims, world, task.hazards) for _ in range(COUNT)]

    generator.__doc__ = f"Coordination candidate {candidate.name}: {candidate.describe()}."
    return generator


def register(candidate: Candidate) -> dict[str, Task]:
    """Register the candidate's generator and its tasks (once); its tasks by hierarchy."""
    try:
        environment_generator(candidate.generator_name())
    except FuzzyevoError:
        register_environment_generator(candidate.generator_name(), generator_for(candidate))
    made = {}
    for hierarchy in candidate.hierarchies:
        name = candidate.task_name(hierarchy)
        try:
            made[hierarchy] = get_task(name)
            continue
        except FuzzyevoError:
            pass
        paper = get_task(hierarchy)
        settings: tuple[tuple[str, float], ...] = ()
        if hierarchy == "ca-gs-ra" and candidate.runaway_weight != RUNAWAY_WEIGHT_PAPER:
            settings = (("runaway_weight", candidate.runaway_weight),)
        made[hierarchy] = register_task(
            Task(
                name,
                ("monolithic", *LEVELS),
                obstacles=True,
                hazards=paper.hazards,
                hierarchy=str(candidate.folder() / f"{hierarchy}.toml")
                if candidate.variant or candidate.fusion
                else hierarchy,
                description=f"{paper.description}; coordination candidate: {candidate.describe()}",
                generator=candidate.generator_name(),
                fitness=paper.fitness,
                fitness_settings=settings,
            ),
            origin="studies/coordination/worlds.py",
        )
    return made
