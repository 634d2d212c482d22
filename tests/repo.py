"""Where things are, for every test wherever its file sits (tests/unit/<package>/,
tests/integration/, tests/e2e/): the repository's root and the tests' own folder
(their shared data, conftest.py, the pinned outputs)."""

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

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


def load_script(path: Path, name: str | None = None) -> ModuleType:
    """A script that is not a package module (a study, a docs hook), loaded from its
    path under ``name`` (its stem by default) and registered in ``sys.modules``, where
    its dataclasses look their module up."""
    spec = importlib.util.spec_from_file_location(name or path.stem, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module
