"""Exact area and first moment of (hedged, optionally clipped) piecewise-linear sets.

A term's membership is linear on each segment ``[x0, x1]``: ``mu(x) = m0 + (x - x0) s``.
A hedged set is ``mu(x) ** p`` (``p = 2 ** very``), and min-implication clips it at
the firing strength ``h``: ``g(x) = min(mu(x) ** p, h)``. On each segment we split at
the points where ``mu ** p == h``; on every piece ``g`` is then either the constant
``h`` or a polynomial of degree ``p``, so

    area   = sum over pieces of  integral g(x) dx
    moment = sum over pieces of  integral x g(x) dx

are computed exactly by Gauss-Legendre quadrature with ``p // 2 + 2`` nodes (exact
for polynomials of degree ``2 n - 1 >= p + 1``). No sampling of the output range.

These functions are numba-compiled and inlined into the kernels (an out-of-line
call in a kernel stops numba from pruning reference counts, which was measured to
cost threefold); from Python they run as ordinary functions.
"""

from __future__ import annotations

import numba as nb
import numpy as np

#: Largest number of Gauss-Legendre nodes tabulated; beyond ``p = 2 * (MAX_NODES - 2)``
#: (eight VERY hedges) the quadrature is no longer exact, only very accurate.
MAX_NODES = 130

#: VERY hedges on a consequent beyond this count change nothing more: repeated
#: squaring drives the set to its plateau (``mu = 1``), and ``2 ** 16`` is already
#: there to within the quadrature's accuracy. Counts above it use it (and ``2 ** very``
#: itself would overflow the kernels' integers at 63).
MAX_VERY = 16


def hedge_power(very: int) -> int:
    """The exponent of a set under ``very`` VERY hedges: ``2 ** min(very, MAX_VERY)``."""
    return 2 ** min(very, MAX_VERY)


_NODES = np.zeros((MAX_NODES + 1, MAX_NODES))
_WEIGHTS = np.zeros((MAX_NODES + 1, MAX_NODES))
for _n in range(1, MAX_NODES + 1):
    _x, _w = np.polynomial.legendre.leggauss(_n)
    _NODES[_n, :_n] = _x
    _WEIGHTS[_n, :_n] = _w


def quadrature_tables() -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1]; row ``n`` holds the ``n``-node rule."""
    return _NODES, _WEIGHTS


@nb.njit(cache=True, inline="always")
def node_count(power: int) -> int:
    """Gauss-Legendre nodes that integrate ``x * m(x) ** power`` exactly (capped)."""
    n = power // 2 + 2
    return n if n < MAX_NODES else MAX_NODES


@nb.njit(cache=True, inline="always")
def _polynomial_piece(
    a: float, b: float, ma: float, mb: float, power: int, nodes: np.ndarray, weights: np.ndarray
) -> tuple[float, float]:
    """Integrals of ``m ** power`` and ``x m ** power`` on ``[a, b]``, m linear from ma to mb."""
    if b <= a:
        return 0.0, 0.0
    if power == 1:
        # Trapezoid: exact closed form, and the common case.
        length = b - a
        area = 0.5 * length * (ma + mb)
        moment = length * (a * (2.0 * ma + mb) + b * (ma + 2.0 * mb)) / 6.0
        return area, moment
    n = node_count(power)
    half = 0.5 * (b - a)
    mid = 0.5 * (a + b)
    area = 0.0
    moment = 0.0
    for i in range(n):
        t = nodes[n, i]
        x = mid + half * t
        m = 0.5 * (ma + mb) + 0.5 * (mb - ma) * t
        g = m**power * weights[n, i] * half
        area += g
        moment += x * g
    return area, moment


@nb.njit(cache=True, inline="always")
def clipped_integrals(
    xs: np.ndarray,
    ms: np.ndarray,
    start: int,
    stop: int,
    power: int,
    clip: float,
    nodes: np.ndarray,
    weights: np.ndarray,
) -> tuple[float, float]:
    """Area and first moment of ``min(mu ** power, clip)`` for the points ``xs/ms[start:stop]``.

    ``clip >= 1`` means no clipping. The points must cover the whole universe (the
    caller extends shoulders to the variable's range).
    """
    area = 0.0
    moment = 0.0
    if clip <= 0.0:
        return 0.0, 0.0
    level = clip ** (1.0 / power) if clip < 1.0 else 2.0  # mu above `level` is clipped
    for i in range(start, stop - 1):
        x0 = xs[i]
        x1 = xs[i + 1]
        m0 = ms[i]
        m1 = ms[i + 1]
        if x1 <= x0:
            continue
        above0 = m0 > level
        above1 = m1 > level
        if above0 == above1:
            if above0:
                area += clip * (x1 - x0)
                moment += clip * 0.5 * (x1 * x1 - x0 * x0)
            else:
                a, mo = _polynomial_piece(x0, x1, m0, m1, power, nodes, weights)
                area += a
                moment += mo
        else:
            xc = x0 + (level - m0) * (x1 - x0) / (m1 - m0)
            if above0:
                area += clip * (xc - x0)
                moment += clip * 0.5 * (xc * xc - x0 * x0)
                a, mo = _polynomial_piece(xc, x1, level, m1, power, nodes, weights)
            else:
                a, mo = _polynomial_piece(x0, xc, m0, level, power, nodes, weights)
                area += clip * (x1 - xc)
                moment += clip * 0.5 * (x1 * x1 - xc * xc)
            area += a
            moment += mo
    return area, moment


@nb.njit(cache=True, inline="always")
def membership(xs: np.ndarray, ms: np.ndarray, start: int, stop: int, x: float) -> float:
    """Piecewise-linear membership of ``x``; constant beyond the first and last points."""
    if x <= xs[start]:
        return ms[start]
    for i in range(start + 1, stop):
        if x <= xs[i]:
            x0 = xs[i - 1]
            return ms[i - 1] + (x - x0) * (ms[i] - ms[i - 1]) / (xs[i] - x0)
    return ms[stop - 1]
