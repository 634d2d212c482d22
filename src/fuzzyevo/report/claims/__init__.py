"""The claims of the paper's section 7, each checked against a database by a stated rule.

Each rule is written in the claim's ``rule`` field and applied mechanically, so a
reader can disagree with the threshold but not with how it was applied. A claim
whose configurations are not in the database is "not tested". A last entry, not a
claim of the paper, checks what the claims about abstraction rest on: whether evolution
beat a composite that reads no state, was equivalent to it or worse. It stands alone
and sets no other claim aside.

One module per claim family: ``monolithic`` (1, 3), ``abstraction`` (2, 4, 5),
``generalization`` (6, 7) and ``baseline`` (the state-free check), with the thresholds
and helpers they share in ``common``; this package's entry is here.
"""

from __future__ import annotations

from collections.abc import Callable

from fuzzyevo.report.claims.abstraction import (
    composites_immediately,
    initial_population_3d,
    no_difference_between_abstractions,
)
from fuzzyevo.report.claims.baseline import (
    against_constant,
    evolution_beats_constant,
)
from fuzzyevo.report.claims.common import (
    INCONCLUSIVE,
    NOT_SUPPORTED,
    NOT_TESTED,
    PARTLY,
    SUPPORTED,
    Claim,
)
from fuzzyevo.report.claims.generalization import (
    evolved_goalseek,
    generalization_loss_2d_ca_gs_ra,
)
from fuzzyevo.report.claims.monolithic import (
    against_monolithic,
    composites_beat_monolithic,
    monolithic_no_traction,
)
from fuzzyevo.report.data import ReportData

__all__ = [
    "CLAIMS",
    "INCONCLUSIVE",
    "NOT_SUPPORTED",
    "NOT_TESTED",
    "PARTLY",
    "SUPPORTED",
    "Claim",
    "against_constant",
    "against_monolithic",
    "check_claims",
    "composites_beat_monolithic",
    "composites_immediately",
    "evolution_beats_constant",
    "evolved_goalseek",
    "generalization_loss_2d_ca_gs_ra",
    "initial_population_3d",
    "monolithic_no_traction",
    "no_difference_between_abstractions",
]

#: In the paper's order (claims 1 to 7), then the state-free check the claims about
#: abstraction (2, 4, 5) rest on: last, so the paper's claims keep their numbers.
CLAIMS: tuple[Callable[[ReportData], Claim], ...] = (
    monolithic_no_traction,
    composites_immediately,
    composites_beat_monolithic,
    initial_population_3d,
    no_difference_between_abstractions,
    generalization_loss_2d_ca_gs_ra,
    evolved_goalseek,
    evolution_beats_constant,
)


def check_claims(data: ReportData) -> list[Claim]:
    return [claim(data) for claim in CLAIMS]
