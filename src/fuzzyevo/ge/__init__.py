"""Grammatical evolution: grammars, mapping and operators. Knows nothing of fuzzy logic."""

from fuzzyevo.ge.grammar import Grammar, Symbol, load_grammar, parse_grammar
from fuzzyevo.ge.mapping import Mapping, MappingLimits, map_genome, parse_codons
from fuzzyevo.ge.operators import (
    bit_mutation,
    breed,
    elites,
    one_point_crossover,
    random_genome,
    random_population,
    tournament,
)

__all__ = [
    "Grammar",
    "Mapping",
    "MappingLimits",
    "Symbol",
    "bit_mutation",
    "breed",
    "elites",
    "load_grammar",
    "map_genome",
    "one_point_crossover",
    "parse_codons",
    "parse_grammar",
    "random_genome",
    "random_population",
    "tournament",
]
