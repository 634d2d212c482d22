"""Handlers of the commands that draw: view (an HTML page of episodes) and plot-rules
(a ruleset's sets and, along one episode, its rules' firing strengths)."""

from __future__ import annotations

import argparse

from fuzzyevo.commands.simulate import simulation_report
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
    report, _ = simulation_report(args, record=True, why=True, prog="view")
    heading = f"{args.task} {args.dims}D, {args.controller}"
    recording = report.recording
    assert recording is not None  # why=True records it
    written = view_report(
        args.html, report, recording.shares, recording.primitives, heading=heading
    )
    worlds = len(report.indices)
    what = (
        f"{worlds} team worlds of {report.agents} agents"
        if report.agents > 1
        else f"{worlds} episodes"
    )
    print(f"written: {written} ({what})")
    return 0


def cmd_plot_rules(args: argparse.Namespace) -> int:
    from fuzzyevo.viz.files import check_output
    from fuzzyevo.viz.rules import FIGURE_SUFFIXES, episode_firing, plot_rules

    check_output(args.out, "--out", FIGURE_SUFFIXES)  # before anything runs
    if args.task is None:
        for option, value in (("--envs", args.envs), ("--controller", args.controller)):
            if value is not None:
                raise FuzzyevoError(f"{option}: needs --task (the episode's task)")
        from fuzzyevo.fuzzy.serialization import load_ruleset

        ruleset = load_ruleset(args.rules)
        written = plot_rules(args.out, ruleset, title=str(args.rules))
        print(f"written: {written} ({len(ruleset.inputs) + len(ruleset.outputs)} variables)")
        return 0
    from fuzzyevo.behaviors.evaluation import parse_env_range, simulation_controller
    from fuzzyevo.behaviors.tasks import task_environments
    from fuzzyevo.world.presets import world_preset

    kind = args.controller or "hierarchy"
    controller, ruleset = simulation_controller(args.task, args.dims, kind, args.rules)
    params = world_preset(args.world_preset)
    environments = task_environments(controller.task, args.dims, params)
    index = 0
    if args.envs is not None:
        chosen = parse_env_range(args.envs, len(environments))
        if len(chosen) != 1:
            raise FuzzyevoError(f"--envs: give one environment, not {args.envs!r}")
        index = chosen[0]
    title = f"env {index}"
    firing = episode_firing(controller, ruleset, environments[index], params, title)
    heading = f"{args.rules}: {args.task} {args.dims}D, {kind}"
    written = plot_rules(args.out, ruleset, firing, heading)
    print(
        f"written: {written} ({len(ruleset.inputs) + len(ruleset.outputs)} variables; "
        f"{len(ruleset.rules)} rules x {firing.strengths.shape[1]} steps of {title}, "
        f"{firing.outcome})"
    )
    return 0
