"""Fusion methods (world.fusion): the method a hierarchy file names is the one the
step loop, the recording, one agent's controller (a policy, the DOA environment) and
the plain-Python reference all fuse with; every method gives what the reference gives
at every recorded step, in 2D and 3D, and each differs from Center of Sums."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from test_hierarchies import copy_shipped, random_rulesets, reference_tree

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import load_hierarchy
from fuzzyevo.behaviors.tasks import example_composite, get_task, task_environments
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.world import fusion
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.reference import Why, control, fuse, run_episode

SHORT = WorldParams(max_steps=200)


#: the methods other than the paper's, and the cut the threshold method is run with
#: (the shipped example's DOAs are ZERO..FULL, so 0.4 switches some primitives off
#: at some steps and not at others)
METHODS = ["first-primitive", "unit-area", "threshold", "winner-take-all", "weighted-crisp"]
CUT = 0.4


def with_fusion(tmp_path: Path, method: str, extra: str = "") -> Hierarchy:
    """The shipped CA-GS-RA hierarchy as a user's file naming ``method`` (the threshold
    method with the cut ``CUT`` unless ``extra`` gives the file's own lines)."""
    folder = copy_shipped(tmp_path)
    text = (folder / "ca-gs-ra.toml").read_text()
    path = folder / "mine.toml"
    if not extra and method == "threshold":
        extra = f"fusion_cut = {CUT}\n"
    head = f'fusion = "{method}"\n{extra}'
    path.write_text(head + text.replace('name = "ca-gs-ra"', 'name = "mine"'))
    return load_hierarchy(path)


def test_the_method_table_and_its_formulas():
    assert dict(fusion.FUSIONS.items()) == {
        "center-of-sums": 0,
        "first-primitive": 1,
        "unit-area": 2,
        "threshold": 3,
        "winner-take-all": 4,
        "weighted-crisp": 5,
    }
    assert fusion.FUSIONS.get(fusion.DEFAULT_FUSION) == fusion.CENTER_OF_SUMS
    # (weight, num, den) of four primitives: the second did not fire, the last ties the
    # third's weight; by hand, from the formulas in world.fusion's docstring
    parts = [(0.5, 2.0, 4.0), (0.25, 0.0, 0.0), (1.0, -3.0, 2.0), (1.0, 1.0, 1.0)]
    cut = 0.6
    expected = {
        "center-of-sums": (0.5 * 2 - 3 + 1) / (0.5 * 4 + 2 + 1),
        "first-primitive": 2.0 / 4.0,
        "unit-area": (0.5 * 2 - 3 + 1) / (0.5 * 4 + 2 + 1),  # its sets are scaled when compiled
        "threshold": (-3 + 1) / (2 + 1),  # the 0.5 primitive is below the cut
        "winner-take-all": -3.0 / 2.0,  # the first of the two weights 1
        "weighted-crisp": (0.5 * 0.5 + 1.0 * -1.5 + 1.0 * 1.0) / (0.5 + 1 + 1),
    }
    for name, value in expected.items():
        code = fusion.FUSIONS.get(name)
        acc = (0.0, 0.0, 0.0)
        for w, num, den in parts:
            acc = fusion.fuse_add(code, cut, w, num, den, *acc)
        assert fusion.fuse_command(code, acc[0], acc[1]) == pytest.approx(value, abs=1e-15), name
        contributions = [(w, {"m": n}, {"m": d}) for w, n, d in parts]
        assert fuse(name, "m", contributions, cut) == pytest.approx(value, abs=1e-15), name
    assert fusion.fuse_command(0, 1.0, 0.0) == 0.0  # nothing fired: hold course
    for name in expected:  # nothing fired at all: every method holds course
        assert fuse(name, "m", [(1.0, {"m": 0.0}, {"m": 0.0})], cut) == 0.0


def test_threshold_at_its_cut_and_winner_take_all_at_a_tie():
    """Edges: a weight exactly at the cut is kept (>=), one just below it is not; a
    cut of 0 is Center of Sums; a tie goes to the first primitive in pre-order."""
    parts = [(0.4, 1.0, 1.0), (np.nextafter(0.4, 0.0), 5.0, 1.0)]

    def fold(code: int, cut: float, parts) -> float:
        acc = (0.0, 0.0, 0.0)
        for w, n, d in parts:
            acc = fusion.fuse_add(code, cut, w, n, d, *acc)
        return fusion.fuse_command(code, acc[0], acc[1])

    assert fold(fusion.THRESHOLD, 0.4, parts) == 1.0
    assert fold(fusion.THRESHOLD, 0.0, parts) == fold(fusion.CENTER_OF_SUMS, 0.0, parts)
    assert fold(fusion.THRESHOLD, 1.0, parts) == 0.0  # every primitive off: hold course
    tie = [(0.7, 2.0, 1.0), (0.7, 9.0, 1.0)]
    assert fold(fusion.WINNER_TAKE_ALL, 0.0, tie) == 2.0
    assert fold(fusion.WINNER_TAKE_ALL, 0.0, tie[::-1]) == 9.0


def test_unit_area_scales_only_the_primitives_sets_to_unit_area(tmp_path):
    """The compiled primitives' concluded sets have area 1 and keep their centroids; the
    evolved composite's DOA sets keep their areas."""
    task, dims = get_task("ca-gs-ra"), 2
    composite = example_composite(task, dims)
    plain, tree, first = Controller(task, dims, "hierarchy").compiled((composite,))
    scaled, tree2, _ = Controller(
        task, dims, "hierarchy", with_fusion(tmp_path, "unit-area")
    ).compiled((composite,))
    assert tree2.fusion == fusion.UNIT_AREA
    a, b = plain.arrays, scaled.arrays
    for s in range(plain.size):
        slots = [
            k
            for r in range(a.rule_start[s], a.rule_start[s + 1])
            for k in range(a.cons_ptr[r], a.cons_ptr[r + 1])
        ]
        assert slots
        primitive = s in set(tree.node_ruleset[tree.node_composite == 0].tolist())
        for k in slots:
            if primitive:
                assert b.slot_area[k] == 1.0
                assert b.slot_moment[k] == a.slot_moment[k] / a.slot_area[k]
            else:
                assert (b.slot_area[k], b.slot_moment[k]) == (a.slot_area[k], a.slot_moment[k])
    assert s == first  # the last ruleset is the evolved composite, left as it was
    assert any(a.slot_area[k] != 1.0 for k in range(len(a.slot_area)))  # areas did change


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("fusion_cut = 1.5\n", "fusion_cut: fusion_cut must be a number in [0, 1], not 1.5"),
        ("fusion_cut = -0.1\n", "fusion_cut must be a number in [0, 1], not -0.1"),
        ('fusion_cut = "high"\n', "fusion_cut must be a number in [0, 1], not 'high'"),
        ("# no cut\n", "fusion 'threshold' needs fusion_cut, a number in [0, 1]"),
    ],
)
def test_a_bad_cut_is_one_line_naming_the_file_and_key(tmp_path, extra, message):
    from fuzzyevo.errors import FuzzyevoError

    with pytest.raises(FuzzyevoError) as caught:
        with_fusion(tmp_path, "threshold", extra)
    text = str(caught.value)
    assert message in text and "mine.toml: fusion_cut: " in text and "\n" not in text


def test_a_cut_without_the_threshold_method_and_an_unknown_method_are_refused(tmp_path):
    from fuzzyevo.errors import FuzzyevoError

    with pytest.raises(
        FuzzyevoError,
        match=re.escape('mine.toml: fusion_cut: fusion_cut applies to fusion = "threshold" only'),
    ):
        with_fusion(tmp_path, "unit-area", "fusion_cut = 0.5\n")
    with pytest.raises(
        FuzzyevoError,
        match=r"mine\.toml: fusion: unknown fusion method 'winner-takes-all'.*winner-take-all",
    ):
        with_fusion(tmp_path / "again", "winner-takes-all")


def test_a_hierarchy_names_its_fusion_and_the_default_is_center_of_sums(tmp_path):
    mine = with_fusion(tmp_path, "first-primitive")
    assert mine.fusion == "first-primitive"
    assert mine.layout(2, False).tree.fusion == fusion.FIRST_PRIMITIVE
    assert Hierarchy.from_dict(mine.as_dict()).fusion == "first-primitive"
    shipped = Controller(get_task("ca-gs-ra"), 2, "hierarchy").tree_spec
    assert shipped.fusion == "center-of-sums"
    assert "fusion" not in shipped.as_dict()  # stored hierarchies keep their records


def _methods_and_dims():
    """Every method in 2D and 3D; the first of them in the fast tier, the rest slow (a
    plain-Python episode per environment and ruleset)."""
    cases = [(m, d) for m in METHODS for d in (2, 3)]
    return [
        pytest.param(m, d, marks=() if k < 2 else pytest.mark.slow)
        for k, (m, d) in enumerate(cases)
    ]


@pytest.mark.parametrize(("method", "dims"), _methods_and_dims())
def test_each_method_runs_in_the_step_loop_as_in_the_reference(tmp_path, method, dims):
    """The batch kernel and the recording give the reference's episodes (its commands
    within 1e-9 over the first 50 steps, before the two trajectories part by rounding);
    the kernel's controller gives the reference's commands within 1e-9 in every state
    of the reference's episodes; and they are not Center of Sums'."""
    from fuzzyevo.envs import FuzzyPolicy
    from fuzzyevo.world.sensors import observed_features

    mine = with_fusion(tmp_path, method)
    cut = CUT if method == "threshold" else 0.0
    task = get_task("ca-gs-ra")
    envs = task_environments(task, dims, SHORT)[:4]
    batch = EnvironmentBatch.of(envs)
    rulesets = [example_composite(task, dims), *random_rulesets("ca-gs-ra", dims, "full", 1, 20)]
    ours = Controller(task, dims, "hierarchy", mine)
    result = ours.run(rulesets, batch, SHORT)
    rec = ours.record(rulesets, batch, SHORT)
    assert np.array_equal(rec.fitness, result.fitness)
    summed = Controller(task, dims, "hierarchy").run(rulesets, batch, SHORT)
    assert not np.array_equal(summed.fitness, result.fitness)  # the method matters
    scored = task.scored(SHORT)
    k = 0
    for ruleset in rulesets:
        root = reference_tree(mine, dims, ruleset)
        for env in envs:
            slow = run_episode(env, root, scored, fusion=method, fusion_cut=cut)
            assert slow.steps == result.steps[k]
            assert slow.fitness == pytest.approx(result.fitness[k], abs=1e-6)
            for t, state in enumerate(slow.states[:50]):
                command = control(root, dict(state), dims, False, Why(), method, cut)
                np.testing.assert_allclose(rec.commands[k, t], command, rtol=0, atol=1e-9)
            policy = FuzzyPolicy("ca-gs-ra", dims, ruleset, hierarchy=mine)
            names = observed_features(dims)
            kernel = policy(np.array([[s[name] for name in names] for s in slow.states]))
            expected = [control(root, dict(s), dims, False, None, method, cut) for s in slow.states]
            np.testing.assert_allclose(kernel, np.array(expected), rtol=0, atol=1e-9)
            k += 1


@pytest.mark.parametrize(
    ("method", "action"),
    [
        ("first-primitive", "motor"),
        ("first-primitive", "doa"),
        pytest.param("winner-take-all", "doa", marks=pytest.mark.slow),
        pytest.param("threshold", "motor", marks=pytest.mark.slow),
        pytest.param("unit-area", "doa", marks=pytest.mark.slow),
        pytest.param("weighted-crisp", "motor", marks=pytest.mark.slow),
    ],
)
def test_a_method_runs_in_the_agent_step_as_in_the_step_loop(tmp_path, method, action):
    """The single agent (gymnasium) driven by the controller's own fusion (a policy;
    or the DOAs, which the environment fuses): the step loop's episodes, to the bit."""
    gym = pytest.importorskip("gymnasium")
    assert gym
    from fuzzyevo.envs import FuzzyPolicy, TaskEnv

    mine = with_fusion(tmp_path, method)
    task, dims = "ca-gs-ra", 2
    composite = example_composite(get_task(task), dims)
    world = {"max_steps": 300}
    env = (
        TaskEnv(task, dims, world_params=world, action=action, hierarchy=mine)
        if action == "doa"
        else TaskEnv(task, dims, world_params=world)
    )
    policy = FuzzyPolicy(task, dims, composite, hierarchy=mine, output=action)
    picked = [0, 3, 7]
    batch = EnvironmentBatch.of([env.environments[e] for e in picked])
    result = Controller(get_task(task), dims, "hierarchy", mine).run([composite], batch, env.params)
    for a, e in enumerate(picked):
        observation, _ = env.reset(options={"environment": e})
        done = False
        while not done:
            observation, _, terminated, truncated, info = env.step(policy(observation))
            done = terminated or truncated
        assert info["fitness"] == result.fitness[a]
        assert info["steps"] == result.steps[a]


@pytest.mark.parametrize(
    "method",
    [
        "unit-area",
        pytest.param("threshold", marks=pytest.mark.slow),
        pytest.param("winner-take-all", marks=pytest.mark.slow),
        pytest.param("weighted-crisp", marks=pytest.mark.slow),
    ],
)
def test_a_small_composite_reads_priorities_and_each_method_records_its_why(tmp_path, method):
    """A Small composite (the primitives' priority rules run first, and are not scaled by
    unit-area): the recording's shares and primitives' own commands are the
    reference's at every recorded step, as are the commands, over whole episodes."""
    mine = with_fusion(tmp_path, method)
    cut = CUT if method == "threshold" else 0.0
    task, dims = get_task("ca-gs-ra"), 2
    envs = task_environments(task, dims, SHORT)[:3]
    rulesets = random_rulesets("ca-gs-ra", dims, "small", 2, 7)
    ours = Controller(task, dims, "hierarchy", mine)
    assert ours.needs_priorities(rulesets)
    rec = ours.record(rulesets, EnvironmentBatch.of(envs), SHORT)
    scored = task.scored(SHORT)
    k = 0
    for ruleset in rulesets:
        root = reference_tree(mine, dims, ruleset)
        for env in envs:
            slow = run_episode(env, root, scored, True, fusion=method, fusion_cut=cut)
            assert slow.steps == rec.steps[k]
            for t, state in enumerate(slow.states[:50]):
                why = Why()
                command = control(root, dict(state), dims, True, why, method, cut)
                np.testing.assert_allclose(rec.commands[k, t], command, rtol=0, atol=1e-9)
                np.testing.assert_allclose(rec.shares[k, t], why.shares, rtol=0, atol=1e-9)
                np.testing.assert_allclose(
                    rec.primitive_commands[k, t], np.array(why.commands), rtol=0, atol=1e-9
                )
            k += 1


def test_unit_area_leaves_priority_rules_and_fixed_composites_as_they_were(tmp_path):
    """With priorities read (a Small composite) and a fixed composite in the tree, only
    the primitives' motor rules are scaled."""
    folder = copy_shipped(tmp_path)
    (folder / "fixed-2d.rules").write_text(
        "IF goal-dir IS CENTER THEN goal-seek-doa IS FULL AND runaway-doa IS LOW\n"
    )
    (folder / "deep.toml").write_text(
        'name = "deep"\nfusion = "unit-area"\nroot = "top"\n'
        '[nodes.top]\nchildren = ["collision-avoidance", "pair"]\n'
        '[nodes.pair]\nchildren = ["goal-seek", "runaway"]\nrules = "fixed-{dims}d.rules"\n'
        '[nodes.collision-avoidance]\nprimitive = "collision-avoidance"\n'
        '[nodes.goal-seek]\nprimitive = "goal-seek"\n[nodes.runaway]\nprimitive = "runaway"\n'
    )
    deep = load_hierarchy(folder / "deep.toml")
    task, dims = get_task("ca-gs-ra"), 2
    small = random_rulesets("ca-gs-ra", dims, "small", 1, 7)
    plain_tree = Controller(task, dims, "hierarchy", deep.fused("center-of-sums"))
    plain, tree, _ = plain_tree.compiled(small)
    scaled, _, _ = Controller(task, dims, "hierarchy", deep).compiled(small)
    leaves = set(tree.node_ruleset[tree.node_composite == 0].tolist())
    others = set(range(plain.size)) - leaves
    assert (tree.node_priority_ruleset >= 0).any() and len(others) >= 3  # fixed, priorities, own
    a, b = plain.arrays, scaled.arrays
    for s in range(plain.size):
        for r in range(a.rule_start[s], a.rule_start[s + 1]):
            for k in range(a.cons_ptr[r], a.cons_ptr[r + 1]):
                if s in leaves:
                    assert b.slot_area[k] == 1.0
                else:
                    assert (b.slot_area[k], b.slot_moment[k]) == (a.slot_area[k], a.slot_moment[k])
