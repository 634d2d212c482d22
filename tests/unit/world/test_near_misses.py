"""Near misses of recorded teams (``fuzzyevo.world.teams.near_misses``) against a plain
loop over states written from the definition, on random paths and at the exact edges
of the near-miss band (``2 r`` and ``2 r + gap``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL, TIMEOUT
from fuzzyevo.world.teams import NearMiss, near_misses

R = 0.5


def plain_near_misses(position, steps, outcome, k, radius, gap):
    """The definition, one state at a time: who is where, who counts, and each
    stretch of near states that never reaches a meeting, at its closest state."""
    found = []
    for t in range(len(steps) // k):
        agents = range(t * k, (t + 1) * k)
        span = max(int(steps[a]) for a in agents) + 1

        def at(a, s):
            if s <= steps[a]:
                return position[a, s]
            return None if outcome[a] == GOAL else position[a, steps[a]]

        for i in range(k):
            for j in range(i + 1, k):
                a, b = t * k + i, t * k + j
                stretch = []
                for s in range(span + 1):
                    near = False
                    if s < span:
                        pa, pb = at(a, s), at(b, s)
                        if pa is not None and pb is not None and (s <= steps[a] or s <= steps[b]):
                            d = math.dist(pa, pb)
                            near = d < 2 * radius + gap
                    if near:
                        stretch.append((d, s))
                        continue
                    if stretch and min(d for d, _ in stretch) >= 2 * radius:
                        d, s_min = min(stretch)  # the first of equal closest states
                        found.append((t, i, j, s_min, d - 2 * radius))
                    stretch = []
    return found


def as_tuples(misses: list[NearMiss]):
    return [(m.team, m.first, m.second, m.step, m.clearance) for m in misses]


@pytest.mark.parametrize("seed", range(6))
def test_near_misses_follow_the_definition_on_random_walks(seed):
    rng = np.random.default_rng(seed)
    k, teams, longest = 4, 3, 60
    n = k * teams
    position = np.full((n, longest + 1, 3), np.nan)
    steps = rng.integers(5, longest + 1, n)
    outcome = rng.choice([TIMEOUT, GOAL, COLLISION, AGENT_COLLISION], n)
    for a in range(n):  # slow walks in a small square, so pairs come near often
        walk = np.cumsum(rng.normal(0, 0.4, (steps[a] + 1, 3)), axis=0) + rng.uniform(-2, 2, 3)
        walk[:, 2] = 0.0
        position[a, : steps[a] + 1] = walk
    got = as_tuples(near_misses(position, steps, outcome, k, R))
    want = plain_near_misses(position, steps, outcome, k, R, R)
    assert len(want) > 3  # the walks do come near: the check is not of empty lists
    assert [g[:4] for g in got] == [w[:4] for w in want]
    np.testing.assert_allclose([g[4] for g in got], [w[4] for w in want], rtol=0, atol=1e-12)


def two_agents(distances, steps=None, outcome=(TIMEOUT, TIMEOUT)):
    """Two agents on the x axis, at the given centre distances state by state."""
    d = np.asarray(distances, dtype=float)
    position = np.zeros((2, len(d), 3))
    position[1, :, 0] = d
    last = np.array(steps if steps is not None else [len(d) - 1] * 2)
    return position, last, np.array(outcome)


def test_the_band_is_closed_at_two_radii_and_open_at_two_radii_plus_the_gap():
    gap = 0.5
    # exactly 2 r + gap: not near; exactly 2 r: near, and not a meeting (strictly less)
    position, steps, outcome = two_agents([3.0, 1.5, 2.0, 1.0, 1.5, 3.0])
    (miss,) = near_misses(position, steps, outcome, 2, R, gap)
    assert (miss.step, miss.clearance) == (3, 0.0)
    assert miss.point == (0.5, 0.0, 0.0)
    position, steps, outcome = two_agents([3.0, 1.5, 1.5, 3.0])
    assert near_misses(position, steps, outcome, 2, R, gap) == []


def test_a_stretch_that_reaches_a_meeting_is_no_near_miss():
    position, steps, outcome = two_agents(
        [3.0, 1.2, 0.9, 1.2, 3.0, 1.3, 3.0], outcome=(AGENT_COLLISION, AGENT_COLLISION)
    )
    (miss,) = near_misses(position, steps, outcome, 2, R)
    assert miss.step == 5  # the second stretch only; the first met


def test_a_gone_agent_is_missed_by_no_one_and_a_stopped_one_stays_an_obstacle():
    # agent 0 ends at step 1 beside where agent 1 passes later at 1.2
    distances = [3.0, 3.0, 1.2, 3.0]
    for ending, expected in ((GOAL, 0), (COLLISION, 1)):
        position, steps, outcome = two_agents(distances, steps=[1, 3], outcome=(ending, TIMEOUT))
        position[0, 1:] = 0.0
        position[1, :, 0] = distances
        assert len(near_misses(position, steps, outcome, 2, R)) == expected
    # the state both finish in counts (meetings are decided there); after it, no one moves
    position, steps, outcome = two_agents([3.0, 1.2, 1.2], steps=[1, 1], outcome=(COLLISION,) * 2)
    assert [m.step for m in near_misses(position, steps, outcome, 2, R)] == [1]
    position, steps, outcome = two_agents([3.0, 3.0, 1.2], steps=[1, 1], outcome=(COLLISION,) * 2)
    assert near_misses(position, steps, outcome, 2, R) == []


def test_agents_that_met_in_a_recorded_team_episode_are_no_near_miss():
    """In the kernel's own recording, a pair that met in the state their last step
    ended in is never reported as a near miss just before it."""
    from fuzzyevo.behaviors.evaluation import run_simulation
    from fuzzyevo.world.params import WorldParams

    report = run_simulation("ca-gs-ma", 2, "hierarchy", None, [0, 1, 2, 3], WorldParams(agents=4),
                            record=True)  # fmt: skip
    r = report.result
    met = np.flatnonzero(r.outcome == AGENT_COLLISION)
    assert len(met) >= 2  # the shipped composite does meet here: the check is not vacuous
    for m in report.near_misses():
        a, b = m.team * 4 + m.first, m.team * 4 + m.second
        assert not (a in met and b in met and r.steps[a] == r.steps[b] == m.step + 1)
