"""The report's figures (matplotlib, Agg), each written as PNG and PDF.

Figures 5 and 6 of the paper: the mean Best-of-Generation validation fitness per
generation over the runs, one line per controller, with a 95% confidence band, a
panel per dimension, and as horizontal lines the mean testing fitness of two
baselines that are not evolved (the best constant composite of each seed's folds
and the shipped example hierarchy), where the database has them. Figure 7: the
evolved GOALSEEK primitive's Best-of-Generation training and validation fitness
(the same figure is drawn for each group of runs in the generic report,
``report.generic``). Then box plots of Best-of-Run testing fitness, and the paths of
each controller's best Best-of-Run ruleset in its test fold.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fuzzyevo.report.data import ReportData, Run, stacked
from fuzzyevo.report.statistics import mean_band
from fuzzyevo.viz.paths import plot_paths

COLORS = {
    "monolithic": "tab:red",
    "full": "tab:blue",
    "large": "tab:green",
    "medium": "tab:purple",
    "small": "tab:orange",
    "primitive": "tab:blue",
}
EFFECTIVE_LINE = 140.0  # the paper: "an effective controller ... approximately 140"
#: The baselines drawn in figures 5 and 6: kind, legend label, colour, line style
#: (neither dashed like the effective level).
BASELINE_LINES = (
    ("constant", "best constant composite", "black", "-."),
    ("example", "example hierarchy", "tab:brown", ":"),
)
TASK_TITLES = {"ca-gs": "CA-GS", "ca-gs-ra": "CA-GS-RA", "goalseek": "GOALSEEK"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(figure, directory: Path, stem: str, dpi: int = 130) -> str:
    directory.mkdir(parents=True, exist_ok=True)
    for suffix in ("png", "pdf"):
        figure.savefig(directory / f"{stem}.{suffix}", dpi=dpi)
    _pyplot().close(figure)
    return f"{stem}.png"


def _band(ax, runs: list[Run], attribute: str, label: str, color: str) -> None:
    mean, half = mean_band(stacked(runs, attribute))
    generations = np.arange(len(mean))
    ax.plot(generations, mean, color=color, lw=1.6, label=f"{label} (n={len(runs)})")
    ax.fill_between(generations, mean - half, mean + half, color=color, alpha=0.18, lw=0)


def convergence_figure(data: ReportData, task: str, directory: Path, stem: str) -> str:
    plt = _pyplot()
    dims_list = sorted({d for t, d in data.configurations() if t == task})
    figure, axes = plt.subplots(
        1, len(dims_list), figsize=(5.2 * len(dims_list), 4.0), squeeze=False, sharey=True
    )
    for ax, dims in zip(axes.flat, dims_list, strict=True):
        for controller in data.controllers(task, dims):
            runs = data.select(task, dims, controller)
            _band(ax, runs, "bog_validation", controller, COLORS[controller])
        for kind, label, color, style in BASELINE_LINES:
            baselines = data.baseline(task, dims, kind)
            if baselines:  # a test mean, not a curve: no evolution, so no generations
                mean = float(np.mean([b.test for b in baselines]))
                ax.axhline(
                    mean, color=color, ls=style, lw=1.2,
                    label=f"{label}, mean test {mean:.1f} (not evolved)",
                )  # fmt: skip
        ax.axhline(EFFECTIVE_LINE, color="0.5", ls="--", lw=0.8)
        ax.set_title(f"{dims}-dimensional {TASK_TITLES.get(task, task)}")
        ax.set_xlabel("generation")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    axes.flat[0].set_ylabel("mean Best-of-Generation validation fitness")
    figure.suptitle(
        "Mean over runs, 95% confidence band; grey dashed: the paper's effective level (140)\n"
        "Baselines (not evolved): mean testing fitness over the seeds",
        fontsize=9,
    )
    figure.tight_layout()
    return _save(figure, directory, stem)


def primitive_figure(data: ReportData, task: str, dims: int, directory: Path, stem: str) -> str:
    plt = _pyplot()
    runs = data.select(task, dims, "primitive")
    figure, ax = plt.subplots(figsize=(5.6, 4.0))
    _band(ax, runs, "bog_training", "training", "tab:blue")
    _band(ax, runs, "bog_validation", "validation", "tab:orange")
    ax.axhline(EFFECTIVE_LINE, color="0.5", ls="--", lw=0.8)
    ax.set_title(f"Evolved {TASK_TITLES.get(task, task)} primitive, {dims}D")
    ax.set_xlabel("generation")
    ax.set_ylabel("mean Best-of-Generation fitness")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    figure.tight_layout()
    return _save(figure, directory, stem)


def group_convergence_figure(name: str, runs: list[Run], directory: Path, stem: str) -> str:
    """One group's mean Best-of-Generation training and validation fitness (the generic
    report's figure, one per group)."""
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(5.6, 4.0))
    _band(ax, runs, "bog_training", "training", "tab:blue")
    _band(ax, runs, "bog_validation", "validation", "tab:orange")
    ax.axhline(EFFECTIVE_LINE, color="0.5", ls="--", lw=0.8)
    ax.set_title(name, fontsize=9)
    ax.set_xlabel("generation")
    ax.set_ylabel("mean Best-of-Generation fitness")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    figure.tight_layout()
    return _save(figure, directory, stem)


def box_figure(data: ReportData, task: str, directory: Path, stem: str) -> str:
    plt = _pyplot()
    dims_list = sorted({d for t, d in data.configurations() if t == task})
    figure, axes = plt.subplots(
        1, len(dims_list), figsize=(5.2 * len(dims_list), 4.0), squeeze=False, sharey=True
    )
    jitter = np.random.default_rng(0)  # only where the dots sit, never a result
    for ax, dims in zip(axes.flat, dims_list, strict=True):
        controllers = data.controllers(task, dims)
        values = [[r.bor_test for r in data.select(task, dims, c)] for c in controllers]
        ax.boxplot(values, showfliers=False)
        ax.set_xticks(range(1, len(controllers) + 1), controllers)
        for k, (controller, v) in enumerate(zip(controllers, values, strict=True), start=1):
            x = k + jitter.uniform(-0.15, 0.15, len(v))
            ax.plot(x, v, "o", ms=3, alpha=0.6, color=COLORS[controller])
        ax.axhline(EFFECTIVE_LINE, color="0.5", ls="--", lw=0.8)
        ax.set_title(f"{dims}-dimensional {TASK_TITLES.get(task, task)}")
        ax.grid(alpha=0.3, axis="y")
    axes.flat[0].set_ylabel("Best-of-Run testing fitness")
    figure.tight_layout()
    return _save(figure, directory, stem)


def team_size(run: Run) -> int:
    """The agents of a team world in the run's world (1: one agent per episode)."""
    agents = (run.spec or {}).get("world", {}).get("agents", 1)
    return int(agents)


def trajectory_figure(data: ReportData, run: Run, directory: Path, stem: str) -> str | None:
    replays = data.replays.get(run.id)
    if not replays:
        return None
    directory.mkdir(parents=True, exist_ok=True)
    caption = (
        f"{TASK_TITLES.get(run.task, run.task)} {run.dims}D, {run.controller}: best Best-of-Run "
        f"ruleset (run {run.id}, seed {run.seed}), test fold {run.folds[2]}, "
        f"test fitness {run.bor_test:.1f}"
    )
    k = team_size(run)
    if k == 1:
        titles = [f"env {r.environment} ({r.fitness:.0f})" for r in replays]
    else:  # a team world per panel: its number and the team fitness (the agents' mean)
        titles = [
            f"env {replays[t].environment // k} "
            f"({math.fsum(r.fitness for r in replays[t : t + k]) / k:.0f})"
            for t in range(0, len(replays), k)
        ]
    plot_paths(
        [directory / f"{stem}.png", directory / f"{stem}.pdf"],
        [r.geometry for r in replays],
        [r.path for r in replays],
        [r.outcome for r in replays],
        titles,
        caption,
        k,
    )
    return f"{stem}.png"


def environment_figure(data: ReportData, task: str, directory: Path, stem: str) -> str:
    """Mean BoR testing fitness per test environment (columns) and controller (rows):
    which environments each controller solves, the evidence behind a mean."""
    plt = _pyplot()
    dims_list = sorted({d for t, d in data.configurations() if t == task})
    rows, labels = [], []
    for dims in dims_list:
        for controller in data.controllers(task, dims):
            sums: dict[int, list[float]] = {}
            for run in data.select(task, dims, controller):
                first = run.folds[2] * len(run.bor_test_per_environment)
                for k, fitness in enumerate(run.bor_test_per_environment):
                    sums.setdefault(first + k, []).append(fitness)
            count = max(sums) + 1 if sums else 0
            rows.append([np.mean(sums[e]) if e in sums else np.nan for e in range(count)])
            labels.append(f"{dims}D {controller}")
    width = max(len(r) for r in rows)
    grid = np.full((len(rows), width), np.nan)
    for k, row in enumerate(rows):
        grid[k, : len(row)] = row
    figure, ax = plt.subplots(figsize=(min(16, 2 + 0.32 * width), 1.2 + 0.38 * len(rows)))
    image = ax.imshow(grid, aspect="auto", cmap="RdYlGn", vmin=-150, vmax=150)
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    ax.set_xticks(range(0, width, 4))
    ax.set_xlabel("test environment (folds of 4)")
    ax.set_title(
        f"{TASK_TITLES.get(task, task)}: mean BoR testing fitness per environment", fontsize=10
    )
    figure.colorbar(image, ax=ax, fraction=0.025, pad=0.01)
    figure.tight_layout()
    return _save(figure, directory, stem)
