"""What the sensors measure: the state vector every controller reads.

The simulator writes one feature vector per agent and step, in the order below;
the task's fuzzy variables (``fuzzyevo.behaviors``) are defined over exactly these
names, so a compiled ruleset's input column ``c`` is feature ``c``. The priorities
are not sensed: the hierarchy fills them from its primitives' priority outputs.
"""

from __future__ import annotations

from fuzzyevo.errors import FuzzyevoError

PRIORITIES = ("collision-avoidance-priority", "goal-seek-priority", "runaway-priority")

FEATURES_2D = (
    "collision-dir",
    "time-till-collision",
    "goal-dir",
    "goal-arrival-time",
    "runaway-dir",
    "runaway-strength",
    "collision-dir-abs",
    "goal-dir-abs",
    "runaway-dir-abs",
    *PRIORITIES,
)

FEATURES_3D = (
    "collision-dir-theta",
    "collision-dir-phi",
    "time-till-collision",
    "goal-dir-theta",
    "goal-dir-phi",
    "goal-arrival-time",
    "runaway-dir-theta",
    "runaway-dir-phi",
    "runaway-strength",
    "collision-dir-theta-abs",
    "collision-dir-phi-abs",
    "collision-dir-max-abs",
    "goal-dir-theta-abs",
    "goal-dir-phi-abs",
    "goal-dir-max-abs",
    "runaway-dir-theta-abs",
    "runaway-dir-phi-abs",
    "runaway-dir-max-abs",
    *PRIORITIES,
)

#: Motor commands, the first outputs of every task's schema.
MOTORS_2D = ("steer-dir", "steer-speed")
MOTORS_3D = ("steer-dir-theta", "steer-dir-phi", "steer-speed")


def features(dims: int) -> tuple[str, ...]:
    if dims == 2:
        return FEATURES_2D
    if dims == 3:
        return FEATURES_3D
    raise FuzzyevoError(f"dims must be 2 or 3, not {dims}")


def motors(dims: int) -> tuple[str, ...]:
    features(dims)
    return MOTORS_2D if dims == 2 else MOTORS_3D


#: The relative angles the simulator computes, as bits (world.step.WANT_*): for each
#: sensor its azimuth (theta; the direction in 2D) and its elevation (phi).
ANGLE_BITS = {
    ("collision", "theta"): 1,
    ("collision", "phi"): 2,
    ("goal", "theta"): 4,
    ("goal", "phi"): 8,
    ("runaway", "theta"): 16,
    ("runaway", "phi"): 32,
}


def angle_bits(dims: int) -> tuple[int, ...]:
    """Per feature column: the angles it is made of (0 for the other features), so
    the simulator computes only the angles some ruleset reads."""
    bits = []
    for name in features(dims):
        sensor, _, rest = name.partition("-")
        if not rest.startswith("dir"):
            bits.append(0)
            continue
        theta = ANGLE_BITS[(sensor, "theta")]
        phi = ANGLE_BITS[(sensor, "phi")]
        if rest in ("dir", "dir-abs", "dir-theta", "dir-theta-abs"):
            bits.append(theta)
        elif rest in ("dir-phi", "dir-phi-abs"):
            bits.append(phi)
        else:  # dir-max-abs: the larger of both
            bits.append(theta | phi)
    return tuple(bits)
