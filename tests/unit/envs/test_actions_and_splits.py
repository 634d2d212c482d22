"""Issue 24, items 1 and 4(a): the DOA action space starts neutral (a in [-1, 1] is
DOA (a + 1) / 2, so a zero action weighs every primitive at 0.5), every variant's box
is symmetric, and ``gym.make(ID, seed=S, split=...)`` gives the GE run's folds."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from fuzzyevo.behaviors.controllers import Controller  # noqa: E402
from fuzzyevo.behaviors.tasks import get_task  # noqa: E402
from fuzzyevo.envs import (  # noqa: E402
    IDS,
    SplitError,
    TaskEnv,
    TaskVectorEnv,
    action_of_doa,
    doa_of_action,
)
from fuzzyevo.errors import FuzzyevoError  # noqa: E402
from fuzzyevo.experiment.parameters import RunSpec  # noqa: E402
from fuzzyevo.world.control import tree_commands  # noqa: E402
from fuzzyevo.world.environments import fold_indices  # noqa: E402


def test_the_map_at_the_ends_the_middle_and_outside_the_box():
    actions = np.array([-1.0, 0.0, 1.0, -0.5, 0.5, -3.0, 2.5, -1e-300])
    np.testing.assert_array_equal(
        doa_of_action(actions), [0.0, 0.5, 1.0, 0.25, 0.75, 0.0, 1.0, 0.5]
    )
    np.testing.assert_array_equal(action_of_doa([0.0, 0.5, 1.0, 0.25]), [-1.0, 0.0, 1.0, -0.5])
    # the round trip is exact at 0 and on [0.25, 1], within 2**-55 below 0.25
    rng = np.random.default_rng(0)
    high = np.concatenate([[0.0, 0.25, 1.0], rng.uniform(0.25, 1.0, 1000)])
    np.testing.assert_array_equal(doa_of_action(action_of_doa(high)), high)
    low = rng.uniform(0.0, 0.25, 1000)
    assert np.max(np.abs(doa_of_action(action_of_doa(low)) - low)) <= 2.0**-55


@pytest.mark.parametrize("env_id", IDS)
def test_every_action_box_is_symmetric(env_id):
    space = gym.make(env_id).action_space
    assert np.all(space.low == -1.0) and np.all(space.high == 1.0)


def _zero_action_episode(task, dims, e, action):
    env = TaskEnv(task, dims, action="doa")
    env.reset(options={"environment": e})
    while True:
        _, _, terminated, truncated, info = env.step(action(env))
        if terminated or truncated:
            return info["fitness"], info["steps"]


def _given_doas_episode(task, dims, e, doa):
    """The same episode through the motor environment, its commands computed here from
    the hand-made primitives with every DOA ``doa`` (the tree's given-DOA path)."""
    motor = TaskEnv(task, dims)
    controller = Controller(get_task(task), dims, "hierarchy")
    pack, tree, _ = controller.compiled(())
    n = len(get_task(task).primitives)
    observation, _ = motor.reset(options={"environment": e})
    while True:
        commands = np.zeros((1, len(motor.motor_names)))
        states = np.zeros((1, motor._states.shape[1]))
        states[0, : len(observation)] = observation
        tree_commands(
            pack.arrays, tree, -1, states, np.full((1, n), doa), commands, np.zeros((1, 0))
        )
        observation, _, terminated, truncated, info = motor.step(commands[0])
        if terminated or truncated:
            return info["fitness"], info["steps"]


@pytest.mark.parametrize(("task", "dims"), [("ca-gs", 2), ("ca-gs-ra", 2), ("ca-gs-ra", 3)])
def test_a_zero_action_is_doa_one_half_for_every_primitive(task, dims):
    """An untrained zero-mean policy's first action: DOA 0.5 for each primitive, the
    same episode as the primitives fused with every DOA 0.5 (and, Center of Sums being
    a ratio and halving exact, as the equal-DOA composite with every DOA 1)."""
    for e in (0, 9, 30):
        zero = _zero_action_episode(task, dims, e, lambda env: np.zeros(env.action_space.shape))
        assert zero == _given_doas_episode(task, dims, e, 0.5)
        assert zero == _given_doas_episode(task, dims, e, 1.0)
        # and not what the old [0, 1] box's zero was: every behavior off
        assert zero != _given_doas_episode(task, dims, e, 0.0)


@pytest.mark.parametrize("seed", [0, 1, 7, 9, 10, 23])
@pytest.mark.parametrize(("split", "role"), [("train", 0), ("validation", 1), ("test", 2)])
def test_a_split_is_the_ge_runs_folds(seed, split, role):
    fold = RunSpec("ca-gs-ra", 2, "full", seed).folds[role]
    env = gym.make("fuzzyevo/CaGsRa2D-DOA-v0", seed=seed, split=split).unwrapped
    assert env.candidates == tuple(fold_indices(fold))
    drawn = {env.reset(seed=s)[1]["environment"] for s in range(30)}
    assert drawn == set(fold_indices(fold))
    vector = TaskVectorEnv(8, "ca-gs-ra", 2, seed=seed, split=split)
    _, infos = vector.reset(seed=1)
    assert set(infos["environment"]) <= set(fold_indices(fold))


def test_eight_training_folds_and_explicit_folds():
    spec = RunSpec("ca-gs", 2, "full", 4)
    _, validation, test = spec.folds
    env = TaskEnv("ca-gs", 2, seed=4, split="train", training_folds=8)
    others = [f for f in range(10) if f not in (validation, test)]
    assert env.candidates == tuple(i for f in others for i in fold_indices(f))
    assert len(env.candidates) == 32
    assert TaskEnv("ca-gs", 2, seed=4, split="test", training_folds=8).candidates == tuple(
        fold_indices(test)
    )
    assert TaskEnv("ca-gs", 2, folds=[7, 2]).candidates == (8, 9, 10, 11, 28, 29, 30, 31)
    assert TaskEnv("ca-gs", 2).candidates == tuple(range(40))


@pytest.mark.parametrize(
    ("kwargs", "says"),
    [
        ({"seed": 0, "split": "valid"}, "unknown split 'valid' (did you mean 'validation'?)"),
        ({"seed": 0, "split": "val"}, "(did you mean 'validation'?)"),
        ({"seed": 0, "split": "training"}, "(did you mean 'train'?)"),
        ({"seed": 0, "split": "Test"}, "(did you mean 'test'?)"),
        ({"seed": 0, "split": 2}, "unknown split 2 (choose from train, validation, test)"),
        ({"split": "test"}, "give seed= too"),
        ({"seed": 3}, "give split= too"),
        ({"seed": -1, "split": "test"}, "seed must be a whole number"),
        ({"seed": 0, "split": "train", "training_folds": 3}, "training_folds must be 1 or 8"),
        ({"folds": [3, 3]}, "distinct folds"),
        ({"folds": [10]}, "distinct folds"),
        ({"folds": [1], "seed": 0, "split": "test"}, "not both"),
    ],
)
def test_bad_splits_are_one_clear_error(kwargs, says):
    with pytest.raises(SplitError) as raised:
        gym.make("fuzzyevo/CaGs2D-v0", **kwargs)
    assert isinstance(raised.value, FuzzyevoError)
    message = str(raised.value)
    assert says in message and "\n" not in message


def test_a_reset_stays_in_the_split():
    env = TaskEnv("ca-gs", 2, seed=0, split="test")  # fold 2: environments 8..11
    env.reset(options={"environment": 9, "fold": 2})
    with pytest.raises(ValueError, match="not among"):
        env.reset(options={"environment": 3})
    with pytest.raises(SplitError, match="fold 5 is not in the test split"):
        env.reset(options={"fold": 5})
