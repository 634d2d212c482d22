"""Everything a report shows, read from a results database and nothing else.

The database is opened read-only (SQLite's ``mode=ro``), so making a report never
changes it; every read is one of :mod:`fuzzyevo.store.queries`, the schema's
own. Runs that are not finished are counted but not summarized.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.store import APPLICATION, StoredProtocol, queries
from fuzzyevo.store import SCHEMA_VERSION as _SCHEMA_VERSION
from fuzzyevo.store.protocols import read_protocol

#: The order in which controllers are listed and drawn.
CONTROLLER_ORDER = ("monolithic", "full", "large", "medium", "small", "primitive")
ABSTRACTIONS = ("full", "large", "medium", "small")


#: The results-database schema this module writes for (``fuzzyevo.store``);
#: older ones are read too, their missing tables (sessions, replays, surveys,
#: baselines) as empty.
SCHEMA_VERSION = str(_SCHEMA_VERSION)
READABLE_VERSIONS = queries.READABLE_VERSIONS


class ReportError(FuzzyevoError):
    """The database cannot be reported on."""


@dataclass(frozen=True)
class Run:
    id: int
    experiment: str
    task: str
    dims: int
    controller: str
    seed: int
    folds: tuple[int, int, int]  # training, validation, testing
    seconds: float
    bor_generation: int
    bor_validation: float
    bor_test: float
    bor_test_per_environment: tuple[float, ...]
    bor_ruleset: str
    bog_training: np.ndarray  # (generations,)
    bog_validation: np.ndarray  # (generations,)
    simulated_steps: int
    # the best validation fitness in generation 0 (every ruleset validated), if surveyed
    initial_best_validation: float | None = None
    # the share of generation 0's rulesets that are effective on validation, if surveyed
    initial_effective_share: float | None = None
    # the run's specification as stored (``RunSpec.as_dict``): what report.groups groups on
    spec: dict = field(default_factory=dict)

    def effective_from_the_start(self, level: float) -> bool:
        """Some ruleset of generation 0 has a validation fitness of at least ``level``:
        from the survey if there is one, else (a lower bound) from the Best of
        Generation 0, the only one the run itself validated."""
        if self.initial_best_validation is not None:
            return self.initial_best_validation >= level
        return bool(self.bog_validation[0] >= level)


@dataclass(frozen=True)
class Replay:
    run_id: int
    environment: int
    outcome: str
    steps: int
    fitness: float
    geometry: dict
    path: np.ndarray  # (points, 3)


@dataclass(frozen=True)
class Session:
    experiment: str
    started: float
    finished: float | None
    workers: str
    runs_finished: int
    interrupted: bool
    machine: dict


#: The kinds of baseline controller: the best state-free composite of the seed's folds,
#: the shipped example hierarchy, and each primitive alone.
BASELINE_KINDS = ("constant", "example", "collision-avoidance", "goal-seek", "runaway")


@dataclass(frozen=True)
class Baseline:
    """A controller that is not evolved, scored with a seed's fold protocol (the folds
    of the runs with that seed), so it pairs with those runs."""

    task: str
    dims: int
    kind: str  # one of BASELINE_KINDS
    seed: int
    folds: tuple[int, int, int]  # training, validation, testing
    description: str  # for "constant": the DOA terms it holds, e.g. "HIGH, LOW"
    training: float  # mean fitness on the training folds (the seed's, or its runs' 8)
    validation: float  # mean fitness on the validation fold
    test: float  # mean fitness on the testing fold
    test_goal_share: float  # share of the testing fold's episodes that reach the goal
    test_per_environment: tuple[float, ...] = ()  # the testing fold's fitness, in order


@dataclass(frozen=True)
class ReportData:
    database: Path
    experiments: tuple[tuple[str, str, dict], ...]  # name, description, config
    runs: tuple[Run, ...]  # finished runs only
    unfinished: int
    sessions: tuple[Session, ...]
    replays: dict[int, tuple[Replay, ...]]
    world: dict  # the world parameters of the runs (one set, or the first)
    ge: dict  # the GE parameters of the first run of each experiment
    baselines: tuple[Baseline, ...] = ()  # none when the database has none
    #: the claim rules stored with the experiment's first run (report.protocol)
    protocol: StoredProtocol | None = None

    def configurations(self) -> list[tuple[str, int]]:
        """(task, dims) pairs in the order of the report."""
        return sorted({(r.task, r.dims) for r in self.runs})

    def controllers(self, task: str, dims: int) -> list[str]:
        present = {r.controller for r in self.runs if (r.task, r.dims) == (task, dims)}
        return [c for c in CONTROLLER_ORDER if c in present]

    def select(self, task: str, dims: int, controller: str) -> list[Run]:
        return [r for r in self.runs if (r.task, r.dims, r.controller) == (task, dims, controller)]

    def baseline(self, task: str, dims: int, kind: str) -> list[Baseline]:
        """The baselines of one kind for (task, dims), by seed."""
        chosen = [b for b in self.baselines if (b.task, b.dims, b.kind) == (task, dims, kind)]
        return sorted(chosen, key=lambda b: b.seed)


def _connect(path: Path) -> queries.Connection:
    if not path.exists():
        raise ReportError(f"{path}: no such database")
    if path.is_dir():
        raise ReportError(f"{path}: is a directory, not a database file")
    try:
        connection = queries.connect_read_only(path)
        meta = queries.meta(connection)
    except queries.DatabaseError as error:
        raise ReportError(f"{path}: not a fuzzyevo results database ({error})") from None
    if meta.get("application") != APPLICATION:
        raise ReportError(f"{path}: not a fuzzyevo results database")
    if meta.get("schema_version") not in READABLE_VERSIONS:
        raise ReportError(
            f"{path}: written by a fuzzyevo with schema version {meta.get('schema_version')}; "
            f"this one reads {', '.join(READABLE_VERSIONS)}"
        )
    return connection


def load(database: str | Path, experiment: str | None = None) -> ReportData:
    database = Path(database)
    db = _connect(database)
    try:
        return _load(db, database, experiment)
    except queries.DatabaseError as error:
        raise ReportError(f"{database}: cannot read ({error})") from None
    finally:
        db.close()


def _choose(database: Path, names: list[str], experiment: str | None) -> str:
    if not names:
        raise ReportError(f"{database}: holds no experiment")
    if experiment is None:
        if len(names) > 1:
            raise ReportError(
                f"{database}: holds the experiments {', '.join(names)}: choose one with "
                "--experiment"
            )
        return names[0]
    if experiment not in names:
        raise ReportError(
            f"{database}: no experiment named {experiment!r} (it holds {', '.join(names)})"
        )
    return experiment


def experiment_names(database: str | Path) -> list[str]:
    """The names of the experiments ``database`` holds, in the order they were made."""
    database = Path(database)
    db = _connect(database)
    try:
        return queries.experiment_names(db)
    except queries.DatabaseError as error:
        raise ReportError(f"{database}: cannot read ({error})") from None
    finally:
        db.close()


def choose_experiment(database: str | Path, experiment: str | None = None) -> str:
    """The experiment a report on ``database`` is about: ``experiment`` if the database
    holds it, else its only one."""
    return _choose(Path(database), experiment_names(database), experiment)


def _load(db: queries.Connection, database: Path, experiment: str | None) -> ReportData:
    experiments = queries.experiments(db)
    chosen = _choose(database, [e.name for e in experiments], experiment)
    experiments = [e for e in experiments if e.name == chosen]
    names = {e.id: e.name for e in experiments}
    rows = queries.runs(db, tuple(names))
    curves: dict[int, list[tuple[float, float, int]]] = {}
    for run_id, training, validation, steps, _validation_steps in queries.curves(db, tuple(names)):
        curves.setdefault(run_id, []).append((training, validation, steps))
    surveys = {
        run_id: (best, effective / rulesets if rulesets else None)
        for run_id, best, effective, rulesets in queries.surveys(db)
    }
    runs = []
    world: dict = {}
    ge: dict = {}
    for row in rows:
        if row.status != "done":
            continue
        spec = json.loads(row.spec)
        world = world or spec.get("world", {})
        ge.setdefault(names[row.experiment_id], spec.get("ge", {}))
        curve = np.array(curves.get(row.id, []), dtype=float).reshape(-1, 3)
        # a finished run has its Best of Run: those columns are NULL only until then
        assert row.bor_generation is not None and row.bor_validation is not None
        assert row.bor_test is not None and row.bor_test_per_env is not None
        assert row.bor_ruleset is not None
        runs.append(
            Run(
                id=row.id,
                experiment=names[row.experiment_id],
                task=row.task,
                dims=row.dims,
                controller=row.controller,
                seed=row.seed,
                folds=(row.train_fold, row.validation_fold, row.test_fold),
                seconds=row.seconds,
                bor_generation=row.bor_generation,
                bor_validation=row.bor_validation,
                bor_test=row.bor_test,
                bor_test_per_environment=tuple(json.loads(row.bor_test_per_env)),
                bor_ruleset=row.bor_ruleset,
                bog_training=curve[:, 0],
                bog_validation=curve[:, 1],
                simulated_steps=int(curve[:, 2].sum()),
                initial_best_validation=surveys.get(row.id, (None, None))[0],
                initial_effective_share=surveys.get(row.id, (None, None))[1],
                spec=spec,
            )
        )
    done_ids = {r.id for r in runs}
    replays: dict[int, list[Replay]] = {}
    for run_id, env, outcome, steps, fitness, geometry, path in queries.replays(db):
        if run_id in done_ids:
            replays.setdefault(run_id, []).append(
                Replay(
                    run_id,
                    env,
                    outcome,
                    steps,
                    fitness,
                    json.loads(geometry),
                    np.array(json.loads(path), dtype=float).reshape(-1, 3),
                )
            )
    sessions = tuple(
        Session(e, started, finished, workers, count, bool(interrupted), json.loads(machine))
        for e, started, finished, workers, count, interrupted, machine in queries.sessions(db)
        if e in names.values()
    )
    baselines = []
    for b in queries.baselines(db, tuple(names)):
        if b.kind in BASELINE_KINDS:  # a kind some later version adds is not this report's
            baselines.append(
                Baseline(
                    b.task, b.dims, b.kind, b.seed, (b.train_fold, b.validation_fold, b.test_fold),
                    b.description, b.training, b.validation, b.test, b.test_goal_share,
                    tuple(json.loads(b.test_per_env)),
                )
            )  # fmt: skip
    return ReportData(
        database=database,
        experiments=tuple(
            (e.name, json.loads(e.config).get("description", ""), json.loads(e.config))
            for e in experiments
        ),
        runs=tuple(runs),
        unfinished=len(rows) - len(runs),
        sessions=sessions,
        replays={k: tuple(v) for k, v in replays.items()},
        protocol=read_protocol(db, chosen),
        world=world,
        ge=ge,
        baselines=tuple(baselines),
    )


def stacked(runs: list[Run], attribute: str = "bog_validation") -> np.ndarray:
    """The runs' per-generation curves as rows, cut to the shortest run."""
    curves = [getattr(r, attribute) for r in runs]
    length = min(len(c) for c in curves)
    return np.array([c[:length] for c in curves])


def best_run(runs: list[Run]) -> Run:
    """The run with the highest BoR testing fitness (ties: the lower id), as replayed."""
    return max(runs, key=lambda r: (r.bor_test, -r.id))


def surveyed(runs: list[Run]) -> bool:
    """Every run's initial population was surveyed (else figures are lower bounds)."""
    return bool(runs) and all(r.initial_best_validation is not None for r in runs)
