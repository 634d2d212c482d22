"""What an agent-step costs a learner: ``python -m fuzzyevo.rl.throughput``.

Rates on one torch thread, in agent-steps per second of wall time: the vector
environment alone (:class:`TaskVecEnv`, uniform random actions from a seeded
generator, ``n_envs`` agents per call), PPO's and SAC's ``learn`` on it with the
hyperparameters of :data:`fuzzyevo.rl.LEARNER_DEFAULTS` (their rollouts, gradient
steps and replay included; no evaluation, no checkpoint), and the obvious path a new
user takes, ``PPO("MlpPolicy", gym.make(ID))`` with sb3's defaults (sb3 wraps the one
environment in its ``DummyVecEnv``: one agent per call). Each is timed for about
``--seconds`` after a short warm-up (numba's compilation and sb3's set-up are not
counted). With ``--action-repeat K`` each action holds K simulation steps, and the
rates count simulation steps, as a learner's budget does (the obvious path has no
repeat: it is sb3's defaults). On a shared machine the numbers move with the load.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from fuzzyevo.experiment.learners import RLParams, RLSpec


def environment_rate(spec: RLSpec, seconds: float) -> float:
    from fuzzyevo.rl.learn import _environments, training_fold
    from fuzzyevo.rl.vec_env import TaskVecEnv

    env = TaskVecEnv(
        spec.rl.n_envs,
        spec.task,
        spec.dims,
        fold=training_fold(spec),
        seed=0,
        world=spec.world,
        environments=_environments(spec),
        action=spec.action,
        action_repeat=spec.rl.action_repeat,
    )
    rng = np.random.default_rng(0)
    low = env.vector.one.action_low
    env.reset()
    shape = (env.num_envs, len(env.vector.one.action_names))
    env.step(rng.uniform(low, 1.0, shape))  # warm-up
    before, started = env.vector.simulated_steps, time.perf_counter()
    while time.perf_counter() - started < seconds:
        env.step(rng.uniform(low, 1.0, shape))
    return (env.vector.simulated_steps - before) / (time.perf_counter() - started)


def learning_rate(spec: RLSpec, seconds: float) -> float:
    import torch

    from fuzzyevo.rl.learn import _environments, _new_model, training_fold
    from fuzzyevo.rl.vec_env import TaskVecEnv

    torch.set_num_threads(1)
    env = TaskVecEnv(
        spec.rl.n_envs,
        spec.task,
        spec.dims,
        fold=training_fold(spec),
        seed=0,
        world=spec.world,
        environments=_environments(spec),
        action=spec.action,
        action_repeat=spec.rl.action_repeat,
    )
    model = _new_model(spec, env, 0)
    chunk = 2048 if spec.algorithm == "ppo" else 512
    model.learn(chunk * 2)  # warm-up (and SAC's learning_starts)
    return _learning_rate(model, chunk, seconds)


def _learning_rate(model: Any, chunk: int, seconds: float) -> float:
    """Agent-steps per second of ``model.learn`` in chunks of ``chunk`` decisions for
    about ``seconds`` (after the caller's warm-up): simulation steps where the
    environment counts them (:class:`TaskVecEnv`), else sb3's timesteps."""
    vector = getattr(model.get_env(), "vector", None)

    def done() -> int:
        return int(vector.simulated_steps) if vector is not None else int(model.num_timesteps)

    before, started = done(), time.perf_counter()
    while time.perf_counter() - started < seconds:
        model.learn(chunk, reset_num_timesteps=False)
    return (done() - before) / (time.perf_counter() - started)


def gym_make_rate(spec: RLSpec, seconds: float) -> float:
    """PPO with sb3's defaults on one ``gym.make`` environment of the spec's task."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from fuzzyevo.envs import env_id

    torch.set_num_threads(1)
    env = gym.make(env_id(spec.task, spec.dims, spec.action), seed=spec.seed, split="train")
    model = PPO("MlpPolicy", env, seed=0, device="cpu")
    chunk = 2048  # sb3's default rollout: one update per chunk
    model.learn(chunk)  # warm-up
    return _learning_rate(model, chunk, seconds)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fuzzyevo.rl.throughput")
    parser.add_argument("--task", default="ca-gs-ra")
    parser.add_argument("--dims", type=int, default=2)
    parser.add_argument("--n-envs", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--action-repeat", type=int, default=1)
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.n_envs < 1 or args.action_repeat < 1:
        parser.error("--seconds must be above 0, --n-envs and --action-repeat at least 1")
    params = RLParams(
        budget=10**9, eval_every=10**9, n_envs=args.n_envs, action_repeat=args.action_repeat
    )
    print(
        f"{args.task} {args.dims}D, {args.n_envs} agents per call, action repeat "
        f"{args.action_repeat}, one torch thread"
    )
    print("what                    action  agent-steps/s")
    for action in ("motor", "doa"):
        spec = RLSpec(args.task, args.dims, "ppo", action, 0, params)
        print(f"environment alone       {action:6}  {environment_rate(spec, args.seconds):13,.0f}")
    for algorithm in ("ppo", "sac"):
        for action in ("motor", "doa"):
            spec = RLSpec(args.task, args.dims, algorithm, action, 0, params)
            rate = learning_rate(spec, args.seconds)
            print(f"{algorithm.upper()} learning{'':12}{action:6}  {rate:13,.0f}")
    for action in ("motor", "doa"):
        spec = RLSpec(args.task, args.dims, "ppo", action, 0, params)
        rate = gym_make_rate(spec, args.seconds)
        print(f"PPO gym.make, 1 agent   {action:6}  {rate:13,.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
