"""Plain-Python inference, one state at a time: the readable reference.

Center of Sums (paper, Eq. 4) with product implication:

    u* = sum_r w_r * M_c / sum_r w_r * A_c

over every rule r and each of its consequents c on output u, where ``w_r`` is the
rule's firing strength and ``A_c``, ``M_c`` are the area and first moment of the
(hedged) consequent set over the output's range. With min implication ``A_c`` and
``M_c`` are those of the set clipped at ``w_r`` (and ``w_r`` is not multiplied in).
Overlapping sets are counted once per rule (the *sum* in Center of Sums).

If no rule fires for an output (every contributing ``w_r`` is 0) the output takes
its variable's ``fallback`` value and its ``fired`` flag is False: never NaN.

The compiled kernels in :mod:`fuzzyevo.fuzzy.compiled` compute the same numbers
for thousands of states at once; tests hold the two together.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from fuzzyevo.errors import DefinitionError
from fuzzyevo.fuzzy.expressions import Atom, evaluate
from fuzzyevo.fuzzy.rules import Implication, Ruleset


@dataclass(frozen=True)
class InferenceResult:
    values: dict[str, float]
    fired: dict[str, bool]
    numerators: dict[str, float]
    denominators: dict[str, float]


def firing_strengths(ruleset: Ruleset, inputs: Mapping[str, float]) -> list[float]:
    """Truth degree of each rule's antecedent for the crisp ``inputs``."""
    values = {k.lower(): float(v) for k, v in inputs.items()}

    def degree(atom: Atom) -> float:
        try:
            x = values[atom.variable.lower()]
        except KeyError:
            raise DefinitionError(f"no value given for input {atom.variable}") from None
        return ruleset.input(atom.variable).term(atom.term).membership(x)

    return [evaluate(rule.antecedent, degree) for rule in ruleset.rules]


def infer(ruleset: Ruleset, inputs: Mapping[str, float], scale: float = 1.0) -> InferenceResult:
    """Crisp outputs for one state; ``scale`` multiplies every contribution (a DOA)."""
    strengths = firing_strengths(ruleset, inputs)
    numerators = {v.name: 0.0 for v in ruleset.outputs}
    denominators = {v.name: 0.0 for v in ruleset.outputs}
    for rule, w in zip(ruleset.rules, strengths, strict=True):
        if w <= 0.0:
            continue
        for consequent in rule.consequents:
            variable = ruleset.output(consequent.variable)
            term = variable.term(consequent.term)
            if ruleset.implication is Implication.PRODUCT:
                area, moment = term.integrals(variable.low, variable.high, consequent.very)
                area, moment = w * area, w * moment
            else:
                area, moment = term.integrals(variable.low, variable.high, consequent.very, clip=w)
            numerators[variable.name] += scale * moment
            denominators[variable.name] += scale * area
    values: dict[str, float] = {}
    fired: dict[str, bool] = {}
    for variable in ruleset.outputs:
        den = denominators[variable.name]
        fired[variable.name] = den > 0.0
        values[variable.name] = numerators[variable.name] / den if den > 0.0 else variable.fallback
    return InferenceResult(values, fired, numerators, denominators)
