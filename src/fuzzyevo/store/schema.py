"""The results database's schema: its tables, its version, and the errors of a file
that cannot be used. The one place that says what a table holds; every module of this
package writes or reads through it, and nothing outside the package holds SQL
(``tests/unit/store/test_schema_owner.py``).

Tables: ``meta`` (application, schema version, and each experiment's protocol:
:mod:`fuzzyevo.store.protocols`), ``experiments``, ``runs`` (GE runs:
spec, status, timings, package version, folds, Best-of-Run), ``generations`` (per
generation statistics and the BoG ruleset), ``checkpoints`` (a run's state after its
last stored generation), ``sessions`` (each time a grid was run: wall time, workers,
machine), ``replays`` (the best Best-of-Run rulesets replayed in their test
environments, with the paths, for the report), ``initial_populations`` (each run's
generation 0 validated whole), ``baselines`` (controllers that are not evolved,
scored per seed with the runs' folds), ``rl_runs`` / ``rl_curves`` / ``rl_checkpoints``
(learner runs, their learning curves and their last checkpoint with the model's
bytes). How an older file becomes this version: :mod:`fuzzyevo.store.migrations`.

A row's ``train_fold``, ``validation_fold`` and ``test_fold`` are its seed's
(``fuzzyevo.experiment.folds.seed_folds``). A run that trains on 8 folds (its spec's
``ge.training_folds`` or ``rl.training_folds``) keeps the seed's own fold, one of the
eight, in ``train_fold``: the spec, not that column, says what it trained on, so no
column and no version changed when the parameter came.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

from fuzzyevo.errors import FuzzyevoError

APPLICATION = "fuzzyevo"
#: 6: a run's key and stored spec no longer carry how it was executed (the GE
#: parameter ``generations_per_task``); :mod:`fuzzyevo.store.migrations` re-keys older runs.
#: 7: the agent-steps of validation (and a learner's testing) episodes are counted apart
#: from training ones (``generations.validation_steps``, ``rl_curves.validation_steps``,
#: ``rl_runs.bor_test_steps``; NULL before 7).
SCHEMA_VERSION = 7

SCHEMA_V1 = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE experiments (
    id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, source TEXT, config TEXT NOT NULL,
    created REAL NOT NULL);
CREATE TABLE runs (
    id INTEGER PRIMARY KEY, experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    spec_key TEXT NOT NULL, task TEXT NOT NULL, dims INTEGER NOT NULL,
    controller TEXT NOT NULL, seed INTEGER NOT NULL, spec TEXT NOT NULL,
    train_fold INTEGER NOT NULL, validation_fold INTEGER NOT NULL, test_fold INTEGER NOT NULL,
    status TEXT NOT NULL DEFAULT 'pending', attempts INTEGER NOT NULL DEFAULT 0,
    started REAL, finished REAL, seconds REAL NOT NULL DEFAULT 0, package_version TEXT,
    bor_generation INTEGER, bor_validation REAL, bor_test REAL, bor_test_per_env TEXT,
    bor_phenotype TEXT, bor_ruleset TEXT, error TEXT,
    UNIQUE (experiment_id, spec_key));
CREATE TABLE generations (
    run_id INTEGER NOT NULL REFERENCES runs(id), generation INTEGER NOT NULL,
    best REAL NOT NULL, mean REAL NOT NULL, median REAL NOT NULL, distinct_share REAL NOT NULL,
    evaluations INTEGER NOT NULL, bog_training REAL NOT NULL, bog_validation REAL NOT NULL,
    bog_phenotype TEXT NOT NULL, bog_ruleset TEXT NOT NULL, bog_rules INTEGER NOT NULL,
    simulated_steps INTEGER NOT NULL,
    PRIMARY KEY (run_id, generation));
CREATE TABLE checkpoints (
    run_id INTEGER PRIMARY KEY REFERENCES runs(id), generation INTEGER NOT NULL,
    state TEXT NOT NULL);
"""

# Versions 2, 3, 4 and 5 added these tables (only tables): an older file is upgraded in
# place on opening, and keeps everything it holds.
ADDED_TABLES = """
CREATE TABLE IF NOT EXISTS sessions (
    id INTEGER PRIMARY KEY, experiment TEXT NOT NULL, started REAL NOT NULL,
    finished REAL, workers TEXT NOT NULL, runs_finished INTEGER NOT NULL DEFAULT 0,
    interrupted INTEGER NOT NULL DEFAULT 0, machine TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS replays (
    run_id INTEGER NOT NULL REFERENCES runs(id), environment INTEGER NOT NULL,
    outcome TEXT NOT NULL, steps INTEGER NOT NULL, fitness REAL NOT NULL,
    geometry TEXT NOT NULL, path TEXT NOT NULL,
    PRIMARY KEY (run_id, environment));
CREATE TABLE IF NOT EXISTS initial_populations (
    run_id INTEGER PRIMARY KEY REFERENCES runs(id), rulesets INTEGER NOT NULL,
    effective INTEGER NOT NULL, best_validation REAL NOT NULL);
CREATE TABLE IF NOT EXISTS baselines (
    experiment_id INTEGER NOT NULL REFERENCES experiments(id), task TEXT NOT NULL,
    dims INTEGER NOT NULL, kind TEXT NOT NULL, seed INTEGER NOT NULL,
    train_fold INTEGER NOT NULL, validation_fold INTEGER NOT NULL, test_fold INTEGER NOT NULL,
    description TEXT NOT NULL, training REAL NOT NULL, validation REAL NOT NULL,
    test REAL NOT NULL, test_per_env TEXT NOT NULL, test_goal_share REAL NOT NULL,
    PRIMARY KEY (experiment_id, task, dims, kind, seed));
CREATE TABLE IF NOT EXISTS rl_runs (
    id INTEGER PRIMARY KEY, experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    spec_key TEXT NOT NULL, task TEXT NOT NULL, dims INTEGER NOT NULL,
    algorithm TEXT NOT NULL, action TEXT NOT NULL, seed INTEGER NOT NULL, spec TEXT NOT NULL,
    train_fold INTEGER NOT NULL, validation_fold INTEGER NOT NULL, test_fold INTEGER NOT NULL,
    budget INTEGER NOT NULL,
    status TEXT NOT NULL DEFAULT 'pending', attempts INTEGER NOT NULL DEFAULT 0,
    started REAL, finished REAL, seconds REAL NOT NULL DEFAULT 0, package_version TEXT,
    versions TEXT, bor_evaluation INTEGER, bor_agent_steps INTEGER, bor_validation REAL,
    bor_validation_per_env TEXT, bor_test REAL, bor_test_per_env TEXT, bor_model BLOB,
    error TEXT,
    UNIQUE (experiment_id, spec_key));
CREATE TABLE IF NOT EXISTS rl_curves (
    run_id INTEGER NOT NULL REFERENCES rl_runs(id), evaluation INTEGER NOT NULL,
    agent_steps INTEGER NOT NULL, validation REAL NOT NULL, validation_per_env TEXT NOT NULL,
    training_return REAL, episodes INTEGER NOT NULL, seconds REAL NOT NULL,
    PRIMARY KEY (run_id, evaluation));
CREATE TABLE IF NOT EXISTS rl_checkpoints (
    run_id INTEGER PRIMARY KEY REFERENCES rl_runs(id), evaluation INTEGER NOT NULL,
    state TEXT NOT NULL, model BLOB NOT NULL, best_model BLOB NOT NULL, buffer BLOB);
"""
SCHEMA = SCHEMA_V1 + ADDED_TABLES

#: Columns a version added to a table an older version already had: (table, column,
#: its declaration). A new database gets them as a migrated one does, by ``ALTER TABLE
#: ADD COLUMN`` (:func:`fuzzyevo.store.migrations.add_missing_columns`): at the table's
#: end, so both have one column order. The ``CREATE`` statements above are each
#: table's first form.
ADDED_COLUMNS = (
    ("generations", "validation_steps", "INTEGER"),
    ("rl_runs", "bor_test_steps", "INTEGER"),
    ("rl_curves", "validation_steps", "INTEGER"),
)

TABLES = (
    "meta",
    "experiments",
    "runs",
    "generations",
    "checkpoints",
    "sessions",
    "replays",
    "initial_populations",
    "baselines",
    "rl_runs",
    "rl_curves",
    "rl_checkpoints",
)


def table_columns(db: sqlite3.Connection, table: str) -> list[str]:
    """``table``'s columns in order, as this file has them (none: no such table)."""
    return [row[1] for row in db.execute(f"PRAGMA table_info({table})")]


def statements(script: str) -> list[str]:
    """The statements of a schema script, one by one (``sqlite3`` runs one at a time
    inside a transaction)."""
    return [s for s in script.strip().split(";") if s.strip()]


class StoreError(FuzzyevoError):
    """The database cannot be used (not ours, another version, read-only, locked, full)."""


def explain(path: Path, error: sqlite3.Error) -> StoreError:
    """SQLite's error as one line that names the file and says what to do."""
    text = str(error)
    if "readonly" in text:
        return StoreError(f"{path}: the database is read-only")
    if "locked" in text or "busy" in text:
        return StoreError(f"{path}: the database is locked by another process")
    if "full" in text:
        return StoreError(
            f"{path}: the disk is full (the database is unchanged since its "
            "last commit; free space and run again to resume)"
        )
    if "not a database" in text or "malformed" in text:
        return StoreError(f"{path}: not a fuzzyevo results database ({text})")
    return StoreError(f"{path}: database error: {text}")
