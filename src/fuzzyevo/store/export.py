"""What leaves the database: every table as CSV, and the results as comparable rows
and their digests (``fuzzyevo export DB --csv DIR`` / ``--digest``)."""

from __future__ import annotations

import csv
import hashlib
import json
import sqlite3
from pathlib import Path

from fuzzyevo.store.database import Database
from fuzzyevo.store.schema import TABLES, StoreError, explain, table_columns

#: Columns that record what a result cost, or when, where and by what it was made,
#: not the result itself: they differ between executors, machines and sessions
#: (``simulated_steps`` depends on each worker's fitness cache). Every other column
#: of these tables is a pure function of the experiment's run specs, and
#: :func:`comparable_results` compares exactly those. ``meta`` and ``sessions`` are
#: all bookkeeping; ids are replaced by the experiment's name and the run's spec key.
#: How a run was executed (``generations_per_task``, workers, scheduler) is in no
#: column a digest reads: a run's stored spec holds only what the run is
#: (:mod:`fuzzyevo.store.migrations`).
COST_COLUMNS = {
    "experiments": frozenset({"id", "source", "created"}),
    "runs": frozenset(
        {"id", "experiment_id", "attempts", "started", "finished", "seconds", "package_version"}
    ),
    "generations": frozenset({"run_id", "simulated_steps", "validation_steps"}),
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


class Export(Database):
    def export_csv(self, directory: str | Path) -> list[Path]:
        """Every table as ``DIR/<table>.csv`` (each written whole, then renamed), but the
        bytes of learner models (the Best-of-Run's, the checkpoints'): they are no text."""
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
                names = table_columns(self.connection, "rl_runs")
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
    connection = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        tables: dict[str, list[tuple]] = {}
        for table, cost in COST_COLUMNS.items():
            columns = [c for c in table_columns(connection, table) if c not in cost]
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
    except sqlite3.Error as error:
        raise explain(Path(path), error) from None
    finally:
        connection.close()


def results_digest(path: str | Path) -> dict[str, str]:
    """SHA-256 of each table's :func:`comparable_results` (floats written exactly), and
    of them all under ``"all"``: two databases hold the same results when these agree."""
    digests: dict[str, str] = {}
    everything = hashlib.sha256()
    for table, rows in comparable_results(path).items():
        text = json.dumps(rows, separators=(",", ":")).encode()
        digests[table] = hashlib.sha256(text).hexdigest()
        everything.update(digests[table].encode())
    digests["all"] = everything.hexdigest()
    return digests
