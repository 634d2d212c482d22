"""How a database written by an older fuzzyevo becomes the current schema, in place,
in one transaction, keeping everything it holds.

* Versions 1 to 4 lack tables that later versions added: they are created (empty).
* Versions 1 to 6 lack the columns of validation and testing agent-steps
  (:data:`~fuzzyevo.store.schema.ADDED_COLUMNS`): they are added, NULL (not
  recorded then), never guessed.
* Versions 1 to 5 stored how a GE run was executed as part of what it is: the GE
  parameter ``generations_per_task`` (generations per piece of work between
  checkpoints) was in the run's spec, so in its key. A run's results do not depend on
  it (a run split into any pieces equals the run in one go, bit for bit), so since
  version 6 it is an execution setting of the grid, and the stored spec carries the
  fixed value :data:`STORED_GENERATIONS_PER_TASK` in its place: the value every run had
  by default, so that the keys (and the digests) of the runs made with the default stay
  byte for byte what they were. Runs stored with another value are re-keyed here. Two
  runs that differed only in it are one run now: the one further along is kept.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3

from fuzzyevo.store.schema import (
    ADDED_COLUMNS,
    ADDED_TABLES,
    SCHEMA_VERSION,
    statements,
    table_columns,
)

#: The ``ge.generations_per_task`` every stored GE spec holds since version 6: a
#: constant of the stored format, not a setting (see the module's docstring).
STORED_GENERATIONS_PER_TASK = 5

#: The schema versions this module upgrades from.
UPGRADABLE = ("1", "2", "3", "4", "5", "6")


def spec_key(stored_spec: str) -> str:
    """A run's key: the hash of its stored spec (canonical JSON, keys sorted)."""
    return hashlib.sha256(stored_spec.encode()).hexdigest()[:32]


def stored_identity(stored_spec: str) -> str:
    """The spec text as version 6 stores it: ``ge.generations_per_task`` (an execution
    setting) pinned to :data:`STORED_GENERATIONS_PER_TASK`; the same text when it holds
    that value already (or the spec is a learner's, which never had it)."""
    spec = json.loads(stored_spec)
    ge = spec.get("ge")
    if not isinstance(ge, dict) or ge.get("generations_per_task") in (
        None,
        STORED_GENERATIONS_PER_TASK,
    ):
        return stored_spec
    spec["ge"] = {**ge, "generations_per_task": STORED_GENERATIONS_PER_TASK}
    return json.dumps(spec, sort_keys=True)


def upgrade(db: sqlite3.Connection) -> None:
    """Bring an open database of an :data:`UPGRADABLE` version to :data:`SCHEMA_VERSION`
    (the caller holds the transaction)."""
    for statement in statements(ADDED_TABLES):
        db.execute(statement)
    add_missing_columns(db)
    _rekey_ge_runs(db)
    db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),))


def add_missing_columns(db: sqlite3.Connection) -> None:
    """Add each of :data:`~fuzzyevo.store.schema.ADDED_COLUMNS` its table lacks (a new
    database's too: see there why)."""
    for table, column, declaration in ADDED_COLUMNS:
        if column not in table_columns(db, table):
            db.execute(f"ALTER TABLE {table} ADD COLUMN {column} {declaration}")


#: The tables that hang off a GE run by ``run_id``: a run merged into its twin loses them.
_RUN_DATA = ("generations", "checkpoints", "replays", "initial_populations")


def _rekey_ge_runs(db: sqlite3.Connection) -> None:
    # The runs that would be one run now, furthest along first (finished, then by the
    # generation of their checkpoint, then the earliest): the first of each keeps the key.
    rows = db.execute(
        "SELECT r.id, r.experiment_id, r.spec_key, r.spec FROM runs r "
        "LEFT JOIN checkpoints c ON c.run_id = r.id "
        "ORDER BY r.status = 'done' DESC, COALESCE(c.generation, -1) DESC, r.id"
    ).fetchall()
    claimed: set[tuple[int, str]] = set()
    changed: list[tuple[int, str, str]] = []
    merged: list[int] = []
    for run_id, experiment_id, key, spec in rows:
        text = stored_identity(spec)
        new_key = key if text == spec else spec_key(text)
        if (experiment_id, new_key) in claimed:
            merged.append(run_id)
            continue
        claimed.add((experiment_id, new_key))
        if text != spec:
            changed.append((run_id, new_key, text))
    for run_id in merged:
        for table in _RUN_DATA:
            db.execute(f"DELETE FROM {table} WHERE run_id = ?", (run_id,))
        db.execute("DELETE FROM runs WHERE id = ?", (run_id,))
    # Two steps, so that no key is ever held twice on the way (UNIQUE per experiment).
    db.executemany(
        "UPDATE runs SET spec_key = 'rekeying ' || id WHERE id = ?", [(r,) for r, _, _ in changed]
    )
    db.executemany(
        "UPDATE runs SET spec_key = ?, spec = ? WHERE id = ?",
        [(key, text, run_id) for run_id, key, text in changed],
    )
