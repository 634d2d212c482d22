"""A grammar compiled to integer tables, and the mapping of a whole population in one
numba call.

:func:`~fuzzyevo.ge.mapping.map_genome` is the readable reference; this is the same
mapping (standard GE with optional limits, see :mod:`fuzzyevo.ge.mapping`) on
integer tables, with no Python object per symbol: a symbol is an ``int64``, a
nonterminal's index ``>= 0`` or a terminal's ``-1 - index``. Its output is the
phenotype's terminal indices, from which the text is made only when it is wanted
(:meth:`MappedPopulation.phenotype`), and which a caller can read as structure
directly (the evolution turns them into rulesets without printing and parsing text).
A test holds every result equal to :func:`~fuzzyevo.ge.mapping.map_genome`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from fuzzyevo.errors import MappingError
from fuzzyevo.ge.grammar import Grammar
from fuzzyevo.ge.mapping import Mapping, MappingLimits
from fuzzyevo.jit import njit


class GrammarArrays(NamedTuple):
    """Nonterminal ``i`` has alternatives ``alt_start[i] .. alt_start[i + 1] - 1``; the
    symbols of alternative ``a`` are ``symbols[sym_start[a]:sym_start[a + 1]]``; its
    terminating alternatives (local indices) are
    ``terminating[term_start[i]:term_start[i + 1]]``."""

    alt_start: np.ndarray
    sym_start: np.ndarray
    symbols: np.ndarray
    term_start: np.ndarray
    terminating: np.ndarray


@dataclass(frozen=True, eq=False)
class CompiledGrammar:
    grammar: Grammar
    nonterminals: tuple[str, ...]
    terminals: tuple[str, ...]  # terminal index -> its text
    arrays: GrammarArrays

    def index(self, name: str) -> int:
        try:
            return self.nonterminals.index(name)
        except ValueError:
            raise MappingError(f"<{name}> is not in the grammar") from None


def compile_grammar(grammar: Grammar) -> CompiledGrammar:
    """The grammar's integer tables (keep the result: compiling walks every symbol)."""
    nonterminals = tuple(grammar.productions)
    position = {name: i for i, name in enumerate(nonterminals)}
    terminal_index: dict[str, int] = {}
    alt_start, sym_start, term_start = [0], [0], [0]
    symbols: list[int] = []
    terminating: list[int] = []
    for name in nonterminals:
        for alternative in grammar.productions[name]:
            for symbol in alternative:
                if symbol.nonterminal:
                    symbols.append(position[symbol.text])
                else:
                    index = terminal_index.setdefault(symbol.text, len(terminal_index))
                    symbols.append(-1 - index)
            sym_start.append(len(symbols))
        alt_start.append(len(sym_start) - 1)
        terminating.extend(grammar.terminating[name])
        term_start.append(len(terminating))

    def ints(values: list[int]) -> np.ndarray:
        return np.array(values or [0], np.int64)

    arrays = GrammarArrays(
        ints(alt_start), ints(sym_start), ints(symbols), ints(term_start), ints(terminating)
    )
    return CompiledGrammar(grammar, nonterminals, tuple(terminal_index), arrays)


@dataclass(frozen=True)
class MappedPopulation:
    """The mapping of each genome: ``terminal_ids(i)`` and the figures of
    :class:`~fuzzyevo.ge.mapping.Mapping` as arrays (``valid`` as booleans)."""

    compiled: CompiledGrammar
    valid: np.ndarray
    out_start: np.ndarray  # genome i's terminals: out[out_start[i]:out_start[i + 1]]
    out: np.ndarray
    codons_used: np.ndarray
    wraps: np.ndarray
    expansions: np.ndarray
    count: np.ndarray
    forced: np.ndarray

    def __len__(self) -> int:
        return len(self.valid)

    def terminal_ids(self, i: int) -> np.ndarray:
        return self.out[self.out_start[i] : self.out_start[i + 1]]

    def key(self, i: int) -> bytes:
        """A compact identity of genome ``i``'s phenotype (equal phenotypes, equal keys)."""
        return self.terminal_ids(i).tobytes()

    def phenotype(self, i: int) -> str:
        if not self.valid[i]:
            raise MappingError("an invalid derivation has no phenotype")
        separator = self.compiled.grammar.separator
        texts = self.compiled.terminals
        return separator.join(
            t for t in (texts[k] for k in self.terminal_ids(i)) if t or separator == ""
        )

    def mapping(self, i: int) -> Mapping:
        """Genome ``i``'s result as :func:`~fuzzyevo.ge.mapping.map_genome` gives it."""
        texts = self.compiled.terminals
        valid = bool(self.valid[i])
        return Mapping(
            valid,
            tuple(texts[k] for k in self.terminal_ids(i)) if valid else (),
            int(self.codons_used[i]),
            int(self.wraps[i]),
            int(self.expansions[i]),
            int(self.count[i]),
            bool(self.forced[i]),
            self.compiled.grammar.separator,
        )


def map_population(
    compiled: CompiledGrammar,
    genomes: Sequence[np.ndarray] | Sequence[Sequence[int]],
    max_wraps: int = 2,
    limits: MappingLimits | None = MappingLimits(),  # noqa: B008 (frozen: shared is safe)
) -> MappedPopulation:
    """Map every genome (integer codons) through the grammar in one numba call."""
    if max_wraps < 0:
        raise MappingError("max_wraps cannot be negative")
    lengths = np.array([len(g) for g in genomes], np.int64)
    genome_start = np.zeros(len(genomes) + 1, np.int64)
    np.cumsum(lengths, out=genome_start[1:])
    codons = (
        np.concatenate([np.asarray(g, np.int64) for g in genomes])
        if len(genomes) and genome_start[-1]
        else np.zeros(0, np.int64)
    )
    if codons.size and codons.min() < 0:
        raise MappingError("codons must be 0 or more")
    counted = compiled.index((limits.counted if limits else None) or compiled.grammar.start)
    start = compiled.index(compiled.grammar.start)
    use_limits = limits is not None
    max_expansions = limits.max_expansions if limits else 0
    max_count = -1 if limits is None or limits.max_count is None else limits.max_count
    n = len(genomes)
    valid = np.zeros(n, np.bool_)
    out_start = np.zeros(n + 1, np.int64)
    figures = np.zeros((5, n), np.int64)  # codons used, wraps, expansions, count, forced
    out = _map_all(
        compiled.arrays,
        start,
        counted,
        codons,
        genome_start,
        max_wraps,
        use_limits,
        max_expansions,
        max_count,
        valid,
        out_start,
        figures,
    )
    return MappedPopulation(
        compiled,
        valid,
        out_start,
        out,
        figures[0],
        figures[1],
        figures[2],
        figures[3],
        figures[4].astype(np.bool_),
    )


@njit()
def _grow(array: np.ndarray, needed: int) -> np.ndarray:
    if needed <= array.shape[0]:
        return array
    bigger = np.empty(max(needed, 2 * array.shape[0]), np.int64)
    bigger[: array.shape[0]] = array
    return bigger


@njit()
def _map_all(
    g: GrammarArrays,
    start: int,
    counted: int,
    codons: np.ndarray,
    genome_start: np.ndarray,
    max_wraps: int,
    use_limits: bool,
    max_expansions: int,
    max_count: int,
    valid: np.ndarray,
    out_start: np.ndarray,
    figures: np.ndarray,
) -> np.ndarray:
    """The loop of :func:`~fuzzyevo.ge.mapping.map_genome`, statement for statement."""
    alt_start = g.alt_start
    sym_start = g.sym_start
    symbols = g.symbols
    term_start = g.term_start
    terminating = g.terminating
    out = np.empty(1024, np.int64)
    stack = np.empty(256, np.int64)
    written = 0
    for i in range(genome_start.shape[0] - 1):
        first = genome_start[i]
        n = genome_start[i + 1] - first
        top = 0
        stack[0] = start
        position = 0
        wraps = 0
        expansions = 0
        count = 0
        forced = False
        terminating_mode = False
        ok = True
        begin = written
        while top >= 0:
            symbol = stack[top]
            top -= 1
            if symbol < 0:
                out = _grow(out, written + 1)
                out[written] = -1 - symbol
                written += 1
                continue
            if position >= n:
                if wraps < max_wraps and n > 0:
                    wraps += 1
                    position = 0
                elif not use_limits:
                    ok = False
                    break
                else:
                    terminating_mode = True
            codon = codons[first + position % n] if n > 0 else 0
            position += 1
            first_alt = alt_start[symbol]
            n_alts = alt_start[symbol + 1] - first_alt
            restrict = terminating_mode
            if symbol == counted:
                count += 1
            if use_limits:
                if expansions >= max_expansions:
                    terminating_mode = True
                    restrict = True
                if symbol == counted and max_count >= 0 and count >= max_count:
                    restrict = True
            if restrict:
                allowed = term_start[symbol + 1] - term_start[symbol]
                choice = terminating[term_start[symbol] + codon % allowed]
                if choice != codon % n_alts:
                    forced = True
            else:
                choice = codon % n_alts
            expansions += 1
            a = first_alt + choice
            length = sym_start[a + 1] - sym_start[a]
            stack = _grow(stack, top + 1 + length)
            for k in range(length):  # reversed, so the leftmost comes off first
                stack[top + 1 + k] = symbols[sym_start[a + 1] - 1 - k]
            top += length
        if ok:
            valid[i] = True
            figures[0, i] = wraps * n + min(position, n) if n > 0 else position
        else:
            written = begin
            figures[0, i] = position + wraps * n
        out_start[i + 1] = written
        figures[1, i] = wraps
        figures[2, i] = expansions
        figures[3, i] = count
        figures[4, i] = 1 if (forced and ok) else 0
    return out[:written]
