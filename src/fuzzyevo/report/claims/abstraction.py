"""Claims 2, 4 and 5, about the composites at their abstraction levels: they succeed
almost immediately, in 3D effective ones are in the initial population, and the levels
do not differ. Each is decided by its own comparisons; whether the evolved composites
beat the best state-free composite is claim 8's own question (``claims.baseline``),
which sets nothing aside."""

from __future__ import annotations

import itertools

import numpy as np

from fuzzyevo.report.claims.common import (
    CONSISTENTLY,
    FITNESS_MARGIN,
    IMMEDIATE_GENERATIONS,
    PLANNING_SD,
    POWER,
    SPEED_MARGIN,
    SUCCEEDING,
    Claim,
    abstractions,
    bullets,
    by_seed,
    composite_configurations,
    equivalence_margin,
    first_effective,
    goal_share,
    initial_effective_share,
    mean_curve,
    p_text,
    paired,
    verdict,
)
from fuzzyevo.report.data import ReportData, Run, stacked, surveyed
from fuzzyevo.report.statistics import (
    ALPHA,
    EFFECTIVE,
    Equivalence,
    first_reaching,
    kruskal,
    mann_whitney,
    tost_paired,
)


def _never(generation: int | None) -> str:
    return "never" if generation is None else str(generation)


def composites_immediately(data: ReportData) -> Claim:
    holds: list[bool | None] = []
    lines: list[str] = []
    worlds = [w for w in composite_configurations(data) if w[0] == "ca-gs"]  # Figure 5
    for task, dims in worlds:
        parts = []
        for controller in abstractions(data, task, dims):
            runs = data.select(task, dims, controller)
            firsts = [first_effective(r) for r in runs]
            share = float(np.mean([f is not None and f < IMMEDIATE_GENERATIONS for f in firsts]))
            median_first = first_reaching(np.median(stacked(runs), axis=0))
            mean_first = first_reaching(mean_curve(data, task, dims, controller))
            held = bool(
                share >= SUCCEEDING
                and median_first is not None
                and median_first < IMMEDIATE_GENERATIONS
            )
            text = (
                f"{controller}: {share:.0%} of runs effective by generation "
                f"{IMMEDIATE_GENERATIONS - 1}, median curve first at {_never(median_first)}, "
                f"mean curve at {_never(mean_first)}"
            )
            holds.append(held)
            parts.append(f"{text} ({'holds' if held else 'does not hold'})")
        if parts:
            lines.append(f"{task} {dims}D: " + "; ".join(parts))
    return Claim(
        "CA-GS composite rulesets succeed almost immediately",
        "Figure 5 (CA-GS, 2D and 3D): rulesets for the composite behaviors succeeded almost "
        "immediately.",
        f"holds for an abstraction when at least {SUCCEEDING:.0%} of its runs have a BoG "
        f"whose validation fitness is effective (>= {EFFECTIVE:g}) within the first "
        f"{IMMEDIATE_GENERATIONS} generations (0 to {IMMEDIATE_GENERATIONS - 1}) and the "
        "median over runs of the BoG validation fitness reaches it within them too. The "
        "mean curve (Figure 5's) is shown beside them, not used: a few collisions at -150 "
        "pull the mean of near three-valued runs below the level. Decided by its own measure "
        "in every world: it says how fast evolution finds an effective composite, not "
        "whether the composite needs the state (the last claim does).",
        bullets(lines),
        verdict(holds),
    )


def _base_rate(runs: list[Run]) -> list[float] | None:
    """The runs' shares of effective rulesets in generation 0; None unless all have one."""
    rates = [initial_effective_share(r) for r in runs]
    if not rates or None in rates:
        return None
    return [v for v in rates if v is not None]


def initial_population_3d(data: ReportData) -> Claim:
    holds: list[bool | None] = []
    lines: list[str] = []
    no_base_rate = False
    worlds = [w for w in composite_configurations(data) if w[1] == 3]
    for task, dims in worlds:
        parts = []
        for controller in abstractions(data, task, dims):
            runs = data.select(task, dims, controller)
            at_zero = float(np.mean([r.bog_validation[0] >= EFFECTIVE for r in runs]))
            text = f"{controller}: BoG of generation 0 effective in {at_zero:.0%} of runs"
            two = data.select(task, 2, controller)
            if two:
                two_zero = float(np.mean([r.bog_validation[0] >= EFFECTIVE for r in two]))
                text += f" (2D {two_zero:.0%})"
            rates, rates_2d = _base_rate(runs), _base_rate(two)
            contrast: bool | None = None
            if rates is not None and rates_2d is not None:
                _, p = mann_whitney(rates, rates_2d, "greater")
                contrast = bool(p < ALPHA)
                text += (
                    f"; random rulesets effective: {np.mean(rates):.1%} of generation 0 in 3D, "
                    f"{np.mean(rates_2d):.1%} in 2D, one-sided Mann-Whitney p {p_text(p)}"
                )
            elif rates is not None:
                text += f"; random rulesets effective: {np.mean(rates):.1%} of generation 0"
            if not two:
                text += "; no 2D runs of this level, (b) does not apply"
            elif rates is None or rates_2d is None:
                no_base_rate = True
            if surveyed(runs):  # the best of all 50, chosen on the fold it is scored on
                best = np.mean([r.effective_from_the_start(EFFECTIVE) for r in runs])
                text += f"; some ruleset of generation 0 effective (survey) in {best:.0%}"
            if task != "ca-gs":  # the claim is made of CA-GS; CA-GS-RA is shown beside it
                parts.append(text)
                continue
            holds.append(at_zero >= CONSISTENTLY)
            if contrast is not None:
                holds.append(contrast)
            held = at_zero >= CONSISTENTLY and contrast is not False
            parts.append(f"{text} ({'holds' if held else 'does not hold'})")
        lines.append(
            f"{task} 3D{'' if task == 'ca-gs' else ' (for comparison)'}: " + "; ".join(parts)
        )
    if not all(surveyed(data.select(t, d, c)) for t, d in worlds for c in abstractions(data, t, d)):
        lines.append(
            "no survey of every generation 0 in this database (`fuzzyevo report --replay` "
            "makes one): what the initial populations hold beyond their BoG, a lower bound, "
            "is not known"
        )
    if no_base_rate:
        lines.append(
            "the share of effective random rulesets in generation 0 is not in the report's "
            "data, so (b) was not applied: decided on (a) alone"
        )
    return Claim(
        "In 3D, effective CA-GS composite rulesets are in the initial population",
        "Figure 5: composite behavior rulesets in the three-dimensional task were "
        "consistently found in the initial, random population.",
        f"holds for an abstraction of CA-GS 3D when (a) in at least {CONSISTENTLY:.0%} of "
        f"runs the Best of Generation 0, the ruleset Figure 5 plots there, has a validation "
        f"fitness of at least {EFFECTIVE:g}, and (b) random rulesets are effective more often "
        "in 3D than in 2D, the contrast the paper's \"in fact, ... in the three-dimensional "
        'task" implies: the per-run share of generation-0 rulesets effective on validation '
        f"is larger in 3D (one-sided Mann-Whitney p < {ALPHA:g}; for levels run in both). "
        "Whether any of the 50 is effective (the survey) is shown, not used: the best of 50 "
        "chosen on the fold that scores it is an oracle. Decided by its own measure in every "
        "world (what the initial population holds, not whether it needs the state).",
        bullets(lines),
        verdict(holds),
    )


def _first_or_end(run: Run) -> float:
    """The first effective generation; a run never effective counts as its length, so
    slow runs are, if anything, drawn nearer to the fast (a stated limit)."""
    first = first_effective(run)
    return float(len(run.bog_validation) if first is None else first)


def _pairwise(values: dict[str, dict[int, float]], margin: float) -> list[tuple[str, Equivalence]]:
    out = []
    for a, b in itertools.combinations(values, 2):
        x, y = paired(values[a], values[b])
        out.append((f"{a} - {b}", tost_paired(x, y, margin)))
    return out


def _widest(tests: list[tuple[str, Equivalence]]) -> str:
    name, e = max(tests, key=lambda t: np.nan_to_num(t[1].p, nan=2.0))
    return (
        f"least equivalent {name}: mean {e.mean_difference:+.1f}, 90% interval "
        f"[{e.low:.1f}, {e.high:.1f}], TOST p {p_text(e.p)}"
    )


def no_difference_between_abstractions(data: ReportData) -> Claim:
    holds: list[bool | None] = []
    lines = []
    worlds = [w for w in composite_configurations(data) if len(abstractions(data, *w)) >= 2]
    for task, dims in worlds:
        levels = abstractions(data, task, dims)
        runs = {c: data.select(task, dims, c) for c in levels}
        _, p = kruskal([[r.bor_test for r in runs[c]] for c in levels])
        firsts = {c: {r.seed: _first_or_end(r) for r in runs[c]} for c in levels}
        _, p_speed = kruskal([list(firsts[c].values()) for c in levels])
        margin = equivalence_margin(min(len(runs[c]) for c in levels))
        fitness = _pairwise({c: by_seed(runs[c]) for c in levels}, margin)
        speed = _pairwise(firsts, SPEED_MARGIN)
        missing = [
            name
            for name, tests in (("testing fitness", fitness), ("speed", speed))
            if not all(e.equivalent for _, e in tests)
        ]
        decided: bool | None = None if missing else True
        if not missing:
            status = f"equivalent within +-{margin:g} points (holds)"
        elif p < ALPHA or p_speed < ALPHA:
            decided = False
            differ = [n for n, q in (("testing fitness", p), ("speed", p_speed)) if q < ALPHA]
            status = (
                f"the levels differ in {' and '.join(differ)} (Kruskal-Wallis); equivalence "
                f"not shown in {' and '.join(missing)} (does not hold)"
            )
        else:
            status = (
                f"neither a difference (Kruskal-Wallis) nor equivalence within +-{margin:g} "
                f"points in {' and '.join(missing)} shown (inconclusive)"
            )
        goals = ", ".join(f"{c} {goal_share(runs[c]):.0%}" for c in levels)
        text = (
            f"{task} {dims}D: Kruskal-Wallis p {p_text(p)} (speed {p_text(p_speed)}); BoR "
            "testing fitness, "
            f"{_widest(fitness)}; first effective generation, {_widest(speed)}; test episodes "
            f"reaching the goal {goals}"
        )
        holds.append(decided)
        lines.append(f"{text}: {status}")
    return Claim(
        "No significant difference between the abstraction levels",
        "There was no statistically significant difference between the mean testing "
        "fitness of rulesets using the different abstracted state spaces (both tasks, 2D "
        "and 3D); the discussion adds: nor in the rate at which effective rulesets were "
        "evolved.",
        "a non-significant test alone is absence of evidence, so this holds for a (task, "
        "dims) when every pair of abstraction levels is shown equivalent, paired by seed "
        f"(runs of one seed share their folds), by two one-sided t tests (TOST, p < {ALPHA:g} "
        f"each; no correction is needed for requiring all): in BoR testing fitness within "
        f"+-M(n) points, the margin such a test shows with {POWER:.0%} power at the n seeds "
        f"of the levels (M(n) = max({FITNESS_MARGIN:g}, (z(1 - {ALPHA:g}) + z(1 - "
        f"{(1 - POWER) / 2:g})) x {PLANNING_SD:g} / sqrt(3n / pi)), a paired SD of "
        f"{PLANNING_SD:g} planned: {equivalence_margin(30):g} at n = 30), and in the first "
        f"generation whose BoG is effective (>= {EFFECTIVE:g}; never: the run's length) "
        f"within +-{SPEED_MARGIN:g} generations. It does not hold where the levels differ "
        f"in either (Kruskal-Wallis over the levels, the paper's test, p < {ALPHA:g}) and is "
        "inconclusive where neither is shown.",
        bullets(lines),
        verdict(holds),
    )
