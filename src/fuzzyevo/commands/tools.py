"""Handlers of the engine commands: map, infer, export, demo, grammar, bench; and the
file-writing helpers every command shares."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fuzzyevo.errors import FuzzyevoError, UsageError


def cmd_map(args: argparse.Namespace) -> int:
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


def cmd_infer(args: argparse.Namespace) -> int:
    from fuzzyevo.fuzzy.serialization import load_ruleset
    from fuzzyevo.fuzzy.tabular import infer_csv

    ruleset = load_ruleset(args.rules)
    sys.stdout.write(infer_csv(ruleset, sys.stdin.read()))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    if args.digest:
        from fuzzyevo.store import Store, results_digest

        Store(args.rules, create=False).close()  # one clear line if it is not ours
        for table, digest in results_digest(args.rules).items():
            print(f"{digest}  {table}")
        return 0
    if args.csv:
        from fuzzyevo.store import Store

        with Store(args.rules, create=False) as store:
            for path in store.export_csv(args.csv):
                print(path)
        return 0
    from fuzzyevo.fuzzy.fcl import to_fcl
    from fuzzyevo.fuzzy.fll import to_fll
    from fuzzyevo.fuzzy.language import format_phenotype, format_ruleset
    from fuzzyevo.fuzzy.serialization import dumps, load_ruleset

    ruleset = load_ruleset(args.rules)
    writers = {
        "json": dumps,
        "fcl": lambda r: to_fcl(r, Path(args.rules).stem, args.rules),
        "fll": lambda r: to_fll(r, Path(args.rules).stem),
        "text": lambda r: format_ruleset(r, declarations=True),
        "phenotype": format_phenotype,
    }
    text = writers[args.format](ruleset)
    if args.out:
        write_atomically(Path(args.out), text)
    else:
        sys.stdout.write(text)
    return 0


def check_writable(path: Path) -> None:
    """Fail now, with one line, if ``path`` cannot be written later."""
    if path.is_dir():
        raise FuzzyevoError(f"{path}: is a directory, not a file")
    if not path.parent.is_dir():
        raise FuzzyevoError(f"{path}: no such directory {path.parent}")


def write_atomically(path: Path, text: str) -> None:
    """Write the whole file or nothing (a temporary file renamed into place)."""
    temporary = path.with_name(f".{path.name}.tmp")
    try:
        temporary.write_text(text, encoding="utf-8")
        temporary.replace(path)
    except OSError as error:
        temporary.unlink(missing_ok=True)
        raise FuzzyevoError(f"{path}: cannot write ({error.strerror})") from None


def cmd_demo(args: argparse.Namespace) -> int:
    from fuzzyevo.demo import run_demo

    print(run_demo(seed=args.seed))
    return 0


def cmd_grammar(args: argparse.Namespace) -> int:
    from fuzzyevo.behaviors.evaluation import run_hierarchy
    from fuzzyevo.behaviors.grammars import grammar_text

    hierarchy = run_hierarchy(args.task, args.dims, args.hierarchy, args.primitive)
    sys.stdout.write(grammar_text(args.task, args.dims, args.controller, hierarchy))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    import json

    from fuzzyevo.bench import format_report, run_benchmarks

    if args.breakdown:
        from fuzzyevo.bench_breakdown import PIECES, breakdown, format_breakdown

        for case in args.breakdown:
            print(
                f"compiling {len(PIECES) + 1} copies of the step loop for {case} "
                "(a few minutes) ...",
                file=sys.stderr,
                flush=True,
            )
            figures, reference = breakdown(case, repeats=args.repeats)
            print(format_breakdown(case, figures, reference), flush=True)
        return 0
    figures = run_benchmarks(repeats=args.repeats, evolution=args.evolution)
    print(json.dumps(figures, indent=2) if args.json else format_report(figures))
    return 0
