"""The compiled team step held to the plain-Python team reference
(world.reference_team, written from docs/multi-agent/model.md), step by step: per
agent the outcome, steps, fitness and position at every step, for teams of 2, 4 and
8 in 2D and 3D, under a controller that ignores the other agents (the shipped CA-GS
composite) and one that reads the agent sensors; and the kernel's own promises:
agent order, batches of teams and threads change nothing.

The cases here agree to 1e-9 over whole episodes. Random teams (not kept as tests)
part by more than 1e-9 in about 1% of 3D episodes, late, from a 1e-12 difference in
the commands where a sensed value sits on a membership breakpoint: the rounding by
which the single-agent kernel and reference part too (test_simulator), with the same
outcomes and steps."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from test_hierarchies import reference_tree
from test_reference_team import AWARE, STRAIGHT, crossing, place

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import example_composite, get_task
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.world.environments import Environment, EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.reference import Node
from fuzzyevo.world.reference_team import TeamEpisode, run_team_episode
from fuzzyevo.world.simulator import OUTCOMES, run_kernel

TASK = get_task("ca-gs")

#: A few obstacles around the centre the agents cross (3D: off the plane a little).
OBSTACLES = (((3.0, 2.0, 0.5), 1.5), ((-4.0, -1.0, -0.5), 2.0), ((0.5, -6.0, 0.0), 1.0))

#: Goal seeking alone: AWARE without its agent rules (the agent sensors unread).
BLIND = {d: "\n".join(x for x in AWARE[d].splitlines() if "agent" not in x) for d in (2, 3)}


def scenes(k: int, dims: int, jitter: float = 0.0) -> list[list[Environment]]:
    """Three teams of ``k``: everyone across the centre; across chords off it (some
    pass each other); and the chords among obstacles (3D: out of the plane)."""
    flat = tuple((c if dims == 3 else (c[0], c[1], 0.0), r) for c, r in OBSTACLES)
    return [
        crossing(k, dims, jitter=jitter, seed=k),
        crossing(k, dims, turn=0.5, jitter=jitter, seed=k + 1),
        crossing(k, dims, turn=0.3, jitter=jitter, seed=k + 2, obstacles=flat),
    ]


def world(k: int, max_steps: int = 450) -> WorldParams:
    return TASK.scored(WorldParams(agents=k, max_steps=max_steps))


def kernel(
    controller: Controller,
    rulesets: Sequence[Ruleset],
    teams: Sequence[Sequence[Environment]],
    params: WorldParams,
    which: Sequence[int] | None = None,
    parallel: bool = False,
    velocity: np.ndarray | None = None,
) -> tuple[np.ndarray, ...]:
    """(outcome, steps, fitness, path, commands) of the teams in one batch: K environment rows
    per team, agent ``a`` in row ``a``, with ruleset ``which[a]`` (default the first);
    ``velocity``: each obstacle's, the same in every row."""
    pack, tree, first = controller.compiled(rulesets)
    envs = [e for team in teams for e in team]
    batch = EnvironmentBatch.of(envs)
    n = len(envs)
    chosen = np.zeros(n, np.int64) if which is None else np.asarray(which, np.int64)
    moving = None
    if velocity is not None:
        moving = np.zeros_like(batch.obstacle_centers)
        moving[:, : len(velocity)] = velocity
    (outcome, steps, fitness), trace = run_kernel(
        pack,
        tree,
        batch,
        params,
        np.arange(n),
        chosen + first,
        3,
        parallel,
        why=True,
        obstacle_velocity=moving,
    )
    return outcome, steps, fitness, trace.path, trace.commands


def assert_same(
    result: tuple[np.ndarray, ...], team: int, reference: TeamEpisode, exact_fitness: bool = False
) -> None:
    """Team ``team`` of the kernel's ``result`` is the reference's episode: per agent
    its outcome, steps, fitness (1e-9), position at every step and the commands it
    acted on (1e-9), no path after its end."""
    outcome, steps, fitness, path, commands = result
    k = len(reference.agents)
    for a, expected in enumerate(reference.agents):
        i = team * k + a
        where = f"team {team} agent {a}"
        assert OUTCOMES[outcome[i]] == expected.outcome, where
        assert steps[i] == expected.steps, where
        if exact_fitness:
            assert fitness[i] == expected.fitness, where
        assert fitness[i] == pytest.approx(expected.fitness, abs=1e-9), where
        np.testing.assert_allclose(
            path[i, : expected.steps + 1], expected.positions, rtol=0, atol=1e-9, err_msg=where
        )
        assert np.isnan(path[i, expected.steps + 1 :]).all(), where
        np.testing.assert_allclose(
            commands[i, : expected.steps], expected.commands, rtol=0, atol=1e-9, err_msg=where
        )


def outcomes(reference: Sequence[TeamEpisode]) -> set[str]:
    return {e.outcome for team in reference for e in team.agents}


def _sizes() -> list:
    """K = 2 and 4 in the fast tier, 8 slow (a plain-Python team of 8 takes seconds)."""
    return [
        pytest.param(k, dims, marks=pytest.mark.slow if k == 8 else ())
        for k in (2, 4, 8)
        for dims in (2, 3)
    ]


@pytest.mark.parametrize(("k", "dims"), _sizes())
def test_the_composite_that_ignores_the_others_runs_as_the_reference(k, dims):
    """The shipped CA-GS composite: it cannot see the other agents, so they meet at the
    centre, pass each other on the chords, or hit the obstacles; each team of the
    batch is the reference's, agent by agent, step by step."""
    controller = Controller(TASK, dims, "hierarchy")
    composite = example_composite(TASK, dims)
    root = reference_tree(controller.tree_spec, dims, composite)
    needs = controller.needs_priorities([composite])
    params = world(k)
    teams = scenes(k, dims)
    result = kernel(controller, [composite], teams, params)
    expected = [run_team_episode(root, team, params, needs) for team in teams]
    for t, reference in enumerate(expected):
        assert_same(result, t, reference)
    assert "agent-collision" in outcomes(expected)


@pytest.mark.parametrize(("k", "dims"), _sizes())
def test_a_ruleset_reading_the_agent_sensors_runs_as_the_reference(k, dims):
    """A single ruleset that steers away from the agent on a collision course and slows
    down near others: the sensors are read (its episodes are not goal seeking's, and it
    saw agents NOW), and the kernel gives the reference's episodes."""
    controller = Controller(TASK, dims, "single")
    aware, blind = parse_ruleset(AWARE[dims]), parse_ruleset(BLIND[dims])
    params = world(k)
    teams = scenes(k, dims, jitter=0.05)  # no mirror images: no ties left to rounding
    result = kernel(controller, [aware, blind], teams, params)
    expected = [run_team_episode(Node(aware), team, params) for team in teams]
    for t, reference in enumerate(expected):
        assert_same(result, t, reference)
    seen = [s for team in expected for e in team.agents for s in e.states]
    assert min(s["agent-time-till-collision"] for s in seen) < 0.08  # NOW
    assert max(s["agents-near"] for s in seen) > 0
    assert "goal" in outcomes(expected)
    n = k * len(teams)
    ignoring = kernel(controller, [aware, blind], teams, params, which=[1] * n)
    assert not np.array_equal(ignoring[2], result[2])


@pytest.mark.parametrize("dims", [2, 3])
def test_a_heterogeneous_team_and_moving_obstacles_run_as_the_reference(dims):
    """Half the team reads the agent sensors, half does not (one ruleset per agent),
    among obstacles that drift across the centre."""
    k = 4
    controller = Controller(TASK, dims, "single")
    aware, blind = parse_ruleset(AWARE[dims]), parse_ruleset(BLIND[dims])
    params = world(k)
    teams = scenes(k, dims, jitter=0.05)[1:]
    which = [a % 2 for a in range(k)] * len(teams)
    drift = np.array([[0.01, -0.02, 0.0], [0.0, 0.015, 0.0], [-0.01, 0.0, 0.0]])
    if dims == 3:
        drift[:, 2] = [0.004, -0.003, 0.0]
    for velocity, params in ((drift, world(k)), (None, world(k, 150))):
        result = kernel(controller, [aware, blind], teams, params, which, velocity=velocity)
        roots = [Node(aware), Node(blind)] * (k // 2)
        for t, team in enumerate(teams):
            own = None if velocity is None else velocity[: len(team[0].obstacle_radii)]
            reference = run_team_episode(roots, team, params, obstacle_velocity=own)
            assert_same(result, t, reference)
            assert reference.agents[1].commands[0] != reference.agents[0].commands[0]
    assert OUTCOMES[result[0][0]] == "timeout"  # the last run is cut short


def test_the_hand_made_episodes_run_in_the_kernel_as_by_hand():
    """test_reference_team's episodes checked by hand (a head-on meeting, an agent met
    where it stopped, one gone at its goal, a goal and a meeting in one step), now in
    the kernel: the reference's outcomes, steps, fitness and paths."""
    obstacle = (((10.0, 0.0, 0.0), 1.0),)
    cases = [
        [place(2, (0, 0, 0), (60, 0, 0), 0.0), place(2, (20.05, 0, 0), (-39.95, 0, 0), math.pi)],
        [
            place(2, (0, 0, 0), (0, 80, 0), 0.0, obstacles=obstacle),
            place(2, (-25, 0, 0), (0, -80, 0), 0.0, obstacles=obstacle),
        ],
        [place(2, (0, 0, 0), (5, 0, 0), 0.0), place(2, (20, 0, 0), (-100, 30, 0), math.pi)],
        [
            place(2, (0, 0, 0), (5, 0, 0), 0.0),
            place(2, (3.94 + 32 * 0.095, 0, 0), (-100, 0, 0), math.pi),
        ],
    ]
    controller = Controller(TASK, 2, "single")
    straight = parse_ruleset(STRAIGHT)
    params = WorldParams(agents=2, max_steps=600)
    seen = set()
    for team in cases:
        result = kernel(controller, [straight], [team], params)
        reference = run_team_episode(Node(straight), team, params)
        assert_same(result, 0, reference, exact_fitness=True)
        seen |= {(e.outcome, e.steps) for e in reference.agents}
    assert {("collision", 90), ("goal", 32), ("agent-collision", 101), ("timeout", 600)} <= seen


@pytest.mark.parametrize("dims", [2, 3])
def test_agent_order_permutes_the_kernels_results_to_the_bit(dims):
    """A team's agents in another order (their rulesets with them): each agent's
    outcome, steps, fitness and path are the same bits, so the team's fitness is too."""
    k = 8
    controller = Controller(TASK, dims, "single")
    rulesets = [parse_ruleset(AWARE[dims]), parse_ruleset(BLIND[dims])]
    params = world(k)
    rng = np.random.default_rng(dims)
    for team in scenes(k, dims, jitter=0.05):
        which = [0, 0, 1, 0, 1, 0, 0, 1]
        base = kernel(controller, rulesets, [team], params, which)
        order = rng.permutation(k)
        moved = kernel(
            controller, rulesets, [[team[a] for a in order]], params, [which[a] for a in order]
        )
        names = ("outcome", "steps", "fitness", "path", "commands")
        for name, mine, theirs in zip(names, moved, base, strict=True):
            assert np.array_equal(mine, theirs[order], equal_nan=True), name
        assert math.fsum(moved[2]) / k == math.fsum(base[2]) / k
        assert set(OUTCOMES[o] for o in base[0]) >= {"goal"}


@pytest.mark.parametrize("dims", [2, 3])
def test_a_batch_of_teams_and_threads_give_each_team_as_alone(dims):
    """Teams side by side in one batch, or on threads (whole teams per slice), give
    each team what it gives alone, to the bit."""
    k = 4
    controller = Controller(TASK, dims, "single")
    rulesets = [parse_ruleset(AWARE[dims]), parse_ruleset(BLIND[dims])]
    params = world(k)
    teams = [*scenes(k, dims, jitter=0.05), *scenes(k, dims)]
    which = [(a * 7) % 3 // 2 for a in range(k * len(teams))]
    together = kernel(controller, rulesets, teams, params, which)
    threaded = kernel(controller, rulesets, teams, params, which, parallel=True)
    for mine, theirs in zip(threaded, together, strict=True):
        assert np.array_equal(mine, theirs, equal_nan=True)
    for t, team in enumerate(teams):
        alone = kernel(controller, rulesets, [team], params, which[t * k : (t + 1) * k])
        for mine, theirs in zip(alone, together, strict=True):
            assert np.array_equal(mine, theirs[t * k : (t + 1) * k], equal_nan=True)


@pytest.mark.parametrize("dims", [2, 3])
def test_a_tie_goes_to_the_least_y_then_z_in_the_kernel_too(dims):
    """Agent 0 heads along +x; two agents come at it head on along the diagonals, mirror
    images across y = 0 (2D) or z = 0 (3D): the same t and distance to the bit, so the
    tie goes to the one below (the least y, or z), and agent 0's first command says
    which it saw (steer away from it: left, or up). In either order of the two."""
    h, v = 10.0, 0.095
    if dims == 2:
        text = (
            "IF agent-dir IS RIGHT THEN steer-dir IS LEFT\n"
            "IF agent-dir IS LEFT THEN steer-dir IS RIGHT"
        )
        low = place(2, (h, -h, 0), (h, 50, 0), yaw=math.pi / 2)
        high = place(2, (h, h, 0), (h, -50, 0), yaw=-math.pi / 2)
        motor, away = 0, -1.0  # LEFT
    else:
        text = (
            "IF agent-dir-phi IS DOWN THEN steer-dir-phi IS UP\n"
            "IF agent-dir-phi IS UP THEN steer-dir-phi IS DOWN"
        )
        low = place(3, (h, 0, -h), (h, 0, 50), yaw=0.0, pitch=math.pi / 2)
        high = place(3, (h, 0, h), (h, 0, -50), yaw=0.0, pitch=-math.pi / 2)
        motor, away = 1, 1.0  # UP
    me = place(dims, (0, 0, 0), (60, 0, 0), yaw=0.0)
    controller = Controller(TASK, dims, "single")
    straight = STRAIGHT if dims == 2 else STRAIGHT.replace("steer-dir", "steer-dir-theta")
    rulesets = [parse_ruleset(text), parse_ruleset(straight)]
    params = WorldParams(agents=3, max_steps=60)
    roots = [Node(r) for r in rulesets]
    firsts = []
    for team in ([me, high, low], [me, low, high]):
        result = kernel(controller, rulesets, [team], params, [0, 1, 1])
        reference = run_team_episode([roots[0], roots[1], roots[1]], team, params)
        assert_same(result, 0, reference, exact_fitness=True)
        state = reference.agents[0].states[0]
        assert state["agent-time-till-collision"] == pytest.approx(
            (h * math.sqrt(2) - 3) / (v * math.sqrt(2)) / 320, rel=1e-12
        )
        assert np.sign(result[4][0, 0, motor]) == away
        firsts.append(result[4][0, 0])
    assert np.array_equal(firsts[0], firsts[1])
