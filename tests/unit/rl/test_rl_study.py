"""Issue 24's study files hold to its plan (docs/rl-comparison/study-plan.md): the
learners join the GE part's experiment of each world, in that world; their settings are
the tuning's choice, read from the committed tuning database; their budgets are the
world's GE budget B, read from the committed GE part's database."""

import math
import sqlite3

import pytest
from repo import REPO, load_script

from fuzzyevo.experiment.grid import load_experiment

GE = REPO / "experiments" / "rl-study-ge.toml"
PPO = REPO / "experiments" / "rl-study-ppo.toml"
GE_DB = REPO / "docs" / "rl-comparison" / "study-runs" / "ge.db"
TUNING = REPO / "docs" / "rl-comparison" / "tuning-runs"
#: One PPO rollout at action repeat 4: 128 steps x 16 agents x 4.
ROLLOUT = 128 * 16 * 4


def ge_budgets() -> dict[str, float]:
    """Each GE experiment's mean agent-steps per run, training and validation (the
    generations' ``simulated_steps``): the plan's B."""
    with sqlite3.connect(GE_DB) as db:
        rows = db.execute(
            "SELECT e.name, AVG(s) FROM (SELECT r.experiment_id AS owner, "
            "SUM(g.simulated_steps) AS s FROM runs r JOIN generations g ON g.run_id = r.id "
            "WHERE r.status = 'done' GROUP BY r.id) JOIN experiments e ON e.id = owner "
            "GROUP BY e.name"
        ).fetchall()
    return dict(rows)


@pytest.fixture(scope="module")
def parts():
    ge = {part.name: part for part in load_experiment(str(GE)).parts()}
    ppo = {part.name: part for part in load_experiment(str(PPO)).parts()}
    return ge, ppo


def test_the_learners_join_each_worlds_ge_experiment_in_its_world(parts):
    ge, ppo = parts
    assert (
        set(ppo)
        == set(ge)
        == {f"rl-study-ge/{w}" for w in ("paper-2d", "paper-3d", "hazardous-2d")}
    )
    for name, part in ppo.items():
        runs = part.learner_runs
        assert not part.specs and len(runs) == 20
        (world,) = {s.world for s in ge[name].specs}
        assert {r.world for r in runs} == {world}
        assert {(r.task, r.dims) for r in runs} == {(s.task, s.dims) for s in ge[name].specs}
        for action in ("motor", "doa"):
            assert sorted(r.seed for r in runs if r.action == action) == list(range(10))


def test_the_budgets_are_the_ge_budget_in_ten_evaluations(parts):
    _, ppo = parts
    budgets = ge_budgets()
    for name, part in ppo.items():
        every = math.ceil(budgets[name] / 10 / ROLLOUT) * ROLLOUT
        for run in part.learner_runs:
            assert (run.rl.eval_every, run.rl.budget) == (every, 10 * every), name
            assert 0 <= run.rl.budget / budgets[name] - 1 < 0.01  # at most 1% above B


def test_the_settings_are_the_tunings_choice(parts):
    _, ppo = parts
    choice = load_script(REPO / "studies" / "rl" / "tuning_choice.py")
    found = choice.settings(
        str(TUNING / "ppo-without-models.db"), str(TUNING / "rl-tuning-ppo.toml")
    )
    for action in ("motor", "doa"):
        chosen = choice.choose(found["ppo", action])
        assert chosen is not None
        labels = {
            choice.label(r) for p in ppo.values() for r in p.learner_runs if r.action == action
        }
        assert labels == {chosen.block}, (action, labels, chosen.block)
        assert {r.rl.n_envs for p in ppo.values() for r in p.learner_runs} == {16}


SAC = REPO / "experiments" / "rl-study-sac.toml"
#: One SAC vector step at action repeat 4: 16 agents x 4 simulation steps.
SAC_STEP = 16 * 4
#: The plan's seeds for SAC: 10 in CA-GS-RA 2D `paper`, 5 elsewhere (item 5's rule).
SAC_SEEDS = {"rl-study-ge/paper-2d": 10, "rl-study-ge/paper-3d": 5, "rl-study-ge/hazardous-2d": 5}


@pytest.fixture(scope="module")
def sac_parts():
    return {part.name: part for part in load_experiment(str(SAC)).parts()}


def test_sac_joins_each_worlds_ge_experiment_with_the_plans_seeds(parts, sac_parts):
    ge, _ = parts
    assert set(sac_parts) == set(ge)
    for name, part in sac_parts.items():
        runs = part.learner_runs
        assert not part.specs and {r.algorithm for r in runs} == {"sac"}
        (world,) = {s.world for s in ge[name].specs}
        assert {r.world for r in runs} == {world}
        assert {(r.task, r.dims) for r in runs} == {(s.task, s.dims) for s in ge[name].specs}
        for action in ("motor", "doa"):
            seeds = sorted(r.seed for r in runs if r.action == action)
            assert seeds == list(range(SAC_SEEDS[name])), (name, action)


def test_sacs_budget_is_a_quarter_of_the_ge_budget_in_ten_evaluations(sac_parts):
    budgets = ge_budgets()
    for name, part in sac_parts.items():
        every = math.ceil(budgets[name] / 4 / 10 / SAC_STEP) * SAC_STEP
        for run in part.learner_runs:
            assert (run.rl.eval_every, run.rl.budget) == (every, 10 * every), name
            assert 0 <= run.rl.budget / (budgets[name] / 4) - 1 < 0.001


def test_sacs_settings_are_its_tunings_choice(sac_parts):
    choice = load_script(REPO / "studies" / "rl" / "tuning_choice.py")
    found = choice.settings(
        str(TUNING / "sac-without-models.db"), str(TUNING / "rl-tuning-sac.toml")
    )
    for action in ("motor", "doa"):
        chosen = choice.choose(found["sac", action])
        assert chosen is not None, f"the SAC tuning has not finished for {action}"
        labels = {
            choice.label(r)
            for p in sac_parts.values()
            for r in p.learner_runs
            if r.action == action
        }
        assert labels == {chosen.block}, (action, labels, chosen.block)
    assert {r.rl.n_envs for p in sac_parts.values() for r in p.learner_runs} == {16}
