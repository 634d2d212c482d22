"""Controllers: how evolved (or hand-written) rulesets drive an agent, and their fitness.

A controller is a tree of behaviors (see :class:`~fuzzyevo.world.episode.TreeArrays`):
a fuzzy behavior hierarchy is a composite root over the task's primitives; a
monolithic or primitive controller is a single ruleset that gives the motor
commands. Every ruleset is compiled over the task's joint schema, the shipped
primitives first and the evaluated rulesets after them.

A team (``params.agents = K`` agents, K consecutive environments of a batch: one team
world, :mod:`fuzzyevo.world.teams`) is homogeneous under :meth:`Controller.run` (every
agent runs the same ruleset) and heterogeneous under :meth:`Controller.run_roles`
(one ruleset per role: team member ``m`` runs ``roles[m % R]``).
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
    schema,
)
from fuzzyevo.behaviors.tree import Hierarchy, Layout
from fuzzyevo.behaviors.variables import variables
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.compiled import CompiledPack, Schema, compile_rulesets
from fuzzyevo.fuzzy.rules import Ruleset, used_inputs
from fuzzyevo.fuzzy.unit_area import unit_area_sets
from fuzzyevo.world.environments import EnvironmentBatch
from fuzzyevo.world.episode import TreeArrays
from fuzzyevo.world.fusion import UNIT_AREA
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.recording import Recording, record_episodes
from fuzzyevo.world.simulator import SimulationResult, simulate
from fuzzyevo.world.teams import TeamError, check_roles


@dataclass(frozen=True)
class _Job:
    """One kernel call's inputs: the pack (fixed rulesets first), the tree, the world as
    the task scores it, and each agent's environment and ruleset (agent ``i * E + j``
    is ruleset ``i`` in environment ``j``)."""

    pack: CompiledPack
    tree: TreeArrays
    params: WorldParams
    agent_env: np.ndarray
    agent_ruleset: np.ndarray


@dataclass(frozen=True)
class Controller:
    """``kind`` is ``hierarchy`` (the rulesets are the evolved composite of
    ``hierarchy``, by default the task's) or ``single`` (each ruleset gives the motor
    commands itself)."""

    task: Task
    dims: int
    kind: str
    hierarchy: Hierarchy | None = None

    @classmethod
    def for_evolution(
        cls, task: str | Task, dims: int, controller: str, hierarchy: Hierarchy | None = None
    ) -> Controller:
        task = get_task(task) if isinstance(task, str) else task
        controller_variables(task, dims, controller, hierarchy)  # validates the combination
        kind = "hierarchy" if controller in ("full", "large", "medium", "small") else "single"
        return cls(task, dims, kind, hierarchy if kind == "hierarchy" else None)

    @property
    def tree_spec(self) -> Hierarchy:
        """The behavior hierarchy (``hierarchy`` kind)."""
        if self.hierarchy is not None:
            return self.hierarchy
        return self.task.default_hierarchy()

    @property
    def primitives(self) -> tuple[Ruleset, ...]:
        if self.kind == "single":
            return ()
        return tuple(p.ruleset(self.dims) for p in self.tree_spec.primitives())

    @property
    def motor_parts(self) -> tuple[Ruleset, ...]:
        if self.kind == "single":
            return ()
        return tuple(p.motor_part(self.dims) for p in self.tree_spec.primitives())

    def layout(self, needs_priorities: bool) -> Layout:
        layout = self.tree_spec.layout(self.dims, needs_priorities)
        motor = self.motor_parts
        if layout.fixed[: len(motor)] == motor:
            return layout
        # the motor parts were replaced (a test compares whole primitives with them)
        return Layout(motor + layout.fixed[len(motor) :], layout.tree, layout.schema)

    def fixed_rulesets(self, needs_priorities: bool) -> tuple[Ruleset, ...]:
        """The pack's first rulesets: each primitive's motor rules, fixed composites,
        and the priority rules when some composite reads priorities (the tree's
        indices are into these)."""
        if self.kind == "single":
            return ()
        return self.layout(needs_priorities).fixed

    def tree(self, needs_priorities: bool) -> TreeArrays:
        if self.kind == "single":
            none = np.array([-1], np.int64)
            return TreeArrays(none, np.array([0], np.int64), none, none, none, none, none)
        return self.layout(needs_priorities).tree

    def needs_priorities(self, rulesets: Sequence[Ruleset]) -> bool:
        """Whether some composite (evolved or fixed) reads a primitive's priority."""
        if self.kind == "single":
            return False
        tree = self.tree_spec
        names = {p.priority for p in tree.primitives() if p.priority}
        fixed = self.layout(False).fixed[len(tree.primitives()) :]
        return any(name in names for r in (*rulesets, *fixed) for name in used_inputs(r))

    def schema(self, rulesets: Sequence[Ruleset] = ()) -> Schema:
        if self.kind == "hierarchy":
            return self.tree_spec.schema(self.dims)
        joint = schema(self.dims)
        extra = {v.name: v for r in rulesets for v in r.outputs if v not in joint.outputs}
        if not extra:
            return joint
        return Schema(joint.inputs, (*joint.outputs, *variables(tuple(extra))))

    def allowed_variables(self) -> tuple[tuple, tuple]:
        """The inputs and outputs a ruleset of this controller may use."""
        if self.kind == "single":
            controller = "monolithic" if self.task.has_hierarchy else "primitive"
            return controller_variables(self.task, self.dims, controller)
        evolved = self.tree_spec.evolved()
        if evolved is None:
            raise FuzzyevoError(f"{self.tree_spec.source}: no composite takes --rules")
        return composite_inputs(self.task, self.dims, self.tree_spec), controller_variables(
            self.task, self.dims, "full", self.tree_spec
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
        job = self._job(rulesets, environments, params)
        return self._simulate(job, environments, record, parallel)

    def run_roles(
        self,
        roles: Sequence[Ruleset],
        environments: EnvironmentBatch,
        params: WorldParams,
        record: bool = False,
        parallel: bool = False,
    ) -> SimulationResult:
        """A heterogeneous team in every team world of ``environments``: one ruleset
        per role, ``R = len(roles)`` of them for teams of ``K = params.agents`` agents,
        ``1 <= R <= K``. Team member ``m`` (``0 <= m < K``) runs ``roles[m % R]``: agent
        ``a`` is in environment ``a`` and runs ``roles[(a % K) % R]`` (so with ``R``
        dividing ``K`` each role has ``K / R`` members; else the first ``K % R`` roles
        one more). One agent per environment, as :meth:`run` of one ruleset, which is
        what one role (or ``R`` equal ones) gives, to the bit. More roles than team
        members, or none, is refused (:class:`~fuzzyevo.world.teams.TeamError`)."""
        job = self._job(roles, environments, params, as_roles=True)
        return self._simulate(job, environments, record, parallel)

    def run_teams(
        self,
        teams: Sequence[Sequence[Ruleset]],
        environments: EnvironmentBatch,
        params: WorldParams,
        record: bool = False,
        parallel: bool = False,
    ) -> SimulationResult:
        """Several heterogeneous teams in every team world of ``environments``, in one
        kernel call: ``teams[i]`` is the roles of one :meth:`run_roles` call (its own
        ``R_i``, ``1 <= R_i <= K``). Agent ``i * E + a`` (``E`` the environments) is
        agent ``a`` of team assignment ``i``, running ``teams[i][(a % K) % R_i]``, so
        each assignment's agents are :meth:`run_roles` of ``teams[i]``, to the bit.
        What scoring many role teams needs (a role-wise search; evolving roles)."""
        if not teams:
            raise TeamError("teams: no team to run (give one list of roles per team)")
        for roles in teams:
            check_roles(len(roles), int(params.agents))
        self._check_dims(environments)
        # a ruleset in several teams (one role's constant beside many others) is
        # compiled once
        pack, tree, entry = self._compiled_once([r for roles in teams for r in roles])
        n_env = len(environments)
        member = np.arange(n_env) % int(params.agents)
        chosen, used = [], 0
        for roles in teams:
            chosen.append(entry[used : used + len(roles)][member % len(roles)])
            used += len(roles)
        job = _Job(
            pack,
            tree,
            self.task.scored(params),
            np.tile(np.arange(n_env), len(teams)),
            np.concatenate(chosen),
        )
        return self._simulate(job, environments, record, parallel)

    def _check_dims(self, environments: EnvironmentBatch) -> None:
        if environments.dims != self.dims:
            raise FuzzyevoError(
                f"the environments are {environments.dims}D, the controller {self.dims}D"
            )

    def _simulate(
        self, job: _Job, environments: EnvironmentBatch, record: bool, parallel: bool
    ) -> SimulationResult:
        return simulate(
            job.pack,
            job.tree,
            environments,
            job.params,
            job.agent_env,
            job.agent_ruleset,
            record=record,
            parallel=parallel,
        )

    def _job(
        self,
        rulesets: Sequence[Ruleset],
        environments: EnvironmentBatch,
        params: WorldParams,
        as_roles: bool = False,
    ) -> _Job:
        """What the kernel needs to run ``rulesets`` in ``environments`` (run and
        record), or with ``as_roles`` a team's roles (run_roles and record_roles)."""
        self._check_dims(environments)
        if as_roles:
            check_roles(len(rulesets), int(params.agents))
        pack, tree, entry = self._compiled_once(rulesets)
        n_env = len(environments)
        if as_roles:  # member m of a team (agent a, a % K = m) runs role m % R
            agents = np.arange(n_env)
            member = agents % int(params.agents)
            return _Job(pack, tree, self.task.scored(params), agents, entry[member % len(rulesets)])
        return _Job(
            pack,
            tree,
            self.task.scored(params),
            np.tile(np.arange(n_env), len(rulesets)),
            np.repeat(entry, n_env),
        )

    def _compiled_once(
        self, rulesets: Sequence[Ruleset]
    ) -> tuple[CompiledPack, TreeArrays, np.ndarray]:
        """:meth:`compiled` with each ruleset object compiled once however often it is
        given (one composite over many copies of the environments, a role in many
        teams), and the pack entry of each of ``rulesets``: which entry an agent runs is
        all that differs, since each entry's arrays are its ruleset's alone."""
        distinct: dict[int, int] = {}
        for ruleset in rulesets:
            distinct.setdefault(id(ruleset), len(distinct))
        by_id = {id(r): r for r in rulesets}
        pack, tree, first = self.compiled([by_id[i] for i in distinct])
        entry = np.array([distinct[id(r)] for r in rulesets], np.int64) + first
        return pack, tree, entry

    def compiled(self, rulesets: Sequence[Ruleset]) -> tuple[CompiledPack, TreeArrays, int]:
        """The pack (the fixed rulesets, then ``rulesets``), the tree, and the pack
        index of ``rulesets[0]``: what the kernel (or one agent's controller,
        :mod:`fuzzyevo.world.control`) evaluates."""
        needs = self.needs_priorities(rulesets)
        fixed = self.fixed_rulesets(needs)
        pack = compile_rulesets([*fixed, *rulesets], self.schema(rulesets))
        tree = self.tree(needs)
        if self.kind == "hierarchy" and tree.fusion == UNIT_AREA:
            # the primitives' motor rules conclude unit-area sets; the composites'
            # DOAs and the priorities keep their own Center of Sums
            leaves = tree.node_ruleset[tree.node_composite == 0]
            pack = unit_area_sets(pack, sorted({int(r) for r in leaves}))
        return pack, tree, len(fixed)

    def record(
        self,
        rulesets: Sequence[Ruleset],
        environments: EnvironmentBatch,
        params: WorldParams,
        rule_strengths: bool = False,
        parallel: bool = False,
    ) -> Recording:
        """:meth:`run` recording why (:mod:`fuzzyevo.world.recording`): the same
        agents, with each step's shares of the primitives (named by their nodes; a
        single ruleset is one primitive, ``monolithic`` or the task's primitive), the
        commands, and on request the rules' firing strengths."""
        job = self._job(rulesets, environments, params)
        return self._record(job, environments, rule_strengths, parallel)

    def record_roles(
        self,
        roles: Sequence[Ruleset],
        environments: EnvironmentBatch,
        params: WorldParams,
        rule_strengths: bool = False,
        parallel: bool = False,
    ) -> Recording:
        """:meth:`run_roles` recording why, as :meth:`record` records :meth:`run`: the
        same agents (agent ``a`` in environment ``a``, running ``roles[(a % K) % R]``)."""
        job = self._job(roles, environments, params, as_roles=True)
        return self._record(job, environments, rule_strengths, parallel)

    def _record(
        self, job: _Job, environments: EnvironmentBatch, rule_strengths: bool, parallel: bool
    ) -> Recording:
        if self.kind == "single":
            name = "monolithic" if self.task.has_hierarchy else self.task.evolved_primitive().name
            nodes: tuple[str, ...] = (name,)
        else:
            nodes = tuple(n.name for n in self.tree_spec.nodes)
        return record_episodes(
            job.pack,
            job.tree,
            environments,
            job.params,
            job.agent_env,
            job.agent_ruleset,
            nodes=nodes,
            rule_strengths=rule_strengths,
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
