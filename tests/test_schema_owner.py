"""One place knows the database schema: every piece of SQL in the package is in the
store (connection, writing, schema, upgrade) or in its queries module (the typed
reads of the replays and the report). This scans the sources, so a later change
cannot put SQL, or a cursor of its own, anywhere else."""

from __future__ import annotations

import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "fuzzyevo"

#: The modules allowed to hold SQL, relative to the package.
SCHEMA_MODULES = {"experiment/store.py", "experiment/queries.py"}

#: SQL's statement words (in capitals, as every statement here is written) and the
#: calls that run SQL or open a database.
SQL = re.compile(
    r"\b(SELECT|INSERT|UPDATE|CREATE|DELETE|DROP|ALTER|PRAGMA|REPLACE INTO)\b"
    r"|\.execute(many|script)?\(|sqlite3\.connect\("
)


def sql_lines(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8")
    return [
        f"{path.relative_to(PACKAGE).as_posix()}:{number}: {line.strip()}"
        for number, line in enumerate(text.splitlines(), 1)
        if SQL.search(line)
    ]


def test_sql_lives_only_in_the_schema_modules():
    sources = sorted(PACKAGE.rglob("*.py"))
    assert len(sources) > 40  # the scan sees the package
    elsewhere = [
        line
        for path in sources
        if path.relative_to(PACKAGE).as_posix() not in SCHEMA_MODULES
        for line in sql_lines(path)
    ]
    assert elsewhere == [], "SQL outside the schema modules:\n" + "\n".join(elsewhere)


def test_the_scan_finds_the_sql_of_the_schema_modules():
    # else the test above would pass by finding nothing anywhere
    for module in SCHEMA_MODULES:
        assert any("SELECT" in line for line in sql_lines(PACKAGE / module)), module
    assert any("INSERT" in line for line in sql_lines(PACKAGE / "experiment/store.py"))


def test_the_schema_modules_import_nothing_from_the_report():
    # the report reads through experiment/queries.py; the lower layer stays below it
    for path in sorted((PACKAGE / "experiment").rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        assert "fuzzyevo.report" not in text, path.name
