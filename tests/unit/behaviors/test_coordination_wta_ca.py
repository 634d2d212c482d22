"""The third widening step's COLLISIONAVOIDANCE variants (docs/coordination/search.md,
"The third widening step"; docs/multi-agent/widening-7.md): the committed folders are
what make_variants.py writes; v0 is the shipped primitive; each variant differs from
it by exactly its stated changes; its hierarchies are round 3's and widening 6's with
only COLLISIONAVOIDANCE swapped, their hand-made composites the same files."""

from __future__ import annotations

import itertools

import pytest
from repo import REPO, load_script

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import example_composite, get_task
from fuzzyevo.fuzzy.inference import infer

STUDIES = REPO / "studies"
FOLDER = STUDIES / "coordination" / "wta_ca"
ORIGINAL = {
    "ca-gs": STUDIES / "coordination" / "wta" / "ca-gs.toml",
    "ca-gs-ra": STUDIES / "coordination" / "wta" / "ca-gs-ra.toml",
    "ca-gs-aa": STUDIES / "multi-agent" / "wta" / "ca-gs-aa.toml",
    "ca-gs-ra-aa": STUDIES / "multi-agent" / "wta" / "ca-gs-ra-aa.toml",
}
TASK = {
    "ca-gs": "ca-gs",
    "ca-gs-ra": "ca-gs-ra",
    "ca-gs-aa": "ca-gs-ma",
    "ca-gs-ra-aa": "ca-gs-ra-ma",
}


@pytest.fixture(scope="module")
def make():
    return load_script(FOLDER / "make_variants.py", "wta_ca_make_variants")


def test_the_committed_folders_are_what_the_script_writes(make):
    written = make.files()
    assert len(written) == 8 * 7
    for path, text in written.items():
        assert path.read_text() == text, path
    committed = {p for p in FOLDER.glob("v*/*") if p.is_file()}
    assert committed == set(written)


def ca(variant: int, hierarchy: str = "ca-gs"):
    tree = resolve_hierarchy(FOLDER / f"v{variant}" / f"{hierarchy}.toml")
    (mine,) = [p for p in tree.primitives() if p.name == "collision-avoidance"]
    return tree, mine


def test_v0_is_the_shipped_primitive_and_3d_is_never_changed(make):
    shipped = get_task("ca-gs").default_hierarchy().primitives()[0]
    for variant in range(8):
        _, mine = ca(variant)
        assert mine.ruleset(3).rules == shipped.ruleset(3).rules
    assert ca(0)[1].ruleset(2).rules == shipped.ruleset(2).rules


# states of (time-till-collision, collision-dir): the middles of their terms
TIMES = {"NOW": 0.04, "REAL_SOON": 0.16, "SOON": 0.32, "LONG_TIME": 0.62, "DISTANT": 0.95}
SIDES = {"LEFT": -0.32, "SMALL_LEFT": -0.1, "CENTER": 0.0, "SMALL_RIGHT": 0.1, "RIGHT": 0.32}


def outputs(ruleset, time: float, side: float) -> dict[str, float]:
    return infer(ruleset, {"time-till-collision": time, "collision-dir": side}).values


@pytest.mark.parametrize("variant", range(1, 8))
def test_each_variant_changes_what_it_states_and_nothing_else(make, variant):
    changes = make.VARIANTS[variant]
    shipped, mine = ca(0)[1].ruleset(2), ca(variant)[1].ruleset(2)
    for (t, time), (s, side) in itertools.product(TIMES.items(), SIDES.items()):
        a, b = outputs(shipped, time, side), outputs(mine, time, side)
        speed_changed = (t == "REAL_SOON" and "brake" in changes) or (
            t == "SOON" and "soon" in changes
        )
        if speed_changed:
            assert b["steer-speed"] < a["steer-speed"] - 0.05, (t, s)
        else:
            assert b["steer-speed"] == pytest.approx(a["steer-speed"], abs=1e-12), (t, s)
        turned = "keep-right" in changes and t != "DISTANT" and s in ("SMALL_RIGHT", "CENTER")
        if turned:
            assert b["steer-dir"] > 0.3, (t, s, b)  # to the right
        else:
            assert b["steer-dir"] == pytest.approx(a["steer-dir"], abs=1e-12), (t, s)
        assert b["collision-avoidance-priority"] == a["collision-avoidance-priority"]


@pytest.mark.parametrize("hierarchy", list(ORIGINAL))
def test_the_hierarchies_swap_only_collision_avoidance(hierarchy):
    original = resolve_hierarchy(ORIGINAL[hierarchy])
    tree, _ = ca(5, hierarchy)
    assert tree.fusion == original.fusion == "winner-take-all"
    assert [p.name for p in tree.primitives()] == [p.name for p in original.primitives()]
    for mine, theirs in zip(tree.primitives(), original.primitives(), strict=True):
        if mine.name != "collision-avoidance":
            assert mine.ruleset(2).rules == theirs.ruleset(2).rules
    if hierarchy.endswith("-aa"):  # the multi-agent ones carry their hand-made composite
        task = get_task(TASK[hierarchy])
        assert example_composite(task, 2, tree).rules == example_composite(task, 2, original).rules


def test_round_4s_candidates_are_round_3s_paper_one_with_each_variant():
    worlds = load_script(STUDIES / "coordination" / "worlds.py", "coordination_worlds_wta_ca")
    paper = worlds.WINNER_TAKE_ALL[0]
    assert [c.ca_variant for c in worlds.CA_VARIANTS] == list(range(8))
    for n, candidate in enumerate(worlds.CA_VARIANTS):
        assert candidate.folder() == FOLDER / f"v{n}"
        assert candidate.composites() == paper.composites() == STUDIES / "coordination" / "wta"
        assert (candidate.family, candidate.hierarchies, candidate.fusion) == (
            paper.family,
            paper.hierarchies,
            paper.fusion,
        )


def test_the_controls_read_the_earlier_outputs_as_printed():
    search = load_script(STUDIES / "coordination" / "search.py", "coordination_search_wta_ca")
    row = search.round_3_rows("ca-gs-ra", 2)
    assert row.startswith("| 2D | -37.9 (0% goal") and "131.9 (98% goal" in row
    widening7 = load_script(STUDIES / "multi-agent" / "widening7.py", "widening7_under_test")
    text = (REPO / "docs" / "multi-agent" / "widening-6-output.md").read_text()
    lines = widening7.widening_6_table(text, "ca-gs-ma", 4)
    assert lines[0].startswith("| controller |") and "| hand-made composite | 89% |" in lines[7]
    assert lines[-1] == "- 5 state-free composites fall short: met"
