"""fuzzyevo.envs: the tasks as gymnasium environments."""

import re

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import fuzzyevo.envs  # noqa: E402
from fuzzyevo.behaviors.controllers import Controller  # noqa: E402
from fuzzyevo.behaviors.tasks import example_composite, get_task  # noqa: E402
from fuzzyevo.envs import IDS, TaskEnv, task_env  # noqa: E402
from fuzzyevo.world.environments import EnvironmentBatch  # noqa: E402
from fuzzyevo.world.sensors import observed_features  # noqa: E402


def test_every_shipped_task_is_registered_in_2d_and_3d():
    for name in ("CaGs2D", "CaGsRa2D", "CaGs3D", "CaGsRa3D", "GoalSeek2D"):
        assert f"fuzzyevo/{name}-v0" in IDS
        assert f"fuzzyevo/{name}-v0" in gym.registry
    env = gym.make("fuzzyevo/CaGsRa3D-v0", world="compact")
    assert env.unwrapped.task.name == "ca-gs-ra" and env.unwrapped.dims == 3
    assert env.action_space.shape == (3,)


@pytest.mark.parametrize(("task", "dims"), [("ca-gs", 2), ("ca-gs-ra", 3)])
def test_gymnasium_checks_the_environment(task, dims):
    check_env(TaskEnv(task, dims), skip_render_check=True)


def test_the_observation_table_is_the_sensor_table():
    """The module's table of indices names the sensed features in their order."""
    rows = re.findall(r"^(\d+)\s+(\S+)(?:\s+(\S+))?", task_env.__doc__, re.MULTILINE)
    two = [r[1] for r in rows if r[2] and not r[2].startswith("[")]
    three = [r[2] if r[2] and not r[2].startswith("[") else r[1] for r in rows]
    assert tuple(two) == observed_features(2)
    assert tuple(three) == observed_features(3)


@pytest.mark.parametrize(("task", "dims"), [("ca-gs", 2), ("ca-gs-ra", 2), ("ca-gs-ra", 3)])
def test_an_episode_returns_the_controllers_fitness(task, dims):
    """Driven by the commands the batch kernel computed for a controller, each
    episode ends as the kernel's did, its return is the controller's fitness (to
    rounding) and info's fitness is it to the bit."""
    env = TaskEnv(task, dims)
    controller = Controller(get_task(task), dims, "hierarchy")
    picked = [0, 1, 2, 3]
    batch = EnvironmentBatch.of([env.environments[e] for e in picked])
    recording = controller.record([example_composite(get_task(task), dims)], batch, env.params)
    for a, e in enumerate(picked):
        observation, info = env.reset(seed=a, options={"environment": e})
        assert observation in env.observation_space
        total, t, done = 0.0, 0, False
        while not done:
            observation, reward, terminated, truncated, info = env.step(recording.commands[a, t])
            total += reward
            t += 1
            done = terminated or truncated
        assert info["outcome"] == recording.outcome_name(a)
        assert truncated == (info["outcome"] == "timeout")
        assert t == recording.steps[a] == info["steps"]
        assert info["fitness"] == recording.fitness[a]
        assert total == pytest.approx(recording.fitness[a], rel=1e-12, abs=1e-9)
        with pytest.raises(gym.error.ResetNeeded):
            env.step(np.zeros(env.action_space.shape))


def test_bad_actions_are_refused_clearly():
    env = TaskEnv("ca-gs", 2)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(2))
    env.reset(seed=0)
    for bad in ([0.0, 0.0, 0.0], [np.nan, 0.0], [0.0, np.inf], [2.0, 0.0], "left"):
        with pytest.raises(ValueError, match=r"motor commands|finite"):
            env.step(bad)
    env.step([0.5, -0.5])  # the episode goes on after a refused action


def test_reset_picks_an_environment_and_the_world_is_the_constructors():
    env = TaskEnv("ca-gs", 2, world="compact", world_params={"max_steps": 5})
    assert env.params.max_steps == 5 and env.params.max_turn == 0.25
    env.reset(options={"environment": 7})
    assert env.environment == 7
    drawn = {env.reset(seed=s, options={"fold": 3})[1]["environment"] for s in range(20)}
    assert drawn <= {12, 13, 14, 15} and len(drawn) > 1
    # several folds (a learner training on 8): a draw from any of theirs, and one fold
    # as a list draws what the fold as a number draws
    several = {env.reset(seed=s, options={"fold": [0, 3]})[1]["environment"] for s in range(40)}
    assert several <= {0, 1, 2, 3, 12, 13, 14, 15} and several & {0, 1, 2, 3}
    assert several & {12, 13, 14, 15}
    alone = [env.reset(seed=s, options={"fold": [3]})[1]["environment"] for s in range(9)]
    assert alone == [env.reset(seed=s, options={"fold": 3})[1]["environment"] for s in range(9)]
    with pytest.raises(ValueError, match=r"not among 0\.\.3, 12\.\.15"):
        env.reset(options={"environment": 5, "fold": [0, 3]})
    assert env.reset(seed=4)[1]["environment"] == env.reset(seed=4)[1]["environment"]
    with pytest.raises(ValueError, match="not among"):
        env.reset(options={"environment": 2, "fold": 3})
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"environmnet": 2})
    env.reset(options={"environment": 0})
    steps = 0
    truncated = terminated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step([0.0, 0.0])
        steps += 1
    assert truncated and steps == 5 and info["outcome"] == "timeout"


def test_the_module_registers_once():
    import importlib

    importlib.reload(fuzzyevo.envs)
    assert sum(1 for k in gym.registry if k.startswith("fuzzyevo/")) == len(IDS)
