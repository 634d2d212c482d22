"""The results database: SQLite (standard library), one writer, crash-safe.

Tables: ``meta`` (application, schema version), ``experiments``, ``runs`` (spec,
status, timings, package version, folds, Best-of-Run), ``generations`` (per
generation statistics and the BoG ruleset), ``checkpoints`` (a run's state after its
last stored generation), ``sessions`` (each time a grid was run: wall time, workers,
machine), ``replays`` (the best Best-of-Run rulesets replayed in their test
environments, with the paths, for the report), ``initial_populations`` (each run's
generation 0 validated whole), ``baselines`` (controllers that are not evolved,
scored per seed with the runs' folds: :mod:`fuzzyevo.experiment.baselines`),
``rl_runs`` / ``rl_curves`` / ``rl_checkpoints`` (learner runs, their learning curves
and their last checkpoint with the model's bytes: :mod:`fuzzyevo.experiment.learners`). The
file is in WAL mode and every change is one transaction, so killing the process at
any moment loses at most the work that was not yet committed and never corrupts the
file; opening it again resumes.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import TYPE_CHECKING

from fuzzyevo import __version__
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.evolution import GenerationRecord, RunResult, RunState
from fuzzyevo.experiment.learners import RLRecord, RLResult, RLSpec, RLState
from fuzzyevo.experiment.parameters import RunSpec

if TYPE_CHECKING:  # baselines simulate; the store only stores their rows
    from fuzzyevo.experiment.baselines import BaselineResult

APPLICATION = "fuzzyevo"
SCHEMA_VERSION = 5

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


#: Columns that record what a result cost, or when, where and by what it was made,
#: not the result itself: they differ between executors, machines and sessions
#: (``simulated_steps`` depends on each worker's fitness cache). Every other column
#: of these tables is a pure function of the experiment's run specs, and
#: :func:`comparable_results` compares exactly those. ``meta`` and ``sessions`` are
#: all bookkeeping; ids are replaced by the experiment's name and the run's spec key.
COST_COLUMNS = {
    "experiments": frozenset({"id", "source", "created"}),
    "runs": frozenset(
        {"id", "experiment_id", "attempts", "started", "finished", "seconds", "package_version"}
    ),
    "generations": frozenset({"run_id", "simulated_steps"}),
    "checkpoints": frozenset({"run_id"}),
    "replays": frozenset({"run_id"}),
    "initial_populations": frozenset({"run_id"}),
    # last, so the digests of the tables before it read as they did before it existed
    "baselines": frozenset({"experiment_id"}),
    # learner runs; only when a database has some (:data:`ONLY_WHEN_FILLED`). The model
    # bytes are left out (a zip, with its own timestamps); the curve is the result.
    "rl_runs": frozenset(
        {
            "id",
            "experiment_id",
            "attempts",
            "started",
            "finished",
            "seconds",
            "package_version",
            "versions",
            "bor_model",
        }
    ),
    "rl_curves": frozenset({"run_id", "seconds"}),
}

#: Tables that count in :func:`results_digest` only when they hold rows, so that a
#: database without learner runs has the digests it had before they existed.
ONLY_WHEN_FILLED = frozenset({"rl_runs", "rl_curves"})


class StoreError(FuzzyevoError):
    """The database cannot be used (not ours, another version, read-only, locked, full)."""


def _explain(path: Path, error: sqlite3.Error) -> StoreError:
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


class Store:
    """A results database. Use as a context manager; every method commits or rolls back."""

    def __init__(self, path: str | Path, create: bool = True) -> None:
        self.path = Path(path)
        if self.path.is_dir():
            raise StoreError(f"{self.path}: is a directory, not a database file")
        exists = self.path.exists() and self.path.stat().st_size > 0
        if not exists and not create:
            raise StoreError(f"{self.path}: no such database")
        if not exists:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise StoreError(f"{self.path.parent}: cannot create ({error.strerror})") from None
        try:
            self.connection = sqlite3.connect(self.path, timeout=2.0, isolation_level=None)
            self.connection.execute("PRAGMA busy_timeout = 2000")
            self.wrote = False  # WAL is taken up at the first write (see close)
            if exists:
                self._check()
            else:
                self._create()
        except sqlite3.Error as error:
            if not exists and self.path.exists() and self.path.stat().st_size == 0:
                self.path.unlink(missing_ok=True)
            raise _explain(self.path, error) from None

    def _check(self) -> None:
        names = {
            r[0]
            for r in self.connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
        }
        if "meta" not in names:
            raise StoreError(
                f"{self.path}: not a fuzzyevo results database (written by another program)"
            )
        meta = dict(self.connection.execute("SELECT key, value FROM meta"))
        if meta.get("application") != APPLICATION:
            raise StoreError(
                f"{self.path}: not a fuzzyevo results database (written by another program)"
            )
        if meta.get("schema_version") in ("1", "2", "3", "4"):
            self._upgrade()
            return
        if meta.get("schema_version") != str(SCHEMA_VERSION):
            raise StoreError(
                f"{self.path}: written by a fuzzyevo with schema version "
                f"{meta.get('schema_version')}; this one reads {SCHEMA_VERSION}"
            )
        if not set(TABLES) <= names:
            raise StoreError(f"{self.path}: damaged fuzzyevo database (tables missing)")

    def _upgrade(self) -> None:
        with self.transaction() as db:
            for statement in ADDED_TABLES.strip().split(";"):
                if statement.strip():
                    db.execute(statement)
            db.execute(
                "UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),)
            )

    def _create(self) -> None:
        with self.transaction() as db:
            for statement in SCHEMA.strip().split(";"):
                if statement.strip():
                    db.execute(statement)
            db.executemany(
                "INSERT INTO meta VALUES (?, ?)",
                [
                    ("application", APPLICATION),
                    ("schema_version", str(SCHEMA_VERSION)),
                    ("created_by", f"fuzzyevo {__version__}"),
                ],
            )

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        try:
            if not self.wrote:
                self.connection.execute("PRAGMA journal_mode = WAL")
                self.wrote = True
            self.connection.execute("BEGIN IMMEDIATE")
            try:
                yield self.connection
                self.connection.execute("COMMIT")
            except BaseException:
                # SQLite has already rolled back after some errors (a full disk): a
                # second ROLLBACK would fail and hide the error that matters.
                if self.connection.in_transaction:
                    with suppress(sqlite3.Error):
                        self.connection.execute("ROLLBACK")
                raise
        except sqlite3.Error as error:
            raise _explain(self.path, error) from None

    def close(self) -> None:
        """Close; the last connection to close leaves the database one file again.

        A connection that writes puts the file in WAL mode (crash safety while a grid
        writes), which keeps ``-wal`` and ``-shm`` files beside the database, and a
        read-only reader later would make them again. So a writer checkpoints and
        returns the file to a rollback journal as it closes; while another connection
        is open that fails at once and the file stays in WAL mode for the last one.
        """
        if self.wrote:
            with suppress(sqlite3.Error):
                self.connection.execute("PRAGMA busy_timeout = 0")
                self.connection.execute("PRAGMA journal_mode = DELETE")
        self.connection.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ writing

    def register(
        self, name: str, source: str, config: dict, specs: list[RunSpec] | list[RunSpec | RLSpec]
    ) -> None:
        """Add the experiment and its runs (those already there are left as they are;
        learner runs go to ``rl_runs``)."""
        with self.transaction() as db:
            row = db.execute(
                "SELECT id, config FROM experiments WHERE name = ?", (name,)
            ).fetchone()
            if row is None:
                cursor = db.execute(
                    "INSERT INTO experiments (name, source, config, created) VALUES (?, ?, ?, ?)",
                    (name, source, json.dumps(config, sort_keys=True), time.time()),
                )
                experiment = cursor.lastrowid
            else:
                experiment = row[0]
            db.executemany(
                "INSERT OR IGNORE INTO runs (experiment_id, spec_key, task, dims, controller, "
                "seed, spec, train_fold, validation_fold, test_fold) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        experiment,
                        s.key(),
                        s.task,
                        s.dims,
                        s.controller,
                        s.seed,
                        json.dumps(s.as_dict(), sort_keys=True),
                        *s.folds,
                    )
                    for s in specs
                    if isinstance(s, RunSpec)
                ],
            )
            db.executemany(
                "INSERT OR IGNORE INTO rl_runs (experiment_id, spec_key, task, dims, algorithm, "
                "action, seed, spec, train_fold, validation_fold, test_fold, budget) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        experiment,
                        s.key(),
                        s.task,
                        s.dims,
                        s.algorithm,
                        s.action,
                        s.seed,
                        json.dumps(s.as_dict(), sort_keys=True),
                        *s.folds,
                        s.rl.budget,
                    )
                    for s in specs
                    if isinstance(s, RLSpec)
                ],
            )

    def finished_rulesets(self, name: str) -> dict[str, str]:
        """Spec key -> Best-of-Run ruleset text of the experiment's finished runs (what
        a block that reuses another block's primitives is resolved from)."""
        rows = self.connection.execute(
            "SELECT r.spec_key, r.bor_ruleset FROM runs r JOIN experiments e "
            "ON r.experiment_id = e.id WHERE e.name = ? AND r.status = 'done'",
            (name,),
        ).fetchall()
        return {key: text for key, text in rows}

    def pending(self, name: str) -> list[tuple[int, RunSpec, RunState | None]]:
        """Runs of the experiment not finished yet, with their checkpoints."""
        rows = self.connection.execute(
            "SELECT r.id, r.spec, c.state FROM runs r JOIN experiments e ON r.experiment_id = e.id "
            "LEFT JOIN checkpoints c ON c.run_id = r.id WHERE e.name = ? AND r.status != 'done' "
            "ORDER BY r.id",
            (name,),
        ).fetchall()
        return [
            (
                run_id,
                RunSpec.from_dict(json.loads(spec)),
                None if state is None else RunState.from_json(json.loads(state)),
            )
            for run_id, spec, state in rows
        ]

    def pending_learners(self, name: str) -> list[tuple[int, RLSpec, RLState | None]]:
        """Learner runs of the experiment not finished yet, with their checkpoints."""
        rows = self.connection.execute(
            "SELECT r.id, r.spec, c.state, c.model, c.best_model, c.buffer FROM rl_runs r "
            "JOIN experiments e ON r.experiment_id = e.id "
            "LEFT JOIN rl_checkpoints c ON c.run_id = r.id "
            "WHERE e.name = ? AND r.status != 'done' ORDER BY r.id",
            (name,),
        ).fetchall()
        return [
            (
                run_id,
                RLSpec.from_dict(json.loads(spec)),
                None
                if state is None
                else RLState.from_json(json.loads(state), model, best, buffer),
            )
            for run_id, spec, state, model, best, buffer in rows
        ]

    def save_learner_progress(
        self, run_id: int, state: RLState, records: list[RLRecord], seconds: float, versions: str
    ) -> None:
        """Learning-curve points and the checkpoint after them, in one transaction."""
        with self.transaction() as db:
            db.execute(
                "UPDATE rl_runs SET status = 'running', started = COALESCE(started, ?), "
                "seconds = seconds + ?, package_version = ?, versions = ? WHERE id = ?",
                (time.time(), seconds, __version__, versions, run_id),
            )
            db.executemany(
                "INSERT OR REPLACE INTO rl_curves VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        run_id,
                        r.evaluation,
                        r.agent_steps,
                        r.validation,
                        json.dumps(list(r.validation_per_env)),
                        r.training_return,
                        r.episodes,
                        r.seconds,
                    )
                    for r in records
                ],
            )
            db.execute(
                "INSERT OR REPLACE INTO rl_checkpoints VALUES (?, ?, ?, ?, ?, ?)",
                (
                    run_id,
                    state.evaluations,
                    json.dumps(state.to_json()),
                    state.model,
                    state.best_model,
                    state.buffer,
                ),
            )

    def save_learner_result(self, run_id: int, result: RLResult) -> None:
        with self.transaction() as db:
            db.execute(
                "UPDATE rl_runs SET status = 'done', finished = ?, error = NULL, "
                "bor_evaluation = ?, bor_agent_steps = ?, bor_validation = ?, "
                "bor_validation_per_env = ?, bor_test = ?, bor_test_per_env = ?, bor_model = ? "
                "WHERE id = ?",
                (
                    time.time(),
                    result.bor_evaluation,
                    result.bor_agent_steps,
                    result.bor_validation,
                    json.dumps(list(result.bor_validation_per_env)),
                    result.bor_test,
                    json.dumps(list(result.bor_test_per_env)),
                    result.bor_model,
                    run_id,
                ),
            )
            db.execute("DELETE FROM rl_checkpoints WHERE run_id = ?", (run_id,))

    def save_progress(
        self, run_id: int, state: RunState, records: list[GenerationRecord], seconds: float
    ) -> None:
        """Generations and the checkpoint after them, in one transaction."""
        with self.transaction() as db:
            db.execute(
                "UPDATE runs SET status = 'running', started = COALESCE(started, ?), "
                "seconds = seconds + ?, package_version = ? WHERE id = ?",
                (time.time(), seconds, __version__, run_id),
            )
            db.executemany(
                "INSERT OR REPLACE INTO generations VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        run_id,
                        r.generation,
                        r.best,
                        r.mean,
                        r.median,
                        r.distinct,
                        r.evaluations,
                        r.bog_training,
                        r.bog_validation,
                        r.bog_phenotype,
                        r.bog_ruleset,
                        r.bog_rules,
                        r.simulated_steps,
                    )
                    for r in records
                ],
            )
            db.execute(
                "INSERT OR REPLACE INTO checkpoints VALUES (?, ?, ?)",
                (run_id, state.generation, json.dumps(state.to_json())),
            )

    def save_result(self, run_id: int, result: RunResult, seconds: float) -> None:
        with self.transaction() as db:
            db.execute(
                "UPDATE runs SET status = 'done', finished = ?, seconds = seconds + ?, "
                "package_version = ?, error = NULL, bor_generation = ?, bor_validation = ?, "
                "bor_test = ?, "
                "bor_test_per_env = ?, bor_phenotype = ?, bor_ruleset = ? WHERE id = ?",
                (
                    time.time(),
                    seconds,
                    __version__,
                    result.bor_generation,
                    result.bor_validation,
                    result.bor_test,
                    json.dumps(result.bor_test_per_environment),
                    result.bor_phenotype,
                    result.bor_ruleset,
                    run_id,
                ),
            )
            db.execute("DELETE FROM checkpoints WHERE run_id = ?", (run_id,))

    def mark_failed(self, run_id: int, message: str, learner: bool = False) -> None:
        """The run's task raised: keep its checkpoint, record why; a new start retries it
        (``learner``: a learner run's id)."""
        with self.transaction() as db:
            db.execute(
                f"UPDATE {'rl_runs' if learner else 'runs'} SET status = 'failed', error = ? "
                "WHERE id = ?",
                (message, run_id),
            )

    def open_session(self, experiment: str, workers: str, machine: dict) -> int:
        """Record that a grid starts now; :meth:`update_session` keeps its end current."""
        with self.transaction() as db:
            cursor = db.execute(
                "INSERT INTO sessions (experiment, started, workers, machine) VALUES (?, ?, ?, ?)",
                (experiment, time.time(), workers, json.dumps(machine, sort_keys=True)),
            )
            assert cursor.lastrowid is not None  # set by the INSERT
            return cursor.lastrowid

    def update_session(self, session: int, runs_finished: int, interrupted: bool = False) -> None:
        # Kept current as runs finish, so a session that was killed still says how far it got.
        with self.transaction() as db:
            db.execute(
                "UPDATE sessions SET finished = ?, runs_finished = ?, interrupted = ? WHERE id = ?",
                (time.time(), runs_finished, int(interrupted), session),
            )

    def save_replays(self, rows: list[tuple]) -> None:
        """``(run_id, environment, outcome, steps, fitness, geometry, path)`` rows."""
        with self.transaction() as db:
            db.executemany("INSERT OR REPLACE INTO replays VALUES (?, ?, ?, ?, ?, ?, ?)", rows)

    def save_survey(self, run_id: int, rulesets: int, effective: int, best: float) -> None:
        with self.transaction() as db:
            db.execute(
                "INSERT OR REPLACE INTO initial_populations VALUES (?, ?, ?, ?)",
                (run_id, rulesets, effective, best),
            )

    def keep_replays(self, experiment: str, run_ids: set[int]) -> None:
        """Drop the experiment's replays of runs no longer their configuration's best."""
        with self.transaction() as db:
            replayed = db.execute(
                "SELECT DISTINCT p.run_id FROM replays p JOIN runs r ON p.run_id = r.id "
                "JOIN experiments e ON r.experiment_id = e.id WHERE e.name = ?",
                (experiment,),
            )
            stale = [(r,) for (r,) in replayed if r not in run_ids]
            db.executemany("DELETE FROM replays WHERE run_id = ?", stale)

    def replace_baselines(
        self, experiment: str, task: str, dims: int, rows: Iterable[BaselineResult]
    ) -> None:
        """The baselines of the experiment's (task, dims) become ``rows``, in one
        transaction (none: the configuration has none)."""
        with self.transaction() as db:
            (experiment_id,) = db.execute(
                "SELECT id FROM experiments WHERE name = ?", (experiment,)
            ).fetchone()
            db.execute(
                "DELETE FROM baselines WHERE experiment_id = ? AND task = ? AND dims = ?",
                (experiment_id, task, dims),
            )
            db.executemany(
                "INSERT INTO baselines VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        experiment_id,
                        b.task,
                        b.dims,
                        b.kind,
                        b.seed,
                        *b.folds,
                        b.description,
                        b.training,
                        b.validation,
                        b.test,
                        json.dumps(list(b.test_per_environment)),
                        b.test_goal_share,
                    )
                    for b in rows
                ],
            )

    def count_attempt(self, run_id: int, learner: bool = False) -> None:
        with self.transaction() as db:
            db.execute(
                f"UPDATE {'rl_runs' if learner else 'runs'} SET attempts = attempts + 1 "
                "WHERE id = ?",
                (run_id,),
            )

    # ------------------------------------------------------------ reading

    def run_history(
        self, experiment: str, spec: RunSpec
    ) -> tuple[list[GenerationRecord], RunResult | None]:
        """A run's stored generations, and its result once it is finished."""
        rows = self.rows(
            "SELECT g.generation, g.best, g.mean, g.median, g.distinct_share, g.evaluations, "
            "g.bog_training, g.bog_validation, g.bog_phenotype, g.bog_ruleset, g.bog_rules, "
            "g.simulated_steps FROM generations g JOIN runs r ON r.id = g.run_id "
            "JOIN experiments e ON e.id = r.experiment_id WHERE e.name = ? AND r.spec_key = ? "
            "ORDER BY g.generation",
            (experiment, spec.key()),
        )
        records = [GenerationRecord(*row) for row in rows]
        done = self.rows(
            "SELECT r.bor_generation, r.bor_validation, r.bor_test, r.bor_test_per_env, "
            "r.bor_phenotype, r.bor_ruleset FROM runs r JOIN experiments e "
            "ON e.id = r.experiment_id WHERE e.name = ? AND r.spec_key = ? AND r.status = 'done'",
            (experiment, spec.key()),
        )
        if not done:
            return records, None
        generation, validation, test, per_env, phenotype, ruleset = done[0]
        result = RunResult(
            generation, validation, test, tuple(json.loads(per_env)), phenotype, ruleset
        )
        return records, result

    def specs_by_configuration(self, experiment: str) -> dict[tuple[str, int], list[RunSpec]]:
        """The specs of every run of the experiment (finished or not), by (task, dims)."""
        grouped: dict[tuple[str, int], list[RunSpec]] = {}
        for (spec,) in self.rows(
            "SELECT r.spec FROM runs r JOIN experiments e ON r.experiment_id = e.id "
            "WHERE e.name = ? ORDER BY r.id",
            (experiment,),
        ):
            run = RunSpec.from_dict(json.loads(spec))
            grouped.setdefault((run.task, run.dims), []).append(run)
        return grouped

    def baseline_keys(self, experiment: str) -> set[tuple[str, int, str, int]]:
        """(task, dims, kind, seed) of every baseline stored for the experiment."""
        rows = self.rows(
            "SELECT b.task, b.dims, b.kind, b.seed FROM baselines b "
            "JOIN experiments e ON b.experiment_id = e.id WHERE e.name = ?",
            (experiment,),
        )
        return {(task, dims, kind, seed) for task, dims, kind, seed in rows}

    def rows(self, sql: str, parameters: tuple = ()) -> list[tuple]:
        try:
            return self.connection.execute(sql, parameters).fetchall()
        except sqlite3.Error as error:
            raise _explain(self.path, error) from None

    def export_csv(self, directory: str | Path) -> list[Path]:
        """Every table as ``DIR/<table>.csv`` (each written whole, then renamed), but the
        bytes of learner models (the Best-of-Run's, the checkpoints'): they are no text."""
        import csv

        directory = Path(directory)
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise StoreError(f"{directory}: cannot create ({error.strerror})") from None
        written = []
        for table in TABLES:
            if table == "rl_checkpoints":
                continue
            columns = "*"
            if table == "rl_runs":
                names = [r[1] for r in self.connection.execute("PRAGMA table_info(rl_runs)")]
                columns = ", ".join(n for n in names if n != "bor_model")
            cursor = self.connection.execute(f"SELECT {columns} FROM {table}")
            header = [d[0] for d in cursor.description]
            target = directory / f"{table}.csv"
            temporary = directory / f".{table}.csv.tmp"
            try:
                with temporary.open("w", newline="", encoding="utf-8") as handle:
                    writer = csv.writer(handle)
                    writer.writerow(header)
                    writer.writerows(cursor)
                temporary.replace(target)
            except OSError as error:
                temporary.unlink(missing_ok=True)
                raise StoreError(f"{target}: cannot write ({error.strerror})") from None
            written.append(target)
        return written


def comparable_results(path: str | Path) -> dict[str, list[tuple]]:
    """Every result a database holds, table by table, without the :data:`COST_COLUMNS`,
    keyed by experiment name and run spec key and sorted: equal for two databases of
    the same experiments made by any executor, on any machine, in any order."""
    import sqlite3 as _sqlite3

    connection = _sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        tables: dict[str, list[tuple]] = {}
        for table, cost in COST_COLUMNS.items():
            columns = [
                row[1]
                for row in connection.execute(f"PRAGMA table_info({table})")
                if row[1] not in cost
            ]
            if not columns:  # a table an older version did not have: it holds nothing
                if table not in ONLY_WHEN_FILLED:
                    tables[table] = []
                continue
            if table == "experiments":
                sql = f"SELECT {', '.join(columns)} FROM experiments"
            elif table in ("runs", "baselines", "rl_runs"):
                chosen = ", ".join(f"r.{c}" for c in columns)
                sql = (
                    f"SELECT e.name, {chosen} FROM {table} r "
                    "JOIN experiments e ON e.id = r.experiment_id"
                )
            else:
                chosen = ", ".join(f"t.{c}" for c in columns)
                owner = "rl_runs" if table.startswith("rl_") else "runs"
                sql = (
                    f"SELECT e.name, r.spec_key, {chosen} FROM {table} t JOIN {owner} r "
                    "ON r.id = t.run_id JOIN experiments e ON e.id = r.experiment_id"
                )
            rows = sorted(connection.execute(sql).fetchall(), key=repr)
            if rows or table not in ONLY_WHEN_FILLED:
                tables[table] = rows
        return tables
    except _sqlite3.Error as error:
        raise _explain(Path(path), error) from None
    finally:
        connection.close()


def results_digest(path: str | Path) -> dict[str, str]:
    """SHA-256 of each table's :func:`comparable_results` (floats written exactly), and
    of them all under ``"all"``: two databases hold the same results when these agree."""
    import hashlib

    digests: dict[str, str] = {}
    everything = hashlib.sha256()
    for table, rows in comparable_results(path).items():
        text = json.dumps(rows, separators=(",", ":")).encode()
        digests[table] = hashlib.sha256(text).hexdigest()
        everything.update(digests[table].encode())
    digests["all"] = everything.hexdigest()
    return digests
