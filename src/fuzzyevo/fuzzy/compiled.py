"""Rulesets compiled to flat arrays, and the numba kernels that evaluate them.

A :class:`CompiledPack` holds any number of rulesets over one shared *schema*
(the same input and output variables, in the same order): the hot path of every
simulation evaluates a different evolved ruleset per agent, so the kernels take
a ruleset index per state. Nothing in it is a Python object per rule.

How a state is evaluated (all arrays in the :class:`PackArrays` named tuple):

1. *Columns.* For each input the ruleset tests, the crisp value is clamped to
   the variable's range and its interval among the merged breakpoints of all the
   variable's terms is found (a uniform grid gives the first candidate; at most a
   few steps follow). On that interval ``[a, b]`` every term is linear, from
   ``mu_a`` to ``mu_b``. With ``t = (x - a) / (b - a)``, a term's degree is
   ``mu_a + t * (mu_b - mu_a)`` for ``t <= 1/2`` and ``mu_b + (t - 1) * (mu_b - mu_a)``
   above: both ends are exact (``t`` is exactly 0 at ``a`` and 1 at ``b``), so a
   term that falls to 0 at a breakpoint is exactly 0 there and a rule it conditions
   does not fire; a flat piece is exactly its level.
2. *Hedged terms.* Every ``(term, chain of NOT/VERY)`` that the rules use is a
   *virtual term*, computed once per state (``NOT v = 1 - v``, ``VERY v = v * v``).
3. *Rules.* VERY is pushed through AND at compile time (exact: squaring is
   monotone, so ``min(a, b) ** 2 = min(a ** 2, b ** 2)``). A rule that is then a
   conjunction of virtual terms is a plain minimum over a list; only a rule with
   NOT over a conjunction keeps a postfix program (``ATOM v``, ``NOT``, ``VERY``,
   ``AND n``) for a small stack machine.
4. *Center of Sums.* Each consequent entry (output, term, VERY count) has its
   exact area and first moment precomputed; a rule of strength ``w`` adds
   ``w * moment`` and ``w * area``. Min implication has its own kernel, which
   integrates the clipped set exactly instead.

Kernel design notes, measured on this project's machines: everything on the hot
path is inlined and each array is taken out of the tuple once; an out-of-line call
anywhere in the kernel (even a libm ``pow`` in a branch never taken) stops numba
pruning reference counts and costs threefold.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from fuzzyevo.errors import DefinitionError
from fuzzyevo.fuzzy.expressions import Atom, Expression, Not, Very
from fuzzyevo.fuzzy.integrals import hedge_power, quadrature_tables
from fuzzyevo.fuzzy.rules import Implication, Ruleset
from fuzzyevo.fuzzy.variables import Variable

OP_ATOM, OP_NOT, OP_VERY, OP_AND = 0, 1, 2, 3
HEDGE_NOT, HEDGE_VERY = 1, 2


class PackArrays(NamedTuple):
    # per input column c
    col_low: np.ndarray
    col_high: np.ndarray
    col_inv_cell: np.ndarray  # grid cells per unit of x
    col_cell_start: np.ndarray  # cells of column c: cell_interval[col_cell_start[c]:...[c + 1]]
    cell_interval: np.ndarray  # first interval that a grid cell overlaps
    col_bp_start: np.ndarray  # breakpoints of column c: bp_x[col_bp_start[c]:...[c + 1]]
    bp_x: np.ndarray
    col_terms: np.ndarray  # number of terms of column c
    col_coef_start: np.ndarray  # coefficients of (interval j, local term t) at
    coef: np.ndarray  # 4 * (start + j * col_terms + t): mu_a, mu_b - mu_a, mu_b, mu_b - mu_a
    # input terms g
    term_input: np.ndarray
    term_local: np.ndarray
    # virtual terms v: term and hedge chain (applied first to last)
    vterm_term: np.ndarray
    vterm_chain_start: np.ndarray
    chain_op: np.ndarray
    # per ruleset s: the columns and virtual terms it needs, its rules
    used_col_start: np.ndarray
    used_cols: np.ndarray
    used_vterm_start: np.ndarray  # ruleset s computes entries used_vterm_start[s]:[s + 1],
    used_hedged_start: np.ndarray  # the hedged ones from used_hedged_start[s] on:
    entry_vterm: np.ndarray  # the virtual term, and its column, local term, hedge chain
    entry_col: np.ndarray
    entry_local: np.ndarray
    entry_chain_start: np.ndarray
    entry_chain_stop: np.ndarray
    rule_start: np.ndarray
    # per rule r: flat conjunction or program, and consequent entries
    flat_start: np.ndarray
    flat_vterm: np.ndarray
    prog_start: np.ndarray
    prog_op: np.ndarray
    prog_arg: np.ndarray
    cons_ptr: np.ndarray
    rule_cons: np.ndarray
    slot_output: np.ndarray  # per consequent slot k of a rule: rule_cons[k]'s output,
    slot_moment: np.ndarray  # moment and area, so the product path reads them directly
    slot_area: np.ndarray
    # consequent entries c
    cons_output: np.ndarray
    cons_area: np.ndarray
    cons_moment: np.ndarray
    cons_start: np.ndarray
    cons_stop: np.ndarray
    cons_power: np.ndarray
    out_x: np.ndarray
    out_mu: np.ndarray
    # per output
    fallback: np.ndarray
    stack_size: np.ndarray  # one value: the deepest stack any rule's program needs
    quad_nodes: np.ndarray
    quad_weights: np.ndarray


class Scratch(NamedTuple):
    """Per-thread working memory of the kernels (allocate once, reuse for every state)."""

    col_frac: np.ndarray  # t, or t - 1 nearer the right end (see the module's docstring)
    col_base: np.ndarray
    degree: np.ndarray
    stack: np.ndarray
    num: np.ndarray
    den: np.ndarray


@dataclass(frozen=True)
class Schema:
    """The ordered input and output variables that a pack's rulesets share."""

    inputs: tuple[Variable, ...]
    outputs: tuple[Variable, ...]

    @classmethod
    def of(cls, ruleset: Ruleset) -> Schema:
        return cls(ruleset.inputs, ruleset.outputs)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.inputs)

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.outputs)


@dataclass(frozen=True, eq=False)
class CompiledPack:
    """Rulesets in flat-array form; see the module docstring."""

    schema: Schema
    arrays: PackArrays
    size: int
    implication: Implication = Implication.PRODUCT
    max_stack: int = 1


# ------------------------------------------------------------------ compile time


@dataclass(frozen=True)
class _Leaf:
    atom: Atom
    hedges: tuple[int, ...]  # applied first to last


@dataclass(frozen=True)
class _Conjunction:
    operands: tuple[object, ...]


@dataclass(frozen=True)
class _Hedged:
    hedges: tuple[int, ...]  # applied first to last; the first is always NOT
    operand: object


def normalize(expression: Expression, outer: tuple[int, ...] = ()) -> object:
    """The expression with VERY pushed through AND and hedge chains gathered on atoms.

    ``outer`` lists hedges applied to ``expression``, first to last.
    """
    if isinstance(expression, Atom):
        return _Leaf(expression, outer)
    if isinstance(expression, Not | Very):
        code = HEDGE_NOT if isinstance(expression, Not) else HEDGE_VERY
        return normalize(expression.operand, (code, *outer))
    # A leading run of VERY distributes over the conjunction; the rest stays above it.
    split = 0
    while split < len(outer) and outer[split] == HEDGE_VERY:
        split += 1
    pushed, remaining = outer[:split], outer[split:]
    operands: list[object] = []
    for operand in expression.operands:
        node = normalize(operand, pushed)
        operands.extend(node.operands if isinstance(node, _Conjunction) else [node])
    conjunction = _Conjunction(tuple(operands))
    return _Hedged(remaining, conjunction) if remaining else conjunction


@functools.cache
def _column_tables(schema: Schema) -> tuple[dict, list[int], list[int], dict]:
    """Per-schema tables (merged breakpoints, grid, linear coefficients): built once and
    shared by every pack over the schema (the kernels only read them)."""
    term_id: dict[tuple[str, str], int] = {}
    term_input: list[int] = []
    term_local: list[int] = []
    lows, highs, inv_cells, cell_starts, cells = [], [], [], [0], []
    bp_starts, bps, n_terms, coef_starts = [0], [], [], []
    coefficients: list[float] = []
    for column, variable in enumerate(schema.inputs):
        for local, term in enumerate(variable.terms):
            term_id[(variable.name.lower(), term.name.upper())] = len(term_input)
            term_input.append(column)
            term_local.append(local)
        points = sorted(
            {variable.low, variable.high, *(x for t in variable.terms for x, _ in t.points)}
        )
        intervals = len(points) - 1
        n_cells = max(16, 4 * intervals)
        width = (variable.high - variable.low) / n_cells
        for cell in range(n_cells):
            left = variable.low + cell * width
            j = 0
            while j < intervals - 1 and points[j + 1] <= left:
                j += 1
            cells.append(j)
        lows.append(variable.low)
        highs.append(variable.high)
        inv_cells.append(1.0 / width)
        cell_starts.append(len(cells))
        bps.extend(points)
        bp_starts.append(len(bps))
        n_terms.append(len(variable.terms))
        coef_starts.append(len(coefficients) // 4)
        for j in range(intervals):
            a, b = points[j], points[j + 1]
            for term in variable.terms:
                ma, mb = term.membership(a), term.membership(b)
                # the anchor (an end's value) and the change towards the other end,
                # for each end: see the module's docstring
                coefficients += [ma, mb - ma, mb, mb - ma]
    columns = dict(
        col_low=np.array(lows, float),
        col_high=np.array(highs, float),
        col_inv_cell=np.array(inv_cells, float),
        col_cell_start=np.array(cell_starts, np.int64),
        cell_interval=np.array(cells or [0], np.int64),
        col_bp_start=np.array(bp_starts, np.int64),
        bp_x=np.array(bps or [0.0], float),
        col_terms=np.array(n_terms, np.int64),
        col_coef_start=np.array(coef_starts, np.int64),
        coef=np.array(coefficients or [0.0], float),
    )
    return term_id, term_input, term_local, columns


@functools.cache
def _consequent_set(
    variable: Variable, term_name: str, very: int
) -> tuple[float, float, np.ndarray, np.ndarray]:
    term = variable.term(term_name)
    area, moment = term.integrals(variable.low, variable.high, very)
    xs, ms = term.covering_points(variable.low, variable.high)
    return area, moment, xs, ms


class _Builder:
    def __init__(self, schema: Schema) -> None:
        self.schema = schema
        self.term_id, self.term_input, self.term_local, self.columns = _column_tables(schema)
        self.vterm_id: dict[tuple[int, tuple[int, ...]], int] = {}
        self.vterm_term: list[int] = []
        self.vterm_chain_start: list[int] = [0]
        self.chain_op: list[int] = []
        self.output_column = {v.name.lower(): i for i, v in enumerate(schema.outputs)}
        self.cons_id: dict[tuple[str, str, int], int] = {}
        self.cons_rows: list[tuple[int, float, float, int, int, int]] = []
        self.out_x: list[float] = []
        self.out_mu: list[float] = []

    def vterm(self, leaf: _Leaf) -> int:
        g = self.term_id[(leaf.atom.variable.lower(), leaf.atom.term.upper())]
        key = (g, leaf.hedges)
        if key not in self.vterm_id:
            self.vterm_id[key] = len(self.vterm_term)
            self.vterm_term.append(g)
            self.chain_op.extend(leaf.hedges)
            self.vterm_chain_start.append(len(self.chain_op))
        return self.vterm_id[key]

    def consequent(self, variable_name: str, term_name: str, very: int) -> int:
        key = (variable_name.lower(), term_name.upper(), very)
        found = self.cons_id.get(key)
        if found is not None:
            return found
        column = self.output_column[key[0]]
        variable = self.schema.outputs[column]
        area, moment, xs, ms = _consequent_set(variable, term_name, very)
        start = len(self.out_x)
        self.out_x.extend(xs)
        self.out_mu.extend(ms)
        self.cons_rows.append((column, area, moment, start, len(self.out_x), hedge_power(very)))
        self.cons_id[key] = len(self.cons_rows) - 1
        return self.cons_id[key]

    def program(self, node: object, ops: list[int], args: list[int], used: set[int]) -> int:
        """Append the postfix program of ``node``; returns the stack depth it needs."""
        if isinstance(node, _Leaf):
            v = self.vterm(node)
            used.add(v)
            ops.append(OP_ATOM)
            args.append(v)
            return 1
        if isinstance(node, _Conjunction):
            need = 0
            for i, operand in enumerate(node.operands):
                need = max(need, i + self.program(operand, ops, args, used))
            ops.append(OP_AND)
            args.append(len(node.operands))
            return need
        assert isinstance(node, _Hedged)
        need = self.program(node.operand, ops, args, used)
        for hedge in node.hedges:
            ops.append(OP_NOT if hedge == HEDGE_NOT else OP_VERY)
            args.append(0)
        return need


def compile_rulesets(rulesets: Sequence[Ruleset], schema: Schema | None = None) -> CompiledPack:
    """Compile ``rulesets`` (which must all use ``schema``'s variables) into one pack."""
    if not rulesets and schema is None:
        raise DefinitionError("compile_rulesets needs a ruleset or a schema")
    schema = schema or Schema.of(rulesets[0])
    builder = _Builder(schema)
    input_names = {v.name.lower() for v in schema.inputs}
    output_names = {v.name.lower() for v in schema.outputs}
    used_col_start, used_cols, used_vterm_start = [0], [], [0]
    used_vterms: list[int] = []
    used_hedged_start: list[int] = []
    entry_col, entry_local, entry_chain_start, entry_chain_stop = [], [], [], []
    rule_start, flat_start, flat_vterm = [0], [0], []
    prog_start, cons_ptr = [0], [0]
    ops: list[int] = []
    args: list[int] = []
    rule_cons: list[int] = []
    implications: set[Implication] = set()
    max_stack = 1
    for ruleset in rulesets:
        if {v.name.lower() for v in ruleset.inputs} - input_names or {
            v.name.lower() for v in ruleset.outputs
        } - output_names:
            raise DefinitionError("a ruleset in the pack uses variables outside the pack's schema")
        implications.add(ruleset.implication)
        used: set[int] = set()
        for rule in ruleset.rules:
            node = normalize(rule.antecedent)
            operands = node.operands if isinstance(node, _Conjunction) else (node,)
            if all(isinstance(o, _Leaf) for o in operands):
                for operand in operands:
                    v = builder.vterm(operand)  # type: ignore[arg-type]
                    used.add(v)
                    flat_vterm.append(v)
            else:
                depth = builder.program(node, ops, args, used)
                max_stack = max(max_stack, depth)
            flat_start.append(len(flat_vterm))
            prog_start.append(len(ops))
            rule_cons.extend(
                builder.consequent(c.variable, c.term, c.very) for c in rule.consequents
            )
            cons_ptr.append(len(rule_cons))
        rule_start.append(len(flat_start) - 1)
        # plain terms first: their loop needs no test for a hedge chain
        ordered = sorted(
            used,
            key=lambda v: (
                bool(builder.vterm_chain_start[v + 1] - builder.vterm_chain_start[v]),
                v,
            ),
        )
        used_hedged_start.append(
            len(used_vterms)
            + sum(
                1
                for v in ordered
                if builder.vterm_chain_start[v + 1] == builder.vterm_chain_start[v]
            )
        )
        used_vterms.extend(ordered)
        used_vterm_start.append(len(used_vterms))
        for v in ordered:
            g = builder.vterm_term[v]
            entry_col.append(builder.term_input[g])
            entry_local.append(builder.term_local[g])
            entry_chain_start.append(builder.vterm_chain_start[v])
            entry_chain_stop.append(builder.vterm_chain_start[v + 1])
        used_cols.extend(sorted({builder.term_input[builder.vterm_term[v]] for v in ordered}))
        used_col_start.append(len(used_cols))
    if len(implications) > 1:
        raise DefinitionError("the rulesets of one pack must share their implication operator")
    rows = builder.cons_rows or [(0, 0.0, 0.0, 0, 0, 1)]
    nodes, weights = quadrature_tables()

    def ints(values: list[int]) -> np.ndarray:
        return np.array(values or [0], np.int64)

    arrays = PackArrays(
        **builder.columns,
        term_input=ints(builder.term_input),
        term_local=ints(builder.term_local),
        vterm_term=ints(builder.vterm_term),
        vterm_chain_start=ints(builder.vterm_chain_start),
        chain_op=ints(builder.chain_op),
        used_col_start=ints(used_col_start),
        used_cols=ints(used_cols),
        used_vterm_start=ints(used_vterm_start),
        used_hedged_start=ints(used_hedged_start),
        entry_vterm=ints(used_vterms),
        entry_col=ints(entry_col),
        entry_local=ints(entry_local),
        entry_chain_start=ints(entry_chain_start),
        entry_chain_stop=ints(entry_chain_stop),
        rule_start=ints(rule_start),
        flat_start=ints(flat_start),
        flat_vterm=ints(flat_vterm),
        prog_start=ints(prog_start),
        prog_op=ints(ops),
        prog_arg=ints(args),
        cons_ptr=ints(cons_ptr),
        rule_cons=ints(rule_cons),
        slot_output=ints([rows[c][0] for c in rule_cons]),
        slot_moment=np.array([rows[c][2] for c in rule_cons] or [0.0], float),
        slot_area=np.array([rows[c][1] for c in rule_cons] or [0.0], float),
        cons_output=ints([r[0] for r in rows]),
        cons_area=np.array([r[1] for r in rows], float),
        cons_moment=np.array([r[2] for r in rows], float),
        cons_start=ints([r[3] for r in rows]),
        cons_stop=ints([r[4] for r in rows]),
        cons_power=ints([r[5] for r in rows]),
        out_x=np.array(builder.out_x or [0.0], float),
        out_mu=np.array(builder.out_mu or [0.0], float),
        fallback=np.array([v.fallback for v in schema.outputs], float),
        stack_size=np.array([max_stack], np.int64),
        quad_nodes=nodes,
        quad_weights=weights,
    )
    implication = implications.pop() if implications else Implication.PRODUCT
    return CompiledPack(schema, arrays, len(rulesets), implication, max_stack)
