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
    # constant 0 is best on folds 0 and 1, constant 1 on the others; fold 2 is testing
    scores = np.zeros((625, 40))  # the 5^4 constants of CA-GS-RA-AA
    scores[0, :8] = 100.0
    scores[1, 8:] = 90.0
    scores[0, 8:12] = 7.0
    scores[624, :] = -20.0  # every DOA FULL: the equal-DOA composite

    def fake(task_name, rulesets, tree):
        assert len(rulesets) in (1, 625)
        if len(rulesets) == 1:
            return np.full((1, 40), 55.0)
        return scores

    monkeypatch.setattr(study, "world_scores", fake)
    found = study.baselines("ca-gs-ra-ma", {0: (0, 1, 2), 5: (5, 6, 7)})
    terms = study.constant_terms(study.get_task("ca-gs-ra-ma"))
    assert found.best_terms[0] == terms[0] and found.best_constant[0] == 7.0
    assert found.best_terms[5] == terms[1] and found.best_constant[5] == 90.0
    assert found.handmade == {0: 55.0, 5: 55.0}
    assert found.equal == {0: -20.0, 5: -20.0}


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
