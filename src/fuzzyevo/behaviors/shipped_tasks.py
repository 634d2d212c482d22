"""The tasks shipped with fuzzyevo, registered through the ``fuzzyevo.tasks`` entry
point like any other package's (see :mod:`fuzzyevo.behaviors.tasks`).

* ``ca-gs``: COLLISIONAVOIDANCE + GOALSEEK, obstacles, no hazards (the paper).
* ``ca-gs-ra``: adds RUNAWAY and hazards (the paper).
* ``goalseek``: the GOALSEEK primitive evolved alone (the paper's Figure 7), in worlds
  without obstacles or hazards.
* ``collisionavoidance``: COLLISIONAVOIDANCE alone (ours, for the paper's first
  future-work item): obstacles, no hazards; every agent starts heading at the goal,
  so the obstacles, which the generator places along the start-goal segment, are
  ahead of it. The primitive cannot see the goal: the fitness (Table 2's) rewards
  getting closer to it without colliding, i.e. dodging with little deviation.
* ``runaway``: RUNAWAY alone: hazards, no obstacles, heading at the goal (so the
  hazards lie ahead); the fitness is only the runaway term, the hazards' push summed
  over the episode (no distance term, no goal reward: the primitive cannot see the
  goal, and with them going straight through the hazards would score best).
"""

from __future__ import annotations

import sys

from fuzzyevo.behaviors.abstractions import LEVELS
from fuzzyevo.behaviors.tasks import Task
from fuzzyevo.world.generators import task_world
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.presets import PRESETS
from fuzzyevo.world.standard import ShippedEntry, generator_settings, write_shipped

#: The primitive tasks' worlds: no heading spread, so the agent faces the goal.
HEADING_AT_GOAL = (("heading_spread", 0.0),)


def tasks() -> list[Task]:
    return [
        Task(
            "ca-gs",
            ("monolithic", *LEVELS),
            obstacles=True,
            hazards=False,
            hierarchy="ca-gs",
            description="reach the goal past obstacles (COLLISIONAVOIDANCE, GOALSEEK)",
        ),
        Task(
            "ca-gs-ra",
            ("monolithic", *LEVELS),
            obstacles=True,
            hazards=True,
            hierarchy="ca-gs-ra",
            description="reach the goal past obstacles and hazards (adds RUNAWAY)",
            fitness=("distance", "runaway", "collision", "goal"),
        ),
        Task(
            "goalseek",
            ("primitive", "primitive-priority"),
            obstacles=False,
            hazards=False,
            evolves="goal-seek",
            description="the GOALSEEK primitive alone, in open worlds (the paper's Figure 7)",
            fitness=("distance", "goal"),
        ),
        Task(
            "collisionavoidance",
            ("primitive", "primitive-priority"),
            obstacles=True,
            hazards=False,
            evolves="collision-avoidance",
            description="the COLLISIONAVOIDANCE primitive alone: obstacles ahead, goal beyond",
            generator_settings=HEADING_AT_GOAL,
        ),
        Task(
            "runaway",
            ("primitive", "primitive-priority"),
            obstacles=False,
            hazards=True,
            evolves="runaway",
            description="the RUNAWAY primitive alone: hazards ahead, goal beyond",
            fitness=("runaway",),
            generator_settings=HEADING_AT_GOAL,
            fitness_settings=(("distance_weight", 0.0), ("goal_reward", 0.0)),
        ),
        *team_tasks(),
    ]


def team_tasks() -> list[Task]:
    """The multi-agent tasks (issue 23; docs/multi-agent/): K agents, 4 unless
    ``--agents K`` says otherwise, crossing a circle (sphere) to the antipodes, each
    an obstacle for the others; the standard team worlds are made by the
    ``crossing`` generator (world.teams) with every agent heading at its goal."""
    common = {
        "controllers": ("monolithic", *LEVELS),
        "generator": "crossing",
        "generator_settings": HEADING_AT_GOAL,
        "agents": 4,
    }
    return [
        Task(
            "crossing",
            obstacles=False,
            hazards=False,
            hierarchy="gs-aa",
            description="K agents cross to the antipodes (GOALSEEK, AGENTAVOIDANCE)",
            fitness=("distance", "collision", "goal"),
            **common,  # type: ignore[arg-type]
        ),
        Task(
            "ca-gs-ma",
            obstacles=True,
            hazards=False,
            hierarchy="ca-gs-aa",
            description="K agents cross past obstacles (adds COLLISIONAVOIDANCE)",
            **common,  # type: ignore[arg-type]
        ),
        Task(
            "ca-gs-ra-ma",
            obstacles=True,
            hazards=True,
            hierarchy="ca-gs-ra-aa",
            description="K agents cross past obstacles and hazards (adds RUNAWAY)",
            fitness=("distance", "runaway", "collision", "goal"),
            **common,  # type: ignore[arg-type]
        ),
        # the second widening step (docs/multi-agent/widening-2.md): the same tasks
        # over the bottleneck generator, two groups swapping sides through one gap
        Task(
            "ca-gs-ma-gap",
            obstacles=True,
            hazards=False,
            hierarchy="ca-gs-aa",
            description="two groups swap sides through one gap in a wall (as ca-gs-ma)",
            **{**common, "generator": "bottleneck"},  # type: ignore[arg-type]
        ),
        Task(
            "ca-gs-ra-ma-gap",
            obstacles=True,
            hazards=True,
            hierarchy="ca-gs-ra-aa",
            description="two groups swap sides through one gap, past hazards (as ca-gs-ra-ma)",
            fitness=("distance", "runaway", "collision", "goal"),
            **{**common, "generator": "bottleneck"},  # type: ignore[arg-type]
        ),
        # the third widening step (docs/multi-agent/widening-3.md): the same tasks over
        # the corridor generator, two groups swapping sides through a corridor
        Task(
            "ca-gs-ma-corridor",
            obstacles=True,
            hazards=False,
            hierarchy="ca-gs-aa",
            description="two groups swap sides through a corridor (as ca-gs-ma)",
            **{**common, "generator": "corridor"},  # type: ignore[arg-type]
        ),
        Task(
            "ca-gs-ra-ma-corridor",
            obstacles=True,
            hazards=True,
            hierarchy="ca-gs-ra-aa",
            description="two groups swap sides through a corridor, past hazards (as ca-gs-ra-ma)",
            fitness=("distance", "runaway", "collision", "goal"),
            **{**common, "generator": "corridor"},  # type: ignore[arg-type]
        ),
    ]


#: The tasks whose standard environments also ship for every world preset with other
#: generator settings than the default's (the composite tasks, which robustness
#: studies evolve in them); in those presets the other tasks' are generated on the fly.
PRESET_TASKS = ("ca-gs", "ca-gs-ra")


def environment_entries() -> list[ShippedEntry]:
    """The standard environments that ship as data: every shipped task, 2D and 3D, with
    the generator settings of its worlds in the default world; and :data:`PRESET_TASKS`'
    in each preset whose generator settings for the task differ (file suffix: the
    preset's name)."""
    entries = []
    for task in tasks():
        if task.generator != "standard":  # made by its generator when asked (teams)
            continue
        default = task_world(task, WorldParams())
        entries += [ShippedEntry(task.name, dims, default, task.hazards) for dims in (2, 3)]
        if task.name not in PRESET_TASKS:
            continue
        for name, preset in PRESETS.items():
            params = task_world(task, preset)
            if generator_settings(params, task.hazards) != generator_settings(
                default, task.hazards
            ):
                entries += [
                    ShippedEntry(task.name, dims, params, task.hazards, name) for dims in (2, 3)
                ]
    return entries


if __name__ == "__main__":  # after a deliberate change to the generator
    for path in write_shipped(environment_entries()):
        print(path, file=sys.stderr)
