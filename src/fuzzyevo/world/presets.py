"""Named worlds: ``paper`` (the default) and ``compact``.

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

How ``paper`` was calibrated (before any evolution ran in it; see the README's
"Worlds, tasks and behaviors"): the geometry is ``compact``'s (the same generator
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
(``tests/test_presets.py`` holds them): CA-GS 141.6 and 142.5 (2D, 3D), CA-GS-RA
137.3 and 139.4, GOALSEEK 143.4 and 143.8; every one reaches the goal in 40 of 40.
"""

from __future__ import annotations

from fuzzyevo.errors import FuzzyevoError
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
}


class PresetError(FuzzyevoError):
    """An unknown world preset."""


def world_preset(name: str) -> WorldParams:
    """The preset called ``name``."""
    try:
        return PRESETS[name]
    except KeyError:
        raise PresetError(
            f"unknown world preset {name!r} (choose from {', '.join(PRESETS)})"
        ) from None


def preset_name(params: WorldParams) -> str | None:
    """The name of the preset equal to ``params`` in every field, if there is one."""
    return next((name for name, preset in PRESETS.items() if preset == params), None)
