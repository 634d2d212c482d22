"""An experiment's protocol: the claim rules that will decide it, fixed before its data.

``fuzzyevo protocol EXPERIMENT.toml`` writes the protocol; ``fuzzyevo run`` stores it
in the database with the experiment's first run (the given file, checked, or the rules
of the running version), and the report recomputes the rules it applies and marks every
verdict whose rule is not the stored one ("rule changed after data: ...").

The protocol holds, for each claim, its title and its rule as the report prints it
(every threshold, margin and test is written in that text, so a changed number is a
changed rule), the run counts of each configuration, and the power plan at those
counts. The power plan uses a stated planning standard deviation ``sigma`` of the
paired differences of BoR testing fitness (:data:`PLANNING_SD`) and the asymptotic
relative efficiency of the Wilcoxon signed-rank test to the t test, ``3 / pi``:
``n_eff = 3 n / pi``. At ``n`` seeds, level ``alpha`` and power ``1 - beta``:

* minimal detectable paired difference, two-sided:
  ``MDE = (z(1 - alpha / 2) + z(1 - beta)) * sigma / sqrt(n_eff)`` (one-sided:
  ``z(1 - alpha)``);
* power of the paired equivalence test (TOST) at margin ``M`` when the true difference
  is 0: ``2 * Phi(M sqrt(n_eff) / sigma - z(1 - alpha)) - 1`` (0 when negative);
* seeds that TOST needs for power ``1 - beta`` at that margin:
  ``n = (pi / 3) * ((z(1 - alpha) + z(1 - beta / 2)) * sigma / M) ** 2``.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import tomllib
from collections import Counter
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from scipy.stats import norm

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.report.claims import Claim, check_claims
from fuzzyevo.report.claims.common import (
    FITNESS_MARGIN,
    PLANNING_SD,
    POWER,
    equivalence_margin,
)
from fuzzyevo.report.data import ReportData
from fuzzyevo.report.statistics import ALPHA
from fuzzyevo.store import StoredProtocol

#: The protocol file's format (a reader refuses another).
FORMAT = 1
#: The marker of a verdict whose rule is not the one stored with the first run.
CHANGED = "rule changed after data"


class ProtocolError(FuzzyevoError):
    """A protocol file that cannot be used: unreadable, of another experiment, or
    edited after the experiment's first run."""


def _empty() -> ReportData:
    return ReportData(Path("<protocol>"), (), (), 0, (), {}, {}, {}, ())


def claim_rules() -> list[dict[str, Any]]:
    """Each claim's number, title and rule, as the report of this version applies them
    (the rules are written without data: the claims checked on no runs)."""
    return [
        {"claim": k, "title": c.title, "rule": c.rule}
        for k, c in enumerate(check_claims(_empty()), start=1)
    ]


def experiment_digest(config: dict) -> str:
    """SHA-256 of an experiment file's parsed content (comments and layout aside)."""
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()


def power_plan(n: int, sigma: float = PLANNING_SD, alpha: float = ALPHA) -> dict[str, float]:
    """The module's formulas at ``n`` seeds: the minimal detectable paired differences,
    claim 5's equivalence margin there, and TOST's power and needed seeds at the
    fixed floor margin ``FITNESS_MARGIN``."""
    effective = 3.0 * n / math.pi
    z_power = float(norm.ppf(POWER))
    two, one = float(norm.ppf(1 - alpha / 2)), float(norm.ppf(1 - alpha))
    floor = FITNESS_MARGIN
    tost = 2.0 * float(norm.cdf(floor * math.sqrt(effective) / sigma - one)) - 1.0
    need = (math.pi / 3.0) * ((one + float(norm.ppf(1 - (1 - POWER) / 2))) * sigma / floor) ** 2
    return {
        "mde_two_sided": round((two + z_power) * sigma / math.sqrt(effective), 3),
        "mde_one_sided": round((one + z_power) * sigma / math.sqrt(effective), 3),
        "equivalence_margin": equivalence_margin(n),
        f"tost_power_at_{floor:g}_points": round(max(tost, 0.0), 3),
        f"tost_seeds_for_{floor:g}_points": math.ceil(need),
    }


def _toml_string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)  # a JSON string is a TOML basic string


def protocol_text(name: str, config: dict, labels: list[str]) -> str:
    """The protocol of experiment ``name`` (its parsed file ``config``; ``labels``: one
    per run, the configuration it belongs to), as TOML, the same text for the same
    rules and grid."""
    counts = Counter(labels)
    lines = [
        "# fuzzyevo protocol: the claim rules that decide this experiment, fixed before its",
        "# first run (fuzzyevo protocol; stored by fuzzyevo run --protocol with the first run)",
        f"format = {FORMAT}",
        f"experiment = {_toml_string(name)}",
        f'experiment_sha256 = "{experiment_digest(config)}"',
        f"alpha = {ALPHA!r}",
        f"power = {POWER!r}",
        f"planning_sd = {PLANNING_SD!r}",
        f"equivalence_margin_floor = {FITNESS_MARGIN!r}",
        "",
        "[runs]  # seeds per configuration",
        *(f"{_toml_string(label)} = {count}" for label, count in sorted(counts.items())),
        "",
        "[power_plan]  # at each run count (formulas: fuzzyevo.report.protocol)",
    ]
    for n in sorted(set(counts.values())):
        plan = power_plan(n)
        lines.append(f'"{n}" = {{ ' + ", ".join(f"{k} = {v!r}" for k, v in plan.items()) + " }")
    for rule in claim_rules():
        lines += [
            "",
            "[[rule]]",
            f"claim = {rule['claim']}",
            f"title = {_toml_string(rule['title'])}",
            f"rule = {_toml_string(rule['rule'])}",
        ]
    return "\n".join(lines) + "\n"


def experiment_protocol(experiment: Any) -> str:
    """The protocol of an experiment (:class:`fuzzyevo.experiment.grid.Experiment`) as
    this version's rules decide it."""
    specs = [*experiment.specs, *(p.spec for p in experiment.planned), *experiment.learner_runs]
    labels = [s.label.replace(f"/seed{s.seed}", "", 1) for s in specs]
    return protocol_text(experiment.name, experiment.config, labels)


@dataclass(frozen=True)
class ProtocolFile:
    path: Path
    text: str
    data: dict[str, Any]


def read_protocol_file(path: str | Path) -> ProtocolFile:
    """A protocol file, checked for its format (one line naming the file otherwise)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ProtocolError(f"{path}: cannot read ({getattr(error, 'strerror', error)})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ProtocolError(f"{path}: not a protocol file ({error})") from None
    if data.get("format") != FORMAT or not isinstance(data.get("rule"), list):
        raise ProtocolError(f"{path}: not a fuzzyevo protocol of format {FORMAT}")
    return ProtocolFile(path, text, data)


def check_against(protocol: ProtocolFile, experiment: Any) -> None:
    """The file must be the protocol of this experiment as it is now (its name and its
    file's content): a protocol of another grid decides nothing here."""
    where = protocol.path
    if protocol.data.get("experiment") != experiment.name:
        raise ProtocolError(
            f"{where}: experiment: the protocol of {protocol.data.get('experiment')!r}, "
            f"not of {experiment.name!r}"
        )
    if protocol.data.get("experiment_sha256") != experiment_digest(experiment.config):
        raise ProtocolError(
            f"{where}: experiment_sha256: the experiment file changed since this protocol "
            "was written (write it again with fuzzyevo protocol, before any run)"
        )


def changed_rules(stored_text: str) -> dict[int, str]:
    """The claims whose rule now differs from the stored protocol's, with what changed
    (a claim the stored protocol did not have is changed too)."""
    stored = {r["claim"]: r for r in tomllib.loads(stored_text).get("rule", [])}
    changed = {}
    for rule in claim_rules():
        before = stored.get(rule["claim"])
        if before is None:
            changed[rule["claim"]] = "the claim was not in the protocol"
        elif before["title"] != rule["title"]:
            changed[rule["claim"]] = f"the claim was {before['title']!r}"
        elif before["rule"] != rule["rule"]:
            changed[rule["claim"]] = f"the protocol's rule was: {before['rule']}"
    return changed


def mark_changed(claims: list[Claim], stored_text: str | None) -> list[Claim]:
    """``claims`` with ``CHANGED`` in the verdict of each whose rule is not the stored
    protocol's (none stored: unchanged, and the report says no protocol was frozen)."""
    if stored_text is None:
        return claims
    changed = changed_rules(stored_text)
    return [
        replace(c, verdict=f"{c.verdict} ({CHANGED}: {changed[k]})") if k in changed else c
        for k, c in enumerate(claims, start=1)
    ]


def freeze(
    experiment: Any,
    database: str | Path,
    given: ProtocolFile | None = None,
    check_only: bool = False,
) -> str:
    """Store the experiment's protocol with its first run (``given``, checked against
    the experiment, or this version's rules), or check the stored one: a given file
    must be the stored text, to the byte. A database whose runs started before
    protocols existed keeps none. Says what it did, in one line; errors change nothing.
    ``check_only``: every check, and nothing written."""
    from fuzzyevo.store import Store
    from fuzzyevo.store.protocols import read_state, sha256

    if given is not None:
        check_against(given, experiment)
    name = experiment.name
    stored, started = read_state(Path(database), name)
    if stored is not None:
        if given is not None and sha256(given.text) != stored.sha256:
            raise ProtocolError(
                f"{given.path}: edited after the first run of {name!r}: the database "
                f"holds the protocol of sha256 {stored.sha256[:16]}..., the file is "
                f"{sha256(given.text)[:16]}..."
            )
        return f"protocol: {name} decided by the rules stored with its first run"
    if started:
        if given is not None:
            raise ProtocolError(
                f"{given.path}: runs of {name!r} started before any protocol was stored: "
                "its rules can no longer be fixed before the data"
            )
        return f"protocol: none stored for {name} (its runs started before protocols)"
    if check_only:
        return f"protocol: {name} to be frozen with its first run"
    text = given.text if given is not None else experiment_protocol(experiment)
    with Store(database) as store:  # checks the file is ours (one line if not)
        stored = store.store_protocol(name, text)
    origin = str(given.path) if given is not None else "this version's rules"
    return f"protocol: {name} frozen from {origin} (sha256 {stored.sha256[:16]}...)"


def protocol_line(stored: StoredProtocol | None) -> str:
    """What the report says of the rules it applied."""
    if stored is None:
        return (
            "No protocol was stored with this experiment's first run (a database from "
            "before protocols, or runs made outside fuzzyevo run): the rules below are "
            "this version's."
        )
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(stored.stored))
    return (
        f"The rules were frozen with the first run ({when}, protocol sha256 "
        f"`{stored.sha256[:16]}`); a verdict whose rule is not the frozen one says "
        f'"{CHANGED}".'
    )
