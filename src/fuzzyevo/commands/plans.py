"""What ``fuzzyevo run --dry-run`` prints: an experiment's runs, GE block by block, then
its learner runs, each with its world and environments; and a world spelled as the
command-line arguments that give it."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["learner_plan", "plan", "seed_list", "world_name", "world_note"]


def plan(experiment: Any) -> list[str]:
    """The experiment's runs, block by block, with each block's world and environments,
    then its learner runs (:func:`learner_plan`)."""
    lines = [f"{experiment.name}: {experiment.run_count} runs"]
    for block, specs in experiment.block_runs:
        sizes = [len({getattr(s, k) for s in specs}) for k in ("task", "dims", "controller")]
        seeds = len({s.seed for s in specs})
        worlds = {world_name(s.world) for s in specs}
        where = "; ".join(sorted({environments_note(s.environments) for s in specs}))
        lines.append(
            f"  {block}: {len(specs)} runs ({sizes[0]} tasks x {sizes[1]} dims x {sizes[2]} "
            f"controllers x {seeds} seeds); world: {', '.join(sorted(worlds))}; {where}"
        )
    return lines + learner_plan(experiment.learner_runs)


def world_name(world: Any) -> str:
    """A world by its preset's name, or else as the arguments that give it."""
    from fuzzyevo.world.presets import preset_name

    return preset_name(world) or world_note(world)


def environments_note(environments: Any) -> str:
    """Where a run's episodes come from: an environment set's origin and fold size."""
    if not environments:
        return "the standard environments, folds of 4"
    return f"{environments.origin or 'environments'}, folds of {environments.fold_size}"


def learner_plan(runs: Sequence[Any]) -> list[str]:
    """The learner runs (:class:`~fuzzyevo.experiment.learners.RLSpec`): a line per
    learner, action, task, dims, world, environments and schedule (what a learner block
    gives), with its seeds, budget, training folds and settings over the learner's
    defaults (a named setting by its name)."""
    from fuzzyevo.experiment.learners import get_learner

    groups: dict[tuple, list[int]] = {}
    for run in runs:
        world = world_name(run.world)
        key = (run.algorithm, run.action, run.task, run.dims, world, run.environments, run.rl)
        groups.setdefault(key, []).append(run.seed)
    lines = []
    for (algorithm, action, task, dims, world, environments, rl), seeds in groups.items():
        chosen = dict(rl.hyperparameters)
        named = [n for n, v in get_learner(algorithm).settings.items() if v == chosen]
        over = (
            f"setting {named[0]}"
            if named
            else ", ".join(f"{k} {v}" for k, v in rl.hyperparameters) or "the learner's defaults"
        )
        folds = f", training on {rl.training_folds} folds" if rl.training_folds != 1 else ""
        lines.append(
            f"  {algorithm} on {action}: {len(seeds)} runs ({task} {dims}D, seeds "
            f"{seed_list(seeds)}); budget {rl.budget:,} agent-steps in {rl.evaluations} "
            f"evaluations, {rl.n_envs} agents, action repeat {rl.action_repeat}{folds}; "
            f"{over}; world: {world}; {environments_note(environments)}"
        )
    return lines


def seed_list(seeds: Sequence[int]) -> str:
    """``0-9`` for a run of consecutive seeds, else the seeds with commas."""
    ordered = sorted(seeds)
    if len(ordered) > 2 and ordered == list(range(ordered[0], ordered[-1] + 1)):
        return f"{ordered[0]}-{ordered[-1]}"
    return ", ".join(map(str, ordered))


def world_note(world: Any) -> str:
    """The world as command-line arguments: the nearest preset and the fields that differ."""
    from fuzzyevo.world.presets import DEFAULT_PRESET, PRESETS

    def changed(name: str) -> list[str]:
        preset = PRESETS[name].as_dict()
        return [f"{k}={v}" for k, v in world.as_dict().items() if preset[k] != v]

    name = min(PRESETS, key=lambda n: (len(changed(n)), n != DEFAULT_PRESET))
    words = [] if name == DEFAULT_PRESET else [f"--world-preset {name}"]
    words += [f"--world {c}" for c in changed(name)]
    return " ".join(words) if words else "the default"
