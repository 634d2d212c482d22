"""A fuzzyevo task as a :class:`gymnasium.Env`: one agent, one environment at a time
(a multi-agent task's team worlds, every agent at once, are a PettingZoo environment:
:mod:`fuzzyevo.envs.team_env`).

Observation (a ``Box``, float64): the sensed features of the world's dims that an
agent alone can tell apart, in the sensor table's order
(:func:`fuzzyevo.world.sensors.observed_features`: not the team sensors, which read
as if no agent were near; the dynamic priorities are not sensed, so not observed),
each within its fuzzy variable's range. With the built-in sensors (registered
sensors' features follow):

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
``steer-dir-phi`` (pitch up by ``+steer * max_turn``), then ``steer-speed`` (change
the speed by ``steer-speed * max_speed_change``). The box is symmetric and the kernel's
own range: an untrained zero-mean policy's first actions (all 0) go straight on at
the start speed.

Reward: Table 2's terms for the state the agent is in before it acts (minus
``distance_weight * min(goal distance / distance_cap, 1)`` and minus
``runaway_weight * runaway-strength``, as the task scores them), plus on the step
that ends the episode ``+goal_reward`` or ``-collision_penalty``; an episode's return
is the controller's fitness in that environment (up to the order of the additions:
``info["fitness"]`` is the kernel's own sum, to the bit). ``terminated``: the goal or a
collision; ``truncated``: ``max_steps`` steps.

With ``action="doa"`` (the action-abstracted variant, ids ``fuzzyevo/CaGs2D-DOA-v0``
and so on), the action is instead the degree of applicability of each of the
hierarchy's top-level behaviors (``Box`` in [-1, 1], in the hierarchy's order, e.g.
``collision-avoidance-doa``, ``goal-seek-doa``), mapped affinely to the DOA
``(a + 1) / 2`` (:func:`fuzzyevo.envs.actions.doa_of_action`, the one place the map
is: -1 is DOA 0, 0 is DOA 0.5, 1 is DOA 1): the hand-made primitives give the motor
commands and the Center of Sums fuses them, as when the composite's rules give those
DOAs (:mod:`fuzzyevo.world.control`). An untrained zero-mean policy's first actions
(all 0) are DOA 0.5 for every primitive: the equal-DOA composite.

Action repeat: with ``action_repeat=k`` (default 1) a step holds its action for ``k``
simulation steps, or until the episode ends: the motor commands as given, or a DOA
action's DOAs, whose primitives act on each step's own state (the composite decides
every ``k`` steps, the primitives every step). The reward is the sum of the ``k``
steps' rewards (so the return is still the fitness), the observation is the last
step's, and ``info["steps"]`` counts simulation steps, not decisions. A learner's
discount then applies per decision: ``gamma ** (steps / k)`` reaches the goal.

Splits: ``TaskEnv(..., seed=S, split="train" | "validation" | "test")`` (as
``gym.make(ID, seed=S, split=...)``) draws only from the environments a GE run with
seed ``S`` trains, validates or tests on (:mod:`fuzzyevo.envs.splits`; with
``training_folds=8`` the training split is the 8 other folds); ``folds=[f, ...]``
names the folds instead. ``seed`` chooses the folds only: the draws are seeded by
``reset(seed=...)``. :attr:`TaskEnv.candidates` lists the split's environments (their
indices among all of them, so ``info["environment"]`` is the GE run's index).

``reset(options={"environment": i})`` picks the task's standard environment ``i``
(0-39, one of the split's); ``{"fold": f}`` draws one of fold ``f``'s (a fold of the
split's; ``{"fold": [f, g, ...]}``: one of those folds') from the seeded generator;
``{"generated": True}`` makes a new one from the task's generator settings and the
seeded generator (``reset(seed=s, options={"generated": True})`` is the same world for
the same ``s``); no option draws one of the split's (of all, without a split). The
world (``world``: a preset name or :class:`~fuzzyevo.world.params.WorldParams`;
``world_params``: fields over it) is the constructor's, as are the environments
(default: the task's standard ones). ``render_mode="rgb_array"``: :meth:`render` draws
the environment and the path so far as the trajectory figures do
(:func:`~fuzzyevo.viz.paths.render_frame`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from fuzzyevo.behaviors.catalog import catalog
from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import Task, TaskError, get_task, task_environments
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.envs.actions import ACTION_HIGH, ACTION_LOW, ACTIONS, doa_of_action
from fuzzyevo.envs.splits import SplitError, split_environments
from fuzzyevo.experiment.folds import DEFAULT_TRAINING_FOLDS
from fuzzyevo.world import sensors
from fuzzyevo.world.agent import agent_kernels, empty_agents
from fuzzyevo.world.control import tree_commands
from fuzzyevo.world.environments import Environment, EnvironmentBatch, folds_indices, generate
from fuzzyevo.world.episode import TreeArrays, env_arrays
from fuzzyevo.world.features import features, motors
from fuzzyevo.world.generators import task_world
from fuzzyevo.world.geometry import geometry
from fuzzyevo.world.params import WorldParameterError, WorldParams
from fuzzyevo.world.presets import world_preset
from fuzzyevo.world.simulator import OUTCOMES
from fuzzyevo.world.step import COLLISION, GOAL, RUNNING, TIMEOUT

__all__ = ["ACTIONS", "TaskEnv", "observation_names"]


def observation_names(dims: int) -> tuple[str, ...]:
    """The feature at each index of the observation (the table above): the sensed
    features an agent alone in its world can tell apart (not the team sensors')."""
    return sensors.observed_features(dims)


def observation_columns(dims: int) -> np.ndarray:
    """The state columns of :func:`observation_names`, in their order."""
    return np.array([sensors.column(dims, n) for n in observation_names(dims)], np.int64)


def _ranges(indices: list[int]) -> str:
    """``0..3`` for one fold's environments, ``0..3, 12..15`` for several folds'."""
    runs: list[list[int]] = []
    for i in indices:
        if runs and i == runs[-1][1] + 1:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    return ", ".join(f"{a}..{b}" for a, b in runs)


def doa_controller(
    task: Task, dims: int, hierarchy: str | Hierarchy | None
) -> tuple[Hierarchy, Any, TreeArrays, tuple[str, ...]]:
    """What ``action="doa"`` steps with: the hierarchy (the task's by default), the
    pack of its fixed primitives and its tree, compiled once, and the action's names
    (the DOAs of the root's children, in the hierarchy's order)."""
    if isinstance(hierarchy, str):
        hierarchy = resolve_hierarchy(hierarchy)
    if hierarchy is None:
        if not task.has_hierarchy:
            raise ValueError(f"task {task.name} has no hierarchy: action='doa' needs one")
        hierarchy = task.default_hierarchy()
    controller = Controller(task, dims, "hierarchy", hierarchy)
    pack, tree, _ = controller.compiled(())
    if any(r < 0 for r in tree.node_ruleset[1:]):
        raise ValueError(
            f"{hierarchy.source}: action='doa' gives the root's DOAs; a node below it "
            "is evolved (has no rules)"
        )
    names = tuple(hierarchy.node(c).doa for c in hierarchy.nodes[0].children)
    return hierarchy, pack.arrays, tree, names


def checked_repeat(action_repeat: Any) -> int:
    """``action_repeat``, the simulation steps an action holds for: a whole number, at
    least 1."""
    if isinstance(action_repeat, bool) or not isinstance(action_repeat, int | np.integer):
        raise ValueError(f"action_repeat is a whole number of steps, not {action_repeat!r}")
    if action_repeat < 1:
        raise ValueError(f"action_repeat is at least 1, not {action_repeat}")
    return int(action_repeat)


def checked_action(
    action: Any, names: Sequence[str], kind: str, given_doas: bool = False
) -> np.ndarray:
    """``action`` as the float64 array of one step's ``len(names)`` values, refused
    (``ValueError``) if it has another shape, is not finite or leaves its box: [-1, 1]
    (``kind``: ``motor`` or ``doa``), or [0, 1] for the DOAs themselves
    (``given_doas``)."""
    try:
        values = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"an action is {len(names)} motor commands, not {action!r}") from None
    what = "motor commands" if kind == "motor" else "DOAs"
    shape = (len(names),)
    if values.shape != shape:
        raise ValueError(
            f"an action is {len(names)} {what} ({', '.join(names)}), shape {shape}, "
            f"not shape {values.shape}"
        )
    if not np.all(np.isfinite(values)):
        raise ValueError(f"the action {values.tolist()} is not finite")
    low = 0.0 if given_doas else ACTION_LOW
    if np.any(values < low) or np.any(values > ACTION_HIGH):
        kind_name = "DOAs" if given_doas else ("DOA actions" if kind == "doa" else what)
        raise ValueError(f"{kind_name} are in [{low:g}, 1], not {values.tolist()}")
    return np.ascontiguousarray(values)


class TaskEnv(gym.Env[np.ndarray, np.ndarray]):
    """One task's world as a gymnasium environment (the module says what is what)."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 30}  # noqa: RUF012

    def __init__(
        self,
        task: str | Task = "ca-gs",
        dims: int = 2,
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
        action_repeat: int = 1,
    ) -> None:
        self.action_repeat = checked_repeat(action_repeat)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode is 'rgb_array' or None, not {render_mode!r}")
        if action not in ACTIONS:
            raise ValueError(f"action is one of {', '.join(ACTIONS)}, not {action!r}")
        self.render_mode = render_mode
        self.action = action
        self.task = get_task(task) if isinstance(task, str) else task
        if self.task.multi_agent:
            raise TaskError(
                f"the {self.task.name} task is multi-agent: its environment is "
                "fuzzyevo.envs.team_env.parallel_env (PettingZoo), not TaskEnv"
            )
        self.dims = sensors.check_dims(dims)
        params = world_preset(world) if isinstance(world, str) else world
        if world_params:
            try:
                params = replace(params, **dict(world_params))  # type: ignore[arg-type]
            except WorldParameterError as error:  # a misspelt name too: the CLI's message
                raise type(error)(f"world_params: {error}") from None
        self.params = params
        if environments is None:
            environments = task_environments(self.task, self.dims, params)
        self.environments = tuple(environments)
        if not self.environments or any(e.dims != self.dims for e in self.environments):
            raise ValueError(f"the environments must be {self.dims}D, and some")
        #: the environments a reset draws from (a run's split, or all), by index
        self.candidates = split_environments(
            len(self.environments), seed, split, folds, training_folds
        )
        self.split = split
        self._env = env_arrays(EnvironmentBatch.of(list(self.environments)))
        self._world = self.task.scored(params).kernel_record()
        self._reset, self._step, self._steps = agent_kernels(sensors.user_sensors())
        self.observation_names = observation_names(self.dims)
        self._observed = observation_columns(self.dims)
        variables = [catalog()[n] for n in self.observation_names]
        self.observation_space = spaces.Box(
            np.array([v.low for v in variables]),
            np.array([v.high for v in variables]),
            dtype=np.float64,
        )
        self.motor_names = motors(self.dims)
        self.action_names = self.motor_names
        if action == "doa":
            self._doa_setup(hierarchy)
        elif hierarchy is not None:
            raise ValueError("a hierarchy is for action='doa' (the motor commands need none)")
        # one symmetric box for both variants (fuzzyevo.envs.actions says why)
        self.action_low, self.action_high = ACTION_LOW, ACTION_HIGH
        self.action_space = spaces.Box(
            ACTION_LOW, ACTION_HIGH, (len(self.action_names),), dtype=np.float64
        )
        self._agents = empty_agents(1)  # the one agent (world.step.Agents)
        self._agent_steps = np.zeros(1, np.int64)
        self._states = np.zeros((1, len(features(self.dims))))
        self._row = self._states[0]
        self._commands = np.zeros((1, len(self.motor_names)))
        self._path: list[np.ndarray] = []
        self._pending = 0.0  # the current state's step term, paid by the next step
        self._e = -1
        self._ended = TIMEOUT  # no episode yet: step needs a reset

    def _doa_setup(self, hierarchy: str | Hierarchy | None) -> None:
        """The fixed primitives under the hierarchy's root, compiled once."""
        self.hierarchy, self._pack, self._tree, self.action_names = doa_controller(
            self.task, self.dims, hierarchy
        )

    def _position(self) -> np.ndarray:
        agents = self._agents
        return np.array([agents["px"][0], agents["py"][0], agents["pz"][0]])

    @property
    def environment(self) -> int:
        """The index of the current episode's environment (-1 before a reset)."""
        return self._e

    def _pick(self, options: Mapping[str, Any] | None) -> int:
        options = dict(options or {})
        unknown = set(options) - {"environment", "fold", "generated"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)} (environment, fold, generated)"
            )
        if options.get("generated"):
            if len(options) > 1:
                raise ValueError("the reset option generated takes no environment or fold")
            return -1
        count = len(self.environments)
        candidates = list(self.candidates)
        fold = options.get("fold")
        if fold is not None:
            folds = [int(f) for f in fold] if isinstance(fold, list | tuple) else int(fold)
            chosen = set(folds_indices(folds, count))
            candidates = [e for e in candidates if e in chosen]
            if not candidates:
                raise SplitError(f"fold {fold} is not in the {self.split} split")
        if options.get("environment") is not None:
            e = int(options["environment"])
            if e not in candidates:
                raise ValueError(f"environment {e} is not among {_ranges(candidates)}")
            return e
        return int(candidates[int(self.np_random.integers(len(candidates)))])

    def _observation(self) -> np.ndarray:
        return self._row[self._observed]

    def _info(self) -> dict[str, Any]:
        return {
            "environment": self._e,
            "steps": int(self._agent_steps[0]),
            "fitness": float(self._agents["score"][0]),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._e = self._pick(options)
        e, env = self._e, self._env
        if e < 0:  # a new environment: the only one of its arrays
            self._generated = generate(
                self.np_random, self.dims, task_world(self.task, self.params), self.task.hazards
            )
            e, env = 0, env_arrays(EnvironmentBatch.of([self._generated]))
        self._arrays = (e, env)
        self._pending = self._reset(
            self._agents,
            self._agent_steps,
            0,
            self._row,
            self.dims == 3,
            e,
            env,
            self._world,
            sensors.WANT_ALL,
        )
        self._ended = RUNNING
        self._path = [self._position()]
        return self._observation(), self._info()

    def current_environment(self) -> Environment:
        """The environment of the episode under way (or the last one)."""
        if self._e == -1 and self._path:
            return self._generated
        if self._e < 0:
            raise gym.error.ResetNeeded("no episode yet: call reset()")
        return self.environments[self._e]

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the environment and the path so far (None without a mode)."""
        if self.render_mode is None:
            return None
        # the picture is viz's (matplotlib): imported only by a render, so that making
        # and stepping environments loads no plotting
        from fuzzyevo.viz.paths import render_frame

        outcome = "running" if self._ended == RUNNING else OUTCOMES[self._ended]
        title = f"{self.task.name} {self.dims}D, step {int(self._agent_steps[0])}"
        path = np.array(self._path) if self._path else np.zeros((1, 3))
        return render_frame(
            geometry(self.current_environment(), self.params.goal_radius), path, outcome, title
        )

    def _motor(self, values: np.ndarray, given_doas: bool = False) -> np.ndarray:
        """The motor commands of the checked action ``values`` in the current state
        (of a DOA action: the primitives' fused commands there)."""
        if self.action == "doa":
            tree_commands(
                self._pack,
                self._tree,
                -1,
                self._states,
                values[None, :] if given_doas else doa_of_action(values[None, :]),
                self._commands,
                np.zeros((1, 0)),
            )
            return self._commands[0].copy()
        return values

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        return self._advance(action, given_doas=False)

    def step_doas(
        self, doas: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """:meth:`step` with the DOAs themselves (in [0, 1]) instead of the action that
        maps to them, for a controller that gives DOAs
        (:meth:`fuzzyevo.envs.FuzzyPolicy.doas`): no rounding in between, so the
        episode is the batch kernel's to the bit (``action="doa"`` only)."""
        if self.action != "doa":
            raise ValueError("step_doas is for action='doa' environments")
        return self._advance(doas, given_doas=True)

    def _advance(
        self, action: Any, given_doas: bool
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._ended != RUNNING:
            raise gym.error.ResetNeeded(
                "the episode has ended (or never began): call reset() before step()"
            )
        values = checked_action(action, self.action_names, self.action, given_doas)
        e, env = self._arrays
        # the action holds for action_repeat steps (fewer if the episode ends): a DOA
        # action's primitives act on each step's state, motor commands stay as given
        reward = 0.0
        for repeat in range(self.action_repeat):
            ended, terminal, step_term = self._step(
                self._agents,
                self._agent_steps,
                0,
                self._row,
                self._motor(values, given_doas),
                self.dims == 3,
                e,
                env,
                self._world,
                sensors.WANT_ALL,
            )
            self._path.append(self._position())
            earned = self._pending + terminal
            reward = earned if repeat == 0 else reward + earned
            self._pending = step_term
            if ended != RUNNING:
                break
        self._ended = int(ended)
        info = self._info()
        if self._ended != RUNNING:
            info["outcome"] = OUTCOMES[self._ended]
        terminated = self._ended in (GOAL, COLLISION)
        truncated = self._ended == TIMEOUT
        assert math.isfinite(reward)
        return self._observation(), reward, terminated, truncated, info
