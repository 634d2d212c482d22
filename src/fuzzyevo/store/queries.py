"""Typed reads of the results database.

The store's schema module owns the tables and columns (and its migrations how an older
file is upgraded); this module holds the reads that the replays and the report make, so
that no SQL lives anywhere else. Each function returns rows as named tuples whose
fields are the columns it selects, in order.

Two kinds of reader use it:

* the replays and the survey, through an open :class:`~fuzzyevo.store.Store`
  (which may write);
* the report, through :func:`connect_read_only`: a connection that SQLite opens with
  ``mode=ro``, so it never changes the file and works on a read-only one. An older
  database may lack the tables added after version 1: the report's reads of those
  tables (:func:`surveys`, :func:`replays`, :func:`sessions`, :func:`baselines`)
  return no rows for it. These functions raise :data:`DatabaseError` (SQLite's own
  error) for the caller to explain; :data:`Connection` is the type of the connection,
  so that no reader needs :mod:`sqlite3` itself.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from fuzzyevo.store.migrations import stored_identity
from fuzzyevo.store.schema import SCHEMA_VERSION, table_columns

if TYPE_CHECKING:  # the store imports nothing from here; this is only for the hints
    from fuzzyevo.store import Store

#: What a read-only connection is, and what its reads raise: SQLite's, named here so a
#: reader holds and explains them without importing :mod:`sqlite3` (only the store and
#: this module do: ``tests/unit/store/test_schema_owner.py``).
Connection = sqlite3.Connection
DatabaseError = sqlite3.Error

#: Every schema version a read-only reader understands: the current one and the older
#: ones, whose missing tables read as empty.
READABLE_VERSIONS = tuple(str(version) for version in range(1, SCHEMA_VERSION + 1))


# ------------------------------------------------------------ rows


class ExperimentRow(NamedTuple):
    id: int
    name: str
    config: str  # JSON


class RunRow(NamedTuple):
    """A run as the report reads it (finished or not)."""

    id: int
    experiment_id: int
    task: str
    dims: int
    controller: str
    seed: int
    train_fold: int
    validation_fold: int
    test_fold: int
    seconds: float
    bor_generation: int | None
    bor_validation: float | None
    bor_test: float | None
    bor_test_per_env: str | None  # JSON list
    bor_ruleset: str | None
    status: str
    spec: str  # JSON


class CurvePoint(NamedTuple):
    """One generation of a run's Best-of-Generation curve."""

    run_id: int
    bog_training: float
    bog_validation: float
    simulated_steps: int  # training and the BoG's validation episodes together
    validation_steps: int | None  # of which validation (None before schema 7)


class SurveyRow(NamedTuple):
    """A run's generation 0, validated whole."""

    run_id: int
    best_validation: float
    effective: int
    rulesets: int


class ReplayRow(NamedTuple):
    run_id: int
    environment: int
    outcome: str
    steps: int
    fitness: float
    geometry: str  # JSON
    path: str  # JSON list of [x, y, heading]


class SessionRow(NamedTuple):
    experiment: str
    started: float
    finished: float | None
    workers: str
    runs_finished: int
    interrupted: int
    machine: str  # JSON


class BaselineRow(NamedTuple):
    task: str
    dims: int
    kind: str
    seed: int
    train_fold: int
    validation_fold: int
    test_fold: int
    description: str
    training: float
    validation: float
    test: float
    test_goal_share: float
    test_per_env: str  # JSON list
    experiment_id: int = 0  # the experiment whose runs' folds and world it pairs with


class FinishedRun(NamedTuple):
    """A finished run, for choosing the one to replay."""

    id: int
    task: str
    dims: int
    controller: str
    spec: str  # JSON
    bor_test: float


class RunSpecRow(NamedTuple):
    id: int
    spec: str  # JSON


# ------------------------------------------------------------ the report (read-only)


def connect_read_only(path: Path) -> sqlite3.Connection:
    """A connection that cannot write: SQLite's ``mode=ro``."""
    return sqlite3.connect(f"file:{path}?mode=ro", uri=True)


def meta(db: sqlite3.Connection) -> dict[str, str]:
    """The ``meta`` table as a dict; empty when there is none (not our file)."""
    tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master")}
    return dict(db.execute("SELECT key, value FROM meta")) if "meta" in tables else {}


def experiment_names(db: sqlite3.Connection) -> list[str]:
    """The experiments' names, in the order they were registered."""
    return [name for (name,) in db.execute("SELECT name FROM experiments ORDER BY id")]


def experiments(db: sqlite3.Connection) -> list[ExperimentRow]:
    """Every experiment, in the order they were registered."""
    return [
        ExperimentRow(*row)
        for row in db.execute("SELECT id, name, config FROM experiments ORDER BY id")
    ]


def _marks(ids: tuple[int, ...]) -> str:
    return ",".join("?" * len(ids))


def runs(db: sqlite3.Connection, experiment_ids: tuple[int, ...]) -> list[RunRow]:
    """The experiments' runs, finished or not, by id. A spec is read as the current
    schema stores it, also from an older file that a read-only reader cannot upgrade:
    without how the run was executed (:func:`~fuzzyevo.store.migrations.stored_identity`),
    so that runs differing only in that are one group."""
    rows = db.execute(
        "SELECT id, experiment_id, task, dims, controller, seed, train_fold, validation_fold, "
        "test_fold, seconds, bor_generation, bor_validation, bor_test, bor_test_per_env, "
        f"bor_ruleset, status, spec FROM runs WHERE experiment_id IN ({_marks(experiment_ids)}) "
        "ORDER BY id",
        experiment_ids,
    )
    return [RunRow._make((*row[:-1], stored_identity(row[-1]))) for row in rows]


def curves(db: sqlite3.Connection, experiment_ids: tuple[int, ...]) -> list[CurvePoint]:
    """Every stored generation of the experiments' runs, by run and generation."""
    rows = db.execute(
        "SELECT g.run_id, g.bog_training, g.bog_validation, g.simulated_steps, "
        f"{_column(db, 'generations', 'validation_steps', 'g')} "
        "FROM generations g JOIN runs r ON g.run_id = r.id "
        f"WHERE r.experiment_id IN ({_marks(experiment_ids)}) "
        "ORDER BY g.run_id, g.generation",
        experiment_ids,
    )
    return [CurvePoint(*row) for row in rows]


def _rows(db: sqlite3.Connection, table: str, sql: str, parameters: tuple = ()) -> list[tuple]:
    """The rows of ``sql``; none when an older database has no ``table``."""
    if not db.execute("SELECT 1 FROM sqlite_master WHERE name = ?", (table,)).fetchone():
        return []
    return db.execute(sql, parameters).fetchall()


def _column(db: sqlite3.Connection, table: str, column: str, alias: str = "") -> str:
    """``column`` where ``table`` has it, else NULL: a read-only reader of an older
    database (before version 7) gets None, never a guess."""
    if column not in table_columns(db, table):
        return "NULL"
    return f"{alias}.{column}" if alias else column


def surveys(db: sqlite3.Connection) -> list[SurveyRow]:
    """Every run's survey of generation 0 (none before schema version 2)."""
    rows = _rows(
        db,
        "initial_populations",
        "SELECT run_id, best_validation, effective, rulesets FROM initial_populations",
    )
    return [SurveyRow(*row) for row in rows]


def replays(db: sqlite3.Connection) -> list[ReplayRow]:
    """Every stored replay, by run and environment (none before schema version 2)."""
    rows = _rows(
        db,
        "replays",
        "SELECT run_id, environment, outcome, steps, fitness, geometry, path FROM replays "
        "ORDER BY run_id, environment",
    )
    return [ReplayRow(*row) for row in rows]


def sessions(db: sqlite3.Connection) -> list[SessionRow]:
    """Every session, in the order they started (none before schema version 2)."""
    rows = _rows(
        db,
        "sessions",
        "SELECT experiment, started, finished, workers, runs_finished, interrupted, machine "
        "FROM sessions ORDER BY id",
    )
    return [SessionRow(*row) for row in rows]


def baselines(db: sqlite3.Connection, experiment_ids: tuple[int, ...]) -> list[BaselineRow]:
    """The experiments' baselines by task, dims, kind and seed (none before version 4)."""
    rows = _rows(
        db,
        "baselines",
        "SELECT task, dims, kind, seed, train_fold, validation_fold, test_fold, description, "
        "training, validation, test, test_goal_share, test_per_env, experiment_id "
        f"FROM baselines WHERE experiment_id IN ({_marks(experiment_ids)}) "
        "ORDER BY task, dims, kind, seed",
        experiment_ids,
    )
    return [BaselineRow(*row) for row in rows]


# ------------------------------------------------------------ the replays and the survey


def finished_runs(store: Store, experiment: str) -> list[FinishedRun]:
    """The experiment's finished runs, by task, dims, controller and id."""
    rows = store.rows(
        "SELECT r.id, r.task, r.dims, r.controller, r.spec, r.bor_test FROM runs r "
        "JOIN experiments e ON r.experiment_id = e.id "
        "WHERE e.name = ? AND r.status = 'done' ORDER BY r.task, r.dims, r.controller, r.id",
        (experiment,),
    )
    return [FinishedRun(*row) for row in rows]


def bor_phenotype(store: Store, run_id: int) -> str:
    """The run's Best-of-Run phenotype (the run must be finished)."""
    (phenotype,) = store.rows("SELECT bor_phenotype FROM runs WHERE id = ?", (run_id,))[0]
    return phenotype


def replayed_run_ids(store: Store) -> set[int]:
    """The ids of the runs that have replays."""
    return {run_id for (run_id,) in store.rows("SELECT DISTINCT run_id FROM replays")}


def unsurveyed_runs(store: Store, experiment: str) -> list[RunSpecRow]:
    """The experiment's finished runs whose generation 0 is not surveyed yet, by id."""
    rows = store.rows(
        "SELECT r.id, r.spec FROM runs r JOIN experiments e ON r.experiment_id = e.id "
        "LEFT JOIN initial_populations i ON i.run_id = r.id "
        "WHERE e.name = ? AND r.status = 'done' AND i.run_id IS NULL ORDER BY r.id",
        (experiment,),
    )
    return [RunSpecRow(*row) for row in rows]


# ------------------------------------------------------------ learner runs (the report)


class LearnerRunRow(NamedTuple):
    """A learner run as the report reads it (finished or not)."""

    id: int
    task: str
    dims: int
    algorithm: str
    action: str
    seed: int
    budget: int
    status: str
    seconds: float
    bor_agent_steps: int | None
    bor_validation: float | None
    bor_test: float | None
    bor_test_per_env: str | None  # JSON list
    versions: str | None  # JSON
    spec: str = "{}"  # JSON (``RLSpec.as_dict``)
    bor_test_steps: int | None = None  # the testing episodes' agent-steps (None before 7)


class LearnerCurvePoint(NamedTuple):
    """One evaluation of a learner run's deterministic policy on its validation fold."""

    run_id: int
    agent_steps: int  # training agent-steps before this evaluation
    validation: float
    seconds: float
    validation_steps: int | None  # this evaluation's agent-steps (None before version 7)


def learner_runs(db: sqlite3.Connection, experiment_ids: tuple[int, ...]) -> list[LearnerRunRow]:
    """The experiments' learner runs, by id (none before schema version 5)."""
    rows = _rows(
        db,
        "rl_runs",
        "SELECT id, task, dims, algorithm, action, seed, budget, status, seconds, "
        "bor_agent_steps, bor_validation, bor_test, bor_test_per_env, versions, spec, "
        f"{_column(db, 'rl_runs', 'bor_test_steps')} FROM rl_runs "
        f"WHERE experiment_id IN ({_marks(experiment_ids)}) ORDER BY id",
        experiment_ids,
    )
    return [LearnerRunRow(*row) for row in rows]


def learner_curves(
    db: sqlite3.Connection, experiment_ids: tuple[int, ...]
) -> list[LearnerCurvePoint]:
    """Every learning-curve point of the experiments' learner runs, by run and evaluation."""
    rows = _rows(
        db,
        "rl_curves",
        "SELECT c.run_id, c.agent_steps, c.validation, c.seconds, "
        f"{_column(db, 'rl_curves', 'validation_steps', 'c')} FROM rl_curves c "
        "JOIN rl_runs r ON c.run_id = r.id "
        f"WHERE r.experiment_id IN ({_marks(experiment_ids)}) ORDER BY c.run_id, c.evaluation",
        experiment_ids,
    )
    return [LearnerCurvePoint(*row) for row in rows]


def has_learner_runs(db: sqlite3.Connection, experiment_ids: tuple[int, ...]) -> bool:
    return bool(learner_runs(db, experiment_ids))
