"""Antecedent expressions: atoms, conjunction, NOT and VERY, nested to any depth.

Semantics (Zadeh):

    mu(var IS value) = membership of the crisp input in the term
    mu(a AND b)      = min(mu(a), mu(b))
    mu(NOT a)        = 1 - mu(a)
    mu(VERY a)       = mu(a) ** 2

A conjunction is n-ary and flat (``And(And(a, b), c)`` is built as ``And(a, b, c)``),
which is the same function since min is associative; this gives every expression
one canonical tree, so parsing the printed form returns an equal object.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass


@dataclass(frozen=True)
class Atom:
    """``variable IS term``."""

    variable: str
    term: str


@dataclass(frozen=True)
class Not:
    operand: Expression


@dataclass(frozen=True)
class Very:
    operand: Expression


@dataclass(frozen=True)
class And:
    """Conjunction of two or more operands, none of which is itself an ``And``."""

    operands: tuple[Expression, ...]

    def __post_init__(self) -> None:
        if len(self.operands) < 2 or any(isinstance(o, And) for o in self.operands):
            raise ValueError("And needs two or more operands that are not And: use conjoin()")


Expression = Atom | Not | Very | And


def conjoin(*operands: Expression) -> Expression:
    """The flat conjunction of ``operands`` (a single operand is returned as it is)."""
    flat: list[Expression] = []
    for operand in operands:
        if isinstance(operand, And):
            flat.extend(operand.operands)
        else:
            flat.append(operand)
    if not flat:
        raise ValueError("conjoin() needs at least one operand")
    return flat[0] if len(flat) == 1 else And(tuple(flat))


def atoms(expression: Expression) -> Iterator[Atom]:
    """Every atom of the expression, left to right."""
    if isinstance(expression, Atom):
        yield expression
    elif isinstance(expression, And):
        for operand in expression.operands:
            yield from atoms(operand)
    else:
        yield from atoms(expression.operand)


def evaluate(expression: Expression, degree: Callable[[Atom], float]) -> float:
    """Truth degree of ``expression``, given the degree of each atom."""
    if isinstance(expression, Atom):
        return degree(expression)
    if isinstance(expression, And):
        return min(evaluate(o, degree) for o in expression.operands)
    value = evaluate(expression.operand, degree)
    return 1.0 - value if isinstance(expression, Not) else value * value


def depth(expression: Expression) -> int:
    """Nesting depth (an atom has depth 1)."""
    if isinstance(expression, Atom):
        return 1
    if isinstance(expression, And):
        return 1 + max(depth(o) for o in expression.operands)
    return 1 + depth(expression.operand)
