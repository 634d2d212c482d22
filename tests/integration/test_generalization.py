"""The generalization study (studies/generalization): its replays, loss tables,
geometry, counterfactuals and controlled environments against slow obvious
computations, on a small real database of tiny CA-GS-RA runs."""

import json
import math

import numpy as np
import pytest
from repo import REPO, load_script

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.experiment.evolution import context
from fuzzyevo.experiment.grid import parse_experiment
from fuzzyevo.experiment.parameters import RunSpec
from fuzzyevo.experiment.runner import run_experiment
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.report.data import ReportError, load
from fuzzyevo.world import reference
from fuzzyevo.world.environments import Environment, EnvironmentBatch, fold_indices
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.step import GOAL
from generalization.controlled_environments import (
    CLEAR_GAP,
    GOAL_X,
    goal_in_hazard,
    pushed_into_obstacle,
)
from generalization.counterfactuals import embedded, without_hazards, without_output
from generalization.environment_geometry import FEATURES, features, flank, strength
from generalization.failures import _trailing, failures
from generalization.loss import environment_losses, replay_matrix
from generalization.path_push import inward_push_along_path
from generalization.study import cohorts

TINY = """
name = "tiny"
[ge]
population = 6
generations = 2
[[block]]
tasks = ["ca-gs-ra"]
dims = [2, 3]
controllers = ["monolithic", "full", "small"]
seeds = 2
"""


@pytest.fixture(scope="module")
def tiny_db(tmp_path_factory):
    path = tmp_path_factory.mktemp("generalization") / "results.db"
    run_experiment(parse_experiment(TINY, "tiny.toml"), str(path), workers=1)
    return path


@pytest.fixture(scope="module")
def matrices(tiny_db):
    data = load(tiny_db)
    (runs,) = cohorts(data, "ca-gs-ra").values()
    return {d: replay_matrix([r for r in runs if r.dims == d]) for d in (2, 3)}


def _alone(run, environment):
    """One run's Best-of-Run in one environment, simulated by itself."""
    spec = RunSpec.from_dict(run.spec)
    ctx = context(spec)
    ruleset = parse_ruleset(run.bor_ruleset, "run", inputs=ctx.inputs, outputs=ctx.outputs)
    result = ctx.controller.run([ruleset], EnvironmentBatch.of([environment]), ctx.world)
    return float(result.fitness[0]), int(result.outcome[0])


def test_the_matrix_is_every_run_alone_in_every_environment(matrices):
    m = matrices[2]
    assert m.fitness.shape == (6, 40)
    rng = np.random.default_rng(1)
    for k, e in zip(rng.integers(0, 6, 8), rng.integers(0, 40, 8), strict=True):
        assert _alone(m.runs[k], m.environments[e]) == (m.fitness[k, e], m.outcome[k, e])
    # and its testing columns are the stored testing fitness, to the bit
    for k, run in enumerate(m.runs):
        columns = fold_indices(run.folds[2])
        assert tuple(m.fitness[k, columns]) == run.bor_test_per_environment


def test_a_replay_that_disagrees_with_the_database_is_refused(tiny_db):
    data = load(tiny_db)
    run = data.runs[0]
    wrong = type(run)(**{**run.__dict__, "bor_test_per_environment": (0.0, 0.0, 0.0, 0.0)})
    with pytest.raises(ReportError, match="does not give its stored testing fitness"):
        replay_matrix([wrong])


def test_environment_losses_match_a_loop_over_runs(matrices):
    m = matrices[3]
    rows = environment_losses(m)
    total = sum(r.bor_validation - r.bor_test for r in m.runs)
    for e, row in enumerate(rows):
        loss, tested, unseen, goals = 0.0, 0, 0, 0
        for k, run in enumerate(m.runs):
            train, validation, test = (fold_indices(f) for f in run.folds)
            if e in test:
                tested += 1
                loss += (run.bor_validation - m.fitness[k, e]) / 4
            if e not in train and e not in validation:
                unseen += 1
                goals += m.outcome[k, e] == GOAL
        assert row.tested_runs == tested and row.unseen_runs == unseen
        assert row.tested_loss == pytest.approx(loss, abs=1e-9)
        assert row.loss_share == pytest.approx(loss / total, abs=1e-9)
        if unseen:
            assert row.unseen_goal_share == pytest.approx(goals / unseen)
        else:  # seeds 0 and 1 train or validate on folds 0 to 2
            assert e < 12 and math.isnan(row.unseen_goal_share)
    assert sum(r.loss_share for r in rows) == pytest.approx(1.0)


def test_push_strength_is_what_the_reference_simulator_senses():
    environment = task_environments(get_task("ca-gs-ra"), 3)[5]
    params = WorldParams()
    rng = np.random.default_rng(7)
    centre = environment.hazard_centers[0]
    points = centre + rng.normal(scale=8.0, size=(50, 3))
    ours = strength(environment, points)
    for point, value in zip(points, ours, strict=True):
        values, _, _ = reference.sense(environment, point, 0.3, 0.1, 0.1, params)
        assert value == pytest.approx(values["runaway-strength"], abs=1e-12)
    assert ours.max() > 0


def _environment(dims, obstacles=(), hazards=(), goal=(80.0, 0.0, 0.0), yaw=0.0):
    def arrays(items):
        centres = np.array([c for c, _ in items], float).reshape(-1, 3)
        return centres, np.array([r for _, r in items], float)

    oc, orad = arrays(obstacles)
    hc, hrad = arrays(hazards)
    return Environment(dims, np.zeros(3), yaw, 0.0, np.array(goal, float), oc, orad, hc, hrad)


def test_features_of_a_hand_made_environment():
    env = _environment(
        2,
        obstacles=[((40.0, 0.0, 0.0), 4.0), ((40.0, 30.0, 0.0), 2.0)],
        hazards=[((85.0, 0.0, 0.0), 10.0), ((40.0, -9.0, 0.0), 8.0)],
        yaw=math.radians(30.0),
    )
    f = features(env, WorldParams())
    assert tuple(f) == tuple(FEATURES)
    assert f["goal_distance"] == pytest.approx(80.0)
    assert f["heading_offset"] == pytest.approx(30.0)
    assert f["blocking"] == 1.0  # the second obstacle is 30 off the path
    assert f["goal_hazard_gap"] == pytest.approx(-5.0)  # the goal 5 inside the first
    assert f["goal_push"] == pytest.approx(0.5)  # (1 - 5 / 10)
    assert f["hazard_obstacle_pairs"] == 1.0  # the second hazard's disc meets obstacle 1
    assert f["hazard_pairs"] == 0.0
    # the flank points of the blocking obstacle: (40, +-6.5) (radius 4 + the agent's 0.5
    # + the sensing margin 2); the second hazard is 2.5 below the lower one and pushes it
    # up, into the obstacle, by 1 - 2.5 / 8; nothing pushes the upper one
    assert f["flank_push_max"] == pytest.approx(1 - 2.5 / 8)
    assert f["flank_push"] == pytest.approx((1 - 2.5 / 8) / 2)
    assert f["obstacles_in_hazards"] == 0.0 and f["start_push"] == 0.0


def test_flank_points_lie_across_the_path():
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    centre = np.array([3.0, 1.0, -2.0])
    for dims in (2, 3):
        a = axis if dims == 3 else np.array([0.6, 0.8, 0.0])
        points = flank(centre, 5.0, a, dims)
        assert len(points) == (2 if dims == 2 else 24)
        assert np.allclose(np.linalg.norm(points - centre, axis=1), 5.0)
        assert np.allclose((points - centre) @ a, 0.0)


def test_the_push_along_a_path_is_its_component_into_the_nearest_obstacle():
    env = _environment(2, obstacles=[((10.0, 0.0, 0.0), 2.0)], hazards=[((10.0, -8.0, 0.0), 6.0)])
    # at (10, -4): 2 from the surface, pushed up (into the obstacle) by 1 - 4 / 6
    path = np.array([[0.0, -4.0, 0.0], [10.0, -4.0, 0.0], [20.0, -4.0, 0.0]])
    assert inward_push_along_path(env, path, reach=3.0) == pytest.approx(1 - 4 / 6)
    assert inward_push_along_path(env, path, reach=1.0) == 0.0  # no point that close
    away = path * np.array([1.0, -1.0, 1.0])  # above it the hazard is out of reach
    assert inward_push_along_path(env, away, reach=3.0) == 0.0


def test_counterfactual_environments_and_rulesets():
    env = task_environments(get_task("ca-gs-ra"), 2)[12]
    free = without_hazards(env)
    assert len(free.hazard_radii) == 0 and np.array_equal(free.obstacle_radii, env.obstacle_radii)
    flat = embedded(env)
    assert flat.dims == 3 and flat.pitch == 0.0 and np.all(flat.obstacle_centers[:, 2] == 0.0)
    with pytest.raises(ValueError):
        embedded(flat)
    ruleset = example_composite(get_task("ca-gs-ra"), 2)
    off = without_output(ruleset, "runaway-doa")
    assert all(c.variable != "runaway-doa" for r in off.rules for c in r.consequents)
    # the rules that set only runaway-doa are gone, the others keep their other consequents
    only = sum(all(c.variable == "runaway-doa" for c in r.consequents) for r in ruleset.rules)
    assert len(off.rules) == len(ruleset.rules) - only


def test_an_agent_in_an_embedded_environment_stays_in_the_plane():
    """The 3D example hierarchy in a 2D environment laid in z = 0: every step in the
    plane, so it sees what a 2D agent sees (the embedding test rests on it)."""
    task = get_task("ca-gs-ra")
    envs = [embedded(e) for e in task_environments(task, 2)[:6]]
    result = Controller(task, 3, "hierarchy").run(
        [example_composite(task, 3)], EnvironmentBatch.of(envs), WorldParams(), record=True
    )
    assert result.trajectories is not None
    z = result.trajectories[:, :, 2]
    assert np.all(np.abs(z[~np.isnan(z)]) == 0.0)


def test_the_controlled_families_are_what_they_say():
    for dims in (2, 3):
        items = pushed_into_obstacle(dims)
        obstacle = items[0].environment.obstacle_centers[0]
        for item in items:
            env = item.environment
            assert np.array_equal(env.goal, [GOAL_X, 0.0, 0.0]) and env.dims == dims
            if item.condition == "none":
                assert len(env.hazard_radii) == 0
                continue
            p = dict(item.parameters)
            centre, r_h = env.hazard_centers[0], env.hazard_radii[0]
            if item.condition == "beside":
                assert math.hypot(centre[1], centre[2]) == pytest.approx(p["distance"])
                angle = math.degrees(math.atan2(centre[2], -centre[1])) % 360
                assert angle == pytest.approx(item.phi, abs=1e-9)
            else:  # clear of the obstacle by CLEAR_GAP at least
                gap = np.linalg.norm(centre - obstacle) - r_h - p["obstacle_radius"]
                assert gap >= CLEAR_GAP
    with pytest.raises(ValueError):
        pushed_into_obstacle(2, phis=(90.0,))
    for item in goal_in_hazard(3):
        env = item.environment
        d = np.linalg.norm(env.hazard_centers[0] - env.goal)
        p = dict(item.parameters)
        if item.condition == "goal clear":
            assert d > env.hazard_radii[0]
        else:
            assert p["depth"] == pytest.approx(env.hazard_radii[0] - d)
            assert (item.condition == "goal inside") == (d < env.hazard_radii[0])


def test_trailing_counts_the_unbroken_end():
    assert _trailing(np.array([True, False, True, True])) == 2
    assert _trailing(np.array([True, True])) == 2
    assert _trailing(np.array([True, False])) == 0
    assert _trailing(np.zeros(0, bool)) == 0


def test_failures_are_the_matrix_failures_recorded(matrices):
    m = matrices[2]
    found = failures(m)
    assert len(found) == int(np.sum(m.outcome != GOAL))
    index = {run.id: k for k, run in enumerate(m.runs)}
    for f in found:
        k = index[f.run_id]
        assert f.steps == m.steps[k, f.environment]
        assert f.outcome != "goal"
        assert abs(sum(f.shares.values()) - 1.0) < 1e-9 or f.dominant == ""
        assert 0 <= f.runaway_held <= f.runaway_steps <= f.steps


@pytest.mark.slow
def test_the_script_writes_the_tables_and_refuses_bad_input(tiny_db, tmp_path, capsys):
    script = REPO / "docs" / "robustness" / "generalization.py"
    module = load_script(script, "generalization_script")
    assert module.main([str(tmp_path / "missing.db"), "--out", str(tmp_path / "x")]) == 2
    assert "no such database" in capsys.readouterr().err
    out = tmp_path / "out"
    assert module.main([str(tiny_db), "--out", str(out), "--resampled-seeds", "1"]) == 0
    text = (out / "generalization-tables.md").read_text()
    for title in ("Hypothesis (a)", "Hypothesis (b)", "attributed", "embedded", "paired by run"):
        assert title in text
    assert (out / "figures" / "generalization-environments.png").exists()


def _push_by_hand(environment, point):
    force = np.zeros(3)
    for h, r in zip(environment.hazard_centers, environment.hazard_radii, strict=True):
        d = math.dist(point, h)
        if 0 < d < r:
            force += (1 - d / r) * (np.asarray(point) - h) / d
    return force


def test_a_collision_pushed_into_its_obstacle_is_described_so():
    """The constant composite with RUNAWAY FULL collides in family (a) with the hazard
    beside the obstacle in the plane: at the last step RUNAWAY is in control and the
    push points into the obstacle hit (checked by hand)."""
    from fuzzyevo.experiment.baselines import constant_ruleset
    from generalization.failures import describe

    task = get_task("ca-gs-ra")
    items = [i for i in pushed_into_obstacle(2) if i.condition == "beside" and i.phi == 0.0]
    batch = EnvironmentBatch.of([i.environment for i in items])
    controller = Controller(task, 2, "hierarchy")
    recording = controller.record(
        [constant_ruleset(task, 2, ("HIGH", "LOW", "FULL"))], batch, WorldParams()
    )
    collided = np.flatnonzero(recording.outcome == 2)
    assert len(collided)
    for a in collided:
        env = items[a].environment
        f = describe(recording, a, env, 0, "constant", a)
        n = int(recording.steps[a])
        before, end = recording.position[a, n - 1], recording.position[a, n]
        towards = (env.obstacle_centers[0] - end) / np.linalg.norm(env.obstacle_centers[0] - end)
        assert f.push_into_obstacle == pytest.approx(_push_by_hand(env, before) @ towards)
        assert f.push_into_obstacle > 0 and f.dominant == "runaway"
        assert f.outcome == "collision" and f.steps == n


def test_without_runaway_doa_runaway_never_weighs():
    task = get_task("ca-gs-ra")
    ruleset = without_output(example_composite(task, 3), "runaway-doa")
    envs = task_environments(task, 3)[:4]
    recording = Controller(task, 3, "hierarchy").record(
        [ruleset], EnvironmentBatch.of(envs), WorldParams()
    )
    runaway = recording.primitives.index("runaway")
    shares = recording.shares[:, :, runaway]
    assert np.all(shares[~np.isnan(shares)] == 0.0)


def test_cohorts_are_described_by_what_sets_them_apart():
    from generalization.report import describe_cohorts

    base = {"task": "ca-gs-ra", "ge": {"population": 50}, "world": {"max_turn": 0.07}}
    other = {**base, "world": {"max_turn": 0.25}, "environments": {"sha256": "x"}}
    text = describe_cohorts({json.dumps(base): [1, 2, 3], json.dumps(other): [4]})
    assert text.splitlines() == [
        "cohort 0: 3 runs (the first)",
        "cohort 1: 1 runs (environments.sha256=x, world.max_turn=0.25; keys environments)",
    ]


def test_evolved_3d_composites_stay_in_the_plane_of_an_embedded_environment(matrices):
    """The composites over the 3D primitives, whatever their DOAs (a monolithic ruleset
    steers in pitch by its own rules, and leaves the plane)."""
    envs = [embedded(e) for e in matrices[2].environments[:8]]
    for run in [r for r in matrices[3].runs if r.controller != "monolithic"]:
        spec = RunSpec.from_dict(run.spec)
        ctx = context(spec)
        ruleset = parse_ruleset(run.bor_ruleset, "run", inputs=ctx.inputs, outputs=ctx.outputs)
        result = ctx.controller.run([ruleset], EnvironmentBatch.of(envs), ctx.world, record=True)
        z = result.trajectories[:, :, 2]
        assert np.all(z[~np.isnan(z)] == 0.0), run.controller


@pytest.mark.slow
def test_runs_on_sets_of_their_own_are_one_cohort_and_any_set_size_works(tmp_path):
    """2D and 3D runs on 20-environment files (folds of 2): one cohort, and the whole
    analysis runs on it (nothing assumes 40 environments or folds of 4)."""
    from fuzzyevo.world.environment_files import (
        EnvironmentFile,
        environment_set,
        format_environment_file,
    )
    from generalization.report import Options, generalization_report

    task = get_task("ca-gs-ra")
    for dims in (2, 3):
        chosen = environment_set(task_environments(task, dims)[:20], "test")
        text = format_environment_file(EnvironmentFile(chosen))
        (tmp_path / f"e{dims}.json").write_text(text)
    blocks = "".join(
        f'[[block]]\ntasks = ["ca-gs-ra"]\ndims = [{d}]\ncontrollers = ["full"]\n'
        f'seeds = 2\nenvironments = "e{d}.json"\n'
        for d in (2, 3)
    )
    experiment = f'name = "sets"\n[ge]\npopulation = 6\ngenerations = 2\n{blocks}'
    (tmp_path / "sets.toml").write_text(experiment)
    db = tmp_path / "sets.db"
    parsed = parse_experiment(experiment, str(tmp_path / "sets.toml"), directory=tmp_path)
    run_experiment(parsed, str(db), workers=1)
    (runs,) = cohorts(load(db), "ca-gs-ra").values()
    assert len(runs) == 4
    matrix = replay_matrix([r for r in runs if r.dims == 2])
    assert matrix.fitness.shape == (2, 20) and matrix.tested().sum(axis=1).tolist() == [2, 2]
    options = Options(resampled_seeds=(1,), figures=False)
    path = generalization_report(db, tmp_path / "out", options, progress=lambda _: None)
    text = path.read_text()
    assert "the runs' 2D, embedded" in text and "16 of 20 per run" in text
