"""A multi-agent task as a PettingZoo :class:`~pettingzoo.ParallelEnv`: one team world
at a time, every agent stepped at once (``pip install fuzzyevo[rl]``; PettingZoo is
imported by this module only, not by :mod:`fuzzyevo.envs`).

``TeamEnv(task, dims, agents=K)`` (or :func:`parallel_env`, PettingZoo's factory name:
PettingZoo has no registry of ids as gymnasium has) is a team world of a multi-agent
task (:attr:`Task.multi_agent <fuzzyevo.behaviors.tasks.Task.multi_agent>`): K agents
(``agents``, 2 to 16; the task's team size by default), ``agent_0`` .. ``agent_{K-1}``
(:attr:`possible_agents`), in the K consecutive environments of one team world of the
task's set (:mod:`fuzzyevo.world.teams`), stepped in lockstep by the step loop's own
pieces (:mod:`fuzzyevo.world.team_agent`; the model: docs/multi-agent/model.md).

Everything per agent is :class:`~fuzzyevo.envs.TaskEnv`'s for one agent:

- **Observation** (a ``Box`` per agent, float64): the agent's sensed features, the
  team sensors' included (:func:`~fuzzyevo.world.sensors.observed_features` with
  ``team=True``, in the sensor table's order; :attr:`observation_names`), each within
  its fuzzy variable's range: TaskEnv's 9 (3D: 18), then in 2D ``agent-dir``,
  ``agent-time-till-collision``, ``agent-distance``, ``agents-near``,
  ``agent-dir-abs`` (14 in all), in 3D ``agent-dir-theta``, ``agent-dir-phi``,
  ``agent-time-till-collision``, ``agent-distance``, ``agents-near``,
  ``agent-dir-theta-abs``, ``agent-dir-phi-abs``, ``agent-dir-max-abs`` (26; a
  registered sensor's features follow).
- **Action** (a ``Box`` in [-1, 1] per agent): the motor commands, or with
  ``action="doa"`` the DOAs of the hierarchy's top-level behaviors as ``(a + 1) / 2``
  (:func:`~fuzzyevo.envs.actions.doa_of_action`), the agent's motor commands then the
  hand-made primitives' fused by Center of Sums in that agent's state, as TaskEnv's
  (:meth:`step_doas` takes the DOAs themselves, for the kernel's episodes to the bit).
- **Reward**: each agent's own Table 2 terms, as TaskEnv pays one agent: the step term
  of the state it acted in (the distance and runaway terms), plus ``+goal_reward`` or
  ``-collision_penalty`` (an obstacle or another agent) on the step its episode ends.
  So an agent's return is its fitness in the batch kernel (up to the order of the
  additions: ``info["fitness"]`` is the kernel's own sum, to the bit) and the mean of
  the agents' returns is the team fitness (:attr:`team_fitness`, ``math.fsum`` of the
  agents' fitness over K, as :func:`~fuzzyevo.world.teams.team_outcomes` has it). No
  reward is shared: a team reward is the caller's to form from these.
- **The end of an agent's episode**: ``terminations[a]`` on its goal, a collision or an
  agent collision, ``truncations[a]`` at ``max_steps``; its ``info`` then carries
  ``"outcome"`` (``goal``, ``collision``, ``agent-collision``, ``timeout``). The step's
  dicts still have the agent (its last observation, sensed after the step as TaskEnv's
  last is, and its last reward); then it leaves :attr:`agents`, as the Parallel API has
  it. ``step`` takes an action for every agent in :attr:`agents` (an ended agent's is
  ignored). In the world an agent at its goal is gone; one that collided stays where it
  stopped, an obstacle the others sense and can meet (the model). The infos of the step
  in which the team's last episodes end also carry ``"team_fitness"``; a ``step``
  after it raises ``gymnasium.error.ResetNeeded``.
- ``info`` of every agent at every step: ``"team"`` (the team world's index),
  ``"steps"`` and ``"fitness"`` (its score so far).

Splits: as TaskEnv's, over team worlds: ``TeamEnv(..., seed=S, split="train" |
"validation" | "test")`` draws only from the team worlds a GE run with seed ``S``
trains, validates or tests on (a fold of a team set is whole teams: fold ``f`` of 40
team worlds is worlds ``4 f .. 4 f + 3``); ``folds=[f, ...]`` names the folds;
:attr:`candidates` lists the split's team worlds. ``seed`` chooses the folds only;
``reset(seed=...)`` seeds the draws. ``reset(options={"team": t})`` picks team world
``t``, ``{"fold": f}`` one of fold ``f``'s (or of a list of folds), ``{"generated":
True}`` a new one from the task's generator and the seeded generator; no option draws
one of the split's. Other option keys are ignored with a warning (PettingZoo's own
test passes one).

The world (``world``: a preset name or :class:`~fuzzyevo.world.params.WorldParams`;
``world_params``: fields over it) and the environments (default: the task's standard
set for the team size, ``task_environments``; given: a flat team-major list, checked
by :func:`~fuzzyevo.world.teams.check_team`) are the constructor's, as in TaskEnv.
``agents`` sets the team size over the world's (as ``--agents K`` over ``--world``).

``render_mode="rgb_array"``: :meth:`render` draws the team world and every agent's
path so far, coloured by its outcome (blue while it runs), as the trajectory figures
draw one (:func:`~fuzzyevo.viz.paths.render_team_frame`). No global :meth:`state`
(PettingZoo's optional centralized state) is offered.

Bad input is refused with one line: a single-agent task (a
:class:`~fuzzyevo.behaviors.tasks.TaskError`: its environment is TaskEnv), a team size
outside 2 to 16 (a :class:`~fuzzyevo.world.teams.TeamError`), a bad split
(:class:`~fuzzyevo.envs.SplitError`), a bad world parameter; a bad action (another
shape, not finite, outside its box; none for an agent in :attr:`agents`; one for an
agent not in the team) is a ``ValueError`` naming the agent.

The pieces (none imports PettingZoo): :mod:`~fuzzyevo.envs.team_worlds` (the team size,
and the team world a reset picks), :mod:`~fuzzyevo.envs.team_spaces` (the observation
and the action, and a step's actions made motor commands) and
:mod:`~fuzzyevo.envs.team_state` (the team's episode in the step loop's arrays, and the
rewards).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding

try:
    from pettingzoo import ParallelEnv
except ImportError as error:  # pragma: no cover - the rl extra is not installed
    raise ImportError(
        "fuzzyevo.envs.team_env needs pettingzoo: pip install 'fuzzyevo[rl]'"
    ) from error

from fuzzyevo.behaviors.tasks import Task, get_task, task_environments
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.envs.actions import ACTIONS
from fuzzyevo.envs.splits import split_environments
from fuzzyevo.envs.team_spaces import (
    TeamActions,
    agent_names,
    known_agent,
    observation_box,
    team_observation_names,
)
from fuzzyevo.envs.team_state import TeamState
from fuzzyevo.envs.team_worlds import generate_team, pick_team, team_params
from fuzzyevo.experiment.folds import DEFAULT_TRAINING_FOLDS
from fuzzyevo.world import sensors
from fuzzyevo.world.environments import Environment, EnvironmentBatch
from fuzzyevo.world.episode import env_arrays
from fuzzyevo.world.geometry import geometry
from fuzzyevo.world.params import WorldParameterError, WorldParams
from fuzzyevo.world.presets import world_preset
from fuzzyevo.world.simulator import OUTCOMES
from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL, RUNNING, TIMEOUT
from fuzzyevo.world.teams import check_team

__all__ = ["TeamEnv", "agent_names", "parallel_env", "team_observation_names", "team_params"]

#: A step's observations, rewards, terminations, truncations and infos, by agent.
Step = tuple[
    dict[str, np.ndarray],
    dict[str, float],
    dict[str, bool],
    dict[str, bool],
    dict[str, dict[str, Any]],
]
#: The outcomes that terminate an agent's episode (a timeout truncates it).
TERMINAL = (GOAL, COLLISION, AGENT_COLLISION)


class TeamEnv(ParallelEnv):
    """One multi-agent task's team worlds as a PettingZoo Parallel environment (the
    module says what is what)."""

    metadata: dict[str, Any] = {  # noqa: RUF012
        "name": "fuzzyevo_team_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 30,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        task: str | Task,
        dims: int = 2,
        agents: int | None = None,
        world: str | WorldParams = "paper",
        world_params: Mapping[str, float] | None = None,
        environments: Sequence[Environment] | None = None,
        render_mode: str | None = None,
        action: str = "motor",
        hierarchy: str | Hierarchy | None = None,
        seed: int | None = None,
        split: str | None = None,
        folds: Sequence[int] | None = None,
        training_folds: int = DEFAULT_TRAINING_FOLDS,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode is 'rgb_array' or None, not {render_mode!r}")
        if action not in ACTIONS:
            raise ValueError(f"action is one of {', '.join(ACTIONS)}, not {action!r}")
        self.render_mode = render_mode
        self.action = action
        self.task = get_task(task) if isinstance(task, str) else task
        self.dims = sensors.check_dims(dims)
        params = world_preset(world) if isinstance(world, str) else world
        if world_params:
            try:
                params = replace(params, **dict(world_params))  # type: ignore[arg-type]
            except WorldParameterError as error:  # a misspelt name too: the CLI's message
                raise type(error)(f"world_params: {error}") from None
        self.params = team_params(self.task, params, agents)
        #: the team size K
        self.team_size = k = int(self.params.agents)
        if environments is None:
            environments = task_environments(self.task, self.dims, self.params)
        else:
            environments = list(environments)
            if not environments or any(e.dims != self.dims for e in environments):
                raise ValueError(f"the environments must be {self.dims}D, and some")
            check_team(environments, self.params, "environments")
        self.environments = tuple(environments)
        #: how many team worlds the environments are (K consecutive ones each)
        self.teams = len(self.environments) // k
        #: the team worlds a reset draws from (a run's split, or all), by index
        self.candidates = split_environments(self.teams, seed, split, folds, training_folds)
        self.split = split
        self._env = env_arrays(EnvironmentBatch.of(list(self.environments)))
        # the team's state (world.team_agent): one row per agent
        self._state = TeamState(k, self.dims, self.task.scored(self.params).kernel_record())

        self.possible_agents = agent_names(k)
        self.agents: list[str] = []
        self.observation_names = team_observation_names(self.dims)
        self._observed = np.array(
            [sensors.column(self.dims, n) for n in self.observation_names], np.int64
        )
        self._actions = TeamActions(self.task, self.dims, action, hierarchy)
        self.motor_names = self._actions.motor_names
        self.action_names = self._actions.names
        if action == "doa":
            self.hierarchy = self._actions.hierarchy
        # a space object per agent, the same at every call (PettingZoo seeds them so)
        self.observation_spaces = {
            a: observation_box(self.observation_names) for a in self.possible_agents
        }
        self.action_spaces = {a: self._actions.box() for a in self.possible_agents}
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._team = -1
        self._generated: list[Environment] = []
        self._np_random: np.random.Generator | None = None
        self._np_random_seed: int | None = None

    # ------------------------------------------------------------ the Parallel API

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[known_agent(agent, self._index)]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[known_agent(agent, self._index)]

    @property
    def np_random(self) -> np.random.Generator:
        """The generator of the draws (seeded by ``reset(seed=...)``; unseeded before)."""
        if self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        self._team = pick_team(
            options, self.candidates, self.teams, self.split, lambda: self.np_random
        )
        first, env = self._team * self.team_size, self._env
        if self._team < 0:  # a new team world: the only one of its arrays
            self._generated = generate_team(self.task, self.dims, self.params, self.np_random)
            first, env = 0, env_arrays(EnvironmentBatch.of(self._generated))
        self._state.reset(first, env)
        self.agents = list(self.possible_agents)
        return (
            {a: self._observation(i) for i, a in enumerate(self.agents)},
            {a: self._info(i) for i, a in enumerate(self.agents)},
        )

    def step(self, actions: Mapping[str, Any]) -> Step:
        return self._advance(actions, given_doas=False)

    def step_doas(self, doas: Mapping[str, Any]) -> Step:
        """:meth:`step` with each agent's DOAs themselves (in [0, 1]) instead of the
        actions that map to them, for a controller that gives DOAs
        (:meth:`fuzzyevo.envs.FuzzyPolicy.doas`): no rounding in between, so the team's
        episode is the batch kernel's to the bit (``action="doa"`` only)."""
        if self.action != "doa":
            raise ValueError("step_doas is for action='doa' environments")
        return self._advance(doas, given_doas=True)

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the team world and every agent's path so far (None without a
        mode)."""
        if self.render_mode is None:
            return None
        # the picture is viz's (matplotlib): imported only by a render
        from fuzzyevo.viz.paths import render_team_frame

        team = self.current_team()
        goal_radius = self.params.goal_radius
        state = self._state
        outcomes = self.outcomes if state.paths else ["running"] * len(team)
        paths = [np.array(p) for p in state.paths] or [np.zeros((1, 3))] * len(team)
        step = int(state.steps.max()) if state.paths else 0
        title = f"{self.task.name} {self.dims}D, {len(team)} agents, step {step}"
        return render_team_frame([geometry(e, goal_radius) for e in team], paths, outcomes, title)

    def close(self) -> None:
        """Nothing to release (no window, no process)."""

    # ------------------------------------------------------------ the team

    @property
    def team(self) -> int:
        """The index of the current episode's team world (-1 before a reset, and for
        a generated one)."""
        return self._team

    def current_team(self) -> list[Environment]:
        """The environments of the team world under way (or the last one), one per
        agent."""
        if self._team == -1 and self._generated:
            return list(self._generated)
        if self._team < 0:
            raise ResetNeeded("no episode yet: call reset()")
        k = self.team_size
        return list(self.environments[self._team * k : (self._team + 1) * k])

    @property
    def fitness(self) -> np.ndarray:
        """Each agent's fitness so far (the kernel's sums, to the bit)."""
        return self._state.fitness

    @property
    def team_fitness(self) -> float:
        """The team fitness so far: the agents' mean, ``math.fsum`` over K (order-free,
        as :func:`~fuzzyevo.world.teams.team_outcomes`)."""
        return self._state.team_fitness

    @property
    def outcomes(self) -> list[str]:
        """Each agent's outcome (``running`` while its episode goes on)."""
        return self._state.outcomes

    # ------------------------------------------------------------ the pieces

    def _observation(self, i: int) -> np.ndarray:
        return self._state.rows[i, self._observed]

    def _info(self, i: int) -> dict[str, Any]:
        return {
            "team": self._team,
            "steps": int(self._state.steps[i]),
            "fitness": float(self._state.agents["score"][i]),
        }

    def _advance(self, actions: Mapping[str, Any], given_doas: bool) -> Step:
        if not self.agents:
            raise ResetNeeded(
                "every agent's episode has ended (or none began): call reset() before step()"
            )
        state = self._state
        commands = self._actions.commands(actions, self.agents, self._index, state.rows, given_doas)
        live = list(self.agents)
        indices = [self._index[a] for a in live]
        ended, paid = state.step(commands, indices)
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        for agent, i in zip(live, indices, strict=True):
            observations[agent] = self._observation(i)
            rewards[agent] = float(paid[i])
            outcome = int(state.ended[i])
            terminations[agent] = outcome in TERMINAL
            truncations[agent] = outcome == TIMEOUT
            infos[agent] = self._info(i)
            if outcome != RUNNING:
                infos[agent]["outcome"] = OUTCOMES[outcome]
        self.agents = [a for a, i in zip(live, indices, strict=True) if not ended[i]]
        if not self.agents:
            team_fitness = self.team_fitness
            for agent in live:
                infos[agent]["team_fitness"] = team_fitness
        return observations, rewards, terminations, truncations, infos


def parallel_env(task: str | Task, dims: int = 2, **kwargs: Any) -> TeamEnv:
    """PettingZoo's factory (``from fuzzyevo.envs.team_env import parallel_env``): a
    :class:`TeamEnv` of ``task`` in ``dims``-D team worlds; ``kwargs`` are its
    constructor's (``agents``, ``world``, ``world_params``, ``action``, ``seed`` and
    ``split``, ...)."""
    return TeamEnv(task, dims, **kwargs)
