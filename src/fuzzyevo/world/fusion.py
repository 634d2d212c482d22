"""Fusion: how the primitives' weighted outputs become one motor command.

Each primitive ``k`` evaluated for an agent (weight ``w_k > 0``: the product of the
DOAs on its path) gives, per motor output ``m``, the Center-of-Sums numerator and
denominator of its fired sets, ``num_k,m = sum_r mu_r A_r c_r`` and ``den_k,m =
sum_r mu_r A_r`` over its rules ``r`` that fired (strength ``mu_r``) and conclude on
``m`` with a set of area ``A_r`` and centroid ``c_r`` (product implication,
:mod:`fuzzyevo.fuzzy.blocks`). Its own crisp command is ``y_k,m = num_k,m /
den_k,m``. A fusion method folds these, primitive by primitive in pre-order, into an
accumulator ``(acc_num, acc_den, acc_best)`` that starts at ``(0, 0, 0)``
(:func:`fuse_add`), and turns it into the command (:func:`fuse_command`: ``acc_num /
acc_den``, 0 when ``acc_den`` is 0, so the agent holds its course and speed). The
method is chosen per controller by an integer code (``TreeArrays.fusion``), named in
the hierarchy file (``fusion = "center-of-sums"``, the default) and looked up in
:data:`FUSIONS`. Below, "fired" means ``den_k,m > 0``.

Methods (code: formula of ``command_m``):

``center-of-sums`` (0, the paper's Eqs. 3 and 4)::

    sum_k w_k num_k,m / sum_k w_k den_k,m

``first-primitive`` (1, a trivial method that proved the seam): the own command of
the first primitive in pre-order that fired for ``m`` (weights ignored)::

    y_j,m,  j = the first k with den_k,m > 0

``unit-area`` (2): Center of Sums with each concluded set scaled to unit area before
the DOA weighting (``A_r`` replaced by 1, centroids kept), so that term shapes no
longer arbitrate between primitives: DOAs and firing strengths do. The scaling is
done once, on the compiled primitives' sets (:func:`fuzzyevo.fuzzy.compiled.unit_area_sets`),
so the fold is Center of Sums'::

    sum_k w_k sum_r mu_r c_r / sum_k w_k sum_r mu_r

``threshold`` (3): Center of Sums over the primitives whose weight reaches the cut
``theta`` (``TreeArrays.fusion_cut``, the hierarchy's ``fusion_cut`` in [0, 1]); a
primitive below it is switched off::

    sum_{k: w_k >= theta} w_k num_k,m / sum_{k: w_k >= theta} w_k den_k,m

``winner-take-all`` (4): the primitive with the largest weight among those that fired
for ``m`` steers ``m`` alone (a tie goes to the first in pre-order)::

    y_j,m,  j = argmax_{k: den_k,m > 0} w_k

``weighted-crisp`` (5): the weight-averaged own commands of the primitives that fired
for ``m`` (each primitive one vote of its weight, whatever its sets' areas and
strengths)::

    sum_{k fired} w_k y_k,m / sum_{k fired} w_k

A method is one name in :data:`FUSIONS`, one branch in :func:`fuse_add`, and its
plain-Python twin in :func:`fuzzyevo.world.reference.fuse` (the oracle the tests hold
the kernel to). A method is compiled into the kernel, so it is added in this package,
not through an entry point: :data:`FUSIONS` is a :class:`~fuzzyevo.registry.Registry`
like the others (an unknown name suggests the nearest one), with no entry-point group.
"""

from __future__ import annotations

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.jit import njit
from fuzzyevo.registry import Registry

CENTER_OF_SUMS = 0
FIRST_PRIMITIVE = 1
UNIT_AREA = 2
THRESHOLD = 3
WINNER_TAKE_ALL = 4
WEIGHTED_CRISP = 5


class FusionError(FuzzyevoError):
    """An unknown fusion method, a code that is not a new whole number, or a cut that
    is not in [0, 1]."""


def _code(name: str, code: object) -> int:
    if isinstance(code, bool) or not isinstance(code, int) or code < 0:
        raise FusionError(f"fusion method {name!r}: a code is a whole number >= 0, not {code!r}")
    return code


#: The fusion methods by name: name -> the code the kernel branches on.
FUSIONS: Registry[int] = Registry(
    "fusion method",
    plural="fusion methods",
    check=_code,
    builtin={
        "center-of-sums": CENTER_OF_SUMS,
        "first-primitive": FIRST_PRIMITIVE,
        "unit-area": UNIT_AREA,
        "threshold": THRESHOLD,
        "winner-take-all": WINNER_TAKE_ALL,
        "weighted-crisp": WEIGHTED_CRISP,
    },
    error=FusionError,
)

#: The methods that read a cut (``fusion_cut``); every other method takes none.
CUT_METHODS = frozenset({"threshold"})


def fusion_code(name: str) -> int:
    """The kernel's code of the fusion method ``name`` (an unknown name suggests the
    nearest one)."""
    return FUSIONS.get(name)


def check_cut(method: str, cut: object) -> float:
    """``cut`` as the kernel reads it for ``method`` (0 for a method that takes none):
    a number in [0, 1] for a method of :data:`CUT_METHODS`, which needs one, and
    nothing for the others."""
    if method not in CUT_METHODS:
        if cut is not None:
            raise FusionError(f'fusion_cut applies to fusion = "threshold" only, not {method!r}')
        return 0.0
    if cut is None:
        raise FusionError(f"fusion {method!r} needs fusion_cut, a number in [0, 1]")
    if isinstance(cut, bool) or not isinstance(cut, int | float) or not 0.0 <= cut <= 1.0:
        raise FusionError(f"fusion_cut must be a number in [0, 1], not {cut!r}")
    return float(cut)


def register_fusion_method(name: str, code: int) -> int:
    """Name the kernel's fusion code ``code`` (a name or a code used already is an
    error); the kernel must know the code."""
    code = _code(name, code)
    for other, taken in FUSIONS.items():
        if taken == code:
            raise FusionError(f"fusion method {name!r}: code {code} is taken by {other!r}")
    return FUSIONS.register(name, code, "register_fusion_method")


DEFAULT_FUSION = "center-of-sums"


@njit(inline="always")
def fuse_add(
    code: int,
    cut: float,
    weight: float,
    num: float,
    den: float,
    acc_num: float,
    acc_den: float,
    acc_best: float,
) -> tuple[float, float, float]:
    """The accumulator after one more primitive's (``weight``, ``num``, ``den``);
    ``cut``: the threshold method's (ignored by the others); ``acc_best``: the
    largest weight yet (winner-take-all's; the others leave it)."""
    if code == FIRST_PRIMITIVE:
        if acc_den == 0.0 and den > 0.0:
            return num, den, acc_best
        return acc_num, acc_den, acc_best
    if code == THRESHOLD:
        if weight < cut:
            return acc_num, acc_den, acc_best
    elif code == WINNER_TAKE_ALL:
        if den > 0.0 and weight > acc_best:  # strictly: a tie keeps the earlier one
            return num, den, weight
        return acc_num, acc_den, acc_best
    elif code == WEIGHTED_CRISP:
        if den > 0.0:
            return acc_num + weight * (num / den), acc_den + weight, acc_best
        return acc_num, acc_den, acc_best
    # center-of-sums, unit-area (its sets were scaled when compiled) and threshold
    return acc_num + weight * num, acc_den + weight * den, acc_best


@njit(inline="always")
def fuse_command(code: int, acc_num: float, acc_den: float) -> float:
    """The command of an accumulator (every method here: its ratio, 0 when its
    denominator is 0: the agent holds its course and speed)."""
    return acc_num / acc_den if acc_den > 0.0 else 0.0
