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

import functools

import numpy as np

from fuzzyevo.jit import njit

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


def _cosine(theta: np.ndarray) -> np.ndarray:
    """cos on [0, pi] by its Taylor series: elementwise IEEE arithmetic only, so the
    same bits on every machine (numpy's ``cos`` may be a SIMD variant of the CPU)."""
    term = np.ones_like(theta)
    total = np.ones_like(theta)
    square = theta * theta
    for k in range(1, 30):
        term = -term * square / ((2 * k - 1) * (2 * k))
        total = total + term
    return total


def _legendre(n: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``P_{n-1}(x)``, ``P_n(x)`` and ``P_n'(x)`` by the three-term recurrences
    (``P_k' = P_{k-2}' + (2k - 1) P_{k-1}`` for the derivative: no ``1 - x^2``)."""
    previous, current = np.ones_like(x), x.copy()
    d_previous, d_current = np.zeros_like(x), np.ones_like(x)
    for k in range(2, n + 1):
        previous, current, d_previous, d_current = (
            current,
            ((2 * k - 1) * x * current - (k - 1) * previous) / k,
            d_current,
            d_previous + (2 * k - 1) * current,
        )
    return previous, current, d_current


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n``-node Gauss-Legendre rule on [-1, 1], nodes ascending.

    Newton's method on the Legendre polynomial ``P_n`` from the classical start
    ``cos(pi (i + 3/4) / (n + 1/2))``; weights ``2 / (n P_{n-1}(x) P_n'(x))`` (equal
    to ``2 / ((1 - x^2) P_n'(x)^2)`` at a root). Not
    ``numpy.polynomial.legendre.leggauss``: it starts from LAPACK's eigenvalues, whose
    last bits depend on the BLAS build and the processor, and the kernels' areas and
    moments must be the same everywhere. Only elementwise IEEE arithmetic, in a
    fixed order, is used here.
    """
    half = (n + 1) // 2
    i = np.arange(half, dtype=float)
    x = _cosine(np.pi * (i + 0.75) / (n + 0.5))  # descending, in (0, 1)
    converged = -1
    for iteration in range(100):
        _, value, slope = _legendre(n, x)
        step = value / slope
        x = x - step
        if converged < 0 and np.max(np.abs(step)) < 1e-15:
            converged = iteration
        if converged >= 0 and iteration >= converged + 2:
            break
    if n % 2:  # the middle node is exactly 0
        x[-1] = 0.0
    previous, _, slope = _legendre(n, x)
    weights = 2.0 / (n * previous * slope)
    nodes = np.concatenate([-x, x[: n // 2][::-1]])
    return nodes, np.concatenate([weights, weights[: n // 2][::-1]])


@functools.cache
def quadrature_tables() -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1]; row ``n`` holds the ``n``-node rule
    (made on first use: about 0.2 s)."""
    nodes = np.zeros((MAX_NODES + 1, MAX_NODES))
    weights = np.zeros((MAX_NODES + 1, MAX_NODES))
    for n in range(1, MAX_NODES + 1):
        nodes[n, :n], weights[n, :n] = gauss_legendre(n)
    return nodes, weights


@njit(inline="always")
def node_count(power: int) -> int:
    """Gauss-Legendre nodes that integrate ``x * m(x) ** power`` exactly (capped)."""
    n = power // 2 + 2
    return n if n < MAX_NODES else MAX_NODES


@njit(inline="always")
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


@njit(inline="always")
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


@njit(inline="always")
def membership(xs: np.ndarray, ms: np.ndarray, start: int, stop: int, x: float) -> float:
    """Piecewise-linear membership of ``x``; constant beyond the first and last points.

    On a segment ``[a, b]`` with ``t = (x - a) / (b - a)``: ``mu_a + t (mu_b - mu_a)``
    for ``t <= 1/2``, else ``mu_b + (t - 1) (mu_b - mu_a)``, so both ends are exact
    (a term that falls to 0 at ``b`` is 0 there, not 1e-16) and so is a flat segment.
    """
    if x <= xs[start]:
        return ms[start]
    for i in range(start + 1, stop):
        if x <= xs[i]:
            x0 = xs[i - 1]
            t = (x - x0) / (xs[i] - x0)
            change = ms[i] - ms[i - 1]
            if t <= 0.5:
                return ms[i - 1] + t * change
            return ms[i] + (t - 1.0) * change
    return ms[stop - 1]
