"""One team, one step at a time, as the step loop steps it: for callers that choose
every agent's motor commands themselves (a PettingZoo environment,
:mod:`fuzzyevo.envs`; ORCA; a policy in Python).

The team is K agents (``world.agents``) in K consecutive environment rows that share
their obstacles (:mod:`fuzzyevo.world.teams`). :func:`team_reset` puts them at their
starts, senses and scores; :func:`team_step` moves every running agent by its
commands, decides collisions and goals from everyone's moved position, and senses
the agents still running, with the step loop's own pieces in its order
(:func:`~fuzzyevo.world.episode.observe`, :func:`~fuzzyevo.world.team.sense_team`,
:func:`~fuzzyevo.world.step.move`, :func:`~fuzzyevo.world.team.met_agent`,
:func:`~fuzzyevo.world.step.settle`; docs/multi-agent/model.md). Given the commands
the loop computed, a team stepped here goes where the loop's went and scores its
fitness, to the bit (a test holds it). Obstacles stay where ``env`` puts them.

Arrays of one team (length K): ``agents`` (:data:`~fuzzyevo.world.step.Agents`),
``presence`` (:mod:`fuzzyevo.world.team`), ``ended`` (RUNNING until the agent's
episode ends, then its outcome), ``steps`` (steps taken), ``rows`` (K, state columns).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from fuzzyevo.jit import njit
from fuzzyevo.world import sensors
from fuzzyevo.world.episode import _rebound, observe, observing, start_pose
from fuzzyevo.world.params import KernelWorld
from fuzzyevo.world.step import (
    AGENT_COLLISION,
    COLLISION,
    GOAL,
    RUNNING,
    TIMEOUT,
    Agents,
    EnvArrays,
    add_step_reward,
    load,
    move,
    scene_at,
    settle,
    store,
)
from fuzzyevo.world.team import GONE, PRESENT_RUNNING, PRESENT_STOPPED, met_agent, sense_team

__all__ = ["team_kernels", "team_observe", "team_observer", "team_reset", "team_step"]


@njit(inline="always")
def _sense_running(
    agents: Agents,
    presence: np.ndarray,
    ended: np.ndarray,
    rows: np.ndarray,
    three: bool,
    first: int,
    scene: Any,
    world: KernelWorld,
    wanted: int,
    step_term: np.ndarray,
) -> None:
    """Sense every running agent into its row and score that state (its step term)."""
    for i in range(agents.shape[0]):
        step_term[i] = 0.0
        if ended[i] != RUNNING:
            continue
        agent = load(agents, i)
        distance, strength = observe(rows[i], three, agent, first + i, scene, world, wanted)
        sense_team(rows[i], three, agent, i, agents, presence, world, wanted)
        agents[i].score = add_step_reward(agent.score, distance, strength, world)
        step_term[i] = add_step_reward(0.0, distance, strength, world)


@njit()
def team_reset(
    agents: Agents,
    presence: np.ndarray,
    ended: np.ndarray,
    steps: np.ndarray,
    rows: np.ndarray,
    three: bool,
    first: int,
    env: EnvArrays,
    world: KernelWorld,
    wanted: int,
    step_term: np.ndarray,
) -> None:
    """Put the team of environment rows ``first .. first + K - 1`` at its starts,
    sense and score; ``step_term[i]``: agent ``i``'s first step term."""
    for i in range(agents.shape[0]):
        store(agents, i, start_pose(env, first + i, three, world))
        agents[i].score = 0.0
        presence[i] = PRESENT_RUNNING
        ended[i] = RUNNING
        steps[i] = 0
    scene = scene_at(env, False, 0, env.obstacle_centers)
    _sense_running(agents, presence, ended, rows, three, first, scene, world, wanted, step_term)


@njit()
def team_step(
    agents: Agents,
    presence: np.ndarray,
    ended: np.ndarray,
    steps: np.ndarray,
    rows: np.ndarray,
    actions: np.ndarray,
    three: bool,
    first: int,
    env: EnvArrays,
    world: KernelWorld,
    wanted: int,
    terminal: np.ndarray,
    step_term: np.ndarray,
) -> None:
    """Apply ``actions[i]`` (turn, in 3D pitch, then speed; each in [-1, 1]) to every
    running agent ``i``, end the episodes that end (a timeout after ``max_steps``),
    and sense the agents still running. ``terminal[i]``: the terminal reward of an
    agent whose episode ended in this step (0 otherwise); ``step_term[i]``: the new
    state's step term of an agent still running (0 otherwise)."""
    k = agents.shape[0]
    n_action = actions.shape[1]
    scene = scene_at(env, False, 0, env.obstacle_centers)
    moving = np.zeros(k, np.bool_)
    met = np.zeros(k, np.bool_)
    for i in range(k):
        terminal[i] = 0.0
        if ended[i] == RUNNING:
            moving[i] = True
            lift = actions[i, 1] if three else 0.0
            moved = move(
                three, load(agents, i), actions[i, 0], lift, actions[i, n_action - 1], world
            )
            store(agents, i, moved)
    for i in range(k):
        if moving[i]:
            met[i] = met_agent(i, agents, presence, world)
    for i in range(k):
        if not moving[i]:
            continue
        agent, outcome = settle(load(agents, i), first + i, scene, world, met[i])
        store(agents, i, agent)
        steps[i] += 1
        if outcome in (COLLISION, AGENT_COLLISION):
            terminal[i] = -world.collision_penalty
            presence[i] = PRESENT_STOPPED
        elif outcome == GOAL:
            terminal[i] = world.goal_reward
            presence[i] = GONE
        elif steps[i] >= world.max_steps:
            outcome = TIMEOUT
        ended[i] = outcome
    _sense_running(agents, presence, ended, rows, three, first, scene, world, wanted, step_term)


@njit()
def team_observe(
    agents: Agents,
    presence: np.ndarray,
    which: np.ndarray,
    rows: np.ndarray,
    three: bool,
    first: int,
    env: EnvArrays,
    world: KernelWorld,
    wanted: int,
) -> None:
    """Sense agent ``i`` into ``rows[i]`` where ``which[i]``, unscored: the last
    observation of an agent whose episode ended in the step just taken (which
    :func:`team_step`, like the step loop, senses no more), as a single agent's last
    is (:func:`~fuzzyevo.world.agent.agent_step`). It changes no agent's fate."""
    scene = scene_at(env, False, 0, env.obstacle_centers)
    for i in range(agents.shape[0]):
        if which[i]:
            agent = load(agents, i)
            observe(rows[i], three, agent, first + i, scene, world, wanted)
            sense_team(rows[i], three, agent, i, agents, presence, world, wanted)


@functools.cache
def team_observer(user: tuple[sensors.Sensor, ...]) -> Any:
    """:func:`team_observe` computing the registered sensors ``user`` too."""
    return _rebound(team_observe, observe=observing(user)) if user else team_observe


@functools.cache
def team_kernels(user: tuple[sensors.Sensor, ...]) -> tuple[Any, Any]:
    """``(team_reset, team_step)`` computing the registered sensors ``user`` too."""
    if not user:
        return team_reset, team_step
    sense_running = _rebound(_sense_running, observe=observing(user))
    return (
        _rebound(team_reset, _sense_running=sense_running),
        _rebound(team_step, _sense_running=sense_running),
    )
