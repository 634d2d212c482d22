"""Controllers: how evolved (or hand-written) rulesets drive an agent, and their fitness.

A controller is a tree of behaviors (see :class:`~fuzzyevo.world.episode.TreeArrays`):
a fuzzy behavior hierarchy is a composite root over the task's primitives; a
monolithic or primitive controller is a single ruleset that gives the motor
commands. Every ruleset is compiled over the task's joint schema, the shipped
primitives first and the evaluated rulesets after them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fuzzyevo.behaviors.tasks import (
    Task,
    composite_inputs,
    controller_variables,
    get_task,
    motor_part,
    primitive_ruleset,
    priority_part,
    schema,
)
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.compiled import compile_rulesets
from fuzzyevo.fuzzy.rules import Ruleset, used_inputs
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.episode import TreeArrays
from fuzzyevo.world.features import PRIORITIES, features
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import SimulationResult, simulate


@dataclass(frozen=True)
class Controller:
    """``kind`` is ``hierarchy`` (the rulesets are composites over ``task``'s shipped
    primitives) or ``single`` (each ruleset gives the motor commands itself)."""

    task: Task
    dims: int
    kind: str

    @classmethod
    def for_evolution(cls, task: str | Task, dims: int, controller: str) -> Controller:
        task = get_task(task) if isinstance(task, str) else task
        controller_variables(task, dims, controller)  # validates the combination
        kind = "single" if controller in ("monolithic", "primitive") else "hierarchy"
        return cls(task, dims, kind)

    @property
    def primitives(self) -> tuple[Ruleset, ...]:
        if self.kind == "single":
            return ()
        return tuple(primitive_ruleset(b, self.dims) for b in self.task.primitives)

    @property
    def motor_parts(self) -> tuple[Ruleset, ...]:
        if self.kind == "single":
            return ()
        return tuple(motor_part(b, self.dims) for b in self.task.primitives)

    @property
    def priority_parts(self) -> tuple[Ruleset, ...]:
        if self.kind == "single":
            return ()
        return tuple(priority_part(b, self.dims) for b in self.task.primitives)

    def fixed_rulesets(self, needs_priorities: bool) -> tuple[Ruleset, ...]:
        """The pack's first rulesets: each primitive's motor rules, and its priority
        rules when some composite reads priorities (the tree's indices are into these)."""
        return self.motor_parts + (self.priority_parts if needs_priorities else ())

    def tree(self, needs_priorities: bool) -> TreeArrays:
        ints = lambda values: np.array(values, np.int64)  # noqa: E731
        if self.kind == "single":
            none = ints([-1])
            return TreeArrays(none, ints([0]), none, none, none, none, none)
        out = schema(self.dims).output_names
        feature_names = features(self.dims)
        behaviors = self.task.primitives
        count = len(behaviors)
        return TreeArrays(
            node_ruleset=ints([-1, *range(count)]),
            node_composite=ints([1] + [0] * count),
            node_parent=ints([-1] + [0] * count),
            node_doa_output=ints([-1] + [out.index(f"{b}-doa") for b in behaviors]),
            node_priority_ruleset=ints(
                [-1, *(range(count, 2 * count) if needs_priorities else [-1] * count)]
            ),
            node_priority_output=ints([-1] + [out.index(f"{b}-priority") for b in behaviors]),
            node_priority_column=ints(
                [-1] + [feature_names.index(f"{b}-priority") for b in behaviors]
            ),
        )

    def allowed_variables(self) -> tuple[tuple, tuple]:
        """The inputs and outputs a ruleset of this controller may use."""
        if self.kind == "single":
            return controller_variables(
                self.task, self.dims, "primitive" if self.task.name == "goalseek" else "monolithic"
            )
        return composite_inputs(self.task, self.dims), controller_variables(
            self.task, self.dims, "full"
        )[1]

    def run(
        self,
        rulesets: Sequence[Ruleset],
        environments: EnvironmentBatch,
        params: WorldParams,
        record: bool = False,
        parallel: bool = False,
    ) -> SimulationResult:
        """Every ruleset in every environment: agent ``i * E + j`` is ruleset ``i`` in
        environment ``j``."""
        if environments.dims != self.dims:
            raise FuzzyevoError(
                f"the environments are {environments.dims}D, the controller {self.dims}D"
            )
        needs = self.kind == "hierarchy" and any(
            name in PRIORITIES for r in rulesets for name in used_inputs(r)
        )
        fixed = self.fixed_rulesets(needs)
        pack = compile_rulesets([*fixed, *rulesets], schema(self.dims))
        n_env = len(environments)
        agent_ruleset = np.repeat(np.arange(len(rulesets)) + len(fixed), n_env)
        agent_env = np.tile(np.arange(n_env), len(rulesets))
        return simulate(
            pack,
            self.tree(needs),
            environments,
            params,
            agent_env,
            agent_ruleset,
            record=record,
            parallel=parallel,
        )

    def fitness(
        self,
        rulesets: Sequence[Ruleset],
        environments: EnvironmentBatch,
        params: WorldParams,
        parallel: bool = False,
    ) -> np.ndarray:
        """Fitness of each ruleset in each environment, shape (rulesets, environments)."""
        result = self.run(rulesets, environments, params, parallel=parallel)
        return result.fitness.reshape(len(rulesets), len(environments))
