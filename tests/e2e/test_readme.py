"""Every command and example a user can copy from the README, or from the site's pages
its reference moved to (:data:`repo.README_PAGES`), runs and does what the page says.
The pages are read as one text: a command moved from one page to another stays
tested, and a command on any of them that no test runs fails a test here.

* Fenced blocks carry a language: ``sh`` lines run as shell commands (through
  :data:`SHELL`, which must name each one), ``python`` blocks run, ``toml`` blocks are
  experiment files, ``rules`` ruleset-language files, ``bnf`` grammars, ``phenotype``
  the paper's phenotype form, ``text`` is prose in a box (layouts, syntax).
* The command table: every option of every row is used by an example of
  :data:`EXAMPLES` for that command, each run with its exit status and output checked.
* Commands quoted inline (`` `fuzzyevo ...` ``) are in :data:`INLINE` (each with what
  runs it here).

The README's main job runs literally, in a copy of the repository with a new virtual
environment and an empty numba cache (what a new user does), and its results must
equal the committed digest of the quick grid to the last bit; what it prints at the end
is what the README shows (the times aside).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from repo import README_PAGES, REPO

from fuzzyevo.behaviors import tasks
from fuzzyevo.behaviors.catalog import catalog, output_names
from fuzzyevo.cli import main
from fuzzyevo.experiment.grid import load_experiment
from fuzzyevo.fuzzy.language import parse_phenotype, parse_ruleset
from fuzzyevo.ge.grammar import parse_grammar
from fuzzyevo.world import generators, sensors

#: each page's text, by its path in the repository
PAGES = {name: (REPO / name).read_text(encoding="utf-8") for name in README_PAGES}
README = PAGES["README.md"]
#: the pages as one text (a command or table row is found wherever it moved)
TEXT = "\n".join(PAGES.values())
BLOCK = re.compile(r"^```(\w*)\n(.*?)^```", re.MULTILINE | re.DOTALL)
LANGUAGES = {"sh", "python", "toml", "rules", "bnf", "phenotype", "text"}
DATA = REPO / "src" / "fuzzyevo" / "behaviors" / "data"
REGISTRIES = (tasks.REGISTRY, sensors.REGISTRY, generators.REGISTRY)
MAIN_JOB = (
    "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/fuzzyevo reproduce --quick"
)
TEST_JOB = (
    "python3 -m venv .venv && .venv/bin/pip install torch==2.13.0 && "
    '.venv/bin/pip install -e ".[test,rl]" && .venv/bin/python -m pytest -n auto'
)


def page_blocks(language: str) -> list[tuple[str, str]]:
    """(page, body) of every fenced block in ``language``, page by page."""
    return [
        (name, body)
        for name, text in PAGES.items()
        for lang, body in BLOCK.findall(text)
        if lang == language
    ]


def blocks(language: str) -> list[str]:
    return [body for _, body in page_blocks(language)]


def shell_lines() -> list[str]:
    lines = []
    for body in blocks("sh"):
        for line in body.splitlines():
            command = re.sub(r"\s+#.*$", "", line).strip()
            if command and not command.startswith("#"):
                lines.append(command)
    return lines


def test_every_fenced_block_says_what_it_is():
    found = [block for text in PAGES.values() for block in BLOCK.findall(text)]
    assert len(found) >= 10
    assert {lang for lang, _ in found} <= LANGUAGES, {lang for lang, _ in found}


def test_the_readme_is_a_newcomers_page():
    """Issue 25: the README is what a newcomer reads first and links the site's pages
    for the rest; it does not grow back into the reference."""
    assert README.count("\n") < 300
    for name in README_PAGES[1:]:
        assert f"]({name})" in README, f"the README does not link {name}"


def test_rules_blocks_parse():
    assert len(blocks("rules")) >= 2
    for page, body in page_blocks("rules"):
        assert parse_ruleset(body, page).rules


def test_bnf_blocks_parse():
    assert len(blocks("bnf")) >= 2
    for page, body in page_blocks("bnf"):
        assert parse_grammar(body, page).productions


def test_phenotype_blocks_parse():
    variables = catalog()
    outputs = tuple(v for k, v in variables.items() if k in output_names())
    inputs = tuple(v for k, v in variables.items() if k not in output_names())
    assert blocks("phenotype")
    for body in blocks("phenotype"):
        assert parse_phenotype(body.strip(), inputs, outputs).rules


def test_toml_blocks_are_experiment_files(tmp_path):
    assert blocks("toml")
    for i, body in enumerate(blocks("toml")):
        path = tmp_path / f"readme{i}.toml"
        path.write_text(body)
        experiment = load_experiment(path)
        assert experiment.specs


@pytest.mark.slow
def test_python_blocks_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert blocks("python")
    for page, body in page_blocks("python"):
        output = io.StringIO()
        # the examples register tasks, sensors and generators: undone after each, so
        # that no later test in this process meets them
        with contextlib.ExitStack() as undo, contextlib.redirect_stdout(output):
            for registry in REGISTRIES:
                undo.enter_context(registry.restoring())
            exec(compile(body, page, "exec"), {"__name__": "readme"})
        assert output.getvalue().strip(), f"{page}: each example prints what it shows"


# ---------------------------------------------------------------- shell blocks


def _clean_copy(destination: Path) -> None:
    """The repository as a clone would have it (tracked and new files, nothing
    ignored: no .venv, no caches, no results)."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=REPO,
        capture_output=True,
        check=True,
    ).stdout.decode()
    for name in filter(None, listed.split("\0")):
        source = REPO / name
        if source.is_file():
            target = destination / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)


@pytest.fixture(scope="module")
def main_job(tmp_path_factory):
    """The README's main job, literally, in a clean copy, with an empty numba cache."""
    root = tmp_path_factory.mktemp("clone")
    _clean_copy(root)
    cache = root.parent / "numba-cache"
    cache.mkdir()
    environment = {k: v for k, v in os.environ.items() if k != "VIRTUAL_ENV"}
    environment["NUMBA_CACHE_DIR"] = str(cache)
    environment["PATH"] = os.pathsep.join(
        p for p in environment["PATH"].split(os.pathsep) if ".venv" not in p
    )
    started = time.time()
    result = subprocess.run(
        ["bash", "-c", MAIN_JOB],
        cwd=root,
        env=environment,
        capture_output=True,
        text=True,
        timeout=1500,
    )
    return root, result, time.time() - started


def _untimed(text: str) -> str:
    """Output with its times (every decimal number) blanked: runs and paths stay."""
    return re.sub(r"\d+\.\d+", "T", text)


@pytest.mark.slow
def test_the_main_job_runs_in_a_clean_copy_from_a_cold_cache(main_job):
    root, result, seconds = main_job
    assert result.returncode == 0, result.stderr[-3000:]
    assert "failed" not in result.stderr and "Traceback" not in result.stderr
    db = root / "results" / "quick" / "results.db"
    with sqlite3.connect(db) as connection:
        statuses = dict(connection.execute("SELECT status, COUNT(*) FROM runs GROUP BY status"))
    assert statuses == {"done": 57}
    report = (root / "results" / "quick" / "report.md").read_text()
    assert "## The paper's claims against this run" in report
    # what the README shows it prints at the end (after pip's output), the times aside
    shown = re.search(r"### What it prints\n.*?```text\n(.*?)```", README, re.S)
    assert shown, "the README shows what the main job prints"
    assert _untimed(result.stdout).endswith(_untimed(shown.group(1))), result.stdout[-2000:]
    print(f"main job from a clean copy and a cold cache: {seconds:.0f} s")


@pytest.mark.slow
def test_the_main_job_gives_the_committed_results_to_the_bit(main_job):
    root, result, _ = main_job
    assert result.returncode == 0
    made = (root / "results" / "quick" / "results.digest").read_text()
    committed = (REPO / "docs" / "reference-run" / "quick.digest").read_text()
    assert made == committed, (
        "the quick grid's results changed: if on purpose, copy results/quick/results.digest "
        "to docs/reference-run/quick.digest (and say why in the commit)"
    )


def test_the_test_job_is_what_ci_runs():
    ci = (REPO / ".ci" / "run").read_text()
    for part in TEST_JOB.split(" && "):
        assert part in ci, part


def _stored_generations(db: Path) -> int:
    """Generation records committed so far (0 before the database and its tables exist)."""
    if not db.exists():
        return 0
    try:
        with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as connection:
            return connection.execute("SELECT COUNT(*) FROM generations").fetchone()[0]
    except sqlite3.Error:  # not created yet, or locked for a moment
        return 0


#: a bound that fails the test rather than hang CI if the command never stores anything
NO_PROGRESS_SECONDS = 1800


def _interrupted_once_stored(command: list[str], cwd: Path, db: Path) -> tuple[int, str, str]:
    """Start a long command, press Ctrl-C once it has stored a generation in ``db``
    (progress read from the database, not a fixed wait that races the machine's speed).

    The child takes SIGINT's default action whatever this process inherited (a job
    started in the background of a non-interactive shell ignores SIGINT, and so would
    its children), and it is killed, with its workers, if it does not stop."""
    process = subprocess.Popen(
        command,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + NO_PROGRESS_SECONDS
        while process.poll() is None and _stored_generations(db) == 0:
            assert time.monotonic() < deadline, "no generation stored: the command hangs"
            time.sleep(0.2)
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=300)
    finally:
        if process.poll() is None:  # never leave a grid running after a failed test
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
    return process.returncode, out, err


def fuzzyevo() -> str:
    script = Path(sys.executable).parent / "fuzzyevo"
    assert script.exists(), "install the package: pip install -e ."
    return str(script)


def _long_reproduce(tmp_path: Path, *options: str, out: str = "results/paper") -> None:
    """The whole paper takes about 18 minutes: it must start, store results, stop
    cleanly on Ctrl-C and say how to resume."""
    command = [fuzzyevo(), "reproduce", *options, "--quiet"]
    code, _, err = _interrupted_once_stored(command, tmp_path, tmp_path / out / "results.db")
    assert code == 130, err[-2000:]
    assert "Traceback" not in err
    assert "run the same command again to resume" in err
    with sqlite3.connect(tmp_path / out / "results.db") as connection:
        runs = connection.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        generations = connection.execute("SELECT COUNT(*) FROM generations").fetchone()[0]
    assert runs == 570 and generations > 0


SHELL = {
    MAIN_JOB: "test_the_main_job_runs_in_a_clean_copy_from_a_cold_cache",
    TEST_JOB: "test_the_test_job_is_what_ci_runs",
    "fuzzyevo reproduce --quick": "test_the_main_job_runs_in_a_clean_copy_from_a_cold_cache",
    "fuzzyevo reproduce": "test_the_whole_reproduction_starts_and_stops_cleanly",
    "python -m fuzzyevo.rl.throughput --seconds 10": "test_the_throughput_command_runs",
}


@pytest.mark.slow
def test_the_throughput_command_runs(capsys):
    """The throughput command (timed for 0.2 s a rate, not 10), and the table beside it
    (docs/gymnasium.md) names every rate it prints, with a number."""
    pytest.importorskip("stable_baselines3")
    from fuzzyevo.rl import throughput

    words = next(line for line in shell_lines() if "fuzzyevo.rl.throughput" in line).split()
    assert words[:3] == ["python", "-m", "fuzzyevo.rl.throughput"] and words[-2] == "--seconds"
    assert throughput.main([*words[3:-1], "0.2"]) == 0
    rows = capsys.readouterr().out.splitlines()[2:]
    assert len(rows) == 8
    for row in rows:
        what, action = row[:24].strip(), row[24:32].strip()
        quoted = re.search(rf"^\| {re.escape(what)} \| {action} \| [\d,]+ \|$", TEXT, re.M)
        assert quoted, f"the throughput table has no row {what!r} {action!r}"


def test_every_shell_line_of_the_readme_and_its_pages_is_run_here():
    assert set(shell_lines()) == set(SHELL), set(shell_lines()) ^ set(SHELL)
    names = {name for name in globals() if name.startswith("test_")}
    assert set(SHELL.values()) <= names


@pytest.mark.slow
def test_the_whole_reproduction_starts_and_stops_cleanly(tmp_path):
    _long_reproduce(tmp_path)


# ---------------------------------------------------------------- the command table

TABLE_ROW = re.compile(r"^\| `(fuzzyevo [^`]*)` \|", re.MULTILINE)


def table_rows() -> list[str]:
    return TABLE_ROW.findall(TEXT)


def _options(text: str) -> set[str]:
    return set(re.findall(r"--[a-z][a-z-]*", text))


GRAMMAR = str(DATA / "grammars" / "ca-gs-2d-monolithic.bnf")
PRIMITIVE = str(DATA / "primitives" / "goal-seek-2d.rules")
COMPOSITE = str(DATA / "examples" / "ca-gs-2d.rules")
HIERARCHY = str(DATA / "hierarchies" / "ca-gs-ra.toml")
ENVIRONMENTS = str(REPO / "src" / "fuzzyevo" / "world" / "data" / "environments" / "ca-gs-2d.json")
TINY_TOML = """
name = "readme"
[ge]
population = 6
generations = 2
[[block]]
tasks = ["ca-gs"]
dims = [2]
controllers = ["small"]
seeds = 2
"""

#: The same experiment in two worlds: two groups of 2 runs, seeds 0 and 1 in both.
TWO_WORLDS_TOML = (
    TINY_TOML
    + """[[block]]
tasks = ["ca-gs"]
dims = [2]
controllers = ["small"]
seeds = 2
[block.world]
lateral_spread = 3.0
"""
)


def _check_phenotype(out: str, err: str, tmp: Path) -> None:
    assert "steer-" in out and err == ""


def _check_invalid(out: str, err: str, tmp: Path) -> None:
    assert out == "" and err.startswith("invalid: nonterminals remain")


def _check_csv(out: str, err: str, tmp: Path) -> None:
    header, *rows = out.strip().splitlines()
    assert "steer-dir" in header.split(",") and "steer-dir.fired" in header.split(",")
    assert len(rows) == 2


def _check_table(out: str, err: str, tmp: Path) -> None:
    assert "mean fitness" in out and err == ""


def _check_why(out: str, err: str, tmp: Path) -> None:
    assert "why" in out and "goal-seek" in out and "collision-avoidance" in out, out + err


def _check_done(out: str, err: str, tmp: Path) -> None:
    assert "2 of 2 runs finished" in out, out + err


def _check_frozen(out: str, err: str, tmp: Path) -> None:
    _check_done(out, err, tmp)
    assert "protocol: readme frozen from" in out and "readme.protocol.toml" in out, out


def _check_protocol(out: str, err: str, tmp: Path) -> None:
    import tomllib

    data = tomllib.loads(out)
    assert data["experiment"] == "readme" and len(data["rule"]) >= 8, out
    assert data["runs"] == {"ca-gs/2d/small": 2} and "2" in data["power_plan"]


def _check_protocol_written(out: str, err: str, tmp: Path) -> None:
    assert out.startswith("protocol of readme: ") and err == "", out + err
    _check_protocol((tmp / "written.protocol.toml").read_text(), "", tmp)


def _check_fused_evolve(out: str, err: str, tmp: Path) -> None:
    _check_evolve(out, err, tmp)
    assert out.startswith("ca-gs-ra/2d/full[ca-gs-ra, threshold@0.25]/seed0:"), out


def _check_planned(out: str, err: str, tmp: Path) -> None:
    assert out.startswith("readme: 2 runs\n  block[0]: 2 runs (1 tasks x 1 dims"), out + err


def _check_report(out: str, err: str, tmp: Path) -> None:
    assert out.startswith("report: ") and Path(out.split()[1]).exists()


def _check_worlds(out: str, err: str, tmp: Path) -> None:
    _check_report(out, err, tmp)
    text = Path(out.split()[1]).read_text()
    assert "each a world" in text and "#### C-R1, final performance" in text, text
    assert "| *equal-DOA composite* |" in text  # --replay stored the floor
    assert text.count("\ntuned\n") == 3  # --note, under each claim rule's table


def _check_no_why(out: str, err: str, tmp: Path) -> None:
    _check_report(out, err, tmp)
    assert "## Why figures" in Path(out.split()[1]).read_text()
    assert not list((tmp / "report" / "figures").glob("why_*"))


def _check_compare(out: str, err: str, tmp: Path) -> None:
    assert "| A: ca-gs 2D small, world.lateral_spread=1.2 | 2 |" in out, out + err
    assert "| B: ca-gs 2D small, world.lateral_spread=3.0 | 2 |" in out
    assert "Paired by seed over 2 pairs" in out


def _check_evolve(out: str, err: str, tmp: Path) -> None:
    assert "Best of Run: generation" in out and "written: " in out, out + err


def _check_written_set(out: str, err: str, tmp: Path) -> None:
    assert out.startswith("written: ") and "40 3D environments, 10 folds of 4" in out, out + err


def _check_written_twenty(out: str, err: str, tmp: Path) -> None:
    assert out.startswith("written: ") and "20 2D environments, 10 folds of 2" in out, out + err


def _check_best(out: str, err: str, tmp: Path) -> None:
    assert out.startswith("ca-gs/2d/full/seed1: folds train 1") and "Best of Run" in out, out


def _check_eight_folds(out: str, err: str, tmp: Path) -> None:
    first = "ca-gs/2d/full/seed1/train8folds: folds train 0 1 4 5 6 7 8 9, validation 2, test 3"
    assert out.startswith(first) and "Best of Run" in out, out


def _check_bench(out: str, err: str, tmp: Path) -> None:
    import json

    figures = json.loads(out)
    assert figures["machine"]["cores"] >= 1
    assert any(k.endswith("agent_steps_per_s") for k in figures)
    assert any(k.endswith("_seconds") for k in figures)


def _check_written(out: str, err: str, tmp: Path) -> None:
    assert out.startswith("written: ") and err == "", out + err


def _check_fll(out: str, err: str, tmp: Path) -> None:
    """The FLL file declares the primitive's variables and holds each of its rules."""
    text = (tmp / "gs.fll").read_text()
    rules = parse_ruleset(Path(PRIMITIVE).read_text(), PRIMITIVE).rules
    assert text.startswith("Engine: goal_seek_2d"), text[:200]
    for variable in ("InputVariable: goal_dir", "InputVariable: goal_arrival_time"):
        assert variable in text
    assert "OutputVariable: steer_dir" in text
    assert len(re.findall(r"^\s*rule: if ", text, re.MULTILINE)) == len(rules)


def _check_fcl_refused(out: str, err: str, tmp: Path) -> None:
    """FCL cannot say Center of Sums for the shipped primitive: one line, no file."""
    assert "FCL cannot express Center of Sums" in err and len(err.splitlines()) == 1, err
    assert not (tmp / "gs.fcl").exists()


def _check_text_export(out: str, err: str, tmp: Path) -> None:
    """The text export reads back as the ruleset it was made from."""
    shipped = parse_ruleset(Path(PRIMITIVE).read_text(), PRIMITIVE)
    assert parse_ruleset(out, "<stdout>") == shipped and err == ""


def _check_grammar(out: str, err: str, tmp: Path) -> None:
    assert out == (DATA / "grammars" / "ca-gs-3d-medium.bnf").read_text(), "not the shipped text"


def _check_grammar_over_a_hierarchy(out: str, err: str, tmp: Path) -> None:
    """The shipped hierarchy with the shipped primitive is the shipped grammar: only the
    header line, which names the files, differs."""
    header, _, body = out.partition("\n")
    shipped = (DATA / "grammars" / "ca-gs-ra-2d-small.bnf").read_text().partition("\n")[2]
    assert body == shipped and "goal-seek from goal-seek-2d.rules" in header, header


def _check_goalseek_episode(out: str, err: str, tmp: Path) -> None:
    import json

    # pinned: the shipped goal-seek primitive in shipped environment 5 (deterministic)
    result = json.loads(out)
    assert [(e["index"], e["outcome"], e["steps"]) for e in result["environments"]] == [
        (5, "goal", 496)
    ]
    assert result["mean_fitness"] == 143.38296741350806


def _check_shipped_environments(out: str, err: str, tmp: Path) -> None:
    shipped = REPO / "src" / "fuzzyevo" / "world" / "data" / "environments" / "goalseek-2d.json"
    assert out == shipped.read_text(), "not the shipped file"


def _check_csv_export(out: str, err: str, tmp: Path) -> None:
    import csv

    written = out.strip().splitlines()
    assert len(written) == 11 and all(line.endswith(".csv") for line in written), out + err
    with (tmp / "csv" / "generations.csv").open(newline="") as handle:
        rows = list(csv.reader(handle))
    assert rows[0][:3] == ["run_id", "generation", "best"] and len(rows) == 1 + 2 * 2
    with (tmp / "csv" / "runs.csv").open(newline="") as handle:
        runs = list(csv.DictReader(handle))
    assert sorted((r["seed"], r["status"]) for r in runs) == [("0", "done"), ("1", "done")]


#: export --digest of the finished readme.toml grid: deterministic, so pinned (if the
#: results change on purpose, the new lines are what `fuzzyevo export DB --digest`
#: prints). The grid's own tables only: the report examples add replays, surveys and
#: baselines to the same database, so those lines depend on which examples ran before.
READMETOML_DIGEST = """\
fee430e82bf66f1295f9cdfff117728ab03348f43b660c71c23dff740db25e0b  experiments
eeab7fcccbec0da1373feea3b5a1ef74cb166b8cf5b0c436e0c0027e86dd4e2f  runs
b6aa22b552662e813ef6d633138d6cd090279802b1b4945adef85411aff65796  generations
4f53cda18c2baa0c0354bb5f9a3ecbe5ed12ab4d8e11ba873c2f11161202b945  checkpoints
"""


def _check_digest(out: str, err: str, tmp: Path) -> None:
    # (test_reproduce_options compares export --digest with reproduce's results.digest)
    lines = out.splitlines(keepends=True)
    assert "".join(lines[:4]) == READMETOML_DIGEST and err == "", out + err
    names = [line.split()[1] for line in lines[4:]]
    assert names == ["replays", "initial_populations", "baselines", "all"], out
    assert all(re.fullmatch(r"[0-9a-f]{64}  [a-z_]+\n", line) for line in lines[4:]), out


#: the demo's output but its time (deterministic: seed 0)
DEMO = """mapped 50 random genomes (seed 0) through the Figure 3 grammar:
  rules per ruleset: min 1, median 3, max 13
the first ruleset:
  IF time-till-collision IS DISTANT THEN steer-speed IS MUCH_SLOWER
  IF time-till-collision IS DISTANT THEN steer-speed IS FASTER AND steer-dir IS SMALL_RIGHT AND \
steer-speed IS SLOWER
  IF collision-dir IS LEFT THEN steer-dir IS SMALL_RIGHT
  IF goal-arrival-time IS NOT NOT VERY VERY REAL_SOON AND goal-arrival-time IS DISTANT THEN \
steer-speed IS MUCH_SLOWER
  IF goal-dir IS BACK_RIGHT THEN steer-dir IS SMALL_RIGHT AND steer-dir IS CENTER
inferred 10000 states, each with its own ruleset, in TIME ms
  steer-dir fired in 58% of the states; mean |steer-dir| 0.158
"""


def _check_demo(out: str, err: str, tmp: Path) -> None:
    assert re.sub(r"in [0-9.]+ ms", "in TIME ms", out) == DEMO, out


def _check_html(out: str, err: str, tmp: Path) -> None:
    assert out.startswith("written: ") and "(1 episodes)" in out, out + err
    page = (tmp / "file.html").read_text()
    assert "plotly" in page and page.count('"type":"scatter') >= 1


#: (command line, stdin, exit status, output check) per command of the table, with
#: {grammar}, {primitive}, {composite}, {hierarchy}, {environments}: shipped files; {tmp}: a
#: fresh directory with readme.toml in it; {db}: a finished database of that experiment;
#: {worlds}: one of that experiment run in two worlds (two groups); {scheduler}: a running
#: Dask scheduler.
EXAMPLES: list[tuple[str, str | None, int, Callable[[str, str, Path], None]]] = [
    ("map {grammar} --codons 3,250,17", None, 0, _check_phenotype),
    (
        "map {grammar} --codons 3,250,17,8,1 --max-wraps 3 --codon-bits 8 "
        "--max-expansions 500 --max-count 10 --notation paper",
        None,
        0,
        _check_phenotype,
    ),
    ("map {grammar} --codons 3,250,17 --no-limits --wrapping ponyge2", None, 1, _check_invalid),
    ("infer {primitive}", "goal-dir,goal-arrival-time\n0.3,0.5\n-1,0\n", 0, _check_csv),
    ("export {primitive} --format fll --out {tmp}/gs.fll", None, 0, _check_fll),
    ("export {primitive} --format fcl --out {tmp}/gs.fcl", None, 2, _check_fcl_refused),
    ("export {primitive} --format text", None, 0, _check_text_export),
    ("grammar ca-gs --dims 3 --controller medium", None, 0, _check_grammar),
    (
        "grammar ca-gs-ra --controller small --hierarchy {hierarchy} --primitive "
        "goal-seek={primitive}",
        None,
        0,
        _check_grammar_over_a_hierarchy,
    ),
    (
        "simulate ca-gs --dims 2 --controller hierarchy --rules {composite} --envs 0-3 "
        "--world-preset compact --world max_steps=800 --plot {tmp}/paths.png",
        None,
        0,
        _check_table,
    ),
    ("simulate goalseek --controller primitive --envs 5 --json", None, 0, _check_goalseek_episode),
    (
        "simulate ca-gs-ra --dims 2 --hierarchy {hierarchy} --primitive goal-seek={primitive} "
        "--envs 0-1",
        None,
        0,
        _check_table,
    ),
    ("simulate ca-gs --environments {environments} --envs 0,9", None, 0, _check_table),
    (
        "view ca-gs --dims 2 --controller hierarchy --rules {composite} --envs 0-1 "
        "--world-preset compact --world max_steps=300 --html {tmp}/view.html",
        None,
        0,
        _check_written,
    ),
    (
        "view ca-gs-ra --dims 2 --hierarchy {hierarchy} --primitive goal-seek={primitive} "
        "--envs 0 --world max_steps=200 --html {tmp}/tree.html",
        None,
        0,
        _check_written,
    ),
    (
        "view ca-gs --environments {environments} --envs 9 --html {tmp}/file.html",
        None,
        0,
        _check_html,
    ),
    ("plot-rules {primitive} --out {tmp}/sets.svg", None, 0, _check_written),
    (
        "plot-rules {composite} --out {tmp}/rules.png --task ca-gs --dims 2 --controller "
        "hierarchy --envs 3 --world-preset compact",
        None,
        0,
        _check_written,
    ),
    ("simulate ca-gs --dims 3 --envs 0-1 --world max_steps=60 --why", None, 0, _check_why),
    (
        "simulate ca-gs --envs 0 --world max_steps=30 --why --json --animate {tmp}/episodes.gif",
        None,
        0,
        _check_why,
    ),
    ("run {tmp}/readme.toml --db {tmp}/run.db --workers 2 --quiet", None, 0, _check_done),
    ("run {tmp}/readme.toml --dry-run", None, 0, _check_planned),
    (
        "run {tmp}/readme.toml --db {tmp}/frozen.db --protocol {tmp}/readme.protocol.toml --quiet",
        None,
        0,
        _check_frozen,
    ),
    ("protocol {tmp}/readme.toml", None, 0, _check_protocol),
    (
        "protocol {tmp}/readme.toml --experiment readme --out {tmp}/written.protocol.toml",
        None,
        0,
        _check_protocol_written,
    ),
    (
        "simulate ca-gs-ra --envs 0-1 --fusion threshold --fusion-cut 0.4 --world max_steps=300",
        None,
        0,
        _check_table,
    ),
    (
        "evolve ca-gs-ra --controller full --generations 1 --population 4 --fusion threshold "
        "--fusion-cut 0.25 --world max_steps=300 --out {tmp}/fused.rules",
        None,
        0,
        _check_fused_evolve,
    ),
    ("run {tmp}/readme.toml --db {tmp}/dask.db --scheduler {scheduler}", None, 0, _check_done),
    ("report {db} --out {tmp}/report --experiment readme --replay", None, 0, _check_report),
    ("report {db} --out {tmp}/report --no-why", None, 0, _check_no_why),
    ("report {db} --out {tmp}/levels --robustness --replay", None, 0, _check_report),
    ("report {db} --out {tmp}/worlds --worlds read* --replay --note tuned", None, 0, _check_worlds),
    ("report {worlds} --compare spread=1.2 spread=3.0", None, 0, _check_compare),
    (
        "evolve ca-gs --dims 2 --controller large --seed 4 --generations 2 --population 6 "
        "--world-preset compact --world max_steps=900 --db {tmp}/evolve.db --out {tmp}/best.rules",
        None,
        0,
        _check_evolve,
    ),
    (
        "evolve ca-gs-ra --controller small --generations 2 --population 6 --hierarchy "
        "{hierarchy} --primitive goal-seek={primitive} --world max_steps=300 --out {tmp}/b.rules",
        None,
        0,
        _check_evolve,
    ),
    (
        "evolve ca-gs --controller full --seed 1 --generations 2 --population 4 "
        "--environments {environments}",
        None,
        0,
        _check_best,
    ),
    (
        "evolve ca-gs --controller full --seed 1 --generations 2 --population 4 --training-folds 8",
        None,
        0,
        _check_eight_folds,
    ),
    (
        "environments ca-gs-ra --dims 3 --generator resampled --seed 2 --world-preset compact "
        "--world obstacles_max=4 --out {tmp}/envs.json",
        None,
        0,
        _check_written_set,
    ),
    ("environments goalseek --dims 2", None, 0, _check_shipped_environments),
    (
        "environments ca-gs --generator resampled --count 20 --out {tmp}/twenty.json",
        None,
        0,
        _check_written_twenty,
    ),
    ("export {db} --csv {tmp}/csv", None, 0, _check_csv_export),
    ("export {db} --digest", None, 0, _check_digest),
    ("bench --json --repeats 1 --evolution", None, 0, _check_bench),
    ("demo", None, 0, _check_demo),
]

#: reproduce's options with a small preset in place of the quick grid (the quick grid
#: itself runs as the main job above).
REPRODUCE = "reproduce --quick --why --world-preset compact --out {tmp}/out --workers 1 --quiet"
REPRODUCE_DASK = "reproduce --quick --out {tmp}/out --scheduler {scheduler}"


def test_every_option_in_the_table_is_exercised():
    rows = table_rows()
    assert len(rows) >= 12
    examples = [*[e[0].split() for e in EXAMPLES], REPRODUCE.split(), REPRODUCE_DASK.split()]
    for row in rows:
        command = row.split()[1]
        used = set().union(*(_options(" ".join(a)) for a in examples if a[0] == command))
        missing = _options(row) - used
        assert not missing, f"{row}: no example uses {sorted(missing)}"
    assert {a[0] for a in examples} <= {row.split()[1] for row in rows}


@pytest.fixture(scope="module")
def scheduler():
    distributed = pytest.importorskip("distributed")
    # tcp, not the in-process transport: the examples' commands run in other processes
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", dashboard_address=None
    ) as cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def finished_db(tmp_path_factory):
    directory = tmp_path_factory.mktemp("finished")
    (directory / "readme.toml").write_text(TINY_TOML)
    db = directory / "results.db"
    assert main(["run", str(directory / "readme.toml"), "--db", str(db), "--quiet"]) == 0
    return db


@pytest.fixture(scope="module")
def worlds_db(tmp_path_factory):
    directory = tmp_path_factory.mktemp("worlds")
    (directory / "worlds.toml").write_text(TWO_WORLDS_TOML)
    db = directory / "results.db"
    assert main(["run", str(directory / "worlds.toml"), "--db", str(db), "--quiet"]) == 0
    return db


def _fill(
    line: str, tmp: Path, db: Path | None, address: str | None, worlds: Path | None = None
) -> list[str]:
    """The command line's arguments, placeholders filled in."""
    return line.format(
        grammar=GRAMMAR,
        primitive=PRIMITIVE,
        composite=COMPOSITE,
        hierarchy=HIERARCHY,
        environments=ENVIRONMENTS,
        tmp=tmp,
        db=db,
        worlds=worlds,
        scheduler=address,
    ).split()


#: bench at a reader's sizes takes minutes: the same command with small sizes
SMALL_BENCH = """
import sys
import fuzzyevo.bench as bench
bench.INFERENCE_STATES = 20_000
bench.SIMULATOR_BATCHES = (40,)
bench.EVOLUTION_GENERATIONS = 2
bench.EVOLUTION_POPULATION = 6
from fuzzyevo.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.fixture(scope="module")
def reader_cache(tmp_path_factory):
    """A numba cache of the reader's own: empty before the first example runs."""
    return tmp_path_factory.mktemp("reader-numba-cache")


@pytest.mark.slow
@pytest.mark.parametrize("example", EXAMPLES, ids=lambda e: " ".join(e[0].split()[:2]))
def test_table_examples(example, tmp_path, request, reader_cache):
    """Each example as a reader runs it: `fuzzyevo ...` in a fresh process."""
    line, stdin, status, check = example
    (tmp_path / "readme.toml").write_text(TINY_TOML)
    db = request.getfixturevalue("finished_db") if "{db}" in line else None
    worlds = request.getfixturevalue("worlds_db") if "{worlds}" in line else None
    address = request.getfixturevalue("scheduler") if "{scheduler}" in line else None
    args = _fill(line, tmp_path, db, address, worlds)
    command = [fuzzyevo(), *args]
    if line.startswith("bench"):
        command = [sys.executable, "-c", SMALL_BENCH, *args]
    if "--protocol" in line:  # the reader wrote it first, with the command of the next row
        protocol = tmp_path / "readme.protocol.toml"
        assert main(["protocol", str(tmp_path / "readme.toml"), "--out", str(protocol)]) == 0
    environment = {
        **os.environ,
        "NUMBA_CACHE_DIR": str(reader_cache),
        "PYTHONPATH": os.pathsep.join(
            [str(REPO / "src"), *filter(None, [os.environ.get("PYTHONPATH")])]
        ),
    }
    result = subprocess.run(
        command,
        input=stdin,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=environment,
        timeout=1800,
    )
    out, err = result.stdout, result.stderr
    assert result.returncode == status, err
    assert "Traceback" not in err
    check(out, err, tmp_path)
    for arg in args if status == 0 else ():  # a refusal writes nothing (its check says so)
        if arg.startswith(str(tmp_path)) and arg.endswith(
            (".fll", ".png", ".rules", ".json", ".html", ".svg")
        ):
            assert Path(arg).stat().st_size > 0, arg


@pytest.mark.slow
@pytest.mark.parametrize("line", [REPRODUCE, REPRODUCE_DASK], ids=["workers", "dask"])
def test_reproduce_options(line, tmp_path, capsys, monkeypatch, request):
    import fuzzyevo.reproduce as reproduce_module
    from fuzzyevo.experiment.grid import parse_experiment

    monkeypatch.setattr(
        reproduce_module,
        "load_preset",
        lambda name, world=None: parse_experiment(TINY_TOML, "readme.toml", world),
    )
    address = request.getfixturevalue("scheduler") if "{scheduler}" in line else None
    assert main(_fill(line, tmp_path, None, address)) == 0
    out = capsys.readouterr().out
    assert "readme: 2 of 2 runs finished" in out
    world = "compact" if "--world-preset compact" in line else "paper"
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"World: the `{world}` preset" in report
    # the quick report leaves the why figures out unless asked (--why)
    why = list((tmp_path / "out" / "figures").glob("why_*.png"))
    assert bool(why) == ("--why" in line) == ("## Why figures" not in report), why
    digest = (tmp_path / "out" / "results.digest").read_text()
    assert digest.count("\n") == 8
    # export --digest gives the text reproduce wrote beside the database
    capsys.readouterr()
    assert main(["export", str(tmp_path / "out" / "results.db"), "--digest"]) == 0
    assert capsys.readouterr().out == digest


# ---------------------------------------------------------------- inline commands

INLINE_COMMAND = re.compile(r"`((?:fuzzyevo|python -m) [^`]+)`")

#: Every command quoted inline in the pages' prose, and the test here that runs it.
INLINE = {
    (
        "fuzzyevo simulate ca-gs-ra --dims 2 --rules docs/media/ca-gs-ra-2d-full-evolved.rules "
        "--envs 20-21 --animate docs/media/ca-gs-ra-2d-evolved.gif"
    ): "test_the_opening_animation_command",
    "fuzzyevo report DB --out DIR": "test_table_examples",
    "fuzzyevo report DB --compare A B": "test_table_examples",
    "fuzzyevo report DB --robustness": "test_table_examples",
    "fuzzyevo report DB --robustness --replay --out DIR": "test_table_examples",
    "fuzzyevo reproduce": "test_the_whole_reproduction_starts_and_stops_cleanly",
    "fuzzyevo export RULES --format text": "test_table_examples",
    "fuzzyevo export": "test_table_examples",
    "python -m pytest tests/unit/behaviors/test_behaviors.py -k baselines": (
        "test_the_baselines_command"
    ),
    "fuzzyevo bench": "test_table_examples",
    "fuzzyevo reproduce --workers 2": "test_the_paper_grid_starts_on_two_workers",
    "fuzzyevo bench --evolution": "test_table_examples",
    "fuzzyevo environments TASK --dims 2 --out walls.json": "test_table_examples",
    "fuzzyevo simulate ca-gs --dims 3 --why": "test_table_examples",
    "fuzzyevo bench --breakdown hierarchy_ca_gs_ra_2d hierarchy_ca_gs_ra_3d": (
        "test_the_breakdown_command"
    ),
    "python -m fuzzyevo.rl.throughput --seconds 5 --action-repeat 4": (
        "test_the_throughput_command_with_action_repeat"
    ),
}


@pytest.mark.slow
def test_the_breakdown_command(monkeypatch, capsys):
    """The breakdown prints, per case, the whole step as a share of the reference loop
    and a line per piece. Its doubled copies of the loop take minutes to compile
    (tests/unit/cli/test_bench_breakdown.py holds one to the loop, to the bit); here
    every copy is the loop itself."""
    import fuzzyevo.bench_breakdown as breakdown
    from fuzzyevo.world import sensors
    from fuzzyevo.world.episode import user_kernels

    monkeypatch.setattr(
        breakdown, "kernel_with", lambda piece: user_kernels(sensors.user_sensors())
    )
    command = next(c for c in INLINE if "--breakdown" in c).split()
    assert main([*command[1:], "--repeats", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    heads = [line for line in out if "ns per agent-step" in line]
    assert [h.split(",")[0] for h in heads] == command[3:]
    assert all("of the reference loop" in h for h in heads)
    pieces = [line.split()[0] for line in out if line.startswith("  ")]
    assert pieces == [*breakdown.PIECES, "control", "unnamed"] * 2  # "control bookkeeping"


@pytest.mark.slow
def test_the_throughput_command_with_action_repeat(capsys):
    """The throughput command with action repeat (0.2 s a rate): its header says so and
    it prints every rate."""
    pytest.importorskip("stable_baselines3")
    from fuzzyevo.rl import throughput

    words = next(c for c in INLINE if "--action-repeat" in c).split()
    assert words[:3] == ["python", "-m", "fuzzyevo.rl.throughput"]
    args = words[3:]
    args[args.index("--seconds") + 1] = "0.2"
    assert throughput.main(args) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "action repeat 4" in lines[0] and len(lines) == 10


@pytest.mark.slow
def test_the_opening_animation_command(tmp_path, capsys):
    """The README's first picture, made again as its caption says (into a fresh file)."""
    command = next(c for c in INLINE if "--animate" in c).split()
    out = tmp_path / "again.gif"
    command[command.index("--animate") + 1] = str(out)
    rules = command.index("--rules") + 1
    command[rules] = str(REPO / command[rules])
    assert main(command[1:]) == 0
    assert "goal 100%" in capsys.readouterr().out
    from PIL import Image

    with (
        Image.open(out) as again,
        Image.open(REPO / "docs/media/ca-gs-ra-2d-evolved.gif") as shipped,
    ):
        assert again.n_frames == shipped.n_frames > 100


def test_every_inline_command_is_run_here():
    quoted = {c for c in INLINE_COMMAND.findall(TEXT) if not c.startswith("fuzzyevo.")}
    table = {row for row in table_rows()}
    assert quoted - table == set(INLINE), (quoted - table) ^ set(INLINE)
    names = {name for name in globals() if name.startswith("test_")}
    assert set(INLINE.values()) <= names


@pytest.mark.slow
def test_the_baselines_command():
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "tests/unit/behaviors/test_behaviors.py",
            "-k",
            "baselines",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-2000:]
    assert re.search(r"\d+ passed", result.stdout)


@pytest.mark.slow
def test_the_paper_grid_starts_on_two_workers(tmp_path):
    _long_reproduce(tmp_path, "--workers", "2", "--out", "paper", out="paper")
