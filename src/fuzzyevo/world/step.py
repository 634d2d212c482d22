"""The pieces of one simulation step, as inlined numba functions of named records.

An agent is an :class:`Agent` record: its position, heading (yaw; in 3D also pitch),
the cosines and sines of its heading (which the step that turned it computed and the
next sensing reuses: the same values, so the same bits, as computing them again),
speed and score. The world is a :class:`~fuzzyevo.world.params.KernelWorld` record;
the environments are an :class:`EnvArrays` record of arrays, and what sensing and a
step read of them at one step a :class:`Scene`, whose obstacle centres are those of
that step (:func:`scene_at`: obstacles may move). The step pieces take and return
these records; numba keeps a record of scalars in registers. Many agents are stored
as :data:`Agents` (a record array: ``agents[i].px``), read and written only through
:func:`load` and :func:`store`.

The model is described in :mod:`fuzzyevo.world.simulator`; the step loop
(:mod:`fuzzyevo.world.episode`) calls these pieces for every agent of a lockstep
batch, and :mod:`fuzzyevo.world.reference` is the slow, obvious reference they are
held to. The records and the pieces stay in one module, over 500 lines: numba inlines
the pieces into the loop, and the records' fields are what the pieces read.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from fuzzyevo.jit import njit
from fuzzyevo.world.params import KernelWorld
from fuzzyevo.world.sensors import (
    WANT_ALL,
    WANT_COLLISION_PHI,
    WANT_COLLISION_THETA,
    WANT_GOAL_PHI,
    WANT_GOAL_THETA,
    WANT_RUNAWAY_PHI,
    WANT_RUNAWAY_THETA,
    column,
)


class Agent(NamedTuple):
    """One agent's state: position, yaw, pitch (0 in 2D), the cosines and sines of yaw
    (``cy``, ``sy``) and pitch (``cp``, ``sp``): forward is ``(cp * cy, cp * sy, sp)``;
    the speed and the score so far."""

    px: float
    py: float
    pz: float
    yaw: float
    pitch: float
    cy: float
    sy: float
    cp: float
    sp: float
    speed: float
    score: float


#: Many agents' states: a structured array, one record of the :class:`Agent` fields
#: per agent (``agents[i].px``), read and written through :func:`load` and
#: :func:`store` only. A record array, not a tuple of arrays: numba counts references
#: to every array it takes out of a tuple, and the step loop would pay two atomic
#: operations per field per agent per step (half its time, measured); a record's
#: fields are plain loads and stores.
AGENT_DTYPE = np.dtype([(name, np.float64) for name in Agent._fields])

#: What :func:`empty_agents` returns (an array of :data:`AGENT_DTYPE`).
Agents = np.ndarray


class EnvArrays(NamedTuple):
    """An :class:`~fuzzyevo.world.environments.EnvironmentBatch` as the kernel takes it
    (``e`` indexes the environment; ``j < obstacle_count[e]`` its obstacles).
    ``obstacle_velocity[e, j]``: the obstacle's displacement per step (zeros: static);
    inside the step loop ``obstacle_centers`` are the centres of the current step
    (:func:`scene_at`)."""

    start: np.ndarray
    heading: np.ndarray
    goal: np.ndarray
    obstacle_centers: np.ndarray
    obstacle_radii: np.ndarray
    obstacle_count: np.ndarray
    hazard_centers: np.ndarray
    hazard_radii: np.ndarray
    hazard_count: np.ndarray
    obstacle_velocity: np.ndarray


class Scene(NamedTuple):
    """What the sensors and a step read of the environments at one step: the
    :class:`EnvArrays` without the starts and the obstacles' velocities, the obstacle
    centres being where the obstacles are at that step (:func:`scene_at`). A record of
    its own, and small: numba counts a reference to every array of a record at each
    inlined call that takes it, twice per agent per step here."""

    goal: np.ndarray
    obstacle_centers: np.ndarray
    obstacle_radii: np.ndarray
    obstacle_count: np.ndarray
    hazard_centers: np.ndarray
    hazard_radii: np.ndarray
    hazard_count: np.ndarray


@njit()
def empty_agents(n: int) -> Agents:
    """Storage for ``n`` agents (scores 0, the rest undefined until stored)."""
    agents = np.empty(n, AGENT_DTYPE)
    for i in range(n):
        agents[i].score = 0.0
    return agents


@njit(inline="always")
def load(agents: Agents, i: int) -> Agent:
    """Agent ``i`` of ``agents`` as a record."""
    r = agents[i]
    return Agent(r.px, r.py, r.pz, r.yaw, r.pitch, r.cy, r.sy, r.cp, r.sp, r.speed, r.score)


@njit(inline="always")
def store(agents: Agents, i: int, agent: Agent) -> None:
    """Write the record ``agent`` as agent ``i`` of ``agents``."""
    r = agents[i]
    r.px = agent.px
    r.py = agent.py
    r.pz = agent.pz
    r.yaw = agent.yaw
    r.pitch = agent.pitch
    r.cy = agent.cy
    r.sy = agent.sy
    r.cp = agent.cp
    r.sp = agent.sp
    r.speed = agent.speed
    r.score = agent.score


#: An episode's outcomes (an agent-collision: it met another agent of its team).
TIMEOUT, GOAL, COLLISION, AGENT_COLLISION = 0, 1, 2, 3

TINY_SPEED = 1e-9

# The columns sense() writes, from the sensor table (compile-time constants here;
# the built-in sensors come first in the table, so these never move).
C2_COLLISION_DIR = column(2, "collision-dir")
C2_TIME_TILL_COLLISION = column(2, "time-till-collision")
C2_GOAL_DIR = column(2, "goal-dir")
C2_GOAL_ARRIVAL_TIME = column(2, "goal-arrival-time")
C2_RUNAWAY_DIR = column(2, "runaway-dir")
C2_RUNAWAY_STRENGTH = column(2, "runaway-strength")
C2_COLLISION_DIR_ABS = column(2, "collision-dir-abs")
C2_GOAL_DIR_ABS = column(2, "goal-dir-abs")
C2_RUNAWAY_DIR_ABS = column(2, "runaway-dir-abs")
C3_COLLISION_THETA = column(3, "collision-dir-theta")
C3_COLLISION_PHI = column(3, "collision-dir-phi")
C3_TIME_TILL_COLLISION = column(3, "time-till-collision")
C3_GOAL_THETA = column(3, "goal-dir-theta")
C3_GOAL_PHI = column(3, "goal-dir-phi")
C3_GOAL_ARRIVAL_TIME = column(3, "goal-arrival-time")
C3_RUNAWAY_THETA = column(3, "runaway-dir-theta")
C3_RUNAWAY_PHI = column(3, "runaway-dir-phi")
C3_RUNAWAY_STRENGTH = column(3, "runaway-strength")
C3_COLLISION_THETA_ABS = column(3, "collision-dir-theta-abs")
C3_COLLISION_PHI_ABS = column(3, "collision-dir-phi-abs")
C3_COLLISION_MAX_ABS = column(3, "collision-dir-max-abs")
C3_GOAL_THETA_ABS = column(3, "goal-dir-theta-abs")
C3_GOAL_PHI_ABS = column(3, "goal-dir-phi-abs")
C3_GOAL_MAX_ABS = column(3, "goal-dir-max-abs")
C3_RUNAWAY_THETA_ABS = column(3, "runaway-dir-theta-abs")
C3_RUNAWAY_PHI_ABS = column(3, "runaway-dir-phi-abs")
C3_RUNAWAY_MAX_ABS = column(3, "runaway-dir-max-abs")


@njit(inline="always")
def wrap(angle: float) -> float:
    """Into (-pi, pi]: straight behind is +pi, whichever way the agent turned there."""
    while angle > math.pi:
        angle -= 2.0 * math.pi
    while angle <= -math.pi:
        angle += 2.0 * math.pi
    return angle


@njit(inline="always")
def relative(
    dx: float,
    dy: float,
    dz: float,
    yaw: float,
    cy: float,
    sy: float,
    cp: float,
    sp: float,
    three: bool,
    want_theta: bool = True,
    want_phi: bool = True,
) -> tuple[float, float]:
    """Normalized (azimuth, elevation) of a world vector in the agent's frame
    (``cy, sy, cp, sp``: the cosines and sines of its yaw and pitch). An angle not
    wanted is not computed (0 instead: nobody reads it); the other is the same."""
    if not three:
        if (dx == 0.0 and dy == 0.0) or not want_theta:
            return 0.0, 0.0
        return -wrap(math.atan2(dy, dx) - yaw) / math.pi, 0.0
    df = dx * cp * cy + dy * cp * sy + dz * sp
    dl = -dx * sy + dy * cy
    du = -dx * sp * cy - dy * sp * sy + dz * cp
    horizontal = math.sqrt(df * df + dl * dl)
    if horizontal == 0.0 and du == 0.0:
        return 0.0, 0.0
    theta = math.atan2(dl, df) if horizontal > 0.0 and want_theta else 0.0
    phi = math.atan2(du, horizontal) / (0.5 * math.pi) if want_phi else 0.0
    return -theta / math.pi, phi


@njit(inline="always")
def sense(
    state: np.ndarray,
    three: bool,
    agent: Agent,
    e: int,
    env: Scene,
    world: KernelWorld,
    wanted: int = WANT_ALL,
) -> tuple[float, float]:
    """Write the sensed features into ``state`` (one agent's row); returns (goal
    distance, runaway strength). ``wanted``: the angles some ruleset of this agent
    reads (bits WANT_*; sensors.angle_bits); the others are not computed and read
    0: a relative angle costs an atan2, and many rulesets read few directions.
    ``env.obstacle_centers``: where the obstacles are at this step."""
    px, py, pz = agent.px, agent.py, agent.pz
    yaw, cy, sy, cp, sp = agent.yaw, agent.cy, agent.sy, agent.cp, agent.sp
    obstacle_centers = env.obstacle_centers
    obstacle_radii = env.obstacle_radii
    hazard_centers = env.hazard_centers
    hazard_radii = env.hazard_radii
    goal = env.goal
    fx = cp * cy
    fy = cp * sy
    fz = sp
    moving = max(agent.speed, TINY_SPEED)
    # collision along the heading
    inflation = world.agent_radius + world.sensing_margin
    best = math.inf
    best_j = -1
    for j in range(env.obstacle_count[e]):
        ox = obstacle_centers[e, j, 0] - px
        oy = obstacle_centers[e, j, 1] - py
        oz = obstacle_centers[e, j, 2] - pz
        reach = obstacle_radii[e, j] + inflation
        c = ox * ox + oy * oy + oz * oz - reach * reach
        b = ox * fx + oy * fy + oz * fz
        if b > 0.0:
            if c <= 0.0:  # within the margin and heading closer: now
                best = 0.0
                best_j = j
                break
            disc = b * b - c
            if disc >= 0.0:
                t = b - math.sqrt(disc)
                if t < best:
                    best = t
                    best_j = j
    ttc = 1.0
    c_theta = 0.0
    c_phi = 0.0
    if best_j >= 0:
        steps = best / moving / world.collision_horizon
        if steps < 1.0:
            ttc = steps
            if wanted & (WANT_COLLISION_THETA | WANT_COLLISION_PHI):
                c_theta, c_phi = relative(
                    obstacle_centers[e, best_j, 0] - px,
                    obstacle_centers[e, best_j, 1] - py,
                    obstacle_centers[e, best_j, 2] - pz,
                    yaw,
                    cy,
                    sy,
                    cp,
                    sp,
                    three,
                    (wanted & WANT_COLLISION_THETA) != 0,
                    (wanted & WANT_COLLISION_PHI) != 0,
                )
    # goal
    gx = goal[e, 0] - px
    gy = goal[e, 1] - py
    gz = goal[e, 2] - pz
    distance = math.sqrt(gx * gx + gy * gy + gz * gz)
    g_theta = 0.0
    g_phi = 0.0
    if wanted & (WANT_GOAL_THETA | WANT_GOAL_PHI):
        g_theta, g_phi = relative(
            gx,
            gy,
            gz,
            yaw,
            cy,
            sy,
            cp,
            sp,
            three,
            (wanted & WANT_GOAL_THETA) != 0,
            (wanted & WANT_GOAL_PHI) != 0,
        )
    arrival = min(1.0, distance / moving / world.arrival_horizon)
    # runaway
    rx = 0.0
    ry = 0.0
    rz = 0.0
    for h in range(env.hazard_count[e]):
        hx = px - hazard_centers[e, h, 0]
        hy = py - hazard_centers[e, h, 1]
        hz = pz - hazard_centers[e, h, 2]
        d = math.sqrt(hx * hx + hy * hy + hz * hz)
        r = hazard_radii[e, h]
        if d < r:
            if d > 0.0:
                push = (1.0 - d / r) / d
                rx += push * hx
                ry += push * hy
                rz += push * hz
            else:  # on top of the hazard: pushed straight back
                rx -= fx
                ry -= fy
                rz -= fz
    strength = min(1.0, math.sqrt(rx * rx + ry * ry + rz * rz))
    r_theta = 0.0
    r_phi = 0.0
    if strength > 0.0 and wanted & (WANT_RUNAWAY_THETA | WANT_RUNAWAY_PHI):
        r_theta, r_phi = relative(
            rx,
            ry,
            rz,
            yaw,
            cy,
            sy,
            cp,
            sp,
            three,
            (wanted & WANT_RUNAWAY_THETA) != 0,
            (wanted & WANT_RUNAWAY_PHI) != 0,
        )
    if three:
        state[C3_COLLISION_THETA] = c_theta
        state[C3_COLLISION_PHI] = c_phi
        state[C3_TIME_TILL_COLLISION] = ttc
        state[C3_GOAL_THETA] = g_theta
        state[C3_GOAL_PHI] = g_phi
        state[C3_GOAL_ARRIVAL_TIME] = arrival
        state[C3_RUNAWAY_THETA] = r_theta
        state[C3_RUNAWAY_PHI] = r_phi
        state[C3_RUNAWAY_STRENGTH] = strength
        state[C3_COLLISION_THETA_ABS] = abs(c_theta)
        state[C3_COLLISION_PHI_ABS] = abs(c_phi)
        state[C3_COLLISION_MAX_ABS] = max(abs(c_theta), 0.5 * abs(c_phi))
        state[C3_GOAL_THETA_ABS] = abs(g_theta)
        state[C3_GOAL_PHI_ABS] = abs(g_phi)
        state[C3_GOAL_MAX_ABS] = max(abs(g_theta), 0.5 * abs(g_phi))
        state[C3_RUNAWAY_THETA_ABS] = abs(r_theta)
        state[C3_RUNAWAY_PHI_ABS] = abs(r_phi)
        state[C3_RUNAWAY_MAX_ABS] = max(abs(r_theta), 0.5 * abs(r_phi))
    else:
        state[C2_COLLISION_DIR] = c_theta
        state[C2_TIME_TILL_COLLISION] = ttc
        state[C2_GOAL_DIR] = g_theta
        state[C2_GOAL_ARRIVAL_TIME] = arrival
        state[C2_RUNAWAY_DIR] = r_theta
        state[C2_RUNAWAY_STRENGTH] = strength
        state[C2_COLLISION_DIR_ABS] = abs(c_theta)
        state[C2_GOAL_DIR_ABS] = abs(g_theta)
        state[C2_RUNAWAY_DIR_ABS] = abs(r_theta)
    return distance, strength


@njit(inline="always")
def add_step_reward(score: float, distance: float, strength: float, world: KernelWorld) -> float:
    """The score after Table 2's dense terms for the state the agent is in before it
    acts (the two terms subtracted one after the other, always in this order)."""
    score -= world.distance_weight * min(distance / world.distance_cap, 1.0)
    score -= world.runaway_weight * strength
    return score


@njit(inline="always")
def collided(
    px: float,
    py: float,
    pz: float,
    e: int,
    centers: np.ndarray,
    radii: np.ndarray,
    count: np.ndarray,
    agent_radius: float,
) -> bool:
    """Whether a ball of ``agent_radius`` at ``(px, py, pz)`` meets an obstacle of
    environment ``e`` (``centers``: where the obstacles are at this step)."""
    for j in range(count[e]):
        ox = centers[e, j, 0] - px
        oy = centers[e, j, 1] - py
        oz = centers[e, j, 2] - pz
        reach = radii[e, j] + agent_radius
        if ox * ox + oy * oy + oz * oz < reach * reach:
            return True
    return False


@njit(inline="always")
def reached(px: float, py: float, pz: float, e: int, goal: np.ndarray, radius: float) -> bool:
    gx = goal[e, 0] - px
    gy = goal[e, 1] - py
    gz = goal[e, 2] - pz
    return gx * gx + gy * gy + gz * gz < radius * radius


RUNNING = -1


@njit(inline="always")
def move(
    three: bool, agent: Agent, turn: float, lift: float, faster: float, world: KernelWorld
) -> Agent:
    """The agent after the motor commands (``turn``, ``lift`` (3D only) and
    ``faster``, each in [-1, 1]) and one step: it turns by ``-turn * max_turn`` in yaw
    and ``+lift * max_turn`` in pitch (clamped to [-pi/2, pi/2]), changes its speed by
    ``faster * max_speed_change`` (clamped) and moves one step; its score is
    unchanged (:func:`settle` scores where it arrived)."""
    max_turn = world.max_turn
    yaw, pitch = agent.yaw, agent.pitch
    cy, sy, cp, sp = agent.cy, agent.sy, agent.cp, agent.sp
    # A heading that did not change keeps its cosine and sine (the same values: an
    # angle equal to the last, and not a zero whose sign may have flipped); agents
    # going straight are common.
    turned = wrap(yaw - turn * max_turn)
    if turned != yaw or turned == 0.0:
        cy = math.cos(turned)
        sy = math.sin(turned)
    yaw = turned
    if three:
        tilted = min(0.5 * math.pi, max(-0.5 * math.pi, pitch + lift * max_turn))
        if tilted != pitch or tilted == 0.0:
            cp = math.cos(tilted)
            sp = math.sin(tilted)
        pitch = tilted
    speed = min(
        world.max_speed, max(world.min_speed, agent.speed + faster * world.max_speed_change)
    )
    px = agent.px + speed * cp * cy
    py = agent.py + speed * cp * sy
    pz = agent.pz + speed * sp
    return Agent(px, py, pz, yaw, pitch, cy, sy, cp, sp, speed, agent.score)


@njit(inline="always")
def settle(
    agent: Agent, e: int, env: Scene, world: KernelWorld, met_agent: bool = False
) -> tuple[Agent, int]:
    """End the episode of an agent that has just moved, if it ends: a collision (with
    the obstacles where they are at this step) costs the collision penalty; else
    meeting another agent (``met_agent``: a team's, decided by the caller from
    everyone's moved positions) costs it too; else reaching the goal earns the goal
    reward. Returns ``(agent, ended)``: COLLISION, AGENT_COLLISION, GOAL or RUNNING."""
    score = agent.score
    ended = RUNNING
    if collided(
        agent.px,
        agent.py,
        agent.pz,
        e,
        env.obstacle_centers,
        env.obstacle_radii,
        env.obstacle_count,
        world.agent_radius,
    ):
        score -= world.collision_penalty
        ended = COLLISION
    elif met_agent:
        score -= world.collision_penalty
        ended = AGENT_COLLISION
    elif reached(agent.px, agent.py, agent.pz, e, env.goal, world.goal_radius):
        score += world.goal_reward
        ended = GOAL
    moved = Agent(
        agent.px,
        agent.py,
        agent.pz,
        agent.yaw,
        agent.pitch,
        agent.cy,
        agent.sy,
        agent.cp,
        agent.sp,
        agent.speed,
        score,
    )
    return moved, ended


@njit(inline="always")
def act(
    three: bool,
    agent: Agent,
    turn: float,
    lift: float,
    faster: float,
    e: int,
    env: Scene,
    world: KernelWorld,
) -> tuple[Agent, int]:
    """:func:`move`, then :func:`settle`: one agent alone in its world.

    Returns ``(agent, ended)``, ``ended`` being COLLISION, GOAL or RUNNING (a timeout
    is the caller's: it counts the steps). The step loop and the single agent
    (:mod:`fuzzyevo.world.agent`) both step with this; a team's loop moves all its
    agents first, then settles each (:mod:`fuzzyevo.world.team`)."""
    return settle(move(three, agent, turn, lift, faster, world), e, env, world)


@njit(inline="always")
def scene_at(env: EnvArrays, moving: bool, step: int, centers: np.ndarray) -> Scene:
    """The environments at ``step``: the obstacles of ``env`` where they stand when
    none moves (the same arrays: static worlds are untouched), else moved to
    ``start + step * velocity`` (into ``centers``, shaped as ``env.obstacle_centers``)."""
    if moving:
        base = env.obstacle_centers
        velocity = env.obstacle_velocity
        for e in range(base.shape[0]):
            for j in range(env.obstacle_count[e]):
                for x in range(3):
                    centers[e, j, x] = base[e, j, x] + step * velocity[e, j, x]
    else:
        centers = env.obstacle_centers
    return Scene(
        env.goal,
        centers,
        env.obstacle_radii,
        env.obstacle_count,
        env.hazard_centers,
        env.hazard_radii,
        env.hazard_count,
    )
