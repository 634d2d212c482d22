"""The command line: outputs, exit codes, one-line errors."""

import subprocess
import sys

import pytest
from test_grammar import FIGURE_3

from fuzzyevo.cli import main

RULES = "IF goal-dir IS LEFT THEN steer-dir IS LEFT\nIF goal-dir IS RIGHT THEN steer-dir IS RIGHT\n"


@pytest.fixture
def files(tmp_path):
    (tmp_path / "g.bnf").write_text(FIGURE_3)
    (tmp_path / "r.rules").write_text(RULES)
    return tmp_path


def run(capsys, *args, stdin=None, monkeypatch=None):
    if stdin is not None:
        import io

        monkeypatch.setattr(sys, "stdin", io.StringIO(stdin))
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_map_prints_the_phenotype(files, capsys):
    code, out, err = run(capsys, "map", str(files / "g.bnf"), "--codons", "2,6,1,3,2")
    assert code == 0 and err == ""
    assert out.strip() == "goal-arrival-time( REAL_SOON ) steer-dir( CENTER )"


def test_map_reports_invalid_genomes_with_status_1(files, capsys):
    code, out, err = run(
        capsys, "map", str(files / "g.bnf"), "--codons", "0", "--no-limits", "--max-wraps", "0"
    )
    assert code == 1 and out == "" and "invalid" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["map", "MISSING.bnf", "--codons", "1"], "MISSING.bnf: cannot read"),
        (["map", "{g}", "--codons", "1,x"], "item 2"),
        (["map", "{g}", "--codons", "999"], "does not fit"),
        (["map", "{g}", "--codons", "1", "--max-wraps", "-1"], "max_wraps"),
        (["map", "{g}"], "required"),
        (["map", "{dir}", "--codons", "1"], "is a directory"),
        (["infer", "{bad}"], "bad.rules:1:4: unknown variable"),
        (["export", "{r}", "--format", "yaml"], "invalid choice"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_input_gives_one_line_and_status_2(files, capsys, args, message):
    (files / "bad.rules").write_text("IF nope IS X THEN steer-dir IS LEFT\n")
    args = [
        a.format(g=files / "g.bnf", r=files / "r.rules", bad=files / "bad.rules", dir=files)
        for a in args
    ]
    code, out, err = run(capsys, *args)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and message in err
    assert "Traceback" not in err


def test_infer_reads_csv_and_writes_outputs_and_flags(files, capsys, monkeypatch):
    code, out, err = run(
        capsys,
        "infer",
        str(files / "r.rules"),
        stdin="id,goal-dir\n1,-0.3\n2,0.0\n",
        monkeypatch=monkeypatch,
    )
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0] == "steer-dir,steer-dir.fired"
    value, flag = lines[1].split(",")
    assert float(value) < -0.5 and flag == "1"
    assert lines[2] == "0.0,0"


@pytest.mark.parametrize(
    ("stdin", "message"),
    [
        ("x\n1\n", "no column goal-dir"),
        ("goal-dir\nabc\n", "<stdin>:2: column goal-dir"),
        ("goal-dir\nnan\n", "not finite"),
        ("goal-dir,x\n1\n", "1 fields"),
        ("", "no CSV header"),
    ],
)
def test_infer_rejects_bad_csv(files, capsys, monkeypatch, stdin, message):
    code, out, err = run(
        capsys, "infer", str(files / "r.rules"), stdin=stdin, monkeypatch=monkeypatch
    )
    assert code == 2 and message in err and out == ""


def test_export_formats_round_trip(files, capsys):
    code, json_text, _ = run(capsys, "export", str(files / "r.rules"), "--format", "json")
    assert code == 0 and '"center-of-sums"' in json_text
    (files / "r.json").write_text(json_text)
    code, text, _ = run(capsys, "export", str(files / "r.json"), "--format", "text")
    assert code == 0 and "INPUT goal-dir -1 1" in text and "IF goal-dir IS LEFT" in text
    code, _, _ = run(
        capsys, "export", str(files / "r.json"), "--format", "fcl", "--out", str(files / "r.fcl")
    )
    assert code == 0 and (files / "r.fcl").read_text().startswith("FUNCTION_BLOCK r")
    code, _, err = run(
        capsys, "export", str(files / "r.rules"), "--out", str(files / "missing-dir" / "x.json")
    )
    assert code == 2 and "cannot write" in err
    assert not (files / "missing-dir").exists()


@pytest.mark.slow
def test_the_installed_command_runs_the_demo():
    result = subprocess.run(
        [sys.executable, "-m", "fuzzyevo.cli", "demo"], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr
    assert "mapped 50 random genomes" in result.stdout


def test_grammar_prints_the_shipped_grammar(capsys):
    from fuzzyevo.behaviors.grammars import shipped_grammar_text

    code, out, _ = run(capsys, "grammar", "ca-gs-ra", "--dims", "3", "--controller", "medium")
    assert code == 0 and out == shipped_grammar_text("ca-gs-ra", 3, "medium")
    code, _, err = run(capsys, "grammar", "goalseek", "--controller", "full")
    assert code == 2 and "no controller 'full'" in err


@pytest.mark.slow
def test_simulate_reports_and_plots(tmp_path, capsys):
    import json

    code, out, err = run(
        capsys, "simulate", "ca-gs", "--envs", "0-3", "--json", "--plot", str(tmp_path / "t.png")
    )
    assert code == 0, err
    data = json.loads(out)
    assert [e["index"] for e in data["environments"]] == [0, 1, 2, 3]
    assert set(data["environments"][0]) == {"index", "outcome", "steps", "fitness"}
    assert data["mean_fitness"] == pytest.approx(
        sum(e["fitness"] for e in data["environments"]) / 4
    )
    assert (tmp_path / "t.png").stat().st_size > 10_000
    code, out, _ = run(capsys, "simulate", "goalseek", "--controller", "primitive", "--envs", "5")
    assert code == 0 and "goal" in out and "mean fitness" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["simulate", "ca-gs", "--envs", "0-40"], "outside 0-39"),
        (["simulate", "ca-gs", "--envs", "x"], "not an index"),
        (["simulate", "ca-gs", "--world", "max_turn=-1"], "max_turn must be positive"),
        (["simulate", "ca-gs", "--world", "warp=9"], "--world: unknown world parameter 'warp'"),
        (["simulate", "ca-gs", "--world", "warp"], "--world: 'warp' is not NAME=VALUE"),
        (["simulate", "ca-gs", "--rules", "{r}"], "unknown variable"),
        (["simulate", "ca-gs", "--controller", "monolithic"], "--rules is required"),
        (["simulate", "ca-gs", "--rules", "missing.rules"], "missing.rules: cannot read"),
        (["simulate", "nowhere"], "unknown task"),
    ],
)
def test_simulate_bad_input(tmp_path, capsys, args, message):
    (tmp_path / "r.rules").write_text("IF runaway-strength IS HIGH THEN goal-seek-doa IS ZERO\n")
    args = [a.format(r=tmp_path / "r.rules") for a in args]
    code, out, err = run(capsys, *args)
    assert code == 2 and out == "" and message in err and len(err.strip().splitlines()) == 1


def test_bench_report_formats_rates_and_seconds():
    from fuzzyevo.bench import format_report

    text = format_report(
        {"machine": {"cores": 2}, "a_per_s": 2_500_000.0, "evolution_run_x_seconds": 5.25}
    )
    lines = text.splitlines()
    assert lines[1].split()[-2:] == ["2.50", "M"]
    assert lines[2].split()[-2:] == ["5.25", "s"]
