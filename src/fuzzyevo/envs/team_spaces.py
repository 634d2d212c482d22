"""A team agent's observation and action in a :class:`~fuzzyevo.envs.team_env.TeamEnv`:
the agents' names, the features observed and their box (:func:`observation_box`), and
the action (:class:`TeamActions`: its names and box, and a step's actions checked and
made each running agent's motor commands). No PettingZoo here: the environment's
module imports it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from fuzzyevo.behaviors.catalog import catalog
from fuzzyevo.behaviors.tasks import Task
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.envs.actions import ACTION_HIGH, ACTION_LOW, ACTIONS, doa_of_action
from fuzzyevo.envs.task_env import checked_action, doa_controller
from fuzzyevo.world import sensors
from fuzzyevo.world.control import tree_commands
from fuzzyevo.world.features import motors

__all__ = [
    "TeamActions",
    "agent_names",
    "known_agent",
    "observation_box",
    "team_observation_names",
]


def agent_names(k: int) -> list[str]:
    """The agents of a team of ``k``: ``agent_0`` .. ``agent_{k-1}``."""
    return [f"agent_{i}" for i in range(k)]


def known_agent(agent: str, index: Mapping[str, int]) -> str:
    """``agent``, refused (``ValueError``) if it is not one of ``index``'s (the team's)."""
    if agent not in index:
        raise ValueError(f"no agent {agent!r} in this team (agent_0 .. agent_{len(index) - 1})")
    return agent


def team_observation_names(dims: int) -> tuple[str, ...]:
    """The feature at each index of a team agent's observation: every sensed feature,
    the team sensors' included."""
    return sensors.observed_features(dims, team=True)


def observation_box(names: Sequence[str]) -> spaces.Box:
    """The observation of the features ``names``: each within its fuzzy variable's
    range (float64)."""
    variables = [catalog()[n] for n in names]
    low = np.array([v.low for v in variables])
    high = np.array([v.high for v in variables])
    return spaces.Box(low, high, dtype=np.float64)


class TeamActions:
    """What a team agent's action is (``action``: ``motor`` or ``doa``) and how a
    step's actions become the motor commands the team step moves by: the commands
    themselves, or the hierarchy's hand-made primitives fused by the DOAs in each
    agent's own state."""

    def __init__(
        self, task: Task, dims: int, action: str, hierarchy: str | Hierarchy | None
    ) -> None:
        if action not in ACTIONS:
            raise ValueError(f"action is one of {', '.join(ACTIONS)}, not {action!r}")
        self.action = action
        self.motor_names = motors(dims)
        #: the action's values, one name each (the motor commands, or the DOAs)
        self.names = self.motor_names
        self.hierarchy: Hierarchy | None = None
        if action == "doa":
            self.hierarchy, self._pack, self._tree, self.names = doa_controller(
                task, dims, hierarchy
            )
        elif hierarchy is not None:
            raise ValueError("a hierarchy is for action='doa' (the motor commands need none)")

    def box(self) -> spaces.Box:
        """An agent's action space: [-1, 1] per value."""
        return spaces.Box(ACTION_LOW, ACTION_HIGH, (len(self.names),), dtype=np.float64)

    def commands(
        self,
        actions: Mapping[str, Any],
        agents: Sequence[str],
        index: Mapping[str, int],
        rows: np.ndarray,
        given_doas: bool,
    ) -> np.ndarray:
        """Every running agent's (``agents``'s) motor commands, one row per agent of
        the team (``index``: an agent's row; 0 for the others); ``rows``: each agent's
        state. Refused with a ``ValueError`` naming the agent: a missing action, one
        of an agent not in the team, one of another shape, not finite or outside its
        box."""
        if not isinstance(actions, Mapping):
            raise ValueError(
                f"the actions are a dict of each agent's action by its name, not {actions!r}"
            )
        for agent in actions:  # an ended agent's is ignored (it acts no more)
            known_agent(agent, index)
        missing = [a for a in agents if a not in actions]
        if missing:
            raise ValueError(
                f"no action for {', '.join(missing)}: step takes an action for every agent "
                "in env.agents"
            )
        live = [index[a] for a in agents]
        values = np.zeros((len(live), len(self.names)))
        for row, agent in enumerate(agents):
            try:
                values[row] = checked_action(actions[agent], self.names, self.action, given_doas)
            except ValueError as error:
                raise ValueError(f"{agent}: {error}") from None
        commands = np.zeros((len(index), len(self.motor_names)))
        if self.action == "motor":
            commands[live] = values
            return commands
        # each running agent's primitives, fused by its DOAs in its own state
        fused = np.zeros((len(live), len(self.motor_names)))
        doas = values if given_doas else doa_of_action(values)
        tree_commands(self._pack, self._tree, -1, rows[live], doas, fused, np.zeros((len(live), 0)))
        commands[live] = fused
        return commands
