"""What the sensors measure: the state vector every controller reads.

The simulator writes one feature vector per agent and step, in the order of
:func:`features`; the task's fuzzy variables (``fuzzyevo.behaviors``) are defined over
exactly these names, so a compiled ruleset's input column ``c`` is feature ``c``. The
priorities are not sensed: the hierarchy fills them from its primitives' priority
outputs. Every name here comes from the sensor table, :mod:`fuzzyevo.world.sensors`
(which is where to add a sensor).
"""

from __future__ import annotations

from fuzzyevo.world import sensors

PRIORITIES = tuple(f.name for f in sensors.PRIORITY_FEATURES)

#: Motor commands, the first outputs of every task's schema.
MOTORS_2D = sensors.motors(2)
MOTORS_3D = sensors.motors(3)


def features(dims: int) -> tuple[str, ...]:
    """The state vector's names: the sensed features (the registered sensors' too),
    then :data:`PRIORITIES`."""
    return (*sensors.sensed_features(dims), *PRIORITIES)


def motors(dims: int) -> tuple[str, ...]:
    return sensors.motors(dims)


def angle_bits(dims: int) -> tuple[int, ...]:
    """Per feature column: the angles it is made of (world.step.WANT_*; 0 for the
    other features), so the simulator computes only the angles some ruleset reads."""
    return sensors.angle_bits(dims)
