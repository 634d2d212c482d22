"""State abstractions (paper, section 6): what a composite sees of each child.

* ``full``: the child's own state (what its primitives read);
* ``large``: directions as absolute angles (``X-dir-abs``; in 3D ``X-dir-theta-abs``
  and ``X-dir-phi-abs``), other features as they are;
* ``medium``: in 3D the larger of both absolute angles (``X-dir-max-abs``); in 2D
  Medium is Large;
* ``small``: only the child's dynamic priority (for a composite child, those of the
  primitives under it).

Features map to their abstractions by name, so a user's sensor with features named
``S-dir``, ``S-dir-theta`` ... gets the same abstractions once its ``-abs`` features
exist.
"""

from __future__ import annotations

from fuzzyevo.errors import FuzzyevoError

LEVELS = ("full", "large", "medium", "small")

_LARGE = {"-dir": "-dir-abs", "-dir-theta": "-dir-theta-abs", "-dir-phi": "-dir-phi-abs"}
_MEDIUM = {"-dir": "-dir-abs", "-dir-theta": "-dir-max-abs", "-dir-phi": "-dir-max-abs"}


def _mapped(name: str, table: dict[str, str]) -> str:
    for suffix, replacement in table.items():
        if name.endswith(suffix):
            return name[: -len(suffix)] + replacement
    return name


def abstraction(state: tuple[str, ...], level: str) -> tuple[str, ...]:
    """A Full state (feature names) as the ``large`` or ``medium`` level sees it
    (duplicates dropped, order kept: in 3D both angles become one max-abs)."""
    if level == "full":
        return state
    if level not in ("large", "medium"):
        raise FuzzyevoError(f"unknown abstraction level {level!r} (levels: {', '.join(LEVELS)})")
    table = _LARGE if level == "large" else _MEDIUM
    return tuple(dict.fromkeys(_mapped(n, table) for n in state))
