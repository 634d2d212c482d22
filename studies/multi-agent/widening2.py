"""The second widening step of the multi-agent search, bottlenecks, measured against
the acceptance criteria: docs/multi-agent/widening-2.md (committed before the worlds
were built) states the step, and docs/multi-agent/criteria.md the criteria, unchanged.
No evolution.

    export NUMBA_NUM_THREADS=1
    python studies/multi-agent/widening2.py > docs/multi-agent/widening-2-output.md

Per task (``ca-gs-ma-gap``, ``ca-gs-ra-ma-gap``: the bottleneck generator's 40
standard team worlds), dims (2, 3) and K (4 first, then 8), fusion center-of-sums,
the shipped primitives: criteria.py's five measures (its ``evaluate``), over the
hierarchies of studies/multi-agent/bottleneck/ (the shipped hierarchies with the
hand-made composites written for the bottleneck as their examples).

The decision rule (widening-2.md): a task qualifies in a dims if it meets every
criterion for K = 4 and K = 8; the step qualifies if some task qualifies in 2D and
some task in 3D.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from criteria import TEAM_SIZES, evaluate  # noqa: E402
from widening import decide, table  # noqa: E402

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy  # noqa: E402
from fuzzyevo.behaviors.tasks import get_task  # noqa: E402

STUDY = HERE / "bottleneck"
#: the bottleneck task -> its hierarchy (with the hand-made composite as example)
HIERARCHIES = {"ca-gs-ma-gap": "ca-gs-aa-gap", "ca-gs-ra-ma-gap": "ca-gs-ra-aa-gap"}


NEXT = (
    " (the next step is candidate 3, conflicting swaps through a corridor, stated before it runs)."
)


def main() -> None:
    started = time.perf_counter()
    print("# The second widening step (bottlenecks) against the acceptance criteria\n")
    print("Made by `python studies/multi-agent/widening2.py` with `NUMBA_NUM_THREADS=1`")
    print("(its docstring says what is measured); the step: docs/multi-agent/widening-2.md;")
    print("criteria: docs/multi-agent/criteria.md, unchanged. No evolution.\n", flush=True)
    results = {}
    for k in TEAM_SIZES:
        for name, file in HIERARCHIES.items():
            task = get_task(name)
            tree = resolve_hierarchy(STUDY / f"{file}.toml")
            for dims in (2, 3):
                begun = time.perf_counter()
                r = evaluate(task, dims, k, tree)
                results[name, dims, k] = r
                print(f"## {name} {dims}D, K = {k} (`{tree.name}`)\n")
                print("\n".join(table(r)))
                print(f"({time.perf_counter() - begun:.0f} s)\n", flush=True)
    print("\n".join(decide(results, tuple(HIERARCHIES), NEXT)))
    print(f"\nCompute: {time.perf_counter() - started:.0f} s on this machine, one thread.")


if __name__ == "__main__":
    main()
