"""The hand-made passage composites' recorded runs, which the readings after widening 4
(``where_they_end.py``, ``who_was_near.py``) look at: per corridor task and dims, with
K agents in the 40 standard team worlds, the hand-made composite run by every agent,
its paths recorded."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import widening4

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.world import sensors
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import SimulationResult


def recorded_runs(k: int = 4) -> Iterator[tuple[str, int, SimulationResult]]:
    """``(task name, dims, result)`` for each corridor task and dims, the passage
    sensor registered while the runs are made."""
    sensor = widening4.passage_sensor()
    with sensors.REGISTRY.temporarily(sensor.name, sensor):
        for name, (passage, _) in widening4.HIERARCHIES.items():
            task = get_task(name)
            tree = resolve_hierarchy(widening4.STUDY / f"{passage}.toml")
            for dims in (2, 3):
                world = task.team_world(replace(WorldParams(), agents=k))
                batch = EnvironmentBatch.of(task_environments(task, dims, world))
                composite = example_composite(task, dims, tree)
                controller = Controller(task, dims, "hierarchy", tree)
                yield name, dims, controller.run([composite], batch, world, record=True)
