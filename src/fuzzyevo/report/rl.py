"""The report's section on learner runs (reinforcement learning) against GE.

Read from the database through :mod:`fuzzyevo.store.queries` only: the learner
runs' learning curves (the deterministic policy's mean validation fitness untrained,
at agent-step 0, then after each evaluation interval, against the training
agent-steps consumed; on the logarithmic axis the untrained level is drawn from 1) and the GE runs'
(each generation's Best-of-Generation validation fitness, against the cumulative
agent-steps the run simulated: ``generations.simulated_steps``, the training
episodes of the distinct phenotypes not seen before in the run and the BoG's
validation episodes). Both are drawn on one logarithmic agent-steps axis, each
configuration's mean only where every one of its runs has reached that many
agent-steps (no curve is extended past its budget). Then the Best-of-Run testing
fitness per configuration (the interquartile mean, IQM, with a stratified bootstrap
95% interval: runs resampled within each task, 10,000 times, with a seeded
generator), the agent-steps each configuration's runs needed to first put an
effective controller on the validation fold, and the wall time the runs took. Last,
the same runs in the statistics the RL field reports (:mod:`fuzzyevo.report.rl_field`).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fuzzyevo.report.statistics import EFFECTIVE, stratified_bootstrap
from fuzzyevo.store import queries

#: GE configurations before the learners', in this order.
GE_ORDER = ("monolithic", "full", "large", "medium", "small")
COLORS = {
    "GE monolithic": "tab:red",
    "GE full": "tab:blue",
    "GE large": "tab:green",
    "GE medium": "tab:purple",
    "GE small": "tab:orange",
    "PPO motor": "tab:brown",
    "PPO doa": "tab:pink",
    "SAC motor": "tab:gray",
    "SAC doa": "tab:olive",
}


@dataclass(frozen=True)
class Curve:
    seed: int
    steps: np.ndarray  # agent-steps consumed at each point (increasing)
    validation: np.ndarray  # the evaluated controller's mean validation fitness
    test: float  # the Best-of-Run's mean testing fitness
    seconds: float
    #: agent-steps by kind: (training, validation, testing), None where the database
    #: predates counting them apart (schema 7) or the method does not count them (GE's
    #: testing episodes)
    kinds: tuple[int, int | None, int | None] | None = None


@dataclass(frozen=True)
class Configuration:
    name: str  # "GE monolithic", "PPO doa"
    task: str
    dims: int
    curves: tuple[Curve, ...]
    #: the world its runs ran in (:func:`world_name`); "" for the task and dims alone
    world: str = ""

    @property
    def where(self) -> str:
        """The world's name as the report prints it: ``"ca-gs-ra 2D hazardous"``."""
        return self.world or f"{self.task} {self.dims}D"

    @property
    def budget(self) -> int:
        return int(min(c.steps[-1] for c in self.curves))


def world_name(task: str, dims: int, spec: str) -> str:
    """A run's world as the report names it: task, dims and the world preset its spec's
    ``world`` is (or the nearest preset and what differs: ``report.robustness.world_label``),
    so that two experiments of one task and dims in different worlds are never one."""
    from fuzzyevo.report.robustness import world_label
    from fuzzyevo.world.params import WorldParams

    world = json.loads(spec or "{}").get("world", {})
    return f"{task} {dims}D {world_label(WorldParams(**world))}"


def slug(name: str) -> str:
    """``name`` as part of a file name: ``"ca-gs-ra 2D paper"`` -> ``"ca-gs-ra_2d_paper"``."""
    return re.sub(r"[^a-z0-9-]+", "_", name.lower()).strip("_")


def _training_folds(spec: str, table: str) -> int:
    """How many folds a stored run trained on (``ge`` or ``rl`` ``training_folds``)."""
    params = json.loads(spec or "{}").get(table, {})
    return int(params.get("training_folds", 1)) if isinstance(params, dict) else 1


def _named(name: str, training_folds: int) -> str:
    """A configuration's name, with its training folds where they are not the seed's
    one, so that runs of the two readings of the protocol are never one curve."""
    return name if training_folds == 1 else f"{name} ({training_folds} training folds)"


def configurations(db: queries.Connection, experiment_ids: tuple[int, ...]) -> list[Configuration]:
    """The finished runs of the experiments, GE's and the learners', by configuration
    (a configuration that trains on 8 folds is named so: :func:`_named`)."""
    found: dict[tuple[str, int, str, str], list[Curve]] = {}
    points: dict[int, list[tuple[float, float]]] = {}
    validated: dict[int, list[int | None]] = {}
    for run_id, _training, validation, steps, validation_steps in queries.curves(
        db, experiment_ids
    ):
        points.setdefault(run_id, []).append((steps, validation))
        validated.setdefault(run_id, []).append(validation_steps)
    for row in queries.runs(db, experiment_ids):
        if row.status != "done" or row.controller not in GE_ORDER or row.id not in points:
            continue
        steps, validation = np.array(points[row.id], dtype=float).T
        assert row.bor_test is not None
        name = _named(f"GE {row.controller}", _training_folds(row.spec, "ge"))
        counts = validated[row.id]
        total = int(steps.sum())
        on_validation = None if None in counts else sum(c for c in counts if c is not None)
        kinds: tuple[int, int | None, int | None] = (
            total - (on_validation or 0),
            on_validation,
            None,
        )
        where = world_name(row.task, row.dims, row.spec)
        found.setdefault((row.task, row.dims, where, name), []).append(
            Curve(row.seed, np.cumsum(steps), validation, row.bor_test, row.seconds, kinds)
        )
    learned: dict[int, list[queries.LearnerCurvePoint]] = {}
    for point in queries.learner_curves(db, experiment_ids):
        learned.setdefault(point.run_id, []).append(point)
    for lrow in queries.learner_runs(db, experiment_ids):
        if lrow.status != "done" or lrow.id not in learned:
            continue
        run_points = learned[lrow.id]
        scores = np.array([p.validation for p in run_points], dtype=float)
        training = np.array([p.agent_steps for p in run_points], dtype=float)
        counted = all(p.validation_steps is not None for p in run_points)
        # A point sits at the agent-steps spent before it was scored: training and the
        # earlier evaluations' episodes (so the untrained policy is at 0, as GE's axis
        # holds every generation's validation too); unrecorded (before schema 7): training
        spent = [p.validation_steps or 0 for p in run_points]
        steps = training + np.concatenate([[0.0], np.cumsum(spent[:-1])])
        kinds = (int(training[-1]), sum(spent) if counted else None, lrow.bor_test_steps)
        assert lrow.bor_test is not None
        name = _named(f"{lrow.algorithm.upper()} {lrow.action}", _training_folds(lrow.spec, "rl"))
        where = world_name(lrow.task, lrow.dims, lrow.spec)
        found.setdefault((lrow.task, lrow.dims, where, name), []).append(
            Curve(lrow.seed, steps, scores, lrow.bor_test, lrow.seconds, kinds)
        )
    order = [f"GE {c}" for c in GE_ORDER] + ["PPO motor", "PPO doa", "SAC motor", "SAC doa"]

    def rank(key: tuple[str, int, str, str]) -> tuple:
        base = key[3].split(" (")[0]  # an 8-fold configuration sorts beside its 1-fold one
        return (*key[:3], order.index(base) if base in order else len(order), key[3])

    return [
        Configuration(name, task, dims, tuple(sorted(curves, key=lambda c: c.seed)), where)
        for (task, dims, where, name), curves in sorted(found.items(), key=lambda kv: rank(kv[0]))
    ]


def value_at(curve: Curve, steps: np.ndarray, best: bool = False) -> np.ndarray:
    """The curve's value at each of ``steps`` (that of its last point at or before it:
    NaN before its first point and after its last); ``best``: the best so far."""
    values = np.maximum.accumulate(curve.validation) if best else curve.validation
    index = np.searchsorted(curve.steps, steps, side="right") - 1
    out = np.where(index >= 0, values[np.clip(index, 0, None)], np.nan)
    return np.where(steps > curve.steps[-1], np.nan, out)


def mean_curve(config: Configuration, steps: np.ndarray, best: bool = False) -> np.ndarray:
    """The runs' mean at each of ``steps``; NaN where some run has no value there."""
    return np.stack([value_at(c, steps, best) for c in config.curves]).mean(axis=0)


def first_effective(curve: Curve, level: float = EFFECTIVE) -> float | None:
    """The agent-steps at which the curve first reaches ``level`` (None: never)."""
    reached = np.flatnonzero(curve.validation >= level)
    return float(curve.steps[reached[0]]) if len(reached) else None


def times_to_effective(
    config: Configuration, level: float = EFFECTIVE
) -> tuple[np.ndarray, np.ndarray]:
    """``(durations, observed)`` for :func:`~fuzzyevo.report.rl_statistics.kaplan_meier`:
    the agent-steps at which each run's validation fitness first reached ``level``, or,
    for a run that never did, its last evaluation's agent-steps, censored (it says only
    that the time is longer than its budget)."""
    durations, observed = [], []
    for curve in config.curves:
        reached = first_effective(curve, level)
        durations.append(float(curve.steps[-1]) if reached is None else reached)
        observed.append(reached is not None)
    return np.array(durations), np.array(observed, dtype=bool)


def learning_figure(
    configs: list[Configuration],
    directory: Path,
    stem: str,
    floors: dict[str, float] | None = None,
) -> str:
    """Mean validation fitness (left) and best so far (right) against agent-steps;
    ``floors``: each floor's mean validation fitness (label -> level), a horizontal line
    on both panels (a floor needs no training: its level holds from agent-step 0)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    directory.mkdir(parents=True, exist_ok=True)
    low = min(c.steps[0] for config in configs for c in config.curves)
    high = max(max(c.steps[-1] for c in config.curves) for config in configs)
    # each run's points too, so that a curve is drawn to its very end
    ends = [c.steps for config in configs for c in config.curves]
    grid = np.unique(np.concatenate([np.geomspace(max(low, 1.0), high, 400), *ends]))
    figure, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    for ax, best, title in (
        (axes[0], False, "evaluated controller"),
        (axes[1], True, "best so far (the model selection)"),
    ):
        for config in configs:
            ax.plot(
                grid,
                mean_curve(config, grid, best),
                label=f"{config.name} ({len(config.curves)} runs)",
                color=COLORS.get(config.name),
                linestyle="-" if config.name.startswith("GE") else "--",
            )
        ax.axhline(140.0, color="black", linestyle=":", linewidth=0.8)
        for (label, level), style in zip((floors or {}).items(), ("-.", (0, (5, 5))), strict=False):
            ax.axhline(level, color="gray", linestyle=style, linewidth=1, label=f"{label} (floor)")
        ax.set_xscale("log")
        # the runs' span, set: where no step is reached by every run (each run one
        # generation long), nothing finite is drawn and the log axis has no data to fit
        ax.set_xlim(max(low, 1.0) / 1.2, max(high, 1.0) * 1.2)
        ax.xaxis.set_minor_formatter(NullFormatter())  # decades only: minor labels overlap
        ax.set_xlabel("agent-steps consumed")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("mean validation fitness")
    axes[1].legend(fontsize=8, loc="lower right")
    figure.tight_layout()
    for suffix in ("png", "pdf"):
        figure.savefig(directory / f"{stem}.{suffix}", dpi=120)
    plt.close(figure)
    return f"{stem}.png"


def _number(value: float) -> str:
    return f"{value:,.0f}" if abs(value) >= 1000 else f"{value:.1f}"


def rl_section(
    db: queries.Connection,
    experiment_ids: tuple[int, ...],
    figures: Path,
    require_learners: bool = True,
    note: str = "",
) -> str | None:
    """The section's markdown (None when the experiments have no learner runs, or with
    ``require_learners=False`` no finished runs at all: then GE's are compared alone);
    ``note``: printed under every claim rule's table (a study's caveats)."""
    if require_learners and not queries.has_learner_runs(db, experiment_ids):
        return None
    configs = configurations(db, experiment_ids)
    if not configs:
        return None
    learners = [c for c in configs if not c.name.startswith("GE")]
    if not learners and require_learners:
        return "## Reinforcement learning\n\nNo learner run has finished yet.\n"
    versions = sorted({r.versions for r in queries.learner_runs(db, experiment_ids) if r.versions})
    rng = np.random.default_rng(20261214)
    out = ["## Reinforcement learning against GE" if learners else "## GE's methods", ""]
    eight = any("training folds)" in c.name for c in configs)
    out += [
        "The same protocol as the GE runs (paper, section 6): the runs of seed s train on "
        "fold s mod 10"
        + (" (those named with 8 training folds: on every fold but the next two)" if eight else "")
        + ", select on fold (s + 1) mod 10 and are scored on fold (s + 2) mod 10. "
        "A learner's controller is evaluated (deterministic policy, every validation "
        "environment) every `eval_every` training agent-steps; its Best of Run is the "
        "evaluated model with the best mean validation fitness, scored once on the testing "
        "fold. Both axes count every step a method simulated before the point: GE's, "
        "the training episodes of phenotypes new to the run and the BoG's validation "
        "episodes; the learners', their training agent-steps and their earlier "
        "evaluations' episodes (the untrained policy at 0). The table of agent-steps "
        "by kind below gives each apart.",
        "",
    ]
    # rl_field reads this module's configurations: imported here, not at the top
    from fuzzyevo.report.rl_field import field_section, floors

    baselines = queries.baselines(db, experiment_ids)
    # a baseline pairs with the GE runs of its experiment, task and dims: their world
    worlds = {
        (r.experiment_id, r.task, r.dims): world_name(r.task, r.dims, r.spec)
        for r in queries.runs(db, experiment_ids)
    }
    floor_data = floors(baselines, worlds)
    for where in dict.fromkeys(c.where for c in configs):  # in the configurations' order
        group = [c for c in configs if c.where == where]
        levels = {
            label: float(np.mean(data["validation"][where]))
            for label, data in floor_data.items()
            if where in data.get("validation", {})
        }
        name = learning_figure(group, figures, f"rl_learning_{slug(where)}", levels)
        task, dims, *world = where.split(" ", 2)
        title = " ".join([task.upper(), dims, *world])
        out += [f"### {title}", "", f"![learning curves](figures/{name})", ""]
        out += [
            "Each configuration's mean over its runs, drawn only where every run has "
            "reached that many agent-steps; dotted: the paper's effective level (140); "
            "grey lines: the floors' mean validation fitness (no training: from step 0).",
            "",
        ]
        # the learners' budgets, and the agent-steps every GE run has reached
        ge_budgets = [c.budget for c in group if c.name.startswith("GE")]
        common = sorted(
            {c.budget for c in group if not c.name.startswith("GE")}
            | ({min(ge_budgets)} if ge_budgets else set())
        )
        head = " | ".join(f"best at {_number(b)}" for b in common)
        out += [
            f"| configuration | runs | budget (agent-steps) | IQM BoR test [95% CI] | {head} |",
            "|---|---|---|---|" + "---|" * len(common),
        ]
        for config in group:
            point, lo, hi = stratified_bootstrap([[c.test for c in config.curves]], rng=rng)
            at = [mean_curve(config, np.array([float(b)]), best=True)[0] for b in common]
            cells = " | ".join("—" if np.isnan(v) else f"{v:.1f}" for v in at)
            out.append(
                f"| {config.name} | {len(config.curves)} | {_number(config.budget)} | "
                f"{point:.1f} [{lo:.1f}, {hi:.1f}] | {cells} |"
            )
        out += [
            "",
            "*IQM BoR test*: the interquartile mean of the runs' Best-of-Run mean testing "
            "fitness, with a stratified percentile bootstrap 95% interval (10,000 resamples "
            "of the runs within the task). *best at N*: the mean over runs of the best "
            "validation fitness reached within N agent-steps (— : some run had not been "
            "evaluated by then; GE's first generation alone costs about "
            f"{_number(_first_points(group))} agent-steps).",
            "",
            f"| configuration | runs reaching {EFFECTIVE:.0f} on validation | "
            "median agent-steps to reach it | seconds per run (mean) | "
            "agent-steps per second |",
            "|---|---|---|---|---|",
        ]
        for config in group:
            reached = [s for c in config.curves if (s := first_effective(c)) is not None]
            median = _number(float(np.median(reached))) if reached else "never"
            seconds = float(np.mean([c.seconds for c in config.curves]))
            rate = sum(c.steps[-1] for c in config.curves) / sum(c.seconds for c in config.curves)
            out.append(
                f"| {config.name} | {len(reached)} of {len(config.curves)} | {median} | "
                f"{seconds:.1f} | {_number(rate)} |"
            )
        out += [
            "",
            f"The effective level is the report's ({EFFECTIVE:.0f}: the paper's ~140 less "
            "room for noise). Seconds per run are the runs' own time on one core (a learner's "
            "includes its evaluations and checkpoints); agent-steps per second divide the "
            "agent-steps of the axis by them.",
            "",
        ]
        out += _kinds_table(group)
    rng = np.random.default_rng(20261215)
    out += [field_section(configs, baselines, figures, rng, baseline_worlds=worlds, note=note), ""]
    if versions:
        libraries = ", ".join(f"{k} {v}" for k, v in sorted(json.loads(versions[-1]).items()))
        out += [f"Learner libraries: {libraries}.", ""]
    return "\n".join(out)


def _kinds_table(group: list[Configuration]) -> list[str]:
    """Each configuration's agent-steps per run by kind (means over its runs)."""

    def mean(values: list[int | None]) -> str:
        known = [v for v in values if v is not None]
        return "not recorded" if len(known) < len(values) else _number(float(np.mean(known)))

    out = [
        "| configuration | training | validation | testing | in all |",
        "|---|---|---|---|---|",
    ]
    for config in group:
        kinds = [c.kinds or (int(c.steps[-1]), None, None) for c in config.curves]
        ge = config.name.startswith("GE")
        if ge and any(k[1] is None for k in kinds):  # before schema 7: one figure
            total = _number(float(np.mean([c.steps[-1] for c in config.curves])))
            out.append(
                f"| {config.name} | {total} (with validation) | not recorded | — | {total} |"
            )
            continue
        cells = [mean([k[i] for k in kinds]) for i in range(2)]
        cells.append("not counted" if ge else mean([k[2] for k in kinds]))
        whole = (
            _number(float(np.mean([sum(v or 0 for v in k) for k in kinds])))
            if all(None not in k[: 2 if ge else 3] for k in kinds)
            else "not recorded"
        )
        out.append(f"| {config.name} | {' | '.join(cells)} | {whole} |")
    out += [
        "",
        "*Agent-steps by kind*, per run (means over the runs): a learner's training "
        "steps, its evaluations' episodes on the validation fold (the untrained policy "
        "and each interval's) and its Best of Run's testing episodes; GE's, the "
        "training episodes of phenotypes new to the run and each generation's "
        "Best-of-Generation validation episodes "
        "(its Best of Run's testing episodes are not counted: *in all* leaves them out). "
        "Not recorded: the run's database predates schema version 7.",
        "",
    ]
    return out


def _first_points(configs: list[Configuration]) -> float:
    """GE's mean agent-steps of generation 0 (the first point of its curves)."""
    ge = [c.steps[0] for config in configs if config.name.startswith("GE") for c in config.curves]
    return float(np.mean(ge)) if ge else float("nan")
