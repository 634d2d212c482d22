"""Genotype-to-phenotype mapping: standard GE, plus the limits that make every genome valid.

Standard mapping (limits off): a leftmost derivation from the start symbol; at
every nonterminal expansion, single-alternative ones included, the next codon ``c``
picks alternative ``c mod n`` of the ``n`` alternatives. When the codons run out
the reading wraps to the first codon, at most ``max_wraps`` times; a derivation
with nonterminals left after that is invalid.

Limits (:class:`MappingLimits`, on by default) guarantee a valid phenotype for
every genome, as the paper requires. The derivation enters *terminating mode*
when it has made ``max_expansions`` expansions, or when the codons and wraps run
out (it then keeps reading the codons cyclically). In that mode, and for the
``max_count``-th expansion of the counted symbol (the start symbol unless named:
with the paper's grammars one ``<rule>`` expansion is one rule, so this is the
maximum number of rules), only the grammar's *terminating* alternatives are
allowed, still chosen as ``c mod (their number)``. Those alternatives strictly
shorten the rest of the derivation (see :class:`~fuzzyevo.ge.grammar.Grammar`),
so the mapping always ends.

PonyGE2's wrapping (``wrapping="ponyge2"``, standard mapping only): PonyGE2 has two
standard mappers. Its tree mapper (used with subtree operators) is the mapping
above. Its default one, ``map_ind_from_genome`` (linear operators), counts a wrap at
every step of the derivation, a terminal's included, taken while the read position
is a positive multiple of the genome's length and a nonterminal is pending; more
than ``max_wraps`` of them make the genome invalid. So with wrapping on, a genome
can be invalid there and valid here (never the reverse, and the phenotypes of the
genomes valid in both are the same); this option counts wraps its way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from fuzzyevo.errors import MappingError
from fuzzyevo.ge.grammar import Grammar


@dataclass(frozen=True)
class MappingLimits:
    """Limits on top of the standard mapping.

    Attributes:
        max_expansions: expansions after which only terminating alternatives are chosen.
        max_count: the most expansions of ``counted`` (the most rules); None for no cap.
        counted: the nonterminal that ``max_count`` counts; None for the start symbol.
    """

    max_expansions: int = 1000
    max_count: int | None = 30
    counted: str | None = None

    def __post_init__(self) -> None:
        if self.max_expansions < 1:
            raise MappingError("max_expansions must be at least 1")
        if self.max_count is not None and self.max_count < 1:
            raise MappingError("max_count must be at least 1")


#: The limits used unless told otherwise.
DEFAULT_LIMITS = MappingLimits()


@dataclass(frozen=True)
class Mapping:
    """The outcome of mapping one genome.

    Attributes:
        valid: the derivation completed.
        terminals: the phenotype's terminals, in order (empty when invalid).
        codons_used: codons read, wraps included.
        wraps: how often the reading went back to the first codon.
        expansions: nonterminal expansions made.
        count: expansions of the counted symbol (rules, with the paper's grammars).
        forced: the limits changed at least one choice.
    """

    valid: bool
    terminals: tuple[str, ...]
    codons_used: int
    wraps: int
    expansions: int
    count: int
    forced: bool
    separator: str = " "

    @property
    def phenotype(self) -> str:
        if not self.valid:
            raise MappingError("an invalid derivation has no phenotype")
        return self.separator.join(t for t in self.terminals if t or self.separator == "")


def map_genome(
    grammar: Grammar,
    codons: Sequence[int] | np.ndarray,
    max_wraps: int = 2,
    limits: MappingLimits | None = DEFAULT_LIMITS,
    wrapping: Literal["standard", "ponyge2"] = "standard",
) -> Mapping:
    """Map integer codons through ``grammar``; ``limits=None`` is the standard mapping.

    ``wrapping="ponyge2"`` counts wraps as PonyGE2's default mapper does (see the
    module docstring); it needs ``limits=None``.
    """
    if max_wraps < 0:
        raise MappingError("max_wraps cannot be negative")
    values = [int(c) for c in codons]
    if wrapping == "ponyge2":
        if limits is not None:
            raise MappingError("PonyGE2's wrapping is for the standard mapping (limits=None)")
        return _map_ponyge2(grammar, values, max_wraps)
    if wrapping != "standard":
        raise MappingError(f"wrapping must be 'standard' or 'ponyge2', not {wrapping!r}")
    n = len(values)
    productions = grammar.productions
    terminating = grammar.terminating
    counted = (limits.counted if limits else None) or grammar.start
    if counted not in productions:
        raise MappingError(f"the counted symbol <{counted}> is not in the grammar")
    max_count = limits.max_count if limits else None
    max_expansions = limits.max_expansions if limits else None
    terminals: list[str] = []
    stack: list[tuple[str, bool]] = [(grammar.start, True)]
    position = wraps = expansions = count = 0
    forced = terminating_mode = False
    while stack:
        text, nonterminal = stack.pop()
        if not nonterminal:
            terminals.append(text)
            continue
        if position >= n:
            if wraps < max_wraps and n > 0:
                wraps += 1
                position = 0
            elif limits is None:
                return Mapping(
                    False,
                    (),
                    position + wraps * n,
                    wraps,
                    expansions,
                    count,
                    False,
                    grammar.separator,
                )
            else:
                terminating_mode = True
        codon = values[position % n] if n else 0
        position += 1
        alternatives = productions[text]
        restrict = terminating_mode
        if text == counted:
            count += 1
        if limits is not None:
            if max_expansions is not None and expansions >= max_expansions:
                terminating_mode = restrict = True
            if text == counted and max_count is not None and count >= max_count:
                restrict = True
        if restrict:
            allowed = terminating[text]
            choice = allowed[codon % len(allowed)]
            if choice != codon % len(alternatives):
                forced = True
        else:
            choice = codon % len(alternatives)
        expansions += 1
        for symbol in reversed(alternatives[choice]):
            stack.append((symbol.text, symbol.nonterminal))
    used = wraps * n + min(position, n) if n else position
    return Mapping(
        True, tuple(terminals), used, wraps, expansions, count, forced, grammar.separator
    )


def _map_ponyge2(grammar: Grammar, values: list[int], max_wraps: int) -> Mapping:
    productions = grammar.productions
    n = len(values)
    if n == 0:
        return Mapping(False, (), 0, 0, 0, 0, False, grammar.separator)
    terminals: list[str] = []
    stack: list[tuple[str, bool]] = [(grammar.start, True)]
    pending = 1  # nonterminals on the stack
    used = counted_wraps = expansions = count = 0
    while stack:
        # PonyGE2 checks this before every step, not only before reading a codon
        if used and used % n == 0 and pending:
            counted_wraps += 1
            if counted_wraps > max_wraps:
                wraps = (used - 1) // n
                return Mapping(False, (), used, wraps, expansions, count, False, grammar.separator)
        text, nonterminal = stack.pop()
        if not nonterminal:
            terminals.append(text)
            continue
        pending -= 1
        alternatives = productions[text]
        chosen = alternatives[values[used % n] % len(alternatives)]
        used += 1
        expansions += 1
        count += text == grammar.start
        for symbol in reversed(chosen):
            stack.append((symbol.text, symbol.nonterminal))
            pending += symbol.nonterminal
    wraps = (used - 1) // n if used else 0
    return Mapping(True, tuple(terminals), used, wraps, expansions, count, False, grammar.separator)


def parse_codons(text: str, codon_bits: int = 8) -> list[int]:
    """Codons from ``"3,250,17"``; each must fit in ``codon_bits`` bits."""
    if not 1 <= codon_bits <= 62:
        raise MappingError(f"--codon-bits must be between 1 and 62, not {codon_bits}")
    codons = []
    for i, part in enumerate(text.split(","), start=1):
        part = part.strip()
        try:
            value = int(part)
        except ValueError:
            raise MappingError(f"--codons: item {i} ({part!r}) is not a whole number") from None
        if value < 0:
            raise MappingError(f"--codons: item {i} ({value}) is negative; codons are 0 or more")
        if value >= 1 << codon_bits:
            raise MappingError(
                f"--codons: item {i} ({value}) does not fit in {codon_bits} bits "
                f"(0 to {(1 << codon_bits) - 1})"
            )
        codons.append(value)
    return codons
