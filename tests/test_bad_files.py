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
