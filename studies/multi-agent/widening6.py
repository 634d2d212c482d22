"""The sixth widening step of the multi-agent search, winner-take-all fusion in the
open worlds, measured against the acceptance criteria: docs/multi-agent/widening-6.md
(committed before anything of the step was measured) states the step, and
docs/multi-agent/criteria.md the criteria, with its amendment of the same commit (a
step may name its fusion method). No evolution.

    export NUMBA_NUM_THREADS=1
    python studies/multi-agent/widening6.py > docs/multi-agent/widening-6-output.md

Per task (``crossing``, ``ca-gs-ma``, ``ca-gs-ra-ma``: their 40 standard team worlds,
those of criteria-output.md), dims (2, 3) and K (4, 8): criteria.py's five measures
(its ``evaluate``) over the shipped hierarchies fused by winner-take-all
(studies/multi-agent/wta/: the shipped primitives; the hand-made composite is the
hierarchy's example, written for this fusion), so each primitive alone, the hand-made
composite and the equal-DOA and constant composites run under winner-take-all.

The control the step states: the straight line, the single-agent composite (over its
own hierarchy, Center of Sums) and each primitive alone do not depend on the fusion,
so their rows must be criteria-output.md's, as printed; the output says so per case.

``python studies/multi-agent/widening6.py 4`` measures K = 4 only (``8``: K = 8 only).
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from criteria import TASKS, evaluate  # noqa: E402
from widening import decide, table, team_sizes  # noqa: E402

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy  # noqa: E402
from fuzzyevo.behaviors.tasks import get_task  # noqa: E402

WTA = HERE / "wta"
CRITERIA_OUTPUT = HERE.parent.parent / "docs" / "multi-agent" / "criteria-output.md"
#: the multi-agent task -> its shipped hierarchy's name
HIERARCHIES = {"crossing": "gs-aa", "ca-gs-ma": "ca-gs-aa", "ca-gs-ra-ma": "ca-gs-ra-aa"}
#: the rows that no composite under the step's fusion enters
FUSION_FREE = re.compile(r"^\| (straight line|single-agent composite|[a-z-]+ alone) \|")
NEXT = (
    " (what each task missed is reported, and a further step is stated on its own page "
    "before anything of it is built)."
)


def rows_of(text: str, name: str, dims: int, k: int) -> list[str]:
    """The fusion-free rows of one case's table in a criteria output page."""
    section = text.split(f"## {name} {dims}D, K = {k}\n", 1)[1].split("\n## ", 1)[0]
    return [line for line in section.splitlines() if FUSION_FREE.match(line)]


def main(sizes: tuple[int, ...]) -> None:
    started = time.perf_counter()
    print("# The sixth widening step (winner-take-all) against the acceptance criteria\n")
    print("Made by `python studies/multi-agent/widening6.py` with `NUMBA_NUM_THREADS=1`")
    print("(its docstring says what is measured); the step: docs/multi-agent/widening-6.md;")
    print("criteria: docs/multi-agent/criteria.md with its fusion amendment. No evolution.\n")
    printed = CRITERIA_OUTPUT.read_text()
    results = {}
    failed = []
    for k in sizes:
        for name in TASKS:
            task = get_task(name)
            tree = resolve_hierarchy(WTA / f"{HIERARCHIES[name]}.toml")
            for dims in (2, 3):
                begun = time.perf_counter()
                r = evaluate(task, dims, k, tree)
                results[name, dims, k] = r
                lines = table(r)
                print(f"## {name} {dims}D, K = {k} (`{tree.name}`)\n")
                print("\n".join(lines))
                mine = [line for line in lines if FUSION_FREE.match(line)]
                same = mine == rows_of(printed, name, dims, k)
                if not same:
                    failed.append(f"{name} {dims}D K = {k}")
                print(
                    "The control: the straight line, the single-agent composite and each "
                    "primitive alone are criteria-output.md's rows, as printed."
                    if same
                    else "The control FAILED: a fusion-free row differs from criteria-output.md."
                )
                print(f"\n({time.perf_counter() - begun:.0f} s)\n", flush=True)
    if failed:  # a measure that should not move did: no decision is made on it
        print(f"The control failed in {', '.join(failed)}: no decision.")
        raise SystemExit(1)
    print("\n".join(decide(results, TASKS, NEXT)))
    print(f"\nCompute: {time.perf_counter() - started:.0f} s on this machine, one thread.")


if __name__ == "__main__":
    main(team_sizes(sys.argv[1:], "widening6.py"))
