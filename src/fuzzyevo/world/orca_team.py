"""ORCA as a team's controller (issue 23 item 3): the field's non-learned standard
for multi-agent navigation, driving fuzzyevo's agents, in 2D.

Every step, from the team's state at the start of the step (as every agent senses
it), :func:`~fuzzyevo.world.orca.orca_step` gives each running agent a new velocity:
its preferred velocity points at its goal at ``max_speed``; its neighbours are the
other running agents within ``neighbour_distance`` (responsibility 1/2), and the
stopped agents and the obstacles are static circles (responsibility 1). Our agents
are not holonomic: an agent turns toward that velocity's direction by at most
``max_turn`` a step and changes its speed by at most ``max_speed_change``, so the
commands are

    turn = clamp(-wrap(atan2(v) - yaw) / max_turn, -1, 1)
    faster = clamp((clamp(|v|, min_speed, max_speed) - speed) / max_speed_change, -1, 1)

and the team is stepped with :func:`~fuzzyevo.world.team_agent.team_step`, so it
is scored, collides and arrives exactly as a fuzzy team does. ORCA's guarantee
(no collision) assumes agents that take the velocity they chose; these cannot, which
is why :class:`OrcaSettings` inflates the radius ORCA plans with. Hazards are not
ORCA's concern: it ignores them (they still cost fitness where a task has them).

The settings below were fixed before ORCA was first run in a task's worlds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.episode import env_arrays
from fuzzyevo.world.features import angle_bits, features
from fuzzyevo.world.orca import orca_step
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.step import RUNNING, empty_agents
from fuzzyevo.world.team import PRESENT_STOPPED


@dataclass(frozen=True)
class OrcaSettings:
    """ORCA's parameters, in world units and steps.

    margin: added to the agent radius (and to the obstacles') for planning, because
        an agent reaches its chosen velocity only over several steps.
    time_horizon: steps ahead within which ORCA avoids other agents (and obstacles).
    neighbour_distance: the agents and obstacles (surface) ORCA considers.
    """

    margin: float = 0.5
    time_horizon: float = 30.0
    neighbour_distance: float = 10.0


def _wrap(angle: float) -> float:
    while angle > math.pi:
        angle -= 2.0 * math.pi
    while angle <= -math.pi:
        angle += 2.0 * math.pi
    return angle


def commands_toward(
    velocity: np.ndarray, yaw: float, speed: float, params: WorldParams
) -> tuple[float, float]:
    """The (turn, faster) commands that steer an agent toward ``velocity`` (2D)."""
    target_speed = math.hypot(float(velocity[0]), float(velocity[1]))
    turn = 0.0
    if target_speed > 0.0:
        target = math.atan2(float(velocity[1]), float(velocity[0]))
        turn = max(-1.0, min(1.0, -_wrap(target - yaw) / params.max_turn))
    wanted = min(params.max_speed, max(params.min_speed, target_speed))
    change = params.max_speed_change
    faster = max(-1.0, min(1.0, (wanted - speed) / change)) if change > 0 else 0.0
    return turn, faster


class OrcaPaths(NamedTuple):
    """What :func:`run_orca` records: ``path[a, t]`` is agent ``a``'s position (3
    columns), yaw, pitch and speed after ``t`` steps, ``commands[a, t]`` the turn and
    speed change it acted on from there (NaN where nothing was)."""

    path: np.ndarray  # (agents, max_steps + 1, 6)
    commands: np.ndarray  # (agents, max_steps + 1, 2)


def orca_paths(agents: int, params: WorldParams) -> OrcaPaths:
    """Empty (NaN) storage for :func:`run_orca` to record ``agents`` agents into."""
    steps = int(params.max_steps) + 1
    return OrcaPaths(np.full((agents, steps, 6), np.nan), np.full((agents, steps, 2), np.nan))


def _keep(record: OrcaPaths, agents: np.ndarray, which: np.ndarray, first: int, steps) -> None:
    for i in which:
        r = agents[i]
        record.path[first + i, steps[i]] = (r["px"], r["py"], r["pz"], r["yaw"], 0.0, r["speed"])


def run_orca(
    environments: EnvironmentBatch,
    params: WorldParams,
    settings: OrcaSettings | None = None,
    record: OrcaPaths | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every team world of ``environments`` (team-major, ``params.agents`` a team)
    driven by ORCA: per agent ``(outcome, steps, fitness)``, as the step loop gives
    them. ``record`` (:func:`orca_paths`): also every agent's state after each step
    and the commands it acted on, written into it."""
    from fuzzyevo.world.sensors import user_sensors
    from fuzzyevo.world.team_agent import team_kernels

    if environments.dims != 2:
        raise FuzzyevoError("--controller orca: ORCA is 2D here (van den Berg et al.'s algorithm)")
    settings = settings or OrcaSettings()
    k = int(params.agents)
    if len(environments) % k:
        raise FuzzyevoError(f"{len(environments)} environments are not whole teams of {k}")
    reset, step = team_kernels(user_sensors())
    env = env_arrays(environments)
    world = params.kernel_record()
    wanted = 0
    for bits in angle_bits(2):
        wanted |= bits
    width = len(features(2))
    n = len(environments)
    outcome = np.zeros(n, np.int64)
    steps_taken = np.zeros(n, np.int64)
    fitness = np.zeros(n)
    radius = params.agent_radius + settings.margin
    for team in range(n // k):
        first = team * k
        agents = empty_agents(k)
        presence = np.zeros(k, np.int64)
        ended = np.zeros(k, np.int64)
        steps = np.zeros(k, np.int64)
        rows = np.zeros((k, width))
        terminal = np.zeros(k)
        step_term = np.zeros(k)
        reset(agents, presence, ended, steps, rows, False, first, env, world, wanted, step_term)
        if record is not None:
            _keep(record, agents, np.arange(k), first, steps)
        count = int(environments.obstacle_count[first])
        static_centres = environments.obstacle_centers[first, :count, :2]
        static_radii = environments.obstacle_radii[first, :count] + settings.margin
        goals = environments.goal[first : first + k, :2]
        while (ended == RUNNING).any():
            running = np.flatnonzero(ended == RUNNING)
            stopped = np.flatnonzero(presence == PRESENT_STOPPED)
            pos = np.stack([agents["px"], agents["py"]], axis=1)
            vel = np.stack([agents["speed"] * agents["cy"], agents["speed"] * agents["sy"]], axis=1)
            new = orca_step(
                pos[running],
                vel[running],
                goals[running],
                radius,
                params.max_speed,
                settings.time_horizon,
                1.0,
                neighbour_distance=settings.neighbour_distance,
                obstacle_positions=np.concatenate([static_centres, pos[stopped]]),
                obstacle_radii=np.concatenate([static_radii, np.full(len(stopped), radius)]),
            )
            actions = np.zeros((k, 2))
            for row, i in enumerate(running):
                actions[i] = commands_toward(
                    new[row], float(agents["yaw"][i]), float(agents["speed"][i]), params
                )
            if record is not None:
                record.commands[first + running, steps[running]] = actions[running]
            step(
                agents,
                presence,
                ended,
                steps,
                rows,
                actions,
                False,
                first,
                env,
                world,
                wanted,
                terminal,
                step_term,
            )
            if record is not None:
                _keep(record, agents, running, first, steps)
        outcome[first : first + k] = ended
        steps_taken[first : first + k] = steps
        fitness[first : first + k] = agents["score"]
    return outcome, steps_taken, fitness
