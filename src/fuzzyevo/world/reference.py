"""A slow, plain-Python simulator of the same model as :mod:`fuzzyevo.world.simulator`.

Written for clarity: one agent, one step at a time, with the plain-Python fuzzy
inference of :mod:`fuzzyevo.fuzzy.inference`. The tests hold the numba kernel to
it (same trajectories and fitness); it also serves to inspect an episode. It shares
no code with the kernel's step loop: the fusion methods (:func:`fuse`) and moving
obstacles (``obstacle_velocity``) are written again here, plainly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fuzzyevo.fuzzy.inference import InferenceResult, firing_strengths, infer
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.world import sensors
from fuzzyevo.world.environments import Environment, EnvironmentBatch
from fuzzyevo.world.episode import env_arrays
from fuzzyevo.world.features import PRIORITIES, features, motors
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.step import Agent


@dataclass
class Node:
    """A behavior: a ruleset, its children (with the output giving each child's DOA),
    and for a primitive the output that is its priority."""

    ruleset: Ruleset
    children: list[tuple[str, Node]] = field(default_factory=list)
    priority_output: str | None = None


@dataclass
class Episode:
    outcome: str
    steps: int
    fitness: float
    positions: list[tuple[float, float, float]]
    states: list[dict[str, float]]
    commands: list[tuple[float, ...]]


def wrap(angle: float) -> float:
    """Into (-pi, pi], as the kernel does (straight behind is +pi)."""
    angle = (angle + math.pi) % (2 * math.pi) - math.pi
    return math.pi if angle == -math.pi else angle


def relative(d: np.ndarray, yaw: float, pitch: float, three: bool) -> tuple[float, float]:
    if not three:
        if d[0] == 0 and d[1] == 0:
            return 0.0, 0.0
        return -wrap(math.atan2(d[1], d[0]) - yaw) / math.pi, 0.0
    f = np.array(
        [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]
    )
    left = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    up = np.cross(f, left)
    df, dl, du = d.dot(f), d.dot(left), d.dot(up)
    horizontal = math.hypot(df, dl)
    if horizontal == 0 and du == 0:
        return 0.0, 0.0
    theta = math.atan2(dl, df) if horizontal > 0 else 0.0
    return -theta / math.pi, math.atan2(du, horizontal) / (math.pi / 2)


def sense(
    env: Environment,
    position: np.ndarray,
    yaw: float,
    pitch: float,
    speed: float,
    params: WorldParams,
    obstacle_centers: np.ndarray | None = None,
) -> tuple[dict[str, float], float, float]:
    """The features sensed at ``position``; ``obstacle_centers``: where the obstacles
    are at this step (default: where the environment puts them)."""
    three = env.dims == 3
    centers = env.obstacle_centers if obstacle_centers is None else obstacle_centers
    heading = np.array(
        [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]
    )
    moving = max(speed, 1e-9)
    best, best_center = math.inf, None
    for center, radius in zip(centers, env.obstacle_radii, strict=True):
        to_center = center - position
        reach = radius + params.agent_radius + params.sensing_margin
        c = to_center.dot(to_center) - reach * reach
        b = to_center.dot(heading)
        if b > 0 and c <= 0:
            best, best_center = 0.0, center
            break
        if b > 0 and b * b - c >= 0:
            t = b - math.sqrt(b * b - c)
            if t < best:
                best, best_center = t, center
    ttc, collision = 1.0, (0.0, 0.0)
    if best_center is not None and best / moving / params.collision_horizon < 1.0:
        ttc = best / moving / params.collision_horizon
        collision = relative(best_center - position, yaw, pitch, three)
    to_goal = env.goal - position
    distance = float(np.linalg.norm(to_goal))
    goal = relative(to_goal, yaw, pitch, three)
    arrival = min(1.0, distance / moving / params.arrival_horizon)
    force = np.zeros(3)
    for center, radius in zip(env.hazard_centers, env.hazard_radii, strict=True):
        away = position - center
        d = float(np.linalg.norm(away))
        if d < radius:
            force += (1 - d / radius) * away / d if d > 0 else -heading
    strength = min(1.0, float(np.linalg.norm(force)))
    runaway = relative(force, yaw, pitch, three) if strength > 0 else (0.0, 0.0)
    values: dict[str, float] = {}
    for prefix, (theta, phi) in (("collision", collision), ("goal", goal), ("runaway", runaway)):
        if three:
            values[f"{prefix}-dir-theta"], values[f"{prefix}-dir-phi"] = theta, phi
            values[f"{prefix}-dir-theta-abs"], values[f"{prefix}-dir-phi-abs"] = (
                abs(theta),
                abs(phi),
            )
            values[f"{prefix}-dir-max-abs"] = max(abs(theta), abs(phi) / 2)
        else:
            values[f"{prefix}-dir"], values[f"{prefix}-dir-abs"] = theta, abs(theta)
    values.update(
        {"time-till-collision": ttc, "goal-arrival-time": arrival, "runaway-strength": strength}
    )
    values.update({n: v for n, v in sensors.ALONE.items() if n in features(env.dims)})
    values.update(dict.fromkeys(PRIORITIES, 0.0))
    registered = [s for s in sensors.sensors(env.dims) if s.compute is not None]
    if registered:
        _registered_sensors(registered, values, env, position, yaw, pitch, speed, params, centers)
    assert set(values) == set(features(env.dims))
    return values, distance, strength


def _registered_sensors(
    registered: list[sensors.Sensor],
    values: dict[str, float],
    env: Environment,
    position: np.ndarray,
    yaw: float,
    pitch: float,
    speed: float,
    params: WorldParams,
    centers: np.ndarray,
) -> None:
    """The registered sensors' features, from their compute functions run as plain
    Python on the records the kernel gives them (world.sensors)."""
    dims = env.dims
    names = features(dims)
    row = np.array([values.get(name, 0.0) for name in names])
    arrays = env_arrays(EnvironmentBatch.of([env]))
    now = arrays.obstacle_centers.copy()  # where the obstacles are at this step
    now[0, : len(centers)] = centers
    arrays = arrays._replace(obstacle_centers=now)
    agent = Agent(
        float(position[0]),
        float(position[1]),
        float(position[2]),
        yaw,
        pitch,
        math.cos(yaw),
        math.sin(yaw),
        math.cos(pitch),
        math.sin(pitch),
        speed,
        0.0,
    )
    for sensor in registered:
        compute: Any = sensor.compute  # a numba dispatcher
        compute.py_func(
            row,
            sensors.column(dims, sensor.features[dims][0].name),
            dims == 3,
            agent,
            0,
            arrays,
            params.kernel_record(),
        )
    for sensor in registered:
        for f in sensor.features[dims]:
            values[f.name] = float(row[sensors.column(dims, f.name)])


def _primitives(node: Node) -> list[Node]:
    if not node.children:
        return [node]
    return [p for _, child in node.children for p in _primitives(child)]


@dataclass
class Why:
    """What :func:`control` weighed, per primitive in pre-order: its weight's share of
    all primitives' weights (0 when they sum to 0), its own commands (NaN where it was
    not evaluated or did not fire), and per evaluated node (pre-order index) its
    rules' firing strengths."""

    shares: list[float] = field(default_factory=list)
    commands: list[tuple[float, ...]] = field(default_factory=list)
    strengths: dict[int, list[float]] = field(default_factory=dict)


def _nodes(node: Node) -> list[Node]:
    return [node, *(n for _, child in node.children for n in _nodes(child))]


def control(
    root: Node,
    state: dict[str, float],
    dims: int,
    needs_priorities: bool,
    why: Why | None = None,
    fusion: str = "center-of-sums",
    fusion_cut: float = 0.0,
) -> tuple[float, ...]:
    """The motor commands of a behavior tree in ``state`` (paper, Eqs. 3 and 4, with
    the default ``fusion``; ``fusion_cut``: the threshold method's cut); ``why``, if
    given, is filled with what decided them."""
    names = motors(dims)
    done: dict[int, InferenceResult] = {}
    weights: dict[int, float] = {}
    own: dict[int, tuple[float, ...]] = {}
    order = {id(n): k for k, n in enumerate(_nodes(root))}
    if needs_priorities:
        for primitive in _primitives(root):
            result = infer(primitive.ruleset, state)
            done[id(primitive)] = result
            if primitive.priority_output:
                state[primitive.priority_output] = result.values[primitive.priority_output]
    contributions: list[tuple[float, dict[str, float], dict[str, float]]] = []

    def visit(node: Node, weight: float) -> None:
        if weight <= 0:
            return
        result = done.get(id(node)) or infer(node.ruleset, state)
        if why is not None:
            why.strengths[order[id(node)]] = firing_strengths(node.ruleset, state)
        if node.children:
            for output, child in node.children:
                visit(child, weight * result.values[output])
            return
        numerators, denominators = result.numerators, result.denominators
        if fusion == "unit-area":
            numerators, denominators = unit_area_sums(node.ruleset, state)
        contributions.append((weight, numerators, denominators))
        weights[id(node)] = weight
        own[id(node)] = tuple(
            numerators[n] / denominators[n] if denominators.get(n, 0.0) > 0 else math.nan
            for n in names
        )

    visit(root, 1.0)
    if why is not None:
        leaves = _primitives(root)
        total = sum(weights.get(id(p), 0.0) for p in leaves)
        why.shares = [weights.get(id(p), 0.0) / total if total > 0 else 0.0 for p in leaves]
        why.commands = [own.get(id(p), (math.nan,) * len(names)) for p in leaves]
    return tuple(fuse(fusion, name, contributions, fusion_cut) for name in names)


def unit_area_sums(ruleset: Ruleset, state: dict[str, float]) -> tuple[dict, dict]:
    """The Center-of-Sums numerators and denominators of ``ruleset`` in ``state``
    with every concluded set scaled to unit area (product implication): a fired rule
    of strength ``mu`` adds ``mu`` times its set's centroid, and ``mu``."""
    numerators = {v.name: 0.0 for v in ruleset.outputs}
    denominators = {v.name: 0.0 for v in ruleset.outputs}
    for rule, mu in zip(ruleset.rules, firing_strengths(ruleset, state), strict=True):
        if mu <= 0.0:
            continue
        for consequent in rule.consequents:
            variable = ruleset.output(consequent.variable)
            area, moment = variable.term(consequent.term).integrals(
                variable.low, variable.high, consequent.very
            )
            numerators[variable.name] += mu * (moment / area)
            denominators[variable.name] += mu
    return numerators, denominators


def fuse(
    method: str,
    name: str,
    contributions: Sequence[tuple[float, dict[str, float], dict[str, float]]],
    cut: float = 0.0,
) -> float:
    """Motor command ``name`` from the evaluated primitives' (weight, numerators,
    denominators), in pre-order, by fusion ``method`` (world.fusion gives the formulas;
    written again here, plainly, as the kernel's oracle; ``cut``: the threshold
    method's). For ``unit-area`` the sums given are already those of unit-area sets
    (:func:`unit_area_sums`)."""
    fired = [(w, num[name], den[name]) for w, num, den in contributions if den.get(name, 0) > 0]
    if method in ("center-of-sums", "unit-area", "threshold"):
        kept = [(w, n, d) for w, n, d in fired if method != "threshold" or w >= cut]
        numerator = sum(w * n for w, n, _ in kept)
        denominator = sum(w * d for w, _, d in kept)
        return numerator / denominator if denominator > 0 else 0.0
    if not fired:
        return 0.0
    if method == "first-primitive":
        return fired[0][1] / fired[0][2]
    if method == "winner-take-all":
        best = max(w for w, _, _ in fired)
        n, d = next((n, d) for w, n, d in fired if w == best)  # the first of a tie
        return n / d
    if method == "weighted-crisp":
        return sum(w * n / d for w, n, d in fired) / sum(w for w, _, _ in fired)
    raise ValueError(f"unknown fusion method {method!r}")


def run_episode(
    env: Environment,
    root: Node,
    params: WorldParams,
    needs_priorities: bool = False,
    max_steps: int | None = None,
    on_step: Callable[[int, dict[str, float], tuple[float, ...]], None] | None = None,
    fusion: str = "center-of-sums",
    obstacle_velocity: np.ndarray | None = None,
    fusion_cut: float = 0.0,
) -> Episode:
    """One episode; ``obstacle_velocity[j]``: obstacle ``j`` moves by this much per
    step (at step ``t`` it is at its centre plus ``t`` times that, for the sensing
    and the collision of that step)."""
    three = env.dims == 3
    velocity = (
        np.zeros_like(env.obstacle_centers)
        if obstacle_velocity is None
        else np.asarray(obstacle_velocity, dtype=float)
    )
    position = env.start.astype(float).copy()
    yaw, pitch = float(env.yaw), float(env.pitch) if three else 0.0
    speed = params.initial_speed
    fitness = 0.0
    positions = [tuple(position)]
    states: list[dict[str, float]] = []
    commands: list[tuple[float, ...]] = []
    limit = params.max_steps if max_steps is None else max_steps
    for step in range(limit):
        centers = env.obstacle_centers + step * velocity if velocity.any() else None
        state, distance, strength = sense(env, position, yaw, pitch, speed, params, centers)
        fitness -= params.distance_weight * min(distance / params.distance_cap, 1.0)
        fitness -= params.runaway_weight * strength
        command = control(
            root, state, env.dims, needs_priorities, fusion=fusion, fusion_cut=fusion_cut
        )
        states.append(state)
        commands.append(command)
        if on_step:
            on_step(step, state, command)
        yaw = yaw - command[0] * params.max_turn
        yaw = wrap(yaw)
        if three:
            pitch = min(math.pi / 2, max(-math.pi / 2, pitch + command[1] * params.max_turn))
        speed = min(
            params.max_speed, max(params.min_speed, speed + command[-1] * params.max_speed_change)
        )
        position = position + speed * np.array(
            [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]
        )
        positions.append(tuple(position))
        now = env.obstacle_centers if centers is None else centers
        for center, radius in zip(now, env.obstacle_radii, strict=True):
            if np.sum((center - position) ** 2) < (radius + params.agent_radius) ** 2:
                return Episode(
                    "collision",
                    step + 1,
                    fitness - params.collision_penalty,
                    positions,
                    states,
                    commands,
                )
        if np.sum((env.goal - position) ** 2) < params.goal_radius**2:
            return Episode(
                "goal", step + 1, fitness + params.goal_reward, positions, states, commands
            )
    return Episode("timeout", limit, fitness, positions, states, commands)


def hierarchy(composite: Ruleset, primitives: Sequence[tuple[str, Ruleset]]) -> Node:
    """A one-level hierarchy: ``primitives`` are (behavior name, ruleset) pairs."""
    return Node(
        composite,
        [
            (f"{name}-doa", Node(ruleset, priority_output=f"{name}-priority"))
            for name, ruleset in primitives
        ],
    )
