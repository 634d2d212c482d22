"""Claim rules fixed before the data (report/protocol.py, store/protocols.py): the
protocol a version writes, the power plan's numbers by their formulas, the protocol
stored with the first run and never replaced, a file edited after the first run or
written for another grid refused in one line with nothing written, and the report
marking each verdict whose rule is not the stored one."""

import math
import sqlite3
import tomllib

import pytest
from grids import TINY
from scipy.stats import norm

from fuzzyevo.cli import main
from fuzzyevo.experiment.grid import parse_experiment
from fuzzyevo.experiment.runner import run_experiment
from fuzzyevo.report import write_report
from fuzzyevo.report.claims import CLAIMS
from fuzzyevo.report.protocol import (
    CHANGED,
    changed_rules,
    experiment_protocol,
    freeze,
    power_plan,
)
from fuzzyevo.store import Store


def tiny():
    return parse_experiment(TINY, "tiny.toml")


def test_the_protocol_holds_every_rule_the_runs_and_the_plan():
    text = experiment_protocol(tiny())
    assert text == experiment_protocol(tiny())  # the same rules and grid: the same text
    data = tomllib.loads(text)
    assert data["experiment"] == "tiny" and data["format"] == 1
    assert [r["claim"] for r in data["rule"]] == list(range(1, len(CLAIMS) + 1))
    assert all(r["rule"] and r["title"] for r in data["rule"])
    assert data["runs"] == {
        "ca-gs/2d/full": 2,
        "ca-gs/2d/monolithic": 2,
        "goalseek/2d/primitive": 1,
    }
    assert set(data["power_plan"]) == {"1", "2"}
    # another grid is another protocol
    assert (
        experiment_protocol(parse_experiment(TINY.replace("seeds = 2", "seeds = 3"), "t")) != text
    )


def test_the_power_plan_is_its_formulas():
    """By hand, at n = 30, sigma 40, alpha 0.05, power 0.8, margin 10."""
    n_eff = 3 * 30 / math.pi
    z = norm.ppf
    plan = power_plan(30)
    assert plan["mde_two_sided"] == pytest.approx(
        (z(0.975) + z(0.8)) * 40 / math.sqrt(n_eff), abs=1e-3
    )
    assert plan["mde_one_sided"] == pytest.approx(
        (z(0.95) + z(0.8)) * 40 / math.sqrt(n_eff), abs=1e-3
    )
    tost = 2 * norm.cdf(10 * math.sqrt(n_eff) / 40 - z(0.95)) - 1
    assert plan["tost_power_at_10_points"] == max(round(tost, 3), 0.0) == 0.0  # not at 30 seeds
    need = math.pi / 3 * ((z(0.95) + z(0.9)) * 40 / 10) ** 2
    assert plan["tost_seeds_for_10_points"] == math.ceil(need) == 144
    # claim 5's margin at 30 seeds: the one TOST shows with power 0.8 there
    margin = (z(0.95) + z(0.9)) * 40 / math.sqrt(n_eff)
    assert plan["equivalence_margin"] == round(margin, 1) == 21.9
    power_there = 2 * norm.cdf(margin * math.sqrt(n_eff) / 40 - z(0.95)) - 1
    assert power_there == pytest.approx(0.8, abs=1e-9)
    big = power_plan(400)
    assert big["tost_power_at_10_points"] > 0.8 and big["mde_two_sided"] < 6
    assert big["equivalence_margin"] == 10.0  # never below the floor


def test_a_changed_rule_is_found_and_only_that_one():
    text = experiment_protocol(tiny())
    assert changed_rules(text) == {}
    data = tomllib.loads(text)
    third = data["rule"][2]["rule"]
    edited = text.replace(third.replace('"', '\\"')[:40], "holds always, whatever" + " " * 0, 1)
    assert edited != text
    changed = changed_rules(edited)
    assert list(changed) == [3] and "the protocol's rule was: holds always" in changed[3]


def test_the_protocol_is_stored_with_the_first_run_and_never_replaced(tmp_path):
    db = tmp_path / "r.db"
    experiment = tiny()
    line = freeze(experiment, db)
    assert line.startswith("protocol: tiny frozen from this version's rules")
    with Store(db) as store:
        stored = store.protocol("tiny")
        assert stored is not None and stored.text == experiment_protocol(experiment)
        with pytest.raises(ValueError, match="has a protocol already"):
            store.store_protocol("tiny", "other")
    assert "decided by the rules stored with its first run" in freeze(experiment, db)


def test_runs_started_before_protocols_keep_none(tmp_path, capsys):
    db = tmp_path / "old.db"
    run_experiment(tiny(), str(db), workers=1)  # as a version before protocols did
    assert "none stored for tiny" in freeze(tiny(), db)
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    protocol = tmp_path / "p.toml"
    assert main(["protocol", str(path), "--out", str(protocol)]) == 0
    before = db.read_bytes()
    code = main(["run", str(path), "--db", str(db), "--protocol", str(protocol), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "started before any protocol was stored" in err[0]
    assert db.read_bytes() == before


def test_run_refuses_an_edited_or_foreign_protocol_in_one_line_and_writes_nothing(tmp_path, capsys):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    protocol = tmp_path / "p.toml"
    assert main(["protocol", str(path), "--out", str(protocol)]) == 0
    db = tmp_path / "r.db"
    args = ["run", str(path), "--db", str(db), "--protocol", str(protocol), "--quiet"]
    assert main(args) == 0
    assert "protocol: tiny frozen from" in capsys.readouterr().out
    protocol.write_text(protocol.read_text().replace("alpha = 0.05", "alpha = 0.1"))
    before = db.read_bytes()
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "p.toml: edited after the first run of 'tiny'" in err[0]
    assert db.read_bytes() == before
    other = tmp_path / "other.toml"
    other.write_text(TINY.replace('name = "tiny"', 'name = "other"'))
    fresh = tmp_path / "fresh.db"
    assert (
        main(["run", str(other), "--db", str(fresh), "--protocol", str(protocol), "--quiet"]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the protocol of 'tiny', not of 'other'" in err[0]
    assert not fresh.exists()
    path.write_text(TINY.replace("seeds = 2", "seeds = 4"))  # the grid grew after the protocol
    assert main(["run", str(path), "--db", str(fresh), "--protocol", str(protocol), "--quiet"]) == 2
    assert "experiment_sha256: the experiment file changed" in capsys.readouterr().err
    assert not fresh.exists()


def test_the_report_marks_each_verdict_whose_rule_changed_after_the_data(tmp_path):
    db = tmp_path / "r.db"
    experiment = tiny()
    freeze(experiment, db)
    run_experiment(experiment, str(db), workers=1)
    report = write_report(db, tmp_path / "same", why=False).read_text()
    assert "The rules were frozen with the first run" in report
    assert f"({CHANGED}: " not in report
    # the rule of claim 1 as if a later version had changed it after these runs
    connection = sqlite3.connect(db)
    (value,) = connection.execute("SELECT value FROM meta WHERE key = 'protocol:tiny'").fetchone()
    first = tomllib.loads(experiment_protocol(experiment))["rule"][0]["rule"]
    connection.execute(
        "UPDATE meta SET value = ? WHERE key = 'protocol:tiny'",
        (value.replace(first[:30], "an older rule, ", 1),),
    )
    connection.commit()
    connection.close()
    report = write_report(db, tmp_path / "changed", why=False).read_text()
    assert report.count(f"({CHANGED}: ") >= 1
    marked = [line for line in report.splitlines() if CHANGED in line and line.startswith("**1.")]
    assert marked and "an older rule" in marked[0]
    assert not any(CHANGED in line for line in report.splitlines() if line.startswith("**2."))


def test_protocol_of_a_file_of_several_experiments_needs_one_named(tmp_path, capsys):
    path = tmp_path / "two.toml"
    path.write_text(
        TINY + '[[block]]\ntasks = ["ca-gs"]\ndims = [3]\ncontrollers = ["full"]\nseeds = 1\n'
        'experiment = "second"\n'
    )
    assert main(["protocol", str(path)]) == 2
    assert "choose one with --experiment NAME" in capsys.readouterr().err
    assert main(["protocol", str(path), "--experiment", "second"]) == 0
    assert 'experiment = "second"' in capsys.readouterr().out
