"""Running a ruleset in a task's standard environments, or in a set from a file (the
``simulate`` command)."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.tasks import (
    check_dims,
    example_composite,
    get_task,
    primitive_ruleset,
    task_environments,
)
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.fuzzy.serialization import read_text, ruleset_from_json
from fuzzyevo.world.environment_files import EnvironmentSet
from fuzzyevo.world.environments import STANDARD_COUNT, Environment, EnvironmentBatch
from fuzzyevo.world.features import PRIORITIES
from fuzzyevo.world.params import WorldParameterError, WorldParams
from fuzzyevo.world.presets import DEFAULT_PRESET, world_preset
from fuzzyevo.world.simulator import OUTCOMES, SimulationResult

SIMULATE_CONTROLLERS = ("hierarchy", "monolithic", "primitive")


def parse_env_range(text: str, count: int = STANDARD_COUNT) -> list[int]:
    """``"0-39"``, ``"5"``, ``"0,4,8-11"`` -> indices into a set of ``count``
    environments (the standard ones by default)."""
    indices: list[int] = []
    for part in text.split(","):
        match = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not match:
            raise FuzzyevoError(f"--envs: {part.strip()!r} is not an index or a range like 0-39")
        low = int(match.group(1))
        high = int(match.group(2)) if match.group(2) else low
        if low > high or high >= count:
            raise FuzzyevoError(f"--envs: {part.strip()} is outside 0-{count - 1}")
        indices.extend(range(low, high + 1))
    return indices


def parse_world_overrides(items: list[str] | None, preset: str = DEFAULT_PRESET) -> WorldParams:
    """``["max_steps=500", "agent_radius=0.3"]`` -> the world preset ``preset`` with those
    fields changed."""
    values: dict[str, Any] = {}  # int and float fields by name: WorldParams checks them
    base = world_preset(preset)
    known = base.as_dict()
    for item in items or []:
        name, _, raw = item.partition("=")
        name = name.strip().replace("-", "_")
        if name not in known or not raw:
            raise FuzzyevoError(
                f"--world: {item!r} is not NAME=VALUE with a world parameter name (see the README)"
            )
        try:
            value = float(raw)
        except ValueError:
            raise FuzzyevoError(f"--world: {name} needs a number, not {raw!r}") from None
        values[name] = int(value) if isinstance(known[name], int) and value == int(value) else value
    try:
        return replace(base, **values)
    except WorldParameterError as error:
        raise FuzzyevoError(f"--world: {error}") from None


@dataclass(frozen=True)
class SimulationReport:
    task: str
    dims: int
    controller: str
    indices: list[int]
    environments: list[Environment]
    result: SimulationResult
    params: WorldParams

    def as_json(self) -> dict:
        return {
            "task": self.task,
            "dims": self.dims,
            "controller": self.controller,
            "environments": [
                {
                    "index": i,
                    "outcome": OUTCOMES[self.result.outcome[k]],
                    "steps": int(self.result.steps[k]),
                    "fitness": float(self.result.fitness[k]),
                }
                for k, i in enumerate(self.indices)
            ],
            "mean_fitness": float(np.mean(self.result.fitness)),
        }

    def table(self) -> str:
        lines = [
            f"{self.task} {self.dims}D, {self.controller} controller",
            f"{'env':>4} {'outcome':<10} {'steps':>6} {'fitness':>9}",
        ]
        for k, i in enumerate(self.indices):
            lines.append(
                f"{i:>4} {OUTCOMES[self.result.outcome[k]]:<10} "
                f"{self.result.steps[k]:>6} {self.result.fitness[k]:>9.2f}"
            )
        outcomes = self.result.outcome
        lines.append(
            f"mean fitness {np.mean(self.result.fitness):.2f}; goal "
            f"{np.mean(outcomes == 1):.0%}, collision {np.mean(outcomes == 2):.0%}, "
            f"timeout {np.mean(outcomes == 0):.0%}"
        )
        return "\n".join(lines)


def load_controller_ruleset(path: str | None, controller: Controller, kind: str) -> Ruleset:
    """The ruleset to run: a file (text or .json) restricted to the controller's
    variables, or the shipped one when ``path`` is None."""
    if path is None:
        if kind == "hierarchy":
            return example_composite(controller.task, controller.dims)
        if kind == "primitive":
            return primitive_ruleset("goal-seek", controller.dims)
        raise FuzzyevoError("--rules is required for the monolithic controller")
    inputs, outputs = controller.allowed_variables()
    if controller.kind == "single":  # a primitive's file may also set its priority
        from fuzzyevo.fuzzy.catalog import catalog

        outputs = (*outputs, *(catalog()[p] for p in PRIORITIES))
    text = read_text(path)
    if str(path).endswith(".json"):
        import json

        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise FuzzyevoError(f"{path}:{error.lineno}:{error.colno}: {error.msg}") from None
        ruleset = ruleset_from_json(data, str(path))
        allowed = {v.name for v in (*inputs, *outputs)}
        for variable in (*ruleset.inputs, *ruleset.outputs):
            if variable.name not in allowed:
                raise FuzzyevoError(
                    f"{path}: the {controller.task.name} task has no variable "
                    f"{variable.name} for this controller"
                )
    else:
        ruleset = parse_ruleset(text, str(path), inputs=inputs, outputs=outputs)
    if not ruleset.rules:
        raise FuzzyevoError(f"{path}: no rules (an empty controller would only hold its course)")
    return ruleset


def run_simulation(
    task_name: str,
    dims: int,
    kind: str,
    rules: str | Path | None,
    indices: list[int],
    params: WorldParams,
    record: bool = False,
    environments: EnvironmentSet | None = None,
) -> SimulationReport:
    """Run the ruleset in the environments ``indices`` of the task's standard set, or
    of ``environments``."""
    task = get_task(task_name)
    check_dims(dims)
    if kind not in SIMULATE_CONTROLLERS:
        raise FuzzyevoError(f"--controller must be one of {', '.join(SIMULATE_CONTROLLERS)}")
    if kind == "hierarchy" and task.name == "goalseek":
        raise FuzzyevoError("the goalseek task has no hierarchy: use --controller primitive")
    controller = Controller(task, dims, "hierarchy" if kind == "hierarchy" else "single")
    ruleset = load_controller_ruleset(None if rules is None else str(rules), controller, kind)
    everything = task_environments(task, dims, params, environments)
    if indices and max(indices) >= len(everything):
        raise FuzzyevoError(f"--envs: {max(indices)} is outside 0-{len(everything) - 1}")
    chosen = [everything[i] for i in indices]
    result = controller.run(
        [ruleset], EnvironmentBatch.of(chosen), params, record=record, parallel=len(chosen) > 1
    )
    return SimulationReport(task.name, dims, kind, indices, chosen, result, params)
