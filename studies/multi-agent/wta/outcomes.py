"""A reading after the sixth widening step's run (docs/multi-agent/widening-6.md, "What
it found"): how the 2D hand-made winner-take-all composites' agents end, per task and
K, over the 40 standard team worlds (the outcomes the criteria tables do not split:
goal, obstacle collision, agent collision, timeout), and for the agents that ended in
an obstacle collision, which primitive steered (the largest DOA share) in each of
their last 30 steps. Not a measurement of the step.

    NUMBA_NUM_THREADS=1 python studies/multi-agent/wta/outcomes.py
"""

from __future__ import annotations

import collections
from dataclasses import replace
from pathlib import Path

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES

HERE = Path(__file__).resolve().parent
HIERARCHIES = {"ca-gs-ma": "ca-gs-aa", "ca-gs-ra-ma": "ca-gs-ra-aa"}
LAST = 30


def main(dims: int = 2) -> None:
    for name, hierarchy in HIERARCHIES.items():
        task = get_task(name)
        tree = resolve_hierarchy(HERE / f"{hierarchy}.toml")
        for k in (4, 8):
            world = task.team_world(replace(WorldParams(), agents=k))
            batch = EnvironmentBatch.of(task_environments(task, dims, world))
            result = Controller(task, dims, "hierarchy", tree).record(
                [example_composite(task, dims, tree)], batch, world
            )
            counts = collections.Counter(OUTCOMES[o] for o in result.outcome)
            steering = result.dominant()
            steered: collections.Counter[str] = collections.Counter()
            for a in range(len(result.outcome)):
                if OUTCOMES[result.outcome[a]] == "collision":
                    end = int(result.steps[a])
                    for t in range(max(0, end - LAST), end):
                        steered[result.primitives[steering[a, t]]] += 1
            total = len(result.outcome)
            shares = ", ".join(f"{kind} {n} ({n / total:.0%})" for kind, n in counts.most_common())
            print(f"{name} {dims}D, K = {k}: {total} agents: {shares}")
            print(f"  who steered the obstacle collisions' last {LAST} steps: {dict(steered)}")


if __name__ == "__main__":
    main()
