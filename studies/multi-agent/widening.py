"""The first widening step of the multi-agent search measured against the acceptance
criteria: docs/multi-agent/widening.md (committed before the variant was built) states
the step, and docs/multi-agent/criteria.md the criteria, unchanged. No evolution.

    export NUMBA_NUM_THREADS=1
    python studies/multi-agent/widening.py > docs/multi-agent/widening-output.md

Two designs, in this order, each over the hierarchies of studies/multi-agent/always/:

- A: the AGENTAVOIDANCE whose rules always fire, the other primitives shipped;
- B: as A, with family 5's GOALSEEK (studies/coordination/always/goal-seek.toml).

Per design, task (``crossing``, ``ca-gs-ma``, ``ca-gs-ra-ma``), dims (2, 3) and K (4,
8), over the shipped task's 40 standard team worlds (those of criteria-output.md),
fusion center-of-sums: criteria.py's five measures (its ``evaluate``), with the
design's hierarchy for each primitive alone, the hand-made composite (the hierarchy's
example, written anew for the variant) and the equal-DOA and constant composites.
Criteria 1 and 2 do not use the hierarchy and are measured again as a check.

The decision rule (widening.md): a task qualifies in a dims if it meets every
criterion for K = 4 and K = 8; a design qualifies if some task qualifies in 2D and
some task in 3D; the step chooses the first design in the order A, B that qualifies.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from criteria import TASKS, TEAM_SIZES, Measure, evaluate, row  # noqa: E402

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy  # noqa: E402
from fuzzyevo.behaviors.tasks import get_task  # noqa: E402
from fuzzyevo.behaviors.tree import Hierarchy  # noqa: E402

ALWAYS = HERE / "always"
#: the designs in widening.md's order, and what each changes
DESIGNS = {
    "A": "the AGENTAVOIDANCE whose rules always fire; the other primitives shipped",
    "B": "the AGENTAVOIDANCE whose rules always fire, with family 5's GOALSEEK",
}
#: the multi-agent task -> its hierarchy's name (without the design's suffix)
HIERARCHIES = {"crossing": "gs-aa", "ca-gs-ma": "ca-gs-aa", "ca-gs-ra-ma": "ca-gs-ra-aa"}


def team_sizes(argv: list[str], script: str) -> tuple[int, ...]:
    """The team sizes a step's script is asked to measure: those given on its command
    line, else all of the criteria's; anything else ends it with one line (exit 2)."""
    try:
        chosen = tuple(int(a) for a in argv) or TEAM_SIZES
    except ValueError:
        chosen = ()
    if not chosen or not set(chosen) <= set(TEAM_SIZES):
        print(f"{script}: K must be among {TEAM_SIZES}, not {' '.join(argv)}", file=sys.stderr)
        raise SystemExit(2)
    return chosen


def hierarchy(task: str, design: str) -> Hierarchy:
    return resolve_hierarchy(ALWAYS / f"{HIERARCHIES[task]}-{design.lower()}.toml")


def table(r: dict[str, object]) -> list[str]:
    """criteria.py's table and verdicts, line by line."""
    alone, terms = r["alone"], r["best_terms"]
    assert isinstance(alone, dict) and isinstance(terms, tuple)
    lines = [
        "| controller | agents at goal | agent collisions | worlds with one | team fitness |",
        "|---|---|---|---|---|",
        row("straight line", _m(r["line"])),
        row("single-agent composite", _m(r["single"])),
        *(row(f"{p} alone", _m(m)) for p, m in alone.items()),
        row("hand-made composite", _m(r["handmade"])),
        row("equal DOAs", _m(r["equal"])),
        row(f"best constant ({', '.join(terms)})", _m(r["best"])),
        "",
    ]
    lines += [f"- {c}: {'met' if met else 'MISSED'}" for c, met in verdicts(r).items()]
    return [*lines, ""]


def _m(value: object) -> Measure:
    assert isinstance(value, Measure)
    return value


def verdicts(r: dict[str, object]) -> dict[str, bool]:
    found = r["verdicts"]
    assert isinstance(found, dict)
    return found


def qualifying(results: dict[tuple[str, int, int], dict[str, object]]) -> list[tuple[str, int]]:
    """The (task, dims) that meet every criterion for every team size."""
    return [
        (name, dims)
        for name in TASKS
        for dims in (2, 3)
        if all(all(verdicts(results[name, dims, k]).values()) for k in TEAM_SIZES)
    ]


def decide(
    results: dict[tuple[str, int, int], dict[str, object]], tasks: tuple[str, ...], next_step: str
) -> list[str]:
    """The summary table and the decision rule's verdict over ``tasks``, as Markdown
    lines (a later widening step's; ``next_step`` ends the verdict when nothing
    qualifies). A step qualifies when some task qualifies in 2D and some in 3D."""
    lines = ["## Summary\n", "| task | dims | K | every criterion | missed |"]
    lines.append("|---|---|---|---|---|")
    for (name, dims, k), r in results.items():
        missed = [c for c, v in verdicts(r).items() if not v]
        every = "no" if missed else "yes"
        lines.append(f"| {name} | {dims} | {k} | {every} | {'; '.join(missed) or '-'} |")
    measured = {k for _, _, k in results}
    lines.append("\n## The decision rule\n")
    if measured != set(TEAM_SIZES):
        lines.append(
            f"Measured here: K = {', '.join(map(str, sorted(measured)))} only; the rule "
            f"needs K = {' and '.join(map(str, TEAM_SIZES))}."
        )
        return lines
    passing = [
        (name, dims)
        for name in tasks
        for dims in (2, 3)
        if all(all(verdicts(results[name, dims, k]).values()) for k in TEAM_SIZES)
    ]
    ok = any(d == 2 for _, d in passing) and any(d == 3 for _, d in passing)
    where = ", ".join(f"{n} {d}D" for n, d in passing) or "none"
    lines.append(
        f"Qualifying tasks: {where}; the step {'qualifies' if ok else 'does not qualify'}"
        + ("." if ok else next_step)
    )
    return lines


def main() -> None:
    started = time.perf_counter()
    print("# The first widening step against the acceptance criteria (issue 23)\n")
    print("Made by `python studies/multi-agent/widening.py` with `NUMBA_NUM_THREADS=1`")
    print("(its docstring says what is measured); the step: docs/multi-agent/widening.md;")
    print("criteria: docs/multi-agent/criteria.md, unchanged. No evolution.\n")
    summary: list[tuple[str, str, int, int, list[str]]] = []
    chosen = None
    verdict_lines = []
    for design, what in DESIGNS.items():
        results = {}
        for name in TASKS:
            task = get_task(name)
            tree = hierarchy(name, design)
            for dims in (2, 3):
                for k in TEAM_SIZES:
                    r = evaluate(task, dims, k, tree)
                    results[name, dims, k] = r
                    print(f"## Design {design}: {name} {dims}D, K = {k} (`{tree.name}`)\n")
                    print("\n".join(table(r)))
                    missed = [c for c, v in verdicts(r).items() if not v]
                    summary.append((design, name, dims, k, missed))
        passing = qualifying(results)
        ok = any(d == 2 for _, d in passing) and any(d == 3 for _, d in passing)
        where = ", ".join(f"{n} {d}D" for n, d in passing) or "none"
        verdict_lines.append(
            f"- Design {design} ({what}): qualifying tasks: {where}; "
            f"the design {'qualifies' if ok else 'does not qualify'}."
        )
        if ok and chosen is None:
            chosen = design
    print("## Summary\n")
    print("| design | task | dims | K | every criterion | missed |")
    print("|---|---|---|---|---|---|")
    for design, name, dims, k, missed in summary:
        print(
            f"| {design} | {name} | {dims} | {k} | {'no' if missed else 'yes'} | "
            f"{'; '.join(missed) or '-'} |"
        )
    print("\n## The decision rule\n")
    print("\n".join(verdict_lines))
    print(
        f"\nChosen: design {chosen}."
        if chosen
        else "\nChosen: none (neither design qualifies; the next step is candidate 2, "
        "bottlenecks, stated before it runs)."
    )
    print(f"\nCompute: {time.perf_counter() - started:.0f} s on this machine, one thread.")


if __name__ == "__main__":
    main()
