"""Behavior hierarchies as data: a tree of composites over primitives (read from a TOML
file by :mod:`fuzzyevo.behaviors.hierarchy_files`).

A hierarchy file names its nodes; the shipped ones (the paper's CA-GS and CA-GS-RA)
are in ``behaviors/data/hierarchies/``::

    name = "ca-gs"
    root = "coordinate"
    # fusion = "center-of-sums"         # optional: how the primitives' outputs fuse
    # fusion_cut = 0.25                 # the cut of fusion = "threshold" (only there)

    [nodes.coordinate]                  # a composite: it weighs its children
    children = ["collision-avoidance", "goal-seek"]
    example = "../examples/ca-gs-{dims}d.rules"   # optional: what `simulate` runs here
    # rules = "mine-{dims}d.rules"      # a fixed composite; without it the node is the
    #                                   # evolved one (the experiment's ruleset)

    [nodes.collision-avoidance]
    primitive = "collision-avoidance"   # a shipped primitive, or a definition FILE.toml
    [nodes.goal-seek]
    rules = "my-goal-seek-{dims}d.rules"     # or the primitive's fields inline
    reads = { 2 = ["goal-dir", "goal-arrival-time"],
              3 = ["goal-dir-theta", "goal-dir-phi", "goal-arrival-time"] }
    priority = "goal-seek-priority"

A composite's outputs are its children's DOAs, named after them (``NODE-doa``); a
child may itself be a composite, at any depth. A node's weight is the product of the
DOAs on its path from the root, and the motor commands are the primitives' outputs
fused by the method named by the optional top-level key ``fusion`` (one of
:data:`fuzzyevo.world.fusion.FUSIONS`; the default ``"center-of-sums"`` is the Center
of Sums of every primitive's scaled sets, the paper's Eqs. 3 and 4).
At most one composite has no rules: the one evolution evolves (or ``simulate
--rules`` gives). File names are relative to the hierarchy file; ``{dims}`` is 2 or 3.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from fuzzyevo.behaviors.abstractions import LEVELS, abstraction
from fuzzyevo.behaviors.primitives import (
    DefinitionError,
    Primitive,
)
from fuzzyevo.behaviors.variables import variables
from fuzzyevo.fuzzy.compiled import Schema
from fuzzyevo.fuzzy.language import parse_ruleset
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.world.control import TreeArrays
from fuzzyevo.world.features import features, motors
from fuzzyevo.world.fusion import CUT_METHODS, DEFAULT_FUSION, FUSIONS, FusionError, check_cut


@dataclass(frozen=True)
class Node:
    """A primitive (``primitive`` set) or a composite (``children`` set; ``rules``: a
    fixed composite's text per dims, or None for the evolved one)."""

    name: str
    children: tuple[str, ...] = ()
    primitive: Primitive | None = None
    rules: tuple[tuple[int, str], ...] | None = None
    example: tuple[tuple[int, str], ...] = ()

    @property
    def composite(self) -> bool:
        return self.primitive is None

    @property
    def doa(self) -> str:
        """The output of its parent that is its DOA."""
        return f"{self.name}-doa"


@dataclass(frozen=True)
class Layout:
    """A hierarchy compiled for the kernel: the pack's first rulesets (``fixed``), the
    tree's arrays (indices into them; -1 is each agent's own ruleset), the schema."""

    fixed: tuple[Ruleset, ...]
    tree: TreeArrays
    schema: Schema


@dataclass(frozen=True)
class Hierarchy:
    name: str
    nodes: tuple[Node, ...]  # pre-order, the root first
    source: str = "<hierarchy>"
    description: str = ""
    fusion: str = DEFAULT_FUSION  # a name of world.fusion.FUSIONS
    fusion_cut: float | None = None  # the threshold method's cut, in [0, 1]

    @property
    def root(self) -> Node:
        return self.nodes[0]

    def node(self, name: str) -> Node:
        for node in self.nodes:
            if node.name == name:
                return node
        raise DefinitionError(f"{self.source}: no node {name!r}")

    def primitives(self) -> tuple[Primitive, ...]:
        """The leaves, in pre-order."""
        return tuple(n.primitive for n in self.nodes if n.primitive is not None)

    def evolved(self) -> Node | None:
        """The composite without rules, if any."""
        return next((n for n in self.nodes if n.composite and n.rules is None), None)

    def state(self, name: str, dims: int, level: str) -> tuple[str, ...]:
        """What a composite at ``level`` sees of node ``name``."""
        node = self.node(name)
        if node.primitive is None:
            names: dict[str, None] = {}
            for child in node.children:
                names.update(dict.fromkeys(self.state(child, dims, level)))
            return tuple(names)
        if level == "small":
            if node.primitive.priority is None:
                raise DefinitionError(
                    f"{self.source}: the small abstraction reads priorities, and primitive "
                    f"{node.name} gives none"
                )
            return (node.primitive.priority,)
        return abstraction(node.primitive.state(dims), level)

    def composite_variables(self, name: str, dims: int, level: str) -> tuple[tuple, tuple]:
        """(inputs, outputs) of composite ``name`` at an abstraction level: its
        children's state at that level; their DOAs."""
        node = self.node(name)
        if level not in LEVELS:
            raise DefinitionError(f"unknown abstraction level {level!r}")
        names: dict[str, None] = {}
        for child in node.children:
            names.update(dict.fromkeys(self.state(child, dims, level)))
        inputs = variables(tuple(names), self.source)
        outputs = variables(tuple(self.node(c).doa for c in node.children), self.source)
        return inputs, outputs

    def any_level_inputs(self, name: str, dims: int) -> tuple:
        """Every input a composite ``name`` may read at some level (for a file's rules)."""
        names: dict[str, None] = {}
        for level in LEVELS:
            try:
                names.update(
                    dict.fromkeys(v.name for v in self.composite_variables(name, dims, level)[0])
                )
            except DefinitionError:
                continue  # small, when a primitive has no priority
        return variables(tuple(names), self.source)

    def composite_ruleset(self, name: str, dims: int, text: str, source: str) -> Ruleset:
        outputs = self.composite_variables(name, dims, "full")[1]
        return parse_ruleset(
            text, source, inputs=self.any_level_inputs(name, dims), outputs=outputs
        )

    def monolithic_state(self, dims: int) -> tuple[str, ...]:
        """What a monolithic controller reads: every primitive's state."""
        names: dict[str, None] = {}
        for primitive in self.primitives():
            names.update(dict.fromkeys(primitive.state(dims)))
        return tuple(names)

    def with_primitive(self, name: str, primitive: Primitive) -> Hierarchy:
        node = self.node(name)
        if node.primitive is None:
            raise DefinitionError(f"{self.source}: node {name!r} is a composite, not a primitive")
        nodes = tuple(replace(n, primitive=primitive) if n.name == name else n for n in self.nodes)
        return checked(replace(self, nodes=nodes))

    def fused(self, method: str, cut: float | None = None) -> Hierarchy:
        """This hierarchy fusing by ``method`` (a name of world.fusion.FUSIONS), with
        ``cut`` for a method that reads one (an error for the others, and without it)."""
        kept = check_cut(method, cut)
        return replace(self, fusion=method, fusion_cut=kept if method in CUT_METHODS else None)

    def schema(self, dims: int) -> Schema:
        """The sensed features and the primitives' priorities in; the motor commands,
        priorities and every node's DOA out."""
        priorities = tuple(dict.fromkeys(p.priority for p in self.primitives() if p.priority))
        sensed = features(dims)
        inputs = (*sensed, *(p for p in priorities if p not in sensed))
        outputs = (*motors(dims), *priorities, *(n.doa for n in self.nodes[1:]))
        return Schema(variables(inputs, self.source), variables(outputs, self.source))

    def layout(self, dims: int, needs_priorities: bool) -> Layout:
        return _layout(self, dims, needs_priorities)

    def as_dict(self) -> dict[str, Any]:
        # the default fusion is left out: the hierarchies stored before it existed
        # keep their records (and the runs their keys)
        fusion: dict[str, Any] = {} if self.fusion == DEFAULT_FUSION else {"fusion": self.fusion}
        if self.fusion_cut is not None:
            fusion["fusion_cut"] = self.fusion_cut
        return {
            "name": self.name,
            "source": self.source,
            **fusion,
            "nodes": [
                {
                    "name": n.name,
                    "children": list(n.children),
                    "primitive": n.primitive.as_dict() if n.primitive else None,
                    "rules": None if n.rules is None else {str(d): t for d, t in n.rules},
                }
                for n in self.nodes
            ],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Hierarchy:
        nodes = tuple(
            Node(
                n["name"],
                tuple(n["children"]),
                Primitive.from_dict(n["primitive"]) if n["primitive"] else None,
                None if n["rules"] is None else tuple((int(d), t) for d, t in n["rules"].items()),
            )
            for n in data["nodes"]
        )
        return checked(
            cls(
                data["name"],
                nodes,
                data.get("source", "<hierarchy>"),
                fusion=data.get("fusion", DEFAULT_FUSION),
                fusion_cut=data.get("fusion_cut"),
            )
        )


@functools.cache
def _layout(hierarchy: Hierarchy, dims: int, needs_priorities: bool) -> Layout:
    schema = hierarchy.schema(dims)
    outputs = schema.output_names
    inputs = schema.input_names
    nodes = hierarchy.nodes
    primitives = [n for n in nodes if n.primitive is not None]
    fixed_composites = [n for n in nodes if n.composite and n.rules is not None]
    fixed: list[Ruleset] = [n.primitive.motor_part(dims) for n in primitives if n.primitive]
    for n in fixed_composites:
        text = dict(n.rules or ()).get(dims)
        if text is None:
            raise DefinitionError(f"{hierarchy.source}: composite {n.name} has no {dims}D rules")
        fixed.append(
            hierarchy.composite_ruleset(n.name, dims, text, f"{hierarchy.source}: {n.name}")
        )
    ruleset_of = {n.name: k for k, n in enumerate(primitives)}
    ruleset_of.update({n.name: len(primitives) + k for k, n in enumerate(fixed_composites)})
    priority_of: dict[str, int] = {}
    if needs_priorities:
        for n in primitives:
            if n.primitive and n.primitive.priority:
                priority_of[n.name] = len(fixed)
                fixed.append(n.primitive.priority_part(dims))
    parent = {c: k for k, n in enumerate(nodes) for c in n.children}

    def ints(values: list[int]) -> np.ndarray:
        return np.array(values, np.int64)

    def priority_name(n: Node) -> str | None:
        return n.primitive.priority if n.primitive else None

    tree = TreeArrays(
        node_ruleset=ints([ruleset_of.get(n.name, -1) for n in nodes]),
        node_composite=ints([1 if n.composite else 0 for n in nodes]),
        node_parent=ints([parent.get(n.name, -1) for n in nodes]),
        node_doa_output=ints([-1] + [outputs.index(n.doa) for n in nodes[1:]]),
        node_priority_ruleset=ints([priority_of.get(n.name, -1) for n in nodes]),
        node_priority_output=ints(
            [outputs.index(p) if (p := priority_name(n)) else -1 for n in nodes]
        ),
        node_priority_column=ints(
            [inputs.index(p) if (p := priority_name(n)) else -1 for n in nodes]
        ),
        fusion=FUSIONS.get(hierarchy.fusion),
        fusion_cut=check_cut(hierarchy.fusion, hierarchy.fusion_cut),
    )
    return Layout(tuple(fixed), tree, schema)


# ------------------------------------------------------------------ reading files


def definition_error(source: str, key: str, message: str) -> DefinitionError:
    return DefinitionError(f"{source}: {key}: {message}")


def checked(hierarchy: Hierarchy) -> Hierarchy:
    """Names must not clash: a DOA with a feature, a command or a priority; two
    primitives with one priority; more than one evolved composite."""
    source = hierarchy.source
    if hierarchy.fusion not in FUSIONS:
        raise definition_error(source, "fusion", f"unknown fusion method {hierarchy.fusion!r}")
    try:
        check_cut(hierarchy.fusion, hierarchy.fusion_cut)
    except FusionError as error:
        raise definition_error(source, "fusion_cut", str(error)) from None
    taken = set(features(2)) | set(features(3)) | set(motors(2)) | set(motors(3))
    priorities = [p.priority for p in hierarchy.primitives() if p.priority]
    duplicate = next((p for p in priorities if priorities.count(p) > 1), None)
    if duplicate:
        raise definition_error(source, "nodes", f"two primitives give the priority {duplicate!r}")
    for node in hierarchy.nodes[1:]:
        if node.doa in taken or node.doa in priorities:
            raise definition_error(
                source, f"nodes.{node.name}", f"its DOA {node.doa!r} clashes with a variable"
            )
    for p in priorities:
        if p in taken - set(features(2)) - set(features(3)):
            raise definition_error(source, "nodes", f"priority {p!r} clashes with a command")
    evolved = [n.name for n in hierarchy.nodes if n.composite and n.rules is None]
    if len(evolved) > 1:
        raise definition_error(
            source,
            "nodes",
            f"composites {', '.join(evolved)} have no rules: at most one is evolved",
        )
    return hierarchy
