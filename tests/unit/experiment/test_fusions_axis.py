"""An experiment file's ``fusions`` axis (experiment/fusions.py): one run per method for
each composite controller, one for a monolithic one; the paper's method over the
task's hierarchy leaves the runs and keys as they were; the report keeps the methods
apart; a bad list or cut is one line naming the file and key, and nothing runs."""

import itertools

import numpy as np
import pytest

from fuzzyevo.cli import main
from fuzzyevo.errors import ExperimentError
from fuzzyevo.experiment.grid import parse_experiment
from fuzzyevo.report.data import Run
from fuzzyevo.report.groups import group_runs

BLOCK = 'name = "x"\n[[block]]\ntasks = ["ca-gs-ra"]\ndims = [2]\nseeds = 2\n'


def parsed(extra: str, controllers: str = '["monolithic", "full"]'):
    return parse_experiment(BLOCK + f"controllers = {controllers}\n" + extra, "x.toml")


def test_each_composite_runs_once_per_method_and_a_monolithic_once():
    plain = parsed("")
    grid = parsed('fusions = ["center-of-sums", "unit-area", "threshold"]\nfusion_cut = 0.3\n')
    assert len(plain.specs) == 4
    assert len(grid.specs) == 2 + 3 * 2
    by_label = {s.label: s for s in grid.specs}
    assert len(by_label) == len(grid.specs)  # every label tells its run apart
    # the paper's method over the task's hierarchy: the very runs of a block without it
    assert {s.key() for s in plain.specs} <= {s.key() for s in grid.specs}
    assert "ca-gs-ra/2d/full[ca-gs-ra, unit-area]/seed0" in by_label
    threshold = by_label["ca-gs-ra/2d/full[ca-gs-ra, threshold@0.3]/seed1"]
    assert threshold.hierarchy is not None
    assert (threshold.hierarchy.fusion, threshold.hierarchy.fusion_cut) == ("threshold", 0.3)
    unit = by_label["ca-gs-ra/2d/full[ca-gs-ra, unit-area]/seed0"]
    assert unit.hierarchy is not None and unit.hierarchy.fusion_cut is None
    monolithic = [s for s in grid.specs if s.controller == "monolithic"]
    assert [s.hierarchy for s in monolithic] == [None, None]


def test_the_report_keeps_each_method_a_group_of_its_own():
    grid = parsed('fusions = ["center-of-sums", "unit-area", "winner-take-all"]\n', '["full"]')
    ids = itertools.count(1)
    curve = np.zeros(3)
    runs = [
        Run(
            next(ids),
            "x",
            s.task,
            s.dims,
            s.controller,
            s.seed,
            s.folds,
            1.0,
            0,
            0.0,
            0.0,
            (0.0,) * 4,
            "",
            curve,
            curve,
            0,
            spec=s.as_dict(),
        )
        for s in grid.specs
    ]
    groups = group_runs(runs)
    assert len(groups) == 3 and all(len(g.runs) == 2 for g in groups)
    names = sorted(g.name for g in groups)
    assert any("fusion=unit-area" in n for n in names), names
    assert any("fusion=winner-take-all" in n for n in names), names


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ('fusions = ["unit-aera"]\n', "block[0].fusions: unknown fusion method 'unit-aera'"),
        ('fusions = ["unit-aera"]\n', "unit-area"),  # the nearest name
        ("fusions = []\n", "block[0].fusions: must be a non-empty list"),
        ('fusions = ["unit-area", "unit-area"]\n', "block[0].fusions: names a method twice"),
        ('fusions = ["threshold"]\n', "block[0].fusion_cut: fusion 'threshold' needs fusion_cut"),
        (
            'fusions = ["threshold"]\nfusion_cut = 1.5\n',
            "block[0].fusion_cut: fusion_cut must be a number in [0, 1], not 1.5",
        ),
        ('fusions = ["unit-area"]\nfusion_cut = 0.5\n', "block[0].fusion_cut: applies to"),
        ("fusion_cut = 0.5\n", "block[0].fusion_cut: needs fusions"),
    ],
)
def test_a_bad_fusion_list_or_cut_names_the_file_and_key(extra, message):
    with pytest.raises(ExperimentError) as caught:
        parsed(extra)
    text = str(caught.value)
    assert text.startswith("x.toml: ") and message in text and "\n" not in text


def test_run_refuses_a_bad_fusion_in_one_line_and_writes_nothing(tmp_path, capsys):
    path = tmp_path / "x.toml"
    path.write_text(BLOCK + 'controllers = ["full"]\nfusions = ["winner-takes-all"]\n')
    db = tmp_path / "results.db"
    code = main(["run", str(path), "--db", str(db), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "x.toml: block[0].fusions: unknown fusion method 'winner-takes-all'" in err[0]
    assert "winner-take-all" in err[0].split("'winner-takes-all'")[1]
    assert not db.exists()


def test_simulate_fuses_by_the_method_it_is_given(capsys):
    """``simulate --fusion`` runs the task's hierarchy fused by that method: the
    controller's own numbers, not Center of Sums'."""
    import json

    from fuzzyevo.behaviors.controllers import Controller
    from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
    from fuzzyevo.world.environments import EnvironmentBatch
    from fuzzyevo.world.params import WorldParams

    args = ["simulate", "ca-gs-ra", "--envs", "0-3", "--json", "--world", "max_steps=300"]
    assert main([*args, "--fusion", "threshold", "--fusion-cut", "0.4"]) == 0
    fused = json.loads(capsys.readouterr().out)["mean_fitness"]
    assert main(args) == 0
    summed = json.loads(capsys.readouterr().out)["mean_fitness"]
    task = get_task("ca-gs-ra")
    params = WorldParams(max_steps=300)
    batch = EnvironmentBatch.of(task_environments(task, 2, params)[:4])
    tree = task.default_hierarchy().fused("threshold", 0.4)
    expected = Controller(task, 2, "hierarchy", tree).fitness(
        [example_composite(task, 2)], batch, params
    )
    assert fused == pytest.approx(float(expected.mean()), abs=1e-9)
    assert fused != summed


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--fusion", "unit-aera"],
            "--fusion: unknown fusion method 'unit-aera' (did you mean 'unit-area'?)",
        ),
        (["--fusion", "threshold"], "--fusion-cut: fusion 'threshold' needs fusion_cut"),
        (
            ["--fusion", "threshold", "--fusion-cut", "2"],
            "--fusion-cut: fusion_cut must be a number in [0, 1], not 2.0",
        ),
        (["--fusion-cut", "0.3"], "--fusion-cut: needs --fusion threshold"),
        (
            ["--fusion", "unit-area", "--fusion-cut", "0.3"],
            '--fusion-cut: fusion_cut applies to fusion = "threshold" only',
        ),
        (
            ["--fusion", "unit-area", "--controller", "monolithic"],
            "--fusion: needs --controller hierarchy",
        ),
    ],
)
def test_a_bad_fusion_argument_is_one_line_and_status_2(capsys, tmp_path, args, message):
    plot = tmp_path / "p.png"
    code = main(["simulate", "ca-gs-ra", *args, "--plot", str(plot)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not plot.exists()


def test_evolve_with_the_default_method_is_the_same_run_and_a_single_ruleset_fuses_nothing(
    capsys, tmp_path
):
    args = ["evolve", "ca-gs-ra", "--controller", "full", "--generations", "1", "--population", "4"]
    assert main(args) == 0
    plain = capsys.readouterr().out.splitlines()[0]
    assert main([*args, "--fusion", "center-of-sums"]) == 0
    assert capsys.readouterr().out.splitlines()[0] == plain  # same label, so the same run
    assert plain.startswith("ca-gs-ra/2d/full/seed0:")
    code = main([*args[:2], "--controller", "monolithic", "--fusion", "unit-area"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--fusion: needs a composite controller" in err[0]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            'controllers = ["monolithic"]\nfusions = ["unit-area"]\n',
            "block[0].fusions: needs a composite controller",
        ),
        ('controllers = ["ppo"]\nfusions = ["unit-area"]\n', "fusions"),
    ],
)
def test_fusions_are_refused_where_nothing_fuses(text, message):
    with pytest.raises(ExperimentError) as caught:
        parse_experiment(BLOCK + text, "x.toml")
    assert str(caught.value).startswith("x.toml: ") and message in str(caught.value)
