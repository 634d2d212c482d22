"""World presets: the calibration of ``paper`` by its stated acceptance criteria, and
presets selectable in experiment files and on the command line."""

import subprocess
import sys
from dataclasses import replace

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


@pytest.mark.parametrize("preset", ["paper", "compact"])
def test_paper_and_compact_share_the_geometry_and_so_the_standard_environments(preset):
    params = world_preset(preset)
    for name in GENERATOR_FIELDS:
        assert getattr(params, name) == getattr(PAPER, name)
    envs = T.task_environments(T.get_task("ca-gs"), 2, params)
    assert np.mean([blocked(e, params) for e in envs]) >= 0.75


@pytest.mark.parametrize("preset", ["cluttered", "hazardous"])
def test_the_robustness_presets_are_paper_with_only_generator_fields_changed(preset):
    """Time scale, sensors and fitness are ``paper``'s: only where things are differs."""
    changed = {k for k, v in world_preset(preset).as_dict().items() if getattr(PAPER, k) != v}
    assert changed and changed <= set(GENERATOR_FIELDS)


def _without_runaway(ruleset):
    """The composite with every runaway-doa consequent removed: its DOA is then 0."""
    from dataclasses import replace

    from fuzzyevo.fuzzy.rules import Rule

    rules = []
    for rule in ruleset.rules:
        kept = tuple(c for c in rule.consequents if c.variable != "runaway-doa")
        if kept:
            rules.append(Rule(rule.antecedent, kept))
    return replace(ruleset, rules=tuple(rules))


#: docs/robustness/presets.md: what the acceptance criteria read, measured before any
#: evolution ran in either preset: (share of environments with the straight path
#: blocked, the example hierarchy's goal share without collision and mean fitness).
ROBUSTNESS = {
    ("cluttered", "ca-gs", 2): (0.75, 0.875, 103.339),
    ("cluttered", "ca-gs", 3): (0.875, 1.0, 142.821),
    ("cluttered", "ca-gs-ra", 2): (0.775, 0.8, 76.893),
    ("cluttered", "ca-gs-ra", 3): (0.825, 1.0, 139.560),
    ("hazardous", "ca-gs", 2): (1.0, 1.0, 141.641),
    ("hazardous", "ca-gs", 3): (1.0, 1.0, 142.515),
    ("hazardous", "ca-gs-ra", 2): (1.0, 0.975, 118.645),
    ("hazardous", "ca-gs-ra", 3): (1.0, 0.975, 128.742),
}


@pytest.mark.parametrize(("preset", "task", "dims"), list(ROBUSTNESS))
def test_the_robustness_presets_meet_their_acceptance_criteria(preset, task, dims):
    """Criteria 1 to 4 of docs/robustness/presets.md, and the measured values."""
    params = world_preset(preset)
    t = T.get_task(task)
    listed = T.task_environments(t, dims, params)
    envs = EnvironmentBatch.of(listed)
    is_blocked = np.array([blocked(e, params) for e in listed])
    example = Controller(t, dims, "hierarchy").run([T.example_composite(t, dims)], envs, params)
    single = Controller(t, dims, "single")
    goal_seek = single.run([T.primitive_ruleset("goal-seek", dims)], envs, params)
    avoid = single.run([T.primitive_ruleset("collision-avoidance", dims)], envs, params)
    blocked_share, goal_share, mean = ROBUSTNESS[preset, task, dims]
    assert is_blocked.mean() == blocked_share >= 0.75
    assert np.mean(example.outcome == 1) == goal_share >= 0.75
    assert example.fitness.mean() == pytest.approx(mean, abs=5e-4)
    assert np.mean(goal_seek.outcome[is_blocked] == 2) >= 0.5
    assert np.mean(avoid.outcome == 1) < 0.1


def test_cluttered_scatters_more_obstacles_across_the_region():
    """Against ``paper``: more obstacles, and far more of them off the segment."""
    from fuzzyevo.world.environments import segment_distance

    def stats(params):
        listed = T.task_environments(T.get_task("ca-gs"), 2, params)
        far = [
            segment_distance(c, e.start, e.goal) > 1.2 * r + 1e-9
            for e in listed
            for c, r in zip(e.obstacle_centers, e.obstacle_radii, strict=True)
        ]
        return len(far) / len(listed), np.mean(far)

    (paper_count, paper_far), (count, far) = stats(PAPER), stats(world_preset("cluttered"))
    assert paper_far == 0.0 and far > 0.5 and count > 1.5 * paper_count


@pytest.mark.parametrize(
    ("dims", "cost", "paid", "paper_cost", "paper_paid"),
    [(2, -0.008, 15.735, -0.104, 4.429), (3, -1.564, 12.034, 0.731, 3.844)],
)
def test_what_ignoring_runaway_costs_in_hazardous_and_paper(
    dims, cost, paid, paper_cost, paper_paid
):
    """Criterion 5 (docs/robustness/presets.md) is NOT met: the example hierarchy with
    RUNAWAY's DOA held at 0 scores as well as with it (the cost is about 0), in
    ``hazardous`` as in ``paper``; but an agent that ignores the hazards pays about 3
    times as much runaway term (the most RUNAWAY could save) as in ``paper``."""
    t = T.get_task("ca-gs-ra")
    for preset, want_cost, want_paid in (
        ("hazardous", cost, paid),
        ("paper", paper_cost, paper_paid),
    ):
        params = world_preset(preset)
        envs = EnvironmentBatch.of(T.task_environments(t, dims, params))
        hierarchy = Controller(t, dims, "hierarchy")
        example = T.example_composite(t, dims)
        shipped = hierarchy.run([example], envs, params)
        ignoring = hierarchy.run([_without_runaway(example)], envs, params)
        free = hierarchy.run([_without_runaway(example)], envs, replace(params, runaway_weight=0.0))
        assert shipped.fitness.mean() - ignoring.fitness.mean() == pytest.approx(
            want_cost, abs=5e-4
        )
        assert free.fitness.mean() - ignoring.fitness.mean() == pytest.approx(want_paid, abs=5e-4)
    assert paid > 2.5 * paper_paid and paid > 10


def test_the_default_world_is_the_paper_preset():
    assert DEFAULT_PRESET == "paper" and WorldParams() == PAPER
    assert preset_name(WorldParams()) == "paper"
    assert preset_name(world_preset("compact")) == "compact"
    # every preset is tested above: paper and compact by their calibration, the others
    # by their acceptance criteria (docs/robustness/presets.md)
    assert set(PRESETS) == {"paper", "compact"} | {key[0] for key in ROBUSTNESS}
    assert all(preset_name(world_preset(name)) == name for name in PRESETS)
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
        (
            "presets = 1",
            "f.toml: world: unknown key 'presets' \\(did you mean 'preset'\\?\\) "
            "\\(allowed: .*preset,",
        ),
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


@pytest.mark.slow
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
