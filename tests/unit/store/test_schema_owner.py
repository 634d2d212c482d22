"""One place knows the database schema: every piece of SQL in the package is in the
store (connection, writing, schema, upgrade) or in its queries module (the typed
reads of the CLI, the replays, the baselines and the report). This scans the
sources, so a later change cannot put SQL, a call that runs it, or a connection of
its own anywhere else; and it scans planted sources, to show that it would fail."""

from __future__ import annotations

import ast
import re
from pathlib import Path

from repo import REPO

PACKAGE = REPO / "src" / "fuzzyevo"

#: The package allowed to hold SQL, relative to the package: the store.
SCHEMA_PACKAGE = "store/"
#: Its modules that hold SQL and import sqlite3 (the scan must find both in each).
SCHEMA_MODULES = {"store/schema.py", "store/database.py", "store/queries.py", "store/export.py",
                  "store/protocols.py"}  # fmt: skip
#: Its modules that hold SQL and run it through a connection given to them.
SQL_MODULES = {"store/migrations.py", "store/ge_runs.py", "store/learner_runs.py",
               "store/runs.py", "store/artifacts.py"}  # fmt: skip

#: SQL's statement words in capitals (as every statement here is written), anywhere in
#: a line, comments included.
SQL_WORDS = re.compile(r"\b(SELECT|INSERT|UPDATE|CREATE|DELETE|DROP|ALTER|PRAGMA|REPLACE INTO)\b")

#: A string that starts as an SQL statement does, in any case.
SQL_TEXT = re.compile(
    r"\s*(select\b.*\bfrom\b|insert\b.*\binto\b|update\s+\w+\s+set\b|delete\s+from\b"
    r"|(create|drop|alter)\s+(table|index|view|trigger)\b|pragma\s+\w+|replace\s+into\b"
    r"|with\s+\w+\s+as\s*\()",
    re.IGNORECASE | re.DOTALL,
)

#: Methods that run SQL: sqlite3's, and ``Store.rows`` (the store's raw read, for
#: queries.py and the tests).
SQL_CALLS = {"execute", "executemany", "executescript", "rows", "cursor", "connect"}


def _strings(node: ast.AST) -> list[str]:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.JoinedStr):  # an f-string: its text before the first field
        first = node.values[0] if node.values else None
        if isinstance(first, ast.Constant) and isinstance(first.value, str):
            return [first.value]
    return []


def violations(text: str, name: str) -> list[str]:
    """Every line of ``text`` (module ``name``) that holds SQL, runs it or imports sqlite3."""
    found: dict[int, str] = {}
    lines = text.splitlines()
    for number, line in enumerate(lines, 1):
        if SQL_WORDS.search(line):
            found[number] = "SQL"
    for node in ast.walk(ast.parse(text, name)):
        line = getattr(node, "lineno", 0)
        if _imports_sqlite3(node):
            found[line] = "imports sqlite3"
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in SQL_CALLS
            and not (node.func.attr == "connect" and not _is_sqlite3(node.func.value))
        ):
            found[line] = f"calls .{node.func.attr}()"
        elif any(SQL_TEXT.match(s) for s in _strings(node)):
            found[line] = "SQL text"
    return [
        f"{name}:{number}: {why}: {lines[number - 1].strip()}"
        for number, why in sorted(found.items())
    ]


def _imports_sqlite3(node: ast.AST) -> bool:
    if isinstance(node, ast.Import):
        return any(alias.name == "sqlite3" for alias in node.names)
    return isinstance(node, ast.ImportFrom) and node.module == "sqlite3"


def _is_sqlite3(node: ast.AST) -> bool:
    return isinstance(node, ast.Name) and node.id == "sqlite3"


def package_violations(package: Path) -> list[str]:
    found = []
    for path in sorted(package.rglob("*.py")):
        name = path.relative_to(package).as_posix()
        if not name.startswith(SCHEMA_PACKAGE):
            found += violations(path.read_text(encoding="utf-8"), name)
    return found


def test_sql_lives_only_in_the_schema_modules():
    sources = sorted(PACKAGE.rglob("*.py"))
    assert len(sources) > 40  # the scan sees the package
    names = {path.relative_to(PACKAGE).as_posix() for path in sources}
    # the readers the schema module serves are among the scanned
    assert {"cli.py", "experiment/replay.py", "experiment/baselines.py", "report/data.py"} <= names
    assert names >= SCHEMA_MODULES | SQL_MODULES
    elsewhere = package_violations(PACKAGE)
    assert elsewhere == [], "SQL outside the schema modules:\n" + "\n".join(elsewhere)


def test_the_scan_finds_the_sql_of_the_schema_modules():
    # else the test above would pass by finding nothing anywhere
    for module in SCHEMA_MODULES | SQL_MODULES:
        text = (PACKAGE / module).read_text(encoding="utf-8")
        assert any("SQL" in line for line in violations(text, module)), module
        if module in SCHEMA_MODULES:
            assert any("imports sqlite3" in line for line in violations(text, module)), module
    runs = (PACKAGE / "store/ge_runs.py").read_text(encoding="utf-8")
    assert any("INSERT" in line for line in violations(runs, "ge_runs.py"))


PLANTED = {
    "import sqlite3": "imports sqlite3",
    "from sqlite3 import connect": "imports sqlite3",
    "db = sqlite3.connect(path)": "calls .connect()",
    "rows = store.rows(query)": "calls .rows()",
    "connection.execute(query)": "calls .execute()",
    "q = 'select bor_test from runs where id = ?'": "SQL text",
    "q = f'delete from {table} where run_id = ?'": "SQL text",
    "q = ('update runs '\n     'set status = 1')": "SQL text",
    "# reads SELECT bor_test": "SQL",
}


def test_the_scan_fails_on_sql_planted_in_a_module():
    for source, why in PLANTED.items():
        (found,) = violations(source, "planted.py")
        assert why in found, source
    # words that only look like SQL are not flagged
    for clean in ("x = 'selection of the runs'", "ok = data.select(task, dims, c)",
                  "'''Select a run; update its row.'''", "loop.connect_to(host)"):  # fmt: skip
        assert violations(clean, "clean.py") == [], clean


def test_a_planted_reader_fails_the_package_scan(tmp_path):
    # a copy of the layout with SQL in the schema modules (allowed) and in a reader
    (tmp_path / "store").mkdir()
    (tmp_path / "report").mkdir()
    (tmp_path / "store" / "schema.py").write_text("import sqlite3\nQ = 'SELECT 1'\n")
    (tmp_path / "store" / "queries.py").write_text("Q = 'select id from runs'\n")
    (tmp_path / "report" / "data.py").write_text("def f(store):\n    return store.rows('x')\n")
    (found,) = package_violations(tmp_path)
    assert found == "report/data.py:2: calls .rows(): return store.rows('x')"


def test_the_schema_modules_import_nothing_from_the_report():
    # the report reads through store/queries.py; the store stays below the report and
    # below the experiment layer that writes it (specs come in as plain objects)
    for path in sorted((PACKAGE / "store").rglob("*.py")):
        imported = _imported(path.read_text(encoding="utf-8"))
        assert not {m for m in imported if m.startswith("fuzzyevo.report")}, path.name
        assert not {m for m in imported if m.startswith("fuzzyevo.experiment")}, path.name
    for path in sorted((PACKAGE / "experiment").rglob("*.py")):
        assert "fuzzyevo.report" not in path.read_text(encoding="utf-8"), path.name


def _imported(text: str) -> set[str]:
    """The modules a source imports (at any depth, under TYPE_CHECKING too)."""
    found = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
    return found


def test_the_import_scan_sees_an_import_of_the_experiment_layer():
    assert "fuzzyevo.experiment.parameters" in _imported(
        "if True:\n    from fuzzyevo.experiment.parameters import RunSpec\n"
    )
