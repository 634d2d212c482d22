"""The paper end to end: run the shipped grid, replay the best rulesets, write the report.

Every step resumes: the grid continues from the database's checkpoints, replays
are made only where missing, and the report is written anew from the database.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from fuzzyevo.experiment.grid import Experiment, load_preset
from fuzzyevo.experiment.replay import replay_best, survey_initial_populations
from fuzzyevo.experiment.runner import GridSummary, Progress, run_experiment
from fuzzyevo.experiment.store import Store


@dataclass(frozen=True)
class Reproduction:
    experiment: Experiment
    grid: GridSummary
    report: Path | None  # None when the grid did not finish (interrupted or failures)


def reproduce(
    out: str | Path,
    quick: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    on_progress: Callable[[Progress], None] | None = None,
) -> Reproduction:
    out = Path(out)
    experiment = load_preset("quick" if quick else "paper")
    database = out / "results.db"
    grid = run_experiment(experiment, str(database), workers, scheduler, on_progress)
    if grid.interrupted or grid.failures:
        return Reproduction(experiment, grid, None)
    with Store(database) as store:
        replay_best(store, experiment.name)
        survey_initial_populations(store, experiment.name)
    from fuzzyevo.report import write_report  # the report needs matplotlib: only now

    return Reproduction(experiment, grid, write_report(database, out, experiment.name))
