"""Concluded sets scaled to unit area: the compiled form of the ``unit-area`` fusion.

Under product implication a fired rule of strength ``mu`` adds ``mu * A * c`` and
``mu * A`` to its output's Center-of-Sums sums, where ``A`` and ``c`` are the area
and centroid of its concluded set (:mod:`fuzzyevo.fuzzy.compiled`, step 4). Scaling
every concluded set to unit area (its height divided by ``A``, its centroid kept)
makes the rule add ``mu * c`` and ``mu``: a broad set no longer outweighs a narrow
one. The scaling is a change of two per-consequent arrays of the pack, done once
per pack, so the kernels that read them need no branch for it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

import numpy as np

from fuzzyevo.errors import DefinitionError
from fuzzyevo.fuzzy.compiled import CompiledPack


def unit_area_sets(pack: CompiledPack, rulesets: Iterable[int]) -> CompiledPack:
    """``pack`` with the concluded sets of the rulesets ``rulesets`` (pack indices)
    scaled to unit area: each consequent's area becomes 1 and its moment its centroid
    (moment / area). A set of zero area has no centroid, and is an error."""
    arrays = pack.arrays
    area = arrays.slot_area.copy()
    moment = arrays.slot_moment.copy()
    for s in rulesets:
        for r in range(arrays.rule_start[s], arrays.rule_start[s + 1]):
            for k in range(arrays.cons_ptr[r], arrays.cons_ptr[r + 1]):
                if not area[k] > 0.0:
                    name = pack.schema.outputs[arrays.slot_output[k]].name
                    raise DefinitionError(
                        f"unit-area fusion: a set of {name} concluded by ruleset {s} has "
                        f"area {area[k]!r}, so no centroid"
                    )
                moment[k] = moment[k] / area[k]
                area[k] = 1.0
    scaled = arrays._replace(slot_area=np.asarray(area), slot_moment=np.asarray(moment))
    return replace(pack, arrays=scaled)
