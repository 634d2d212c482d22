"""A policy scored on a run's split, per environment and in environment order:
``fuzzyevo.rl.evaluate(policy, "fuzzyevo/CaGsRa2D-v0", seed=0, split="test")``.

sb3's ``evaluate_policy`` returns the episodes' returns in the order they finish, so
which return is which environment's is lost; here every environment of the split
(:mod:`fuzzyevo.envs.splits`: the environments a GE run with that seed trains,
validates or tests on) runs one episode from its start, all of them stepped
together, and the outcomes come back in the order of the environments' indices. An
episode's fitness is the kernel's own sum (``info["fitness"]``), so a
:class:`~fuzzyevo.envs.FuzzyPolicy` scores exactly what the batch kernel scores its
ruleset (``Controller(...).fitness``) in those environments; the mean is
``numpy.mean`` of the per-environment fitness, as the learners' validation mean.

The policy is one of:

* an sb3 model, or anything with ``predict(observations, deterministic=True) ->
  (actions, state)``: called once per step with every episode's observation
  (finished episodes keep their last one, so every call has the same batch);
* a :class:`~fuzzyevo.envs.FuzzyPolicy`: its motor commands in a motor environment;
  its DOAs, given as DOAs (``TaskEnv.step_doas``), in a DOA environment, so no
  rounding of the action map comes between them and the kernel;
* any callable ``observation -> action``, called on one observation at a time.

Actions are clipped to the box [-1, 1] before the step, as sb3 clips a Gaussian's.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fuzzyevo.envs import FuzzyPolicy, TaskEnv
from fuzzyevo.envs.actions import ACTION_HIGH, ACTION_LOW
from fuzzyevo.errors import FuzzyevoError

__all__ = ["Evaluation", "evaluate", "run_episodes"]


@dataclass(frozen=True)
class Evaluation:
    """One episode per environment, in the order of ``environments`` (ascending)."""

    environments: tuple[int, ...]  # indices among the environment set's
    outcomes: tuple[str, ...]  # goal, collision or timeout
    fitness: tuple[float, ...]  # the episode's fitness (its return, summed as the kernel)
    steps: tuple[int, ...]

    @property
    def mean(self) -> float:
        """The mean fitness over the environments (``numpy.mean``)."""
        return float(np.mean(self.fitness))


def _acting(policy: Any, env: TaskEnv) -> tuple[Callable[[np.ndarray], np.ndarray], bool]:
    """How to get a batch of actions from ``policy``, and whether they are DOAs."""
    if isinstance(policy, FuzzyPolicy):
        if (policy.output == "doa") != (env.action == "doa"):
            raise FuzzyevoError(
                f"a FuzzyPolicy with output={policy.output!r} cannot act in an "
                f"action={env.action!r} environment"
            )
        return (policy.doas, True) if env.action == "doa" else (policy, False)
    if hasattr(policy, "predict"):
        return (lambda rows: np.asarray(policy.predict(rows, deterministic=True)[0])), False
    if callable(policy):
        return (lambda rows: np.stack([np.asarray(policy(row), np.float64) for row in rows])), False
    raise FuzzyevoError(
        f"a policy is an sb3 model (predict), a FuzzyPolicy or a callable, not {policy!r}"
    )


def run_episodes(policy: Any, envs: Sequence[TaskEnv], indices: Sequence[int]) -> Evaluation:
    """One episode of ``policy`` in environment ``indices[k]`` of ``envs[k]`` each (one
    environment object per episode, all stepped together; the module says how)."""
    if not envs or len(envs) != len(indices):
        raise FuzzyevoError("run_episodes needs one environment per index, and some")
    act, doas = _acting(policy, envs[0])
    observations = np.stack(
        [
            env.reset(options={"environment": int(i)})[0]
            for env, i in zip(envs, indices, strict=True)
        ]
    )
    ended: list[dict[str, Any] | None] = [None] * len(envs)
    while any(info is None for info in ended):
        actions = act(observations)
        for k, env in enumerate(envs):
            if ended[k] is not None:
                continue
            if doas:
                observation, _, terminated, truncated, info = env.step_doas(actions[k])
            else:
                action = np.clip(np.asarray(actions[k], np.float64), ACTION_LOW, ACTION_HIGH)
                observation, _, terminated, truncated, info = env.step(action)
            observations[k] = observation
            if terminated or truncated:
                ended[k] = info
    infos = [info for info in ended if info is not None]
    return Evaluation(
        tuple(int(i) for i in indices),
        tuple(str(info["outcome"]) for info in infos),
        tuple(float(info["fitness"]) for info in infos),
        tuple(int(info["steps"]) for info in infos),
    )


def evaluate(
    policy: Any,
    env_id: str,
    seed: int | None = None,
    split: str | None = None,
    *,
    folds: Sequence[int] | None = None,
    training_folds: int = 1,
    **env_kwargs: Any,
) -> Evaluation:
    """``policy``'s episode in every environment of ``env_id``'s split for ``seed``
    (``folds``: those folds'; neither: every environment), in environment order.
    ``env_kwargs`` go to ``gymnasium.make`` (``world=``, ``world_params=``,
    ``environments=``, ...)."""
    import gymnasium as gym

    def make() -> TaskEnv:
        env = gym.make(
            env_id,
            seed=seed,
            split=split,
            folds=folds,
            training_folds=training_folds,
            **env_kwargs,
        ).unwrapped
        if not isinstance(env, TaskEnv):
            raise FuzzyevoError(f"{env_id} is not a fuzzyevo environment")
        return env

    first = make()
    envs = [first, *(make() for _ in first.candidates[1:])]
    return run_episodes(policy, envs, first.candidates)
