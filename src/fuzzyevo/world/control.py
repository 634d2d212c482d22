"""The controller: a tree of behaviors evaluated for a block of sensed agents, in the
one compiled place the step loop (:func:`~fuzzyevo.world.episode.run_range`), the
recording (an option of that loop) and the callers that take states one call at a
time (:func:`tree_commands`: a fuzzy controller as a policy, the action-abstracted
environment; :mod:`fuzzyevo.envs`) all use.

The tree is evaluated node by node, in pre-order, for all the agents at once: a
node's ruleset runs over the block of agents that give it a positive weight (the
composites give their children's weights, so a primitive whose DOA is zero for an
agent is not evaluated for it), with agents that share a ruleset in one block
(:func:`~fuzzyevo.fuzzy.blocks.block_sums`). When a composite reads the primitives'
dynamic priorities, the primitives' priority rules run first (the work list:
:func:`work_list`). The evaluated primitives' outputs are fused into motor commands
by the tree's fusion method (:mod:`fuzzyevo.world.fusion`). Each agent's numbers are
computed exactly as for that agent alone, so blocks change nothing.

``given`` replaces the root composite's rules: when it has columns, the root's
children get the weights ``given[i]`` (in pre-order), as if the root had output
those DOAs; this is the action-abstracted environment's action.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from fuzzyevo.fuzzy.blocks import BLOCK, BlockScratch, block_sums, make_block_scratch
from fuzzyevo.fuzzy.compiled import PackArrays
from fuzzyevo.fuzzy.kernels import conjunction_strength, program_strength
from fuzzyevo.jit import njit
from fuzzyevo.world.fusion import CENTER_OF_SUMS, fuse_add, fuse_command

__all__ = ["Trace", "TreeArrays", "TreePlan", "control_block", "tree_commands"]


class TreeArrays(NamedTuple):
    """A controller as a tree of behaviors, in pre-order (parents before children).

    node_ruleset: the pack index of the node's ruleset (for a primitive: the rules
        that give motor commands); -1 means the agent's own evolved ruleset
        (``agent_ruleset[a]``).
    node_composite: 1 for a composite (its outputs are its children's DOAs).
    node_parent: the parent node, -1 for the root.
    node_doa_output: the parent's output that gives this node's DOA (-1 for the root).
    node_priority_ruleset: for a primitive whose dynamic priority some composite
        reads, the pack index of its priority rules; -1 otherwise.
    node_priority_output / node_priority_column: that ruleset's output that is the
        priority, and the state column it fills.
    fusion: how the primitives' outputs become motor commands (a code of
        :data:`fuzzyevo.world.fusion.FUSIONS`; Center of Sums by default).
    fusion_cut: the threshold method's cut (0 for the other methods).
    """

    node_ruleset: np.ndarray
    node_composite: np.ndarray
    node_parent: np.ndarray
    node_doa_output: np.ndarray
    node_priority_ruleset: np.ndarray
    node_priority_output: np.ndarray
    node_priority_column: np.ndarray
    fusion: int = CENTER_OF_SUMS
    fusion_cut: float = 0.0


class TreePlan(NamedTuple):
    """What the evaluation of a tree needs beside it, computed once per call:
    ``item_node``, the work list (the nodes whose priority rules run first, then every
    node in pre-order), ``n_priority`` of the first kind, and ``primitive_of``, each
    node's index among the primitives (pre-order; -1 for a composite)."""

    item_node: np.ndarray
    n_priority: int
    primitive_of: np.ndarray


class Trace(NamedTuple):
    """What the step loop records beyond the outcome, steps and fitness, per agent
    ``a`` and step ``t`` (each array is (1, 1, ...) when not recorded).

    path: positions (3 columns) and with 6 columns also yaw, pitch and speed after
        ``t`` steps (NaN after the end); no columns recorded when ``path_columns`` is 0.
    why: also ``commands[a, t]`` (the fused commands the agent acted on),
        ``shares[a, t, g]`` (primitive ``g``'s weight over all primitives' weights, 0
        when they sum to 0) and ``own[a, t, g]`` (its own Center of Sums, NaN where it
        was not evaluated or none of its rules fired); the caller fills them with NaN.
    rules: also ``strengths[a, t, k, r]``, rule ``r`` of evaluated node ``k``.
    """

    path_columns: int
    path: np.ndarray
    why: bool
    commands: np.ndarray
    shares: np.ndarray
    own: np.ndarray
    rules: bool
    strengths: np.ndarray


@njit()
def no_trace(n_motor: int) -> Trace:
    """A :class:`Trace` that records nothing."""
    return Trace(
        0,
        np.zeros((1, 1, 3)),
        False,
        np.zeros((1, 1, n_motor)),
        np.zeros((1, 1, 1)),
        np.zeros((1, 1, 1, n_motor)),
        False,
        np.zeros((1, 1, 1, 1)),
    )


@njit()
def work_list(node_priority_ruleset: np.ndarray) -> tuple[np.ndarray, int]:
    """The controller's work list: the nodes whose priority rules run first (when some
    composite reads priorities), then every node in pre-order; and how many of the
    first kind there are."""
    n_nodes = node_priority_ruleset.shape[0]
    n_priority = 0
    for k in range(n_nodes):
        if node_priority_ruleset[k] >= 0:
            n_priority += 1
    item_node = np.empty(n_priority + n_nodes, np.int64)
    q = 0
    for k in range(n_nodes):
        if node_priority_ruleset[k] >= 0:
            item_node[q] = k
            q += 1
    for k in range(n_nodes):
        item_node[n_priority + k] = k
    return item_node, n_priority


@njit()
def plan_tree(tree: TreeArrays) -> TreePlan:
    item_node, n_priority = work_list(tree.node_priority_ruleset)
    n_nodes = tree.node_composite.shape[0]
    primitive_of = np.full(n_nodes, -1, np.int64)
    q = 0
    for k in range(n_nodes):
        if tree.node_composite[k] == 0:
            primitive_of[k] = q
            q += 1
    return TreePlan(item_node, n_priority, primitive_of)


@njit()
def angle_reads(
    p: PackArrays,
    node_ruleset: np.ndarray,
    node_priority_ruleset: np.ndarray,
    angle_bit: np.ndarray,
) -> tuple[np.ndarray, int, bool]:
    """The relative angles each ruleset of the pack reads (bits, features.angle_bits),
    those the tree's fixed rulesets read together, and whether some node reads the
    agent's own ruleset (whose angles then count too)."""
    n_rulesets = p.rule_start.shape[0] - 1
    reads = np.zeros(max(n_rulesets, 1), np.int64)
    for s in range(n_rulesets):
        for k in range(p.used_col_start[s], p.used_col_start[s + 1]):
            reads[s] |= angle_bit[p.used_cols[k]]
    fixed_reads = 0
    own_read = False
    for k in range(node_ruleset.shape[0]):
        if node_ruleset[k] >= 0:
            fixed_reads |= reads[node_ruleset[k]]
        else:
            own_read = True
        if node_priority_ruleset[k] >= 0:
            fixed_reads |= reads[node_priority_ruleset[k]]
    return reads, fixed_reads, own_read


@njit(inline="always")
def _trace_rules(
    p: PackArrays, s: int, t: int, w: BlockScratch, stack: np.ndarray, out: np.ndarray
) -> None:
    """The firing strength of each rule of ruleset ``s`` for the block's ``t``-th
    state (after :func:`block_sums`) into ``out``."""
    degree = w.degree[:, t]
    for r in range(p.rule_start[s], p.rule_start[s + 1]):
        if p.prog_start[r] == p.prog_start[r + 1]:
            value = conjunction_strength(p.flat_start[r], p.flat_start[r + 1], p.flat_vterm, degree)
        else:
            value = program_strength(
                p.prog_start[r], p.prog_start[r + 1], p.prog_op, p.prog_arg, degree, stack
            )
        out[r - p.rule_start[s]] = value


@njit(inline="always")
def control_block(
    p: PackArrays,
    tree: TreeArrays,
    plan: TreePlan,
    active: np.ndarray,
    n_active: int,
    agent_ruleset: np.ndarray,
    lo: int,
    states: np.ndarray,
    given: np.ndarray,
    weight: np.ndarray,
    motor_num: np.ndarray,
    motor_den: np.ndarray,
    motor_best: np.ndarray,
    rows: np.ndarray,
    w: BlockScratch,
    trace: Trace,
    step: int,
    stack: np.ndarray,
) -> None:
    """Evaluate the tree for the agents ``i = active[q]``, ``q < n_active``, in the
    sensed states ``states[i]`` (priority columns are written into them): each node's
    weight into ``weight[i]`` and the fusion's accumulators into ``motor_num[i]``,
    ``motor_den[i]`` and ``motor_best[i]`` (commands:
    :func:`~fuzzyevo.world.fusion.fuse_command`). Agent ``i``'s evolved ruleset is
    ``agent_ruleset[lo + i]``; ``trace`` records agent ``lo + i`` at ``step`` (the
    primitives' own commands and the rules' strengths)."""
    node_ruleset = tree.node_ruleset
    node_composite = tree.node_composite
    node_parent = tree.node_parent
    node_doa_output = tree.node_doa_output
    node_priority_ruleset = tree.node_priority_ruleset
    node_priority_output = tree.node_priority_output
    node_priority_column = tree.node_priority_column
    fusion = tree.fusion
    cut = tree.fusion_cut
    item_node = plan.item_node
    n_priority = plan.n_priority
    fallback = p.fallback
    num = w.num
    den = w.den
    n_nodes = node_ruleset.shape[0]
    n_motor = motor_num.shape[1]
    for q in range(n_active):
        i = active[q]
        for k in range(n_nodes):
            weight[i, k] = 0.0
        weight[i, 0] = 1.0
        for m in range(n_motor):
            motor_num[i, m] = 0.0
            motor_den[i, m] = 0.0
            motor_best[i, m] = 0.0
    for item in range(item_node.shape[0]):
        k = item_node[item]
        priority = item < n_priority
        if not priority and k == 0 and given.shape[1] > 0 and node_composite[0] == 1:
            for q in range(n_active):  # the root's DOAs are given, in pre-order
                i = active[q]
                c = 0
                for j in range(1, n_nodes):
                    if node_parent[j] == 0:
                        weight[i, j] = given[i, c]
                        c += 1
            continue
        n_rows = 0
        for q in range(n_active):
            i = active[q]
            if priority or weight[i, k] > 0.0:
                rows[n_rows] = i
                n_rows += 1
        fixed = node_priority_ruleset[k] if priority else node_ruleset[k]
        first = 0
        while first < n_rows:
            s = fixed if fixed >= 0 else agent_ruleset[lo + rows[first]]
            stop = first + 1
            while (
                stop < n_rows
                and stop - first < BLOCK
                and (fixed >= 0 or agent_ruleset[lo + rows[stop]] == s)
            ):
                stop += 1
            m = stop - first
            block_sums(p, s, states, rows, first, m, w)
            for t in range(m):
                i = rows[first + t]
                if priority:
                    o = node_priority_output[k]
                    d = den[o, t]
                    states[i, node_priority_column[k]] = num[o, t] / d if d > 0.0 else fallback[o]
                    continue
                if trace.rules:
                    _trace_rules(p, s, t, w, stack, trace.strengths[lo + i, step, k])
                wk = weight[i, k]
                if node_composite[k] == 1:
                    for j in range(k + 1, n_nodes):
                        if node_parent[j] == k:
                            o = node_doa_output[j]
                            d = den[o, t]
                            doa = num[o, t] / d if d > 0.0 else fallback[o]
                            weight[i, j] = wk * doa
                else:
                    for mm in range(n_motor):
                        motor_num[i, mm], motor_den[i, mm], motor_best[i, mm] = fuse_add(
                            fusion,
                            cut,
                            wk,
                            num[mm, t],
                            den[mm, t],
                            motor_num[i, mm],
                            motor_den[i, mm],
                            motor_best[i, mm],
                        )
                    if trace.why:
                        g = plan.primitive_of[k]
                        for mm in range(n_motor):
                            d = den[mm, t]
                            trace.own[lo + i, step, g, mm] = num[mm, t] / d if d > 0.0 else np.nan
            first = stop


@njit()
def tree_commands(
    p: PackArrays,
    tree: TreeArrays,
    ruleset: int,
    states: np.ndarray,
    given: np.ndarray,
    commands: np.ndarray,
    doas: np.ndarray,
) -> None:
    """The motor commands of the tree in the states ``states[a]`` into ``commands[a]``,
    as the step loop computes them, and the weights of the root's children (its
    DOAs; 0 where not applicable) into ``doas[a]``. ``given[a]``: see the module (an
    array of no columns: the root's own rules); ``ruleset``: the pack index of the
    evolved nodes' ruleset."""
    plan = plan_tree(tree)
    n = states.shape[0]
    n_nodes = tree.node_ruleset.shape[0]
    n_motor = commands.shape[1]
    weight = np.zeros((n, n_nodes))
    motor_num = np.zeros((n, n_motor))
    motor_den = np.zeros((n, n_motor))
    motor_best = np.zeros((n, n_motor))
    active = np.arange(n)
    agent_ruleset = np.full(n, ruleset, np.int64)
    rows = np.zeros(n, np.int64)
    w = make_block_scratch(p)
    trace = no_trace(n_motor)
    stack = np.zeros(1)
    control_block(
        p,
        tree,
        plan,
        active,
        n,
        agent_ruleset,
        0,
        states,
        given,
        weight,
        motor_num,
        motor_den,
        motor_best,
        rows,
        w,
        trace,
        0,
        stack,
    )
    for a in range(n):
        for mm in range(n_motor):
            commands[a, mm] = fuse_command(tree.fusion, motor_num[a, mm], motor_den[a, mm])
        c = 0
        for j in range(1, n_nodes):
            if tree.node_parent[j] == 0 and c < doas.shape[1]:
                doas[a, c] = weight[a, j]
                c += 1
