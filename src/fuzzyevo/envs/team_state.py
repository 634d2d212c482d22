"""One team world's episode in a :class:`~fuzzyevo.envs.team_env.TeamEnv`: the step
loop's own arrays for the team (:mod:`fuzzyevo.world.team_agent`: one row per agent),
reset and stepped by its kernels, and each agent's reward as TaskEnv pays one agent
(:class:`TeamState`). No PettingZoo here: the environment's module imports it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fuzzyevo.world import sensors
from fuzzyevo.world.features import features
from fuzzyevo.world.simulator import OUTCOMES
from fuzzyevo.world.step import RUNNING, TIMEOUT, empty_agents
from fuzzyevo.world.team_agent import team_kernels, team_observer

__all__ = ["TeamState"]


class TeamState:
    """A team of ``k`` agents in ``dims``-D worlds, scored by ``world`` (the task's
    kernel record): every agent's row (position, heading, speed, score), who is
    running, each one's steps and sensed state, its path so far, and the reward it is
    owed. The reward of a step is the step term of the state the agent acted in (paid
    by the step that acts in it) plus the terminal term of the step its episode ends
    in, so an agent's return is its fitness (up to the order of the additions; its
    score is the kernel's own sum, to the bit)."""

    def __init__(self, k: int, dims: int, world: Any) -> None:
        self.k = k
        self.three = dims == 3
        self.world = world
        self._reset, self._step = team_kernels(sensors.user_sensors())
        self._observe = team_observer(sensors.user_sensors())
        self.agents = empty_agents(k)
        self.presence = np.zeros(k, np.int64)
        self.ended = np.full(k, TIMEOUT, np.int64)  # no episode yet: step needs a reset
        self.steps = np.zeros(k, np.int64)
        self.rows = np.zeros((k, len(features(dims))))
        self.terminal = np.zeros(k)
        self.step_term = np.zeros(k)
        self.pending = np.zeros(k)  # each state's step term, paid by the next step
        self.arrays: tuple[int, Any] = (0, None)  # the team's first row, the env arrays
        self.paths: list[list[np.ndarray]] = []

    def reset(self, first: int, env: Any) -> None:
        """Every agent at its start in the team world whose agents are rows ``first`` ..
        ``first + k - 1`` of ``env`` (:func:`~fuzzyevo.world.episode.env_arrays`),
        sensed."""
        self.arrays = (first, env)
        self._reset(
            self.agents,
            self.presence,
            self.ended,
            self.steps,
            self.rows,
            self.three,
            first,
            env,
            self.world,
            sensors.WANT_ALL,
            self.step_term,
        )
        self.pending = self.step_term.copy()
        self.paths = [[self.position(i)] for i in range(self.k)]

    def step(self, commands: np.ndarray, live: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """One lockstep step of the running agents ``live`` (their rows) by ``commands``
        (one row per agent): which of the team's agents ended in it (a mask), and each
        agent's reward for it (the others' 0 is meaningless). The agents that ended are
        sensed again after the step (their last observation)."""
        first, env = self.arrays
        self._step(
            self.agents,
            self.presence,
            self.ended,
            self.steps,
            self.rows,
            commands,
            self.three,
            first,
            env,
            self.world,
            sensors.WANT_ALL,
            self.terminal,
            self.step_term,
        )
        ended = np.zeros(self.k, np.bool_)
        for i in live:
            ended[i] = self.ended[i] != RUNNING
            self.paths[i].append(self.position(i))
        if ended.any():  # their last observation (team_step senses only the running)
            self._observe(
                self.agents,
                self.presence,
                ended,
                self.rows,
                self.three,
                first,
                env,
                self.world,
                sensors.WANT_ALL,
            )
        rewards = self.pending + self.terminal
        self.pending = self.step_term.copy()
        return ended, rewards

    def position(self, i: int) -> np.ndarray:
        agents = self.agents
        return np.array([agents["px"][i], agents["py"][i], agents["pz"][i]])

    @property
    def fitness(self) -> np.ndarray:
        """Each agent's fitness so far (the kernel's sums, to the bit)."""
        return self.agents["score"].copy()

    @property
    def team_fitness(self) -> float:
        """The agents' mean fitness, ``math.fsum`` over K (order-free, as
        :func:`~fuzzyevo.world.teams.team_outcomes`)."""
        return math.fsum(float(f) for f in self.agents["score"]) / self.k

    @property
    def outcomes(self) -> list[str]:
        """Each agent's outcome (``running`` while its episode goes on)."""
        return ["running" if e == RUNNING else OUTCOMES[int(e)] for e in self.ended]
