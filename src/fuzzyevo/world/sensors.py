"""The sensors: one table from which the state vector, its named variables and the
kernel's columns all come.

A :class:`Sensor` is a named group of :class:`Feature` s per world dimension (2, 3);
a feature is a name, its fuzzy variable (with its terms; the built-in features' are
the paper's, in :mod:`fuzzyevo.behaviors.catalog`), the relative angles it is
made of (bits ``WANT_*``: the simulator computes an angle only when some ruleset
reads a feature made of it), and the feature a Large or Medium composite reads
instead of it (paper, section 6). The state vector of a ``dims``-D world is, in
order, the features of every sensor (the built-in ones, then the ones registered
with :func:`register_sensor`, each in the order given) and then the dynamic
priorities, which are not sensed (the hierarchy fills them from the primitives'
priority outputs). A compiled ruleset's input column ``c`` is feature ``c``.

Everything else is read off this table: the feature order
(:func:`fuzzyevo.world.features.features`, :func:`sensed_features`), the names
rulesets use (:func:`named`: the features', the motor commands', the priorities' and
the DOAs'; :func:`fuzzyevo.behaviors.catalog.catalog` gives each its variable, a
registered sensor's from its feature), the angle bits (:func:`angle_bits`), the
Large and Medium abstractions (:func:`abstraction`) and the columns that
:func:`fuzzyevo.world.step.sense` writes (:func:`column`, compile-time constants of
that kernel; :mod:`fuzzyevo.jit` fingerprints this module, so a changed table
recompiles it).

Your own sensor
---------------
One entry and one function: a :class:`Sensor` whose features each have a
variable, and a ``numba.njit`` function that computes them, given to
:func:`register_sensor`. The function is called for every agent and step, after the
built-in sensors, as::

    compute(state, first, three, agent, e, env, world)

and writes its features, in the order of ``features[dims]``, to ``state[first]``,
``state[first + 1]``, ... (``state``: the agent's row; every feature of the sensor on
every call). ``three``: a 3D world; ``agent``: the agent's state, a
:class:`~fuzzyevo.world.step.Agent` record (``agent.px, agent.py, agent.pz`` the
position, ``agent.yaw``, ``agent.pitch`` and ``agent.cy, agent.sy, agent.cp,
agent.sp`` the cosines and sines of yaw and pitch: forward is
``(cp * cy, cp * sy, sp)``; ``agent.speed``); ``e`` the agent's environment in
``env``, a :class:`~fuzzyevo.world.step.Scene` (``env.obstacle_centers[e, j]``,
where obstacle ``j`` is at this step, ``env.obstacle_radii[e, j]`` for
``j < env.obstacle_count[e]``, ``env.goal[e]``, the hazards likewise); ``world`` the
world's parameters, a :class:`~fuzzyevo.world.params.KernelWorld` record
(``world.max_speed``, ``world.collision_horizon``, ...). The built-in features are already
in ``state`` (at :func:`column`), but a built-in angle reads 0 unless a ruleset
reads it or your feature names it in its ``angles``. The plain-Python reference
simulator calls ``compute.py_func`` with the same arguments, so the tests can hold
the kernel to it.

While any sensor is registered, the simulator runs a copy of its kernel compiled
(once per process and set of sensors, not cached on disk: seconds) with your
functions inlined; with none, the cached default kernel. Registering changes the
state vector of every task (:func:`fuzzyevo.behaviors.tasks.schema`), so register
before building rulesets, and :func:`unregister_sensor` when done (a test:
``with REGISTRY.temporarily(sensor.name, sensor):``).

A sensor that spawned processes and Dask workers must see too (``workers > 1``) is
declared in its package's entry-point group ``fuzzyevo.sensors`` (the value names a
:class:`Sensor`, or a callable returning sensors); every process reads the group on
its first look at the table, so a worker's state vector is the parent's::

    [project.entry-points."fuzzyevo.sensors"]
    proximity = "mypackage.sensors:PROXIMITY"
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.language import KEYWORDS
from fuzzyevo.fuzzy.variables import Variable
from fuzzyevo.registry import Registry

DIMS = (2, 3)
#: The abstraction levels a state of sensed features can be read at (each feature names
#: its large and medium stand-ins); small reads priorities, not features.
SENSED_LEVELS = ("full", "large", "medium")
_NAME = re.compile(r"[a-z_][a-z0-9_\-]*")

#: The relative angles :func:`fuzzyevo.world.step.sense` can leave out: for each
#: built-in sensor its azimuth (theta; the direction in 2D) and its elevation (phi).
WANT_COLLISION_THETA, WANT_COLLISION_PHI = 1, 2
WANT_GOAL_THETA, WANT_GOAL_PHI = 4, 8
WANT_RUNAWAY_THETA, WANT_RUNAWAY_PHI = 16, 32
#: The direction of the agent on a collision course (multi-agent worlds).
WANT_AGENT_THETA, WANT_AGENT_PHI = 64, 128
WANT_ALL = 255


@dataclass(frozen=True)
class Feature:
    """One column of the state vector.

    name: the feature's name, which is its variable's (lower case).
    variable: its fuzzy variable, with the terms rules name (a registered sensor's
        features need one; the built-in features' are the paper's, in
        :mod:`fuzzyevo.behaviors.catalog`, and None here).
    angles: the built-in relative angles it is made of (``WANT_*`` bits); 0 if none.
    large / medium: the feature a Large / Medium composite reads instead of this
        one (None: this one).
    """

    name: str
    variable: Variable | None = None
    angles: int = 0
    large: str | None = None
    medium: str | None = None

    def __post_init__(self) -> None:
        if self.variable is not None and not isinstance(self.variable, Variable):
            raise FuzzyevoError(
                f"feature {self.name!r} needs a fuzzy Variable, not {self.variable!r}"
            )
        if not _NAME.fullmatch(self.name) or self.name.upper() in KEYWORDS:
            raise FuzzyevoError(
                f"feature {self.name!r}: a name rules can use is lower-case letters, "
                "digits, '-' and '_', and no keyword"
            )
        if self.variable is not None and self.variable.name != self.name:
            raise FuzzyevoError(
                f"feature {self.name!r} has the variable {self.variable.name!r}: "
                "give both the same name"
            )
        if not isinstance(self.angles, int) or not 0 <= self.angles <= WANT_ALL:
            raise FuzzyevoError(
                f"feature {self.name!r}: angles must be WANT_* bits, not {self.angles!r}"
            )


@dataclass(frozen=True, eq=False)
class Sensor:
    """A group of features computed together, per world dimension.

    features: per dims (2, 3) the sensor's features in column order; a sensor may
        leave a dims out (no features there).
    compute: None for the built-in sensors (:func:`fuzzyevo.world.step.sense`
        computes them); for yours, the ``numba.njit`` function described in the
        module's documentation.
    """

    name: str
    features: Mapping[int, tuple[Feature, ...]]
    compute: Callable[..., Any] | None = None
    #: Sensed only in a team (other agents): alone in its world an agent reads
    #: :data:`ALONE`, and a single-agent environment does not observe these features.
    team: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise FuzzyevoError(f"a sensor needs a name, not {self.name!r}")
        if not isinstance(self.features, Mapping) or not self.features:
            raise FuzzyevoError(
                f"sensor {self.name!r}: features must map dims (2, 3) to features, "
                f"not {self.features!r}"
            )
        bad = [d for d in self.features if d not in DIMS]
        if bad:
            raise FuzzyevoError(
                f"sensor {self.name!r}: features are per dims 2 and 3, not {bad[0]!r}"
            )
        table: dict[int, tuple[Feature, ...]] = {}
        for dims in DIMS:
            if dims not in self.features:
                continue
            given = self.features[dims]
            items = tuple(given) if isinstance(given, Iterable) else (given,)
            if not items:
                raise FuzzyevoError(f"sensor {self.name!r} has no features in {dims}D")
            for item in items:
                if not isinstance(item, Feature):
                    raise FuzzyevoError(
                        f"sensor {self.name!r}: {item!r} is not a Feature "
                        "(a name with its fuzzy variable)"
                    )
            table[dims] = items
        object.__setattr__(self, "features", table)
        seen: dict[str, Feature] = {}
        for dims, items in table.items():
            names = [f.name for f in items]
            if len(set(names)) != len(names):
                raise FuzzyevoError(f"sensor {self.name!r} names a feature twice in {dims}D")
            for f in items:
                if seen.setdefault(f.name, f) != f:
                    raise FuzzyevoError(
                        f"sensor {self.name!r}: feature {f.name!r} differs between 2D and 3D"
                    )


# ---------------------------------------------------------------- the built-in table


def _relative(prefix: str, theta: int, phi: int, magnitude: Feature) -> dict[int, tuple]:
    """A direction sensor: the relative direction of something, and its magnitude."""
    return {
        2: (
            Feature(
                f"{prefix}-dir",
                None,
                theta,
                large=f"{prefix}-dir-abs",
                medium=f"{prefix}-dir-abs",  # Medium is Large in 2D
            ),
            magnitude,
        ),
        3: (
            Feature(
                f"{prefix}-dir-theta",
                None,
                theta,
                f"{prefix}-dir-theta-abs",
                f"{prefix}-dir-max-abs",
            ),
            Feature(
                f"{prefix}-dir-phi",
                None,
                phi,
                f"{prefix}-dir-phi-abs",
                f"{prefix}-dir-max-abs",
            ),
            magnitude,
        ),
    }


def _absolute(prefix: str, theta: int, phi: int) -> dict[int, tuple]:
    """A direction's absolute angles: 2D ``|dir|``; 3D ``|theta|``, ``|phi|`` and
    ``max(|theta|, |phi| / 2)`` (what Medium reads)."""

    def angle(suffix: str, bits: int, medium: str | None = None) -> Feature:
        name = f"{prefix}-dir-{suffix}"
        return Feature(name, None, bits, medium=medium)

    max_abs = f"{prefix}-dir-max-abs"
    return {
        2: (angle("abs", theta),),
        3: (
            angle("theta-abs", theta, max_abs),
            angle("phi-abs", phi, max_abs),
            angle("max-abs", theta | phi),
        ),
    }


_DIRECTIONS = (
    ("collision", WANT_COLLISION_THETA, WANT_COLLISION_PHI),
    ("goal", WANT_GOAL_THETA, WANT_GOAL_PHI),
    ("runaway", WANT_RUNAWAY_THETA, WANT_RUNAWAY_PHI),
)
_MAGNITUDES = {
    "collision": Feature("time-till-collision"),
    "goal": Feature("goal-arrival-time"),
    "runaway": Feature("runaway-strength"),
}


def _agents() -> dict[int, tuple]:
    """The other agents of a team (docs/multi-agent/model.md): the direction of the
    one on a collision course and the time till that collision, the gap to it, and
    how many agents are near; then the direction's absolute angles."""
    relative = _relative(
        "agent", WANT_AGENT_THETA, WANT_AGENT_PHI, Feature("agent-time-till-collision")
    )
    absolute = _absolute("agent", WANT_AGENT_THETA, WANT_AGENT_PHI)
    extra = (Feature("agent-distance"), Feature("agents-near"))
    return {d: (*relative[d], *extra, *absolute[d]) for d in DIMS}


#: The sensors :func:`fuzzyevo.world.step.sense` computes, in column order: each
#: behavior's relative direction and magnitude, then every absolute angle; then the
#: other agents of a team (:func:`fuzzyevo.world.step.sense_team`), last so that the
#: single-agent columns kept their places when they came.
BUILTIN: tuple[Sensor, ...] = (
    *(Sensor(p, _relative(p, t, f, _MAGNITUDES[p])) for p, t, f in _DIRECTIONS),
    Sensor(
        "absolute-directions",
        {d: tuple(x for p, t, f in _DIRECTIONS for x in _absolute(p, t, f)[d]) for d in DIMS},
    ),
    Sensor("agents", _agents(), team=True),
)

#: The agent features of an agent alone in its world (docs/multi-agent/model.md):
#: no agent on a collision course (DISTANT, no direction, FAR), none near.
ALONE: dict[str, float] = {
    "agent-time-till-collision": 1.0,
    "agent-distance": 1.0,
    "agents-near": 0.0,
    **{f.name: 0.0 for f in (*_agents()[2], *_agents()[3]) if f.name.startswith("agent-dir")},
}

#: The behaviors whose dynamic priorities and DOAs the shipped tasks use (the
#: paper's three, then AGENTAVOIDANCE of the multi-agent tasks).
BEHAVIORS = ("collision-avoidance", "goal-seek", "runaway", "agent-avoidance")

#: The state's last columns: the dynamic priorities (not sensed).
PRIORITY_FEATURES = tuple(Feature(f"{b}-priority") for b in BEHAVIORS)

#: The motor commands' names per dims, the first outputs of every task's schema (their
#: variables, like every built-in feature's, are in :mod:`fuzzyevo.behaviors.catalog`).
MOTORS: dict[int, tuple[str, ...]] = {
    2: ("steer-dir", "steer-speed"),
    3: ("steer-dir-theta", "steer-dir-phi", "steer-speed"),
}

#: Each behavior's degree of applicability (its name), a composite's outputs.
DOAS = tuple(f"{b}-doa" for b in BEHAVIORS)


# ---------------------------------------------------------------- views of the table


def check_dims(dims: int) -> int:
    if dims not in DIMS:
        raise FuzzyevoError(f"dims must be 2 or 3, not {dims}")
    return dims


def sensors(dims: int) -> tuple[Sensor, ...]:
    """The sensors with features in ``dims``, in column order (built-in, then yours)."""
    check_dims(dims)
    return tuple(s for s in (*BUILTIN, *REGISTRY.values()) if dims in s.features)


def user_sensors() -> tuple[Sensor, ...]:
    """The registered sensors (entry points first), in registration order."""
    return REGISTRY.values()


@functools.cache
def _state(dims: int) -> tuple[Feature, ...]:
    return (*(f for s in sensors(dims) for f in s.features[dims]), *PRIORITY_FEATURES)


@functools.cache
def _columns(dims: int) -> dict[str, int]:
    return {f.name: c for c, f in enumerate(_state(dims))}


@functools.cache
def _features() -> dict[str, Feature]:
    return {f.name: f for dims in DIMS for f in _state(dims)}


def state_features(dims: int) -> tuple[Feature, ...]:
    """Every column of the state vector: the sensed features, then the priorities."""
    return _state(check_dims(dims))


def sensed_features(dims: int) -> tuple[str, ...]:
    """The sensed features' names in column order (no priorities)."""
    return tuple(f.name for f in state_features(dims)[: -len(PRIORITY_FEATURES)])


def observed_features(dims: int, team: bool = False) -> tuple[str, ...]:
    """The sensed features an agent can tell apart: all of them in a team, else
    without the team sensors' (alone, they read :data:`ALONE` whatever the state)."""
    return tuple(f.name for s in sensors(dims) if team or not s.team for f in s.features[dims])


def column(dims: int, name: str) -> int:
    """The state column of feature ``name`` in ``dims``."""
    try:
        return _columns(check_dims(dims))[name]
    except KeyError:
        raise FuzzyevoError(f"no feature {name!r} in {dims}D") from None


def feature(name: str) -> Feature:
    """A feature (in either dims, priorities included) by name."""
    try:
        return _features()[name]
    except KeyError:
        raise FuzzyevoError(f"no feature {name!r}") from None


def angle_bits(dims: int) -> tuple[int, ...]:
    """Per state column: the angles it is made of (0 for the other features), so the
    simulator computes only the angles some ruleset reads."""
    return tuple(f.angles for f in state_features(dims))


def abstraction(feature_names: Sequence[str], level: str) -> tuple[str, ...]:
    """A primitive's Full state as a composite at ``level`` (full, large, medium)
    reads it: each feature's ``large`` / ``medium`` stand-in, once each, in order.
    (Small reads the primitive's priority, which is no function of its features.)"""
    if level not in SENSED_LEVELS:
        raise FuzzyevoError(
            f"abstraction level must be one of {', '.join(SENSED_LEVELS)}, not {level!r}"
        )
    out: dict[str, None] = {}
    for name in feature_names:
        f = feature(name)
        stand_in = {"full": None, "large": f.large, "medium": f.medium}[level]
        out[stand_in or name] = None
    return tuple(out)


def motors(dims: int) -> tuple[str, ...]:
    return MOTORS[check_dims(dims)]


def named() -> tuple[str, ...]:
    """Every name the table gives a variable, once each: each feature in 2D and 3D (the
    registered sensors' too), the priorities, the motor commands and the DOAs."""
    return tuple(dict.fromkeys((*_features(), *MOTORS[2], *MOTORS[3], *DOAS)))


# ---------------------------------------------------------------- registration


def _changed() -> None:
    for cached in (_state, _columns, _features):
        cached.cache_clear()


def _checked(name: str, sensor: object) -> Sensor:
    """A sensor that may be registered: its own name, a compute function, a variable
    for every feature, and no name any other sensor or variable has."""
    if not isinstance(sensor, Sensor):
        raise FuzzyevoError(f"register_sensor takes a Sensor, not {sensor!r}")
    if sensor.compute is None or not callable(getattr(sensor.compute, "py_func", None)):
        raise FuzzyevoError(
            f"sensor {sensor.name!r} needs compute, a numba.njit function, not {sensor.compute!r}"
        )
    if any(s.name == sensor.name for s in BUILTIN) or sensor.name in REGISTRY:
        raise FuzzyevoError(f"a sensor named {sensor.name!r} exists already")
    taken = named()
    for items in sensor.features.values():
        for f in items:
            if f.variable is None:
                raise FuzzyevoError(
                    f"sensor {sensor.name!r}: feature {f.name!r} needs a fuzzy Variable"
                )
            if f.name in taken:
                raise FuzzyevoError(f"sensor {sensor.name!r}: the name {f.name!r} is taken already")
    known = set(taken) | {f.name for items in sensor.features.values() for f in items}
    for items in sensor.features.values():
        for f in items:
            for stand_in in (f.large, f.medium):
                if stand_in is not None and stand_in not in known:
                    raise FuzzyevoError(
                        f"sensor {sensor.name!r}: feature {f.name!r} abstracts to "
                        f"{stand_in!r}, which is no feature"
                    )
    return sensor


def _provided(entry: str, loaded: object) -> list[tuple[str, Sensor]]:
    """An entry point of ``fuzzyevo.sensors`` is a :class:`Sensor`, or a callable that
    returns its sensors."""
    found: Any = loaded() if callable(loaded) and not isinstance(loaded, Sensor) else loaded
    items = [found] if isinstance(found, Sensor) else list(found)
    return [(getattr(s, "name", repr(s)), s) for s in items]


#: The registered sensors by name, after the built-in ones: the entry points of group
#: ``fuzzyevo.sensors`` (every one loaded on the first lookup, in every process that
#: builds a state vector: spawned and Dask workers too), then :func:`register_sensor`'s.
#: Tests register one for a block with ``REGISTRY.temporarily(sensor.name, sensor)``.
REGISTRY: Registry[Sensor] = Registry(
    "sensor", "fuzzyevo.sensors", check=_checked, provider=_provided, changed=_changed
)


def register_sensor(sensor: Sensor) -> Sensor:
    """Add ``sensor`` after the sensors there are (see the module's documentation).
    A name already used, by a sensor or by any named variable, is an error."""
    return REGISTRY.register(_checked("", sensor).name, sensor, "register_sensor")


def unregister_sensor(name: str) -> None:
    """Remove the registered sensor ``name`` (the built-in ones stay)."""
    if any(s.name == name for s in BUILTIN):
        raise FuzzyevoError(f"the built-in sensor {name!r} cannot be removed")
    REGISTRY.unregister(name)
