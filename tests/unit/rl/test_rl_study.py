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
