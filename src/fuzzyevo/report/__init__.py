"""Reports from a results database: figures, statistics and ``report.md``.

``write_report(database, out)`` reads the database (read-only) and writes
``out/report.md`` and ``out/figures/*.png|pdf``. The report is made whole in a
scratch directory and moved into place, so a failure never leaves half a report.

Which report depends on the experiment (``report.groups`` states the rule): one that
reproduces the paper (the paper's tasks and controllers, no setting the paper does
not have, nothing but task, dims, controller and seed differing between runs) gets
the paper's report, its claims checked (:func:`render`); any other gets the generic
report by group of runs (``report.generic``). ``compare_groups`` is
``fuzzyevo report DB --compare A B``: two groups side by side (``report.comparison``).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from fuzzyevo.report.claims import NOT_SUPPORTED, PARTLY, check_claims
from fuzzyevo.report.comparison import comparison_text
from fuzzyevo.report.data import ReportData, ReportError, best_run, experiment_names, load
from fuzzyevo.report.figures import (
    TASK_TITLES,
    box_figure,
    convergence_figure,
    environment_figure,
    primitive_figure,
    trajectory_figure,
)
from fuzzyevo.report.generic import group_figures, render_generic
from fuzzyevo.report.groups import find_group, group_runs, reproduces_paper, training_notes
from fuzzyevo.report.markdown import (
    baselines_section,
    best_ruleset_section,
    claims_section,
    cost_table,
    provenance,
    results_table,
    tests_section,
)
from fuzzyevo.report.protocol import mark_changed, protocol_line
from fuzzyevo.report.why import why_figures

__all__ = [
    "ReportError",
    "check_out",
    "check_worlds",
    "compare_groups",
    "load",
    "match_experiments",
    "write_report",
    "write_worlds",
]

#: The paper's figure numbers.
PAPER_FIGURES = {"ca-gs": 5, "ca-gs-ra": 6, "goalseek": 7}


def _figures(data: ReportData, directory: Path, why: bool = True) -> dict[tuple, str]:
    figures: dict[tuple, str] = {}
    for task in sorted({t for t, _ in data.configurations()}):
        number = PAPER_FIGURES.get(task)
        stem = f"figure{number}_{task}" if number else f"convergence_{task}"
        dims_list = sorted({d for t, d in data.configurations() if t == task})
        if set(data.controllers(task, dims_list[0])) == {"primitive"}:
            for dims in dims_list:
                figures[("convergence", task, dims)] = primitive_figure(
                    data, task, dims, directory, f"{stem}_{dims}d"
                )
        else:
            figures[("convergence", task)] = convergence_figure(data, task, directory, stem)
        figures[("box", task)] = box_figure(data, task, directory, f"boxplot_{task}")
        figures[("environments", task)] = environment_figure(
            data, task, directory, f"environments_{task}"
        )
        for dims in dims_list:
            for controller in data.controllers(task, dims):
                runs = data.select(task, dims, controller)
                best = best_run(runs)
                name = trajectory_figure(
                    data, best, directory, f"trajectories_{task}_{dims}d_{controller}"
                )
                if name:
                    figures[("trajectories", task, dims, controller)] = name
                if not why:
                    continue
                png, html = why_figures(best, directory, f"why_{task}_{dims}d_{controller}")
                if png:
                    figures[("why", task, dims, controller)] = png
                if html:
                    figures[("view", task, dims, controller)] = html
    return figures


def render(data: ReportData, figures: dict[tuple, str]) -> str:
    stored = data.protocol.text if data.protocol is not None else None
    claims = mark_changed(check_claims(data), stored)
    out = [
        "# fuzzyevo report",
        "",
        provenance(data),
        "",
        "## The paper's claims against this run",
        "",
        "Each claim of the paper's section 7, decided by the stated rule from this "
        "database's numbers. Nothing in the world, the primitives or the fitness was "
        "changed to make a claim appear. " + protocol_line(data.protocol),
        "",
        claims_section(claims),
    ]
    if any(c.verdict in (PARTLY, NOT_SUPPORTED) for c in claims):
        out += [
            "",
            "Where a claim does not hold, the evidence is below: per controller, the share of "
            "test episodes that reach the goal or collide (tables), the mean testing fitness "
            "in each environment (the `environments_` figures), and the best Best-of-Run "
            "ruleset of each controller with its paths in its test environments.",
        ]
    for task in sorted({t for t, _ in data.configurations()}):
        out += ["", f"## {TASK_TITLES.get(task, task)}"]
        for key in (("convergence", task), ("box", task), ("environments", task)):
            if key in figures:
                out += ["", f"![{key[0]} {task}](figures/{figures[key]})"]
        for dims in sorted({d for t, d in data.configurations() if t == task}):
            per_dims = ("convergence", task, dims)
            out += ["", f"### {TASK_TITLES.get(task, task)} {dims}D", ""]
            if per_dims in figures:
                out += [f"![convergence {task} {dims}D](figures/{figures[per_dims]})", ""]
            out += [results_table(data, task, dims)]
            if data.baselines:
                out += [
                    "",
                    "Rows in italics are baselines, not evolved: one per seed, scored on the "
                    "seed's testing fold (their goal share counts episodes that reached the "
                    "goal).",
                ]
            for section in (tests_section(data, task, dims), baselines_section(data, task, dims)):
                if section:
                    out += ["", section]
    out += ["", "## What it cost", "", cost_table(data)]
    out += ["", "## The best rulesets", ""]
    for task, dims in data.configurations():
        out.append(best_ruleset_section(data, task, dims, figures))
    out += [
        "## How to read this report",
        "",
        "- *Best of Generation* (BoG): the ruleset with the highest training fitness in a "
        "generation, also evaluated on the validation fold. *Best of Run* (BoR): the BoG "
        "with the highest validation fitness over the run, evaluated once on the test fold.",
        "- The convergence figures are the mean BoG validation fitness over the runs with a "
        "95% confidence band (Student t); the paper's effective level, about 140, is dashed.",
        "- A fitness of about 150 means the goal was reached without collision; about -150, "
        "a collision; near 0 or below, the agent ran out of time.",
        *training_notes(list(data.runs)),
    ]
    if data.baselines:
        out.append(
            "- *Baselines* are controllers that are not evolved, scored per seed with the "
            "folds of that seed's runs and in their world: the best *constant composite* (one "
            "DOA term per primitive whatever the state, chosen on the seed's training and "
            "validation folds: the best controller that needs no state), the shipped example "
            "hierarchy, and each primitive alone."
        )
    return "\n".join(out) + "\n"


def _learner_section(database: str | Path, experiment: str | None, figures: Path) -> str | None:
    """The reinforcement-learning section (``report.rl``), if the experiment has
    learner runs."""
    from fuzzyevo.report.data import choose_experiment
    from fuzzyevo.report.rl import rl_section
    from fuzzyevo.store import queries

    chosen = choose_experiment(database, experiment)
    db = queries.connect_read_only(Path(database))
    try:
        ids = tuple(e.id for e in queries.experiments(db) if e.name == chosen)
        if not any(r.status == "done" for r in queries.learner_runs(db, ids)):
            return None
        return rl_section(db, ids, figures)
    except queries.DatabaseError as error:
        raise ReportError(f"{database}: cannot read ({error})") from None
    finally:
        db.close()


def match_experiments(database: str | Path, patterns: list[str]) -> list[str]:
    """The experiments of ``database`` that the shell-style ``patterns`` name
    (``rl-study-ge/*``), in the database's order; a pattern that names none is an error
    that suggests the nearest name."""
    import fnmatch

    from fuzzyevo.registry import did_you_mean

    names = experiment_names(database)
    chosen: list[str] = []
    for pattern in patterns:
        found = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if not found:
            raise ReportError(
                f"{database}: no experiment named {pattern!r}{did_you_mean(pattern, names)} "
                f"(it holds {', '.join(names) or 'none'})"
            )
        chosen += [n for n in found if n not in chosen]
    return [n for n in names if n in chosen]


def check_out(out: str | Path) -> Path:
    """``out`` as a directory a report can be written to, checked without creating
    anything: it is a directory, or its nearest existing parent is a writable one."""
    out = Path(out)
    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing == out and not out.is_dir():
        raise ReportError(f"{out}: not a directory")
    if not existing.is_dir() or not os.access(existing, os.W_OK):
        raise ReportError(f"{out}: cannot create ({existing} is not a writable directory)")
    return out


def _one_world_each(db, names: list[str]) -> tuple[tuple[int, ...], bool]:
    """The experiments' ids and whether they hold finished runs, refusing two that share
    a world or a world that holds a method's seed twice: the report would pool their
    runs as one world's."""
    from fuzzyevo.report.rl import configurations, world_name
    from fuzzyevo.store import queries

    ids = {e.name: e.id for e in queries.experiments(db) if e.name in names}
    owner: dict[str, str] = {}
    for name in names:
        found = {world_name(r.task, r.dims, r.spec) for r in queries.runs(db, (ids[name],))}
        found |= {
            world_name(r.task, r.dims, r.spec) for r in queries.learner_runs(db, (ids[name],))
        }
        for where in sorted(found):
            if where in owner:
                raise ReportError(
                    f"experiments {owner[where]!r} and {name!r} are both in the world "
                    f"'{where}': --worlds reads one world per experiment"
                )
            owner[where] = name
    configs = configurations(db, tuple(ids.values()))
    for config in configs:
        seeds = [c.seed for c in config.curves]
        if len(set(seeds)) < len(seeds):
            raise ReportError(
                f"'{config.where}' holds {config.name} runs with the same seed twice (runs "
                "that differ in a setting the report does not name): compare them apart"
            )
    return tuple(ids[n] for n in names), bool(configs)


def check_worlds(database: str | Path, names: list[str]) -> None:
    """Refuse, before anything is written, experiments that a ``--worlds`` report
    would pool (:func:`_one_world_each`)."""
    from fuzzyevo.store import queries

    db = queries.connect_read_only(Path(database))
    try:
        _one_world_each(db, names)
    except queries.DatabaseError as error:
        raise ReportError(f"{database}: cannot read ({error})") from None
    finally:
        db.close()


def write_worlds(database: str | Path, out: str | Path, names: list[str], note: str = "") -> Path:
    """``out/report.md`` (and its figures) comparing the methods of several experiments
    of ``database``, each a world (issue 24's study: GE's and the learners' runs, a
    world named by its task, dims and preset), by :func:`fuzzyevo.report.rl.rl_section`
    and its claim rules; GE runs alone are compared as well. ``note``: printed under
    every claim rule's table. Everything is checked before ``out`` is created."""
    from fuzzyevo.report.rl import rl_section
    from fuzzyevo.store import queries

    out = check_out(out)
    db = queries.connect_read_only(Path(database))
    try:
        ids, finished = _one_world_each(db, names)
        if not finished:
            raise ReportError(f"{database}: no finished runs in {', '.join(names)}")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ReportError(f"{out}: cannot create ({error.strerror})") from None
        scratch = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
        try:
            section = rl_section(db, ids, scratch / "figures", require_learners=False, note=note)
            assert section is not None  # there are finished runs
            listed = ", ".join(f"`{n}`" for n in names)
            text = f"# fuzzyevo report: {len(names)} worlds\n\nDatabase `{Path(database).name}`; "
            text += f"experiments {listed}, each a world.\n\n{section}"
            (scratch / "report.md").write_text(text, encoding="utf-8")
            if (out / "figures").exists():
                shutil.rmtree(out / "figures")
            os.replace(scratch / "figures", out / "figures")
            os.replace(scratch / "report.md", out / "report.md")
        except OSError as error:
            raise ReportError(f"{out}: cannot write the report ({error.strerror})") from None
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
    except queries.DatabaseError as error:
        raise ReportError(f"{database}: cannot read ({error})") from None
    finally:
        db.close()
    return out / "report.md"


#: What a report without its why figures says in their place.
WHY_LEFT_OUT = (
    "## Why figures\n\n"
    "Left out of this report (the quick main job leaves them out to stay quick, as "
    "does `fuzzyevo report --no-why`): each configuration's best ruleset replayed on "
    "its test episodes, coloured by the behavior in control, with its DOA shares and "
    "commands over time (and for 3D a page with a time slider). `fuzzyevo report DB "
    "--out DIR` draws them, as does `fuzzyevo reproduce --quick --why`.\n"
)


def write_report(
    database: str | Path, out: str | Path, experiment: str | None = None, why: bool = True
) -> Path:
    """``out/report.md`` and ``out/figures/`` from ``database``; ``why``: also the why
    figures (each configuration's best ruleset replayed: most of a report's time)."""
    data = load(database, experiment)
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ReportError(f"{out}: cannot create ({error.strerror})") from None
    # Everything is made in a scratch directory first and moved into place at the end:
    # an error or an interrupt leaves the previous report whole, never half of a new one.
    scratch = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
    target = out / "report.md"
    try:
        learners = _learner_section(database, experiment, scratch / "figures")
        if not data.runs and learners is None:
            raise ReportError(f"{database}: no finished runs to report on")
        if not data.runs:  # learner runs only
            (scratch / "figures").mkdir(exist_ok=True)
            text = "# fuzzyevo report\n\n" + provenance(data)
        elif reproduces_paper(data.runs):
            figures = _figures(data, scratch / "figures", why)
            text = render(data, figures)
        else:
            groups = group_runs(data.runs)
            figures = group_figures(data, groups, scratch / "figures", why)
            text = render_generic(data, groups, figures)
        if data.runs and not why:
            text = text.rstrip("\n") + "\n\n" + WHY_LEFT_OUT
        if learners:
            text = text.rstrip("\n") + "\n\n" + learners
        (scratch / "report.md").write_text(text, encoding="utf-8")
        if (out / "figures").exists():
            shutil.rmtree(out / "figures")
        os.replace(scratch / "figures", out / "figures")
        os.replace(scratch / "report.md", target)
    except OSError as error:
        raise ReportError(f"{out}: cannot write the report ({error.strerror})") from None
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return target


def compare_groups(
    database: str | Path, first: str, second: str, experiment: str | None = None
) -> str:
    """Two groups of the experiment's runs side by side (``report.comparison``), each
    named in full or by an unambiguous part of its name (``report.groups.find_group``)."""
    data = load(database, experiment)
    if not data.runs:
        raise ReportError(f"{database}: no finished runs to compare")
    groups = group_runs(data.runs)
    try:
        a, b = find_group(groups, first), find_group(groups, second)
    except LookupError as error:
        raise ReportError(f"{database}: {error}") from None
    if a is b:
        raise ReportError(f"{database}: {first!r} and {second!r} are both the group {a.name!r}")
    return comparison_text(a, b)
