"""Control baselines: constant composites really are constant, the table of all
candidates equals direct simulations, the per-seed choice is the argmax on training
and validation, reproduce stores them once in the runs' world and folds, and every
report shows them (or does without them on an older database)."""

import dataclasses
import json
import sqlite3
from fractions import Fraction

import numpy as np
import pytest
from grids import TINY

from fuzzyevo.behaviors.catalog import catalog
from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import (
    controller_variables,
    example_composite,
    get_task,
    schema,
    task_environments,
)
from fuzzyevo.experiment import baselines as B
from fuzzyevo.experiment.grid import parse_experiment
from fuzzyevo.experiment.parameters import RunSpec
from fuzzyevo.fuzzy import compile_rulesets, infer, infer_batch, parse_ruleset
from fuzzyevo.report import load, write_report
from fuzzyevo.report.statistics import wilcoxon_paired
from fuzzyevo.store import Store, comparable_results, results_digest
from fuzzyevo.world.environments import EnvironmentBatch, fold_indices
from fuzzyevo.world.params import WorldParams

# TINY in a world of its own, so that the baselines can be seen to use the runs' world
WORLD = {"max_steps": 600}
GRID = TINY.replace("[[block]]", "[world]\nmax_steps = 600\n[[block]]", 1)

# ------------------------------------------------------------------ constant composites


def test_constant_composites_are_every_combination_of_the_catalogs_doa_terms():
    for name, count in (("ca-gs", 25), ("ca-gs-ra", 125)):
        task = get_task(name)
        terms = B.constant_terms(task)
        assert len(terms) == len(set(terms)) == count
        for k, behavior in enumerate(task.primitives):
            assert {t[k] for t in terms} == set(catalog()[f"{behavior}-doa"].term_names)
    assert B.constant_text(get_task("ca-gs"), ("HIGH", "LOW")) == (
        "IF goal-arrival-time IS NOW THEN collision-avoidance-doa IS HIGH AND "
        "goal-seek-doa IS LOW\n"
        "IF goal-arrival-time IS NOT NOW THEN collision-avoidance-doa IS HIGH AND "
        "goal-seek-doa IS LOW\n"
    )


@pytest.mark.parametrize("task_name, dims", [("ca-gs", 2), ("ca-gs-ra", 3)])
def test_a_constant_composites_doas_are_the_same_in_every_state(task_name, dims):
    """Through the kernels (both paths) over random states, including every value of
    goal-arrival-time the NOW term bends at: each DOA equals the Center of Sums of its
    one set, M / A, to within 1e-15 relative (a few ulps; see the module docstring)."""
    task = get_task(task_name)
    joint = schema(dims)
    candidates = B.constant_terms(task)
    pack = compile_rulesets([B.constant_ruleset(task, dims, t) for t in candidates], joint)
    rng = np.random.default_rng(7)
    low = np.array([v.low for v in joint.inputs])
    high = np.array([v.high for v in joint.inputs])
    states = rng.uniform(low - 0.1, high + 0.1, (3000, len(low)))
    states[:500, joint.input_names.index(B.CONSTANT_INPUT)] = np.linspace(0, 1, 500)
    for k, terms in enumerate(candidates):
        for per_state in (False, True):
            values, fired = infer_batch(pack, states, k, per_state=per_state)
            for behavior, term in zip(task.primitives, terms, strict=True):
                column = joint.output_names.index(f"{behavior}-doa")
                variable = catalog()[f"{behavior}-doa"]
                area, moment = variable.term(term).integrals(variable.low, variable.high)
                assert fired[:, column].all()
                assert np.allclose(values[:, column], moment / area, rtol=1e-15, atol=0)
    # and the readable reference, state by state
    inputs, _ = controller_variables(task, dims, "full")
    ruleset = B.constant_ruleset(task, dims, candidates[7])
    seen = {
        tuple(infer(ruleset, {v.name: x for v, x in zip(inputs, row, strict=True)}).values.values())
        for row in rng.uniform(0, 1, (200, len(inputs)))
    }
    assert np.ptp(np.array(sorted(seen)), axis=0).max() <= 1e-15


def test_the_table_equals_a_direct_simulation_of_a_candidate():
    task, dims = get_task("ca-gs-ra"), 2
    world = WorldParams(max_steps=400)
    table = B.constant_table(task, dims, world)
    assert table.fitness.shape == (125, 40) and table.goal.shape == (125, 40)
    inputs, outputs = controller_variables(task, dims, "full")
    environments = task_environments(task, dims, world)
    for candidate in (0, 61, 124):
        terms = B.constant_terms(task)[candidate]
        assert table.descriptions[candidate] == ", ".join(terms)
        text = "".join(
            f"IF goal-arrival-time IS {n}NOW THEN collision-avoidance-doa IS {terms[0]} AND "
            f"goal-seek-doa IS {terms[1]} AND runaway-doa IS {terms[2]}\n"
            for n in ("", "NOT ")
        )
        ruleset = parse_ruleset(text, "direct", inputs=inputs, outputs=outputs)
        for fold in (3, 9):
            batch = EnvironmentBatch.of([environments[i] for i in fold_indices(fold)])
            result = Controller(task, dims, "hierarchy").run([ruleset], batch, world)
            assert result.fitness.tolist() == table.fitness[candidate, fold_indices(fold)].tolist()
            assert (result.outcome == 1).tolist() == table.goal[
                candidate, fold_indices(fold)
            ].tolist()


def _slow_choice(table, seed):
    """The obvious way: every candidate's exact mean over the 8 environments of the
    seed's training and validation folds; keep the first of the best."""
    environments = [*range(4 * (seed % 10), 4 * (seed % 10) + 4)]
    environments += range(4 * ((seed + 1) % 10), 4 * ((seed + 1) % 10) + 4)
    best, best_mean = None, None
    for candidate in range(len(table.fitness)):
        mean = sum(Fraction(float(table.fitness[candidate][e])) for e in environments) / 8
        if best_mean is None or mean > best_mean:
            best, best_mean = candidate, mean
    return best


def test_the_choice_per_seed_is_the_argmax_on_training_and_validation():
    table = B.constant_table(get_task("ca-gs"), 2, WorldParams(max_steps=400))
    for seed in range(12):
        assert B.choose(table, seed) == _slow_choice(table, seed)
    # made-up tables: ties go to the first; the testing fold never counts
    rng = np.random.default_rng(3)
    for _ in range(50):
        fitness = rng.choice([-150.0, 0.0, 140.0, 145.5], size=(6, 40))
        made = B.Table(tuple("abcdef"), fitness, fitness > 100)
        for seed in range(10):
            assert B.choose(made, seed) == _slow_choice(made, seed)
    fitness = np.zeros((3, 40))
    fitness[2, fold_indices(2)] = 150.0  # best on seed 0's testing fold only
    fitness[1:, fold_indices(0)] = 1.0  # candidates 1 and 2 tie on training
    assert B.choose(B.Table(("a", "b", "c"), fitness, fitness > 100), 0) == 1


def test_a_baseline_is_scored_with_its_seeds_folds():
    world = WorldParams(max_steps=400)
    rows = B.baselines_for("ca-gs", 3, world, [4, 17])
    assert {(r.kind, r.seed) for r in rows} == {
        (k, s) for k in ("constant", "example", "collision-avoidance", "goal-seek") for s in (4, 17)
    }
    task = get_task("ca-gs")
    environments = task_environments(task, 3, world)
    for row in rows:
        spec_folds = RunSpec("ca-gs", 3, "full", row.seed).folds
        assert row.folds == spec_folds
        if row.kind == "example":
            fitness = Controller(task, 3, "hierarchy").fitness(
                [example_composite(task, 3)], EnvironmentBatch.of(environments), world
            )[0]
            expected = [float(np.mean(fitness[fold_indices(f)])) for f in spec_folds]
            assert [row.training, row.validation, row.test] == expected
            assert row.test_per_environment == tuple(fitness[fold_indices(spec_folds[2])])
    assert [r.kind for r in B.baselines_for("goalseek", 2, world, [0])] == ["goal-seek"]


# ------------------------------------------------------------------ reproduce and the report


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory, request):
    import fuzzyevo.reproduce as reproduce_module

    grid = parse_experiment(GRID, "tiny.toml")
    patch = pytest.MonkeyPatch()
    request.addfinalizer(patch.undo)
    patch.setattr(reproduce_module, "load_preset", lambda *args, **kwargs: grid)
    out = tmp_path_factory.mktemp("baselines") / "out"
    result = reproduce_module.reproduce(out, quick=True, workers=1)
    assert result.report is not None
    return reproduce_module, out


def _baseline_rows(database):
    with sqlite3.connect(database) as db:
        return db.execute("SELECT * FROM baselines ORDER BY task, dims, kind, seed").fetchall()


@pytest.mark.slow
def test_reproduce_stores_the_baselines_in_the_runs_world_and_folds(reproduced):
    _, out = reproduced
    rows = _baseline_rows(out / "results.db")
    keys = [(r[1], r[2], r[3], r[4]) for r in rows]
    assert keys == sorted(
        [("ca-gs", 2, k, s) for k in ("collision-avoidance", "constant", "example", "goal-seek")
         for s in (0, 1)] + [("goalseek", 2, "goal-seek", 3)]
    )  # fmt: skip
    with sqlite3.connect(out / "results.db") as db:
        folds = set(
            db.execute("SELECT task, dims, seed, train_fold, validation_fold, test_fold FROM runs")
        )
    assert {(r[1], r[2], r[4], r[5], r[6], r[7]) for r in rows} <= folds
    # the example's test row is the example simulated in the runs' world (max_steps 600)
    world = WorldParams(**WORLD)
    task = get_task("ca-gs")
    example = next(r for r in rows if r[3] == "example" and r[4] == 1)
    batch = EnvironmentBatch.of([task_environments(task, 2, world)[i] for i in fold_indices(3)])
    fitness = Controller(task, 2, "hierarchy").fitness([example_composite(task, 2)], batch, world)
    assert json.loads(example[12]) == fitness[0].tolist()
    assert example[11] == float(np.mean(fitness[0]))


@pytest.mark.slow
def test_reproducing_again_changes_and_duplicates_nothing(reproduced):
    reproduce_module, out = reproduced
    before = _baseline_rows(out / "results.db")
    digest = (out / "results.digest").read_text()
    reproduce_module.reproduce(out, quick=True, workers=1)
    assert _baseline_rows(out / "results.db") == before
    assert (out / "results.digest").read_text() == digest
    with Store(out / "results.db") as store:
        assert B.compute_baselines(store, "tiny") == 0


@pytest.mark.slow
def test_the_digest_covers_the_baselines(reproduced, tmp_path):
    _, out = reproduced
    copy = tmp_path / "copy.db"
    copy.write_bytes((out / "results.db").read_bytes())
    assert comparable_results(copy)["baselines"]
    with sqlite3.connect(copy) as db:
        db.execute("UPDATE baselines SET test = test + 1e-9 WHERE kind = 'constant' AND seed = 0")
    changed, original = results_digest(copy), results_digest(out / "results.db")
    assert changed["baselines"] != original["baselines"] and changed["all"] != original["all"]
    assert all(changed[t] == original[t] for t in original if t not in ("baselines", "all"))


@pytest.mark.slow
def test_the_report_shows_the_baselines_and_the_paired_table(reproduced):
    _, out = reproduced
    text = (out / "report.md").read_text()
    data = load(out / "results.db")
    constant = data.baseline("ca-gs", 2, "constant")
    assert [b.seed for b in constant] == [0, 1]
    mean = np.mean([b.test for b in constant])
    assert f"| *best constant composite (not evolved)* | 2 seeds | {mean:.1f} |" in text
    for label in ("example hierarchy", "COLLISIONAVOIDANCE alone", "GOALSEEK alone"):
        assert f"| *{label} (not evolved)* |" in text
    assert "RUNAWAY alone" not in text
    assert text.count("Each evolved controller against") == 2  # ca-gs and goalseek
    section = text.split("Each evolved controller against the best constant composite")[1]
    full = next(line for line in section.splitlines() if line.startswith("| full |"))
    runs = {r.seed: r.bor_test for r in data.select("ca-gs", 2, "full")}
    differences = [runs[b.seed] - b.test for b in constant]
    cells = full.split(" | ")
    assert cells[2] == f"{np.median(differences):.1f}"
    paired = wilcoxon_paired([runs[b.seed] for b in constant], [b.test for b in constant])
    assert cells[4] == f"{paired.w_plus:.1f}" and cells[7] == f"{paired.rank_biserial:.2f} |"
    for description in {b.description for b in constant}:
        assert description in section


@pytest.mark.slow
def test_figures_5_and_6_draw_the_baselines(reproduced, tmp_path, monkeypatch):
    import fuzzyevo.report.figures as figures

    _, out = reproduced
    drawn = []
    monkeypatch.setattr(figures, "_save", lambda figure, d, stem: drawn.append(figure) or stem)
    data = load(out / "results.db")
    figures.convergence_figure(data, "ca-gs", tmp_path, "figure5")
    (ax,) = drawn[0].axes
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    for kind, name in (("constant", "best constant composite"), ("example", "example hierarchy")):
        mean = np.mean([b.test for b in data.baseline("ca-gs", 2, kind)])
        assert f"{name}, mean test {mean:.1f} (not evolved)" in labels
        assert any(np.allclose(line.get_ydata(), mean) for line in ax.get_lines())


@pytest.mark.slow
def test_an_older_database_without_baselines_still_reports(reproduced, tmp_path):
    _, out = reproduced
    old = tmp_path / "old.db"
    old.write_bytes((out / "results.db").read_bytes())
    with sqlite3.connect(old) as db:
        db.execute("DROP TABLE baselines")
        db.execute("UPDATE meta SET value = '3' WHERE key = 'schema_version'")
    before = old.read_bytes()
    assert load(old).baselines == ()
    text = write_report(old, tmp_path / "report").read_text()
    assert "not evolved" not in text and "| full |" in text
    assert comparable_results(old)["baselines"] == []
    assert old.read_bytes() == before  # the report only reads
    with Store(old) as store:  # a writer upgrades it in place: the table is back, empty
        assert store.rows("SELECT COUNT(*) FROM baselines") == [(0,)]
        assert B.compute_baselines(store, "tiny") == 9


def test_runs_in_two_worlds_get_no_baselines(tmp_path):
    one = [RunSpec("goalseek", 2, "primitive", 0, world=WorldParams(max_steps=99))]
    other = [RunSpec("goalseek", 2, "primitive", 1)]
    with Store(tmp_path / "two.db") as store:
        store.register("two", "two.toml", {}, one)
        assert B.compute_baselines(store, "two") == 1
        assert store.baseline_keys("two") == {("goalseek", 2, "goal-seek", 0)}
        store.register("two", "two.toml", {}, other)  # the same (task, dims), another world
        assert B.compute_baselines(store, "two") == 0
        assert store.baseline_keys("two") == set()


def test_results_are_plain_records():
    row = B.baselines_for("goalseek", 2, WorldParams(max_steps=300), [0])[0]
    assert dataclasses.is_dataclass(row) and row.folds == (0, 1, 2)
    assert 0.0 <= row.test_goal_share <= 1.0


def _unit_area(task: str):
    from fuzzyevo.behaviors.tasks import get_task

    return get_task(task).default_hierarchy().fused("unit-area", None)


def test_baselines_fuse_as_the_runs_do():
    """Over the runs' unit-area hierarchy the constant composites are scored under
    unit-area fusion: the table equals a direct unit-area run of every candidate, and
    differs from the center-of-sums table (so the hierarchy is not ignored)."""
    from fuzzyevo.behaviors.tasks import get_task

    task, world = get_task("ca-gs"), WorldParams(max_steps=300)
    tree = _unit_area("ca-gs")
    fused = B.constant_table(task, 2, world, hierarchy=tree)
    plain = B.constant_table(task, 2, world)
    assert not np.array_equal(fused.fitness, plain.fitness)
    rulesets = [B.constant_ruleset(task, 2, t, tree) for t in B.constant_terms(task)]
    envs = EnvironmentBatch.of(task_environments(task, 2, world))
    direct = Controller(task, 2, "hierarchy", tree).run(rulesets, envs, world)
    assert np.array_equal(fused.fitness, direct.fitness.reshape(fused.fitness.shape))
    rows = B.baselines_for("ca-gs", 2, world, [0, 1], hierarchy=tree)
    assert {r.kind for r in rows} == {"constant", "example", "collision-avoidance", "goal-seek"}
    # the primitives alone do not fuse: the same with or without the hierarchy
    same = {(r.kind, r.seed): r.test for r in B.baselines_for("ca-gs", 2, world, [0, 1])}
    for r in rows:
        if r.kind in ("collision-avoidance", "goal-seek"):
            assert r.test == same[r.kind, r.seed]


def test_the_store_gets_the_baselines_of_the_runs_hierarchy_or_none_of_two(tmp_path):
    world = WorldParams(max_steps=300)
    tree = _unit_area("ca-gs")
    unit = [RunSpec("ca-gs", 2, "full", s, world=world, hierarchy=tree) for s in (0, 1)]
    mono = [RunSpec("ca-gs", 2, "monolithic", s, world=world) for s in (0, 1)]
    plain = [RunSpec("ca-gs", 2, "small", 0, world=world)]
    with Store(tmp_path / "fusions.db") as store:
        store.register("f", "f.toml", {}, unit + mono)  # monolithic runs have no hierarchy
        assert B.compute_baselines(store, "f") == 8
        stored = {
            (kind, seed): test
            for kind, seed, test in store.rows("SELECT kind, seed, test FROM baselines")
        }
        want = B.baselines_for("ca-gs", 2, world, [0, 1], hierarchy=tree)
        assert stored == pytest.approx({(r.kind, r.seed): r.test for r in want}, abs=0)
        store.register("f", "f.toml", {}, plain)  # composites over two hierarchies now
        assert B.compute_baselines(store, "f") == 0
        assert store.baseline_keys("f") == set()


def test_a_hierarchy_the_constant_composites_cannot_weigh_gets_no_baselines():
    from fuzzyevo.behaviors.tasks import get_task

    tree = _unit_area("ca-gs-ra")  # weighs three primitives, ca-gs has two
    assert not B.fits(get_task("ca-gs"), 2, tree)
    assert B.fits(get_task("ca-gs"), 2, _unit_area("ca-gs"))
    with pytest.raises(Exception, match="the baselines need collision-avoidance-doa"):
        B.check_hierarchy(get_task("ca-gs"), 2, tree)


def test_the_equal_doa_floor_is_every_primitive_at_full_and_only_when_asked():
    task, world = get_task("ca-gs"), WorldParams(max_steps=400)
    rows = B.baselines_for("ca-gs", 2, world, [0, 3], equal_doa=True)
    equal = [r for r in rows if r.kind == "equal"]
    assert [(r.seed, r.description) for r in equal] == [(0, "FULL, FULL"), (3, "FULL, FULL")]
    ruleset = B.constant_ruleset(task, 2, ("FULL", "FULL"))
    environments = EnvironmentBatch.of(task_environments(task, 2, world))
    fitness = Controller(task, 2, "hierarchy").fitness([ruleset], environments, world)[0]
    for row in equal:
        folds = RunSpec("ca-gs", 2, "full", row.seed).folds
        assert [row.training, row.validation, row.test] == [
            float(np.mean(fitness[fold_indices(f)])) for f in folds
        ]
    # not asked: the rows are those of before, the equal floor's kind absent
    plain = B.baselines_for("ca-gs", 2, world, [0, 3])
    assert plain == [r for r in rows if r.kind != "equal"]


def test_the_store_gets_the_equal_doa_floor_when_asked(tmp_path):
    specs = [RunSpec("ca-gs", 2, "full", s, world=WorldParams(max_steps=300)) for s in (0, 1)]
    with Store(tmp_path / "equal.db") as store:
        store.register("e", "e.toml", {}, specs)
        written = B.compute_baselines(store, "e", parallel=False)
        assert not any(k[2] == "equal" for k in store.baseline_keys("e"))
        assert B.compute_baselines(store, "e", parallel=False, equal_doa=True) == written + 2
        assert {k[3] for k in store.baseline_keys("e") if k[2] == "equal"} == {0, 1}
        assert B.compute_baselines(store, "e", parallel=False, equal_doa=True) == 0  # stored
