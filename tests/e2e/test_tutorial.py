"""docs/tutorial.md, run as a reader would: every file block saved under its name, every
command and Python block run in order, each in a fresh process, in one fresh directory,
with the suite's numba cache (a reader's first run from an empty cache, and what it
says while it compiles, are tests/e2e/test_first_run.py's and the main job's: compiling
every kernel once more here cost CI minutes and tested nothing new).

Outputs are pinned where they are deterministic (the simulations' tables, the grammar);
where they hold times or paths, the test checks what they say."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from repo import REPO, TESTS

TUTORIAL = REPO / "docs" / "tutorial.md"
SOURCE = REPO / "src"
BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.MULTILINE | re.DOTALL)
FILE = re.compile(r"^# file: (\S+)\n")

#: a bound per command, so that a hang fails the test rather than CI's whole job
COMMAND_SECONDS = 1800


def steps() -> list[tuple[str, str]]:
    return BLOCK.findall(TUTORIAL.read_text(encoding="utf-8"))


def test_every_block_is_a_file_a_command_or_python():
    found = steps()
    assert len(found) >= 10
    for language, body in found:
        assert language in ("sh", "python") or FILE.match(body), body[:60]


def _reader_environment() -> dict[str, str]:
    """This checkout's package and the installed `fuzzyevo` command."""
    environment = dict(os.environ)
    environment["PYTHONPATH"] = os.pathsep.join(
        [str(SOURCE), *filter(None, [os.environ.get("PYTHONPATH")])]
    )
    environment["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), environment["PATH"]])
    return environment


def run_tutorial(directory: Path) -> list[tuple[str, str]]:
    """Every step of the tutorial in ``directory``: (command line or "python", stdout)."""
    outputs: list[tuple[str, str]] = []
    environment = _reader_environment()
    for language, body in steps():
        named = FILE.match(body)
        if named:
            (directory / named.group(1)).write_text(body, encoding="utf-8")
            continue
        if language == "sh":
            commands = [(line, shlex.split(line)) for line in body.strip().splitlines()]
        else:
            commands = [("python", [sys.executable, "-c", body])]
        for line, words in commands:
            assert words[0] in ("fuzzyevo", sys.executable), line
            result = subprocess.run(
                words,
                cwd=directory,
                env=environment,
                capture_output=True,
                text=True,
                timeout=COMMAND_SECONDS,
            )
            assert result.returncode == 0, f"{line}\n{result.stderr[-3000:]}"
            assert "Traceback" not in result.stderr, line
            outputs.append((line, result.stdout))
    return outputs


#: the deterministic outputs, pinned: command line (or "python") -> stdout. Every step
#: but `fuzzyevo run`, whose line gives its wall time. Made by this test's one run; if an
#: output changes on purpose, write the new one here (and say why in the commit).
PINNED: dict[str, str] = json.loads((TESTS / "tutorial_outputs.json").read_text(encoding="utf-8"))


def check_outputs(outputs: list[tuple[str, str]], directory: Path) -> None:
    def said(*words: str) -> str:
        """The output of the first command (or Python block) with these words."""
        found = [out for line, out in outputs if all(w in line.split() for w in words)]
        assert found, words
        return found[0]

    by_line = dict(outputs)
    assert set(PINNED) <= set(by_line), set(PINNED) - set(by_line)
    for line, expected in PINNED.items():
        assert by_line[line] == expected, line
    shipped = said("simulate", "ca-gs", "0-9")
    assert "--primitive" not in next(
        line for line, _ in outputs if line.startswith("fuzzyevo simulate")
    )
    bold = said("--primitive", "collision-avoidance=bold-ca-2d.rules")
    assert "mean fitness" in shipped and "mean fitness" in bold and shipped != bold
    assert "mean fitness" in said("top-2d.rules")
    grammar = said("grammar")
    assert "navigate-doa" in grammar and "runaway-doa" in grammar
    # the files the commands wrote are rulesets that read back
    from fuzzyevo.fuzzy.language import parse_ruleset

    for name in ("best-top.rules", "evolved-gs.rules", "small-over-evolved.rules"):
        assert parse_ruleset((directory / name).read_text(), name).rules, name
    assert "mean fitness" in said("simulate", "--primitive", "goal-seek=evolved-gs.rules")
    assert "6 of 6 runs finished" in said("run")
    report = said("--out", "two-worlds-report")
    assert report.startswith("report: ")
    assert "two-worlds" in (directory / "two-worlds-report" / "report.md").read_text()
    compare = said("--compare")
    assert "lateral_spread=1.2" in compare and "lateral_spread=3.0" in compare
    assert "paired" in compare.lower()
    assert "crowded 2D, hierarchy controller" in said("python")


@pytest.mark.slow
def test_the_tutorial_runs_from_start_to_end(tmp_path):
    directory = tmp_path / "reader"
    directory.mkdir()
    check_outputs(run_tutorial(directory), directory)
