"""Who was near the passage composites' agents that ended in a wall, read after the
fourth widening step (docs/multi-agent/widening-4.md) and before the fifth was stated
(docs/multi-agent/widening-5.md, "Why this step"): per corridor task and dims, with
K = 4 in the 40 standard team worlds, each agent of the hand-made composite that
ended in an obstacle collision, and the nearest other agent of its team (centre to
centre, over the agent's last 30 steps; another agent counts while it runs): within
4 or not, and if so of the other group (oncoming) or of its own. Not a measurement
of any step.

    NUMBA_NUM_THREADS=1 python studies/multi-agent/passage/who_was_near.py
"""

from __future__ import annotations

import numpy as np
from handmade_runs import recorded_runs

from fuzzyevo.world.simulator import COLLISION

#: the agent's last steps looked at, and what counts as near (centre to centre: the
#: agents' sensors reach 3, they collide below 1)
LAST_STEPS, NEAR = 30, 4.0


def nearest(result, a: int, k: int) -> tuple[float, bool]:
    """The least distance from agent ``a`` to another running agent of its team over
    its last steps, and whether that agent is of the other group (the first
    ``ceil(k / 2)`` members start at ``x < 0``, the rest at ``x > 0``)."""
    end, path = int(result.steps[a]), result.trajectories
    first = (k + 1) // 2
    best, oncoming = np.inf, False
    for b in range((a // k) * k, (a // k + 1) * k):
        if b == a:
            continue
        for t in range(max(0, end - LAST_STEPS), min(end, int(result.steps[b])) + 1):
            d = float(np.linalg.norm(path[a, t] - path[b, t]))
            if d < best:
                best, oncoming = d, ((a % k) < first) != ((b % k) < first)
    return best, oncoming


def main(k: int = 4) -> None:
    for name, dims, result in recorded_runs(k):
        walls = [a for a in range(len(result.outcome)) if result.outcome[a] == COLLISION]
        found = [nearest(result, a, k) for a in walls]
        oncoming = sum(1 for d, other in found if d < NEAR and other)
        own = sum(1 for d, other in found if d < NEAR and not other)
        print(
            f"{name} {dims}D, K = {k}: {len(walls)} of {len(result.outcome)} agents "
            f"in obstacle collisions; another agent within {NEAR:g} in their last "
            f"{LAST_STEPS} steps, the nearest of the other group: {oncoming}, of their "
            f"own group: {own}; none within {NEAR:g}: {len(walls) - oncoming - own}",
            flush=True,
        )


if __name__ == "__main__":
    main()
