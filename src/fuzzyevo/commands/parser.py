"""The command line's argument parser: argparse, with the project's errors."""

from __future__ import annotations

import argparse
import re

from fuzzyevo.errors import UsageError
from fuzzyevo.registry import did_you_mean

#: A token such as ``-5,3`` or ``-0.5`` is a value the user typed, not an option.
_NEGATIVE_VALUE = re.compile(r"-[\d.][\d.,eE+-]*")


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (:class:`~fuzzyevo.errors.UsageError`), negative
    numbers as values, and the nearest choice suggested."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(self.prog, message)

    def _parse_optional(self, arg_string):
        # argparse takes "-5,3" for an unknown option and then says "expected one
        # argument"; no option of ours starts with a digit, so such a token is a value.
        if _NEGATIVE_VALUE.fullmatch(arg_string):
            return None
        return super()._parse_optional(arg_string)

    def _check_value(self, action: argparse.Action, value: object) -> None:
        # argparse lists the choices but suggests none (until Python 3.14's
        # suggest_on_error): --world-preset compcat, a command misspelt, ...
        choices = action.choices
        if choices is not None and value not in choices and isinstance(value, str):
            near = did_you_mean(value, [str(c) for c in choices])
            listed = ", ".join(map(repr, choices))
            raise argparse.ArgumentError(
                action, f"invalid choice: {value!r}{near} (choose from {listed})"
            )
        super()._check_value(action, value)
