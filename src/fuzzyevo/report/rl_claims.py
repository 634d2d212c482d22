"""The claim rules of a comparison of GE and learners (issue 24's study plan, C-R1 to C-R3).

Fixed in ``docs/rl-comparison/study-plan.md`` before any learner run of the study; each
rule gives a verdict that a stated test, not a reading of the figures, decides:

* **C-R1, final performance.** For a pair of methods A and B in a world (and over the
  worlds both ran in), A is *better* when the 95% stratified bootstrap interval of
  ``P(A > B)`` (:func:`fuzzyevo.report.rl_statistics.probability_of_improvement`) lies
  above 0.5, *worse* when it lies below, else *no difference shown* (not "equivalent":
  with 10 runs a world, only a clear separation excludes 0.5).
* **C-R2, speed.** Per world, A reaches an effective controller *sooner* than B (or
  *later*) when the log-rank test of their times to effective (censored at the budget:
  :func:`fuzzyevo.report.rl_field.times_to_effective`) gives a Holm-corrected p < 0.05
  over the pairs of the world, else *no difference shown*. The log-rank statistic is
  ``z = (O_A - E_A) / sqrt(V)``: at each time ``t`` some run reaches the level, with
  ``n`` runs of both at risk (``n_A`` of A) and ``d`` of them reaching it then,
  ``E_A += d n_A / n`` and ``V += d (n_A / n) (1 - n_A / n) (n - d) / (n - 1)``;
  ``z > 0`` (more of A's runs got there than the pooled rate expects) is sooner. The
  test is :func:`scipy.stats.logrank`'s, two-sided; when no run of either reaches the
  level there is nothing to compare (p = 1).
* **C-R3, against the floors.** A method is *above a floor* in a world when the
  one-sided Wilcoxon signed-rank test of its Best-of-Run testing fitness against the
  floor's, paired by seed (:func:`fuzzyevo.report.statistics.wilcoxon_paired`), gives
  a Holm-corrected p < 0.05 over the methods, else *not shown above*.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from fuzzyevo.report.rl import Configuration, times_to_effective
from fuzzyevo.report.rl_statistics import Interval, probability_of_improvement
from fuzzyevo.report.statistics import ALPHA, holm, wilcoxon_paired

#: C-R1's verdicts, and the others'.
BETTER, WORSE, NO_DIFFERENCE = "better", "worse", "no difference shown"
SOONER, LATER = "sooner", "later"
ABOVE, NOT_SHOWN = "above", "not shown above"
#: Every pooled comparison's label: the world's name where it is one world.
ALL_WORLDS = "all worlds both ran in"
#: One method's scores (or a floor's) by world and seed.
BySeed = Mapping[str, Mapping[int, float]]


@dataclass(frozen=True)
class FinalVerdict:
    """C-R1 for one pair in one world (or :data:`ALL_WORLDS`)."""

    first: str
    second: str
    world: str
    improvement: Interval  # P(first > second)
    verdict: str  # BETTER, WORSE or NO_DIFFERENCE: of ``first`` against ``second``


@dataclass(frozen=True)
class SpeedVerdict:
    """C-R2 for one pair in one world."""

    first: str
    second: str
    world: str
    statistic: float  # z; > 0: ``first`` reaches the level sooner
    p: float
    p_holm: float
    verdict: str  # SOONER, LATER or NO_DIFFERENCE


@dataclass(frozen=True)
class FloorVerdict:
    """C-R3 for one method against one floor in one world."""

    method: str
    floor: str
    world: str
    pairs: int  # seeds both have
    median_difference: float
    p: float
    p_holm: float
    verdict: str  # ABOVE or NOT_SHOWN


def _decide(found: Interval) -> str:
    if found.low > 0.5:
        return BETTER
    if found.high < 0.5:
        return WORSE
    return NO_DIFFERENCE


def final_performance(
    methods: Mapping[str, Mapping[str, np.ndarray]],
    *,
    rng: np.random.Generator,
    reps: int = 10_000,
) -> list[FinalVerdict]:
    """C-R1 for every pair of ``methods`` (name -> world -> its runs' BoR testing
    fitness), in the mapping's order: per world both ran in, then over those worlds
    (:data:`ALL_WORLDS`, P averaged over them, the worlds the bootstrap's strata)."""
    out = []
    for a, b in itertools.combinations(methods, 2):
        shared = [w for w in methods[a] if w in methods[b]]
        for where in [*shared, ALL_WORLDS] if len(shared) > 1 else shared:
            worlds = shared if where == ALL_WORLDS else [where]
            x = {w: methods[a][w] for w in worlds}
            y = {w: methods[b][w] for w in worlds}
            found = probability_of_improvement(x, y, rng=rng, reps=reps)
            out.append(FinalVerdict(a, b, where, found, _decide(found)))
    return out


def log_rank(
    first: tuple[np.ndarray, np.ndarray], second: tuple[np.ndarray, np.ndarray]
) -> tuple[float, float]:
    """``(z, p)`` of the two-sided log-rank test of two samples of ``(durations,
    observed)``; ``(0, 1)`` when no run of either was observed to reach the level, or
    when the variance is 0 (nothing the test can tell apart)."""
    (d1, o1), (d2, o2) = first, second
    if not (np.any(o1) or np.any(o2)):
        return 0.0, 1.0

    def censored(durations: np.ndarray, observed: np.ndarray) -> stats.CensoredData:
        return stats.CensoredData(uncensored=durations[observed], right=durations[~observed])

    with np.errstate(invalid="ignore", divide="ignore"):
        result = stats.logrank(censored(d1, o1), censored(d2, o2))
    if not np.isfinite(result.statistic):  # V = 0: every time ties both alike (n = 1 each)
        return 0.0, 1.0
    return float(result.statistic), float(result.pvalue)


def speed(
    times: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray]]],
) -> list[SpeedVerdict]:
    """C-R2: per world (world -> method -> ``(durations, observed)``), every pair of
    its methods, Holm-corrected over the world's pairs."""
    out = []
    for where, by_method in times.items():
        pairs = list(itertools.combinations(by_method, 2))
        tests = [log_rank(by_method[a], by_method[b]) for a, b in pairs]
        adjusted = holm([p for _, p in tests])
        for (a, b), (z, p), q in zip(pairs, tests, adjusted, strict=True):
            verdict = NO_DIFFERENCE if q >= ALPHA else (SOONER if z > 0 else LATER)
            out.append(SpeedVerdict(a, b, where, z, p, float(q), verdict))
    return out


def against_floors(
    methods: Mapping[str, BySeed], floors: Mapping[str, BySeed]
) -> list[FloorVerdict]:
    """C-R3: each method (name -> world -> seed -> BoR testing fitness) against each
    floor (label -> world -> seed -> testing fitness) in each world both have, paired
    by the seeds both have; Holm over the methods of a (world, floor)."""
    out = []
    worlds = list(dict.fromkeys(w for by_world in methods.values() for w in by_world))
    for where in worlds:
        for label, floor in floors.items():
            if where not in floor:
                continue
            rows: list[tuple[str, int, float, float]] = []
            for name, by_world in methods.items():
                if where not in by_world:
                    continue
                seeds = sorted(set(by_world[where]) & set(floor[where]))
                if not seeds:  # nothing to pair: no test, no row
                    continue
                x = [by_world[where][s] for s in seeds]
                y = [floor[where][s] for s in seeds]
                test = wilcoxon_paired(x, y, alternative="greater")
                rows.append((name, len(seeds), test.median_difference, test.p))
            adjusted = holm([r[3] for r in rows])
            for (name, pairs, median, p), q in zip(rows, adjusted, strict=True):
                verdict = ABOVE if q < ALPHA else NOT_SHOWN
                out.append(FloorVerdict(name, label, where, pairs, median, p, float(q), verdict))
    return out


def by_seed(configs: Sequence[Configuration]) -> dict[str, dict[str, dict[int, float]]]:
    """Configurations' BoR testing fitness as :func:`against_floors` takes it:
    name -> world -> seed -> fitness."""
    out: dict[str, dict[str, dict[int, float]]] = {}
    for config in configs:
        out.setdefault(config.name, {})[config.where] = {
            c.seed: float(c.test) for c in config.curves
        }
    return out


def _interval(found: Interval) -> str:
    return f"{found.point:.2f} [{found.low:.2f}, {found.high:.2f}]"


def claims_part(
    configs: Sequence[Configuration],
    floors: Mapping[str, BySeed],
    final: Sequence[FinalVerdict],
    note: str = "",
) -> list[str]:
    """The markdown of C-R1 to C-R3 over ``configs``: ``final`` is C-R1's verdicts
    between the methods (:func:`final_performance`, drawn once with the report's
    probability-of-improvement matrix), ``floors`` label -> world -> seed -> testing
    fitness (:func:`fuzzyevo.report.rl_field.floor_seeds`); ``note``, if any, is printed
    under every rule's table (a study's caveats, such as its tuning)."""
    said = [note, ""] if note else []
    out = [
        "### The claim rules",
        "",
        "Each verdict is decided by a rule fixed before the runs (issue 24's study plan): "
        "**C-R1** A is better (worse) than B when the 95% interval of P(A > B) lies above "
        "(below) 0.5; **C-R2** A reaches an effective controller sooner (later) when the "
        "log-rank test of the two methods' times to effective, Holm-corrected over the "
        "world's pairs, gives p < 0.05; **C-R3** a method is above a floor when the "
        "one-sided Wilcoxon signed-rank test of its BoR testing fitness against the "
        "floor's, paired by seed and Holm-corrected over the methods, gives p < 0.05. "
        "Otherwise: no difference shown, which is not a finding of equivalence.",
        "",
        "#### C-R1, final performance",
        "",
        "| A | B | world | P(A > B) [95% CI] | A is |",
        "|---|---|---|---|---|",
    ]
    for v in final:
        out.append(
            f"| {v.first} | {v.second} | {v.world} | {_interval(v.improvement)} | {v.verdict} |"
        )
    out += ["", *said, "#### C-R2, speed to an effective controller", ""]
    out += ["| A | B | world | log-rank z | p | p (Holm) | A is |", "|---|---|---|---|---|---|---|"]
    times: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
    for config in configs:
        times.setdefault(config.where, {})[config.name] = times_to_effective(config)
    for s in speed(times):
        out.append(
            f"| {s.first} | {s.second} | {s.world} | {s.statistic:+.2f} | {s.p:.3g} | "
            f"{s.p_holm:.3g} | {s.verdict} |"
        )
    out += [
        "",
        "z > 0: more of A's runs reached the level than the pooled rate expects.",
        "",
        *said,
        "#### C-R3, against the floors",
        "",
    ]
    found = against_floors(by_seed(configs), floors)
    if not found:
        return [*out, "No floor is stored for these worlds (`fuzzyevo report --replay`).", ""]
    out += [
        "| method | floor | world | seeds | median difference | p | p (Holm) | verdict |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for f in found:
        out.append(
            f"| {f.method} | {f.floor} | {f.world} | {f.pairs} | {f.median_difference:+.1f} | "
            f"{f.p:.3g} | {f.p_holm:.3g} | {f.verdict} |"
        )
    fewest = min(f.pairs for f in found)
    out += [
        "",
        f"With n seeds paired the exact one-sided p is at least 1/2^n (here n >= {fewest}: "
        f"{0.5**fewest:.3g}) before Holm's correction multiplies it by up to the number of "
        "methods, so with few seeds a method cannot be shown above a floor however far it is.",
        "",
        *said,
    ]
    return out
