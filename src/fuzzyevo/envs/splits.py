"""A run's cross-validation split for an environment: ``gym.make(ID, seed=S,
split="train" | "validation" | "test")`` gives exactly the environments a GE run (or a
learner run) with seed ``S`` trains, validates or tests on.

The folds come from :mod:`fuzzyevo.experiment.folds`, the one home of the protocol
(:attr:`RunSpec.folds <fuzzyevo.experiment.parameters.RunSpec.folds>` reads the same
function): seed ``s`` trains on fold ``s mod 10``, validates on ``(s + 1) mod 10`` and
tests on ``(s + 2) mod 10``; with ``training_folds=8`` the training split is the 8
folds that are neither (the other reading of the paper's cross-validation). A fold of
a set of N environments is N/10 consecutive ones
(:func:`~fuzzyevo.world.environments.fold_indices`). ``folds=[f, ...]`` names the
folds directly instead.
"""

from __future__ import annotations

from collections.abc import Sequence

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.folds import DEFAULT_TRAINING_FOLDS, seed_folds, training_folds_of
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.environments import FOLDS, fold_indices

__all__ = ["SPLITS", "SplitError", "split_environments", "split_folds"]

#: The splits of a run, in the order of its roles.
SPLITS = ("train", "validation", "test")


class SplitError(FuzzyevoError):
    """A split, seed or fold list that names no run's environments."""


def split_folds(
    seed: int, split: str, training_folds: int = DEFAULT_TRAINING_FOLDS
) -> tuple[int, ...]:
    """The folds of ``split`` for a run of ``seed``, in fold order."""
    if not isinstance(split, str) or split not in SPLITS:
        raise SplitError(
            f"unknown split {split!r}{_nearest(split)} (choose from {', '.join(SPLITS)})"
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SplitError(f"seed must be a whole number >= 0, not {seed!r}")
    try:
        training = training_folds_of(seed, training_folds)  # checks training_folds too
    except FuzzyevoError as error:
        raise SplitError(str(error)) from None
    return training if split == "train" else (seed_folds(seed)[SPLITS.index(split)],)


def _nearest(split: object) -> str:
    """The did-you-mean of a bad split; a prefix counts too (``"val"``: validation),
    since difflib's ratio misses short abbreviations."""
    if not isinstance(split, str):
        return ""
    near = did_you_mean(split.lower(), SPLITS)
    prefixed = [s for s in SPLITS if split and s.startswith(split.lower())]
    return near or (f" (did you mean {prefixed[0]!r}?)" if prefixed else "")


def split_environments(
    count: int,
    seed: int | None = None,
    split: str | None = None,
    folds: Sequence[int] | None = None,
    training_folds: int = DEFAULT_TRAINING_FOLDS,
) -> tuple[int, ...]:
    """The indices (into a set of ``count``) an environment draws from: a run's split
    (``seed`` and ``split``), the environments of ``folds``, or all of them."""
    if folds is not None:
        if seed is not None or split is not None:
            raise SplitError("give folds=, or seed= with split=, not both")
        chosen = [int(f) for f in folds]
        bad = [f for f in chosen if not 0 <= f < FOLDS]
        if not chosen or bad or len(set(chosen)) != len(chosen):
            raise SplitError(f"folds must be distinct folds in 0..{FOLDS - 1}, not {list(folds)}")
    elif split is not None or seed is not None:
        if split is None:
            raise SplitError(f"seed= picks a run's folds: give split= too ({', '.join(SPLITS)})")
        if seed is None:
            raise SplitError(f"split={split!r} is a run's: give seed= too (its folds' seed)")
        chosen = list(split_folds(seed, split, training_folds))
    else:
        return tuple(range(count))
    try:
        return tuple(i for f in sorted(chosen) for i in fold_indices(f, count))
    except FuzzyevoError as error:
        raise SplitError(str(error)) from None
