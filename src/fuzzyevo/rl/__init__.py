"""Reinforcement-learning baselines: stable-baselines3's PPO and SAC as learners of
experiment blocks (``pip install torch==2.13.0`` then ``pip install -e ".[rl]"``).

Importing this package registers the learners ``ppo`` and ``sac`` with
:mod:`fuzzyevo.experiment.learners` (without importing torch: that waits for a run),
so an experiment file's block may say ``controllers = ["ppo", "sac"]`` with
``actions = ["motor", "doa"]`` and a ``[block.rl]`` table. The learning itself:
:mod:`fuzzyevo.rl.learn`; the sb3 vector environment: :mod:`fuzzyevo.rl.vec_env`;
a policy scored on a run's split, per environment: :func:`evaluate`
(:mod:`fuzzyevo.rl.evaluation`).

Hyperparameters: a learner block's ``[block.rl.ppo]`` table (or ``sac``) sets them
over :data:`LEARNER_DEFAULTS`; ``setting = "sb3-defaults"`` there starts instead from
stable-baselines3's own constructor defaults (:data:`LEARNER_SETTINGS`), what a new user
gets from ``PPO("MlpPolicy", env)``, so that they can be one of the tuned settings;
the table's other keys still override it. sb3's ``n_steps`` and ``train_freq`` count
per agent, so with ``n_envs = 16`` sb3's default PPO rollout is 16 x 2,048 agent-steps
(``n_envs = 1`` is one ``gym.make`` environment's).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from fuzzyevo.experiment.learners import Learner, register_learner

if TYPE_CHECKING:
    from fuzzyevo.rl.evaluation import Evaluation

__all__ = ["LEARNER_DEFAULTS", "LEARNER_SETTINGS", "evaluate"]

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


#: Named settings of each learner's hyperparameters, every one given: ``sb3-defaults``
#: is stable-baselines3 2.x's constructor defaults (``net_width``: its default
#: ``net_arch``, [64, 64] for PPO's MlpPolicy and [256, 256] for SAC's).
LEARNER_SETTINGS: dict[str, dict[str, dict[str, float | int]]] = {
    "ppo": {
        "sb3-defaults": {
            "learning_rate": 3e-4,
            "n_steps": 2048,
            "batch_size": 64,
            "n_epochs": 10,
            "gamma": 0.99,
            "gae_lambda": 0.95,
            "clip_range": 0.2,
            "ent_coef": 0.0,
            "net_width": 64,
        }
    },
    "sac": {
        "sb3-defaults": {
            "learning_rate": 3e-4,
            "buffer_size": 1_000_000,
            "batch_size": 256,
            "gamma": 0.99,
            "tau": 0.005,
            "learning_starts": 100,
            "train_freq": 1,
            "gradient_steps": 1,
            "net_width": 256,
        }
    },
}


def evaluate(
    policy: Any, env_id: str, seed: int | None = None, split: str | None = None, **kwargs: Any
) -> Evaluation:
    """``policy``'s episode in each environment of ``env_id``'s ``split`` for a run of
    ``seed``, in environment order (:func:`fuzzyevo.rl.evaluation.evaluate`, which says
    what a policy may be and what ``kwargs`` take)."""
    # imported here, so that registering the learners needs no gymnasium
    from fuzzyevo.rl.evaluation import evaluate as run

    return run(policy, env_id, seed, split, **kwargs)


def _advance(*args: Any) -> Any:
    # imported here, so that registering needs neither torch nor gymnasium
    from fuzzyevo.rl.learn import advance

    return advance(*args)


for _name, _defaults in LEARNER_DEFAULTS.items():
    register_learner(
        Learner(
            _name,
            _defaults,
            _advance,
            f"stable-baselines3 {_name.upper()}",
            settings=LEARNER_SETTINGS[_name],
        )
    )
