"""The seventh widening step of the multi-agent search, a COLLISIONAVOIDANCE for
winner-take-all in 2D, measured against the acceptance criteria:
docs/multi-agent/widening-7.md (committed before anything of the step was built or
measured) states the step, and docs/multi-agent/criteria.md the criteria. No evolution.

    export NUMBA_NUM_THREADS=1
    python studies/multi-agent/widening7.py > docs/multi-agent/widening-7-output.md

Per COLLISIONAVOIDANCE variant ``v0`` to ``v7`` (studies/coordination/wta_ca/, written by
its make_variants.py; ``v0`` is the shipped rules), task (``ca-gs-ma``, ``ca-gs-ra-ma``)
and K (4, 8), in 2D: criteria.py's five measures over widening 6's hierarchies with the
variant in place of the shipped COLLISIONAVOIDANCE, the hand-made composites unchanged.

The control the step states: ``v0``'s tables are widening-6-output.md's, as printed, and
for every variant the rows no COLLISIONAVOIDANCE enters (the straight line, the
single-agent composite, each other primitive alone) are too. If it fails, no decision.
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from criteria import evaluate  # noqa: E402
from widening import TEAM_SIZES, table, verdicts  # noqa: E402

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy  # noqa: E402
from fuzzyevo.behaviors.tasks import get_task  # noqa: E402

VARIANTS = HERE.parent / "coordination" / "wta_ca"
WIDENING_6 = HERE.parent.parent / "docs" / "multi-agent" / "widening-6-output.md"
#: the task -> widening 6's hierarchy's name
HIERARCHIES = {"ca-gs-ma": "ca-gs-aa", "ca-gs-ra-ma": "ca-gs-ra-aa"}
COUNT = 8
#: the rows that no COLLISIONAVOIDANCE enters
CA_FREE = re.compile(
    r"^\| (straight line|single-agent composite|goal-seek alone|agent-avoidance alone|"
    r"runaway alone) \|"
)


def widening_6_table(text: str, name: str, k: int) -> list[str]:
    """Widening 6's table and verdict lines of one 2D case, as printed."""
    section = text.split(f"## {name} 2D, K = {k} (", 1)[1].split("\n\n", 1)[1]
    return section.split("\nThe control", 1)[0].rstrip("\n").splitlines()


def qualifying(results: dict[tuple[int, str, int], dict[str, object]], variant: int) -> list[str]:
    """The tasks that meet every criterion at K = 4 and 8 with the variant."""
    return [
        name
        for name in HIERARCHIES
        if all(all(verdicts(results[variant, name, k]).values()) for k in TEAM_SIZES)
    ]


def main() -> None:
    started = time.perf_counter()
    print("# The seventh widening step (COLLISIONAVOIDANCE variants for winner-take-all, 2D)\n")
    print("Made by `python studies/multi-agent/widening7.py` with `NUMBA_NUM_THREADS=1`")
    print("(its docstring says what is measured); the step: docs/multi-agent/widening-7.md;")
    print("criteria: docs/multi-agent/criteria.md. No evolution.\n")
    printed = WIDENING_6.read_text()
    results: dict[tuple[int, str, int], dict[str, object]] = {}
    failed: list[str] = []
    for variant in range(COUNT):
        for name, hierarchy in HIERARCHIES.items():
            task = get_task(name)
            tree = resolve_hierarchy(VARIANTS / f"v{variant}" / f"{hierarchy}.toml")
            for k in TEAM_SIZES:
                begun = time.perf_counter()
                r = evaluate(task, 2, k, tree)
                results[variant, name, k] = r
                lines = table(r)
                before = widening_6_table(printed, name, k)
                print(f"## v{variant}: {name} 2D, K = {k} (`{tree.name}`)\n")
                print("\n".join(lines))
                mine = [line for line in lines if CA_FREE.match(line)]
                same = mine == [line for line in before if CA_FREE.match(line)]
                if variant == 0:
                    same = same and lines[: len(before)] == before
                if not same:
                    failed.append(f"v{variant} {name} K = {k}")
                print(
                    (
                        "The control: widening 6's table, as printed."
                        if variant == 0
                        else "The control: the rows no COLLISIONAVOIDANCE enters are widening 6's."
                    )
                    if same
                    else "The control FAILED: a row differs from widening-6-output.md."
                )
                print(f"\n({time.perf_counter() - begun:.0f} s)\n", flush=True)
    if failed:
        print(f"The control failed in {', '.join(failed)}: no decision.")
        raise SystemExit(1)
    print("## Summary\n")
    print("| variant | task | K | every criterion | missed |")
    print("|---|---|---|---|---|")
    for (variant, name, k), r in results.items():
        missed = "; ".join(c for c, v in verdicts(r).items() if not v)
        print(f"| v{variant} | {name} | {k} | {'no' if missed else 'yes'} | {missed or '-'} |")
    print("\n## The decision rule\n")
    chosen = next((v for v in range(1, COUNT) if qualifying(results, v)), None)
    if chosen is None:
        print(
            "No variant of v1 to v7 lets a task qualify in 2D: **the step does not "
            "qualify** (what each missed is above; nothing is tuned)."
        )
    else:
        print(
            f"The first variant with which a task qualifies in 2D is **v{chosen}** "
            f"({', '.join(qualifying(results, chosen))}); with widening 6's 3D (ca-gs-ma and "
            "ca-gs-ra-ma qualify there), **the step qualifies**. What runs and its claim "
            "rules are stated in a commit of their own before it runs."
        )
    print(f"\nCompute: {time.perf_counter() - started:.0f} s on this machine, one thread.")


if __name__ == "__main__":
    main()
