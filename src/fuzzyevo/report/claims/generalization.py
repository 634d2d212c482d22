"""Claims 6 and 7: the 2D CA-GS-RA composites generalize worse than the others, and the
evolved GOALSEEK primitive reaches about 139 on testing."""

from __future__ import annotations

import numpy as np

from fuzzyevo.report.claims.common import (
    GOALSEEK_TOLERANCE,
    NOT_TESTED,
    PAPER_GOALSEEK_BOG,
    PAPER_GOALSEEK_TEST,
    Claim,
    abstractions,
    baseline_tests,
    bullets,
    by_seed,
    composite_configurations,
    composite_runs,
    goal_share,
    p_text,
    paired,
    verdict,
)
from fuzzyevo.report.data import ReportData, Run
from fuzzyevo.report.statistics import ALPHA, EFFECTIVE, holm, wilcoxon_paired

TARGET = ("ca-gs-ra", 2)

TITLE_6 = "2D CA-GS-RA composites generalize worse"
PAPER_6 = (
    "Composite behavior rulesets had difficulty generalizing in the two-dimensional "
    'CA-GS-RA task, but not in the three-dimensional case; the loss is "as compared to '
    '"Best of Run" rulesets from the other tasks".'
)
#: Claim 6's rule, as the protocol freezes it and the report applies it (with data or
#: without: the protocol writes the rules from an empty database).
RULE_6 = (
    f"holds for each other task and dims (3D CA-GS-RA is the paper's contrast, the CA-GS "
    f'worlds its "other tasks") when the share of 2D CA-GS-RA composite runs whose BoR '
    f"is effective on validation (>= {EFFECTIVE:g}) but not on testing is the larger. "
    "The runs of one seed share their folds, so the unit is the seed: per seed, the "
    "share of its composite runs (one per abstraction level) that were lost, compared "
    "between the two worlds paired by seed (the same seed, the same fold indices) by a "
    f"one-sided Wilcoxon signed-rank test, Holm-corrected over the comparisons, p < "
    f"{ALPHA:g}; supported when every comparison holds. Where the database has the example "
    "hierarchy's scores, each comparison is made again among the runs whose testing fold "
    "the example hierarchy itself passes (its mean testing "
    f"fitness >= {EFFECTIVE:g}), so that folds the primitives cannot pass do not decide "
    "it. The validation - testing gap is shown per task and dims, the folds the example "
    "fails apart."
)


def _lost(runs: list[Run]) -> tuple[int, int]:
    """Runs whose BoR is effective on validation but not on testing, and all runs."""
    lost = sum(r.bor_validation >= EFFECTIVE and r.bor_test < EFFECTIVE for r in runs)
    return int(lost), len(runs)


def _gap(runs: list[Run]) -> float:
    return float(np.mean([r.bor_validation - r.bor_test for r in runs])) if runs else float("nan")


def lost_by_seed(runs: list[Run]) -> dict[int, float]:
    """Per seed, the share of its runs (one per abstraction level) whose BoR is
    effective on validation but not on testing. The runs of one seed share their folds,
    so the seed, not the run, is the independent unit."""
    seeds: dict[int, list[Run]] = {}
    for run in runs:
        seeds.setdefault(run.seed, []).append(run)
    return {seed: _lost(chosen)[0] / len(chosen) for seed, chosen in seeds.items()}


def _against_others(
    runs: dict[tuple[str, int], list[Run]],
) -> list[tuple[tuple[str, int], float, float, int]]:
    """2D CA-GS-RA's per-seed share of runs lost against each other world's, paired by
    seed: one-sided Wilcoxon signed-rank (2D CA-GS-RA the larger), Holm over the
    comparisons; (world, p, p Holm, pairs)."""
    target = lost_by_seed(runs[TARGET])
    others = [w for w in runs if w != TARGET]
    tests = [wilcoxon_paired(*paired(target, lost_by_seed(runs[w])), "greater") for w in others]
    adjusted: np.ndarray | list[float] = holm([t.p for t in tests]) if tests else []
    return [(w, t.p, float(h), t.pairs) for w, t, h in zip(others, tests, adjusted, strict=True)]


def _paired_text(tests: list[tuple[tuple[str, int], float, float, int]]) -> str:
    return ", ".join(
        f"against {t} {d}D over {n} seeds p (Holm) {p_text(h)}" for (t, d), _, h, n in tests
    )


def generalization_loss_2d_ca_gs_ra(data: ReportData) -> Claim:
    worlds = [w for w in composite_configurations(data) if abstractions(data, *w)]
    runs = {w: composite_runs(data, *w) for w in worlds}
    examples = {w: baseline_tests(data, *w, "example") for w in worlds}
    lines, holds = [], []
    for (task, dims), chosen in runs.items():
        hits, n = _lost(chosen)
        text = (
            f"{task} {dims}D: {hits} of {n} runs ({hits / n:.0%}) effective on validation but "
            f"not on testing; mean validation - testing gap {_gap(chosen):+.1f}"
        )
        example = examples[(task, dims)]
        if example:
            failing = sorted(s for s, v in example.items() if v < EFFECTIVE)
            apart = [r for r in chosen if r.seed in failing]
            text += (
                f"; the example hierarchy fails the testing fold of {len(failing)} of "
                f"{len(example)} seeds"
            )
            if apart:
                text += f": runs on those folds {_lost(apart)[0]} of {len(apart)} lost, gap "
                text += f"{_gap(apart):+.1f}"
        lines.append(text)
    if TARGET not in runs or len(runs) < 2:
        lines.append("needs 2D CA-GS-RA composites and at least one other task or dimension")
        return Claim(TITLE_6, PAPER_6, RULE_6, bullets(lines), NOT_TESTED)
    tests = _against_others(runs)
    holds += [h < ALPHA for _, _, h, _ in tests]
    lines.append("all runs: " + _paired_text(tests))
    if all(examples[w] for w in worlds):
        passing = {
            w: [r for r in runs[w] if examples[w].get(r.seed, -np.inf) >= EFFECTIVE] for w in worlds
        }
        kept = _against_others(passing)
        holds += [h < ALPHA for _, _, h, _ in kept]
        lines.append(
            "runs whose testing fold the example hierarchy passes: "
            + ", ".join(f"{t} {d}D {_lost(v)[0]} of {len(v)}" for (t, d), v in passing.items())
            + "; "
            + _paired_text(kept)
        )
    else:
        lines.append(
            'no "example" baseline for every task and dims in this database: whether the '
            "loss is in folds no hierarchy of these primitives passes cannot be told"
        )
    return Claim(TITLE_6, PAPER_6, RULE_6, bullets(lines), verdict(holds))


def evolved_goalseek(data: ReportData) -> Claim:
    title = "The evolved GOALSEEK primitive reaches about 139 on testing"
    paper = (
        "Figure 7: the mean BoG fitness on the training and validation sets was above 140 "
        "and the mean BoR fitness on the testing set was 139."
    )
    low, high = PAPER_GOALSEEK_TEST - GOALSEEK_TOLERANCE, PAPER_GOALSEEK_TEST + GOALSEEK_TOLERANCE
    rule = (
        f"holds when (a) the mean BoR testing fitness is within {GOALSEEK_TOLERANCE:g} of "
        f"{PAPER_GOALSEEK_TEST:g} either way ({low:g} to {high:g}; our fitness is the "
        f"paper's Table 2, on its scale) and (b) the mean BoG training and validation fitness "
        f"of the last generation are above {PAPER_GOALSEEK_BOG:g}. The shipped GOALSEEK "
        "primitive, scored on each seed's testing fold, is shown beside it (two-sided "
        "Wilcoxon signed-rank paired by seed), with both goal rates."
    )
    runs = data.select("goalseek", 2, "primitive")
    if not runs:
        return Claim(title, paper, rule, "no goalseek runs in this database", NOT_TESTED)
    test = float(np.mean([r.bor_test for r in runs]))
    training = float(np.mean([r.bog_training[-1] for r in runs]))
    validation = float(np.mean([r.bog_validation[-1] for r in runs]))
    within = bool(low <= test <= high)
    side = "within" if within else ("above" if test > high else "below")
    lines = [
        f"mean BoR testing fitness {test:.1f} ({side} {low:g} to {high:g}); last generation "
        f"mean BoG training {training:.1f}, validation {validation:.1f} ({len(runs)} runs); "
        f"{goal_share(runs):.0%} of the BoR test episodes reach the goal"
    ]
    shipped = baseline_tests(data, "goalseek", 2, "goal-seek")
    if shipped:
        x, y = paired(by_seed(runs), shipped)
        t = wilcoxon_paired(x, y)
        rate = np.mean([b.test_goal_share for b in data.baseline("goalseek", 2, "goal-seek")])
        lines.append(
            f"the shipped GOALSEEK: mean testing fitness {np.mean(list(shipped.values())):.1f}, "
            f"{rate:.0%} of its test episodes reach the goal; evolved less shipped over "
            f"{t.pairs} seeds median {t.median_difference:+.1f}, Wilcoxon p {p_text(t.p)}"
        )
    else:
        lines.append('no "goal-seek" baseline in this database: the shipped GOALSEEK not shown')
    holds = [within, training > PAPER_GOALSEEK_BOG and validation > PAPER_GOALSEEK_BOG]
    return Claim(title, paper, rule, bullets(lines), verdict(holds))
