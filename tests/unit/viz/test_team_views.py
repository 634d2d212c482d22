"""Teams drawn (issue 23 item 5): simulate --why, --plot, --animate and view --html show
every agent of a team world in one panel, the agents that met and the near misses
marked, and the time moving every agent; an agent at its goal leaves the picture."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fuzzyevo.behaviors.evaluation import run_simulation
from fuzzyevo.cli import main
from fuzzyevo.viz.scenes import episodes_of, scenes
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.step import AGENT_COLLISION, GOAL

TEAM = WorldParams(agents=4)
WORLDS = [0, 1, 2, 3]  # ca-gs-ma 2D: in world 0 agents 2 and 3 meet, the rest arrive


@pytest.fixture(scope="module")
def team_report():
    return run_simulation("ca-gs-ma", 2, "hierarchy", None, WORLDS, TEAM, why=True)


def test_one_scene_per_team_world_holds_its_agents(team_report):
    r = team_report.result
    found = scenes(r.trajectories, r.steps, r.outcome, [f"env {i}" for i in WORLDS], TEAM)
    assert [list(s.agents) for s in found] == [list(range(t * 4, t * 4 + 4)) for t in range(4)]
    assert all(m.team == t for t, s in enumerate(found) for m in s.near)
    with pytest.raises(Exception, match="not 3 teams of 4"):
        scenes(r.trajectories, r.steps, r.outcome, ["a", "b", "c"], TEAM)


def test_the_page_draws_every_agent_and_moves_them_all(team_report):
    pytest.importorskip("plotly")
    from fuzzyevo.viz.html import build_figure

    episodes = episodes_of(team_report)
    assert [len(e.agents) for e in episodes] == [4] * 4
    figure = build_figure(episodes, doa_shares=team_report.recording.shares,
                          behaviors=team_report.recording.primitives)  # fmt: skip

    def of(role: str, k: int) -> list:
        return [t for t in figure.data if t.meta["role"] == role and t.meta["episode"] == k]

    r = team_report.result
    for k, episode in enumerate(episodes):
        paths = of("path", k)
        assert len(paths) == len(of("marker", k)) == len(of("goal", k)) == 4
        for agent, path in zip(episode.agents, paths, strict=True):
            assert len(path.x) == int(r.steps[agent.row]) + 1
        # the obstacles once per world, not once per agent
        assert len(of("obstacle", k)) == len(episode.geometry["obstacles"]) > 0
        met = np.sum(r.outcome[k * 4 : k * 4 + 4] == AGENT_COLLISION)
        assert len(of("meeting", k)) == (1 if met else 0)
        if met:
            assert len(of("meeting", k)[0].x) == met
    assert np.sum(r.outcome[:4] == AGENT_COLLISION) == 2  # the check above saw a meeting
    # every frame moves all 16 markers (then the 4 cursors); after its goal an agent's
    # marker is empty
    assert all(len(frame.data) == 16 + 4 for frame in figure.frames)
    last = figure.frames[-1]
    for a, trace in enumerate(last.data[:16]):
        gone = r.outcome[a] == GOAL and int(last.name) > int(r.steps[a])
        assert (len(trace["x"]) == 0) == gone
    assert any(r.outcome[a] == GOAL for a in range(16))
    menu = figure.layout.updatemenus[0].buttons
    assert menu[1].label.startswith("env 1: 4/4 at goal")


def test_why_in_json_explains_each_agent_that_did_not_arrive(capsys):
    args = ["simulate", "ca-gs-ma", "--agents", "4", "--envs", "0", "--why", "--json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    (world,) = data["teams"]
    assert "near_misses" in world
    for agent in world["agents"]:
        assert ("why" in agent) == (agent["outcome"] != "goal")
    met = [a for a in world["agents"] if a["outcome"] == "agent-collision"]
    assert len(met) == 2
    assert all(a["why"]["last_steps"][-1]["step"] == a["steps"] - 1 for a in met)
    assert main(args[:-1]) == 0
    out = capsys.readouterr().out
    assert "each agent that did not reach the goal" in out and "near misses" in out
    rows = [line.split() for line in out.splitlines() if "agent-collision" in line.split()[2:3]]
    assert [row[1] for row in rows] == [str(a["agent"]) for a in met]


@pytest.mark.slow  # matplotlib figures of whole recordings: about 10 s
@pytest.mark.parametrize("dims", [2, 3])
def test_simulate_plots_and_animates_a_team(tmp_path, capsys, dims):
    png, gif = tmp_path / "team.png", tmp_path / "team.gif"
    args = ["simulate", "crossing", "--dims", str(dims), "--agents", "8", "--envs", "0-1"]
    assert main([*args, "--plot", str(png), "--animate", str(gif)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG" and gif.read_bytes()[:4] == b"GIF8"
    assert "teams of 8 agents" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["team.gif", "team.png"]


@pytest.mark.slow  # a tiny team grid, its replays and its report: about 30 s
def test_a_team_experiment_is_reported_with_its_team_worlds_drawn(tmp_path, capsys):
    """The report replays a team run's best ruleset in whole team worlds (failing ones
    first, a team never split), one panel per team world."""
    experiment = tmp_path / "team.toml"
    experiment.write_text(
        'name = "team-tiny"\n[ge]\npopulation = 6\ngenerations = 2\n'
        '[[block]]\ntasks = ["crossing"]\ndims = [2]\ncontrollers = ["full"]\nseeds = 1\n'
    )
    db = tmp_path / "t.db"
    assert main(["run", str(experiment), "--db", str(db), "--quiet"]) == 0
    out = tmp_path / "report"
    assert main(["report", str(db), "--out", str(out), "--replay"]) == 0
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert "why_01.png" in figures
    assert any(n.startswith("trajectories_") and n.endswith(".png") for n in figures)
    text = (out / "report.md").read_text()
    assert "crossing" in text
