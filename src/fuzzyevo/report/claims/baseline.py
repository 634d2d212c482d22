"""Whether evolution beat the state-free composite (claim 8, which stands alone).

A composite whose DOAs are constants reads no state. If one of them, chosen on a seed's
training and validation folds, scores on that seed's testing fold as well as the
rulesets evolved with the same folds, then in that world an effective composite needs
no state: that one succeeds at once, that random rulesets are effective, and that the
abstraction levels do equally well are what such a world gives whatever the abstraction.
The claim is symmetric: each evolved configuration is found better than the
state-free composite, equivalent to it within a stated margin, or worse, by paired
tests, or none of these (undecided). It gates no other claim: the reader weighs the
claims about abstraction by it (the gate was added after data had been seen, issue 22).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fuzzyevo.report.claims.common import (
    FITNESS_MARGIN,
    NOT_TESTED,
    PLANNING_SD,
    POWER,
    Claim,
    abstractions,
    baseline_tests,
    bullets,
    by_seed,
    composite_configurations,
    equivalence_margin,
    p_text,
    paired,
    verdict,
)
from fuzzyevo.report.data import ReportData
from fuzzyevo.report.statistics import ALPHA, Equivalence, holm, tost_paired, wilcoxon_paired


@dataclass(frozen=True)
class AgainstConstant:
    """One evolved configuration against the "constant" baseline of its seeds."""

    controller: str
    pairs: int
    median_difference: float  # BoR testing fitness less the baseline's, over the seeds
    mean_difference: float
    p: float  # one-sided Wilcoxon signed-rank, the evolved one better
    p_holm: float  # Holm over the (task, dims)'s evolved configurations
    rank_biserial: float
    p_worse_holm: float  # one-sided Wilcoxon, the evolved one worse, Holm likewise
    equivalence: Equivalence  # paired TOST within equivalence_margin(pairs)

    @property
    def beats(self) -> bool:
        return bool(self.p_holm < ALPHA)

    @property
    def standing(self) -> str:
        """``better``, ``worse``, ``equivalent`` (within the margin) or ``undecided``."""
        if self.beats:
            return "better"
        if self.p_worse_holm < ALPHA:
            return "worse"
        return "equivalent" if self.equivalence.equivalent else "undecided"

    @property
    def holds(self) -> bool | None:
        """Claim 8 for this configuration: better holds, worse or equivalent does not,
        undecided decides nothing."""
        return {"better": True, "worse": False, "equivalent": False}.get(self.standing)


def against_constant(data: ReportData, task: str, dims: int) -> list[AgainstConstant] | None:
    """Every evolved configuration of (task, dims), monolithic included, against the
    best state-free composite of its seeds; None when the database has no such
    baseline for (task, dims)."""
    constant = baseline_tests(data, task, dims, "constant")
    if not constant:
        return None
    tests = []
    for controller in data.controllers(task, dims):
        x, y = paired(by_seed(data.select(task, dims, controller)), constant)
        if x.size:
            better, worse = wilcoxon_paired(x, y, "greater"), wilcoxon_paired(x, y, "less")
            same = tost_paired(x, y, equivalence_margin(int(x.size)))
            tests.append((controller, float(np.mean(x - y)), better, worse, same))
    up: np.ndarray | list[float] = holm([t[2].p for t in tests]) if tests else []
    down: np.ndarray | list[float] = holm([t[3].p for t in tests]) if tests else []
    return [
        AgainstConstant(
            c, b.pairs, b.median_difference, mean, b.p, float(q), b.rank_biserial, float(w), e
        )
        for (c, mean, b, _, e), q, w in zip(tests, up, down, strict=True)
    ]


def evolution_beats_constant(data: ReportData) -> Claim:
    holds: list[bool | None] = []
    lines, missing = [], []
    for task, dims in composite_configurations(data):
        levels = abstractions(data, task, dims)
        tests = against_constant(data, task, dims)
        if tests is None:
            missing.append(f"{task} {dims}D")
            continue
        parts = []
        for t in tests:
            if t.controller in levels:
                holds.append(t.holds)
            e = t.equivalence
            parts.append(
                f"{t.controller}{'' if t.controller in levels else ' (for comparison)'} "
                f"difference over {t.pairs} seeds median {t.median_difference:+.1f}, mean "
                f"{t.mean_difference:+.1f}, r {t.rank_biserial:+.2f}; better p (Holm) "
                f"{p_text(t.p_holm)}, worse p (Holm) {p_text(t.p_worse_holm)}, within "
                f"+-{e.margin:g} TOST p {p_text(e.p)}: {t.standing}"
            )
        better = [t.controller for t in tests if t.beats and t.controller in levels]
        lines.append(
            f"{task} {dims}D: "
            + "; ".join(parts)
            + (
                ". **No evolved composite beats the state-free one here: in this world an "
                "effective composite needs no state, whatever claims 2, 4 and 5 find.**"
                if not better
                else ""
            )
        )
    if missing:
        lines.append(
            f'{", ".join(missing)}: no "constant" baseline in this database, so whether '
            "evolution beat a state-free composite there cannot be told (`fuzzyevo` "
            "computes the baselines with the grid; an older database lacks them)"
        )
    return Claim(
        "Evolved composites beat the best state-free composite",
        "Not a claim of the paper, but what its claims about abstraction rest on: that "
        "the evolved rulesets coordinate the primitives by the state they read. A "
        "composite with constant DOAs reads none; where one does as well, quick success, "
        "effective random rulesets and equal abstraction levels say nothing about "
        "abstraction.",
        "each evolved configuration of a (task, dims) is compared with the "
        '"constant" baseline of the same seeds (the best state-free composite chosen on '
        "the seed's training and validation folds, scored on its testing fold), paired "
        "by seed: **better** when a one-sided Wilcoxon signed-rank test says its BoR "
        "testing fitness is the larger, **worse** when the opposite one-sided test says "
        "it is the smaller (each Holm-corrected over the (task, dims)'s evolved "
        f"configurations, monolithic included, p < {ALPHA:g}), else **equivalent** when "
        f"two one-sided paired t tests (TOST, p < {ALPHA:g}) put the mean difference "
        f"within +-M(n) points (M(n) = max({FITNESS_MARGIN:g}, (z(1 - {ALPHA:g}) + z(1 - "
        f"{(1 - POWER) / 2:g})) x {PLANNING_SD:g} / sqrt(3n / pi)), as in claim 5), else "
        "**undecided**. It holds for an abstraction level that is better, does not for "
        "one worse or equivalent, and an undecided one decides nothing; r is the "
        "matched-pairs rank-biserial correlation. It stands alone: no other claim is "
        "set aside by it.",
        bullets(lines),
        verdict(holds) if holds or not missing else NOT_TESTED,
    )
