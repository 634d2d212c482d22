"""Startup: the command line's help and argument errors import nothing heavy, nothing
compiles at import, and ``python -m fuzzyevo`` is the command."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from repo import REPO

SRC = REPO / "src"
HEAVY = ("numba", "matplotlib", "scipy")

#: Builds the parser and parses each argument list (help exits 0, an error 2), then
#: prints which heavy modules were imported and each exit status.
PROBE = """
import json, sys
import fuzzyevo.cli
parser = fuzzyevo.cli.build_parser()
statuses = []
for argv in json.loads(sys.argv[1]):
    try:
        parser.parse_args(argv)
        statuses.append(None)
    except SystemExit as stop:
        statuses.append(stop.code)
    except fuzzyevo.cli.UsageError:
        statuses.append("usage")
heavy = [m for m in HEAVY if m in sys.modules]
print(json.dumps({"heavy": heavy, "statuses": statuses}))
""".replace("HEAVY", repr(HEAVY))


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, timeout=300
    )


@pytest.mark.slow
def test_help_and_argument_errors_import_no_numba_matplotlib_or_scipy():
    from fuzzyevo.cli import build_parser

    commands = sorted(build_parser()._subparsers._group_actions[0].choices)  # type: ignore[union-attr]
    argvs = [["--help"], *([c, "--help"] for c in commands), ["simulate", "--bogus"], ["nope"]]
    result = _run("-c", PROBE, json.dumps(argvs))
    assert result.returncode == 0, result.stderr
    found = json.loads(result.stdout.splitlines()[-1])
    assert found["heavy"] == []
    assert found["statuses"][: len(commands) + 1] == [0] * (len(commands) + 1)
    assert found["statuses"][-2:] == ["usage", "usage"]


@pytest.mark.slow
def test_the_probe_would_see_a_heavy_import():
    """The probe can fail: importing the simulator there loads numba."""
    code = PROBE.replace("import fuzzyevo.cli\n", "import fuzzyevo.cli, fuzzyevo.world.step\n")
    result = _run("-c", code, json.dumps([["--help"]]))
    assert "numba" in json.loads(result.stdout.splitlines()[-1])["heavy"]


@pytest.mark.slow
def test_main_on_an_argument_error_imports_nothing_heavy():
    code = (
        "import sys; from fuzzyevo.cli import main; status = main(['simulate', '--dims', '4']);"
        f" print(status, [m for m in {HEAVY!r} if m in sys.modules])"
    )
    result = _run("-c", code)
    assert result.stdout.split("\n")[0] == "2 []", result.stderr
    assert "--dims" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.slow
def test_python_dash_m_fuzzyevo_is_the_command():
    result = _run("-m", "fuzzyevo", "--help")
    assert result.returncode == 0, result.stderr
    assert "usage: fuzzyevo" in result.stdout
    wrong = _run("-m", "fuzzyevo", "no-such-command")
    assert wrong.returncode == 2 and "invalid choice" in wrong.stderr


COMPILED = """
import sys
import fuzzyevo, fuzzyevo.cli, fuzzyevo.world.sensors as sensors, fuzzyevo.world.features
import fuzzyevo.behaviors.tasks
from numba.core.dispatcher import Dispatcher
sensors.named()
compiled = sorted(
    f"{name}.{attribute}"
    for name, module in list(sys.modules.items())
    if name.startswith("fuzzyevo")
    for attribute, value in vars(module).items()
    if isinstance(value, Dispatcher) and value.overloads
)
print(compiled)
"""


@pytest.mark.slow
def test_importing_the_package_and_the_tables_compiles_nothing():
    """No kernel is compiled (or loaded from the cache) by importing: the sensor table
    holds names, not variables (a term's area check runs a kernel)."""
    result = _run("-c", COMPILED)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"
    # the probe can fail: building one variable compiles the quadrature
    made = _run("-c", COMPILED.replace("sensors.named()", "fuzzyevo.behaviors.catalog.catalog()"))
    assert "clipped_integrals" in made.stdout, made.stderr


def test_the_parser_offers_the_controllers_the_tasks_know():
    """The parser spells the controller kinds itself (importing the task registry would
    load numba); they are the registry's, in its order."""
    from fuzzyevo.behaviors.tasks import CONTROLLERS
    from fuzzyevo.commands.arguments import CONTROLLERS as PARSER_CONTROLLERS

    assert tuple(PARSER_CONTROLLERS) == CONTROLLERS
