"""The cross-validation protocol: which folds a run of a given seed trains,
validates and tests on.

The environments of a (task, dims) form 10 folds (:data:`~fuzzyevo.world.environments.FOLDS`;
4 environments each in the standard set, N/10 in a set of N). A run with seed ``s``
validates on fold ``(s + 1) mod 10`` and tests on fold ``(s + 2) mod 10``; 30
consecutive seeds use every fold three times in each of those roles. What it trains
on is the one choice the paper's sentence ("ten folds of four environments each for
use in cross-validation", section 6) leaves open, so it is a parameter,
``training_folds`` (:data:`TRAINING_FOLDS`):

* ``1`` (the default, and every stored run's reading): the seed's own fold,
  ``s mod 10``. A run sees 4 training environments.
* ``8`` (the usual reading of k-fold cross-validation): the 8 folds that are neither
  its validation fold nor its testing fold, in fold order. A run sees 32 training
  environments of the 40, and ``s mod 10`` is one of them.

Validation and testing are the same under both readings, so a run and its
8-fold twin of the same seed are scored on the same environments.
"""

from __future__ import annotations

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.environments import FOLDS

#: The values ``training_folds`` may take: the seed's fold alone, or every fold but
#: the validation and testing folds. Nothing between has a reading in the paper.
TRAINING_FOLDS = (1, FOLDS - 2)
#: The value that leaves a run as every run was before the parameter existed (so
#: specifications leave it out at this value and keep their keys).
DEFAULT_TRAINING_FOLDS = 1


def check_training_folds(value: object, error: type[FuzzyevoError]) -> int:
    """``value`` if it is one of :data:`TRAINING_FOLDS`, else ``error``. Only a true
    ``int`` passes: ``True`` is an int to Python and ``8.0`` compares equal to 8, but a
    key is the JSON of the spec, and ``8.0`` would give a second key for one run."""
    if type(value) is not int or value not in TRAINING_FOLDS:
        allowed = " or ".join(str(n) for n in TRAINING_FOLDS)
        raise error(f"training_folds must be {allowed}, not {value!r}")
    return value


def seed_folds(seed: int) -> tuple[int, int, int]:
    """The seed's nominal folds, (training, validation, testing): what the store keeps
    in a run's ``train_fold``, ``validation_fold`` and ``test_fold``. With
    ``training_folds = 8`` the first is one of the eight the run trains on."""
    return (seed % FOLDS, (seed + 1) % FOLDS, (seed + 2) % FOLDS)


def training_folds_of(seed: int, training_folds: int = DEFAULT_TRAINING_FOLDS) -> tuple[int, ...]:
    """The folds a run of ``seed`` trains on, in fold order (the module says which)."""
    training, validation, test = seed_folds(seed)
    if training_folds == 1:
        return (training,)
    check_training_folds(training_folds, FuzzyevoError)
    return tuple(f for f in range(FOLDS) if f not in (validation, test))


def describe_training(training_folds: int) -> str:
    """How a report or a command line says which reading the runs used."""
    if training_folds == 1:
        return "the seed's fold (s mod 10)"
    return f"the {training_folds} folds other than the validation and testing folds"
