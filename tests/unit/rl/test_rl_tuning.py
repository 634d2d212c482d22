"""The tuning protocol's grid (docs/rl-comparison/tuning.md) is what
experiments/rl-tuning.toml runs: the settings, the seeds no study uses, one budget."""

from collections import Counter

from repo import REPO, load_script

from fuzzyevo.experiment.grid import parse_experiment
from fuzzyevo.rl import LEARNER_SETTINGS
from fuzzyevo.world.presets import world_preset

FILE = REPO / "experiments" / "rl-tuning.toml"
PAGE = REPO / "docs" / "rl-comparison" / "tuning.md"
GAMMAS = (0.99, 0.995, 0.999)
PARTS = REPO / "docs" / "rl-comparison" / "tuning-runs"


def _setting(spec):
    """(which hyperparameters, gamma, action repeat) of a learner run."""
    chosen = dict(spec.rl.hyperparameters)
    if chosen == LEARNER_SETTINGS[spec.algorithm]["sb3-defaults"]:
        return ("sb3-defaults", chosen["gamma"], spec.rl.action_repeat)
    assert set(chosen) == {"gamma"}, chosen  # the committed ones, but the discount
    return ("committed", chosen["gamma"], spec.rl.action_repeat)


def test_the_tuning_file_runs_the_pages_grid():
    experiment = parse_experiment(FILE.read_text(), str(FILE))
    runs = experiment.learner_runs
    assert not experiment.specs or all(s.seed >= 100 for s in experiment.specs)
    settings = {alg: Counter() for alg in ("ppo", "sac")}
    for spec in runs:
        assert (spec.task, spec.dims) == ("ca-gs-ra", 2)
        assert spec.world == world_preset("paper")
        assert (spec.rl.budget, spec.rl.eval_every, spec.rl.n_envs) == (1_966_080, 196_608, 16)
        assert spec.seed in (100, 101)  # the study's are 0 to 9
        settings[spec.algorithm][(*_setting(spec), spec.action, spec.seed)] += 1
    ppo = {("committed", g, r) for g in GAMMAS for r in (1, 4)} | {("sb3-defaults", 0.99, 1)}
    sac = {("committed", 0.99, 1), ("sb3-defaults", 0.99, 1)}
    sac |= {("committed", g, 4) for g in GAMMAS}
    for algorithm, expected in (("ppo", ppo), ("sac", sac)):
        runs_of = settings[algorithm]
        assert {key[:3] for key in runs_of} == expected
        # every setting once per action and tuning seed
        assert set(runs_of.values()) == {1} and len(runs_of) == 4 * len(expected)
    assert len(runs) == 4 * (len(ppo) + len(sac)) == 48


def test_the_two_parts_run_the_grids_runs_learner_by_learner():
    """docs/rl-comparison/tuning-runs/rl-tuning-{ppo,sac}.toml: the grid's runs of one
    learner each, unchanged (the same specs, hence the same run keys and results)."""
    grid = parse_experiment(FILE.read_text(), str(FILE)).learner_runs
    for algorithm in ("ppo", "sac"):
        path = PARTS / f"rl-tuning-{algorithm}.toml"
        part = parse_experiment(path.read_text(), str(path))
        assert part.name == f"rl-tuning-{algorithm}"
        assert list(part.learner_runs) == [s for s in grid if s.algorithm == algorithm]


def test_the_page_states_the_files_numbers():
    page = PAGE.read_text()
    for said in ("**PPO**, 7 settings", "**SAC**, 5 settings", "1,966,080", "every 196,608"):
        assert said in page
    assert "The 48 runs" in page


def _choice_module():
    return load_script(REPO / "studies" / "rl" / "tuning_choice.py")


def test_the_choice_takes_the_best_mean_validation_and_ties_to_the_first_listed():
    choice = _choice_module()
    tried = [
        choice.Tried("a", 0, (140.0, 142.0), 2),
        choice.Tried("b", 1, (141.0, 141.0 + 5e-10), 2),  # the same mean within 1e-9
        choice.Tried("c", 2, (139.0, 140.0), 2),
    ]
    assert choice.choose(tried).block == "a"
    assert choice.choose([tried[2], tried[1]]).block == "b"
    # nothing is chosen while a setting's runs are unfinished
    assert choice.choose([*tried, choice.Tried("d", 3, (150.0,), 2)]) is None
    assert choice.choose([]) is None


def test_the_choice_reads_the_tuning_file_in_its_order(tmp_path):
    """Over an empty database: every learner and action, every setting in the file's
    order, none decided."""
    from fuzzyevo.store import Store

    db = tmp_path / "tuning.db"
    Store(db).close()
    found = _choice_module().settings(str(db), str(FILE))
    assert set(found) == {(a, b) for a in ("ppo", "sac") for b in ("motor", "doa")}
    assert [t.block for t in found["ppo", "motor"]][-1] == "sb3-defaults, repeat 1"
    assert len(found["ppo", "doa"]) == 7 and len(found["sac", "doa"]) == 5
    assert all(not t.validation and t.planned == 2 for ts in found.values() for t in ts)
