"""The unit of work that executors run: advance one run by a few generations.

A task is a pure function of its arguments (the run's spec and its last committed
state): a lost or repeated task changes nothing, since only the main process writes
the database, and only what a finished task returned.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass

from fuzzyevo.experiment.evolution import (
    GenerationRecord,
    RunResult,
    RunState,
    advance,
    finish,
    start,
)
from fuzzyevo.experiment.learners import RLOutcome, RLSpec, get_learner
from fuzzyevo.experiment.parameters import RunSpec


@dataclass(frozen=True)
class TaskOutcome:
    run_id: int
    state: RunState
    records: list[GenerationRecord]
    result: RunResult | None  # set when the run is finished
    seconds: float
    worker: int


def set_kernel_threads(threads: int) -> None:
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


def advance_run(
    run_id: int, spec: RunSpec, state: RunState | None, generations: int, threads: int
) -> TaskOutcome:
    started = time.perf_counter()
    set_kernel_threads(threads)
    if state is None:
        state = start(spec)
    state, records = advance(spec, state, generations, parallel=threads > 1)
    result = (
        finish(spec, state, parallel=threads > 1)
        if state.generation >= spec.ge.generations
        else None
    )
    return TaskOutcome(run_id, state, records, result, time.perf_counter() - started, os.getpid())


def task_function(spec: RunSpec | RLSpec | None) -> Callable[..., TaskOutcome | RLOutcome]:
    """What advances a run of ``spec``: :func:`advance_run` for a GE run, the learner's
    ``advance`` for a learner run (sent to a worker by reference: the worker imports
    the learner's module itself)."""
    if isinstance(spec, RLSpec):
        return get_learner(spec.algorithm).advance
    return advance_run
