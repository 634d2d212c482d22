"""report.rl_field: the times to effective (censoring), the floors read from baselines,
and the section and figures drawn from hand-made runs."""

import numpy as np

from fuzzyevo.report.rl import Configuration, Curve
from fuzzyevo.report.rl_field import field_section, floors, times_to_effective
from fuzzyevo.report.rl_statistics import iqm
from fuzzyevo.store.queries import BaselineRow


def curve(seed: int, validation: list[float], test: float) -> Curve:
    steps = 1000.0 * np.arange(len(validation))  # the first point at agent-step 0
    return Curve(seed, steps, np.array(validation), test, 1.0)


PPO = Configuration(
    "PPO doa",
    "ca-gs-ra",
    2,
    (
        curve(0, [10, 135, 140], 131.0),  # effective at 1000
        curve(1, [10, 20, 30], 40.0),  # never: censored at 2000
        curve(2, [140, 100, 120], 125.0),  # effective at step 0 (untrained)
    ),
)
GE = Configuration(
    "GE full",
    "ca-gs-ra",
    2,
    tuple(curve(s, [50, 90, 131, 150], 140.0 + s) for s in range(4)),
)


def baseline(kind: str, seed: int, validation: float, test: float) -> BaselineRow:
    return BaselineRow(
        "ca-gs-ra", 2, kind, seed, seed, seed + 1, seed + 2, "", 0.0, validation, test, 0.5, "[]"
    )


BASELINES = [baseline("constant", s, 100.0 + s, 110.0 + s) for s in range(3)]
BASELINES += [baseline("example", 0, 150.0, 150.0)]  # not a floor


def test_a_run_that_never_gets_there_is_censored_at_its_last_evaluation():
    durations, observed = times_to_effective(PPO)
    np.testing.assert_array_equal(durations, [1000, 2000, 0])
    np.testing.assert_array_equal(observed, [True, False, True])


def test_the_floors_are_the_constant_baselines_by_world():
    found = floors(BASELINES)
    assert list(found) == ["best constant composite"]
    np.testing.assert_array_equal(found["best constant composite"]["test"]["ca-gs-ra 2D"],
                                  [110, 111, 112])  # fmt: skip
    np.testing.assert_array_equal(
        found["best constant composite"]["validation"]["ca-gs-ra 2D"], [100, 101, 102]
    )


def test_the_section_and_its_figures(tmp_path):
    text = field_section([GE, PPO], BASELINES, tmp_path, np.random.default_rng(0))
    # the IQM of GE's 4 runs (140..143: floor(4/4) = 1 dropped each end) is 141.5;
    # PPO's 3 runs drop none: mean(131, 40, 125) = 98.7
    assert iqm([140, 141, 142, 143]) == 141.5
    assert "| GE full | 4 | 141.5 [" in text and "| PPO doa | 3 | 98.7 [" in text
    assert "| *best constant composite* | 3 | 111.0 [" in text
    # every GE run beats every PPO run on testing: P = 1, and its interval too
    assert "| GE full | — | 1.00 [1.00, 1.00] |" in text
    # PPO over the constant floor (110, 111, 112): 131 and 125 beat all 3, 40 none: 6/9
    assert "| PPO doa | 0.00 [0.00, 0.00] | — | 0.67 [" in text
    # PPO: 2 of 3 reach it (at 0 and 1000), one censored at 2000: S = 2/3 at 0, 1/3 at
    # 1000, so the median is 1000; GE's 4 runs all reach it at 2000
    assert "| PPO doa | 3 | 2 | 1 | 1,000 [" in text
    assert "| GE full | 4 | 4 | 0 | 2,000 [2,000, 2,000] |" in text
    for name in ("rl_profile", "rl_survival_ca-gs-ra_2d"):
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
        assert f"figures/{name}.png" in text


def test_a_floor_given_by_the_caller_and_one_effective_from_step_zero(tmp_path):
    equal = {"equal-DOA composite": {"test": {"ca-gs-ra 2D": np.array([122.7])},
                                     "validation": {"ca-gs-ra 2D": np.array([135.0])}}}  # fmt: skip
    text = field_section([PPO], [], tmp_path, np.random.default_rng(0), extra_floors=equal)
    assert "| *equal-DOA composite* | 1 | 122.7 [122.7, 122.7] |" in text
