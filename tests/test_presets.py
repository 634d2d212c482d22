"""World presets: the calibration of ``paper`` by its stated acceptance criteria, and
presets selectable in experiment files and on the command line."""

import subprocess
import sys

import numpy as np
import pytest

from fuzzyevo.behaviors import tasks as T
from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.evaluation import parse_world_overrides
from fuzzyevo.experiment.grid import ExperimentError, load_preset, parse_experiment
from fuzzyevo.world.environments import GENERATOR_FIELDS, EnvironmentBatch, blocked
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.presets import (
    DEFAULT_PRESET,
    PRESETS,
    PresetError,
    preset_name,
    world_preset,
)

PAPER = world_preset("paper")
CASES = [
    ("ca-gs", 2),
    ("ca-gs", 3),
    ("ca-gs-ra", 2),
    ("ca-gs-ra", 3),
    ("goalseek", 2),
    ("goalseek", 3),
]


def _shipped_controller(task: str, dims: int, params: WorldParams):
    t = T.get_task(task)
    envs = EnvironmentBatch.of(T.task_environments(t, dims, params))
    if task == "goalseek":
        return Controller(t, dims, "single").run(
            [T.primitive_ruleset("goal-seek", dims)], envs, params
        )
    return Controller(t, dims, "hierarchy").run([T.example_composite(t, dims)], envs, params)


@pytest.mark.parametrize(("task", "dims"), CASES)
def test_the_paper_preset_meets_its_calibration_criterion(task, dims):
    """The shipped example hierarchy (or GOALSEEK alone) scores 140 +- 4 on the mean of
    its 40 standard environments and reaches the goal in at least 90% without colliding:
    the paper's "an effective controller ... a fitness of approximately 140"."""
    result = _shipped_controller(task, dims, PAPER)
    assert abs(result.fitness.mean() - 140.0) <= 4.0, result.fitness.mean()
    assert np.mean(result.outcome == 1) >= 0.9
    assert not np.any(result.outcome == 2)
    # the dense penalty is about 10 points: several hundred steps, as in the paper
    assert 400 <= result.steps[result.outcome == 1].mean() <= 1000


@pytest.mark.parametrize(("task", "dims"), CASES[:2])
def test_the_compact_world_is_nearly_three_valued(task, dims):
    """The control for the calibration: in ``compact`` the same controller pays about
    1 point for the path, so the goal is worth about 149."""
    result = _shipped_controller(task, dims, world_preset("compact"))
    reached = result.fitness[result.outcome == 1]
    assert np.median(reached) > 148.0 and reached.min() > 145.0 and result.steps.mean() < 150


@pytest.mark.parametrize("preset", list(PRESETS))
def test_presets_share_the_geometry_and_so_the_standard_environments(preset):
    params = world_preset(preset)
    for name in GENERATOR_FIELDS:
        assert getattr(params, name) == getattr(PAPER, name)
    envs = T.task_environments(T.get_task("ca-gs"), 2, params)
    assert np.mean([blocked(e, params) for e in envs]) >= 0.75


def test_the_default_world_is_the_paper_preset():
    assert DEFAULT_PRESET == "paper" and WorldParams() == PAPER
    assert preset_name(WorldParams()) == "paper"
    assert preset_name(world_preset("compact")) == "compact"
    assert preset_name(WorldParams(max_steps=100)) is None
    with pytest.raises(PresetError, match="unknown world preset 'tiny' \\(choose from paper"):
        world_preset("tiny")


EXPERIMENT = """
name = "x"
[world]
{world}
[[block]]
tasks = ["ca-gs"]
dims = [2]
controllers = ["small"]
seeds = 1
{block}
"""


def test_experiment_files_choose_a_preset_and_override_its_fields():
    compact = world_preset("compact")
    spec = parse_experiment(EXPERIMENT.format(world='preset = "compact"', block="")).specs[0]
    assert spec.world == compact
    text = EXPERIMENT.format(world='preset = "compact"\nmax_steps = 200', block="")
    assert parse_experiment(text).specs[0].world.max_steps == 200
    assert parse_experiment(text).specs[0].world.max_speed == compact.max_speed
    block = '[block.world]\npreset = "paper"'
    text = EXPERIMENT.format(world='preset = "compact"', block=block)
    assert parse_experiment(text).specs[0].world == PAPER
    assert parse_experiment(EXPERIMENT.format(world="", block="")).specs[0].world == PAPER
    assert load_preset("quick", compact).specs[0].world == compact


@pytest.mark.parametrize(
    ("world", "message"),
    [
        ('preset = "big"', "f.toml: world.preset: unknown world preset 'big' \\(choose from paper"),
        ("preset = 1", "f.toml: world.preset: unknown world preset 1"),
        ("presets = 1", "f.toml: world: unknown key 'presets' \\(allowed: .*preset,"),
    ],
)
def test_a_bad_preset_in_an_experiment_file_names_the_file_and_key(world, message):
    with pytest.raises(ExperimentError, match=message):
        parse_experiment(EXPERIMENT.format(world=world, block=""), "f.toml")


def test_world_overrides_start_from_the_preset():
    params = parse_world_overrides(["max_steps=300"], "compact")
    assert params.max_steps == 300 and params.max_speed == world_preset("compact").max_speed
    assert parse_world_overrides(None) == PAPER


def _cli(*arguments: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "fuzzyevo.cli", *arguments]
    return subprocess.run(command, capture_output=True, text=True, timeout=300)


def test_the_commands_take_a_world_preset():
    paper = _cli("simulate", "ca-gs", "--dims", "2", "--envs", "0-3", "--json")
    compact = _cli(
        "simulate", "ca-gs", "--dims", "2", "--envs", "0-3", "--json", "--world-preset", "compact"
    )
    assert paper.returncode == 0 and compact.returncode == 0, paper.stderr + compact.stderr
    import json

    steps = lambda out: [e["steps"] for e in json.loads(out)["environments"]]  # noqa: E731
    assert min(steps(paper.stdout)) > 3 * max(steps(compact.stdout))
    bad = _cli("simulate", "ca-gs", "--dims", "2", "--world-preset", "tiny")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert (
        bad.stderr.strip()
        .splitlines()[-1]
        .startswith("fuzzyevo simulate: error: argument --world-preset")
    )


def test_a_report_names_the_world_or_how_it_differs_from_the_default():
    from fuzzyevo.report.markdown import world_line

    assert world_line(world_preset("compact").as_dict()).startswith("World: the `compact` preset")
    changed = WorldParams(max_steps=100).as_dict()
    assert world_line(changed) == "World: the `paper` preset with max_steps 100."
    assert world_line({"unknown": 1}) == "World parameters: unknown 1"
