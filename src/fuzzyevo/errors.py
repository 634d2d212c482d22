"""The project's own exception types.

Every error that reaches a user is a :class:`FuzzyevoError`; the command line
prints its one-line message and exits with status 2.
"""

from __future__ import annotations


class FuzzyevoError(Exception):
    """Base class of every error fuzzyevo raises on purpose."""


class SourceError(FuzzyevoError):
    """Bad input text, located by source name, line and column (1-based).

    The message reads ``source:line:column: what is wrong``; line or column is
    left out when it is not known.
    """

    def __init__(
        self,
        message: str,
        source: str = "<input>",
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.reason = message
        self.source = source
        self.line = line
        self.column = column
        where = source
        if line is not None:
            where += f":{line}"
            if column is not None:
                where += f":{column}"
        super().__init__(f"{where}: {message}")


class DefinitionError(FuzzyevoError):
    """An inconsistent definition built through the Python API (a term outside
    its variable's range, a rule naming an unknown variable, ...)."""


class GrammarError(SourceError):
    """A malformed or unusable BNF grammar."""


class RulesetSyntaxError(SourceError):
    """A malformed ruleset text, phenotype or JSON definition."""


class MappingError(FuzzyevoError):
    """A genome that does not map to a complete derivation."""
