"""A fuzzyevo task as a :class:`gymnasium.Env`: one agent, one environment at a time.

Observation (a ``Box``, float64): the sensed features of the world's dims, in the
sensor table's order (:func:`fuzzyevo.world.sensors.sensed_features`; the dynamic
priorities are not sensed, so not observed), each within its fuzzy variable's
range. With the built-in sensors (registered sensors' features follow):

=====  ======================  =========================  ======================
index  2D                      3D                         range
=====  ======================  =========================  ======================
0      collision-dir           collision-dir-theta        [-1, 1]
1      time-till-collision     collision-dir-phi          2D [0, 1]; 3D [-1, 1]
2      goal-dir                time-till-collision        2D [-1, 1]; 3D [0, 1]
3      goal-arrival-time       goal-dir-theta             2D [0, 1]; 3D [-1, 1]
4      runaway-dir             goal-dir-phi               [-1, 1]
5      runaway-strength        goal-arrival-time          [0, 1]
6      collision-dir-abs       runaway-dir-theta          2D [0, 1]; 3D [-1, 1]
7      goal-dir-abs            runaway-dir-phi            2D [0, 1]; 3D [-1, 1]
8      runaway-dir-abs         runaway-strength           [0, 1]
9                              collision-dir-theta-abs    [0, 1]
10                             collision-dir-phi-abs      [0, 1]
11                             collision-dir-max-abs      [0, 1]
12                             goal-dir-theta-abs         [0, 1]
13                             goal-dir-phi-abs           [0, 1]
14                             goal-dir-max-abs           [0, 1]
15                             runaway-dir-theta-abs      [0, 1]
16                             runaway-dir-phi-abs        [0, 1]
17                             runaway-dir-max-abs        [0, 1]
=====  ======================  =========================  ======================

(:mod:`fuzzyevo.world.simulator` says what each measures: directions relative to the
heading, left negative, normalized by pi (azimuth) or pi/2 (elevation); times
normalized by their horizons and capped at 1; every angle is computed, whatever a
controller would read.)

Action (a ``Box`` in [-1, 1], float64): the motor commands, as a controller's
outputs: ``steer-dir`` (turn by ``-steer * max_turn``: negative turns left), in 3D
``steer-dir-phi`` (pitch up by ``+steer * max_turn``), then ``steer-speed``.

Reward: Table 2's terms for the state the agent is in before it acts (minus
``distance_weight * min(goal distance / distance_cap, 1)`` and minus
``runaway_weight * runaway-strength``, as the task scores them), plus on the step
that ends the episode ``+goal_reward`` or ``-collision_penalty``; an episode's return
is the controller's fitness in that environment (up to the order of the additions:
``info["fitness"]`` is the kernel's own sum, to the bit). ``terminated``: the goal or a
collision; ``truncated``: ``max_steps`` steps.

``reset(options={"environment": i})`` picks the task's standard environment ``i``
(0-39); ``{"fold": f}`` draws one of fold ``f``'s from the seeded generator; no
option draws one of all. The world (``world``: a preset name or
:class:`~fuzzyevo.world.params.WorldParams`; ``world_params``: fields over it) is
the constructor's, as are the environments (default: the task's standard ones).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from fuzzyevo.behaviors.tasks import Task, get_task, task_environments
from fuzzyevo.world import sensors
from fuzzyevo.world.agent import S_SCORE, S_STEPS, STATE_SIZE, agent_kernels
from fuzzyevo.world.environments import Environment, EnvironmentBatch, fold_indices
from fuzzyevo.world.episode import env_arrays
from fuzzyevo.world.features import features, motors
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.presets import world_preset
from fuzzyevo.world.simulator import OUTCOMES
from fuzzyevo.world.step import COLLISION, GOAL, RUNNING, TIMEOUT

__all__ = ["TaskEnv", "observation_names"]


def observation_names(dims: int) -> tuple[str, ...]:
    """The feature at each index of the observation (the table above)."""
    return sensors.sensed_features(dims)


class TaskEnv(gym.Env[np.ndarray, np.ndarray]):
    """One task's world as a gymnasium environment (the module says what is what)."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (as gymnasium declares it)

    def __init__(
        self,
        task: str | Task = "ca-gs",
        dims: int = 2,
        world: str | WorldParams = "paper",
        world_params: Mapping[str, float] | None = None,
        environments: Sequence[Environment] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"fuzzyevo environments do not render ({render_mode!r})")
        self.task = get_task(task) if isinstance(task, str) else task
        self.dims = sensors.check_dims(dims)
        params = world_preset(world) if isinstance(world, str) else world
        if world_params:
            params = replace(params, **dict(world_params))  # type: ignore[arg-type]
        self.params = params
        if environments is None:
            environments = task_environments(self.task, self.dims, params)
        self.environments = tuple(environments)
        if not self.environments or any(e.dims != self.dims for e in self.environments):
            raise ValueError(f"the environments must be {self.dims}D, and some")
        self._env = env_arrays(EnvironmentBatch.of(list(self.environments)))
        self._kernel_params = self.task.scored(params).kernel_array()
        self._reset, self._step = agent_kernels(sensors.user_sensors())
        self.observation_names = observation_names(self.dims)
        variables = [sensors.feature(n).variable for n in self.observation_names]
        self.observation_space = spaces.Box(
            np.array([v.low for v in variables]),
            np.array([v.high for v in variables]),
            dtype=np.float64,
        )
        self.action_names = motors(self.dims)
        n_motor = len(self.action_names)
        self.action_space = spaces.Box(-1.0, 1.0, (n_motor,), dtype=np.float64)
        self._state = np.zeros(STATE_SIZE)
        self._row = np.zeros(len(features(self.dims)))
        self._pending = 0.0  # the current state's step term, paid by the next step
        self._e = -1
        self._ended = TIMEOUT  # no episode yet: step needs a reset

    @property
    def environment(self) -> int:
        """The index of the current episode's environment (-1 before a reset)."""
        return self._e

    def _pick(self, options: Mapping[str, Any] | None) -> int:
        options = dict(options or {})
        unknown = set(options) - {"environment", "fold"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)} (environment, fold)")
        count = len(self.environments)
        candidates = list(range(count))
        if options.get("fold") is not None:
            candidates = fold_indices(int(options["fold"]), count)
        if options.get("environment") is not None:
            e = int(options["environment"])
            if e not in candidates:
                raise ValueError(f"environment {e} is not among {candidates[0]}..{candidates[-1]}")
            return e
        return int(candidates[int(self.np_random.integers(len(candidates)))])

    def _observation(self) -> np.ndarray:
        return self._row[: len(self.observation_names)].copy()

    def _info(self) -> dict[str, Any]:
        return {
            "environment": self._e,
            "steps": int(self._state[S_STEPS]),
            "fitness": float(self._state[S_SCORE]),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._e = self._pick(options)
        self._pending = self._reset(
            self._state,
            self._row,
            self.dims == 3,
            self._e,
            self._env,
            self._kernel_params,
            sensors.WANT_ALL,
        )
        self._ended = RUNNING
        return self._observation(), self._info()

    def _checked(self, action: Any) -> np.ndarray:
        try:
            values = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"an action is {len(self.action_names)} motor commands, not {action!r}"
            ) from None
        if values.shape != self.action_space.shape:
            raise ValueError(
                f"an action is {len(self.action_names)} motor commands "
                f"({', '.join(self.action_names)}), shape {self.action_space.shape}, "
                f"not shape {values.shape}"
            )
        if not np.all(np.isfinite(values)):
            raise ValueError(f"the action {values.tolist()} is not finite")
        if np.any(np.abs(values) > 1.0):
            raise ValueError(f"motor commands are in [-1, 1], not {values.tolist()}")
        return np.ascontiguousarray(values)

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._ended != RUNNING:
            raise gym.error.ResetNeeded(
                "the episode has ended (or never began): call reset() before step()"
            )
        values = self._checked(action)
        ended, terminal, step_term = self._step(
            self._state,
            self._row,
            values,
            self.dims == 3,
            self._e,
            self._env,
            self._kernel_params,
            sensors.WANT_ALL,
        )
        reward = self._pending + terminal
        self._pending = step_term
        self._ended = int(ended)
        info = self._info()
        if self._ended != RUNNING:
            info["outcome"] = OUTCOMES[self._ended]
        terminated = self._ended in (GOAL, COLLISION)
        truncated = self._ended == TIMEOUT
        assert math.isfinite(reward)
        return self._observation(), reward, terminated, truncated, info
