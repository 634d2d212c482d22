"""Every parameter of the worlds, in one documented place.

Units: lengths in world units, time in steps (one step = one control decision),
angles in radians. The paper gives none of these values; the defaults below are
ours: the ``paper`` preset, calibrated so that the hand-designed controllers score
about 140, the paper's anchor (see ``fuzzyevo.world.presets``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, fields
from typing import Any, NamedTuple, Self

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.registry import did_you_mean


class WorldParameterError(FuzzyevoError):
    """A world parameter outside its allowed range."""


class UnknownWorldParameterError(WorldParameterError):
    """A name that is no world parameter. Not a TypeError, as a dataclass's unknown
    keyword is: ``gymnasium.make`` re-raises a TypeError from an environment's
    constructor with its own text appended, and the message must stay the CLI's."""


def check_parameter_names(names: Iterable[str]) -> None:
    """Raise :class:`UnknownWorldParameterError` for the first of ``names`` that is no
    world parameter, suggesting the nearest: the one message of ``WorldParams(...)``,
    ``--world NAME=VALUE`` and a gymnasium environment's ``world_params``."""
    known = sorted(f.name for f in fields(WorldParams))
    for name in names:
        if name not in known:
            raise UnknownWorldParameterError(
                f"unknown world parameter {name!r}{did_you_mean(name, known)} "
                f"(world parameters: {', '.join(known)})"
            )


@dataclass(frozen=True)
class WorldParams:
    """World, agent, sensor, fitness and generator parameters.

    Agent and motion:
        agent_radius: the agent is a disc (2D) or ball (3D) of this radius.
        min_speed, max_speed: the speed stays in this range (units per step).
        initial_speed: the speed at the start of an episode.
        max_turn: the heading change per step for a steering command of magnitude 1
            (in 3D for yaw and for pitch each).
        max_speed_change: the speed change per step for a steer-speed of magnitude 1.
        max_steps: an episode ends after this many steps (the paper: 1500).
    Sensors (normalized to [0, 1], capped at 1):
        collision_horizon: steps of travel at the current speed within which a
            collision is predicted; time-till-collision = steps / horizon.
        sensing_margin: for predicting collisions (not for detecting them), obstacles
            are inflated by the agent's radius plus this margin.
        arrival_horizon: goal-arrival-time = (distance / speed) / horizon.
    Fitness (paper, Table 2; accumulated per step, hence "dense"):
        goal_reward, collision_penalty: on reaching the goal, on a collision.
        distance_weight: per step, minus weight * min(goal distance / distance_cap, 1).
        runaway_weight: per step, minus weight * runaway strength (in [0, 1]).
    Environment generator:
        goal_distance_min/max: start-goal distance.
        goal_radius: the goal is reached within this distance of its centre.
        obstacles_min/max, obstacle_radius_min/max: count and size of obstacles.
        hazards_min/max, hazard_radius_min/max: count and sensing radius of hazards.
        lateral_spread: obstacles and hazards are placed near the start-goal segment,
            their centre offset sideways by up to this many of their radii.
        obstacle_scatter: if positive, obstacles are scattered across the region
            between start and goal instead: an obstacle's centre is offset sideways by
            up to this fraction of the start-goal distance (uniform, whatever its
            radius; hazards keep ``lateral_spread``). 0, the default (every world before
            the ``cluttered`` preset), keeps the placement along the segment, drawing
            the same random numbers, so the generator's output is unchanged.
        heading_spread: the initial heading is off the goal direction by up to this
            angle (uniform; in 3D for yaw, and a third of it for pitch).
        max_elevation: in 3D, the goal's elevation seen from the start is within this.
        clearance: the least gap between an obstacle and the start or the goal area.
    Teams (docs/multi-agent/model.md):
        agents: the agents in one environment, stepped in lockstep, each an obstacle
            for the others (1: the single-agent world; at most 16).
        agent_sensing_radius: agent-distance is the gap to the agent on a collision
            course in these units (capped at 1); agents-near counts the agents
            within it.
    """

    # The defaults are the ``paper`` preset (world/presets.py says how it was
    # calibrated; ``compact`` is the world of the first reference runs).
    agent_radius: float = 0.5
    min_speed: float = 0.06
    max_speed: float = 0.19
    initial_speed: float = 0.095
    max_turn: float = 0.07
    max_speed_change: float = 0.0018
    max_steps: int = 1500
    collision_horizon: float = 320.0
    sensing_margin: float = 2.0
    arrival_horizon: float = 1600.0
    goal_reward: float = 150.0
    collision_penalty: float = 150.0
    distance_weight: float = 0.03
    runaway_weight: float = 0.06
    distance_cap: float = 100.0
    goal_distance_min: float = 60.0
    goal_distance_max: float = 90.0
    goal_radius: float = 2.0
    obstacles_min: int = 3
    obstacles_max: int = 7
    obstacle_radius_min: float = 2.0
    obstacle_radius_max: float = 6.0
    hazards_min: int = 2
    hazards_max: int = 4
    hazard_radius_min: float = 8.0
    hazard_radius_max: float = 15.0
    lateral_spread: float = 1.2
    obstacle_scatter: float = 0.0
    heading_spread: float = math.pi / 2
    max_elevation: float = math.pi / 6
    clearance: float = 3.0
    agents: int = 1
    agent_sensing_radius: float = 10.0

    def __new__(cls, *args: Any, **kwargs: Any) -> Self:
        # Before the dataclass's __init__, which says only "unexpected keyword
        # argument" for a misspelt name (dataclasses.replace comes here too).
        check_parameter_names(kwargs)
        return super().__new__(cls)

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise WorldParameterError(f"world parameter {field.name} must be a number")
            if not math.isfinite(value):
                raise WorldParameterError(f"world parameter {field.name} must be finite")
        positive = [
            "agent_radius",
            "max_speed",
            "max_turn",
            "collision_horizon",
            "arrival_horizon",
            "distance_cap",
            "goal_distance_min",
            "goal_radius",
            "obstacle_radius_min",
            "hazard_radius_min",
            "max_steps",
            "agents",
            "agent_sensing_radius",
        ]
        for name in positive:
            if getattr(self, name) <= 0:
                raise WorldParameterError(f"world parameter {name} must be positive")
        non_negative = [
            "min_speed",
            "max_speed_change",
            "goal_reward",
            "collision_penalty",
            "distance_weight",
            "runaway_weight",
            "obstacles_min",
            "hazards_min",
            "lateral_spread",
            "obstacle_scatter",
            "heading_spread",
            "max_elevation",
            "clearance",
            "sensing_margin",
        ]
        for name in non_negative:
            if getattr(self, name) < 0:
                raise WorldParameterError(f"world parameter {name} must not be negative")
        ordered = [
            ("min_speed", "max_speed"),
            ("goal_distance_min", "goal_distance_max"),
            ("obstacles_min", "obstacles_max"),
            ("obstacle_radius_min", "obstacle_radius_max"),
            ("hazards_min", "hazards_max"),
            ("hazard_radius_min", "hazard_radius_max"),
        ]
        for low, high in ordered:
            if getattr(self, low) > getattr(self, high):
                raise WorldParameterError(f"world parameter {low} is above {high}")
        if not self.min_speed <= self.initial_speed <= self.max_speed:
            raise WorldParameterError("initial_speed must lie in [min_speed, max_speed]")
        if self.obstacle_scatter > 1:
            raise WorldParameterError(
                "world parameter obstacle_scatter is a fraction of the start-goal distance: "
                "at most 1"
            )
        if self.heading_spread > math.pi or self.max_elevation >= math.pi / 2:
            raise WorldParameterError("heading_spread must be at most pi, max_elevation below pi/2")
        if self.agents > MAX_AGENTS:
            raise WorldParameterError(
                f"world parameter agents is the team size: 1 to {MAX_AGENTS}, not {self.agents}"
            )
        for name in (
            "max_steps",
            "agents",
            "obstacles_min",
            "obstacles_max",
            "hazards_min",
            "hazards_max",
        ):
            if int(getattr(self, name)) != getattr(self, name):
                raise WorldParameterError(f"world parameter {name} must be a whole number")

    def kernel_record(self) -> KernelWorld:
        """The parameters the simulator kernel reads, as a record of floats (built once
        per call of the kernel; numba keeps its fields in registers)."""
        return KernelWorld(*(float(getattr(self, name)) for name in KernelWorld._fields))

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def record(self) -> dict[str, float]:
        """The parameters as stored (a run's specification, and so its key; an
        environment file's generator settings): :meth:`as_dict` without the
        :data:`LATER_FIELDS` that hold their neutral value, so worlds that were stored
        before a field existed keep their keys and their shipped environments."""
        return {
            k: v
            for k, v in self.as_dict().items()
            if not (k in LATER_FIELDS and v == LATER_FIELDS[k])
        }


#: Fields added after results were stored, each with the value that leaves a world as
#: it was before the field existed: :meth:`WorldParams.record` leaves them out at it.
LATER_FIELDS: dict[str, float] = {
    "obstacle_scatter": 0.0,
    "agents": 1,
    "agent_sensing_radius": 10.0,
}

#: The largest team (the issue's range; agent-agent sensing is quadratic in it).
MAX_AGENTS = 16


class KernelWorld(NamedTuple):
    """The world as the compiled kernel reads it: the :class:`WorldParams` fields it
    needs, by name, as floats (``max_steps`` too: it is compared with a float count).
    A field added here is read by name in the kernel; nothing else to keep in step."""

    agent_radius: float
    min_speed: float
    max_speed: float
    initial_speed: float
    max_turn: float
    max_speed_change: float
    max_steps: float
    collision_horizon: float
    arrival_horizon: float
    goal_reward: float
    collision_penalty: float
    distance_weight: float
    runaway_weight: float
    distance_cap: float
    goal_radius: float
    sensing_margin: float
    agents: float
    agent_sensing_radius: float
