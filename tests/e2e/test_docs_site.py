"""The documentation site (mkdocs.yml): it builds with ``--strict`` (a broken link, a
missing page or an API entry that cannot be collected fails), its command reference is
the parser's, and every shell line a reader can copy from it is run by some test."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys

import pytest
from repo import README_PAGES, REPO, load_script

DOCS = REPO / "docs"
HOOK = DOCS / "site_hooks" / "commands.py"
BLOCK = re.compile(r"```(\w*)\n(.*?)```", re.S)


def _hook():
    return load_script(HOOK, "site_commands")


def _shell_lines(text: str) -> list[str]:
    lines = []
    for language, body in BLOCK.findall(text):
        if language != "sh":
            continue
        for line in body.splitlines():
            command = re.sub(r"\s+#.*$", "", line).strip()
            if command and not command.startswith("#"):
                lines.append(command)
    return lines


def test_the_command_reference_names_every_command_and_option():
    from fuzzyevo.cli import build_parser

    reference = _hook().command_reference()
    parser = build_parser()
    (subparsers,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert subparsers.choices, "the parser has commands"
    for name, sub in subparsers.choices.items():
        section = reference.split(f"## `fuzzyevo {name}`", 1)
        assert len(section) == 2, f"no section for {name}"
        body = section[1].split("\n## ", 1)[0]
        for action in sub._actions:
            for option in action.option_strings:
                if option in ("-h", "--help"):
                    continue
                assert f"`{option}" in body or f", {option}" in body, (name, option)


def test_the_commands_page_is_generated_not_written():
    page = (DOCS / "commands.md").read_text()
    assert _hook().MARKER in page
    assert "## `fuzzyevo" not in page, "the reference is generated at build time"


# Shell lines of the site that no test of README_PAGES (tests/e2e/test_readme.py) runs,
# and the test here that runs them.
RUN_HERE = {
    '.venv/bin/python -m pytest -m "not slow" -n 2': "test_the_fast_tier_selects_no_slow_test",
    '.venv/bin/pip install -e ".[docs]" && .venv/bin/mkdocs build --strict': (
        "test_the_site_builds_strictly (.ci/run installs the docs extra)"
    ),
}


# The site's reference pages (the README's reference moved to those of README_PAGES,
# whose lines tests/e2e/test_readme.py runs). The tutorial's lines are run by
# tests/e2e/test_tutorial.py; the study pages' lines are the studies' own commands (minutes
# to hours each): they are run outside CI, and what they made is committed with its
# digest beside them.
REFERENCE_PAGES = (
    "index.md",
    "quickstart.md",
    "concepts.md",
    "cli.md",
    "commands.md",
    "formats.md",
    "worlds.md",
    "extending.md",
    "experiments.md",
    "grammars.md",
    "gymnasium.md",
    "performance.md",
    "architecture.md",
    "development.md",
    "api.md",
)


def test_every_shell_line_of_the_site_is_run_by_a_test():
    tested = {line for name in README_PAGES for line in _shell_lines((REPO / name).read_text())}
    seen = 0
    for name in REFERENCE_PAGES:
        for line in _shell_lines((DOCS / name).read_text()):
            seen += 1
            assert line in tested or line in RUN_HERE, f"docs/{name}: {line!r} is run by no test"
    assert seen >= len(RUN_HERE)
    ci = (REPO / ".ci" / "run").read_text()
    assert '.venv/bin/pip install -e ".[docs]"' in ci and "mkdocs build --strict" in ci


def test_every_page_of_the_site_is_in_its_menu_or_reached_from_one():
    config = (REPO / "mkdocs.yml").read_text()
    for name in REFERENCE_PAGES:
        assert f": {name}" in config, name
    # the pages the README's reference moved to are pages of the menu too
    moved = {name.removeprefix("docs/") for name in README_PAGES if name.startswith("docs/")}
    assert moved <= set(REFERENCE_PAGES), moved - set(REFERENCE_PAGES)


@pytest.mark.slow
def test_the_fast_tier_selects_no_slow_test():
    """The quickstart's fast tier, collected (running it inside the suite would run the
    suite twice): it selects tests and leaves the slow ones out. One collection: its
    summary counts both (pytest's own -m is what keeps a marked test out)."""
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-m", "not slow"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    chosen = {line for line in result.stdout.splitlines() if "::" in line}
    summary = re.search(r"(\d+)/(\d+) tests collected \((\d+) deselected\)", result.stdout)
    assert summary, result.stdout[-500:]
    selected, total, deselected = map(int, summary.groups())
    assert selected == len(chosen) > 100 and total == selected + deselected
    assert deselected > 0, "some tests are marked slow"
    slow = [line for line in chosen if "test_the_main_job_runs_in_a_clean_copy" in line]
    assert not slow, slow


@pytest.mark.slow
def test_the_site_builds_strictly(tmp_path):
    pytest.importorskip("mkdocs", reason="the docs extra is not installed")
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
        env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert result.returncode == 0, result.stderr[-3000:]
    commands = (tmp_path / "commands" / "index.html").read_text()
    assert "fuzzyevo simulate" in commands and "--world-preset" in commands
    api = (tmp_path / "api" / "index.html").read_text()
    assert "Controller" in api
    # the command table's escaped pipes (GitHub needs them in code) read as pipes
    cli = (tmp_path / "cli" / "index.html").read_text()
    assert "--notation auto|paper|ponyge2" in cli and "\\|" not in cli
