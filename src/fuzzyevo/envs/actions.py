"""The action spaces of the environments, and the one map from a DOA action to DOAs.

Both variants act in the symmetric box ``[-1, 1]^n``, so that a learner whose
untrained policy has mean zero (PPO's Gaussian, SAC's squashed Gaussian, any network
whose last layer starts near zero) starts in the middle of the box:

* ``action="motor"``: the motor commands themselves, each in [-1, 1] (the kernel's
  range): action 0 turns by 0, pitches by 0 and keeps the speed.
* ``action="doa"``: one value per top-level behavior of the hierarchy, mapped
  affinely to its degree of applicability by :func:`doa_of_action`,

  .. math:: \\mathrm{DOA} = \\frac{\\operatorname{clip}(a, -1, 1) + 1}{2},

  so a = -1 switches the behavior off (DOA 0), a = 1 gives it full weight (DOA 1) and
  a = 0 gives DOA 0.5. An untrained zero-mean policy's first actions therefore weigh
  every primitive equally at 0.5; as the Center of Sums divides the weighted sum of
  the primitives' sets by the sum of their weights, equal DOAs of 0.5 fuse to the same
  commands as equal DOAs of 1 (halving is exact in binary floating point), which is
  the *equal-DOA composite*. (Before this map the DOA box was [0, 1]: PPO's Gaussian
  clipped to it set about half of the first DOAs to 0, switching behaviors off.)

:func:`action_of_doa` is the inverse, ``a = 2 DOA - 1``, which a controller that
gives DOAs (:class:`~fuzzyevo.envs.FuzzyPolicy` with ``output="doa"``) uses to act in
the DOA environment. The round trip ``doa_of_action(action_of_doa(d))`` gives ``d``
back exactly for ``d = 0`` and for ``d`` in [0.25, 1] (both operations are then exact);
below 0.25 ``2d - 1`` is rounded to the spacing of floats near -1, so the DOA comes
back within 2**-55 of ``d``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ACTIONS", "ACTION_HIGH", "ACTION_LOW", "action_of_doa", "doa_of_action"]

#: The action spaces: the motor commands, or the DOAs of the top-level behaviors.
ACTIONS = ("motor", "doa")
#: Every variant's box, per component (symmetric, so a zero-mean policy is neutral).
ACTION_LOW, ACTION_HIGH = -1.0, 1.0


def doa_of_action(action: np.ndarray) -> np.ndarray:
    """The DOAs of a DOA action: ``(clip(a, -1, 1) + 1) / 2``, component by component
    (outside the box the action saturates, as sb3 clips a Gaussian sample)."""
    return (np.clip(np.asarray(action, np.float64), ACTION_LOW, ACTION_HIGH) + 1.0) / 2.0


def action_of_doa(doa: np.ndarray) -> np.ndarray:
    """The DOA action that gives ``doa`` (in [0, 1]): ``2 doa - 1``, the inverse of
    :func:`doa_of_action` (exact at 0 and on [0.25, 1]; the module says why)."""
    return 2.0 * np.asarray(doa, np.float64) - 1.0
