"""The claims of the paper's section 7, each checked against a database by a stated rule.

Each rule is written in the claim's ``rule`` field and applied mechanically, so a
reader can disagree with the threshold but not with how it was applied. A claim
whose configurations are not in the database is "not tested".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fuzzyevo.report.data import ABSTRACTIONS, ReportData, stacked, surveyed
from fuzzyevo.report.statistics import (
    ALPHA,
    EFFECTIVE,
    against_baseline,
    first_reaching,
    kruskal,
    mann_whitney,
    share_at_least,
)

COMPOSITE_TASKS = ("ca-gs", "ca-gs-ra")
SUPPORTED, PARTLY, NOT_SUPPORTED, NOT_TESTED = (
    "supported",
    "partly supported",
    "not supported",
    "not tested",
)
#: "Almost immediately": within the first tenth of the paper's 50 generations.
IMMEDIATE_GENERATIONS = 5
#: "Consistently found in the initial population": in at least this share of runs.
CONSISTENTLY = 0.9
#: "No traction": the mean BoG validation fitness stays below half the effective level.
TRACTION = 70.0
#: Vargha and Delaney's threshold of a large effect.
LARGE_A12 = 0.71


@dataclass(frozen=True)
class Claim:
    title: str
    paper: str  # what the paper says
    rule: str  # how this report decides
    measured: str  # this run's numbers (markdown)
    verdict: str


def _verdict(holds: list[bool]) -> str:
    if not holds:
        return NOT_TESTED
    if all(holds):
        return SUPPORTED
    return PARTLY if any(holds) else NOT_SUPPORTED


def _mean_curve(data: ReportData, task: str, dims: int, controller: str) -> np.ndarray:
    return stacked(data.select(task, dims, controller)).mean(axis=0)


def _abstractions(data: ReportData, task: str, dims: int) -> list[str]:
    return [c for c in data.controllers(task, dims) if c in ABSTRACTIONS]


def _composite_configurations(data: ReportData) -> list[tuple[str, int]]:
    return [(t, d) for t, d in data.configurations() if t in COMPOSITE_TASKS]


def monolithic_no_traction(data: ReportData) -> Claim:
    holds, lines = [], []
    for task, dims in _composite_configurations(data):
        if "monolithic" not in data.controllers(task, dims):
            continue
        curve = _mean_curve(data, task, dims, "monolithic")
        runs = data.select(task, dims, "monolithic")
        effective = share_at_least([r.bor_test for r in runs])
        episodes = np.concatenate([r.bor_test_per_environment for r in runs])
        held = bool(curve.max() < TRACTION and effective <= 0.1)
        holds.append(held)
        lines.append(
            f"{task} {dims}D: mean BoG validation {curve[0]:.1f} at generation 0, "
            f"{curve[-1]:.1f} at the last, at most {curve.max():.1f}; "
            f"{effective:.0%} of runs have a BoR test fitness >= {EFFECTIVE:g}; "
            f"{np.mean(episodes >= 100):.0%} of their test episodes reach the goal "
            f"({'holds' if held else 'does not hold'})"
        )
    return Claim(
        "Monolithic rulesets gain no traction",
        "Figures 5 and 6: in each case the monolithic rulesets were unable to gain any "
        "traction in accomplishing the task.",
        f"holds for a (task, dims) when the monolithic mean BoG validation fitness stays below "
        f"{TRACTION:g} in every generation and at most 10% of its runs reach a BoR test "
        f"fitness of {EFFECTIVE:g}.",
        "; ".join(lines),
        _verdict(holds),
    )


def composites_immediately(data: ReportData) -> Claim:
    holds, lines = [], []
    for task, dims in _composite_configurations(data):
        if task != "ca-gs":  # the paper says "almost immediately" of CA-GS (Figure 5)
            continue
        parts = []
        for controller in _abstractions(data, task, dims):
            first = first_reaching(_mean_curve(data, task, dims, controller))
            holds.append(first is not None and first < IMMEDIATE_GENERATIONS)
            parts.append(f"{controller} {'never' if first is None else first}")
        if parts:
            lines.append(f"{task} {dims}D: " + ", ".join(parts))
    return Claim(
        "CA-GS composite rulesets succeed almost immediately",
        "Figure 5 (CA-GS, 2D and 3D): rulesets for the composite behaviors succeeded almost "
        "immediately.",
        f"holds for an abstraction when its mean BoG validation fitness reaches {EFFECTIVE:g} "
        f"within the first {IMMEDIATE_GENERATIONS} generations. Measured: the first generation "
        "at which it does.",
        "; ".join(lines),
        _verdict(holds),
    )


def against_monolithic(data: ReportData, task: str, dims: int, levels: list[str]):
    """Each abstraction's BoR testing fitness against the monolithic controller's."""
    return against_baseline(
        {c: [r.bor_test for r in data.select(task, dims, c)] for c in levels},
        [r.bor_test for r in data.select(task, dims, "monolithic")],
    )


def composites_beat_monolithic(data: ReportData) -> Claim:
    holds, lines = [], []
    for task, dims in _composite_configurations(data):
        levels = _abstractions(data, task, dims)
        if "monolithic" not in data.controllers(task, dims) or not levels:
            continue
        parts = []
        for c in against_monolithic(data, task, dims, levels):
            holds.append(bool(c.p_holm < ALPHA and c.a12 >= LARGE_A12))
            parts.append(f"{c.name} A12 {c.a12:.2f}, p (Holm) {c.p_holm:.2g}")
        lines.append(f"{task} {dims}D: " + ", ".join(parts))
    return Claim(
        "Composite rulesets are far more successful than monolithic ones",
        "Figures 5 and 6: the composite behaviors' rulesets succeeded (CA-GS) or were far "
        "more successful (CA-GS-RA) while the monolithic rulesets gained no traction.",
        f"holds for an abstraction when its BoR testing fitness beats the monolithic "
        f"controller's with a Holm-corrected Mann-Whitney p < {ALPHA:g} and a large effect "
        f"(Vargha-Delaney A12 >= {LARGE_A12:g}).",
        "; ".join(lines),
        _verdict(holds),
    )


def initial_population_3d(data: ReportData) -> Claim:
    holds, lines = [], []
    exact = True
    for task, dims in _composite_configurations(data):
        if dims != 3:
            continue
        parts = []
        for controller in _abstractions(data, task, dims):
            runs = data.select(task, dims, controller)
            share = float(np.mean([r.effective_from_the_start(EFFECTIVE) for r in runs]))
            exact = exact and surveyed(runs)
            if task == "ca-gs":  # the claim is made of CA-GS; CA-GS-RA is shown beside it
                holds.append(share >= CONSISTENTLY)
            parts.append(f"{controller} {share:.0%}")
        lines.append(f"{task} 3D{'' if task == 'ca-gs' else ' (for comparison)'}: " +
                     ", ".join(parts))  # fmt: skip
    return Claim(
        "In 3D, effective CA-GS composite rulesets are in the initial population",
        "Figure 5: composite behavior rulesets in the three-dimensional task were "
        "consistently found in the initial, random population.",
        f"holds for an abstraction when in at least {CONSISTENTLY:.0%} of runs the initial "
        f"population holds a ruleset with a validation fitness of at least {EFFECTIVE:g} "
        + (
            "(every ruleset of generation 0 was validated for this)."
            if exact
            else "(judged from the Best of Generation 0 alone, the only one the runs "
            "validate: a lower bound; `fuzzyevo report --replay` surveys them all)."
        ),
        "; ".join(lines),
        _verdict(holds),
    )


def no_difference_between_abstractions(data: ReportData) -> Claim:
    holds, lines = [], []
    for task, dims in _composite_configurations(data):
        levels = _abstractions(data, task, dims)
        if len(levels) < 2:
            continue
        groups = [[r.bor_test for r in data.select(task, dims, c)] for c in levels]
        h, p = kruskal(groups)
        holds.append(bool(p >= ALPHA))
        lines.append(f"{task} {dims}D: H = {h:.2f}, p = {p:.3f} ({len(levels)} levels)")
    return Claim(
        "No significant difference between the abstraction levels",
        "There was no statistically significant difference between the mean testing "
        "fitness of rulesets using the different abstracted state spaces (both tasks, 2D "
        "and 3D).",
        f"holds for a (task, dims) when a Kruskal-Wallis test of the BoR testing fitness "
        f"across the abstraction levels gives p >= {ALPHA:g}.",
        "; ".join(lines),
        _verdict(holds),
    )


def _not_generalizing(data: ReportData, task: str, dims: int) -> tuple[float, list[float]]:
    runs = [r for c in _abstractions(data, task, dims) for r in data.select(task, dims, c)]
    lost = [r.bor_validation >= EFFECTIVE and r.bor_test < EFFECTIVE for r in runs]
    return float(np.mean(lost)) if runs else float("nan"), [r.bor_test for r in runs]


def generalization_loss_2d_ca_gs_ra(data: ReportData) -> Claim:
    configurations = [c for c in _composite_configurations(data) if _abstractions(data, *c)]
    shares = {c: _not_generalizing(data, *c) for c in configurations}
    measured, holds = [], []
    for (task, dims), (share, _) in shares.items():
        measured.append(f"{task} {dims}D: {share:.0%}")
    if ("ca-gs-ra", 2) in shares and ("ca-gs-ra", 3) in shares:
        largest = max(shares, key=lambda c: shares[c][0]) == ("ca-gs-ra", 2)
        _, p = mann_whitney(shares[("ca-gs-ra", 2)][1], shares[("ca-gs-ra", 3)][1])
        lower = np.mean(shares[("ca-gs-ra", 2)][1]) < np.mean(shares[("ca-gs-ra", 3)][1])
        holds = [bool(largest and lower and p < ALPHA)]
        measured.append(
            f"BoR test, 2D against 3D CA-GS-RA composites: Mann-Whitney p = {p:.3g}, "
            f"2D {'lower' if lower else 'not lower'}"
        )
    return Claim(
        "2D CA-GS-RA composites generalize worse",
        "Composite behavior rulesets had difficulty generalizing in the two-dimensional "
        "CA-GS-RA task, but not in the three-dimensional case.",
        f"holds when 2D CA-GS-RA has the largest share of composite runs whose BoR is "
        f"effective on validation (>= {EFFECTIVE:g}) but not on testing, and its BoR testing "
        f"fitness is significantly lower (Mann-Whitney, p < {ALPHA:g}) than 3D CA-GS-RA's. "
        "Measured: that share per task and dims.",
        "; ".join(measured),
        _verdict(holds),
    )


def evolved_goalseek(data: ReportData) -> Claim:
    runs = data.select("goalseek", 2, "primitive")
    if not runs:
        return Claim("The evolved GOALSEEK primitive", "", "", "", NOT_TESTED)
    test = float(np.mean([r.bor_test for r in runs]))
    training = float(np.mean([r.bog_training[-1] for r in runs]))
    validation = float(np.mean([r.bog_validation[-1] for r in runs]))
    return Claim(
        "The evolved GOALSEEK primitive reaches about 139 on testing",
        "Figure 7: the mean BoG fitness on the training and validation sets was above 140 "
        "and the mean BoR fitness on the testing set was 139.",
        "holds when the mean BoR testing fitness is at least 134 (139 less 5) and the mean "
        "BoG training and validation fitness of the last generation are above 140.",
        f"mean BoR testing fitness {test:.1f}; last generation mean BoG training "
        f"{training:.1f}, validation {validation:.1f} ({len(runs)} runs)",
        _verdict([test >= 134 and training > 140 and validation > 140]),
    )


CLAIMS: tuple[Callable[[ReportData], Claim], ...] = (
    monolithic_no_traction,
    composites_immediately,
    composites_beat_monolithic,
    initial_population_3d,
    no_difference_between_abstractions,
    generalization_loss_2d_ca_gs_ra,
    evolved_goalseek,
)


def check_claims(data: ReportData) -> list[Claim]:
    return [claim(data) for claim in CLAIMS]
