"""Running a ruleset in a task's standard environments, or in a set from a file (the
``simulate`` command)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from fuzzyevo.behaviors.controllers import Controller
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.primitives import DefinitionError, load_primitive, replaced
from fuzzyevo.behaviors.rule_files import load_controller_ruleset, primitive_cause
from fuzzyevo.behaviors.simulation_report import SimulationReport
from fuzzyevo.behaviors.tasks import (
    Task,
    check_dims,
    get_task,
    task_environments,
)
from fuzzyevo.behaviors.tree import Hierarchy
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
from fuzzyevo.world.simulator import SimulationResult
from fuzzyevo.world.teams import check_team

__all__ = [
    "SIMULATE_CONTROLLERS",
    "SimulationReport",
    "parse_env_range",
    "parse_world_overrides",
    "run_hierarchy",
    "run_simulation",
    "simulation_controller",
    "swap_primitives",
    "team_environments",
]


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
