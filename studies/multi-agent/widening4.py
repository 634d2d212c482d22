"""The fourth widening step of the multi-agent search, a sensor that tells a passage
from a wall, measured against the acceptance criteria: docs/multi-agent/widening-4.md
(committed before the sensor was built) states the step, and
docs/multi-agent/criteria.md the criteria, unchanged. No evolution.

    export NUMBA_NUM_THREADS=1
    python studies/multi-agent/widening4.py > docs/multi-agent/widening-4-output.md

Per task (``ca-gs-ma-corridor``, ``ca-gs-ra-ma-corridor``: the corridor generator's 40
standard team worlds), dims (2, 3) and K (4 first, then 8), fusion center-of-sums,
the shipped primitives: criteria.py's five measures (its ``evaluate``) over the
hierarchies of studies/multi-agent/passage/, with the passage sensor registered.

The control the step states: every measure that reads no clearance (the straight
line, the single-agent composite, each primitive alone, equal DOAs, and the best
constant composite with which one it is: criteria.py's ``evaluate`` keeps no other
constant) is measured again over widening 3's hierarchies with the sensor not
registered, and must be the same to the bit; the output says so for each case.

``python studies/multi-agent/widening4.py 4`` measures K = 4 only (``8``: K = 8 only).
"""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from criteria import evaluate  # noqa: E402
from widening import decide, table, team_sizes  # noqa: E402

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy  # noqa: E402
from fuzzyevo.behaviors.tasks import get_task  # noqa: E402
from fuzzyevo.world import sensors  # noqa: E402

STUDY = HERE / "passage"
#: the corridor task -> (its passage hierarchy, widening 3's corridor hierarchy)
HIERARCHIES = {
    "ca-gs-ma-corridor": ("ca-gs-aa-passage", "ca-gs-aa-corridor"),
    "ca-gs-ra-ma-corridor": ("ca-gs-ra-aa-passage", "ca-gs-ra-aa-corridor"),
}
#: what reads no clearance, so must not move with the sensor registered
STATE_FREE = ("line", "single", "alone", "equal", "best", "best_terms")
NEXT = (
    " (the next step is candidate 5, heterogeneous roles, stated before anything of it"
    " is built or runs)."
)


def passage_sensor() -> sensors.Sensor:
    spec = importlib.util.spec_from_file_location("passage_sensor", STUDY / "passage_sensor.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.passage_sensor()


def main(sizes: tuple[int, ...]) -> None:
    started = time.perf_counter()
    print("# The fourth widening step (a passage sensor) against the acceptance criteria\n")
    print("Made by `python studies/multi-agent/widening4.py` with `NUMBA_NUM_THREADS=1`")
    print("(its docstring says what is measured); the step: docs/multi-agent/widening-4.md;")
    print("criteria: docs/multi-agent/criteria.md, unchanged. No evolution.\n", flush=True)
    sensor = passage_sensor()
    results = {}
    for k in sizes:
        for name, (passage, corridor) in HIERARCHIES.items():
            task = get_task(name)
            for dims in (2, 3):
                begun = time.perf_counter()
                control = evaluate(
                    task, dims, k, resolve_hierarchy(HERE / "corridor" / f"{corridor}.toml")
                )
                with sensors.REGISTRY.temporarily(sensor.name, sensor):
                    tree = resolve_hierarchy(STUDY / f"{passage}.toml")
                    r = evaluate(task, dims, k, tree)
                results[name, dims, k] = r
                same = [key for key in STATE_FREE if r[key] == control[key]]
                print(f"## {name} {dims}D, K = {k} (`{tree.name}`)\n")
                print("\n".join(table(r)))
                moved = [key for key in STATE_FREE if key not in same]
                print(
                    "The control: every state-free measure is the same to the bit as without "
                    "the sensor (widening 3's hierarchy)."
                    if not moved
                    else f"The control FAILED: {', '.join(moved)} differ without the sensor."
                )
                print(f"\n({time.perf_counter() - begun:.0f} s)\n", flush=True)
    print("\n".join(decide(results, tuple(HIERARCHIES), NEXT)))
    print(f"\nCompute: {time.perf_counter() - started:.0f} s on this machine, one thread.")


if __name__ == "__main__":
    main(team_sizes(sys.argv[1:], "widening4.py"))
