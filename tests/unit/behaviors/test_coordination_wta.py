"""The coordination search's second widening step (docs/coordination/search.md,
studies/coordination/wta/): its hierarchies are the paper's over the shipped
primitives, fused by winner-take-all; its hand-made composites load over them and give
the priority order the statement says, state by state; its candidates are round 1's,
in order, on round 1's environments, under that fusion."""

from __future__ import annotations

import pytest
from repo import REPO, load_script

from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.tasks import controller_variables, get_task
from fuzzyevo.fuzzy.inference import infer
from fuzzyevo.fuzzy.language import parse_ruleset

STUDY = REPO / "studies" / "coordination"
WTA = STUDY / "wta"
#: a value in the middle of each term (time-till-collision over the collision
#: horizon, goal-arrival-time over the arrival horizon, runaway-strength)
COLLISION = {"NOW": 0.04, "REAL_SOON": 0.16, "SOON": 0.32, "LONG_TIME": 0.62, "DISTANT": 0.95}
ARRIVAL = {"NOW": 0.01, "FAR": 0.95}
PUSH = {"ZERO": 0.0, "LOW": 0.25, "MEDIUM": 0.52, "HIGH": 0.85}


@pytest.fixture(scope="module")
def worlds():
    return load_script(STUDY / "worlds.py", "coordination_worlds_under_test")


@pytest.mark.parametrize("hierarchy", ["ca-gs", "ca-gs-ra"])
def test_the_hierarchies_are_the_papers_fused_by_winner_take_all(hierarchy):
    wta = resolve_hierarchy(WTA / f"{hierarchy}.toml")
    paper = get_task(hierarchy).default_hierarchy()
    assert wta.fusion == "winner-take-all" and paper.fusion == "center-of-sums"
    assert [p.name for p in wta.primitives()] == [p.name for p in paper.primitives()]
    for mine, shipped in zip(wta.primitives(), paper.primitives(), strict=True):
        for dims in (2, 3):  # the shipped primitives, unchanged
            assert mine.ruleset(dims).rules == shipped.ruleset(dims).rules


def winner(hierarchy: str, dims: int, state: dict[str, float]) -> str:
    """The primitive with the largest DOA the hand-made composite gives in ``state``."""
    task = get_task(hierarchy)
    inputs, outputs = controller_variables(task, dims, "full")
    path = WTA / f"handmade-{hierarchy}-{dims}d.rules"
    ruleset = parse_ruleset(path.read_text(), path.name, inputs=inputs, outputs=outputs)
    full = {v.name: 0.5 for v in ruleset.inputs} | state
    doas = infer(ruleset, full).values
    best = max(doas, key=lambda name: doas[name])
    assert sorted(doas.values())[-2] < doas[best] - 0.05  # no near tie
    return best.removesuffix("-doa")


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("hierarchy", ["ca-gs", "ca-gs-ra"])
def test_the_hand_made_composite_is_the_stated_priority_order(hierarchy, dims):
    far = ARRIVAL["FAR"]
    for term, value in COLLISION.items():
        state = {"goal-arrival-time": far, "time-till-collision": value}
        if hierarchy == "ca-gs-ra":
            state["runaway-strength"] = PUSH["ZERO"]
        soon = term in ("NOW", "REAL_SOON", "SOON")
        assert winner(hierarchy, dims, state) == ("collision-avoidance" if soon else "goal-seek")
        if hierarchy == "ca-gs-ra":  # a push felt: RUNAWAY first unless a collision is soon
            for push in ("LOW", "MEDIUM", "HIGH"):
                pushed = state | {"runaway-strength": PUSH[push]}
                assert winner(hierarchy, dims, pushed) == (
                    "collision-avoidance" if soon else "runaway"
                )
    near = {"goal-arrival-time": ARRIVAL["NOW"]}
    if hierarchy == "ca-gs-ra":
        near["runaway-strength"] = PUSH["HIGH"]  # ignored near the goal
    for term, value in COLLISION.items():
        expected = "collision-avoidance" if term == "NOW" else "goal-seek"
        assert winner(hierarchy, dims, near | {"time-till-collision": value}) == expected


def test_the_candidates_are_round_ones_under_winner_take_all(worlds):
    first, *rest = worlds.WINNER_TAKE_ALL
    assert first.family == "paper" and first.fusion == "winner-take-all"
    assert [c.environments_of for c in rest] == [c.name for c in worlds.CANDIDATES]
    for mine, theirs in zip(rest, worlds.CANDIDATES, strict=True):
        assert mine.fusion == "winner-take-all" and mine.folder() == WTA
        same = {
            k: v for k, v in vars(mine).items() if k not in ("name", "environments_of", "fusion")
        }
        assert same == {k: v for k, v in vars(theirs).items() if k in same}
        assert "fusion winner-take-all" in mine.describe()
    assert worlds.CANDIDATES[0].folder() == STUDY  # rounds 1 and 2 unchanged
    assert worlds.WIDENED[0].folder() == STUDY / "always"
