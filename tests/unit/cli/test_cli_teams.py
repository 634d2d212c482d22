"""The multi-agent tasks from the command line (issue 23): a team table, ORCA, a
heterogeneous team (--rules once per role), and bad input that gets one line and exit
2 (a team size out of range, a multi-agent task with --agents 1, --agents for a
single-agent task, an environment file whose agent starts overlap; several --rules
for one agent, more than the team's agents, or for ORCA)."""

from __future__ import annotations

import json

import pytest
from repo import REPO

from fuzzyevo.cli import main


def one_error_line(capsys, args: list[str]) -> str:
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err.strip()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["simulate", "crossing", "--agents", "1"], "2 to 16 agents, not 1"),
        (["simulate", "ca-gs-ma", "--agents", "17"], "2 to 16 agents, not 17"),
        (["simulate", "ca-gs", "--agents", "4"], "the ca-gs task is a single-agent task"),
        (
            ["evolve", "crossing", "--controller", "full", "--agents", "0"],
            "2 to 16 agents, not 0",
        ),
        (["environments", "ca-gs", "--agents", "2"], "single-agent task"),
        (["simulate", "crossing", "--controller", "orca", "--dims", "3"], "ORCA is 2D"),
        # view runs what simulate runs, and says it is view
        (
            ["view", "crossing", "--agents", "17", "--html", "v.html"],
            "fuzzyevo view: error: --agents",
        ),
    ],
)
def test_bad_team_arguments_are_one_line(capsys, args, says):
    assert says in one_error_line(capsys, args)


def test_an_environment_file_whose_starts_overlap_is_refused(capsys, tmp_path):
    made = tmp_path / "teams.json"
    assert main(["environments", "crossing", "--agents", "3", "--out", str(made)]) == 0
    capsys.readouterr()
    data = json.loads(made.read_text())
    first = data["environments"][0]["start"]
    data["environments"][1]["start"] = [first[0] + 0.5, first[1]]
    bad = tmp_path / "overlap.json"
    bad.write_text(json.dumps(data))
    line = one_error_line(
        capsys, ["simulate", "crossing", "--agents", "3", "--environments", str(bad)]
    )
    assert "overlap.json: environments[1]: its agent starts overlapping" in line


def test_simulate_a_team_prints_per_team_results_and_json(capsys):
    assert main(["simulate", "crossing", "--dims", "2", "--agents", "8"]) == 0
    table = capsys.readouterr().out
    assert "teams of 8 agents" in table and "mean team fitness" in table
    assert len([line for line in table.splitlines() if line[:4].strip().isdigit()]) == 40
    assert main(["simulate", "ca-gs-ma", "--agents", "4", "--envs", "0-1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["agents"] == 4 and len(report["teams"]) == 2
    team = report["teams"][0]
    assert len(team["agents"]) == 4
    assert team["goal"] + team["collision"] + team["agent_collision"] + team["timeout"] == 4
    assert team["makespan"] == max(a["steps"] for a in team["agents"])


@pytest.mark.slow
def test_orca_drives_the_documented_team(capsys):
    assert main(["simulate", "ca-gs-ma", "--controller", "orca"]) == 0
    assert "orca controller, teams of 4 agents" in capsys.readouterr().out


def test_a_file_of_team_worlds_keeps_its_team_size(capsys, tmp_path):
    made = tmp_path / "threes.json"
    assert main(["environments", "crossing", "--agents", "3", "--out", str(made)]) == 0
    capsys.readouterr()
    assert json.loads(made.read_text())["generator"]["agents"] == 3
    line = one_error_line(
        capsys, ["simulate", "crossing", "--agents", "4", "--environments", str(made)]
    )
    assert line.endswith(f"--agents 4: {made} holds teams of 3 agents")
    assert main(["simulate", "crossing", "--environments", str(made), "--envs", "0"]) == 0
    assert "teams of 3 agents" in capsys.readouterr().out  # the file's size, not the task's


# ------------------------------------------------------------ heterogeneous teams

#: GS-AA composites for the crossing task: the example (it reads the agent sensors)
#: and one that only seeks the goal.
AWARE = REPO / "src" / "fuzzyevo" / "behaviors" / "data" / "examples" / "gs-aa-2d.rules"
BLIND = (
    "IF goal-arrival-time IS NOT NOW THEN goal-seek-doa IS FULL AND agent-avoidance-doa IS ZERO\n"
)


def simulate_json(capsys, args: list[str]) -> dict:
    assert main(["simulate", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def agents_fitness(report: dict) -> list[float]:
    return [a["fitness"] for team in report["teams"] for a in team["agents"]]


def test_a_heterogeneous_team_from_the_command_line(capsys, tmp_path):
    """--rules once per role: member m runs the (m mod R)-th, named in the JSON and the
    table; one --rules is the homogeneous run it was (no roles in its JSON), and R
    equal files are that run to the bit."""
    blind = tmp_path / "blind.rules"
    blind.write_text(BLIND)
    common = ["crossing", "--agents", "3", "--envs", "0-3"]
    one = simulate_json(capsys, [*common, "--rules", str(AWARE)])
    assert "roles" not in one and all("role" not in a for a in one["teams"][0]["agents"])
    twice = simulate_json(capsys, [*common, "--rules", str(AWARE), "--rules", str(AWARE)])
    assert agents_fitness(twice) == agents_fitness(one)  # the bits: JSON floats round-trip
    mixed = simulate_json(capsys, [*common, "--rules", str(AWARE), "--rules", str(blind)])
    assert mixed["roles"] == [str(AWARE), str(blind)]
    assert [a["role"] for a in mixed["teams"][0]["agents"]] == [0, 1, 0]
    assert agents_fitness(mixed) != agents_fitness(one)
    assert main(["simulate", *common, "--rules", str(AWARE), "--rules", str(blind)]) == 0
    table = capsys.readouterr().out
    assert f"member m runs role m mod 2 (0: {AWARE}, 1: {blind})" in table.splitlines()[0]
    # recorded (why), the same team: Controller.record_roles
    why = simulate_json(capsys, [*common, "--rules", str(AWARE), "--rules", str(blind), "--why"])
    assert agents_fitness(why) == agents_fitness(mixed) and why["roles"] == mixed["roles"]
    assert all("near_misses" in team for team in why["teams"])


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["ca-gs", "--rules", "{ca}", "--rules", "{ca}"], "the ca-gs task is a single-agent task"),
        (
            ["crossing", "--agents", "2", *["--rules", "{aware}"] * 3],
            "--rules: 3 rulesets for teams of 2 agents",
        ),
        (
            ["crossing", "--controller", "orca", "--rules", "{aware}", "--rules", "{aware}"],
            "--rules: ORCA takes no ruleset",
        ),
    ],
)
def test_bad_roles_are_one_line_and_write_nothing(capsys, tmp_path, args, says):
    ca = REPO / "src" / "fuzzyevo" / "behaviors" / "data" / "examples" / "ca-gs-2d.rules"
    args = [a.format(ca=ca, aware=AWARE) for a in args]
    plot = tmp_path / "why.png"
    assert says in one_error_line(capsys, ["simulate", *args, "--json", "--plot", str(plot)])
    assert list(tmp_path.iterdir()) == []
