"""The batch simulator: many (controller, environment) episodes in one numba call.

Each agent runs its whole episode inside the call: sense, evaluate its controller
(a fuzzy behavior hierarchy or a single ruleset, each agent with its own evolved
ruleset from one compiled pack), steer, move, score. Agents are independent, so
the call loops over agents and, when asked, spreads them over threads in chunks
(whole episodes per thread: one parallel region per call, not per step).

Model (all parameters in :class:`~fuzzyevo.world.params.WorldParams`):

* Heading: 2D yaw; 3D yaw and pitch (pitch clamped to [-pi/2, pi/2]; the agent's
  frame stays orthonormal at the poles). Forward ``f``, left ``l`` (horizontal),
  up ``u = f x l``.
* A relative direction of a vector ``d``: azimuth ``theta = atan2(d.l, d.f)``,
  normalized ``-theta / pi`` (left negative); elevation
  ``phi = atan2(d.u, |(d.f, d.l)|)``, normalized ``phi / (pi / 2)``. Absolute
  angles are ``|theta| / pi``, ``|phi| / (pi / 2)`` and, for the larger of the two,
  ``max(|theta|, |phi|) / pi``.
* COLLISIONAVOIDANCE: the first obstacle (inflated by the agent's radius and the
  sensing margin) that the ray along the heading meets (already within the margin
  and heading closer: time 0); time-till-collision = distance / speed /
  collision_horizon, capped at 1; its direction is that of the obstacle's centre.
  Nothing within the horizon: time 1 (DISTANT), direction 0.
* GOALSEEK: the goal's direction; goal-arrival-time = distance / speed /
  arrival_horizon, capped at 1.
* RUNAWAY: the force ``sum (1 - d/r) (p - h) / d`` over hazards ``h`` closer than
  their radius ``r``; runaway-strength = min(|force|, 1), runaway-dir its direction.
* A step: steering commands in [-1, 1] turn by ``-steer * max_turn`` in yaw
  (LEFT is negative) and ``+steer * max_turn`` in pitch (UP is positive); the speed
  changes by ``steer-speed * max_speed_change`` and is clamped; the agent moves one
  step at the new speed along the new heading.
* Fitness per step, for the state the agent is in before it acts:
  ``- distance_weight * min(goal distance / distance_cap, 1)
  - runaway_weight * runaway-strength``; after moving, a collision (the agent meets
  an obstacle) ends the episode with ``- collision_penalty``, else reaching the goal
  ends it with ``+ goal_reward``; after ``max_steps`` steps it is a timeout.
* Hierarchy: each composite's ruleset gives a DOA per child; a node's weight is the
  product of the DOAs on its path; the motor commands are the Center of Sums of
  all primitives' scaled sets, weighted (paper, Eqs. 3 and 4). If no primitive
  contributes (every DOA zero, or no rule fired), the agent holds its course and
  speed (commands 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numba as nb
import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.compiled import (
    CompiledPack,
    PackArrays,
    Scratch,
    accumulate,
    make_scratch,
)
from fuzzyevo.fuzzy.rules import Implication
from fuzzyevo.jit import njit
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.features import features, motors
from fuzzyevo.world.params import WorldParams

# Positions in WorldParams.kernel_array().
(
    P_AGENT_RADIUS,
    P_MIN_SPEED,
    P_MAX_SPEED,
    P_INITIAL_SPEED,
    P_MAX_TURN,
    P_MAX_SPEED_CHANGE,
    P_MAX_STEPS,
    P_COLLISION_HORIZON,
    P_ARRIVAL_HORIZON,
    P_GOAL_REWARD,
    P_COLLISION_PENALTY,
    P_DISTANCE_WEIGHT,
    P_RUNAWAY_WEIGHT,
    P_DISTANCE_CAP,
    P_GOAL_RADIUS,
    P_SENSING_MARGIN,
) = range(16)

TIMEOUT, GOAL, COLLISION = 0, 1, 2
OUTCOMES = ("timeout", "goal", "collision")

TINY_SPEED = 1e-9


class TreeArrays(NamedTuple):
    """A controller as a tree of behaviors, in pre-order (parents before children).

    node_ruleset: the pack index of the node's ruleset; -1 means the agent's own
        evolved ruleset (``agent_ruleset[a]``).
    node_composite: 1 for a composite (its outputs are its children's DOAs).
    node_parent: the parent node, -1 for the root.
    node_doa_output: the parent's output that gives this node's DOA (-1 for the root).
    node_priority_output / node_priority_column: for a primitive, the output that is
        its dynamic priority and the state column it fills (-1: none).
    needs_priorities: 1 if some composite reads priorities (the Small abstraction),
        so every primitive runs before the composites.
    """

    node_ruleset: np.ndarray
    node_composite: np.ndarray
    node_parent: np.ndarray
    node_doa_output: np.ndarray
    node_priority_output: np.ndarray
    node_priority_column: np.ndarray
    needs_priorities: int


class EnvArrays(NamedTuple):
    """An :class:`~fuzzyevo.world.environments.EnvironmentBatch` as the kernel takes it."""

    start: np.ndarray
    heading: np.ndarray
    goal: np.ndarray
    obstacle_centers: np.ndarray
    obstacle_radii: np.ndarray
    obstacle_count: np.ndarray
    hazard_centers: np.ndarray
    hazard_radii: np.ndarray
    hazard_count: np.ndarray

    @classmethod
    def of(cls, batch: EnvironmentBatch) -> EnvArrays:
        return cls(
            batch.start,
            batch.heading,
            batch.goal,
            batch.obstacle_centers,
            batch.obstacle_radii,
            batch.obstacle_count,
            batch.hazard_centers,
            batch.hazard_radii,
            batch.hazard_count,
        )


@dataclass(frozen=True)
class SimulationResult:
    outcome: np.ndarray  # (agents,) TIMEOUT, GOAL or COLLISION
    steps: np.ndarray  # (agents,)
    fitness: np.ndarray  # (agents,)
    trajectories: np.ndarray | None  # (agents, max_steps + 1, 3), NaN after the end


@njit(inline="always")
def _wrap(angle: float) -> float:
    """Into (-pi, pi]: straight behind is +pi, whichever way the agent turned there."""
    while angle > math.pi:
        angle -= 2.0 * math.pi
    while angle <= -math.pi:
        angle += 2.0 * math.pi
    return angle


@njit(inline="always")
def _relative(
    dx: float, dy: float, dz: float, yaw: float, pitch: float, three: bool
) -> tuple[float, float]:
    """Normalized (azimuth, elevation) of a world vector in the agent's frame."""
    if not three:
        if dx == 0.0 and dy == 0.0:
            return 0.0, 0.0
        return -_wrap(math.atan2(dy, dx) - yaw) / math.pi, 0.0
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    df = dx * cp * cy + dy * cp * sy + dz * sp
    dl = -dx * sy + dy * cy
    du = -dx * sp * cy - dy * sp * sy + dz * cp
    horizontal = math.sqrt(df * df + dl * dl)
    if horizontal == 0.0 and du == 0.0:
        return 0.0, 0.0
    theta = math.atan2(dl, df) if horizontal > 0.0 else 0.0
    return -theta / math.pi, math.atan2(du, horizontal) / (0.5 * math.pi)


@njit(inline="always")
def _sense(
    state: np.ndarray,
    three: bool,
    px: float,
    py: float,
    pz: float,
    yaw: float,
    pitch: float,
    speed: float,
    e: int,
    obstacle_centers: np.ndarray,
    obstacle_radii: np.ndarray,
    obstacle_count: np.ndarray,
    hazard_centers: np.ndarray,
    hazard_radii: np.ndarray,
    hazard_count: np.ndarray,
    goal: np.ndarray,
    params: np.ndarray,
) -> tuple[float, float]:
    """Write the sensed features into ``state``; returns (goal distance, runaway strength)."""
    fx = math.cos(pitch) * math.cos(yaw)
    fy = math.cos(pitch) * math.sin(yaw)
    fz = math.sin(pitch)
    moving = max(speed, TINY_SPEED)
    # collision along the heading
    inflation = params[P_AGENT_RADIUS] + params[P_SENSING_MARGIN]
    best = math.inf
    best_j = -1
    for j in range(obstacle_count[e]):
        cx = obstacle_centers[e, j, 0] - px
        cy = obstacle_centers[e, j, 1] - py
        cz = obstacle_centers[e, j, 2] - pz
        reach = obstacle_radii[e, j] + inflation
        c = cx * cx + cy * cy + cz * cz - reach * reach
        b = cx * fx + cy * fy + cz * fz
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
        steps = best / moving / params[P_COLLISION_HORIZON]
        if steps < 1.0:
            ttc = steps
            c_theta, c_phi = _relative(
                obstacle_centers[e, best_j, 0] - px,
                obstacle_centers[e, best_j, 1] - py,
                obstacle_centers[e, best_j, 2] - pz,
                yaw,
                pitch,
                three,
            )
    # goal
    gx = goal[e, 0] - px
    gy = goal[e, 1] - py
    gz = goal[e, 2] - pz
    distance = math.sqrt(gx * gx + gy * gy + gz * gz)
    g_theta, g_phi = _relative(gx, gy, gz, yaw, pitch, three)
    arrival = min(1.0, distance / moving / params[P_ARRIVAL_HORIZON])
    # runaway
    rx = 0.0
    ry = 0.0
    rz = 0.0
    for h in range(hazard_count[e]):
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
    if strength > 0.0:
        r_theta, r_phi = _relative(rx, ry, rz, yaw, pitch, three)
    if three:
        state[0] = c_theta
        state[1] = c_phi
        state[2] = ttc
        state[3] = g_theta
        state[4] = g_phi
        state[5] = arrival
        state[6] = r_theta
        state[7] = r_phi
        state[8] = strength
        state[9] = abs(c_theta)
        state[10] = abs(c_phi)
        state[11] = max(abs(c_theta), 0.5 * abs(c_phi))
        state[12] = abs(g_theta)
        state[13] = abs(g_phi)
        state[14] = max(abs(g_theta), 0.5 * abs(g_phi))
        state[15] = abs(r_theta)
        state[16] = abs(r_phi)
        state[17] = max(abs(r_theta), 0.5 * abs(r_phi))
    else:
        state[0] = c_theta
        state[1] = ttc
        state[2] = g_theta
        state[3] = arrival
        state[4] = r_theta
        state[5] = strength
        state[6] = abs(c_theta)
        state[7] = abs(g_theta)
        state[8] = abs(r_theta)
    return distance, strength


@njit(inline="always")
def _evaluate(
    p: PackArrays, s: int, state: np.ndarray, w: Scratch, num: np.ndarray, den: np.ndarray
) -> None:
    num[:] = 0.0
    den[:] = 0.0
    accumulate(p, s, state, 1.0, w, num, den)


@njit()
def _simulate_range(
    p: PackArrays,
    tree: TreeArrays,
    three: bool,
    n_motor: int,
    env: EnvArrays,
    params: np.ndarray,
    agent_env: np.ndarray,
    agent_ruleset: np.ndarray,
    record: bool,
    trajectories: np.ndarray,
    outcome: np.ndarray,
    steps_taken: np.ndarray,
    fitness: np.ndarray,
    lo: int,
    hi: int,
) -> None:
    start = env.start  # the arrays leave the tuple once, outside every loop
    heading = env.heading
    goal = env.goal
    obstacle_centers = env.obstacle_centers
    obstacle_radii = env.obstacle_radii
    obstacle_count = env.obstacle_count
    hazard_centers = env.hazard_centers
    hazard_radii = env.hazard_radii
    hazard_count = env.hazard_count
    n_outputs = p.fallback.shape[0]
    n_nodes = tree.node_ruleset.shape[0]
    w = make_scratch(p, n_outputs)
    state = np.zeros(p.col_low.shape[0])
    node_num = np.zeros((n_nodes, n_outputs))
    node_den = np.zeros((n_nodes, n_outputs))
    weight = np.zeros(n_nodes)
    evaluated = np.zeros(n_nodes, np.bool_)
    command = np.zeros(n_motor)
    motor_num = np.zeros(n_motor)
    motor_den = np.zeros(n_motor)
    node_ruleset = tree.node_ruleset
    node_composite = tree.node_composite
    node_parent = tree.node_parent
    node_doa_output = tree.node_doa_output
    node_priority_output = tree.node_priority_output
    node_priority_column = tree.node_priority_column
    fallback = p.fallback
    max_steps = int(params[P_MAX_STEPS])
    max_turn = params[P_MAX_TURN]
    min_speed = params[P_MIN_SPEED]
    max_speed = params[P_MAX_SPEED]
    speed_change = params[P_MAX_SPEED_CHANGE]
    goal_radius = params[P_GOAL_RADIUS]
    agent_radius = params[P_AGENT_RADIUS]
    distance_weight = params[P_DISTANCE_WEIGHT]
    runaway_weight = params[P_RUNAWAY_WEIGHT]
    distance_cap = params[P_DISTANCE_CAP]
    for a in range(lo, hi):
        e = agent_env[a]
        own = agent_ruleset[a]
        px, py, pz = start[e, 0], start[e, 1], start[e, 2]
        yaw, pitch = heading[e, 0], heading[e, 1]
        if not three:
            pitch = 0.0
        speed = params[P_INITIAL_SPEED]
        score = 0.0
        result = TIMEOUT
        taken = max_steps
        if record:
            trajectories[a, :, :] = np.nan
            trajectories[a, 0, 0] = px
            trajectories[a, 0, 1] = py
            trajectories[a, 0, 2] = pz
        for step in range(max_steps):
            distance, strength = _sense(
                state,
                three,
                px,
                py,
                pz,
                yaw,
                pitch,
                speed,
                e,
                obstacle_centers,
                obstacle_radii,
                obstacle_count,
                hazard_centers,
                hazard_radii,
                hazard_count,
                goal,
                params,
            )
            score -= distance_weight * min(distance / distance_cap, 1.0)
            score -= runaway_weight * strength
            # --- the controller
            evaluated[:] = False
            if tree.needs_priorities == 1:
                for k in range(n_nodes):
                    if node_composite[k] == 0:
                        s = node_ruleset[k] if node_ruleset[k] >= 0 else own
                        _evaluate(p, s, state, w, node_num[k], node_den[k])
                        evaluated[k] = True
                        o = node_priority_output[k]
                        if o >= 0:
                            d = node_den[k, o]
                            state[node_priority_column[k]] = (
                                node_num[k, o] / d if d > 0.0 else fallback[o]
                            )
            weight[:] = 0.0
            weight[0] = 1.0
            motor_num[:] = 0.0
            motor_den[:] = 0.0
            for k in range(n_nodes):
                wk = weight[k]
                if wk <= 0.0:
                    continue
                s = node_ruleset[k] if node_ruleset[k] >= 0 else own
                if node_composite[k] == 1:
                    _evaluate(p, s, state, w, node_num[k], node_den[k])
                    for j in range(k + 1, n_nodes):
                        if node_parent[j] == k:
                            o = node_doa_output[j]
                            d = node_den[k, o]
                            doa = node_num[k, o] / d if d > 0.0 else fallback[o]
                            weight[j] = wk * doa
                else:
                    if not evaluated[k]:
                        _evaluate(p, s, state, w, node_num[k], node_den[k])
                        evaluated[k] = True
                    for m in range(n_motor):
                        motor_num[m] += wk * node_num[k, m]
                        motor_den[m] += wk * node_den[k, m]
            for m in range(n_motor):
                command[m] = motor_num[m] / motor_den[m] if motor_den[m] > 0.0 else 0.0
            # --- act
            yaw = _wrap(yaw - command[0] * max_turn)
            if three:
                pitch = min(0.5 * math.pi, max(-0.5 * math.pi, pitch + command[1] * max_turn))
            speed = min(max_speed, max(min_speed, speed + command[n_motor - 1] * speed_change))
            cp = math.cos(pitch)
            px += speed * cp * math.cos(yaw)
            py += speed * cp * math.sin(yaw)
            pz += speed * math.sin(pitch)
            if record:
                trajectories[a, step + 1, 0] = px
                trajectories[a, step + 1, 1] = py
                trajectories[a, step + 1, 2] = pz
            hit = False
            for j in range(obstacle_count[e]):
                cx = obstacle_centers[e, j, 0] - px
                cy = obstacle_centers[e, j, 1] - py
                cz = obstacle_centers[e, j, 2] - pz
                reach = obstacle_radii[e, j] + agent_radius
                if cx * cx + cy * cy + cz * cz < reach * reach:
                    hit = True
                    break
            if hit:
                score -= params[P_COLLISION_PENALTY]
                result = COLLISION
                taken = step + 1
                break
            gx = goal[e, 0] - px
            gy = goal[e, 1] - py
            gz = goal[e, 2] - pz
            if gx * gx + gy * gy + gz * gz < goal_radius * goal_radius:
                score += params[P_GOAL_REWARD]
                result = GOAL
                taken = step + 1
                break
        outcome[a] = result
        steps_taken[a] = taken
        fitness[a] = score


@njit(parallel=True)
def _simulate_parallel(
    p: PackArrays,
    tree: TreeArrays,
    three: bool,
    n_motor: int,
    env: EnvArrays,
    params: np.ndarray,
    agent_env: np.ndarray,
    agent_ruleset: np.ndarray,
    record: bool,
    trajectories: np.ndarray,
    outcome: np.ndarray,
    steps_taken: np.ndarray,
    fitness: np.ndarray,
    chunks: int,
) -> None:
    n = agent_env.shape[0]
    for c in nb.prange(chunks):
        _simulate_range(
            p,
            tree,
            three,
            n_motor,
            env,
            params,
            agent_env,
            agent_ruleset,
            record,
            trajectories,
            outcome,
            steps_taken,
            fitness,
            c * n // chunks,
            (c + 1) * n // chunks,
        )


def simulate(
    pack: CompiledPack,
    tree: TreeArrays,
    environments: EnvironmentBatch,
    params: WorldParams,
    agent_env: np.ndarray,
    agent_ruleset: np.ndarray,
    record: bool = False,
    parallel: bool = False,
) -> SimulationResult:
    """Run one episode per agent: agent ``a`` in environment ``agent_env[a]`` with its
    own ruleset ``agent_ruleset[a]`` (a pack index) wherever the tree says -1."""
    dims = environments.dims
    if pack.schema.input_names != features(dims):
        raise FuzzyevoError(
            "the pack's inputs are not the simulator's features for "
            f"{dims}D; build rulesets over the task's schema"
        )
    n_motor = len(motors(dims))
    if pack.schema.output_names[:n_motor] != motors(dims):
        raise FuzzyevoError(f"the pack's first outputs must be {motors(dims)}")
    if pack.implication is not Implication.PRODUCT:
        raise FuzzyevoError("the simulator evaluates product implication only")
    agent_env = np.ascontiguousarray(agent_env, dtype=np.int64)
    agent_ruleset = np.ascontiguousarray(agent_ruleset, dtype=np.int64)
    n = len(agent_env)
    if agent_ruleset.shape != (n,):
        raise FuzzyevoError("agent_env and agent_ruleset must have the same length")
    if n and (agent_env.min() < 0 or agent_env.max() >= len(environments)):
        raise FuzzyevoError("an agent's environment index is out of range")
    if n and (agent_ruleset.min() < 0 or agent_ruleset.max() >= pack.size):
        raise FuzzyevoError("an agent's ruleset index is out of range")
    outcome = np.zeros(n, np.int64)
    steps = np.zeros(n, np.int64)
    fitness = np.zeros(n)
    trajectories = np.zeros((n if record else 1, params.max_steps + 1, 3))
    args = (
        pack.arrays,
        tree,
        dims == 3,
        n_motor,
        EnvArrays.of(environments),
        params.kernel_array(),
        agent_env,
        agent_ruleset,
        record,
        trajectories,
        outcome,
        steps,
        fitness,
    )
    threads = nb.get_num_threads() if parallel else 1
    if threads > 1 and n > 1:
        _simulate_parallel(*args, min(n, 4 * threads))
    elif n:
        _simulate_range(*args, 0, n)
    return SimulationResult(outcome, steps, fitness, trajectories if record else None)
