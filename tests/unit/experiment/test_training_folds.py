"""``ge.training_folds``: the two readings of the paper's cross-validation. A run trains
on its seed's fold (1, the default, every stored run's) or on the 8 folds that are
neither its validation nor its testing fold; the default leaves every key as it was."""

import dataclasses
import hashlib
import json

import numpy as np
import pytest
from repo import REPO

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import get_task, task_environments
from fuzzyevo.cli import main
from fuzzyevo.experiment import evolution
from fuzzyevo.experiment.baselines import Table, choose, score
from fuzzyevo.experiment.folds import TRAINING_FOLDS, seed_folds, training_folds_of
from fuzzyevo.experiment.grid import load_experiment, parse_experiment
from fuzzyevo.experiment.parameters import GEParams, ParameterError, RunSpec
from fuzzyevo.report.comparison import compare, describe, same_training
from fuzzyevo.report.data import Run
from fuzzyevo.report.generic import comparisons_section
from fuzzyevo.report.groups import group_runs, paper_departures, training_notes
from fuzzyevo.store import Store
from fuzzyevo.store.migrations import STORED_GENERATIONS_PER_TASK
from fuzzyevo.world.environments import fold_indices, folds_indices
from fuzzyevo.world.params import WorldParams

EIGHT = GEParams(training_folds=8)
SEEDS = (0, 1, 7, 8, 9, 13, 29, 1234)


def _indices(batch, environments) -> set[int]:
    """Which of ``environments`` the batch holds (matched by start and goal)."""
    places = {(tuple(e.start), tuple(e.goal)): i for i, e in enumerate(environments)}
    return {places[(tuple(s), tuple(g))] for s, g in zip(batch.start, batch.goal, strict=True)}


@pytest.mark.parametrize("seed", SEEDS)
def test_eight_folds_are_the_32_environments_besides_validation_and_testing(seed):
    spec = RunSpec("ca-gs", 2, "full", seed, EIGHT)
    _, validation, test = spec.folds
    assert spec.folds == RunSpec("ca-gs", 2, "full", seed).folds == seed_folds(seed)
    assert len(spec.train_folds) == 8 and list(spec.train_folds) == sorted(spec.train_folds)
    assert set(spec.train_folds) == set(range(10)) - {validation, test}
    assert seed % 10 in spec.train_folds  # the seed's own fold is one of them
    # what evolution trains on: those 32 environments of the 40, and only those
    environments = task_environments(get_task("ca-gs"), 2, WorldParams(), None)
    ctx = evolution.context(spec)
    trained = _indices(ctx.train, environments)
    held_out = set(fold_indices(validation)) | set(fold_indices(test))
    assert len(ctx.train) == 32 and trained == set(range(40)) - held_out
    assert _indices(ctx.validation, environments) == set(fold_indices(validation))
    assert _indices(ctx.test, environments) == set(fold_indices(test))
    one = evolution.context(RunSpec("ca-gs", 2, "full", seed))
    assert _indices(one.train, environments) == set(fold_indices(seed % 10))
    np.testing.assert_array_equal(one.validation.start, ctx.validation.start)
    np.testing.assert_array_equal(one.test.start, ctx.test.start)


def test_a_file_of_n_environments_trains_on_eight_tenths_of_it():
    assert folds_indices(training_folds_of(3, 8), 120) == [
        i for f in (0, 1, 2, 3, 6, 7, 8, 9) for i in range(12 * f, 12 * f + 12)
    ]
    assert folds_indices(training_folds_of(3, 1), 120) == fold_indices(3, 120)


def test_the_default_leaves_the_spec_and_its_key_as_they_were():
    spec = RunSpec("ca-gs", 2, "full", 3)
    assert spec.ge.training_folds == 1 and TRAINING_FOLDS == (1, 8)
    assert "training_folds" not in GEParams().as_dict()
    assert "training_folds" not in spec.as_dict()["ge"]
    # the key computed by hand from the dict without the field: what every stored run has
    ge = {k: v for k, v in dataclasses.asdict(GEParams()).items() if k != "training_folds"}
    by_hand = {
        "task": "ca-gs",
        "dims": 2,
        "controller": "full",
        "seed": 3,
        "ge": {**ge, "generations_per_task": STORED_GENERATIONS_PER_TASK},
        "world": WorldParams().record(),
    }
    assert spec.as_dict() == by_hand
    text = json.dumps(by_hand, sort_keys=True)
    assert spec.key() == hashlib.sha256(text.encode()).hexdigest()[:32]
    assert spec.key() == "6aebb2e0d8146ae5a08a9cd237817ee0"  # the committed runs' key
    assert spec.label == "ca-gs/2d/full/seed3"
    # 8 folds is another run, stored with the field, and read back as itself
    eight = RunSpec("ca-gs", 2, "full", 3, EIGHT)
    assert eight.as_dict()["ge"]["training_folds"] == 8 and eight.key() != spec.key()
    assert RunSpec.from_dict(eight.as_dict()) == eight
    assert RunSpec.from_dict(spec.as_dict()) == spec
    assert eight.label == "ca-gs/2d/full/seed3/train8folds"
    # the same streams: an 8-fold run starts from its 1-fold twin's population
    draws = [s.rng().integers(0, 1 << 30, 5).tolist() for s in (spec, eight)]
    assert draws[0] == draws[1]


@pytest.mark.parametrize("bad", [0, 3, 2.5, "8", True, 8.0, -1, 10, None])
def test_other_values_are_refused(bad):
    with pytest.raises(ParameterError, match=r"^training_folds must be 1 or 8, not "):
        GEParams(training_folds=bad)


def test_an_eight_fold_run_evolves_on_eight_times_the_environments(monkeypatch):
    seen: list[int] = []
    original = Controller.run

    def counting(self, rulesets, environments, params, record=False, parallel=False):
        seen.append(len(environments))
        return original(self, rulesets, environments, params, record, parallel)

    monkeypatch.setattr(Controller, "run", counting)
    counts = {}
    for folds in (1, 8):
        evolution._context.cache_clear()  # no fitness cached by another test
        seen.clear()
        ge = GEParams(population=4, generations=2, training_folds=folds)
        _, result = evolution.evolve(RunSpec("ca-gs", 2, "full", 5, ge))
        counts[folds] = list(seen)
        assert len(result.bor_test_per_environment) == 4  # tested on one fold either way
    # each generation: the population on the training set, then the BoG on validation
    assert counts[1][0] == 4 and counts[8][0] == 32
    assert set(counts[1]) == {4} and set(counts[8]) == {4, 32}
    assert counts[8].count(32) >= 1 and counts[8][-1] == 4  # the test fold last


def test_experiment_files_and_the_command_line_take_it(tmp_path, capsys):
    block = '[[block]]\ntasks = ["ca-gs"]\ndims = [2]\ncontrollers = ["full"]\nseeds = 2\n'
    top = parse_experiment('name = "x"\n[ge]\ntraining_folds = 8\n' + block)
    assert [s.ge.training_folds for s in top.specs] == [8, 8]
    own = parse_experiment('name = "x"\n' + block + "[block.ge]\ntraining_folds = 8\n")
    assert own.specs == top.specs
    default = parse_experiment('name = "x"\n' + block)
    plain = [RunSpec("ca-gs", 2, "full", s).key() for s in (0, 1)]
    assert [s.key() for s in default.specs] == plain
    assert main(["evolve", "ca-gs", "--controller", "full", "--training-folds", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["fuzzyevo: error: --training-folds: training_folds must be 1 or 8, not 3"]


def test_learner_blocks_follow_the_file_unless_they_say(tmp_path):
    rl = (
        '[[block]]\ntasks = ["ca-gs"]\ndims = [2]\ncontrollers = ["ppo"]\nseeds = 1\n'
        "[block.rl]\nbudget = 100\neval_every = 50\n"
    )
    follows = parse_experiment('name = "x"\n[ge]\ntraining_folds = 8\n' + rl)
    assert [s.rl.training_folds for s in follows.learner_runs] == [8]
    assert follows.learner_runs[0].train_folds == training_folds_of(0, 8)
    says = parse_experiment('name = "x"\n[ge]\ntraining_folds = 8\n' + rl + "training_folds = 1\n")
    plain = parse_experiment('name = "x"\n' + rl)
    assert says.learner_runs == plain.learner_runs
    assert "training_folds" not in plain.learner_runs[0].as_dict()["rl"]


def test_a_bad_value_in_a_file_is_one_line_and_the_database_is_untouched(tmp_path, capsys):
    db = tmp_path / "results.db"
    with Store(db):
        pass  # an existing database, which a refused file must leave as it was
    before = db.read_bytes()
    for table, value in (("[ge]", "3"), ("[ge]", "0"), ("[ge]", "2.5"), ("[block.ge]", "3")):
        body = '[[block]]\ntasks = ["ca-gs"]\ndims = [2]\ncontrollers = ["full"]\nseeds = 1\n'
        text = f"{table}\ntraining_folds = {value}\n"
        path = tmp_path / "folds.toml"
        path.write_text('name = "x"\n' + (text + body if table == "[ge]" else body + text))
        assert main(["run", str(path), "--db", str(db), "--quiet"]) == 2
        captured = capsys.readouterr()
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
        assert str(path) in lines[0] and "training_folds must be 1 or 8" in lines[0], lines
        assert ("block[0].ge" if table == "[block.ge]" else ": ge: ") in lines[0]
        assert db.read_bytes() == before


def test_the_shipped_eight_fold_grid_is_the_paper_grid_on_eight_folds():
    paper = load_experiment(REPO / "experiments" / "paper.toml")
    eight = load_experiment(REPO / "experiments" / "paper-8folds.toml")
    assert eight.name != paper.name
    assert [dataclasses.replace(s, ge=GEParams()) for s in eight.specs] == list(paper.specs)
    assert {s.ge.training_folds for s in eight.specs} == {8}
    assert not {s.key() for s in eight.specs} & {s.key() for s in paper.specs}


def test_baselines_choose_and_score_on_the_runs_training_folds():
    # candidate 0 is best on fold 3 (seed 3's own) and candidate 1 everywhere else
    fitness = np.zeros((2, 40))
    fitness[0, fold_indices(3)] = 100.0
    fitness[1, :] = 20.0
    fitness[1, fold_indices(3)] = 0.0
    table = Table(("zero", "one"), fitness, fitness > 50)
    assert choose(table, 3) == 0 and choose(table, 3, 8) == 1
    one, eight = (
        score(table, 1, "ca-gs", 2, "constant", 3),
        score(table, 1, "ca-gs", 2, "constant", 3, 8),
    )
    assert one.training == 0.0 and eight.training == pytest.approx(20.0 * 7 / 8)
    assert one.folds == eight.folds == (3, 4, 5)
    assert (one.validation, one.test) == (eight.validation, eight.test) == (20.0, 20.0)


def _runs(specs: list[RunSpec], test: float = 100.0) -> list[Run]:
    """The runs as the report reads them back from the store (the spec's JSON)."""
    curve = np.zeros(3)
    return [
        Run(i, "x", s.task, s.dims, s.controller, s.seed, s.folds, 1.0, 0, test, test + i,
            (test,) * 4, "", curve, curve, 0, spec=json.loads(json.dumps(s.as_dict())))
        for i, s in enumerate(specs)
    ]  # fmt: skip


def test_runs_differing_only_in_training_folds_are_never_one_group():
    ones = [RunSpec("ca-gs", 2, "full", s) for s in range(3)]
    eights = [RunSpec("ca-gs", 2, "full", s, EIGHT) for s in range(3)]
    groups = group_runs(_runs(ones + eights))
    assert [g.name for g in groups] == [
        "ca-gs 2D full, ge.training_folds=default",
        "ca-gs 2D full, ge.training_folds=8",
    ]
    assert [len(g.runs) for g in groups] == [3, 3]
    # two settings in one grid are no longer the paper's grid, whose claims need one
    assert paper_departures(_runs(ones + eights)) == [
        "settings that differ between runs: ge.training_folds"
    ]
    assert paper_departures(_runs(eights)) == [] == paper_departures(_runs(ones))
    # the report says which reading it is under, and says nothing new for the default
    assert training_notes(_runs(ones)) == []
    (note,) = training_notes(_runs(eights))
    assert note.startswith("- *Training folds*: every run trained on the 8 folds")
    assert "ge.training_folds=8" in training_notes(_runs(ones + eights))[0]
    # a paired comparison of the two says the pairs share validation and testing only
    a, b = groups
    assert not same_training(a, b) and same_training(a, a)
    text = describe(compare(a, b), same_training(a, b))
    assert "share their validation and testing folds, not their training folds" in text
    assert "share their training, validation and testing folds" in describe(compare(a, a))
    table = comparisons_section(groups)
    assert "ge.training_folds: default against 8" in table
    assert "shares its validation and testing folds but not its training folds" in table
    assert "not its training folds" not in comparisons_section(group_runs(_runs(ones)))
