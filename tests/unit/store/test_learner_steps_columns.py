"""Schema 7: validation (and a learner's testing) agent-steps, counted apart from
training ones (issue 24). A version-6 database, which has no such columns, is read as it is
(the counts are None: not recorded, never guessed) and migrated in place when opened
for writing (the columns added, NULL for the old rows)."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from fuzzyevo.store import SCHEMA_VERSION, Store, queries
from fuzzyevo.store.schema import ADDED_COLUMNS


def _version_6(path: Path) -> None:
    """A database as fuzzyevo with schema 6 made it: one learner run, one curve point."""
    with Store(path):
        pass
    with sqlite3.connect(path) as db:
        for table, column, _ in ADDED_COLUMNS:
            db.execute(f"ALTER TABLE {table} DROP COLUMN {column}")
        db.execute("UPDATE meta SET value = '6' WHERE key = 'schema_version'")
        db.execute("INSERT INTO experiments VALUES (1, 'old', NULL, '{}', 0)")
        db.execute(
            "INSERT INTO rl_runs (id, experiment_id, spec_key, task, dims, algorithm, action, "
            "seed, spec, train_fold, validation_fold, test_fold, budget, status, bor_test) "
            "VALUES (1, 1, 'k', 'ca-gs-ra', 2, 'ppo', 'motor', 0, '{}', 0, 1, 2, 10, 'done', 5)"
        )
        db.execute("INSERT INTO rl_curves VALUES (1, 0, 0, 12.5, '[12.5]', NULL, 0, 0.1)")


def _columns(path: Path, table: str) -> list[str]:
    with sqlite3.connect(path) as db:
        return [row[1] for row in db.execute(f"PRAGMA table_info({table})")]


def test_a_version_6_database_is_read_without_the_counts_and_left_as_it_was(tmp_path):
    path = tmp_path / "old.db"
    _version_6(path)
    before = path.read_bytes()
    db = queries.connect_read_only(path)
    try:
        (point,) = queries.learner_curves(db, (1,))
        (run,) = queries.learner_runs(db, (1,))
    finally:
        db.close()
    assert point.validation == 12.5 and point.validation_steps is None
    assert run.bor_test == 5 and run.bor_test_steps is None
    assert path.read_bytes() == before


def test_opening_a_version_6_database_adds_the_columns_empty(tmp_path):
    path = tmp_path / "old.db"
    _version_6(path)
    assert "validation_steps" not in _columns(path, "rl_curves")
    with Store(path):
        pass
    assert _columns(path, "rl_curves")[-1] == "validation_steps"
    assert _columns(path, "rl_runs")[-1] == "bor_test_steps"
    assert _columns(path, "generations")[-1] == "validation_steps"
    with sqlite3.connect(path) as db:
        version = db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        steps = db.execute("SELECT validation_steps FROM rl_curves").fetchall()
    assert version == (str(SCHEMA_VERSION),) and steps == [(None,)]
    # a new database has the same columns, in the same order, as a migrated one
    with Store(tmp_path / "new.db"):
        pass
    for table in ("rl_curves", "rl_runs", "generations"):
        assert _columns(path, table) == _columns(tmp_path / "new.db", table)
