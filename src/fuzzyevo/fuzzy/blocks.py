"""Block kernels: one ruleset of a pack over a block of states at once.

The per-state kernels (:mod:`fuzzyevo.fuzzy.kernels`) walk a ruleset's structure for
every state; here each column, term and rule is decoded once per block of up to
:data:`BLOCK` states, and the inner loops run over the block (the compiler
vectorizes them). The arithmetic of every state is exactly that of
:func:`~fuzzyevo.fuzzy.kernels.accumulate` with ``scale = 1`` (the same operations on
the same operands in the same order), so both give the same bits; the tests hold
them equal. Simulators that run many agents in lockstep evaluate the primitives all
agents share, and each group of agents with the same evolved ruleset, this way.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from fuzzyevo.fuzzy.compiled import HEDGE_NOT, OP_AND, OP_ATOM, OP_NOT, PackArrays
from fuzzyevo.fuzzy.kernels import place, placement
from fuzzyevo.jit import njit

#: States per block: big enough to amortize each rule's loop overhead, small enough
#: that a block's degrees stay in cache.
BLOCK = 128


class BlockScratch(NamedTuple):
    """Working memory of :func:`block_sums` (allocate once, reuse for every block).
    ``num[o, t]`` and ``den[o, t]`` hold the sums of output ``o`` for the block's
    ``t``-th state after a call."""

    fractions: np.ndarray  # (columns, BLOCK)
    base: np.ndarray  # (columns, BLOCK)
    degree: np.ndarray  # (virtual terms, BLOCK)
    strength: np.ndarray  # (BLOCK,)
    num: np.ndarray  # (outputs, BLOCK)
    den: np.ndarray  # (outputs, BLOCK)
    stack: np.ndarray  # (stack depth, BLOCK): the programs' stack machine, per state


@njit(inline="always")
def make_block_scratch(p: PackArrays) -> BlockScratch:
    n_cols = p.col_low.shape[0]
    n_vterms = max(p.vterm_term.shape[0], 1)
    n_outputs = p.fallback.shape[0]
    return BlockScratch(
        np.zeros((n_cols, BLOCK)),
        np.zeros((n_cols, BLOCK), np.int64),
        np.zeros((n_vterms, BLOCK)),
        np.zeros(BLOCK),
        np.zeros((n_outputs, BLOCK)),
        np.zeros((n_outputs, BLOCK)),
        np.zeros((p.stack_size[0], BLOCK)),
    )


@njit(inline="always")
def block_sums(
    p: PackArrays,
    s: int,
    states: np.ndarray,
    rows: np.ndarray,
    first: int,
    m: int,
    w: BlockScratch,
) -> None:
    """Center-of-Sums sums of ruleset ``s`` (product implication) for the states
    ``states[rows[first + t]]``, ``t < m <= BLOCK``, into ``w.num[:, :m]`` and
    ``w.den[:, :m]``."""
    fractions = w.fractions
    base = w.base
    degree = w.degree
    strength = w.strength
    num = w.num
    den = w.den
    coef = p.coef
    flat_vterm = p.flat_vterm
    cell_interval = p.cell_interval
    bp_x = p.bp_x
    for k in range(p.used_col_start[s], p.used_col_start[s + 1]):
        c = p.used_cols[k]
        col = placement(p, c)
        for t in range(m):
            fractions[c, t], base[c, t] = place(
                cell_interval, bp_x, col, states[rows[first + t], c]
            )
    for k in range(p.used_vterm_start[s], p.used_vterm_start[s + 1]):
        c = p.entry_col[k]
        v = p.entry_vterm[k]
        local = 4 * p.entry_local[k]
        for t in range(m):
            i = base[c, t] + local
            degree[v, t] = coef[i] + coef[i + 1] * fractions[c, t]
        for h in range(p.entry_chain_start[k], p.entry_chain_stop[k]):
            if p.chain_op[h] == HEDGE_NOT:
                for t in range(m):
                    degree[v, t] = 1.0 - degree[v, t]
            else:
                for t in range(m):
                    degree[v, t] = degree[v, t] * degree[v, t]
    num[:, :m] = 0.0
    den[:, :m] = 0.0
    for r in range(p.rule_start[s], p.rule_start[s + 1]):
        if p.prog_start[r] == p.prog_start[r + 1]:
            strength[:m] = 1.0
            for k in range(p.flat_start[r], p.flat_start[r + 1]):
                v = flat_vterm[k]
                for t in range(m):
                    d = degree[v, t]
                    if d < strength[t]:
                        strength[t] = d
        else:  # NOT over a conjunction: the stack machine, over the block
            _block_program(p, p.prog_start[r], p.prog_start[r + 1], m, degree, w.stack, strength)
        fired = False
        for t in range(m):
            if strength[t] > 0.0:
                fired = True
                break
        if not fired:  # adding 0 * a set changes no sum (which never is -0.0)
            continue
        for k in range(p.cons_ptr[r], p.cons_ptr[r + 1]):
            o = p.slot_output[k]
            moment = p.slot_moment[k]
            area = p.slot_area[k]
            for t in range(m):
                num[o, t] += strength[t] * moment
                den[o, t] += strength[t] * area


@njit()
def _block_program(
    p: PackArrays,
    first: int,
    stop: int,
    m: int,
    degree: np.ndarray,
    stack: np.ndarray,
    strength: np.ndarray,
) -> None:
    """:func:`~fuzzyevo.fuzzy.kernels.program_strength` for every state of the block:
    the same operations per state, each over the block. Not inlined, as there: only
    rules with NOT over a conjunction need it."""
    prog_op = p.prog_op
    prog_arg = p.prog_arg
    top = -1
    for i in range(first, stop):
        op = prog_op[i]
        if op == OP_ATOM:
            top += 1
            v = prog_arg[i]
            for t in range(m):
                stack[top, t] = degree[v, t]
        elif op == OP_AND:
            n = prog_arg[i]
            for t in range(m):
                low = stack[top, t]
                for j in range(top - n + 1, top):
                    if stack[j, t] < low:
                        low = stack[j, t]
                stack[top - n + 1, t] = low
            top -= n - 1
        elif op == OP_NOT:
            for t in range(m):
                stack[top, t] = 1.0 - stack[top, t]
        else:
            for t in range(m):
                stack[top, t] = stack[top, t] * stack[top, t]
    for t in range(m):
        strength[t] = stack[0, t]
