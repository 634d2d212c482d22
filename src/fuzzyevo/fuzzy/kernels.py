"""The per-state kernels: one state, one ruleset of a pack, at a time.

What the simulators inline into their step and what ``infer_batch(per_state=True)``
runs; :mod:`fuzzyevo.fuzzy.blocks` does the same arithmetic for many states at once.
The layout of the arrays and the order of evaluation are in
:mod:`fuzzyevo.fuzzy.compiled`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from fuzzyevo.fuzzy.compiled import (
    HEDGE_NOT,
    OP_AND,
    OP_ATOM,
    OP_NOT,
    PackArrays,
    Scratch,
)
from fuzzyevo.fuzzy.integrals import clipped_integrals
from fuzzyevo.jit import njit


@njit(inline="always")
def make_scratch(p: PackArrays, n_outputs: int) -> Scratch:
    n_cols = p.col_low.shape[0]
    return Scratch(
        np.zeros(n_cols),
        np.zeros(n_cols, np.int64),
        np.zeros(max(p.vterm_term.shape[0], 1)),
        np.zeros(p.stack_size[0]),
        np.zeros(n_outputs),
        np.zeros(n_outputs),
    )


class Placement(NamedTuple):
    """Column ``c``'s placement constants, read once for many values (a loop over a
    block then keeps them in registers: the compiler cannot know that the stores of
    the fractions leave the pack's arrays alone, so it would reload them per state)."""

    low: float
    high: float
    inv_cell: float
    cell_start: int
    last_cell: int
    bp: int
    last_interval: int
    coef_start: int
    terms: int


@njit(inline="always")
def placement(p: PackArrays, c: int) -> Placement:
    """The constants :func:`place` needs for column ``c``."""
    cell_start = p.col_cell_start[c]
    bp = p.col_bp_start[c]
    return Placement(
        p.col_low[c],
        p.col_high[c],
        p.col_inv_cell[c],
        cell_start,
        p.col_cell_start[c + 1] - cell_start - 1,
        bp,
        p.col_bp_start[c + 1] - bp - 2,
        p.col_coef_start[c],
        p.col_terms[c],
    )


@njit(inline="always")
def place(
    cell_interval: np.ndarray, bp_x: np.ndarray, col: Placement, x: float
) -> tuple[float, int]:
    """Where ``x`` lies on a column's merged breakpoints: ``(fraction, base)``, the
    fraction ``t = (x - a) / (b - a)`` of the way along its interval ``[a, b]`` (or
    ``t - 1`` in the upper half) and the index of the interval's coefficients,
    anchored at the nearer end (see :mod:`fuzzyevo.fuzzy.compiled`). ``cell_interval``
    and ``bp_x``: the pack's arrays of those names."""
    low = col.low
    if not x >= low:  # below the range, or NaN: memberships hold their low-end values
        x = low
    elif x > col.high:
        x = col.high
    cell = int((x - low) * col.inv_cell)
    if cell > col.last_cell:
        cell = col.last_cell
    j = cell_interval[col.cell_start + cell]
    bp = col.bp
    last_interval = col.last_interval
    while j < last_interval and x > bp_x[bp + j + 1]:
        j += 1
    # The grid's guess can be one interval too far: x one ulp below a breakpoint
    # that is also a cell edge rounds into the next cell. There t would be negative
    # and a membership -1e-16 or 1 + 1e-16; step back to the interval x is in.
    while j > 0 and x < bp_x[bp + j]:
        j -= 1
    left = bp_x[bp + j]
    t = (x - left) / (bp_x[bp + j + 1] - left)
    upper = 1 if t > 0.5 else 0  # anchor at the nearer end; t - 1 is exact there
    return t - upper, 4 * (col.coef_start + j * col.terms) + 2 * upper


@njit(inline="always")
def locate(p: PackArrays, c: int, x: float) -> tuple[float, int]:
    """:func:`place` ``x`` on column ``c``. Every kernel places a value with
    :func:`place`; the block kernels read the column's :func:`placement` once per block."""
    return place(p.cell_interval, p.bp_x, placement(p, c), x)


@njit(inline="always")
def term_degrees(p: PackArrays, s: int, state: np.ndarray, w: Scratch) -> None:
    """Degrees of the virtual terms that ruleset ``s`` uses, into ``w.degree``."""
    col_frac = w.col_frac
    col_base = w.col_base
    for k in range(p.used_col_start[s], p.used_col_start[s + 1]):
        c = p.used_cols[k]
        col_frac[c], col_base[c] = locate(p, c, state[c])
    coef = p.coef
    entry_vterm = p.entry_vterm
    entry_col = p.entry_col
    entry_local = p.entry_local
    entry_chain_start = p.entry_chain_start
    entry_chain_stop = p.entry_chain_stop
    chain_op = p.chain_op
    degree = w.degree
    hedged = p.used_hedged_start[s]
    for k in range(p.used_vterm_start[s], hedged):
        c = entry_col[k]
        i = col_base[c] + 4 * entry_local[k]
        degree[entry_vterm[k]] = coef[i] + coef[i + 1] * col_frac[c]
    for k in range(hedged, p.used_vterm_start[s + 1]):
        c = entry_col[k]
        i = col_base[c] + 4 * entry_local[k]
        d = coef[i] + coef[i + 1] * col_frac[c]
        for h in range(entry_chain_start[k], entry_chain_stop[k]):
            d = 1.0 - d if chain_op[h] == HEDGE_NOT else d * d
        degree[entry_vterm[k]] = d


@njit(inline="always")
def conjunction_strength(
    first: int, stop: int, flat_vterm: np.ndarray, degree: np.ndarray
) -> float:
    """min over the virtual terms ``flat_vterm[first:stop]``: a flat rule's strength."""
    value = 1.0
    for k in range(first, stop):
        d = degree[flat_vterm[k]]
        if d < value:
            value = d
    return value


@njit()
def program_strength(
    first: int,
    stop: int,
    prog_op: np.ndarray,
    prog_arg: np.ndarray,
    degree: np.ndarray,
    stack: np.ndarray,
) -> float:
    """Run the postfix program ``first:stop`` over the virtual-term degrees.

    Deliberately not inlined: inlined, the stack machine slowed the flat-rule loop
    beside it by 40% when measured, and only rules with NOT over a conjunction need it.
    """
    top = -1
    for i in range(first, stop):
        op = prog_op[i]
        if op == OP_ATOM:
            top += 1
            stack[top] = degree[prog_arg[i]]
        elif op == OP_AND:
            n = prog_arg[i]
            low = stack[top]
            for j in range(top - n + 1, top):
                if stack[j] < low:
                    low = stack[j]
            top -= n - 1
            stack[top] = low
        elif op == OP_NOT:
            stack[top] = 1.0 - stack[top]
        else:
            stack[top] = stack[top] * stack[top]
    return stack[0]


@njit(inline="always")
def accumulate(
    p: PackArrays,
    s: int,
    state: np.ndarray,
    scale: float,
    w: Scratch,
    num: np.ndarray,
    den: np.ndarray,
) -> None:
    """Add ruleset ``s``'s Center-of-Sums sums into ``num``/``den``, times ``scale``
    (product implication)."""
    term_degrees(p, s, state, w)
    # Arrays leave the tuples once, here: a field read per rule costs reference
    # counting in the loop (measured: several times slower).
    degree = w.degree
    stack = w.stack
    prog_start = p.prog_start
    flat_start = p.flat_start
    flat_vterm = p.flat_vterm
    prog_op = p.prog_op
    prog_arg = p.prog_arg
    cons_ptr = p.cons_ptr
    slot_output = p.slot_output
    slot_moment = p.slot_moment
    slot_area = p.slot_area
    for r in range(p.rule_start[s], p.rule_start[s + 1]):
        # The branch stays here: inside an inlined helper with a return per arm, this
        # loop ran five times slower when measured.
        if prog_start[r] == prog_start[r + 1]:
            strength = conjunction_strength(flat_start[r], flat_start[r + 1], flat_vterm, degree)
        else:
            strength = program_strength(
                prog_start[r], prog_start[r + 1], prog_op, prog_arg, degree, stack
            )
        strength *= scale
        for k in range(cons_ptr[r], cons_ptr[r + 1]):
            o = slot_output[k]
            num[o] += strength * slot_moment[k]
            den[o] += strength * slot_area[k]


@njit(inline="always")
def accumulate_clipped(
    p: PackArrays,
    s: int,
    state: np.ndarray,
    scale: float,
    w: Scratch,
    num: np.ndarray,
    den: np.ndarray,
) -> None:
    """As :func:`accumulate`, with min implication (sets clipped at the firing strength)."""
    term_degrees(p, s, state, w)
    for r in range(p.rule_start[s], p.rule_start[s + 1]):
        if p.prog_start[r] == p.prog_start[r + 1]:
            strength = conjunction_strength(
                p.flat_start[r], p.flat_start[r + 1], p.flat_vterm, w.degree
            )
        else:
            strength = program_strength(
                p.prog_start[r], p.prog_start[r + 1], p.prog_op, p.prog_arg, w.degree, w.stack
            )
        if strength <= 0.0:
            continue
        for k in range(p.cons_ptr[r], p.cons_ptr[r + 1]):
            c = p.rule_cons[k]
            o = p.cons_output[c]
            a, m = clipped_integrals(
                p.out_x,
                p.out_mu,
                p.cons_start[c],
                p.cons_stop[c],
                p.cons_power[c],
                strength,
                p.quad_nodes,
                p.quad_weights,
            )
            num[o] += scale * m
            den[o] += scale * a


@njit(inline="always")
def defuzzify(
    num: np.ndarray, den: np.ndarray, fallback: np.ndarray, out: np.ndarray, fired: np.ndarray
) -> None:
    """Center of Sums from the accumulated sums; the fallback where nothing fired."""
    for o in range(num.shape[0]):
        if den[o] > 0.0:
            out[o] = num[o] / den[o]
            fired[o] = True
        else:
            out[o] = fallback[o]
            fired[o] = False
