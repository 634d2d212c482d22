"""One agent, one step at a time, as the step loop steps it: for callers that choose
the motor commands themselves (a gymnasium environment, :mod:`fuzzyevo.envs`; a
policy learned or hand-written in Python).

The agents' states are :class:`~fuzzyevo.world.step.Agents` (one array per field of
the :class:`~fuzzyevo.world.step.Agent` record: position, heading, the cosines and
sines of the heading, carried from step to step as the step loop carries them so the
next sensing reads the same bits, speed and score) and a count of the steps taken.
:func:`agent_reset` puts agent ``i`` at an environment's start and :func:`agent_step`
applies one action; both observe into a feature row (the kernel's state columns)
with the step loop's own pieces (:func:`~fuzzyevo.world.episode.observe`: the
built-in and registered sensors; :func:`~fuzzyevo.world.step.add_step_reward`;
:func:`~fuzzyevo.world.step.act`), in its order. Given the commands the step loop
computed, an agent stepped here goes where the loop's went and scores its fitness,
to the bit (a test holds it). Its obstacles stay where ``env`` puts them (the
environments' ``obstacle_velocity`` is the step loop's: :func:`~fuzzyevo.world.step.scene_at`).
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
    COLLISION,
    GOAL,
    RUNNING,
    TIMEOUT,
    Agents,
    EnvArrays,
    act,
    add_step_reward,
    empty_agents,
    load,
    scene_at,
    store,
)
from fuzzyevo.world.team import sense_alone

__all__ = ["agent_kernels", "agent_reset", "agent_step", "agents_step", "empty_agents"]


@njit()
def agent_reset(
    agents: Agents,
    steps: np.ndarray,
    i: int,
    row: np.ndarray,
    three: bool,
    e: int,
    env: EnvArrays,
    world: KernelWorld,
    wanted: int,
) -> float:
    """Put agent ``i`` at environment ``e``'s start (no steps taken), observe into
    ``row`` and score that state; returns the score's step term (Table 2's dense
    terms, negative)."""
    agent = start_pose(env, e, three, world)
    scene = scene_at(env, False, 0, env.obstacle_centers)
    distance, strength = observe(row, three, agent, e, scene, world, wanted)
    sense_alone(row, three)  # once: no step changes an agent alone's team features
    store(agents, i, agent)
    agents[i].score = add_step_reward(0.0, distance, strength, world)
    steps[i] = 0
    return add_step_reward(0.0, distance, strength, world)


@njit()
def agent_step(
    agents: Agents,
    steps: np.ndarray,
    i: int,
    row: np.ndarray,
    action: np.ndarray,
    three: bool,
    e: int,
    env: EnvArrays,
    world: KernelWorld,
    wanted: int,
) -> tuple[int, float, float]:
    """Apply ``action`` (the motor commands: turn, in 3D pitch, then speed; each in
    [-1, 1]) to agent ``i`` observed last, end the episode if it ends (a timeout
    after ``max_steps`` steps), and observe the new state into ``row`` (also at the
    end: the last observation). Returns ``(ended, terminal, step_term)``: RUNNING,
    GOAL, COLLISION or TIMEOUT; the terminal reward (0 unless GOAL or COLLISION); and
    the new state's step term, scored only while the episode goes on (0 otherwise)."""
    lift = action[1] if three else 0.0
    scene = scene_at(env, False, 0, env.obstacle_centers)
    agent, ended = act(
        three, load(agents, i), action[0], lift, action[action.shape[0] - 1], e, scene, world
    )
    store(agents, i, agent)
    steps[i] += 1
    terminal = 0.0
    if ended == COLLISION:
        terminal = -world.collision_penalty
    elif ended == GOAL:
        terminal = world.goal_reward
    if ended == RUNNING and steps[i] >= world.max_steps:
        ended = TIMEOUT
    distance, strength = observe(row, three, agent, e, scene, world, wanted)
    step_term = 0.0
    if ended == RUNNING:
        agents[i].score = add_step_reward(agent.score, distance, strength, world)
        step_term = add_step_reward(0.0, distance, strength, world)
    return ended, terminal, step_term


@njit()
def agents_step(
    agents: Agents,
    steps: np.ndarray,
    rows: np.ndarray,
    actions: np.ndarray,
    three: bool,
    es: np.ndarray,
    env: EnvArrays,
    world: KernelWorld,
    wanted: int,
    ended: np.ndarray,
    terminal: np.ndarray,
    step_term: np.ndarray,
    stepping: np.ndarray,
) -> None:
    """:func:`agent_step` for each agent ``i`` with ``stepping[i]`` (``rows[i]``,
    ``actions[i]``, in environment ``es[i]``), into ``ended[i]``, ``terminal[i]`` and
    ``step_term[i]``: many agents in one call (a vectorized environment). The others
    are left as they are (an agent whose episode ended within a repeated action)."""
    for i in range(es.shape[0]):
        if not stepping[i]:
            continue
        ended[i], terminal[i], step_term[i] = agent_step(
            agents, steps, i, rows[i], actions[i], three, es[i], env, world, wanted
        )


@functools.cache
def agent_kernels(user: tuple[sensors.Sensor, ...]) -> tuple[Any, Any, Any]:
    """``(agent_reset, agent_step, agents_step)`` computing the registered sensors
    ``user`` too: the default ones when there are none, else copies made once per set."""
    if not user:
        return agent_reset, agent_step, agents_step
    observe_all = observing(user)
    step = _rebound(agent_step, observe=observe_all)
    return _rebound(agent_reset, observe=observe_all), step, _rebound(agents_step, agent_step=step)
