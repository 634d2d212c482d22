"""A reading after round 3 (docs/coordination/search.md, "Results, round 3"): the last
steps of the one episode in which each 2D hand-made winner-take-all composite collided
in the paper world (CA-GS environment 17, CA-GS-RA environment 12): per step, the
firing strengths of COLLISIONAVOIDANCE's first eight rules (its speed rules, then its
turns by collision-dir: SMALL_LEFT, LEFT, BACK_LEFT to the right, SMALL_RIGHT, RIGHT
to the left), the commands, the DOA shares and each primitive's own turn. Not a
measurement of any step.

    NUMBA_NUM_THREADS=1 python studies/coordination/wta/last_steps.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import controller_variables, get_task, task_environments
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES

HERE = Path(__file__).resolve().parent
COLLIDED = {"ca-gs": 17, "ca-gs-ra": 12}
LAST = 12


def main() -> None:
    world = WorldParams()
    for name, index in COLLIDED.items():
        task = get_task(name)
        tree = resolve_hierarchy(HERE / f"{name}.toml")
        inputs, outputs = controller_variables(task, 2, "full")
        path = HERE / f"handmade-{name}-2d.rules"
        composite = parse_ruleset(path.read_text(), path.name, inputs=inputs, outputs=outputs)
        batch = EnvironmentBatch.of([task_environments(task, 2, world)[index]])
        controller = Controller(task, 2, "hierarchy", tree)
        recording = controller.record([composite], batch, world, rule_strengths=True)
        assert recording.rule_strengths is not None
        end = int(recording.steps[0])
        node = recording.nodes.index("collision-avoidance")
        print(f"{name}, environment {index}: {OUTCOMES[recording.outcome[0]]} after {end} steps")
        print("step | CA rules 1-8 | commands | shares | each primitive's turn")
        for t in range(end - LAST, end):
            print(
                t,
                np.round(recording.rule_strengths[0, t, node, :8], 2),
                np.round(recording.commands[0, t], 2),
                np.round(recording.shares[0, t], 2),
                np.round(recording.primitive_commands[0, t, :, 0], 2),
            )


if __name__ == "__main__":
    main()
