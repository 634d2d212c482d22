"""stable-baselines3's ``VecEnv`` over :class:`~fuzzyevo.envs.TaskVectorEnv`: many agents
per compiled call for PPO and SAC.

sb3 has its own vector API (``step_async``/``step_wait``, one ``dones`` array, a list of
info dicts). The gymnasium vector environment resets an agent in the step that ends its
episode (SAME_STEP), which is what sb3 expects: the step returns the new episode's
first observation, and the ended one's last goes in ``infos[i]["terminal_observation"]``
with ``infos[i]["TimeLimit.truncated"]`` (True when the step limit, not the goal or a
collision, ended it: sb3 then bootstraps the value of that observation). ``infos[i]
["episode"]`` (``r``: the return, which is the controller's fitness there; ``l``: its
steps) feeds sb3's episode statistics as its ``Monitor`` would.

``reset()`` draws every agent's environment from ``fold`` (the training fold, or a
list of them for a run that trains on 8: the candidates that
:meth:`TaskVectorEnv.reset` takes), seeded by ``seed`` the first time and by the
environment's own generator after that. ``split="train"`` (or ``"validation"``,
``"test"``) draws from that split of a GE run with seed ``seed`` instead
(:mod:`fuzzyevo.envs.splits`): ``TaskVecEnv(16, "ca-gs-ra", 2, seed=0,
split="train")`` trains where a GE run of seed 0 does. The actions are the
environment's, in [-1, 1] (a DOA action ``a`` is DOA ``(a + 1) / 2``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from fuzzyevo.envs import TaskVectorEnv

__all__ = ["TaskVecEnv"]


class TaskVecEnv(VecEnv):
    """``TaskVectorEnv(num_envs, task, dims, **kwargs)`` as an sb3 ``VecEnv`` whose agents
    train on ``fold``'s environments (a list: those of every fold in it; None: all)."""

    def __init__(
        self,
        num_envs: int,
        task: str,
        dims: int,
        fold: int | Sequence[int] | None = None,
        seed: int | None = None,
        split: str | None = None,
        **kwargs: Any,
    ) -> None:
        if split is not None:  # the run's seed picks the split's folds too
            kwargs.update(seed=seed, split=split)
        self.vector = TaskVectorEnv(num_envs, task, dims, **kwargs)
        self.fold = fold
        self.render_mode = None
        super().__init__(
            num_envs, self.vector.single_observation_space, self.vector.single_action_space
        )
        self._first_seed = seed
        self.returns: list[float] = []  # the finished episodes' returns (their fitness)
        self._actions: np.ndarray | None = None
        low = self.vector.one.action_low
        self._low = float(low)

    def reset(self) -> np.ndarray:
        seed = self._seeds[0] if self._seeds[0] is not None else self._first_seed
        self._first_seed = None
        fold = self.fold
        options = {} if fold is None else {"fold": fold if isinstance(fold, int) else list(fold)}
        observations, infos = self.vector.reset(seed=seed, options=options)
        self._reset_seeds()
        self.reset_infos = [{"environment": int(e)} for e in infos["environment"]]
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        # sb3 clips PPO's actions and rescales SAC's into the box; the clip here only
        # removes rounding outside it, which the environment would refuse.
        self._actions = np.clip(np.asarray(actions, np.float64), self._low, 1.0)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        assert self._actions is not None, "step_async before step_wait"
        observations, rewards, terminated, truncated, infos = self.vector.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            final = infos["final_info"][i]
            self.returns.append(final["fitness"])
            out[i] = {
                "terminal_observation": infos["final_obs"][i],
                "TimeLimit.truncated": bool(truncated[i]),
                "episode": {"r": final["fitness"], "l": final["steps"], "t": 0.0},
                "outcome": final["outcome"],
                "environment": final["environment"],
            }
        return observations, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.vector.close()

    # sb3 asks the sub-environments for attributes; all agents share one TaskEnv's.
    def _indices(self, indices: VecEnvIndices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        if attr_name == "render_mode":
            return [None for _ in self._indices(indices)]
        return [getattr(self.vector.one, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"the agents share one environment: cannot set {attr_name!r}")

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        method = getattr(self.vector.one, method_name)
        return [method(*method_args, **kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._indices(indices)]
