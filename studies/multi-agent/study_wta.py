"""The multi-agent study under winner-take-all (docs/multi-agent/study-wta.md, committed
with this script and experiments/multi-agent-wta.toml before the study's first run):
the runs of the tasks that qualified by the criteria's decision rule against the seeds'
state-free baselines, decided by the page's rules S1 to S3 (the exploratory study's E1
to E3, whose functions and tests these are: studies/multi-agent/exploratory_wta.py).

    fuzzyevo run experiments/multi-agent-wta.toml --db results/multi-agent-wta.db --workers 2
    NUMBA_NUM_THREADS=1 python studies/multi-agent/study_wta.py results/multi-agent-wta.db \\
        > docs/multi-agent/study-wta-output.md

and its teams of 8 (docs/multi-agent/study-wta-k8.md, the same rules, stated after the
teams of 4 had run), with ``--agents 8``:

    fuzzyevo run experiments/multi-agent-wta-k8.toml --db results/multi-agent-wta-k8.db --workers 2
    NUMBA_NUM_THREADS=1 python studies/multi-agent/study_wta.py --agents 8 \\
        results/multi-agent-wta-k8.db > docs/multi-agent/study-wta-k8-output.md

Per case (task, dims, hierarchy: ``CASES``), K = 4 (or 8), the 40 standard team worlds, seeds
30 to 59: each configuration's Best-of-Run testing fitness beside the seed's best
constant composite (chosen on its training and validation folds), the equal-DOA and the
hand-made composite, all scored on the seed's testing fold, then S1 (each configuration
against the best constant), S2 (the four levels: the paper's question) and S3 (each
level against the monolithic ruleset). A database or the CSV of its runs
(``fuzzyevo export DB --csv DIR``: DIR/runs.csv) gives the same output; a database's
runs of another team size are not read (a CSV says no team size: give the right one).
"""

from __future__ import annotations

import csv
import json
import sqlite3
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from exploratory_wta import AGENTS, EFFECTIVE, EVOLVED, baselines, verdict_lines  # noqa: E402

#: The team sizes the criteria qualified (docs/multi-agent/criteria.md).
TEAM_SIZES = (4, 8)

STUDIES = HERE.parent
#: (task, dims) -> the hierarchy its runs and baselines use
CASES = {
    ("ca-gs-ma", 2): STUDIES / "coordination" / "wta_ca" / "v3" / "ca-gs-aa.toml",
    ("ca-gs-ra-ma", 2): STUDIES / "coordination" / "wta_ca" / "v3" / "ca-gs-ra-aa.toml",
    ("ca-gs-ma", 3): HERE / "wta" / "ca-gs-aa.toml",
    ("ca-gs-ra-ma", 3): HERE / "wta" / "ca-gs-ra-aa.toml",
}
SEEDS = tuple(range(30, 60))
Runs = dict[tuple[str, int], dict[str, dict[int, tuple[float, tuple[int, int, int]]]]]


def read_runs(path: Path, agents: int = AGENTS) -> Runs:
    """(task, dims) -> controller -> seed -> (BoR testing fitness, its folds), the
    finished runs of the study's seeds, from a results database (its runs in teams of
    ``agents``) or its runs CSV."""
    if path.suffix == ".csv":
        with path.open(newline="") as handle:
            rows = [
                tuple(r[k] for k in ("task", "dims", "controller", "seed", "bor_test"))
                + tuple(r[k] for k in ("train_fold", "validation_fold", "test_fold"))
                for r in csv.DictReader(handle)
                if r.get("status", "done") == "done"  # a committed CSV holds finished runs
            ]
    else:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as connection:
            rows = [
                row[:-1]
                for row in connection.execute(
                    "SELECT task, dims, controller, seed, bor_test, train_fold,"
                    " validation_fold, test_fold, spec FROM runs WHERE status = 'done'"
                )
                if json.loads(row[-1]).get("world", {}).get("agents", 1) == agents
            ]
    found: Runs = {}
    for task, dims, controller, seed, test, train, validation, tested in rows:
        if int(seed) not in SEEDS or (task, int(dims)) not in CASES:
            continue
        entry = (float(test), (int(train), int(validation), int(tested)))
        found.setdefault((task, int(dims)), {}).setdefault(controller, {})[int(seed)] = entry
    return found


def main(argv: list[str]) -> int:
    agents = AGENTS
    if argv[:1] == ["--agents"]:
        if len(argv) < 2 or argv[1] not in {str(k) for k in TEAM_SIZES}:
            print("study_wta.py: --agents takes 4 or 8", file=sys.stderr)
            return 2
        agents, argv = int(argv[1]), argv[2:]
    if len(argv) != 1 or not Path(argv[0]).is_file():
        print("study_wta.py: give one results database or runs CSV", file=sys.stderr)
        return 2
    runs = read_runs(Path(argv[0]), agents)
    teams = "" if agents == AGENTS else f", teams of {agents}"
    print(f"# The multi-agent study under winner-take-all{teams}: output\n")
    command, page = (
        ("DB", "study-wta.md") if agents == AGENTS else (f"--agents {agents} DB", "study-wta-k8.md")
    )
    print(
        f"Made by `python studies/multi-agent/study_wta.py {command}` (its docstring and "
        f"docs/multi-agent/{page} state the rules, fixed before the run). "
        "Winner-take-all fusion and the 2D COLLISIONAVOIDANCE (v3, keep-right) are ours, "
        "not the paper's. Fitness: BoR testing fitness (team fitness, mean over the "
        f"testing fold's team worlds); effective: >= {EFFECTIVE:g}.\n"
    )
    for (task_name, dims), hierarchy in CASES.items():
        by = runs.get((task_name, dims), {})
        seeds = sorted(set.intersection(*(set(by.get(c, {})) for c in EVOLVED)))
        title = f"{task_name} {dims}D, K = {agents}"
        if not seeds:
            print(f"## {title}\n\nNo seed has every configuration finished.\n")
            continue
        base = baselines(task_name, {s: by["full"][s][1] for s in seeds}, dims, hierarchy, agents)
        print(f"## {title}: {len(seeds)} seeds (`{hierarchy.relative_to(STUDIES)}`)\n")
        print("\n".join(verdict_lines(by, seeds, base, "S", "hand-made")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
