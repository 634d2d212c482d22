"""Writes the hand-made composites of the fourth widening step
(docs/multi-agent/widening-4.md, "The hand-made composites"), term by term, and the
hierarchies whose examples they are. Run once, before the step's first measurement;
the files are committed, and a test holds them equal to what this writes.

    python studies/multi-agent/passage/make_composites.py

Regions, one rule per term combination (never a conjunction of negations):
inside a passage, every side TIGHT or CLOSE; outside, the first OPEN side, the sides
before it TIGHT or CLOSE, those after it anything.
"""

from __future__ import annotations

import itertools
from pathlib import Path

HERE = Path(__file__).resolve().parent
SIDES = {2: ("left", "right"), 3: ("left", "right", "up", "down")}
ON_COURSE = ("NOW", "REAL_SOON", "SOON")
OFF_COURSE = ("LONG_TIME", "DISTANT")
#: the shipped ca-gs-aa example's obstacle rules: time -> (CA, GS)
OBSTACLE = {
    "NOW": ("FULL", "ZERO"),
    "REAL_SOON": ("HIGH", "LOW"),
    "SOON": ("MEDIUM", "LOW"),
    "LONG_TIME": ("LOW", "HIGH"),
    "DISTANT": ("ZERO", None),
}
ROOM = ("SOON", "LONG_TIME", "DISTANT")
STRENGTHS = ("HIGH", "MEDIUM", "LOW")

Condition = tuple[tuple[str, str], ...]


def inside(dims: int) -> list[Condition]:
    """Every side TIGHT or CLOSE."""
    sides = SIDES[dims]
    return [
        tuple((f"clearance-{s}", t) for s, t in zip(sides, terms, strict=True))
        for terms in itertools.product(("TIGHT", "CLOSE"), repeat=len(sides))
    ]


def outside(dims: int) -> list[Condition]:
    """Some side OPEN, written as: side i OPEN, the sides before it not."""
    sides = SIDES[dims]
    regions: list[Condition] = []
    for i, side in enumerate(sides):
        for before in itertools.product(("TIGHT", "CLOSE"), repeat=i):
            pairs = [(f"clearance-{s}", t) for s, t in zip(sides[:i], before, strict=True)]
            regions.append((*pairs, (f"clearance-{side}", "OPEN")))
    return regions


def rule(conditions: list[tuple[str, str]], conclusions: list[tuple[str, str]]) -> str:
    left = " AND ".join(f"{v} IS {t}" for v, t in conditions)
    right = " AND ".join(f"{v}-doa IS {t}" for v, t in conclusions)
    return f"IF {left} THEN {right}"


#: widening 5's roles (docs/multi-agent/widening-5.md): FIRST has the right of way
#: outside a passage, SECOND gives way there; None is widening 4's composite
FIRST, SECOND = "first", "second"
#: how the walls weigh in a passage with an agent on a course: as sides (widening 4;
#: widening 5's design A) or by their time (widening 5's design B)
SIDES_WALLS, TIMED_WALLS = "sides", "time"


def composite(
    dims: int,
    hazards: bool,
    role: str | None = None,
    walls: str = SIDES_WALLS,
    header: list[str] | None = None,
) -> str:
    """The composite's rules file: widening 4's by default; with ``role`` and
    ``walls``, widening 5's role composites, which differ from it only outside a
    passage with an agent on a course (the role) and inside with one (the walls)."""
    ra = [("runaway", "ZERO")] if hazards else []
    lines: list[str] = []
    ttc, agent = "time-till-collision", "agent-time-till-collision"

    def obstacle_rule(
        time: str, region: Condition, extra: list[tuple[str, str]], inside: bool = False
    ) -> None:
        ca, gs = OBSTACLE[time]
        out = [("collision-avoidance", ca)] + ([("goal-seek", gs)] if gs else [])
        # RUNAWAY ZERO without room, and anywhere in a passage
        zero = ra if inside or time in ("NOW", "REAL_SOON") else []
        lines.append(rule([(ttc, time), *extra, *region], out + zero))

    # what an agent on a course outside a passage means, and what it does there
    outside_course = (*ON_COURSE, "LONG_TIME") if role == SECOND else ON_COURSE
    if role == FIRST:
        doing = "go on and keep right (the right of way)"
        outside_out = [("agent-avoidance", "HIGH"), ("goal-seek", "LOW"), *ra]
    else:
        doing = "give way, from LONG_TIME" if role == SECOND else "yield"
        outside_out = [("agent-avoidance", "FULL"), ("goal-seek", "ZERO"), *ra]
    lines.append(f"# Outside a passage: the shipped obstacle rules; an agent on a course: {doing}.")
    for region in outside(dims):
        for time in OBSTACLE:
            obstacle_rule(time, region, [])
        for course in outside_course:
            lines.append(rule([(agent, course), *region], outside_out))
    lines.append("# In a passage, no agent on a course: the shipped obstacle rules.")
    for region in inside(dims):
        for course in OFF_COURSE:
            for time in OBSTACLE:
                obstacle_rule(time, region, [(agent, course)], inside=True)
    if walls == SIDES_WALLS:
        lines.append(
            "# In a passage, an agent on a course: go on and keep right; the walls as sides"
            " (COLLISIONAVOIDANCE LOW, FULL where a side is TIGHT)."
        )
    else:
        lines.append(
            "# In a passage, an agent on a course: go on and keep right; the walls by their"
            " time (COLLISIONAVOIDANCE by the shipped obstacle rules)."
        )
    for region in inside(dims):
        tight = any(term == "TIGHT" for _, term in region)
        for course in ON_COURSE:
            out = [("agent-avoidance", "HIGH"), ("goal-seek", "LOW")]
            if walls == SIDES_WALLS:
                out.append(("collision-avoidance", "FULL" if tight else "LOW"))
                lines.append(rule([(agent, course), *region], out + ra))
                continue
            lines.append(rule([(agent, course), *region], out + ra))
            for time in OBSTACLE:
                conditions = [(ttc, time), (agent, course), *region]
                lines.append(rule(conditions, [("collision-avoidance", OBSTACLE[time][0])]))
    lines.append("# No agent on a course, anywhere; both collisions DISTANT: GOALSEEK FULL.")
    later = [("agent-avoidance", "LOW"), ("goal-seek", "HIGH")]
    if role == SECOND:  # outside, LONG_TIME is a course it gives way to
        for region in inside(dims):
            lines.append(rule([(agent, "LONG_TIME"), *region], later))
    else:
        lines.append(rule([(agent, "LONG_TIME")], later))
    lines.append(rule([(agent, "DISTANT")], [("agent-avoidance", "ZERO")]))
    lines.append(rule([(ttc, "DISTANT"), (agent, "DISTANT")], [("goal-seek", "FULL")]))
    if hazards:
        lines.append(
            "# Hazards: RUNAWAY by runaway-strength only outside a passage, with room and no"
            " agent on a course; ZERO otherwise (above) and while runaway-strength is ZERO."
        )
        off_course = ("DISTANT",) if role == SECOND else OFF_COURSE
        for region in outside(dims):
            for course in off_course:
                for time in ROOM:
                    for strength in STRENGTHS:
                        conditions = [(agent, course), (ttc, time), *region]
                        conditions.append(("runaway-strength", strength))
                        lines.append(rule(conditions, [("runaway", strength)]))
        lines.append(rule([("runaway-strength", "ZERO")], [("runaway", "ZERO")]))
    if header is None:
        header = [
            f"# Hand-made {'CA-GS-RA-AA' if hazards else 'CA-GS-AA'} composite for the corridor",
            f"# worlds with the passage sensor ({dims}D; docs/multi-agent/widening-4.md),"
            " written by",
            "# studies/multi-agent/passage/make_composites.py before the step's first measurement,",
            "# from the design, not from measurements. Outside a passage yield where there is room",
            "# to; inside it go on and keep right, and weigh its walls as sides.",
            "# In a passage: no side OPEN. Every case term by term, one rule per combination.",
        ]
    return "\n".join(header + lines) + "\n"


HIERARCHY = """# The shipped hierarchy {shipped} (its primitives, all shipped; COLLISIONAVOIDANCE's
# state declared with the clearances) with the hand-made composite written for the
# corridor worlds with the passage sensor (docs/multi-agent/widening-4.md).
name = "{shipped}-passage"
description = "{description} (passage hand-made example)"
root = "coordinate"

[nodes.coordinate]
children = [{children}]
example = "handmade-{shipped}-{{dims}}d.rules"
{nodes}"""


#: COLLISIONAVOIDANCE as shipped (its rules files, priority and description), its
#: state declared with the clearances beside: a composite reads its children's
#: state (the paper's design), and the free space beside is the obstacle behavior's
#: to declare. Its rules read no clearance, so its commands are the shipped ones.
SHIPPED_RULES = "../../../src/fuzzyevo/behaviors/data/primitives"
COLLISION_AVOIDANCE = f"""# The shipped COLLISIONAVOIDANCE, its rules unchanged (the shipped
# files), its state declared with the passage sensor's clearances
# (docs/multi-agent/widening-4.md), so that a composite over it can read them.
name = "collision-avoidance"
description = "turn away from the obstacle ahead; slow down the sooner the collision"
rules = "{SHIPPED_RULES}/collision-avoidance-{{dims}}d.rules"
priority = "collision-avoidance-priority"

[reads]
2 = ["collision-dir", "time-till-collision", "clearance-left", "clearance-right"]
3 = [
    "collision-dir-theta",
    "collision-dir-phi",
    "time-till-collision",
    "clearance-left",
    "clearance-right",
    "clearance-up",
    "clearance-down",
]
"""


def hierarchy(shipped: str, primitives: tuple[str, ...], description: str) -> str:
    def source(p: str) -> str:
        return "collision-avoidance-passage.toml" if p == "collision-avoidance" else p

    nodes = "".join(f'\n[nodes.{p}]\nprimitive = "{source(p)}"\n' for p in primitives)
    children = ", ".join(f'"{p}"' for p in primitives)
    return HIERARCHY.format(
        shipped=shipped, description=description, children=children, nodes=nodes
    )


FILES = {
    "collision-avoidance-passage.toml": COLLISION_AVOIDANCE,
    "ca-gs-aa-passage.toml": hierarchy(
        "ca-gs-aa",
        ("collision-avoidance", "goal-seek", "agent-avoidance"),
        "COLLISIONAVOIDANCE, GOALSEEK and AGENTAVOIDANCE under one evolved composite",
    ),
    "ca-gs-ra-aa-passage.toml": hierarchy(
        "ca-gs-ra-aa",
        ("collision-avoidance", "goal-seek", "runaway", "agent-avoidance"),
        "COLLISIONAVOIDANCE, GOALSEEK, RUNAWAY and AGENTAVOIDANCE under one evolved composite",
    ),
    **{
        f"handmade-{name}-{dims}d.rules": composite(dims, hazards)
        for name, hazards in (("ca-gs-aa", False), ("ca-gs-ra-aa", True))
        for dims in (2, 3)
    },
}


def main() -> None:
    for name, text in FILES.items():
        (HERE / name).write_text(text)


if __name__ == "__main__":
    main()
