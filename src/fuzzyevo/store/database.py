"""Opening, creating and upgrading a results database, and its transactions.

SQLite (standard library), one writer, crash-safe: the file is in WAL mode while a
connection writes and every change is one transaction, so killing the process at any
moment loses at most the work that was not yet committed and never corrupts the file;
opening it again resumes.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Self

from fuzzyevo import __version__
from fuzzyevo.store.migrations import UPGRADABLE, add_missing_columns, upgrade
from fuzzyevo.store.schema import (
    APPLICATION,
    SCHEMA,
    SCHEMA_VERSION,
    TABLES,
    StoreError,
    explain,
    statements,
)


class Database:
    """A connection to a results database, checked (ours, this version or one it
    upgrades) or created. Use as a context manager; every change is one
    :meth:`transaction`."""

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
            raise explain(self.path, error) from None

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
        if meta.get("schema_version") in UPGRADABLE:
            with self.transaction() as db:
                upgrade(db)
            return
        if meta.get("schema_version") != str(SCHEMA_VERSION):
            raise StoreError(
                f"{self.path}: written by a fuzzyevo with schema version "
                f"{meta.get('schema_version')}; this one reads {SCHEMA_VERSION}"
            )
        if not set(TABLES) <= names:
            raise StoreError(f"{self.path}: damaged fuzzyevo database (tables missing)")

    def _create(self) -> None:
        with self.transaction() as db:
            for statement in statements(SCHEMA):
                db.execute(statement)
            add_missing_columns(db)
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
            raise explain(self.path, error) from None

    def rows(self, sql: str, parameters: tuple = ()) -> list[tuple]:
        """The rows of one read (for :mod:`fuzzyevo.store.queries` and the tests)."""
        try:
            return self.connection.execute(sql, parameters).fetchall()
        except sqlite3.Error as error:
            raise explain(self.path, error) from None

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

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def experiment_id(self, db: sqlite3.Connection, name: str) -> int:
        """The id of the registered experiment ``name`` (inside a transaction)."""
        (experiment_id,) = db.execute(
            "SELECT id FROM experiments WHERE name = ?", (name,)
        ).fetchone()
        return int(experiment_id)
