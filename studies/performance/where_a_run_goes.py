"""Where a whole evolution run's time goes, without a profiler (cProfile's per-call
cost inflates the Python parts several times over): the bench's evolution cases
(``fuzzyevo bench --evolution``), each piece's wall time summed by wrapping it.

    NUMBA_NUM_THREADS=1 python studies/performance/where_a_run_goes.py

Prints, per case and seed, the run's seconds and the kernel's, compiling's (rulesets
to arrays), reading's (derivations to rulesets), mapping's and breeding's share.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from fuzzyevo.behaviors import controllers
from fuzzyevo.bench import BENCH_WORLD, EVOLUTION_CASES, world_preset
from fuzzyevo.experiment import evolution
from fuzzyevo.experiment.parameters import GEParams, RunSpec
from fuzzyevo.world import simulator

SPENT: dict[str, float] = {}


def timed(name: str, owner: Any, attribute: str) -> None:
    function: Callable = getattr(owner, attribute)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        started = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            SPENT[name] = SPENT.get(name, 0.0) + time.perf_counter() - started

    setattr(owner, attribute, wrapper)


def main(seeds: int = 3) -> None:
    timed("kernel", simulator, "run_kernel")
    timed("compiling", controllers, "compile_rulesets")
    timed("reading", evolution._Rulesets, "__missing__")
    timed("mapping", evolution, "map_population")
    timed("breeding", evolution, "breed")
    world = world_preset(BENCH_WORLD)
    for task, dims, controller in EVOLUTION_CASES:
        warm = GEParams(population=10, generations=2)
        evolution.evolve(RunSpec(task, dims, controller, 99, warm, world))
        for seed in range(seeds):
            SPENT.clear()
            started = time.perf_counter()
            ge = GEParams(population=50, generations=50)
            evolution.evolve(RunSpec(task, dims, controller, seed, ge, world))
            total = time.perf_counter() - started
            shares = ", ".join(f"{k} {100 * v / total:.0f}%" for k, v in SPENT.items())
            print(f"{task} {dims}D {controller} seed {seed}: {total:.2f} s; {shares}")


if __name__ == "__main__":
    main()
