"""Learner runs in the database: the ``rl_runs``, ``rl_curves`` and ``rl_checkpoints``
tables (a learner's spec, state, curve points and result come in as objects with the
attributes of ``fuzzyevo.experiment.learners``' ``RLSpec``, ``RLState``, ``RLRecord``
and ``RLResult``)."""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Sequence
from typing import Any

from fuzzyevo import __version__
from fuzzyevo.store.kinds import Checkpoint, PendingRun, RunTable


class LearnerRunTable(RunTable):
    kind = "learner"
    runs = "rl_runs"

    def insert(self, db: sqlite3.Connection, experiment: int, specs: Sequence[Any]) -> None:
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
            ],
        )

    def pending(self, db: sqlite3.Connection, experiment: str) -> list[PendingRun]:
        rows = db.execute(
            "SELECT r.id, r.spec, c.state, c.model, c.best_model, c.buffer FROM rl_runs r "
            "JOIN experiments e ON r.experiment_id = e.id "
            "LEFT JOIN rl_checkpoints c ON c.run_id = r.id "
            "WHERE e.name = ? AND r.status != 'done' ORDER BY r.id",
            (experiment,),
        ).fetchall()
        return [
            PendingRun(
                self.kind,
                run_id,
                json.loads(spec),
                None
                if state is None
                else Checkpoint(
                    json.loads(state), {"model": model, "best_model": best, "buffer": buffer}
                ),
            )
            for run_id, spec, state, model, best, buffer in rows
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
            "UPDATE rl_runs SET status = 'running', started = COALESCE(started, ?), "
            "seconds = seconds + ?, package_version = ?, versions = ? WHERE id = ?",
            (time.time(), seconds, __version__, versions, run_id),
        )
        db.executemany(
            "INSERT OR REPLACE INTO rl_curves (run_id, evaluation, agent_steps, validation, "
            "validation_per_env, training_return, episodes, seconds, validation_steps) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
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
                    r.validation_steps,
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

    def write_result(self, db: sqlite3.Connection, run_id: int, result: Any) -> None:
        db.execute(
            "UPDATE rl_runs SET status = 'done', finished = ?, error = NULL, "
            "bor_evaluation = ?, bor_agent_steps = ?, bor_validation = ?, "
            "bor_validation_per_env = ?, bor_test = ?, bor_test_per_env = ?, bor_model = ?, "
            "bor_test_steps = ? WHERE id = ?",
            (
                time.time(),
                result.bor_evaluation,
                result.bor_agent_steps,
                result.bor_validation,
                json.dumps(list(result.bor_validation_per_env)),
                result.bor_test,
                json.dumps(list(result.bor_test_per_env)),
                result.bor_model,
                result.bor_test_steps,
                run_id,
            ),
        )
        db.execute("DELETE FROM rl_checkpoints WHERE run_id = ?", (run_id,))
