"""experiment.learners: a learner run's spec (its checks, folds, seeds and key) and the
learner registry."""

import pytest

from fuzzyevo.experiment.learners import (
    LearnerError,
    RLParams,
    RLSpec,
    get_learner,
    learners,
)
from fuzzyevo.world.params import WorldParams


def test_params_are_whole_numbers_of_at_least_one_and_count_their_intervals():
    assert RLParams(budget=100, eval_every=30).evaluations == 4  # 30, 60, 90, 100
    assert RLParams(budget=90, eval_every=30).evaluations == 3
    for bad in ({"budget": 0}, {"eval_every": 2.5}, {"n_envs": True}):
        with pytest.raises(LearnerError, match="must be a whole number >= 1"):
            RLParams(**bad)


def test_a_spec_is_checked():
    with pytest.raises(LearnerError, match="unknown action 'steer'"):
        RLSpec("ca-gs", 2, "ppo", "steer", 0)
    with pytest.raises(LearnerError, match="goalseek has no primitives"):
        RLSpec("goalseek", 2, "ppo", "doa", 0)
    with pytest.raises(LearnerError, match="seed must be a whole number >= 0"):
        RLSpec("ca-gs", 2, "ppo", "motor", -1)


def test_folds_labels_and_keys():
    spec = RLSpec("ca-gs-ra", 3, "sac", "doa", 9, RLParams(budget=50, eval_every=10))
    assert spec.folds == (9, 0, 1)
    assert spec.controller == "sac-doa" and spec.label == "ca-gs-ra/3d/sac-doa/seed9"
    assert RLSpec.from_dict(spec.as_dict()) == spec
    assert RLSpec.from_dict(spec.as_dict()).key() == spec.key()
    changed = [
        RLSpec("ca-gs-ra", 3, "sac", "doa", 8, spec.rl),
        RLSpec("ca-gs-ra", 3, "ppo", "doa", 9, spec.rl),
        RLSpec("ca-gs-ra", 3, "sac", "doa", 9, RLParams(budget=60, eval_every=10)),
        RLSpec("ca-gs-ra", 3, "sac", "doa", 9, spec.rl, WorldParams(max_steps=10)),
    ]
    assert len({spec.key(), *(c.key() for c in changed)}) == 5


def test_training_folds_are_checked_and_left_out_of_the_key_at_one():
    for bad in (0, 3, 2.5, "8", True):
        with pytest.raises(LearnerError, match="training_folds must be 1 or 8"):
            RLParams(training_folds=bad)
    plain = RLSpec("ca-gs", 2, "ppo", "motor", 3)
    assert "training_folds" not in plain.as_dict()["rl"] and plain.train_folds == (3,)
    eight = RLSpec("ca-gs", 2, "ppo", "motor", 3, RLParams(training_folds=8))
    assert eight.as_dict()["rl"]["training_folds"] == 8 and eight.key() != plain.key()
    assert RLSpec.from_dict(eight.as_dict()) == eight and eight.folds == plain.folds
    assert eight.train_folds == (0, 1, 2, 3, 6, 7, 8, 9)
    assert eight.label == "ca-gs/2d/ppo-motor/seed3/train8folds"


def test_each_interval_has_its_own_seed_from_the_runs_seed_and_configuration():
    spec = RLSpec("ca-gs", 2, "ppo", "motor", 3)
    seeds = [spec.piece_seed(k) for k in range(5)]
    assert seeds == [RLSpec("ca-gs", 2, "ppo", "motor", 3).piece_seed(k) for k in range(5)]
    assert len(set(seeds)) == 5
    assert spec.piece_seed(0) != RLSpec("ca-gs", 2, "ppo", "motor", 4).piece_seed(0)
    assert spec.piece_seed(0) != RLSpec("ca-gs", 2, "sac", "motor", 3).piece_seed(0)


def test_the_shipped_learners_are_registered_and_an_unknown_one_is_named():
    pytest.importorskip("stable_baselines3")
    assert {"ppo", "sac"} <= set(learners())
    assert get_learner("ppo").name == "ppo" and "learning_rate" in get_learner("ppo").defaults
    with pytest.raises(LearnerError, match=r"unknown learner 'a2c' .*\(learners: .*ppo"):
        get_learner("a2c")
