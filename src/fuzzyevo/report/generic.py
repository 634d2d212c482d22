"""The report of an experiment that does not reproduce the paper (``report.groups``
gives the rule): results by group, with no claim of the paper checked.

It holds the provenance, a table of the groups (runs, BoR testing fitness median,
interquartile range and mean, goal share of the test episodes), the convergence figure
of each group, every pair of groups that differ in exactly one setting compared as
``--compare`` compares them (paired by seed where they share seeds; Holm-corrected over
the pairs), what each group cost, and each group's best ruleset with its paths.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from fuzzyevo.report.comparison import TRAINING_KEY, compare, summary_table
from fuzzyevo.report.data import ReportData, best_run
from fuzzyevo.report.figures import group_convergence_figure, trajectory_figure
from fuzzyevo.report.groups import Group, paper_departures, show, training_notes, varying
from fuzzyevo.report.markdown import _number, _p, best_ruleset_lines, provenance, table, why_lines
from fuzzyevo.report.statistics import a12_magnitude, holm
from fuzzyevo.report.why import why_figures


def slug(name: str) -> str:
    """A group's name as part of a file name."""
    return re.sub(r"[^A-Za-z0-9.=-]+", "_", name).strip("_")


def group_figures(
    data: ReportData, groups: list[Group], directory: Path, why: bool = True
) -> dict[tuple, str]:
    """Each group's convergence figure, the paths of its best run where replayed, and
    (``why``) that run's why figures."""
    figures: dict[tuple, str] = {}
    for k, group in enumerate(groups, start=1):
        stem = f"{k:02d}_{slug(group.name)}"
        figures[("convergence", group.name)] = group_convergence_figure(
            group.name, list(group.runs), directory, f"convergence_{stem}"
        )
        name = trajectory_figure(
            data, best_run(list(group.runs)), directory, f"trajectories_{stem}"
        )
        if name:
            figures[("trajectories", group.name)] = name
        if not why:
            continue
        png, html = why_figures(best_run(list(group.runs)), directory, f"why_{k:02d}")
        if png:
            figures[("why", group.name)] = png
        if html:
            figures[("view", group.name)] = html
    return figures


#: Settings across which fitness is not comparable: another task scores another thing.
INCOMPARABLE = frozenset({"task"})


def one_setting_apart(groups: list[Group]) -> list[tuple[str, Group, Group]]:
    """Every pair of groups (in the groups' order) whose settings differ in exactly one
    key, with that key, unless the key is a task (:data:`INCOMPARABLE`)."""
    pairs = []
    for i, a in enumerate(groups):
        for b in groups[i + 1 :]:
            differences = a.differences(b)
            if len(differences) == 1 and differences[0] not in INCOMPARABLE:
                pairs.append((differences[0], a, b))
    return pairs


def comparisons_section(groups: list[Group]) -> str:
    pairs = one_setting_apart(groups)
    if not pairs:
        return "No two groups differ in exactly one setting: nothing is compared."
    results = [compare(a, b) for _, a, b in pairs]
    adjusted = holm([r.p for r in results])
    rows = [
        (
            f"{key}: {show(a.value(key))} against {show(b.value(key))}",
            a.name,
            b.name,
            f"paired, {r.n} seeds" if r.paired else f"unpaired, {r.n} runs",
            "n/a" if np.isnan(r.difference) else f"{r.difference:+.1f}",
            f"{r.a12:.2f} ({a12_magnitude(r.a12)})",
            _p(r.p),
            _p(float(q)),
        )
        for (key, a, b), r, q in zip(pairs, results, adjusted, strict=True)
    ]
    return "\n".join(
        [
            "Every pair of groups that differ in exactly one setting, A against B, by BoR "
            "testing fitness. Where the same seeds are in both, a run of A and the run of B "
            "with its seed share their folds, so the test is paired: two-sided Wilcoxon "
            "signed-rank over those pairs, the difference being the median of A - B; else "
            "two-sided Mann-Whitney U over all runs, the difference being that of the "
            "medians. A12 is the probability that a run of A beats a run of B (over the "
            "runs the test uses); p (Holm) is corrected over the pairs of this table. "
            "`fuzzyevo report DB --compare A B` gives any two groups in full."
            + (
                " Where the setting is `ge.training_folds`, a pair shares its validation and "
                "testing folds but not its training folds (one fold against eight)."
                if any(key == TRAINING_KEY for key, _, _ in pairs)
                else ""
            ),
            "",
            table(
                ("setting", "A", "B", "test", "difference A - B", "A12", "p", "p (Holm)"),
                rows,
            ),
        ]
    )


def cost_table(groups: list[Group]) -> str:
    rows = []
    for group in groups:
        seconds = sum(r.seconds for r in group.runs)
        steps = sum(r.simulated_steps for r in group.runs)
        rows.append(
            (
                group.name,
                len(group.runs),
                _number(seconds, 0),
                _number(seconds / len(group.runs)),
                f"{steps / 1e6:.0f} M",
            )
        )
    return table(("group", "runs", "worker-seconds", "seconds per run", "agent-steps"), rows)


def best_rulesets(groups: list[Group], figures: dict[tuple, str]) -> str:
    out = []
    for group in groups:
        best = best_run(list(group.runs))
        out += [f"### {group.name}", "", *best_ruleset_lines(best)]
        figure = figures.get(("trajectories", group.name))
        if figure:
            out += ["", f"![paths of run {best.id}](figures/{figure})"]
        out += why_lines(best, figures.get(("why", group.name)), figures.get(("view", group.name)))
        out.append("")
    return "\n".join(out)


def render_generic(data: ReportData, groups: list[Group], figures: dict[tuple, str]) -> str:
    departures = paper_departures(list(data.runs))
    differing = varying(list(data.runs))
    named = (
        "its task, dimensions and controller, then the settings that differ between the "
        f"experiment's runs ({', '.join(differing)}); every other setting is shared by all"
        if differing
        else "its task, dimensions and controller; every other setting is shared by all"
    )
    out = [
        "# fuzzyevo report",
        "",
        provenance(data),
    ]
    if differing:
        out += [
            "",
            "The world and GE parameters above are those of the first run; the settings "
            f"that differ between runs ({', '.join(differing)}) are in the groups' names.",
        ]
    out += [
        "",
        "This experiment does not reproduce the paper's grid ("
        + "; ".join(departures)
        + "), so the paper's claims are not checked here (the rule: README, \"Reading the "
        'report").',
        "",
        "## Results by group",
        "",
        "Runs are grouped by every setting of their specification but the seed: a group's "
        f"runs differ only in their seed, and so in their folds. A group is named by {named}.",
        "",
        summary_table(groups),
        "",
        "## Comparisons",
        "",
        comparisons_section(groups),
        "",
        "## Convergence",
    ]
    for group in groups:
        figure = figures.get(("convergence", group.name))
        if figure:
            out += ["", f"![convergence {group.name}](figures/{figure})"]
    out += ["", "## What it cost", "", cost_table(groups)]
    out += ["", "## The best rulesets", "", best_rulesets(groups, figures)]
    out += [
        "## How to read this report",
        "",
        "- *Best of Generation* (BoG): the ruleset with the highest training fitness in a "
        "generation, also evaluated on the validation fold. *Best of Run* (BoR): the BoG "
        "with the highest validation fitness over the run, evaluated once on the test fold.",
        "- The convergence figures are the mean BoG training and validation fitness over "
        "the group's runs with a 95% confidence band (Student t); the paper's effective "
        "level, about 140, is dashed.",
        "- A fitness of about 150 means the goal was reached without collision; about -150, "
        "a collision; near 0 or below, the agent ran out of time.",
        *training_notes(list(data.runs)),
    ]
    return "\n".join(out) + "\n"
