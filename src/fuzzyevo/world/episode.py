"""The step loop: many agents in lockstep, one numba call.

Every step, the obstacles are placed where they are at that step
(:func:`~fuzzyevo.world.step.scene_at`; static worlds keep their arrays), each agent
still running observes (:data:`observe`: the built-in sensors,
:func:`~fuzzyevo.world.step.sense`, and in the copies :func:`user_kernels` compiles
also the sensors registered in :mod:`fuzzyevo.world.sensors`: :func:`observing`) and
is scored; then the controller tree is
evaluated for all of them at once (:func:`~fuzzyevo.world.control.control_block`,
which fuses the primitives' outputs by the tree's method,
:mod:`fuzzyevo.world.fusion`); then each agent acts on its fused commands
(:func:`~fuzzyevo.world.step.act`), is scored, and leaves the batch when its episode
ends. The recording (:mod:`fuzzyevo.world.recording`) is an option of this loop
(a :class:`~fuzzyevo.world.control.Trace`), and the single agent
(:mod:`fuzzyevo.world.agent`) steps with the same :func:`observe` and ``act``.

Each agent's numbers are computed exactly as one agent alone would compute them (the
same operations, in the same order), so batches, blocks and threads change nothing:
the tests hold the loop to the plain-Python reference simulator and the results of
whole grids to committed digests.
"""

from __future__ import annotations

import functools
import math
import types
from collections.abc import Callable
from typing import Any, NamedTuple

import numba as nb
import numpy as np

from fuzzyevo.fuzzy.blocks import BlockScratch, make_block_scratch
from fuzzyevo.fuzzy.compiled import PackArrays
from fuzzyevo.jit import njit
from fuzzyevo.world import sensors
from fuzzyevo.world.control import (
    Trace,
    TreeArrays,
    TreePlan,
    angle_reads,
    control_block,
    plan_tree,
)
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.fusion import fuse_command
from fuzzyevo.world.params import KernelWorld
from fuzzyevo.world.step import (
    GOAL,
    RUNNING,
    TIMEOUT,
    Agent,
    EnvArrays,
    act,
    add_step_reward,
    empty_agents,
    load,
    move,
    scene_at,
    sense,
    settle,
    store,
)
from fuzzyevo.world.team import (
    GONE,
    PRESENT_RUNNING,
    PRESENT_STOPPED,
    met_agent,
    sense_alone,
    sense_team,
)

__all__ = ["EnvArrays", "TreeArrays", "env_arrays", "run_range", "user_kernels"]


def env_arrays(batch: EnvironmentBatch, obstacle_velocity: np.ndarray | None = None) -> EnvArrays:
    """The kernel's arrays of ``batch``; ``obstacle_velocity[e, j]`` (shaped as the
    obstacle centres): each obstacle's displacement per step (default: none moves)."""
    if obstacle_velocity is None:
        velocity = np.zeros_like(batch.obstacle_centers)
    else:
        velocity = np.ascontiguousarray(obstacle_velocity, dtype=np.float64)
        if velocity.shape != batch.obstacle_centers.shape or not np.isfinite(velocity).all():
            raise ValueError(
                f"obstacle_velocity must be finite, shaped {batch.obstacle_centers.shape}"
            )
    return EnvArrays(
        batch.start,
        batch.heading,
        batch.goal,
        batch.obstacle_centers,
        batch.obstacle_radii,
        batch.obstacle_count,
        batch.hazard_centers,
        batch.hazard_radii,
        batch.hazard_count,
        velocity,
    )


@njit(inline="always")
def start_pose(env: EnvArrays, e: int, three: bool, world: KernelWorld) -> Agent:
    """An agent at environment ``e``'s start, at the initial speed, score 0 (the step
    loop's and one agent's)."""
    yaw = env.heading[e, 0]
    pitch = env.heading[e, 1] if three else 0.0
    return Agent(
        env.start[e, 0],
        env.start[e, 1],
        env.start[e, 2],
        yaw,
        pitch,
        math.cos(yaw),
        math.sin(yaw),
        math.cos(pitch),
        math.sin(pitch),
        world.initial_speed,
        0.0,
    )


#: Every sensor, built-in then registered, into ``state`` (the agent's row), returning
#: (goal distance, runaway strength), which the score's step term reads; called as
#: ``observe(state, three, agent, e, env, world, wanted)``. In the cached kernels the
#: built-in sensors alone: :func:`~fuzzyevo.world.step.sense` itself, not a wrapper
#: around it (numba counts a reference to each array of the environments' record at
#: every inlined call that takes the record, per agent per step: a wrapper cost the
#: loop a fifth of its speed, measured). :func:`user_kernels` compiles copies that bind
#: this name to :func:`observing`, which calls the registered sensors too.
observe = sense


@njit(inline="always")
def trace_path(trace: Trace, a: int, t: int, agent: Agent) -> None:
    """The agent's position (and heading and speed) after ``t`` steps, if recorded."""
    if trace.path_columns > 0:
        trace.path[a, t, 0] = agent.px
        trace.path[a, t, 1] = agent.py
        trace.path[a, t, 2] = agent.pz
        if trace.path_columns > 3:
            trace.path[a, t, 3] = agent.yaw
            trace.path[a, t, 4] = agent.pitch
            trace.path[a, t, 5] = agent.speed


@njit(inline="always")
def trace_why(
    trace: Trace,
    a: int,
    t: int,
    tree: TreeArrays,
    plan: TreePlan,
    weight: np.ndarray,
    turn: float,
    lift: float,
    faster: float,
    three: bool,
) -> None:
    """The commands agent ``a`` acts on at step ``t`` and its primitives' shares."""
    n_motor = trace.commands.shape[2]
    trace.commands[a, t, 0] = turn
    if three:
        trace.commands[a, t, 1] = lift
    trace.commands[a, t, n_motor - 1] = faster
    total = 0.0
    for k in range(weight.shape[0]):
        if tree.node_composite[k] == 0:
            total += weight[k]
    for k in range(weight.shape[0]):
        if tree.node_composite[k] == 0:
            share = weight[k] / total if total > 0.0 else 0.0
            trace.shares[a, t, plan.primitive_of[k]] = share


@njit(inline="always")
def fused(
    tree: TreeArrays, num: np.ndarray, den: np.ndarray, i: int, three: bool, n_motor: int
) -> tuple[float, float, float]:
    """The motor commands (turn, lift (3D; else 0), faster) of agent ``i``'s fusion
    accumulators (``num[i]``, ``den[i]``), by the tree's method."""
    turn = fuse_command(tree.fusion, num[i, 0], den[i, 0])
    lift = fuse_command(tree.fusion, num[i, 1], den[i, 1]) if three else 0.0
    faster = fuse_command(tree.fusion, num[i, n_motor - 1], den[i, n_motor - 1])
    return turn, lift, faster


class LoopScratch(NamedTuple):
    """The step loop's working arrays for ``n`` agents (:func:`run_range` allocates
    them; :func:`step_episodes` only reads and writes them)."""

    agents: np.ndarray  # world.step.Agents: agent i's state
    states: np.ndarray  # (n, columns): agent i's sensed features
    wanted: np.ndarray  # (n,): the relative angles agent i's rulesets read (bits)
    weight: np.ndarray  # (n, nodes): each node's weight for agent i
    motor_num: np.ndarray  # (n, motors): the fusion's accumulators
    motor_den: np.ndarray
    motor_best: np.ndarray
    no_doas: np.ndarray  # (1, 0): the root's DOAs are never given here
    active: np.ndarray  # the agents still running, first n_active of them
    rows: np.ndarray  # a node's block of agents
    stack: np.ndarray  # the rules' expression stack
    centers: np.ndarray  # where the obstacles are at this step (if any moves)
    presence: np.ndarray  # (n,): agent i running, stopped or gone (world.team)
    met: np.ndarray  # (n,): agent i met another agent of its team this step


@njit()
def any_moving(env: EnvArrays) -> bool:
    """Whether any obstacle of ``env`` moves. A function of its own, not a loop in
    :func:`run_range`: there numba's type inference first sees the flag as the literal
    ``False`` and compiled :func:`step_episodes` a second time for it (20 s of a cold
    start, measured)."""
    for e in range(env.obstacle_velocity.shape[0]):
        for j in range(env.obstacle_count[e]):
            for x in range(3):
                if env.obstacle_velocity[e, j, x] != 0.0:
                    return True
    return False


# nogil: the simulator spreads the agents over Python threads, each calling this on
# a slice (run_threaded), which replaced a numba parallel loop over the slices whose
# compilation took a third of a cold start
@njit(nogil=True)
def run_range(
    p: PackArrays,
    tree: TreeArrays,
    angle_bit: np.ndarray,
    three: bool,
    n_motor: int,
    env: EnvArrays,
    world: KernelWorld,
    agent_env: np.ndarray,
    agent_ruleset: np.ndarray,
    trace: Trace,
    outcome: np.ndarray,
    steps_taken: np.ndarray,
    fitness: np.ndarray,
    lo: int,
    hi: int,
) -> None:
    """The episodes of agents ``lo:hi``, in lockstep. ``angle_bit[c]``: the relative
    angles feature column ``c`` is made of (features.angle_bits). ``trace``: what to
    record beyond the outcome, steps and fitness (:class:`~fuzzyevo.world.control.Trace`).
    This allocates; :func:`step_episodes` steps."""
    n = hi - lo
    n_nodes = tree.node_ruleset.shape[0]
    moving = any_moving(env)
    scratch = LoopScratch(
        empty_agents(n),
        np.zeros((n, p.col_low.shape[0])),
        np.empty(n, np.int64),
        np.zeros((n, n_nodes)),
        np.zeros((n, n_motor)),
        np.zeros((n, n_motor)),
        np.zeros((n, n_motor)),
        np.zeros((1, 0)),
        np.empty(n, np.int64),
        np.empty(n, np.int64),
        np.zeros(max(p.stack_size[0], 1)),
        np.empty_like(env.obstacle_centers) if moving else env.obstacle_centers,
        np.empty(n, np.int64),
        np.zeros(n, np.bool_),
    )
    # The angles each agent's rulesets can read: its own ruleset's and, if the tree
    # has fixed rulesets, theirs; sensing leaves the others out.
    reads, fixed_reads, own_read = angle_reads(
        p, tree.node_ruleset, tree.node_priority_ruleset, angle_bit
    )
    for i in range(n):
        scratch.wanted[i] = fixed_reads | (reads[agent_ruleset[lo + i]] if own_read else 0)
    step_episodes(
        p,
        tree,
        plan_tree(tree),
        three,
        n_motor,
        env,
        moving,
        world,
        agent_env,
        agent_ruleset,
        trace,
        outcome,
        steps_taken,
        fitness,
        lo,
        n,
        scratch,
        make_block_scratch(p),
    )


# Compiled without numba's reference counting (it allocates nothing: run_range
# does): the counts of the arrays in the records the inlined step pieces take were
# about a third of the loop's time (measured with perf: NRT_incref and NRT_decref).
@njit(_nrt=False)
def step_episodes(
    p: PackArrays,
    tree: TreeArrays,
    plan: TreePlan,
    three: bool,
    n_motor: int,
    env: EnvArrays,
    moving: bool,
    world: KernelWorld,
    agent_env: np.ndarray,
    agent_ruleset: np.ndarray,
    trace: Trace,
    outcome: np.ndarray,
    steps_taken: np.ndarray,
    fitness: np.ndarray,
    lo: int,
    n: int,
    scratch: LoopScratch,
    w: BlockScratch,
) -> None:
    """The step loop of :func:`run_range` over its ``n`` agents, in ``scratch``."""
    max_steps = int(world.max_steps)
    agents = scratch.agents
    states = scratch.states
    wanted = scratch.wanted
    weight = scratch.weight
    motor_num = scratch.motor_num
    motor_den = scratch.motor_den
    active = scratch.active
    record_path = trace.path_columns > 0
    record_why = trace.why
    presence = scratch.presence
    team = world.agents > 1.0
    for i in range(n):
        a = lo + i
        e = agent_env[a]
        agent = start_pose(env, e, three, world)
        store(agents, i, agent)
        outcome[a] = TIMEOUT
        steps_taken[a] = max_steps
        active[i] = i
        presence[i] = PRESENT_RUNNING
        if not team:  # alone: the team features never change, so they are written once
            sense_alone(states[i], three)
        if record_path:
            trace.path[a, :, :] = np.nan
            trace_path(trace, a, 0, agent)
    n_active = n
    for step in range(max_steps):
        if n_active == 0:
            break
        scene = scene_at(env, moving, step, scratch.centers)
        # --- sense and score the state before acting
        for q in range(n_active):
            i = active[q]
            agent = load(agents, i)
            distance, strength = observe(
                states[i], three, agent, agent_env[lo + i], scene, world, wanted[i]
            )
            if team:
                sense_team(states[i], three, agent, i, agents, presence, world, wanted[i])
            agents[i].score = add_step_reward(agent.score, distance, strength, world)
        # --- the controller, fused into motor commands
        control_block(
            p,
            tree,
            plan,
            active,
            n_active,
            agent_ruleset,
            lo,
            states,
            scratch.no_doas,
            weight,
            motor_num,
            motor_den,
            scratch.motor_best,
            scratch.rows,
            w,
            trace,
            step,
            scratch.stack,
        )
        # --- act, then end the episodes that end
        still = 0
        if team:
            # a team moves first, then everyone's moved position decides who met whom
            for q in range(n_active):
                i = active[q]
                turn, lift, faster = fused(tree, motor_num, motor_den, i, three, n_motor)
                if record_why:
                    trace_why(trace, lo + i, step, tree, plan, weight[i], turn, lift, faster, three)
                store(agents, i, move(three, load(agents, i), turn, lift, faster, world))
            for q in range(n_active):
                i = active[q]
                scratch.met[i] = met_agent(i, agents, presence, world)
            for q in range(n_active):
                i = active[q]
                a = lo + i
                agent, ended = settle(load(agents, i), agent_env[a], scene, world, scratch.met[i])
                store(agents, i, agent)
                if record_path:
                    trace_path(trace, a, step + 1, agent)
                if ended != RUNNING:
                    outcome[a] = ended
                    steps_taken[a] = step + 1
                    presence[i] = GONE if ended == GOAL else PRESENT_STOPPED
                else:
                    active[still] = i
                    still += 1
            n_active = still
            continue
        for q in range(n_active):
            i = active[q]
            a = lo + i
            turn, lift, faster = fused(tree, motor_num, motor_den, i, three, n_motor)
            if record_why:
                trace_why(trace, a, step, tree, plan, weight[i], turn, lift, faster, three)
            agent, ended = act(
                three, load(agents, i), turn, lift, faster, agent_env[a], scene, world
            )
            store(agents, i, agent)
            if record_path:
                trace_path(trace, a, step + 1, agent)
            if ended != RUNNING:
                outcome[a] = ended
                steps_taken[a] = step + 1
            else:
                active[still] = i
                still += 1
        n_active = still
    for i in range(n):
        fitness[lo + i] = agents[i].score


_ARGUMENTS = "three, agent, e, env, world"


def observing(user: tuple[sensors.Sensor, ...]) -> Callable[..., Any]:
    """:data:`observe` with the registered sensors ``user``: one inlined function that
    senses the built-in features, then calls every registered sensor's ``compute``
    with its first column in each dims (the columns are constants of the generated
    source)."""
    scope: dict[str, Any] = {"sense": sense}
    lines = [
        f"def observe(state, {_ARGUMENTS}, wanted):",
        f"    distance, strength = sense(state, {_ARGUMENTS}, wanted)",
    ]
    for k, sensor in enumerate(user):
        scope[f"compute{k}"] = sensor.compute
        for dims, test in ((3, "three"), (2, "not three")):
            if dims in sensor.features:
                first = sensors.column(dims, sensor.features[dims][0].name)
                lines += [f"    if {test}:", f"        compute{k}(state, {first}, {_ARGUMENTS})"]
    lines.append("    return distance, strength")
    exec(compile("\n".join(lines), "<fuzzyevo registered sensors>", "exec"), scope)
    return nb.njit(inline="always", error_model="numpy")(scope["observe"])


def _rebound(kernel: Any, **names: Any) -> Any:
    """A copy of a kernel whose global ``names`` are bound to other functions, compiled
    when first called and not cached on disk (numba cannot key a cache on them)."""
    py = kernel.py_func
    function = types.FunctionType(
        py.__code__, {**py.__globals__, **names}, py.__name__, py.__defaults__, py.__closure__
    )
    function.__doc__ = py.__doc__
    options = {k: v for k, v in kernel.targetoptions.items() if k != "nopython"}
    return nb.njit(**options)(function)


@functools.cache
def user_kernels(user: tuple[sensors.Sensor, ...]) -> Any:
    """:func:`run_range` computing the registered sensors ``user`` too: the default
    kernel when there are none, else a copy made once per set."""
    if not user:
        return run_range
    return _rebound(run_range, step_episodes=_rebound(step_episodes, observe=observing(user)))
