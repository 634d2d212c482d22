"""The paper's term catalog: the variables its navigation tasks' rulesets name.

Each factory below makes a variable of one kind (a direction, an elevation, an
absolute angle, a time, a command, a priority, a DOA) under a given name. Which names
the tasks have is the sensor table's (:mod:`fuzzyevo.world.sensors`: the features,
the motor commands, the priorities and the DOAs); :func:`catalog` gives each its
variable (a registered sensor's feature brings its own). The ruleset parser reads
rulesets against :data:`PAPER` unless given other variables: it looks the catalog up
by name in :data:`fuzzyevo.fuzzy.catalogs.CATALOGS` (entry-point group
``fuzzyevo.catalogs``), so the fuzzy engine imports nothing of the tasks.

The paper names the variables and terms (its Figures 3 and 4) but gives no
breakpoints. The direction, time, steering and DOA points below are those of
the authors' later fuzzy library (quoted in the project's foundation issue);
absolute angles fold the direction terms onto ``[0, 1]``; elevation, priority and
runaway-strength points are ours, chosen in the same style. Every direction is a
relative angle normalized to ``[-1, 1]`` (azimuth: -1 is straight back on the
left, 0 dead ahead; elevation: -1 straight down, 1 straight up); negative is left
or down.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable

from fuzzyevo.errors import DefinitionError
from fuzzyevo.fuzzy.catalogs import Catalog
from fuzzyevo.fuzzy.terms import Term
from fuzzyevo.fuzzy.variables import Variable
from fuzzyevo.world import sensors

Points = tuple[tuple[float, float], ...]


def _mirror(points: Points) -> Points:
    return tuple((-x, m) for x, m in reversed(points))


def _symmetric(names: Iterable[str], left_half: list[Points]) -> tuple[Term, ...]:
    """Terms from the left half (ending with the centre term) mirrored to the right."""
    names = list(names)
    n_side = len(left_half) - 1
    points = left_half + [_mirror(p) for p in reversed(left_half[:-1])]
    assert len(names) == 2 * n_side + 1
    return tuple(Term(n, p) for n, p in zip(names, points, strict=True))


DIRECTION_TERMS = (
    "BACK_LEFT",
    "LEFT",
    "SMALL_LEFT",
    "CENTER",
    "SMALL_RIGHT",
    "RIGHT",
    "BACK_RIGHT",
)
ELEVATION_TERMS = ("DOWN", "SMALL_DOWN", "CENTER", "SMALL_UP", "UP")
TIME_TERMS = ("NOW", "REAL_SOON", "SOON", "LONG_TIME", "DISTANT")
STEER_DIR_TERMS = ("LEFT", "SMALL_LEFT", "CENTER", "SMALL_RIGHT", "RIGHT")
STEER_PITCH_TERMS = ELEVATION_TERMS
STEER_SPEED_TERMS = ("MUCH_SLOWER", "SLOWER", "SAME", "FASTER", "MUCH_FASTER")
ABSOLUTE_TERMS = ("ZERO", "SMALL", "MEDIUM", "LARGE")
PRIORITY_TERMS = ("ZERO", "LOW", "MEDIUM", "HIGH")
DOA_TERMS = ("ZERO", "LOW", "MEDIUM", "HIGH", "FULL")
GAP_TERMS = ("TOUCHING", "NEAR", "MEDIUM", "FAR")
CROWD_TERMS = ("NONE", "ONE", "FEW", "MANY")


def _named(names: Iterable[str], points: list[Points]) -> tuple[Term, ...]:
    """One term per name, with its points, in order."""
    return tuple(Term(n, p) for n, p in zip(names, points, strict=True))


def direction(name: str) -> Variable:
    """A relative azimuth on [-1, 1] with the seven direction terms."""
    return Variable(
        name,
        -1.0,
        1.0,
        _symmetric(
            DIRECTION_TERMS,
            [
                ((-1, 1), (-0.55, 1), (-0.45, 0)),
                ((-0.55, 0), (-0.45, 1), (-0.2, 1), (-0.1, 0)),
                ((-0.2, 0), (-0.1, 1), (0, 0)),
                ((-0.1, 0), (0, 1), (0.1, 0)),
            ],
        ),
    )


def elevation(name: str) -> Variable:
    """A relative elevation on [-1, 1] (±1 = straight down/up) with five terms (ours)."""
    return Variable(
        name,
        -1.0,
        1.0,
        _symmetric(
            ELEVATION_TERMS,
            [
                ((-1, 1), (-0.2, 1), (-0.1, 0)),
                ((-0.2, 0), (-0.1, 1), (0, 0)),
                ((-0.1, 0), (0, 1), (0.1, 0)),
            ],
        ),
    )


def absolute_angle(name: str) -> Variable:
    """An absolute angle on [0, 1]: the direction terms folded at 0."""
    return Variable(
        name,
        0.0,
        1.0,
        (
            Term("ZERO", ((0, 1), (0.1, 0))),
            Term("SMALL", ((0, 0), (0.1, 1), (0.2, 0))),
            Term("MEDIUM", ((0.1, 0), (0.2, 1), (0.45, 1), (0.55, 0))),
            Term("LARGE", ((0.45, 0), (0.55, 1), (1, 1))),
        ),
    )


def time_till_collision(name: str = "time-till-collision") -> Variable:
    """A normalized time on [0, 1] (1 = at or beyond the sensing horizon)."""
    return Variable(
        name,
        0.0,
        1.0,
        _named(
            TIME_TERMS,
            [
                ((0, 1), (0.08, 1), (0.12, 0)),
                ((0.08, 0), (0.12, 1), (0.2, 1), (0.25, 0)),
                ((0.2, 0), (0.25, 1), (0.4, 1), (0.5, 0)),
                ((0.4, 0), (0.5, 1), (0.75, 1), (0.85, 0)),
                ((0.75, 0), (0.85, 1), (1, 1)),
            ],
        ),
    )


def arrival_time(name: str = "goal-arrival-time") -> Variable:
    """A normalized estimated time of arrival on [0, 1]."""
    return Variable(
        name,
        0.0,
        1.0,
        _named(
            TIME_TERMS,
            [
                ((0, 1), (0.03, 1), (0.06, 0)),
                ((0.03, 0), (0.06, 1), (0.15, 1), (0.2, 0)),
                ((0.15, 0), (0.2, 1), (0.4, 1), (0.5, 0)),
                ((0.4, 0), (0.5, 1), (0.75, 1), (0.85, 0)),
                ((0.75, 0), (0.85, 1), (1, 1)),
            ],
        ),
    )


def steer_direction(name: str = "steer-dir") -> Variable:
    """A turn command on [-1, 1] (a share of the maximal turn rate); no rule fired: 0."""
    return Variable(
        name,
        -1.0,
        1.0,
        _symmetric(
            STEER_DIR_TERMS,
            [
                ((-1, 1), (-0.1, 1), (-0.05, 0)),
                ((-0.1, 0), (-0.05, 1), (0, 0)),
                ((-0.05, 0), (0, 1), (0.05, 0)),
            ],
        ),
        default=0.0,
    )


def steer_pitch(name: str = "steer-dir-phi") -> Variable:
    """A pitch command on [-1, 1] with the elevation term names; no rule fired: 0."""
    base = steer_direction(name)
    terms = tuple(Term(n, t.points) for n, t in zip(STEER_PITCH_TERMS, base.terms, strict=True))
    return Variable(name, -1.0, 1.0, terms, default=0.0)


def steer_speed(name: str = "steer-speed") -> Variable:
    """A relative speed change on [-1, 1]; no rule fired: 0 (keep the speed)."""
    return Variable(
        name,
        -1.0,
        1.0,
        _symmetric(
            STEER_SPEED_TERMS,
            [
                ((-1, 1), (-0.3, 1), (-0.15, 0)),
                ((-0.3, 0), (-0.15, 1), (0, 0)),
                ((-0.15, 0), (0, 1), (0.15, 0)),
            ],
        ),
        default=0.0,
    )


def gap(name: str = "agent-distance") -> Variable:
    """The gap to another agent on [0, 1], in agent sensing radii (ours)."""
    return Variable(
        name,
        0.0,
        1.0,
        _named(
            GAP_TERMS,
            [
                ((0, 1), (0.05, 1), (0.15, 0)),
                ((0.05, 0), (0.15, 1), (0.35, 1), (0.5, 0)),
                ((0.35, 0), (0.5, 1), (0.7, 1), (0.85, 0)),
                ((0.7, 0), (0.85, 1), (1, 1)),
            ],
        ),
    )


def crowd(name: str = "agents-near") -> Variable:
    """How many agents are near, a quarter per agent, capped at 1 (ours)."""
    return Variable(
        name,
        0.0,
        1.0,
        _named(
            CROWD_TERMS,
            [
                ((0, 1), (0.125, 0)),
                ((0, 0), (0.25, 1), (0.5, 0)),
                ((0.25, 0), (0.5, 1), (0.75, 0)),
                ((0.5, 0), (0.75, 1), (1, 1)),
            ],
        ),
    )


def priority(name: str) -> Variable:
    """A dynamic priority or a strength on [0, 1] (points are ours)."""
    return Variable(
        name,
        0.0,
        1.0,
        _named(
            PRIORITY_TERMS,
            [
                ((0, 1), (0.05, 1), (0.15, 0)),
                ((0.05, 0), (0.15, 1), (0.35, 1), (0.45, 0)),
                ((0.35, 0), (0.45, 1), (0.6, 1), (0.7, 0)),
                ((0.6, 0), (0.7, 1), (1, 1)),
            ],
        ),
    )


def degree_of_applicability(name: str) -> Variable:
    """A behavior's DOA on [0, 1]; no rule fired: 0 (the behavior does not act)."""
    return Variable(
        name,
        0.0,
        1.0,
        _named(
            DOA_TERMS,
            [
                ((0, 1), (0.025, 1), (0.05, 0)),
                ((0.025, 0), (0.05, 1), (0.3, 1), (0.45, 0)),
                ((0.3, 0), (0.45, 1), (0.65, 1), (0.8, 0)),
                ((0.65, 0), (0.75, 1), (0.95, 1), (0.975, 0)),
                ((0.95, 0), (0.975, 1), (1, 1)),
            ],
        ),
        default=0.0,
    )


# ---------------------------------------------------------------- the named variables


def _paper_variable(name: str) -> Variable | None:
    """The paper's variable of a built-in name of the sensor table (None: no such)."""
    exact = {
        "time-till-collision": time_till_collision,
        "goal-arrival-time": arrival_time,
        "steer-dir": steer_direction,
        "steer-dir-theta": steer_direction,
        "steer-dir-phi": steer_pitch,
        "steer-speed": steer_speed,
        "runaway-strength": priority,
        "agent-time-till-collision": time_till_collision,
        "agent-distance": gap,
        "agents-near": crowd,
    }
    if name in exact:
        return exact[name](name)
    for prefix in ("collision", "goal", "runaway", "agent"):
        if name in (f"{prefix}-dir", f"{prefix}-dir-theta"):
            return direction(name)
        if name == f"{prefix}-dir-phi":
            return elevation(name)
        if name.startswith(f"{prefix}-dir-") and name.endswith("-abs"):
            return absolute_angle(name)
    if name.endswith("-priority"):
        return priority(name)
    if name.endswith("-doa"):
        return degree_of_applicability(name)
    return None


@functools.cache
def _catalog(registered: tuple[sensors.Sensor, ...]) -> dict[str, Variable]:
    own = {f.name: f.variable for s in registered for items in s.features.values() for f in items}
    table: dict[str, Variable] = {}
    for name in sensors.named():
        variable = own.get(name) or _paper_variable(name)
        if variable is None:
            raise DefinitionError(f"the sensor table's {name!r} has no variable in the catalog")
        table[name.lower()] = variable
    return table


def catalog() -> dict[str, Variable]:
    """Every named variable, keyed by lower-case name: each feature in 2D and 3D (the
    registered sensors' too), the motor commands, the priorities and the DOAs."""
    return dict(_catalog(sensors.user_sensors()))


def output_names() -> frozenset[str]:
    """The catalog variables that are commands (outputs): motor commands and DOAs."""
    return frozenset(n.lower() for n in (*sensors.MOTORS[2], *sensors.MOTORS[3], *sensors.DOAS))


def either_role_names() -> frozenset[str]:
    """The catalog variables that are an output in one ruleset and an input in
    another: the dynamic priorities, which a primitive computes and a Small
    composite reads. Every other catalog variable not in :func:`output_names` is an
    input."""
    return frozenset(f.name for f in sensors.PRIORITY_FEATURES)


#: The parser's default variables (``fuzzyevo.fuzzy.catalogs.CATALOGS``, as ``paper``).
PAPER = Catalog("paper", catalog, output_names, either_role_names)
