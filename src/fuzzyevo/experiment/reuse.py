"""Blocks that reuse other blocks' results: primitives swapped in from files or from
another block's Best-of-Run (``[block.primitives]`` in an experiment file), the runs
that wait for them, and the checks that the dependencies make sense.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from fuzzyevo.behaviors.evaluation import swap_primitives
from fuzzyevo.behaviors.hierarchy_files import SHIPPED as SHIPPED_HIERARCHIES
from fuzzyevo.behaviors.hierarchy_files import resolve_hierarchy
from fuzzyevo.behaviors.primitives import replaced
from fuzzyevo.behaviors.tasks import PRIMITIVE_CONTROLLERS, get_task
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.errors import ExperimentError, FuzzyevoError
from fuzzyevo.experiment.parameters import RunSpec

Fail = Callable[[str, str, str], ExperimentError]  # (file, key, message) -> the error
BlockRuns = tuple[tuple[str, tuple[RunSpec, ...]], ...]


@dataclass(frozen=True)
class Planned:
    """A run that needs other runs' Best-of-Run rulesets as primitives: ``needs`` maps
    a node of ``spec.hierarchy`` to the block whose run with the same dims and seed
    evolved it."""

    spec: RunSpec  # with the hierarchy before those swaps
    needs: tuple[tuple[str, str], ...]  # (node, block name)


def resolve_runs(
    specs: tuple[RunSpec, ...],
    planned: tuple[Planned, ...],
    block_runs: BlockRuns,
    finished: dict[str, str],
) -> list[RunSpec]:
    """``specs`` and every planned run whose primitives' runs are in ``finished`` (spec
    key -> Best-of-Run ruleset text), resolved in dependency order."""
    resolved = list(specs)
    runs: dict[tuple[str, int, int], RunSpec] = {}
    for block, own in block_runs:
        for spec in own:
            runs[(block, spec.dims, spec.seed)] = spec
    pending = list(planned)
    progress = True
    while pending and progress:
        progress = False
        for waiting in list(pending):
            made = _resolved(waiting, runs, finished)
            if made is None:
                continue
            pending.remove(waiting)
            progress = True
            resolved.append(made)
            for block, own in block_runs:
                if waiting.spec in own:
                    runs[(block, made.dims, made.seed)] = made
    return resolved


def _resolved(
    planned: Planned, runs: dict[tuple[str, int, int], RunSpec], finished: dict[str, str]
) -> RunSpec | None:
    spec = planned.spec
    tree = spec.hierarchy
    assert tree is not None
    for node, block in planned.needs:
        source = runs.get((block, spec.dims, spec.seed))
        if source is None or source.key() not in finished:
            return None
        evolved = get_task(source.task).evolved_primitive()
        primitive = replaced(
            evolved, finished[source.key()], spec.dims, f"Best-of-Run of {source.label}"
        )
        tree = tree.with_primitive(node, replace(primitive, name=node))
        tree = replace(tree, name=f"{tree.name}, {node} from {block}")
    return replace(spec, hierarchy=tree)


def block_hierarchy(
    source: str,
    where: str,
    block: dict,
    task: str,
    dims: int,
    directory: Path | None,
    names: dict[str, int],
    _fail: Fail,
) -> tuple[Hierarchy | None, tuple[tuple[str, str], ...]]:
    """The block's hierarchy for (task, dims) with its file swaps applied, and the
    swaps that wait for another block's runs."""
    reference = block.get("hierarchy")
    swaps = block.get("primitives", {})
    if reference is None and not swaps:
        return None, ()
    if not get_task(task).has_hierarchy and reference is None:
        raise _fail(source, f"{where}.primitives", f"the {task} task has no hierarchy")
    if reference is not None and not isinstance(reference, str):
        raise _fail(source, f"{where}.hierarchy", "must be a file name or a shipped name")
    if not isinstance(swaps, dict):
        raise _fail(source, f"{where}.primitives", "must be a table NODE = FILE")
    base = directory or Path(".")
    try:
        if reference is None:
            tree = get_task(task).default_hierarchy()
        elif reference in SHIPPED_HIERARCHIES:
            tree = resolve_hierarchy(reference)
        else:
            tree = resolve_hierarchy(base / reference)
        files: list[str] = []
        needs: list[tuple[str, str]] = []
        for node, value in swaps.items():
            key = f"{where}.primitives.{node}"
            if isinstance(value, str):
                path = value.replace("{dims}", str(dims))
                files.append(f"{node}={path if Path(path).is_absolute() else base / path}")
            elif isinstance(value, dict) and set(value) == {"block"}:
                target = value["block"]
                if target not in names:
                    raise _fail(source, key, f"no block named {target!r}")
                if target == block.get("name"):
                    raise _fail(source, key, "a block cannot use its own runs")
                tree.node(node)  # the node must exist
                needs.append((node, target))
            else:
                raise _fail(source, key, 'must be a FILE or { block = "NAME" }')
        tree = swap_primitives(tree, files, dims, f"{source}: {where}.primitives")
    except ExperimentError:
        raise
    except FuzzyevoError as error:
        raise _fail(source, f"{where}.hierarchy", str(error)) from None
    return tree, tuple(needs)


def _check_cycles(source: str, depends: dict[str, set[str]], _fail: Fail) -> None:
    state: dict[str, int] = {}

    def visit(name: str, path: tuple[str, ...]) -> None:
        if state.get(name) == 1:
            return
        if name in path:
            raise _fail(
                source, "block", f"blocks depend on each other: {' -> '.join((*path, name))}"
            )
        for other in depends.get(name, ()):
            visit(other, (*path, name))
        state[name] = 1

    for name in depends:
        visit(name, ())


def check_dependencies(
    source: str,
    planned: list[Planned],
    block_runs: dict[str, list[RunSpec]],
    depends: dict[str, set[str]],
    names: dict[str, int],
    _fail: Fail,
) -> None:
    """No cycles; a block whose Best-of-Run serves as a primitive evolves one primitive
    per dims and seed; every run that waits for one has it."""
    _check_cycles(source, depends, _fail)
    for target in {t for targets in depends.values() for t in targets}:
        runs = block_runs.get(target, [])
        per_run = {(s.dims, s.seed) for s in runs}
        if len(per_run) != len(runs) or not all(
            s.controller in PRIMITIVE_CONTROLLERS for s in runs
        ):
            raise _fail(
                source,
                f"block[{names[target]}]",
                "a block whose Best-of-Run serves as a primitive must evolve one primitive "
                "(one task, a primitive controller) per dims and seed",
            )
    for p in planned:
        for _node, target in p.needs:
            if (p.spec.dims, p.spec.seed) not in {(s.dims, s.seed) for s in block_runs[target]}:
                raise _fail(
                    source,
                    "block",
                    f"{p.spec.label} needs block {target}'s run with dims {p.spec.dims} and "
                    f"seed {p.spec.seed}, which it does not have",
                )
