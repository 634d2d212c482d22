"""The evolved-primitives study, beyond the generic report: are evolved primitives as
reusable as hand-made ones, and does a primitive's own score say how well it reuses?

    python docs/evolved-primitives/analysis.py RESULTS.db > docs/evolved-primitives/analysis.md

For each primitive task and dims: each seed's evolved primitive (its Best-of-Run
testing fitness) against the hand-made primitive scored on the same testing fold
(paired Wilcoxon). For each composite (dims, controller): the composite over that
seed's evolved primitives against the one over the hand-made primitives, same seed
(paired Wilcoxon; TOST equivalence with a margin of 10 fitness points; goal shares),
and Spearman's correlation between each evolved primitive's own testing fitness and
the composite's. Reads the database through the report's loader (read-only).
"""

from __future__ import annotations

import sys
from collections import defaultdict

import numpy as np
from scipy import stats

from fuzzyevo.behaviors.evaluation import run_simulation
from fuzzyevo.report.data import Run, load
from fuzzyevo.report.statistics import tost_paired, wilcoxon_paired
from fuzzyevo.world.environments import fold_indices
from fuzzyevo.world.params import WorldParams

MARGIN = 10.0  # fitness points within which two composites count as equivalent
GOAL = 100.0  # a test episode at or above this reached the goal


def fmt(p: float) -> str:
    return f"{p:.2g}" if p < 0.001 else f"{p:.3f}"


def hand_made_on_fold(task: str, dims: int, fold: int, world: WorldParams) -> float:
    report = run_simulation(task, dims, "primitive", None, list(fold_indices(fold)), world)
    return float(np.mean(report.result.fitness))


def evolved_part(hierarchy: dict | None) -> str:
    """Which primitives a composite's hierarchy took from evolution ("" for none), from
    the hierarchy's name (``ca-gs-ra, goal-seek from evolve-goal-seek, ...``)."""
    if hierarchy is None:
        return ""
    parts = [p.strip() for p in hierarchy["name"].split(",")[1:]]
    return " + ".join(p.split(" from ")[0] for p in parts if " from " in p)


def main(path: str) -> None:
    data = load(path)
    world = WorldParams(**data.runs[0].spec["world"])
    primitive_runs: dict[tuple[str, int], dict[int, Run]] = defaultdict(dict)
    composites: dict[tuple[int, str, str], dict[int, Run]] = defaultdict(dict)
    for run in data.runs:
        hierarchy = run.spec.get("hierarchy")
        if run.controller.startswith("primitive"):
            primitive_runs[(run.task, run.dims)][run.seed] = run
        else:
            composites[(run.dims, run.controller, evolved_part(hierarchy))][run.seed] = run
    print("# Evolved primitives reused: the analysis\n")
    print(f"Database `{path.rsplit('/', 1)[-1]}`, {len(data.runs)} runs.")
    print("\n## The primitives in their own tasks\n")
    print(
        "| task | dims | seeds | evolved: median (mean) "
        "| hand-made on the same folds: median (mean) | paired Wilcoxon p |"
    )
    print("|---|---|---|---|---|---|")
    own: dict[tuple[str, int], dict[int, float]] = {}
    for (task, dims), runs in sorted(primitive_runs.items()):
        seeds = sorted(runs)
        evolved = np.array([runs[s].bor_test for s in seeds])
        hand = np.array([hand_made_on_fold(task, dims, runs[s].folds[2], world) for s in seeds])
        own[(task, dims)] = {s: runs[s].bor_test for s in seeds}
        test = wilcoxon_paired(evolved, hand)
        print(
            f"| {task} | {dims}D | {len(seeds)} | {np.median(evolved):.1f} ({evolved.mean():.1f}) "
            f"| {np.median(hand):.1f} ({hand.mean():.1f}) | {fmt(test.p)} |"
        )
    print("\n## Composites over evolved primitives against over hand-made ones\n")
    print(
        "Same seeds, so the same folds and the same random streams: the pairs differ only "
        f"in the primitives. Equivalence: TOST at ±{MARGIN:g} points (both one-sided tests "
        "at 0.05).\n"
    )
    print(
        "| dims | level | evolved primitives | pairs | over them: median (mean), goal "
        "| hand-made: median (mean), goal | median difference | Wilcoxon p "
        "| equivalent within ±10 |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    correlations = []
    for dims, controller, which in sorted(composites):
        if not which:
            continue
        evolved_runs, hand_runs = (
            composites[(dims, controller, which)],
            composites[(dims, controller, "")],
        )
        seeds = sorted(set(evolved_runs) & set(hand_runs))
        if not seeds:
            continue
        e = np.array([evolved_runs[s].bor_test for s in seeds])
        h = np.array([hand_runs[s].bor_test for s in seeds])
        goal_e = np.mean(
            [x >= GOAL for s in seeds for x in evolved_runs[s].bor_test_per_environment]
        )
        goal_h = np.mean([x >= GOAL for s in seeds for x in hand_runs[s].bor_test_per_environment])
        test = wilcoxon_paired(e, h)
        equivalent = tost_paired(e, h, MARGIN)
        print(
            f"| {dims}D | {controller} | {which} | {len(seeds)} | "
            f"{np.median(e):.1f} ({e.mean():.1f}), "
            f"{goal_e:.0%} | {np.median(h):.1f} ({h.mean():.1f}), {goal_h:.0%} | "
            f"{np.median(e - h):+.1f} | {fmt(test.p)} | "
            f"{'yes' if equivalent.equivalent else 'no'} (p {fmt(equivalent.p)}) |"
        )
        for (task, task_dims), scores in sorted(own.items()):
            if task_dims != dims or which.count("+") < 2:  # with all three evolved only
                continue
            both = [s for s in seeds if s in scores]
            rho, p = stats.spearmanr(
                [scores[s] for s in both], [evolved_runs[s].bor_test for s in both]
            )
            correlations.append((dims, controller, task, len(both), float(rho), float(p)))
    print("\n## Does a primitive's own score predict its reuse?\n")
    print(
        "Spearman's rank correlation, over seeds, between each evolved primitive's testing "
        "fitness in its own task and the testing fitness of the composite evolved over "
        "that seed's primitives.\n"
    )
    print("| dims | level | primitive task | seeds | Spearman rho | p |")
    print("|---|---|---|---|---|---|")
    for dims, controller, task, n, rho, p in correlations:
        print(f"| {dims}D | {controller} | {task} | {n} | {rho:+.2f} | {fmt(p)} |")


if __name__ == "__main__":
    main(sys.argv[1])
