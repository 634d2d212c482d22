"""Groups of runs, named by what differs, and the rule that says when a report is the paper's.

**Groups.** A run's *setting* is its stored specification (``RunSpec.as_dict``: task,
dims, controller, seed, ``ge{...}``, ``world{...}``, and whatever optional keys a
version of fuzzyevo adds, which it omits when they hold their default) flattened to
dotted keys (``world.max_steps``), without the seed (a hierarchy stands for its name
and an environment set for its digest: :data:`SUMMARIZED`). Runs with the same setting form
a group: they differ only in their seed, and so in their folds. No field is listed
here: a key added to the specification splits groups as soon as its value differs
between runs. A key some runs lack reads as ``default`` in the others' comparison.
So runs that differ only in ``ge.training_folds`` (which a run's specification holds
only at 8, the 1-fold default being every older run's) are never merged: they are
two groups, ``ca-gs 2D full, ge.training_folds=default`` (the seed's fold) and
``ca-gs 2D full, ge.training_folds=8``, and such an experiment is no longer the
paper's grid (a setting differs between runs) but gets the generic report. An
experiment whose runs all train on 8 folds is the paper's grid under the other
reading of its cross-validation; its report says so (:func:`training_notes`).

A group is named by its task, dims and controller as the paper's tables write them
(``ca-gs 2D full``), then ``key=value`` for every other key whose value is not the
same in all the experiment's runs, in key order (``ca-gs 2D full,
world.lateral_spread=3.0``); keys shared by every run are not named. Numbers are
written as JSON writes them, so ``3`` and ``3.0`` stay apart. Groups are listed by
task, dims, controller (the report's order) and then by the values that name them.

**The paper's report.** A report checks the paper's claims only for an experiment
that reproduces the paper (:func:`paper_departures` is empty), that is when

* every run is of one of the paper's tasks (CA-GS, CA-GS-RA, GOALSEEK) and
  controllers (monolithic, the four abstraction levels, the primitive);
* no run has a setting the paper does not have: its specification holds only task,
  dims, controller, seed, ``ge`` and ``world`` (so no hierarchy, primitives or
  environments of its own);
* nothing but task, dims, controller and seed differs between its runs: one world
  and one set of GE parameters for the whole grid, so each configuration (task,
  dims, controller) is exactly one group, as the claims' comparisons assume.

Any other experiment gets the generic report (:mod:`fuzzyevo.report.generic`). For
the paper's grids (``experiments/paper.toml``, ``quick.toml``) the groups are the
configurations, each named ``task dims controller``.
"""

from __future__ import annotations

import json
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from fuzzyevo.report.data import CONTROLLER_ORDER, Run

#: The keys that make a configuration; every group's name starts with them.
IDENTITY = ("task", "dims", "controller")
#: The paper's tasks, and the top-level keys of its runs' specifications.
PAPER_TASKS = ("ca-gs", "ca-gs-ra", "goalseek")
PAPER_KEYS = frozenset({"task", "dims", "controller", "seed", "ge", "world"})


class _Default:
    """The value of a key a run's specification lacks (the version's default)."""

    def __repr__(self) -> str:
        return "default"


DEFAULT: Hashable = _Default()


def _hashable(value: Any) -> Hashable:
    if isinstance(value, str | int | float | bool) or value is None:
        return value
    return json.dumps(value, sort_keys=True, separators=(",", ":"))  # a list, say


def flatten(spec: Mapping[str, Any], prefix: str = "") -> dict[str, Hashable]:
    """Nested tables as dotted keys: ``{"world": {"max_steps": 9}}`` gives
    ``{"world.max_steps": 9}``; any other value that is not a number, a string, a
    boolean or null (a list) becomes its JSON text."""
    flat: dict[str, Hashable] = {}
    for key, value in spec.items():
        if isinstance(value, Mapping) and value:
            flat.update(flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = _hashable(value)
    return flat


#: Settings that a run's spec stores whole but a group knows by one name: a hierarchy
#: by its name (which says where its primitives came from, e.g. ``ca-gs-ra,
#: goal-seek from evolve-goal-seek``: each seed's evolved primitive differs, and the
#: seeds of one block are one group), an environment set by its digest.
SUMMARIZED = {"hierarchy": "name", "environments": "sha256"}
#: What a summarized setting keeps beside its name, as keys of their own: a hierarchy's
#: fusion method and cut, so that one hierarchy fused two ways is two groups
#: (``fusion=unit-area``).
KEPT = {"hierarchy": ("fusion", "fusion_cut")}


def setting(run: Run) -> dict[str, Hashable]:
    """The run's flattened specification without the seed (task, dims and controller
    from the run itself, so that a run without a stored specification has them)."""
    spec = dict(run.spec)
    for key, field in SUMMARIZED.items():
        if isinstance(spec.get(key), Mapping) and field in spec[key]:
            whole = spec[key]
            spec[key] = whole[field]
            spec.update({kept: whole[kept] for kept in KEPT.get(key, ()) if kept in whole})
    flat = flatten(spec)
    flat.pop("seed", None)
    flat.update(task=run.task, dims=run.dims, controller=run.controller)
    return flat


def show(value: Hashable) -> str:
    """A setting's value as a group's name writes it."""
    if isinstance(value, str) or value is DEFAULT:
        return str(value)
    return json.dumps(value)


@dataclass(frozen=True)
class Group:
    """Runs that share every setting but the seed."""

    name: str
    setting: tuple[tuple[str, Hashable], ...]  # every key but the seed, in key order
    named: tuple[tuple[str, Hashable], ...]  # the keys beyond task, dims, controller named
    runs: tuple[Run, ...]  # by id

    @property
    def task(self) -> str:
        return self.runs[0].task

    @property
    def dims(self) -> int:
        return self.runs[0].dims

    @property
    def controller(self) -> str:
        return self.runs[0].controller

    def value(self, key: str) -> Hashable:
        return dict(self.setting).get(key, DEFAULT)

    def differences(self, other: Group) -> list[str]:
        """The keys whose values differ between the two groups, in key order."""
        keys = sorted({k for k, _ in self.setting} | {k for k, _ in other.setting})
        return [k for k in keys if repr(self.value(k)) != repr(other.value(k))]


def varying(runs: Sequence[Run]) -> list[str]:
    """The keys beyond task, dims and controller whose values are not the same in
    every run (a key some runs lack counts), in key order."""
    settings = [setting(r) for r in runs]
    keys = sorted(set().union(*settings)) if settings else []
    return [
        k
        for k in keys
        if k not in IDENTITY and len({repr(s.get(k, DEFAULT)) for s in settings}) > 1
    ]


def _order(value: Hashable) -> tuple:
    """Sorts the values of a key: the default first, then numbers, then the rest."""
    if value is DEFAULT:
        return (0, 0.0, "")
    if isinstance(value, int | float):
        return (1, float(value), "")
    return (2, 0.0, str(value))


def _controller_rank(controller: str) -> tuple[int, str]:
    if controller in CONTROLLER_ORDER:
        return (CONTROLLER_ORDER.index(controller), "")
    return (len(CONTROLLER_ORDER), controller)


def group_runs(runs: Sequence[Run]) -> list[Group]:
    """The runs' groups (see the module docstring), each group's runs by id."""
    named_keys = varying(runs)
    members: dict[tuple, list[Run]] = {}
    settings: dict[tuple, tuple[tuple[str, Hashable], ...]] = {}
    for run in runs:
        items = tuple(sorted(setting(run).items()))
        key = tuple((k, repr(v)) for k, v in items)  # repr: 3, 3.0 and True stay apart
        members.setdefault(key, []).append(run)
        settings[key] = items
    groups = []
    for key, members_ in members.items():
        values = dict(settings[key])
        named = tuple((k, values.get(k, DEFAULT)) for k in named_keys)
        first = members_[0]
        name = ", ".join(
            [f"{first.task} {first.dims}D {first.controller}"]
            + [f"{k}={show(v)}" for k, v in named]
        )
        groups.append(
            Group(name, settings[key], named, tuple(sorted(members_, key=lambda r: r.id)))
        )
    return sorted(
        groups,
        key=lambda g: (
            g.task,
            g.dims,
            _controller_rank(g.controller),
            [_order(v) for _, v in g.named],
        ),
    )


def paper_departures(runs: Sequence[Run]) -> list[str]:
    """How the runs depart from the paper's grid, one phrase each; none: the report
    checks the paper's claims (the rule is the module docstring's)."""
    out = []
    tasks = sorted({r.task for r in runs} - set(PAPER_TASKS))
    if tasks:
        out.append("tasks the paper does not have: " + ", ".join(tasks))
    controllers = sorted({r.controller for r in runs} - set(CONTROLLER_ORDER))
    if controllers:
        out.append("controllers the paper does not have: " + ", ".join(controllers))
    extra = sorted({k for r in runs for k in r.spec} - PAPER_KEYS)
    if extra:
        out.append("settings the paper does not have: " + ", ".join(extra))
    differing = varying(runs)
    if differing:
        out.append("settings that differ between runs: " + ", ".join(differing))
    return out


def training_folds(run: Run) -> int:
    """How many folds the run trained on (its spec's ``ge.training_folds``, else 1)."""
    ge = run.spec.get("ge", {})
    return int(ge.get("training_folds", 1)) if isinstance(ge, Mapping) else 1


def training_notes(runs: Sequence[Run]) -> list[str]:
    """A report's line on which reading of the paper's cross-validation its runs
    trained under, when any trained on more than its seed's fold (else none: the
    default, whose reports stay as they were)."""
    counts = sorted({training_folds(r) for r in runs})
    if counts in ([], [1]):
        return []
    which = (
        "every run trained"
        if counts == [8]
        else "the runs of the groups named `ge.training_folds=8` trained (the others on "
        "their seed's fold alone)"
    )
    return [
        f"- *Training folds*: {which} on the 8 folds other than their validation and "
        "testing folds (32 of the 40 standard environments; 8/10 of an environment "
        "file's), not on the seed's fold alone: the k-fold reading of the paper's \"ten "
        'folds of four environments each for use in cross-validation" (README, '
        "Experiments). Validation and testing folds are the seed's, as under the default."
    ]


def reproduces_paper(runs: Sequence[Run]) -> bool:
    return not paper_departures(runs)


def _parts(name: str) -> set[str]:
    return {part.strip().lower() for part in name.split(",")}


def find_group(groups: Sequence[Group], wanted: str) -> Group:
    """The group named ``wanted``; else the only one whose name has every comma-separated
    part of ``wanted`` as a part (``world.s=1`` is not ``world.s=12``); else the only one
    whose name contains it (either case). ``LookupError`` with one line naming the
    groups when there is none or more."""
    for group in groups:
        if group.name == wanted:
            return group
    matches = [g for g in groups if _parts(wanted) <= _parts(g.name)]
    if len(matches) != 1:
        matches = [g for g in groups if wanted.lower() in g.name.lower()]
    if len(matches) == 1:
        return matches[0]
    listed = "; ".join(g.name for g in groups)
    if not matches:
        raise LookupError(f"no group matches {wanted!r} (the groups: {listed})")
    raise LookupError(
        f"{wanted!r} matches {len(matches)} groups ({'; '.join(g.name for g in matches)}): "
        "give more of the name"
    )
