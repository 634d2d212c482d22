"""The arguments several commands share (the world, the hierarchy, fusion, teams, the
task, a grid's options, a simulation's), added to a subcommand's parser. Nothing here
imports a kernel: ``--help`` stays fast."""

from __future__ import annotations

import argparse

#: behaviors.tasks.CONTROLLERS, spelled here so that the parser imports no task module
#: (a test holds the two equal).
CONTROLLERS = ["monolithic", "full", "large", "medium", "small", "primitive", "primitive-priority"]


def world_arguments(p: argparse.ArgumentParser, overrides: bool = True) -> None:
    """--world-preset NAME, and (for one run) --world NAME=VALUE overrides."""
    from fuzzyevo.world.presets import DEFAULT_PRESET, PRESETS

    p.add_argument(
        "--world-preset",
        choices=list(PRESETS),
        default=DEFAULT_PRESET,
        help=f"the world (default {DEFAULT_PRESET}; see docs/worlds.md, World presets)",
    )
    if overrides:
        p.add_argument(
            "--world",
            action="append",
            metavar="NAME=VALUE",
            help="override a world parameter of the preset (repeatable)",
        )


def hierarchy_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--hierarchy",
        metavar="FILE",
        help="a behavior hierarchy (TOML, or a shipped name: ca-gs, ca-gs-ra, gs-aa, "
        "ca-gs-aa, ca-gs-ra-aa) instead of the task's",
    )
    p.add_argument(
        "--primitive",
        action="append",
        metavar="NODE=FILE",
        help="swap one primitive of the hierarchy: a definition (.toml) or its rules "
        "(.rules, .json) with the node's state and priority (repeatable)",
    )


def fusion_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--fusion",
        metavar="NAME",
        help="fuse the primitives' outputs by this method instead of the hierarchy's "
        "(center-of-sums, unit-area, threshold, winner-take-all, weighted-crisp, "
        "first-primitive)",
    )
    p.add_argument(
        "--fusion-cut",
        type=float,
        metavar="X",
        help="the cut of --fusion threshold, in [0, 1]",
    )


def agents_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--agents",
        type=int,
        metavar="K",
        help="a multi-agent task's team size, 2 to 16 (default: the task's)",
    )


def environments_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--environments",
        metavar="FILE",
        help="an environment file (see fuzzyevo environments) in place of the task's "
        "standard environments",
    )


def task_arguments(p: argparse.ArgumentParser) -> None:
    """TASK --dims --controller, as the grammar and evolve commands take them."""
    p.add_argument("task", help="ca-gs, ca-gs-ra or goalseek")
    p.add_argument("--dims", type=int, choices=[2, 3], default=2)
    p.add_argument("--controller", required=True, choices=CONTROLLERS)


def grid_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, help="worker processes (default: all cores)")
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run the work on this Dask distributed scheduler instead",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def simulation_arguments(p: argparse.ArgumentParser) -> None:
    """What simulate runs (task, controller, rules, hierarchy, environments, world): the
    commands that draw episodes take the same."""
    p.add_argument("task", help="ca-gs, ca-gs-ra or goalseek")
    p.add_argument("--dims", type=int, choices=[2, 3], default=2)
    p.add_argument(
        "--controller",
        choices=["hierarchy", "monolithic", "primitive", "orca"],
        default="hierarchy",
        help="hierarchy: RULES is the composite over the shipped primitives; orca: "
        "van den Berg et al.'s reciprocal collision avoidance driving every agent (2D)",
    )
    p.add_argument(
        "--rules",
        action="append",
        metavar="FILE",
        help="ruleset file (default: the hierarchy's example composite, or the task's "
        "primitive for --controller primitive); repeated, one per role of a heterogeneous "
        "team: team member m runs the (m mod R)-th of R files (R at most --agents)",
    )
    hierarchy_arguments(p)
    fusion_arguments(p)
    agents_argument(p)
    p.add_argument(
        "--envs",
        help="which environments, e.g. 0-39 or 0,5,8-11 (default: all; of the file with "
        "--environments)",
    )
    environments_argument(p)
    world_arguments(p)
