"""Rulesets as JSON: the full definition, readable by any tool.

Layout::

    {"format": "fuzzyevo-ruleset", "version": 1,
     "conjunction": "minimum", "implication": "product" | "minimum",
     "defuzzification": "center-of-sums",
     "inputs":  [{"name": ..., "range": [low, high],
                  "terms": [{"name": ..., "points": [[x, mu], ...]}]}],
     "outputs": [{... , "default": value-when-no-rule-fires}],
     "rules": [{"if": EXPR, "then": [{"variable": ..., "term": ..., "very": 0}]}]}

    An output without "default" gives the middle of its range when no rule fires.
    EXPR = {"is": [variable, term]} | {"and": [EXPR, ...]} | {"not": EXPR} | {"very": EXPR}
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from fuzzyevo.errors import DefinitionError, FuzzyevoError, RulesetSyntaxError
from fuzzyevo.fuzzy.expressions import And, Atom, Expression, Not, Very, conjoin
from fuzzyevo.fuzzy.rules import Consequent, Implication, Rule, Ruleset
from fuzzyevo.fuzzy.terms import Term
from fuzzyevo.fuzzy.variables import Variable

FORMAT = "fuzzyevo-ruleset"
VERSION = 1


def expression_to_json(expression: Expression) -> dict[str, Any]:
    if isinstance(expression, Atom):
        return {"is": [expression.variable, expression.term]}
    if isinstance(expression, And):
        return {"and": [expression_to_json(o) for o in expression.operands]}
    key = "not" if isinstance(expression, Not) else "very"
    return {key: expression_to_json(expression.operand)}


def _variable_to_json(variable: Variable, output: bool) -> dict[str, Any]:
    data: dict[str, Any] = {
        "name": variable.name,
        "range": [variable.low, variable.high],
        "terms": [{"name": t.name, "points": [list(p) for p in t.points]} for t in variable.terms],
    }
    if output and variable.default is not None:  # absent: the middle of the range
        data["default"] = variable.default
    return data


def ruleset_to_json(ruleset: Ruleset) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": VERSION,
        "conjunction": "minimum",
        "implication": ruleset.implication.value,
        "defuzzification": "center-of-sums",
        "inputs": [_variable_to_json(v, False) for v in ruleset.inputs],
        "outputs": [_variable_to_json(v, True) for v in ruleset.outputs],
        "rules": [
            {
                "if": expression_to_json(r.antecedent),
                "then": [
                    {"variable": c.variable, "term": c.term, "very": c.very} for c in r.consequents
                ],
            }
            for r in ruleset.rules
        ],
    }


def dumps(ruleset: Ruleset) -> str:
    return json.dumps(ruleset_to_json(ruleset), indent=2) + "\n"


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, path: str, message: str) -> RulesetSyntaxError:
        return RulesetSyntaxError(f"{path}: {message}", self.source)

    def get(self, data: Any, key: str, kind: type | tuple[type, ...], path: str) -> Any:
        if not isinstance(data, dict):
            raise self.fail(path, "expected an object")
        if key not in data:
            raise self.fail(path, f"missing key {key!r}")
        value = data[key]
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            raise self.fail(f"{path}.{key}", f"expected {_kind_name(kind)}")
        return value

    def number(self, value: Any, path: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(path, "expected a number")
        return float(value)

    def variable(self, data: Any, path: str, output: bool) -> Variable:
        name = self.get(data, "name", str, path)
        bounds = self.get(data, "range", list, path)
        if len(bounds) != 2:
            raise self.fail(f"{path}.range", "expected [low, high]")
        low, high = (self.number(b, f"{path}.range") for b in bounds)
        terms = []
        for i, term in enumerate(self.get(data, "terms", list, path)):
            term_path = f"{path}.terms[{i}]"
            points = []
            for j, point in enumerate(self.get(term, "points", list, term_path)):
                if not isinstance(point, list) or len(point) != 2:
                    raise self.fail(f"{term_path}.points[{j}]", "expected [x, mu]")
                points.append(
                    (
                        self.number(point[0], f"{term_path}.points[{j}]"),
                        self.number(point[1], f"{term_path}.points[{j}]"),
                    )
                )
            try:
                terms.append(Term(self.get(term, "name", str, term_path), tuple(points)))
            except DefinitionError as error:
                raise self.fail(term_path, str(error)) from None
        default = None
        if output and "default" in data:
            default = self.number(data["default"], f"{path}.default")
        try:
            return Variable(name, low, high, tuple(terms), default)
        except DefinitionError as error:
            raise self.fail(path, str(error)) from None

    def expression(self, data: Any, path: str, depth: int = 0) -> Expression:
        if depth > 200:
            raise self.fail(path, "nested too deeply")
        if not isinstance(data, dict) or len(data) != 1:
            raise self.fail(
                path, "expected one of {'is': ...}, {'and': ...}, {'not': ...}, {'very': ...}"
            )
        ((key, value),) = data.items()
        if key == "is":
            if (
                not isinstance(value, list)
                or len(value) != 2
                or not all(isinstance(v, str) for v in value)
            ):
                raise self.fail(f"{path}.is", "expected [variable, term]")
            return Atom(value[0], value[1])
        if key == "and":
            if not isinstance(value, list) or not value:
                raise self.fail(f"{path}.and", "expected a non-empty list")
            return conjoin(
                *(self.expression(v, f"{path}.and[{i}]", depth + 1) for i, v in enumerate(value))
            )
        if key in ("not", "very"):
            inner = self.expression(value, f"{path}.{key}", depth + 1)
            return Not(inner) if key == "not" else Very(inner)
        raise self.fail(path, f"unknown operator {key!r}")


def _kind_name(kind: type | tuple[type, ...]) -> str:
    names = {
        str: "a string",
        list: "a list",
        dict: "an object",
        int: "a whole number",
        float: "a number",
        bool: "true or false",
    }
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join(names.get(k, k.__name__) for k in kinds)


def ruleset_from_json(data: Any, source: str = "<json>") -> Ruleset:
    reader = _Reader(source)
    if not isinstance(data, dict):
        raise reader.fail("$", "expected an object")
    if data.get("format") != FORMAT:
        raise reader.fail("$.format", f"expected {FORMAT!r}")
    if data.get("version") != VERSION:
        raise reader.fail("$.version", f"this fuzzyevo reads version {VERSION}")
    implication = data.get("implication", "product")
    if implication not in ("product", "minimum"):
        raise reader.fail("$.implication", "expected 'product' or 'minimum'")
    inputs = tuple(
        reader.variable(v, f"$.inputs[{i}]", False)
        for i, v in enumerate(reader.get(data, "inputs", list, "$"))
    )
    outputs = tuple(
        reader.variable(v, f"$.outputs[{i}]", True)
        for i, v in enumerate(reader.get(data, "outputs", list, "$"))
    )
    rules = []
    for i, rule in enumerate(reader.get(data, "rules", list, "$")):
        path = f"$.rules[{i}]"
        antecedent = reader.expression(reader.get(rule, "if", dict, path), f"{path}.if")
        consequents = []
        for j, c in enumerate(reader.get(rule, "then", list, path)):
            cpath = f"{path}.then[{j}]"
            very = c.get("very", 0) if isinstance(c, dict) else 0
            if isinstance(very, bool) or not isinstance(very, int) or very < 0:
                raise reader.fail(f"{cpath}.very", "expected a whole number >= 0")
            consequents.append(
                Consequent(
                    reader.get(c, "variable", str, cpath), reader.get(c, "term", str, cpath), very
                )
            )
        if not consequents:
            raise reader.fail(f"{path}.then", "a rule needs at least one consequent")
        rules.append(Rule(antecedent, tuple(consequents)))
    try:
        return Ruleset(inputs, outputs, tuple(rules), Implication(implication))
    except DefinitionError as error:
        raise reader.fail("$", str(error)) from None


def loads(text: str, source: str = "<json>") -> Ruleset:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise RulesetSyntaxError(error.msg, source, error.lineno, error.colno) from None
    except RecursionError:
        raise RulesetSyntaxError("nested too deeply", source) from None
    return ruleset_from_json(data, source)


def read_text(path: str | Path) -> str:
    """A file's text, with errors that name the file."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except IsADirectoryError:
        raise FuzzyevoError(f"{path}: is a directory, not a file") from None
    except OSError as error:
        raise FuzzyevoError(f"{path}: cannot read ({error.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise RulesetSyntaxError("not UTF-8 text", str(path), line) from None


def load_ruleset(path: str | Path) -> Ruleset:
    """A ruleset from a ``.json`` definition or a text file in the ruleset language."""
    from fuzzyevo.fuzzy.language import parse_ruleset

    text = read_text(path)
    if str(path).endswith(".json"):
        return loads(text, str(path))
    return parse_ruleset(text, str(path))
