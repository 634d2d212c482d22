"""The multi-agent study under winner-take-all (docs/multi-agent/study-wta.md): its
experiment file runs the cases its analysis reads, over the hierarchies widening 6 and
7 qualified, on seeds 30-59; the analysis reads a database's or a CSV's finished runs of
those seeds only. Its rules are the exploratory study's (test_exploratory_wta.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from repo import REPO, load_script

from fuzzyevo.experiment.grid import load_experiment

FILE = REPO / "experiments" / "multi-agent-wta.toml"
K8 = REPO / "experiments" / "multi-agent-wta-k8.toml"


@pytest.fixture(scope="module")
def study():
    return load_script(REPO / "studies" / "multi-agent" / "study_wta.py", "study_wta_under_test")


def test_the_file_runs_the_cases_the_analysis_reads(study):
    experiment = load_experiment(str(FILE))
    found: dict[tuple[str, int], set] = {}
    for spec in experiment.specs:
        assert spec.world.agents == 4 and spec.seed in study.SEEDS
        assert spec.hierarchy is not None
        found.setdefault((spec.task, spec.dims), set()).add((spec.controller, spec.seed))
        assert Path(spec.hierarchy.source).resolve() == study.CASES[spec.task, spec.dims].resolve()
    assert set(found) == set(study.CASES)
    every = {(c, s) for c in study.EVOLVED for s in range(30, 60)}
    assert all(runs == every for runs in found.values())
    assert len(experiment.specs) == 600


def test_2d_uses_the_variant_that_qualified_and_3d_the_shipped_primitives(study):
    for (_task, dims), path in study.CASES.items():
        assert ("wta_ca/v3" in path.as_posix()) == (dims == 2), path


def test_the_analysis_reads_finished_runs_of_the_studys_seeds(study, tmp_path):
    head = "task,dims,controller,seed,train_fold,validation_fold,test_fold,bor_test"
    rows = [
        "ca-gs-ma,2,full,30,0,1,2,140.5",
        "ca-gs-ma,2,full,3,3,4,5,99.0",  # the exploratory study's seeds: not read
        "ca-gs-ma,4,full,31,1,2,3,1.0",  # not a case
    ]
    (tmp_path / "runs.csv").write_text("\n".join([head, *rows]) + "\n")
    found = study.read_runs(tmp_path / "runs.csv")
    assert found == {("ca-gs-ma", 2): {"full": {30: (140.5, (0, 1, 2))}}}
    with_status = [head + ",status", rows[0] + ",done", rows[0].replace(",30,", ",32,") + ",failed"]
    (tmp_path / "status.csv").write_text("\n".join(with_status) + "\n")
    assert study.read_runs(tmp_path / "status.csv") == found


def test_a_missing_file_is_one_line_and_status_two(study, capsys):
    assert study.main(["/nonexistent.db"]) == 2
    assert capsys.readouterr().err.strip().count("\n") == 0


def test_the_teams_of_8_are_the_study_with_k_8_and_nothing_else(study):
    four, eight = load_experiment(str(FILE)), load_experiment(str(K8))
    assert eight.name == "multi-agent-wta-k8" and len(eight.specs) == 600
    assert {s.world.agents for s in eight.specs} == {8}
    assert study.TEAM_SIZES == (4, 8)

    def same_but_k(spec):
        data = spec.as_dict()
        data["world"] = {k: v for k, v in data["world"].items() if k != "agents"}
        return data

    assert sorted(map(str, map(same_but_k, four.specs))) == sorted(
        map(str, map(same_but_k, eight.specs))
    )


def test_a_database_gives_the_runs_of_the_team_size_asked_for(study, tmp_path):
    import json
    import sqlite3

    db = tmp_path / "runs.db"
    with sqlite3.connect(db) as connection:
        connection.execute(
            "CREATE TABLE runs (task, dims, controller, seed, bor_test, train_fold,"
            " validation_fold, test_fold, spec, status)"
        )
        for agents, fitness in ((4, 140.5), (8, 120.25)):
            spec = json.dumps({"world": {"agents": agents}})
            connection.execute(
                "INSERT INTO runs VALUES ('ca-gs-ma', 2, 'full', 30, ?, 0, 1, 2, ?, 'done')",
                (fitness, spec),
            )
    assert study.read_runs(db) == {("ca-gs-ma", 2): {"full": {30: (140.5, (0, 1, 2))}}}
    assert study.read_runs(db, 8) == {("ca-gs-ma", 2): {"full": {30: (120.25, (0, 1, 2))}}}


@pytest.mark.parametrize("argv", [["--agents", "6", "x.db"], ["--agents"], ["--agents", "8"]])
def test_a_bad_team_size_or_no_file_is_one_line_and_status_two(study, capsys, argv):
    assert study.main(argv) == 2
    assert capsys.readouterr().err.strip().count("\n") == 0


def test_the_whole_study_file_is_the_two_studies_runs_stored_as_theirs():
    """experiments/multi-agent.toml (both team sizes in one file) runs exactly the runs
    of the two studies' files, with their keys, each stored in its study's experiment."""
    whole = load_experiment(str(REPO / "experiments" / "multi-agent.toml"))
    parts = {part.name: part for part in whole.parts()}
    assert list(parts) == ["multi-agent-wta", "multi-agent-wta-k8"]
    for path in (FILE, K8):
        study = load_experiment(str(path))
        assert sorted(s.key() for s in parts[study.name].specs) == sorted(
            s.key() for s in study.specs
        )
    assert whole.run_count == 1200
