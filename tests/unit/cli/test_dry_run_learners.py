"""``fuzzyevo run --dry-run`` lists a file's learner runs as it lists its GE blocks:
a line per learner, action, task, dims, world and schedule, with its seeds, budget and
settings (before, a learner-only file printed its run count and nothing else)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from repo import REPO

from fuzzyevo.cli import main
from fuzzyevo.commands.plans import seed_list
from fuzzyevo.experiment.grid import load_experiment
from fuzzyevo.world.presets import preset_name

PPO = REPO / "experiments" / "rl-study-ppo.toml"
SAC_TUNING = REPO / "docs" / "rl-comparison" / "tuning-runs" / "rl-tuning-sac.toml"


def test_every_learner_run_is_on_one_line_with_its_schedule(capsys):
    assert main(["run", str(PPO), "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    runs = [r for part in load_experiment(str(PPO)).parts() for r in part.learner_runs]
    lines = [line for line in out if line.startswith("  ppo on ")]
    assert len(lines) == 6  # 3 worlds x 2 actions
    counted = 0
    for line in lines:
        action = line.split(" on ")[1].split(":")[0]
        dims = int(line.split("(ca-gs-ra ")[1][0])
        world = line.split("world: ")[1].split(";")[0]
        mine = [
            r for r in runs if (r.action, r.dims, preset_name(r.world)) == (action, dims, world)
        ]
        assert mine, line
        rl = mine[0].rl
        assert f"{len(mine)} runs (ca-gs-ra {dims}D, seeds 0-9)" in line
        assert f"budget {rl.budget:,} agent-steps in {rl.evaluations} evaluations" in line
        assert f"action repeat {rl.action_repeat}; gamma " in line
        counted += len(mine)
    assert counted == len(runs) == 60


def test_a_named_setting_is_named_and_scattered_seeds_are_listed(capsys):
    assert main(["run", str(SAC_TUNING), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert out.count("  sac on ") == 10
    assert out.count("setting sb3-defaults") == 2
    assert out.count("seeds 100, 101)") == 10
    assert out.count("; the standard environments, folds of 4") == 10
    assert seed_list([3, 1, 2]) == "1-3" and seed_list([0, 2, 3]) == "0, 2, 3"


@pytest.mark.parametrize("unbuffered", [True, False])
def test_a_reader_that_leaves_early_gets_no_traceback(unbuffered):
    """The reader closes the pipe before the CLI writes (it is still importing), so
    the write, or the flush of buffered output, meets a closed pipe."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = "1"
    command = [sys.executable, "-m", "fuzzyevo", "run", str(SAC_TUNING), "--dry-run"]
    child = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True
    )
    assert child.stdout is not None and child.stderr is not None
    child.stdout.close()
    err = child.stderr.read()
    assert child.wait(timeout=120) == 1, err
    assert "Traceback" not in err and "Exception ignored" not in err, err


def test_learner_runs_on_other_environments_or_folds_get_lines_of_their_own(tmp_path, capsys):
    block = """
[[block]]
name = "{name}"
tasks = ["ca-gs-ra"]
dims = [2]
controllers = ["ppo"]
actions = ["motor"]
seeds = 3
{where}
[block.rl]
budget = 4096
eval_every = 2048
{rl}
"""
    text = 'name = "plans"\n' + "".join(
        block.format(name=n, where=w, rl=r)
        for n, w, r in (
            ("standard", "", ""),
            ("resampled", 'generator = { name = "resampled", seed = 1 }', ""),
            ("eight", "", "training_folds = 8"),
        )
    )
    path = tmp_path / "plans.toml"
    path.write_text(text)
    assert main(["run", str(path), "--dry-run"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "ppo on motor" in line]
    assert len(lines) == 3 and all("seeds 0-2)" in line for line in lines), lines
    assert sum("training on 8 folds" in line for line in lines) == 1
    assert len({line.split("; ")[-1] for line in lines}) == 2  # two sources of environments
