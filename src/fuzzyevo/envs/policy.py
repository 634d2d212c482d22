"""Any fuzzy controller as a policy: an observation of :class:`~fuzzyevo.envs.TaskEnv`
in, an action out, so a ruleset or a behavior hierarchy runs in any gymnasium tooling.

``FuzzyPolicy(task, dims, ruleset)`` is the evolved (or hand-written) composite of the
task's hierarchy (``kind="hierarchy"``, the default when the task has one; another
hierarchy with ``hierarchy=``) or a single ruleset giving the motor commands
(``kind="single"``: a monolithic controller, or a primitive alone). With
``output="motor"`` it gives the motor commands (the action of ``action="motor"``
environments); with ``output="doa"`` the action of ``action="doa"`` environments:
the DOAs ``d`` of the root's children that the hierarchy's composite gives, as the
actions ``2 d - 1`` that the environment maps back to them
(:func:`fuzzyevo.envs.actions.action_of_doa`; :meth:`FuzzyPolicy.doas` gives the DOAs
themselves). It evaluates the tree one state at a time with the batch kernel's
operations (:func:`fuzzyevo.world.control.tree_commands`), so driving a motor
environment with it gives the kernel's trajectory and fitness to the bit. In a DOA
environment, ``env.step(policy(obs))`` is the kernel's episode wherever the round trip
of the DOAs through the action is exact (a DOA of 0 or of at least 0.25; below it,
within 2**-55, as no float action in [-1, 1] can hold a small DOA's every bit:
:mod:`fuzzyevo.envs.actions`); ``env.unwrapped.step_doas(policy.doas(obs))`` gives
the DOAs themselves and is the kernel's episode to the bit
(:func:`fuzzyevo.rl.evaluate` steps a DOA FuzzyPolicy so).

An observation has the sensed features only; the primitives' dynamic priorities, when
a composite reads them, are computed from it as the kernel computes them. It is a lone
agent's (:class:`~fuzzyevo.envs.TaskEnv`: the team sensors then read as
:data:`~fuzzyevo.world.sensors.ALONE`, no agent near) or a team agent's
(:class:`~fuzzyevo.envs.team_env.TeamEnv`: the team sensors' features too, which a
controller reading them reads), told apart by its width
(:func:`~fuzzyevo.world.sensors.observed_features` with ``team=False`` or ``True``); a
batch of observations is all of one kind. Driving every agent of a team with it gives
the batch kernel's team episode, per agent, to the bit; driving each with its own
(:func:`team_policies`: ``agent_m`` runs ``roles[m % R]``) is the kernel's
heterogeneous team (:meth:`~fuzzyevo.behaviors.controllers.Controller.run_roles`),
to the bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import Task, get_task
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.envs.actions import action_of_doa
from fuzzyevo.envs.team_spaces import agent_names
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.fuzzy.serialization import load_ruleset
from fuzzyevo.world import sensors
from fuzzyevo.world.control import tree_commands
from fuzzyevo.world.features import features, motors
from fuzzyevo.world.teams import check_roles

__all__ = ["FuzzyPolicy", "team_policies"]


class FuzzyPolicy:
    """``policy(observation) -> action`` (one observation, or a batch of them)."""

    def __init__(
        self,
        task: str | Task,
        dims: int,
        ruleset: Ruleset | str | Path,
        kind: str | None = None,
        hierarchy: str | Hierarchy | None = None,
        output: str = "motor",
    ) -> None:
        self.task = get_task(task) if isinstance(task, str) else task
        self.dims = sensors.check_dims(dims)
        if kind is None:
            kind = "hierarchy" if self.task.has_hierarchy or hierarchy is not None else "single"
        if kind not in ("hierarchy", "single"):
            raise ValueError(f"kind is hierarchy or single, not {kind!r}")
        if output not in ("motor", "doa"):
            raise ValueError(f"output is motor or doa, not {output!r}")
        if output == "doa" and kind != "hierarchy":
            raise ValueError("output='doa' needs a hierarchy (a single ruleset has no DOAs)")
        if isinstance(hierarchy, str):
            hierarchy = resolve_hierarchy(hierarchy)
        if not isinstance(ruleset, Ruleset):
            ruleset = load_ruleset(ruleset)
        self.ruleset = ruleset
        self.output = output
        self.controller = Controller(self.task, self.dims, kind, hierarchy)
        pack, self._tree, self._index = self.controller.compiled((ruleset,))
        self._pack = pack.arrays
        # by its width, an observation is a lone agent's (TaskEnv) or a team agent's
        # (TeamEnv: the team sensors too): the columns each one's features go to
        self._observed = {}
        for team in (False, True):
            observed = sensors.observed_features(self.dims, team=team)
            columns = np.array([sensors.column(self.dims, n) for n in observed], np.int64)
            self._observed[len(observed)] = columns
        self._n_sensed = len(sensors.observed_features(self.dims))
        self._n_team = len(sensors.observed_features(self.dims, team=True))
        self._width = len(features(self.dims))
        # the state of an agent alone: the team sensors read as if no one were near
        self._alone = np.zeros(self._width)
        for name, value in sensors.ALONE.items():
            if name in features(self.dims):
                self._alone[sensors.column(self.dims, name)] = value
        n_motor = len(motors(self.dims))
        spec = self.controller.tree_spec if kind == "hierarchy" else None
        self._n_doa = len(spec.nodes[0].children) if spec is not None else 0
        self.action_size = self._n_doa if output == "doa" else n_motor

    def __call__(self, observation: Any) -> np.ndarray:
        """The action for ``observation`` (the module says which)."""
        commands, doas = self._evaluate(observation)
        return action_of_doa(doas) if self.output == "doa" else commands

    def doas(self, observation: Any) -> np.ndarray:
        """The DOAs of the root's children for ``observation`` (in [0, 1])."""
        if self._n_doa == 0:
            raise ValueError("a single ruleset has no DOAs")
        return self._evaluate(observation)[1]

    def _evaluate(self, observation: Any) -> tuple[np.ndarray, np.ndarray]:
        values = np.asarray(observation, dtype=np.float64)
        single = values.ndim == 1
        rows = np.atleast_2d(values)
        if rows.ndim != 2 or rows.shape[1] not in self._observed:
            raise ValueError(
                f"an observation has {self._n_sensed} sensed features (a team agent's "
                f"{self._n_team}), not shape {values.shape}"
            )
        n = rows.shape[0]
        states = np.tile(self._alone, (n, 1))  # a team agent's overwrites the ALONE ones
        states[:, self._observed[rows.shape[1]]] = rows
        commands = np.zeros((n, len(motors(self.dims))))
        doas = np.zeros((n, self._n_doa))
        tree_commands(self._pack, self._tree, self._index, states, np.zeros((n, 0)), commands, doas)
        return (commands[0], doas[0]) if single else (commands, doas)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """stable-baselines3's policy interface (``model.predict``), for its evaluation
        helpers: the action, no recurrent state."""
        return self(observation), None


def team_policies(
    task: str | Task,
    dims: int,
    roles: Sequence[Ruleset | str | Path],
    agents: int,
    **options: Any,
) -> dict[str, FuzzyPolicy]:
    """A heterogeneous team's policies by agent (``agent_0`` .. ``agent_{K-1}``, a
    :class:`~fuzzyevo.envs.team_env.TeamEnv`'s names, ``K = agents``): ``agent_m`` runs
    ``roles[m % R]`` (``R = len(roles)``, 1 to K), the ruleset
    :meth:`~fuzzyevo.behaviors.controllers.Controller.run_roles` gives team member
    ``m``; the agents of one role share its policy. ``options`` are
    :class:`FuzzyPolicy`'s (``kind``, ``hierarchy``, ``output``)."""
    check_roles(len(roles), int(agents))
    policies = [FuzzyPolicy(task, dims, ruleset, **options) for ruleset in roles]
    return {name: policies[m % len(roles)] for m, name in enumerate(agent_names(int(agents)))}
