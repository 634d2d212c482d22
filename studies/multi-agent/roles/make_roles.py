"""Writes the role composites of the fifth widening step
(docs/multi-agent/widening-5.md, "The role composites"): designs A and B, roles FIRST
and SECOND, for the passage hierarchies' tasks and dims, from the fourth step's
composite generator (studies/multi-agent/passage/make_composites.py: its regions,
obstacle rules and RUNAWAY rules), which its ``role`` and ``walls`` change only
outside a passage with an agent on a course (the role) and inside with one (the
design). Run once, before the step's first measurement; the files are committed, and
a test holds them equal to what this writes.

    python studies/multi-agent/roles/make_roles.py

The files run over the passage hierarchies (studies/multi-agent/passage/
ca-gs-aa-passage.toml, ca-gs-ra-aa-passage.toml) with the passage sensor registered.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

HERE = Path(__file__).resolve().parent
PASSAGE = HERE.parent / "passage"
#: design -> how the walls weigh in a passage with an agent on a course
DESIGNS = {"a": "sides", "b": "time"}
ROLES = ("first", "second")
#: the passage hierarchy's name -> whether its task has hazards
HIERARCHIES = {"ca-gs-aa": False, "ca-gs-ra-aa": True}


def generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("make_composites", PASSAGE / "make_composites.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def file_name(design: str, role: str, hierarchy: str, dims: int) -> str:
    return f"{design}-{role}-{hierarchy}-{dims}d.rules"


def header(design: str, role: str, hierarchy: str, dims: int) -> list[str]:
    walls = "as sides" if DESIGNS[design] == "sides" else "by their time"
    doing = {
        "first": "goes on and keeps right (the right of way)",
        "second": "gives way (from LONG_TIME)",
    }[role]
    return [
        f"# Role {role.upper()} of design {design.upper()}, {hierarchy.upper()} over the passage",
        f"# hierarchy ({dims}D; docs/multi-agent/widening-5.md), written by",
        "# studies/multi-agent/roles/make_roles.py before the step's first measurement, from",
        "# the design, not from measurements. The first group runs FIRST, the second SECOND.",
        f"# Outside a passage, with an agent on a course, it {doing};",
        f"# in a passage, with one, it goes on and keeps right, the walls {walls}.",
        "# In a passage: no side OPEN. Every case term by term, one rule per combination.",
    ]


def files() -> dict[str, str]:
    make = generator()
    return {
        file_name(design, role, name, dims): make.composite(
            dims, hazards, role=role, walls=walls, header=header(design, role, name, dims)
        )
        for design, walls in DESIGNS.items()
        for role in ROLES
        for name, hazards in HIERARCHIES.items()
        for dims in (2, 3)
    }


def main() -> None:
    for name, text in files().items():
        (HERE / name).write_text(text)


if __name__ == "__main__":
    main()
