"""The search for worlds where coordination matters (issue 22 item 3), steps 2 and 3
of the science protocol: it measures every candidate against the acceptance criteria
committed before it (docs/coordination/criteria.md, commit b66be66). No evolution.

    export NUMBA_NUM_THREADS=1
    python studies/coordination/search.py > docs/coordination/search-output.md

**The candidates** (``studies/coordination/worlds.py``: ``CANDIDATES``, in this
order; the paper's time scale, sensors, Table 2 fitness unless a runaway weight of
ours is named, the shipped primitives unchanged; 40 environments each, ten folds of
four, made by the candidate's registered generator):

1. ``goal-hazard`` (CA-GS-RA): a hazard of radius r centred within 0.2 r of the goal,
   and two traps (a cup of overlapping obstacles of radius 2.5, 6 from its centre,
   open towards the start, centred on the segment at 0.3 and 0.55 of the way, +-0.05,
   within 1 of it sideways) each marked by a hazard of radius 15 at its centre;
   optionally s obstacles (radius 2 to 4) scattered across the region (0.35 of the
   start-goal distance, as ``cluttered``). Grid, in order: runaway weight (ours)
   w in (0.15, 0.06) x r in (10, 14) x s in (0, 4).
2. ``corridor`` (CA-GS-RA): at 0.25, 0.5 and 0.75 of the way a pair of hazards
   (radius 12 to 18) on both sides of the segment, their edges c from it; the paper's
   obstacles along the segment; the goal hazard of radius 10; runaway weight 0.3
   (ours). Grid: c in (2, 5).
3. ``goal-guard`` (CA-GS and CA-GS-RA): obstacles of radius 2.5 beside the goal, on a
   cup around it open towards the start (2D: at +-35 and +-75 degrees from the
   straight-on direction beyond the goal; 3D: rings of 5 and 7 at those angles; none
   straight behind), their surface g from the goal's centre; the paper's obstacles
   (and for CA-GS-RA its hazards) along the segment; optionally s scattered
   obstacles. Grid, in order: g in (3, 4) x s in (0, 4).
4. ``clutter`` (CA-GS and CA-GS-RA): the ``cluttered`` generator (scatter 0.35),
   obstacles (min, max) in ((14, 18), (18, 24)) (``cluttered``: 8 to 12); for
   CA-GS-RA the paper's hazards.

(Family 5 of criteria.md, primitives whose rules always fire, is not in this round:
it is the first widening step if no candidate meets every criterion. Round 1 met
none, so ``--round 2`` measures ``worlds.WIDENED``, stated in docs/coordination/search.md
before it ran: the variant primitives of ``always/`` in the paper tasks' standard
environments and in the worlds of families 1 and 3, with the same hand-made
composites, measures, verdict and preference.)

    python studies/coordination/search.py --round 2 > docs/coordination/search-output-2.md

Round 2 met none either, so ``--round 3`` measures ``worlds.WINNER_TAKE_ALL``, stated in
docs/coordination/search.md before it ran, with criteria.md's amendment of the same
commit (a candidate may name its fusion method): the shipped primitives and the
paper's hierarchies fused by ``winner-take-all`` (``studies/coordination/wta/``), with
hand-made composites written for that fusion (``wta/handmade-<hierarchy>-<d>d.rules``),
first in the paper tasks' standard environments, then in every round-1 candidate's
40 environments, in round 1's order; the same measures, verdict and preference.

    python studies/coordination/search.py --round 3 > docs/coordination/search-output-3.md

Round 3 met every criterion in 3D only, so ``--round 4`` measures ``worlds.CA_VARIANTS``,
stated in docs/coordination/search.md before it ran: round 3's `paper` candidate with
each of the eight 2D COLLISIONAVOIDANCE variants of ``wta_ca/`` (``v0``: the shipped
rules, whose rows must be round 3's as printed), in 2D only, the hand-made composites
of ``wta/`` unchanged; it chooses no world (the statement's amendment) and reports per
variant whether CA-GS-RA 2D meets every criterion.

    python studies/coordination/search.py --round 4 > docs/coordination/search-output-4.md

**What is measured**, per candidate, task and dims (2, 3), on its 40 environments,
fusion center-of-sums (the criteria's; round 3's candidates name winner-take-all,
criteria.md's amendment), in one process:

- (a) the equal-DOA composite (every DOA ``FULL``) and the best constant composite
  (the best mean fitness over all 40 of the 25 / 125 constant composites of
  ``fuzzyevo.experiment.baselines``, the first in its order on ties): mean fitness
  and goal share;
- (b) the hand-made composite (``studies/coordination/handmade-<hierarchy>-<d>d.rules``,
  written before any candidate was measured): mean fitness and goal share;
- (c) each primitive alone (the shipped one giving the motor commands): goal share;
- (d) the best 3-rule monolithic arc's goal share. ``docs/robustness/presets_search.py``,
  which criteria.md names, holds no arcs (the 3-rule arc is described in
  docs/robustness/presets.md and the README: "curve left while the goal is far, turn
  right when it is near"), so the arcs are made here, as criteria.md describes them
  (a constant steer and speed whatever the state), with the two homing rules the
  README's arc has near the goal::

      IF goal-arrival-time IS NOT T THEN steer-dir IS D AND steer-speed IS S
      IF goal-arrival-time IS T AND goal-dir IS LEFT THEN steer-dir IS LEFT
      IF goal-arrival-time IS T AND goal-dir IS RIGHT THEN steer-dir IS RIGHT

  D in the 5 steer-dir terms, S in (SLOWER, SAME, FASTER), T in (NOW, REAL_SOON,
  SOON); in 3D the first rule also sets steer-dir-phi to P (its 5 terms) and the
  homing rules read goal-dir-theta and set steer-dir-theta: 45 arcs in 2D, 225 in 3D.

**The verdict** per case: (a) both the equal-DOA and the best constant composite
score at most 100 mean, or both reach the goal in at most 60%; (b) the hand-made
composite scores at least 135 and reaches the goal in at least 90%; (c) each
primitive alone reaches the goal in at most 20%; (d) the best arc reaches the goal in
less than 20%. **The choice**, per hierarchy (CA-GS, CA-GS-RA): the first candidate
in the order above, built for it, that meets every criterion in 2D and in 3D; none,
if none does (then what each missed is reported and the search widened by a stated
step committed before it runs).

The ``paper`` world's shipped ``ca-gs`` and ``ca-gs-ra`` tasks are measured the same
way first, as a reference (not a candidate).
"""

from __future__ import annotations

import itertools
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from worlds import (  # noqa: E402
    CA_VARIANTS,
    CANDIDATES,
    WIDENED,
    WINNER_TAKE_ALL,
    Candidate,
    register,
)

from fuzzyevo.behaviors.controllers import Controller  # noqa: E402
from fuzzyevo.behaviors.tasks import (  # noqa: E402
    Task,
    controller_variables,
    get_task,
    task_environments,
)
from fuzzyevo.experiment.baselines import constant_ruleset, constant_terms  # noqa: E402
from fuzzyevo.fuzzy.language import parse_ruleset  # noqa: E402
from fuzzyevo.fuzzy.rules import Ruleset  # noqa: E402
from fuzzyevo.world.environments import EnvironmentBatch  # noqa: E402
from fuzzyevo.world.params import WorldParams  # noqa: E402
from fuzzyevo.world.simulator import OUTCOMES  # noqa: E402

GOAL, COLLISION = OUTCOMES.index("goal"), OUTCOMES.index("collision")
WORLD = WorldParams()  # paper

#: The criteria (docs/coordination/criteria.md).
STATE_FREE_MEAN = 100.0  # (a) at most, or
STATE_FREE_GOAL = 0.60  # (a) at most
HANDMADE_MEAN = 135.0  # (b) at least
HANDMADE_GOAL = 0.90  # (b) at least
PRIMITIVE_GOAL = 0.20  # (c) at most
ARC_GOAL = 0.20  # (d) below

STEER = ("LEFT", "SMALL_LEFT", "CENTER", "SMALL_RIGHT", "RIGHT")
PITCH = ("DOWN", "SMALL_DOWN", "CENTER", "SMALL_UP", "UP")
SPEED = ("SLOWER", "SAME", "FASTER")
NEAR = ("NOW", "REAL_SOON", "SOON")


@dataclass(frozen=True)
class Score:
    """One controller in the 40 environments."""

    description: str
    mean: float
    goal: float
    collision: float

    def show(self) -> str:
        return f"{self.mean:.1f} ({self.goal:.0%} goal, {self.collision:.0%} coll.)"


@dataclass(frozen=True)
class Case:
    task: str
    dims: int
    equal: Score
    best_constant: Score
    handmade: Score
    primitives: tuple[Score, ...]
    best_arc: Score

    def missed(self) -> list[str]:
        """The criteria this case misses, one phrase each."""
        out = []
        e, b = self.equal, self.best_constant
        by_mean = e.mean <= STATE_FREE_MEAN and b.mean <= STATE_FREE_MEAN
        by_goal = e.goal <= STATE_FREE_GOAL and b.goal <= STATE_FREE_GOAL
        if not (by_mean or by_goal):
            out.append(
                f"(a) equal {e.mean:.1f} / {e.goal:.0%}, best constant {b.mean:.1f} / {b.goal:.0%}"
            )
        h = self.handmade
        if not (h.mean >= HANDMADE_MEAN and h.goal >= HANDMADE_GOAL):
            out.append(f"(b) hand-made {h.mean:.1f} / {h.goal:.0%}")
        for p in self.primitives:
            if p.goal > PRIMITIVE_GOAL:
                out.append(f"(c) {p.description} alone {p.goal:.0%}")
        if self.best_arc.goal >= ARC_GOAL:
            out.append(f"(d) arc {self.best_arc.description} {self.best_arc.goal:.0%}")
        return out


def scores(
    task: Task, dims: int, kind: str, rulesets: list[Ruleset], names: list[str], batch
) -> list[Score]:
    """Every ruleset in every environment (one simulator call)."""
    result = Controller(task, dims, kind).run(rulesets, batch, WORLD)
    shape = (len(rulesets), len(batch))
    fitness = result.fitness.reshape(shape)
    outcome = result.outcome.reshape(shape)
    return [
        Score(
            name,
            math.fsum(float(x) for x in fitness[i]) / shape[1],
            float(np.mean(outcome[i] == GOAL)),
            float(np.mean(outcome[i] == COLLISION)),
        )
        for i, name in enumerate(names)
    ]


def handmade(task: Task, hierarchy: str, dims: int, folder: Path = HERE) -> Ruleset:
    path = folder / f"handmade-{hierarchy}-{dims}d.rules"
    inputs, outputs = controller_variables(task, dims, "full")
    return parse_ruleset(path.read_text(), str(path.name), inputs=inputs, outputs=outputs)


def arc_texts(dims: int) -> list[tuple[str, str]]:
    """(description, rules) of every 3-rule arc."""
    made = []
    theta = "steer-dir" if dims == 2 else "steer-dir-theta"
    goal = "goal-dir" if dims == 2 else "goal-dir-theta"
    pitches = (None,) if dims == 2 else PITCH
    for d, p, s, t in itertools.product(STEER, pitches, SPEED, NEAR):
        pitch = f" AND steer-dir-phi IS {p}" if p else ""
        text = (
            f"IF goal-arrival-time IS NOT {t} THEN {theta} IS {d}{pitch} AND steer-speed IS {s}\n"
            f"IF goal-arrival-time IS {t} AND {goal} IS LEFT THEN {theta} IS LEFT\n"
            f"IF goal-arrival-time IS {t} AND {goal} IS RIGHT THEN {theta} IS RIGHT\n"
        )
        made.append((f"{d}{'/' + p if p else ''}, {s}, near {t}", text))
    return made


def best(found: list[Score], key) -> Score:
    values = [key(s) for s in found]
    return found[int(np.argmax(values))]  # the first of equal maxima


def measure(task: Task, hierarchy: str, dims: int, folder: Path = HERE) -> Case:
    batch = EnvironmentBatch.of(task_environments(task, dims, WORLD))
    assert len(batch) == 40
    candidates = constant_terms(task)
    constants = scores(
        task,
        dims,
        "hierarchy",
        [constant_ruleset(task, dims, terms) for terms in candidates],
        [", ".join(terms) for terms in candidates],
        batch,
    )
    equal = constants[candidates.index(("FULL",) * len(task.primitives))]
    (hand,) = scores(
        task, dims, "hierarchy", [handmade(task, hierarchy, dims, folder)], ["hand-made"], batch
    )
    alone = scores(
        task,
        dims,
        "single",
        [p.ruleset(dims) for p in task.default_hierarchy().primitives()],
        list(task.primitives),
        batch,
    )
    inputs, outputs = controller_variables(task, dims, "monolithic")
    arcs = arc_texts(dims)
    arc_scores = scores(
        task,
        dims,
        "single",
        [parse_ruleset(text, name, inputs=inputs, outputs=outputs) for name, text in arcs],
        [name for name, _ in arcs],
        batch,
    )
    return Case(
        task.name,
        dims,
        equal,
        best(constants, lambda s: s.mean),
        hand,
        tuple(alone),
        best(arc_scores, lambda s: s.goal),
    )


def table(title: str, cases: list[Case]) -> list[str]:
    lines = [
        f"| {title} | equal DOAs (a) | best constant (a) | hand-made (b) | primitives alone, "
        "goal (c) | best arc, goal (d) | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in cases:
        missed = c.missed()
        alone = ", ".join(f"{p.description} {p.goal:.0%}" for p in c.primitives)
        lines.append(
            f"| {c.dims}D | {c.equal.show()} | {c.best_constant.show()} "
            f"[{c.best_constant.description}] | {c.handmade.show()} | {alone} | "
            f"{c.best_arc.goal:.0%} [{c.best_arc.description}] | "
            f"{'meets every criterion' if not missed else 'missed: ' + '; '.join(missed)} |"
        )
    return lines


#: The widening steps by round: their candidates, and the title of their output.
ROUNDS = {
    2: (WIDENED, " --round 2: the first widening step"),
    3: (WINNER_TAKE_ALL, " --round 3: the second widening step, winner-take-all"),
    4: (CA_VARIANTS, " --round 4: the third widening step, COLLISIONAVOIDANCE variants, 2D"),
}
#: Round 4 measures 2D only (3D keeps the shipped COLLISIONAVOIDANCE: round 3's rows).
ROUND_DIMS = {4: (2,)}
ROUND_3_OUTPUT = HERE.parent.parent / "docs" / "coordination" / "search-output-3.md"


def round_3_rows(hierarchy: str, dims: int) -> str:
    """The `paper` world's row of a hierarchy and dims in round 3's output, as printed."""
    text = ROUND_3_OUTPUT.read_text().split("## wta-paper (paper)\n", 1)[1].split("\n## ", 1)[0]
    table = text.split(f"| {hierarchy} | equal DOAs", 1)[1].split("\n\n", 1)[0]
    (row,) = [line for line in table.splitlines() if line.startswith(f"| {dims}D |")]
    return row


def round_4(lines: list[str], summary: list[str], met: dict[int, bool], control: bool) -> None:
    """Round 4's summary: per variant, whether CA-GS-RA 2D meets every criterion; the
    control (v0 = round 3, as printed); no world is chosen (search.md's amendment)."""
    lines += [
        "## Summary",
        "",
        "| variant | hierarchy | meets every criterion, 2D |",
        "|---|---|---|",
    ]
    lines += [*summary, ""]
    lines += [
        "## The control",
        "",
        "v0 (the shipped rules): its 2D rows are round 3's as printed in search-output-3.md: "
        + ("**yes**." if control else "**NO**: nothing below may be read."),
        "",
        "## What the round decides",
        "",
        "No world is chosen (search.md's amendment: CA-GS 2D misses (d) by an arc, whatever "
        "COLLISIONAVOIDANCE does). CA-GS-RA 2D meets every criterion with: "
        + (", ".join(f"v{n}" for n, ok in met.items() if ok and n > 0) or "no variant")
        + ".",
    ]


def main() -> None:
    args = sys.argv[1:]
    if args and (len(args) != 2 or args[0] != "--round" or args[1] not in ("2", "3", "4")):
        print("search.py: the only option is --round 2, 3 or 4", file=sys.stderr)
        raise SystemExit(2)
    widened = bool(args)
    number = int(args[1]) if args else 1
    rounds, title = ROUNDS[number] if args else (CANDIDATES, "")
    dims_list = ROUND_DIMS.get(number, (2, 3))
    variant_met: dict[int, bool] = {}
    control = True
    lines = [
        "# The coordination worlds' search (output of studies/coordination/search.py" + title + ")",
        "",
        "Means are over the 40 environments; shares of them reach the goal (goal) or "
        "collide (coll.). Criteria: docs/coordination/criteria.md.",
        "",
    ]
    if not widened:
        lines += ["## Reference: the `paper` world's shipped tasks (not a candidate)", ""]
    for hierarchy in () if widened else ("ca-gs", "ca-gs-ra"):
        task = get_task(hierarchy)
        cases = [measure(task, hierarchy, d) for d in (2, 3)]
        lines += [*table(hierarchy, cases), ""]
        print(f"paper {hierarchy} done", file=sys.stderr)
    chosen: dict[str, Candidate | None] = {"ca-gs": None, "ca-gs-ra": None}
    summary: list[str] = []
    for candidate in rounds:
        tasks = register(candidate)
        lines += [f"## {candidate.name} ({candidate.family})", "", candidate.describe(), ""]
        folder = candidate.composites()
        for hierarchy, task in tasks.items():
            cases = [measure(task, hierarchy, d, folder) for d in dims_list]
            rows = table(hierarchy, cases)
            lines += [*rows, ""]
            met = not any(c.missed() for c in cases)
            summary.append(f"| {candidate.name} | {hierarchy} | {'yes' if met else 'no'} |")
            if candidate.ca_variant == 0:  # the control: round 3's rows, as printed
                control &= rows[2:] == [round_3_rows(hierarchy, d) for d in dims_list]
            if candidate.ca_variant >= 0 and hierarchy == "ca-gs-ra":
                variant_met[candidate.ca_variant] = met
            if met and chosen[hierarchy] is None:
                chosen[hierarchy] = candidate
            print(f"{candidate.name} {hierarchy}: {'met' if met else 'missed'}", file=sys.stderr)
    if number == 4:
        round_4(lines, summary, variant_met, control)
        print("\n".join(lines))
        return
    lines += ["## Summary", "", "| candidate | hierarchy | meets every criterion, 2D and 3D |"]
    lines += [
        "|---|---|---|",
        *summary,
        "",
        "## Chosen (the first in order meeting every criterion)",
        "",
    ]
    for hierarchy, pick in chosen.items():
        lines.append(f"- {hierarchy}: " + (pick.name if pick else "none"))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
