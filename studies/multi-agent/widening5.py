"""The fifth widening step of the multi-agent search, heterogeneous roles, measured
against the acceptance criteria: docs/multi-agent/widening-5.md (committed before
the role composites were built) states the step, and docs/multi-agent/criteria.md
the criteria, unchanged, with criterion 5's added control. No evolution.

    export NUMBA_NUM_THREADS=1
    python studies/multi-agent/widening5.py 4 > docs/multi-agent/widening-5-output.md

Per task (``ca-gs-ma-corridor``, ``ca-gs-ra-ma-corridor``), dims (2, 3) and K (4,
then 8), over the passage hierarchies with the passage sensor registered, fusion
center-of-sums, the shipped primitives:

1. criteria.py's ``evaluate`` (criteria 1 to 3, the fourth step's homogeneous
   hand-made composite, equal DOAs, the best homogeneous constant): the control,
   whose rows must be widening-4-output.md's as printed;
2. per design (A, B), the hand-made role team (the first group FIRST, the second
   SECOND), and each role's composite run by the whole team (reported, not a
   criterion);
3. the best role-wise constant team, by the stated coordinate ascent (at most 3
   rounds), the same for both designs.

``python studies/multi-agent/widening5.py 4`` measures K = 4 only (``8``: K = 8 only);
``--dims 2`` one dims only (the output then says the rule cannot decide).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from criteria import TEAM_SIZES, Measure, evaluate, measure, row  # noqa: E402
from widening import table, verdicts  # noqa: E402
from widening4 import HIERARCHIES, passage_sensor  # noqa: E402

from fuzzyevo.behaviors.controllers import Controller  # noqa: E402
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy  # noqa: E402
from fuzzyevo.behaviors.tasks import (  # noqa: E402
    Task,
    example_composite,
    get_task,
    task_environments,
)
from fuzzyevo.behaviors.tree import Hierarchy  # noqa: E402
from fuzzyevo.experiment.baselines import constant_ruleset, constant_terms  # noqa: E402
from fuzzyevo.fuzzy.language import parse_ruleset  # noqa: E402
from fuzzyevo.fuzzy.rules import Ruleset  # noqa: E402
from fuzzyevo.world import sensors  # noqa: E402
from fuzzyevo.world.environments import EnvironmentBatch  # noqa: E402
from fuzzyevo.world.params import WorldParams  # noqa: E402

ROLES = HERE / "roles"
PASSAGE = HERE / "passage"
DESIGNS = ("a", "b")
#: the coordinate ascent's most rounds (widening-5.md, "What is measured")
ROUNDS = 3
WIDENING_4 = HERE.parent.parent / "docs" / "multi-agent" / "widening-4-output.md"


def roles_of(first: Ruleset, second: Ruleset, k: int) -> list[Ruleset]:
    """A role team of K: the first group (members 0 .. ceil(K/2) - 1) FIRST."""
    return [first] * ((k + 1) // 2) + [second] * (k // 2)


def role_composite(design: str, which: str, task: Task, dims: int, tree: Hierarchy) -> Ruleset:
    example = example_composite(task, dims, tree)  # its variables: the composite's
    path = ROLES / f"{design}-{which}-{tree.name.removesuffix('-passage')}-{dims}d.rules"
    return parse_ruleset(
        path.read_text(), str(path), inputs=example.inputs, outputs=example.outputs
    )


class Teams:
    """Role teams of one task, dims and K in its 40 team worlds, each one measured."""

    def __init__(self, task: Task, dims: int, k: int, tree: Hierarchy) -> None:
        self.k = k
        self.world = task.team_world(replace(WorldParams(), agents=k))
        self.batch = EnvironmentBatch.of(task_environments(task, dims, self.world))
        self.controller = Controller(task, dims, "hierarchy", tree)

    def measure(self, teams: list[list[Ruleset]]) -> list[Measure]:
        result = self.controller.run_teams(teams, self.batch, self.world, parallel=True)
        n = len(self.batch)
        parts = [slice(i * n, (i + 1) * n) for i in range(len(teams))]
        return [measure(result.outcome[p], result.fitness[p], self.k) for p in parts]


def role_constants(
    measure_teams: Callable[[list[list[Ruleset]]], list[Measure]],
    k: int,
    constants: list[Ruleset],
    start: int,
) -> tuple[int, int, Measure, int]:
    """The coordinate ascent over ``constants`` from ``start`` (the best homogeneous
    constant) for both roles: a round gives SECOND the best constant with FIRST
    fixed, then FIRST the best with SECOND fixed (the best team fitness; ties: the
    earlier constant, as ``evaluate``); it stops after a round that changes neither,
    or after ROUNDS. Returns FIRST's and SECOND's indices, their measure, the rounds.
    (The pair in place is among those tried, so the score never falls.)"""
    first = second = start
    best: Measure | None = None
    rounds = 0
    while rounds < ROUNDS:
        rounds += 1
        before = (first, second)
        for which in ("second", "first"):
            if which == "second":
                tried = [roles_of(constants[first], c, k) for c in constants]
            else:
                tried = [roles_of(c, constants[second], k) for c in constants]
            scores = measure_teams(tried)
            pick = max(range(len(constants)), key=lambda i: (scores[i].team_fitness, -i))
            best = scores[pick]
            first, second = (first, pick) if which == "second" else (pick, second)
        if (first, second) == before:
            break
    assert best is not None
    return first, second, best, rounds


def widening4_rows(name: str, dims: int, k: int) -> list[str]:
    """The table rows widening-4-output.md printed for this case."""
    text = WIDENING_4.read_text()
    heading = f"## {name} {dims}D, K = {k} "
    if heading not in text:
        return []
    section = text.split(heading, 1)[1].split("\n## ", 1)[0]
    return [line for line in section.splitlines() if line.startswith("| ") and "---" not in line]


def case(name: str, dims: int, k: int) -> tuple[list[str], dict[str, dict[str, bool]]]:
    """One task, dims and K: its Markdown section, and each design's verdicts."""
    task = get_task(name)
    tree = resolve_hierarchy(PASSAGE / f"{HIERARCHIES[name][0]}.toml")
    r = evaluate(task, dims, k, tree)
    lines = [f"## {name} {dims}D, K = {k} (`{tree.name}`)\n"]
    lines.append("The homogeneous controllers (criteria.py's `evaluate`):\n")
    homogeneous = table(r)
    lines += [line for line in homogeneous if not line.startswith("- ")]
    printed = [line for line in homogeneous if line.startswith("| ")][1:]
    same = printed == widening4_rows(name, dims, k)[1:]
    lines.append(
        "The control: every row is widening-4-output.md's, as printed.\n"
        if same
        else "The control FAILED: the rows differ from widening-4-output.md's.\n"
    )
    teams = Teams(task, dims, k, tree)
    best_terms = r["best_terms"]
    assert isinstance(best_terms, tuple)
    terms = constant_terms(task)
    constants = [constant_ruleset(task, dims, t) for t in terms]
    i_first, i_second, constant, rounds = role_constants(
        teams.measure, k, constants, terms.index(best_terms)
    )
    c_first, c_second = terms[i_first], terms[i_second]
    lines += [
        "| role teams | agents at goal | agent collisions | worlds with one | team fitness |",
        "|---|---|---|---|---|",
    ]
    handmade: dict[str, Measure] = {}
    for design in DESIGNS:
        first = role_composite(design, "first", task, dims, tree)
        second = role_composite(design, "second", task, dims, tree)
        team, by_first, by_second = teams.measure([roles_of(first, second, k), [first], [second]])
        handmade[design] = team
        lines.append(row(f"{design.upper()}: the role team (FIRST, SECOND)", team))
        lines.append(row(f"{design.upper()}: FIRST run by all", by_first))
        lines.append(row(f"{design.upper()}: SECOND run by all", by_second))
    constants = f"FIRST {', '.join(c_first)}; SECOND {', '.join(c_second)}; {rounds} rounds"
    lines += [row(f"best role-wise constant ({constants})", constant), ""]
    shared = {c: v for c, v in verdicts(r).items() if c[0] in "123"}
    found: dict[str, dict[str, bool]] = {}
    for design, team in handmade.items():

        def short(m: object, team: Measure = team) -> bool:
            assert isinstance(m, Measure)
            return m.at_goal <= 0.75 or m.team_fitness <= team.team_fitness - 20

        found[design] = {
            **shared,
            "4 hand-made role team succeeds": team.at_goal >= 0.9 and team.agent_collisions <= 0.05,
            "5 state-free composites fall short (with the role-wise constant)": short(r["equal"])
            and short(r["best"])
            and short(constant),
        }
        lines.append(f"Design {design.upper()}:\n")
        lines += [f"- {c}: {'met' if v else 'MISSED'}" for c, v in found[design].items()]
        lines.append("")
    return lines, found


def main(sizes: tuple[int, ...], dims_measured: tuple[int, ...]) -> None:
    started = time.perf_counter()
    print("# The fifth widening step (heterogeneous roles) against the acceptance criteria\n")
    print("Made by `python studies/multi-agent/widening5.py` with `NUMBA_NUM_THREADS=1`")
    print("(its docstring says what is measured); the step: docs/multi-agent/widening-5.md;")
    print("criteria: docs/multi-agent/criteria.md, unchanged. No evolution.\n", flush=True)
    sensor = passage_sensor()
    results: dict[tuple[str, str, int, int], dict[str, bool]] = {}
    with sensors.REGISTRY.temporarily(sensor.name, sensor):
        for k in sizes:
            for name in HIERARCHIES:
                for dims in dims_measured:
                    begun = time.perf_counter()
                    lines, found = case(name, dims, k)
                    for design, verdict in found.items():
                        results[design, name, dims, k] = verdict
                    print("\n".join(lines))
                    print(f"({time.perf_counter() - begun:.0f} s)\n", flush=True)
    print("\n".join(decide(results, dims_measured)))
    print(f"\nCompute: {time.perf_counter() - started:.0f} s on this machine, one thread.")


def decide(
    results: dict[tuple[str, str, int, int], dict[str, bool]], dims_measured: tuple[int, ...]
) -> list[str]:
    """The summary and widening-5.md's decision rule, as Markdown lines."""
    lines = ["## Summary\n", "| design | task | dims | K | every criterion | missed |"]
    lines.append("|---|---|---|---|---|---|")
    for (design, name, dims, k), found in results.items():
        missed = [c for c, v in found.items() if not v]
        every = "no" if missed else "yes"
        lines.append(
            f"| {design.upper()} | {name} | {dims} | {k} | {every} | {'; '.join(missed) or '-'} |"
        )
    lines.append("\n## The decision rule\n")
    measured = {k for *_, k in results}
    if measured != set(TEAM_SIZES) or set(dims_measured) != {2, 3}:
        lines.append(
            f"Measured here: K = {', '.join(map(str, sorted(measured)))}, dims "
            f"{', '.join(map(str, dims_measured))}; the rule needs K = 4 and 8 in 2D and 3D."
        )
        return lines

    def qualifying(design: str, dims: int) -> list[str]:
        return [
            name
            for name in HIERARCHIES
            if all(all(results[design, name, dims, k].values()) for k in TEAM_SIZES)
        ]

    for design in DESIGNS:
        two, three = qualifying(design, 2), qualifying(design, 3)
        ok = bool(two and three)
        lines.append(
            f"- design {design.upper()}: qualifying in 2D {', '.join(two) or 'none'}, in 3D "
            f"{', '.join(three) or 'none'}; {'qualifies' if ok else 'does not qualify'}"
        )
    chosen = [d for d in DESIGNS if qualifying(d, 2) and qualifying(d, 3)]
    if chosen:
        lines.append(f"\nThe step qualifies: design {chosen[0].upper()} is chosen.")
    elif any(qualifying(d, 2) for d in DESIGNS) and not any(qualifying(d, 3) for d in DESIGNS):
        lines.append(
            "\nThe step does not qualify; a design meets every criterion in 2D but none in "
            "3D: the next step is candidate 6, the 3D tube's mouths."
        )
    else:
        lines.append(
            "\nThe step does not qualify, in 2D either: the next step is a review of the five "
            "steps as a whole."
        )
    return lines


def decide_from(text: str) -> list[str]:
    """The decision rule over every Summary row of an output (K = 4 and K = 8 measured
    by two runs, their outputs one after the other): each row's "every criterion"."""
    results: dict[tuple[str, str, int, int], dict[str, bool]] = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0].lower() in DESIGNS:
            design, name, dims, k, every = cells[0].lower(), cells[1], cells[2], cells[3], cells[4]
            results[design, name, int(dims), int(k)] = {"every criterion": every == "yes"}
    dims_measured = tuple(sorted({dims for _, _, dims, _ in results}))
    lines = decide(results, dims_measured)
    return lines[lines.index("\n## The decision rule\n") :]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sizes", nargs="*", type=int, help="team sizes (default: 4 and 8)")
    parser.add_argument("--dims", type=int, action="append", choices=(2, 3))
    parser.add_argument(
        "--decide", metavar="OUTPUT", help="the decision over an output's Summary rows"
    )
    arguments = parser.parse_args()
    if arguments.decide:
        print("\n".join(decide_from(Path(arguments.decide).read_text())))
        sys.exit(0)
    chosen = tuple(arguments.sizes) or TEAM_SIZES
    if not set(chosen) <= set(TEAM_SIZES):
        parser.error(f"K must be among {TEAM_SIZES}, not {chosen}")
    main(chosen, tuple(arguments.dims or (2, 3)))
