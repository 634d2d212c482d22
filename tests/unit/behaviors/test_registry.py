"""The one registry type: names, errors, entry points read once, temporary
registrations; and the registries built on it (sensors seen by worker processes)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from importlib.metadata import EntryPoint

import pytest
from repo import REPO, TESTS

import fuzzyevo.registry
from fuzzyevo.behaviors import tasks
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment import learners
from fuzzyevo.registry import Registry, RegistryError, nearest_name
from fuzzyevo.world import fusion as fusion_methods
from fuzzyevo.world import generators, sensors

SRC = REPO / "src"


def positive(name: str, item: object) -> int:
    if not isinstance(item, int) or item <= 0:
        raise RegistryError(f"{name}: {item!r} is not a positive number")
    return item


def test_register_get_names_unregister():
    numbers: Registry[int] = Registry("number", check=positive, builtin={"one": 1})
    assert numbers.register("two", 2) == 2
    assert numbers.get("two") == 2 and "two" in numbers and "three" not in numbers
    assert numbers.names() == ("one", "two")
    assert numbers.items() == (("one", 1), ("two", 2))
    assert numbers.origin("one") == "fuzzyevo" and numbers.origin("two") == "register"
    numbers.unregister("two")
    assert numbers.names() == ("one",)
    numbers.register("two", 2)  # once removed, the name is free again


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (
            lambda r: r.register("one", 5, "a test"),
            r"^the number 'one' is registered twice "
            r"\(by fuzzyevo and by a test\)$",
        ),
        (
            lambda r: r.get("tow"),
            r"^unknown number 'tow' \(did you mean 'two'\?\) "
            r"\(numbers: one, two\)$",
        ),
        (lambda r: r.get("zebra"), r"^unknown number 'zebra' \(numbers: one, two\)$"),
        (lambda r: r.unregister("one"), r"^the shipped number 'one' cannot be removed$"),
        (lambda r: r.unregister("twp"), r"^no number 'twp' is registered \(did you mean"),
        (lambda r: r.register("three", -3), r"^three: -3 is not a positive number$"),
    ],
)
def test_each_mistake_is_one_line(action, message):
    numbers: Registry[int] = Registry("number", check=positive, builtin={"one": 1})
    numbers.register("two", 2)
    with pytest.raises(RegistryError, match=message) as error:
        action(numbers)
    assert "\n" not in str(error.value)
    assert numbers.names() == ("one", "two")  # nothing changed


def test_the_nearest_name():
    assert nearest_name("ca-sg", ("ca-gs", "ca-gs-ra", "goalseek")) == "ca-gs"
    assert nearest_name("runawy", ("goalseek", "runaway")) == "runaway"
    assert nearest_name("xyz", ("goalseek", "runaway")) is None


def test_temporarily_and_restoring_undo_their_block():
    numbers: Registry[int] = Registry("number", check=positive)
    with numbers.temporarily("seven", 7) as seven:
        assert seven == 7 and numbers.get("seven") == 7
    assert "seven" not in numbers
    with pytest.raises(RegistryError), numbers.temporarily("eight", 8):
        numbers.register("eight", 8)  # the block fails: the registration still goes
    assert "eight" not in numbers
    numbers.register("nine", 9)
    with numbers.restoring():
        numbers.register("ten", 10)
        numbers.unregister("nine")
    assert numbers.names() == ("nine",)


def test_named_entry_points_are_read_once_and_each_loaded_on_first_use(monkeypatch, tmp_path):
    (tmp_path / "plugin_numbers.py").write_text("LOADED = []\nFIVE = 5\nLOADED.append(1)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "plugin_numbers", raising=False)
    queried: list[str] = []

    def fake(group):
        queried.append(group)
        return [
            EntryPoint("five", "plugin_numbers:FIVE", group),
            EntryPoint("broken", "no_such_module_anywhere:X", group),
        ]

    monkeypatch.setattr(fuzzyevo.registry, "entry_points", fake)
    numbers: Registry[int] = Registry("number", "test.numbers", check=positive)
    assert queried == []  # nothing read before the first lookup
    assert numbers.names() == ("five", "broken")
    assert "plugin_numbers" not in sys.modules  # listed, not loaded
    assert numbers.get("five") == 5 and numbers.get("five") == 5
    assert sys.modules["plugin_numbers"].LOADED == [1]
    assert numbers.origin("five") == "entry point plugin_numbers:FIVE (test.numbers)"
    with pytest.raises(RegistryError, match=r"'broken' \(no_such_module_anywhere:X\) cannot be"):
        numbers.get("broken")
    with pytest.raises(RegistryError, match="'five' is registered twice"):
        numbers.register("five", 6)
    assert queried == ["test.numbers"]


def test_providing_entry_points_load_at_once_and_shipped_ones_stand_in(monkeypatch, tmp_path):
    (tmp_path / "plugin_pairs.py").write_text("def pairs():\n    return [('a', 1), ('b', 2)]\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    listed = [EntryPoint("mine", "plugin_pairs:pairs", "test.pairs")]
    monkeypatch.setattr(fuzzyevo.registry, "entry_points", lambda group: listed)

    def provider(entry, loaded):
        return loaded()

    pairs: Registry[int] = Registry(
        "pair", "test.pairs", provider=provider, shipped=("plugin_pairs:pairs",)
    )
    assert pairs.names() == ("a", "b")  # listed in the metadata: loaded once, not twice
    listed.clear()  # metadata without the entry point: the shipped value stands in
    alone: Registry[int] = Registry(
        "pair", "test.pairs", provider=provider, shipped=("plugin_pairs:pairs",)
    )
    assert alone.names() == ("a", "b") and alone.origin("a") == "plugin_pairs:pairs"
    broken: Registry[int] = Registry("pair", provider=provider, shipped=("plugin_pairs:nope",))
    with pytest.raises(RegistryError, match=r"entry point plugin_pairs:nope .* AttributeError"):
        broken.names()


def test_the_packages_registries_are_registry_objects():
    for registry in (tasks.REGISTRY, sensors.REGISTRY, generators.REGISTRY, learners.REGISTRY):
        assert isinstance(registry, Registry)
    assert isinstance(fusion_methods.FUSIONS, Registry)
    assert sensors.REGISTRY.group == "fuzzyevo.sensors"
    assert {"ppo", "sac"} <= set(learners.learners())
    with pytest.raises(FuzzyevoError, match=r"unknown learner 'ppp' \(did you mean 'ppo'\?\)"):
        learners.get_learner("ppp")
    with pytest.raises(FuzzyevoError, match=r"unknown task 'ca-sg' \(did you mean 'ca-gs'\?\)"):
        tasks.get_task("ca-sg")


def test_fusion_method_names_are_codes():
    assert fusion_methods.fusion_code("center-of-sums") == fusion_methods.CENTER_OF_SUMS == 0
    with pytest.raises(FuzzyevoError, match=r"did you mean 'center-of-sums'"):
        fusion_methods.fusion_code("centre-of-sums")
    with fusion_methods.FUSIONS.restoring():
        assert fusion_methods.register_fusion_method("weighted-mean", 7) == 7
        assert fusion_methods.fusion_code("weighted-mean") == 7
        with pytest.raises(FuzzyevoError, match="code 7 is taken by 'weighted-mean'"):
            fusion_methods.register_fusion_method("other", 7)
        with pytest.raises(FuzzyevoError, match="a code is a whole number"):
            fusion_methods.register_fusion_method("other", True)
    assert fusion_methods.FUSIONS.names() == (
        "center-of-sums",
        "first-primitive",
        "unit-area",
        "threshold",
        "winner-take-all",
        "weighted-crisp",
    )


def test_conftest_edits_no_private_registry():
    conftest = (TESTS / "conftest.py").read_text()
    assert "._registry" not in conftest and "._origin" not in conftest and "._items" not in conftest
    assert "REGISTRY.restoring()" in conftest


#: A package on sys.path with its dist-info: a sensor declared in ``fuzzyevo.sensors``.
SENSOR_MODULE = """
import numba
from fuzzyevo.fuzzy import Term, Variable
from fuzzyevo.world.sensors import Feature, Sensor

@numba.njit
def compute(state, first, *rest):
    state[first] = 0.5

VARIABLE = Variable("constant-half", 0, 1, (Term("LOW", ((0, 1), (1, 0))),
                                          Term("HIGH", ((0, 0), (1, 1)))))
SENSOR = Sensor("half", {2: (Feature("constant-half", VARIABLE),)}, compute)
"""

#: In a fresh process: the parent's state vector, and a spawned worker's (a fresh
#: interpreter, as executors' workers and Dask's are).
WORKERS = """
import multiprocessing, sys
from fuzzyevo.world.features import features

def worker_features():
    from fuzzyevo.world.features import features
    return features(2)

if __name__ == "__main__":
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        theirs = pool.apply(worker_features)
    print(features(2) == theirs, "constant-half" in theirs)
"""


@pytest.mark.slow
def test_a_sensor_declared_by_entry_point_is_in_every_workers_state_vector(tmp_path):
    (tmp_path / "halfsensor.py").write_text(textwrap.dedent(SENSOR_MODULE))
    info = tmp_path / "halfsensor-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: halfsensor\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[fuzzyevo.sensors]\nhalf = halfsensor:SENSOR\n")
    script = tmp_path / "workers.py"
    script.write_text(WORKERS)
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}:{SRC}"}
    result = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=600
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["True", "True"]
    # without the entry point (the control), the worker's vector is the built-in one
    (info / "entry_points.txt").write_text("[fuzzyevo.tasks]\n")
    plain = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=600
    )
    assert plain.stdout.split() == ["True", "False"], plain.stderr


def test_the_parser_takes_a_catalog_or_finds_the_papers_by_name():
    from fuzzyevo.behaviors.catalog import PAPER
    from fuzzyevo.fuzzy import Term, Variable, parse_ruleset
    from fuzzyevo.fuzzy.catalogs import CATALOGS, DEFAULT_CATALOG, Catalog

    assert CATALOGS.get(DEFAULT_CATALOG) is PAPER
    level = Variable("level", 0, 1, (Term("LOW", ((0, 1), (1, 0))), Term("HIGH", ((0, 0), (1, 1)))))
    valve = Variable("valve", 0, 1, level.terms)
    tank = Catalog("tank", lambda: {"level": level, "valve": valve}, lambda: frozenset({"valve"}))
    ruleset = parse_ruleset("IF level IS HIGH THEN valve IS LOW", "tank", catalog=tank)
    assert ruleset.inputs == (level,) and ruleset.outputs == (valve,)
    with pytest.raises(FuzzyevoError, match="goal-dir"):
        parse_ruleset("IF goal-dir IS LEFT THEN valve IS LOW", "tank", catalog=tank)
    assert parse_ruleset("IF goal-dir IS LEFT THEN steer-dir IS LEFT").inputs[0].name == "goal-dir"
