"""Environment generators and sets in runs: the registry (a name once, entry points
loaded lazily and once), experiment files naming a file or a generator, and runs from
a set that equal the standard runs bit for bit."""

import json
import math
import sqlite3
import sys
from importlib.metadata import EntryPoint

import numpy as np
import pytest
from repo import REPO
from science import science
from test_determinism import environment_bytes

import fuzzyevo.registry
from fuzzyevo.behaviors.shipped_tasks import environment_entries
from fuzzyevo.behaviors.tasks import get_task, task_environments
from fuzzyevo.cli import main
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment import evolution
from fuzzyevo.experiment.baselines import baselines_for
from fuzzyevo.experiment.grid import load_experiment, parse_experiment
from fuzzyevo.experiment.parameters import GEParams, RunSpec
from fuzzyevo.world import generators
from fuzzyevo.world.environment_files import (
    EnvironmentFile,
    environment_set,
    format_environment_file,
    read_environment_file,
)
from fuzzyevo.world.environments import Environment, fold_indices
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.presets import world_preset

SMALL = GEParams(population=6, generations=3)


@pytest.fixture
def registry(monkeypatch):
    """A private copy of the registry, and no entry points but those a test gives."""
    monkeypatch.setattr(fuzzyevo.registry, "entry_points", lambda group: [])
    with generators.REGISTRY.restoring(rediscover=True):
        yield generators


def ring(task, dims, world, rng):
    """Ten goals around the start, each behind one obstacle (2D)."""
    environments = []
    for k in range(10):
        angle = 2 * math.pi * k / 10 + rng.uniform(-0.1, 0.1)
        direction = np.array([math.cos(angle), math.sin(angle), 0.0])
        environments.append(
            Environment(
                dims,
                np.zeros(3),
                angle,
                0.0,
                direction * 60.0,
                (direction * 30.0).reshape(1, 3),
                np.array([3.0]),
                np.zeros((0, 3)),
                np.zeros(0),
            )
        )
    return environments


# ------------------------------------------------------------ the registry


def test_a_name_is_registered_once(registry):
    registry.register_environment_generator("ring", ring)
    assert registry.environment_generator("ring") is ring
    with pytest.raises(FuzzyevoError, match="'ring' is registered twice"):
        registry.register_environment_generator("ring", ring)
    with pytest.raises(FuzzyevoError, match="'standard' is registered twice"):
        registry.register_environment_generator("standard", ring)
    with pytest.raises(FuzzyevoError, match="a generator's name is"):
        registry.register_environment_generator("two words", ring)
    with pytest.raises(FuzzyevoError, match="not callable"):
        registry.register_environment_generator("thing", 3)
    registry.unregister_environment_generator("ring")
    registry.register_environment_generator("ring", ring)  # after removal: allowed
    with pytest.raises(FuzzyevoError, match="cannot be removed"):
        registry.unregister_environment_generator("standard")
    assert registry.generator_names() == [
        "bottleneck",
        "corridor",
        "crossing",
        "resampled",
        "ring",
        "standard",
    ]


def test_entry_points_are_read_once_and_loaded_on_first_use(registry, monkeypatch, tmp_path):
    (tmp_path / "plugin_rings.py").write_text(
        "import test_environment_generators as t\nLOADED = []\n"
        "def make(task, dims, world, rng):\n    LOADED.append(1)\n    return t.ring(task, dims, "
        "world, rng)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    queried = []

    def fake(group):
        queried.append(group)
        return (
            [EntryPoint("rings", "plugin_rings:make", group)] if group == generators.GROUP else []
        )

    monkeypatch.setattr(fuzzyevo.registry, "entry_points", fake)
    monkeypatch.delitem(sys.modules, "plugin_rings", raising=False)
    assert "rings" in registry.generator_names()
    assert "plugin_rings" not in sys.modules  # listed, not loaded
    made = registry.generate_environments("rings", get_task("ca-gs"), 2, WorldParams())
    assert made.count == 10 and made.origin == "generator rings"
    again = registry.generate_environments("rings", get_task("ca-gs"), 2, WorldParams())
    assert again == made and sys.modules["plugin_rings"].LOADED == [1, 1]
    assert queried.count("fuzzyevo.environments") == 1  # read once
    with pytest.raises(FuzzyevoError, match="'rings' is registered twice"):
        registry.register_environment_generator("rings", ring)


def test_an_entry_point_cannot_take_a_shipped_name_or_fail_silently(registry, monkeypatch):
    points = [EntryPoint("standard", "x:y", "fuzzyevo.environments")]
    monkeypatch.setattr(
        fuzzyevo.registry, "entry_points", lambda group: points if group == generators.GROUP else []
    )
    twice = pytest.raises(FuzzyevoError, match="'standard' is registered twice")
    with registry.REGISTRY.restoring(rediscover=True), twice:
        registry.generator_names()
    points[:] = [EntryPoint("broken", "no_such_module_here:make", "fuzzyevo.environments")]
    with registry.REGISTRY.restoring(rediscover=True):
        assert "broken" in registry.generator_names()  # listed, not loaded
        with pytest.raises(FuzzyevoError, match=r"'broken' .* cannot be loaded: ModuleNot"):
            registry.environment_generator("broken")


def test_what_a_generator_makes_is_checked(registry):
    def bad(task, dims, world, rng):
        made = ring(task, dims, world, rng)
        return [*made[:9], "not an environment"]

    def short(task, dims, world, rng):
        return ring(task, dims, world, rng)[:7]

    def negative(task, dims, world, rng):
        made = ring(task, dims, world, rng)
        made[4] = Environment(2, *[getattr(made[4], f) for f in ("start", "yaw", "pitch", "goal")],
                              made[4].obstacle_centers, np.array([-1.0]), np.zeros((0, 3)),
                              np.zeros(0))  # fmt: skip
        return made

    for name, function, message in [
        ("bad", bad, "generator bad: environments[9]: not an Environment: str"),
        ("short", short, "generator short: environments: 7 environments do not make 10"),
        ("negative", negative, "environments[4].obstacles[0].radius: must be > 0"),
    ]:
        registry.register_environment_generator(name, function)
        with pytest.raises(FuzzyevoError, match=message.replace("[", r"\[").replace("]", r"\]")):
            registry.generate_environments(name, get_task("ca-gs"), 2, WorldParams())


#: the shipped standard environment files
STANDARD_FILES = REPO / "src" / "fuzzyevo" / "world" / "data"
STANDARD_FILES = STANDARD_FILES / "environments"


@pytest.mark.parametrize(
    ("task", "dims", "preset"),
    [(e.task, e.dims, e.variant or "paper") for e in environment_entries()],
)
def test_the_standard_generator_gives_the_standard_environments(task, dims, preset):
    world = world_preset(preset)
    made = generators.generate_environments("standard", get_task(task), dims, world)
    # the shipped file, read from disk here (not through standard_environments, which
    # the generator itself calls): the environments the paper's runs used
    variant = "" if preset == "paper" else preset
    file = read_environment_file(
        STANDARD_FILES / (f"{task}-{dims}d" + (f"-{variant}" if variant else "") + ".json")
    )
    assert file.task == task and len(file.environments.environments()) == 40
    assert environment_bytes(made.environments()) == environment_bytes(
        file.environments.environments()
    )


def test_resampled_sets_are_new_draws_of_the_same_generator():
    task, world = get_task("goalseek"), WorldParams()
    one = generators.generate_environments("resampled", task, 3, world, seed=1)
    assert one == generators.generate_environments("resampled", task, 3, world, seed=1)
    two = generators.generate_environments("resampled", task, 3, world, seed=2)
    standard = generators.generate_environments("standard", task, 3, world)
    assert len({one.sha256, two.sha256, standard.sha256}) == 3
    assert one.count == 40 and all(len(e.obstacle_radii) == 0 for e in one.environments())
    hazards = generators.generate_environments("resampled", get_task("ca-gs-ra"), 2, world)
    assert all(len(e.hazard_radii) >= 2 for e in hazards.environments())


# ------------------------------------------------------------ runs from a set


def test_a_run_from_a_file_equals_the_standard_run_bit_for_bit():
    environments = task_environments(get_task("ca-gs-ra"), 2, WorldParams())
    from_file = environment_set(environments, "copy.json")
    for seed in (0, 7):
        standard = RunSpec("ca-gs-ra", 2, "small", seed, SMALL)
        copied = RunSpec("ca-gs-ra", 2, "small", seed, SMALL, environments=from_file)
        assert copied.key() != standard.key()
        copied_records, copied_result = evolution.evolve(copied)
        standard_records, standard_result = evolution.evolve(standard)
        assert copied_result == standard_result
        assert science(copied_records) == science(standard_records)


def test_the_evolve_command_from_a_file_prints_the_standard_run(tmp_path, capsys):
    path = tmp_path / "envs.json"
    assert main(["environments", "ca-gs", "--out", str(path)]) == 0
    args = ["evolve", "ca-gs", "--controller", "full", "--seed", "3", "--generations", "2"]
    args += ["--population", "5"]
    capsys.readouterr()
    assert main(args) == 0
    standard = capsys.readouterr().out.splitlines()
    assert main([*args, "--environments", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert (
        lines[1]
        == f"environments {path}: 40 2D environments, 10 folds of 4, sha256 "
        + (lines[1].split()[-1])
    )
    assert lines[:1] + lines[2:] == standard


def test_a_set_of_twenty_has_folds_of_two():
    environments = task_environments(get_task("ca-gs"), 2, WorldParams())[::2]
    twenty = environment_set(environments, "twenty.json")
    spec = RunSpec("ca-gs", 2, "full", 13, SMALL, environments=twenty)
    ctx = evolution.context(spec)
    for batch, fold in zip((ctx.train, ctx.validation, ctx.test), (3, 4, 5), strict=True):
        expected = [environments[i] for i in fold_indices(fold, 20)]
        assert len(batch) == 2 and np.array_equal(batch.goal, [e.goal for e in expected])
    _, result = evolution.evolve(spec)
    assert len(result.bor_test_per_environment) == 2
    rows = baselines_for("ca-gs", 2, WorldParams(), [13], environment_set=twenty)
    assert {len(r.test_per_environment) for r in rows} == {2}
    assert {r.folds for r in rows} == {(3, 4, 5)}


# ------------------------------------------------------------ experiment files

EXPERIMENT = """
name = "own worlds"
generator = "ring"
[ge]
population = 4
generations = 2
[[block]]
tasks = ["ca-gs-ra"]
dims = [2]
controllers = ["full", "small"]
seeds = [0, 1]
[[block]]
tasks = ["ca-gs"]
dims = [2]
controllers = ["small"]
seeds = 1
environments = "sets/walls.json"
[[block]]
tasks = ["ca-gs"]
dims = [3]
controllers = ["large"]
seeds = 1
generator = "standard"
"""


def _write_walls(directory) -> None:
    environments = task_environments(get_task("ca-gs"), 2, WorldParams())[:20]
    (directory / "sets").mkdir(parents=True)
    text = format_environment_file(EnvironmentFile(environment_set(environments, "walls")))
    (directory / "sets" / "walls.json").write_text(text)


@pytest.mark.slow
def test_an_experiment_uses_a_registered_generator_and_a_file(registry, tmp_path, monkeypatch):
    registry.register_environment_generator("ring", ring)
    (tmp_path / "experiment").mkdir()
    _write_walls(tmp_path / "experiment")
    path = tmp_path / "experiment" / "own.toml"
    path.write_text(EXPERIMENT)
    monkeypatch.chdir(tmp_path)  # the file's path is relative to the experiment file
    experiment = load_experiment(path)
    ringed, walled, standard = experiment.specs[:4], experiment.specs[4], experiment.specs[5]
    made = registry.generate_environments("ring", get_task("ca-gs-ra"), 2, WorldParams())
    assert [s.environments for s in ringed] == [made] * 4
    assert walled.environments is not None and walled.environments.count == 20
    assert standard.environments is None
    assert standard == RunSpec("ca-gs", 3, "large", 0, GEParams(population=4, generations=2))

    # The worker processes (spawned: no generator registered there) run the sets the
    # specs carry; the replays and baselines read them from the database.
    db = tmp_path / "own.db"
    assert main(["run", str(path), "--db", str(db), "--workers", "2", "--quiet"]) == 0
    registry.unregister_environment_generator("ring")
    assert main(["report", str(db), "--out", str(tmp_path / "report"), "--replay"]) == 0
    with sqlite3.connect(db) as connection:
        specs = [json.loads(s) for (s,) in connection.execute("SELECT spec FROM runs ORDER BY id")]
        baselines = dict(
            connection.execute("SELECT DISTINCT task || dims, test_per_env FROM baselines")
        )
        replays = connection.execute("SELECT run_id, COUNT(*) FROM replays GROUP BY run_id")
        replayed = sorted(n for _, n in replays)
    assert [s.get("environments", {}).get("sha256") for s in specs] == [made.sha256] * 4 + [
        walled.environments.sha256,
        None,
    ]
    # folds of 1 (ring), 2 (walls) and 4 (standard) environments
    assert {k: len(json.loads(v)) for k, v in baselines.items()} == {
        "ca-gs-ra2": 1, "ca-gs2": 2, "ca-gs3": 4
    }  # fmt: skip
    assert replayed == [1, 1, 2, 4]  # the best run of each configuration, its test fold

    # Without the generator the file cannot be read again, and says so in one line.
    assert main(["run", str(path), "--db", str(db), "--quiet"]) == 2


@pytest.mark.parametrize(
    ("top", "block", "message"),
    [
        ('environments = "a.json"\ngenerator = "resampled"\n', "",
         "e.toml: top level: give environments or generator, not both"),
        ("", 'environments = "missing.json"\n', "e.toml: block[0].environments: "),
        ("", "environments = 3\n", "e.toml: block[0].environments: must be the path of an"),
        ('generator = "nope"\n', "", "e.toml: generator: unknown environment generator 'nope'"),
        ('generator = { name = "standard", seed = 2 }\n', "",
         "e.toml: generator: the standard environments have no seed"),
        ('generator = { name = "resampled", seed = -1 }\n', "",
         "e.toml: generator.seed: must be a whole number >= 0, not -1"),
        ('generator = { name = "resampled", size = 3 }\n', "",
         "e.toml: generator: a table needs name and may have seed and count, nothing else"),
        ('generator = { name = "resampled", count = 25 }\n', "",
         "e.toml: generator.count: a generator's count is a positive multiple of 10 (10 "
         "equal folds), not 25"),
        ('generator = { name = "resampled", count = 0 }\n', "",
         "e.toml: generator.count: a generator's count is a positive multiple of 10"),
        ('generator = { name = "resampled", count = 40.0 }\n', "",
         "e.toml: generator.count: a generator's count is a positive multiple of 10"),
        ('generator = { name = "standard", count = 40 }\n', "",
         "e.toml: generator: the standard environments have no count"),
        ('generator = { name = "ring", count = 20 }\n', "",
         "e.toml: generator: the environment generator 'ring' does not take a count"),
        ("", 'environments = "walls.json"\ndims = [3]\n',
         "e.toml: block[0].environments: {dir}/walls.json: dims: the environments are 2D, not 3D"),
    ],
)  # fmt: skip
def test_experiment_files_say_what_is_wrong_with_their_environments(
    registry, tmp_path, top, block, message
):
    registry.register_environment_generator("ring", ring)
    environments = task_environments(get_task("ca-gs"), 2, WorldParams())[:10]
    text = format_environment_file(EnvironmentFile(environment_set(environments, "walls")))
    (tmp_path / "walls.json").write_text(text)
    lines = ['name = "x"', top, "[[block]]", 'tasks = ["ca-gs"]', 'controllers = ["full"]']
    lines += ["seeds = 1", block if "dims" in block else block + "dims = [2]"]
    with pytest.raises(FuzzyevoError) as error:
        parse_experiment("\n".join(lines), "e.toml", directory=tmp_path)
    assert str(error.value).startswith(message.format(dir=tmp_path)), str(error.value)


# ------------------------------------------------------------ how many environments


def test_a_count_draws_that_many_and_extends_the_set_of_a_smaller_one():
    """``resampled`` draws one environment after another: the first 40 of a count of
    120 are the set of count 40, which is the set of no count (the keys of runs
    without a count stay as they were); folds of 12."""
    task, world = get_task("ca-gs-ra"), WorldParams()
    default = generators.generate_environments("resampled", task, 2, world, seed=1)
    forty = generators.generate_environments("resampled", task, 2, world, seed=1, count=40)
    many = generators.generate_environments("resampled", task, 2, world, seed=1, count=120)
    assert forty == default and forty.sha256 == default.sha256
    assert many.count == 120 and many.fold_size == 12
    assert environment_bytes(many.environments()[:40]) == environment_bytes(default.environments())
    other = generators.generate_environments("resampled", task, 2, world, seed=2, count=120)
    assert environment_bytes(other.environments()[:40]) != environment_bytes(default.environments())
    spec = RunSpec("ca-gs-ra", 2, "small", 7, SMALL, environments=many)
    ctx = evolution.context(spec)
    assert [len(b) for b in (ctx.train, ctx.validation, ctx.test)] == [12, 12, 12]
    expected = [many.environments()[i] for i in range(7 * 12, 8 * 12)]
    assert np.array_equal(ctx.train.goal, [e.goal for e in expected])


@pytest.mark.parametrize("count", [0, -10, 7, 25, True, 40.0, "40"])
def test_a_count_is_a_positive_multiple_of_ten(count):
    with pytest.raises(FuzzyevoError, match="a generator's count is a positive multiple of 10"):
        generators.generate_environments(
            "resampled", get_task("ca-gs"), 2, WorldParams(), count=count
        )


def test_a_count_reaches_only_a_generator_that_takes_one(registry):
    def grid(task, dims, world, rng, count=10):
        return ring(task, dims, world, rng) * (count // 10)

    def short(task, dims, world, rng, **options):
        return ring(task, dims, world, rng)

    registry.register_environment_generator("ring", ring)
    registry.register_environment_generator("grid", grid)
    registry.register_environment_generator("short", short)
    task, world = get_task("ca-gs"), WorldParams()
    assert registry.generate_environments("ring", task, 2, world).count == 10
    assert registry.generate_environments("grid", task, 2, world, count=30).count == 30
    with pytest.raises(FuzzyevoError, match="generator 'ring' does not take a count"):
        registry.generate_environments("ring", task, 2, world, count=20)
    with pytest.raises(FuzzyevoError, match=r"generator short \(count 20\): made 10 .*not 20"):
        registry.generate_environments("short", task, 2, world, count=20)


COUNTED = """
name = "counted"
[ge]
population = 4
generations = 2
[[block]]
name = "twelve"
tasks = ["ca-gs"]
dims = [2]
controllers = ["small"]
seeds = [0, 1]
generator = {{ name = "resampled", seed = 3{count} }}
"""


def test_an_experiment_file_asks_for_a_count_and_without_one_keeps_its_keys():
    def specs(count: str):
        return parse_experiment(COUNTED.format(count=count), "c.toml").specs

    plain, forty, many = specs(""), specs(", count = 40"), specs(", count = 120")
    assert [s.key() for s in plain] == [s.key() for s in forty]
    assert {s.environments.count for s in many} == {120}
    assert {s.environments.sha256 for s in many} != {s.environments.sha256 for s in plain}
    made = generators.generate_environments(
        "resampled", get_task("ca-gs"), 2, WorldParams(), seed=3, count=120
    )
    assert many[0].environments == made


def test_the_environments_command_takes_a_count(tmp_path, capsys):
    out = tmp_path / "e.json"
    base = ["environments", "ca-gs", "--generator", "resampled", "--seed", "2"]
    assert main([*base, "--count", "20", "--out", str(out)]) == 0
    assert "20 2D environments, 10 folds of 2" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["generator"]["count"] == 20 and len(data["environments"]) == 20
    made = generators.generate_environments(
        "resampled", get_task("ca-gs"), 2, WorldParams(), seed=2, count=20
    )
    assert read_environment_file(out).environments == made  # the generator's set, exactly
    assert main([*base, "--out", str(out)]) == 0  # without a count: as before, no key
    assert "count" not in json.loads(out.read_text())["generator"]
    capsys.readouterr()
    for args, message in [
        (["--count", "15"], "--count: a generator's count is a positive multiple of 10"),
        (["--count", "0"], "--count: a generator's count is a positive multiple of 10"),
    ]:
        assert main([*base, *args, "--out", str(tmp_path / "x.json")]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.splitlines()) == 1, err
    standard = ["environments", "ca-gs", "--count", "40", "--out", str(tmp_path / "x.json")]
    assert main(standard) == 2
    assert "--count: the standard environments have no count" in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()
