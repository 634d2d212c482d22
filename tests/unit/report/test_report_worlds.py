"""``fuzzyevo report DB --worlds PATTERN ...``: several experiments of a database as the
worlds of one comparison (issue 24's study), a world named by task, dims and preset,
with the floors (the equal-DOA composite stored by ``--replay``) and the claim rules;
bad patterns and options get one line and exit status 2, writing nothing."""

import sqlite3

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


def test_a_report_over_two_worlds(tmp_path, capsys):
    experiment = tmp_path / "two.toml"
    experiment.write_text(TWO_WORLDS)
    db = tmp_path / "two.db"
    assert main(["run", str(experiment), "--db", str(db), "--quiet"]) == 0
    out = tmp_path / "report"
    assert main(["report", str(db), "--worlds", "two/*", "--replay", "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert "experiments `two/paper`, `two/hazardous`, each a world" in text
    for where in ("ca-gs 2D paper", "ca-gs 2D compact"):
        assert f"#### Time to an effective controller, {where}" in text
        assert f"| GE monolithic | GE full | {where} |" in text  # C-R1 and C-R2 per world
    assert "| GE monolithic | GE full | all worlds |" in text
    assert "| *equal-DOA composite* | 4 |" in text  # 2 seeds in each world
    assert "| GE full | equal-DOA composite | ca-gs 2D compact | 2 |" in text
    assert "grey lines: the floors' mean validation fitness" in text  # on the learning curves
    for name in ("rl_learning_ca-gs_2d_paper", "rl_learning_ca-gs_2d_compact"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 1000
    # --replay stored the equal floor with each experiment's runs, in its world
    with sqlite3.connect(db) as connection:
        rows = connection.execute(
            "SELECT e.name, COUNT(*) FROM baselines b JOIN experiments e "
            "ON e.id = b.experiment_id WHERE b.kind = 'equal' GROUP BY e.name ORDER BY e.name"
        ).fetchall()
    assert rows == [("two/hazardous", 2), ("two/paper", 2)]


def test_bad_worlds_arguments_say_so_in_one_line(tmp_path, capsys):
    experiment = tmp_path / "two.toml"
    experiment.write_text(
        TWO_WORLDS.replace("seeds = 2", "seeds = 1").replace("generations = 2", "generations = 1")
    )
    db = tmp_path / "two.db"
    assert main(["run", str(experiment), "--db", str(db), "--quiet"]) == 0
    capsys.readouterr()
    before = db.read_bytes()
    for argv, says in (
        (["--worlds", "tow/*", "--out", str(tmp_path / "r")], "no experiment named 'tow/*'"),
        (["--worlds", "two/*"], "give --out DIR"),
        (
            ["--worlds", "two/*", "--experiment", "two/paper", "--out", str(tmp_path / "r")],
            "--worlds takes --out DIR",
        ),
    ):
        assert main(["report", str(db), *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert says in err and len(err.splitlines()) == 1, err
    assert db.read_bytes() == before and not (tmp_path / "r").exists()
