"""The plain-Python team reference (world.reference_team) against model.md by hand:
the agent sensors' closed forms, edges and tie-breaks, a brute-force time to
collision, the step's order (collisions, stopped and gone agents) and agent order."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.world.environments import Environment
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.reference import Node
from fuzzyevo.world.reference_team import (
    TeamEpisode,
    run_team_episode,
    sense_team,
    time_to_collision,
)
from fuzzyevo.world.sensors import ALONE

P = WorldParams()  # agent_radius 0.5, sensing_margin 2: R = 3; agent_sensing_radius 10
R = 2 * P.agent_radius + P.sensing_margin
V = P.initial_speed

#: A controller that never fires (there are no hazards): it holds course and speed.
STRAIGHT = "IF runaway-strength IS HIGH THEN steer-dir IS LEFT"

#: Goal seeking that reads the agent sensors (2D and 3D): steer away from an agent on
#: a collision course, slow down near one or in a crowd.
AWARE = {
    2: """IF goal-dir IS LEFT THEN steer-dir IS LEFT
IF goal-dir IS SMALL_LEFT THEN steer-dir IS SMALL_LEFT
IF goal-dir IS CENTER THEN steer-dir IS CENTER
IF goal-dir IS SMALL_RIGHT THEN steer-dir IS SMALL_RIGHT
IF goal-dir IS RIGHT THEN steer-dir IS RIGHT
IF goal-dir IS BACK_LEFT THEN steer-dir IS LEFT
IF goal-dir IS BACK_RIGHT THEN steer-dir IS RIGHT
IF agent-time-till-collision IS NOW THEN steer-dir IS RIGHT
IF agent-time-till-collision IS REAL_SOON AND agent-dir IS SMALL_RIGHT THEN steer-dir IS LEFT
IF agent-time-till-collision IS REAL_SOON AND agent-dir IS CENTER THEN steer-dir IS RIGHT
IF agent-time-till-collision IS REAL_SOON AND agent-dir IS SMALL_LEFT THEN steer-dir IS RIGHT
IF agent-distance IS NEAR THEN steer-speed IS MUCH_SLOWER
IF agents-near IS MANY THEN steer-speed IS SLOWER
IF agent-distance IS FAR AND agents-near IS NONE THEN steer-speed IS FASTER
""",
    3: """IF goal-dir-theta IS LEFT THEN steer-dir-theta IS LEFT
IF goal-dir-theta IS SMALL_LEFT THEN steer-dir-theta IS SMALL_LEFT
IF goal-dir-theta IS CENTER THEN steer-dir-theta IS CENTER
IF goal-dir-theta IS SMALL_RIGHT THEN steer-dir-theta IS SMALL_RIGHT
IF goal-dir-theta IS RIGHT THEN steer-dir-theta IS RIGHT
IF goal-dir-theta IS BACK_LEFT THEN steer-dir-theta IS LEFT
IF goal-dir-theta IS BACK_RIGHT THEN steer-dir-theta IS RIGHT
IF goal-dir-phi IS UP THEN steer-dir-phi IS UP
IF goal-dir-phi IS SMALL_UP THEN steer-dir-phi IS SMALL_UP
IF goal-dir-phi IS CENTER THEN steer-dir-phi IS CENTER
IF goal-dir-phi IS SMALL_DOWN THEN steer-dir-phi IS SMALL_DOWN
IF goal-dir-phi IS DOWN THEN steer-dir-phi IS DOWN
IF agent-time-till-collision IS NOW THEN steer-dir-theta IS RIGHT
IF agent-time-till-collision IS REAL_SOON AND agent-dir-theta IS SMALL_RIGHT THEN steer-dir-theta \
IS LEFT
IF agent-time-till-collision IS REAL_SOON AND agent-dir-theta IS CENTER THEN steer-dir-theta \
IS RIGHT
IF agent-time-till-collision IS REAL_SOON AND agent-dir-phi IS SMALL_UP THEN steer-dir-phi IS DOWN
IF agent-distance IS NEAR THEN steer-speed IS MUCH_SLOWER
IF agents-near IS MANY THEN steer-speed IS SLOWER
IF agent-distance IS FAR AND agents-near IS NONE THEN steer-speed IS FASTER
""",
}


def place(
    dims: int,
    start: tuple[float, ...],
    goal: tuple[float, ...],
    yaw: float | None = None,
    pitch: float = 0.0,
    obstacles: tuple[tuple[tuple[float, float, float], float], ...] = (),
) -> Environment:
    """One agent's environment: its start, heading (default: at its goal) and goal in a
    world of ``obstacles`` ((centre, radius) pairs) and no hazards."""
    s, g = np.array(start, float), np.array(goal, float)
    if yaw is None:
        d = g - s
        yaw = math.atan2(d[1], d[0])
        pitch = math.atan2(d[2], math.hypot(d[0], d[1])) if dims == 3 else 0.0
    centers = np.array([c for c, _ in obstacles], float).reshape(-1, 3)
    radii = np.array([r for _, r in obstacles], float)
    return Environment(dims, s, yaw, pitch, g, centers, radii, np.zeros((0, 3)), np.zeros(0))


def crossing(
    k: int,
    dims: int,
    radius: float = 15.0,
    turn: float = 0.0,
    jitter: float = 0.0,
    seed: int = 0,
    obstacles: tuple[tuple[tuple[float, float, float], float], ...] = (),
) -> list[Environment]:
    """``k`` agents on a circle of ``radius`` (in 3D tilted: z = 3 sin of the angle),
    each heading at its goal, the antipode turned by ``turn`` around the centre (0:
    everyone crosses the centre); ``jitter``: each start's angle is off by up to this
    (a fixed draw of ``seed``), so that no two agents are mirror images."""
    rng = np.random.default_rng(seed)
    envs = []
    for a in range(k):
        angle = 2 * math.pi * a / k + 0.1 + jitter * rng.uniform(-1, 1)
        z = 3.0 * math.sin(angle) if dims == 3 else 0.0
        far = angle + math.pi + turn
        start = (radius * math.cos(angle), radius * math.sin(angle), z)
        goal = (radius * math.cos(far), radius * math.sin(far), -z)
        envs.append(place(dims, start, goal, obstacles=obstacles))
    return envs


def rules(text: str) -> Node:
    return Node(parse_ruleset(text))


# ---------------------------------------------------------------- the agent sensors


def test_alone_reads_as_no_agent():
    common = ("agent-time-till-collision", "agent-distance", "agents-near")
    names = {
        2: ("agent-dir", "agent-dir-abs", *common),
        3: ("agent-dir-theta", "agent-dir-phi", *common, "agent-dir-theta-abs"),
    }
    names[3] += ("agent-dir-phi-abs", "agent-dir-max-abs")
    for dims in (2, 3):
        values = sense_team(np.zeros(3), 0.3, 0.1, V, [], P, dims)
        assert values == {n: ALONE[n] for n in names[dims]}
        assert values["agent-time-till-collision"] == values["agent-distance"] == 1.0


def test_head_on_in_2d_by_the_closed_form():
    """Two agents on a line, head on: t = (distance - R) / closing speed, straight
    ahead (0), the gap between the discs in sensing radii."""
    distance, u = 20.0, 0.15
    ahead = ((distance, 0.0, 0.0), (-u, 0.0, 0.0))
    values = sense_team(np.zeros(3), 0.0, 0.0, V, [ahead], P, 2)
    t = (distance - R) / (V + u)
    assert values["agent-time-till-collision"] == pytest.approx(t / P.collision_horizon, rel=1e-12)
    assert values["agent-dir"] == 0.0 and values["agent-dir-abs"] == 0.0
    assert values["agent-distance"] == 1.0  # 19 units apart: beyond the 10 of sensing
    assert values["agents-near"] == 0.0
    # and as the other agent sees it: heading pi, the first agent straight ahead
    mine = sense_team(np.array([distance, 0, 0]), math.pi, 0.0, u, [((0, 0, 0), (V, 0, 0))], P, 2)
    assert mine["agent-time-till-collision"] == pytest.approx(t / P.collision_horizon, rel=1e-12)
    assert mine["agent-dir"] == pytest.approx(0.0, abs=1e-15)
    close = sense_team(np.zeros(3), 0.0, 0.0, V, [((7.0, 0, 0), (0, 0, 0))], P, 2)
    assert close["agent-distance"] == pytest.approx((7.0 - 1.0) / 10.0, rel=1e-15)
    assert close["agent-time-till-collision"] == pytest.approx((7 - R) / V / 320, rel=1e-12)
    # beyond the horizon: capped at 1, still the agent on a course (its gap is read)
    slow = sense_team(np.zeros(3), 0.0, 0.0, 0.01, [((9.0, 0, 0), (0, 0, 0))], P, 2)
    assert slow["agent-time-till-collision"] == 1.0
    assert slow["agent-distance"] == pytest.approx(0.8, rel=1e-15)


def test_within_the_margin_closing_is_now_and_opening_is_no_course():
    inside = ((2.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    now = sense_team(np.zeros(3), 0.0, 0.0, V, [inside], P, 2)
    assert now["agent-time-till-collision"] == 0.0
    assert now["agent-distance"] == pytest.approx(0.1, rel=1e-15)
    away = sense_team(np.zeros(3), math.pi, 0.0, V, [inside], P, 2)
    assert away["agent-time-till-collision"] == 1.0
    assert away["agent-distance"] == 1.0 and away["agent-dir"] == 0.0
    assert away["agents-near"] == 0.25  # near all the same


def test_the_direction_is_in_the_agents_frame():
    left = sense_team(np.zeros(3), 0.0, 0.0, V, [((5.0, 1.0, 0), (0, 0, 0))], P, 2)
    assert left["agent-dir"] == pytest.approx(-math.atan2(1, 5) / math.pi, rel=1e-14)
    assert left["agent-dir-abs"] == -left["agent-dir"]
    # 3D: up and to the right of an agent heading along +x
    other = ((6.0, -1.0, 2.0), (0, 0, 0))
    up = sense_team(np.zeros(3), 0.0, 0.0, V, [other], P, 3)
    theta, phi = math.atan2(-1, 6), math.atan2(2, math.hypot(6, 1))
    assert up["agent-dir-theta"] == pytest.approx(-theta / math.pi, rel=1e-14)
    assert up["agent-dir-phi"] == pytest.approx(phi / (math.pi / 2), rel=1e-14)
    assert up["agent-dir-theta-abs"] == abs(up["agent-dir-theta"])
    assert up["agent-dir-phi-abs"] == abs(up["agent-dir-phi"])
    assert up["agent-dir-max-abs"] == max(up["agent-dir-theta-abs"], up["agent-dir-phi-abs"] / 2)
    assert up["agent-dir-max-abs"] == up["agent-dir-phi-abs"] / 2  # phi/2 is the larger here


def test_agents_near_is_strict_at_the_sensing_radius_and_capped():
    def near(points: list[tuple[float, float, float]]) -> float:
        others = [(p, (0.0, 0.0, 0.0)) for p in points]
        return sense_team(np.zeros(3), 0.0, 0.0, V, others, P, 2)["agents-near"]

    r = P.agent_sensing_radius
    assert near([(r * (1 - 1e-12), 0, 0)]) == 0.25
    assert near([(r * (1 + 1e-12), 0, 0)]) == 0.0
    assert near([(6.0, 8.0, 0.0)]) == 0.0  # exactly at the radius: not within it
    assert near([(0, 9.99, 0), (0, -9.99, 0), (-3, 0, 0), (10.01, 0, 0)]) == 0.75
    assert near([(1, k, 0) for k in range(-3, 4)]) == 1.0  # seven near: capped


def test_ties_go_to_the_nearer_then_the_least_x_y_z():
    # the same t = 2 steps: a still agent 5 ahead, one 7 ahead coming at 1 a step
    v = 1.0
    nearer = ((5.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    farther = ((7.0, 0.0, 0.0), (-1.0, 0.0, 0.0))
    assert time_to_collision(np.array([5.0, 0, 0]), np.array([v, 0, 0]), R) == 2.0
    assert time_to_collision(np.array([7.0, 0, 0]), np.array([2 * v, 0, 0]), R) == 2.0
    for others in ([nearer, farther], [farther, nearer]):
        values = sense_team(np.zeros(3), 0.0, 0.0, v, others, P, 2)
        assert values["agent-time-till-collision"] == 2.0 / 320
        assert values["agent-distance"] == pytest.approx(0.4, rel=1e-15)  # the nearer's gap
    # the same t and distance, a still agent: the least x (behind), then y (right), z (down)
    pairs = {
        "x": (((5.0, 0, 0), (-1.0, 0, 0)), ((-5.0, 0, 0), (1.0, 0, 0)), "agent-dir", -1.0),
        "y": (((0, 5.0, 0), (0, -1.0, 0)), ((0, -5.0, 0), (0, 1.0, 0)), "agent-dir", 0.5),
        "z": (((0, 0, 5.0), (0, 0, -1.0)), ((0, 0, -5.0), (0, 0, 1.0)), "agent-dir-phi", -1.0),
    }
    for axis, (high, low, name, expected) in pairs.items():
        dims = 3 if axis == "z" else 2
        for others in ([high, low], [low, high]):
            values = sense_team(np.zeros(3), 0.0, 0.0, 0.0, others, P, dims)
            assert values["agent-time-till-collision"] == 2.0 / 320, axis
            assert values[name] == expected, axis


def brute_time(d: np.ndarray, w: np.ndarray, reach: float, horizon: float) -> float | None:
    """The first sampled t in [0, horizon] with |d - t w| <= reach (None if none)."""
    ts = np.linspace(0.0, horizon, 40_001)
    gaps = np.linalg.norm(d[None, :] - ts[:, None] * w[None, :], axis=1)
    hit = np.nonzero(gaps <= reach)[0]
    return float(ts[hit[0]]) if len(hit) else None


def test_time_to_collision_against_brute_force():
    """Random offsets and closing velocities, in 3D: the closed form's t is the first
    time the sampled distance reaches R (to the sampling step), and none when the
    sampled distance never does; inside and closing is 0, moving apart is none."""
    rng = np.random.default_rng(23)
    horizon = 400.0
    step = horizon / 40_000
    seen = {"hit": 0, "miss": 0}
    for _ in range(250):
        d = rng.uniform(-20, 20, 3)
        w = rng.normal(0, 0.2, 3)
        if rng.random() < 0.5:  # aim roughly at the other agent, so many hit
            w = d / np.linalg.norm(d) * rng.uniform(0.02, 0.4) + rng.normal(0, 0.02, 3)
        if np.linalg.norm(d) <= R:
            continue  # the inside cases are below
        a, b = w.dot(w), d.dot(w)
        closest = np.linalg.norm(d - max(0.0, b / a) * w)
        if abs(closest - R) < 1e-3:
            continue  # grazing: the sampling cannot tell
        t = time_to_collision(d, w, R)
        sampled = brute_time(d, w, R, horizon)
        if t is not None and t > horizon - 1:
            continue  # beyond the sampled window
        if sampled is None:
            assert t is None
            seen["miss"] += 1
        else:
            assert t is not None and sampled - step <= t <= sampled + 1e-12
            assert np.linalg.norm(d - t * w) == pytest.approx(R, rel=1e-9)
            seen["hit"] += 1
    assert seen["hit"] >= 40 and seen["miss"] >= 40, seen
    # within the margin: closing is now, opening (or still) is no course
    for _ in range(50):
        d = rng.normal(0, 1, 3)
        d *= rng.uniform(0.1, R) / np.linalg.norm(d)
        w = rng.normal(0, 0.2, 3)
        expected = 0.0 if d.dot(w) > 0 else None
        assert time_to_collision(d, w, R) == expected
    assert time_to_collision(np.array([10.0, 0, 0]), np.array([-0.1, 0, 0]), R) is None
    assert time_to_collision(np.array([10.0, 0, 0]), np.zeros(3), R) is None
    assert time_to_collision(np.array([10.0, 0, 0]), np.array([0, 0.1, 0]), R) is None


# ---------------------------------------------------------------- team episodes


def test_head_on_pair_collides_at_the_step_by_hand():
    """Holding course at the initial speed 20.05 apart: the gap is 20.05 - 2 V n after
    n steps, below 2 radii first at n = 101 (1.05 at 100, 0.86 at 101); both are in the
    agent collision, each scored by Table 2's terms by hand."""
    envs = [
        place(2, (0, 0, 0), (60, 0, 0), yaw=0.0),
        place(2, (20.05, 0, 0), (-39.95, 0, 0), yaw=math.pi),
    ]
    team = run_team_episode(rules(STRAIGHT), envs, WorldParams(agents=2))
    assert [e.outcome for e in team.agents] == ["agent-collision"] * 2
    assert [e.steps for e in team.agents] == [101, 101] and team.makespan == 101
    for e, start, direction in zip(team.agents, (0.0, 20.05), (1, -1), strict=True):
        xs = np.array(e.positions)[:, 0]
        np.testing.assert_allclose(xs, start + direction * V * np.arange(102), rtol=0, atol=1e-12)
        by_hand = -sum(0.03 * (60 - V * s) / 100 for s in range(101)) - 150
        assert e.fitness == pytest.approx(by_hand, abs=1e-9)
        first = e.states[0]
        assert first["agent-time-till-collision"] == pytest.approx(
            (20.05 - R) / (2 * V) / 320, rel=1e-12
        )
        assert first["agent-dir"] == pytest.approx(0.0, abs=1e-12)
        assert e.states[-1]["agents-near"] == 0.25
    assert team.fitness == math.fsum(e.fitness for e in team.agents) / 2
    gap = team.agents[1].positions[-1][0] - team.agents[0].positions[-1][0]
    assert 0.8 < gap < 1.0


def test_a_stopped_agent_stays_put_and_is_sensed_and_met():
    """Agent 0 hits an obstacle (step 90: x = 90 V > 10 - 1 - 0.5); agent 1, behind it
    at the same velocity, is on no course until it stops, then closes on the stopped
    agent (velocity 0) and meets it where it stopped."""
    obstacle = (((10.0, 0.0, 0.0), 1.0),)
    envs = [
        place(2, (0, 0, 0), (0, 80, 0), yaw=0.0, obstacles=obstacle),
        place(2, (-25, 0, 0), (0, -80, 0), yaw=0.0, obstacles=obstacle),
    ]
    team = run_team_episode(rules(STRAIGHT), envs, WorldParams(agents=2, max_steps=600))
    stopped, follower = team.agents
    assert (stopped.outcome, stopped.steps) == ("collision", 90)
    where = stopped.positions[-1][0]
    assert where == pytest.approx(90 * V, abs=1e-12)
    # the follower meets it when closer than 2 radii: 25 + n V > where - 1
    n = math.floor((where - 1 + 25) / V) + 1
    assert (follower.outcome, follower.steps) == ("agent-collision", n)
    assert team.makespan == n
    assert follower.positions[-1][0] > where - 1 > follower.positions[-2][0]
    ttc = [s["agent-time-till-collision"] for s in follower.states]
    assert ttc[:90] == [1.0] * 90  # the same velocity: never closing
    assert where - (-25 + (n - 1) * V) < R  # the last: within the margin, closing (0)
    for s in (90, 200, n - 1):
        gap = where - (-25 + s * V)
        assert ttc[s] == pytest.approx(min(1.0, max(0.0, gap - R) / V / 320), rel=1e-9)
    assert follower.states[n - 1]["agents-near"] == 0.25
    assert stopped.fitness == pytest.approx(
        -sum(0.03 * math.hypot(s * V, 80) / 100 for s in range(90)) - 150, abs=1e-9
    )


def test_an_agent_at_its_goal_is_gone():
    """Agent 0 reaches its goal 5 ahead (step 32: 32 V > 5 - 2); agent 1, coming head on,
    senses it until then, nothing after, and passes where it was."""
    envs = [
        place(2, (0, 0, 0), (5, 0, 0), yaw=0.0),
        place(2, (20, 0, 0), (-100, 30, 0), yaw=math.pi),
    ]
    team = run_team_episode(rules(STRAIGHT), envs, WorldParams(agents=2, max_steps=300))
    arrived, other = team.agents
    assert (arrived.outcome, arrived.steps) == ("goal", 32)
    assert (other.outcome, other.steps) == ("timeout", 300) and team.makespan == 300
    ttc = [s["agent-time-till-collision"] for s in other.states]
    assert ttc[31] == pytest.approx((20 - 62 * V - R) / (2 * V) / 320, rel=1e-9)
    assert ttc[32:] == [1.0] * 268
    assert all(s["agents-near"] == 0.0 for s in other.states[32:])
    assert min(p[0] for p in other.positions) < 0  # it drove through the goal's place
    assert arrived.fitness == pytest.approx(
        -sum(0.03 * (5 - s * V) / 100 for s in range(32)) + 150, abs=1e-9
    )


def test_a_goal_and_a_meeting_in_the_same_step_is_an_agent_collision():
    """Agent 0 arrives in the step it meets agent 1: collisions are decided first."""
    envs = [
        place(2, (0, 0, 0), (5, 0, 0), yaw=0.0),  # at its goal after step 32 (x = 3.04)
        place(2, (3.04 + 0.9 + 32 * V, 0, 0), (-100, 0, 0), yaw=math.pi),
    ]
    team = run_team_episode(rules(STRAIGHT), envs, WorldParams(agents=2, max_steps=100))
    assert [(e.outcome, e.steps) for e in team.agents] == [("agent-collision", 32)] * 2
    assert math.dist(team.agents[0].positions[-1], (5, 0, 0)) < P.goal_radius  # it was there


def test_agent_order_permutes_the_results_exactly():
    """A team reading the agent sensors, its agents in another order: each agent's
    outcome, steps, fitness and path are the same numbers, and the team's fitness."""
    envs = crossing(4, 2, jitter=0.05, seed=4)
    params = WorldParams(agents=4, max_steps=400)
    root = rules(AWARE[2])
    team = run_team_episode(root, envs, params)
    assert min(s["agent-time-till-collision"] for e in team.agents for s in e.states) < 0.1
    order = [2, 0, 3, 1]
    again = run_team_episode(root, [envs[a] for a in order], params)
    for k, a in enumerate(order):
        mine, theirs = again.agents[k], team.agents[a]
        assert (mine.outcome, mine.steps, mine.fitness) == (
            theirs.outcome,
            theirs.steps,
            theirs.fitness,
        )
        assert mine.positions == theirs.positions
    assert again.fitness == team.fitness and again.makespan == team.makespan


def test_a_heterogeneous_team_and_its_checks():
    envs = crossing(2, 2)
    params = WorldParams(agents=2, max_steps=300)
    mixed = run_team_episode([rules(AWARE[2]), rules(STRAIGHT)], envs, params)
    same = run_team_episode(rules(STRAIGHT), envs, params)
    assert isinstance(mixed, TeamEpisode)
    assert mixed.agents[1].commands[0] == (0.0, 0.0)
    assert mixed.agents[0].commands[0] != (0.0, 0.0)
    assert [e.outcome for e in same.agents] == ["agent-collision"] * 2
    with pytest.raises(ValueError, match="team of 3"):
        run_team_episode(rules(STRAIGHT), envs, WorldParams(agents=3))
    with pytest.raises(ValueError, match="3 controllers"):
        run_team_episode([rules(STRAIGHT)] * 3, envs, params)
    other = place(2, (0, 0, 0), (1, 1, 0), obstacles=(((5.0, 5.0, 0.0), 1.0),))
    with pytest.raises(ValueError, match="share"):
        run_team_episode(rules(STRAIGHT), [envs[0], other], params)


@pytest.mark.parametrize("dims", [2, 3])
def test_a_team_of_one_is_the_single_agent_reference(dims):
    """K = 1 senses no one (the agent features read ALONE): run_episode's episode, to
    the bit, states and commands too."""
    from fuzzyevo.behaviors.tasks import get_task, task_environments
    from fuzzyevo.world.reference import run_episode

    params = WorldParams(max_steps=250)
    root = rules(AWARE[dims])
    for env in task_environments(get_task("ca-gs"), dims, params)[:2]:
        one = run_team_episode(root, [env], params)
        alone = run_episode(env, root, params)
        assert one.agents[0] == alone
        assert (one.fitness, one.makespan) == (alone.fitness, alone.steps)
