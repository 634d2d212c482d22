"""The exploratory 3D winner-take-all study's rules (studies/multi-agent/
exploratory_wta.py, docs/multi-agent/exploratory-wta-3d.md), on made-up scores whose
verdicts are known: E1 against the seed's best constant, E2 over the levels, E3
against the monolithic controller, and the baselines' choice on the training and
validation folds, scored on the testing fold."""

from __future__ import annotations

import numpy as np
import pytest
from repo import REPO, load_script

N = 30


@pytest.fixture(scope="module")
def study():
    return load_script(
        REPO / "studies" / "multi-agent" / "exploratory_wta.py", "wta_study_under_test"
    )


def test_e1_tells_better_worse_equivalent_and_undecided(study):
    rng = np.random.default_rng(0)
    base = rng.uniform(40, 120, N)
    runs = {
        "up": base + 30 + rng.normal(0, 2, N),
        "down": base - 30 + rng.normal(0, 2, N),
        "same": base + rng.normal(0, 1, N),
        "wild": base + np.where(np.arange(N) % 2 == 0, 80.0, -80.0) + rng.normal(0, 1, N),
    }
    found = study.e1(runs, base)
    assert found == {"up": "better", "down": "worse", "same": "equivalent", "wild": "undecided"}


def test_e2_tells_a_level_that_matters_from_none_shown_and_inconclusive(study):
    rng = np.random.default_rng(1)
    base = rng.uniform(60, 140, N)
    close = {name: base + rng.normal(0, 1, N) for name in study.LEVELS}
    assert study.e2(close)[0] == "no difference shown"
    apart = dict(close) | {"small": base + 40 + rng.normal(0, 1, N)}
    verdict, p = study.e2(apart)
    assert verdict == "the level matters" and p < 0.05
    noisy = {name: base + rng.normal(0, 90, N) for name in study.LEVELS}
    assert study.e2(noisy)[0] == "inconclusive"


def test_e3_holds_only_for_levels_above_the_monolithic_controller(study):
    rng = np.random.default_rng(2)
    mono = rng.uniform(-40, 20, N)
    levels = {
        "full": mono + 100 + rng.normal(0, 5, N),
        "large": mono + rng.normal(0, 5, N),
        "medium": mono - 50,
        "small": mono + 60 + rng.normal(0, 5, N),
    }
    assert study.e3(levels, mono) == {"full": True, "large": False, "medium": False, "small": True}


def test_the_baselines_choose_on_training_and_validation_and_score_on_testing(study, monkeypatch):
    """Seed 0 trains on fold 0, validates on fold 1, tests on fold 2 (environments 0-3,
    4-7, 8-11). Constant 0 is best on training alone, constant 1 on validation alone,
    constant 2 on the two together; a tie on training and validation goes to the
    first. Each scores differently on the testing fold, so a choice on any other
    folds, or a score on any other fold, shows."""
    scores = np.zeros((625, 40))  # the 5^4 constants of CA-GS-RA-AA
    scores[0, 0:4], scores[0, 4:8] = 100.0, 0.0  # training only: mean 50
    scores[1, 0:4], scores[1, 4:8] = 0.0, 100.0  # validation only: mean 50
    scores[2, 0:8] = 60.0  # both: mean 60, the best
    scores[0:3, 8:12] = [[1.0], [2.0], [3.0]]
    scores[3, 20:28] = 70.0  # seed 5 (folds 5, 6, 7): constants 3 and 4 tie at 70
    scores[4, 20:28] = 70.0
    scores[3, 28:32], scores[4, 28:32] = 11.0, 12.0
    scores[624, :] = -20.0  # every DOA FULL: the equal-DOA composite

    def fake(task_name, rulesets, tree, dims=3, agents=4):
        assert dims == 3 and agents == 4  # the exploratory study is 3D, teams of 4
        assert len(rulesets) in (1, 625)
        if len(rulesets) == 1:
            return np.full((1, 40), 55.0)
        return scores

    monkeypatch.setattr(study, "world_scores", fake)
    found = study.baselines("ca-gs-ra-ma", {0: (0, 1, 2), 5: (5, 6, 7)})
    terms = study.constant_terms(study.get_task("ca-gs-ra-ma"))
    assert found.best_terms[0] == terms[2] and found.best_constant[0] == 3.0
    assert found.best_terms[5] == terms[3] and found.best_constant[5] == 11.0
    assert found.handmade == {0: 55.0, 5: 55.0}
    assert found.equal == {0: -20.0, 5: -20.0}


def test_e1_and_e3_correct_for_the_number_of_comparisons(study):
    """A configuration ahead in 8 of 10 pairs has a one-sided Wilcoxon p below 0.05
    on its own, but not after Holm's correction over five (E1) or four (E3)."""
    base = np.linspace(0.0, 90.0, 10)
    lead = base + np.array([5.5, 6.5, 7.5, 8.5, 9.5, 10.5, 11.5, 12.5, -2, -9])
    alone = study.wilcoxon_paired(lead, base, "greater").p
    assert 0.0125 < alone < 0.05  # below 0.05 alone, above it times four or five
    runs = {name: lead for name in study.EVOLVED}
    assert set(study.e1(runs, base).values()) != {"better"}
    assert study.e3({name: lead for name in study.LEVELS}, base) == dict.fromkeys(
        study.LEVELS, False
    )


def test_e2_needs_every_pair_equivalent(study):
    """Three levels the same and one 15 points off with a wide spread: the other
    pairs are equivalent, that one is not, and Friedman finds nothing: inconclusive."""
    rng = np.random.default_rng(3)
    base = rng.uniform(60, 140, N)
    levels = {name: base + rng.normal(0, 1, N) for name in study.LEVELS}
    levels["small"] = base + 15 + np.where(np.arange(N) % 2 == 0, 40.0, -40.0)
    verdict, p = study.e2(levels)
    assert p >= 0.05 and verdict == "inconclusive"


def test_the_committed_runs_csv_reads_as_the_database_does(study, tmp_path):
    """read_runs from a CSV of the runs table: task -> controller -> seed -> (BoR
    testing fitness, (training, validation, testing) folds), 3D rows only."""
    path = tmp_path / "runs.csv"
    path.write_text(
        "task,dims,controller,seed,train_fold,validation_fold,test_fold,bor_test\n"
        "ca-gs-ma,3,full,4,4,5,6,141.5\n"
        "ca-gs-ma,3,small,4,4,5,6,-12.25\n"
        "ca-gs-ma,2,full,4,4,5,6,99.0\n"
    )
    assert study.read_runs(path) == {
        "ca-gs-ma": {"full": {4: (141.5, (4, 5, 6))}, "small": {4: (-12.25, (4, 5, 6))}}
    }
