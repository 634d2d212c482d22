"""The third widening step's COLLISIONAVOIDANCE variants for winner-take-all in 2D
(docs/coordination/search.md, "The third widening step"; docs/multi-agent/widening-7.md),
written from the shipped 2D rules by three stated changes:

- ``brake``: ``REAL_SOON`` concludes ``steer-speed IS MUCH_SLOWER`` (shipped: ``SLOWER``);
- ``soon``: ``SOON`` concludes ``steer-speed IS SLOWER`` (shipped: ``SAME``);
- ``keep-right``: an obstacle at ``SMALL_RIGHT`` concludes ``steer-dir IS RIGHT``
  (shipped: ``LEFT``), and a rule for one at ``CENTER`` concludes ``RIGHT`` too.

``v0`` is the shipped rules (no change), then ``v1`` brake, ``v2`` soon, ``v3``
keep-right, ``v4`` brake + soon, ``v5`` brake + keep-right, ``v6`` soon + keep-right,
``v7`` all three. Each ``vN/`` holds the variant primitive (its TOML and 2D rules; 3D
is the shipped rules, never measured here) and the hierarchies that use it in place of
the shipped COLLISIONAVOIDANCE: round 3's ``ca-gs``/``ca-gs-ra`` (studies/coordination/wta/)
and widening 6's ``ca-gs-aa``/``ca-gs-ra-aa`` (studies/multi-agent/wta/), each with its
hand-made composite unchanged, fused by winner-take-all.

    python studies/coordination/wta_ca/make_variants.py   # writes the vN/ folders

``tests/unit/behaviors/test_coordination_wta_ca.py`` holds the committed folders to
what this writes.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
STUDIES = HERE.parent.parent
SHIPPED = STUDIES.parent / "src" / "fuzzyevo" / "behaviors" / "data" / "primitives"
CHANGES = ("brake", "soon", "keep-right")
#: the variants in the step's order: v0 .. v7
VARIANTS: tuple[tuple[str, ...], ...] = (
    (),
    ("brake",),
    ("soon",),
    ("keep-right",),
    ("brake", "soon"),
    ("brake", "keep-right"),
    ("soon", "keep-right"),
    ("brake", "soon", "keep-right"),
)
#: the hierarchies each variant is put into: name -> (the folder of the original, its
#: hand-made composite)
HIERARCHIES = {
    "ca-gs": (STUDIES / "coordination" / "wta", None),
    "ca-gs-ra": (STUDIES / "coordination" / "wta", None),
    "ca-gs-aa": (STUDIES / "multi-agent" / "wta", "handmade-ca-gs-aa.rules"),
    "ca-gs-ra-aa": (STUDIES / "multi-agent" / "wta", "handmade-ca-gs-ra-aa.rules"),
}
CENTER_RULE = (
    "IF time-till-collision IS NOT DISTANT AND collision-dir IS CENTER THEN steer-dir IS RIGHT\n"
)


def variant_rules(changes: tuple[str, ...]) -> str:
    """The 2D rules of a variant: the shipped text with each change applied to its line."""
    text = (SHIPPED / "collision-avoidance-2d.rules").read_text()
    lines = [line for line in text.splitlines(keepends=True) if not line.startswith("#")]
    body = "".join(lines)

    def swap(old: str, new: str) -> None:
        nonlocal body
        assert body.count(old) == 1, old
        body = body.replace(old, new)

    if "brake" in changes:
        swap("REAL_SOON THEN steer-speed IS SLOWER", "REAL_SOON THEN steer-speed IS MUCH_SLOWER")
    if "soon" in changes:
        swap("IS SOON THEN steer-speed IS SAME", "IS SOON THEN steer-speed IS SLOWER")
    if "keep-right" in changes:
        swap(
            "collision-dir IS SMALL_RIGHT THEN steer-dir IS LEFT",
            "collision-dir IS SMALL_RIGHT THEN steer-dir IS RIGHT",
        )
        marker = "IF time-till-collision IS DISTANT THEN steer-dir IS CENTER"
        swap(marker, CENTER_RULE + marker)
    said = ", ".join(changes) if changes else "none (the shipped rules)"
    head = (
        "# COLLISIONAVOIDANCE, 2D, for winner-take-all (studies/coordination/wta_ca/"
        "make_variants.py):\n"
        f"# the shipped rules with the changes: {said}.\n"
    )
    return head + body


def primitive_toml(changes: tuple[str, ...]) -> str:
    text = (SHIPPED / "collision-avoidance.toml").read_text()
    said = ", ".join(changes) if changes else "none"
    text = re.sub(
        r'^description = "(.*)"$',
        lambda m: f'description = "{m.group(1)} (2D for winner-take-all; changes: {said})"',
        text,
        count=1,
        flags=re.M,
    )
    return (
        "# A variant of the shipped primitive (make_variants.py), beside, never replacing, it.\n"
        + text
    )


def hierarchy_toml(name: str, index: int) -> str:
    folder, example = HIERARCHIES[name]
    original = (folder / f"{name}.toml").read_text().splitlines(keepends=True)
    text = "".join(line for line in original if not line.startswith("#"))  # its header
    text = text.replace(
        'primitive = "collision-avoidance"\n', 'primitive = "collision-avoidance.toml"\n'
    )
    assert 'primitive = "collision-avoidance.toml"' in text
    text = re.sub(r'^name = "(.*)"$', rf'name = "\1-v{index}"', text, count=1, flags=re.M)
    if example:
        relative = Path("..", "..", "..", folder.relative_to(STUDIES), example)
        text = text.replace(f'example = "{example}"', f'example = "{relative.as_posix()}"')
    where = folder.relative_to(STUDIES).as_posix()
    return (
        f"# studies/{where}/{name}.toml (winner-take-all) with COLLISIONAVOIDANCE variant\n"
        f"# v{index} in place of the shipped one (make_variants.py); the rest unchanged.\n" + text
    )


def files() -> dict[Path, str]:
    """Every file the step's folders hold, by path."""
    out: dict[Path, str] = {}
    shipped_3d = (SHIPPED / "collision-avoidance-3d.rules").read_text()
    for index, changes in enumerate(VARIANTS):
        folder = HERE / f"v{index}"
        out[folder / "collision-avoidance.toml"] = primitive_toml(changes)
        out[folder / "collision-avoidance-2d.rules"] = variant_rules(changes)
        out[folder / "collision-avoidance-3d.rules"] = shipped_3d
        for name in HIERARCHIES:
            out[folder / f"{name}.toml"] = hierarchy_toml(name, index)
    return out


def main() -> int:
    for path, text in files().items():
        path.parent.mkdir(exist_ok=True)
        path.write_text(text)
    print(f"wrote {len(files())} files", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
