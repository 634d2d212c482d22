"""The sensor table: it gives today's features, variables, angle bits, columns and
abstractions, and a user's sensor runs in the kernel and the reference alike."""

from __future__ import annotations

import ast
import math

import numba
import numpy as np
import pytest
from repo import REPO

from fuzzyevo.behaviors import catalog as fuzzy_catalog
from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import get_task, primitive_state, task_environments
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy import Term, Variable, parse_ruleset
from fuzzyevo.jit import PACKAGE, kernel_modules
from fuzzyevo.world import episode, features, sensors, step, team
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.reference import Node, run_episode
from fuzzyevo.world.reference import sense as reference_sense
from fuzzyevo.world.simulator import OUTCOMES

# ---------------------------------------------------------------- today's values, literally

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
    # the team sensors (issue 23), after the single-agent ones, which kept their columns
    "agent-dir",
    "agent-time-till-collision",
    "agent-distance",
    "agents-near",
    "agent-dir-abs",
    "collision-avoidance-priority",
    "goal-seek-priority",
    "runaway-priority",
    "agent-avoidance-priority",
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
    "agent-dir-theta",
    "agent-dir-phi",
    "agent-time-till-collision",
    "agent-distance",
    "agents-near",
    "agent-dir-theta-abs",
    "agent-dir-phi-abs",
    "agent-dir-max-abs",
    "collision-avoidance-priority",
    "goal-seek-priority",
    "runaway-priority",
    "agent-avoidance-priority",
)
ANGLE_BITS_2D = (1, 0, 4, 0, 16, 0, 1, 4, 16, 64, 0, 0, 0, 64, 0, 0, 0, 0)
ANGLE_BITS_3D = (
    *(1, 2, 0, 4, 8, 0, 16, 32, 0, 1, 2, 3, 4, 8, 12, 16, 32, 48),
    *(64, 128, 0, 0, 0, 64, 128, 192),
    *(0, 0, 0, 0),
)
PRIORITIES = (
    "collision-avoidance-priority",
    "goal-seek-priority",
    "runaway-priority",
    "agent-avoidance-priority",
)
N_PRIORITIES = len(PRIORITIES)


def todays_catalog():
    """The named variables as fuzzy/catalog.py built them before the sensor table."""
    c = fuzzy_catalog
    variables = [
        c.time_till_collision(),
        c.arrival_time(),
        c.priority("runaway-strength"),
        c.steer_direction(),
        c.steer_direction("steer-dir-theta"),
        c.steer_pitch(),
        c.steer_speed(),
    ]
    for prefix in ("collision", "goal", "runaway"):
        variables += [
            c.direction(f"{prefix}-dir"),
            c.direction(f"{prefix}-dir-theta"),
            c.elevation(f"{prefix}-dir-phi"),
            c.absolute_angle(f"{prefix}-dir-abs"),
            c.absolute_angle(f"{prefix}-dir-theta-abs"),
            c.absolute_angle(f"{prefix}-dir-phi-abs"),
            c.absolute_angle(f"{prefix}-dir-max-abs"),
        ]
    variables += [
        c.direction("agent-dir"),
        c.direction("agent-dir-theta"),
        c.elevation("agent-dir-phi"),
        c.absolute_angle("agent-dir-abs"),
        c.absolute_angle("agent-dir-theta-abs"),
        c.absolute_angle("agent-dir-phi-abs"),
        c.absolute_angle("agent-dir-max-abs"),
        c.time_till_collision("agent-time-till-collision"),
        c.gap(),
        c.crowd(),
    ]
    for behavior in ("collision-avoidance", "goal-seek", "runaway", "agent-avoidance"):
        variables += [
            c.priority(f"{behavior}-priority"),
            c.degree_of_applicability(f"{behavior}-doa"),
        ]
    return {v.name.lower(): v for v in variables}


def test_the_table_gives_todays_features_motors_and_angle_bits():
    assert features.features(2) == FEATURES_2D
    assert features.features(3) == FEATURES_3D
    assert sensors.sensed_features(2) == FEATURES_2D[:-N_PRIORITIES]
    assert sensors.sensed_features(3) == FEATURES_3D[:-N_PRIORITIES]
    assert sensors.observed_features(2) == FEATURES_2D[:9]  # alone: no team sensors
    assert sensors.observed_features(3) == FEATURES_3D[:18]
    assert sensors.observed_features(2, team=True) == FEATURES_2D[:-N_PRIORITIES]
    assert features.PRIORITIES == PRIORITIES
    assert features.angle_bits(2) == ANGLE_BITS_2D
    assert features.angle_bits(3) == ANGLE_BITS_3D
    assert features.motors(2) == ("steer-dir", "steer-speed")
    assert features.motors(3) == ("steer-dir-theta", "steer-dir-phi", "steer-speed")
    for dims, names in ((2, FEATURES_2D), (3, FEATURES_3D)):
        assert [sensors.column(dims, n) for n in names] == list(range(len(names)))
    with pytest.raises(FuzzyevoError, match="dims must be 2 or 3"):
        features.features(4)


def test_the_table_gives_todays_catalog_and_roles():
    assert fuzzy_catalog.catalog() == todays_catalog()
    assert list(fuzzy_catalog.catalog()) == list(sensors.named())  # the table's order
    assert fuzzy_catalog.output_names() == frozenset(
        {"steer-dir", "steer-dir-theta", "steer-dir-phi", "steer-speed"}
        | {f"{b}-doa" for b in ("collision-avoidance", "goal-seek", "runaway", "agent-avoidance")}
    )
    assert fuzzy_catalog.either_role_names() == frozenset(PRIORITIES)
    for dims in (2, 3):
        for f in sensors.state_features(dims):
            assert f.variable is None  # the built-in features' variables are the paper's
            assert fuzzy_catalog.catalog()[f.name] == todays_catalog()[f.name]


def todays_abstracted_state(behavior: str, dims: int, level: str) -> tuple[str, ...]:
    """A literal copy of the paper's abstractions as the tasks module wrote them by
    hand before the table (section 6)."""
    prefix = {"collision-avoidance": "collision", "goal-seek": "goal", "runaway": "runaway"}
    p = prefix[behavior]
    other = {
        "collision-avoidance": "time-till-collision",
        "goal-seek": "goal-arrival-time",
        "runaway": "runaway-strength",
    }[behavior]
    if level == "full":
        return (f"{p}-dir", other) if dims == 2 else (f"{p}-dir-theta", f"{p}-dir-phi", other)
    if dims == 2:
        return (f"{p}-dir-abs", other)
    if level == "large":
        return (f"{p}-dir-theta-abs", f"{p}-dir-phi-abs", other)
    return (f"{p}-dir-max-abs", other)


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("level", ["full", "large", "medium"])
@pytest.mark.parametrize("behavior", ["collision-avoidance", "goal-seek", "runaway"])
def test_the_abstraction_is_the_papers(behavior, dims, level):
    full = primitive_state(behavior, dims)
    assert sensors.abstraction(full, level) == todays_abstracted_state(behavior, dims, level)


def test_the_abstraction_rejects_small_and_unknown_names():
    with pytest.raises(FuzzyevoError, match="abstraction level"):
        sensors.abstraction(("goal-dir",), "small")
    with pytest.raises(FuzzyevoError, match="no feature 'nothing'"):
        sensors.abstraction(("nothing",), "large")


def test_the_jit_fingerprint_covers_the_table():
    covered = {p.relative_to(PACKAGE).as_posix() for p in kernel_modules()}
    assert {"world/sensors.py", "world/step.py", "world/episode.py"} <= covered


def test_the_fuzzy_layer_imports_no_higher_layer():
    for path in (PACKAGE / "fuzzy").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            for name in names:
                assert not name.startswith(
                    ("fuzzyevo.world", "fuzzyevo.behaviors", "fuzzyevo.experiment")
                ), f"{path.name} imports {name}"


# ---------------------------------------------------------------- sense() against the table


@pytest.mark.parametrize("dims", [2, 3])
def test_sense_writes_each_feature_to_the_tables_column(dims):
    """The kernel's sense() against the reference's, feature by feature by name, at
    random poses in standard environments (near obstacles and hazards too)."""
    params = WorldParams()
    environments = task_environments(get_task("ca-gs-ra"), dims, params)[:6]
    batch = EnvironmentBatch.of(environments)
    arrays = episode.env_arrays(batch)
    scene = step.scene_at(arrays, False, 0, arrays.obstacle_centers)
    world = params.kernel_record()
    names = features.features(dims)
    rng = np.random.default_rng(dims)
    checked = set()
    for e, env in enumerate(environments):
        targets = [*env.obstacle_centers, *env.hazard_centers, env.goal]
        for _ in range(40):
            target = targets[rng.integers(len(targets))]
            position = target + rng.normal(0, 6, 3)
            if dims == 2:
                position[2] = 0.0
            yaw = rng.uniform(-math.pi, math.pi)
            pitch = rng.uniform(-1.2, 1.2) if dims == 3 else 0.0
            speed = rng.uniform(0.2, 1.0)
            row = np.full(len(names), np.nan)
            agent = step.Agent(
                position[0],
                position[1],
                position[2],
                yaw,
                pitch,
                math.cos(yaw),
                math.sin(yaw),
                math.cos(pitch),
                math.sin(pitch),
                speed,
                0.0,
            )
            step.sense(row, dims == 3, agent, e, scene, world)
            team.sense_alone(row, dims == 3)  # alone in the world (the team's own test)
            expected, _, _ = reference_sense(env, position, yaw, pitch, speed, params)
            for name in sensors.sensed_features(dims):
                column = sensors.column(dims, name)
                assert row[column] == pytest.approx(expected[name], abs=1e-12), name
                if expected[name] != 0.0 and expected[name] != 1.0:
                    checked.add(name)
            assert np.isnan(row[len(sensors.sensed_features(dims)) :]).all()  # priorities
    alone = set(sensors.observed_features(dims))
    assert checked == alone, "every single-agent feature took a value"


# ---------------------------------------------------------------- a user's sensor

PROXIMITY = Variable(
    "obstacle-proximity",
    0.0,
    1.0,
    (
        Term("NEAR", ((0.0, 1.0), (0.1, 1.0), (0.3, 0.0))),
        Term("MID", ((0.1, 0.0), (0.3, 1.0), (0.6, 0.0))),
        Term("FAR", ((0.3, 0.0), (0.6, 1.0), (1.0, 1.0))),
    ),
)


@numba.njit
def obstacle_proximity(state, first, three, agent, e, env, world):
    """The gap to the nearest obstacle's surface, over the distance covered at full
    speed in the collision horizon, capped at 1."""
    nearest = math.inf
    for j in range(env.obstacle_count[e]):
        dx = env.obstacle_centers[e, j, 0] - agent.px
        dy = env.obstacle_centers[e, j, 1] - agent.py
        dz = env.obstacle_centers[e, j, 2] - agent.pz
        gap = math.sqrt(dx * dx + dy * dy + dz * dz) - env.obstacle_radii[e, j]
        nearest = min(nearest, gap)
    scale = world.max_speed * world.collision_horizon
    state[first] = min(1.0, max(0.0, nearest) / scale)


def proximity_sensor():
    feature = sensors.Feature("obstacle-proximity", PROXIMITY)
    return sensors.Sensor("obstacle-proximity", {2: (feature,), 3: (feature,)}, obstacle_proximity)


@pytest.fixture
def registered():
    sensor = proximity_sensor()
    with sensors.REGISTRY.temporarily(sensor.name, sensor):
        yield sensor
    assert features.features(2) == FEATURES_2D
    assert features.features(3) == FEATURES_3D
    assert "obstacle-proximity" not in fuzzy_catalog.catalog()


RULES = {
    2: """
IF obstacle-proximity IS NEAR AND collision-dir IS NOT RIGHT THEN steer-dir IS RIGHT
IF obstacle-proximity IS NEAR AND collision-dir IS RIGHT THEN steer-dir IS LEFT
IF obstacle-proximity IS NEAR THEN steer-speed IS SLOWER
IF obstacle-proximity IS MID THEN steer-speed IS SAME
IF obstacle-proximity IS FAR AND goal-dir IS LEFT THEN steer-dir IS LEFT
IF obstacle-proximity IS FAR AND goal-dir IS RIGHT THEN steer-dir IS RIGHT
IF obstacle-proximity IS FAR THEN steer-speed IS FASTER
IF goal-dir IS SMALL_LEFT THEN steer-dir IS SMALL_LEFT
IF goal-dir IS SMALL_RIGHT THEN steer-dir IS SMALL_RIGHT
""",
    3: """
IF obstacle-proximity IS NEAR AND collision-dir-theta IS NOT RIGHT THEN steer-dir-theta IS RIGHT
IF obstacle-proximity IS NEAR AND collision-dir-phi IS DOWN THEN steer-dir-phi IS UP
IF obstacle-proximity IS NEAR THEN steer-speed IS SLOWER
IF obstacle-proximity IS MID THEN steer-speed IS SAME
IF obstacle-proximity IS FAR AND goal-dir-theta IS LEFT THEN steer-dir-theta IS LEFT
IF obstacle-proximity IS FAR AND goal-dir-theta IS RIGHT THEN steer-dir-theta IS RIGHT
IF obstacle-proximity IS FAR THEN steer-speed IS FASTER
IF goal-dir-phi IS SMALL_UP THEN steer-dir-phi IS SMALL_UP
IF goal-dir-phi IS SMALL_DOWN THEN steer-dir-phi IS SMALL_DOWN
""",
}


@pytest.mark.slow  # the kernels compiled anew for the sensor (not cached on disk): 35 s alone
def test_a_users_sensor_runs_in_the_kernel_as_in_the_reference(registered):
    assert features.features(2) == (
        *FEATURES_2D[:-N_PRIORITIES],
        "obstacle-proximity",
        *PRIORITIES,
    )
    assert features.features(3)[-N_PRIORITIES - 1] == "obstacle-proximity"
    assert features.angle_bits(2) == (*ANGLE_BITS_2D[:-N_PRIORITIES], 0, *(0,) * N_PRIORITIES)
    assert sensors.feature("obstacle-proximity").variable == PROXIMITY
    params = WorldParams(max_steps=200)
    task = get_task("ca-gs")
    for dims in (2, 3):
        ruleset = parse_ruleset(RULES[dims], "proximity")  # the catalog knows the new name
        assert PROXIMITY in ruleset.inputs
        environments = task_environments(task, dims, params)[:4]
        batch = EnvironmentBatch.of(environments)
        controller = Controller(task, dims, "single")
        result = controller.run([ruleset], batch, params, record=True)
        threads = controller.run([ruleset], batch, params, record=True, parallel=True)
        assert np.array_equal(threads.trajectories, result.trajectories, equal_nan=True)
        readings = set()
        for j, env in enumerate(environments):
            expected = run_episode(env, Node(ruleset), params)
            readings |= {s["obstacle-proximity"] for s in expected.states}
            assert OUTCOMES[result.outcome[j]] == expected.outcome
            assert result.steps[j] == expected.steps
            assert result.fitness[j] == pytest.approx(expected.fitness, abs=1e-6)
            path = result.trajectories[j, : expected.steps + 1]
            assert np.allclose(path, np.array(expected.positions), atol=1e-6)
        assert min(readings) < 0.3 < max(readings), "NEAR and FAR both fire"
    # the default kernels are untouched: the simulator picks a copy while registered
    chosen = episode.user_kernels(sensors.user_sensors())
    assert chosen is not episode.run_range
    assert episode.user_kernels(()) is episode.run_range


def test_bad_sensors_are_one_clear_error(registered):
    good = sensors.Feature("my-thing", PROXIMITY.__class__("my-thing", 0, 1, PROXIMITY.terms))
    cases = [
        (lambda: sensors.register_sensor(proximity_sensor()), "exists already"),
        (
            lambda: sensors.register_sensor(
                sensors.Sensor("goal", {2: (good,)}, obstacle_proximity)
            ),
            "exists already",
        ),
        (
            lambda: sensors.register_sensor(
                sensors.Sensor(
                    "mine",
                    {2: (sensors.Feature("goal-dir", fuzzy_catalog.direction("goal-dir")),)},
                    obstacle_proximity,
                )
            ),
            "'goal-dir' is taken already",
        ),
        (lambda: sensors.Feature("my-thing", "terms"), "needs a fuzzy Variable"),
        (
            lambda: sensors.register_sensor(
                sensors.Sensor("mine", {2: (sensors.Feature("my-thing"),)}, obstacle_proximity)
            ),
            "'my-thing' needs a fuzzy Variable",
        ),
        (lambda: sensors.Feature("other", good.variable), "give both the same name"),
        (lambda: sensors.Feature("My thing", good.variable), "a name rules can use"),
        (lambda: sensors.Feature("very", good.variable), "no keyword"),
        (lambda: sensors.Sensor("mine", {4: (good,)}), "per dims 2 and 3, not 4"),
        (lambda: sensors.Sensor("mine", {}), "features must map dims"),
        (lambda: sensors.Sensor("mine", {2: ()}), "no features in 2D"),
        (lambda: sensors.Sensor("mine", {2: ("my-thing",)}), "is not a Feature"),
        (lambda: sensors.register_sensor(sensors.Sensor("mine", {2: (good,)})), "needs compute"),
        (
            lambda: sensors.register_sensor(
                sensors.Sensor("mine", {2: (good,)}, obstacle_proximity.py_func)
            ),
            "numba.njit function",
        ),
        (lambda: sensors.unregister_sensor("collision"), "built-in sensor 'collision' cannot be"),
        (lambda: sensors.unregister_sensor("obstacle-proximty"), "did you mean 'obstacle-prox"),
    ]
    for make, message in cases:
        with pytest.raises(FuzzyevoError, match=message) as error:
            make()
        assert "\n" not in str(error.value)
    assert [s.name for s in sensors.user_sensors()] == ["obstacle-proximity"]


def test_the_docs_document_the_users_sensor():
    page = (REPO / "docs" / "extending.md").read_text()  # moved from the README (issue 25)
    assert "## Your own sensors" in page
    assert "register_sensor" in page
