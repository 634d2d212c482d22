"""Named worlds: ``paper`` (the default), ``compact``, and for the robustness study
``cluttered`` and ``hazardous``.

A preset is a complete :class:`~fuzzyevo.world.params.WorldParams`; experiment files
(``preset = "..."`` under ``[world]`` or ``[block.world]``) and the commands
(``--world-preset NAME``) start from one and may override single fields.

``paper`` is calibrated to the paper's one quantitative anchor, "an effective
controller should be able to have a fitness of approximately 140": with Table 2's
dense per-step terms (-0.03 x normalized goal distance, -0.06 x runaway strength)
and 1500 steps, an effective controller must take several hundred steps, so that
reaching the goal (+150) costs about 10 points of dense penalty. ``compact`` is the
world of the first reference runs: about 110 steps an episode, so fitness is nearly
three-valued (about 149 at the goal, -45 to 0 on a timeout, about -150 on a collision).

How ``paper`` was calibrated (before any evolution ran in it; see
docs/worlds.md, "World presets"): the geometry is ``compact``'s (the same generator
settings, so the same 40 standard environments of every task), and time is dilated
by a factor of 0.19: speeds x 0.19, the turn rate x 0.19, the speed change x 0.19^2,
the sensors' horizons (in steps) / 0.19, so a trajectory keeps its shape and takes
1 / 0.19 times as many steps. Then, measured against the acceptance criterion (the
shipped example hierarchy of each task and dimension, and the shipped GOALSEEK alone
in the goalseek task, score a mean of 140 +- 4 in their standard environments, and
the example hierarchy reaches the goal without collision in at least 90%): the turn
rate x 1.5 more, the collision horizon x 2 more and a sensing margin of 2 (the
example hierarchies collided in 1 of 40 environments of CA-GS 2D and CA-GS-RA 2D),
the minimum speed x 3 (CA-GS-RA 2D crept among hazards for 1500 steps in one
environment), then rounded. The search tried 39 settings (time factors 0.125 to 1,
turn x 1 to 2, horizon x 1 to 3, margin 1 or 2, minimum speed x 1 to 3), judged by
the criterion alone. The means
(``tests/unit/world/test_presets.py`` holds them): CA-GS 141.6 and 142.5 (2D, 3D), CA-GS-RA
137.3 and 139.4, GOALSEEK 143.4 and 143.8; every one reaches the goal in 40 of 40.

``cluttered`` and ``hazardous`` (docs/robustness/presets.md has the criteria, the
search and every number; ``docs/robustness/presets_search.py`` measures them) are
``paper`` with only generator fields changed, so their standard environments differ
(they ship as data too: ``world/standard.py``). The acceptance criteria, fixed before
anything was measured in them, for each composite task and dims in the 40 standard
environments: (1) the straight path blocked in at least 75%, (2) the shipped example
hierarchy reaching the goal without collision in at least 75%, (3) GOALSEEK alone
colliding in at least 50% of the blocked ones, (4) COLLISIONAVOIDANCE alone reaching
the goal in under 10%, and for ``hazardous`` (5) a hazard on the straight path in at
least 75% of CA-GS-RA's and ignoring RUNAWAY (the example hierarchy with RUNAWAY's
DOA held at 0) costing at least 10 points and twice its cost in ``paper``.

``cluttered``: obstacles scattered across the region between start and goal
(``obstacle_scatter`` 0.35 of the start-goal distance) and 8 to 12 of them. The search
tried scatter 0.35, 0.25, 0.15 x obstacles (12, 18), (8, 12) and took the most
cluttered that met every criterion (only (0.35, 12-18) and (0.25, 12-18) failed,
on criterion 2: the example reached the goal in 57% and 50% of CA-GS 2D, and the
second in 62% of CA-GS-RA 2D). Measured: blocked 75%,
88%, 78%, 82% (CA-GS 2D, 3D, CA-GS-RA 2D, 3D); the example reaches the goal in 88%,
100%, 80%, 100% with mean fitness 103.3, 142.8, 76.9, 139.6; the constant-composite
baseline scores 95.8, 135.2, 80.2, 133.1 (``paper``: 143.0, 131.3, 130.7, 129.3).

``hazardous``: 6 to 9 hazards of sensing radius 12 to 20. It does NOT meet criterion
5: in none of the four candidates tried (hazards (4, 6), (6, 9) x radius (12, 20),
(15, 25)) does ignoring RUNAWAY cost the example hierarchy anything (the cost is -0.0
and -1.6 here, -0.1 and 0.7 in ``paper``; in the other candidates -7 to -24: the
example times out where the goal lies inside a hazard, and gains at most 2.7 points
where both versions reach the goal). What an agent that ignores the hazards pays in
runaway term, the most RUNAWAY could save, is 15.7 and 12.0 here against 4.4 and 3.8
in ``paper``. It was chosen by the search's stated preference (the largest cost) and
meets criteria 1 to 4: the example reaches the goal in 98% of CA-GS-RA 2D and 3D
(mean 118.6 and 128.7; CA-GS is ``paper``'s); the constant baseline scores 110.0 and
122.0. ``tests/unit/world/test_presets.py`` holds these numbers.
"""

from __future__ import annotations

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.params import WorldParams

#: The world every command and experiment file uses unless told otherwise.
DEFAULT_PRESET = "paper"

#: The named worlds. ``WorldParams()`` is ``paper``.
PRESETS: dict[str, WorldParams] = {
    "paper": WorldParams(),
    "compact": WorldParams(
        min_speed=0.1,
        max_speed=1.0,
        initial_speed=0.5,
        max_turn=0.25,
        max_speed_change=0.05,
        collision_horizon=30.0,
        arrival_horizon=300.0,
        sensing_margin=1.0,
    ),
    # paper's time scale and fitness; obstacles scattered across the region between
    # start and goal, and more of them (docs/robustness/presets.md)
    "cluttered": WorldParams(obstacle_scatter=0.35, obstacles_min=8, obstacles_max=12),
    # paper's; more and larger hazards across the path (docs/robustness/presets.md:
    # its criterion 5, that ignoring RUNAWAY costs the example hierarchy, is not met)
    "hazardous": WorldParams(
        hazards_min=6, hazards_max=9, hazard_radius_min=12.0, hazard_radius_max=20.0
    ),
}


class PresetError(FuzzyevoError):
    """An unknown world preset."""


def world_preset(name: str) -> WorldParams:
    """The preset called ``name``."""
    if not isinstance(name, str) or name not in PRESETS:  # a TOML value may be anything
        near = did_you_mean(name, PRESETS) if isinstance(name, str) else ""
        raise PresetError(f"unknown world preset {name!r}{near} (choose from {', '.join(PRESETS)})")
    return PRESETS[name]


def preset_name(params: WorldParams) -> str | None:
    """The name of the preset equal to ``params`` in every field, if there is one."""
    return next((name for name, preset in PRESETS.items() if preset == params), None)
