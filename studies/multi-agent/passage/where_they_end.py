"""Where the passage composites' agents end, read after the fourth widening step's
measurement (docs/multi-agent/widening-4.md, "What it found"): per corridor task and
dims, with K = 4 in the 40 standard team worlds, the outcomes of the hand-made
composite and, for each outcome but the goal, the distance of the final positions
from the plate along the corridor's axis (median, least, most). Not a measurement of
the step.

    NUMBA_NUM_THREADS=1 python studies/multi-agent/passage/where_they_end.py
"""

from __future__ import annotations

import collections

import numpy as np
from handmade_runs import recorded_runs

from fuzzyevo.world.simulator import OUTCOMES


def main(k: int = 4) -> None:
    for name, dims, result in recorded_runs(k):
        ends: dict[str, list[float]] = collections.defaultdict(list)
        for a in range(len(result.outcome)):
            final = result.trajectories[a, result.steps[a]]
            ends[OUTCOMES[result.outcome[a]]].append(abs(float(final[0])))
        counts = {kind: len(xs) for kind, xs in ends.items()}
        where = {
            kind: f"{np.median(xs):.1f} ({min(xs):.1f} to {max(xs):.1f})"
            for kind, xs in ends.items()
            if kind != "goal"
        }
        print(f"{name} {dims}D, K = {k}: {counts}; |x| at the end: {where}")


if __name__ == "__main__":
    main()
