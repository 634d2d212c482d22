"""Errors that point at the mistake (issue 25): each is one line on stderr with exit
status 2 and nothing written, names the file and line or the argument or key,
suggests the nearest valid name, and names the likely cause where it is known (a
monolithic ruleset under --controller hierarchy, a 2D ruleset under --dims 3).

Every case fails before the simulator runs, so none compiles a kernel."""

from pathlib import Path

import pytest

from fuzzyevo.cli import main

PRIMITIVES = Path(__file__).parents[3] / "src/fuzzyevo/behaviors/data/primitives"
EXAMPLES = Path(__file__).parents[3] / "src/fuzzyevo/behaviors/data/examples"

# A monolithic ruleset: it reads the sensors and gives the motor commands itself.
MONOLITHIC = (
    "IF goal-dir IS LEFT THEN steer-dir IS LEFT\n"
    "IF goal-dir IS RIGHT THEN steer-dir IS RIGHT AND steer-speed IS FASTER\n"
)
FILES = {
    "mono.rules": MONOLITHIC,
    "gs2d.rules": (PRIMITIVES / "goal-seek-2d.rules").read_text(),
    "gs3d.rules": (PRIMITIVES / "goal-seek-3d.rules").read_text(),
    "composite.rules": (EXAMPLES / "ca-gs-2d.rules").read_text(),
    "term.rules": "IF goal-dir IS LEFTT THEN steer-dir IS LEFT\n",
    "var.rules": "IF time-till-colision IS NOW THEN goal-seek-doa IS ZERO\n",
}


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A folder with the files above, the current directory (so that messages name
    the files as given)."""
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def error_line(capsys, args: list[str], written: Path | None = None) -> str:
    """The one line ``fuzzyevo ARGS`` prints, after checking that it fails as a user
    error should: status 2, nothing on stdout, one line, no traceback, nothing written."""
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out, err)
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, lines
    if written is not None:
        assert not written.exists()
    return lines[0]


@pytest.mark.parametrize(
    ("args", "line"),
    [
        # the first case: a monolithic ruleset under the default controller
        (
            "simulate ca-gs --rules mono.rules",
            "mono.rules:1:26: unknown variable 'steer-dir': a monolithic ruleset? "
            "use --controller monolithic",
        ),
        (
            "plot-rules mono.rules --task ca-gs --out p.png",
            "mono.rules:1:26: unknown variable 'steer-dir': a monolithic ruleset? "
            "use --controller monolithic",
        ),
        (
            "simulate ca-gs --controller monolithic --rules composite.rules",
            "composite.rules:3:36: unknown variable 'collision-avoidance-doa': a composite "
            "of the hierarchy? use --controller hierarchy",
        ),
        # the second case: a 2D ruleset under --dims 3, and the other way round
        (
            "simulate ca-gs --dims 3 --controller monolithic --rules mono.rules",
            "mono.rules:1:4: unknown variable 'goal-dir': a 2D ruleset under --dims 3? "
            "use --dims 2, or the 3D variables goal-dir-theta, goal-dir-phi",
        ),
        (
            "simulate goalseek --controller primitive --dims 3 --rules gs2d.rules",
            "gs2d.rules:2:4: unknown variable 'goal-dir': a 2D ruleset under --dims 3? "
            "use --dims 2, or the 3D variables goal-dir-theta, goal-dir-phi",
        ),
        (
            "simulate goalseek --controller primitive --rules gs3d.rules",
            "gs3d.rules:2:4: unknown variable 'goal-dir-theta': a 3D ruleset under --dims 2? "
            "use --dims 3, or the 2D variable goal-dir",
        ),
        (
            "simulate ca-gs --dims 3 --primitive goal-seek=gs2d.rules",
            "gs2d.rules:2:4: unknown variable 'goal-dir': a 2D ruleset under --dims 3? "
            "use --dims 2, or the 3D variables goal-dir-theta, goal-dir-phi",
        ),
        # no known cause: the nearest name
        (
            "simulate ca-gs --rules var.rules",
            "var.rules:1:4: unknown variable 'time-till-colision' "
            "(did you mean 'time-till-collision'?)",
        ),
        (
            "infer var.rules",
            "var.rules:1:4: unknown variable 'time-till-colision' "
            "(did you mean 'time-till-collision'?)",
        ),
        (
            "simulate ca-gs --controller monolithic --rules term.rules",
            "term.rules:1:16: goal-dir has no value 'LEFTT' (did you mean 'LEFT'?) "
            "(BACK_LEFT, LEFT, SMALL_LEFT, CENTER, SMALL_RIGHT, RIGHT, BACK_RIGHT)",
        ),
    ],
)
def test_a_rules_file_names_the_likely_cause_or_the_nearest_name(folder, capsys, args, line):
    args, written = args.split(), folder / "p.png"
    if args[0] == "simulate":
        args = [*args, "--plot", str(written)]
    assert error_line(capsys, args, written) == f"fuzzyevo: error: {line}"


def test_a_json_ruleset_names_the_likely_cause_too(folder, capsys):
    assert main(["export", "mono.rules", "--format", "json", "--out", "mono.json"]) == 0
    line = error_line(capsys, ["simulate", "ca-gs", "--rules", "mono.json"])
    assert line == (
        "fuzzyevo: error: mono.json: the ca-gs task has no variable steer-dir for this "
        "controller: a monolithic ruleset? use --controller monolithic"
    )


HIERARCHY = Path(__file__).parents[3] / "src/fuzzyevo/behaviors/data/hierarchies/ca-gs.toml"
BLOCK = '[[block]]\ntasks = ["ca-gs"]\ndims = [2]\ncontrollers = ["full"]\nseeds = 1\n'
WORLD_NAMES = "(world parameters: agent_radius, agent_sensing_radius, agents, arrival_horizon,"


def _hierarchy(old: str, new: str) -> str:
    """The shipped CA-GS hierarchy with ``old`` replaced (its example found where it is)."""
    text = HIERARCHY.read_text().replace("../examples/", f"{EXAMPLES}/")
    assert old in text
    return text.replace(old, new)


@pytest.mark.parametrize(
    ("args", "start", "hint"),
    [
        (
            "simulate ca-gz",
            "unknown task 'ca-gz'",
            " (did you mean 'ca-gs'?) (tasks: ca-gs, ca-gs-ra, goalseek,",
        ),
        (
            "simulate ca-gs --world lateral_spreed=2",
            "--world: unknown world parameter 'lateral_spreed'",
            f" (did you mean 'lateral_spread'?) {WORLD_NAMES}",
        ),
        (
            "evolve ca-gs --controller full --world lateral_spreed=2",
            "--world: unknown world parameter 'lateral_spreed'",
            f" (did you mean 'lateral_spread'?) {WORLD_NAMES}",
        ),
        (
            "simulate ca-gs --world-preset compcat",
            "argument --world-preset: invalid choice: 'compcat'",
            " (did you mean 'compact'?) (choose from 'paper', 'compact', 'cluttered',",
        ),
        (
            "simulat ca-gs",
            "argument command: invalid choice: 'simulat'",
            " (did you mean 'simulate'?) (choose from 'map',",
        ),
        (
            "simulate ca-gs --primitive goal-sek=gs2d.rules",
            "--primitive: the hierarchy has no primitive 'goal-sek'",
            " (did you mean 'goal-seek'?) (it has: collision-avoidance, goal-seek)",
        ),
        (
            "simulate ca-gs --hierarchy ca-gz",
            "ca-gz: no such file, nor a shipped hierarchy",
            " (did you mean 'ca-gs'?) (there are: ca-gs, ca-gs-ra, gs-aa, ca-gs-aa, ca-gs-ra-aa)",
        ),
        (
            "simulate ca-gs --hierarchy root.toml",
            "root.toml: roott: unknown key",
            " (did you mean 'root'?) (allowed: description, fusion, fusion_cut, name, nodes, root)",
        ),
        (
            "simulate ca-gs --hierarchy node.toml",
            "node.toml: nodes.goal-seek.primitiv: unknown key",
            " (did you mean 'primitive'?) (allowed: description, name, priority, reads, rules;"
            " or children, primitive)",
        ),
        (
            "simulate ca-gs --hierarchy shipped.toml",
            "shipped.toml: nodes.goal-seek.primitive: 'goal-sek' is neither a shipped primitive",
            " (did you mean 'goal-seek'?) (collision-avoidance, goal-seek, runaway,"
            " agent-avoidance)",
        ),
    ],
)
def test_a_misspelt_name_suggests_the_nearest(folder, capsys, args, start, hint):
    (folder / "root.toml").write_text(_hierarchy("root =", "roott ="))
    (folder / "node.toml").write_text(_hierarchy('primitive = "goal-seek"', 'primitiv = "x"'))
    (folder / "shipped.toml").write_text(_hierarchy('"goal-seek"\n', '"goal-sek"\n'))
    args, written = args.split(), folder / "out.rules"
    if args[0] == "evolve":
        args = [*args, "--seed", "0", "--out", str(written)]
    line = error_line(capsys, args, written)
    assert line.split(": error: ", 1)[1].startswith(start + hint), line


@pytest.mark.parametrize(
    ("section", "where", "hint"),
    [
        ("populaton = 3\n", "top level: unknown key 'populaton'", "'population' in [ge]?"),
        ("[ge]\npopulaton = 3\n", "ge: unknown key 'populaton'", "'population'?"),
        (
            "[world]\nlateral_spreed = 2\n",
            "world: unknown key 'lateral_spreed'",
            "'lateral_spread'?",
        ),
        (
            '[world]\npreset = "compcat"\n',
            "world.preset: unknown world preset 'compcat'",
            "'compact'?",
        ),
        (
            BLOCK.replace('"ca-gs"', '"ca-gz"'),
            "block[0].tasks: unknown value 'ca-gz'",
            "'ca-gs'?",
        ),
        (
            BLOCK.replace('"full"', '"fulll"'),
            "block[0].controllers: unknown value 'fulll'",
            "'full'?",
        ),
        (
            BLOCK + "max_step = 3\n",
            "block[0]: unknown key 'max_step'",
            "'max_steps' in [block.world]?",
        ),
        (
            BLOCK + 'hierarchy = "ca-gz"\n',
            "block[0].hierarchy: ca-gz: no such file, nor a shipped hierarchy",
            "'ca-gs'?",
        ),
    ],
)
def test_an_experiment_file_key_suggests_the_nearest(folder, capsys, section, where, hint):
    blocks = section if section.startswith("[[block]]") else section + BLOCK
    (folder / "e.toml").write_text('name = "x"\n' + blocks)
    db = folder / "results.db"
    line = error_line(capsys, ["run", "e.toml", "--db", str(db), "--quiet"], db)
    assert line.startswith(f"fuzzyevo: error: e.toml: {where} (did you mean {hint}) ("), line


def test_the_python_api_raises_the_commands_message_as_the_projects_error(capsys):
    """WorldParams(...) with a misspelt name, dataclasses.replace and a gymnasium
    environment's world_params say what --world says (after its argument's name), as
    a FuzzyevoError (not a TypeError: gymnasium.make would append to its message)."""
    import dataclasses

    from fuzzyevo.errors import FuzzyevoError
    from fuzzyevo.world.params import UnknownWorldParameterError, WorldParams

    line = error_line(capsys, ["simulate", "ca-gs", "--world", "lateral_spreed=2"])
    message = line.removeprefix("fuzzyevo: error: --world: ")
    assert message.startswith("unknown world parameter 'lateral_spreed' (did you mean")
    made = [
        lambda: WorldParams(lateral_spreed=2),  # type: ignore[call-arg]
        lambda: dataclasses.replace(WorldParams(), lateral_spreed=2),
    ]
    for make in made:
        with pytest.raises(UnknownWorldParameterError) as raised:
            make()
        assert str(raised.value) == message
        assert isinstance(raised.value, FuzzyevoError) and not isinstance(raised.value, TypeError)
    gym = pytest.importorskip("gymnasium")
    import fuzzyevo.envs  # noqa: F401  (registers the ids)

    for make_env in (
        lambda: gym.make("fuzzyevo/CaGs2D-v0", world_params={"lateral_spreed": 2}),
        lambda: gym.make_vec(
            "fuzzyevo/CaGs2D-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            world_params={"lateral_spreed": 2},
        ),
    ):
        with pytest.raises(UnknownWorldParameterError) as raised:
            make_env()
        assert str(raised.value) == f"world_params: {message}"
