"""The paper end to end: run the shipped grid, replay the best rulesets, write the report.

Every step resumes: the grid continues from the database's checkpoints, replays,
surveys and control baselines (:mod:`fuzzyevo.experiment.baselines`) are made only
where missing, and the report is written anew from the database.
Last, ``results.digest`` holds the digests of the results, to compare with the
reference run's (``docs/reference-run/``) on any machine.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from fuzzyevo.experiment.baselines import compute_baselines
from fuzzyevo.experiment.grid import Experiment, load_preset
from fuzzyevo.experiment.replay import replay_best, survey_initial_populations
from fuzzyevo.experiment.runner import GridSummary, Progress, run_experiment
from fuzzyevo.report.protocol import freeze
from fuzzyevo.store import Store, results_digest
from fuzzyevo.world import presets
from fuzzyevo.world.presets import DEFAULT_PRESET


@dataclass(frozen=True)
class Reproduction:
    experiment: Experiment
    grid: GridSummary
    report: Path | None  # None when the grid did not finish (interrupted or failures)
    #: (phase, wall seconds) in the order they ran: the grid, then what follows it
    phases: tuple[tuple[str, float], ...] = ()

    def phases_line(self) -> str:
        """The phases and their times, and what followed the grid against the grid."""
        listed = ", ".join(f"{name} {seconds:.1f} s" for name, seconds in self.phases)
        grid = dict(self.phases).get("grid", 0.0)
        if grid <= 0.0:
            return f"phases: {listed}"
        after = sum(seconds for _, seconds in self.phases) - grid
        return f"phases: {listed} (after the grid {after:.1f} s, {after / grid:.2f} x the grid)"


def reproduce(
    out: str | Path,
    quick: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    world_preset: str = DEFAULT_PRESET,
    why: bool | None = None,
) -> Reproduction:
    """The shipped grid (``paper``, or ``quick``) in the world ``world_preset``, into
    ``out/results.db``, then the replays, the survey, the report and the digest.
    ``why``: the report's why figures (default: for the paper grid, not the quick one,
    where they took most of the time after the grid)."""
    out = Path(out)
    experiment = load_preset("quick" if quick else "paper", presets.world_preset(world_preset))
    database = out / "results.db"
    phases: list[tuple[str, float]] = []
    started = time.perf_counter()

    def done(phase: str) -> None:
        nonlocal started
        now = time.perf_counter()
        phases.append((phase, now - started))
        started = now

    grid = run_experiment(
        experiment,
        str(database),
        workers,
        scheduler,
        on_progress,
        # this version's claim rules, stored with the first run
        before_first_write=lambda: freeze(experiment, database),
    )
    done("grid")
    if grid.interrupted or grid.failures:
        return Reproduction(experiment, grid, None, tuple(phases))
    with Store(database) as store:
        replay_best(store, experiment.name)
        done("replays")
        survey_initial_populations(store, experiment.name)
        done("survey")
        compute_baselines(store, experiment.name)
        done("baselines")
    from fuzzyevo.report import write_report  # the report needs matplotlib: only now

    report = write_report(database, out, experiment.name, why=not quick if why is None else why)
    done("report")
    write_digest(database, out / "results.digest")
    done("digest")
    return Reproduction(experiment, grid, report, tuple(phases))


def write_digest(database: Path, path: Path) -> None:
    """The database's results digest (``fuzzyevo export DB --digest``), to compare with
    ``docs/reference-run/*.digest``: equal digests, equal results to the last bit."""
    lines = [f"{digest}  {table}" for table, digest in results_digest(database).items()]
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text("\n".join(lines) + "\n", encoding="utf-8")
    temporary.replace(path)
