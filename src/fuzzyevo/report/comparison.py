"""Two groups of runs side by side: ``fuzzyevo report DB --compare A B`` and the generic
report's pairwise comparisons.

Each group is summarized by its runs' Best-of-Run testing fitness (median, interquartile
range, mean) and the share of their test episodes that reach the goal (fitness >=
``GOAL_LEVEL``). The test depends on the seeds. A run's folds come from its seed, so
where the same seeds appear in both groups a run of A and the run of B with its seed
were trained, validated and tested on the same environments (validated and tested
only, where the groups differ in ``ge.training_folds``: a run's training set is then
its seed's fold in one group and eight folds in the other): those pairs are compared
by a two-sided Wilcoxon signed-rank test of ``A - B`` (``statistics.wilcoxon_paired``)
with the median paired difference and A12 over the paired runs; runs whose seed is in
one group only are left out of the test. Where no seed is shared, the two groups are
compared unpaired: two-sided Mann-Whitney U, the difference of the medians, and A12
over all runs. A12 is the probability that a run of A beats a run of B (ties count
half).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fuzzyevo.report.groups import DEFAULT, Group
from fuzzyevo.report.markdown import _number, _p, table
from fuzzyevo.report.statistics import (
    GOAL_LEVEL,
    Summary,
    a12,
    a12_magnitude,
    interquartile_range,
    mann_whitney,
    wilcoxon_paired,
)

SUMMARY_HEADER = (
    "group",
    "runs",
    "BoR test median",
    "IQR",
    "mean",
    f"test episodes >= {GOAL_LEVEL:g} (goal)",
)


def summary_row(group: Group, label: str = "") -> tuple[str, ...]:
    test = [r.bor_test for r in group.runs]
    episodes = np.concatenate([r.bor_test_per_environment for r in group.runs])
    return (
        label + group.name,
        str(len(test)),
        _number(Summary.of(test).median),
        _number(interquartile_range(test)),
        _number(Summary.of(test).mean),
        f"{np.mean(episodes >= GOAL_LEVEL):.0%}" if episodes.size else "n/a",
    )


def summary_table(groups: Sequence[Group], labels: Sequence[str] = ()) -> str:
    labels = list(labels) or [""] * len(groups)
    return table(SUMMARY_HEADER, [summary_row(g, k) for g, k in zip(groups, labels, strict=True)])


@dataclass(frozen=True)
class GroupComparison:
    """Group A against group B, paired by seed where they share seeds."""

    paired: bool
    seeds: tuple[int, ...]  # the seeds in both groups (the pairs), by seed
    n: int  # pairs, or the runs of A and of B together when unpaired
    statistic: float  # W+ (paired) or U
    p: float  # two-sided
    difference: float  # median of A - B over the pairs, or median(A) - median(B)
    a12: float  # over the paired runs, or over all runs


def compare(a: Group, b: Group) -> GroupComparison:
    by_seed_a = {r.seed: r.bor_test for r in a.runs}
    by_seed_b = {r.seed: r.bor_test for r in b.runs}
    shared = tuple(sorted(set(by_seed_a) & set(by_seed_b)))
    if shared:
        x = [by_seed_a[s] for s in shared]
        y = [by_seed_b[s] for s in shared]
        test = wilcoxon_paired(x, y)
        return GroupComparison(
            True, shared, len(shared), test.w_plus, test.p, test.median_difference, a12(x, y)
        )
    xs = [r.bor_test for r in a.runs]
    ys = [r.bor_test for r in b.runs]
    u, p = mann_whitney(xs, ys)
    difference = float(np.median(xs) - np.median(ys))
    return GroupComparison(False, (), len(xs) + len(ys), u, p, difference, a12(xs, ys))


def _signed(value: float) -> str:
    return "n/a" if np.isnan(value) else f"{value:+.1f}"


#: The setting that says how many folds a run trains on (a group's flattened key).
TRAINING_KEY = "ge.training_folds"


def same_training(a: Group, b: Group) -> bool:
    """The runs of A and B train on the same folds for a seed (``ge.training_folds``
    alike; a group whose runs lack the key trains on the seed's fold, the default)."""

    def folds(group: Group) -> str:
        value = group.value(TRAINING_KEY)
        return "1" if value is DEFAULT else repr(value)

    return folds(a) == folds(b)


def describe(result: GroupComparison, shared_training: bool = True) -> str:
    """The test of a comparison in words, as ``--compare`` prints it
    (``shared_training``: the pairs also share their training folds)."""
    effect = f"A12 {result.a12:.2f} ({a12_magnitude(result.a12)})"
    if result.paired:
        seeds = ", ".join(str(s) for s in result.seeds)
        share = (
            "training, validation and testing folds"
            if shared_training
            else "validation and testing folds, not their training folds (ge.training_folds "
            "differs)"
        )
        return (
            f"Paired by seed over {result.n} pair{'' if result.n == 1 else 's'} (seeds {seeds}: "
            f"a run of A and the run of B with its seed share their {share}): median "
            f"difference A - B {_signed(result.difference)}, {effect}; "
            f"two-sided Wilcoxon signed-rank W+ {_number(result.statistic)}, p {_p(result.p)}."
        )
    return (
        "No seed is in both groups, so no run pairs with another (unpaired, "
        f"{result.n} runs): difference of the medians A - B {_signed(result.difference)}, "
        f"{effect}; two-sided Mann-Whitney U {_number(result.statistic)}, p {_p(result.p)}."
    )


def comparison_text(a: Group, b: Group) -> str:
    """``--compare``'s output: the two groups' table and their test, in Markdown."""
    return "\n".join(
        [
            "BoR testing fitness of two groups:",
            "",
            summary_table([a, b], ["A: ", "B: "]),
            "",
            describe(compare(a, b), same_training(a, b)),
        ]
    )
