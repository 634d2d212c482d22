"""A bench case's share of the reference loop over many paired calls, to tell one
kernel change from another on a noisy machine (``fuzzyevo bench`` takes 5 pairs a
figure; a change worth a few percent needs more).

    NUMBA_NUM_THREADS=1 python studies/performance/paired_shares.py [--pairs N] [CASE ...]

CASE is one of fuzzyevo.bench.SIMULATOR_CASES (default: both hierarchy cases), at
batch 200, one core. Each pair times the reference loop, then the case, right after
it; the line gives the median of the pairs' ratios with their range, and a checksum
of the case's fitness (its hex float: a change that keeps the results to the bit
keeps it).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from fuzzyevo.bench import SIMULATOR_CASES, bench_case, reference_work


def paired_shares(case: str, pairs: int) -> tuple[str, list[float]]:
    """The fitness checksum of ``case`` and its share of the reference per pair."""
    reference, reference_steps = reference_work()
    reference()
    controller, rulesets, envs, params = bench_case(case, 200)
    result = controller.run(rulesets, envs, params)
    steps = int(result.steps.sum())
    shares = []
    for _ in range(pairs):
        started = time.perf_counter()
        reference()
        middle = time.perf_counter()
        controller.run(rulesets, envs, params)
        stopped = time.perf_counter()
        shares.append((steps / (stopped - middle)) / (reference_steps / (middle - started)))
    return float(result.fitness.sum()).hex(), shares


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("cases", nargs="*", metavar="CASE")
    parser.add_argument("--pairs", type=int, default=25)
    args = parser.parse_args(argv)
    unknown = [c for c in args.cases if c not in SIMULATOR_CASES]
    if unknown or args.pairs < 1:
        problem = (
            f"no bench case {', '.join(map(repr, unknown))}; the cases are "
            f"{', '.join(SIMULATOR_CASES)}"
            if unknown
            else "--pairs must be at least 1"
        )
        print(f"paired_shares.py: {problem}", file=sys.stderr)
        raise SystemExit(2)
    for case in args.cases or [c for c in SIMULATOR_CASES if c.startswith("hierarchy")]:
        checksum, shares = paired_shares(case, args.pairs)
        print(
            f"{case}: {np.median(shares):.3f} of the reference (median of {len(shares)} "
            f"pairs, {min(shares):.3f} to {max(shares):.3f}); fitness checksum {checksum}"
        )


if __name__ == "__main__":
    main()
