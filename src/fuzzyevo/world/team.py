"""The pieces of a team's step: agents that sense and meet each other.

The model is ``docs/multi-agent/model.md``: a team is ``K = world.agents``
consecutive agents of a batch (local indices ``base .. base + K - 1``, ``base`` a
multiple of K), stepped in lockstep; each is running, stopped (after a collision:
it stays where it was, velocity 0) or gone (after its goal). Every step all running
agents sense the others as they are at the start of the step (:func:`sense_team`),
then all move, then :func:`met_agent` decides from everyone's moved position who met
whom, and :func:`~fuzzyevo.world.step.settle` ends what ends. A single agent (K = 1)
senses no one, and its agent features read as if alone.

Every reduction over the others is order-free (a minimum with a total tie-break, a
count, a symmetric pair test), so the order of a team's agents changes nothing.
"""

from __future__ import annotations

import math

import numpy as np

from fuzzyevo.jit import njit
from fuzzyevo.world.params import KernelWorld
from fuzzyevo.world.sensors import WANT_AGENT_PHI, WANT_AGENT_THETA, column
from fuzzyevo.world.step import Agent, Agents, relative

#: A team member's presence (``presence[i]``).
GONE, PRESENT_RUNNING, PRESENT_STOPPED = 0, 1, 2

#: agents-near counts this many agents as "all of them" (the feature's 1).
CROWD = 4.0

C2_AGENT_DIR = column(2, "agent-dir")
C2_AGENT_TTC = column(2, "agent-time-till-collision")
C2_AGENT_DISTANCE = column(2, "agent-distance")
C2_AGENTS_NEAR = column(2, "agents-near")
C2_AGENT_DIR_ABS = column(2, "agent-dir-abs")
C3_AGENT_THETA = column(3, "agent-dir-theta")
C3_AGENT_PHI = column(3, "agent-dir-phi")
C3_AGENT_TTC = column(3, "agent-time-till-collision")
C3_AGENT_DISTANCE = column(3, "agent-distance")
C3_AGENTS_NEAR = column(3, "agents-near")
C3_AGENT_THETA_ABS = column(3, "agent-dir-theta-abs")
C3_AGENT_PHI_ABS = column(3, "agent-dir-phi-abs")
C3_AGENT_MAX_ABS = column(3, "agent-dir-max-abs")


@njit(inline="always")
def time_to_meet(
    dx: float, dy: float, dz: float, wx: float, wy: float, wz: float, reach: float
) -> float:
    """The least ``t >= 0`` (steps) with ``|d - t w| = reach`` for the offset ``d`` of
    the other agent and the closing velocity ``w``; ``inf``: not on a collision
    course (within ``reach`` and closing: 0)."""
    b = dx * wx + dy * wy + dz * wz
    if b <= 0.0:  # not closing
        return math.inf
    c = dx * dx + dy * dy + dz * dz - reach * reach
    if c <= 0.0:
        return 0.0
    a = wx * wx + wy * wy + wz * wz
    disc = b * b - a * c
    if a <= 0.0 or disc < 0.0:
        return math.inf
    return (b - math.sqrt(disc)) / a


@njit(inline="always")
def write_agent_features(
    state: np.ndarray,
    three: bool,
    ttc: float,
    gap: float,
    crowd: float,
    theta: float,
    phi: float,
) -> None:
    """The agent features into ``state``, at the sensor table's columns."""
    if three:
        state[C3_AGENT_THETA] = theta
        state[C3_AGENT_PHI] = phi
        state[C3_AGENT_TTC] = ttc
        state[C3_AGENT_DISTANCE] = gap
        state[C3_AGENTS_NEAR] = crowd
        state[C3_AGENT_THETA_ABS] = abs(theta)
        state[C3_AGENT_PHI_ABS] = abs(phi)
        state[C3_AGENT_MAX_ABS] = max(abs(theta), 0.5 * abs(phi))
    else:
        state[C2_AGENT_DIR] = theta
        state[C2_AGENT_TTC] = ttc
        state[C2_AGENT_DISTANCE] = gap
        state[C2_AGENTS_NEAR] = crowd
        state[C2_AGENT_DIR_ABS] = abs(theta)


@njit(inline="always")
def sense_alone(state: np.ndarray, three: bool) -> None:
    """An agent alone in its world: no agent on a course (DISTANT, FAR), none near."""
    write_agent_features(state, three, 1.0, 1.0, 0.0, 0.0, 0.0)


@njit(inline="always")
def sense_team(
    state: np.ndarray,
    three: bool,
    agent: Agent,
    i: int,
    agents: Agents,
    presence: np.ndarray,
    world: KernelWorld,
    wanted: int,
) -> None:
    """Write agent ``i``'s agent features into ``state`` (its row): the other agents
    of its team that are running or stopped, at the start of the step."""
    k = int(world.agents)
    base = (i // k) * k
    px, py, pz = agent.px, agent.py, agent.pz
    vx = agent.speed * agent.cp * agent.cy
    vy = agent.speed * agent.cp * agent.sy
    vz = agent.speed * agent.sp
    reach = 2.0 * world.agent_radius + world.sensing_margin
    near_squared = world.agent_sensing_radius * world.agent_sensing_radius
    near = 0
    best_t = math.inf
    best_dd = math.inf
    bx = 0.0
    by = 0.0
    bz = 0.0
    found = False
    for j in range(base, base + k):
        if j == i or presence[j] == GONE:
            continue
        r = agents[j]
        dx = r.px - px
        dy = r.py - py
        dz = r.pz - pz
        dd = dx * dx + dy * dy + dz * dz
        if dd < near_squared:
            near += 1
        wx, wy, wz = vx, vy, vz
        if presence[j] == PRESENT_RUNNING:
            wx -= r.speed * r.cp * r.cy
            wy -= r.speed * r.cp * r.sy
            wz -= r.speed * r.sp
        t = time_to_meet(dx, dy, dz, wx, wy, wz, reach)
        if t == math.inf:
            continue
        # the least time, then the nearest, then the least x, y, z: a total order,
        # so the team's order changes nothing
        if (
            not found
            or t < best_t
            or (
                t == best_t
                and (
                    dd < best_dd
                    or (
                        dd == best_dd
                        and (
                            r.px < bx or (r.px == bx and (r.py < by or (r.py == by and r.pz < bz)))
                        )
                    )
                )
            )
        ):
            found = True
            best_t = t
            best_dd = dd
            bx, by, bz = r.px, r.py, r.pz
    ttc = 1.0
    gap = 1.0
    theta = 0.0
    phi = 0.0
    if found:
        ttc = min(1.0, best_t / world.collision_horizon)
        gap = min(
            1.0,
            max(0.0, (math.sqrt(best_dd) - 2.0 * world.agent_radius) / world.agent_sensing_radius),
        )
        if wanted & (WANT_AGENT_THETA | WANT_AGENT_PHI):
            theta, phi = relative(
                bx - px,
                by - py,
                bz - pz,
                agent.yaw,
                agent.cy,
                agent.sy,
                agent.cp,
                agent.sp,
                three,
                (wanted & WANT_AGENT_THETA) != 0,
                (wanted & WANT_AGENT_PHI) != 0,
            )
    write_agent_features(state, three, ttc, gap, min(1.0, near / CROWD), theta, phi)


@njit(inline="always")
def met_agent(i: int, agents: Agents, presence: np.ndarray, world: KernelWorld) -> bool:
    """Whether agent ``i``, just moved, is closer than two radii (centre to centre,
    strictly) to another agent of its team that was running at the start of the
    step (at its moved position) or is stopped (where it stopped)."""
    k = int(world.agents)
    base = (i // k) * k
    a = agents[i]
    touch = 2.0 * world.agent_radius
    for j in range(base, base + k):
        if j == i or presence[j] == GONE:
            continue
        r = agents[j]
        dx = r.px - a.px
        dy = r.py - a.py
        dz = r.pz - a.pz
        if dx * dx + dy * dy + dz * dz < touch * touch:
            return True
    return False
