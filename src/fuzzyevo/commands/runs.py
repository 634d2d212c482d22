"""Handlers of the commands over experiment files and their databases: run,
reproduce, report, protocol."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from fuzzyevo.commands.plans import plan
from fuzzyevo.commands.tools import write_atomically
from fuzzyevo.errors import FuzzyevoError, UsageError


def progress_printer(quiet: bool):
    """A rich progress bar on stderr: runs done, running, ETA, best validation fitness."""
    if quiet:
        return None, None
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(
        TextColumn("[bold]runs"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
        transient=False,
    )
    task = bar.add_task("runs", total=None, status="")

    def update(progress) -> None:
        eta = progress.eta_seconds
        status = (
            f"running {progress.running}, best validation "
            f"{progress.best_validation:.1f}, ETA "
            + (f"{eta / 60:.1f} min" if eta is not None else "?")
        )
        bar.update(task, total=progress.total, completed=progress.done, status=status)

    return bar, update


def with_progress(quiet: bool, call):
    """``call(update)`` with the progress bar shown meanwhile (unless ``quiet``)."""
    bar, update = progress_printer(quiet)
    try:
        if bar:
            bar.start()
        return call(update)
    finally:
        if bar:
            bar.stop()


def cmd_run(args: argparse.Namespace) -> int:
    from fuzzyevo.experiment.grid import load_experiment
    from fuzzyevo.experiment.runner import run_experiment

    if args.db is None and not args.dry_run:
        raise UsageError("fuzzyevo run", "the following arguments are required: --db")
    # a file whose blocks name experiments (experiment = NAME) is several experiments
    experiments = load_experiment(args.experiment).parts()
    if args.dry_run:
        for experiment in experiments:
            print("\n".join(plan(experiment)))
        if len(experiments) > 1:
            print(f"in all: {sum(e.run_count for e in experiments)} runs")
        return 0
    from fuzzyevo.report.protocol import freeze, read_protocol_file

    given = read_protocol_file(args.protocol) if args.protocol else None
    if given is not None and given.data.get("experiment") not in [e.name for e in experiments]:
        raise FuzzyevoError(
            f"{given.path}: experiment: the protocol of {given.data.get('experiment')!r}, "
            f"not of {' or '.join(repr(e.name) for e in experiments)}"
        )

    def mine(experiment: Any) -> Any:
        return given if given is not None and given.data["experiment"] == experiment.name else None

    for experiment in experiments:  # every check before the first run of any
        freeze(experiment, args.db, mine(experiment), check_only=True)
    status = 0
    for experiment in experiments:

        def store_rules(e: Any = experiment) -> None:
            print(freeze(e, args.db, mine(e)))

        summary = with_progress(
            args.quiet,
            lambda update, e=experiment, rules=store_rules: run_experiment(
                e, args.db, args.workers, args.scheduler, update, before_first_write=rules
            ),
        )
        state = (
            "interrupted; run the same command again to resume" if summary.interrupted else "done"
        )
        print(
            f"{experiment.name}: {summary.already_done + summary.finished_now} of "
            f"{summary.runs} runs finished ({summary.finished_now} now, "
            f"{summary.seconds:.1f} s); {state}"
        )
        if experiment.skipped:
            print("skipped: " + ", ".join(experiment.skipped))
        for failure in summary.failures:
            print(f"failed: {failure}", file=sys.stderr)
        if summary.interrupted:
            return 130
        status = 1 if summary.failures else status
    return status


def cmd_reproduce(args: argparse.Namespace) -> int:
    from fuzzyevo.reproduce import reproduce
    from fuzzyevo.world.presets import DEFAULT_PRESET

    out = args.out or "results/" + ("quick" if args.quick else "paper") + (
        "" if args.world_preset == DEFAULT_PRESET else f"-{args.world_preset}"
    )
    outcome = with_progress(
        args.quiet,
        lambda update: reproduce(
            out,
            args.quick,
            args.workers,
            args.scheduler,
            update,
            args.world_preset,
            why=True if args.why else None,
        ),
    )
    grid = outcome.grid
    print(
        f"{outcome.experiment.name}: {grid.already_done + grid.finished_now} of {grid.runs} runs "
        f"finished ({grid.finished_now} now, {grid.seconds:.1f} s)"
    )
    for failure in grid.failures:
        print(f"failed: {failure}", file=sys.stderr)
    if outcome.report is None:
        print("the grid is not complete: run the same command again to resume", file=sys.stderr)
        return 130 if grid.interrupted else 1
    print(f"report: {outcome.report}")
    print(outcome.phases_line())
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from fuzzyevo.report import compare_groups, write_report
    from fuzzyevo.report.data import choose_experiment

    if args.worlds:
        return _worlds_report(args)
    if args.note:
        raise UsageError("fuzzyevo report", "--note goes with --worlds")
    if args.out is None and args.compare is None:
        raise UsageError("fuzzyevo report", "give --out DIR, --compare A B, or both")
    if args.robustness:
        return _robustness_report(args)
    experiment = choose_experiment(args.db, args.experiment)  # before anything is written
    comparison = None
    if args.compare is not None:  # also before anything is written: the names must match
        first, second = args.compare
        comparison = compare_groups(args.db, first, second, experiment)
    if args.replay:
        from fuzzyevo.experiment.baselines import compute_baselines
        from fuzzyevo.experiment.replay import replay_best, survey_initial_populations
        from fuzzyevo.store import Store

        with Store(args.db, create=False) as store:
            replay_best(store, experiment)
            survey_initial_populations(store, experiment)
            compute_baselines(store, experiment)
    if comparison is not None:
        print(comparison)
    if args.out is not None:
        print(f"report: {write_report(args.db, args.out, experiment, why=not args.no_why)}")
    return 0


def _worlds_report(args: argparse.Namespace) -> int:
    from fuzzyevo.report import check_out, check_worlds, match_experiments, write_worlds

    if args.out is None or args.compare is not None or args.experiment is not None:
        raise UsageError(
            "fuzzyevo report", "--worlds takes --out DIR (not --compare or --experiment)"
        )
    if args.robustness:
        raise UsageError("fuzzyevo report", "--worlds and --robustness are two reports: give one")
    # before anything is written: the names, the directory, one world per experiment
    names = match_experiments(args.db, args.worlds)
    check_out(args.out)
    check_worlds(args.db, names)
    if args.replay:
        from fuzzyevo.experiment.baselines import compute_baselines
        from fuzzyevo.store import Store

        with Store(args.db, create=False) as store:
            for name in names:
                compute_baselines(store, name, equal_doa=True)
    print(f"report: {write_worlds(args.db, args.out, names, note=args.note)}")
    return 0


def _robustness_report(args: argparse.Namespace) -> int:
    from fuzzyevo.report.data import experiment_names
    from fuzzyevo.report.robustness import write_robustness

    if args.out is None or args.compare is not None or args.experiment is not None:
        raise UsageError("fuzzyevo report", "--robustness takes --out DIR (every experiment)")
    names = experiment_names(args.db)
    if args.replay:
        from fuzzyevo.experiment.baselines import compute_baselines
        from fuzzyevo.experiment.replay import replay_best, survey_initial_populations
        from fuzzyevo.store import Store

        with Store(args.db, create=False) as store:
            for name in names:
                replay_best(store, name)
                survey_initial_populations(store, name)
                compute_baselines(store, name)
    print(f"report: {write_robustness(args.db, args.out, names)}")
    return 0


def cmd_protocol(args: argparse.Namespace) -> int:
    from fuzzyevo.experiment.grid import load_experiment
    from fuzzyevo.report.protocol import experiment_protocol

    parts = load_experiment(args.experiment).parts()
    names = [e.name for e in parts]
    if args.part is None and len(parts) > 1:
        raise UsageError(
            "fuzzyevo protocol",
            f"{args.experiment} holds the experiments {', '.join(names)}: "
            "choose one with --experiment NAME",
        )
    if args.part is not None and args.part not in names:
        raise FuzzyevoError(
            f"--experiment: {args.experiment} has no experiment {args.part!r} "
            f"(it has {', '.join(names)})"
        )
    experiment = next(e for e in parts if args.part in (None, e.name))
    text = experiment_protocol(experiment)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    write_atomically(Path(args.out), text)
    print(f"protocol of {experiment.name}: {args.out}")
    return 0
