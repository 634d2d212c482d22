"""fuzzyevo.rl.evaluate (issue 24, item 4b): a policy's outcome and fitness in every
environment of a run's split, in environment order, held to the batch kernel; and
the learners' named setting of sb3's own defaults (item 4d)."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from fuzzyevo import rl
from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.envs import FuzzyPolicy, TaskEnv, env_id
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.parameters import RunSpec
from fuzzyevo.world.environments import EnvironmentBatch, fold_indices
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES


def _kernel(task: str, dims: int, indices: list[int]):
    environments = task_environments(get_task(task), dims, WorldParams())
    batch = EnvironmentBatch.of([environments[i] for i in indices])
    composite = example_composite(get_task(task), dims)
    return Controller(get_task(task), dims, "hierarchy").run([composite], batch, WorldParams())


@pytest.mark.parametrize(("task", "dims"), [("ca-gs-ra", 2), ("ca-gs-ra", 3), ("ca-gs", 2)])
@pytest.mark.parametrize("action", ["motor", "doa"])
def test_a_fuzzy_policy_scores_what_the_kernel_scores(task, dims, action):
    """The example composite on seed 5's training, validation and testing splits: the
    kernel's fitness, steps and outcomes, to the bit, in each environment's place."""
    policy = FuzzyPolicy(task, dims, example_composite(get_task(task), dims), output=action)
    for role, split in enumerate(("train", "validation", "test")):
        got = rl.evaluate(policy, env_id(task, dims, action), seed=5, split=split)
        indices = fold_indices(RunSpec(task, dims, "full", 5).folds[role])
        assert got.environments == tuple(indices)
        kernel = _kernel(task, dims, indices)
        assert got.fitness == tuple(float(f) for f in kernel.fitness)
        assert got.steps == tuple(int(s) for s in kernel.steps)
        assert got.outcomes == tuple(OUTCOMES[int(o)] for o in kernel.outcome)
        assert got.mean == float(np.mean(kernel.fitness))


def test_the_outcomes_are_in_environment_order_not_finishing_order():
    """Over all 40 environments the episodes end at very different steps; each entry
    is still its environment's own episode (run alone, one environment at a time)."""
    composite = example_composite(get_task("ca-gs-ra"), 2)
    policy = FuzzyPolicy("ca-gs-ra", 2, composite)
    got = rl.evaluate(policy, "fuzzyevo/CaGsRa2D-v0")
    assert got.environments == tuple(range(40))
    finishing = sorted(range(40), key=lambda k: (got.steps[k], k))
    assert finishing != list(range(40))  # so finishing order would be another order
    for e in (0, 7, 21, 39):
        alone = rl.evaluate(policy, "fuzzyevo/CaGsRa2D-v0", folds=[e // 4])
        assert alone.fitness[alone.environments.index(e)] == got.fitness[e]


class ZeroModel:
    """Anything with sb3's ``predict``: a batch of observations in, actions out."""

    def __init__(self) -> None:
        self.calls: list[tuple[tuple[int, ...], bool]] = []

    def predict(self, observations, deterministic=False):
        self.calls.append((np.shape(observations), deterministic))
        return np.zeros((len(observations), 3)), None


def test_an_sb3_model_and_a_callable_are_policies_too():
    model = ZeroModel()
    by_model = rl.evaluate(model, "fuzzyevo/CaGsRa2D-DOA-v0", seed=2, split="validation")
    # one batched, deterministic call per step, every call the whole split's batch
    assert {call for call in model.calls} == {((4, 9), True)}
    assert len(model.calls) == max(by_model.steps)
    by_callable = rl.evaluate(lambda o: np.zeros(3), "fuzzyevo/CaGsRa2D-DOA-v0", 2, "validation")
    assert by_callable == by_model
    # the zero action is DOA 0.5 everywhere: the equal-DOA composite, given as DOAs
    env = TaskEnv("ca-gs-ra", 2, action="doa")
    for k, e in enumerate(by_model.environments):
        env.reset(options={"environment": e})
        while True:
            _, _, terminated, truncated, info = env.step_doas(np.full(3, 0.5))
            if terminated or truncated:
                break
        assert info["fitness"] == by_model.fitness[k]
    # beyond the box an action saturates, as sb3 clips it
    clipped = rl.evaluate(lambda o: np.full(3, 7.0), "fuzzyevo/CaGsRa2D-DOA-v0", 2, "validation")
    assert clipped == rl.evaluate(lambda o: np.ones(3), "fuzzyevo/CaGsRa2D-DOA-v0", 2, "validation")


def test_an_evaluation_is_a_small_frozen_record():
    got = rl.evaluate(lambda o: np.zeros(2), "fuzzyevo/CaGs2D-v0", seed=0, split="test")
    assert [f.name for f in dataclasses.fields(got)] == [
        "environments",
        "outcomes",
        "fitness",
        "steps",
    ]
    with pytest.raises(dataclasses.FrozenInstanceError):
        got.fitness = ()  # type: ignore[misc]


def test_bad_policies_and_splits_are_the_projects_errors():
    composite = example_composite(get_task("ca-gs"), 2)
    with pytest.raises(FuzzyevoError, match="output='motor' cannot act in an action='doa'"):
        rl.evaluate(FuzzyPolicy("ca-gs", 2, composite), "fuzzyevo/CaGs2D-DOA-v0", 0, "test")
    with pytest.raises(FuzzyevoError, match="a policy is an sb3 model"):
        rl.evaluate(42, "fuzzyevo/CaGs2D-v0", 0, "test")
    with pytest.raises(FuzzyevoError, match="did you mean 'test'"):
        rl.evaluate(lambda o: np.zeros(2), "fuzzyevo/CaGs2D-v0", 0, "tests")


def test_the_sb3_defaults_setting_is_sb3s_own_defaults():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO, SAC

    from fuzzyevo.experiment.learners import RLParams, get_learner

    for name, algorithm, width in (("ppo", PPO, 64), ("sac", SAC, 256)):
        setting = dict(rl.LEARNER_SETTINGS[name]["sb3-defaults"])
        assert setting.pop("net_width") == width
        signature = inspect.signature(algorithm.__init__).parameters
        assert setting == {k: signature[k].default for k in setting}
        assert set(setting) | {"net_width"} == set(get_learner(name).defaults)
    params = RLParams().with_setting("ppo", "sb3-defaults", n_epochs=3)
    assert dict(params.hyperparameters)["n_steps"] == 2048
    assert dict(params.hyperparameters)["n_epochs"] == 3
