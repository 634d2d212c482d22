"""``fuzzyevo bench``: throughput figures, measured as medians of repeated runs.

Figures are agent-steps or inferences per second; each is the median over
``repeats`` timed calls after one untimed call that compiles (or loads) the kernel.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np

from fuzzyevo.fuzzy.catalog import catalog
from fuzzyevo.fuzzy.compiled import compile_rulesets, infer_batch
from fuzzyevo.fuzzy.language import parse_ruleset

#: The benchmark ruleset: 10 rules over 2 inputs, in the style of the paper's rules.
TEN_RULES = """
IF goal-dir IS LEFT AND time-till-collision IS NOW THEN steer-dir IS RIGHT
IF goal-dir IS SMALL_LEFT AND time-till-collision IS SOON THEN steer-dir IS SMALL_RIGHT
IF goal-dir IS CENTER AND time-till-collision IS DISTANT THEN steer-dir IS CENTER
IF goal-dir IS SMALL_RIGHT THEN steer-dir IS SMALL_LEFT
IF goal-dir IS RIGHT AND time-till-collision IS NOT NOW THEN steer-dir IS LEFT
IF goal-dir IS BACK_LEFT THEN steer-dir IS VERY LEFT
IF goal-dir IS BACK_RIGHT THEN steer-dir IS RIGHT
IF time-till-collision IS REAL_SOON THEN steer-dir IS LEFT
IF time-till-collision IS LONG_TIME AND goal-dir IS VERY CENTER THEN steer-dir IS CENTER
IF goal-dir IS NOT CENTER AND time-till-collision IS SOON THEN steer-dir IS RIGHT
"""


def median_rate(work: Callable[[], Any], items: int, repeats: int) -> float:
    """Items per second: the median of ``repeats`` timed calls (after one warm-up call)."""
    work()
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        work()
        times.append(time.perf_counter() - started)
    return items / float(np.median(times))


def inference_figures(n_states: int = 1_000_000, repeats: int = 5) -> dict[str, float]:
    ruleset = parse_ruleset(TEN_RULES, "bench", known=catalog())
    pack = compile_rulesets([ruleset])
    rng = np.random.default_rng(0)
    states = np.column_stack([rng.uniform(v.low, v.high, n_states) for v in ruleset.inputs])
    figures = {
        "inference_10_rules_2_inputs_one_core_per_s": median_rate(
            lambda: infer_batch(pack, states), n_states, repeats
        ),
        "inference_10_rules_2_inputs_per_state_kernel_one_core_per_s": median_rate(
            lambda: infer_batch(pack, states, per_state=True), n_states, repeats
        ),
    }
    if nb.config.NUMBA_NUM_THREADS > 1:
        figures["inference_10_rules_2_inputs_all_cores_per_s"] = median_rate(
            lambda: infer_batch(pack, states, parallel=True), n_states, repeats
        )
    return figures


def machine() -> dict[str, Any]:
    return {
        "cpu": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "numba_threads": nb.config.NUMBA_NUM_THREADS,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": nb.__version__,
    }


def run_benchmarks(repeats: int = 5) -> dict[str, Any]:
    return {"machine": machine(), **inference_figures(repeats=repeats)}


def format_report(figures: dict[str, Any]) -> str:
    lines = [f"machine: {figures['machine']}"]
    for key, value in figures.items():
        if key != "machine":
            lines.append(f"{key:<64} {value / 1e6:8.2f} M")
    return "\n".join(lines)
