"""The ``fuzzyevo`` command: parses arguments and calls the library, nothing more.

Every error the library raises on purpose (:class:`~fuzzyevo.errors.FuzzyevoError`)
and every argument error is printed as one line on stderr, with exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from fuzzyevo import __version__
from fuzzyevo.commands.arguments import (
    agents_argument,
    environments_argument,
    fusion_arguments,
    grid_arguments,
    hierarchy_arguments,
    simulation_arguments,
    task_arguments,
    world_arguments,
)
from fuzzyevo.commands.evolve import cmd_evolve
from fuzzyevo.commands.parser import Parser
from fuzzyevo.commands.runs import cmd_protocol, cmd_report, cmd_reproduce, cmd_run
from fuzzyevo.commands.simulate import cmd_environments, cmd_simulate
from fuzzyevo.commands.tools import (
    cmd_bench,
    cmd_demo,
    cmd_export,
    cmd_grammar,
    cmd_infer,
    cmd_map,
)
from fuzzyevo.commands.viz import cmd_plot_rules, cmd_view
from fuzzyevo.errors import FuzzyevoError, UsageError

__all__ = ["UsageError", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="fuzzyevo", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"fuzzyevo {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)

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
        help="how to read the grammar (default: auto, see docs/grammars.md)",
    )
    p.add_argument(
        "--wrapping",
        choices=["standard", "ponyge2"],
        default="standard",
        help="ponyge2: count wraps as PonyGE2's default mapper does (with --no-limits)",
    )
    p.set_defaults(handler=cmd_map)

    p = commands.add_parser("infer", help="CSV of inputs on stdin -> CSV of crisp outputs")
    p.add_argument("rules", help="a ruleset: .json definition or ruleset-language text")
    p.set_defaults(handler=cmd_infer)

    p = commands.add_parser(
        "export",
        help="write a ruleset as JSON, FCL, FLL (fuzzylite), text or phenotype, or a results "
        "database as CSV",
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
    p.add_argument("--format", choices=["json", "fcl", "fll", "text", "phenotype"], default="json")
    p.add_argument("--out", help="write to this file (default: standard output)")
    p.set_defaults(handler=cmd_export)

    p = commands.add_parser("grammar", help="print the grammar of a task's controller")
    task_arguments(p)
    hierarchy_arguments(p)
    p.set_defaults(handler=cmd_grammar)

    p = commands.add_parser("simulate", help="run a ruleset in a task's standard environments")
    simulation_arguments(p)
    p.add_argument(
        "--plot",
        metavar="PATH",
        help="draw the paths coloured by the behavior in control, with the DOA shares and "
        "commands over time (PNG, PDF, SVG)",
    )
    p.add_argument(
        "--animate",
        metavar="OUT",
        help="animate the episodes with the DOA shares beside (.gif, or .mp4 with imageio-ffmpeg)",
    )
    p.add_argument(
        "--why",
        action="store_true",
        help="per episode that collided or timed out: the behavior in control and the DOA "
        "shares at its last steps",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=cmd_simulate)

    p = commands.add_parser(
        "view", help="an HTML page of simulated episodes (3D or 2D, with a time slider)"
    )
    simulation_arguments(p)
    p.add_argument(
        "--html", required=True, metavar="OUT.html", help="write the page here (self-contained)"
    )
    p.set_defaults(handler=cmd_view)

    p = commands.add_parser(
        "plot-rules",
        help="a ruleset's fuzzy sets, and with --task its rules' firing along one episode",
    )
    p.add_argument("rules", help="a ruleset (.json or ruleset-language text)")
    p.add_argument("--out", required=True, metavar="FILE", help="the figure (PNG, PDF, SVG)")
    p.add_argument("--task", help="simulate one episode of this task (ca-gs, ca-gs-ra, goalseek)")
    p.add_argument("--dims", type=int, choices=[2, 3], default=2)
    p.add_argument(
        "--controller",
        choices=["hierarchy", "monolithic", "primitive"],
        help="how the task runs RULES (default hierarchy: RULES is the composite)",
    )
    p.add_argument("--envs", metavar="N", help="the episode's environment (default 0)")
    world_arguments(p, overrides=False)
    p.set_defaults(handler=cmd_plot_rules)

    p = commands.add_parser("run", help="run an experiment grid into a results database")
    p.add_argument("experiment", help="an experiment file (TOML), e.g. experiments/paper.toml")
    p.add_argument(
        "--db",
        help="the results database (SQLite; required but with --dry-run); resumes if it exists",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="list the runs, block by block, with each block's world and environments; run nothing",
    )
    p.add_argument(
        "--protocol",
        metavar="FILE",
        help="the claim rules written by fuzzyevo protocol, stored with the first run and "
        "checked at every later one (default: this version's rules, stored the same way)",
    )
    grid_arguments(p)
    p.set_defaults(handler=cmd_run)

    p = commands.add_parser(
        "protocol", help="write the claim rules that will decide an experiment, before it runs"
    )
    p.add_argument("experiment", help="an experiment file (TOML)")
    p.add_argument("--experiment", dest="part", metavar="NAME", help="which experiment of the file")
    p.add_argument("--out", help="write to this file (default: standard output)")
    p.set_defaults(handler=cmd_protocol)

    p = commands.add_parser(
        "reproduce", help="the paper end to end: the grid, then the report (resumable)"
    )
    p.add_argument("--quick", action="store_true", help="the small grid (about a minute)")
    p.add_argument(
        "--why",
        action="store_true",
        help="with --quick, also the report's why figures (the paper's report always has "
        "them; the quick one leaves them out to stay quick)",
    )
    p.add_argument(
        "--out",
        help="directory for results.db and the report (default results/paper or "
        "results/quick, with -PRESET for another world preset)",
    )
    world_arguments(p, overrides=False)
    grid_arguments(p)
    p.set_defaults(handler=cmd_reproduce)

    p = commands.add_parser("report", help="figures, statistics and report.md from a database")
    p.add_argument("db", help="a results database")
    p.add_argument("--out", help="directory for report.md and figures/")
    p.add_argument(
        "--no-why",
        action="store_true",
        help="leave out the why figures (each best ruleset replayed and drawn with its DOA "
        "shares: most of a report's time)",
    )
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
    p.add_argument(
        "--robustness",
        action="store_true",
        help="a study of several experiments (levels, e.g. experiments/robustness.toml): write "
        "robustness.md, the paper's claims decided at each level (with --replay: for each)",
    )
    p.add_argument(
        "--worlds",
        nargs="+",
        metavar="EXPERIMENT",
        help="compare the methods (GE's and the learners') of these experiments, each a world "
        "named by task, dims and preset, with the claim rules C-R1 to C-R3 (shell patterns "
        "such as 'rl-study-ge/*'; with --replay: each one's baselines and equal-DOA floor "
        "first); writes report.md to --out",
    )
    p.add_argument(
        "--note",
        default="",
        metavar="TEXT",
        help="with --worlds: a sentence printed under every claim rule's table (a study's "
        "caveats, such as how its methods were tuned)",
    )
    p.set_defaults(handler=cmd_report)

    p = commands.add_parser("evolve", help="one evolution run, with a table per generation")
    task_arguments(p)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--generations", type=int)
    p.add_argument("--population", type=int)
    p.add_argument(
        "--training-folds",
        type=int,
        metavar="1|8",
        help="the folds the run trains on: 1, the seed's fold (the default), or 8, every "
        "fold but the validation and testing folds (the two readings of the paper's "
        "cross-validation; ge.training_folds in an experiment file)",
    )
    hierarchy_arguments(p)
    fusion_arguments(p)
    agents_argument(p)
    p.add_argument("--db", help="also store the run in this results database (resumable)")
    p.add_argument(
        "--out",
        metavar="FILE",
        help="write the Best-of-Run ruleset to FILE, a standalone ruleset file that "
        "simulate --rules and export read",
    )
    environments_argument(p)
    world_arguments(p)
    p.set_defaults(handler=cmd_evolve)

    p = commands.add_parser(
        "environments",
        help="write a task's environment set as a file (to edit, or to use with --environments)",
    )
    p.add_argument("task", help="ca-gs, ca-gs-ra or goalseek")
    p.add_argument("--dims", type=int, choices=[2, 3], default=2)
    p.add_argument(
        "--generator",
        help="the generator (default: the task's own, standard for the paper's tasks: "
        "its standard environments; resampled: new ones from the same generator; or a "
        "registered one)",
    )
    agents_argument(p)
    p.add_argument("--seed", type=int, default=0, help="the generator's seed (default 0)")
    p.add_argument(
        "--count",
        type=int,
        metavar="N",
        help="how many environments the generator makes (a multiple of 10: folds of N/10; "
        "default: its own, 40 for resampled)",
    )
    world_arguments(p)
    p.add_argument("--out", metavar="FILE", help="write to FILE (default: standard output)")
    p.set_defaults(handler=cmd_environments)

    p = commands.add_parser("bench", help="measure the kernels' throughput (medians)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--repeats", type=int, default=3, help="timed runs per figure (default 3)")
    p.add_argument(
        "--evolution",
        action="store_true",
        help="also time whole evolution runs with the paper's parameters (about a minute)",
    )
    p.add_argument(
        "--breakdown",
        nargs="+",
        choices=BENCH_CASES,
        metavar="CASE",
        help="instead, where a kernel step's time goes, per piece (sensing, inference, ...), "
        f"for each CASE of {', '.join(BENCH_CASES)} (compiles 7 copies of the loop a "
        "case: a few minutes)",
    )
    p.set_defaults(handler=cmd_bench)

    p = commands.add_parser("demo", help="a short demonstration of the GE and fuzzy engines")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(handler=cmd_demo)
    return parser


#: bench.SIMULATOR_CASES, spelled here so that the parser imports no kernel (a test
#: holds the two equal).
BENCH_CASES = ("hierarchy_ca_gs_ra_2d", "hierarchy_ca_gs_ra_3d", "monolithic_30_rules_2d")


def main(argv: Sequence[str] | None = None) -> int:
    # The learners an experiment file may name (ppo, sac) come through their registry's
    # entry points when first looked up: nothing here imports more than the parser needs.
    try:
        args = build_parser().parse_args(argv)
        status = int(args.handler(args))
        sys.stdout.flush()  # here, so that a reader who left is met inside this try
        return status
    except UsageError as error:
        print(f"{error.prog}: error: {error}", file=sys.stderr)
        return 2
    except FuzzyevoError as error:
        print(f"fuzzyevo: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fuzzyevo: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader left (`fuzzyevo ... | head`): no traceback; and, as Python's
        # documentation advises, stdout onto devnull so that the interpreter's own flush
        # at exit does not fail on the closed pipe again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return 1


if __name__ == "__main__":
    sys.exit(main())
