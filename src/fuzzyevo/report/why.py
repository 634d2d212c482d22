"""Why each configuration's best ruleset did what it did: its test episodes recorded
(:meth:`~fuzzyevo.behaviors.controllers.Controller.record`), failing episodes
(collision, timeout) first, drawn with each step coloured by the behavior in control
and the DOA shares and commands over time beneath; for 3D also an HTML page of the
same episodes (plotly, when the ``viz`` extra is installed) that shows whether a path
clears a sphere, which the two projections cannot.

The episodes are simulated again from the run's stored specification (its folds,
world, hierarchy and environments) and its Best-of-Run ruleset: the same numbers the
run was tested with, since a run is a pure function of its specification.
"""

from __future__ import annotations

import math
from pathlib import Path

from fuzzyevo.behaviors.evaluation import SimulationReport
from fuzzyevo.behaviors.tasks import get_task, task_environments
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.evolution import context
from fuzzyevo.experiment.parameters import RunSpec
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.report.data import Run
from fuzzyevo.world.environments import EnvironmentBatch, fold_indices
from fuzzyevo.world.simulator import OUTCOMES

#: plotly.js, written once beside the report's pages (they load it from there).
PLOTLY_JS = "plotly.min.js"


def failing_first(outcomes: list[str]) -> list[int]:
    """The episodes' order in the figures: those that collided or timed out first (what
    a reader needs to understand), each part in its own order."""
    return sorted(range(len(outcomes)), key=lambda k: (outcomes[k] == "goal", k))


def why_figures(run: Run, directory: Path, stem: str) -> tuple[str | None, str | None]:
    """(the PNG's name, the HTML page's name or None) of ``run``'s test episodes, or
    (None, None) for a run without a stored specification."""
    if not run.spec:
        return None, None
    from fuzzyevo.viz.why_plots import plot_why

    spec = RunSpec.from_dict(run.spec)
    ctx = context(spec)
    ruleset = parse_ruleset(
        run.bor_ruleset, f"run {run.id}", inputs=ctx.inputs, outputs=ctx.outputs
    )
    everything = task_environments(get_task(spec.task), spec.dims, spec.world, spec.environments)
    indices = fold_indices(spec.folds[2], len(everything))
    first = ctx.controller.record(
        [ruleset], EnvironmentBatch.of([everything[i] for i in indices]), ctx.world
    )
    # failing episodes first: they are what a reader needs to understand. A team
    # world's agents stay together, in their order (a team is K consecutive agents):
    # whole team worlds are ordered, those where any agent failed first
    k = int(ctx.world.agents)
    teams = [range(t * k, (t + 1) * k) for t in range(len(indices) // k)]
    order = sorted(
        range(len(teams)),
        key=lambda t: (all(OUTCOMES[int(first.outcome[a])] == "goal" for a in teams[t]), t),
    )
    indices = [indices[a] for t in order for a in teams[t]]
    chosen = [everything[i] for i in indices]
    recording = ctx.controller.record([ruleset], EnvironmentBatch.of(chosen), ctx.world)
    worlds = [indices[t * k] // k for t in range(len(teams))]  # the team worlds' numbers
    titles = [  # plot_why adds the outcome
        f"env {w} ({math.fsum(float(f) for f in recording.fitness[t * k : (t + 1) * k]) / k:.0f})"
        for t, w in enumerate(worlds)
    ]
    heading = f"{spec.label}: best Best-of-Run ruleset, test fold {spec.folds[2]}"
    directory.mkdir(parents=True, exist_ok=True)
    png = f"{stem}.png"
    plot_why(directory / png, recording, chosen, titles, ctx.world, heading)
    if spec.dims != 3:
        return png, None
    try:
        import plotly  # noqa: F401
    except ImportError:
        return png, None
    from fuzzyevo.viz.html import view_report

    script = directory / PLOTLY_JS
    if not script.exists():
        from plotly.offline import get_plotlyjs

        script.write_text(get_plotlyjs(), encoding="utf-8")
    report = SimulationReport(
        spec.task,
        spec.dims,
        spec.controller,
        worlds,
        chosen,
        recording.result,
        ctx.world,
        recording,
    )
    html = f"{stem}.html"
    try:
        view_report(
            directory / html,
            report,
            recording.shares,
            recording.primitives,
            heading=heading,
            plotly_js="directory",
        )
    except FuzzyevoError:
        return png, None
    return png, html
