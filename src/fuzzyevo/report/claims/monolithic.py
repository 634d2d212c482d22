"""Claims 1 and 3: the monolithic rulesets gain no traction, and composites do far better."""

from __future__ import annotations

import numpy as np

from fuzzyevo.report.claims.common import (
    GOAL_SHARE_NO_TRACTION,
    LARGE_A12,
    TRACTION,
    TREND_EFFECT,
    TREND_WINDOW,
    Claim,
    abstractions,
    bullets,
    by_seed,
    composite_configurations,
    goal_share,
    mean_curve,
    p_text,
    paired,
    verdict,
)
from fuzzyevo.report.data import ReportData, stacked
from fuzzyevo.report.statistics import (
    ALPHA,
    EFFECTIVE,
    GOAL_LEVEL,
    Comparison,
    Paired,
    against_baseline,
    holm,
    share_at_least,
    wilcoxon_paired,
)


def trend(data: ReportData, task: str, dims: int, controller: str) -> tuple[int, Paired] | None:
    """Whether the runs improve: per run, the mean BoG validation fitness of the last
    ``TREND_WINDOW`` generations against that of the first (fewer when a run is shorter
    than twice the window), paired by run, one-sided Wilcoxon (last greater). The
    window used and the test; None when the runs have fewer than two generations."""
    curves = stacked(data.select(task, dims, controller))
    window = min(TREND_WINDOW, curves.shape[1] // 2)
    if window == 0:
        return None
    first, last = curves[:, :window].mean(axis=1), curves[:, -window:].mean(axis=1)
    return window, wilcoxon_paired(last, first, "greater")


def _goal_seek_alone(data: ReportData, task: str, dims: int) -> str:
    """How often GOALSEEK alone reaches the goal on the same testing folds: what a
    controller that ignores every obstacle gets, beside the monolithic goal rate."""
    alone = data.baseline(task, dims, "goal-seek")
    if not alone:
        return ""
    rate = float(np.mean([b.test_goal_share for b in alone]))
    return f"; GOALSEEK alone reaches the goal in {rate:.0%} of the same folds' episodes"


def monolithic_no_traction(data: ReportData) -> Claim:
    holds, lines = [], []
    for task, dims in composite_configurations(data):
        if "monolithic" not in data.controllers(task, dims):
            continue
        runs = data.select(task, dims, "monolithic")
        curve = mean_curve(data, task, dims, "monolithic")
        goals = goal_share(runs)
        improving = trend(data, task, dims, "monolithic")
        flat = (
            improving is None
            or improving[1].p >= ALPHA
            or improving[1].median_difference < TREND_EFFECT
        )
        parts = {"a": curve.max() < TRACTION, "b": flat, "c": goals <= GOAL_SHARE_NO_TRACTION}
        held = all(parts.values())
        holds.append(held)
        failed = ", ".join(f"({k})" for k, v in parts.items() if not v)
        trend_text = (
            "too few generations for a trend"
            if improving is None
            else f"last {improving[0]} against first {improving[0]} generations per run: "
            f"median change {improving[1].median_difference:+.1f}, Wilcoxon p "
            f"{p_text(improving[1].p)}"
        )
        lines.append(
            f"{task} {dims}D: mean BoG validation {curve[0]:.1f} at generation 0, "
            f"{curve[-1]:.1f} at the last, at most {curve.max():.1f}; {trend_text}; "
            f"{goals:.0%} of the BoR test episodes reach the goal; "
            f"{share_at_least([r.bor_test for r in runs]):.0%} of runs have a BoR test "
            f"fitness >= {EFFECTIVE:g}{_goal_seek_alone(data, task, dims)} "
            f"({'holds' if held else f'does not hold: {failed}'})"
        )
    return Claim(
        "Monolithic rulesets gain no traction",
        "Figures 5 and 6: in each case the monolithic rulesets were unable to gain any "
        "traction in accomplishing the task.",
        f"holds for a (task, dims) when (a) the monolithic mean BoG validation fitness stays "
        f"below {TRACTION:g} in every generation, (b) the runs do not improve: the mean BoG "
        f"validation fitness of each run's last {TREND_WINDOW} generations against its first "
        f"{TREND_WINDOW}, one-sided Wilcoxon signed-rank paired by run, p >= {ALPHA:g}, or a "
        f"median gain below {TREND_EFFECT:g} points (the smallest that counts as traction), and "
        f"(c) at most {GOAL_SHARE_NO_TRACTION:.0%} of the BoR rulesets' test episodes reach "
        f"the goal (fitness >= {GOAL_LEVEL:g}: +150 less the dense costs; a timeout scores "
        "at most 0). The share of runs with an effective BoR is shown beside them.",
        bullets(lines),
        verdict(holds),
    )


def against_monolithic(
    data: ReportData, task: str, dims: int, levels: list[str]
) -> list[Comparison]:
    """Each abstraction's BoR testing fitness against the monolithic controller's
    (Mann-Whitney, two-sided, Holm over the levels, A12): the report's tables use it."""
    return against_baseline(
        {c: [r.bor_test for r in data.select(task, dims, c)] for c in levels},
        [r.bor_test for r in data.select(task, dims, "monolithic")],
    )


def paired_against_monolithic(
    data: ReportData, task: str, dims: int, levels: list[str]
) -> list[tuple[Paired, float]]:
    """Each abstraction against the monolithic runs of the same seeds (same folds):
    one-sided Wilcoxon signed-rank (the abstraction better), with Holm's p over the
    levels."""
    monolithic = by_seed(data.select(task, dims, "monolithic"))
    tests = [
        wilcoxon_paired(*paired(by_seed(data.select(task, dims, c)), monolithic), "greater")
        for c in levels
    ]
    adjusted: np.ndarray | list[float] = holm([t.p for t in tests]) if tests else []
    return [(t, float(q)) for t, q in zip(tests, adjusted, strict=True)]


def composites_beat_monolithic(data: ReportData) -> Claim:
    holds, lines = [], []
    for task, dims in composite_configurations(data):
        levels = abstractions(data, task, dims)
        if "monolithic" not in data.controllers(task, dims) or not levels:
            continue
        parts = []
        unpaired = against_monolithic(data, task, dims, levels)
        for c, (t, q) in zip(unpaired, paired_against_monolithic(data, task, dims, levels),
                             strict=True):  # fmt: skip
            held = bool(c.p_holm < ALPHA and c.a12 >= LARGE_A12 and q < ALPHA)
            holds.append(held)
            parts.append(
                f"{c.name} A12 {c.a12:.2f}, Mann-Whitney p (Holm) {p_text(c.p_holm)}; paired "
                f"over {t.pairs} seeds median difference {t.median_difference:+.1f}, r "
                f"{t.rank_biserial:+.2f}, Wilcoxon p (Holm) {p_text(q)}"
            )
        lines.append(f"{task} {dims}D: " + "; ".join(parts))
    return Claim(
        "Composite rulesets are far more successful than monolithic ones",
        "Figures 5 and 6: the composite behaviors' rulesets succeeded (CA-GS) or were far "
        "more successful (CA-GS-RA) while the monolithic rulesets gained no traction.",
        "holds for an abstraction when its BoR testing fitness beats the monolithic "
        f"controller's (a) unpaired: two-sided Mann-Whitney, Holm-corrected over the levels, "
        f"p < {ALPHA:g}, with a large effect (Vargha-Delaney A12 >= {LARGE_A12:g}), and (b) "
        "paired by seed (a run and the monolithic run of its seed share their folds): "
        f"one-sided Wilcoxon signed-rank, Holm-corrected, p < {ALPHA:g}. r is the "
        "matched-pairs rank-biserial correlation (+1: better in every pair).",
        bullets(lines),
        verdict(holds),
    )
