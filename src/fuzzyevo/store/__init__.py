"""The results database: SQLite (standard library), one writer, crash-safe.

One module per concern: :mod:`.schema` (the tables, the version, the errors),
:mod:`.migrations` (how an older file becomes this version), :mod:`.database`
(opening, creating, transactions), :mod:`.kinds` with :mod:`.ge_runs` and
:mod:`.learner_runs` (one interface for both kinds of run, each kind's columns),
:mod:`.runs` (a run's life, the grid sessions), :mod:`.protocols` (claim rules
stored before the first run), :mod:`.artifacts` (replays, surveys, baselines),
:mod:`.queries` (the typed reads of the replays and the report) and :mod:`.export`
(CSV, comparable results, digests).

The store is below the experiment layer: it imports nothing of ``fuzzyevo.experiment``
(specs, states and records come in as objects with the attributes it reads, and go out
as stored JSON and named rows), so both the experiment layer that writes it and the
report that reads it stand on it.
"""

from __future__ import annotations

from fuzzyevo.store.artifacts import ArtifactWrites
from fuzzyevo.store.export import COST_COLUMNS, Export, comparable_results, results_digest
from fuzzyevo.store.kinds import Checkpoint, PendingRun, RunKindName
from fuzzyevo.store.protocols import ProtocolWrites, StoredProtocol
from fuzzyevo.store.runs import RunWrites
from fuzzyevo.store.schema import APPLICATION, SCHEMA_V1, SCHEMA_VERSION, TABLES, StoreError


class Store(RunWrites, ArtifactWrites, ProtocolWrites, Export):
    """A results database. Use as a context manager; every method commits or rolls back."""


__all__ = [
    "APPLICATION",
    "COST_COLUMNS",
    "SCHEMA_V1",
    "SCHEMA_VERSION",
    "TABLES",
    "Checkpoint",
    "PendingRun",
    "RunKindName",
    "Store",
    "StoreError",
    "StoredProtocol",
    "comparable_results",
    "results_digest",
]
