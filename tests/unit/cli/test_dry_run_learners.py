"""``fuzzyevo run --dry-run`` lists a file's learner runs as it lists its GE blocks:
a line per learner, action, task, dims, world and schedule, with its seeds, budget and
settings (before, a learner-only file printed its run count and nothing else)."""

from __future__ import annotations

import subprocess
import sys

from repo import REPO

from fuzzyevo.cli import main
from fuzzyevo.commands.runs import seed_list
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
        world = line.split("world: ")[1]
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
    assert seed_list([3, 1, 2]) == "1-3" and seed_list([0, 2, 3]) == "0, 2, 3"


def test_a_reader_that_leaves_early_gets_no_traceback():
    head = subprocess.run(
        f"{sys.executable} -m fuzzyevo run {SAC_TUNING} --dry-run | head -1",
        shell=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert head.stdout.startswith("rl-tuning-sac: 20 runs")
    assert "Traceback" not in head.stderr, head.stderr
