"""PPO and SAC (stable-baselines3) on a task, one evaluation interval per call.

:func:`advance` is the learners' ``advance`` (:mod:`fuzzyevo.experiment.learners`):
from the run's last checkpoint (none: a new model, whose untrained policy is scored on
the validation fold first, as evaluation 0 at agent-step 0), train ``eval_every``
agent-steps on the training folds' environments (the seed's fold, or 8 with
``rl.training_folds``) with ``n_envs`` agents per call (:class:`TaskVecEnv`), score the
deterministic policy on each validation environment (the episode's return, which is
the controller's fitness there; :func:`fuzzyevo.rl.evaluation.run_episodes`), keep the
model if its mean validation fitness beats the best so far (the untrained policy
included), and once the budget is spent score that Best-of-Run on the testing fold.
Evaluation ``k`` of the curve is the policy after ``k`` intervals.

Every interval starts the same way, killed or not: the model (and SAC's replay
buffer) loaded from the checkpoint's bytes, torch, numpy, Python's ``random`` and the
environments seeded with :meth:`RLSpec.piece_seed`, every agent starting a new
episode (an episode under way at an interval's end is dropped). So a run resumed
after a kill equals the run never killed (on the same machine and library versions:
torch's CPU arithmetic is deterministic on one thread).
"""

from __future__ import annotations

import io
import json
import math
import os
import time
from dataclasses import replace
from typing import Any

import numpy as np

from fuzzyevo.behaviors.tasks import get_task, task_environments
from fuzzyevo.envs import TaskEnv
from fuzzyevo.experiment.learners import RLOutcome, RLRecord, RLResult, RLSpec, RLState
from fuzzyevo.rl.evaluation import Evaluation, run_episodes
from fuzzyevo.rl.vec_env import TaskVecEnv
from fuzzyevo.world.environments import Environment, fold_indices

__all__ = ["advance", "evaluate", "versions"]


def versions() -> str:
    import stable_baselines3
    import torch

    return json.dumps(
        {"torch": torch.__version__, "stable-baselines3": stable_baselines3.__version__}
    )


def _environments(spec: RLSpec) -> list[Environment]:
    return list(task_environments(get_task(spec.task), spec.dims, spec.world, spec.environments))


def training_fold(spec: RLSpec) -> int | list[int]:
    """What :class:`TaskVecEnv` trains on: the seed's fold as a number (so a 1-fold
    run draws what it always drew), or the list of its 8 folds."""
    folds = spec.train_folds
    return folds[0] if len(folds) == 1 else list(folds)


def _algorithm(name: str) -> Any:
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[name]


def _new_model(spec: RLSpec, env: TaskVecEnv, seed: int) -> Any:
    from fuzzyevo.rl import LEARNER_DEFAULTS

    h = {**LEARNER_DEFAULTS[spec.algorithm], **dict(spec.rl.hyperparameters)}
    width = int(h.pop("net_width"))
    common = {
        "policy_kwargs": {"net_arch": [width, width]},
        "seed": seed,
        "device": "cpu",
        "verbose": 0,
    }
    if spec.algorithm == "ppo":
        return _algorithm("ppo")(
            "MlpPolicy",
            env,
            learning_rate=float(h["learning_rate"]),
            n_steps=int(h["n_steps"]),
            batch_size=int(h["batch_size"]),
            n_epochs=int(h["n_epochs"]),
            gamma=float(h["gamma"]),
            gae_lambda=float(h["gae_lambda"]),
            clip_range=float(h["clip_range"]),
            ent_coef=float(h["ent_coef"]),
            **common,
        )
    return _algorithm("sac")(
        "MlpPolicy",
        env,
        learning_rate=float(h["learning_rate"]),
        buffer_size=max(1, min(int(h["buffer_size"]), spec.rl.budget)),
        batch_size=int(h["batch_size"]),
        gamma=float(h["gamma"]),
        tau=float(h["tau"]),
        learning_starts=int(h["learning_starts"]),
        train_freq=int(h["train_freq"]),
        gradient_steps=int(h["gradient_steps"]),
        **common,
    )


def _save(model: Any) -> bytes:
    out = io.BytesIO()
    model.save(out)
    return out.getvalue()


def _save_buffer(model: Any) -> bytes | None:
    if not hasattr(model, "replay_buffer") or model.replay_buffer is None:
        return None
    out = io.BytesIO()
    model.save_replay_buffer(out)
    return out.getvalue()


def load_model(spec: RLSpec, data: bytes, env: Any = None) -> Any:
    """A stored model (a checkpoint's or a Best-of-Run's) on the CPU."""
    return _algorithm(spec.algorithm).load(io.BytesIO(data), env=env, device="cpu")


def evaluate(
    model: Any, spec: RLSpec, environments: list[Environment], indices: list[int]
) -> Evaluation:
    """The deterministic policy's episode in each of ``environments[indices]`` (its
    fitness and steps there): all stepped together, one batched forward pass per step."""
    envs = [
        TaskEnv(
            spec.task,
            spec.dims,
            world=spec.world,
            environments=environments,
            action=spec.action,
            action_repeat=spec.rl.action_repeat,
        )
        for _ in indices
    ]
    return run_episodes(model, envs, indices)


def advance(
    run_id: int, spec: RLSpec, state: RLState | None, intervals: int = 1, threads: int = 1
) -> RLOutcome:
    """One evaluation interval of ``spec`` from ``state`` (the module says how; a job
    is one interval whatever ``intervals`` says, since each is a checkpoint)."""
    import torch
    from stable_baselines3.common.utils import set_random_seed

    started = time.perf_counter()
    torch.set_num_threads(1)  # one torch thread per worker, whatever ``threads`` says
    interval = 0 if state is None else state.evaluations  # intervals done so far
    seed = spec.piece_seed(interval)
    set_random_seed(seed)
    environments = _environments(spec)
    _, validation, test = spec.folds
    validation_fold = fold_indices(validation, len(environments))
    env = TaskVecEnv(
        spec.rl.n_envs,
        spec.task,
        spec.dims,
        fold=training_fold(spec),
        seed=seed,
        world=spec.world,
        environments=environments,
        action=spec.action,
        action_repeat=spec.rl.action_repeat,
    )
    records: list[RLRecord] = []
    if state is None:
        model = _new_model(spec, env, seed)
        done = 0
        # the untrained policy, scored before any learning (a deterministic forward
        # pass draws no random numbers, so the training that follows is unchanged)
        scored = evaluate(model, spec, environments, validation_fold)
        untrained = scored.fitness
        records.append(RLRecord(0, 0, scored.mean, untrained, None, 0, 0.0, sum(scored.steps)))
        state = RLState(0, 0, b"", _save(model), 0, 0, records[0].validation, untrained)
        records[0] = replace(records[0], seconds=time.perf_counter() - started)
    else:
        model = load_model(spec, state.model, env)
        if state.buffer is not None:
            model.load_replay_buffer(io.BytesIO(state.buffer))
        model.set_random_seed(seed)
        done = state.agent_steps
    trained_from = time.perf_counter()
    steps = min(spec.rl.eval_every, spec.rl.budget - done)
    env.returns.clear()
    repeat = spec.rl.action_repeat
    if repeat == 1:  # a decision is a simulation step: sb3 counts them
        model.learn(steps, reset_num_timesteps=False, progress_bar=False)
        agent_steps = int(model.num_timesteps)
    else:
        # sb3 counts decisions; an interval takes as many as would simulate `steps`
        # steps if no episode ended within an action, and the budget counts the
        # simulation steps taken (fewer: the next interval takes the rest)
        model.learn(-(-steps // repeat), reset_num_timesteps=False, progress_bar=False)
        agent_steps = done + env.vector.simulated_steps
    validated = evaluate(model, spec, environments, validation_fold)
    per_env = validated.fitness
    mean = float(np.mean(per_env))
    returns = list(env.returns)
    evaluation = interval + 1  # the policy after this many intervals
    record = RLRecord(
        evaluation,
        agent_steps,
        mean,
        per_env,
        float(np.mean(returns)) if returns else None,
        len(returns),
        0.0,
        sum(validated.steps),
    )
    current = _save(model)
    best = state
    if mean > best.best_validation:
        best_fields = (current, evaluation, agent_steps, mean, per_env)
    else:
        best_fields = (
            best.best_model,
            best.best_evaluation,
            best.best_agent_steps,
            best.best_validation,
            best.best_validation_per_env,
        )
    new_state = RLState(
        interval + 1,
        agent_steps,
        current,
        best_fields[0],
        best_fields[1],
        best_fields[2],
        best_fields[3],
        best_fields[4],
        _save_buffer(model),
    )
    result = None
    if agent_steps >= spec.rl.budget:
        chosen = load_model(spec, new_state.best_model)
        testing = evaluate(chosen, spec, environments, fold_indices(test, len(environments)))
        tested = testing.fitness
        result = RLResult(
            new_state.best_evaluation,
            new_state.best_agent_steps,
            new_state.best_validation,
            new_state.best_validation_per_env,
            float(np.mean(tested)),
            tested,
            new_state.best_model,
            sum(testing.steps),
        )
    seconds = time.perf_counter() - started
    records.append(replace(record, seconds=time.perf_counter() - trained_from))
    assert math.isfinite(mean)
    return RLOutcome(run_id, new_state, records, result, seconds, os.getpid(), versions())
