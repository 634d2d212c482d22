"""gymnasium environments of fuzzyevo's tasks (``pip install fuzzyevo[rl]``).

Importing this module registers, for every shipped task and world dims, an id
``fuzzyevo/<Task><dims>D-v0``: ``fuzzyevo/CaGs2D-v0``, ``fuzzyevo/CaGsRa3D-v0``,
``fuzzyevo/GoalSeek2D-v0``, ... (:data:`IDS`), made with
``gymnasium.make(id, world=..., world_params=...)``. What the observations, actions
and rewards are: :mod:`fuzzyevo.envs.task_env`.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as error:  # pragma: no cover - the rl extra is not installed
    raise ImportError("fuzzyevo.envs needs gymnasium: pip install 'fuzzyevo[rl]'") from error

from fuzzyevo.envs.task_env import TaskEnv, observation_names

__all__ = ["IDS", "TaskEnv", "env_id", "observation_names"]

#: The shipped tasks' names in the ids.
TASK_NAMES = {
    "ca-gs": "CaGs",
    "ca-gs-ra": "CaGsRa",
    "goalseek": "GoalSeek",
    "collisionavoidance": "CollisionAvoidance",
    "runaway": "Runaway",
}


def env_id(task: str, dims: int) -> str:
    """The registered id of a shipped task's environment in ``dims``-D worlds."""
    return f"fuzzyevo/{TASK_NAMES[task]}{dims}D-v0"


IDS = tuple(env_id(task, dims) for task in TASK_NAMES for dims in (2, 3))

for _task in TASK_NAMES:
    for _dims in (2, 3):
        if env_id(_task, _dims) not in gymnasium.registry:
            gymnasium.register(
                id=env_id(_task, _dims),
                entry_point="fuzzyevo.envs.task_env:TaskEnv",
                kwargs={"task": _task, "dims": _dims},
                disable_env_checker=False,
            )
