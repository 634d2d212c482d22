"""Heterogeneous teams (issue 23 item 2): Controller.run_roles gives team member m the
ruleset roles[m % R]. One role, or R equal ones, is the homogeneous team to the bit;
each agent runs its role's ruleset (the batch kernel given each agent's ruleset by
hand, to the bit, and the plain-Python team reference given each agent's tree);
swapping the roles and the members they fall to permutes the results to the bit; the
recording records the same run; and bad roles are refused with one line."""

from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np
import pytest
from science import assert_same_results
from test_reference_team import AWARE
from test_team_kernel import BLIND, assert_same, kernel, scenes, world

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.experiment.baselines import constant_ruleset
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.reference import Node
from fuzzyevo.world.reference_team import run_team_episode
from fuzzyevo.world.simulator import OUTCOMES
from fuzzyevo.world.teams import TeamError

TASK = get_task("ca-gs")


def roles_of(dims: int) -> list:
    """Three single rulesets: reading the agent sensors, blind to them, and reading
    them but never slowing near an agent."""
    lines = AWARE[dims].splitlines()
    return [
        parse_ruleset(AWARE[dims], "aware.rules"),
        parse_ruleset(BLIND[dims], "blind.rules"),
        parse_ruleset("\n".join(x for x in lines if "NEAR" not in x), "bold.rules"),
    ]


same = assert_same_results


@pytest.mark.parametrize("dims", [2, 3])
def test_one_role_or_equal_roles_are_the_homogeneous_team_to_the_bit(dims):
    controller = Controller(TASK, dims, "hierarchy")
    composite = example_composite(TASK, dims)
    params = world(4, 300)
    batch = EnvironmentBatch.of([e for team in scenes(4, dims) for e in team])
    homogeneous = controller.run([composite], batch, params, record=True)
    assert "agent-collision" in {OUTCOMES[o] for o in homogeneous.outcome}  # they meet
    for roles in ([composite], [composite] * 2, [composite] * 3, [composite] * 4):
        same(controller.run_roles(roles, batch, params, record=True), homogeneous)


def test_one_role_of_a_single_agent_is_its_run_to_the_bit():
    controller = Controller(TASK, 2, "hierarchy")
    composite = example_composite(TASK, 2)
    params = WorldParams(max_steps=200)
    batch = EnvironmentBatch.of(task_environments(TASK, 2, params)[:6])
    same(
        controller.run_roles([composite], batch, params, record=True),
        controller.run([composite], batch, params, record=True),
    )


@pytest.mark.parametrize(("dims", "r"), [(2, 2), (2, 3), (3, 2), (3, 3)])
def test_each_member_runs_its_roles_ruleset(dims, r):
    """Member m of every team of 4 runs roles[m % R]: the kernel given each agent's
    ruleset by hand (agent a of the batch the (a mod 4 mod R)-th: with R = 3 not
    a mod R) to the bit, and the reference team with each agent its role's tree."""
    k = 4
    controller = Controller(TASK, dims, "single")
    roles = roles_of(dims)[:r]
    params = world(k, 250)
    teams = scenes(k, dims, jitter=0.05)
    batch = EnvironmentBatch.of([e for team in teams for e in team])
    result = controller.run_roles(roles, batch, params, record=True)
    which = [(a % k) % r for a in range(k * len(teams))]
    by_hand = kernel(controller, roles, teams, params, which)
    for got, expected in zip((result.outcome, result.steps, result.fitness), by_hand[:3]):
        assert np.array_equal(got, expected)
    assert np.array_equal(result.trajectories, by_hand[3][:, :, :3], equal_nan=True)
    if r == 3:  # the batch's second team: agent 4 is member 0, role 0, not role 4 % 3
        assert which[4:8] == [0, 1, 2, 0]
    reference = run_team_episode([Node(roles[m % r]) for m in range(k)], teams[1], params)
    assert_same(by_hand, 1, reference)
    for role in roles:  # every role matters: the team is none of them alone
        alone = controller.run([role], batch, params)
        assert not np.array_equal(alone.fitness, result.fitness)


@pytest.mark.parametrize("dims", [2, 3])
def test_swapping_the_roles_and_their_members_permutes_the_results(dims):
    """Roles (A, B) in teams of 4 give members 0 and 2 A. With the roles (B, A) and
    each team's environments in the order 1 0 3 2, every environment's agent runs
    the ruleset it ran before: the results are the first run's, permuted, to the
    bit. So are the results of (A, B) with the members turned by two (2 3 0 1)."""
    k = 4
    controller = Controller(TASK, dims, "single")
    a, b = roles_of(dims)[:2]
    params = world(k, 300)
    teams = scenes(k, dims, jitter=0.05)
    batch = EnvironmentBatch.of([e for team in teams for e in team])
    first = controller.run_roles([a, b], batch, params, record=True)
    for roles, order in (([b, a], [1, 0, 3, 2]), ([a, b], [2, 3, 0, 1])):
        permuted = [t * k + m for t in range(len(teams)) for m in order]
        envs = [e for team in teams for e in (team[m] for m in order)]
        again = controller.run_roles(roles, EnvironmentBatch.of(envs), params, record=True)
        assert np.array_equal(again.outcome, first.outcome[permuted])
        assert np.array_equal(again.steps, first.steps[permuted])
        assert np.array_equal(again.fitness, first.fitness[permuted])
        assert np.array_equal(again.trajectories, first.trajectories[permuted], equal_nan=True)
    assert not np.array_equal(first.fitness[0::2], first.fitness[1::2])  # the roles differ


def test_a_recording_of_roles_records_the_run():
    controller = Controller(TASK, 2, "single")
    roles = roles_of(2)[:2]
    params = world(4, 200)
    batch = EnvironmentBatch.of([e for team in scenes(4, 2, jitter=0.05) for e in team])
    recording = controller.record_roles(roles, batch, params)
    same(recording.result, controller.run_roles(roles, batch, params, record=True))
    assert recording.primitives == ("monolithic",)


@pytest.mark.parametrize(
    ("count", "agents", "says"),
    [
        (0, 4, "roles: a team needs at least one ruleset (one per role)"),
        (5, 4, "roles: 5 rulesets for teams of 4 agents: at most one role per team member"),
        (2, 1, "roles: 2 rulesets for one agent: at most one role per team member"),
    ],
)
def test_bad_roles_are_refused_with_one_line(count, agents, says):
    controller = Controller(TASK, 2, "single")
    ruleset = roles_of(2)[0]
    params = WorldParams(agents=agents)
    envs = [e for team in scenes(4, 2) for e in team][:4]
    batch = EnvironmentBatch.of(envs)
    with pytest.raises(TeamError) as error:
        controller.run_roles([ruleset] * count, batch, params)
    assert str(error.value).startswith(says) and "\n" not in str(error.value)
    with pytest.raises(TeamError):
        controller.record_roles([ruleset] * count, batch, params)


def part(result, i: int, n: int) -> SimpleNamespace:
    """Team assignment ``i``'s agents of a run_teams result (``n`` per assignment),
    with a SimulationResult's fields, so ``same`` compares it."""
    rows = slice(i * n, (i + 1) * n)
    return SimpleNamespace(
        outcome=result.outcome[rows],
        steps=result.steps[rows],
        fitness=result.fitness[rows],
        trajectories=result.trajectories[rows],
    )


def composites_of(dims: int) -> list:
    """Three composites over CA-GS: the example and two constant ones."""
    return [
        example_composite(TASK, dims),
        constant_ruleset(TASK, dims, ("HIGH", "LOW")),
        constant_ruleset(TASK, dims, ("LOW", "FULL")),
    ]


@pytest.mark.parametrize(("dims", "kind"), [(2, "single"), (3, "single"), (2, "hierarchy")])
def test_many_role_teams_in_one_call_are_each_run_roles_to_the_bit(dims, kind):
    """run_teams: assignment i's agents are run_roles(teams[i]) to the bit, teams of
    different R in one call (R = 3 with K = 4: member m runs m mod K mod R, not
    a mod R), a ruleset shared by several teams (compiled once); over a hierarchy
    the pack's fixed rulesets come first (the evolved ones are offset)."""
    controller = Controller(TASK, dims, kind)
    a, b, c = roles_of(dims) if kind == "single" else composites_of(dims)
    params = world(4, 250)
    batch = EnvironmentBatch.of([e for team in scenes(4, dims, jitter=0.05) for e in team])
    teams = [[a, b], [b, a], [c], [a, b, c, a], [a, b], [c, a, b]]
    together = controller.run_teams(teams, batch, params, record=True)
    n = len(batch)
    assert len(together.outcome) == n * len(teams)
    for i, roles in enumerate(teams):
        same(part(together, i, n), controller.run_roles(roles, batch, params, record=True))
    # the assignments differ (so a mix-up of teams would show), the repeated one not
    assert not np.array_equal(part(together, 0, n).fitness, part(together, 1, n).fitness)
    assert np.array_equal(part(together, 0, n).fitness, part(together, 4, n).fitness)


def test_bad_teams_are_refused_with_one_line():
    controller = Controller(TASK, 2, "single")
    ruleset = roles_of(2)[0]
    batch = EnvironmentBatch.of([e for team in scenes(4, 2) for e in team][:4])
    params = WorldParams(agents=4)
    for teams, says in (
        ([], "teams: no team to run"),
        ([[ruleset], [ruleset] * 5], "roles: 5 rulesets for teams of 4 agents"),
    ):
        with pytest.raises(TeamError) as error:
            controller.run_teams(teams, batch, params)
        assert str(error.value).startswith(says) and "\n" not in str(error.value)


def test_a_team_reading_priorities_beside_one_that_does_not_is_each_its_own_run():
    """run_teams decides over all its teams whether the pack needs the priority rules;
    a team whose composites read no priority, run beside one whose composite does,
    still gives run_roles' results to the bit (so do both teams)."""
    controller = Controller(TASK, 2, "hierarchy")
    inputs, outputs = controller.allowed_variables()
    reads = parse_ruleset(
        "IF collision-avoidance-priority IS HIGH THEN collision-avoidance-doa IS FULL "
        "AND goal-seek-doa IS LOW\n"
        "IF collision-avoidance-priority IS ZERO THEN goal-seek-doa IS FULL",
        "priorities.rules",
        inputs=inputs,
        outputs=outputs,
    )
    plain = composites_of(2)
    assert controller.needs_priorities([reads]) and not controller.needs_priorities(plain)
    params = world(4, 250)
    batch = EnvironmentBatch.of([e for team in scenes(4, 2, jitter=0.05) for e in team])
    teams = [plain[:2], [reads, plain[0]]]
    together = controller.run_teams(teams, batch, params, record=True)
    n = len(batch)
    for i, roles in enumerate(teams):
        same(part(together, i, n), controller.run_roles(roles, batch, params, record=True))


def test_roles_given_as_one_object_are_compiled_once_and_run_as_distinct_copies():
    controller = Controller(TASK, 2, "hierarchy")
    composite = example_composite(TASK, 2)
    constant = constant_ruleset(TASK, 2, ("HIGH", "LOW"))
    params = world(4, 300)
    batch = EnvironmentBatch.of([e for team in scenes(4, 2) for e in team])
    roles = [composite, constant, composite]
    same(
        controller.run_roles(roles, batch, params, record=True),
        controller.run_roles([copy.deepcopy(r) for r in roles], batch, params, record=True),
    )
    fixed = controller._job([], batch, params).pack.size
    assert controller._job(roles, batch, params, as_roles=True).pack.size == fixed + 2
