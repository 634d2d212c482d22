"""Trajectory figures: a 2D top view, or for 3D the top (x-y) and side (x-z) projections.

The drawing works on plain geometry (:func:`fuzzyevo.world.geometry.geometry`: lists
of numbers, as the results database stores them), so a report can draw replays without
a world.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fuzzyevo.world.environments import Environment
from fuzzyevo.world.geometry import geometry
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES

COLORS = {
    "timeout": "tab:orange",
    "goal": "tab:green",
    "collision": "tab:red",
    "agent-collision": "tab:purple",  # a team's agent that met another (world.teams)
    "running": "tab:blue",  # an episode under way (a gymnasium frame)
}


def params_caption(params: WorldParams) -> str:
    changed = {k: v for k, v in params.as_dict().items() if v != getattr(WorldParams(), k)}
    if not changed:
        return "world: default WorldParams"
    listed = ", ".join(f"{k}={v:g}" for k, v in changed.items())
    return "world: default WorldParams except " + listed


def fixed_layout(
    figure: Any,
    *,
    left: float = 0.55,
    right: float = 0.15,
    bottom: float = 0.45,
    top: float = 0.6,
    wspace: float = 0.28,
    hspace: float = 0.32,
) -> None:
    """Margins of ``figure``'s panels in inches (``left`` ... ``top``; the top one holds
    the caption), and the gaps between panels as fractions of a panel
    (matplotlib's ``wspace``, ``hspace``). Instead of ``tight_layout``, which measures
    every tick label of every panel first: for panels of one kind with short titles
    these margins fit, and tight_layout was about a quarter of a report's time
    (measured with cProfile)."""
    width, height = figure.get_size_inches()
    figure.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        bottom=bottom / height,
        top=1 - top / height,
        wspace=wspace,
        hspace=hspace,
    )


def draw_panel(
    ax: Any, env: dict, path: np.ndarray, outcome: str, view: tuple[int, int, str, str]
) -> None:
    """One view (axes ``view[0]``, ``view[1]``, labelled ``view[2]``, ``view[3]``) of an
    environment (:func:`~fuzzyevo.world.geometry.geometry`) and a path (points, 3)
    coloured by its outcome."""
    from matplotlib.patches import Circle

    a, b, la, lb = view
    for *center, radius in env["hazards"]:
        ax.add_patch(Circle((center[a], center[b]), radius, color="gold", alpha=0.25))
    for *center, radius in env["obstacles"]:
        ax.add_patch(Circle((center[a], center[b]), radius, color="0.45"))
    goal, start = env["goal"], env["start"]
    ax.add_patch(Circle((goal[a], goal[b]), env["goal_radius"], color="tab:green", alpha=0.4))
    ax.plot(path[:, a], path[:, b], color=COLORS[outcome], lw=1.2)
    ax.plot(start[a], start[b], "ko", ms=3)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(la)
    ax.set_ylabel(lb)


def render_frame(env: dict, path: np.ndarray, outcome: str, title: str) -> np.ndarray:
    """The drawing of :func:`plot_paths` for one environment as an RGB array (height,
    width, 3) of uint8: a gymnasium ``rgb_array`` frame (3D: the x-y and x-z views)."""
    return render_team_frame([env], [path], [outcome], title)


def render_team_frame(
    envs: Sequence[dict], paths: Sequence[np.ndarray], outcomes: Sequence[str], title: str
) -> np.ndarray:
    """:func:`render_frame` for a team: every agent's start, goal and path (each
    coloured by its outcome) in one drawing of the world the agents share (its
    obstacles and hazards are ``envs[0]``'s)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    three = envs[0]["dims"] == 3
    views = [(0, 1, "x", "y"), (0, 2, "x", "z")] if three else [(0, 1, "x", "y")]
    figure = Figure(figsize=(3.6 * len(views), 3.6), dpi=80)
    for v, view in enumerate(views):
        ax = figure.add_subplot(1, len(views), v + 1)
        for m, (env, path, outcome) in enumerate(zip(envs, paths, outcomes, strict=True)):
            # the shared obstacles and hazards once (translucent hazards would darken)
            agent = env if m == 0 else _own(env)
            draw_panel(ax, agent, path, outcome, view)
    figure.suptitle(title, fontsize=9)
    figure.tight_layout()
    canvas = FigureCanvasAgg(figure)  # no pyplot: no global state, safe in any thread
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def plot_paths(
    path: str | Path | Sequence[str | Path],
    geometries: Sequence[dict],
    paths: Sequence[np.ndarray],
    outcomes: Sequence[str],
    titles: Sequence[str],
    caption: str,
    agents: int = 1,
) -> None:
    """One panel per environment (two in 3D); ``paths[k]`` is (points, 3). A team
    world (``agents`` consecutive environments, team-major) is one panel of all its
    agents, and ``titles`` holds one per team world. ``path`` may be several files
    (e.g. a PNG and a PDF)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    three = geometries[0]["dims"] == 3
    views = [(0, 1, "x", "y"), (0, 2, "x", "z")] if three else [(0, 1, "x", "y")]
    worlds = len(geometries) // agents
    panels = worlds * len(views)
    columns = min(4, panels)
    rows = math.ceil(panels / columns)
    figure, axes = plt.subplots(
        rows, columns, figsize=(3.6 * columns, 3.4 * rows + 0.6), squeeze=False
    )
    for ax in axes.flat:
        ax.set_visible(False)
    for t in range(worlds):
        members = range(t * agents, (t + 1) * agents)
        ended = outcomes[t] if agents == 1 else _ended(outcomes, members)
        for v, (a, b, la, lb) in enumerate(views):
            ax = axes.flat[t * len(views) + v]
            ax.set_visible(True)
            for m in members:
                # the team's shared obstacles and hazards once (translucent ones darken)
                env = geometries[m] if m == t * agents else _own(geometries[m])
                draw_panel(ax, env, paths[m], outcomes[m], (a, b, la, lb))
            ax.set_title(f"{titles[t]}: {ended}" + (f" ({la}-{lb})" if three else ""), fontsize=9)
    figure.suptitle(caption, fontsize=9)
    fixed_layout(figure, top=0.45 + 0.16 * (caption.count("\n") + 1))
    for target in [path] if isinstance(path, str | Path) else path:
        figure.savefig(target)
    plt.close(figure)


def _own(env: dict) -> dict:
    """An agent's start and goal without the world it shares with its team."""
    return {**env, "obstacles": [], "hazards": []}


def _ended(outcomes: Sequence[str], members: range) -> str:
    goals = sum(outcomes[m] == "goal" for m in members)
    return f"{goals}/{len(members)} at goal"


def plot_trajectories(
    path: str | Path,
    environments: Sequence[Environment],
    trajectories: np.ndarray,
    outcomes: np.ndarray,
    steps: np.ndarray,
    titles: Sequence[str],
    params: WorldParams,
    heading: str = "",
) -> None:
    """Simulator output (``trajectories`` (agents, max_steps + 1, 3)) as a figure."""
    plot_paths(
        path,
        [geometry(e, params.goal_radius) for e in environments],
        [trajectories[k, : steps[k] + 1] for k in range(len(environments))],
        [OUTCOMES[int(o)] for o in outcomes],
        titles,
        (heading + "\n" if heading else "") + params_caption(params),
    )
