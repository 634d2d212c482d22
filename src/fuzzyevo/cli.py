"""The ``fuzzyevo`` command: parses arguments and calls the library, nothing more.

Every error the library raises on purpose (:class:`~fuzzyevo.errors.FuzzyevoError`)
and every argument error is printed as one line on stderr, with exit status 2.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from pathlib import Path

from fuzzyevo import __version__
from fuzzyevo.errors import FuzzyevoError


class UsageError(FuzzyevoError):
    """Bad arguments; ``prog`` names the (sub)command, which prefixes the message."""

    def __init__(self, prog: str, message: str) -> None:
        super().__init__(message)
        self.prog = prog


#: A token such as ``-5,3`` or ``-0.5`` is a value the user typed, not an option.
_NEGATIVE_VALUE = re.compile(r"-[\d.][\d.,eE+-]*")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(self.prog, message)

    def _parse_optional(self, arg_string):
        # argparse takes "-5,3" for an unknown option and then says "expected one
        # argument"; no option of ours starts with a digit, so such a token is a value.
        if _NEGATIVE_VALUE.fullmatch(arg_string):
            return None
        return super()._parse_optional(arg_string)


def _cmd_map(args: argparse.Namespace) -> int:
    from fuzzyevo.ge.grammar import load_grammar
    from fuzzyevo.ge.mapping import MappingLimits, map_genome, parse_codons

    grammar = load_grammar(args.grammar, args.notation)
    codons = parse_codons(args.codons, args.codon_bits)
    if args.wrapping == "ponyge2" and not args.no_limits:
        raise UsageError("fuzzyevo map", "--wrapping ponyge2 needs --no-limits")
    limits = None if args.no_limits else MappingLimits(args.max_expansions, args.max_count)
    result = map_genome(grammar, codons, args.max_wraps, limits, args.wrapping)
    if not result.valid:
        print(
            f"invalid: nonterminals remain after {result.codons_used} codons and "
            f"{result.wraps} wraps",
            file=sys.stderr,
        )
        return 1
    print(result.phenotype)
    return 0


def _cmd_infer(args: argparse.Namespace) -> int:
    from fuzzyevo.fuzzy.serialization import load_ruleset
    from fuzzyevo.fuzzy.tabular import infer_csv

    ruleset = load_ruleset(args.rules)
    sys.stdout.write(infer_csv(ruleset, sys.stdin.read()))
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    if args.digest:
        from fuzzyevo.experiment.store import Store, results_digest

        Store(args.rules, create=False).close()  # one clear line if it is not ours
        for table, digest in results_digest(args.rules).items():
            print(f"{digest}  {table}")
        return 0
    if args.csv:
        from fuzzyevo.experiment.store import Store

        with Store(args.rules, create=False) as store:
            for path in store.export_csv(args.csv):
                print(path)
        return 0
    from fuzzyevo.fuzzy.fcl import to_fcl
    from fuzzyevo.fuzzy.language import format_phenotype, format_ruleset
    from fuzzyevo.fuzzy.serialization import dumps, load_ruleset

    ruleset = load_ruleset(args.rules)
    writers = {
        "json": dumps,
        "fcl": lambda r: to_fcl(r, Path(args.rules).stem),
        "text": lambda r: format_ruleset(r, declarations=True),
        "phenotype": format_phenotype,
    }
    text = writers[args.format](ruleset)
    if args.out:
        _write_atomically(Path(args.out), text)
    else:
        sys.stdout.write(text)
    return 0


def _check_writable(path: Path) -> None:
    """Fail now, with one line, if ``path`` cannot be written later."""
    if path.is_dir():
        raise FuzzyevoError(f"{path}: is a directory, not a file")
    if not path.parent.is_dir():
        raise FuzzyevoError(f"{path}: no such directory {path.parent}")


def _write_atomically(path: Path, text: str) -> None:
    """Write the whole file or nothing (a temporary file renamed into place)."""
    temporary = path.with_name(f".{path.name}.tmp")
    try:
        temporary.write_text(text, encoding="utf-8")
        temporary.replace(path)
    except OSError as error:
        temporary.unlink(missing_ok=True)
        raise FuzzyevoError(f"{path}: cannot write ({error.strerror})") from None


def _cmd_demo(args: argparse.Namespace) -> int:
    from fuzzyevo.demo import run_demo

    print(run_demo(seed=args.seed))
    return 0


def _cmd_grammar(args: argparse.Namespace) -> int:
    from fuzzyevo.behaviors.evaluation import run_hierarchy
    from fuzzyevo.behaviors.grammars import grammar_text

    hierarchy = run_hierarchy(args.task, args.dims, args.hierarchy, args.primitive)
    sys.stdout.write(grammar_text(args.task, args.dims, args.controller, hierarchy))
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    import json

    from fuzzyevo.behaviors.evaluation import (
        parse_env_range,
        parse_world_overrides,
        run_simulation,
    )
    from fuzzyevo.world.environments import STANDARD_COUNT

    params = parse_world_overrides(args.world, args.world_preset)
    environments = _environment_file(args.environments)
    count = environments.count if environments else STANDARD_COUNT
    indices = parse_env_range(args.envs, count) if args.envs else list(range(count))
    report = run_simulation(
        args.task,
        args.dims,
        args.controller,
        args.rules,
        indices,
        params,
        record=args.plot is not None,
        hierarchy=args.hierarchy,
        primitives=args.primitive,
        environments=environments,
    )
    if args.plot:
        from fuzzyevo.world.plotting import plot_trajectories

        trajectories = report.result.trajectories
        assert trajectories is not None  # recorded: record=True with --plot
        try:
            plot_trajectories(
                args.plot,
                report.environments,
                trajectories,
                report.result.outcome,
                report.result.steps,
                [f"env {i}" for i in indices],
                params,
                f"{args.task} {args.dims}D, {args.controller}",
            )
        except OSError as error:
            raise FuzzyevoError(f"{args.plot}: cannot write ({error.strerror})") from None
    if environments and not args.json:
        print(f"environments {environments.describe()}")
    print(json.dumps(report.as_json(), indent=2) if args.json else report.table())
    return 0


def _progress_printer(quiet: bool):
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


def _with_progress(quiet: bool, call):
    """``call(update)`` with the progress bar shown meanwhile (unless ``quiet``)."""
    bar, update = _progress_printer(quiet)
    try:
        if bar:
            bar.start()
        return call(update)
    finally:
        if bar:
            bar.stop()


def _cmd_run(args: argparse.Namespace) -> int:
    from fuzzyevo.experiment.grid import load_experiment
    from fuzzyevo.experiment.runner import run_experiment

    experiment = load_experiment(args.experiment)
    summary = _with_progress(
        args.quiet,
        lambda update: run_experiment(experiment, args.db, args.workers, args.scheduler, update),
    )
    state = "interrupted; run the same command again to resume" if summary.interrupted else "done"
    print(
        f"{experiment.name}: {summary.already_done + summary.finished_now} of {summary.runs} "
        f"runs finished ({summary.finished_now} now, {summary.seconds:.1f} s); {state}"
    )
    if experiment.skipped:
        print("skipped: " + ", ".join(experiment.skipped))
    for failure in summary.failures:
        print(f"failed: {failure}", file=sys.stderr)
    if summary.interrupted:
        return 130
    return 1 if summary.failures else 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from fuzzyevo.reproduce import reproduce
    from fuzzyevo.world.presets import DEFAULT_PRESET

    out = args.out or "results/" + ("quick" if args.quick else "paper") + (
        "" if args.world_preset == DEFAULT_PRESET else f"-{args.world_preset}"
    )
    outcome = _with_progress(
        args.quiet,
        lambda update: reproduce(
            out, args.quick, args.workers, args.scheduler, update, args.world_preset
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
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from fuzzyevo.report import compare_groups, write_report
    from fuzzyevo.report.data import choose_experiment

    if args.out is None and args.compare is None:
        raise UsageError("fuzzyevo report", "give --out DIR, --compare A B, or both")
    experiment = choose_experiment(args.db, args.experiment)  # before anything is written
    comparison = None
    if args.compare is not None:  # also before anything is written: the names must match
        first, second = args.compare
        comparison = compare_groups(args.db, first, second, experiment)
    if args.replay:
        from fuzzyevo.experiment.baselines import compute_baselines
        from fuzzyevo.experiment.replay import replay_best, survey_initial_populations
        from fuzzyevo.experiment.store import Store

        with Store(args.db, create=False) as store:
            replay_best(store, experiment)
            survey_initial_populations(store, experiment)
            compute_baselines(store, experiment)
    if comparison is not None:
        print(comparison)
    if args.out is not None:
        print(f"report: {write_report(args.db, args.out, experiment)}")
    return 0


def _cmd_evolve(args: argparse.Namespace) -> int:
    from fuzzyevo.behaviors.evaluation import parse_world_overrides, run_hierarchy
    from fuzzyevo.experiment.evolution import evolve, phenotype_ruleset
    from fuzzyevo.experiment.parameters import GEParams, RunSpec
    from fuzzyevo.fuzzy.language import format_ruleset

    overrides = {
        k: v
        for k, v in (("generations", args.generations), ("population", args.population))
        if v is not None
    }
    try:
        ge = GEParams(**overrides)
    except FuzzyevoError as error:
        raise FuzzyevoError(f"--{str(error).split()[0]}: {error}") from None
    world = parse_world_overrides(args.world, args.world_preset)
    hierarchy = run_hierarchy(args.task, args.dims, args.hierarchy, args.primitive)
    environments = _environment_file(args.environments)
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
        _check_writable(Path(args.out))  # before a run of minutes, not after it
    print(
        f"{spec.label}: folds train {spec.folds[0]}, validation {spec.folds[1]}, "
        f"test {spec.folds[2]}"
    )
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
        from fuzzyevo.experiment.store import Store

        name = f"evolve {spec.label}"
        if environments:  # another set: another experiment, whatever the file's name
            name += f" environments {environments.sha256[:12]}"
        experiment = Experiment(name, "", "command line", {"spec": spec.as_dict()}, (spec,), ())
        summary = run_experiment(experiment, args.db, workers=1)
        with Store(args.db) as store:
            records, outcome = store.run_history(name, spec)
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
            f"{outcome.bor_test:.2f}); world: {_world_note(world)}"
            + (f"; environments: {environments.describe()}" if environments else "")
            + "\n"
        )
        ruleset = phenotype_ruleset(spec, outcome.bor_phenotype)
        _write_atomically(Path(args.out), header + format_ruleset(ruleset, declarations=True))
        print(f"written: {args.out}")
    return 0


def _environment_file(path: str | None):
    """The set of an ``--environments`` file, or None (the standard environments)."""
    if path is None:
        return None
    from fuzzyevo.world.environment_files import read_environment_file

    return read_environment_file(path).environments


def _cmd_environments(args: argparse.Namespace) -> int:
    from fuzzyevo.behaviors.evaluation import parse_world_overrides
    from fuzzyevo.behaviors.tasks import check_dims, get_task
    from fuzzyevo.world.environment_files import EnvironmentFile, format_environment_file
    from fuzzyevo.world.generators import generate_environments, task_world
    from fuzzyevo.world.standard import generator_settings

    task = get_task(args.task)
    check_dims(args.dims)
    if args.generator == "standard" and args.seed:
        raise UsageError(
            "fuzzyevo environments",
            "--seed: the standard environments have no seed (--generator resampled draws new ones)",
        )
    world = parse_world_overrides(args.world, args.world_preset)
    if args.out:
        _check_writable(Path(args.out))
    environments = generate_environments(args.generator, task, args.dims, world, args.seed)
    settings = generator_settings(task_world(task, world), task.hazards)
    file = EnvironmentFile(
        environments,
        task.name,
        {"name": args.generator, "seed": args.seed, "settings": settings},
    )
    text = format_environment_file(file)
    if args.out:
        _write_atomically(Path(args.out), text)
        print(f"written: {args.out} ({environments.summary()})")
    else:
        sys.stdout.write(text)
    return 0


def _world_note(world) -> str:
    """The world as command-line arguments: the nearest preset and the fields that differ."""
    from fuzzyevo.world.presets import DEFAULT_PRESET, PRESETS

    def changed(name: str) -> list[str]:
        preset = PRESETS[name].as_dict()
        return [f"{k}={v}" for k, v in world.as_dict().items() if preset[k] != v]

    name = min(PRESETS, key=lambda n: (len(changed(n)), n != DEFAULT_PRESET))
    words = [] if name == DEFAULT_PRESET else [f"--world-preset {name}"]
    words += [f"--world {c}" for c in changed(name)]
    return " ".join(words) if words else "the default"


def _cmd_bench(args: argparse.Namespace) -> int:
    import json

    from fuzzyevo.bench import format_report, run_benchmarks

    figures = run_benchmarks(repeats=args.repeats, evolution=args.evolution)
    print(json.dumps(figures, indent=2) if args.json else format_report(figures))
    return 0


CONTROLLERS = ["monolithic", "full", "large", "medium", "small", "primitive", "primitive-priority"]


def _world_arguments(p: argparse.ArgumentParser, overrides: bool = True) -> None:
    """--world-preset NAME, and (for one run) --world NAME=VALUE overrides."""
    from fuzzyevo.world.presets import DEFAULT_PRESET, PRESETS

    p.add_argument(
        "--world-preset",
        choices=list(PRESETS),
        default=DEFAULT_PRESET,
        help=f"the world (default {DEFAULT_PRESET}; see the README's presets)",
    )
    if overrides:
        p.add_argument(
            "--world",
            action="append",
            metavar="NAME=VALUE",
            help="override a world parameter of the preset (repeatable)",
        )


def _hierarchy_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--hierarchy",
        metavar="FILE",
        help="a behavior hierarchy (TOML, or a shipped name: ca-gs, ca-gs-ra) instead "
        "of the task's",
    )
    p.add_argument(
        "--primitive",
        action="append",
        metavar="NODE=FILE",
        help="swap one primitive of the hierarchy: a definition (.toml) or its rules "
        "(.rules, .json) with the node's state and priority (repeatable)",
    )


def _environments_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--environments",
        metavar="FILE",
        help="an environment file (see fuzzyevo environments) in place of the task's "
        "standard environments",
    )


def _task_arguments(p: argparse.ArgumentParser) -> None:
    """TASK --dims --controller, as the grammar and evolve commands take them."""
    p.add_argument("task", help="ca-gs, ca-gs-ra or goalseek")
    p.add_argument("--dims", type=int, choices=[2, 3], default=2)
    p.add_argument("--controller", required=True, choices=CONTROLLERS)


def _grid_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, help="worker processes (default: all cores)")
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run the tasks on this Dask distributed scheduler instead",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fuzzyevo", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"fuzzyevo {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = commands.add_parser("map", help="map codons through a grammar and print the phenotype")
    p.add_argument("grammar", help="a .bnf grammar file")
    p.add_argument("--codons", required=True, help="comma-separated codon values, e.g. 3,250,17")
    p.add_argument("--max-wraps", type=int, default=2, help="wraps allowed (default 2)")
    p.add_argument("--codon-bits", type=int, default=8, help="bits per codon (default 8)")
    p.add_argument(
        "--max-expansions",
        type=int,
        default=1000,
        help="expansions before only terminating alternatives are chosen (default 1000)",
    )
    p.add_argument(
        "--max-count",
        type=int,
        default=30,
        help="most expansions of the start symbol, i.e. rules (default 30)",
    )
    p.add_argument(
        "--no-limits", action="store_true", help="the standard GE mapping: a genome may be invalid"
    )
    p.add_argument(
        "--notation",
        choices=["auto", "paper", "ponyge2"],
        default="auto",
        help="how to read the grammar (default: auto, see the README)",
    )
    p.add_argument(
        "--wrapping",
        choices=["standard", "ponyge2"],
        default="standard",
        help="ponyge2: count wraps as PonyGE2's default mapper does (with --no-limits)",
    )
    p.set_defaults(handler=_cmd_map)

    p = commands.add_parser("infer", help="CSV of inputs on stdin -> CSV of crisp outputs")
    p.add_argument("rules", help="a ruleset: .json definition or ruleset-language text")
    p.set_defaults(handler=_cmd_infer)

    p = commands.add_parser(
        "export",
        help="write a ruleset as JSON, FCL, text or phenotype, or a results database as CSV",
    )
    p.add_argument(
        "rules", help="a ruleset (.json or ruleset-language text), or with --csv a results database"
    )
    p.add_argument("--csv", metavar="DIR", help="write every table of the database RULES to DIR")
    p.add_argument(
        "--digest",
        action="store_true",
        help="print SHA-256 digests of the results in the database RULES (cost figures left "
        "out): equal digests, equal results",
    )
    p.add_argument("--format", choices=["json", "fcl", "text", "phenotype"], default="json")
    p.add_argument("--out", help="write to this file (default: standard output)")
    p.set_defaults(handler=_cmd_export)

    p = commands.add_parser("grammar", help="print the grammar of a task's controller")
    _task_arguments(p)
    _hierarchy_arguments(p)
    p.set_defaults(handler=_cmd_grammar)

    p = commands.add_parser("simulate", help="run a ruleset in a task's standard environments")
    p.add_argument("task", help="ca-gs, ca-gs-ra or goalseek")
    p.add_argument("--dims", type=int, choices=[2, 3], default=2)
    p.add_argument(
        "--controller",
        choices=["hierarchy", "monolithic", "primitive"],
        default="hierarchy",
        help="hierarchy: RULES is the composite over the shipped primitives",
    )
    p.add_argument(
        "--rules",
        help="ruleset file (default: the hierarchy's example composite, or the task's "
        "primitive for --controller primitive)",
    )
    _hierarchy_arguments(p)
    p.add_argument(
        "--envs",
        help="which environments, e.g. 0-39 or 0,5,8-11 (default: all; of the file with "
        "--environments)",
    )
    _environments_argument(p)
    _world_arguments(p)
    p.add_argument("--plot", metavar="PATH", help="draw the trajectories (PNG, PDF, SVG)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_cmd_simulate)

    p = commands.add_parser("run", help="run an experiment grid into a results database")
    p.add_argument("experiment", help="an experiment file (TOML), e.g. experiments/paper.toml")
    p.add_argument(
        "--db", required=True, help="the results database (SQLite); resumes if it exists"
    )
    _grid_arguments(p)
    p.set_defaults(handler=_cmd_run)

    p = commands.add_parser(
        "reproduce", help="the paper end to end: the grid, then the report (resumable)"
    )
    p.add_argument("--quick", action="store_true", help="the small grid (a few minutes)")
    p.add_argument(
        "--out",
        help="directory for results.db and the report (default results/paper or "
        "results/quick, with -PRESET for another world preset)",
    )
    _world_arguments(p, overrides=False)
    _grid_arguments(p)
    p.set_defaults(handler=_cmd_reproduce)

    p = commands.add_parser("report", help="figures, statistics and report.md from a database")
    p.add_argument("db", help="a results database")
    p.add_argument("--out", help="directory for report.md and figures/")
    p.add_argument(
        "--experiment", help="which experiment of the database (needed when it holds several)"
    )
    p.add_argument(
        "--compare",
        nargs=2,
        metavar=("A", "B"),
        help="print a table of two groups of runs (their names as the report gives them, or "
        "unambiguous parts of them) with a paired test where they share seeds",
    )
    p.add_argument(
        "--replay",
        action="store_true",
        help="first replay the best rulesets (for the path figures), survey the initial "
        "populations and score the control baselines, where missing (writes to the database)",
    )
    p.set_defaults(handler=_cmd_report)

    p = commands.add_parser("evolve", help="one evolution run, with a table per generation")
    _task_arguments(p)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--generations", type=int)
    p.add_argument("--population", type=int)
    _hierarchy_arguments(p)
    p.add_argument("--db", help="also store the run in this results database (resumable)")
    p.add_argument(
        "--out",
        metavar="FILE",
        help="write the Best-of-Run ruleset to FILE, a standalone ruleset file that "
        "simulate --rules and export read",
    )
    _environments_argument(p)
    _world_arguments(p)
    p.set_defaults(handler=_cmd_evolve)

    p = commands.add_parser(
        "environments",
        help="write a task's environment set as a file (to edit, or to use with --environments)",
    )
    p.add_argument("task", help="ca-gs, ca-gs-ra or goalseek")
    p.add_argument("--dims", type=int, choices=[2, 3], default=2)
    p.add_argument(
        "--generator",
        default="standard",
        help="the generator (default standard: the task's standard environments; "
        "resampled: new ones from the same generator; or a registered one)",
    )
    p.add_argument("--seed", type=int, default=0, help="the generator's seed (default 0)")
    _world_arguments(p)
    p.add_argument("--out", metavar="FILE", help="write to FILE (default: standard output)")
    p.set_defaults(handler=_cmd_environments)

    p = commands.add_parser("bench", help="measure the kernels' throughput (medians)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--repeats", type=int, default=3, help="timed runs per figure (default 3)")
    p.add_argument(
        "--evolution",
        action="store_true",
        help="also time whole evolution runs with the paper's parameters (about a minute)",
    )
    p.set_defaults(handler=_cmd_bench)

    p = commands.add_parser("demo", help="a short demonstration of the GE and fuzzy engines")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(handler=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return int(args.handler(args))
    except UsageError as error:
        print(f"{error.prog}: error: {error}", file=sys.stderr)
        return 2
    except FuzzyevoError as error:
        print(f"fuzzyevo: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fuzzyevo: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
