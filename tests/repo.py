"""Where things are, for every test wherever its file sits (tests/unit/<package>/,
tests/integration/, tests/e2e/): the repository's root and the tests' own folder
(their shared data, conftest.py, the pinned outputs)."""

from pathlib import Path

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent

#: The README and the site's pages its reference sections moved to (issue 25): every
#: shell line, inline command, command-table row and code block of these is run or
#: checked by tests/e2e/test_readme.py, as when they were one page.
README_PAGES = (
    "README.md",
    "docs/cli.md",
    "docs/formats.md",
    "docs/worlds.md",
    "docs/extending.md",
    "docs/experiments.md",
    "docs/grammars.md",
    "docs/gymnasium.md",
    "docs/performance.md",
    "docs/development.md",
    "docs/api.md",
)
