"""Handler of the command that evolves one run: evolve."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fuzzyevo.commands.plans import world_note
from fuzzyevo.commands.simulate import environment_file, team_arguments
from fuzzyevo.commands.tools import check_writable, write_atomically
from fuzzyevo.errors import FuzzyevoError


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
