"""A block's fusion methods: the ``fusions`` axis of an experiment file.

::

    [[block]]
    controllers = ["monolithic", "full", "small"]
    fusions = ["center-of-sums", "unit-area", "threshold"]   # optional: one run per method
    fusion_cut = 0.25                                         # the threshold method's cut

Each composite controller of the block is run once per method, with the block's
hierarchy (or the task's) fusing by it (:mod:`fuzzyevo.world.fusion`); a method the
hierarchy already has leaves the run as it would be without the key, so
``fusions = ["center-of-sums"]`` over the task's hierarchy gives the runs (and keys)
of a block without it. A monolithic or primitive controller fuses nothing, and is run
once whatever the list.
"""

from __future__ import annotations

from typing import Any

from fuzzyevo.behaviors.tasks import get_task
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.experiment.reuse import Fail
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.fusion import CUT_METHODS, FUSIONS, FusionError, check_cut

#: The block keys of this module.
FUSION_KEYS = frozenset({"fusions", "fusion_cut"})

#: A block without ``fusions``: its hierarchy's own method.
OWN = None


def block_fusions(source: str, where: str, block: dict, fail: Fail) -> tuple[str | None, ...]:
    """The block's methods, in the file's order (``(None,)`` without the key); its cut
    is checked against them."""
    names = block.get("fusions")
    cut = block.get("fusion_cut")
    if names is None:
        if cut is not None:
            raise fail(source, f"{where}.fusion_cut", 'needs fusions = [..., "threshold"]')
        return (OWN,)
    if isinstance(names, str):
        names = [names]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise fail(source, f"{where}.fusions", "must be a non-empty list of fusion method names")
    for name in names:
        if name not in FUSIONS:
            raise fail(
                source,
                f"{where}.fusions",
                f"unknown fusion method {name!r}{did_you_mean(name, FUSIONS.names())} "
                f"(one of: {', '.join(FUSIONS.names())})",
            )
    if len(set(names)) != len(names):
        raise fail(source, f"{where}.fusions", "names a method twice")
    if cut is not None and not CUT_METHODS & set(names):
        raise fail(source, f"{where}.fusion_cut", 'applies to fusion "threshold" only')
    for name in names:
        if name in CUT_METHODS:
            try:
                check_cut(name, cut)
            except FusionError as error:
                raise fail(source, f"{where}.fusion_cut", str(error)) from None
    return tuple(names)


def with_fusion(
    tree: Hierarchy | None, task: str, method: str | None, cut: Any
) -> Hierarchy | None:
    """``tree`` (None: the task's hierarchy) fusing by ``method`` (None: its own), the
    cut only for a method that reads one; unchanged (so None stays None) when that is
    the method and cut it has."""
    if method is OWN:
        return tree
    base = tree if tree is not None else get_task(task).default_hierarchy()
    fused = base.fused(method, cut if method in CUT_METHODS else None)
    return tree if fused == base else fused
