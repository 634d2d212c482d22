"""The learner and GE runs in the statistics the RL field reports (issue 24, item 6).

From the runs of :func:`fuzzyevo.report.rl.configurations` (and the store's
baselines): the IQM of the Best-of-Run testing fitness per method with stratified
bootstrap intervals (the worlds are the strata), the probability of improvement of
every method over every other, the performance profile of the BoR testing fitness,
and per world the Kaplan-Meier curve of the agent-steps to a first effective
controller on the validation fold, a run that never got there censored at its last
evaluation. The estimators are :mod:`fuzzyevo.report.rl_statistics`.

The floors are controllers that need no training: the best constant composite (the
store's ``constant`` baselines, one per seed) and the equal-DOA composite when a
caller has its scores (the experiments do not store it yet). They are rows of the IQM
table, vertical lines on the profile (at their IQM) and horizontal ones on the
survival curves: a floor effective on validation is effective from agent-step 0
(``S = 0``), one that is not never gets there (``S = 1``).

The figures are drawn from arrays (:func:`profile_figure`, :func:`survival_figure`),
so a study can draw them without a store.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from fuzzyevo.report.figures import _pyplot
from fuzzyevo.report.figures import _save as save_figure
from fuzzyevo.report.rl import COLORS, Configuration, slug, times_to_effective
from fuzzyevo.report.rl_claims import ALL_WORLDS, FinalVerdict, claims_part, final_performance
from fuzzyevo.report.rl_statistics import (
    Interval,
    TaskScores,
    iqm,
    kaplan_meier,
    performance_profile,
    stratified_bootstrap_ci,
)
from fuzzyevo.report.statistics import EFFECTIVE
from fuzzyevo.store import queries

#: One method's scores by world ("ca-gs-ra 2D") and run.
ByWorld = dict[str, np.ndarray]
#: The label of each baseline kind that is a floor.
FLOOR_LABELS = {"constant": "best constant composite", "equal": "equal-DOA composite"}
#: Resamples of the IQM's and the probability of improvement's intervals.
REPS = 10_000


#: Where a baseline's world is: (experiment id, task, dims) -> the world's name.
BaselineWorlds = Mapping[tuple[int, str, int], str]


def world(task: str, dims: int) -> str:
    return f"{task} {dims}D"


def _baseline_world(b: queries.BaselineRow, worlds: BaselineWorlds | None) -> str:
    """The baseline's world: its runs' (``worlds``), else its task and dims alone (as a
    :class:`Configuration` without a world names its own)."""
    if worlds is None:
        return world(b.task, b.dims)
    return worlds.get((b.experiment_id, b.task, b.dims), world(b.task, b.dims))


def bor_scores(configs: Sequence[Configuration]) -> dict[str, ByWorld]:
    """Each method's Best-of-Run testing fitness, by world, in run (seed) order."""
    out: dict[str, ByWorld] = {}
    for config in configs:
        out.setdefault(config.name, {})[config.where] = np.array([c.test for c in config.curves])
    return out


def floors(
    baselines: Sequence[queries.BaselineRow], worlds: BaselineWorlds | None = None
) -> dict[str, dict[str, ByWorld]]:
    """The floor baselines' testing (``"test"``) and validation (``"validation"``)
    fitness by label and world, one value per seed in seed order (``worlds``: where
    each experiment's baselines are, :data:`BaselineWorlds`)."""
    out: dict[str, dict[str, ByWorld]] = {}
    for kind, label in FLOOR_LABELS.items():
        rows = sorted((b for b in baselines if b.kind == kind), key=lambda b: b.seed)
        for split in ("test", "validation"):
            by_world: dict[str, list[float]] = {}
            for b in rows:
                by_world.setdefault(_baseline_world(b, worlds), []).append(getattr(b, split))
            if by_world:
                out.setdefault(label, {})[split] = {w: np.array(v) for w, v in by_world.items()}
    return out


def floor_seeds(
    baselines: Sequence[queries.BaselineRow], worlds: BaselineWorlds | None = None
) -> dict[str, dict[str, dict[int, float]]]:
    """The floors' testing fitness by label, world and seed (C-R3 pairs them by seed)."""
    out: dict[str, dict[str, dict[int, float]]] = {}
    for b in baselines:
        if b.kind in FLOOR_LABELS:
            by_world = out.setdefault(FLOOR_LABELS[b.kind], {})
            by_world.setdefault(_baseline_world(b, worlds), {})[b.seed] = float(b.test)
    return out


def _save(figure, directory: Path, stem: str) -> str:
    return save_figure(figure, directory, stem, dpi=120)


def profile_figure(
    scores: Mapping[str, TaskScores],
    floor_levels: Mapping[str, float],
    directory: Path,
    stem: str,
    rng: np.random.Generator,
) -> str:
    """The run-score distribution of each method (the fraction of its runs scoring above
    tau, pooled over its worlds) with its 95% band; each floor a vertical line at its
    score. Returns the PNG's name."""
    plt = _pyplot()
    values = np.concatenate([np.ravel(v) for s in scores.values() for v in _values(s)])
    low = min(float(values.min()), *floor_levels.values()) if floor_levels else values.min()
    high = max(float(values.max()), *floor_levels.values()) if floor_levels else values.max()
    taus = np.linspace(low - 1.0, high + 1.0, 201)
    figure, ax = plt.subplots(figsize=(7, 4.5))
    for name, method in scores.items():
        profile = performance_profile(method, taus, rng=rng)
        color = COLORS.get(name)
        ax.plot(taus, profile.fraction, label=name, color=color)
        ax.fill_between(taus, profile.low, profile.high, color=color, alpha=0.15, linewidth=0)
    for (label, level), style in zip(floor_levels.items(), ("-.", ":"), strict=False):
        ax.axvline(level, color="black", linestyle=style, linewidth=1, label=f"{label} (floor)")
    ax.set_xlabel("Best-of-Run mean testing fitness (tau)")
    ax.set_ylabel("fraction of runs with fitness > tau")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    figure.tight_layout()
    return _save(figure, directory, stem)


def _values(scores: TaskScores) -> list[np.ndarray]:
    if isinstance(scores, Mapping):
        return [np.asarray(v, dtype=float) for v in scores.values()]
    return [np.asarray(scores, dtype=float)]


def survival_figure(
    times: Mapping[str, tuple[np.ndarray, np.ndarray]],
    floor_effective: Mapping[str, bool],
    directory: Path,
    stem: str,
    level: float = EFFECTIVE,
) -> str:
    """Each method's Kaplan-Meier curve of the agent-steps to a first effective
    controller (its pointwise 95% band shaded, censored runs marked +); each floor a
    horizontal line, at 0 when it is effective without training, at 1 when it never is.
    A symmetric-log axis keeps agent-step 0 (an untrained policy scored there)."""
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(7, 4.5))
    longest = max(float(np.max(d)) for d, _ in times.values())
    for name, (durations, observed) in times.items():
        curve = kaplan_meier(durations, observed)
        color = COLORS.get(name)
        # from step 0 (S = 1) to the longest run, the last step held to the end
        x = np.r_[0.0, curve.times, longest]
        ends = (curve.survival, curve.low, curve.high)
        y, low, high = (np.r_[1.0, v, v[-1] if v.size else 1.0] for v in ends)
        label = f"{name} ({int(np.sum(observed))} of {len(durations)})"
        ax.step(x, y, where="post", color=color, label=label)
        ax.fill_between(x, low, high, step="post", color=color, alpha=0.12, linewidth=0)
        if curve.censored.size:
            ax.plot(curve.censored, curve.at(curve.censored), "+", color=color, markersize=9)
    for (label, effective), style in zip(floor_effective.items(), ("-.", ":"), strict=False):
        where = "effective from step 0" if effective else "never effective"
        ax.axhline(
            0.0 if effective else 1.0,
            color="black",
            linestyle=style,
            linewidth=1,
            label=f"{label} (floor: {where})",
        )
    positive = [float(np.min(d[d > 0])) for d, _ in times.values() if np.any(d > 0)]
    ax.set_xscale("symlog", linthresh=min(positive) / 2 if positive else 1.0)
    ax.set_xlabel("agent-steps")
    ax.set_ylabel(f"fraction of runs not yet at {level:.0f} on validation")
    ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    figure.tight_layout()
    return _save(figure, directory, stem)


def _cell(found: Interval) -> str:
    return f"{found.point:.1f} [{found.low:.1f}, {found.high:.1f}]"


def _steps(value: float) -> str:
    return "not reached" if np.isinf(value) else f"{value:,.0f}"


def field_section(
    configs: Sequence[Configuration],
    baselines: Sequence[queries.BaselineRow],
    figures: Path,
    rng: np.random.Generator,
    extra_floors: Mapping[str, Mapping[str, ByWorld]] | None = None,
    baseline_worlds: BaselineWorlds | None = None,
    note: str = "",
) -> str:
    """The markdown (with its figures written to ``figures``) of the statistics above,
    then the claim rules' verdicts (:mod:`fuzzyevo.report.rl_claims`).
    ``extra_floors``: more floors, label -> {"test" | "validation": by world}, as
    :func:`floors` gives them (a study's own: they are in the tables and figures, not
    in C-R3, which pairs floors with runs by seed); ``baseline_worlds``: where each
    experiment's baselines are (:data:`BaselineWorlds`; None: by task and dims); ``note``:
    printed under each claim rule's table (a study's caveats)."""
    methods = bor_scores(configs)
    floor_data = {**floors(baselines, baseline_worlds), **(extra_floors or {})}
    worlds = sorted({w for by_world in methods.values() for w in by_world})
    out = ["### Statistics as the field reports them", ""]
    out += [
        "Following rliable's practice (Agarwal et al. 2021): the interquartile mean (IQM) "
        "of the Best-of-Run testing fitness with stratified bootstrap 95% intervals "
        f"({REPS:,} resamples of the runs within each world, the worlds fixed), the "
        "probability of improvement, and the performance profile. All worlds: each "
        "method's runs of every world it ran in, pooled for the IQM.",
        "",
        "| method | runs | IQM, all worlds | " + " | ".join(worlds) + " |",
        "|---|---|---|" + "---|" * len(worlds),
    ]
    rows = {name: by_world for name, by_world in methods.items()}
    rows |= {f"*{label}*": data["test"] for label, data in floor_data.items() if "test" in data}
    for name, by_world in rows.items():
        overall = stratified_bootstrap_ci(by_world, rng=rng, reps=REPS)
        cells = [
            _cell(stratified_bootstrap_ci(by_world[w], rng=rng, reps=REPS))
            if w in by_world
            else "—"
            for w in worlds
        ]
        runs = sum(len(v) for v in by_world.values())
        out.append(f"| {name} | {runs} | {_cell(overall)} | " + " | ".join(cells) + " |")
    out += [
        "",
        "Rows in italics are floors (no training): one value per seed, their folds the "
        "runs'. The equal-DOA composite is stored by `fuzzyevo report --worlds ... --replay`.",
        "",
    ]
    # every pair's P(A > B), per world and over the worlds both ran in, drawn once: the
    # matrix and C-R1's verdicts print the same intervals
    final = final_performance(rows, rng=rng, reps=REPS)
    out += _improvement_table(list(rows), final)
    levels = {label: iqm(data["test"]) for label, data in floor_data.items() if "test" in data}
    name = profile_figure(methods, levels, figures, "rl_profile", rng)
    out += [
        f"![performance profiles](figures/{name})",
        "",
        "The fraction of each method's runs (all worlds) whose BoR testing fitness is above "
        "tau, with pointwise 95% stratified bootstrap bands; vertical lines: the floors' IQM.",
        "",
    ]
    out += _survival_part(configs, floor_data, figures)
    seeds = floor_seeds(baselines, baseline_worlds)
    between_methods = [v for v in final if v.first in methods and v.second in methods]
    out += claims_part(configs, seeds, between_methods, note)
    return "\n".join(out)


def _improvement_table(names: list[str], final: Sequence[FinalVerdict]) -> list[str]:
    """P(row > column) over the worlds the two share, with its 95% interval: C-R1's
    intervals (``final``), the reverse of a pair its complement (``P(B > A) = 1 - P(A > B)``
    exactly, resample by resample, ties counting one half)."""
    out = [
        "P(row > column): the probability that a run of the row's method scores above one "
        "of the column's on testing, ties counting one half (the Mann-Whitney U / (n m)), "
        "averaged over the worlds both ran in, with a stratified bootstrap 95% interval.",
        "",
        "| P(row > column) | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    pairs: dict[tuple[str, str], Interval] = {}
    for v in final:
        pooled = v.world == ALL_WORLDS
        if pooled or (v.first, v.second) not in pairs:  # one world, or all of them
            found = v.improvement
            pairs[(v.first, v.second)] = found
            pairs[(v.second, v.first)] = Interval(1 - found.point, 1 - found.high, 1 - found.low)
    for a in names:
        cells = [
            "—"
            if (a, b) not in pairs
            else f"{pairs[(a, b)].point:.2f} [{pairs[(a, b)].low:.2f}, {pairs[(a, b)].high:.2f}]"
            for b in names
        ]
        out.append(f"| {a} | " + " | ".join(cells) + " |")
    return [*out, ""]


def _survival_part(
    configs: Sequence[Configuration],
    floor_data: Mapping[str, Mapping[str, ByWorld]],
    figures: Path,
) -> list[str]:
    out: list[str] = []
    for here in dict.fromkeys(c.where for c in configs):
        group = [c for c in configs if c.where == here]
        times = {c.name: times_to_effective(c) for c in group}
        effective = {
            label: bool(np.mean(data["validation"][here]) >= EFFECTIVE)
            for label, data in floor_data.items()
            if here in data.get("validation", {})
        }
        name = survival_figure(times, effective, figures, f"rl_survival_{slug(here)}")
        out += [
            f"#### Time to an effective controller, {here}",
            "",
            f"![survival curves](figures/{name})",
            "",
            "| method | runs | reached | censored | median agent-steps [95% CI] |",
            "|---|---|---|---|---|",
        ]
        for config_name, (durations, observed) in times.items():
            curve = kaplan_meier(durations, observed)
            out.append(
                f"| {config_name} | {len(durations)} | {int(observed.sum())} | "
                f"{int((~observed).sum())} | {_steps(curve.median)} "
                f"[{_steps(curve.median_low)}, {_steps(curve.median_high)}] |"
            )
        out += [
            "",
            f"Kaplan-Meier estimates of the agent-steps until the evaluated controller first "
            f"scores {EFFECTIVE:.0f} on the validation fold; a run that never does is "
            "censored at its last evaluation. The median is the first time the curve is at "
            "or below 1/2 (*not reached*: it never is); its interval inverts the log-log "
            "Greenwood band (Brookmeyer and Crowley). Floors: the mean validation fitness "
            "of a baseline over its seeds, effective or not.",
            "",
        ]
    return out
