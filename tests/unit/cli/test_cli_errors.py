"""Errors that point at the mistake (issue 25): each is one line on stderr with exit
status 2 and nothing written, names the file and line or the argument or key,
suggests the nearest valid name, and names the likely cause where it is known (a
monolithic ruleset under --controller hierarchy, a 2D ruleset under --dims 3).

Every case fails before the simulator runs, so none compiles a kernel."""

from pathlib import Path

import pytest

from fuzzyevo.cli import main

PRIMITIVES = Path(__file__).parents[3] / "src/fuzzyevo/behaviors/data/primitives"
EXAMPLES = Path(__file__).parents[3] / "src/fuzzyevo/behaviors/data/examples"

# A monolithic ruleset: it reads the sensors and gives the motor commands itself.
MONOLITHIC = (
    "IF goal-dir IS LEFT THEN steer-dir IS LEFT\n"
    "IF goal-dir IS RIGHT THEN steer-dir IS RIGHT AND steer-speed IS FASTER\n"
)
FILES = {
    "mono.rules": MONOLITHIC,
    "gs2d.rules": (PRIMITIVES / "goal-seek-2d.rules").read_text(),
    "gs3d.rules": (PRIMITIVES / "goal-seek-3d.rules").read_text(),
    "composite.rules": (EXAMPLES / "ca-gs-2d.rules").read_text(),
    "term.rules": "IF goal-dir IS LEFTT THEN steer-dir IS LEFT\n",
    "var.rules": "IF time-till-colision IS NOW THEN goal-seek-doa IS ZERO\n",
}


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A folder with the files above, the current directory (so that messages name
    the files as given)."""
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def error_line(capsys, args: list[str], written: Path | None = None) -> str:
    """The one line ``fuzzyevo ARGS`` prints, after checking that it fails as a user
    error should: status 2, nothing on stdout, one line, no traceback, nothing written."""
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, lines
    if written is not None:
        assert not written.exists()
    return lines[0]


@pytest.mark.parametrize(
    ("args", "line"),
    [
        # the first case: a monolithic ruleset under the default controller
        (
            ["simulate", "ca-gs", "--rules", "mono.rules"],
            "mono.rules:1:26: unknown variable 'steer-dir': a monolithic ruleset? "
            "use --controller monolithic",
        ),
        (
            ["plot-rules", "mono.rules", "--task", "ca-gs", "--out", "p.png"],
            "mono.rules:1:26: unknown variable 'steer-dir': a monolithic ruleset? "
            "use --controller monolithic",
        ),
        (
            ["simulate", "ca-gs", "--controller", "monolithic", "--rules", "composite.rules"],
            "composite.rules:3:36: unknown variable 'collision-avoidance-doa': a composite "
            "of the hierarchy? use --controller hierarchy",
        ),
        # the second case: a 2D ruleset under --dims 3, and the other way round
        (
            ["simulate", "ca-gs", "--dims", "3", "--controller", "monolithic"]
            + ["--rules", "mono.rules"],
            "mono.rules:1:4: unknown variable 'goal-dir': a 2D ruleset under --dims 3? "
            "use --dims 2, or the 3D variables goal-dir-theta, goal-dir-phi",
        ),
        (
            ["simulate", "goalseek", "--controller", "primitive", "--dims", "3"]
            + ["--rules", "gs2d.rules"],
            "gs2d.rules:2:4: unknown variable 'goal-dir': a 2D ruleset under --dims 3? "
            "use --dims 2, or the 3D variables goal-dir-theta, goal-dir-phi",
        ),
        (
            ["simulate", "goalseek", "--controller", "primitive", "--rules", "gs3d.rules"],
            "gs3d.rules:2:4: unknown variable 'goal-dir-theta': a 3D ruleset under --dims 2? "
            "use --dims 3, or the 2D variable goal-dir",
        ),
        (
            ["simulate", "ca-gs", "--dims", "3", "--primitive", "goal-seek=gs2d.rules"],
            "gs2d.rules:2:4: unknown variable 'goal-dir': a 2D ruleset under --dims 3? "
            "use --dims 2, or the 3D variables goal-dir-theta, goal-dir-phi",
        ),
        # no known cause: the nearest name
        (
            ["simulate", "ca-gs", "--rules", "var.rules"],
            "var.rules:1:4: unknown variable 'time-till-colision' "
            "(did you mean 'time-till-collision'?)",
        ),
        (
            ["infer", "var.rules"],
            "var.rules:1:4: unknown variable 'time-till-colision' "
            "(did you mean 'time-till-collision'?)",
        ),
        (
            ["simulate", "ca-gs", "--controller", "monolithic", "--rules", "term.rules"],
            "term.rules:1:16: goal-dir has no value 'LEFTT' (did you mean 'LEFT'?) "
            "(BACK_LEFT, LEFT, SMALL_LEFT, CENTER, SMALL_RIGHT, RIGHT, BACK_RIGHT)",
        ),
    ],
)
def test_a_rules_file_names_the_likely_cause_or_the_nearest_name(folder, capsys, args, line):
    written = folder / "p.png"
    if args[0] == "simulate":
        args = [*args, "--plot", str(written)]
    assert error_line(capsys, args, written) == f"fuzzyevo: error: {line}"


def test_a_json_ruleset_names_the_likely_cause_too(folder, capsys):
    assert main(["export", "mono.rules", "--format", "json", "--out", "mono.json"]) == 0
    line = error_line(capsys, ["simulate", "ca-gs", "--rules", "mono.json"])
    assert line == (
        "fuzzyevo: error: mono.json: the ca-gs task has no variable steer-dir for this "
        "controller: a monolithic ruleset? use --controller monolithic"
    )
