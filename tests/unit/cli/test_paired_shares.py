"""studies/performance/paired_shares.py: the many-pairs share of the reference that
tells one kernel change from another (docs/performance.md quotes it)."""

from __future__ import annotations

import pytest
from repo import REPO, load_script

from fuzzyevo.bench import bench_case

paired = load_script(REPO / "studies" / "performance" / "paired_shares.py")


def test_the_checksum_is_the_cases_fitness_and_each_pair_gives_a_share(capsys):
    controller, rulesets, envs, params = bench_case("monolithic_30_rules_2d", 200)
    checksum = float(controller.run(rulesets, envs, params).fitness.sum()).hex()
    paired.main(["monolithic_30_rules_2d", "--pairs", "2"])
    line = capsys.readouterr().out.strip()
    assert line.startswith("monolithic_30_rules_2d: ")
    assert "(median of 2 pairs," in line
    assert line.endswith(f"fitness checksum {checksum}")
    share = float(line.split(": ")[1].split(" ")[0])
    assert share > 0


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["hierarchy_ca_gs_2d"], "no bench case 'hierarchy_ca_gs_2d'"),
        (["--pairs", "0"], "at least 1"),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(argv, says, capsys):
    with pytest.raises(SystemExit) as stop:
        paired.main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1, err
