"""The layers of docs/architecture.md, read from the source: which folder of the
package imports which (module level or inside a function; hints under TYPE_CHECKING
are not arrows), that the world layer draws nothing, that the report opens no database
itself, and that nothing in the package reaches the studies."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from repo import REPO

PACKAGE = REPO / "src" / "fuzzyevo"
STUDIES = REPO / "studies"

FOUNDATION = {"errors", "jit", "registry"}
#: What each layer (a folder, or a top-level module) may import of the package, as
#: docs/architecture.md draws it. Everything may import the foundation.
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "jit": set(),
    "registry": set(),
    "fuzzy": set(),
    "ge": set(),
    "world": {"fuzzy"},
    "behaviors": {"fuzzy", "ge", "world"},
    "store": set(),
    "experiment": {"fuzzy", "ge", "world", "behaviors", "store"},
    "viz": {"fuzzy", "world"},
    "report": {"fuzzy", "world", "behaviors", "experiment", "store", "viz"},
    "envs": {"fuzzy", "world", "behaviors", "experiment", "viz"},
    "rl": {"fuzzy", "world", "behaviors", "experiment", "store", "envs"},
    "bench_sketch": set(),
    "bench": {"fuzzy", "ge", "world", "behaviors", "experiment", "store", "bench_sketch"},
    "bench_breakdown": {"fuzzy", "world", "bench"},
    "demo": {"fuzzy", "ge", "behaviors"},
    "reproduce": {"world", "experiment", "store", "report"},
    "commands": {
        *("fuzzy", "ge", "world", "behaviors", "experiment", "store", "viz", "report", "envs"),
        "rl",
        *("bench", "bench_breakdown", "demo", "reproduce"),
    },
    "cli": {"commands", "world", "rl"},
    "__init__": set(),
    "__main__": {"cli"},
}
#: Arrows allowed only inside a function (loaded when used, not when imported).
LAZY_ONLY = {("envs", "viz")}  # a gymnasium frame (render_mode="rgb_array") draws


def _layer(path: Path) -> str:
    parts = path.relative_to(PACKAGE).parts
    return parts[0] if len(parts) > 1 else path.stem


def _imports(tree: ast.Module) -> list[tuple[str, bool]]:
    """Every imported module's dotted name, and whether the import is in a function;
    the bodies of ``if TYPE_CHECKING:`` are left out."""
    found: list[tuple[str, bool]] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for other in child.orelse:
                    visit(other, in_function)
                continue
            if isinstance(child, ast.Import):
                found.extend((alias.name, in_function) for alias in child.names)
            elif isinstance(child, ast.ImportFrom) and child.module and child.level == 0:
                found.append((child.module, in_function))
            inner = isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
            visit(child, in_function or inner)

    visit(tree, False)
    return found


def _modules(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts)


def _all_imports() -> list[tuple[Path, str, bool]]:
    return [
        (path, name, lazy)
        for path in _modules(PACKAGE)
        for name, lazy in _imports(ast.parse(path.read_text(), str(path)))
    ]


def test_every_layer_imports_only_the_layers_below_it():
    wrong = []
    for path, name, lazy in _all_imports():
        if not name.startswith("fuzzyevo."):
            continue
        source, target = _layer(path), name.split(".")[1]
        if target == source or target in FOUNDATION:
            continue
        allowed = target in ALLOWED[source] and (lazy or (source, target) not in LAZY_ONLY)
        if not allowed:
            wrong.append(f"{path.relative_to(PACKAGE)}: {name}" + (" (lazy)" if lazy else ""))
    assert wrong == []


def test_the_layer_table_names_every_folder():
    layers = {_layer(p) for p in _modules(PACKAGE)}
    assert layers == set(ALLOWED)


@pytest.mark.parametrize(
    ("layer", "forbidden"),
    [
        ("world", "matplotlib"),  # pictures are viz's
        ("report", "sqlite3"),  # the report reads through the store's queries
    ],
)
def test_a_layer_never_imports(layer, forbidden):
    hits = [
        f"{path.relative_to(PACKAGE)}: {name}"
        for path, name, _ in _all_imports()
        if _layer(path) == layer and name.split(".")[0] == forbidden
    ]
    assert hits == []


def test_nothing_in_the_package_imports_a_study():
    studies = {p.name for p in STUDIES.iterdir() if (p / "__init__.py").exists()}
    assert "generalization" in studies
    hits = [
        f"{path.relative_to(PACKAGE)}: {name}"
        for path, name, _ in _all_imports()
        if name.split(".")[0] in studies
    ]
    assert hits == []


def test_the_checks_see_lazy_and_hinted_imports():
    """The scanner itself: a function's import is lazy, a TYPE_CHECKING one is no arrow."""
    tree = ast.parse(
        "import a\nfrom typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import b\n"
        "def f():\n    from c import d\n"
    )
    assert _imports(tree) == [("a", False), ("typing", False), ("c", True)]
