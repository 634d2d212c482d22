"""The batch simulator: many (controller, environment) episodes in one numba call.

Each agent runs its whole episode inside the call: sense, evaluate its controller
(a fuzzy behavior hierarchy or a single ruleset, each agent with its own evolved
ruleset from one compiled pack), steer, move, score. Agents are independent, so
the call runs them in lockstep (:mod:`fuzzyevo.world.episode`, with the step's
pieces in :mod:`fuzzyevo.world.step`) and, when asked, spreads them over threads in
slices (whole episodes per thread: one dispatch per call, not per step).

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
* Registered sensors (:func:`~fuzzyevo.world.sensors.register_sensor`): computed
  after the built-in ones, in their columns after the built-in features; while any
  is registered the call runs a copy of the kernel compiled with them.
* Hierarchy: each composite's ruleset gives a DOA per child; a node's weight is the
  product of the DOAs on its path; the motor commands are the primitives' outputs
  fused by the tree's method (:mod:`fuzzyevo.world.fusion`; by default the Center of
  Sums of all primitives' scaled sets, weighted: paper, Eqs. 3 and 4). If no
  primitive contributes (every DOA zero, or no rule fired), the agent holds its
  course and speed (commands 0).
* Obstacles may move (``obstacle_velocity``): at step ``t`` an obstacle is at its
  centre plus ``t`` times its velocity, for that step's sensing and collision.
"""

from __future__ import annotations

import functools
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.compiled import CompiledPack
from fuzzyevo.fuzzy.rules import Implication
from fuzzyevo.world.control import Trace, TreeArrays
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.episode import env_arrays, user_kernels
from fuzzyevo.world.features import angle_bits, features, motors
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.sensors import user_sensors
from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL, TIMEOUT

OUTCOMES = ("timeout", "goal", "collision", "agent-collision")
assert OUTCOMES[TIMEOUT] == "timeout" and OUTCOMES[GOAL] == "goal"
assert OUTCOMES[COLLISION] == "collision" and OUTCOMES[AGENT_COLLISION] == "agent-collision"

__all__ = ["OUTCOMES", "SimulationResult", "TreeArrays", "simulate"]


@dataclass(frozen=True)
class SimulationResult:
    outcome: np.ndarray  # (agents,) TIMEOUT, GOAL or COLLISION
    steps: np.ndarray  # (agents,)
    fitness: np.ndarray  # (agents,)
    trajectories: np.ndarray | None  # (agents, max_steps + 1, 3), NaN after the end


def simulate(
    pack: CompiledPack,
    tree: TreeArrays,
    environments: EnvironmentBatch,
    params: WorldParams,
    agent_env: np.ndarray,
    agent_ruleset: np.ndarray,
    record: bool = False,
    parallel: bool = False,
    obstacle_velocity: np.ndarray | None = None,
) -> SimulationResult:
    """Run one episode per agent: agent ``a`` in environment ``agent_env[a]`` with its
    own ruleset ``agent_ruleset[a]`` (a pack index) wherever the tree says -1.
    ``obstacle_velocity[e, j]``: obstacle ``j`` of environment ``e`` moves by this
    much per step (shaped as ``environments.obstacle_centers``; default: static).
    (:func:`fuzzyevo.world.recording.record_episodes` records why, too.)"""
    result, trace = run_kernel(
        pack,
        tree,
        environments,
        params,
        agent_env,
        agent_ruleset,
        3 if record else 0,
        parallel,
        obstacle_velocity=obstacle_velocity,
    )
    return SimulationResult(*result, trace.path if record else None)


def kernel_inputs(
    pack: CompiledPack,
    tree: TreeArrays,
    environments: EnvironmentBatch,
    params: WorldParams,
    agent_env: np.ndarray,
    agent_ruleset: np.ndarray,
    obstacle_velocity: np.ndarray | None = None,
) -> tuple:
    """The kernel's first arguments, checked: ``(pack arrays, tree, angle bits, three,
    motors, environment arrays, world record, agent_env, agent_ruleset)``."""
    dims = environments.dims
    sensed = features(dims)
    if pack.schema.input_names[: len(sensed)] != sensed:
        raise FuzzyevoError(
            "the pack's first inputs are not the simulator's features for "
            f"{dims}D; build rulesets over the task's schema"
        )
    # inputs after the sensed ones are priorities that the tree fills (no angles)
    angles = (*angle_bits(dims), *(0,) * (len(pack.schema.input_names) - len(sensed)))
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
    if n % params.agents:
        raise FuzzyevoError(
            f"{n} agents are not whole teams of {params.agents} (world parameter agents)"
        )
    if params.agents > 1:
        check_shared_worlds(environments, agent_env, params.agents)
    return (
        pack.arrays,
        tree,
        np.array(angles, np.int64),
        dims == 3,
        n_motor,
        env_arrays(environments, obstacle_velocity),
        params.kernel_record(),
        agent_env,
        agent_ruleset,
    )


def check_shared_worlds(environments: EnvironmentBatch, agent_env: np.ndarray, k: int) -> None:
    """Refuse teams (``k`` consecutive agents) whose agents' environments differ in
    their obstacles or hazards: a team shares one world (docs/multi-agent/model.md)."""
    rows = agent_env.reshape(-1, k)
    first = rows[:, :1]
    for name in ("obstacle_count", "obstacle_centers", "obstacle_radii"):
        shared = getattr(environments, name)
        if not (shared[rows] == shared[first]).all():
            break
    else:
        for name in ("hazard_count", "hazard_centers", "hazard_radii"):
            shared = getattr(environments, name)
            if not (shared[rows] == shared[first]).all():
                break
        else:
            return
    raise FuzzyevoError(
        f"a team of {k} agents shares one world, but its agents' environments differ in "
        "their obstacles or hazards (team-major order: world.teams)"
    )


def run_kernel(
    pack: CompiledPack,
    tree: TreeArrays,
    environments: EnvironmentBatch,
    params: WorldParams,
    agent_env: np.ndarray,
    agent_ruleset: np.ndarray,
    columns: int,
    parallel: bool,
    why: bool = False,
    rule_strengths: bool = False,
    obstacle_velocity: np.ndarray | None = None,
    kernel: Any = None,
) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], Trace]:
    """``((outcome, steps, fitness), trace)``; ``columns``: 0 (no path recorded), 3
    (positions) or 6 (positions, yaw, pitch and speed) per agent and step; ``why``:
    the commands, the primitives' shares and commands too, and ``rule_strengths``
    every evaluated rule's firing strength (:class:`~fuzzyevo.world.control.Trace`).
    ``kernel``: another compiled copy of the step loop to run (``bench --breakdown``'s;
    default: the loop with the registered sensors)."""
    inputs = kernel_inputs(
        pack, tree, environments, params, agent_env, agent_ruleset, obstacle_velocity
    )
    n = len(inputs[7])
    outcome = np.zeros(n, np.int64)
    steps = np.zeros(n, np.int64)
    fitness = np.zeros(n)
    width = params.max_steps + 1
    n_motor = inputs[4]
    n_nodes = len(tree.node_ruleset)
    n_prim = int(np.sum(tree.node_composite == 0))
    counts = np.diff(pack.arrays.rule_start)
    most = int(counts.max()) if len(counts) else 0

    def nans(shape: tuple[int, ...], wanted: bool) -> np.ndarray:
        return np.full(shape, np.nan) if wanted else np.zeros((1,) * len(shape))

    trace = Trace(
        columns,
        np.zeros((n if columns else 1, width, max(columns, 3))),
        why,
        nans((n, width, n_motor), why),
        nans((n, width, n_prim), why),
        nans((n, width, n_prim, n_motor), why),
        rule_strengths,
        nans((n, width, n_nodes, most), rule_strengths),
    )
    args = (*inputs, trace, outcome, steps, fitness)
    run_range = user_kernels(user_sensors()) if kernel is None else kernel
    threads = nb.get_num_threads() if parallel else 1
    if threads > 1 and n > params.agents:
        run_threaded(run_range, args, n, threads, params.agents)
    elif n:
        run_range(*args, 0, n)
    return (outcome, steps, fitness), trace


def run_threaded(
    run_range: Any, args: tuple[Any, ...], n: int, threads: int, team: int = 1
) -> None:
    """``run_range`` over ``4 * threads`` slices of the ``n`` agents (at most ``n``),
    on ``threads`` Python threads (the kernel releases the GIL); a slice holds whole
    teams of ``team`` agents. Four slices a thread even out slices whose episodes end
    sooner; each agent's numbers do not depend on its slice, so the results are those
    of one call over all of them."""
    teams = n // team
    chunks = min(teams, 4 * threads)
    bounds = [(c * teams // chunks * team, (c + 1) * teams // chunks * team) for c in range(chunks)]
    for _ in _pool(threads).map(lambda b: run_range(*args, *b), bounds):
        pass


@functools.cache
def _pool(threads: int) -> ThreadPoolExecutor:
    """One pool per thread count, kept for the process (the kernel runs often)."""
    return ThreadPoolExecutor(threads, thread_name_prefix="fuzzyevo-kernel")


# A forked child inherits the pools but not their threads, and an inherited pool never
# starts new ones: its first call would wait for ever. The child makes its own.
os.register_at_fork(after_in_child=_pool.cache_clear)
