"""Action repeat: an action held for k simulation steps is k steps of the same action,
in TaskEnv and in the vector environment, to the bit."""

import functools
import operator

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from fuzzyevo.envs import TaskEnv, TaskVectorEnv

CASES = [("ca-gs-ra", 2, "motor"), ("ca-gs-ra", 2, "doa"), ("ca-gs", 3, "doa")]


def _actions(env, n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (n, *env.action_space.shape))


@pytest.mark.parametrize(("task", "dims", "action"), CASES)
@pytest.mark.parametrize("k", [2, 5])
def test_a_repeated_action_is_k_steps_of_that_action(task, dims, action, k):
    held = TaskEnv(task, dims, world="compact", action=action, action_repeat=k)
    single = TaskEnv(task, dims, world="compact", action=action)
    for environment in (3, 17):
        held.reset(options={"environment": environment})
        single.reset(options={"environment": environment})
        decisions = 0
        for a in _actions(held, 2000, environment):
            obs, reward, terminated, truncated, info = held.step(a)
            rewards = []
            for _ in range(k):
                obs1, r1, terminated1, truncated1, info1 = single.step(a)
                rewards.append(r1)
                if terminated1 or truncated1:
                    break
            decisions += 1
            assert np.array_equal(obs, obs1) and info == info1
            assert reward == functools.reduce(operator.add, rewards)
            assert (terminated, truncated) == (terminated1, truncated1)
            if terminated or truncated:
                break
        assert terminated or truncated
        # the decisions are about a k-th of the simulation steps
        assert decisions == -(-info["steps"] // k) or terminated


@pytest.mark.parametrize(("task", "dims", "action"), CASES)
def test_the_vector_environment_repeats_as_each_agent_alone(task, dims, action):
    k, n = 3, 4
    vector = TaskVectorEnv(n, task, dims, world="compact", action=action, action_repeat=k)
    alone = [TaskEnv(task, dims, world="compact", action=action, action_repeat=k) for _ in range(n)]
    _, infos = vector.reset(seed=5)
    for i, env in enumerate(alone):
        env.reset(options={"environment": int(infos["environment"][i])})
    running = np.ones(n, bool)
    for actions in _actions(alone[0], 1000, 1)[:, None, :].repeat(n, axis=1):
        obs, rewards, terminated, truncated, infos = vector.step(actions)
        for i in np.flatnonzero(running):
            obs1, r1, terminated1, truncated1, info1 = alone[i].step(actions[i])
            assert rewards[i] == r1 and terminated[i] == terminated1 and truncated[i] == truncated1
            if terminated1 or truncated1:  # the vector reset it: compare its last
                assert np.array_equal(infos["final_obs"][i], obs1)
                assert infos["final_info"][i]["fitness"] == info1["fitness"]
                running[i] = False
            else:
                assert np.array_equal(obs[i], obs1)
        if not running.any():
            break
    assert not running.any()


def test_the_budget_counts_simulation_steps_not_decisions():
    k, n = 4, 3
    vector = TaskVectorEnv(n, "ca-gs", 2, world="compact", action_repeat=k)
    vector.reset(seed=0)
    counted = 0
    for _ in range(300):
        before = vector._agent_steps.copy()
        _, _, terminated, truncated, infos = vector.step(np.zeros((n, 2)))
        for i in range(n):
            ended = terminated[i] or truncated[i]
            after = infos["final_info"][i]["steps"] if ended else vector._agent_steps[i]
            counted += after - before[i]
    assert vector.simulated_steps == counted
    assert 300 * n < counted <= 300 * n * k


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "4"])
def test_a_bad_action_repeat_is_refused_in_one_line(bad):
    with pytest.raises(ValueError, match="action_repeat is"):
        TaskEnv("ca-gs", 2, action_repeat=bad)
