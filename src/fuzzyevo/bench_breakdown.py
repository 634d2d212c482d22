"""``fuzzyevo bench --breakdown``: where the time of a kernel step goes.

numba inlines every piece of a step into one compiled loop, so no profiler can name
the pieces. This measures each by doing it twice: a copy of the step loop
(:func:`fuzzyevo.world.episode.run_range`) is compiled with one piece replaced by a
function that calls it twice (:func:`twice`), and the piece's cost per agent-step is
how much slower that copy runs than the loop itself. Each doubled piece is pure, or
writes the same values the second time, so every copy runs the same episodes to the
bit (:func:`breakdown` checks the fitness), and the difference is the piece's work
alone. The pieces:

- ``sensing``: :func:`~fuzzyevo.world.step.sense` (every agent, every step);
- ``control``: the whole tree (:func:`~fuzzyevo.world.control.control_block`):
  - ``inference``: the rulesets over their blocks of states
    (:func:`~fuzzyevo.fuzzy.blocks.block_sums`), within which
  - ``placement``: placing each input on its breakpoints
    (:func:`~fuzzyevo.fuzzy.kernels.place`, each gathered state's value);
- ``commands``: the fused motor commands from the accumulators;
- ``acting``: moving, then ending the episodes that end (:func:`~fuzzyevo.world.step.act`).

The rest of ``control`` (bookkeeping: the rows of each node, the weights, the fusion's
accumulation) is ``control - inference``; what no piece names (the loop itself,
loading and storing agents, the score) is the whole step less ``sensing``,
``control``, ``commands`` and ``acting``. Doing a piece twice can cost a little more or
less than doing it once more in place (registers, inlining), so the shares are
estimates; they are medians of repeated runs, like every bench figure.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np

#: The pieces, in the order printed, and the function of each module doubled.
PIECES = ("sensing", "control", "inference", "placement", "commands", "acting")


def twice(piece: Any, through: str = "", result: str = "") -> Any:
    """An inlined function that calls the numba function ``piece`` twice with the same
    arguments and returns the second result. For a pure piece, whose second call the
    compiler would drop, the argument ``through`` of the second call is made to
    depend on the first call's result ``r`` through the expression ``result`` (a
    finite float): ``through + 0.0 * result`` (the same value; ``int(...)`` of it for an
    integer argument), which the compiler must compute."""
    py = piece.py_func
    names = py.__code__.co_varnames[: py.__code__.co_argcount]
    source = doubled_source(names, through, result)
    scope: dict[str, Any] = {"piece": piece}
    exec(compile(source, f"<twice {py.__name__}>", "exec"), scope)
    return nb.njit(inline="always")(scope["doubled"])


#: The integer arguments a pure piece is doubled through.
INTEGER_ARGUMENTS = frozenset({"i"})


def doubled_source(names: tuple[str, ...], through: str = "", result: str = "") -> str:
    """The source of :func:`twice`'s function of the arguments ``names`` (numba
    cannot inline a function of ``*args``, so they are spelled out)."""
    if through and through not in names:
        raise ValueError(f"no argument {through!r} among {names}")
    zero = f"0.0 * {result}"
    again = [
        (f"{n} + int({zero})" if n in INTEGER_ARGUMENTS else f"{n} + {zero}") if n == through else n
        for n in names
    ]
    return (
        f"def doubled({', '.join(names)}):\n"
        f"    r = piece({', '.join(names)})\n"
        f"    return piece({', '.join(again)})\n"
    )


@functools.cache
def kernel_with(piece: str) -> Any:
    """:func:`~fuzzyevo.world.episode.run_range` with ``piece`` done twice (compiled on
    first call, not cached on disk); ``"whole"``: a fresh copy of the loop itself,
    compiled the same way, so that every figure compares like with like."""
    from fuzzyevo.fuzzy import blocks
    from fuzzyevo.fuzzy.kernels import place
    from fuzzyevo.world import control, episode, step
    from fuzzyevo.world.episode import _rebound, run_range, step_episodes

    loop: dict[str, Any] = {}
    if piece == "sensing":
        loop["observe"] = twice(episode.observe)
    elif piece == "control":
        loop["control_block"] = twice(control.control_block)
    elif piece in ("inference", "placement"):
        inner = (
            twice(blocks.block_sums)
            if piece == "inference"
            else _rebound(blocks.block_sums, place=twice(place, "x", "r[0]"))
        )
        loop["control_block"] = _rebound(control.control_block, block_sums=inner)
    elif piece == "commands":
        loop["fused"] = twice(episode.fused, "i", "r[0]")
    elif piece == "acting":
        loop["act"] = twice(step.act, "turn", "r[0].px")
    elif piece != "whole":
        raise ValueError(f"no piece {piece!r}; the pieces are {', '.join(PIECES)}")
    return _rebound(run_range, step_episodes=_rebound(step_episodes, **loop))


def _seconds(work: Callable[[], Any]) -> float:
    """One timed call (every copy has run once already: its episodes were checked)."""
    started = time.perf_counter()
    work()
    return time.perf_counter() - started


def breakdown(
    case: str = "hierarchy_ca_gs_ra_2d", repeats: int = 5
) -> tuple[dict[str, float], float]:
    """Nanoseconds per agent-step of the bench's ``case`` at batch 200, one core:
    ``whole`` (the loop), each piece of :data:`PIECES`, ``control bookkeeping`` and
    ``unnamed``; and the reference loop's agent-steps per second, timed among them.
    Raises if a doubled copy ran other episodes than the loop."""
    from fuzzyevo.bench import bench_case, reference_work
    from fuzzyevo.world.simulator import run_kernel

    controller, rulesets, envs, params = bench_case(case, 200)
    job = controller._job(rulesets, envs, params)

    def run(kernel: Any) -> tuple[Callable[[], Any], np.ndarray, int]:
        def work() -> tuple:
            return run_kernel(
                job.pack,
                job.tree,
                envs,
                job.params,
                job.agent_env,
                job.agent_ruleset,
                0,
                False,
                kernel=kernel,
            )

        (_, steps, fitness), _ = work()
        return work, fitness, int(steps.sum())

    base_work, base_fitness, agent_steps = run(kernel_with("whole"))
    works = {"whole": base_work}
    for piece in PIECES:
        work, fitness, _ = run(kernel_with(piece))
        if not np.array_equal(fitness, base_fitness):
            raise AssertionError(f"doing {piece} twice changed the episodes")
        works[piece] = work
    reference, reference_steps = reference_work()
    works["reference"] = reference
    # alternate the copies and the reference loop, repeat by repeat, so that a slower
    # minute of a shared machine falls on all of them
    samples: dict[str, list[float]] = {name: [] for name in works}
    for _ in range(repeats):
        for name, work in works.items():
            samples[name].append(_seconds(work))
    reference_rate = reference_steps / float(np.median(samples.pop("reference")))
    ns = {name: float(np.median(s)) * 1e9 / agent_steps for name, s in samples.items()}
    return derive(ns), reference_rate


def derive(ns: dict[str, float]) -> dict[str, float]:
    """The figures from the nanoseconds per agent-step of the loop (``whole``) and of
    each copy with a piece doubled: a piece costs its copy's time less the loop's;
    ``control bookkeeping`` is ``control`` less ``inference``; ``unnamed`` is the loop
    less the disjoint pieces (``sensing``, ``control``, ``commands``, ``acting``)."""
    whole = ns["whole"]
    figures = {"whole": whole}
    for piece in PIECES:
        figures[piece] = ns[piece] - whole
    figures["control bookkeeping"] = figures["control"] - figures["inference"]
    figures["unnamed"] = whole - sum(
        figures[p] for p in ("sensing", "control", "commands", "acting")
    )
    return figures


def format_breakdown(case: str, figures: dict[str, float], reference: float | None = None) -> str:
    """The figures, a line each, as nanoseconds per agent-step and shares of the whole
    step; with ``reference`` (the reference loop's agent-steps per second, measured in
    the same run) also the step's speed as a share of it."""
    whole = figures["whole"]
    head = f"{case}, batch 200, one core: {whole:.0f} ns per agent-step"
    if reference:
        head += f" ({1e9 / whole / reference:.2f} of the reference loop, {1e9 / reference:.0f} ns)"
    lines = [head]
    for name, value in figures.items():
        if name != "whole":
            lines.append(f"  {name:<22} {value:7.1f} ns   {value / whole:6.1%}")
    return "\n".join(lines)
