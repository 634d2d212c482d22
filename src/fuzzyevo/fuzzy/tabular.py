"""CSV in, CSV out: batch inference for the ``infer`` command."""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from fuzzyevo.errors import RulesetSyntaxError
from fuzzyevo.fuzzy.batch import infer_batch
from fuzzyevo.fuzzy.compiled import compile_rulesets
from fuzzyevo.fuzzy.rules import Ruleset


def read_states(text: str, ruleset: Ruleset, source: str = "<stdin>") -> np.ndarray:
    """Rows of input values in the ruleset's input order; the header names the columns
    (case-insensitive, extra columns ignored, every input required)."""
    reader = csv.reader(io.StringIO(text, newline=""))  # "\r\n", "\r" and "\n" all end rows
    try:
        rows = list(reader)
    except csv.Error as error:
        raise RulesetSyntaxError(f"not CSV: {error}", source, reader.line_num) from None
    while rows and not any(cell.strip() for cell in rows[-1]):
        rows.pop()
    if not rows:
        raise RulesetSyntaxError("no CSV header", source, 1)
    header = [h.strip().lower() for h in rows[0]]
    columns = []
    for variable in ruleset.inputs:
        if variable.name.lower() not in header:
            raise RulesetSyntaxError(f"the header has no column {variable.name}", source, 1)
        columns.append(header.index(variable.name.lower()))
    states = np.empty((len(rows) - 1, len(columns)))
    for r, row in enumerate(rows[1:]):
        line = r + 2
        if len(row) != len(header):
            raise RulesetSyntaxError(
                f"{len(row)} fields, the header has {len(header)}", source, line
            )
        for c, column in enumerate(columns):
            cell = row[column].strip()
            try:
                value = float(cell)
            except ValueError:
                raise RulesetSyntaxError(
                    f"column {ruleset.inputs[c].name}: {cell!r} is not a number", source, line
                ) from None
            if not math.isfinite(value):
                raise RulesetSyntaxError(
                    f"column {ruleset.inputs[c].name}: {cell!r} is not finite", source, line
                )
            states[r, c] = value
    return states


def infer_csv(ruleset: Ruleset, text: str, source: str = "<stdin>") -> str:
    """Crisp outputs and ``<output>.fired`` flags (1/0), one row per input row."""
    states = read_states(text, ruleset, source)
    values, fired = infer_batch(compile_rulesets([ruleset]), states)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    names = [v.name for v in ruleset.outputs]
    writer.writerow(names + [f"{n}.fired" for n in names])
    for value_row, fired_row in zip(values, fired, strict=True):
        writer.writerow([repr(float(v)) for v in value_row] + [int(f) for f in fired_row])
    return out.getvalue()
