"""Rules and rulesets.

A rule is ``IF antecedent THEN consequent [AND consequent ...]``; a consequent is
``output IS [VERY ...] value``, where each VERY squares the output set. A ruleset
holds its rules with the input and output variables they refer to, and the
implication operator used when it is evaluated.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum

from fuzzyevo.errors import DefinitionError
from fuzzyevo.fuzzy.expressions import And, Atom, Expression, atoms, conjoin
from fuzzyevo.fuzzy.variables import Variable
from fuzzyevo.registry import did_you_mean


class Implication(StrEnum):
    """How a rule's firing strength ``w`` shapes its consequent set ``mu``.

    PRODUCT: ``w * mu`` (the default; the set keeps its shape).
    MINIMUM: ``min(w, mu)`` (Mamdani clipping).
    """

    PRODUCT = "product"
    MINIMUM = "minimum"


@dataclass(frozen=True)
class Consequent:
    """``variable IS [VERY]* term``; ``very`` counts the hedges (each squares the set)."""

    variable: str
    term: str
    very: int = 0

    def __post_init__(self) -> None:
        if self.very < 0:
            raise DefinitionError("a consequent cannot have a negative number of VERY hedges")


@dataclass(frozen=True)
class Rule:
    antecedent: Expression
    consequents: tuple[Consequent, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "consequents", tuple(self.consequents))
        if not self.consequents:
            raise DefinitionError("a rule needs at least one consequent")


def _lookup(variables: Iterable[Variable]) -> dict[str, Variable]:
    table: dict[str, Variable] = {}
    for variable in variables:
        key = variable.name.lower()
        if key in table:
            raise DefinitionError(f"variable {variable.name} defined twice")
        table[key] = variable
    return table


@dataclass(frozen=True)
class Ruleset:
    """Rules over named input and output variables.

    Names in the rules are matched case-insensitively and stored in the spelling
    of the variable definitions, so two rulesets that say the same thing compare equal.
    """

    inputs: tuple[Variable, ...]
    outputs: tuple[Variable, ...]
    rules: tuple[Rule, ...]
    implication: Implication = Implication.PRODUCT

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        object.__setattr__(self, "implication", Implication(self.implication))
        inputs = _lookup(self.inputs)
        outputs = _lookup(self.outputs)
        clash = set(inputs) & set(outputs)
        if clash:
            raise DefinitionError(f"variable {sorted(clash)[0]} is both an input and an output")
        if not self.outputs:
            raise DefinitionError("a ruleset needs at least one output variable")
        object.__setattr__(
            self, "rules", tuple(canonical_rule(r, inputs, outputs) for r in self.rules)
        )

    @classmethod
    def canonical(
        cls,
        inputs: tuple[Variable, ...],
        outputs: tuple[Variable, ...],
        rules: tuple[Rule, ...],
        implication: Implication = Implication.PRODUCT,
    ) -> Ruleset:
        """A ruleset from rules already in canonical form (every name spelled as its
        variable and term define it, every variable among ``inputs``/``outputs``):
        what a parser that builds its atoms from the variables themselves makes. The
        checks of the constructor are skipped; equal to ``Ruleset(...)`` of the same."""
        ruleset = object.__new__(cls)
        object.__setattr__(ruleset, "inputs", inputs)
        object.__setattr__(ruleset, "outputs", outputs)
        object.__setattr__(ruleset, "rules", rules)
        object.__setattr__(ruleset, "implication", implication)
        return ruleset

    def input(self, name: str) -> Variable:
        return _lookup(self.inputs)[name.lower()]

    def output(self, name: str) -> Variable:
        return _lookup(self.outputs)[name.lower()]

    def with_rules(self, rules: Iterable[Rule]) -> Ruleset:
        return Ruleset(self.inputs, self.outputs, tuple(rules), self.implication)


def _no_value(variable: Variable, term: str) -> DefinitionError:
    near = did_you_mean(term.upper(), variable.term_names)
    return DefinitionError(f"{variable.name} has no value {term}{near}")


def _canonical_atom(atom: Atom, inputs: dict[str, Variable], outputs: dict[str, Variable]) -> Atom:
    variable = inputs.get(atom.variable.lower())
    if variable is None:
        if atom.variable.lower() in outputs:
            raise DefinitionError(
                f"{atom.variable} is an output: it cannot be tested in a condition"
            )
        near = did_you_mean(atom.variable.lower(), [v.name for v in inputs.values()])
        raise DefinitionError(f"unknown input variable {atom.variable}{near}")
    try:
        term = variable.term(atom.term)
    except KeyError:
        raise _no_value(variable, atom.term) from None
    return Atom(variable.name, term.name)


def _canonical_expression(
    expression: Expression, inputs: dict[str, Variable], outputs: dict[str, Variable]
) -> Expression:
    if isinstance(expression, Atom):
        return _canonical_atom(expression, inputs, outputs)
    if isinstance(expression, And):
        return conjoin(*(_canonical_expression(o, inputs, outputs) for o in expression.operands))
    return type(expression)(_canonical_expression(expression.operand, inputs, outputs))


def canonical_rule(rule: Rule, inputs: dict[str, Variable], outputs: dict[str, Variable]) -> Rule:
    """The rule with names spelled as defined; DefinitionError on unknown names."""
    consequents = []
    for consequent in rule.consequents:
        variable = outputs.get(consequent.variable.lower())
        if variable is None:
            if consequent.variable.lower() in inputs:
                raise DefinitionError(
                    f"{consequent.variable} is an input: it cannot be a consequent"
                )
            near = did_you_mean(consequent.variable.lower(), [v.name for v in outputs.values()])
            raise DefinitionError(f"unknown output variable {consequent.variable}{near}")
        try:
            term = variable.term(consequent.term)
        except KeyError:
            raise _no_value(variable, consequent.term) from None
        consequents.append(Consequent(variable.name, term.name, consequent.very))
    return Rule(_canonical_expression(rule.antecedent, inputs, outputs), tuple(consequents))


def used_inputs(ruleset: Ruleset) -> set[str]:
    """Names of the input variables that some rule tests."""
    return {a.variable for r in ruleset.rules for a in atoms(r.antecedent)}
