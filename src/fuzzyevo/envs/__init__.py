"""gymnasium environments of fuzzyevo's tasks (``pip install fuzzyevo[rl]``).

Importing this module registers, for every shipped task and world dims, an id
``fuzzyevo/<Task><dims>D-v0``: ``fuzzyevo/CaGs2D-v0``, ``fuzzyevo/CaGsRa3D-v0``,
``fuzzyevo/GoalSeek2D-v0``, ... (:data:`IDS`), made with
``gymnasium.make(id, world=..., world_params=...)`` (and ``seed=S, split="train" |
"validation" | "test"`` for a GE run's folds: :mod:`fuzzyevo.envs.splits`), and for the
tasks with a behavior hierarchy the action-abstracted variant
``fuzzyevo/CaGs2D-DOA-v0`` (the action, in [-1, 1], is the DOAs of the hand-made
primitives as ``(a + 1) / 2``: :mod:`fuzzyevo.envs.actions`). What the observations,
actions and rewards are: :mod:`fuzzyevo.envs.task_env`; many agents per call: :class:`TaskVectorEnv`
(:mod:`fuzzyevo.envs.vector`); a fuzzy controller as a policy: :class:`FuzzyPolicy` (a
heterogeneous team's, one per agent: :func:`team_policies`).

A multi-agent task's team worlds are a PettingZoo Parallel environment,
:class:`~fuzzyevo.envs.team_env.TeamEnv` (``fuzzyevo.envs.TeamEnv``, or PettingZoo's
factory ``fuzzyevo.envs.team_env.parallel_env(task, dims, **kwargs)``: PettingZoo has
no registry of ids). PettingZoo is imported when the team environment is first used,
not by importing this module.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as error:  # pragma: no cover - the rl extra is not installed
    raise ImportError("fuzzyevo.envs needs gymnasium: pip install 'fuzzyevo[rl]'") from error

from fuzzyevo.behaviors.tasks import get_task
from fuzzyevo.envs.actions import ACTIONS, action_of_doa, doa_of_action
from fuzzyevo.envs.policy import FuzzyPolicy, team_policies
from fuzzyevo.envs.splits import SPLITS, SplitError
from fuzzyevo.envs.task_env import TaskEnv, observation_names
from fuzzyevo.envs.vector import TaskVectorEnv

__all__ = [
    "ACTIONS",
    "IDS",
    "SPLITS",
    "FuzzyPolicy",
    "SplitError",
    "TaskEnv",
    "TaskVectorEnv",
    "action_of_doa",
    "doa_of_action",
    "env_id",
    "observation_names",
    "team_policies",
]

#: What the team environment's module gives, imported (with PettingZoo) on first use
#: (not in ``__all__``, so that ``from fuzzyevo.envs import *`` needs no PettingZoo).
_TEAM = ("TeamEnv", "parallel_env")


def __getattr__(name: str) -> object:
    if name in _TEAM:
        from fuzzyevo.envs import team_env

        return getattr(team_env, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: The shipped tasks' names in the ids.
TASK_NAMES = {
    "ca-gs": "CaGs",
    "ca-gs-ra": "CaGsRa",
    "goalseek": "GoalSeek",
    "collisionavoidance": "CollisionAvoidance",
    "runaway": "Runaway",
}


def env_id(task: str, dims: int, action: str = "motor") -> str:
    """The registered id of a shipped task's environment in ``dims``-D worlds."""
    suffix = "-DOA" if action == "doa" else ""
    return f"fuzzyevo/{TASK_NAMES[task]}{dims}D{suffix}-v0"


def _variants() -> list[tuple[str, int, str]]:
    return [
        (task, dims, action)
        for task in TASK_NAMES
        for dims in (2, 3)
        for action in ACTIONS
        if action == "motor" or get_task(task).has_hierarchy
    ]


IDS = tuple(env_id(*variant) for variant in _variants())

for _task, _dims, _action in _variants():
    if env_id(_task, _dims, _action) not in gymnasium.registry:
        gymnasium.register(
            id=env_id(_task, _dims, _action),
            entry_point="fuzzyevo.envs.task_env:TaskEnv",
            vector_entry_point="fuzzyevo.envs.vector:TaskVectorEnv",
            kwargs={"task": _task, "dims": _dims, "action": _action},
            disable_env_checker=False,
        )
