"""bench: how a rate is measured (on a clock the test drives) and how figures are
reported as shares of the reference loop measured in the same run. No timing here."""

import pytest

from fuzzyevo import bench


class FakeClock:
    """perf_counter returning the times it was given, one per call."""

    def __init__(self, *times: float) -> None:
        self.times = list(times)

    def perf_counter(self) -> float:
        return self.times.pop(0)


def test_the_rate_is_items_over_the_median_of_the_timed_calls(monkeypatch):
    calls = []
    # three timed calls taking 2 s, 10 s and 4 s: the median is 4 s
    monkeypatch.setattr(bench, "time", FakeClock(0, 2, 10, 20, 30, 34))
    rate = bench.median_rate(lambda: calls.append(1), items=100, repeats=3)
    assert rate == 100 / 4
    assert len(calls) == 4  # a warm-up call, untimed, then the three


def test_a_paired_share_is_the_median_of_each_repeats_ratio_to_the_reference_beside_it(
    monkeypatch,
):
    calls = []
    monkeypatch.setattr(bench, "reference_work", lambda: (lambda: calls.append("ref"), 1000))
    # per repeat: the reference, then the work. Reference 1 s, 2 s, 1 s (1000, 500,
    # 1000 a second); work 2 s, 1 s, 4 s (50, 100, 25 a second): shares .05, .2, .025
    monkeypatch.setattr(bench, "time", FakeClock(0, 1, 3, 3, 5, 6, 6, 7, 11))
    rate, share = bench.paired_rate(lambda: calls.append("work"), items=100, repeats=3)
    assert rate == 50 and share == 0.05
    # untimed warm-ups of both, then each timed pair: the reference first
    assert calls == ["work", "ref", *["ref", "work"] * 3]


def test_a_paired_share_is_printed_instead_of_the_share_of_the_runs_reference():
    figures = {
        "machine": {},
        bench.REFERENCE: 2_000_000.0,
        "x_agent_steps_per_s": 1_000_000.0,
        "x_agent_steps_per_s" + bench.SHARE: 0.8,
    }
    lines = bench.format_report(figures).splitlines()
    assert len(lines) == 3  # the share is no line of its own
    assert lines[2].endswith("1.00 M   (0.80 of the reference, paired)")


def test_agent_step_rates_are_reported_as_shares_of_the_reference():
    figures = {
        "machine": {"cores": 2},
        bench.REFERENCE: 2_000_000.0,
        "simulator_batch_200_agent_steps_per_s": 3_000_000.0,
        "inference_states_per_s": 5_000_000.0,
        "evolution_run_x_seconds": 1.5,
    }
    lines = bench.format_report(figures).splitlines()
    assert lines[0] == "machine: {'cores': 2}"
    reference, simulator, inference, seconds = lines[1:]
    assert reference.split()[-2:] == ["2.00", "M"] and "of the reference" not in reference
    assert simulator.endswith("3.00 M   (1.50 of the reference)")
    assert inference.split()[-2:] == ["5.00", "M"]  # not an agent-step rate: no share
    assert seconds.split()[-2:] == ["1.50", "s"]


def test_without_a_reference_no_share_is_given():
    text = bench.format_report({"machine": {}, "x_agent_steps_per_s": 1e6})
    assert "of the reference" not in text


@pytest.mark.slow
def test_the_figures_are_named_rates_and_positive(monkeypatch):
    monkeypatch.setattr(bench, "INFERENCE_STATES", 2_000)
    monkeypatch.setattr(bench, "SIMULATOR_BATCHES", (4,))
    figures = bench.run_benchmarks(repeats=1)
    assert figures["machine"]["cores"] >= 1
    rates = {k: v for k, v in figures.items() if k != "machine"}
    assert bench.REFERENCE in rates and all(v > 0 for v in rates.values())
