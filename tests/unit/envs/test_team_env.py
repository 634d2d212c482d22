"""TeamEnv, a multi-agent task's team worlds as a PettingZoo Parallel environment:
PettingZoo's API test passes, a FuzzyPolicy driving every agent is the batch kernel's
team episode to the bit (per-agent fitness, steps, outcomes, team fitness), seeds make
resets deterministic, and bad input is refused with the project's errors.

The multi-agent tasks are not shipped yet: a test task (CA-GS worlds of the crossing
generator, four agents by default) stands in for them, and TeamEnv reads only the
Task's attributes (multi_agent, agents, team_world), as it will theirs."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.error import ResetNeeded  # noqa: E402
from pettingzoo.test import parallel_api_test  # noqa: E402
from repo import REPO  # noqa: E402

from fuzzyevo.behaviors.controllers import Controller  # noqa: E402
from fuzzyevo.behaviors.tasks import REGISTRY, Task, TaskError, example_composite  # noqa: E402
from fuzzyevo.envs import FuzzyPolicy, SplitError, team_policies  # noqa: E402
from fuzzyevo.envs.team_env import TeamEnv, parallel_env  # noqa: E402
from fuzzyevo.fuzzy.language import parse_ruleset  # noqa: E402
from fuzzyevo.world import sensors  # noqa: E402
from fuzzyevo.world.environments import EnvironmentBatch  # noqa: E402
from fuzzyevo.world.params import WorldParameterError  # noqa: E402
from fuzzyevo.world.simulator import OUTCOMES  # noqa: E402
from fuzzyevo.world.teams import TeamError, team_outcomes  # noqa: E402

TASK = Task(
    "team-test",
    ("monolithic", "full", "large", "medium", "small"),
    obstacles=True,
    hazards=False,
    hierarchy="ca-gs",
    generator="crossing",
    agents=4,
    generator_settings=(("heading_spread", 0.0),),
)

#: A single ruleset that reads the team sensors: goal seeking, and turning away from
#: the agent on a collision course (a controller blind to them would not).
AGENT_AWARE = """
IF goal-dir IS LEFT THEN steer-dir IS LEFT
IF goal-dir IS SMALL_LEFT THEN steer-dir IS SMALL_LEFT
IF goal-dir IS CENTER THEN steer-dir IS CENTER AND steer-speed IS FASTER
IF goal-dir IS SMALL_RIGHT THEN steer-dir IS SMALL_RIGHT
IF goal-dir IS RIGHT THEN steer-dir IS RIGHT
IF agent-time-till-collision IS NOW THEN steer-speed IS MUCH_SLOWER
IF agent-time-till-collision IS NOT DISTANT AND agent-dir IS SMALL_LEFT THEN steer-dir IS RIGHT
IF agent-time-till-collision IS NOT DISTANT AND agent-dir IS SMALL_RIGHT THEN steer-dir IS LEFT
IF agent-time-till-collision IS NOT DISTANT AND agent-dir IS CENTER THEN steer-dir IS RIGHT
"""


@pytest.fixture(autouse=True)
def team_task():
    with REGISTRY.temporarily(TASK.name, TASK):
        yield TASK


def episode(env, policy, team, step=None):
    """One team episode with ``policy`` driving every agent: per agent the kernel's
    sum (info["fitness"]), the return, the steps and the outcome, and the team
    fitness of the last infos."""
    step = step or env.step
    # one policy for every agent, or each agent's own (a heterogeneous team)
    policies = policy if isinstance(policy, dict) else dict.fromkeys(env.possible_agents, policy)
    observations, _ = env.reset(options={"team": team})
    returns = dict.fromkeys(env.possible_agents, 0.0)
    last: dict = {}
    while env.agents:
        actions = {a: policies[a](observations[a]) for a in env.agents}
        observations, rewards, terminations, truncations, infos = step(actions)
        assert all(("team_fitness" in i) == (not env.agents) for i in infos.values())
        for agent, reward in rewards.items():
            returns[agent] += reward
            if terminations[agent] or truncations[agent]:
                assert terminations[agent] != truncations[agent]
                assert truncations[agent] == (infos[agent]["outcome"] == "timeout")
                last[agent] = infos[agent]
    assert set(last) == set(env.possible_agents)
    team_fitness = {info["team_fitness"] for info in infos.values()}
    assert team_fitness == {env.team_fitness}  # the last step's infos have it
    agents = env.possible_agents
    return (
        np.array([last[a]["fitness"] for a in agents]),
        np.array([returns[a] for a in agents]),
        np.array([last[a]["steps"] for a in agents]),
        [last[a]["outcome"] for a in agents],
        team_fitness.pop(),
    )


def kernel(env, kind, ruleset, teams, roles=None):
    """The batch kernel's episodes of ``teams`` (whole team worlds, team-major); with
    ``roles``, a heterogeneous team's (Controller.run_roles)."""
    k = env.team_size
    chosen = EnvironmentBatch.of([env.environments[t * k + m] for t in teams for m in range(k)])
    controller = Controller(TASK, env.dims, kind)
    if roles is not None:
        return controller.run_roles(roles, chosen, env.params)
    return controller.run([ruleset], chosen, env.params)


def held_to_the_kernel(env, policy, result, teams, step=None, exact=True):
    k = env.team_size
    kernel_teams = team_outcomes(result.outcome, result.steps, result.fitness, k)
    seen = set()
    for n, team in enumerate(teams):
        fitness, returns, steps, outcomes, team_fitness = episode(env, policy, team, step)
        block = slice(n * k, (n + 1) * k)
        if exact:
            assert np.array_equal(fitness, result.fitness[block])  # the bits
            assert team_fitness == kernel_teams[n].fitness == math.fsum(fitness) / k
        else:
            assert np.allclose(fitness, result.fitness[block], rtol=1e-9, atol=1e-9)
        assert np.allclose(returns, fitness, rtol=1e-12, atol=1e-9)  # return = fitness
        assert np.isclose(np.mean(returns), team_fitness, rtol=1e-12, atol=1e-9)
        assert np.array_equal(steps, result.steps[block])
        assert outcomes == [OUTCOMES[o] for o in result.outcome[block]]
        seen |= set(outcomes)
    return seen


# ------------------------------------------------------------ PettingZoo's API test


@pytest.mark.parametrize(("dims", "action"), [(2, "motor"), (2, "doa"), (3, "motor"), (3, "doa")])
def test_the_parallel_api_test_passes(dims, action):
    env = TeamEnv(
        "team-test", dims, world="compact", world_params={"max_steps": 120}, action=action
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(env, num_cycles=200)
    # PettingZoo's test warns of what it finds amiss: nothing here but the option it
    # passes to reset to see that reset takes options
    assert [str(w.message) for w in caught if "ignores the options" not in str(w.message)] == []
    assert not env.agents  # the test ran every agent's episode to its end


def test_observations_and_actions_are_per_agent_boxes():
    env = parallel_env("team-test", 3, agents=3, world="compact", action="doa")
    assert env.possible_agents == ["agent_0", "agent_1", "agent_2"]
    assert env.observation_names == sensors.observed_features(3, team=True)
    assert "agent-time-till-collision" in env.observation_names
    assert env.action_names == ("collision-avoidance-doa", "goal-seek-doa")
    spaces = {id(env.observation_space(a)) for a in env.possible_agents}
    assert len(spaces) == 3  # one each, the same object at every call
    observations, infos = env.reset(seed=4)
    for _ in range(40):
        for agent in env.agents:
            assert env.observation_space(agent).contains(observations[agent])
        actions = {a: env.action_space(a).sample() for a in env.agents}
        observations, *_ = env.step(actions)
        if not env.agents:
            break
    assert infos["agent_0"]["team"] == env.team and 0 <= env.team < env.teams


# ------------------------------------------------------------ the kernel, to the bit


@pytest.mark.parametrize(("dims", "teams"), [(2, [1, 4, 15, 22]), (3, [7, 30])])
def test_a_fuzzy_policy_driving_every_agent_is_the_kernels_team_episode(dims, teams):
    """The example composite of the task's hierarchy (CA-GS) as every agent's
    FuzzyPolicy: each agent's fitness, steps and outcome, and the team fitness, are the
    batch kernel's to the bit, in the motor environment and (given the DOAs
    themselves) in the DOA one; each agent's return is its fitness."""
    composite = example_composite(TASK, dims)
    motor = TeamEnv("team-test", dims, world="compact")
    result = kernel(motor, "hierarchy", composite, teams)
    seen = held_to_the_kernel(motor, FuzzyPolicy(TASK, dims, composite), result, teams)
    if dims == 2:  # the worlds chosen end every way a team agent's episode can end
        assert seen == {"goal", "collision", "agent-collision"}
    doa = TeamEnv("team-test", dims, world="compact", action="doa")
    doas = FuzzyPolicy(TASK, dims, composite, output="doa")
    held_to_the_kernel(doa, doas.doas, result, teams, step=doa.step_doas)
    # as actions through the [-1, 1] map: within the map's rounding of small DOAs
    held_to_the_kernel(doa, doas, result, teams[:2], exact=False)


#: A CA-GS composite that leaves COLLISIONAVOIDANCE out until a collision is NOW: a
#: bolder role than the example composite's.
BOLD = """IF time-till-collision IS NOW THEN collision-avoidance-doa IS FULL AND \
goal-seek-doa IS ZERO
IF time-till-collision IS NOT NOW THEN collision-avoidance-doa IS ZERO AND goal-seek-doa IS FULL
"""


@pytest.mark.parametrize(
    ("dims", "k", "teams"), [(2, 4, [1, 4, 15, 22]), (2, 3, [2, 9, 30]), (3, 4, [7, 30])]
)
def test_a_fuzzy_policy_per_agent_is_the_kernels_heterogeneous_team(dims, k, teams):
    """Two roles, the example composite and a bolder one, as each agent's FuzzyPolicy
    (team_policies: agent_m runs roles[m % 2]; with K = 3, two agents the first):
    each agent's fitness, steps and outcome, and the team fitness, are
    Controller.run_roles's to the bit, in the motor environment and (the DOAs
    themselves) in the DOA one; and the team is neither role's homogeneous one."""
    roles = [example_composite(TASK, dims), parse_ruleset(BOLD, "bold.rules")]
    motor = TeamEnv("team-test", dims, agents=k, world="compact")
    result = kernel(motor, "hierarchy", None, teams, roles=roles)
    policies = team_policies(TASK, dims, roles, k)
    assert [policies[a].ruleset for a in motor.possible_agents] == [roles[m % 2] for m in range(k)]
    held_to_the_kernel(motor, policies, result, teams)
    for ruleset in roles:
        assert not np.array_equal(
            kernel(motor, "hierarchy", ruleset, teams).fitness, result.fitness
        )
    doa = TeamEnv("team-test", dims, agents=k, world="compact", action="doa")
    doas = team_policies(TASK, dims, roles, k, output="doa")
    held_to_the_kernel(doa, {a: p.doas for a, p in doas.items()}, result, teams, step=doa.step_doas)


def test_a_heterogeneous_team_of_single_rulesets_is_the_kernels():
    """Roles of single rulesets (the agent-aware one and goal seeking blind to the
    agents, K = 4 and R = 3: agent_3 runs the first again), as FuzzyPolicies."""
    aware = parse_ruleset(AGENT_AWARE, "agent-aware.rules")
    blind = parse_ruleset(
        "\n".join(x for x in AGENT_AWARE.splitlines() if "agent" not in x), "blind.rules"
    )
    roles = [aware, blind, blind]
    env = TeamEnv("team-test", 2, world="compact")
    teams = [0, 2, 5]
    result = kernel(env, "single", None, teams, roles=roles)
    held_to_the_kernel(env, team_policies(TASK, 2, roles, 4, kind="single"), result, teams)


def test_team_policies_refuse_more_roles_than_agents():
    composite = example_composite(TASK, 2)
    with pytest.raises(TeamError, match=r"^roles: 3 rulesets for teams of 2 agents: at most"):
        team_policies(TASK, 2, [composite] * 3, 2)
    with pytest.raises(TeamError, match="at least one ruleset"):
        team_policies(TASK, 2, [], 4)


def test_a_policy_reads_the_team_sensors_of_a_team_observation():
    """A ruleset reading agent-time-till-collision and agent-dir: as a FuzzyPolicy it
    is the kernel's (which senses the other agents) to the bit, and the team features
    it is given change its commands (they are not replaced by ALONE)."""
    ruleset = parse_ruleset(AGENT_AWARE, "agent-aware.rules")
    env = TeamEnv("team-test", 2, world="compact")
    teams = [0, 2, 5]
    policy = FuzzyPolicy(TASK, 2, ruleset, kind="single")
    result = kernel(env, "single", ruleset, teams)
    held_to_the_kernel(env, policy, result, teams)
    names = env.observation_names
    alone = [names.index(n) for n in sensors.ALONE if n in names]
    differ = 0
    observations, _ = env.reset(options={"team": 0})
    while env.agents:
        for agent in env.agents:
            blind = observations[agent].copy()
            blind[alone] = [sensors.ALONE[names[c]] for c in alone]
            differ += not np.array_equal(policy(observations[agent]), policy(blind))
        observations, *_ = env.step({a: policy(observations[a]) for a in env.agents})
    assert differ > 0


def test_a_policy_tells_a_lone_observation_from_a_team_agents():
    policy = FuzzyPolicy(TASK, 2, example_composite(TASK, 2))
    lone = len(sensors.observed_features(2))
    team = len(sensors.observed_features(2, team=True))
    assert policy(np.zeros(lone)).shape == policy(np.zeros(team)).shape == (2,)
    assert policy(np.zeros((5, team))).shape == (5, 2)
    with pytest.raises(ValueError, match=f"{lone} sensed features \\(a team agent's {team}\\)"):
        policy(np.zeros(lone + 1))


# ------------------------------------------------------------ seeds, splits, resets


def test_seeds_make_resets_deterministic():
    a, b = TeamEnv("team-test", 2), TeamEnv("team-test", 2)
    first = a.reset(seed=7)
    second = b.reset(seed=7)
    assert a.team == b.team
    for agent in a.possible_agents:
        assert np.array_equal(first[0][agent], second[0][agent])
    draws = [a.reset()[1]["agent_0"]["team"] for _ in range(8)]
    assert draws == [b.reset()[1]["agent_0"]["team"] for _ in range(8)]
    a.reset(seed=8)
    assert [a.reset()[1]["agent_0"]["team"] for _ in range(8)] != draws
    a.reset(seed=1, options={"generated": True})
    world = a.current_team()
    assert a.team == -1 and len(world) == 4
    a.reset(seed=1, options={"generated": True})
    assert all(np.array_equal(x.start, y.start) for x, y in zip(world, a.current_team()))
    a.reset(seed=2, options={"generated": True})
    assert not np.array_equal(world[0].start, a.current_team()[0].start)


def test_splits_are_a_runs_team_worlds():
    env = TeamEnv("team-test", 2, seed=3, split="test")  # fold 5 of 40 team worlds
    assert env.candidates == (20, 21, 22, 23)
    env.reset(seed=0)
    assert all(env.reset()[1]["agent_0"]["team"] in env.candidates for _ in range(10))
    assert TeamEnv("team-test", 2, folds=[0, 9]).candidates == (0, 1, 2, 3, 36, 37, 38, 39)
    env.reset(options={"team": 22})
    assert env.team == 22
    with pytest.raises(ValueError, match=r"team world 0 is not among 20\.\.23"):
        env.reset(options={"team": 0})
    with pytest.raises(SplitError, match="fold 1 is not in the test split"):
        env.reset(options={"fold": 1})
    with pytest.raises(SplitError, match="did you mean 'validation'"):
        TeamEnv("team-test", 2, seed=0, split="valid")
    with pytest.raises(ValueError, match=r"options=\{'team': t\}"):
        env.reset(options={"environment": 3})


def test_the_team_size_is_the_tasks_or_the_one_given():
    assert TeamEnv("team-test", 2).possible_agents == [f"agent_{i}" for i in range(4)]
    env = TeamEnv("team-test", 2, agents=6, world_params={"agents": 3})
    assert env.team_size == 6 and len(env.environments) == 40 * 6
    assert TeamEnv("team-test", 2, world_params={"agents": 3}).team_size == 3
    assert TeamEnv("team-test", 2, agents=np.int64(5)).team_size == 5
    env = TeamEnv("team-test", 2, agents=2)
    given = TeamEnv("team-test", 2, agents=2, environments=env.environments[:20])
    assert given.teams == 10
    with pytest.raises(TeamError, match="not whole teams of 2 agents"):
        TeamEnv("team-test", 2, agents=2, environments=env.environments[:3])


# ------------------------------------------------------------ bad input


@pytest.mark.parametrize("agents", [1, 17, 0, 2.5, True, "4"])
def test_a_team_size_outside_2_to_16_is_refused(agents):
    with pytest.raises(TeamError) as error:
        TeamEnv("team-test", 2, agents=agents)
    assert str(error.value) == (
        f"agents: the team-test task is multi-agent: 2 to 16 agents, not {agents!r}"
    )


def test_a_single_agent_task_is_refused():
    with pytest.raises(TaskError, match=r"ca-gs task is a single-agent task.*TaskEnv"):
        TeamEnv("ca-gs", 2)
    with pytest.raises(WorldParameterError, match=r"world_params: .*agents"):
        TeamEnv("team-test", 2, world_params={"agents": 17})


def test_bad_actions_name_the_agent():
    env = TeamEnv("team-test", 2, world="compact")
    with pytest.raises(ResetNeeded):
        env.step({})
    env.reset(seed=0)
    good = {a: np.zeros(2) for a in env.agents}
    with pytest.raises(ValueError, match="no action for agent_3"):
        env.step({a: good[a] for a in env.agents[:3]})
    with pytest.raises(ValueError, match=r"agent_1: an action is 2 motor commands .* shape \(3,\)"):
        env.step({**good, "agent_1": np.zeros(3)})
    with pytest.raises(ValueError, match=r"agent_2: the action .* is not finite"):
        env.step({**good, "agent_2": np.array([np.nan, 0.0])})
    with pytest.raises(ValueError, match="no agent 'agent_9'"):
        env.step({**good, "agent_9": np.zeros(2)})
    with pytest.raises(ValueError, match="step_doas is for action='doa'"):
        env.step_doas(good)
    doa = TeamEnv("team-test", 2, action="doa")
    doa.reset(seed=0)
    with pytest.raises(ValueError, match=r"agent_0: DOA actions are in \[-1, 1\]"):
        doa.step({a: np.array([2.0, 0.0]) for a in doa.agents})
    with pytest.raises(ValueError, match=r"agent_0: DOAs are in \[0, 1\]"):
        doa.step_doas({a: np.array([-0.5, 0.0]) for a in doa.agents})
    with pytest.raises(ValueError, match="a hierarchy is for action='doa'"):
        TeamEnv("team-test", 2, hierarchy="ca-gs")
    # an ended agent's action is ignored; after the last agent's end, step needs a reset
    env.reset(seed=0)
    while env.agents:
        env.step(good)
    with pytest.raises(ResetNeeded, match="call reset"):
        env.step(good)


def test_render_draws_the_team():
    env = TeamEnv("team-test", 3, world="compact", render_mode="rgb_array")
    env.reset(seed=2)
    for _ in range(20):
        env.step({a: np.zeros(3) for a in env.agents})
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0
    assert TeamEnv("team-test", 2).render() is None


@pytest.mark.slow
def test_importing_the_environments_does_not_import_pettingzoo():
    code = (
        "import sys, fuzzyevo.envs; assert 'pettingzoo' not in sys.modules; "
        "fuzzyevo.envs.TeamEnv; assert 'pettingzoo' in sys.modules"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr


@pytest.mark.slow
def test_a_users_sensor_is_observed_and_read_as_in_the_kernel():
    """A registered sensor's feature is in a team agent's observation, and a ruleset
    reading it is the kernel's to the bit (the team kernels computing it too; compiled
    anew for the sensor, not cached on disk: slow)."""
    from test_sensors import RULES, proximity_sensor

    sensor = proximity_sensor()
    with sensors.REGISTRY.temporarily(sensor.name, sensor):
        env = TeamEnv("team-test", 2, world="compact", world_params={"max_steps": 150})
        assert "obstacle-proximity" in env.observation_names
        assert env.observation_names == sensors.observed_features(2, team=True)
        ruleset = parse_ruleset(RULES[2], "proximity.rules")
        teams = [3, 8]
        result = kernel(env, "single", ruleset, teams)
        held_to_the_kernel(env, FuzzyPolicy(TASK, 2, ruleset, kind="single"), result, teams)


def test_a_multi_agent_task_is_not_a_single_agent_environment():
    from fuzzyevo.behaviors.tasks import TaskError
    from fuzzyevo.envs import TaskEnv

    with pytest.raises(TaskError, match=r"crossing task is multi-agent: .*parallel_env"):
        TaskEnv("crossing", 2)
