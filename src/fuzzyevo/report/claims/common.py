"""What the claim rules share: the verdicts, the thresholds, the ``Claim`` record, and
the per-run measures and pairings by seed the rules are written in.

Every threshold is a named constant here, so a rule's text and its code read the same
number, and a reader who disagrees with one changes it in one place.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from fuzzyevo.report.data import ABSTRACTIONS, ReportData, Run, stacked
from fuzzyevo.report.statistics import ALPHA, EFFECTIVE, GOAL_LEVEL

COMPOSITE_TASKS = ("ca-gs", "ca-gs-ra")
SUPPORTED, PARTLY, NOT_SUPPORTED, NOT_TESTED, INCONCLUSIVE = (
    "supported",
    "partly supported",
    "not supported",
    "not tested",
    # neither the test nor its counterpart (equivalence, or a difference) decided
    "inconclusive",
)

#: "Almost immediately": within the first tenth of the paper's 50 generations.
IMMEDIATE_GENERATIONS = 5
#: "Consistently found in the initial population": in at least this share of runs.
CONSISTENTLY = 0.9
#: "Succeeded": at least four runs in five have an effective BoG within the first
#: IMMEDIATE_GENERATIONS generations (fixed before the rule was run on any database).
SUCCEEDING = 0.8
#: "No traction": the mean BoG validation fitness stays below half the effective level.
TRACTION = 70.0
#: "No traction": at most this share of the BoR test episodes reach the goal.
GOAL_SHARE_NO_TRACTION = 0.1
#: The per-run trend compares the mean of the first and of the last this many generations.
TREND_WINDOW = 5
#: "No traction": the smallest median per-run gain (last against first generations,
#: fitness points) that counts as improving, beside the trend test's p: a significant
#: +6.9 is not traction (issue 22's review). A fifteenth of the distance between
#: reaching the goal and colliding, as the equivalence margins' floor.
TREND_EFFECT = 10.0
#: Vargha and Delaney's threshold of a large effect.
LARGE_A12 = 0.71
#: Equivalence margins of the abstraction levels: BoR testing fitness points (a fifteenth
#: of the distance between reaching the goal and colliding, 300), and generations to the
#: first effective BoG (the "almost immediately" window).
FITNESS_MARGIN = 10.0
SPEED_MARGIN = float(IMMEDIATE_GENERATIONS)
#: The planning standard deviation of paired BoR testing fitness differences, in points:
#: the upper end of the 25 to 47 of the committed paper-world reference run (issue 22),
#: rounded down.
PLANNING_SD = 40.0
#: The power the equivalence margins are planned for.
POWER = 0.8


def equivalence_margin(n: int) -> float:
    """The fitness margin a paired TOST at level ALPHA shows with power POWER at ``n``
    seeds when the true difference is 0, for a paired SD of PLANNING_SD and the
    Wilcoxon test's efficiency 3/pi (``n_eff = 3 n / pi``), and never below
    FITNESS_MARGIN: ``max(FITNESS_MARGIN, (z(1 - ALPHA) + z(1 - (1 - POWER) / 2)) *
    PLANNING_SD / sqrt(n_eff))`` (21.9 points at 30 seeds)."""
    from math import pi, sqrt

    from scipy.stats import norm

    if n < 2:
        return float("inf")
    z = float(norm.ppf(1 - ALPHA)) + float(norm.ppf(1 - (1 - POWER) / 2))
    return max(FITNESS_MARGIN, round(z * PLANNING_SD / sqrt(3 * n / pi), 1))


#: The paper's evolved GOALSEEK: mean BoR testing fitness 139, BoG fitness above 140.
PAPER_GOALSEEK_TEST, GOALSEEK_TOLERANCE, PAPER_GOALSEEK_BOG = 139.0, 5.0, 140.0


@dataclass(frozen=True)
class Claim:
    title: str
    paper: str  # what the paper says
    rule: str  # how this report decides
    measured: str  # this run's numbers (markdown)
    verdict: str


def verdict(holds: Sequence[bool | None]) -> str:
    """Each entry held (True), did not (False) or was not decided by its test or the
    test's counterpart (None). All held: supported; none held: not supported; none
    decided: inconclusive; else partly. No entry: not tested."""
    if not holds:
        return NOT_TESTED
    decided = [h for h in holds if h is not None]
    if not decided:
        return INCONCLUSIVE
    if len(decided) == len(holds) and all(decided):
        return SUPPORTED
    if len(decided) == len(holds) and not any(decided):
        return NOT_SUPPORTED
    return PARTLY


def bullets(lines: Iterable[str]) -> str:
    """Measured lines as a nested markdown list (the report prints "This run:" first)."""
    return "".join(f"\n  - {line}" for line in lines)


def mean_curve(data: ReportData, task: str, dims: int, controller: str) -> np.ndarray:
    return stacked(data.select(task, dims, controller)).mean(axis=0)


def abstractions(data: ReportData, task: str, dims: int) -> list[str]:
    return [c for c in data.controllers(task, dims) if c in ABSTRACTIONS]


def composite_configurations(data: ReportData) -> list[tuple[str, int]]:
    return [(t, d) for t, d in data.configurations() if t in COMPOSITE_TASKS]


def composite_runs(data: ReportData, task: str, dims: int) -> list[Run]:
    return [r for c in abstractions(data, task, dims) for r in data.select(task, dims, c)]


def first_effective(run: Run, level: float = EFFECTIVE) -> int | None:
    """The first generation whose BoG validation fitness is at least ``level``."""
    hits = np.flatnonzero(np.asarray(run.bog_validation) >= level)
    return int(hits[0]) if hits.size else None


def goal_share(runs: Sequence[Run]) -> float:
    """The share of the runs' BoR test episodes that reach the goal (fitness at least
    ``GOAL_LEVEL``, the level of the report's tables)."""
    episodes = [f for r in runs for f in r.bor_test_per_environment]
    return float(np.mean(np.asarray(episodes) >= GOAL_LEVEL)) if episodes else float("nan")


def initial_effective_share(run: Run) -> float | None:
    """The share of the run's generation-0 rulesets effective on validation, from the
    survey of generation 0 (``initial_populations``: effective / rulesets); None when
    the run's initial population was not surveyed."""
    return run.initial_effective_share


def by_seed(runs: Iterable[Run], value: str = "bor_test") -> dict[int, float]:
    return {r.seed: float(getattr(r, value)) for r in runs}


def paired(a: dict[int, float], b: dict[int, float]) -> tuple[np.ndarray, np.ndarray]:
    """The values of the seeds both hold, in seed order: runs with one seed share their
    folds (and so do a run and the baseline of its seed)."""
    seeds = sorted(set(a) & set(b))
    return np.array([a[s] for s in seeds], dtype=float), np.array([b[s] for s in seeds])


def baseline_tests(data: ReportData, task: str, dims: int, kind: str) -> dict[int, float]:
    """The testing fitness of one kind of baseline, by seed (empty without baselines)."""
    return {b.seed: b.test for b in data.baseline(task, dims, kind)}


def p_text(p: float) -> str:
    if np.isnan(p):
        return "n/a"
    return f"{p:.2g}" if p < 1e-3 else f"{p:.3f}"
