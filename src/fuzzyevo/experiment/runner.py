"""Running an experiment grid into the results database, resumably.

The main process is the only writer: it registers the runs, sends each unfinished
run's next piece of work (a few generations from its last checkpoint) to the
executor, and commits what comes back, one transaction per piece. Stopping it at
any moment (Ctrl-C, a kill, a crash) loses at most the pieces in flight; running
the same command again continues from the checkpoints, with the same results.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from fuzzyevo.experiment.executors import machine, make_executor
from fuzzyevo.experiment.grid import Experiment
from fuzzyevo.experiment.learners import RLSpec
from fuzzyevo.experiment.parameters import RunSpec
from fuzzyevo.experiment.work import RUN_KINDS, WorkItem, run_kind
from fuzzyevo.store import Store


@dataclass
class Progress:
    total: int
    done: int
    running: int
    best_validation: float
    generations_done: int
    generations_total: int
    started: float
    generations_this_session: int = 0  # the ETA's pace: resumed work took no time here

    @property
    def eta_seconds(self) -> float | None:
        remaining = self.generations_total - self.generations_done
        if self.generations_this_session == 0 or remaining <= 0:
            return None
        elapsed = time.time() - self.started
        return elapsed / self.generations_this_session * remaining


@dataclass(frozen=True)
class GridSummary:
    runs: int
    finished_now: int
    already_done: int
    seconds: float
    interrupted: bool
    restarts: int
    failures: tuple[str, ...]  # runs whose work raised (marked failed; retried next time)


def run_experiment(
    experiment: Experiment,
    db_path: str,
    workers: int | None = None,
    scheduler: str | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    before_first_write: Callable[[], object] | None = None,
) -> GridSummary:
    """Run the experiment's runs not finished yet; ``before_first_write``: called once
    the arguments are checked and before the database is touched (the command stores
    the claim rules there, the report's protocol)."""
    started = time.time()
    executor = make_executor(workers, scheduler)  # bad arguments fail before the database
    if before_first_write is not None:
        before_first_write()
    try:
        specs: list[RunSpec | RLSpec]
        if not experiment.planned:
            specs = [*experiment.specs, *experiment.learner_runs]
            return _run(experiment, specs, db_path, executor, on_progress, started)
        # Blocks that reuse other blocks' Best-of-Run rulesets: run what can be specified,
        # then what that made possible, until nothing more can be.
        finished_now = 0
        with Store(db_path) as store:
            done_before = len(store.finished_rulesets(experiment.name))
        while True:
            with Store(db_path) as store:
                specs = experiment.resolve(store.finished_rulesets(experiment.name))
            summary = _run(experiment, specs, db_path, executor, on_progress, started)
            finished_now += summary.finished_now
            if summary.interrupted or summary.failures or len(specs) == experiment.run_count:
                break
            with Store(db_path) as store:
                if len(experiment.resolve(store.finished_rulesets(experiment.name))) == len(specs):
                    break  # what is left waits for runs that did not finish
        return GridSummary(
            experiment.run_count,
            finished_now,
            done_before,
            time.time() - started,
            summary.interrupted,
            summary.restarts,
            summary.failures,
        )
    finally:
        executor.shutdown()


def _run(
    experiment: Experiment, specs: list, db_path: str, executor, on_progress, started: float
) -> GridSummary:
    with Store(db_path) as store:
        store.register(experiment.name, experiment.source, experiment.config, specs)
        pending = []
        # only this file's runs: an experiment may also hold another file's (a study's
        # learner part beside its GE part), which that file's own `run` resumes
        mine = {s.key() for s in specs}
        for run in store.pending(experiment.name):
            spec, state = RUN_KINDS[run.kind].decode(run)
            if spec.key() not in mine:
                continue
            pieces = RUN_KINDS[run.kind].pieces(experiment.generations_per_item)
            pending.append(WorkItem(run.run_id, spec, state, pieces))
        total = len(specs)
        already = total - len(pending)
        generations_total = sum(run_kind(s).units(s) for s in specs)
        generations_done = generations_total - sum(
            item.kind.units(item.spec) - item.kind.units_done(item.state) for item in pending
        )
        progress = Progress(
            total, already, 0, float("-inf"), generations_done, generations_total, started
        )
        if not pending:
            return GridSummary(total, 0, already, 0.0, False, 0, ())
        session = store.open_session(experiment.name, executor.description, machine())
        finished = 0
        interrupted = False
        queue = list(pending)
        failures: list[str] = []

        def launch() -> None:
            # Only a few runs at a time: each one finishes soon and leaves the queue,
            # rather than all of them advancing in turn and none finishing until the end.
            while queue and progress.running < executor.capacity:
                item = queue.pop(0)
                store.count_attempt(item.kind.name, item.run_id)
                executor.submit(item)
                progress.running += 1

        try:
            launch()
            if on_progress:
                on_progress(progress)
            for item, outcome in executor.completed():
                # a run resubmitted to a rebuilt pool is another attempt at it
                while getattr(executor, "resubmitted", None):
                    again = executor.resubmitted.pop()
                    store.count_attempt(again.kind.name, again.run_id)
                kind = item.kind
                if isinstance(outcome, BaseException):
                    message = f"{type(outcome).__name__}: {outcome}"
                    store.mark_failed(kind.name, item.run_id, message)
                    failures.append(f"{item.spec.label}: {message}")
                    progress.running -= 1
                    launch()
                    continue
                store.save_progress(
                    kind.name,
                    outcome.run_id,
                    outcome.state,
                    outcome.records,
                    outcome.seconds,
                    outcome.versions,
                )
                for record in outcome.records:
                    progress.best_validation = max(
                        progress.best_validation, kind.validation(record)
                    )
                progress.generations_done += len(outcome.records)
                progress.generations_this_session += len(outcome.records)
                if outcome.result is not None:
                    store.save_result(kind.name, outcome.run_id, outcome.result)
                    finished += 1
                    store.update_session(session, finished)
                    progress.done += 1
                    progress.running -= 1
                    launch()
                else:
                    executor.submit(replace(item, state=outcome.state))
                if on_progress:
                    on_progress(progress)
        except KeyboardInterrupt:
            interrupted = True
        store.update_session(session, finished, interrupted)
        restarts = getattr(executor, "restarts", 0)
    return GridSummary(
        total, finished, already, time.time() - started, interrupted, restarts, tuple(failures)
    )
