"""State abstractions (paper, section 6): what a composite sees of each child.

* ``full``: the child's own state (what its primitives read);
* ``large``: directions as absolute angles (``X-dir-abs``; in 3D ``X-dir-theta-abs``
  and ``X-dir-phi-abs``), other features as they are;
* ``medium``: in 3D the larger of both absolute angles (``X-dir-max-abs``); in 2D
  Medium is Large;
* ``small``: only the child's dynamic priority (for a composite child, those of the
  primitives under it; :meth:`fuzzyevo.behaviors.tree.Hierarchy.state`).

Which feature stands in for which at Large and Medium is a fact of the sensor table
(``Feature.large``, ``Feature.medium`` in :mod:`fuzzyevo.world.sensors`); a user's
sensor says its own.
"""

from __future__ import annotations

from fuzzyevo.world.sensors import abstraction

LEVELS = ("full", "large", "medium", "small")

__all__ = ["LEVELS", "abstraction"]
