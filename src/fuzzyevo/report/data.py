"""Everything a report shows, read from a results database and nothing else.

The database is opened read-only (SQLite's ``mode=ro``), so making a report never
changes it. Runs that are not finished are counted but not summarized.
"""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fuzzyevo.errors import FuzzyevoError

#: The order in which controllers are listed and drawn.
CONTROLLER_ORDER = ("monolithic", "full", "large", "medium", "small", "primitive")
ABSTRACTIONS = ("full", "large", "medium", "small")


#: The results-database schema this module writes for (``fuzzyevo.experiment.store``);
#: older ones are read too, their missing tables (sessions, replays, surveys,
#: baselines) as empty.
SCHEMA_VERSION = "4"
READABLE_VERSIONS = ("1", "2", "3", "4")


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
    training: float  # mean fitness on the training fold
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


def _connect(path: Path) -> sqlite3.Connection:
    if not path.exists():
        raise ReportError(f"{path}: no such database")
    if path.is_dir():
        raise ReportError(f"{path}: is a directory, not a database file")
    try:
        connection = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        tables = {r[0] for r in connection.execute("SELECT name FROM sqlite_master")}
        meta = dict(connection.execute("SELECT key, value FROM meta")) if "meta" in tables else {}
    except sqlite3.Error as error:
        raise ReportError(f"{path}: not a fuzzyevo results database ({error})") from None
    if meta.get("application") != "fuzzyevo":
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
    except sqlite3.Error as error:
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


def choose_experiment(database: str | Path, experiment: str | None = None) -> str:
    """The experiment a report on ``database`` is about: ``experiment`` if the database
    holds it, else its only one."""
    database = Path(database)
    db = _connect(database)
    try:
        names = [n for (n,) in db.execute("SELECT name FROM experiments ORDER BY id")]
    except sqlite3.Error as error:
        raise ReportError(f"{database}: cannot read ({error})") from None
    finally:
        db.close()
    return _choose(database, names, experiment)


def _rows(db: sqlite3.Connection, table: str, sql: str, parameters: tuple = ()) -> list[tuple]:
    """The rows of ``sql``; none when an older database has no ``table``."""
    if not db.execute("SELECT 1 FROM sqlite_master WHERE name = ?", (table,)).fetchone():
        return []
    return db.execute(sql, parameters).fetchall()


def _load(db: sqlite3.Connection, database: Path, experiment: str | None) -> ReportData:
    experiments = db.execute("SELECT id, name, config FROM experiments ORDER BY id").fetchall()
    chosen = _choose(database, [e[1] for e in experiments], experiment)
    experiments = [e for e in experiments if e[1] == chosen]
    names = {e[0]: e[1] for e in experiments}
    marks = ",".join("?" * len(names))
    rows = db.execute(
        "SELECT id, experiment_id, task, dims, controller, seed, train_fold, validation_fold, "
        "test_fold, seconds, bor_generation, bor_validation, bor_test, bor_test_per_env, "
        f"bor_ruleset, status, spec FROM runs WHERE experiment_id IN ({marks}) ORDER BY id",
        tuple(names),
    ).fetchall()
    curves: dict[int, list[tuple[float, float, int]]] = {}
    for run_id, training, validation, steps in db.execute(
        "SELECT g.run_id, g.bog_training, g.bog_validation, g.simulated_steps "
        f"FROM generations g JOIN runs r ON g.run_id = r.id WHERE r.experiment_id IN ({marks}) "
        "ORDER BY g.run_id, g.generation",
        tuple(names),
    ):
        curves.setdefault(run_id, []).append((training, validation, steps))
    surveys = {
        run_id: (best, effective / rulesets if rulesets else None)
        for run_id, best, effective, rulesets in _rows(
            db,
            "initial_populations",
            "SELECT run_id, best_validation, effective, rulesets FROM initial_populations",
        )
    }
    runs = []
    world: dict = {}
    ge: dict = {}
    for row in rows:
        if row[15] != "done":
            continue
        spec = json.loads(row[16])
        world = world or spec.get("world", {})
        ge.setdefault(names[row[1]], spec.get("ge", {}))
        curve = np.array(curves.get(row[0], []), dtype=float).reshape(-1, 3)
        runs.append(
            Run(
                id=row[0],
                experiment=names[row[1]],
                task=row[2],
                dims=row[3],
                controller=row[4],
                seed=row[5],
                folds=(row[6], row[7], row[8]),
                seconds=row[9],
                bor_generation=row[10],
                bor_validation=row[11],
                bor_test=row[12],
                bor_test_per_environment=tuple(json.loads(row[13])),
                bor_ruleset=row[14],
                bog_training=curve[:, 0],
                bog_validation=curve[:, 1],
                simulated_steps=int(curve[:, 2].sum()),
                initial_best_validation=surveys.get(row[0], (None, None))[0],
                initial_effective_share=surveys.get(row[0], (None, None))[1],
            )
        )
    done_ids = {r.id for r in runs}
    replays: dict[int, list[Replay]] = {}
    for run_id, env, outcome, steps, fitness, geometry, path in _rows(
        db,
        "replays",
        "SELECT run_id, environment, outcome, steps, fitness, geometry, path FROM replays "
        "ORDER BY run_id, environment",
    ):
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
        for e, started, finished, workers, count, interrupted, machine in _rows(
            db,
            "sessions",
            "SELECT experiment, started, finished, workers, runs_finished, interrupted, machine "
            "FROM sessions ORDER BY id",
        )
        if e in names.values()
    )
    baselines = []
    for row in _rows(
        db,
        "baselines",
        "SELECT task, dims, kind, seed, train_fold, validation_fold, test_fold, description, "
        "training, validation, test, test_goal_share, test_per_env FROM baselines "
        f"WHERE experiment_id IN ({marks}) ORDER BY task, dims, kind, seed",
        tuple(names),
    ):
        task, dims, kind, seed, *folds, description, training, validation, test, goal, per = row
        if kind in BASELINE_KINDS:  # a kind some later version adds is not this report's
            baselines.append(
                Baseline(
                    task, dims, kind, seed, (folds[0], folds[1], folds[2]), description,
                    training, validation, test, goal, tuple(json.loads(per)),
                )
            )  # fmt: skip
    return ReportData(
        database=database,
        experiments=tuple(
            (name, json.loads(config).get("description", ""), json.loads(config))
            for _, name, config in experiments
        ),
        runs=tuple(runs),
        unfinished=len(rows) - len(runs),
        sessions=sessions,
        replays={k: tuple(v) for k, v in replays.items()},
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
