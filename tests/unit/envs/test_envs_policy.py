"""FuzzyPolicy, the action-abstracted (DOA) variant, the vector environment and
rendering: each held to the batch kernel's episodes to the bit."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from fuzzyevo.behaviors.controllers import Controller  # noqa: E402
from fuzzyevo.behaviors.tasks import example_composite, get_task, primitive_ruleset  # noqa: E402
from fuzzyevo.envs import FuzzyPolicy, TaskEnv, TaskVectorEnv  # noqa: E402
from fuzzyevo.world.environments import EnvironmentBatch  # noqa: E402


def episode(env, policy, e, step=None):
    """One episode in environment ``e``: (fitness by the kernel's sum, return, steps);
    ``step``: how to step with the policy's output (default ``env.step``)."""
    step = step or env.step
    observation, _ = env.reset(options={"environment": e})
    total, done = 0.0, False
    while not done:
        observation, reward, terminated, truncated, info = step(policy(observation))
        total += reward
        done = terminated or truncated
    return info["fitness"], total, info["steps"], info["outcome"]


def kernel(task, dims, kind, ruleset, env, picked):
    controller = Controller(get_task(task), dims, kind)
    batch = EnvironmentBatch.of([env.environments[e] for e in picked])
    return controller.run([ruleset], batch, env.params)


@pytest.mark.parametrize(("task", "dims"), [("ca-gs", 2), ("ca-gs-ra", 2), ("ca-gs-ra", 3)])
def test_a_hierarchy_as_a_policy_is_the_kernel_to_the_bit(task, dims):
    """The example composite as a FuzzyPolicy in the motor environment, and as DOAs
    in the action-abstracted one (given as DOAs, ``step_doas``): the kernel's steps,
    outcome and fitness, to the bit; as actions through the [-1, 1] map (``step``), to
    within the map's rounding of DOAs below 0.25."""
    composite = example_composite(get_task(task), dims)
    picked = [0, 5, 12, 26]
    motor_env = TaskEnv(task, dims)
    doa_env = TaskEnv(task, dims, action="doa")
    result = kernel(task, dims, "hierarchy", composite, motor_env, picked)
    motor = FuzzyPolicy(task, dims, composite)
    doas = FuzzyPolicy(task, dims, composite, output="doa")
    assert doas.action_size == doa_env.action_space.shape[0]
    exact = (doa_env.step_doas, doas.doas)
    for a, e in enumerate(picked):
        for env, policy, step in ((motor_env, motor, None), (doa_env, exact[1], exact[0])):
            fitness, total, steps, _ = episode(env, policy, e, step)
            assert fitness == result.fitness[a]
            assert steps == result.steps[a]
            assert total == pytest.approx(fitness, rel=1e-12, abs=1e-9)
        fitness, _, steps, _ = episode(doa_env, doas, e)
        assert fitness == pytest.approx(result.fitness[a], rel=1e-9)


def test_a_single_ruleset_as_a_policy_is_the_kernel_to_the_bit():
    ruleset = primitive_ruleset("goal-seek", 2)
    env = TaskEnv("goalseek", 2)
    picked = [0, 1, 2]
    result = kernel("goalseek", 2, "single", ruleset, env, picked)
    policy = FuzzyPolicy("goalseek", 2, ruleset)
    for a, e in enumerate(picked):
        assert episode(env, policy, e)[0] == result.fitness[a]
    batch = policy(np.stack([env.reset(options={"environment": e})[0] for e in picked]))
    assert batch.shape == (3, 2)


def test_doas_that_differ_give_different_motion():
    """The DOA action is not ignored: all-GOALSEEK and all-COLLISIONAVOIDANCE part."""
    env = TaskEnv("ca-gs", 2, action="doa")
    assert env.action_names == ("collision-avoidance-doa", "goal-seek-doa")
    ends = []
    for action in ([0.0, 1.0], [1.0, 0.0]):
        env.reset(options={"environment": 3})
        for _ in range(60):
            env.step(np.array(action))
        ends.append(env._position()[:2])
    assert not np.allclose(ends[0], ends[1])


def test_the_vector_environment_steps_each_agent_as_the_single_one():
    composite = example_composite(get_task("ca-gs-ra"), 2)
    policy = FuzzyPolicy("ca-gs-ra", 2, composite, output="doa")
    vector = TaskVectorEnv(6, "ca-gs-ra", 2, action="doa")
    single = TaskEnv("ca-gs-ra", 2, action="doa")
    observations, infos = vector.reset(seed=3)
    environments = infos["environment"].copy()
    expected = {int(e): episode(single, policy, int(e))[0] for e in environments}
    finished: dict[int, float] = {}
    for _ in range(2000):
        observations, rewards, terminated, truncated, infos = vector.step(policy(observations))
        assert rewards.shape == (6,) and observations.shape == (6, 9)
        if "final_info" in infos:
            for i in np.flatnonzero(infos["_final_info"]):
                finished.setdefault(i, infos["final_info"][i]["fitness"])
                assert terminated[i] or truncated[i]
        if len(finished) == 6:
            break
    assert finished == {i: expected[int(environments[i])] for i in range(6)}


def test_rgb_frames_and_generated_worlds():
    env = TaskEnv("ca-gs-ra", 3, render_mode="rgb_array")
    check_env(env)
    env.reset(seed=1, options={"generated": True})
    first = env.current_environment()
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0  # not blank
    env.reset(seed=1, options={"generated": True})
    assert np.array_equal(env.current_environment().goal, first.goal)
    env.reset(seed=2, options={"generated": True})
    assert not np.array_equal(env.current_environment().goal, first.goal)
    assert TaskEnv("ca-gs", 2).render() is None


def test_bad_arguments_are_clear_errors():
    with pytest.raises(ValueError, match="has no hierarchy"):
        TaskEnv("goalseek", 2, action="doa")
    with pytest.raises(ValueError, match="action is one of"):
        TaskEnv("ca-gs", 2, action="doas")
    with pytest.raises(ValueError, match="render_mode"):
        TaskEnv("ca-gs", 2, render_mode="human")
    env = TaskEnv("ca-gs", 2, action="doa")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"DOA actions are in \[-1, 1\]"):
        env.step([-1.5, 1.0])
    with pytest.raises(ValueError, match=r"DOAs are in \[0, 1\]"):
        env.step_doas([-0.5, 1.0])
    with pytest.raises(ValueError, match="generated takes no"):
        env.reset(options={"generated": True, "fold": 2})
    with pytest.raises(gym.error.NameNotFound):
        gym.make("fuzzyevo/CaGsRb2D-v0")
    with pytest.raises(ValueError, match="sensed features"):
        FuzzyPolicy("ca-gs", 2, example_composite(get_task("ca-gs"), 2))(np.zeros(4))
    vector = TaskVectorEnv(2, "ca-gs", 2)
    with pytest.raises(gym.error.ResetNeeded):
        vector.step(np.zeros((2, 2)))
    vector.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vector.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="not finite"):
        vector.step(np.full((2, 2), np.nan))


def test_gymnasium_imports_the_module_itself_from_the_id():
    """Gymnasium 1.x has no plug-in entry point: ``module:id`` imports the module."""
    env = gym.make("fuzzyevo.envs:fuzzyevo/CaGs2D-DOA-v0")
    assert env.spec.id == "fuzzyevo/CaGs2D-DOA-v0"
    assert env.action_space.shape == (2,)
