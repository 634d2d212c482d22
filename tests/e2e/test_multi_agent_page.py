"""Every command of the multi-agent page (docs/multi-agent/findings.md) runs as a
reader would copy it, in an empty directory, and writes what it says."""

from __future__ import annotations

import re
import shlex

import pytest
from repo import REPO

from fuzzyevo.cli import main

PAGE = REPO / "docs" / "multi-agent" / "findings.md"
BLOCK = re.compile(r"```sh\n(.*?)```", re.S)


def page_commands() -> list[str]:
    return [
        line.strip()
        for body in BLOCK.findall(PAGE.read_text())
        for line in body.splitlines()
        if line.strip().startswith("fuzzyevo ")
    ]


def test_the_page_has_its_commands():
    assert len(page_commands()) >= 5


@pytest.mark.slow  # whole team simulations, figures and a page: about 40 s in all
@pytest.mark.parametrize("command", page_commands())
def test_each_command_of_the_page_runs(command, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    words = shlex.split(command)[1:]
    assert main(words) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "mean team fitness" in out or "team worlds of" in out
    written = [words[words.index(o) + 1] for o in ("--plot", "--animate", "--html") if o in words]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(written)
