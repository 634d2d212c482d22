"""Linguistic terms: piecewise-linear membership functions given as points.

A term is a list of points ``(x_i, mu_i)`` with strictly increasing ``x``; the
membership is linear between points and constant beyond the first and the last
point (so ``(-1, 1) (-0.55, 1) (-0.45, 0)`` is a left shoulder). Triangles,
trapezoids and shoulders are all special cases.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from fuzzyevo.errors import DefinitionError
from fuzzyevo.fuzzy.integrals import (
    clipped_integrals,
    hedge_power,
    membership,
    quadrature_tables,
)


@dataclass(frozen=True)
class Term:
    """A named fuzzy set over its variable's range.

    Attributes:
        name: the linguistic value, e.g. ``SMALL_LEFT``.
        points: ``((x0, mu0), (x1, mu1), ...)``, ``x`` strictly increasing, ``mu`` in [0, 1].
    """

    name: str
    points: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        pts = tuple((float(x), float(m)) for x, m in self.points)
        object.__setattr__(self, "points", pts)
        if not pts:
            raise DefinitionError(f"term {self.name}: needs at least one point")
        for (xa, _), (xb, _) in itertools.pairwise(pts):
            if not xb > xa:
                raise DefinitionError(f"term {self.name}: x values must increase ({xa}, {xb})")
        for x, m in pts:
            if not (np.isfinite(x) and 0.0 <= m <= 1.0):
                raise DefinitionError(f"term {self.name}: bad point ({x}, {m})")

    @property
    def xs(self) -> np.ndarray:
        return np.array([p[0] for p in self.points])

    @property
    def mus(self) -> np.ndarray:
        return np.array([p[1] for p in self.points])

    def membership(self, x: float) -> float:
        """mu(x): linear interpolation between points, constant outside them."""
        xs, ms = self.xs, self.mus
        return float(membership(xs, ms, 0, len(xs), float(x)))

    def membership_array(self, x: np.ndarray) -> np.ndarray:
        """Vectorized mu(x) (``numpy.interp`` holds the end values, as the scalar form does)."""
        return np.interp(np.asarray(x, dtype=float), self.xs, self.mus)

    def covering_points(self, low: float, high: float) -> tuple[np.ndarray, np.ndarray]:
        """The points extended with flat shoulders so that they span ``[low, high]``."""
        xs, ms = list(self.xs), list(self.mus)
        if xs[0] > low:
            xs.insert(0, low)
            ms.insert(0, ms[0])
        if xs[-1] < high:
            xs.append(high)
            ms.append(ms[-1])
        return np.array(xs), np.array(ms)

    def integrals(
        self, low: float, high: float, very: int = 0, clip: float = 1.0
    ) -> tuple[float, float]:
        """Exact ``(area, first moment)`` of ``min(mu ** (2 ** very), clip)`` on ``[low, high]``
        (``very`` capped at :data:`~fuzzyevo.fuzzy.integrals.MAX_VERY`).

        Beyond its points the term holds its end values (shoulders)."""
        xs, ms = self.covering_points(low, high)
        nodes, weights = quadrature_tables()
        area, moment = clipped_integrals(
            xs, ms, 0, len(xs), hedge_power(very), float(clip), nodes, weights
        )
        return float(area), float(moment)


def triangle(name: str, left: float, peak: float, right: float) -> Term:
    """A triangle ``(left, 0) (peak, 1) (right, 0)``."""
    return Term(name, ((left, 0.0), (peak, 1.0), (right, 0.0)))


def trapezoid(name: str, a: float, b: float, c: float, d: float) -> Term:
    """A trapezoid ``(a, 0) (b, 1) (c, 1) (d, 0)``."""
    return Term(name, ((a, 0.0), (b, 1.0), (c, 1.0), (d, 0.0)))
