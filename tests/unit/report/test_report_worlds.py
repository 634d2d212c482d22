"""``fuzzyevo report DB --worlds PATTERN ...``: several experiments of a database as the
worlds of one comparison (issue 24's study), a world named by task, dims and preset,
with the floors (the equal-DOA composite stored by ``--replay``) and the claim rules;
bad patterns and options get one line and exit status 2, writing nothing."""

import shutil
import sqlite3

import numpy as np
import pytest

from fuzzyevo.cli import main

# two experiments of one task and dims in two worlds: the report must keep them apart
TWO_WORLDS = """
name = "two"
[ge]
population = 6
generations = 2
[[block]]
name = "paper"
experiment = "two/paper"
tasks = ["ca-gs"]
dims = [2]
controllers = ["full", "monolithic"]
seeds = 2
[[block]]
name = "hazardous"
experiment = "two/hazardous"
tasks = ["ca-gs"]
dims = [2]
controllers = ["full", "monolithic"]
seeds = 2
[block.world]
preset = "compact"
"""


def floor_values(db, kind):
    """The stored floor's testing fitness by experiment and seed."""
    with sqlite3.connect(db) as connection:
        rows = connection.execute(
            "SELECT e.name, b.seed, b.test FROM baselines b JOIN experiments e "
            "ON e.id = b.experiment_id WHERE b.kind = ? ORDER BY e.name, b.seed",
            (kind,),
        ).fetchall()
    return {(name, seed): test for name, seed, test in rows}


@pytest.fixture(scope="module")
def two_worlds(tmp_path_factory):
    directory = tmp_path_factory.mktemp("two")
    (directory / "two.toml").write_text(TWO_WORLDS)
    db = directory / "two.db"
    assert main(["run", str(directory / "two.toml"), "--db", str(db), "--quiet"]) == 0
    return db


def test_a_report_over_two_worlds(two_worlds, tmp_path):
    db = tmp_path / "two.db"
    shutil.copy(two_worlds, db)
    out = tmp_path / "report"
    assert main(["report", str(db), "--worlds", "two/*", "--replay", "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert "experiments `two/paper`, `two/hazardous`, each a world" in text
    equal = floor_values(db, "equal")
    assert {name for name, _ in equal} == {"two/paper", "two/hazardous"}  # each its own
    assert equal[("two/paper", 0)] != equal[("two/hazardous", 0)]  # two worlds, two floors
    for where, experiment in (
        ("ca-gs 2D paper", "two/paper"),
        ("ca-gs 2D compact", "two/hazardous"),
    ):
        assert f"#### Time to an effective controller, {where}" in text
        assert f"| GE monolithic | GE full | {where} |" in text  # C-R1 and C-R2 per world
        # C-R3 pairs each world's runs with its own experiment's floor: the median
        # difference is over that experiment's seeds
        (row,) = [
            line
            for line in text.splitlines()
            if line.startswith(f"| GE full | equal-DOA composite | {where} | 2 |")
        ]
        runs = run_tests(db, experiment, "full")
        median = float(np.median([runs[s] - equal[(experiment, s)] for s in (0, 1)]))
        assert row.split("|")[5].strip() == f"{median:+.1f}", (row, median)
    assert "| GE monolithic | GE full | all worlds both ran in |" in text
    assert "| *equal-DOA composite* | 4 |" in text  # 2 seeds in each world
    assert "grey lines: the floors' mean validation fitness" in text  # on the learning curves
    for name in ("rl_learning_ca-gs_2d_paper", "rl_learning_ca-gs_2d_compact"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 1000


def run_tests(db, experiment, controller):
    with sqlite3.connect(db) as connection:
        rows = connection.execute(
            "SELECT r.seed, r.bor_test FROM runs r JOIN experiments e ON e.id = r.experiment_id "
            "WHERE e.name = ? AND r.controller = ?",
            (experiment, controller),
        ).fetchall()
    return dict(rows)


def test_bad_worlds_arguments_say_so_in_one_line(two_worlds, tmp_path, capsys):
    db = tmp_path / "two.db"
    shutil.copy(two_worlds, db)
    (tmp_path / "a-file").write_text("")
    before = db.read_bytes()
    out = str(tmp_path / "r")
    for argv, says in (
        (["--worlds", "tow/*", "--out", out], "no experiment named 'tow/*'"),
        (["--worlds", "two/*"], "--worlds takes --out DIR"),
        (["--worlds", "two/*", "--experiment", "two/paper", "--out", out], "--worlds takes"),
        (["--worlds", "two/*", "--robustness", "--out", out], "two reports: give one"),
        (["--note", "x", "--out", out], "--note goes with --worlds"),
        # a bad directory is found before --replay writes the floors into the database
        (["--worlds", "two/*", "--replay", "--out", str(tmp_path / "a-file")], "not a directory"),
    ):
        assert main(["report", str(db), *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert says in err and len(err.splitlines()) == 1, err
    assert db.read_bytes() == before and not (tmp_path / "r").exists()


def test_two_experiments_in_one_world_are_refused(tmp_path, capsys):
    """Two experiments of one task, dims and world would pool as one world's runs, with
    their seeds twice: refused in one line, before anything is written."""
    text = TWO_WORLDS.replace('[block.world]\npreset = "compact"\n', "")
    text = text.replace("seeds = 2", "seeds = [0]", 1).replace("seeds = 2", "seeds = [1]", 1)
    (tmp_path / "same.toml").write_text(text)
    db = tmp_path / "same.db"
    assert main(["run", str(tmp_path / "same.toml"), "--db", str(db), "--quiet"]) == 0
    capsys.readouterr()
    before = db.read_bytes()
    out = tmp_path / "r"
    assert main(["report", str(db), "--worlds", "two/*", "--replay", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "are both in the world 'ca-gs 2D paper'" in err and len(err.splitlines()) == 1
    assert db.read_bytes() == before and not out.exists()


def test_an_experiment_without_finished_runs_writes_nothing(tmp_path, capsys):
    from fuzzyevo.experiment.parameters import RunSpec
    from fuzzyevo.store import Store

    db = tmp_path / "empty.db"
    with Store(db) as store:
        store.register("e/a", "e.toml", {}, [RunSpec("ca-gs", 2, "full", 0)])
    out = tmp_path / "r"
    assert main(["report", str(db), "--worlds", "e/*", "--out", str(out)]) == 2
    assert "no finished runs" in capsys.readouterr().err and not out.exists()
