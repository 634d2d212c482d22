"""Inference over many states: ``infer_batch`` and the kernels behind it.

Rows are evaluated one state at a time (:mod:`fuzzyevo.fuzzy.kernels`, the path the
simulators take) or many states per ruleset at a time (:mod:`fuzzyevo.fuzzy.blocks`),
optionally spread over numba's threads; the numbers agree to the last bit.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from fuzzyevo.errors import DefinitionError
from fuzzyevo.fuzzy.blocks import BLOCK, block_sums, make_block_scratch
from fuzzyevo.fuzzy.compiled import CompiledPack, PackArrays
from fuzzyevo.fuzzy.kernels import accumulate, accumulate_clipped, defuzzify, make_scratch
from fuzzyevo.fuzzy.rules import Implication
from fuzzyevo.jit import njit


@njit()
def _infer_rows(
    p: PackArrays,
    which: np.ndarray,
    states: np.ndarray,
    out: np.ndarray,
    fired: np.ndarray,
    lo: int,
    hi: int,
) -> None:
    w = make_scratch(p, out.shape[1])
    num = w.num
    den = w.den
    fallback = p.fallback
    for row in range(lo, hi):
        num[:] = 0.0
        den[:] = 0.0
        accumulate(p, which[row], states[row], 1.0, w, num, den)
        defuzzify(num, den, fallback, out[row], fired[row])


@njit()
def _infer_rows_clipped(
    p: PackArrays,
    which: np.ndarray,
    states: np.ndarray,
    out: np.ndarray,
    fired: np.ndarray,
    lo: int,
    hi: int,
) -> None:
    w = make_scratch(p, out.shape[1])
    num = w.num
    den = w.den
    fallback = p.fallback
    for row in range(lo, hi):
        num[:] = 0.0
        den[:] = 0.0
        accumulate_clipped(p, which[row], states[row], 1.0, w, num, den)
        defuzzify(num, den, fallback, out[row], fired[row])


@njit(parallel=True)
def _infer_parallel(
    p: PackArrays,
    which: np.ndarray,
    states: np.ndarray,
    out: np.ndarray,
    fired: np.ndarray,
    chunks: int,
    clipped: bool,
) -> None:
    n = states.shape[0]
    for c in nb.prange(chunks):
        lo, hi = c * n // chunks, (c + 1) * n // chunks
        if clipped:
            _infer_rows_clipped(p, which, states, out, fired, lo, hi)
        else:
            _infer_rows(p, which, states, out, fired, lo, hi)


@njit()
def _infer_blocks(
    p: PackArrays,
    order: np.ndarray,
    group_start: np.ndarray,
    group_ruleset: np.ndarray,
    states: np.ndarray,
    out: np.ndarray,
    fired: np.ndarray,
    lo: int,
    hi: int,
) -> None:
    """Product-implication inference, many states per ruleset at a time.

    Rows ``order[group_start[q]:group_start[q + 1]]`` all use ruleset
    ``group_ruleset[q]``; this call handles the positions ``lo:hi`` of ``order``.
    """
    w = make_block_scratch(p)
    num = w.num
    den = w.den
    fallback = p.fallback
    for q in range(group_ruleset.shape[0]):
        first = max(group_start[q], lo)
        stop = min(group_start[q + 1], hi)
        for b0 in range(first, stop, BLOCK):
            m = min(BLOCK, stop - b0)
            block_sums(p, group_ruleset[q], states, order, b0, m, w)
            for t in range(m):
                row = order[b0 + t]
                for o in range(out.shape[1]):
                    if den[o, t] > 0.0:
                        out[row, o] = num[o, t] / den[o, t]
                        fired[row, o] = True
                    else:
                        out[row, o] = fallback[o]
                        fired[row, o] = False


@njit(parallel=True)
def _infer_blocks_parallel(
    p: PackArrays,
    order: np.ndarray,
    group_start: np.ndarray,
    group_ruleset: np.ndarray,
    states: np.ndarray,
    out: np.ndarray,
    fired: np.ndarray,
    chunks: int,
) -> None:
    n = order.shape[0]
    for c in nb.prange(chunks):
        _infer_blocks(
            p,
            order,
            group_start,
            group_ruleset,
            states,
            out,
            fired,
            c * n // chunks,
            (c + 1) * n // chunks,
        )


def _groups(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows sorted by ruleset (stable), group boundaries, and each group's ruleset."""
    if rows[0] == rows.min() == rows.max():
        return (
            np.arange(len(rows), dtype=np.int64),
            np.array([0, len(rows)], np.int64),
            rows[:1].astype(np.int64),
        )
    order = np.argsort(rows, kind="stable")
    sorted_rows = rows[order]
    cuts = np.flatnonzero(np.diff(sorted_rows)) + 1
    group_start = np.concatenate([[0], cuts, [len(rows)]]).astype(np.int64)
    return order.astype(np.int64), group_start, sorted_rows[group_start[:-1]].astype(np.int64)


def infer_batch(
    pack: CompiledPack,
    states: np.ndarray,
    which: np.ndarray | int = 0,
    parallel: bool = False,
    per_state: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Crisp outputs for each row of ``states`` (columns: the schema's inputs).

    ``which`` gives the ruleset of the pack for each row (or one index for all).
    Returns ``(values, fired)`` of shape ``(n_states, n_outputs)``; where ``fired``
    is False no rule fired for that output and the value is its fallback.

    ``parallel`` spreads the rows over numba's threads. ``per_state`` evaluates one
    state at a time with :func:`accumulate`, the path the simulators take, instead
    of the block kernel (product implication only; the numbers agree).
    """
    states = np.ascontiguousarray(states, dtype=np.float64)
    if states.ndim != 2 or states.shape[1] != len(pack.schema.inputs):
        raise DefinitionError(
            f"states must have shape (n, {len(pack.schema.inputs)}), got {states.shape}"
        )
    n = states.shape[0]
    rows = np.broadcast_to(np.asarray(which, np.int64), (n,)).copy()
    if n and (rows.min() < 0 or rows.max() >= pack.size):
        raise DefinitionError(f"ruleset index outside 0..{pack.size - 1}")
    out = np.empty((n, len(pack.schema.outputs)))
    fired = np.empty((n, len(pack.schema.outputs)), np.bool_)
    if n == 0:
        return out, fired
    clipped = pack.implication is Implication.MINIMUM
    threads = nb.get_num_threads() if parallel else 1
    if clipped or per_state:
        if threads > 1 and n >= 2:
            _infer_parallel(pack.arrays, rows, states, out, fired, min(n, 8 * threads), clipped)
        elif clipped:
            _infer_rows_clipped(pack.arrays, rows, states, out, fired, 0, n)
        else:
            _infer_rows(pack.arrays, rows, states, out, fired, 0, n)
        return out, fired
    groups = _groups(rows)
    if threads > 1 and n >= 2 * BLOCK:
        _infer_blocks_parallel(
            pack.arrays, *groups, states, out, fired, min(4 * threads, n // BLOCK)
        )
    else:
        _infer_blocks(pack.arrays, *groups, states, out, fired, 0, n)
    return out, fired
