"""The multi-agent tasks measured against their acceptance criteria (issue 23), step
2 of the science protocol: docs/multi-agent/criteria.md (commit b66be66) was written
before any of this ran, and the model (docs/multi-agent/model.md), the crossing
generator, the AGENTAVOIDANCE primitive and the hand-made composites before it was
first run. No evolution.

    export NUMBA_NUM_THREADS=1
    python studies/multi-agent/criteria.py > docs/multi-agent/criteria-output.md

Per task (``crossing``, ``ca-gs-ma``, ``ca-gs-ra-ma``), dims (2, 3) and team size K
(4, 8), over the task's 40 standard team worlds, fusion center-of-sums, the shipped
primitives unchanged:

1. the straight line (every agent holds its start heading, aimed at its goal, and
   speed: a ruleset that never commands anything): the share of team worlds with an
   agent-agent collision, at least 50%;
2. the single-agent composite (the shipped CA-GS example, or CA-GS-RA's where the
   task has hazards, over its own hierarchy, which has no AGENTAVOIDANCE): at least
   15% of agents in agent collisions, or under 75% of agents at their goals;
3. each of the task's primitives alone (giving the motor commands): at most 20% of
   agents at their goals;
4. the hand-made composite (the task hierarchy's shipped example, reading the agent
   sensors): at least 90% of agents at goal and at most 5% in agent collisions;
5. the equal-DOA composite (every DOA FULL) and the best constant composite (the best
   team fitness over all 40 worlds among the 5^n constant composites of
   ``fuzzyevo.experiment.baselines``): each at most 75% of agents at goal, or at least
   20 points of team fitness below the hand-made composite.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace

import numpy as np

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import (
    Task,
    controller_variables,
    example_composite,
    get_task,
    task_environments,
)
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.experiment.baselines import constant_ruleset, constant_terms
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.step import AGENT_COLLISION, GOAL

TASKS = ("crossing", "ca-gs-ma", "ca-gs-ra-ma")
TEAM_SIZES = (4, 8)
#: A rule that fires only at the goal and commands nothing: the straight line.
STRAIGHT = "IF goal-arrival-time IS NOW THEN steer-speed IS SAME\n"


@dataclass(frozen=True)
class Measure:
    """One controller over the 40 team worlds: shares of agents at goal and in agent
    collisions, the share of worlds with an agent collision, the mean team fitness."""

    at_goal: float
    agent_collisions: float
    worlds_with_agent_collision: float
    team_fitness: float


def measure(outcome: np.ndarray, fitness: np.ndarray, k: int) -> Measure:
    teams = outcome.reshape(-1, k)
    return Measure(
        float(np.mean(outcome == GOAL)),
        float(np.mean(outcome == AGENT_COLLISION)),
        float(np.mean((teams == AGENT_COLLISION).any(axis=1))),
        float(np.mean(fitness.reshape(-1, k).mean(axis=1))),
    )


def run(
    task: Task,
    dims: int,
    kind: str,
    rulesets: list[Ruleset],
    batch: EnvironmentBatch,
    world: WorldParams,
    hierarchy_task: Task | None = None,
    hierarchy: Hierarchy | None = None,
) -> list[Measure]:
    """Each ruleset in every team world (one simulator call); ``hierarchy``: the
    composites' hierarchy, if not the task's (widening.py's variants)."""
    owner = hierarchy_task or task
    tree = hierarchy if kind == "hierarchy" else None
    result = Controller(owner, dims, kind, tree).run(rulesets, batch, world, parallel=True)
    n = len(batch)
    return [
        measure(
            result.outcome[i * n : (i + 1) * n], result.fitness[i * n : (i + 1) * n], world.agents
        )
        for i in range(len(rulesets))
    ]


def single_agent_task(task: Task) -> Task:
    return get_task("ca-gs-ra" if task.hazards else "ca-gs")


def evaluate(
    task: Task, dims: int, k: int, hierarchy: Hierarchy | None = None
) -> dict[str, object]:
    """Every criterion in the task's team worlds; ``hierarchy``: the one its primitives,
    hand-made composite (its example) and constant composites run over, if not the
    task's (criteria 1 and 2 do not use it)."""
    tree = hierarchy or task.default_hierarchy()
    world = task.team_world(replace(WorldParams(), agents=k))
    batch = EnvironmentBatch.of(task_environments(task, dims, world))
    inputs, outputs = controller_variables(task, dims, "monolithic")
    straight = parse_ruleset(STRAIGHT, "straight", inputs=inputs, outputs=outputs)
    line = run(task, dims, "single", [straight], batch, world)[0]
    solo = single_agent_task(task)
    single = run(task, dims, "hierarchy", [example_composite(solo, dims)], batch, world, solo)[0]
    alone = {
        p.name: run(task, dims, "single", [p.ruleset(dims)], batch, world)[0]
        for p in tree.primitives()
    }
    example = example_composite(task, dims, tree)
    handmade = run(task, dims, "hierarchy", [example], batch, world, hierarchy=tree)[0]
    # a variant's composite variables are the task's (its primitives keep their names),
    # so the constant composites are the task's own rulesets
    terms = constant_terms(task)
    constants = run(
        task,
        dims,
        "hierarchy",
        [constant_ruleset(task, dims, t) for t in terms],
        batch,
        world,
        hierarchy=tree,
    )
    best = max(range(len(terms)), key=lambda i: (constants[i].team_fitness, -i))
    equal = constants[terms.index(("FULL",) * len(task.primitives))]

    def short(m: Measure) -> bool:
        return m.at_goal <= 0.75 or m.team_fitness <= handmade.team_fitness - 20

    verdicts = {
        "1 straight line collides": line.worlds_with_agent_collision >= 0.5,
        "2 single-agent composite fails": single.agent_collisions >= 0.15 or single.at_goal < 0.75,
        "3 each primitive alone fails": all(m.at_goal <= 0.2 for m in alone.values()),
        "4 hand-made succeeds": handmade.at_goal >= 0.9 and handmade.agent_collisions <= 0.05,
        "5 state-free composites fall short": short(equal) and short(constants[best]),
    }
    return {
        "line": line,
        "single": single,
        "alone": alone,
        "handmade": handmade,
        "equal": equal,
        "best": constants[best],
        "best_terms": terms[best],
        "verdicts": verdicts,
    }


def row(name: str, m: Measure) -> str:
    return (
        f"| {name} | {m.at_goal:.0%} | {m.agent_collisions:.0%} | "
        f"{m.worlds_with_agent_collision:.0%} | {m.team_fitness:.1f} |"
    )


def main() -> None:
    started = time.perf_counter()
    print("# The multi-agent tasks against their acceptance criteria (issue 23)\n")
    print("Made by `python studies/multi-agent/criteria.py` (its docstring says what is")
    print("measured); criteria: docs/multi-agent/criteria.md. No evolution.\n")
    summary = []
    for name in TASKS:
        task = get_task(name)
        for dims in (2, 3):
            for k in TEAM_SIZES:
                r = evaluate(task, dims, k)
                print(f"## {name} {dims}D, K = {k}\n")
                print(
                    "| controller | agents at goal | agent collisions | worlds with one "
                    "| team fitness |"
                )
                print("|---|---|---|---|---|")
                print(row("straight line", r["line"]))
                print(row("single-agent composite", r["single"]))
                for p, m in r["alone"].items():
                    print(row(f"{p} alone", m))
                print(row("hand-made composite", r["handmade"]))
                print(row("equal DOAs", r["equal"]))
                print(row(f"best constant ({', '.join(r['best_terms'])})", r["best"]))
                print()
                for criterion, met in r["verdicts"].items():
                    print(f"- {criterion}: {'met' if met else 'MISSED'}")
                print()
                summary.append(
                    (
                        name,
                        dims,
                        k,
                        all(r["verdicts"].values()),
                        [c for c, v in r["verdicts"].items() if not v],
                    )
                )
    print("## Summary\n")
    print("| task | dims | K | every criterion | missed |")
    print("|---|---|---|---|---|")
    for name, dims, k, ok, missed in summary:
        print(f"| {name} | {dims} | {k} | {'yes' if ok else 'no'} | {'; '.join(missed) or '-'} |")
    print(f"\nCompute: {time.perf_counter() - started:.0f} s on this machine.", file=sys.stderr)


if __name__ == "__main__":
    main()
