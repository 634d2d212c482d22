"""Runs of a learner other than GE (reinforcement learning): their spec, state and
results, and the registry through which a higher package supplies the learner.

The experiment layer never imports a learner (torch, stable-baselines3, gymnasium):
a package registers one with :func:`register_learner` (``fuzzyevo.rl`` registers
``ppo`` and ``sac`` on import; another package may do the same, or name a module in
the entry-point group ``fuzzyevo.learners`` that registers on import). A learner is a
name, its hyperparameters with their defaults, and ``advance``: a module-level
function ``advance(run_id, spec, state, threads) -> RLOutcome`` that trains one
evaluation interval from the last checkpoint, evaluates, and once the budget is spent
tests the Best-of-Run. Executors send that function to their workers by reference, so
a worker imports the learner's module itself.

Protocol (paper, section 6, as :class:`~fuzzyevo.experiment.parameters.RunSpec`):
seed ``s`` trains on fold ``s mod 10`` (with ``rl.training_folds = 8``: on the 8 folds
other than the next two, as GE runs with ``ge.training_folds = 8``), selects on fold
``(s + 1) mod 10`` and tests on fold ``(s + 2) mod 10``; the Best-of-Run is the
evaluated policy with the highest mean validation fitness (the earliest on ties).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Literal

import numpy as np

from fuzzyevo.behaviors.tasks import get_task
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.folds import (
    DEFAULT_TRAINING_FOLDS,
    check_training_folds,
    seed_folds,
    training_folds_of,
)
from fuzzyevo.registry import Registry
from fuzzyevo.world.environment_files import EnvironmentSet, check_fits
from fuzzyevo.world.params import WorldParams

#: The action spaces a learner acts in: the motor commands, or the DOAs of the
#: task's hand-made primitives (``fuzzyevo.envs``' ``action``).
ACTIONS = ("motor", "doa")


class LearnerError(FuzzyevoError):
    """An RL parameter or hyperparameter outside its allowed range."""


@dataclass(frozen=True)
class Learner:
    name: str
    defaults: Mapping[str, float | int]  # the hyperparameters it takes, with defaults
    advance: Callable[..., RLOutcome]
    description: str = ""
    #: named settings of the hyperparameters (a block's ``setting = NAME``), each
    #: giving every hyperparameter: e.g. ``sb3-defaults``, the library's own
    settings: Mapping[str, Mapping[str, float | int]] = field(default_factory=dict)


def _checked(name: str, learner: object) -> Learner:
    if not isinstance(learner, Learner):
        raise LearnerError(f"{learner!r} is not a fuzzyevo Learner")
    return learner


def _provided(entry: str, loaded: object) -> list[tuple[str, Learner]]:
    """An entry point of ``fuzzyevo.learners`` is a module that registers its learners
    on import (nothing more to add), or a :class:`Learner`."""
    return [(loaded.name, loaded)] if isinstance(loaded, Learner) else []


#: Every learner by name (the entry points of ``fuzzyevo.learners`` imported on the
#: first lookup; ``fuzzyevo.rl``, which registers ppo and sac without importing torch,
#: also when the package's metadata is not installed).
REGISTRY: Registry[Learner] = Registry(
    "learner",
    "fuzzyevo.learners",
    check=_checked,
    provider=_provided,
    shipped=("fuzzyevo.rl",),
    error=LearnerError,
)


def register_learner(learner: Learner) -> None:
    REGISTRY.register(_checked("", learner).name, learner, "register_learner")


def learners() -> dict[str, Learner]:
    """Every registered learner (the entry points' modules imported on first use)."""
    return dict(REGISTRY.items())


def get_learner(name: str) -> Learner:
    return REGISTRY.get(name)


@dataclass(frozen=True)
class RLParams:
    """A learner's budget and schedule.

    Attributes:
        budget: training agent-steps (every agent's step counts one).
        eval_every: training agent-steps between evaluations of the deterministic policy
            on the validation fold; each is a checkpoint too (at most this much is lost
            to a kill). The last interval may be shorter.
        n_envs: agents stepped together in one vector-environment call.
        hyperparameters: (name, value) pairs over the learner's defaults, sorted.
        training_folds: the folds the agents train on, as ``GEParams.training_folds``
            (1: the seed's fold; 8: all but validation and testing); left out of
            :meth:`as_dict` at 1, so the keys of stored runs stay as they were.
        action_repeat: simulation steps each action holds for (the environments'
            ``action_repeat``); the budget and ``eval_every`` count simulation steps,
            not decisions. Left out of :meth:`as_dict` at 1, as ``training_folds``.
    """

    budget: int = 100_000
    eval_every: int = 10_000
    n_envs: int = 16
    hyperparameters: tuple[tuple[str, float | int], ...] = ()
    training_folds: int = DEFAULT_TRAINING_FOLDS
    action_repeat: int = 1

    def __post_init__(self) -> None:
        check_training_folds(self.training_folds, LearnerError)
        for name in ("budget", "eval_every", "n_envs", "action_repeat"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise LearnerError(f"{name} must be a whole number >= 1, not {value!r}")

    @property
    def evaluations(self) -> int:
        """The training intervals (the curve has one point more: the untrained policy)."""
        return -(-self.budget // self.eval_every)

    def with_setting(self, algorithm: str, name: str, **over: float | int) -> RLParams:
        """These parameters with learner ``algorithm``'s named setting ``name`` (e.g.
        ``sb3-defaults``) as the hyperparameters, ``over`` over it: what a block's
        ``setting = NAME`` gives."""
        settings = get_learner(algorithm).settings
        if name not in settings:
            raise LearnerError(
                f"unknown setting {name!r} of {algorithm} (choose from "
                f"{', '.join(sorted(settings)) or 'none'})"
            )
        values = {**settings[name], **over}
        return replace(self, hyperparameters=tuple(sorted(values.items())))

    def as_dict(self) -> dict:
        data: dict[str, Any] = {
            "budget": self.budget,
            "eval_every": self.eval_every,
            "n_envs": self.n_envs,
            "hyperparameters": dict(self.hyperparameters),
        }
        if self.training_folds != DEFAULT_TRAINING_FOLDS:
            data["training_folds"] = self.training_folds
        if self.action_repeat != 1:
            data["action_repeat"] = self.action_repeat
        return data


@dataclass(frozen=True)
class RLSpec:
    """One learner run: a pure function of these fields (and torch's arithmetic)."""

    task: str
    dims: int
    algorithm: str
    action: str
    seed: int
    rl: RLParams = field(default_factory=RLParams)
    world: WorldParams = field(default_factory=WorldParams)
    environments: EnvironmentSet | None = field(default=None, kw_only=True)
    #: the store's kind of run (``fuzzyevo.store.kinds``)
    kind: ClassVar[Literal["learner"]] = "learner"

    def __post_init__(self) -> None:
        task = get_task(self.task)
        if self.action not in ACTIONS:
            raise LearnerError(f"unknown action {self.action!r} (choose from motor, doa)")
        if self.action == "doa" and not task.has_hierarchy:
            raise LearnerError(f"{self.task} has no primitives to give DOAs to")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise LearnerError(f"seed must be a whole number >= 0, not {self.seed!r}")
        if self.environments is not None:
            check_fits(self.environments, task, self.dims, self.world)

    @property
    def controller(self) -> str:
        """The name the report gives this configuration: ``ppo-motor``, ``sac-doa``."""
        return f"{self.algorithm}-{self.action}"

    @property
    def folds(self) -> tuple[int, int, int]:
        """The seed's nominal folds, as ``RunSpec.folds``; training: :attr:`train_folds`."""
        return seed_folds(self.seed)

    @property
    def train_folds(self) -> tuple[int, ...]:
        return training_folds_of(self.seed, self.rl.training_folds)

    @property
    def label(self) -> str:
        n = self.rl.training_folds
        folds = "" if n == DEFAULT_TRAINING_FOLDS else f"/train{n}folds"
        return f"{self.task}/{self.dims}d/{self.controller}/seed{self.seed}{folds}"

    def piece_seed(self, evaluation: int) -> int:
        """The seed of interval ``evaluation`` (torch, sb3, the environments' draws):
        from the run's seed, its configuration and the interval, so every interval
        starts from its checkpoint and this seed whether or not the run was killed."""
        digest = hashlib.sha256(f"{self.task}/{self.dims}/{self.controller}".encode()).digest()
        sequence = np.random.SeedSequence(
            [self.seed, int.from_bytes(digest[:8], "little"), evaluation]
        )
        return int(sequence.generate_state(1, np.uint32)[0])

    def as_dict(self) -> dict:
        data: dict[str, Any] = {
            "kind": "rl",
            "task": self.task,
            "dims": self.dims,
            "algorithm": self.algorithm,
            "action": self.action,
            "seed": self.seed,
            "rl": self.rl.as_dict(),
            "world": self.world.as_dict(),
        }
        if self.environments is not None:
            data["environments"] = self.environments.as_dict()
        return data

    def key(self) -> str:
        text = json.dumps(self.as_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    @classmethod
    def from_dict(cls, data: dict) -> RLSpec:
        rl = dict(data["rl"])
        rl["hyperparameters"] = tuple(sorted(rl["hyperparameters"].items()))
        return cls(
            data["task"],
            data["dims"],
            data["algorithm"],
            data["action"],
            data["seed"],
            RLParams(**rl),
            WorldParams(**data["world"]),
            environments=(
                EnvironmentSet.from_dict(data["environments"]) if "environments" in data else None
            ),
        )


@dataclass(frozen=True)
class RLState:
    """A run after ``evaluations`` intervals: the model (sb3's zip, with its optimizer),
    the best model on validation so far, the replay buffer of an off-policy learner."""

    evaluations: int
    agent_steps: int
    model: bytes
    best_model: bytes
    best_evaluation: int = -1
    best_agent_steps: int = 0
    best_validation: float = float("-inf")
    best_validation_per_env: tuple[float, ...] = ()
    buffer: bytes | None = None

    def to_json(self) -> dict:
        return {
            "evaluations": self.evaluations,
            "agent_steps": self.agent_steps,
            "best_evaluation": self.best_evaluation,
            "best_agent_steps": self.best_agent_steps,
            "best_validation": self.best_validation if self.best_evaluation >= 0 else None,
            "best_validation_per_env": list(self.best_validation_per_env),
        }

    @classmethod
    def from_json(
        cls, data: dict, model: bytes, best_model: bytes, buffer: bytes | None
    ) -> RLState:
        best = data["best_validation"]
        return cls(
            data["evaluations"],
            data["agent_steps"],
            model,
            best_model,
            data["best_evaluation"],
            data["best_agent_steps"],
            float("-inf") if best is None else best,
            tuple(data["best_validation_per_env"]),
            buffer,
        )


@dataclass(frozen=True)
class RLRecord:
    """One point of the learning curve: the deterministic policy after ``agent_steps``
    training agent-steps, scored on the validation fold, which took
    ``validation_steps`` simulation steps more (every step a method simulates is
    counted, each kind apart: training here, validation beside it)."""

    evaluation: int
    agent_steps: int
    validation: float  # mean over the fold's environments
    validation_per_env: tuple[float, ...]
    training_return: float | None  # mean return of the interval's finished episodes
    episodes: int  # training episodes finished in the interval
    seconds: float  # the interval's training and evaluation time (a cost)
    validation_steps: int = 0  # the agent-steps of this evaluation's episodes


@dataclass(frozen=True)
class RLResult:
    bor_evaluation: int
    bor_agent_steps: int
    bor_validation: float
    bor_validation_per_env: tuple[float, ...]
    bor_test: float
    bor_test_per_env: tuple[float, ...]
    bor_model: bytes
    bor_test_steps: int = 0  # the agent-steps of the testing fold's episodes


@dataclass(frozen=True)
class RLOutcome:
    run_id: int
    state: RLState
    records: list[RLRecord]
    result: RLResult | None
    seconds: float
    worker: int
    versions: str = ""  # JSON: the learner's libraries (torch, stable-baselines3)
