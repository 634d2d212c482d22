"""Handlers of the commands that simulate a controller or write environments:
simulate, environments (and what they share with the viewers: the simulation a
simulate command describes, its team size, its environment file)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from fuzzyevo.commands.tools import check_writable, write_atomically
from fuzzyevo.errors import FuzzyevoError, UsageError


def environment_file(path: str | None):
    """The set of an ``--environments`` file, or None (the standard environments)."""
    if path is None:
        return None
    from fuzzyevo.world.environment_files import read_environment_file

    return read_environment_file(path).environments


def simulation_report(
    args: argparse.Namespace, record: bool, why: bool = False, prog: str = "simulate"
):
    """Run what simulate's arguments (task, --dims, --controller, --rules, --hierarchy,
    --primitive, --environments, --envs, --world-preset, --world) describe: the
    :class:`~fuzzyevo.behaviors.evaluation.SimulationReport` (``why``: with its
    recording) and the environment file's set (or None). The commands that draw
    episodes share it."""
    from fuzzyevo.behaviors.evaluation import (
        parse_env_range,
        parse_world_overrides,
        run_hierarchy,
        run_simulation,
    )
    from fuzzyevo.world.environments import STANDARD_COUNT

    hierarchy, primitives = args.hierarchy, args.primitive
    if args.fusion is not None or args.fusion_cut is not None:
        if args.controller != "hierarchy":
            raise FuzzyevoError(
                "--fusion: needs --controller hierarchy (a single ruleset fuses nothing)"
            )
        hierarchy = run_hierarchy(
            args.task,
            args.dims,
            hierarchy,
            primitives,
            fusion=args.fusion,
            fusion_cut=args.fusion_cut,
        )
        primitives = None  # swapped in the hierarchy already
    environments = environment_file(args.environments)
    params = team_arguments(args, parse_world_overrides(args.world, args.world_preset), prog)
    count = environments.count // params.agents if environments else STANDARD_COUNT
    indices = parse_env_range(args.envs, count) if args.envs else list(range(count))
    report = run_simulation(
        args.task,
        args.dims,
        args.controller,
        args.rules,
        indices,
        params,
        record=record,
        hierarchy=hierarchy,
        primitives=primitives,
        environments=environments,
        why=why,
    )
    return report, environments


def _file_team_size(path: str) -> int | None:
    """The team size an environment file records (``fuzzyevo environments`` writes
    it for team worlds), or None."""
    from fuzzyevo.world.environment_files import read_environment_file

    generator = read_environment_file(path).generator or {}
    agents = generator.get("agents")
    return agents if isinstance(agents, int) and not isinstance(agents, bool) else None


def team_arguments(args: argparse.Namespace, params: Any, prog: str = "simulate") -> Any:
    """``params`` with the task's team size, or ``--agents K`` (or an environment
    file's) checked against the task: a multi-agent task takes 2 to 16 agents, a
    single-agent task none (:meth:`~fuzzyevo.behaviors.tasks.Task.team_world`)."""
    from fuzzyevo.behaviors.tasks import get_task
    from fuzzyevo.world.teams import TeamError

    task = get_task(args.task)
    given = getattr(args, "agents", None)
    path = getattr(args, "environments", None)
    held = _file_team_size(path) if path else None
    if held is not None:  # a file of team worlds says its team size
        if given is not None and given != held:
            raise UsageError(
                f"fuzzyevo {prog}", f"--agents {given}: {path} holds teams of {held} agents"
            )
        given = held
    try:
        return task.team_world(params, given)
    except TeamError as error:
        if given is None:
            raise
        raise UsageError(f"fuzzyevo {prog}", f"--agents: {error}") from None


def cmd_simulate(args: argparse.Namespace) -> int:
    import json

    from fuzzyevo.viz.files import check_output
    from fuzzyevo.viz.why_plots import check_animation

    # every output path is checked before the simulation, and written whole or not at all
    if args.plot:
        check_output(args.plot, "--plot")
    if args.animate:
        check_animation(args.animate)
    why = bool(args.plot or args.animate or args.why)
    report, environments = simulation_report(args, record=False, why=why)
    params = report.params
    indices = report.indices
    titles = [f"env {i}" for i in indices]
    heading = f"{args.task} {args.dims}D, {args.controller}"
    if args.plot:
        from fuzzyevo.viz.why_plots import plot_why

        assert report.recording is not None  # recorded: why with --plot
        plot_why(args.plot, report.recording, report.environments, titles, params, heading)
    if args.animate:
        from fuzzyevo.viz.why_plots import animate

        assert report.recording is not None
        animate(args.animate, report.recording, report.environments, titles, params, heading)
    if environments and not args.json:
        print(f"environments {environments.describe()}")
    if args.json:
        print(json.dumps(report.as_json(why=args.why), indent=2))
    else:
        print(report.table())
        if args.why:
            print(report.why_table())
    return 0


def cmd_environments(args: argparse.Namespace) -> int:
    from fuzzyevo.behaviors.evaluation import parse_world_overrides
    from fuzzyevo.behaviors.tasks import check_dims, get_task
    from fuzzyevo.world.environment_files import EnvironmentFile, format_environment_file
    from fuzzyevo.world.generators import check_count, generate_environments, task_world
    from fuzzyevo.world.standard import generator_settings

    task = get_task(args.task)
    check_dims(args.dims)
    if args.generator is None:
        args.generator = task.generator
    for option, given in (("--seed", args.seed), ("--count", args.count is not None)):
        if args.generator == "standard" and given:
            raise UsageError(
                "fuzzyevo environments",
                f"{option}: the standard environments have no {option[2:]} (--generator "
                "resampled draws new ones)",
            )
    if args.count is not None:
        try:
            check_count(args.count)
        except FuzzyevoError as error:
            raise UsageError("fuzzyevo environments", f"--count: {error}") from None
    world = team_arguments(
        args, parse_world_overrides(args.world, args.world_preset), "environments"
    )
    if args.out:
        check_writable(Path(args.out))
    environments = generate_environments(
        args.generator, task, args.dims, world, args.seed, args.count
    )
    settings = generator_settings(task_world(task, world), task.hazards)
    made_by: dict[str, Any] = {"name": args.generator, "seed": args.seed}
    if world.agents > 1:  # team worlds: K consecutive environments each
        made_by["agents"] = world.agents
    if args.count is not None:  # only when asked: the file of a request without one is as it was
        made_by["count"] = args.count
    file = EnvironmentFile(environments, task.name, {**made_by, "settings": settings})
    text = format_environment_file(file)
    if args.out:
        write_atomically(Path(args.out), text)
        print(f"written: {args.out} ({environments.summary()})")
    else:
        sys.stdout.write(text)
    return 0
