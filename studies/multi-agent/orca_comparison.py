"""The evolved teams beside ORCA (docs/multi-agent/orca-comparison.md, committed with
this script before the comparison was first computed): 2D, ``ca-gs-ma`` and
``ca-gs-ra-ma``, teams of 4 or 8, seeds 30 to 59, on each seed's testing fold, every
evolved configuration's Best-of-Run, the hand-made composite and the seed's best
constant composite beside ORCA; the first six against ORCA by the page's rule O1 (the
best constant is shown, not judged).

    NUMBA_NUM_THREADS=1 python studies/multi-agent/orca_comparison.py \\
        docs/multi-agent/study-wta-runs/runs.csv > docs/multi-agent/orca-comparison-k4-output.md
    NUMBA_NUM_THREADS=1 python studies/multi-agent/orca_comparison.py --agents 8 \\
        docs/multi-agent/study-wta-k8-runs/runs.csv > docs/multi-agent/orca-comparison-k8-output.md

A results database instead of the runs CSV gives the same output. Each BoR is replayed
from its phenotype over its run's specification (from the study's experiment file),
and the replay must give the stored testing fitness within 1e-9, and the hand-made and
best constant composites the study's baselines (``exploratory_wta.baselines``), or the
script stops.
"""

from __future__ import annotations

import csv
import json
import math
import sqlite3
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from exploratory_wta import ALPHA, EVOLVED, baselines  # noqa: E402
from study_wta import CASES, SEEDS, TEAM_SIZES  # noqa: E402

from fuzzyevo.behaviors.controllers import Controller  # noqa: E402
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy  # noqa: E402
from fuzzyevo.behaviors.tasks import example_composite, get_task  # noqa: E402
from fuzzyevo.experiment.baselines import constant_ruleset  # noqa: E402
from fuzzyevo.experiment.evolution import context  # noqa: E402
from fuzzyevo.experiment.grid import load_experiment  # noqa: E402
from fuzzyevo.report.protocol import equivalence_margin  # noqa: E402
from fuzzyevo.report.statistics import holm, tost_paired, wilcoxon_paired  # noqa: E402
from fuzzyevo.world.orca_team import run_orca  # noqa: E402
from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL, TIMEOUT  # noqa: E402
from fuzzyevo.world.teams import team_outcomes  # noqa: E402

REPO = HERE.parents[1]
EXPERIMENTS = {
    4: REPO / "experiments" / "multi-agent-wta.toml",
    8: REPO / "experiments" / "multi-agent-wta-k8.toml",
}
TASKS = ("ca-gs-ma", "ca-gs-ra-ma")
DIMS = 2
#: The six O1 compares with ORCA, in the order of the output.
COMPARED = (*EVOLVED, "hand-made")
#: O1's measures: (key, margin, which direction is the better)
MEASURES = (
    ("at_goal", 0.10, "above"),
    ("agent_collisions", 0.05, "below"),
    ("fitness", None, "above"),
)
#: The compared controllers whose values depend on the testing fold only.
DETERMINISTIC = ("hand-made",)
#: How far a replayed BoR may be from the stored testing fitness.
REPLAY_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Outcomes:
    """One controller on one seed's testing fold."""

    fitness: float
    at_goal: float
    agent_collisions: float
    obstacle_collisions: float
    timeouts: float
    makespan: float
    completed_makespan: float  # nan when no team world was completed
    completed: int  # team worlds in which every agent reached its goal
    worlds: int  # team worlds in the fold


def outcomes(outcome: np.ndarray, steps: np.ndarray, fitness: np.ndarray, k: int) -> Outcomes:
    """The page's measures of per-agent results (team-major, teams of ``k``)."""
    teams = team_outcomes(outcome, steps, fitness, k)
    done = [t.makespan for t in teams if t.goal == k]
    return Outcomes(
        math.fsum(t.fitness for t in teams) / len(teams),
        float(np.mean(outcome == GOAL)),
        float(np.mean(outcome == AGENT_COLLISION)),
        float(np.mean(outcome == COLLISION)),
        float(np.mean(outcome == TIMEOUT)),
        float(np.mean([t.makespan for t in teams])),
        float(np.mean(done)) if done else math.nan,
        len(done),
        len(teams),
    )


Row = tuple[float, str, tuple[int, int, int]]  # BoR testing fitness, phenotype, folds


def read_runs(path: Path, agents: int) -> dict[tuple[str, str, int], Row]:
    """(task, controller, seed) -> the finished 2D run of the study's seeds, from a
    results database (its runs in teams of ``agents``) or its runs CSV."""
    keys = ("task", "dims", "controller", "seed", "bor_test", "bor_phenotype")
    folds = ("train_fold", "validation_fold", "test_fold")
    if path.suffix == ".csv":
        with path.open(newline="") as handle:
            rows = [
                tuple(r[k] for k in keys + folds)
                for r in csv.DictReader(handle)
                if r.get("status", "done") == "done"
            ]
    else:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as connection:
            rows = [
                row[:-1]
                for row in connection.execute(
                    f"SELECT {', '.join(keys + folds)}, spec FROM runs WHERE status = 'done'"
                )
                if json.loads(row[-1]).get("world", {}).get("agents", 1) == agents
            ]
    found = {}
    for task, dims, controller, seed, test, phenotype, train, validation, tested in rows:
        if int(dims) == DIMS and task in TASKS and int(seed) in SEEDS:
            found[(task, controller, int(seed))] = (
                float(test),
                phenotype,
                (int(train), int(validation), int(tested)),
            )
    return found


def _held(got: Outcomes, expected: float, what: str, source: str) -> Outcomes:
    """``got``, once its team fitness is ``expected`` within the tolerance; else stop."""
    if abs(got.fitness - expected) > REPLAY_TOLERANCE:
        raise SystemExit(
            f"orca_comparison.py: {what}: the replay gives {got.fitness!r}, {source} {expected!r}"
        )
    return got


def measure_case(
    task_name: str, agents: int, runs: Mapping[tuple[str, str, int], Row]
) -> dict[str, dict[int, Outcomes]]:
    """controller -> seed -> its outcomes on the seed's testing fold, for the seeds
    with every evolved configuration finished."""
    specs = {
        (s.task, s.controller, s.seed): s
        for s in load_experiment(EXPERIMENTS[agents]).specs
        if s.dims == DIMS
    }
    seeds = [s for s in SEEDS if all((task_name, c, s) in runs for c in EVOLVED)]
    found: dict[str, dict[int, Outcomes]] = {c: {} for c in (*COMPARED, "best constant", "ORCA")}
    if not seeds:
        return found
    hierarchy = CASES[(task_name, DIMS)]
    tree = resolve_hierarchy(hierarchy)
    task = get_task(task_name)
    folds = {s: runs[(task_name, "full", s)][2] for s in seeds}
    base = baselines(task_name, folds, DIMS, hierarchy, agents)
    hand = example_composite(task, DIMS, tree)
    hierarchy_controller = Controller(task, DIMS, "hierarchy", tree)
    for seed in seeds:
        ctx = context(specs[(task_name, "full", seed)])
        world = ctx.world
        for controller in EVOLVED:
            stored, phenotype, _ = runs[(task_name, controller, seed)]
            run_ctx = context(specs[(task_name, controller, seed)])
            result = run_ctx.controller.run([run_ctx.ruleset(phenotype)], run_ctx.test, world)
            found[controller][seed] = _held(
                outcomes(result.outcome, result.steps, result.fitness, agents),
                stored,
                f"{task_name} {controller} seed {seed}",
                "the run stored",
            )
        for name, ruleset, study in (
            ("hand-made", hand, base.handmade[seed]),
            (
                "best constant",
                constant_ruleset(task, DIMS, base.best_terms[seed]),
                base.best_constant[seed],
            ),
        ):
            result = hierarchy_controller.run([ruleset], ctx.test, world)
            found[name][seed] = _held(
                outcomes(result.outcome, result.steps, result.fitness, agents),
                study,
                f"{task_name} {name} seed {seed}",
                "the study's baseline",
            )
        outcome, steps, fitness = run_orca(ctx.test, task.scored(world))
        found["ORCA"][seed] = outcomes(outcome, steps, fitness, agents)
    return found


def o1(values: Mapping[str, Sequence[float]], orca: Sequence[float], margin: float, better: str):
    """Rule O1 for one measure: each of ``values`` against ORCA, paired by seed."""
    names = list(values)
    above = holm([wilcoxon_paired(values[n], orca, "greater").p for n in names])
    below = holm([wilcoxon_paired(values[n], orca, "less").p for n in names])
    verdicts = {}
    for name, a, b in zip(names, above, below, strict=True):
        if a < ALPHA:
            verdicts[name] = "above ORCA" + (" (better)" if better == "above" else " (worse)")
        elif b < ALPHA:
            verdicts[name] = "below ORCA" + (" (better)" if better == "below" else " (worse)")
        elif tost_paired(values[name], orca, margin).equivalent:
            verdicts[name] = f"equivalent (within +-{margin:g})"
        else:
            verdicts[name] = "undecided"
    return verdicts


def _share(x: float) -> str:
    return f"{100 * x:.0f}%"


def case_lines(
    title: str, found: Mapping[str, Mapping[int, Outcomes]], test_folds: Mapping[int, int]
) -> list[str]:
    """The case's table and O1's verdicts; ``test_folds``: seed -> its testing fold."""
    seeds = sorted(found["ORCA"])
    if not seeds:
        return [f"## {title}", "", "No seed has every configuration finished.", ""]
    lines = [
        f"## {title}: {len(seeds)} seeds",
        "",
        "| controller | team fitness | at goal | agent coll. | obstacle coll. | time-outs "
        "| makespan (median) | completed worlds: makespan (median; seeds, worlds) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, by in found.items():
        o = [by[s] for s in seeds]
        done = [x.completed_makespan for x in o if x.completed]
        of = f"{sum(x.completed for x in o)} of {sum(x.worlds for x in o)} worlds"
        completed = (
            f"{np.mean(done):.0f} ({np.median(done):.0f}; {len(done)} seeds, {of})"
            if done
            else f"- (0 seeds, {of})"
        )
        lines.append(
            f"| {name} | {np.mean([x.fitness for x in o]):.1f} "
            f"| {_share(np.mean([x.at_goal for x in o]))} "
            f"| {_share(np.mean([x.agent_collisions for x in o]))} "
            f"| {_share(np.mean([x.obstacle_collisions for x in o]))} "
            f"| {_share(np.mean([x.timeouts for x in o]))} "
            f"| {np.mean([x.makespan for x in o]):.0f} ({np.median([x.makespan for x in o]):.0f}) "
            f"| {completed} |"
        )
    lines += [
        "",
        "Means (medians) over the seeds; shares of the testing folds' agents. Completed "
        "worlds: team worlds in which every agent reached its goal; their makespan is, per "
        "seed, the mean over the seed's completed worlds, then the mean (median) of that "
        "over the seeds that have one.",
        "",
    ]
    orca = found["ORCA"]
    distinct = len({test_folds[s] for s in seeds})
    for key, margin, better in MEASURES:
        m = equivalence_margin(len(seeds)) if margin is None else margin
        values = {n: [getattr(found[n][s], key) for s in seeds] for n in COMPARED}
        verdicts = o1(values, [getattr(orca[s], key) for s in seeds], m, better)
        lines.append(f"O1, {key.replace('_', ' ')} (margin +-{m:.3g}):")
        lines += [
            f"- {n}: {v}"
            + (f"; pseudo-replicated ({distinct} folds)" if n in DETERMINISTIC else "")
            for n, v in verdicts.items()
        ]
        lines.append("")
    lines += [
        f"The hand-made composite and ORCA are deterministic: their {len(seeds)} values are "
        f"those of {distinct} testing folds, each counted once per seed that tests on it, so "
        "the hand-made composite's O1 tests count "
        f"{distinct} differences as {len(seeds)} (its verdicts are marked pseudo-replicated); "
        "the evolved runs differ from seed to seed.",
        "",
    ]
    return lines


def main(argv: list[str]) -> int:
    agents = 4
    if argv[:1] == ["--agents"]:
        if len(argv) < 2 or argv[1] not in {str(k) for k in TEAM_SIZES}:
            print("orca_comparison.py: --agents takes 4 or 8", file=sys.stderr)
            return 2
        agents, argv = int(argv[1]), argv[2:]
    if len(argv) != 1 or not Path(argv[0]).is_file():
        print("orca_comparison.py: give one results database or runs CSV", file=sys.stderr)
        return 2
    runs = read_runs(Path(argv[0]), agents)
    flag = "" if agents == 4 else f"--agents {agents} "
    print(f"# The evolved teams beside ORCA, teams of {agents}: output\n")
    print(
        f"Made by `python studies/multi-agent/orca_comparison.py {flag}RUNS` (its docstring "
        "and docs/multi-agent/orca-comparison.md state the measures and rule O1, fixed "
        "before the first computation). 2D; winner-take-all fusion and COLLISIONAVOIDANCE "
        "v3 are ours, not the paper's; ORCA ignores hazards, which `ca-gs-ra-ma`'s "
        "fitness charges. Every evolved BoR was replayed and gave its stored testing "
        "fitness, and the hand-made and best constant composites the study's baselines.\n"
    )
    for task_name in TASKS:
        found = measure_case(task_name, agents, runs)
        test_folds = {s: r[2][2] for (t, c, s), r in runs.items() if t == task_name and c == "full"}
        title = f"{task_name} {DIMS}D, K = {agents}"
        print("\n".join(case_lines(title, found, test_folds)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
