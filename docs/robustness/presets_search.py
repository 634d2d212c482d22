"""The search that chose the ``cluttered`` and ``hazardous`` world presets, by their
acceptance criteria alone, before any evolution ran in either.

    python docs/robustness/presets_search.py > docs/robustness/presets-search.md

Each candidate is the ``paper`` preset with a few generator fields changed (the time
scale, the sensors and the fitness are ``paper``'s). In the 40 standard environments
of each composite task (ca-gs, ca-gs-ra) and dims (2, 3) of a candidate it measures
what the criteria (``docs/robustness/presets.md``, fixed before this ran) read: the
share of environments whose straight path is blocked, the shipped example
hierarchy's goal share (reached without collision), GOALSEEK alone's collision share
in the blocked environments, COLLISIONAVOIDANCE alone's goal share, the best constant
composite's testing score (the ``constant`` control baseline of seeds 0..9: each fold
tested once) and, in CA-GS-RA, what ignoring RUNAWAY costs (the example hierarchy
against the same hierarchy with RUNAWAY's DOA held at 0: every ``runaway-doa``
consequent removed, so no rule sets it and it is 0, the DOA's value when no rule
fires). ``paper`` and ``compact`` are measured the same way for comparison. Nothing
here evolves; one core; a few minutes.
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass, replace

import numpy as np

from fuzzyevo.behaviors import tasks as T
from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.experiment.baselines import baselines_for
from fuzzyevo.fuzzy.rules import Rule, Ruleset
from fuzzyevo.world.environments import EnvironmentBatch, blocked, hazard_on_path
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.presets import world_preset

CASES = (("ca-gs", 2), ("ca-gs", 3), ("ca-gs-ra", 2), ("ca-gs-ra", 3))
SEEDS = range(10)  # the constant baseline's seeds: every fold tested once

#: The candidates, in the order of preference among those that meet every criterion
#: (the most cluttered first: the widest scatter, then the most obstacles).
CLUTTERED = tuple(
    {"obstacle_scatter": s, "obstacles_min": low, "obstacles_max": high}
    for s in (0.35, 0.25, 0.15)
    for low, high in ((12, 18), (8, 12))
)
#: Preference among those that meet every criterion: the largest cost of ignoring
#: RUNAWAY (the smaller of the 2D and 3D costs).
HAZARDOUS = tuple(
    {"hazards_min": n, "hazards_max": m, "hazard_radius_min": r, "hazard_radius_max": q}
    for n, m in ((4, 6), (6, 9))
    for r, q in ((12.0, 20.0), (15.0, 25.0))
)

#: The criteria (docs/robustness/presets.md says why each).
BLOCKED = 0.75  # the straight path blocked, share of environments (both presets)
EXAMPLE_GOAL = 0.75  # the example hierarchy reaches the goal without collision
GOALSEEK_COLLIDES = 0.5  # GOALSEEK alone collides, share of the blocked environments
AVOID_GOAL = 0.1  # COLLISIONAVOIDANCE alone reaches the goal, below this share
HAZARD_ON_PATH = 0.75  # hazardous: a hazard's radius reaches the straight path
RUNAWAY_COST = 10.0  # hazardous: ignoring RUNAWAY costs at least this (mean fitness) ...
RUNAWAY_FACTOR = 2.0  # ... and at least this many times what it costs in `paper`


@dataclass(frozen=True)
class Measure:
    """What the criteria read in one (world, task, dims)."""

    blocked: float
    hazard_on_path: float
    example_goal: float
    example_collision: float
    example_mean: float
    goalseek_collides: float  # in the blocked environments
    avoid_goal: float
    constant_test: float  # the constant baseline's testing mean over SEEDS
    constant_goal: float
    ignoring_runaway_mean: float  # nan for ca-gs
    ignoring_runaway_goal: float
    # what the cost is made of (ca-gs-ra; not criteria): RUNAWAY's mean gain in the
    # environments where both reach the goal, the example's timeouts and how many of
    # them have the goal inside a hazard's radius, and the runaway term an agent that
    # ignores RUNAWAY pays (what RUNAWAY could save at most: its mean over episodes)
    gain_where_both_reach: float = np.nan
    timeouts: int = 0
    timeouts_goal_in_hazard: int = 0
    ignoring_runaway_penalty: float = np.nan

    @property
    def runaway_cost(self) -> float:
        return self.example_mean - self.ignoring_runaway_mean


def without_output(ruleset: Ruleset, output: str) -> Ruleset:
    """``ruleset`` with every consequent on ``output`` removed (a rule left with none
    is dropped): no rule sets ``output``, which then takes its no-rule-fired value."""
    rules = []
    for rule in ruleset.rules:
        kept = tuple(c for c in rule.consequents if c.variable != output)
        if kept:
            rules.append(Rule(rule.antecedent, kept))
    return replace(ruleset, rules=tuple(rules))


def _goal_in_hazard(environment) -> bool:
    return any(
        float(np.sqrt(np.sum((environment.goal - c) ** 2))) < r
        for c, r in zip(environment.hazard_centers, environment.hazard_radii, strict=True)
    )


def measure(task_name: str, dims: int, world: WorldParams) -> Measure:
    task = T.get_task(task_name)
    listed = T.task_environments(task, dims, world)
    batch = EnvironmentBatch.of(listed)
    is_blocked = np.array([blocked(e, world) for e in listed])
    single = Controller(task, dims, "single")
    goal_seek = single.run([T.primitive_ruleset("goal-seek", dims)], batch, world)
    avoid = single.run([T.primitive_ruleset("collision-avoidance", dims)], batch, world)
    composite = Controller(task, dims, "hierarchy")
    example = T.example_composite(task, dims)
    shipped = composite.run([example], batch, world)
    ignoring: tuple = (np.nan, np.nan)
    if "runaway" in task.primitives:
        ignorant = without_output(example, "runaway-doa")
        ablated = composite.run([ignorant], batch, world)
        unpenalized = composite.run([ignorant], batch, replace(world, runaway_weight=0.0))
        assert np.array_equal(unpenalized.steps, ablated.steps)  # the weight moves nothing
        both = (shipped.outcome == 1) & (ablated.outcome == 1)
        goal_in_hazard = np.array([_goal_in_hazard(e) for e in listed])
        ignoring = (
            float(ablated.fitness.mean()),
            float(np.mean(ablated.outcome == 1)),
            float(np.mean((shipped.fitness - ablated.fitness)[both])),
            int(np.sum(shipped.outcome == 0)),
            int(np.sum((shipped.outcome == 0) & goal_in_hazard)),
            float(np.mean(unpenalized.fitness - ablated.fitness)),
        )
    rows = [r for r in baselines_for(task_name, dims, world, SEEDS) if r.kind == "constant"]
    return Measure(
        float(is_blocked.mean()),
        float(np.mean([hazard_on_path(e) for e in listed])) if task.hazards else np.nan,
        float(np.mean(shipped.outcome == 1)),
        float(np.mean(shipped.outcome == 2)),
        float(shipped.fitness.mean()),
        float(np.mean(goal_seek.outcome[is_blocked] == 2)) if is_blocked.any() else np.nan,
        float(np.mean(avoid.outcome == 1)),
        float(np.mean([r.test for r in rows])),
        float(np.mean([r.test_goal_share for r in rows])),
        *ignoring,
    )


def failures(
    measures: dict[tuple[str, int], Measure],
    hazardous: bool,
    paper: dict[tuple[str, int], Measure] | None = None,
) -> list[str]:
    """The criteria a world's measures miss, one phrase each (none: accepted)."""
    out = []
    for (task, dims), m in measures.items():
        case = f"{task} {dims}D"
        if m.blocked < BLOCKED:
            out.append(f"{case}: straight path blocked in {m.blocked:.0%}")
        if m.example_goal < EXAMPLE_GOAL:
            out.append(f"{case}: example reaches the goal in {m.example_goal:.0%}")
        if not m.goalseek_collides >= GOALSEEK_COLLIDES:
            out.append(f"{case}: GOALSEEK alone collides in {m.goalseek_collides:.0%}")
        if m.avoid_goal >= AVOID_GOAL:
            out.append(f"{case}: COLLISIONAVOIDANCE alone reaches the goal in {m.avoid_goal:.0%}")
        if hazardous and task == "ca-gs-ra":
            assert paper is not None
            if m.hazard_on_path < HAZARD_ON_PATH:
                out.append(f"{case}: a hazard on the straight path in {m.hazard_on_path:.0%}")
            wanted = max(RUNAWAY_COST, RUNAWAY_FACTOR * paper[task, dims].runaway_cost)
            if m.runaway_cost < wanted:
                out.append(f"{case}: ignoring RUNAWAY costs {m.runaway_cost:.1f} (< {wanted:.1f})")
    return out


def describe(changes: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in changes.items()) or "(none)"


def table(name: str, measures: dict[tuple[str, int], Measure]) -> list[str]:
    lines = [
        f"| {name} | task | blocked | hazard on path | example goal / collision | example mean "
        "| GOALSEEK collides (blocked) | CA alone goal | constant test (goal) "
        "| ignoring RUNAWAY: mean (goal), cost |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (task, dims), m in measures.items():
        ignoring = (
            f"{m.ignoring_runaway_mean:.1f} ({m.ignoring_runaway_goal:.0%}), {m.runaway_cost:.1f}"
            if task == "ca-gs-ra"
            else ""
        )
        on_path = f"{m.hazard_on_path:.0%}" if task == "ca-gs-ra" else ""
        lines.append(
            f"| | {task} {dims}D | {m.blocked:.0%} | {on_path} | {m.example_goal:.0%} / "
            f"{m.example_collision:.0%} | {m.example_mean:.1f} | {m.goalseek_collides:.0%} | "
            f"{m.avoid_goal:.0%} | {m.constant_test:.1f} ({m.constant_goal:.0%}) | {ignoring} |"
        )
    return lines


def runaway_table(name: str, measures: dict[tuple[str, int], Measure]) -> list[str]:
    """What the cost of ignoring RUNAWAY is made of (CA-GS-RA)."""
    lines = [
        f"| {name} | task | RUNAWAY's gain where both reach the goal | example timeouts "
        "(goal inside a hazard) | runaway term paid when ignoring RUNAWAY |",
        "|---|---|---|---|---|",
    ]
    for (task, dims), m in measures.items():
        if task == "ca-gs-ra":
            lines.append(
                f"| | {task} {dims}D | {m.gain_where_both_reach:.1f} | {m.timeouts} "
                f"({m.timeouts_goal_in_hazard}) | {m.ignoring_runaway_penalty:.1f} |"
            )
    return lines


def world_measures(world: WorldParams) -> dict[tuple[str, int], Measure]:
    return {(task, dims): measure(task, dims, world) for task, dims in CASES}


def search(
    label: str, candidates: tuple[dict, ...], hazardous: bool, paper: dict
) -> tuple[dict | None, list[str]]:
    """Every candidate measured; the first accepted in preference order (cluttered) or
    the accepted one where ignoring RUNAWAY costs the most (hazardous)."""
    lines = [f"## {label}", ""]
    accepted = []
    for changes in candidates:
        world = dataclasses.replace(world_preset("paper"), **changes)
        measures = world_measures(world)
        missed = failures(measures, hazardous, paper)
        lines += table(describe(changes), measures)
        if hazardous:
            lines += ["", *runaway_table(describe(changes), measures)]
        lines += ["", "accepted" if not missed else "missed: " + "; ".join(missed), ""]
        if not missed:
            cost = min(measures["ca-gs-ra", d].runaway_cost for d in (2, 3))
            accepted.append((changes, cost))
        print(f"{label} {describe(changes)}: {len(missed)} missed", file=sys.stderr)
    if not accepted:
        return None, lines
    if hazardous:
        return max(accepted, key=lambda a: a[1])[0], lines
    return accepted[0][0], lines


def main() -> None:
    lines = ["# The presets' search (output of docs/robustness/presets_search.py)", ""]
    paper = world_measures(world_preset("paper"))
    lines += ["## References", "", *table("paper", paper), ""]
    lines += [*runaway_table("paper", paper), ""]
    lines += [*table("compact", world_measures(world_preset("compact"))), ""]
    chosen = {}
    for label, candidates, hazardous in (
        ("cluttered", CLUTTERED, False),
        ("hazardous", HAZARDOUS, True),
    ):
        chosen[label], found = search(label, candidates, hazardous, paper)
        lines += found
    lines += ["## Chosen", ""]
    for label, changes in chosen.items():
        lines.append(f"- {label}: " + (describe(changes) if changes else "none accepted"))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
