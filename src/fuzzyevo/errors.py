"""The project's own exception types.

Every error that reaches a user is a :class:`FuzzyevoError`; the command line
prints its one-line message and exits with status 2.
"""

from __future__ import annotations

import re

#: A message is one line; a run of non-space characters longer than this (a token of
#: a 10 MB line, say) is shortened so the line stays readable.
LONGEST_WORD = 200


def _one_line(message: str) -> str:
    message = " ".join(message.splitlines())
    return re.sub(
        rf"\S{{{LONGEST_WORD + 1},}}",
        lambda m: f"{m.group()[:60]}...({len(m.group())} characters)",
        message,
    )


class FuzzyevoError(Exception):
    """Base class of every error fuzzyevo raises on purpose. Its message is always one
    readable line."""

    def __init__(self, message: str = "", *args: object) -> None:
        super().__init__(_one_line(str(message)), *args)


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


class UnknownVariableError(RulesetSyntaxError):
    """A ruleset naming a variable that its context does not have. ``name`` and
    ``role`` ("input" or "output") let a caller that knows more of the context (the
    controller, the dims) name the likely cause: :meth:`because`."""

    def __init__(
        self,
        name: str,
        role: str,
        suggestion: str = "",
        source: str = "<input>",
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.name = name
        self.role = role
        super().__init__(f"unknown variable {name!r}{suggestion}", source, line, column)

    def because(self, cause: str) -> UnknownVariableError:
        """The same error at the same place, naming ``cause`` instead of the nearest
        name (a cause the caller knows says more than a near spelling)."""
        return UnknownVariableError(
            self.name, self.role, f": {cause}", self.source, self.line, self.column
        )


class MappingError(FuzzyevoError):
    """A genome that does not map to a complete derivation."""


class UsageError(FuzzyevoError):
    """Bad command-line arguments; ``prog`` names the (sub)command, which prefixes the
    message."""

    def __init__(self, prog: str, message: str) -> None:
        super().__init__(message)
        self.prog = prog


class ExperimentError(FuzzyevoError):
    """A malformed experiment file."""
