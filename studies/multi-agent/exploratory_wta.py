"""The exploratory multi-agent study under winner-take-all in 3D
(docs/multi-agent/exploratory-wta-3d.md, committed with this script before its first
run): the runs of experiments/multi-agent-wta-3d.toml against the seeds' state-free
baselines, decided by the page's rules E1 to E3. It departs from the decision rule of
docs/multi-agent/criteria.md (widening 6 qualified in 3D only) and says so.

    fuzzyevo run experiments/multi-agent-wta-3d.toml --db results/wta-3d.db --workers 2
    NUMBA_NUM_THREADS=1 python studies/multi-agent/exploratory_wta.py results/wta-3d.db \
        > docs/multi-agent/exploratory-wta-3d-output.md

The database's runs are committed as docs/multi-agent/exploratory-wta-3d-runs/runs.csv
(the database itself, 25 MB, is not); given that file instead, the script gives the
same output.

Per task (``ca-gs-ma``, ``ca-gs-ra-ma``; 3D, K = 4, the 40 standard team worlds) and
seed, the baselines are scored on the seed's testing fold (the GE run's): the best
constant composite (the best of the 5^n by mean team fitness over the seed's training
and validation folds, the first in ``constant_terms`` order on ties), the equal-DOA
composite and widening 6's hand-made composite, all over studies/multi-agent/wta/'s
hierarchies. The rules (``decide``):

- E1, per evolved configuration (monolithic and the four levels) against the seed's
  best constant, paired by seed: **better** when a one-sided Wilcoxon signed-rank
  test says its Best-of-Run testing fitness is the larger, **worse** when the
  opposite one says it is the smaller (each Holm-corrected over the five
  configurations, p < 0.05), else **equivalent** when a paired TOST puts the mean
  difference within +-M(n) (``fuzzyevo.report.protocol.equivalence_margin``: 21.9 at
  n = 30), else **undecided**.
- E2, the four levels: **the level matters** when a Friedman test over them, blocked
  by seed (a seed's runs share their folds), gives p < 0.05; **no difference shown**
  when every pair of levels is equivalent by paired TOST within +-M(n); else
  **inconclusive**.
- E3, each level against the monolithic controller, paired by seed: one-sided
  Wilcoxon, Holm-corrected over the four levels, p < 0.05.
"""

from __future__ import annotations

import csv
import sqlite3
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy import stats

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.experiment.baselines import constant_ruleset, constant_terms
from fuzzyevo.report.protocol import equivalence_margin
from fuzzyevo.report.statistics import holm, tost_paired, wilcoxon_paired
from fuzzyevo.world.environments import EnvironmentBatch, fold_indices
from fuzzyevo.world.params import WorldParams

HERE = Path(__file__).resolve().parent
TASKS = {"ca-gs-ma": "ca-gs-aa", "ca-gs-ra-ma": "ca-gs-ra-aa"}
LEVELS = ("full", "large", "medium", "small")
EVOLVED = ("monolithic", *LEVELS)
DIMS, AGENTS = 3, 4
ALPHA = 0.05
EFFECTIVE = 130.0


@dataclass(frozen=True)
class Baselines:
    """Per seed, scored on its testing fold."""

    best_constant: dict[int, float]
    best_terms: dict[int, tuple[str, ...]]
    equal: dict[int, float]
    handmade: dict[int, float]


def world_scores(
    task_name: str, rulesets: list, tree, dims: int = DIMS, agents: int = AGENTS
) -> np.ndarray:
    """(rulesets, 40): each ruleset's team fitness in each standard team world of
    ``agents`` agents."""
    task = get_task(task_name)
    world = task.team_world(replace(WorldParams(), agents=agents))
    batch = EnvironmentBatch.of(task_environments(task, dims, world))
    result = Controller(task, dims, "hierarchy", tree).run(rulesets, batch, world)
    # the batch holds one entry per agent, a team world's agents side by side
    worlds = len(batch) // agents
    return result.fitness.reshape(len(rulesets), worlds, agents).mean(axis=2)


def baselines(
    task_name: str,
    folds: Mapping[int, tuple[int, int, int]],
    dims: int = DIMS,
    hierarchy: Path | None = None,
    agents: int = AGENTS,
) -> Baselines:
    """The seeds' baselines; ``folds``: seed -> (training, validation, testing), over
    ``hierarchy`` (this study's: the sixth step's of the task) in ``dims``, in teams of
    ``agents``."""
    task = get_task(task_name)
    tree = resolve_hierarchy(hierarchy or HERE / "wta" / f"{TASKS[task_name]}.toml")
    terms = constant_terms(task)
    constants = world_scores(
        task_name, [constant_ruleset(task, dims, t) for t in terms], tree, dims, agents
    )
    (hand,) = world_scores(task_name, [example_composite(task, dims, tree)], tree, dims, agents)
    equal = constants[terms.index(("FULL",) * len(task.primitives))]
    best, best_terms, equal_by, hand_by = {}, {}, {}, {}
    for seed, (train, validation, test) in folds.items():
        chosen = fold_indices(train) + fold_indices(validation)
        tested = fold_indices(test)
        i = int(np.argmax(constants[:, chosen].mean(axis=1)))  # the first of equal maxima
        best[seed] = float(constants[i, tested].mean())
        best_terms[seed] = terms[i]
        equal_by[seed] = float(equal[tested].mean())
        hand_by[seed] = float(hand[tested].mean())
    return Baselines(best, best_terms, equal_by, hand_by)


def e1(runs: Mapping[str, Sequence[float]], baseline: Sequence[float]) -> dict[str, str]:
    """Rule E1: each configuration against the paired baseline."""
    names = list(runs)
    greater = [wilcoxon_paired(runs[n], baseline, "greater").p for n in names]
    less = [wilcoxon_paired(runs[n], baseline, "less").p for n in names]
    better, worse = holm(greater), holm(less)
    margin = equivalence_margin(len(baseline))
    found = {}
    for name, b, w in zip(names, better, worse, strict=True):
        if b < ALPHA:
            found[name] = "better"
        elif w < ALPHA:
            found[name] = "worse"
        elif tost_paired(runs[name], baseline, margin).equivalent:
            found[name] = "equivalent"
        else:
            found[name] = "undecided"
    return found


def e2(levels: Mapping[str, Sequence[float]]) -> tuple[str, float]:
    """Rule E2 over the levels (paired by seed); its verdict and Friedman's p."""
    values = [np.asarray(v, dtype=float) for v in levels.values()]
    p = float(stats.friedmanchisquare(*values).pvalue)
    if p < ALPHA:
        return "the level matters", p
    margin = equivalence_margin(len(values[0]))
    pairs = [(a, b) for i, a in enumerate(values) for b in values[i + 1 :]]
    if all(tost_paired(a, b, margin).equivalent for a, b in pairs):
        return "no difference shown", p
    return "inconclusive", p


def e3(levels: Mapping[str, Sequence[float]], monolithic: Sequence[float]) -> dict[str, bool]:
    """Rule E3: each level above the monolithic controller."""
    names = list(levels)
    adjusted = holm([wilcoxon_paired(levels[n], monolithic, "greater").p for n in names])
    return {name: bool(q < ALPHA) for name, q in zip(names, adjusted, strict=True)}


def read_runs(path: Path) -> dict[str, dict[str, dict[int, tuple[float, tuple[int, int, int]]]]]:
    """task -> controller -> seed -> (BoR testing fitness, its folds), finished runs,
    from a results database or from the committed CSV of its runs
    (docs/multi-agent/exploratory-wta-3d-runs/runs.csv, finished runs only)."""
    found: dict[str, dict[str, dict[int, tuple[float, tuple[int, int, int]]]]] = {}
    if path.suffix == ".csv":
        with path.open(newline="") as handle:
            rows = [
                (
                    r["task"],
                    r["controller"],
                    int(r["seed"]),
                    float(r["bor_test"]),
                    int(r["train_fold"]),
                    int(r["validation_fold"]),
                    int(r["test_fold"]),
                )
                for r in csv.DictReader(handle)
                if int(r["dims"]) == DIMS
            ]
    else:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as connection:
            rows = connection.execute(
                "SELECT task, controller, seed, bor_test, train_fold, validation_fold,"
                " test_fold FROM runs WHERE status = 'done' AND dims = ?",
                (DIMS,),
            ).fetchall()
    for task, controller, seed, test, train, validation, tested in rows:
        entry = (float(test), (int(train), int(validation), int(tested)))
        found.setdefault(task, {}).setdefault(controller, {})[int(seed)] = entry
    return found


def describe(values: Sequence[float]) -> str:
    v = np.asarray(values, dtype=float)
    share = float(np.mean(v >= EFFECTIVE))
    return f"{np.mean(v):.1f} (median {np.median(v):.1f}, {share:.0%} effective)"


def verdict_lines(
    by: Mapping[str, Mapping[int, tuple[float, tuple[int, int, int]]]],
    seeds: Sequence[int],
    base: Baselines,
    rule: str,
    handmade: str,
) -> list[str]:
    """One case's table and its verdicts under the rules named ``rule``1 to 3 (this
    study's E, the confirmatory study's S): ``by`` controller -> seed -> (fitness, folds)."""
    fitness = {c: [by[c][s][0] for s in seeds] for c in EVOLVED}
    constant = [base.best_constant[s] for s in seeds]
    lines = ["| controller | BoR testing fitness: mean (median, share effective) |", "|---|---|"]
    lines += [f"| {c} | {describe(fitness[c])} |" for c in EVOLVED]
    lines += [
        f"| best constant (chosen per seed) | {describe(constant)} |",
        f"| equal DOAs | {describe([base.equal[s] for s in seeds])} |",
        f"| {handmade} | {describe([base.handmade[s] for s in seeds])} |",
    ]
    chosen = sorted({base.best_terms[s] for s in seeds})
    lines.append(
        f"\nBest constants chosen: {', '.join('(' + ', '.join(t) + ')' for t in chosen)}.\n"
    )
    margin = equivalence_margin(len(seeds))
    lines.append(f"{rule}1 (against the best constant, margin +-{margin:.1f}):")
    lines += [f"- {c}: {verdict}" for c, verdict in e1(fitness, constant).items()]
    verdict, p = e2({c: fitness[c] for c in LEVELS})
    lines.append(f"\n{rule}2 (the four levels): {verdict} (Friedman p = {p:.3g}).\n")
    lines.append(f"{rule}3 (each level above the monolithic controller):")
    above = e3({c: fitness[c] for c in LEVELS}, fitness["monolithic"])
    lines += [f"- {c}: {'yes' if yes else 'no'}" for c, yes in above.items()]
    return [*lines, ""]


def main(argv: list[str]) -> int:
    if len(argv) != 1 or not Path(argv[0]).is_file():
        print("exploratory_wta.py: give one results database or runs CSV", file=sys.stderr)
        return 2
    runs = read_runs(Path(argv[0]))
    print("# The exploratory multi-agent study under winner-take-all, 3D: output\n")
    print(
        "Made by `python studies/multi-agent/exploratory_wta.py DB` (its docstring and "
        "docs/multi-agent/exploratory-wta-3d.md state the rules, fixed before the run). "
        "Winner-take-all fusion is ours, not the paper's. Fitness: BoR testing fitness "
        f"(team fitness, mean over the testing fold's team worlds); effective: >= {EFFECTIVE:g}.\n"
    )
    for task_name in TASKS:
        by = runs.get(task_name, {})
        seeds = sorted(set.intersection(*(set(by.get(c, {})) for c in EVOLVED)))
        if not seeds:
            print(f"## {task_name} 3D\n\nNo seed has every configuration finished.\n")
            continue
        base = baselines(task_name, {s: by["full"][s][1] for s in seeds})
        print(f"## {task_name} 3D, K = {AGENTS}: {len(seeds)} seeds\n")
        print("\n".join(verdict_lines(by, seeds, base, "E", "hand-made (widening 6)")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
