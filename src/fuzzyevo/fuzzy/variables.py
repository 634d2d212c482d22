"""Linguistic variables: a crisp range with named terms."""

from __future__ import annotations

from dataclasses import dataclass

from fuzzyevo.errors import DefinitionError
from fuzzyevo.fuzzy.terms import Term


@dataclass(frozen=True)
class Variable:
    """A linguistic variable.

    Attributes:
        name: e.g. ``collision-dir``; matched case-insensitively.
        low, high: the crisp range (the universe of discourse). Inputs outside it are
            not an error: memberships stay at their end values.
        terms: the linguistic values; names are unique, case-insensitively.
        default: for an output, the crisp value given when no rule fires for it
            (``None``: the middle of the range). Ignored for inputs.
    """

    name: str
    low: float
    high: float
    terms: tuple[Term, ...]
    default: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "terms", tuple(self.terms))
        object.__setattr__(self, "low", float(self.low))
        object.__setattr__(self, "high", float(self.high))
        if not self.name or any(c.isspace() or c in "()#,:" for c in self.name):
            raise DefinitionError(f"bad variable name {self.name!r}")
        if not self.high > self.low:
            raise DefinitionError(f"variable {self.name}: range [{self.low}, {self.high}] is empty")
        if not self.terms:
            raise DefinitionError(f"variable {self.name}: has no terms")
        seen: set[str] = set()
        for term in self.terms:
            key = term.name.upper()
            if key in seen:
                raise DefinitionError(f"variable {self.name}: term {term.name} defined twice")
            seen.add(key)
            if term.points[0][0] < self.low or term.points[-1][0] > self.high:
                raise DefinitionError(
                    f"variable {self.name}: term {term.name} leaves the range "
                    f"[{self.low}, {self.high}]"
                )
            if term.integrals(self.low, self.high)[0] <= 0.0:
                raise DefinitionError(f"variable {self.name}: term {term.name} has zero area")
        if self.default is not None:
            object.__setattr__(self, "default", float(self.default))
            if not self.low <= self.default <= self.high:
                raise DefinitionError(f"variable {self.name}: default outside the range")

    def __hash__(self) -> int:
        # Variables key the compiler's caches (consequent sets, column tables) and are
        # immutable: the hash, which walks every term's points, is computed once.
        cached = self.__dict__.get("_hash")
        if cached is None:
            cached = hash((self.name, self.low, self.high, self.terms, self.default))
            object.__setattr__(self, "_hash", cached)
        return cached

    @property
    def fallback(self) -> float:
        """The value an output takes when no rule fires for it."""
        return self.default if self.default is not None else 0.5 * (self.low + self.high)

    def term_index(self, name: str) -> int:
        """Position of the term called ``name`` (case-insensitive); KeyError if none."""
        key = name.upper()
        for i, term in enumerate(self.terms):
            if term.name.upper() == key:
                return i
        raise KeyError(name)

    def term(self, name: str) -> Term:
        return self.terms[self.term_index(name)]

    @property
    def term_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.terms)
