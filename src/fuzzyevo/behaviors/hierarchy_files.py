"""Behavior hierarchies from files: a hierarchy file's TOML (its format is
:mod:`fuzzyevo.behaviors.tree`'s docstring), the shipped hierarchies by name, and a
reference that is either."""

from __future__ import annotations

import functools
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from fuzzyevo.behaviors.primitives import DefinitionError, load_primitive, primitive_from_table
from fuzzyevo.behaviors.tree import Hierarchy, Node, checked, definition_error
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.fusion import DEFAULT_FUSION, FUSIONS

__all__ = ["SHIPPED", "load_hierarchy", "parse_hierarchy", "resolve_hierarchy", "shipped_hierarchy"]


def _texts(pattern: Any, directory: Path, source: str, key: str) -> tuple[tuple[int, str], ...]:
    if not isinstance(pattern, str) or not pattern:
        raise definition_error(source, key, "must be a file name (with {dims} for 2 or 3)")
    found = []
    for dims in (2, 3):
        path = directory / pattern.replace("{dims}", str(dims))
        if path.is_file():
            try:
                found.append((dims, path.read_text(encoding="utf-8")))
            except (OSError, UnicodeDecodeError) as error:
                raise definition_error(
                    source, key, f"cannot read {str(path)!r} ({error})"
                ) from None
    if not found:
        raise definition_error(
            source, key, f"no file {pattern!r} (for 2 or 3 dims) next to the hierarchy"
        )
    return tuple(found)


def parse_hierarchy(text: str, source: str, directory: Path) -> Hierarchy:
    """A hierarchy from TOML text; files are relative to ``directory``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise DefinitionError(f"{source}: {error}") from None
    top = ("description", "fusion", "fusion_cut", "name", "nodes", "root")
    for key in data:
        if key not in top:
            raise definition_error(
                source, key, f"unknown key{did_you_mean(key, top)} (allowed: {', '.join(top)})"
            )
    fusion = data.get("fusion", DEFAULT_FUSION)
    if not isinstance(fusion, str) or fusion not in FUSIONS:
        raise definition_error(
            source,
            "fusion",
            f"unknown fusion method {fusion!r}{did_you_mean(str(fusion), FUSIONS.names())} "
            f"(one of: {', '.join(FUSIONS.names())})",
        )
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise definition_error(source, "name", "a non-empty string is required")
    root = data.get("root")
    tables = data.get("nodes")
    if not isinstance(tables, dict) or not tables:
        raise definition_error(source, "nodes", "at least one [nodes.NAME] table is required")
    if not isinstance(root, str) or root not in tables:
        raise definition_error(source, "root", f"must name one of the nodes ({', '.join(tables)})")
    built: dict[str, Node] = {}
    for node_name, table in tables.items():
        key = f"nodes.{node_name}"
        if not isinstance(table, dict):
            raise definition_error(source, key, "must be a table")
        if "children" in table:
            built[node_name] = _composite(node_name, table, directory, source, key)
        elif "primitive" in table:
            if set(table) != {"primitive"}:
                raise definition_error(source, key, "a node with primitive = ... has no other keys")
            reference = table["primitive"]
            if not isinstance(reference, str):
                raise definition_error(source, f"{key}.primitive", "must be a name or a file")
            primitive = load_primitive(reference, directory, f"{source}: {key}.primitive")
            built[node_name] = Node(node_name, primitive=primitive)
        else:  # a misspelt children or primitive lands here: suggest them too
            primitive = primitive_from_table(
                table, node_name, source, f"{key}.", directory, ("children", "primitive")
            )
            built[node_name] = Node(node_name, primitive=primitive)
    order: list[Node] = []
    seen: set[str] = set()

    def visit(node_name: str, path: tuple[str, ...]) -> None:
        if node_name in path:
            raise definition_error(
                source, f"nodes.{path[-1]}.children", f"cycle through {node_name!r}"
            )
        if node_name in seen:
            raise definition_error(
                source, f"nodes.{path[-1]}.children", f"{node_name!r} has two parents (not a tree)"
            )
        seen.add(node_name)
        node = built[node_name]
        order.append(node)
        for child in node.children:
            if child not in built:
                raise definition_error(source, f"nodes.{node_name}.children", f"no node {child!r}")
            visit(child, (*path, node_name))

    if not built[root].composite:
        raise definition_error(source, "root", "must be a composite (a node with children)")
    visit(root, ())
    for node_name in built:
        if node_name not in seen:
            raise definition_error(source, f"nodes.{node_name}", "is not under the root")
    description = data.get("description", "")
    cut = data.get("fusion_cut")
    if isinstance(cut, int) and not isinstance(cut, bool):
        cut = float(cut)  # 1 and 1.0 are one cut, and one stored record
    return checked(Hierarchy(name, tuple(order), source, str(description), fusion, cut))


def _composite(name: str, table: dict, directory: Path, source: str, key: str) -> Node:
    allowed = ("children", "example", "rules")
    for k in table:
        if k not in allowed:
            near = did_you_mean(k, allowed)
            raise definition_error(
                source, f"{key}.{k}", f"unknown key{near} (allowed: {', '.join(allowed)})"
            )
    children = table["children"]
    if (
        not isinstance(children, list)
        or not children
        or not all(isinstance(c, str) for c in children)
    ):
        raise definition_error(source, f"{key}.children", "must be a non-empty list of node names")
    if len(set(children)) != len(children):
        raise definition_error(source, f"{key}.children", "names a child twice")
    rules = _texts(table["rules"], directory, source, f"{key}.rules") if "rules" in table else None
    example = (
        _texts(table["example"], directory, source, f"{key}.example") if "example" in table else ()
    )
    return Node(name, tuple(children), rules=rules, example=example)


def load_hierarchy(path: str | Path) -> Hierarchy:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise DefinitionError(f"{path}: cannot read ({error})") from None
    return parse_hierarchy(text, str(path), path.parent)


#: The hierarchies shipped with the package, by name: the paper's, then those of the
#: multi-agent tasks (issue 23), which add AGENTAVOIDANCE.
SHIPPED = ("ca-gs", "ca-gs-ra", "gs-aa", "ca-gs-aa", "ca-gs-ra-aa")


@functools.cache
def shipped_hierarchy(name: str) -> Hierarchy:
    if name not in SHIPPED:
        raise DefinitionError(
            f"no shipped hierarchy {name!r}{did_you_mean(name, SHIPPED)} "
            f"(there are: {', '.join(SHIPPED)})"
        )
    directory = Path(str(resources.files("fuzzyevo.behaviors").joinpath("data", "hierarchies")))
    path = directory / f"{name}.toml"
    return parse_hierarchy(path.read_text(encoding="utf-8"), f"hierarchies/{name}.toml", directory)


def resolve_hierarchy(reference: str | Path) -> Hierarchy:
    """A shipped hierarchy by name, or a hierarchy file."""
    if isinstance(reference, str) and reference in SHIPPED:
        return shipped_hierarchy(reference)
    path = Path(reference)
    if not path.suffix and not path.exists():
        # a bare name that is no file: a shipped name misspelt, more likely than a file
        raise DefinitionError(
            f"{path}: no such file, nor a shipped hierarchy{did_you_mean(path.name, SHIPPED)}"
            f" (there are: {', '.join(SHIPPED)})"
        )
    return load_hierarchy(path)
