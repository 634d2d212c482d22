"""A fast parser for phenotypes that a grammar produced, for the evolution's hot loop.

:func:`~fuzzyevo.fuzzy.language.parse_phenotype` tokenizes with positions for error
messages and resolves every name through a scope; evolution parses thousands of
phenotypes per run that are valid by construction. :class:`PhenotypeParser` is
prepared once for a set of variables: it splits the text with one regular
expression, looks each ``variable( VALUE )`` up in a table, and builds exactly the
ruleset the full parser would. Anything it does not expect (an unknown name, a
stray character, an unbalanced parenthesis) is handed to the full parser, which
then parses it or raises its usual error, so both give the same result always.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from fuzzyevo.errors import RulesetSyntaxError
from fuzzyevo.fuzzy.expressions import Atom, Expression, Not, Very, conjoin
from fuzzyevo.fuzzy.language import PhenotypeItem, parse_phenotype, rules_from_items
from fuzzyevo.fuzzy.rules import Consequent, Implication, Ruleset
from fuzzyevo.fuzzy.variables import Variable

_TOKENS = re.compile(r"([A-Za-z_][A-Za-z0-9_\-]*)|([()])|(\S)")
_OTHER = re.compile(r"[^A-Za-z0-9_\-() \t]")


class _Unexpected(Exception):
    """Leave this text to the full parser."""


#: What a token run of a phenotype does: ("item", an antecedent or consequent),
#: ("open", "VERY" or "NOT") or ("close", "").
_Action = tuple[str, "PhenotypeItem | str"]


class PhenotypeParser:
    """``parse(text)`` equals ``parse_phenotype(text, inputs, outputs, ...)``."""

    def __init__(
        self,
        inputs: tuple[Variable, ...],
        outputs: tuple[Variable, ...],
        implication: Implication = Implication.PRODUCT,
    ) -> None:
        self.inputs = inputs
        self.outputs = outputs
        self.implication = implication
        self._known_terminals: dict[str, list[_Action]] = {}
        # (variable, value) as written, case-insensitively -> the item it stands for
        self.items: dict[tuple[str, str], PhenotypeItem] = {}
        for variable in inputs:
            for term in variable.terms:
                self.items[variable.name.lower(), term.name.lower()] = (
                    "ant",
                    Atom(variable.name, term.name),
                )
        for variable in outputs:
            for term in variable.terms:
                self.items[variable.name.lower(), term.name.lower()] = (
                    "cons",
                    Consequent(variable.name, term.name),
                )

    def parse(self, text: str) -> Ruleset:
        try:
            return self._build(self._actions(text))
        except (_Unexpected, RulesetSyntaxError):
            return parse_phenotype(text, self.inputs, self.outputs, implication=self.implication)

    def parse_terminals(
        self, terminals: tuple[str, ...], ids: Sequence[int] | np.ndarray
    ) -> Ruleset:
        """``parse(" ".join(terminals[i] for i in ids))`` without the text: a grammar's
        terminals are read once each (and remembered), and the phenotype is their
        actions in order. Anything unusual goes the way of :meth:`parse`."""
        actions: list[_Action] = []
        try:
            for i in ids:
                actions.extend(self._terminal_actions(terminals[i]))
            return self._build(actions)
        except (_Unexpected, RulesetSyntaxError):
            return self.parse(" ".join(terminals[i] for i in ids))

    def _terminal_actions(self, terminal: str) -> list[_Action]:
        found = self._known_terminals.get(terminal)
        if found is None:
            found = self._actions(terminal)  # raises _Unexpected before remembering
            self._known_terminals[terminal] = found
        return found

    def _actions(self, text: str) -> list[_Action]:
        """The text's tokens as actions: ("item", item), ("open", "VERY" or "NOT") or
        ("close", "")."""
        if _OTHER.search(text):  # line breaks and the like: the full parser's business
            raise _Unexpected
        tokens = _TOKENS.findall(text)
        actions: list[_Action] = []
        k = 0
        n = len(tokens)
        while k < n:
            word, punct, other = tokens[k]
            if other:
                raise _Unexpected
            if punct == ")":
                actions.append(("close", ""))
                k += 1
                continue
            if punct or k + 1 >= n or tokens[k + 1][1] != "(":
                raise _Unexpected
            upper = word.upper()
            if upper in ("VERY", "NOT"):
                actions.append(("open", upper))
                k += 2
                continue
            if k + 3 >= n or not tokens[k + 2][0] or tokens[k + 3][1] != ")":
                raise _Unexpected
            item = self.items.get((word.lower(), tokens[k + 2][0].lower()))
            if item is None:
                raise _Unexpected
            actions.append(("item", item))
            k += 4
        return actions

    def _build(self, actions: list[_Action]) -> Ruleset:
        # items: ("ant", Expression) or ("cons", Consequent), built group by group
        groups: list[tuple[str, list[PhenotypeItem]]] = [("", [])]
        for kind, value in actions:
            if kind == "item":
                assert not isinstance(value, str)
                groups[-1][1].append(value)
            elif kind == "open":
                assert isinstance(value, str)
                groups.append((value, []))
            else:
                if len(groups) == 1:
                    raise _Unexpected
                hedge, inner = groups.pop()
                groups[-1][1].extend(_apply(hedge, inner))
        if len(groups) != 1:
            raise _Unexpected
        rules = rules_from_items(groups[0][1], "<phenotype>")
        # The items hold the variables' own spellings: the ruleset is canonical as built.
        return Ruleset.canonical(self.inputs, self.outputs, rules, self.implication)


def _apply(hedge: str, inner: list[PhenotypeItem]) -> list[PhenotypeItem]:
    """A VERY or NOT group as the full parser reads it."""
    kinds = {kind for kind, _ in inner}
    if not inner or len(kinds) > 1:
        raise _Unexpected
    if kinds == {"cons"}:
        if hedge == "NOT":
            raise _Unexpected
        hedged: list[PhenotypeItem] = []
        for _, consequent in inner:
            assert isinstance(consequent, Consequent)
            hedged.append(
                ("cons", Consequent(consequent.variable, consequent.term, consequent.very + 1))
            )
        return hedged
    conditions: list[Expression] = []
    for _, condition in inner:
        assert not isinstance(condition, Consequent)
        conditions.append(condition)
    body = conjoin(*conditions)
    return [("ant", Not(body) if hedge == "NOT" else Very(body))]
