"""A new user's first run: every executor from an empty numba cache.

The test suite compiles every kernel in its own process long before it starts
workers, so without these tests a worker never compiles anything here, and the
main job once failed on every fresh machine while CI passed (workers changed
NUMBA_NUM_THREADS after numba had started its threads, and the first compilation
in a worker raised). Each test here starts its processes with NUMBA_CACHE_DIR
pointing at a new empty directory, so every process compiles from nothing.
"""

import os
import shutil
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from grids import ACROSS, TINY, results
from repo import REPO

from fuzzyevo.experiment.grid import parse_experiment
from fuzzyevo.experiment.runner import run_experiment

#: every test here starts processes that compile from an empty cache
pytestmark = pytest.mark.slow

SOURCE = REPO / "src" / "fuzzyevo"


@pytest.fixture(scope="module")
def across_reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("across") / "reference.db"
    run_experiment(parse_experiment(ACROSS, "across.toml"), str(path), workers=1)
    return path


def cold(tmp_path: Path) -> dict[str, str]:
    """The environment of a process with a new, empty numba cache."""
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    return {**os.environ, "NUMBA_CACHE_DIR": str(cache)}


def fuzzyevo_command() -> str:
    """The installed ``fuzzyevo`` script beside this Python (what a user runs)."""
    script = Path(sys.executable).parent / "fuzzyevo"
    assert script.exists(), "install the package: pip install -e ."
    return str(script)


def finished_runs(db: Path) -> tuple[int, int]:
    with sqlite3.connect(db) as connection:
        done = connection.execute("SELECT COUNT(*) FROM runs WHERE status = 'done'").fetchone()[0]
        total = connection.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    return done, total


def test_worker_processes_run_a_grid_from_a_cold_cache(tmp_path, across_reference):
    """Also compiled for a generic x86-64 instead of this processor (NUMBA_CPU_NAME):
    other instructions, the same results to the bit."""
    (tmp_path / "across.toml").write_text(ACROSS)
    db = tmp_path / "workers.db"
    command = [fuzzyevo_command(), "run", str(tmp_path / "across.toml")]
    result = subprocess.run(
        [*command, "--db", str(db), "--workers", "2", "--quiet"],
        env={**cold(tmp_path), "NUMBA_CPU_NAME": "generic"},
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stderr
    assert "failed" not in result.stderr
    # piped, as every test runs its commands, a first run compiles without a word
    # (the terminal's notice: test_the_first_run_says_it_is_compiling...)
    assert "compil" not in result.stderr, result.stderr
    done, total = finished_runs(db)
    assert done == total == 7
    assert any(Path(tmp_path / "numba-cache").rglob("*.nbi"))  # it did compile, into there
    assert results(db) == results(across_reference)


DASK = """
import sys
from distributed import LocalCluster
from fuzzyevo.cli import main

if __name__ == "__main__":
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        code = main(["run", {toml!r}, "--db", {db!r}, "--scheduler",
                     cluster.scheduler_address, "--quiet"])
    sys.exit(code)
"""


#: The Dask test's grid: one block, so one kernel each Dask worker compiles. Every kernel
#: compiling in a worker is the test above's (ACROSS); what is Dask's own here is a
#: worker that compiles at all (a worker's thread settings once broke every compile).
ONE_KERNEL = TINY.split("[[block]]")[0] + "[[block]]" + TINY.split("[[block]]")[1]


def test_a_dask_cluster_runs_a_grid_from_a_cold_cache(tmp_path):
    pytest.importorskip("distributed")
    (tmp_path / "one.toml").write_text(ONE_KERNEL)
    reference = tmp_path / "reference.db"
    run_experiment(parse_experiment(ONE_KERNEL, "one.toml"), str(reference), workers=1)
    db = tmp_path / "dask.db"
    script = tmp_path / "dask_grid.py"
    script.write_text(DASK.format(toml=str(tmp_path / "one.toml"), db=str(db)))
    result = subprocess.run(
        [sys.executable, str(script)],
        env=cold(tmp_path),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    done, total = finished_runs(db)
    assert done == total == 4
    assert any(Path(tmp_path / "numba-cache").rglob("*.nbi"))  # the workers did compile
    assert results(db) == results(reference)


PROBE = """
import sys
import numpy as np
from fuzzyevo.fuzzy import compile_rulesets, infer_batch, parse_ruleset
from fuzzyevo.fuzzy import batch

assert batch.__file__.startswith(sys.argv[1]), batch.__file__
rules = parse_ruleset("IMPLICATION minimum\\nIF goal-dir IS LEFT THEN steer-dir IS LEFT\\n")
infer_batch(compile_rulesets([rules]), np.array([[-0.4]]))
stats = batch._infer_rows_clipped.stats
print(sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
"""


def test_a_kernel_recompiles_when_a_module_it_inlines_changes(tmp_path):
    """numba keys a cached kernel on its own file only; the min-implication kernel in
    fuzzy/batch.py inlines fuzzy/integrals.py, so a change there alone once left it
    running the old code. The package fingerprint in fuzzyevo.jit prevents that."""
    package = tmp_path / "package"
    shutil.copytree(SOURCE, package / "fuzzyevo", ignore=shutil.ignore_patterns("__pycache__"))
    environment = {**cold(tmp_path), "PYTHONPATH": str(package)}

    def probe() -> tuple[int, int]:
        output = subprocess.run(
            [sys.executable, "-c", PROBE, str(package)],
            env=environment,
            capture_output=True,
            text=True,
            check=True,
            cwd=tmp_path,
        ).stdout.split()
        return int(output[0]), int(output[1])

    assert probe() == (0, 1)  # compiled, and cached
    assert probe() == (1, 0)  # loaded from the cache
    helper = package / "fuzzyevo" / "fuzzy" / "integrals.py"
    helper.write_text(helper.read_text() + textwrap.dedent("\n# a change\n"))
    assert probe() == (0, 1)  # compiled again


def _run_on_a_terminal(arguments: list[str], environment: dict[str, str], cwd: Path) -> str:
    """What ``arguments`` print with stdout and stderr on a pseudo-terminal (as in a
    user's shell), read until the process ends."""
    import pty

    leader, follower = pty.openpty()
    process = subprocess.Popen(
        arguments, stdout=follower, stderr=follower, stdin=subprocess.DEVNULL, env=environment,
        cwd=cwd,
    )  # fmt: skip
    os.close(follower)
    chunks = []
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the terminal closes when the process ends
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(leader)
    assert process.wait(timeout=600) == 0, b"".join(chunks).decode(errors="replace")
    return b"".join(chunks).decode(errors="replace")


def test_the_first_run_says_it_is_compiling_and_a_warm_one_does_not(tmp_path):
    environment = cold(tmp_path)
    command = [fuzzyevo_command(), "simulate", "ca-gs", "--dims", "2", "--envs", "0-1"]
    first = _run_on_a_terminal(command, environment, tmp_path)
    assert first.count("fuzzyevo: compiling the simulator's kernels") == 1, first
    assert "fuzzyevo: compiled run_range in" in first, first
    assert "mean fitness" in first
    again = _run_on_a_terminal(command, environment, tmp_path)  # the cache is warm now
    assert "compiling" not in again and "compiled" not in again, again
    assert "mean fitness" in again
    # piped and warm, nothing on stderr at all (piped and cold, a grid says nothing of
    # its compiling either: test_worker_processes_run_a_grid_from_a_cold_cache)
    piped = subprocess.run(command, env=environment, cwd=tmp_path, capture_output=True, text=True)
    assert piped.returncode == 0 and piped.stderr == "", piped.stderr
