"""Defects a new user met trying the tools: each test failed on the code before its fix."""

from pathlib import Path

import pytest
from repo import REPO

from fuzzyevo.cli import main
from fuzzyevo.errors import RulesetSyntaxError
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.serialization import load_ruleset, loads

DATA = REPO / "src" / "fuzzyevo" / "behaviors" / "data"
SHIPPED_RULES = sorted(DATA.glob("*/*.rules"))


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_there_are_shipped_rulesets():
    assert {p.parent.name for p in SHIPPED_RULES} == {"primitives", "examples"}
    assert len(SHIPPED_RULES) == 18


@pytest.mark.parametrize("path", SHIPPED_RULES, ids=lambda p: p.name)
def test_every_shipped_ruleset_exports_and_reads_back(path, tmp_path, capsys):
    """Primitives set their own priority, which a Small composite reads: export once
    refused them ('collision-avoidance-priority is an input')."""
    original = load_ruleset(path)
    # FCL cannot say Center of Sums (IEC 61131-7 has no unbounded sum) and refuses in
    # one line (tests/unit/fuzzy/test_fcl.py); FLL, which fuzzylite reads, can
    for fmt in ("json", "fll", "text", "phenotype"):
        out = tmp_path / f"x.{fmt}"
        code, _, err = run(capsys, "export", path, "--format", fmt, "--out", out)
        assert code == 0 and err == "", err
        assert out.stat().st_size > 0
    assert loads((tmp_path / "x.json").read_text()) == original
    assert parse_ruleset((tmp_path / "x.text").read_text()) == original


def test_a_priority_keeps_one_role_within_a_ruleset():
    with pytest.raises(RulesetSyntaxError, match="is an output: it cannot be tested"):
        parse_ruleset(
            "IF time-till-collision IS NOW THEN collision-avoidance-priority IS HIGH\n"
            "IF collision-avoidance-priority IS HIGH THEN steer-dir IS LEFT\n"
        )
    composite = parse_ruleset(
        "IF collision-avoidance-priority IS HIGH THEN collision-avoidance-doa IS HIGH\n"
    )
    assert [v.name for v in composite.inputs] == ["collision-avoidance-priority"]


@pytest.mark.parametrize(
    ("args", "prefix"),
    [
        (["--nonsense"], "fuzzyevo: error: "),
        (["map", "g.bnf"], "fuzzyevo map: error: "),
        (["simulate", "ca-gs", "--dims", "4"], "fuzzyevo simulate: error: "),
    ],
)
def test_argument_errors_have_one_prefix(capsys, args, prefix):
    code, out, err = run(capsys, *args)
    assert code == 2 and out == ""
    assert err.startswith(prefix) and err.count("fuzzyevo") == 1, err
    assert err.count("\n") == 1


def test_negative_codons_are_named_not_taken_for_an_option(tmp_path, capsys):
    grammar = DATA / "grammars" / "ca-gs-2d-small.bnf"
    code, _, err = run(capsys, "map", grammar, "--codons", "-5,3")
    assert code == 2
    assert err.strip() == "fuzzyevo: error: --codons: item 1 (-5) is negative; codons are 0 or more"
    code, _, err = run(capsys, "map", grammar, "--codons", "3,-5")
    assert code == 2 and "item 2 (-5) is negative" in err


def test_evolve_stores_writes_and_resumes(tmp_path, capsys):
    """evolve --db crashed (TypeError); --out and --world are new."""
    db, out = tmp_path / "e.db", tmp_path / "best.rules"
    args = [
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
        "--world",
        "max_steps=700",
        "--db",
        db,
        "--out",
        out,
    ]
    code, first, err = run(capsys, *args)
    assert code == 0, err
    assert "\n   2 " in first and "Best of Run: generation" in first
    text = out.read_text()
    assert text.startswith("# Best of Run of fuzzyevo evolve ca-gs/2d/small/seed1")
    assert "--world max_steps=700" in text.splitlines()[0]
    # the file stands alone: simulate and export read it, and it scores the stored test
    testing = float(first.split("testing ")[1].split()[0].rstrip(")"))
    code, report, err = run(
        capsys, "simulate", "ca-gs", "--rules", out, "--envs", "12-15", "--world", "max_steps=700"
    )
    assert code == 0, err
    assert f"mean fitness {testing:.2f}" in report
    code, _, err = run(capsys, "export", out, "--format", "json")
    assert code == 0, err
    # a second call finds the run done and prints the same table and result
    code, second, err = run(capsys, *args)
    assert code == 0 and second == first, err
    assert db.exists() and not Path(f"{db}-wal").exists()


def test_evolve_checks_its_output_path_before_running(tmp_path, capsys):
    code, out, err = run(
        capsys, "evolve", "ca-gs", "--controller", "full", "--out", tmp_path / "no" / "x.rules"
    )
    assert code == 2 and "no such directory" in err and out == ""


@pytest.mark.slow
def test_a_finished_grid_and_its_report_leave_the_database_one_file(tmp_path, capsys):
    from grids import TINY

    (tmp_path / "tiny.toml").write_text(TINY)
    db = tmp_path / "out" / "results.db"
    assert (
        main(["run", str(tmp_path / "tiny.toml"), "--db", str(db), "--workers", "1", "--quiet"])
        == 0
    )
    assert sorted(p.name for p in db.parent.iterdir()) == ["results.db"]
    assert main(["report", str(db), "--out", str(tmp_path / "report"), "--replay"]) == 0
    assert sorted(p.name for p in db.parent.iterdir()) == ["results.db"]
    capsys.readouterr()
    assert main(["export", str(db), "--digest"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[1] for line in lines][-1] == "all" and len(lines[0].split()[0]) == 64
    assert sorted(p.name for p in db.parent.iterdir()) == ["results.db"]
