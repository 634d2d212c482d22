"""An experiment file's learner blocks: ``controllers`` that name registered learners
(:mod:`fuzzyevo.experiment.learners`) instead of GE controllers::

    [[block]]
    tasks = ["ca-gs-ra"]
    dims = [2]
    controllers = ["ppo", "sac"]       # registered learners (fuzzyevo.rl: ppo, sac)
    actions = ["motor", "doa"]         # raw motor commands; DOAs over the primitives
    seeds = 5                          # the same folds as GE runs of these seeds
    [block.rl]
    budget = 200000                    # training agent-steps per run
    eval_every = 20000                 # validation (and a checkpoint) every so many
    n_envs = 16                        # agents per vector-environment call
    action_repeat = 4                  # optional: each action holds 4 simulation
                                       # steps (default 1); budgets count those steps
    training_folds = 8                 # optional: train on 8 folds (default: the file's
                                       # top-level [ge] training_folds, else 1)
    [block.rl.ppo]                     # hyperparameters over the learner's defaults
    learning_rate = 0.0003
    # setting = "sb3-defaults"         # or over a named setting: sb3's own defaults

A block's controllers are all GE controllers or all learners. Learner blocks take
the block keys ``tasks``, ``dims``, ``seeds``, ``world``, ``environments`` /
``generator``, ``name`` and ``experiment`` as GE blocks do (``experiment``: store the
runs in that experiment, such as the one a GE part of a study already ran in, so that
``fuzzyevo report --worlds`` reads both as one world); not ``ge``, ``skip``,
``hierarchy`` or ``primitives``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.experiment.environment_choice import EnvironmentChoice, EnvironmentResolver
from fuzzyevo.experiment.folds import DEFAULT_TRAINING_FOLDS
from fuzzyevo.experiment.learners import ACTIONS, RLParams, RLSpec, learners
from fuzzyevo.registry import did_you_mean
from fuzzyevo.world.params import WorldParams

Fail = Callable[[str, str], Exception]

#: The keys a learner block takes beside those of every block.
RL_KEYS = frozenset({"actions", "rl"})
#: Block keys that only GE blocks take.
GE_ONLY = ("ge", "skip", "hierarchy", "primitives", "fusions", "fusion_cut")
SCHEDULE = ("budget", "eval_every", "n_envs", "action_repeat")
#: The protocol's key: which folds the agents train on (``RLParams.training_folds``).
TRAINING = "training_folds"


def is_learner_block(controllers: list) -> bool:
    """True when the block's controllers name learners (all of them: else an error)."""
    names = learners()
    return any(c in names for c in controllers)


def _whole(fail: Fail, where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise fail(where, f"must be a whole number >= 1, not {value!r}")
    return value


def _params(fail: Fail, where: str, table: Any, algorithm: str, training_folds: int) -> RLParams:
    """``[block.rl]``; ``training_folds`` where it does not say (the file's ``[ge]``
    value: a learner block of a file whose GE runs train on 8 folds does too, so the
    two stay comparable seed by seed)."""
    if not isinstance(table, dict):
        raise fail(where, "must be a table")
    known = learners()
    allowed = {*SCHEDULE, TRAINING} | set(known)
    for key in table:
        if key not in allowed:
            raise fail(
                where,
                f"unknown key {key!r}{did_you_mean(key, allowed)} "
                f"(allowed: {', '.join(sorted(allowed))})",
            )
    schedule = {k: _whole(fail, f"{where}.{k}", table[k]) for k in SCHEDULE if k in table}
    own = table.get(algorithm, {})
    if not isinstance(own, dict):
        raise fail(f"{where}.{algorithm}", "must be a table")
    defaults = known[algorithm].defaults
    if "setting" in own:
        own = _setting(fail, f"{where}.{algorithm}.setting", own, known[algorithm].settings)
    for key, value in own.items():
        if key not in defaults:
            raise fail(
                f"{where}.{algorithm}",
                f"unknown key {key!r}{did_you_mean(key, defaults)} "
                f"(allowed: {', '.join(sorted(defaults))})",
            )
        if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
            raise fail(f"{where}.{algorithm}.{key}", f"must be a number >= 0, not {value!r}")
        if isinstance(defaults[key], int) and not isinstance(defaults[key], bool):
            if int(value) != value or value < 1:
                raise fail(
                    f"{where}.{algorithm}.{key}", f"must be a whole number >= 1, not {value!r}"
                )
            own = {**own, key: int(value)}
    try:
        return RLParams(
            **schedule,
            hyperparameters=tuple(sorted(own.items())),
            training_folds=table.get(TRAINING, training_folds),
        )
    except FuzzyevoError as error:
        raise fail(where, str(error)) from None


def _setting(fail: Fail, where: str, own: dict, settings: Any) -> dict:
    """A table with ``setting = NAME``: the named setting's hyperparameters, then the
    table's own keys over them."""
    name = own["setting"]
    if not isinstance(name, str) or name not in settings:
        near = did_you_mean(name, settings) if isinstance(name, str) else ""
        allowed = ", ".join(sorted(settings)) or "none"
        raise fail(where, f"unknown setting {name!r}{near} (choose from {allowed})")
    return {**settings[name], **{k: v for k, v in own.items() if k != "setting"}}


def learner_specs(
    block: dict,
    where: str,
    tasks: list,
    dims: list,
    controllers: list,
    seeds: list[int],
    world: WorldParams,
    choice: EnvironmentChoice | None,
    resolver: EnvironmentResolver,
    fail: Fail,
    training_folds: int = DEFAULT_TRAINING_FOLDS,
) -> list[RLSpec]:
    """The runs of a learner block (the caller has checked tasks, dims and seeds;
    ``training_folds``: the file's top-level ``[ge]`` value)."""
    known = learners()
    for controller in controllers:
        if controller not in known:
            raise fail(
                f"{where}.controllers",
                f"{controller!r} is not a learner: a block's controllers are all GE "
                f"controllers or all learners ({', '.join(sorted(known))})",
            )
    for key in GE_ONLY:
        if key in block:
            raise fail(f"{where}.{key}", "is for GE blocks, not learner blocks")
    actions = block.get("actions", ["motor"])
    if isinstance(actions, str):
        actions = [actions]
    if not isinstance(actions, list) or not actions:
        raise fail(f"{where}.actions", "must be a non-empty list")
    for action in actions:
        if action not in ACTIONS:
            near = did_you_mean(action, ACTIONS) if isinstance(action, str) else ""
            raise fail(
                f"{where}.actions",
                f"unknown value {action!r}{near} (choose from {', '.join(ACTIONS)})",
            )
    specs = []
    for task in tasks:
        for d in dims:
            sets = resolver.resolve(choice, _task(task), d, world)
            for algorithm in controllers:
                params = _params(
                    fail, f"{where}.rl", block.get("rl", {}), algorithm, training_folds
                )
                for action in actions:
                    for seed in seeds:
                        try:
                            specs.append(
                                RLSpec(
                                    task,
                                    d,
                                    algorithm,
                                    action,
                                    seed,
                                    params,
                                    world,
                                    environments=sets,
                                )
                            )
                        except FuzzyevoError as error:
                            raise fail(where, str(error)) from None
    return specs


def _task(name: str) -> Any:
    from fuzzyevo.behaviors.tasks import get_task

    return get_task(name)
