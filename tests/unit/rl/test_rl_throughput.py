"""rl.throughput: the environment's rate counts every agent's step over the time the
clock says (a clock the test drives: no timing here), and bad arguments are refused."""

import numpy as np
import pytest

from fuzzyevo.experiment.learners import RLParams, RLSpec
from fuzzyevo.rl import throughput


class FakeClock:
    def __init__(self) -> None:
        self.now = -1.0

    def perf_counter(self) -> float:
        self.now += 1.0  # every reading one second after the last
        return self.now


def test_the_environment_rate_counts_agent_steps_per_second(monkeypatch):
    from fuzzyevo.rl.vec_env import TaskVecEnv

    stepped = []
    real_step = TaskVecEnv.step

    def counting_step(self, actions):
        stepped.append(np.asarray(actions).shape)
        return real_step(self, actions)

    monkeypatch.setattr(TaskVecEnv, "step", counting_step)
    monkeypatch.setattr(throughput, "time", FakeClock())
    spec = RLSpec("ca-gs", 2, "ppo", "motor", 0, RLParams(n_envs=4))
    # readings 0 (start), 1 and 2 (< 2.5: step), 3 (stop), 4 (the end): 2 calls of 4 agents
    assert throughput.environment_rate(spec, 2.5) == 2 * 4 / 4
    assert stepped == [(4, 2)] * 3  # the warm-up call, then the two timed ones


def test_with_action_repeat_the_rate_counts_simulation_steps(monkeypatch):
    monkeypatch.setattr(throughput, "time", FakeClock())
    spec = RLSpec("ca-gs", 2, "ppo", "motor", 0, RLParams(n_envs=4, action_repeat=3))
    # the same two timed calls of 4 agents, each action held 3 steps: 24 simulation
    # steps over 4 seconds (none of 4 fresh episodes ends within 9 steps)
    assert throughput.environment_rate(spec, 2.5) == 2 * 4 * 3 / 4


@pytest.mark.parametrize("args", [["--seconds", "0"], ["--n-envs", "0"], ["--action-repeat", "0"]])
def test_bad_arguments_are_refused(args, capsys):
    with pytest.raises(SystemExit) as exit_:
        throughput.main(args)
    assert exit_.value.code == 2
    assert "--seconds must be above 0, --n-envs and --action-repeat at least 1" in (
        capsys.readouterr().err
    )
