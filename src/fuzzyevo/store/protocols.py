"""Claim rules fixed before the data: an experiment's protocol, stored with its first run.

A protocol is a text (:mod:`fuzzyevo.report.protocol` writes it) kept in the ``meta``
table under ``protocol:EXPERIMENT`` as JSON ``{"sha256", "text", "stored"}``, so that no
table of results changes (the results digest reads no ``meta``). It is stored once,
while the experiment has no run that has started, and never replaced.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path

from fuzzyevo.store.database import Database

#: The ``meta`` key of an experiment's protocol.
PREFIX = "protocol:"


@dataclass(frozen=True)
class StoredProtocol:
    sha256: str
    text: str
    stored: float  # when (Unix time)


def sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def read_protocol(db: sqlite3.Connection, experiment: str) -> StoredProtocol | None:
    """The protocol stored for ``experiment``, if any (also for a read-only report)."""
    tables = {n for (n,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if "meta" not in tables:
        return None
    row = db.execute("SELECT value FROM meta WHERE key = ?", (PREFIX + experiment,)).fetchone()
    if row is None:
        return None
    value = json.loads(row[0])
    return StoredProtocol(value["sha256"], value["text"], value["stored"])


def runs_started(db: sqlite3.Connection, experiment: str) -> int:
    """How many of the experiment's runs (of either kind) have started."""
    count = 0
    tables = {n for (n,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    for table in ("runs", "rl_runs"):
        if table not in tables or "experiments" not in tables:
            continue
        (n,) = db.execute(
            f"SELECT COUNT(*) FROM {table} r JOIN experiments e ON e.id = r.experiment_id "
            "WHERE e.name = ? AND (r.attempts > 0 OR r.status != 'pending')",
            (experiment,),
        ).fetchone()
        count += int(n)
    return count


def read_state(path: Path, experiment: str) -> tuple[StoredProtocol | None, int]:
    """The stored protocol and the started runs of ``experiment`` in the database at
    ``path`` (none and 0 when there is no file yet), read without writing: a check
    that refuses must leave the file as it was, to the byte."""
    if not path.is_file():
        return None, 0
    connection = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        return read_protocol(connection, experiment), runs_started(connection, experiment)
    except sqlite3.Error:
        return None, 0  # not ours, or damaged: opening it as a store says which, in one line
    finally:
        connection.close()


class ProtocolWrites(Database):
    """Storing an experiment's protocol before its first run."""

    def protocol(self, experiment: str) -> StoredProtocol | None:
        with self.transaction() as db:
            return read_protocol(db, experiment)

    def started_runs(self, experiment: str) -> int:
        with self.transaction() as db:
            return runs_started(db, experiment)

    def store_protocol(self, experiment: str, text: str) -> StoredProtocol:
        """Store ``text`` as the experiment's protocol; the caller has checked that none is
        stored and that no run has started (both again here, in the transaction)."""
        with self.transaction() as db:
            if read_protocol(db, experiment) is not None:
                raise ValueError(f"experiment {experiment!r} has a protocol already")
            if runs_started(db, experiment):
                raise ValueError(f"experiment {experiment!r} has started runs")
            stored = StoredProtocol(sha256(text), text, time.time())
            db.execute(
                "INSERT INTO meta VALUES (?, ?)",
                (PREFIX + experiment, json.dumps(stored.__dict__, sort_keys=True)),
            )
            return stored
