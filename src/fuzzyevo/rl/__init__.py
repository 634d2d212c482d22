"""Reinforcement-learning baselines: stable-baselines3's PPO and SAC as learners of
experiment blocks (``pip install torch==2.13.0`` then ``pip install -e ".[rl]"``).

Importing this package registers the learners ``ppo`` and ``sac`` with
:mod:`fuzzyevo.experiment.learners` (without importing torch: that waits for a run),
so an experiment file's block may say ``controllers = ["ppo", "sac"]`` with
``actions = ["motor", "doa"]`` and a ``[block.rl]`` table. The learning itself:
:mod:`fuzzyevo.rl.learn`; the sb3 vector environment: :mod:`fuzzyevo.rl.vec_env`.
"""

from __future__ import annotations

from typing import Any

from fuzzyevo.experiment.learners import Learner, register_learner

__all__ = ["LEARNER_DEFAULTS"]

#: Each learner's hyperparameters and their defaults (sb3's, but a shorter PPO rollout
#: per agent, since many agents collect it together, and a smaller SAC warm-up).
#: ``net_width``: both hidden layers of the policy and value networks.
LEARNER_DEFAULTS: dict[str, dict[str, float | int]] = {
    "ppo": {
        "learning_rate": 3e-4,
        "n_steps": 128,
        "batch_size": 256,
        "n_epochs": 4,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "ent_coef": 0.0,
        "net_width": 64,
    },
    "sac": {
        "learning_rate": 3e-4,
        "buffer_size": 1_000_000,
        "batch_size": 256,
        "gamma": 0.99,
        "tau": 0.005,
        "learning_starts": 1000,
        "train_freq": 1,
        "gradient_steps": 1,
        "net_width": 64,
    },
}


def _advance(*args: Any) -> Any:
    # imported here, so that registering needs neither torch nor gymnasium
    from fuzzyevo.rl.learn import advance

    return advance(*args)


for _name, _defaults in LEARNER_DEFAULTS.items():
    register_learner(Learner(_name, _defaults, _advance, f"stable-baselines3 {_name.upper()}"))
