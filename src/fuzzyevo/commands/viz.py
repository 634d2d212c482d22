"""Handlers of the commands that draw: view (an HTML page of episodes) and plot-rules
(a ruleset's sets and, along one episode, its rules' firing strengths)."""

from __future__ import annotations

import argparse

from fuzzyevo.commands.runs import simulation_report
from fuzzyevo.errors import FuzzyevoError


def _plotly() -> None:
    try:
        import plotly  # noqa: F401
    except ImportError:
        raise FuzzyevoError(
            "view needs plotly: pip install 'fuzzyevo[viz]' (or pip install plotly)"
        ) from None


def cmd_view(args: argparse.Namespace) -> int:
    from fuzzyevo.viz.files import check_output
    from fuzzyevo.viz.html import HTML_SUFFIXES, view_report

    check_output(args.html, "--html", HTML_SUFFIXES)  # before the simulation runs
    _plotly()
    report, _ = simulation_report(args, record=True)
    heading = f"{args.task} {args.dims}D, {args.controller}"
    written = view_report(args.html, report, heading=heading)
    print(f"written: {written} ({len(report.indices)} episodes)")
    return 0
