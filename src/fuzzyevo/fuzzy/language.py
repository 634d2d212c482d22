"""The ruleset language: readable text, and the paper's grammar phenotype form.

Text form, one rule or declaration per line, ``#`` starts a comment::

    INPUT goal-dir -1 1                       # optional declarations; variables
      TERM LEFT (-0.55, 0) (-0.45, 1) (-0.2, 1) (-0.1, 0)   # not declared come
    OUTPUT steer-dir -1 1 DEFAULT 0          # from the catalog given to the parser
      TERM ...
    IMPLICATION product                       # or minimum; product if absent
    IF time-till-collision IS NOW AND NOT (collision-dir IS VERY LEFT)
       THEN steer-dir IS RIGHT AND steer-speed IS SLOWER      (on one line)

Grammar (keywords and values case-insensitive)::

    rule        := IF antecedent THEN consequent (AND consequent)*
    antecedent  := unit (AND unit)*
    unit        := NOT unit | VERY unit | "(" antecedent ")" | VAR IS hedge* VALUE
    hedge       := NOT | VERY          # "x IS NOT VERY v" = NOT (VERY (x IS v))
    consequent  := VAR IS VERY* VALUE

Phenotype form (what the paper's grammars derive)::

    collision-dir( LEFT ) VERY ( goal-dir( CENTER ) ) steer-dir( RIGHT ) ...

A flat sequence of antecedent items (``var( VALUE )``, ``VERY ( ... )``,
``NOT ( ... )`` over input variables) and consequent items (over outputs; ``VERY``
around consequents squares each of them). Each rule is a run of antecedent items,
ANDed, followed by a run of consequent items; a rule ends where an antecedent
follows a consequent.
"""

# Over 500 lines on purpose: the text form's parser, the phenotype form's parser and the
# printers share one tokenizer, cursor and scope, and the two forms must accept and
# print the same language; kept in one module so that a change to one is made to both.

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from fuzzyevo.errors import DefinitionError, RulesetSyntaxError, UnknownVariableError
from fuzzyevo.fuzzy.catalogs import CATALOGS, DEFAULT_CATALOG, Catalog
from fuzzyevo.fuzzy.expressions import And, Atom, Expression, Not, Very, conjoin
from fuzzyevo.fuzzy.rules import Consequent, Implication, Rule, Ruleset
from fuzzyevo.fuzzy.terms import Term
from fuzzyevo.fuzzy.variables import Variable
from fuzzyevo.registry import did_you_mean

KEYWORDS = {
    "IF",
    "THEN",
    "AND",
    "IS",
    "NOT",
    "VERY",
    "INPUT",
    "OUTPUT",
    "TERM",
    "DEFAULT",
    "IMPLICATION",
}

_TOKEN = re.compile(
    r"""
    (?P<space>[ \t\r\f\v]+)
  | (?P<number>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)
  | (?P<word>[A-Za-z_][A-Za-z0-9_\-]*)
  | (?P<punct>[(),])
""",
    re.VERBOSE,
)


@dataclass(frozen=True)
class Token:
    kind: str  # "word", "number", "punct", "end"
    text: str
    line: int
    column: int

    @property
    def upper(self) -> str:
        return self.text.upper()


def tokenize(text: str, source: str, line: int = 1, first_column: int = 1) -> list[Token]:
    """Tokens of one line (comments already removed), ending with an "end" token."""
    tokens: list[Token] = []
    position = 0
    while position < len(text):
        match = _TOKEN.match(text, position)
        if match is None:
            raise RulesetSyntaxError(
                f"unexpected character {text[position]!r}", source, line, first_column + position
            )
        kind = match.lastgroup
        assert kind is not None
        if kind != "space":
            tokens.append(Token(kind, match.group(), line, first_column + position))
        position = match.end()
    tokens.append(Token("end", "", line, first_column + len(text)))
    return tokens


class _Cursor:
    def __init__(self, tokens: list[Token], source: str) -> None:
        self.tokens = tokens
        self.index = 0
        self.source = source

    @property
    def peek(self) -> Token:
        return self.tokens[self.index]

    def next(self) -> Token:
        token = self.tokens[self.index]
        if token.kind != "end":
            self.index += 1
        return token

    def error(self, message: str, token: Token | None = None) -> RulesetSyntaxError:
        token = token or self.peek
        return RulesetSyntaxError(message, self.source, token.line, token.column)

    def keyword(self, word: str) -> bool:
        if self.peek.kind == "word" and self.peek.upper == word:
            self.index += 1
            return True
        return False

    def expect_keyword(self, word: str, context: str) -> None:
        if not self.keyword(word):
            found = self.peek.text or "end of line"
            raise self.error(f"expected {word} {context}, found {found!r}")

    def expect_punct(self, symbol: str) -> Token:
        token = self.peek
        if token.kind == "punct" and token.text == symbol:
            return self.next()
        raise self.error(f"expected {symbol!r}, found {token.text or 'end of line'!r}")

    def name(self, what: str) -> Token:
        token = self.peek
        if token.kind != "word" or token.upper in KEYWORDS:
            raise self.error(f"expected {what}, found {token.text or 'end of line'!r}")
        return self.next()

    def number(self, what: str) -> float:
        token = self.peek
        if token.kind != "number":
            raise self.error(f"expected {what}, found {token.text or 'end of line'!r}")
        self.next()
        return float(token.text)


class _Scope:
    """Resolves variable and value names, remembering which ones the rules used."""

    def __init__(
        self,
        declared: dict[str, tuple[str, Variable]],
        known: Mapping[str, Variable],
        source: str,
        output_names: frozenset[str] = frozenset(),
        free_names: frozenset[str] = frozenset(),
    ) -> None:
        # With output_names, a known variable's role is fixed (an output if named
        # there, otherwise an input) unless it is one of free_names; without them, and
        # for free names, its first use fixes it.
        self.declared = declared
        self.output_names = output_names
        self.free_names = free_names
        self.known = {k.lower(): v for k, v in known.items()}
        self.source = source
        self.used_inputs: dict[str, Variable] = {}
        self.used_outputs: dict[str, Variable] = {}

    def variable(self, token: Token, role: str) -> Variable:
        key = token.text.lower()
        if key in self.declared:
            declared_role, variable = self.declared[key]
            if declared_role != role:
                raise self._role_error(token, variable.name, declared_role)
        elif key in self.known:
            variable = self.known[key]
            if self.output_names and key not in self.free_names:
                known_role = "output" if key in self.output_names else "input"
                if known_role != role:
                    raise self._role_error(token, variable.name, known_role)
            other = self.used_outputs if role == "input" else self.used_inputs
            if key in other:
                raise self._role_error(
                    token, variable.name, "output" if role == "input" else "input"
                )
        else:
            names = [v.name for _, v in self.declared.values()]
            names += [v.name for v in self.known.values()]
            raise UnknownVariableError(
                token.text,
                role,
                did_you_mean(token.text.lower(), names),
                self.source,
                token.line,
                token.column,
            )
        (self.used_inputs if role == "input" else self.used_outputs)[key] = variable
        return variable

    def _role_error(self, token: Token, name: str, actual: str) -> RulesetSyntaxError:
        message = (
            f"{name} is an input: it cannot be a consequent"
            if actual == "input"
            else f"{name} is an output: it cannot be tested in a condition"
        )
        return RulesetSyntaxError(message, self.source, token.line, token.column)

    def value(self, variable: Variable, token: Token) -> str:
        try:
            return variable.term(token.text).name
        except KeyError:
            names = ", ".join(variable.term_names)
            near = did_you_mean(token.text.upper(), variable.term_names)
            raise RulesetSyntaxError(
                f"{variable.name} has no value {token.text!r}{near} ({names})",
                self.source,
                token.line,
                token.column,
            ) from None


def _parse_unit(cursor: _Cursor, scope: _Scope) -> Expression:
    if cursor.keyword("NOT"):
        return Not(_parse_unit(cursor, scope))
    if cursor.keyword("VERY"):
        return Very(_parse_unit(cursor, scope))
    if cursor.peek.kind == "punct" and cursor.peek.text == "(":
        cursor.next()
        inner = _parse_antecedent(cursor, scope)
        cursor.expect_punct(")")
        return inner
    variable = scope.variable(cursor.name("a variable"), "input")
    cursor.expect_keyword("IS", f"after {variable.name}")
    hedges: list[str] = []
    while cursor.peek.kind == "word" and cursor.peek.upper in ("NOT", "VERY"):
        hedges.append(cursor.next().upper)
    expression: Expression = Atom(variable.name, scope.value(variable, cursor.name("a value")))
    for hedge in reversed(hedges):
        expression = Not(expression) if hedge == "NOT" else Very(expression)
    return expression


def _parse_antecedent(cursor: _Cursor, scope: _Scope) -> Expression:
    units = [_parse_unit(cursor, scope)]
    while cursor.keyword("AND"):
        units.append(_parse_unit(cursor, scope))
    return conjoin(*units)


def _parse_consequent(cursor: _Cursor, scope: _Scope) -> Consequent:
    variable = scope.variable(cursor.name("an output variable"), "output")
    cursor.expect_keyword("IS", f"after {variable.name}")
    very = 0
    while cursor.keyword("VERY"):
        very += 1
    if cursor.peek.kind == "word" and cursor.peek.upper == "NOT":
        raise cursor.error("NOT cannot apply to a consequent")
    return Consequent(variable.name, scope.value(variable, cursor.name("a value")), very)


def _parse_rule(cursor: _Cursor, scope: _Scope) -> Rule:
    cursor.expect_keyword("IF", "at the start of a rule")
    antecedent = _parse_antecedent(cursor, scope)
    if not cursor.keyword("THEN"):
        found = cursor.peek.text or "end of line"
        raise cursor.error(f"missing THEN (found {found!r})")
    consequents = [_parse_consequent(cursor, scope)]
    while cursor.keyword("AND"):
        consequents.append(_parse_consequent(cursor, scope))
    if cursor.peek.kind != "end":
        raise cursor.error(f"unexpected {cursor.peek.text!r} after the rule")
    return Rule(antecedent, tuple(consequents))


def _strip_comment(line: str) -> str:
    cut = line.find("#")
    return line if cut < 0 else line[:cut]


@dataclass
class _Declaring:
    role: str
    name: str
    low: float
    high: float
    default: float | None
    terms: list[Term]
    token: Token


def _finish(
    declaring: _Declaring | None, declared: dict[str, tuple[str, Variable]], source: str
) -> None:
    if declaring is None:
        return
    try:
        variable = Variable(
            declaring.name, declaring.low, declaring.high, tuple(declaring.terms), declaring.default
        )
    except DefinitionError as error:
        raise RulesetSyntaxError(
            str(error), source, declaring.token.line, declaring.token.column
        ) from None
    if variable.name.lower() in declared:
        raise RulesetSyntaxError(
            f"variable {variable.name} declared twice",
            source,
            declaring.token.line,
            declaring.token.column,
        )
    declared[variable.name.lower()] = (declaring.role, variable)


def _parse_declaration(cursor: _Cursor, role: str) -> _Declaring:
    name_token = cursor.name("a variable name")
    low = cursor.number("the range's low end")
    high = cursor.number("the range's high end")
    default = cursor.number("a default value") if cursor.keyword("DEFAULT") else None
    if cursor.peek.kind != "end":
        raise cursor.error(f"unexpected {cursor.peek.text!r} in the declaration")
    return _Declaring(role, name_token.text, low, high, default, [], name_token)


def _parse_term(cursor: _Cursor, source: str) -> Term:
    name_token = cursor.name("a term name")
    points: list[tuple[float, float]] = []
    while cursor.peek.kind != "end":
        cursor.expect_punct("(")
        x = cursor.number("x")
        cursor.expect_punct(",")
        mu = cursor.number("a membership")
        cursor.expect_punct(")")
        points.append((x, mu))
    try:
        return Term(name_token.text.upper(), tuple(points))
    except DefinitionError as error:
        raise RulesetSyntaxError(str(error), source, name_token.line, name_token.column) from None


def parse_ruleset(
    text: str,
    source: str = "<text>",
    known: Mapping[str, Variable] | None = None,
    inputs: tuple[Variable, ...] | None = None,
    outputs: tuple[Variable, ...] | None = None,
    catalog: Catalog | None = None,
) -> Ruleset:
    """Parse the text form.

    Variables are the file's own declarations, then ``known`` (with ``known``
    variables a variable's first use fixes its role), or else ``catalog`` (default:
    the catalog named :data:`~fuzzyevo.fuzzy.catalogs.DEFAULT_CATALOG` in
    :data:`~fuzzyevo.fuzzy.catalogs.CATALOGS`, the paper's
    :func:`~fuzzyevo.behaviors.catalog.catalog`, whose commands and DOAs are outputs,
    whose dynamic priorities are outputs of a primitive or inputs of a composite, as
    their first use says, and whose other variables are inputs).
    ``inputs``/``outputs`` fix the ruleset's variables (a task's schema) and are the
    only names allowed; otherwise
    the ruleset's variables are the declared ones and those its rules use, in order
    of appearance.
    """
    roles: frozenset[str] = frozenset()
    free: frozenset[str] = frozenset()
    if inputs is not None or outputs is not None:
        known = {v.name.lower(): v for v in (*(inputs or ()), *(outputs or ()))}
        roles = frozenset(v.name.lower() for v in outputs or ())
    elif known is None:
        chosen = catalog if catalog is not None else CATALOGS.get(DEFAULT_CATALOG)
        known, roles, free = chosen.variables(), chosen.outputs(), chosen.either_role()
    declared: dict[str, tuple[str, Variable]] = {}
    declaring: _Declaring | None = None
    implication = Implication.PRODUCT
    rules: list[Rule] = []
    scope = _Scope(declared, known, source, roles, free)
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw)
        if not line.strip():
            continue
        cursor = _Cursor(tokenize(line, source, number), source)
        head = cursor.peek
        if head.kind == "word" and head.upper == "TERM":
            cursor.next()
            if declaring is None:
                raise cursor.error("TERM outside an INPUT or OUTPUT declaration", head)
            declaring.terms.append(_parse_term(cursor, source))
            continue
        _finish(declaring, declared, source)
        declaring = None
        if head.kind == "word" and head.upper in ("INPUT", "OUTPUT"):
            if rules:
                raise cursor.error("declarations must come before the rules", head)
            cursor.next()
            declaring = _parse_declaration(cursor, head.upper.lower())
        elif head.kind == "word" and head.upper == "IMPLICATION":
            cursor.next()
            word = cursor.name("product or minimum")
            try:
                implication = Implication(word.text.lower())
            except ValueError:
                raise cursor.error(
                    f"implication must be product or minimum, not {word.text!r}", word
                ) from None
        else:
            rules.append(_parse_rule(cursor, scope))
    _finish(declaring, declared, source)
    if inputs is None:
        chosen_inputs = {k: v for k, (r, v) in declared.items() if r == "input"}
        chosen_inputs.update(scope.used_inputs)
        inputs = tuple(chosen_inputs.values())
    if outputs is None:
        chosen_outputs = {k: v for k, (r, v) in declared.items() if r == "output"}
        chosen_outputs.update(scope.used_outputs)
        outputs = tuple(chosen_outputs.values())
    if not outputs:
        raise RulesetSyntaxError("no rules and no output variables", source)
    try:
        return Ruleset(inputs, outputs, tuple(rules), implication)
    except DefinitionError as error:
        raise RulesetSyntaxError(str(error), source) from None


# ---------------------------------------------------------------- printing


def _hedge_chain(expression: Expression) -> tuple[list[str], Expression]:
    hedges: list[str] = []
    while isinstance(expression, Not | Very):
        hedges.append("NOT" if isinstance(expression, Not) else "VERY")
        expression = expression.operand
    return hedges, expression


def format_expression(expression: Expression) -> str:
    """The antecedent in text form (inverse of the parser)."""
    if isinstance(expression, And):
        return " AND ".join(format_expression(o) for o in expression.operands)
    hedges, inner = _hedge_chain(expression)
    if isinstance(inner, Atom):
        return " ".join([inner.variable, "IS", *hedges, inner.term])
    return " ".join(hedges) + " (" + format_expression(inner) + ")"


def format_consequent(consequent: Consequent) -> str:
    return " ".join([consequent.variable, "IS", *["VERY"] * consequent.very, consequent.term])


def format_rule(rule: Rule) -> str:
    return (
        "IF "
        + format_expression(rule.antecedent)
        + " THEN "
        + " AND ".join(format_consequent(c) for c in rule.consequents)
    )


def _format_number(value: float) -> str:
    return repr(float(value)) if value != int(value) else str(int(value))


def format_variable(variable: Variable, role: str) -> list[str]:
    head = f"{role.upper()} {variable.name} {_format_number(variable.low)} "
    head += _format_number(variable.high)
    if role == "output" and variable.default is not None:
        head += f" DEFAULT {_format_number(variable.default)}"
    lines = [head]
    for term in variable.terms:
        points = " ".join(f"({_format_number(x)}, {_format_number(m)})" for x, m in term.points)
        lines.append(f"  TERM {term.name} {points}")
    return lines


def format_ruleset(ruleset: Ruleset, declarations: bool = False) -> str:
    """The ruleset as text; with ``declarations`` the variables are written out too,
    so the file stands alone."""
    lines: list[str] = []
    if declarations:
        for variable in ruleset.inputs:
            lines += format_variable(variable, "input")
        for variable in ruleset.outputs:
            lines += format_variable(variable, "output")
    if ruleset.implication is not Implication.PRODUCT:
        lines.append(f"IMPLICATION {ruleset.implication.value}")
    lines += [format_rule(r) for r in ruleset.rules]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- phenotype form

#: One item of a phenotype: a condition ``("ant", Expression)`` or a consequent
#: ``("cons", Consequent)``.
PhenotypeItem = tuple[str, Expression | Consequent]


def _phenotype_items(cursor: _Cursor, scope: _Scope, closing: bool) -> list[PhenotypeItem]:
    items: list[PhenotypeItem] = []
    while True:
        token = cursor.peek
        if token.kind == "end":
            if closing:
                raise cursor.error("missing ')'")
            return items
        if token.kind == "punct" and token.text == ")":
            if not closing:
                raise cursor.error("unbalanced ')'")
            return items
        if token.kind != "word":
            raise cursor.error(f"unexpected {token.text!r}")
        cursor.next()
        if token.upper in ("VERY", "NOT"):
            cursor.expect_punct("(")
            inner = _phenotype_items(cursor, scope, closing=True)
            cursor.expect_punct(")")
            if not inner:
                raise cursor.error(f"empty {token.upper} ( )", token)
            kinds = {kind for kind, _ in inner}
            if len(kinds) > 1:
                raise cursor.error(f"{token.upper} ( ) mixes conditions and consequents", token)
            if kinds == {"cons"}:
                if token.upper == "NOT":
                    raise cursor.error("NOT cannot apply to a consequent", token)
                for _, consequent in inner:
                    assert isinstance(consequent, Consequent)
                    items.append(
                        (
                            "cons",
                            Consequent(consequent.variable, consequent.term, consequent.very + 1),
                        )
                    )
            else:
                conditions: list[Expression] = []
                for _, condition in inner:
                    assert not isinstance(condition, Consequent)
                    conditions.append(condition)
                body = conjoin(*conditions)
                items.append(("ant", Not(body) if token.upper == "NOT" else Very(body)))
            continue
        cursor.expect_punct("(")
        value_token = cursor.name("a value")
        cursor.expect_punct(")")
        key = token.text.lower()
        is_output = (key in scope.declared and scope.declared[key][0] == "output") or (
            key not in scope.declared and key in scope.known and key in scope.output_names
        )
        if is_output:
            variable = scope.variable(token, "output")
            items.append(("cons", Consequent(variable.name, scope.value(variable, value_token))))
        else:
            variable = scope.variable(token, "input")
            items.append(("ant", Atom(variable.name, scope.value(variable, value_token))))


def parse_phenotype(
    text: str,
    inputs: tuple[Variable, ...],
    outputs: tuple[Variable, ...],
    source: str = "<phenotype>",
    implication: Implication = Implication.PRODUCT,
) -> Ruleset:
    """Parse the paper's phenotype form into a ruleset over ``inputs`` and ``outputs``."""
    known = {v.name.lower(): v for v in (*inputs, *outputs)}
    scope = _Scope({}, known, source, frozenset(v.name.lower() for v in outputs))
    items: list[PhenotypeItem] = []
    for number, line in enumerate(text.splitlines() or [""], start=1):
        cursor = _Cursor(tokenize(line, source, number), source)
        items += _phenotype_items(cursor, scope, closing=False)
    return Ruleset(inputs, outputs, rules_from_items(items, source), implication)


def rules_from_items(items: list[PhenotypeItem], source: str) -> tuple[Rule, ...]:
    """A phenotype's flat sequence of conditions ("ant") and consequents ("cons") as
    rules: each run of conditions, ANDed, implies the consequents after it."""
    rules: list[Rule] = []
    antecedents: list[Expression] = []
    consequents: list[Consequent] = []
    for kind, item in items:
        if kind == "ant":
            if consequents:
                rules.append(Rule(conjoin(*antecedents), tuple(consequents)))
                antecedents, consequents = [], []
            assert not isinstance(item, Consequent)
            antecedents.append(item)
        else:
            if not antecedents:
                raise RulesetSyntaxError("a consequent with no condition before it", source)
            assert isinstance(item, Consequent)
            consequents.append(item)
    if antecedents:
        if not consequents:
            raise RulesetSyntaxError("the last rule has no consequent", source)
        rules.append(Rule(conjoin(*antecedents), tuple(consequents)))
    return tuple(rules)


def format_phenotype(ruleset: Ruleset) -> str:
    """The ruleset in the paper's phenotype form (one rule per line)."""

    def expression(e: Expression) -> str:
        if isinstance(e, Atom):
            return f"{e.variable}( {e.term} )"
        if isinstance(e, And):
            return " ".join(expression(o) for o in e.operands)
        word = "NOT" if isinstance(e, Not) else "VERY"
        return f"{word} ( {expression(e.operand)} )"

    def consequent(c: Consequent) -> str:
        text = f"{c.variable}( {c.term} )"
        for _ in range(c.very):
            text = f"VERY ( {text} )"
        return text

    return (
        "\n".join(
            expression(r.antecedent) + " " + " ".join(consequent(c) for c in r.consequents)
            for r in ruleset.rules
        )
        + "\n"
    )
