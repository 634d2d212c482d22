"""GE runs in the database: the ``runs``, ``generations`` and ``checkpoints`` tables.

The store is below the experiment layer and imports nothing from it: a run's spec,
state, generation records and result come in as any objects with the attributes
of ``fuzzyevo.experiment``'s ``RunSpec``, ``RunState``, ``GenerationRecord`` and
``RunResult``, and go out as the stored JSON and named rows.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Sequence
from typing import Any, NamedTuple

from fuzzyevo import __version__
from fuzzyevo.store.kinds import Checkpoint, PendingRun, RunTable


class GenerationRow(NamedTuple):
    """A stored generation; its fields are ``GenerationRecord``'s, in order."""

    generation: int
    best: float
    mean: float
    median: float
    distinct: float
    evaluations: int
    bog_training: float
    bog_validation: float
    bog_phenotype: str
    bog_ruleset: str
    bog_rules: int
    simulated_steps: int
    validation_steps: int | None = None  # None: stored before schema 7


class ResultRow(NamedTuple):
    """A finished run's Best of Run; its fields are ``RunResult``'s, in order."""

    bor_generation: int
    bor_validation: float
    bor_test: float
    bor_test_per_environment: tuple[float, ...]
    bor_phenotype: str
    bor_ruleset: str


class GERunTable(RunTable):
    kind = "ge"
    runs = "runs"

    def insert(self, db: sqlite3.Connection, experiment: int, specs: Sequence[Any]) -> None:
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
            ],
        )

    def pending(self, db: sqlite3.Connection, experiment: str) -> list[PendingRun]:
        rows = db.execute(
            "SELECT r.id, r.spec, c.state FROM runs r JOIN experiments e ON r.experiment_id = e.id "
            "LEFT JOIN checkpoints c ON c.run_id = r.id WHERE e.name = ? AND r.status != 'done' "
            "ORDER BY r.id",
            (experiment,),
        ).fetchall()
        return [
            PendingRun(
                self.kind,
                run_id,
                json.loads(spec),
                None if state is None else Checkpoint(json.loads(state)),
            )
            for run_id, spec, state in rows
        ]

    def write_progress(
        self,
        db: sqlite3.Connection,
        run_id: int,
        state: Any,
        records: Sequence[Any],
        seconds: float,
        versions: str,
    ) -> None:
        db.execute(
            "UPDATE runs SET status = 'running', started = COALESCE(started, ?), "
            "seconds = seconds + ?, package_version = ? WHERE id = ?",
            (time.time(), seconds, __version__, run_id),
        )
        db.executemany(
            "INSERT OR REPLACE INTO generations (run_id, generation, best, mean, median, "
            "distinct_share, evaluations, bog_training, bog_validation, bog_phenotype, "
            "bog_ruleset, bog_rules, simulated_steps, validation_steps) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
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
                    r.validation_steps,
                )
                for r in records
            ],
        )
        db.execute(
            "INSERT OR REPLACE INTO checkpoints VALUES (?, ?, ?)",
            (run_id, state.generation, json.dumps(state.to_json())),
        )

    def write_result(self, db: sqlite3.Connection, run_id: int, result: Any) -> None:
        db.execute(
            "UPDATE runs SET status = 'done', finished = ?, "
            "package_version = ?, error = NULL, bor_generation = ?, bor_validation = ?, "
            "bor_test = ?, "
            "bor_test_per_env = ?, bor_phenotype = ?, bor_ruleset = ? WHERE id = ?",
            (
                time.time(),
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


def run_history(
    db: sqlite3.Connection, experiment: str, key: str
) -> tuple[list[GenerationRow], ResultRow | None]:
    """A GE run's stored generations, and its Best of Run once it is finished."""
    rows = db.execute(
        "SELECT g.generation, g.best, g.mean, g.median, g.distinct_share, g.evaluations, "
        "g.bog_training, g.bog_validation, g.bog_phenotype, g.bog_ruleset, g.bog_rules, "
        "g.simulated_steps, g.validation_steps FROM generations g "
        "JOIN runs r ON r.id = g.run_id "
        "JOIN experiments e ON e.id = r.experiment_id WHERE e.name = ? AND r.spec_key = ? "
        "ORDER BY g.generation",
        (experiment, key),
    ).fetchall()
    records = [GenerationRow(*row) for row in rows]
    done = db.execute(
        "SELECT r.bor_generation, r.bor_validation, r.bor_test, r.bor_test_per_env, "
        "r.bor_phenotype, r.bor_ruleset FROM runs r JOIN experiments e "
        "ON e.id = r.experiment_id WHERE e.name = ? AND r.spec_key = ? AND r.status = 'done'",
        (experiment, key),
    ).fetchall()
    if not done:
        return records, None
    generation, validation, test, per_env, phenotype, ruleset = done[0]
    return records, ResultRow(
        generation, validation, test, tuple(json.loads(per_env)), phenotype, ruleset
    )


def finished_rulesets(db: sqlite3.Connection, experiment: str) -> dict[str, str]:
    """Spec key -> Best-of-Run ruleset text of the experiment's finished GE runs."""
    rows = db.execute(
        "SELECT r.spec_key, r.bor_ruleset FROM runs r JOIN experiments e "
        "ON r.experiment_id = e.id WHERE e.name = ? AND r.status = 'done'",
        (experiment,),
    ).fetchall()
    return {key: text for key, text in rows}


def stored_specs(db: sqlite3.Connection, experiment: str) -> list[dict]:
    """The stored specs of every GE run of the experiment (finished or not), by id."""
    rows = db.execute(
        "SELECT r.spec FROM runs r JOIN experiments e ON r.experiment_id = e.id "
        "WHERE e.name = ? ORDER BY r.id",
        (experiment,),
    ).fetchall()
    return [json.loads(spec) for (spec,) in rows]
