"""Where the passage composites' agents end, read after the fourth widening step's
measurement (docs/multi-agent/widening-4.md, "What it found"): per corridor task and
dims, with K = 4 in the 40 standard team worlds, the outcomes of the hand-made
composite and, for each outcome but the goal, the distance of the final positions
from the plate along the corridor's axis (median, least, most). Not a measurement of
the step.

    NUMBA_NUM_THREADS=1 python studies/multi-agent/passage/where_they_end.py
"""

from __future__ import annotations

import collections
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import widening4

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.behaviors.tree import resolve_hierarchy
from fuzzyevo.world import sensors
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES


def main(k: int = 4) -> None:
    sensor = widening4.passage_sensor()
    with sensors.REGISTRY.temporarily(sensor.name, sensor):
        for name, (passage, _) in widening4.HIERARCHIES.items():
            task = get_task(name)
            tree = resolve_hierarchy(widening4.STUDY / f"{passage}.toml")
            for dims in (2, 3):
                world = task.team_world(replace(WorldParams(), agents=k))
                batch = EnvironmentBatch.of(task_environments(task, dims, world))
                composite = example_composite(task, dims, tree)
                result = Controller(task, dims, "hierarchy", tree).run(
                    [composite], batch, world, record=True
                )
                ends: dict[str, list[float]] = collections.defaultdict(list)
                for a in range(len(result.outcome)):
                    final = result.trajectories[a, result.steps[a]]
                    ends[OUTCOMES[result.outcome[a]]].append(abs(float(final[0])))
                counts = {kind: len(xs) for kind, xs in ends.items()}
                where = {
                    kind: f"{np.median(xs):.1f} ({min(xs):.1f} to {max(xs):.1f})"
                    for kind, xs in ends.items()
                    if kind != "goal"
                }
                print(f"{name} {dims}D, K = {k}: {counts}; |x| at the end: {where}")


if __name__ == "__main__":
    main()
