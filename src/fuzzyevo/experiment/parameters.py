"""Parameters of an evolution run, with the paper's values (Table 1) as defaults,
and the specification of one run."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, fields
from typing import ClassVar, Literal

import numpy as np

from fuzzyevo.behaviors.tasks import controller_variables, get_task
from fuzzyevo.behaviors.tree import Hierarchy
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.folds import (
    DEFAULT_TRAINING_FOLDS,
    check_training_folds,
    seed_folds,
    training_folds_of,
)
from fuzzyevo.store.migrations import STORED_GENERATIONS_PER_TASK
from fuzzyevo.world.environment_files import EnvironmentSet, check_fits
from fuzzyevo.world.fusion import DEFAULT_FUSION
from fuzzyevo.world.params import WorldParams


class ParameterError(FuzzyevoError):
    """A GE or run parameter outside its allowed range."""


@dataclass(frozen=True)
class GEParams:
    """Grammatical-evolution parameters (defaults: the paper's Table 1).

    Attributes:
        population: genomes per generation (50).
        generations: generations evaluated, the initial one included (50).
        codon_bits: bits per codon (8).
        min_codons, max_codons: initial genome length range (50, 200).
        tournament_size: tournament selection size (7).
        crossover_probability: chance that a pair is crossed (1.0, one-point).
        elite_count: genomes copied unchanged into the next generation (0).
        mutation_probability: per-bit flip probability (0.01).
        max_wraps: codon wraps allowed in the mapping (2; not given by the paper).
        max_expansions: mapping expansions before only terminating choices (1000).
        max_rules: the most rules a ruleset may have (30; not given by the paper).
        training_folds: the folds a run trains on (:mod:`fuzzyevo.experiment.folds`):
            1, the seed's fold (4 environments), or 8, every fold but the validation
            and testing folds (32). The paper's sentence allows both; 1 is the
            default and every stored run's, so :meth:`as_dict` leaves it out at 1.

    How many generations one work item advances a run between checkpoints is not a GE
    parameter but how a grid is executed (``Experiment.generations_per_item``): a run's
    results do not depend on it.
    """

    population: int = 50
    generations: int = 50
    codon_bits: int = 8
    min_codons: int = 50
    max_codons: int = 200
    tournament_size: int = 7
    crossover_probability: float = 1.0
    elite_count: int = 0
    mutation_probability: float = 0.01
    max_wraps: int = 2
    max_expansions: int = 1000
    max_rules: int = 30
    training_folds: int = DEFAULT_TRAINING_FOLDS

    def __post_init__(self) -> None:
        # first, so that every bad value (3, 2.5, "8", True) gets the one message that
        # names what is allowed rather than the generic number checks below
        check_training_folds(self.training_folds, ParameterError)
        for f in fields(self):
            value = getattr(self, f.name)
            expected = float if f.type in ("float", float) else int
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(f"{f.name} must be a number, not {value!r}")
            if expected is int and int(value) != value:
                raise ParameterError(f"{f.name} must be a whole number, not {value!r}")
        for name in (
            "population",
            "generations",
            "codon_bits",
            "min_codons",
            "max_codons",
            "tournament_size",
            "max_expansions",
            "max_rules",
        ):
            if getattr(self, name) < 1:
                raise ParameterError(f"{name} must be at least 1, not {getattr(self, name)}")
        if self.codon_bits > 31:
            raise ParameterError("codon_bits must be at most 31")
        if self.min_codons > self.max_codons:
            raise ParameterError(
                f"min_codons ({self.min_codons}) is above max_codons ({self.max_codons})"
            )
        for name in ("crossover_probability", "mutation_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ParameterError(f"{name} must be in [0, 1], not {getattr(self, name)}")
        if not 0 <= self.elite_count <= self.population:
            raise ParameterError("elite_count must be between 0 and the population size")
        if self.max_wraps < 0:
            raise ParameterError("max_wraps cannot be negative")

    def as_dict(self) -> dict:
        """The parameters as stored in a run's specification (so in its key): every
        field but those of :data:`LATER_FIELDS` that hold their neutral value, so runs
        stored before such a field existed keep their keys and digests."""
        return {
            k: v
            for k, v in asdict(self).items()
            if not (k in LATER_FIELDS and v == LATER_FIELDS[k])
        }


#: GE fields added after runs were stored, each with the value that leaves a run as
#: it was before the field existed: :meth:`GEParams.as_dict` leaves them out at it.
LATER_FIELDS: dict[str, int] = {"training_folds": DEFAULT_TRAINING_FOLDS}


@dataclass(frozen=True)
class RunSpec:
    """One evolution run: a pure function of these fields.

    Cross-validation (paper, section 6): the 40 standard environments form 10 folds
    of 4. A run trains on fold ``seed mod 10``, validates on fold ``(seed + 1) mod 10``
    and tests on fold ``(seed + 2) mod 10``; 30 consecutive seeds use every fold
    three times in each role. With ``ge.training_folds = 8`` it trains on the 8 folds
    that are neither its validation nor its testing fold instead
    (:mod:`fuzzyevo.experiment.folds`). Its random numbers come from a generator
    seeded with the seed and the configuration's name, so two configurations with the
    same seed do not share streams (and a run and its 8-fold twin do share them: they
    start from the same population and differ in their training set alone).

    ``environments``: a set from a file or a generator in place of the standard one
    (None), which the spec carries whole (``as_dict`` stores it with its SHA-256), so
    a worker or another machine needs nothing else; its N environments form the same
    10 folds, of N/10 each. None leaves ``as_dict``, the key and the streams as they
    were. The world is stored as :meth:`WorldParams.record`: a world field added later
    (``obstacle_scatter``) is left out while it holds its neutral value, so the keys
    of runs stored before it existed stay as they were.
    """

    task: str
    dims: int
    controller: str
    seed: int
    ge: GEParams = field(default_factory=GEParams)
    world: WorldParams = field(default_factory=WorldParams)
    #: The behavior hierarchy, when not the task's own (a file's, or with primitives
    #: swapped); its rulesets travel inside the spec, so a run stays a pure function
    #: of its spec on any machine. None keeps the keys of runs from before it existed.
    hierarchy: Hierarchy | None = None
    environments: EnvironmentSet | None = field(default=None, kw_only=True)
    #: the store's kind of run (``fuzzyevo.store.kinds``)
    kind: ClassVar[Literal["ge"]] = "ge"

    def __post_init__(self) -> None:
        controller_variables(get_task(self.task), self.dims, self.controller, self.hierarchy)
        if self.environments is not None:
            check_fits(self.environments, get_task(self.task), self.dims, self.world)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"seed must be a whole number >= 0, not {self.seed!r}")

    @property
    def folds(self) -> tuple[int, int, int]:
        """The seed's nominal (training, validation, testing) folds, as the store keeps
        them; what the run trains on is :attr:`train_folds`."""
        return seed_folds(self.seed)

    @property
    def train_folds(self) -> tuple[int, ...]:
        """The folds the run trains on: ``(folds[0],)``, or 8 of them."""
        return training_folds_of(self.seed, self.ge.training_folds)

    @property
    def label(self) -> str:
        over = f"[{self.hierarchy.name}]" if self.hierarchy is not None else ""
        if self.hierarchy is not None and self.hierarchy.fusion != DEFAULT_FUSION:
            cut = self.hierarchy.fusion_cut
            method = self.hierarchy.fusion + (f"@{cut!r}" if cut is not None else "")
            over = f"[{self.hierarchy.name}, {method}]"
        # the 8-fold reading is named, so that a run and its 1-fold twin (same task,
        # controller and seed) are told apart wherever a label is all that is shown
        folds = "" if self.ge.training_folds == 1 else f"/train{self.ge.training_folds}folds"
        return f"{self.task}/{self.dims}d/{self.controller}{over}/seed{self.seed}{folds}"

    def rng(self) -> np.random.Generator:
        digest = hashlib.sha256(f"{self.task}/{self.dims}/{self.controller}".encode()).digest()
        return np.random.default_rng(
            np.random.SeedSequence([self.seed, int.from_bytes(digest[:8], "little")])
        )

    def as_dict(self) -> dict:
        """What the run is, as stored (its key is the hash of this). The GE table holds
        ``generations_per_task`` at the constant value it had by default when it was a
        GE parameter, so that the keys and digests of runs stored before stay as they
        were (:mod:`fuzzyevo.store.migrations`); how a grid is executed is not here."""
        data = {
            "task": self.task,
            "dims": self.dims,
            "controller": self.controller,
            "seed": self.seed,
            "ge": {**self.ge.as_dict(), "generations_per_task": STORED_GENERATIONS_PER_TASK},
            "world": self.world.record(),
        }
        if self.hierarchy is not None:
            data["hierarchy"] = self.hierarchy.as_dict()
        if self.environments is not None:
            data["environments"] = self.environments.as_dict()
        return data

    def key(self) -> str:
        """A stable identity: the same spec always has the same key."""
        text = json.dumps(self.as_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    @classmethod
    def from_dict(cls, data: dict) -> RunSpec:
        return cls(
            data["task"],
            data["dims"],
            data["controller"],
            data["seed"],
            GEParams(**{k: v for k, v in data["ge"].items() if k != "generations_per_task"}),
            WorldParams(**data["world"]),
            Hierarchy.from_dict(data["hierarchy"]) if data.get("hierarchy") else None,
            environments=(
                EnvironmentSet.from_dict(data["environments"]) if "environments" in data else None
            ),
        )
