"""A slow, plain-Python simulator of teams: the oracle of the kernel's team step.

Written again from ``docs/multi-agent/model.md``, plainly, one agent at a time with
numpy vectors, so that the tests can hold the compiled team step
(:mod:`fuzzyevo.world.team`, :func:`fuzzyevo.world.episode.step_episodes`) to it.
Each agent senses, is scored, decides and moves exactly as
:func:`fuzzyevo.world.reference.run_episode` steps its one agent (its
:func:`~fuzzyevo.world.reference.sense` and :func:`~fuzzyevo.world.reference.control`
are reused); only what the model adds for teams is written here: the agent
features (:func:`sense_team`), the lockstep order of a step, agent collisions, and
who is running, stopped or gone. Nothing of the kernel is imported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fuzzyevo.world.environments import Environment
from fuzzyevo.world.features import features
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.reference import Episode, Node, control, relative, sense, wrap
from fuzzyevo.world.sensors import ALONE

#: An agent's presence in the world (model.md, "Who is in the world").
RUNNING, STOPPED, GONE = "running", "stopped", "gone"

#: agents-near reads this many near agents as 1 (model.md: "divided by 4").
CROWD = 4


@dataclass
class TeamEpisode:
    """One team episode: per agent its :class:`~fuzzyevo.world.reference.Episode`
    (outcome, steps, fitness, path, states, commands), the team fitness (the mean of
    the agents', summed with :func:`math.fsum` so that agent order cannot change it)
    and the makespan (the step at which the last agent finished)."""

    agents: list[Episode]
    fitness: float
    makespan: int


def forward(yaw: float, pitch: float) -> np.ndarray:
    """The unit heading of yaw and pitch, as reference.run_episode moves along it."""
    return np.array(
        [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]
    )


def time_to_collision(d: np.ndarray, w: np.ndarray, reach: float) -> float | None:
    """The least ``t >= 0`` (steps) with ``|d - t w| = reach``, for the offset ``d`` of
    the other agent and the closing velocity ``w``: 0 when already within ``reach``
    and closing, None when not on a collision course (model.md's three cases)."""
    b = float(d.dot(w))
    if float(np.linalg.norm(d)) <= reach and b > 0:
        return 0.0
    a = float(w.dot(w))
    c = float(d.dot(d)) - reach * reach
    if b > 0 and a > 0 and b * b - a * c >= 0:
        return (b - math.sqrt(b * b - a * c)) / a
    return None


def sense_team(
    position: np.ndarray,
    yaw: float,
    pitch: float,
    speed: float,
    others: Sequence[tuple[np.ndarray, np.ndarray]],
    params: WorldParams,
    dims: int,
) -> dict[str, float]:
    """The agent features (model.md, "The agent sensors") of an agent at ``position``
    with its heading and ``speed``; ``others``: (position, velocity) of every other
    agent of its team that is running or stopped (a stopped one with velocity 0)."""
    three = dims == 3
    velocity = speed * forward(yaw, pitch if three else 0.0)
    reach = 2 * params.agent_radius + params.sensing_margin
    near = 0
    # (t, squared distance, x, y, z, offset): the least tuple is the agent on a
    # collision course; the position breaks ties so the team's order changes nothing
    candidates: list[tuple[float, float, float, float, float, np.ndarray]] = []
    for other, other_velocity in others:
        q = np.asarray(other, float)
        d = q - position
        if float(d.dot(d)) < params.agent_sensing_radius**2:
            near += 1
        t = time_to_collision(d, velocity - np.asarray(other_velocity, float), reach)
        if t is not None:
            candidates.append((t, float(d.dot(d)), float(q[0]), float(q[1]), float(q[2]), d))
    # the no-agent readings (DISTANT, no direction, FAR), of this dims' names only
    values = {n: v for n, v in ALONE.items() if n in features(dims)}
    values["agents-near"] = min(1.0, near / CROWD)
    if candidates:
        t, dd, _, _, _, d = min(candidates, key=lambda c: c[:5])
        values["agent-time-till-collision"] = min(1.0, t / params.collision_horizon)
        gap = (math.sqrt(dd) - 2 * params.agent_radius) / params.agent_sensing_radius
        values["agent-distance"] = min(1.0, max(0.0, gap))
        theta, phi = relative(d, yaw, pitch, three)
        if three:
            values["agent-dir-theta"], values["agent-dir-phi"] = theta, phi
            values["agent-dir-theta-abs"], values["agent-dir-phi-abs"] = abs(theta), abs(phi)
            values["agent-dir-max-abs"] = max(abs(theta), abs(phi) / 2)
        else:
            values["agent-dir"], values["agent-dir-abs"] = theta, abs(theta)
    return values


def _point(p: np.ndarray) -> tuple[float, float, float]:
    return float(p[0]), float(p[1]), float(p[2])


def _same_world(environments: Sequence[Environment]) -> None:
    """A team shares one world: the same dims, obstacles and hazards for every agent."""
    first = environments[0]
    for env in environments[1:]:
        same = env.dims == first.dims and all(
            np.array_equal(getattr(env, name), getattr(first, name))
            for name in ("obstacle_centers", "obstacle_radii", "hazard_centers", "hazard_radii")
        )
        if not same:
            raise ValueError("the agents of a team share their dims, obstacles and hazards")


def run_team_episode(
    roots: Node | Sequence[Node],
    environments: Sequence[Environment],
    params: WorldParams,
    needs_priorities: bool = False,
    max_steps: int | None = None,
    on_step: Callable[[int, int, dict[str, float], tuple[float, ...]], None] | None = None,
    fusion: str = "center-of-sums",
    obstacle_velocity: np.ndarray | None = None,
    fusion_cut: float = 0.0,
) -> TeamEpisode:
    """One team episode of ``K = len(environments)`` agents, agent ``a`` starting,
    heading and seeking its goal as ``environments[a]`` says (they share obstacles and
    hazards), steered by ``roots`` (one tree for all, or one per agent: a
    heterogeneous team). The other arguments are :func:`reference.run_episode`'s;
    ``on_step(agent, step, state, command)`` sees every decision.
    ``params.agents`` must be K."""
    k = len(environments)
    if k == 0 or params.agents != k:
        raise ValueError(f"{k} environments for a team of {params.agents} (params.agents)")
    _same_world(environments)
    trees = [roots] * k if isinstance(roots, Node) else list(roots)
    if len(trees) != k:
        raise ValueError(f"{len(trees)} controllers for a team of {k}")
    dims = environments[0].dims
    three = dims == 3
    base = environments[0].obstacle_centers
    velocity = (
        np.zeros_like(base) if obstacle_velocity is None else np.asarray(obstacle_velocity, float)
    )
    # each agent's state, as run_episode keeps its one agent's
    position = [env.start.astype(float).copy() for env in environments]
    yaw = [float(env.yaw) for env in environments]
    pitch = [float(env.pitch) if three else 0.0 for env in environments]
    speed = [params.initial_speed] * k
    fitness = [0.0] * k
    status = [RUNNING] * k
    outcome = ["timeout"] * k
    limit = params.max_steps if max_steps is None else max_steps
    steps = [limit] * k
    paths = [[_point(p)] for p in position]
    states: list[list[dict[str, float]]] = [[] for _ in range(k)]
    commands: list[list[tuple[float, ...]]] = [[] for _ in range(k)]
    for step in range(limit):
        running = [a for a in range(k) if status[a] == RUNNING]
        if not running:
            break
        centers = base + step * velocity if velocity.any() else None
        # 1-3. everyone senses the start-of-step world, is scored and decides, before
        # anyone moves: a stopped agent is met where it stopped, velocity 0
        moving = {
            b: speed[b] * forward(yaw[b], pitch[b]) if status[b] == RUNNING else np.zeros(3)
            for b in range(k)
            if status[b] != GONE
        }
        decided: dict[int, tuple[float, ...]] = {}
        for a in running:
            env = environments[a]
            state, distance, strength = sense(
                env, position[a], yaw[a], pitch[a], speed[a], params, centers
            )
            others = [(position[b], moving[b]) for b in moving if b != a]
            state.update(sense_team(position[a], yaw[a], pitch[a], speed[a], others, params, dims))
            fitness[a] -= params.distance_weight * min(distance / params.distance_cap, 1.0)
            fitness[a] -= params.runaway_weight * strength
            command = control(
                trees[a], state, dims, needs_priorities, fusion=fusion, fusion_cut=fusion_cut
            )
            states[a].append(state)
            commands[a].append(command)
            if on_step:
                on_step(a, step, state, command)
            decided[a] = command
        # 4. everyone running moves, as run_episode moves its agent
        for a in running:
            command = decided[a]
            yaw[a] = wrap(yaw[a] - command[0] * params.max_turn)
            if three:
                pitch[a] = min(
                    math.pi / 2, max(-math.pi / 2, pitch[a] + command[1] * params.max_turn)
                )
            speed[a] = min(
                params.max_speed,
                max(params.min_speed, speed[a] + command[-1] * params.max_speed_change),
            )
            position[a] = position[a] + speed[a] * forward(yaw[a], pitch[a])
            paths[a].append(_point(position[a]))
        # 5. who ends, decided from everyone's moved position before anyone leaves:
        # those that were running (moved) or are stopped (where they stopped)
        present = list(moving)
        now = base if centers is None else centers
        ended: dict[int, str] = {}
        for a in running:
            p = position[a]
            if any(
                np.sum((c - p) ** 2) < (r + params.agent_radius) ** 2
                for c, r in zip(now, environments[a].obstacle_radii, strict=True)
            ):
                ended[a] = "collision"
            elif any(
                np.sum((position[b] - p) ** 2) < (2 * params.agent_radius) ** 2
                for b in present
                if b != a
            ):
                ended[a] = "agent-collision"
            elif np.sum((environments[a].goal - p) ** 2) < params.goal_radius**2:
                ended[a] = "goal"
        for a, how in ended.items():
            outcome[a], steps[a] = how, step + 1
            if how == "goal":
                fitness[a] += params.goal_reward
                status[a] = GONE
            else:
                fitness[a] -= params.collision_penalty
                status[a] = STOPPED
    episodes = [
        Episode(outcome[a], steps[a], fitness[a], paths[a], states[a], commands[a])
        for a in range(k)
    ]
    return TeamEpisode(episodes, math.fsum(fitness) / k, max(steps))
