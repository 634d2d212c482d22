"""Recording why: the recorded episodes are the simulator's to the bit, the recorded
commands are the ones that moved the agent, and the shares, the primitives' commands
and the rules' firing strengths are the reference simulator's, in 2D and 3D, for a
hierarchy (with and without dynamic priorities, and at three levels) and a monolithic
controller."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_hierarchies import random_rulesets, reference_tree, write_three_levels

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import load_hierarchy
from fuzzyevo.behaviors.tasks import get_task, task_environments
from fuzzyevo.fuzzy.inference import firing_strengths
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.recording import Recording
from fuzzyevo.world.reference import Node, Why, control, run_episode
from fuzzyevo.world.step import wrap

SHORT = WorldParams(max_steps=150)


def setup(case: str, dims: int, tmp_path):
    """(controller, rulesets, environments, a reference tree per ruleset)."""
    task = get_task("ca-gs-ra")
    if case == "monolithic":
        controller = Controller.for_evolution(task, dims, "monolithic")
        rulesets = random_rulesets("ca-gs-ra", dims, "monolithic", 2, seed=3 + dims)
        trees = [Node(r) for r in rulesets]
    else:
        level = "small" if case == "priorities" else "full"
        hierarchy = load_hierarchy(write_three_levels(tmp_path)) if case == "three-levels" else None
        controller = Controller.for_evolution(task, dims, level, hierarchy)
        rulesets = random_rulesets("ca-gs-ra", dims, level, 2, seed=7 + dims, hierarchy=hierarchy)
        trees = [reference_tree(controller.tree_spec, dims, r) for r in rulesets]
    envs = task_environments(task, dims, SHORT)[:3]
    return controller, rulesets, envs, trees


CASES = ["hierarchy", "priorities", "three-levels", "monolithic"]


@pytest.mark.slow
@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("case", CASES)
def test_a_recording_is_the_simulation_and_the_reference_explains_it(tmp_path, dims, case):
    controller, rulesets, envs, trees = setup(case, dims, tmp_path)
    batch = EnvironmentBatch.of(envs)
    plain = controller.run(rulesets, batch, SHORT, record=True)
    rec = controller.record(rulesets, batch, SHORT, rule_strengths=True)
    assert np.array_equal(rec.fitness, plain.fitness)
    assert np.array_equal(rec.steps, plain.steps)
    assert np.array_equal(rec.outcome, plain.outcome)
    assert np.array_equal(rec.position, plain.trajectories, equal_nan=True)
    n_prim = len(rec.primitives)
    assert rec.shares.shape == (len(rulesets) * len(envs), SHORT.max_steps + 1, n_prim)
    motor_parts = (
        [n.primitive.motor_part(dims) if n.primitive else None for n in controller.tree_spec.nodes]
        if case != "monolithic"
        else [None]
    )
    k = 0
    for ruleset, root in zip(rulesets, trees, strict=True):
        needs = controller.needs_priorities([ruleset])
        for env in envs:
            slow = run_episode(env, root, SHORT, needs)
            assert slow.steps == rec.steps[k]
            for t, state in enumerate(slow.states):
                why = Why()
                seen = dict(state)  # control() adds the priorities it computes
                command = control(root, seen, dims, needs, why)
                np.testing.assert_allclose(rec.commands[k, t], command, rtol=0, atol=1e-9)
                np.testing.assert_allclose(rec.shares[k, t], why.shares, rtol=0, atol=1e-9)
                np.testing.assert_allclose(
                    rec.primitive_commands[k, t], why.commands, rtol=0, atol=1e-9
                )
                assert rec.rule_strengths is not None
                for node in range(len(rec.nodes)):
                    row = rec.rule_strengths[k, t, node]
                    if node in why.strengths:
                        # a primitive's node runs its motor rules (its priority rules
                        # run apart, when a composite reads them)
                        expected = why.strengths[node]
                        if motor_parts[node] is not None:
                            expected = firing_strengths(motor_parts[node], seen)
                        count = len(expected)
                        np.testing.assert_allclose(row[:count], expected, rtol=0, atol=1e-9)
                        assert np.isnan(row[count:]).all()
                    else:  # not evaluated
                        assert np.isnan(row).all()
            # after the last step: no controller, only where the agent is
            end = int(rec.steps[k])
            assert np.isnan(rec.shares[k, end:]).all() and np.isnan(rec.commands[k, end:]).all()
            assert not np.isnan(rec.position[k, end]).any()
            assert np.isnan(rec.position[k, end + 1 :]).all()
            k += 1
    if case == "monolithic":
        assert rec.primitives == ("monolithic",)
        assert np.all(rec.shares[~np.isnan(rec.shares)] == 1.0)
    else:
        assert rec.primitives == ("collision-avoidance", "goal-seek", "runaway")
        valid = ~np.isnan(rec.shares[:, :, 0])
        sums = rec.shares.sum(axis=2)[valid]
        assert np.all((np.abs(sums - 1.0) < 1e-12) | (sums == 0.0))


def _check_commands_moved_the_agent(rec: Recording, params: WorldParams, three: bool) -> None:
    for a in range(len(rec.steps)):
        for t in range(int(rec.steps[a])):
            command = rec.commands[a, t]
            assert rec.yaw[a, t + 1] == wrap(rec.yaw[a, t] - command[0] * params.max_turn)
            if three:
                pitch = rec.pitch[a, t] + command[1] * params.max_turn
                assert rec.pitch[a, t + 1] == min(0.5 * math.pi, max(-0.5 * math.pi, pitch))
            speed = rec.speed[a, t] + command[-1] * params.max_speed_change
            assert rec.speed[a, t + 1] == min(params.max_speed, max(params.min_speed, speed))


@pytest.mark.parametrize("dims", [2, 3])
def test_the_recorded_commands_are_the_ones_that_moved_the_agent(dims):
    """To the bit: each step's commands turn the recorded heading and speed into the
    next ones, as the kernel steps."""
    task = get_task("ca-gs")
    controller = Controller.for_evolution(task, dims, "full")
    rulesets = random_rulesets("ca-gs", dims, "full", 3, seed=21 + dims)
    envs = EnvironmentBatch.of(task_environments(task, dims, SHORT)[:4])
    rec = controller.record(rulesets, envs, SHORT, parallel=True)
    assert rec.rule_strengths is None
    _check_commands_moved_the_agent(rec, task.scored(SHORT), dims == 3)
    moved = np.nanmax(np.abs(rec.commands[:, :, 0]))
    assert moved > 0.0  # some agent turned: the check above checked something


def test_the_dominant_behavior_and_why_at_the_end():
    names = ("collision-avoidance", "goal-seek")
    shares = np.full((1, 4, 2), np.nan)
    shares[0, 0] = (0.0, 0.0)  # nothing weighs
    shares[0, 1] = (0.7, 0.3)
    shares[0, 2] = (0.4, 0.6)
    commands = np.zeros((1, 4, 2))
    nan = np.full((1, 4), np.nan)
    rec = Recording(
        names,
        ("steer-dir", "steer-speed"),
        ("root", *names),
        np.array([2]),
        np.array([3]),
        np.array([-1.0]),
        np.zeros((1, 4, 3)),
        nan,
        nan,
        nan,
        commands,
        shares,
        np.zeros((1, 4, 2, 2)),
        None,
    )
    assert rec.dominant().tolist() == [[-1, 0, 1, -1]]
    last = rec.why(0, last=2)
    assert [w["step"] for w in last] == [1, 2]
    assert [w["dominant"] for w in last] == ["collision-avoidance", "goal-seek"]
    assert rec.why(0)[0]["shares"] == {"collision-avoidance": 0.4, "goal-seek": 0.6}
    assert rec.outcome_name(0) == "collision"
