"""Replaying the best Best-of-Run rulesets in their test environments, for the report.

For every (task, dims, controller) of an experiment, the finished run with the
highest Best-of-Run test fitness (ties: the lower run id) is simulated again in
its testing fold, recording the agent's path. The paths, outcomes and the
environments' geometry go into the ``replays`` table, so the report draws them
from the database alone. A replay is a pure function of the stored ruleset and
the run's specification: doing it again gives the same rows.
"""

from __future__ import annotations

import json

import numpy as np

from fuzzyevo.experiment.evolution import context
from fuzzyevo.experiment.parameters import RunSpec
from fuzzyevo.experiment.store import Store
from fuzzyevo.fuzzy.language import parse_phenotype
from fuzzyevo.world.environments import fold_indices
from fuzzyevo.world.plotting import geometry
from fuzzyevo.world.simulator import OUTCOMES

#: Points kept per path: enough for a smooth line, small enough for the database.
PATH_POINTS = 300


def best_runs(store: Store, experiment: str) -> list[tuple[int, RunSpec]]:
    """The best finished run of each (task, dims, controller) of the experiment."""
    rows = store.rows(
        "SELECT r.id, r.task, r.dims, r.controller, r.spec, r.bor_test FROM runs r "
        "JOIN experiments e ON r.experiment_id = e.id "
        "WHERE e.name = ? AND r.status = 'done' ORDER BY r.task, r.dims, r.controller, r.id",
        (experiment,),
    )
    best: dict[tuple, tuple[float, int, str]] = {}
    for run_id, task, dims, controller, spec, test in rows:
        key = (task, dims, controller)
        if key not in best or test > best[key][0]:
            best[key] = (test, run_id, spec)
    return [(run_id, RunSpec.from_dict(json.loads(spec))) for _, run_id, spec in best.values()]


def _thin(path: np.ndarray, points: int) -> list[list[float]]:
    """At most ``points`` positions, evenly spaced in time, always keeping the last."""
    if len(path) > points:
        keep = np.unique(np.linspace(0, len(path) - 1, points).round().astype(int))
        path = path[keep]
    return np.round(path, 3).tolist()


def replay_run(store: Store, run_id: int, spec: RunSpec) -> int:
    """Simulate one run's Best-of-Run ruleset in its test fold; store the rows."""
    from fuzzyevo.behaviors.tasks import get_task, task_environments
    from fuzzyevo.world.environments import EnvironmentBatch

    (phenotype,) = store.rows("SELECT bor_phenotype FROM runs WHERE id = ?", (run_id,))[0]
    ctx = context(spec)
    ruleset = parse_phenotype(phenotype, ctx.inputs, ctx.outputs)
    indices = fold_indices(spec.folds[2])
    everything = task_environments(get_task(spec.task), spec.dims, spec.world)
    environments = [everything[i] for i in indices]
    result = ctx.controller.run(
        [ruleset], EnvironmentBatch.of(environments), spec.world, record=True
    )
    rows = []
    for k, (index, environment) in enumerate(zip(indices, environments, strict=True)):
        steps = int(result.steps[k])
        rows.append(
            (
                run_id,
                index,
                OUTCOMES[result.outcome[k]],
                steps,
                float(result.fitness[k]),
                json.dumps(geometry(environment, spec.world.goal_radius)),
                json.dumps(_thin(result.trajectories[k, : steps + 1], PATH_POINTS)),
            )
        )
    store.save_replays(rows)
    return len(rows)


def replay_best(store: Store, experiment: str) -> int:
    """Replay every configuration's best run that has no replay yet; rows written."""
    best = best_runs(store, experiment)
    store.keep_replays(experiment, {run_id for run_id, _ in best})
    done = {r[0] for r in store.rows("SELECT DISTINCT run_id FROM replays")}
    return sum(replay_run(store, run_id, spec) for run_id, spec in best if run_id not in done)
