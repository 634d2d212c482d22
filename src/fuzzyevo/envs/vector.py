"""Many agents of one task, stepped in one compiled call: a
:class:`gymnasium.vector.VectorEnv` for learners that take vector environments.

``TaskVectorEnv(num_envs, task, dims, ...)`` takes :class:`~fuzzyevo.envs.TaskEnv`'s
arguments (the world, the environments, ``action="motor"`` or ``"doa"``) and steps
``num_envs`` independent agents with :func:`fuzzyevo.world.agent.agents_step`, the
single-agent step applied to each (so agent ``i`` goes where a ``TaskEnv`` driven by
the same actions goes, to the bit). Episodes reset themselves in the step that ends
them (``autoreset_mode`` SAME_STEP): that step returns the new episode's first
observation, and ``infos["final_obs"][i]`` / ``infos["final_info"][i]`` the ended
one's last (masked by ``infos["_final_obs"]``). A reset draws each agent's
environment from the candidates (the split's environments, :attr:`TaskEnv.candidates`:
all of them without a split; or fold ``f``'s of them after ``reset(options={"fold":
f})``, or those of several folds after ``{"fold": [f, g, ...]}``: a learner that
trains on 8 folds) with the vector environment's seeded generator. The actions are
:class:`TaskEnv`'s, in the same symmetric box (a DOA action ``a`` is DOA ``(a + 1) /
2``: :func:`fuzzyevo.envs.actions.doa_of_action`).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from fuzzyevo.envs.actions import ACTION_HIGH, ACTION_LOW, doa_of_action
from fuzzyevo.envs.splits import SplitError
from fuzzyevo.envs.task_env import TaskEnv
from fuzzyevo.world import sensors
from fuzzyevo.world.agent import empty_agents
from fuzzyevo.world.control import tree_commands
from fuzzyevo.world.environments import folds_indices
from fuzzyevo.world.simulator import OUTCOMES
from fuzzyevo.world.step import COLLISION, GOAL, RUNNING

__all__ = ["TaskVectorEnv"]


def _folds(fold: Any, count: int) -> list[int]:
    """The environments of the ``fold`` option: one fold, or a list of them."""
    if isinstance(fold, list | tuple):
        return folds_indices([int(f) for f in fold], count)
    return folds_indices(int(fold), count)


class TaskVectorEnv(VectorEnv):
    """``num_envs`` agents in one task's world (the module says how they reset)."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.SAME_STEP}  # noqa: RUF012

    def __init__(self, num_envs: int, task: Any = "ca-gs", dims: int = 2, **kwargs: Any) -> None:
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be at least 1, not {num_envs}")
        if kwargs.get("render_mode") is not None:
            raise ValueError("the vector environment does not render (render one TaskEnv)")
        self.one = TaskEnv(task, dims, **kwargs)  # the spaces, the arrays, the checks
        self.num_envs = int(num_envs)
        self.single_observation_space = self.one.observation_space
        self.single_action_space = self.one.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        n, one = self.num_envs, self.one
        self._agents = empty_agents(n)  # world.step.Agents
        self._agent_steps = np.zeros(n, np.int64)
        self._rows = np.zeros((n, one._states.shape[1]))
        self._es = np.zeros(n, np.int64)
        self._pending = np.zeros(n)
        self._ended = np.zeros(n, np.int64)
        self._terminal = np.zeros(n)
        self._step_term = np.zeros(n)
        self._commands = np.zeros((n, len(one.motor_names)))
        self._stepping = np.ones(n, np.bool_)
        #: simulation steps taken by all agents so far (with ``action_repeat`` > 1,
        #: more than the decisions: what an agent-steps budget counts)
        self.simulated_steps = 0
        self._candidates = list(one.candidates)
        self._started = False

    def _start(self, i: int) -> None:
        one = self.one
        self._es[i] = self._candidates[int(self.np_random.integers(len(self._candidates)))]
        self._pending[i] = one._reset(
            self._agents,
            self._agent_steps,
            i,
            self._rows[i],
            one.dims == 3,
            int(self._es[i]),
            one._env,
            one._world,
            sensors.WANT_ALL,
        )

    def _observations(self) -> np.ndarray:
        return self._rows[:, self.one._observed]

    def _infos(self) -> dict[str, Any]:
        return {
            "environment": self._es.copy(),
            "steps": self._agent_steps.copy(),
            "fitness": self._agents["score"].copy(),
        }

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if isinstance(seed, list):
            raise ValueError("seed the vector environment with one int (its generator)")
        super().reset(seed=seed)
        options = dict(options or {})
        if set(options) - {"fold"}:
            raise ValueError(f"unknown reset options {sorted(set(options) - {'fold'})} (fold)")
        count = len(self.one.environments)
        fold = options.get("fold")
        self._candidates = list(self.one.candidates)
        if fold is not None:
            chosen = set(_folds(fold, count))
            self._candidates = [e for e in self._candidates if e in chosen]
            if not self._candidates:
                raise SplitError(f"fold {fold} is not in the {self.one.split} split")
        for i in range(self.num_envs):
            self._start(i)
        self._started = True
        return self._observations(), self._infos()

    def _checked(self, actions: Any) -> np.ndarray:
        one = self.one
        values = np.asarray(actions, dtype=np.float64)
        if values.shape != self.action_space.shape:
            raise ValueError(
                f"the actions are shape {self.action_space.shape} "
                f"({self.num_envs} x {', '.join(one.action_names)}), not {values.shape}"
            )
        if not np.all(np.isfinite(values)):
            raise ValueError("an action is not finite")
        if np.any(values < ACTION_LOW) or np.any(values > ACTION_HIGH):
            raise ValueError("the actions are in [-1, 1]")
        return values

    def _motor(self, values: np.ndarray) -> np.ndarray:
        """The motor commands of the checked actions in the current states."""
        one = self.one
        if one.action == "doa":
            tree_commands(
                one._pack,
                one._tree,
                -1,
                self._rows,
                doa_of_action(values),
                self._commands,
                np.zeros((self.num_envs, 0)),
            )
            return self._commands
        return np.ascontiguousarray(values)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        one = self.one
        values = self._checked(actions)
        stepping = self._stepping
        stepping[:] = True
        rewards = np.zeros(self.num_envs)
        # each action holds for action_repeat steps, an agent's fewer if its episode
        # ends (TaskEnv says what holds); agents that ended are not stepped again
        for repeat in range(one.action_repeat):
            one._steps(
                self._agents,
                self._agent_steps,
                self._rows,
                self._motor(values),
                one.dims == 3,
                self._es,
                one._env,
                one._world,
                sensors.WANT_ALL,
                self._ended,
                self._terminal,
                self._step_term,
                stepping,
            )
            self.simulated_steps += int(stepping.sum())
            earned = self._pending + self._terminal
            if repeat == 0:
                rewards = earned
                self._pending[:] = self._step_term
            else:
                rewards[stepping] += earned[stepping]
                self._pending[stepping] = self._step_term[stepping]
            stepping &= self._ended == RUNNING
            if not stepping.any():
                break
        terminated = (self._ended == GOAL) | (self._ended == COLLISION)
        truncated = ~terminated & (self._ended != RUNNING)
        infos = self._infos()
        done = np.flatnonzero(self._ended != RUNNING)
        if len(done):
            final_obs = np.empty(self.num_envs, dtype=object)
            final_info = np.empty(self.num_envs, dtype=object)
            observations = self._observations()
            for i in done:
                final_obs[i] = observations[i]
                final_info[i] = {
                    "environment": int(self._es[i]),
                    "steps": int(self._agent_steps[i]),
                    "fitness": float(self._agents["score"][i]),
                    "outcome": OUTCOMES[int(self._ended[i])],
                }
                self._start(int(i))
            mask = self._ended != RUNNING
            infos.update(
                final_obs=final_obs, _final_obs=mask, final_info=final_info, _final_info=mask
            )
        return self._observations(), rewards, terminated, truncated, infos
