"""The RL baselines (issue 14): sb3's VecEnv over TaskVectorEnv, learner blocks in
experiment files, a tiny PPO run through the CLI, store and report (the CI run), a
run resumed after a kill equal to one never killed, and bad input."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from repo import REPO

from fuzzyevo.cli import main
from fuzzyevo.envs import TaskVectorEnv
from fuzzyevo.experiment.grid import parse_experiment
from fuzzyevo.experiment.runner import run_experiment
from fuzzyevo.rl.vec_env import TaskVecEnv
from fuzzyevo.store import Store, results_digest

TINY = """
name = "rl-tiny"
[[block]]
tasks = ["ca-gs-ra"]
dims = [2]
controllers = ["ppo"]
actions = ["motor", "doa"]
seeds = 1
[block.rl]
budget = 1024
eval_every = 512
n_envs = 8
[block.rl.ppo]
n_steps = 64
batch_size = 128
n_epochs = 1
"""


def test_adapter_is_the_vector_environment_in_sb3_terms():
    # a short step limit, so that episodes end by truncation as well as by collisions
    kwargs = {"world_params": {"max_steps": 150}}
    ours = TaskVecEnv(6, "ca-gs-ra", 2, fold=3, seed=11, **kwargs)
    reference = TaskVectorEnv(6, "ca-gs-ra", 2, **kwargs)
    observations = ours.reset()
    expected, info = reference.reset(seed=11, options={"fold": 3})
    np.testing.assert_array_equal(observations, expected)
    assert set(info["environment"]) <= {12, 13, 14, 15}  # fold 3's
    rng = np.random.default_rng(0)
    truncations = terminations = 0
    for _ in range(600):
        actions = rng.uniform(-1, 1, (6, 2))
        actions[:, 1] = 1.0  # full speed: some agents hit an obstacle
        ours.step_async(actions)
        obs, rewards, dones, infos = ours.step_wait()
        e_obs, e_rewards, term, trunc, e_info = reference.step(actions)
        np.testing.assert_array_equal(obs, e_obs)
        np.testing.assert_allclose(rewards, e_rewards.astype(np.float32))
        np.testing.assert_array_equal(dones, term | trunc)
        for i in range(6):
            if dones[i]:
                np.testing.assert_array_equal(
                    infos[i]["terminal_observation"], e_info["final_obs"][i]
                )
                assert infos[i]["TimeLimit.truncated"] == bool(trunc[i])
                assert infos[i]["episode"]["r"] == e_info["final_info"][i]["fitness"]
                truncations += int(trunc[i])
                terminations += int(term[i])
            else:
                assert infos[i] == {}
    assert truncations > 0 and terminations > 0
    assert len(ours.returns) == truncations + terminations


def test_the_adapter_takes_a_runs_split():
    """``split=`` with ``seed=``: the run's folds (seed 3 trains on fold 3), the same
    draws as naming the fold."""
    by_split = TaskVecEnv(6, "ca-gs-ra", 2, seed=3, split="train")
    by_fold = TaskVecEnv(6, "ca-gs-ra", 2, fold=3, seed=3)
    np.testing.assert_array_equal(by_split.reset(), by_fold.reset())
    assert {i["environment"] for i in by_split.reset_infos} <= {12, 13, 14, 15}
    tested = TaskVecEnv(6, "ca-gs-ra", 2, seed=3, split="test")
    tested.reset()
    assert {i["environment"] for i in tested.reset_infos} <= {20, 21, 22, 23}


def test_a_learner_on_eight_folds_trains_in_their_environments_only():
    from fuzzyevo.experiment.learners import RLParams, RLSpec
    from fuzzyevo.rl.learn import training_fold

    eight = RLSpec("ca-gs-ra", 2, "ppo", "motor", 3, RLParams(training_folds=8))
    assert training_fold(eight) == [0, 1, 2, 3, 6, 7, 8, 9]
    assert training_fold(RLSpec("ca-gs-ra", 2, "ppo", "motor", 3)) == 3
    env = TaskVecEnv(64, "ca-gs-ra", 2, fold=training_fold(eight), seed=5)
    env.reset()
    drawn = {info["environment"] for info in env.reset_infos}
    assert drawn <= set(range(40)) - set(range(16, 24)) and len(drawn) > 16  # not 4 or 5
    # the seed's fold alone, as a number or a one-fold list, draws what it always drew
    one = TaskVecEnv(8, "ca-gs-ra", 2, fold=3, seed=5)
    listed = TaskVecEnv(8, "ca-gs-ra", 2, fold=[3], seed=5)
    np.testing.assert_array_equal(one.reset(), listed.reset())
    assert one.reset_infos == listed.reset_infos


def _parameters(policy) -> list:
    return [p.detach().clone() for p in policy.parameters()]


@pytest.mark.slow
def test_learners_train_on_the_adapter():
    import torch
    from stable_baselines3 import PPO, SAC

    # a short world, so that 64 steps per environment finish episodes the learner sees
    env = TaskVecEnv(4, "ca-gs-ra", 2, fold=0, seed=0, action="doa", world_params={"max_steps": 20})
    ppo = PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=1, seed=0)
    before = _parameters(ppo.policy)
    ppo.learn(256)
    assert ppo.num_timesteps == 256
    # gradient steps moved the policy: the adapter's rewards and observations reached it
    assert any(not torch.equal(a, b) for a, b in zip(before, _parameters(ppo.policy)))
    # episodes finished through the adapter, with their fitness as the return sb3 logs
    assert len(env.returns) > 0 and all(np.isfinite(env.returns))
    logged = [info["r"] for info in ppo.ep_info_buffer]
    assert logged and logged == env.returns[-len(logged) :]
    env.returns.clear()
    sac = SAC("MlpPolicy", env, learning_starts=32, batch_size=32, seed=0)
    before = _parameters(sac.actor)
    sac.learn(128)
    assert sac.num_timesteps == 128
    assert any(not torch.equal(a, b) for a, b in zip(before, _parameters(sac.actor)))
    assert len(env.returns) > 0 and all(np.isfinite(env.returns))
    # the rewards the learner stored are the adapter's: summed per finished episode in
    # SAC's replay buffer (every transition since its reset), they are the returns
    buffer = sac.replay_buffer
    rewards, dones = buffer.rewards[: buffer.pos], buffer.dones[: buffer.pos]
    seen = []
    for column in range(rewards.shape[1]):
        total = 0.0
        for reward, done in zip(rewards[:, column], dones[:, column]):
            total += float(reward)
            if done:
                seen.append(total)
                total = 0.0
    assert sorted(seen) == pytest.approx(sorted(env.returns), rel=1e-4, abs=1e-3)
    assert np.any(ppo.rollout_buffer.rewards != 0)  # and PPO's last rollout had them too


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", ["ppo", "sac"])
def test_a_run_scores_its_untrained_policy_at_agent_step_0_first(algorithm):
    """The first point of every run's curve is the model it starts from, before any
    training, scored on the validation fold; the training that follows is the same as
    without it (the evaluation draws no random numbers)."""
    import torch
    from stable_baselines3.common.utils import set_random_seed

    from fuzzyevo import rl
    from fuzzyevo.experiment.learners import RLParams, RLSpec
    from fuzzyevo.rl import learn

    small = {
        "ppo": {"n_steps": 32, "batch_size": 64, "n_epochs": 1},
        "sac": {"learning_starts": 64},
    }
    params = RLParams(256, 128, 4, tuple(sorted(small[algorithm].items())))
    spec = RLSpec("ca-gs-ra", 2, algorithm, "doa", 3, params)
    outcome = learn.advance(0, spec, None)
    first, trained = outcome.records
    assert (first.evaluation, first.agent_steps, first.episodes) == (0, 0, 0)
    assert (trained.evaluation, trained.agent_steps) == (1, 128)
    assert outcome.state.evaluations == 1  # one interval done: the next job's seed
    seed = spec.piece_seed(0)
    set_random_seed(seed)
    env = TaskVecEnv(4, "ca-gs-ra", 2, fold=3, seed=seed, action="doa")
    untrained = learn._new_model(spec, env, seed)
    expected = rl.evaluate(untrained, "fuzzyevo/CaGsRa2D-DOA-v0", seed=3, split="validation")
    assert first.validation_per_env == expected.fitness
    assert first.validation == expected.mean
    assert first.validation_steps == sum(expected.steps) > 0  # counted, apart
    # and the interval trained from it as it would have without that evaluation
    from fuzzyevo.rl.evaluation import Evaluation

    nothing = Evaluation((0, 1, 2, 3), ("timeout",) * 4, (0.0,) * 4, (0,) * 4)
    monkey = pytest.MonkeyPatch()
    monkey.setattr(learn, "evaluate", lambda model, *args: nothing)
    try:
        quiet = learn.advance(0, spec, None)
    finally:
        monkey.undo()
    # (the zips differ in their timestamps: compare the weights)
    weights = [
        learn.load_model(spec, s.model).policy.state_dict() for s in (quiet.state, outcome.state)
    ]
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


def _write(tmp_path: Path, text: str, name: str = "rl.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.slow
def test_tiny_ppo_run_through_the_cli_the_store_and_the_report(tmp_path, capsys):
    """The CI run: an experiment file, ``fuzzyevo run``, the store, ``fuzzyevo report``."""
    experiment = _write(tmp_path, TINY)
    db = tmp_path / "results.db"
    assert main(["run", str(experiment), "--db", str(db), "--workers", "1", "--quiet"]) == 0
    assert "2 of 2 runs finished" in capsys.readouterr().out
    with sqlite3.connect(db) as connection:
        runs = connection.execute(
            "SELECT id, action, status, train_fold, validation_fold, test_fold, bor_test, "
            "bor_test_per_env, length(bor_model) FROM rl_runs ORDER BY id"
        ).fetchall()
        curve = connection.execute(
            "SELECT run_id, evaluation, agent_steps FROM rl_curves ORDER BY run_id, evaluation"
        ).fetchall()
        left = connection.execute("SELECT count(*) FROM rl_checkpoints").fetchone()[0]
    assert [r[1:6] for r in runs] == [("motor", "done", 0, 1, 2), ("doa", "done", 0, 1, 2)]
    assert all(r[8] > 1000 for r in runs) and left == 0
    for run_id, *_ in runs:
        points = [c for c in curve if c[0] == run_id]
        # the untrained policy first, at agent-step 0 (issue 24), then each interval's
        assert [p[1] for p in points] == [0, 1, 2] and [p[2] for p in points] == [0, 512, 1024]
    evaluation_steps_are_the_episodes_own(db)
    out = tmp_path / "report"
    assert main(["report", str(db), "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
    assert "## Reinforcement learning against GE" in report and "| PPO doa | 1 |" in report
    assert "| configuration | training | validation | testing | in all |" in report


def evaluation_steps_are_the_episodes_own(db: Path) -> None:
    """Each run's evaluation agent-steps (issue 24: every simulated step counted, each
    kind apart) are those of the episodes themselves, replayed here: the Best of Run's
    on the validation fold (its curve row's count) and on the testing fold."""
    from fuzzyevo.experiment.learners import RLSpec
    from fuzzyevo.rl.learn import _environments, evaluate, load_model
    from fuzzyevo.world.environments import fold_indices

    with sqlite3.connect(db) as connection:
        runs = connection.execute(
            "SELECT id, spec, bor_evaluation, bor_model, bor_test_steps FROM rl_runs"
        ).fetchall()
        counted = dict(
            ((run_id, evaluation), steps)
            for run_id, evaluation, steps in connection.execute(
                "SELECT run_id, evaluation, validation_steps FROM rl_curves"
            )
        )
    assert all(steps is not None and steps > 0 for steps in counted.values())
    for run_id, spec_text, bor_evaluation, model, test_steps in runs:
        spec = RLSpec.from_dict(json.loads(spec_text))
        environments = _environments(spec)
        _, validation, test = spec.folds
        chosen = load_model(spec, model)
        on_validation = evaluate(chosen, spec, environments, fold_indices(validation, 40))
        on_test = evaluate(chosen, spec, environments, fold_indices(test, 40))
        assert counted[(run_id, bor_evaluation)] == sum(on_validation.steps)
        assert test_steps == sum(on_test.steps) > 0


@pytest.mark.slow
def test_the_report_has_the_learner_section(tmp_path):
    text = TINY.replace(
        'name = "rl-tiny"', 'name = "rl-tiny"\n[ge]\npopulation = 6\ngenerations = 2'
    )
    text += (
        '\n[[block]]\ntasks = ["ca-gs-ra"]\ndims = [2]\ncontrollers = ["monolithic"]\nseeds = 1\n'
    )
    db = tmp_path / "results.db"
    assert main(["run", str(_write(tmp_path, text)), "--db", str(db), "--quiet"]) == 0
    assert main(["report", str(db), "--out", str(tmp_path / "report")]) == 0
    report = (tmp_path / "report" / "report.md").read_text()
    assert "## Reinforcement learning against GE" in report
    assert "| PPO motor | 1 |" in report and "| GE monolithic | 1 |" in report
    # by kind: the training budget, then its evaluations' episodes apart
    (row,) = [line for line in report.splitlines() if line.startswith("| PPO motor | 1,024 | ")]
    training, validation, testing, whole = (
        float(cell.replace(",", "")) for cell in row.strip("|").split("|")[1:]
    )
    assert validation > 0 and testing > 0 and whole == training + validation + testing
    # GE's training and validation apart too; its testing episodes are not counted
    (row,) = [
        line
        for line in report.splitlines()
        if line.startswith("| GE monolithic | ") and "not counted" in line
    ]
    cells = [cell.strip() for cell in row.strip("|").split("|")[1:]]
    assert cells[2] == "not counted"
    training, validation, whole = (float(cells[i].replace(",", "")) for i in (0, 1, 3))
    assert training > 0 and validation > 0 and whole == training + validation
    assert (tmp_path / "report" / "figures" / "rl_learning_ca-gs-ra_2d_paper.png").exists()


def _kill_after_the_first_checkpoint(monkeypatch):
    """Make the store's second checkpoint write a kill; returns the real writer."""
    original = Store.save_progress
    calls = []

    def killed(self, *args, **kwargs):
        if calls:
            raise KeyboardInterrupt
        calls.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Store, "save_progress", killed)
    return original


@pytest.mark.slow
def test_a_killed_run_resumes_to_the_run_never_killed(tmp_path, monkeypatch):
    experiment = parse_experiment(TINY.replace('actions = ["motor", "doa"]', 'actions = ["doa"]'))
    whole = tmp_path / "whole.db"
    run_experiment(experiment, str(whole), workers=1)
    original = _kill_after_the_first_checkpoint(monkeypatch)
    parts = tmp_path / "parts.db"
    assert run_experiment(experiment, str(parts), workers=1).interrupted
    with sqlite3.connect(parts) as connection:
        # the first job's checkpoint holds the untrained policy's point and the first
        # interval's
        assert connection.execute("SELECT count(*) FROM rl_curves").fetchone()[0] == 2
        assert connection.execute("SELECT count(*) FROM rl_checkpoints").fetchone()[0] == 1
    monkeypatch.setattr(Store, "save_progress", original)
    assert run_experiment(experiment, str(parts), workers=1).finished_now == 1
    # every interval starts from a checkpoint and its own seed, killed or not: the
    # curves and the Best of Run are the same to the bit
    assert results_digest(parts) == results_digest(whole)
    assert "rl_curves" in results_digest(whole)


@pytest.mark.slow
def test_a_run_with_action_repeat_counts_simulation_steps_and_resumes_to_the_bit(
    tmp_path, monkeypatch
):
    """Each action holds 4 simulation steps; the curve's agent-steps count simulation
    steps (so about 4 times sb3's decisions), the spec's key changes, and a killed run
    resumes to the run never killed."""
    from fuzzyevo.experiment.learners import RLParams, RLSpec
    from fuzzyevo.rl import learn

    small = (("batch_size", 64), ("n_epochs", 1), ("n_steps", 32))
    spec = RLSpec("ca-gs-ra", 2, "ppo", "doa", 3, RLParams(1024, 512, 4, small, action_repeat=4))
    assert spec.key() != RLSpec("ca-gs-ra", 2, "ppo", "doa", 3, RLParams(1024, 512, 4, small)).key()
    first = learn.advance(0, spec, None)
    trained = first.records[-1]
    # 512 steps are 128 decisions, one rollout of 4 agents x 32: at most 512 steps
    # (fewer where an episode ended within an action), far more than 128
    assert 128 < trained.agent_steps <= 512
    assert trained.agent_steps == first.state.agent_steps
    experiment = parse_experiment(
        TINY.replace('actions = ["motor", "doa"]', 'actions = ["doa"]')
        .replace("n_envs = 8", "n_envs = 8\naction_repeat = 4")
        .replace("n_steps = 64", "n_steps = 16")  # rollouts of 128 decisions: 2 intervals
    )
    whole = tmp_path / "whole.db"
    run_experiment(experiment, str(whole), workers=1)
    original = _kill_after_the_first_checkpoint(monkeypatch)
    parts = tmp_path / "parts.db"
    assert run_experiment(experiment, str(parts), workers=1).interrupted
    monkeypatch.setattr(Store, "save_progress", original)
    assert run_experiment(experiment, str(parts), workers=1).finished_now == 1
    assert results_digest(parts) == results_digest(whole)


@pytest.mark.parametrize(
    ("change", "where", "says"),
    [
        (('controllers = ["ppo"]', 'controllers = ["dqn"]'), "block[0].controllers", "'dqn'"),
        (
            ('controllers = ["ppo"]', 'controllers = ["ppo", "full"]'),
            "block[0].controllers",
            "learner",
        ),
        (('actions = ["motor", "doa"]', 'actions = ["pixels"]'), "block[0].actions", "'pixels'"),
        (("budget = 1024", "budget = 0"), "block[0].rl.budget", ">= 1"),
        (("budget = 1024", "budget = -5"), "block[0].rl.budget", ">= 1"),
        (("eval_every = 512", "eval_every = 1.5"), "block[0].rl.eval_every", "whole"),
        (("n_envs = 8", "n_envs = 8\naction_repeat = 0"), "block[0].rl.action_repeat", ">= 1"),
        (("n_envs = 8", "n_envs = 8\naction_repet = 4"), "block[0].rl", "'action_repet'"),
        (("n_steps = 64", "n_step = 64"), "block[0].rl.ppo", "'n_step'"),
        (
            ("n_epochs = 1", 'setting = "sb3-default"'),
            "block[0].rl.ppo.setting",
            "unknown setting 'sb3-default' (did you mean 'sb3-defaults'?)",
        ),
        (("[block.rl]", "ge = { population = 5 }\n[block.rl]"), "block[0].ge", "GE blocks"),
        (("n_envs = 8", "n_envs = 8\ntraining_folds = 3"), "block[0].rl", "1 or 8, not 3"),
        (("n_envs = 8", 'n_envs = 8\ntraining_folds = "8"'), "block[0].rl", "1 or 8, not '8'"),
    ],
)
def test_bad_learner_blocks_are_one_line_naming_the_file_and_key(
    tmp_path, capsys, change, where, says
):
    old, new = change
    assert old in TINY
    path = _write(tmp_path, TINY.replace(old, new), "bad.toml")
    assert main(["run", str(path), "--db", str(tmp_path / "x.db"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert str(path) in err and where in err and says in err, err
    assert not (tmp_path / "x.db").exists()


def test_a_named_setting_gives_sb3s_defaults_under_the_tables_own_keys():
    experiment = parse_experiment(TINY.replace("n_epochs = 1", 'setting = "sb3-defaults"'))
    hyperparameters = dict(experiment.learner_runs[0].rl.hyperparameters)
    assert hyperparameters["n_epochs"] == 10 and hyperparameters["gae_lambda"] == 0.95  # sb3's
    assert hyperparameters["n_steps"] == 64 and hyperparameters["batch_size"] == 128  # the table's


def test_rl_keys_in_a_ge_block_are_refused(tmp_path, capsys):
    text = TINY.replace('controllers = ["ppo"]', 'controllers = ["full"]')
    path = _write(tmp_path, text, "bad.toml")
    assert main(["run", str(path), "--db", str(tmp_path / "x.db")]) == 2
    err = capsys.readouterr().err
    assert "block[0]." in err and "learner blocks" in err


# ------------------------------------------------------------ docs/rl-comparison

DOCS = REPO / "docs" / "rl-comparison" / "README.md"


def _doc_commands() -> list[str]:
    import re

    text = DOCS.read_text(encoding="utf-8")
    lines = []
    for body in re.findall(r"^```sh\n(.*?)^```", text, re.MULTILINE | re.DOTALL):
        lines += [line.strip() for line in body.splitlines() if line.strip()]
    return lines


def tiny_variant(text: str) -> str:
    """experiments/rl.toml with every budget cut to a few hundred agent-steps."""
    import re

    for pattern, value in (
        (r"budget = \d+", "budget = 1024"),
        (r"eval_every = \d+", "eval_every = 512"),
        (r"n_envs = \d+", "n_envs = 8"),
        (r"seeds = \d+", "seeds = 1"),
        (r"population = \d+", "population = 6"),
        (r"generations = \d+", "generations = 2"),
    ):
        text, count = re.subn(pattern, value, text)
        assert count, pattern
    return text


@pytest.mark.slow
def test_the_comparison_commands_run(tmp_path, monkeypatch, capsys):
    """Every command of docs/rl-comparison/README.md, on a tiny variant of the study."""
    from fuzzyevo.rl import throughput

    commands = _doc_commands()
    assert commands, "the README gives its commands in sh blocks"
    (tmp_path / "experiments").mkdir()
    study = (REPO / "experiments" / "rl.toml").read_text(encoding="utf-8")
    (tmp_path / "experiments" / "rl.toml").write_text(tiny_variant(study), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    for command in commands:
        words = command.split()
        if words[:2] == ["fuzzyevo", "run"]:
            assert words[2:] == [
                "experiments/rl.toml",
                "--db",
                "results/rl/results.db",
                "--workers",
                "1",
            ]
            assert main([*words[1:], "--quiet"]) == 0
        elif words[:2] == ["fuzzyevo", "report"]:
            assert main(words[1:]) == 0
            report = (tmp_path / words[-1] / "report.md").read_text()
            assert "| SAC doa | 1 |" in report and "| GE small | 1 |" in report
        elif words[:3] == ["python", "-m", "fuzzyevo.rl.throughput"]:
            assert throughput.main([*words[3:-1], "0.2"]) == 0 and words[-2] == "--seconds"
            assert "SAC learning" in capsys.readouterr().out
        else:
            raise AssertionError(f"no test runs {command!r}")
    # the installation the README names is the CI's
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8")
    assert "pip install torch==2.13.0" in ci and '".[test,rl]"' in ci


def test_learners_join_the_ge_runs_experiment_and_report_as_one_world(tmp_path):
    """Issue 24's study: the GE part runs first; the learners' file stores its runs in
    the GE part's experiment, so that one world holds both, and the GE runs are left
    as they were."""
    ge = (
        'name = "study"\n[ge]\npopulation = 6\ngenerations = 2\n[[block]]\n'
        'experiment = "study/paper-2d"\ntasks = ["ca-gs-ra"]\ndims = [2]\n'
        'controllers = ["monolithic"]\nseeds = 1\n'
    )
    learner = (
        TINY.replace('name = "rl-tiny"', 'name = "study-ppo"')
        .replace("seeds = 1", 'seeds = 1\nexperiment = "study/paper-2d"')
        .replace('actions = ["motor", "doa"]', 'actions = ["motor"]')
    )
    db = tmp_path / "study.db"
    ge_file, learner_file = tmp_path / "ge.toml", tmp_path / "ppo.toml"
    ge_file.write_text(ge)
    learner_file.write_text(learner)
    assert main(["run", str(ge_file), "--db", str(db), "--quiet"]) == 0
    with sqlite3.connect(db) as connection:
        before = connection.execute("SELECT * FROM runs ORDER BY id").fetchall()
    assert main(["run", str(learner_file), "--db", str(db), "--quiet"]) == 0
    with sqlite3.connect(db) as connection:
        assert connection.execute("SELECT * FROM runs ORDER BY id").fetchall() == before
        names = connection.execute("SELECT name FROM experiments").fetchall()
        owners = connection.execute(
            "SELECT DISTINCT experiment_id FROM runs UNION SELECT experiment_id FROM rl_runs"
        ).fetchall()
    assert names == [("study/paper-2d",)] and len(owners) == 1
    out = tmp_path / "report"
    assert main(["report", str(db), "--worlds", "study/*", "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert "| GE monolithic | PPO motor | ca-gs-ra 2D paper |" in text
