"""Behavior hierarchies as data: the shipped files give today's trees, a user's file and
primitive swaps run through the kernel as the reference simulator runs them, and bad
files fail with one line naming the file and the key."""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.evaluation import run_simulation
from fuzzyevo.behaviors.grammars import decode
from fuzzyevo.behaviors.hierarchy_files import load_hierarchy, shipped_hierarchy
from fuzzyevo.behaviors.primitives import DefinitionError
from fuzzyevo.behaviors.tasks import get_task, task_environments
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.cli import main
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.features import features
from fuzzyevo.world.fusion import FUSIONS
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.reference import Node, run_episode

SHORT = WorldParams(max_steps=250)
DATA = Path(str(resources.files("fuzzyevo.behaviors").joinpath("data")))


def paper_tree(behaviors: tuple[str, ...], dims: int, needs: bool) -> dict[str, list[int]]:
    """The arrays the controller built by hand before hierarchies were files."""
    count = len(behaviors)
    out = [
        *(["steer-dir", "steer-speed"] if dims == 2 else []),
        *(["steer-dir-theta", "steer-dir-phi", "steer-speed"] if dims == 3 else []),
    ]
    out += [f"{b}-priority" for b in behaviors] + [f"{b}-doa" for b in behaviors]
    return {
        "node_ruleset": [-1, *range(count)],
        "node_composite": [1] + [0] * count,
        "node_parent": [-1] + [0] * count,
        "node_doa_output": [-1] + [out.index(f"{b}-doa") for b in behaviors],
        "node_priority_ruleset": [-1, *(range(count, 2 * count) if needs else [-1] * count)],
        "node_priority_output": [-1] + [out.index(f"{b}-priority") for b in behaviors],
        "node_priority_column": [-1] + [features(dims).index(f"{b}-priority") for b in behaviors],
    }


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("needs", [False, True])
def test_the_shipped_hierarchies_are_the_paper_trees(dims, needs):
    for name, behaviors in (
        ("ca-gs", ("collision-avoidance", "goal-seek")),
        ("ca-gs-ra", ("collision-avoidance", "goal-seek", "runaway")),
    ):
        layout = shipped_hierarchy(name).layout(dims, needs)
        got = {
            k: list(v)
            for k, v in layout.tree._asdict().items()
            if k not in ("fusion", "fusion_cut")
        }
        assert got == paper_tree(behaviors, dims, needs)
        assert layout.tree.fusion == FUSIONS.get("center-of-sums")
        assert layout.schema.input_names[: len(features(dims))] == features(dims)
        task = get_task(name)
        assert task.primitives == behaviors


def random_rulesets(task, dims, controller, count, seed, hierarchy=None):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        codons = rng.integers(0, 256, rng.integers(50, 201))
        from fuzzyevo.behaviors.grammars import controller_grammar

        grammar = controller_grammar(task, dims, controller, hierarchy)
        if hierarchy is None:
            ruleset = decode(task, dims, controller, codons, grammar)
        else:
            from fuzzyevo.behaviors.tasks import controller_variables
            from fuzzyevo.fuzzy.language import parse_phenotype
            from fuzzyevo.ge.mapping import map_genome

            mapping = map_genome(grammar, codons, 2)
            if not mapping.valid:
                continue
            inputs, outputs = controller_variables(get_task(task), dims, controller, hierarchy)
            ruleset = parse_phenotype(mapping.phenotype, inputs, outputs)
        if ruleset is not None and ruleset.rules:
            out.append(ruleset)
    return out


def copy_shipped(tmp_path: Path) -> Path:
    """The shipped hierarchies, primitives and examples as a user's files."""
    for part in ("hierarchies", "primitives", "examples"):
        shutil.copytree(DATA / part, tmp_path / part)
    return tmp_path / "hierarchies"


@pytest.mark.parametrize("dims", [2, 3])
def test_a_hierarchy_file_gives_the_tasks_results_to_the_bit(tmp_path, dims):
    """The same tree read from a user's copy of the files: the same episodes."""
    folder = copy_shipped(tmp_path)
    text = (folder / "ca-gs-ra.toml").read_text()
    for b in ("collision-avoidance", "goal-seek", "runaway"):
        text = text.replace(f'primitive = "{b}"', f'primitive = "../primitives/{b}.toml"')
    (folder / "mine.toml").write_text(text.replace('name = "ca-gs-ra"', 'name = "mine"'))
    mine = load_hierarchy(folder / "mine.toml")
    task = get_task("ca-gs-ra")
    envs = EnvironmentBatch.of(task_environments(task, dims, SHORT)[:6])
    for level in ("full", "small"):
        rulesets = random_rulesets("ca-gs-ra", dims, level, 6, seed=dims)
        ours = Controller(task, dims, "hierarchy", mine).run(rulesets, envs, SHORT)
        shipped = Controller(task, dims, "hierarchy").run(rulesets, envs, SHORT)
        assert np.array_equal(ours.fitness, shipped.fitness)
        assert np.array_equal(ours.steps, shipped.steps)


THREE_LEVELS = """
name = "three-levels"
root = "top"

[nodes.top]                      # evolved: weighs navigation against RUNAWAY
children = ["navigate", "runaway"]

[nodes.navigate]                 # a fixed composite over CA and GS
children = ["collision-avoidance", "goal-seek"]
rules = "navigate-{dims}d.rules"

[nodes.collision-avoidance]
primitive = "collision-avoidance"
[nodes.goal-seek]
primitive = "goal-seek"
[nodes.runaway]
primitive = "runaway"
"""

NAVIGATE = {
    2: "IF time-till-collision IS NOT DISTANT THEN collision-avoidance-doa IS HIGH\n"
    "IF time-till-collision IS DISTANT THEN goal-seek-doa IS FULL\n"
    "IF goal-dir IS NOT CENTER THEN goal-seek-doa IS MEDIUM\n",
    3: "IF time-till-collision IS NOT DISTANT THEN collision-avoidance-doa IS HIGH\n"
    "IF time-till-collision IS DISTANT THEN goal-seek-doa IS FULL\n"
    "IF goal-dir-phi IS NOT CENTER THEN goal-seek-doa IS MEDIUM\n",
}


def write_three_levels(folder: Path) -> Path:
    (folder / "tree.toml").write_text(THREE_LEVELS)
    for dims, text in NAVIGATE.items():
        (folder / f"navigate-{dims}d.rules").write_text(text)
    return folder / "tree.toml"


def reference_tree(tree: Hierarchy, dims: int, evolved) -> Node:
    def build(name: str) -> Node:
        node = tree.node(name)
        if node.primitive is not None:
            return Node(node.primitive.ruleset(dims), priority_output=node.primitive.priority)
        if node.rules is None:
            ruleset = evolved
        else:
            text = dict(node.rules)[dims]
            ruleset = tree.composite_ruleset(name, dims, text, "test")
        return Node(ruleset, [(tree.node(c).doa, build(c)) for c in node.children])

    return build(tree.root.name)


@pytest.mark.slow
@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("level", ["full", "small"])
def test_a_three_level_hierarchy_runs_as_the_reference_runs_it(tmp_path, dims, level):
    tree = load_hierarchy(write_three_levels(tmp_path))
    assert [n.name for n in tree.nodes] == [
        "top",
        "navigate",
        "collision-avoidance",
        "goal-seek",
        "runaway",
    ]
    task = get_task("ca-gs-ra")
    controller = Controller.for_evolution(task, dims, level, tree)
    inputs = {v.name for v in controller.allowed_variables()[0]}
    assert "runaway-strength" in inputs or level == "small"
    rulesets = random_rulesets("ca-gs-ra", dims, level, 4, seed=10 + dims, hierarchy=tree)
    envs = task_environments(task, dims, SHORT)[:3]
    fast = controller.run(rulesets, EnvironmentBatch.of(envs), SHORT, record=True)
    k = 0
    for ruleset in rulesets:
        needs = controller.needs_priorities([ruleset])
        for env in envs:
            slow = run_episode(env, reference_tree(tree, dims, ruleset), SHORT, needs)
            assert slow.steps == fast.steps[k]
            assert slow.fitness == pytest.approx(fast.fitness[k], abs=1e-9)
            k += 1


def test_simulate_hierarchy_and_primitive_swaps(tmp_path, capsys):
    folder = copy_shipped(tmp_path)
    base = run_simulation("ca-gs", 2, "hierarchy", None, list(range(6)), SHORT)
    same = run_simulation(
        "ca-gs",
        2,
        "hierarchy",
        None,
        list(range(6)),
        SHORT,
        primitives=[f"goal-seek={folder.parent / 'primitives' / 'goal-seek-2d.rules'}"],
    )
    assert np.array_equal(base.result.fitness, same.result.fitness)
    straight = tmp_path / "straight.rules"
    straight.write_text("IF goal-dir IS CENTER THEN steer-dir IS CENTER\n")
    other = run_simulation(
        "ca-gs", 2, "hierarchy", None, list(range(6)), SHORT, primitives=[f"goal-seek={straight}"]
    )
    assert not np.array_equal(base.result.fitness, other.result.fitness)
    # the command line: a three-level hierarchy with its own fixed composite, no --rules
    tree = write_three_levels(tmp_path)
    status = main(["simulate", "ca-gs-ra", "--hierarchy", str(tree), "--envs", "0-1", "--json"])
    assert status == 2  # the top composite is evolved: simulate needs its --rules
    assert "no 2D example composite" in capsys.readouterr().err
    top = tmp_path / "top.rules"
    top.write_text("IF runaway-strength IS ZERO THEN navigate-doa IS FULL\n")
    args = ["simulate", "ca-gs-ra", "--hierarchy", str(tree), "--rules", str(top), "--envs", "0-1"]
    assert main(args) == 0
    assert "mean fitness" in capsys.readouterr().out


BAD = {
    "cycle": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["b"]\n[nodes.b]\nchildren = ["a"]\n',
        "nodes.b.children: cycle through 'a'",
    ),
    "missing child": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["ghost"]\n',
        "nodes.a.children: no node 'ghost'",
    ),
    "priority named like a DOA": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["g", "p"]\n'
        '[nodes.g]\nprimitive = "goal-seek"\n[nodes.p]\nrules = "p-{dims}d.rules"\n'
        'reads = ["goal-dir"]\npriority = "g-doa"\n',
        "nodes.p.priority: must be a name ending in -priority",
    ),
    "priority clash": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["g", "p"]\n'
        '[nodes.g]\nprimitive = "goal-seek"\n[nodes.p]\nrules = "p-{dims}d.rules"\n'
        'reads = ["goal-dir"]\npriority = "goal-seek-priority"\n',
        "two primitives give the priority 'goal-seek-priority'",
    ),
    "unknown sensor": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["p"]\n'
        '[nodes.p]\nrules = "p-{dims}d.rules"\nreads = ["sonar-left"]\n',
        "no sensor gives 'sonar-left'",
    ),
    "two evolved": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["b"]\n[nodes.b]\nchildren = ["c"]\n'
        '[nodes.c]\nprimitive = "goal-seek"\n',
        "composites a, b have no rules: at most one is evolved",
    ),
    "two parents": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["b", "c"]\n[nodes.b]\nchildren = ["c"]\n'
        'rules = "b-{dims}d.rules"\n[nodes.c]\nprimitive = "goal-seek"\n',
        "'c' has two parents",
    ),
    "not a tree node": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["c"]\n[nodes.c]\nprimitive = "goal-seek"\n'
        '[nodes.lost]\nprimitive = "runaway"\n',
        "nodes.lost: is not under the root",
    ),
    "unknown fusion": (
        'name = "x"\nfusion = "loudest"\nroot = "a"\n[nodes.a]\nchildren = ["c"]\n'
        '[nodes.c]\nprimitive = "goal-seek"\n',
        "fusion: unknown fusion method 'loudest' (one of: center-of-sums, first-primitive, "
        "unit-area, threshold, winner-take-all, weighted-crisp)",
    ),
    "fusion not a name": (
        'name = "x"\nfusion = 3\nroot = "a"\n[nodes.a]\nchildren = ["c"]\n'
        '[nodes.c]\nprimitive = "goal-seek"\n',
        "fusion: unknown fusion method 3",
    ),
    "unknown key": (
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["c"]\nweight = 2\n'
        '[nodes.c]\nprimitive = "goal-seek"\n',
        "nodes.a.weight: unknown key",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_hierarchy_files_give_one_line_naming_the_key(case, tmp_path, capsys):
    text, expected = BAD[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    (tmp_path / "b-2d.rules").write_text("IF goal-dir IS CENTER THEN goal-seek-doa IS LOW\n")
    (tmp_path / "p-2d.rules").write_text("IF goal-dir IS LEFT THEN steer-dir IS LEFT\n")
    with pytest.raises(DefinitionError) as error:
        load_hierarchy(path)
    assert str(path) in str(error.value) and expected in str(error.value)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["simulate", "ca-gs", "--hierarchy", str(path), "--envs", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_rule_file_whose_outputs_do_not_fit_its_node_names_the_file(tmp_path):
    (tmp_path / "p-2d.rules").write_text("IF goal-dir IS CENTER THEN goal-seek-doa IS LOW\n")
    path = tmp_path / "h.toml"
    path.write_text(
        'name = "x"\nroot = "a"\n[nodes.a]\nchildren = ["p"]\n'
        '[nodes.p]\nrules = "p-{dims}d.rules"\nreads = ["goal-dir"]\n'
    )
    with pytest.raises(DefinitionError) as error:
        load_hierarchy(path)
    assert "p-2d.rules:1:" in str(error.value) and "goal-seek-doa" in str(error.value)
