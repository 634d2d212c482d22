"""Environment generators: named functions that make a task's environment set.

A generator is a function ``generator(task, dims, world, rng) -> list[Environment]``:

* ``task`` is the task (``task.name``, and ``task.obstacles`` / ``task.hazards``:
  whether it senses obstacles and hazards; a set may only hold what its task senses);
* ``dims`` is 2 or 3 (an environment's points are 3-vectors; in 2D the third is 0);
* ``world`` the :class:`~fuzzyevo.world.params.WorldParams` of the runs (its generator
  fields, ``goal_distance_min`` and so on, are there to read; ``agent_radius`` must fit);
* ``rng`` a :class:`numpy.random.Generator` to draw every random number from, seeded
  from the generator's name, the task, dims and a seed (:func:`generator_rng`), so the
  same request gives the same set on every machine.

It returns the environments in fold order (10 folds: a multiple of 10 of them), which
are checked like a file's (:func:`~fuzzyevo.world.environment_files.environment_set`).

A generator may also take a keyword ``count``, the number of environments to make
(a positive multiple of 10: :func:`check_count`); it is passed only when one is asked
for (``generator = { name = "resampled", count = 120 }``, ``--count 120``), so a
generator without it serves every request without one, and a request without one
makes what it always made.

Shipped: ``crossing`` (team worlds, :mod:`fuzzyevo.world.teams`), ``bottleneck`` (team
worlds with a wall and one gap, :mod:`fuzzyevo.world.bottleneck`), ``corridor`` (team
worlds with a corridor through a plate, :mod:`fuzzyevo.world.corridor`), ``standard`` (the
task's standard environments: the paper's generator from
the task's fixed seed; ``rng`` is not used; no count: they are 40) and ``resampled``
(``count`` new environments, 40 by default, from the same generator and world
settings, drawn from ``rng``: a fresh set per seed, e.g. to test on environments no
one tuned anything on, or 120 for folds of 12. The draws are made in order, so the
first 40 of a count of 120 are the set of count 40 with the same seed). Register others with
:func:`register_environment_generator`, or from another package through the entry
point group ``fuzzyevo.environments`` (``name = "package.module:function"``), which is
read the first time a generator is looked up, and each entry point loaded when its
name is first used. A name is registered once: a second registration is an error.

Experiment files (``generator = "NAME"``) and ``fuzzyevo environments --generator
NAME`` call a generator once, in the main process; the runs carry the set it made, so
workers need neither the generator nor its package.
"""

from __future__ import annotations

import hashlib
import inspect
import re
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.registry import Registry
from fuzzyevo.world.bottleneck import bottleneck
from fuzzyevo.world.corridor import corridor
from fuzzyevo.world.environment_files import EnvironmentSet, TaskLike, environment_set
from fuzzyevo.world.environments import FOLDS, STANDARD_COUNT, Environment, generate
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.standard import standard_environments
from fuzzyevo.world.teams import crossing

GROUP = "fuzzyevo.environments"
#: Mixed into every generator's seed (as ``STANDARD_SEED`` is into the standard sets').
GENERATOR_SEED = 20_260_100

Generator = Callable[..., Sequence[Environment]]  # (task, dims, world, rng[, count=N])
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


class GeneratorError(FuzzyevoError):
    """An unknown, misnamed or twice-registered generator, or one that cannot load."""


def _checked(name: str, function: object) -> Generator:
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise GeneratorError(
            f"a generator's name is letters, digits, '.', '_' and '-', not {name!r}"
        )
    if not callable(function):
        raise GeneratorError(f"the environment generator {name!r} is not callable: {function!r}")
    return function


def register_environment_generator(name: str, function: Generator) -> None:
    """Make ``function`` the generator called ``name`` (an error if the name is taken)."""
    REGISTRY.register(name, function, "register_environment_generator")


def unregister_environment_generator(name: str) -> None:
    """Forget a registered generator (not a shipped one), e.g. to register it again
    after editing it in a notebook."""
    REGISTRY.unregister(name)


def generator_names() -> list[str]:
    """Every generator's name: registered and entry points (not loaded)."""
    return sorted(REGISTRY.names())


def environment_generator(name: str) -> Generator:
    """The generator called ``name`` (an entry point is loaded on first use)."""
    return REGISTRY.get(name)


def generator_rng(name: str, task: str, dims: int, seed: int) -> np.random.Generator:
    """The random generator a generator draws from for (task, dims, seed)."""
    digest = hashlib.sha256(f"{name}/{task}/{dims}".encode()).digest()
    return np.random.default_rng(
        np.random.SeedSequence([GENERATOR_SEED, int.from_bytes(digest[:8], "little"), seed])
    )


def check_count(count: object) -> int:
    """``count`` if it is a number of environments a generator may be asked for: a
    positive whole multiple of 10 (10 equal folds)."""
    if isinstance(count, bool) or not isinstance(count, int) or count <= 0 or count % FOLDS:
        raise GeneratorError(
            f"a generator's count is a positive multiple of {FOLDS} ({FOLDS} equal folds), "
            f"not {count!r}"
        )
    return count


def takes_count(function: Generator) -> bool:
    """The generator accepts the keyword ``count``."""
    try:
        parameters = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):  # a callable without a signature: do not guess
        return False
    return any(
        p.kind is inspect.Parameter.VAR_KEYWORD
        or (p.name == "count" and p.kind is not inspect.Parameter.POSITIONAL_ONLY)
        for p in parameters
    )


def generate_environments(
    name: str,
    task: TaskLike,
    dims: int,
    world: WorldParams,
    seed: int = 0,
    count: int | None = None,
) -> EnvironmentSet:
    """Call the generator ``name`` (with ``count``, if given) and check what it made."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise GeneratorError(f"a generator's seed is a whole number >= 0, not {seed!r}")
    function = environment_generator(name)
    rng = generator_rng(name, task.name, dims, seed)
    if count is None:
        made = function(task, dims, world, rng)
    else:
        check_count(count)
        if not takes_count(function):
            raise GeneratorError(f"the environment generator {name!r} does not take a count")
        made = function(task, dims, world, rng, count=count)
    details = [f"seed {seed}"] if seed else []
    details += [f"count {count}"] if count is not None else []
    origin = f"generator {name}" + (f" ({', '.join(details)})" if details else "")
    if not isinstance(made, Sequence):
        raise GeneratorError(f"{origin}: returned {type(made).__name__}, not a list")
    if count is not None and len(made) != count:
        raise GeneratorError(f"{origin}: made {len(made)} environments, not {count}")
    return environment_set(list(made), origin)


# ------------------------------------------------------------ the shipped generators


def task_world(task: TaskLike, world: WorldParams) -> WorldParams:
    """The world a task's environments are generated in (the one place that says it):
    the task's own generator settings over the world's, and no obstacles for a task
    that does not sense them."""
    if task.generator_settings:
        world = replace(world, **dict(task.generator_settings))  # type: ignore[arg-type]
    if task.obstacles:
        return world
    return replace(world, obstacles_min=0, obstacles_max=0)


def standard(
    task: TaskLike, dims: int, world: WorldParams, rng: np.random.Generator
) -> list[Environment]:
    """The task's 40 standard environments (from their fixed seed: ``rng`` is unused)."""
    return standard_environments(task.name, dims, task_world(task, world), task.hazards)


def resampled(
    task: TaskLike,
    dims: int,
    world: WorldParams,
    rng: np.random.Generator,
    count: int = STANDARD_COUNT,
) -> list[Environment]:
    """``count`` new environments from the standard sets' generator, drawn from ``rng``
    one after another (so a larger count extends a smaller one's set)."""
    params = task_world(task, world)
    return [generate(rng, dims, params, task.hazards) for _ in range(check_count(count))]


#: Every generator by name: the shipped ones, those given to
#: :func:`register_environment_generator`, and the entry points of ``fuzzyevo.environments``
#: (listed on the first lookup, each loaded when its name is first used).
REGISTRY: Registry[Generator] = Registry(
    "environment generator",
    GROUP,
    check=_checked,
    builtin={
        "standard": standard,
        "resampled": resampled,
        "crossing": crossing,
        "bottleneck": bottleneck,
        "corridor": corridor,
    },
    error=GeneratorError,
)
