"""The tuning protocol's choice (docs/rl-comparison/tuning.md), from a tuning database.

For each learner and action, the setting with the highest mean, over the tuning
seeds, of the Best of Run's validation fitness; ties (within 1e-9) go to the setting
listed first in the experiment file. Only finished runs count, and a setting is
chosen only when all of its runs have finished; reads no testing figure.

    python studies/rl/tuning_choice.py results/rl-tuning/results.db experiments/rl-tuning.toml
"""

from __future__ import annotations

import json
import sqlite3
import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

from fuzzyevo.experiment.grid import load_experiment
from fuzzyevo.experiment.learners import RLSpec
from fuzzyevo.rl import LEARNER_SETTINGS
from fuzzyevo.store import queries

TIE = 1e-9


@dataclass(frozen=True)
class Tried:
    """One setting of one learner and action: its block, its runs' validation."""

    block: str
    order: int
    validation: tuple[float, ...]
    planned: int

    @property
    def complete(self) -> bool:
        return len(self.validation) == self.planned

    @property
    def mean(self) -> float:
        return sum(self.validation) / len(self.validation)


def choose(tried: Sequence[Tried]) -> Tried | None:
    """The protocol's choice among one learner-and-action's settings: None until every
    setting's runs have finished."""
    if not tried or not all(t.complete for t in tried):
        return None
    best = max(t.mean for t in tried)
    return min((t for t in tried if t.mean >= best - TIE), key=lambda t: t.order)


def _setting_key(spec: RLSpec) -> str:
    return json.dumps([dict(spec.rl.hyperparameters), spec.rl.action_repeat], sort_keys=True)


def label(spec: RLSpec) -> str:
    """A setting as tuning.md names it."""
    chosen = dict(spec.rl.hyperparameters)
    for name, values in LEARNER_SETTINGS[spec.algorithm].items():
        if chosen == values:
            return f"{name}, repeat {spec.rl.action_repeat}"
    over = ", ".join(f"{k} {v}" for k, v in sorted(chosen.items()))
    return f"committed, {over}, repeat {spec.rl.action_repeat}"


def settings(db_path: str, experiment_path: str) -> dict[tuple[str, str], list[Tried]]:
    """Per (algorithm, action), every setting the file lists, in its order, with the
    Best-of-Run validation of its finished runs."""
    experiment = load_experiment(experiment_path)
    planned: dict[tuple[str, str], dict[str, list]] = defaultdict(dict)
    names: dict[str, str] = {}
    for order, spec in enumerate(experiment.learner_runs):
        key = _setting_key(spec)
        entry = planned[spec.algorithm, spec.action].setdefault(key, [order, 0])
        entry[1] += 1
        names.setdefault(key, label(spec))
    with sqlite3.connect(db_path) as db:
        ids = tuple(e.id for e in queries.experiments(db))
        rows = queries.learner_runs(db, ids)
    found: dict[tuple[str, str, str], list[float]] = defaultdict(list)
    for row in rows:
        if row.status != "done" or row.bor_validation is None:
            continue
        spec = RLSpec.from_dict(json.loads(row.spec))
        found[row.algorithm, row.action, _setting_key(spec)].append(row.bor_validation)
    out: dict[tuple[str, str], list[Tried]] = {}
    for (algorithm, action), keys in planned.items():
        out[algorithm, action] = [
            Tried(names[key], order, tuple(found[algorithm, action, key]), count)
            for key, (order, count) in sorted(keys.items(), key=lambda kv: kv[1][0])
        ]
    return out


def main(argv: list[str]) -> int:
    db_path, experiment_path = argv
    for (algorithm, action), tried in settings(db_path, experiment_path).items():
        chosen = choose(tried)
        print(f"## {algorithm} {action}: " + (chosen.block if chosen else "not decided yet"))
        for t in tried:
            mean = f"{t.mean:8.2f}" if t.validation else "       -"
            print(f"  {t.block:<40} {mean}  ({len(t.validation)} of {t.planned} runs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
