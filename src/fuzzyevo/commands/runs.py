"""Handlers of the commands that simulate and evolve: simulate, run, reproduce, report,
evolve, environments."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from fuzzyevo.commands.plans import plan, world_note
from fuzzyevo.commands.tools import check_writable, write_atomically
from fuzzyevo.errors import FuzzyevoError, UsageError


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


def cmd_evolve(args: argparse.Namespace) -> int:
    from fuzzyevo.behaviors.abstractions import LEVELS
    from fuzzyevo.behaviors.evaluation import parse_world_overrides, run_hierarchy
    from fuzzyevo.experiment.evolution import RunResult, evolve, phenotype_ruleset
    from fuzzyevo.experiment.parameters import GEParams, RunSpec
    from fuzzyevo.fuzzy.language import format_ruleset

    overrides = {
        k: v
        for k, v in (
            ("generations", args.generations),
            ("population", args.population),
            ("training_folds", args.training_folds),
        )
        if v is not None
    }
    try:
        ge = GEParams(**overrides)
    except FuzzyevoError as error:  # named as the option is spelt: --training-folds
        option = str(error).split()[0].replace("_", "-")
        raise FuzzyevoError(f"--{option}: {error}") from None
    environments = environment_file(args.environments)
    world = team_arguments(args, parse_world_overrides(args.world, args.world_preset), "evolve")
    if (args.fusion is not None or args.fusion_cut is not None) and args.controller not in LEVELS:
        raise FuzzyevoError(
            f"--fusion: needs a composite controller ({', '.join(LEVELS)}); "
            f"{args.controller} fuses nothing"
        )
    hierarchy = run_hierarchy(
        args.task,
        args.dims,
        args.hierarchy,
        args.primitive,
        fusion=args.fusion,
        fusion_cut=args.fusion_cut,
    )
    spec = RunSpec(
        args.task,
        args.dims,
        args.controller,
        args.seed,
        ge,
        world,
        hierarchy,
        environments=environments,
    )
    if args.out:
        check_writable(Path(args.out))  # before a run of minutes, not after it
    training = " ".join(str(f) for f in spec.train_folds)
    print(f"{spec.label}: folds train {training}, validation {spec.folds[1]}, test {spec.folds[2]}")
    if environments:
        print(f"environments {environments.describe()}")
    print(
        f"{'gen':>4} {'best':>8} {'mean':>8} {'median':>8} {'distinct':>8} {'BoG valid':>9} "
        f"{'rules':>5}"
    )

    def show(r) -> None:
        print(
            f"{r.generation:>4} {r.best:>8.2f} {r.mean:>8.2f} {r.median:>8.2f} "
            f"{r.distinct:>8.0%} {r.bog_validation:>9.2f} {r.bog_rules:>5}",
            flush=True,
        )

    if args.db:
        from fuzzyevo.experiment.grid import Experiment
        from fuzzyevo.experiment.runner import run_experiment
        from fuzzyevo.store import Store

        name = f"evolve {spec.label}"
        if environments:  # another set: another experiment, whatever the file's name
            name += f" environments {environments.sha256[:12]}"
        experiment = Experiment(name, "", "command line", {"spec": spec.as_dict()}, (spec,), ())
        summary = run_experiment(experiment, args.db, workers=1)
        with Store(args.db) as store:
            records, stored = store.run_history(name, spec.key())
        outcome = None if stored is None else RunResult(*stored)
        for record in records:
            show(record)
        if outcome is None:
            for failure in summary.failures:
                print(f"failed: {failure}", file=sys.stderr)
            print("the run did not finish: run the same command again to resume", file=sys.stderr)
            return 130 if summary.interrupted else 1
    else:
        _, outcome = evolve(spec, parallel=True, on_generation=show)
    print(
        f"Best of Run: generation {outcome.bor_generation}, validation "
        f"{outcome.bor_validation:.2f}, testing {outcome.bor_test:.2f}"
    )
    print(outcome.bor_ruleset, end="")
    if args.out:
        header = (
            f"# Best of Run of fuzzyevo evolve {spec.label} (generation "
            f"{outcome.bor_generation}, validation {outcome.bor_validation:.2f}, testing "
            f"{outcome.bor_test:.2f}); world: {world_note(world)}"
            + (f"; environments: {environments.describe()}" if environments else "")
            + "\n"
        )
        ruleset = phenotype_ruleset(spec, outcome.bor_phenotype)
        write_atomically(Path(args.out), header + format_ruleset(ruleset, declarations=True))
        print(f"written: {args.out}")
    return 0


def environment_file(path: str | None):
    """The set of an ``--environments`` file, or None (the standard environments)."""
    if path is None:
        return None
    from fuzzyevo.world.environment_files import read_environment_file

    return read_environment_file(path).environments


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
