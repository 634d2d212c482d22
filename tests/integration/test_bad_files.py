"""Every command that reads a file, given a hostile one: one line, status 2, no
traceback, and nothing written (no database, no output file, no report)."""

import pytest

from fuzzyevo.cli import main

BAD_FILES = {
    "missing": None,
    "directory": "DIR",
    "empty": b"",
    "binary": bytes(range(256)) * 40,
    "not utf-8": "IF goal-dir IS LEFT THEN steer-dir IS LEFT \xe9\n".encode("latin-1"),
    "ten megabyte line": b"x" * 10_000_000,
    "nul bytes": b"IF goal-dir\x00 IS LEFT THEN steer-dir IS LEFT\n",
}

# The commands and where each would write (which must not appear afterwards).
COMMANDS = {
    "map": (["map", "{f}", "--codons", "1,2,3"], None),
    "infer": (["infer", "{f}"], None),
    "export": (["export", "{f}", "--format", "json", "--out", "{out}/r.json"], "r.json"),
    "simulate": (["simulate", "ca-gs", "--rules", "{f}", "--plot", "{out}/p.png"], "p.png"),
    "run": (["run", "{f}", "--db", "{out}/results.db", "--workers", "1", "--quiet"], "results.db"),
    "report": (["report", "{f}", "--out", "{out}/report"], "report"),
    "export db": (["export", "{f}", "--csv", "{out}/csv"], "csv"),
    "simulate environments": (
        ["simulate", "ca-gs", "--environments", "{f}", "--plot", "{out}/p.png"],
        "p.png",
    ),
    "evolve environments": (
        ["evolve", "ca-gs", "--controller", "full", "--environments", "{f}", "--out", "{out}/b"],
        "b",
    ),
}


@pytest.mark.parametrize("kind", sorted(BAD_FILES))
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_hostile_files(tmp_path, capsys, monkeypatch, command, kind):
    import io
    import sys

    monkeypatch.setattr(sys, "stdin", io.StringIO("goal-dir\n0\n"))
    content = BAD_FILES[kind]
    target = tmp_path / ("input.db" if "db" in command or command == "report" else "input.txt")
    if content == "DIR":
        target.mkdir()
    elif content is not None:
        target.write_bytes(content)
    out = tmp_path / "out"
    out.mkdir()
    args, written = COMMANDS[command]
    code = main([a.format(f=target, out=out) for a in args])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured
    assert len(lines) == 1 and lines[0].startswith("fuzzyevo: error: "), lines
    assert "Traceback" not in captured.err and len(lines[0]) < 600
    assert str(target.name) in lines[0] or "input" in lines[0]
    if written:
        assert not (out / written).exists()
    if content not in (None, "DIR"):
        assert target.read_bytes() == content  # the input itself is untouched


BLOCK = '[[block]]\ntasks = ["ca-gs"]\ndims = [2]\ncontrollers = ["full"]\nseeds = 1\n'


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ("[ge]\npopulation = -5\n", "ge: population"),
        ("[ge]\npopulation = 0\n", "ge: population"),
        ('[ge]\npopulation = "50"\n', "ge.population: must be a number"),
        ("[ge]\nmin_codons = 300\nmax_codons = 200\n", "min_codons"),
        ("[ge]\nmutation_probability = 1.5\n", "mutation_probability"),
        ("[ge]\ncrossover_probability = -0.1\n", "crossover_probability"),
        ("[ge]\ntournament_size = 0\n", "tournament_size"),
        ("[ge]\ngenerations = 2.5\n", "generations"),
        ("[ge]\nelitism = 1\n", "unknown key 'elitism'"),
        ("[ge]\ntraining_folds = 3\n", "ge: training_folds must be 1 or 8, not 3"),
        ("[ge]\ntraining_folds = 0\n", "ge: training_folds must be 1 or 8, not 0"),
        ("[ge]\ntraining_folds = 2.5\n", "ge: training_folds must be 1 or 8, not 2.5"),
        ('[ge]\ntraining_folds = "8"\n', "ge.training_folds: must be a number"),
        ("[ge]\ntraining_folds = true\n", "ge.training_folds: must be a number"),
        ("[world]\nmax_steps = 0\n", "max_steps"),
        ("[world]\nagent_radius = -1\n", "agent_radius"),
        ("[world]\nobstacles_min = 9\nobstacles_max = 2\n", "obstacles"),
        ("[world]\ngravity = 9.8\n", "unknown key 'gravity'"),
        ("[ge]\npopulation = 10\n[ge]\npopulation = 20\n", "e.toml"),  # TOML itself
    ],
)
def test_bad_experiment_values_name_the_key_and_write_nothing(tmp_path, capsys, section, message):
    path = tmp_path / "e.toml"
    path.write_text('name = "x"\n' + section + BLOCK)
    db = tmp_path / "results.db"
    assert main(["run", str(path), "--db", str(db), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "e.toml" in err[0], err
    assert not db.exists()
