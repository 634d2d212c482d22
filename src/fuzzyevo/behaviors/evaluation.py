"""Running a ruleset in a task's standard environments, or in a set from a file (the
``simulate`` command)."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.primitives import DefinitionError, load_primitive, replaced
from fuzzyevo.behaviors.rule_files import load_controller_ruleset, primitive_cause
from fuzzyevo.behaviors.tasks import (
    Task,
    check_dims,
    get_task,
    task_environments,
)
from fuzzyevo.behaviors.tree import Hierarchy, resolve_hierarchy
from fuzzyevo.errors import FuzzyevoError, UnknownVariableError
from fuzzyevo.fuzzy.language import format_ruleset
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.fuzzy.serialization import read_text, ruleset_from_json
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.environment_files import EnvironmentSet
from fuzzyevo.world.environments import STANDARD_COUNT, Environment, EnvironmentBatch
from fuzzyevo.world.fusion import FUSIONS, FusionError
from fuzzyevo.world.params import WorldParameterError, WorldParams, check_parameter_names
from fuzzyevo.world.presets import DEFAULT_PRESET, world_preset
from fuzzyevo.world.recording import Recording
from fuzzyevo.world.simulator import OUTCOMES, SimulationResult
from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL
from fuzzyevo.world.teams import NearMiss, TeamOutcome, check_team, near_misses, team_outcomes

#: The last steps of an episode that ``why`` shows.
WHY_STEPS = 3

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
        name, equals, raw = item.partition("=")
        name = name.strip().replace("-", "_")
        if not name or not equals:
            raise FuzzyevoError(f"--world: {item!r} is not NAME=VALUE")
        try:
            check_parameter_names([name])  # WorldParams(...)'s message, with the argument
        except WorldParameterError as error:
            raise FuzzyevoError(f"--world: {error}") from None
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
    recording: Recording | None = None  # with why=True
    #: a heterogeneous team's rulesets, one per role (member m runs role m mod R);
    #: empty for a homogeneous team or one agent
    roles: tuple[str, ...] = ()

    def as_json(self, why: bool = False) -> dict:
        """With ``why`` (a recording needed), each episode that did not reach the goal
        also says which behavior was in control at its last step (``why``). A team's:
        :meth:`team_json`."""
        if self.agents > 1:
            return self.team_json(why)
        environments = []
        for k, i in enumerate(self.indices):
            entry: dict[str, Any] = {
                "index": i,
                "outcome": OUTCOMES[self.result.outcome[k]],
                "steps": int(self.result.steps[k]),
                "fitness": float(self.result.fitness[k]),
            }
            if why and self.result.outcome[k] != GOAL:
                entry["why"] = self._why(k)
            environments.append(entry)
        return {
            "task": self.task,
            "dims": self.dims,
            "controller": self.controller,
            "environments": environments,
            "mean_fitness": float(np.mean(self.result.fitness)),
        }

    def _why(self, k: int) -> dict[str, Any]:
        if self.recording is None:
            raise FuzzyevoError("why needs a recording: run_simulation(..., why=True)")
        last = self.recording.why(k, WHY_STEPS)
        dominant = self.recording.dominant()[k, : int(self.recording.steps[k])]
        return {
            "last_steps": last,
            "dominant_share_of_steps": {
                name: float(np.mean(dominant == j)) if len(dominant) else 0.0
                for j, name in enumerate(self.recording.primitives)
            },
        }

    def why_table(self) -> str:
        """Per episode (a team's: per agent) that collided or timed out: the behavior in
        control (largest DOA share) at the last step, the shares there, and how much
        of the episode each behavior was in control; a team's near misses after."""
        k = self.agents
        lines = [
            "why: the behavior in control (largest DOA share) at the last step of each "
            + ("agent" if k > 1 else "episode")
            + " that did not reach the goal",
            f"{'env':>4} {'agent ' if k > 1 else ''}{'outcome':<15} {'step':>5} "
            f"{'in control':<22} shares at that step; share of the episode's steps in control",
        ]
        for a, outcome in enumerate(self.result.outcome):
            if outcome == GOAL:
                continue
            why = self._why(a)
            last = why["last_steps"][-1]
            shares = ", ".join(f"{n} {v:.2f}" for n, v in last["shares"].items())
            control = ", ".join(f"{n} {v:.0%}" for n, v in why["dominant_share_of_steps"].items())
            member = f"{a % k:>5} " if k > 1 else ""
            lines.append(
                f"{self.indices[a // k]:>4} {member}{OUTCOMES[outcome]:<15} {last['step']:>5} "
                f"{last['dominant'] or '(none)':<22} {shares}; {control}"
            )
        if len(lines) == 2:
            lines.append("(every " + ("agent" if k > 1 else "episode") + " reached the goal)")
        if k > 1:
            misses = self.near_misses()
            lines.append(
                f"near misses (surfaces closer than one agent radius, {self.params.agent_radius}, "
                f"without meeting): {len(misses)}"
            )
            lines += [
                f"{self.indices[m.team]:>4} agents {m.first} and {m.second} at step {m.step}, "
                f"surfaces {m.clearance:.2f} apart"
                for m in misses
            ]
        return "\n".join(lines)

    def near_misses(self) -> list[NearMiss]:
        """The team's near misses (:func:`~fuzzyevo.world.teams.near_misses`): needs
        the positions (``record=True`` or ``why=True``)."""
        r = self.result
        if r.trajectories is None:
            raise FuzzyevoError("near misses need the paths: run_simulation(..., record=True)")
        return near_misses(
            r.trajectories, r.steps, r.outcome, self.agents, self.params.agent_radius
        )

    @property
    def agents(self) -> int:
        """The team size (1: one agent per episode)."""
        return int(self.params.agents)

    def teams(self) -> list[TeamOutcome]:
        """Each episode's team outcome (one agent per episode: teams of one)."""
        r = self.result
        return team_outcomes(r.outcome, r.steps, r.fitness, self.agents)

    def team_json(self, why: bool = False) -> dict[str, Any]:
        """Per team world its outcome and its agents'; over all, the mean team fitness
        and the shares of agents at their goals and in agent collisions. ``why`` (a
        recording needed): each agent that did not reach its goal says which behavior
        was in control at its last step, and each team world lists its near misses."""
        k, r = self.agents, self.result
        misses = self.near_misses() if why else []
        entries = []
        for t, (i, team) in enumerate(zip(self.indices, self.teams(), strict=True)):
            agents = []
            for m in range(k):
                a = t * k + m
                entry: dict[str, Any] = {
                    "agent": m,
                    "outcome": OUTCOMES[int(r.outcome[a])],
                    "steps": int(r.steps[a]),
                    "fitness": float(r.fitness[a]),
                    **({"role": m % len(self.roles)} if self.roles else {}),
                }
                if why and r.outcome[a] != GOAL:
                    entry["why"] = self._why(a)
                agents.append(entry)
            world: dict[str, Any] = {"index": i, **dataclasses.asdict(team), "agents": agents}
            if why:
                world["near_misses"] = [
                    {key: value for key, value in dataclasses.asdict(n).items() if key != "team"}
                    for n in misses
                    if n.team == t
                ]
            entries.append(world)
        return {
            "task": self.task,
            "dims": self.dims,
            "controller": self.controller,
            "agents": k,
            **({"roles": list(self.roles)} if self.roles else {}),
            "teams": entries,
            "mean_team_fitness": float(np.mean([t.fitness for t in self.teams()])),
            "agents_at_goal": float(np.mean(r.outcome == GOAL)),
            "agent_collisions": float(np.mean(r.outcome == AGENT_COLLISION)),
            "mean_makespan": float(np.mean([t.makespan for t in self.teams()])),
        }

    def team_table(self) -> str:
        k = self.agents
        roles = ", ".join(f"{m}: {name}" for m, name in enumerate(self.roles))
        lines = [
            f"{self.task} {self.dims}D, {self.controller} controller, teams of {k} agents"
            + (f"; member m runs role m mod {len(self.roles)} ({roles})" if roles else ""),
            f"{'env':>4} {'goal':>5} {'coll':>5} {'agent':>6} {'time':>5} "
            f"{'makespan':>9} {'team fitness':>13}",
        ]
        for i, team in zip(self.indices, self.teams(), strict=True):
            lines.append(
                f"{i:>4} {team.goal:>5} {team.collision:>5} {team.agent_collision:>6} "
                f"{team.timeout:>5} {team.makespan:>9} {team.fitness:>13.2f}"
            )
        summary = self.team_json()
        lines.append(
            f"mean team fitness {summary['mean_team_fitness']:.2f}; agents at goal "
            f"{summary['agents_at_goal']:.0%}, in agent collisions "
            f"{summary['agent_collisions']:.0%}, in obstacle collisions "
            f"{np.mean(self.result.outcome == COLLISION):.0%}; mean makespan "
            f"{summary['mean_makespan']:.0f} steps"
        )
        return "\n".join(lines)

    def table(self) -> str:
        if self.agents > 1:
            return self.team_table()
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


def swap_primitives(
    hierarchy: Hierarchy, swaps: list[str] | None, dims: int, argument: str = "--primitive"
) -> Hierarchy:
    """``["goal-seek=mine.rules", "runaway=flee.toml"]``: each named node's primitive
    replaced by a definition file (``.toml``) or by a ruleset file (``.rules`` or
    ``.json``: its rules, with the node's state and priority)."""
    for item in swaps or []:
        name, _, reference = item.partition("=")
        name = name.strip()
        if not name or not reference:
            raise FuzzyevoError(f"{argument}: {item!r} is not NODE=FILE")
        try:
            node = hierarchy.node(name)
        except DefinitionError:
            names = [n.name for n in hierarchy.primitives()]
            raise FuzzyevoError(
                f"{argument}: the hierarchy has no primitive {name!r}"
                f"{did_you_mean(name, names)} (it has: {', '.join(names)})"
            ) from None
        if node.primitive is None:
            raise FuzzyevoError(f"{argument}: {name!r} is a composite, not a primitive")
        if reference.endswith(".toml"):
            primitive = load_primitive(reference, None, argument)
        else:
            original = node.primitive
            if reference.endswith(".json"):
                import json

                text = read_text(reference)
                try:
                    data = json.loads(text)
                except json.JSONDecodeError as error:
                    raise FuzzyevoError(
                        f"{reference}:{error.lineno}:{error.colno}: {error.msg}"
                    ) from None
                text = format_ruleset(ruleset_from_json(data, reference))
            else:
                text = read_text(reference)
            try:
                primitive = replaced(original, text, dims, reference)
            except UnknownVariableError as error:
                cause = primitive_cause(error.name, original, dims)
                raise (error.because(cause) if cause else error) from None
        hierarchy = hierarchy.with_primitive(name, primitive)
        hierarchy = replace(hierarchy, name=f"{hierarchy.name}, {name} from {Path(reference).name}")
    return hierarchy


def run_hierarchy(
    task_name: str,
    dims: int,
    reference: str | Path | None,
    swaps: list[str] | None,
    argument: str = "--primitive",
    fusion: str | None = None,
    fusion_cut: float | None = None,
) -> Hierarchy | None:
    """The hierarchy a run uses: None for the task's own (nothing given), else the
    file's (or the task's) with ``swaps`` applied, fusing by ``fusion`` (``--fusion``,
    with ``--fusion-cut``) when given."""
    if fusion_cut is not None and fusion is None:
        raise FuzzyevoError("--fusion-cut: needs --fusion threshold")
    if reference is None and not swaps and fusion is None:
        return None
    task = get_task(task_name)
    if reference is not None:
        tree = resolve_hierarchy(reference)
    elif task.has_hierarchy:
        tree = task.default_hierarchy()
    else:
        what = argument if swaps else "--fusion"
        raise FuzzyevoError(f"{what}: the {task.name} task has no hierarchy to change")
    tree = swap_primitives(tree, swaps, dims, argument)
    if fusion is None:
        return tree
    try:
        FUSIONS.get(fusion)  # an unknown name suggests the nearest one
    except FusionError as error:
        raise FuzzyevoError(f"--fusion: {error}") from None
    try:
        fused = tree.fused(fusion, fusion_cut)
    except FusionError as error:
        raise FuzzyevoError(f"--fusion-cut: {error}") from None
    if reference is None and not swaps and fused == tree:
        return None  # the task's own hierarchy, as without --fusion: the same run and key
    return fused


def simulation_controller(
    task_name: str,
    dims: int,
    kind: str,
    rules: str | Path | None,
    hierarchy: Hierarchy | str | Path | None = None,
    primitives: list[str] | None = None,
) -> tuple[Controller, Ruleset]:
    """The controller :func:`run_simulation` runs and the ruleset it gives each agent
    (also what a reference episode of the same controller needs)."""
    controller, roles = simulation_roles(task_name, dims, kind, [rules], hierarchy, primitives)
    return controller, roles[0]


def rule_files(rules: str | Path | Sequence[str | Path] | None) -> list[str | Path | None]:
    """``rules`` of :func:`run_simulation` as one file per role: ``[None]`` for the
    default ruleset, one file, or each role's (``--rules`` given several times)."""
    if rules is None:
        return [None]
    if isinstance(rules, str | Path):
        return [rules]
    files: list[str | Path | None] = list(rules)
    if not files:
        raise FuzzyevoError("--rules: no ruleset (give one file, or one per role of a team)")
    return files


def check_rule_roles(task: Task, roles: int, params: WorldParams) -> None:
    """Refuse ``roles`` rulesets (``--rules`` given that often) where no team takes
    them: several for a single-agent task, more than the team has agents."""
    if roles == 1:
        return
    if not task.multi_agent:
        raise FuzzyevoError(
            f"--rules: the {task.name} task is a single-agent task: one ruleset "
            f"(several --rules are the roles of a team's agents), not {roles}"
        )
    k = task.team_world(params).agents
    if roles > k:
        raise FuzzyevoError(
            f"--rules: {roles} rulesets for teams of {k} agents: one per role, at most one "
            "per agent (team member m runs the (m mod R)-th of R)"
        )


def simulation_roles(
    task_name: str,
    dims: int,
    kind: str,
    rules: Sequence[str | Path | None],
    hierarchy: Hierarchy | str | Path | None = None,
    primitives: list[str] | None = None,
) -> tuple[Controller, tuple[Ruleset, ...]]:
    """The controller :func:`run_simulation` runs and each role's ruleset, one per file
    of ``rules`` (None: the default ruleset): one role is a homogeneous team (or one
    agent), several a heterogeneous team (:meth:`Controller.run_roles`)."""
    task = get_task(task_name)
    check_dims(dims)
    if kind not in SIMULATE_CONTROLLERS:
        raise FuzzyevoError(f"--controller must be one of {', '.join(SIMULATE_CONTROLLERS)}")
    tree: Hierarchy | None = None
    if kind == "hierarchy":
        if hierarchy is None and not task.has_hierarchy:
            raise FuzzyevoError(
                f"the {task.name} task has no hierarchy: use --controller primitive, "
                "or give --hierarchy FILE"
            )
        if isinstance(hierarchy, Hierarchy):
            tree = hierarchy
        elif hierarchy is not None:
            tree = resolve_hierarchy(hierarchy)
        else:
            tree = task.default_hierarchy()
        tree = swap_primitives(tree, primitives, dims)
    elif primitives or hierarchy is not None:
        raise FuzzyevoError("--hierarchy and --primitive need --controller hierarchy")
    controller = Controller(task, dims, "hierarchy" if kind == "hierarchy" else "single", tree)
    if tree is not None and tree.evolved() is None:
        if any(r is not None for r in rules):
            raise FuzzyevoError(
                f"--rules: every composite of {tree.source} has its rules; nothing takes a file"
            )
        # No node reads an agent's own ruleset; the kernel still wants one per agent.
        return controller, (controller.fixed_rulesets(False)[0],)
    roles = tuple(
        load_controller_ruleset(None if r is None else str(r), controller, kind) for r in rules
    )
    return controller, roles


def run_simulation(
    task_name: str,
    dims: int,
    kind: str,
    rules: str | Path | Sequence[str | Path] | None,
    indices: list[int],
    params: WorldParams,
    record: bool = False,
    hierarchy: Hierarchy | str | Path | None = None,
    primitives: list[str] | None = None,
    environments: EnvironmentSet | None = None,
    why: bool = False,
) -> SimulationReport:
    """Run a controller in the environments ``indices`` of the task's standard set, or
    of ``environments``. For ``hierarchy``, the task's hierarchy (or ``hierarchy``: a
    shipped name, a file, or one already read) with ``primitives`` swapped
    (:func:`swap_primitives`). ``why``: record why too (the report's ``recording``;
    its trajectories then are recorded as well). ``rules``: a ruleset file (None: the
    default), or a list of them, one per role of a heterogeneous team: team member
    ``m`` runs the ``(m mod R)``-th of ``R`` (:meth:`Controller.run_roles`; one file in a
    list is that file's homogeneous run)."""
    if kind == "orca":
        return _run_orca(task_name, dims, rules, indices, params, record, environments, why)
    files = rule_files(rules)
    check_rule_roles(get_task(task_name), len(files), params)
    controller, roles = simulation_roles(task_name, dims, kind, files, hierarchy, primitives)
    task = controller.task
    params = task.team_world(params)
    chosen = team_environments(task, dims, indices, params, environments)
    batch = EnvironmentBatch.of(chosen)
    named = tuple(str(f) for f in files) if len(files) > 1 else ()
    if why:
        recording = controller.record_roles(roles, batch, params, parallel=len(chosen) > 1)
        result = recording.result
        return SimulationReport(
            task.name, dims, kind, indices, chosen, result, params, recording, named
        )
    result = controller.run_roles(roles, batch, params, record=record, parallel=len(chosen) > 1)
    return SimulationReport(task.name, dims, kind, indices, chosen, result, params, roles=named)


def team_environments(
    task: Task,
    dims: int,
    indices: list[int],
    params: WorldParams,
    environments: EnvironmentSet | None,
) -> list[Environment]:
    """The environments of the team worlds ``indices`` (one agent each, team-major)."""
    everything = task_environments(task, dims, params, environments)
    k = params.agents
    check_team(everything, params, environments.origin if environments else task.name)
    worlds = len(everything) // k
    if indices and max(indices) >= worlds:
        raise FuzzyevoError(f"--envs: {max(indices)} is outside 0-{worlds - 1}")
    return [everything[i * k + m] for i in indices for m in range(k)]


def _run_orca(
    task_name: str,
    dims: int,
    rules: str | Path | Sequence[str | Path] | None,
    indices: list[int],
    params: WorldParams,
    record: bool,
    environments: EnvironmentSet | None,
    why: bool,
) -> SimulationReport:
    """ORCA driving every agent (:mod:`fuzzyevo.world.orca_team`): no ruleset. Recorded
    (``record`` or ``why``), it is one behavior, ``orca``, in control at every step."""
    from fuzzyevo.world.features import motors
    from fuzzyevo.world.orca_team import orca_paths, run_orca

    if rules is not None:
        raise FuzzyevoError("--rules: ORCA takes no ruleset (--controller orca)")
    task = get_task(task_name)
    params = task.team_world(params)
    chosen = team_environments(task, check_dims(dims), indices, params, environments)
    batch = EnvironmentBatch.of(chosen)
    paths = orca_paths(len(chosen), params) if record or why else None
    outcome, steps, fitness = run_orca(batch, task.scored(params), record=paths)
    if paths is None:
        result = SimulationResult(outcome, steps, fitness, None)
        return SimulationReport(task.name, dims, "orca", indices, chosen, result, params)
    acted = np.arange(paths.path.shape[1])[None, :] < steps[:, None]
    recording = Recording(
        ("orca",),
        motors(dims),
        ("orca",),
        outcome,
        steps,
        fitness,
        np.ascontiguousarray(paths.path[:, :, :3]),
        paths.path[:, :, 3].copy(),
        paths.path[:, :, 4].copy(),
        paths.path[:, :, 5].copy(),
        paths.commands,
        np.where(acted, 1.0, np.nan)[:, :, None],
        paths.commands[:, :, None, :].copy(),
        None,
    )
    report = SimulationReport(
        task.name, dims, "orca", indices, chosen, recording.result, params, recording
    )
    return report
