"""Evolution runs, experiment files, the results store, executors and fault tolerance."""

import contextlib
import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from grids import KILLABLE, TINY, results
from repo import REPO
from science import science

from fuzzyevo.experiment.evolution import RunState, advance, evolve, finish, start
from fuzzyevo.experiment.grid import ExperimentError, parse_experiment
from fuzzyevo.experiment.parameters import GEParams, ParameterError, RunSpec
from fuzzyevo.experiment.runner import run_experiment
from fuzzyevo.store import Store, StoreError


def test_a_run_split_into_pieces_equals_the_whole_run():
    spec = RunSpec("ca-gs", 2, "large", 7, GEParams(population=10, generations=5))
    records, result = evolve(spec)
    state = start(spec)
    pieces = []
    for size in (2, 1, 2):
        state, new = advance(spec, RunState.from_json(state.to_json()), size)  # via JSON too
        pieces += new

    assert science(pieces) == science(records)
    assert finish(spec, state) == result
    assert [r.generation for r in records] == [0, 1, 2, 3, 4]
    assert result.bor_validation == max(r.bog_validation for r in records)
    first_best = next(r for r in records if r.bog_validation == result.bor_validation)
    assert result.bor_generation == first_best.generation


def test_runs_record_their_folds_and_use_their_own_streams():
    assert RunSpec("ca-gs", 2, "full", 13).folds == (3, 4, 5)
    seeds = [RunSpec("ca-gs", 2, "full", s).folds for s in range(30)]
    for role in range(3):
        counts = [sum(1 for f in seeds if f[role] == fold) for fold in range(10)]
        assert counts == [3] * 10
    a = RunSpec("ca-gs", 2, "full", 1).rng().integers(0, 1 << 30, 5)
    b = RunSpec("ca-gs", 2, "small", 1).rng().integers(0, 1 << 30, 5)
    assert list(a) != list(b)


@pytest.mark.slow
def test_workers_and_a_dask_cluster_give_identical_results(tmp_path, reference_db):
    run_experiment(parse_experiment(TINY, "tiny.toml"), str(tmp_path / "two.db"), workers=2)
    assert results(tmp_path / "two.db") == results(reference_db)
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        run_experiment(
            parse_experiment(TINY, "tiny.toml"),
            str(tmp_path / "dask.db"),
            scheduler=cluster.scheduler_address,
        )
    assert results(tmp_path / "dask.db") == results(reference_db)


def test_rerunning_a_finished_grid_does_nothing(tmp_path, reference_db):
    path = tmp_path / "again.db"
    path.write_bytes(reference_db.read_bytes())
    summary = run_experiment(parse_experiment(TINY, "tiny.toml"), str(path), workers=1)
    assert summary.finished_now == 0 and summary.already_done == 5
    assert results(path) == results(reference_db)


def _cli(*args, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "fuzzyevo.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        **kwargs,
    )


def _stored_generations(db: Path) -> int:
    """Generation records committed so far (0 before the database exists)."""
    if not db.exists():
        return 0
    try:
        with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as connection:
            return connection.execute("SELECT COUNT(*) FROM generations").fetchone()[0]
    except sqlite3.Error:  # not created yet, or locked for a moment
        return 0


@pytest.mark.slow
def test_sigkill_of_the_main_process_then_resume_equals_an_uninterrupted_grid(
    tmp_path, killable_reference
):
    (tmp_path / "tiny.toml").write_text(KILLABLE)
    db = tmp_path / "killed.db"
    rng = random.Random(4)
    kills = 0
    for _attempt in range(40):
        # kill at a random point of progress (so many more generations stored), not at
        # a random time: the grid's speed must not decide whether the test kills at all
        target = _stored_generations(db) + rng.randint(1, 20)
        process = _cli(
            "run", str(tmp_path / "tiny.toml"), "--db", str(db), "--workers", "1", "--quiet"
        )
        while process.poll() is None and _stored_generations(db) < target:
            time.sleep(rng.uniform(0.0, 0.05))
        if process.poll() is None:
            process.send_signal(signal.SIGKILL)
            process.wait()
            kills += 1
            # after every kill the database opens and is consistent
            with Store(db) as store:
                done = store.rows("SELECT COUNT(*) FROM runs WHERE status = 'done'")[0][0]
                orphans = store.rows(
                    "SELECT COUNT(*) FROM checkpoints c JOIN runs r ON "
                    "r.id = c.run_id WHERE r.status = 'done'"
                )[0][0]
                assert orphans == 0 and 0 <= done <= 7
            continue
        process.wait()
        assert process.returncode == 0, process.stderr.read().decode()
        break
    else:
        pytest.fail("the grid never finished")
    assert kills >= 3
    assert results(db) == results(killable_reference)


def _children(pid):
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


@pytest.mark.slow
def _workers(pid: int) -> set[int]:
    found = set()
    for child in _children(pid):
        try:
            if "spawn_main" in Path(f"/proc/{child}/cmdline").read_text(errors="ignore"):
                found.add(child)
        except OSError:  # gone meanwhile
            continue
    return found


# a process pool, a worker killed and rebuilt: about 26 s
@pytest.mark.slow
def test_a_killed_worker_is_replaced_and_its_run_redone(tmp_path, killable_reference):
    (tmp_path / "tiny.toml").write_text(KILLABLE)
    db = tmp_path / "worker.db"
    process = _cli("run", str(tmp_path / "tiny.toml"), "--db", str(db), "--workers", "2", "--quiet")
    # Progress from the database, not a time window: kill a worker once the grid has
    # stored a generation (its workers are busy then), whatever the machine's speed.
    victim, first = None, set()
    while victim is None and process.poll() is None:
        time.sleep(0.05)
        first = _workers(process.pid)
        if first and _stored_generations(db) > 0:
            victim = min(first)
    assert victim is not None, "the grid finished before a worker was seen running"
    os.kill(victim, signal.SIGKILL)  # while the grid runs: it has stored generations, not all
    replacements: set[int] = set()
    while process.poll() is None and not replacements:
        time.sleep(0.05)
        replacements = _workers(process.pid) - first
    _, err = process.communicate(timeout=600)
    assert process.returncode == 0, err.decode()
    assert replacements, "no new worker process took the killed one's place"
    assert results(db) == results(killable_reference)
    with Store(db) as store:
        assert store.rows("SELECT COUNT(*) FROM runs WHERE status = 'done'")[0][0] == 7
        # the runs in flight when the pool broke were submitted again: one attempt more
        # than the 7 launches
        (attempts,) = store.rows("SELECT SUM(attempts) FROM runs")[0]
        assert attempts > 7


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "name"),
        (
            'name = "x"\n[[block]]\ntasks = ["ca-gs"]\ndims = [2]\ncontrollers = ["full"]\n',
            "missing key 'seeds'",
        ),
        ('name = "x"\nbogus = 1\n', "unknown key 'bogus'"),
        (
            'name = "x"\n[ge]\npopulation = 0\n[[block]]\ntasks=["ca-gs"]\ndims=[2]\n'
            'controllers=["full"]\nseeds=1\n',
            "population must be at least 1",
        ),
        (
            'name = "x"\n[ge]\nmin_codons = 300\n[[block]]\ntasks=["ca-gs"]\ndims=[2]\n'
            'controllers=["full"]\nseeds=1\n',
            "min_codons (300) is above max_codons",
        ),
        (
            'name = "x"\n[ge]\nmutation_probability = 2\n[[block]]\ntasks=["ca-gs"]\ndims=[2]\n'
            'controllers=["full"]\nseeds=1\n',
            "mutation_probability must be in [0, 1]",
        ),
        (
            'name = "x"\n[[block]]\ntasks=["ca-gs"]\ndims=[4]\ncontrollers=["full"]\nseeds=1\n',
            "unknown value 4",
        ),
        (
            'name = "x"\n[[block]]\ntasks=["nope"]\ndims=[2]\ncontrollers=["full"]\nseeds=1\n',
            "unknown value 'nope'",
        ),
        (
            'name = "x"\n[[block]]\ntasks=["goalseek"]\ndims=[2]\ncontrollers=["full"]\nseeds=1\n',
            "no controller 'full'",
        ),
        (
            'name = "x"\n[world]\nmax_turn = "fast"\n[[block]]\ntasks=["ca-gs"]\ndims=[2]\n'
            'controllers=["full"]\nseeds=1\n',
            "world.max_turn: must be a number",
        ),
        (
            'name = "x"\n[[block]]\ntasks=["ca-gs"]\ndims=[2]\ncontrollers=["full"]\nseeds=0\n',
            "seeds: must be at least 1",
        ),
        ('name = "x"\nname = "y"\n', "x.toml"),
    ],
)
def test_bad_experiment_files_name_the_key(text, message):
    with pytest.raises(ExperimentError) as caught:
        parse_experiment(text, "x.toml")
    assert message in str(caught.value) and str(caught.value).startswith("x.toml")


def test_the_shipped_experiment_files_describe_the_paper_grid():
    root = REPO / "experiments"
    paper = parse_experiment((root / "paper.toml").read_text(), "paper.toml")
    assert len(paper.specs) == (2 * 2 * 5 - 2) * 30 + 30
    assert paper.skipped == ("ca-gs 2D medium", "ca-gs-ra 2D medium")
    assert all(s.ge == GEParams() for s in paper.specs)
    quick = parse_experiment((root / "quick.toml").read_text(), "quick.toml")
    assert {(s.task, s.dims, s.controller) for s in quick.specs} == {
        (s.task, s.dims, s.controller) for s in paper.specs
    }


def test_foreign_and_other_version_databases_are_refused(tmp_path, reference_db):
    foreign = tmp_path / "foreign.db"
    db = sqlite3.connect(foreign)
    db.execute("CREATE TABLE people (name TEXT)")
    db.commit()
    db.close()
    before = foreign.read_bytes()
    with pytest.raises(StoreError, match="written by another program"):
        Store(foreign)
    assert foreign.read_bytes() == before
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"this is not sqlite at all" * 100)
    with pytest.raises(StoreError, match="not a fuzzyevo results database"):
        Store(junk)
    other = tmp_path / "other.db"
    other.write_bytes(reference_db.read_bytes())
    db = sqlite3.connect(other)
    db.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match="schema version 99"):
        Store(other)


#: nobody: root ignores file permissions, so as root (as on CI) the child drops to this user
NOBODY = 65534


def _as_another_user() -> list[str]:
    """The command prefix that runs a child without root's power over permissions."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.fail("running as root needs setpriv (util-linux) to test file permissions")
    return [setpriv, f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"]


@pytest.mark.slow
def test_a_read_only_database_file_is_refused_in_one_line_and_left_as_it_was(reference_db):
    # Real file permissions, not PRAGMA query_only: a directory and a database file the
    # child's user may read but not write (pytest's tmp_path is root's alone: 0o700).
    directory = Path(tempfile.mkdtemp(prefix="fuzzyevo-read-only-"))
    try:
        directory.chmod(0o755)
        readonly = directory / "ro.db"
        readonly.write_bytes(reference_db.read_bytes())
        readonly.chmod(0o444)
        grid = directory / "more.toml"
        grid.write_text(TINY.replace("seeds = 2", "seeds = 3"))  # new runs: it must write
        grid.chmod(0o444)
        cache = directory / "numba-cache"  # the child's own, which it may write
        cache.mkdir()
        cache.chmod(0o777)
        before = readonly.read_bytes()
        source = str(REPO / "src")
        environment = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join([source, os.environ.get("PYTHONPATH", "")]),
            "NUMBA_CACHE_DIR": str(cache),
            "HOME": str(cache),
        }
        command = [sys.executable, "-m", "fuzzyevo.cli", "run", str(grid), "--db", str(readonly)]
        result = subprocess.run(
            [*_as_another_user(), *command, "--workers", "1", "--quiet"],
            capture_output=True,
            text=True,
            env=environment,
            timeout=600,
        )
        err = result.stderr.strip().splitlines()
        assert result.returncode == 2, result.stderr
        assert len(err) == 1 and "the database is read-only" in err[0] and str(readonly) in err[0]
        assert readonly.read_bytes() == before
        assert sorted(p.name for p in directory.iterdir()) == ["more.toml", "numba-cache", "ro.db"]
    finally:
        shutil.rmtree(directory, ignore_errors=True)


def test_parameters_are_checked():
    with pytest.raises(ParameterError, match="population"):
        GEParams(population=0)
    with pytest.raises(ParameterError, match="whole number"):
        GEParams(generations=2.5)
    with pytest.raises(ParameterError, match="seed"):
        RunSpec("ca-gs", 2, "full", -1)


def test_export_csv_and_the_evolve_command(tmp_path, reference_db, capsys):
    from fuzzyevo.cli import main

    assert main(["export", str(reference_db), "--csv", str(tmp_path / "csv")]) == 0
    names = sorted(p.name for p in (tmp_path / "csv").iterdir())
    assert names == [
        "baselines.csv",
        "checkpoints.csv",
        "experiments.csv",
        "generations.csv",
        "initial_populations.csv",
        "meta.csv",
        "replays.csv",
        "rl_curves.csv",
        "rl_runs.csv",
        "runs.csv",
        "sessions.csv",
    ]
    import csv

    with (tmp_path / "csv" / "generations.csv").open(newline="") as handle:
        rows = list(csv.reader(handle))
    assert rows[0][:3] == ["run_id", "generation", "best"] and len(rows) == 1 + 5 * 4
    assert "IF " in rows[1][10]  # the BoG ruleset, readable
    capsys.readouterr()
    assert (
        main(
            [
                "evolve",
                "ca-gs",
                "--controller",
                "small",
                "--seed",
                "1",
                "--generations",
                "3",
                "--population",
                "6",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "folds train 1, validation 2, test 3" in out
    assert "Best of Run: generation" in out and "\n   2 " in out
    assert main(["evolve", "ca-gs", "--controller", "full", "--population", "0"]) == 2
    assert main(["export", str(tmp_path / "missing.db"), "--csv", str(tmp_path / "x")]) == 2


def test_a_locked_database_gives_one_clear_line_and_stays_as_it_was(tmp_path, reference_db, capsys):
    from fuzzyevo.cli import main

    path = tmp_path / "locked.db"
    path.write_bytes(reference_db.read_bytes())
    (tmp_path / "more.toml").write_text(TINY.replace("seeds = 2", "seeds = 3"))
    before = results(path)
    locker = sqlite3.connect(path)
    locker.execute("BEGIN EXCLUSIVE")
    try:
        code = main(["run", str(tmp_path / "more.toml"), "--db", str(path), "--quiet"])
    finally:
        locker.rollback()
        locker.close()
    err = capsys.readouterr().err
    assert code == 2 and "locked by another process" in err and len(err.strip().splitlines()) == 1
    assert results(path) == before


def test_run_rejects_bad_arguments(tmp_path, capsys):
    from fuzzyevo.cli import main

    (tmp_path / "t.toml").write_text(TINY)
    for args, message in [
        (["run", str(tmp_path / "nope.toml"), "--db", str(tmp_path / "x.db")], "cannot read"),
        (["run", str(tmp_path / "t.toml"), "--db", str(tmp_path)], "is a directory"),
        (
            ["run", str(tmp_path / "t.toml"), "--db", str(tmp_path / "y.db"), "--workers", "0"],
            "--workers must be at least 1",
        ),
    ]:
        assert main([*args, "--quiet"]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.db").exists() and not (tmp_path / "y.db").exists()


def test_deeply_nested_rules_compile_and_run():
    from fuzzyevo.behaviors.controllers import Controller
    from fuzzyevo.behaviors.tasks import (
        controller_variables,
        get_task,
        primitive_ruleset,
        task_environments,
    )
    from fuzzyevo.fuzzy.expressions import Atom, Not, conjoin
    from fuzzyevo.fuzzy.rules import Consequent, Rule, Ruleset
    from fuzzyevo.world.environments import EnvironmentBatch
    from fuzzyevo.world.params import WorldParams
    from fuzzyevo.world.reference import hierarchy, run_episode

    inputs, outputs = controller_variables(get_task("ca-gs"), 2, "full")
    expression = Atom("goal-dir", "LEFT")
    for _ in range(300):  # NOT over a conjunction, 300 deep: a stack of 300
        expression = Not(conjoin(Atom("time-till-collision", "NOW"), expression))
    ruleset = Ruleset(inputs, outputs, (Rule(expression, (Consequent("goal-seek-doa", "FULL"),)),))
    params = WorldParams(max_steps=20)
    envs = EnvironmentBatch.of(task_environments(get_task("ca-gs"), 2, params)[:2])
    result = Controller(get_task("ca-gs"), 2, "hierarchy").run([ruleset], envs, params)
    # the compiled stack evaluates the 300 levels as the plain-Python reference does
    root = hierarchy(ruleset, [(b, primitive_ruleset(b, 2)) for b in get_task("ca-gs").primitives])
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(10_000)  # the reference recurses through the 300 levels
    try:
        slow_episodes = [
            run_episode(env, root, get_task("ca-gs").scored(params))
            for env in task_environments(get_task("ca-gs"), 2, params)[:2]
        ]
    finally:
        sys.setrecursionlimit(limit)
    for k, slow in enumerate(slow_episodes):
        assert slow.steps == result.steps[k]
        assert slow.fitness == pytest.approx(result.fitness[k], abs=1e-9)
    # and the rule matters: with it the agent does not go as it goes with no rule firing
    silent = Ruleset(inputs, outputs, ())
    assert not np.array_equal(
        Controller(get_task("ca-gs"), 2, "hierarchy").run([silent], envs, params).fitness,
        result.fitness,
    )


@pytest.mark.slow
def test_a_failing_run_is_marked_and_the_grid_goes_on(tmp_path, monkeypatch):
    import fuzzyevo.experiment.work as work_module

    real = work_module.advance

    def flaky(spec, state, generations, parallel=False, ctx=None):
        if spec.seed == 1 and spec.controller == "full":
            raise RuntimeError("boom")
        return real(spec, state, generations, parallel, ctx)

    monkeypatch.setattr(work_module, "advance", flaky)
    summary = run_experiment(parse_experiment(TINY, "tiny.toml"), str(tmp_path / "f.db"), workers=1)
    assert summary.finished_now == 4 and len(summary.failures) == 1
    assert "boom" in summary.failures[0]
    with Store(tmp_path / "f.db") as store:
        assert store.rows(
            "SELECT status, error FROM runs WHERE seed = 1 AND controller = 'full'"
        ) == [("failed", "RuntimeError: boom")]
    monkeypatch.setattr(work_module, "advance", real)  # fixed: the next start retries it
    again = run_experiment(parse_experiment(TINY, "tiny.toml"), str(tmp_path / "f.db"), workers=1)
    assert again.finished_now == 1 and not again.failures


def test_a_file_runs_only_its_own_runs_of_a_shared_experiment(tmp_path):
    """Issue 24's study stores each part (GE, PPO, SAC) in one experiment per world: a
    part's `run` must leave another part's unfinished runs to that part."""
    mine = parse_experiment(
        'name = "part"\n[ge]\npopulation = 4\ngenerations = 1\n[[block]]\n'
        'experiment = "shared"\ntasks = ["goalseek"]\ndims = [2]\ncontrollers = ["primitive"]\n'
        "seeds = [0]\n"
    )
    db = tmp_path / "shared.db"
    foreign = RunSpec("goalseek", 2, "primitive", 7, GEParams(population=4, generations=1))
    with Store(db) as store:
        store.register("shared", "other.toml", {}, [foreign])
    (part,) = mine.parts()
    summary = run_experiment(part, str(db), workers=1)
    assert (summary.runs, summary.finished_now, summary.already_done) == (1, 1, 0)
    with sqlite3.connect(db) as connection:
        statuses = dict(connection.execute("SELECT seed, status FROM runs").fetchall())
    assert statuses == {0: "done", 7: "pending"}
