"""A database made before a run's identity left out how it is executed (schema
version 5, made by ``tests/data/make_schema5_legacy.py`` with fuzzyevo at commit
0da66fa) is read, migrated, resumed and reported by this version.

The fixture holds three experiments: ``legacy-done`` (finished, the default
``generations_per_task``), ``legacy-twins`` (two finished runs that differed only in
``generations_per_task``) and ``legacy`` (``generations_per_task = 2``, interrupted:
two runs finished, one part-way with a checkpoint, two not started)."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import pytest
from repo import TESTS

from fuzzyevo.errors import ExperimentError
from fuzzyevo.experiment.grid import parse_experiment
from fuzzyevo.experiment.runner import run_experiment
from fuzzyevo.report import load, write_report
from fuzzyevo.report.groups import group_runs
from fuzzyevo.store import SCHEMA_VERSION, Store, comparable_results
from fuzzyevo.store.migrations import spec_key

FIXTURE = TESTS / "data" / "schema5-legacy.db"
MAKER = (TESTS / "data" / "make_schema5_legacy.py").read_text()


def _experiment_text(name: str) -> str:
    """The experiment file the fixture's maker ran under ``name``."""
    namespace: dict = {}
    start = MAKER.index("LEGACY = ")
    exec(MAKER[start : MAKER.index("out = Path")], namespace)  # the three TOML texts
    return {"legacy": namespace["LEGACY"], "legacy-done": namespace["DONE"]}[name]


def _of(rows: dict[str, list[tuple]], experiment: str) -> dict[str, list[tuple]]:
    """The comparable rows of one experiment (each row starts with its name)."""
    return {table: [r for r in found if r[0] == experiment] for table, found in rows.items()}


@pytest.fixture
def legacy(tmp_path) -> Path:
    path = tmp_path / "legacy.db"
    shutil.copyfile(FIXTURE, path)
    return path


def _version(path: Path) -> str:
    with sqlite3.connect(path) as db:
        return db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()[0]


def test_the_fixture_is_a_version_5_database_with_execution_in_its_keys():
    # else the tests below would test nothing old
    assert _version(FIXTURE) == "5"
    with sqlite3.connect(f"file:{FIXTURE}?mode=ro", uri=True) as db:
        stored = {
            json.loads(spec)["ge"]["generations_per_task"]
            for (spec,) in db.execute("SELECT spec FROM runs")
        }
        (checkpoints,) = db.execute("SELECT COUNT(*) FROM checkpoints").fetchone()
    assert stored == {1, 2, 3, 5} and checkpoints == 1


def test_opening_migrates_the_keys_and_keeps_the_results(legacy):
    before = comparable_results(legacy)
    with Store(legacy) as store:
        runs = store.rows("SELECT id, spec_key, spec FROM runs ORDER BY id")
        twins = store.rows(
            "SELECT r.id FROM runs r JOIN experiments e ON e.id = r.experiment_id "
            "WHERE e.name = 'legacy-twins'"
        )
        (checkpoint,) = store.rows("SELECT run_id, generation FROM checkpoints")
    assert _version(legacy) == str(SCHEMA_VERSION) == "7"
    for _, key, spec in runs:  # every key is its spec's, and no spec says how it ran
        assert key == spec_key(spec)
        assert json.loads(spec)["ge"]["generations_per_task"] == 5
    # the twins were one run: the first (run 3) is kept with its generations
    assert twins == [(3,)]
    assert checkpoint == (7, 2)  # the interrupted run keeps its checkpoint
    after = comparable_results(legacy)
    # runs made with the default are byte for byte what they were
    assert _of(after, "legacy-done") == _of(before, "legacy-done")
    # the re-keyed runs keep their generations and Best of Run (only keys and specs moved)
    assert len(_of(after, "legacy")["generations"]) == len(_of(before, "legacy")["generations"])
    assert [r[2:] for r in _of(after, "legacy")["generations"]] != []
    with Store(legacy) as store:  # opening it again changes nothing
        assert store.rows("SELECT id, spec_key, spec FROM runs ORDER BY id") == runs


def test_the_old_database_resumes_to_what_this_version_makes_from_scratch(legacy, tmp_path):
    text = _experiment_text("legacy")
    summary = run_experiment(parse_experiment(text, "legacy.toml"), str(legacy), workers=1)
    assert summary.finished_now == 3 and summary.already_done == 2 and not summary.failures
    with Store(legacy) as store:
        assert store.rows(
            "SELECT COUNT(*), SUM(status = 'done') FROM runs r JOIN experiments e "
            "ON e.id = r.experiment_id WHERE e.name = 'legacy'"
        ) == [(5, 5)]  # the stored runs were found again, none registered twice
    fresh = tmp_path / "fresh.db"
    run_experiment(parse_experiment(text, "legacy.toml"), str(fresh), workers=1)
    assert _of(comparable_results(legacy), "legacy") == _of(comparable_results(fresh), "legacy")


def test_runs_with_the_default_have_the_keys_and_results_the_old_version_gave(tmp_path):
    # this version's run of the fixture's finished experiment equals the old version's
    # row for row, keys and stored specs included: what keeps the committed digests
    fresh = tmp_path / "fresh.db"
    text = _experiment_text("legacy-done")
    run_experiment(parse_experiment(text, "done.toml"), str(fresh), workers=1)
    old = _of(comparable_results(FIXTURE), "legacy-done")
    assert _of(comparable_results(fresh), "legacy-done") == old
    assert len(old["runs"]) == 2 and len(old["generations"]) == 8


def test_the_report_reads_the_old_database_without_changing_it(tmp_path):
    copy = tmp_path / "read-only.db"
    shutil.copyfile(FIXTURE, copy)
    copy.chmod(0o444)
    # read-only, so not migrated: the twins still read as one group of two runs
    data = load(copy, "legacy-twins")
    (group,) = group_runs(data.runs)
    assert len(group.runs) == 2
    assert _version(copy) == "5"


def test_the_migrated_database_is_reported(legacy, tmp_path):
    Store(legacy).close()
    path = write_report(legacy, tmp_path / "report", "legacy-done")
    assert "ca-gs" in path.read_text()


def test_how_a_grid_is_executed_is_no_part_of_its_runs():
    text = _experiment_text("legacy")
    two = parse_experiment(text, "a.toml")
    three = parse_experiment(text.replace("generations_per_task = 2", "generations_per_task = 3"))
    assert (two.generations_per_item, three.generations_per_item) == (2, 3)
    assert [s.key() for s in two.specs] == [s.key() for s in three.specs]


def test_generations_per_task_in_a_block_is_refused_with_its_place():
    text = (
        'name = "x"\n[[block]]\ntasks = ["ca-gs"]\ndims = [2]\ncontrollers = ["full"]\n'
        "seeds = 1\n[block.ge]\ngenerations_per_task = 2\n"
    )
    where = r"x.toml: block\[0\]\.ge\.generations_per_task: is how"
    with pytest.raises(ExperimentError, match=where):
        parse_experiment(text, "x.toml")


def test_a_bad_generations_per_task_is_one_line_naming_it():
    text = (
        'name = "x"\n[ge]\ngenerations_per_task = 0\n[[block]]\ntasks = ["ca-gs"]\n'
        'dims = [2]\ncontrollers = ["full"]\nseeds = 1\n'
    )
    with pytest.raises(ExperimentError, match=r"^x.toml: ge.generations_per_task: must be a whole"):
        parse_experiment(text, "x.toml")
