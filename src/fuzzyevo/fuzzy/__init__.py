"""Fuzzy inference: variables, terms, rules, hedges, Center of Sums, and the compiled
flat-array form that kernels evaluate. Imports nothing else of fuzzyevo."""

from fuzzyevo.fuzzy.batch import infer_batch
from fuzzyevo.fuzzy.compiled import CompiledPack, Schema, compile_rulesets
from fuzzyevo.fuzzy.expressions import And, Atom, Expression, Not, Very, conjoin
from fuzzyevo.fuzzy.inference import InferenceResult, infer
from fuzzyevo.fuzzy.language import (
    format_phenotype,
    format_rule,
    format_ruleset,
    parse_phenotype,
    parse_ruleset,
)
from fuzzyevo.fuzzy.rules import Consequent, Implication, Rule, Ruleset
from fuzzyevo.fuzzy.serialization import load_ruleset
from fuzzyevo.fuzzy.terms import Term, trapezoid, triangle
from fuzzyevo.fuzzy.variables import Variable

__all__ = [
    "And",
    "Atom",
    "CompiledPack",
    "Consequent",
    "Expression",
    "Implication",
    "InferenceResult",
    "Not",
    "Rule",
    "Ruleset",
    "Schema",
    "Term",
    "Variable",
    "Very",
    "compile_rulesets",
    "conjoin",
    "format_phenotype",
    "format_rule",
    "format_ruleset",
    "infer",
    "infer_batch",
    "load_ruleset",
    "parse_phenotype",
    "parse_ruleset",
    "trapezoid",
    "triangle",
]
