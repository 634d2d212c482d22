"""The team worlds a :class:`~fuzzyevo.envs.team_env.TeamEnv` runs: the world with its
team size (:func:`team_params`), and the team world a reset picks (:func:`pick_team`:
an option's, a draw from the split's, or a new one from the task's generator,
:func:`generate_team`). No PettingZoo here: the environment's module imports it."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from fuzzyevo.behaviors.tasks import Task, TaskError
from fuzzyevo.envs.splits import SplitError
from fuzzyevo.envs.task_env import _ranges
from fuzzyevo.world.environments import Environment, folds_indices
from fuzzyevo.world.generators import environment_generator
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.teams import TeamError, check_team

__all__ = ["generate_team", "pick_team", "team_params"]

#: What a reset draws a team world from: a generator made on first use (unseeded
#: unless ``reset(seed=...)`` seeded it), so a reset that draws nothing makes none.
Draws = Callable[[], np.random.Generator]


def team_params(task: Task, params: WorldParams, agents: int | None = None) -> WorldParams:
    """``params`` with the team size: ``agents`` if given (2 to 16), else the world's,
    else the task's; refused for a single-agent task."""
    if not task.multi_agent:
        raise TaskError(
            f"the {task.name} task is a single-agent task: a team environment needs a "
            "multi-agent task (a single agent's is TaskEnv)"
        )
    try:
        return task.team_world(params, agents)
    except TeamError as error:
        raise TeamError(f"agents: {error}") from None


def pick_team(
    options: Mapping[str, Any] | None,
    candidates: Sequence[int],
    teams: int,
    split: str | None,
    draws: Draws,
) -> int:
    """The team world of a reset with ``options`` (``team``, ``fold``, ``generated``):
    its index among the ``teams`` of the set, one of ``candidates`` (the split's), or
    -1 for a new one (:func:`generate_team`)."""
    options = dict(options or {})
    if "environment" in options:  # TaskEnv's option: here a world is a team's
        raise ValueError(
            "TeamEnv draws a team world: reset(options={'team': t}), t in "
            f"0..{teams - 1} (TaskEnv's environment is one agent's)"
        )
    unknown = set(options) - {"team", "fold", "generated"}
    if unknown:
        warnings.warn(
            f"TeamEnv.reset ignores the options {sorted(unknown)} (it takes team, fold, generated)",
            stacklevel=3,
        )
    if options.get("generated"):
        if options.get("team") is not None or options.get("fold") is not None:
            raise ValueError("the reset option generated takes no team or fold")
        return -1
    chosen = list(candidates)
    fold = options.get("fold")
    if fold is not None:
        folds = [int(f) for f in fold] if isinstance(fold, list | tuple) else int(fold)
        inside = set(folds_indices(folds, teams))
        chosen = [t for t in chosen if t in inside]
        if not chosen:
            raise SplitError(f"fold {fold} is not in the {split} split")
    if options.get("team") is not None:
        t = int(options["team"])
        if t not in chosen:
            raise ValueError(f"team world {t} is not among {_ranges(chosen)}")
        return t
    return int(chosen[int(draws().integers(len(chosen)))])


def generate_team(
    task: Task, dims: int, params: WorldParams, rng: np.random.Generator
) -> list[Environment]:
    """A new team world: the first of a set the task's generator draws from ``rng``
    (with the world the standard set is made in)."""
    name = task.generator
    k = int(params.agents)
    made = environment_generator(name)(task, dims, params, rng)
    team = list(made[:k])
    if len(team) < k:
        raise TeamError(f"generator {name}: made no team world of {k} agents")
    check_team(team, params, f"generator {name}")
    return team
