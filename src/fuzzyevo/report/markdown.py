"""``report.md``: provenance, the paper's claims, tables per (task, dims), best rulesets."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.report.claims import Claim, against_monolithic
from fuzzyevo.report.data import (
    ABSTRACTIONS,
    BASELINE_KINDS,
    ReportData,
    Run,
    best_run,
    stacked,
    surveyed,
)
from fuzzyevo.report.statistics import (
    ALPHA,
    EFFECTIVE,
    GOAL_LEVEL,
    Summary,
    a12_magnitude,
    first_reaching,
    holm,
    kruskal,
    wilcoxon_paired,
)

#: Episode fitness only reaching the goal gives (+150 less small penalties), and only
#: a collision gives (-150 and more penalties).
COLLISION_LEVEL = -100.0

#: How the report names each kind of baseline (all of them not evolved).
BASELINE_LABELS = {
    "constant": "best constant composite",
    "example": "example hierarchy",
    "collision-avoidance": "COLLISIONAVOIDANCE alone",
    "goal-seek": "GOALSEEK alone",
    "runaway": "RUNAWAY alone",
}
assert tuple(BASELINE_LABELS) == BASELINE_KINDS


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _number(value: float | None, digits: int = 1) -> str:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "n/a"
    return f"{value:.{digits}f}"


def _p(value: float) -> str:
    if np.isnan(value):
        return "n/a"
    return f"{value:.2e}" if value < 1e-3 else f"{value:.3f}"


def _when(seconds: float) -> str:
    return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(seconds))


def why_lines(best: Run, png: str | None, html: str | None) -> list[str]:
    """The behavior-coloured episodes of a best ruleset, failing ones first, and for 3D
    the link to their interactive page."""
    out = []
    if png:
        out += [
            "",
            "Why: the same test episodes, failing ones first, each step coloured by the "
            "behavior in control (the largest DOA share), with the shares and commands "
            "over time beneath:",
            "",
            f"![why run {best.id}](figures/{png})",
        ]
    if html:
        out += ["", f"[The test episodes in 3D, with a time slider](figures/{html})"]
    return out


def best_ruleset_lines(best: Run) -> list[str]:
    """A Best-of-Run ruleset as the reports show it: where it comes from, its fitness
    (per test environment too), and its rules."""
    per_env = ", ".join(f"{f:.1f}" for f in best.bor_test_per_environment)
    return [
        f"Run {best.id} (seed {best.seed}), Best of Run from generation "
        f"{best.bor_generation}: validation {best.bor_validation:.1f}, test "
        f"{best.bor_test:.1f} (per test environment: {per_env}).",
        "",
        "```",
        best.bor_ruleset.rstrip(),
        "```",
    ]


def provenance(data: ReportData) -> str:
    names = ", ".join(
        f"`{name}`" + (f" ({description})" if description else "")
        for name, description, _ in data.experiments
    )
    worker_seconds = sum(r.seconds for r in data.runs)
    steps = sum(r.simulated_steps for r in data.runs)
    out = [
        f"Database `{data.database.name}`; experiment {names}.",
        f"{len(data.runs)} run{'' if len(data.runs) == 1 else 's'} finished"
        + (f", {data.unfinished} not finished (left out)." if data.unfinished else "."),
        f"Busy worker time {worker_seconds / 60:.1f} min; {steps / 1e9:.2f} billion agent-steps "
        "simulated.",
    ]
    if data.sessions:
        rows = [
            (
                _when(s.started),
                _number(((s.finished or s.started) - s.started) / 60),
                s.workers,
                s.runs_finished,
                "yes" if s.interrupted else "no",
            )
            for s in data.sessions
        ]
        wall = sum((s.finished or s.started) - s.started for s in data.sessions)
        machine = data.sessions[-1].machine
        out += [
            "",
            f"Wall time of the grid: **{wall / 60:.1f} min** over {len(data.sessions)} session(s):",
            "",
            table(("started", "wall min", "workers", "runs finished", "interrupted"), rows),
            "",
            "Machine: " + ", ".join(f"{k} {v}" for k, v in sorted(machine.items())) + ".",
        ]
    for name, parameters in data.ge.items():
        listed = ", ".join(f"{k} {v}" for k, v in sorted(parameters.items()))
        out += ["", f"GE parameters of `{name}`: {listed}."]
    if data.world:
        out += ["", world_line(data.world)]
    return "\n".join(out)


def world_line(world: dict) -> str:
    """Which world the runs lived in: a preset's name, or how it differs from ``paper``."""
    from fuzzyevo.world.params import WorldParams
    from fuzzyevo.world.presets import DEFAULT_PRESET, preset_name, world_preset

    try:
        params = WorldParams(**world)
    except (TypeError, FuzzyevoError):  # a database of another version: say what it holds
        return "World parameters: " + ", ".join(f"{k} {v}" for k, v in sorted(world.items()))
    name = preset_name(params)
    if name is not None:
        return f'World: the `{name}` preset (README, "World presets").'
    default = world_preset(DEFAULT_PRESET).as_dict()
    changed = [f"{k} {v}" for k, v in params.as_dict().items() if default[k] != v]
    return f"World: the `{DEFAULT_PRESET}` preset with " + ", ".join(changed) + "."


def claims_section(claims: Sequence[Claim]) -> str:
    out = [
        table(
            ("#", "the paper's claim", "verdict"),
            [(k, c.title, f"**{c.verdict}**") for k, c in enumerate(claims, start=1)],
        ),
        "",
        "Each verdict is decided by its own rule. Where claim 8 finds no evolved composite "
        "better than the best state-free composite, an effective composite needs no state "
        "in that world, so what claims 2, 4 and 5 find there says little about abstraction.",
    ]
    for k, claim in enumerate(claims, start=1):
        out += [
            "",
            f"**{k}. {claim.title}: {claim.verdict}.**",
            f"- The paper: {claim.paper}",
            f"- Rule: {claim.rule}",
            f"- This run: {claim.measured}.",
        ]
    return "\n".join(out)


def results_table(data: ReportData, task: str, dims: int) -> str:
    rows = []
    for controller in data.controllers(task, dims):
        runs = data.select(task, dims, controller)
        test = Summary.of([r.bor_test for r in runs])
        mean = stacked(runs).mean(axis=0)
        episodes = np.concatenate([r.bor_test_per_environment for r in runs])
        first = first_reaching(mean)
        rows.append(
            (
                controller,
                test.count,
                _number(test.mean),
                _number(test.sd),
                _number(test.median),
                _number(float(np.mean([r.bor_validation for r in runs]))),
                "never" if first is None else first,
                f"{np.mean([r.effective_from_the_start(EFFECTIVE) for r in runs]):.0%}"
                + ("" if surveyed(runs) else " (BoG)"),
                f"{np.mean(episodes >= GOAL_LEVEL):.0%}",
                f"{np.mean(episodes <= COLLISION_LEVEL):.0%}",
            )
        )
    rows += _baseline_rows(data, task, dims)
    return table(
        (
            "controller",
            "runs",
            "BoR test mean",
            "sd",
            "median",
            "BoR validation mean",
            f"first generation mean BoG validation >= {EFFECTIVE:g}",
            f"runs with a ruleset of validation >= {EFFECTIVE:g} in generation 0",
            f"test episodes >= {GOAL_LEVEL:g} (goal)",
            f"test episodes <= {COLLISION_LEVEL:g} (collision)",
        ),
        rows,
    )


def _baseline_rows(data: ReportData, task: str, dims: int) -> list[tuple]:
    """The results table's rows for the baselines: their testing fitness over the
    seeds (one per seed, in place of runs) and the share of their test episodes that
    reached the goal; what only an evolution has is left blank."""
    rows = []
    for kind in BASELINE_KINDS:
        baselines = data.baseline(task, dims, kind)
        if not baselines:
            continue
        test = Summary.of([b.test for b in baselines])
        rows.append(
            (
                f"*{BASELINE_LABELS[kind]} (not evolved)*",
                f"{test.count} seed{'' if test.count == 1 else 's'}",
                _number(test.mean),
                _number(test.sd),
                _number(test.median),
                _number(float(np.mean([b.validation for b in baselines]))),
                "",
                "",
                f"{np.mean([b.test_goal_share for b in baselines]):.0%}",
                "",
            )
        )
    return rows


def _reference(data: ReportData, task: str, dims: int) -> str | None:
    """The baseline every evolved controller of (task, dims) is paired with: the best
    constant composite, or for a task without composites (goalseek) its primitive."""
    for kind in ("constant", "goal-seek"):
        if data.baseline(task, dims, kind):
            return kind
    return None


def baselines_section(data: ReportData, task: str, dims: int) -> str:
    """Every evolved controller against the reference baseline, paired by seed."""
    kind = _reference(data, task, dims)
    if kind is None:
        return ""
    by_seed = {b.seed: b.test for b in data.baseline(task, dims, kind)}
    measured = []
    for controller in data.controllers(task, dims):
        runs = [r for r in data.select(task, dims, controller) if r.seed in by_seed]
        if runs:  # pairs by seed: a run and the baseline of its seed share their folds
            x = np.array([r.bor_test for r in runs])
            y = np.array([by_seed[r.seed] for r in runs])
            measured.append((controller, x - y, wilcoxon_paired(x, y)))
    adjusted = holm([test.p for _, _, test in measured])
    rows = [
        (
            controller,
            test.pairs,
            _number(test.median_difference),
            f"{np.sum(d > 0)} / {np.sum(d == 0)} / {np.sum(d < 0)}",
            _number(test.w_plus, 1),
            _p(test.p),
            _p(float(q)),
            _number(test.rank_biserial, 2),
        )
        for (controller, d, test), q in zip(measured, adjusted, strict=True)
    ]
    label = ("the " if kind in ("constant", "example") else "") + BASELINE_LABELS[kind]
    out = [
        f"Each evolved controller against {label} (not evolved), paired by seed: a run "
        "and the baseline of its seed share training, validation and testing folds. "
        "Difference = BoR testing fitness minus the baseline's testing fitness; two-sided "
        "Wilcoxon signed-rank test (zero differences dropped, W+ the rank sum of the "
        "positive ones; exact p up to 50 untied pairs, else the tie-corrected normal "
        "approximation; p = 1 when every difference is zero), Holm-corrected over the "
        "controllers; r is the matched-pairs rank-biserial correlation (+1: the run is "
        "better in every pair, -1: worse in every pair).",
    ]
    if kind == "constant":
        chosen: dict[str, int] = {}
        for b in data.baseline(task, dims, kind):
            chosen[b.description] = chosen.get(b.description, 0) + 1
        listed = "; ".join(f"{d} ({n} seed{'' if n == 1 else 's'})" for d, n in chosen.items())
        out += [
            "",
            "The constant composite holds one DOA term per primitive whatever the state; per "
            "seed the one best on its training and validation folds is chosen. Chosen (DOA "
            f"terms in the order of the task's primitives): {listed}. A DOA is its term's "
            "centroid, so ZERO is about 0.02, not 0; and since the motor commands are the "
            "Center of Sums of the weighted primitives' sets, a primitive at a small DOA still "
            "steers alone wherever the others' rules do not fire.",
        ]
    out += [
        "",
        table(
            ("controller", "pairs", "median difference", "better / equal / worse", "W+", "p",
             "p (Holm)", "r (rank-biserial)"),
            rows,
        ),
    ]  # fmt: skip
    return "\n".join(out)


def tests_section(data: ReportData, task: str, dims: int) -> str:
    levels = [c for c in data.controllers(task, dims) if c in ABSTRACTIONS]
    out = []
    if len(levels) >= 2:
        h, p = kruskal([[r.bor_test for r in data.select(task, dims, c)] for c in levels])
        verdict = "a significant difference" if p < ALPHA else "no significant difference"
        out.append(
            f"Kruskal-Wallis across {', '.join(levels)}: H = {_number(h, 2)}, p = {_p(p)} "
            f"({verdict} at {ALPHA:g})."
        )
    if "monolithic" in data.controllers(task, dims) and levels:
        comparisons = against_monolithic(data, task, dims, levels)
        rows = [
            (c.name, _number(c.u, 0), _p(c.p), _p(c.p_holm), _number(c.a12, 3),
             a12_magnitude(c.a12))
            for c in comparisons
        ]  # fmt: skip
        out += [
            "",
            "Each abstraction against the monolithic controller (BoR testing fitness; "
            "two-sided Mann-Whitney U, Holm-corrected over the abstractions; A12 is the "
            "probability that a run of the abstraction beats a monolithic run):",
            "",
            table(("abstraction", "U", "p", "p (Holm)", "A12", "effect"), rows),
        ]
    return "\n".join(out)


def best_ruleset_section(data: ReportData, task: str, dims: int, figures: dict) -> str:
    out = []
    for controller in data.controllers(task, dims):
        runs = data.select(task, dims, controller)
        best = best_run(runs)
        out += [f"#### {task} {dims}D {controller}", *best_ruleset_lines(best)]
        figure = figures.get(("trajectories", task, dims, controller))
        if figure:
            out += ["", f"![paths of run {best.id}](figures/{figure})"]
        out += why_lines(
            best,
            figures.get(("why", task, dims, controller)),
            figures.get(("view", task, dims, controller)),
        )
        out.append("")
    return "\n".join(out)


def cost_table(data: ReportData) -> str:
    """What each configuration cost: busy worker time and agent-steps simulated."""
    rows = []
    for task, dims in data.configurations():
        for controller in data.controllers(task, dims):
            runs = data.select(task, dims, controller)
            seconds = sum(r.seconds for r in runs)
            steps = sum(r.simulated_steps for r in runs)
            rows.append(
                (
                    task,
                    f"{dims}D",
                    controller,
                    len(runs),
                    _number(seconds, 0),
                    _number(seconds / len(runs)),
                    f"{steps / 1e6:.0f} M",
                    f"{steps / seconds / 1e6:.2f} M" if seconds > 0 else "n/a",
                )
            )
    return table(
        (
            "task",
            "dims",
            "controller",
            "runs",
            "worker-seconds",
            "seconds per run",
            "agent-steps",
            "agent-steps per worker-second",
        ),
        rows,
    )
