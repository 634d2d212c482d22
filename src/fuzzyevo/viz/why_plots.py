"""Pictures of why: paths coloured by the behavior in control, the DOA shares and the
commands over time, and the episodes animated.

Input is a :class:`~fuzzyevo.world.recording.Recording`. The *dominant* behavior at a
step is the primitive with the largest DOA share there (grey where no primitive has
weight). Files are written whole or not at all: to a temporary file beside the
target, renamed into place.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.viz.files import check_output, write_via_temporary
from fuzzyevo.viz.movies import write_movie
from fuzzyevo.viz.paths import params_caption
from fuzzyevo.viz.scenes import Scene, scenes, team_summary
from fuzzyevo.world.environments import Environment
from fuzzyevo.world.geometry import geometry
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.recording import Recording
from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL

#: Colours of the primitives, in the recording's order; grey: no primitive weighs.
#: (not the outcomes' green, orange and red)
PALETTE = ("tab:blue", "tab:purple", "tab:olive", "tab:brown", "tab:pink", "tab:cyan", "k")
NONE_COLOR = "0.6"
#: Agents that met, and near misses (teams).
MEETING_COLOR = "tab:red"
#: Episodes with their shares and commands drawn beneath the paths (the first ones).
DETAIL_ROWS = 3
#: Frames of an animation at most (the steps are subsampled to fit).
MAX_FRAMES = 200
ANIMATION_FORMATS = (".gif", ".mp4")


def behavior_color(k: int) -> str:
    return NONE_COLOR if k < 0 else PALETTE[k % len(PALETTE)]


def check_animation(path: str | Path, option: str = "--animate") -> Path:
    """:func:`check_output` for an animation, and its writer is installed."""
    path = check_output(path, option, ANIMATION_FORMATS)
    module, package = (
        ("PIL", "pillow")
        if path.suffix.lower() == ".gif"
        else (
            "imageio_ffmpeg",
            "imageio-ffmpeg",
        )
    )
    try:
        __import__(module)
    except ImportError:
        raise FuzzyevoError(
            f"{option}: {path}: writing a {path.suffix} needs {package} "
            "(pip install 'fuzzyevo[viz]')"
        ) from None
    return path


def _views(three: bool) -> list[tuple[int, int, str, str]]:
    return [(0, 1, "x", "y"), (0, 2, "x", "z")] if three else [(0, 1, "x", "y")]


def _draw_world(ax: Any, env: dict, a: int, b: int, scenery: bool = True) -> None:
    """An environment's goal and start, and (``scenery``) its obstacles and hazards: a
    team's agents share theirs, drawn once."""
    from matplotlib.patches import Circle

    if scenery:
        for *center, radius in env["hazards"]:
            ax.add_patch(Circle((center[a], center[b]), radius, color="gold", alpha=0.25))
        for *center, radius in env["obstacles"]:
            ax.add_patch(Circle((center[a], center[b]), radius, color="0.45"))
    goal, start = env["goal"], env["start"]
    ax.add_patch(Circle((goal[a], goal[b]), env["goal_radius"], color="tab:green", alpha=0.4))
    ax.plot(start[a], start[b], "ko", ms=3)
    ax.set_aspect("equal", adjustable="datalim")


def scene_title(rec: Recording, scene: Scene) -> str:
    """The panel's title: an agent's outcome, or how a team's agents ended."""
    from fuzzyevo.world.simulator import OUTCOMES

    if len(scene.agents) == 1:
        return f"{scene.title}: {OUTCOMES[int(rec.outcome[scene.agents[0]])]}"
    return f"{scene.title}: " + team_summary(
        [int(rec.outcome[a]) for a in scene.agents], len(scene.near)
    )


def _mark_endings(ax: Any, rec: Recording, scene: Scene, a: int, b: int) -> None:
    """Where agents collided (an obstacle: a black x; another agent: a red X) and the
    near misses (red rings at the midpoint of the closest approach)."""
    for agent in scene.agents:
        end = rec.position[agent, int(rec.steps[agent])]
        if int(rec.outcome[agent]) == COLLISION:
            ax.plot(end[a], end[b], "kx", ms=6)
        elif int(rec.outcome[agent]) == AGENT_COLLISION:
            ax.plot(end[a], end[b], "X", color=MEETING_COLOR, ms=7, mec="k", mew=0.5)
    for miss in scene.near:
        ax.plot(miss.point[a], miss.point[b], "o", ms=7, mfc="none", mec=MEETING_COLOR, mew=1.2)


def _legend_handles(rec: Recording, team: bool = False) -> list[Any]:
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=behavior_color(k), lw=2, label=name)
        for k, name in enumerate(rec.primitives)
    ]
    if team:
        handles += [
            Line2D([], [], ls="", marker="X", color=MEETING_COLOR, mec="k", mew=0.5,
                   label="agents met"),
            Line2D([], [], ls="", marker="o", mfc="none", mec=MEETING_COLOR, mew=1.2,
                   label="near miss"),
        ]  # fmt: skip
    return handles


def _colored_path(ax: Any, points: np.ndarray, dominant: np.ndarray, a: int, b: int) -> None:
    from matplotlib.collections import LineCollection

    if len(points) < 2:
        return
    segments = np.stack([points[:-1][:, [a, b]], points[1:][:, [a, b]]], axis=1)
    colors = [behavior_color(int(k)) for k in dominant[: len(segments)]]
    ax.add_collection(LineCollection(list(segments), colors=colors, linewidths=1.6))
    ax.update_datalim(points[:, [a, b]])
    ax.autoscale_view()


def _time_panels(ax_shares: Any, ax_commands: Any, rec: Recording, k: int, title: str) -> None:
    steps = int(rec.steps[k])
    t = np.arange(steps)
    shares = np.nan_to_num(rec.shares[k, :steps], nan=0.0).T
    ax_shares.stackplot(
        t, shares, colors=[behavior_color(j) for j in range(len(rec.primitives))], alpha=0.8
    )
    ax_shares.set_ylim(0, 1)
    ax_shares.set_xlim(0, max(steps - 1, 1))
    ax_shares.set_ylabel("DOA share")
    ax_shares.set_title(f"{title}: DOA shares", fontsize=9)
    for m, name in enumerate(rec.command_names):
        ax_commands.plot(t, rec.commands[k, :steps, m], lw=1, label=name)
    ax_commands.set_ylim(-1.05, 1.05)
    ax_commands.set_xlim(0, max(steps - 1, 1))
    ax_commands.set_ylabel("command")
    ax_commands.set_title(f"{title}: commands", fontsize=9)
    ax_commands.legend(fontsize=7, loc="upper right")
    for ax in (ax_shares, ax_commands):
        ax.set_xlabel("step")


def plot_why(
    path: str | Path,
    rec: Recording,
    environments: Sequence[Environment],
    titles: Sequence[str],
    params: WorldParams,
    heading: str = "",
) -> None:
    """The paths (2D top view; 3D x-y and x-z), each step coloured by the dominant
    behavior, then the DOA shares and commands over time of the first agents. A team
    world (``params.agents`` consecutive agents; ``titles`` one per team world) is one
    panel of all its agents, with where they met and their near misses marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fuzzyevo.world.simulator import OUTCOMES

    geometries = [geometry(e, params.goal_radius) for e in environments]
    panels_of = scenes(rec.position, rec.steps, rec.outcome, titles, params)
    team = int(params.agents) > 1
    three = geometries[0]["dims"] == 3
    views = _views(three)
    panels = len(panels_of) * len(views)
    columns = min(4, panels)
    path_rows = math.ceil(panels / columns)
    detail = min(DETAIL_ROWS, len(geometries))
    width, height = max(3.6 * columns, 8.0), 3.4 * path_rows + 2.4 * detail + 1.0
    figure = plt.figure(figsize=(width, height))
    # Margins in inches (the right one holds the legend, the top one the two-line
    # caption), not tight_layout: see viz.paths.fixed_layout
    grid = figure.add_gridspec(
        path_rows + detail,
        1,
        height_ratios=[3.4] * path_rows + [2.4] * detail,
        left=0.6 / width,
        right=0.85,
        bottom=0.5 / height,
        top=1 - 1.0 / height,
        hspace=0.38,
    )
    dominant = rec.dominant()
    for p, scene in enumerate(panels_of):
        for v, (a, b, la, lb) in enumerate(views):
            cell = p * len(views) + v
            sub = grid[cell // columns].subgridspec(1, columns, wspace=0.32)
            ax = figure.add_subplot(sub[cell % columns])
            for agent in scene.agents:
                _draw_world(ax, geometries[agent], a, b, scenery=agent == scene.agents[0])
                points = rec.position[agent, : int(rec.steps[agent]) + 1]
                _colored_path(ax, points, dominant[agent], a, b)
            _mark_endings(ax, rec, scene, a, b)
            ax.set_xlabel(la)
            ax.set_ylabel(lb)
            title = scene_title(rec, scene) + (f" ({la}-{lb})" if three else "")
            ax.set_title(title, fontsize=9)
    # the first agents in time: alone, the first episodes; a team, the first team's
    for r in range(detail):
        scene = panels_of[r // len(panels_of[0].agents)]
        name = scene.title + (f", agent {r % len(scene.agents)}" if team else "")
        title = f"{name}: {OUTCOMES[int(rec.outcome[r])]}"
        sub = grid[path_rows + r].subgridspec(1, 2, wspace=0.18)
        _time_panels(figure.add_subplot(sub[0]), figure.add_subplot(sub[1]), rec, r, title)
    figure.legend(
        handles=_legend_handles(rec, team),
        loc="upper right",
        fontsize=8,
        title="in control (largest DOA share)",
        title_fontsize=8,
    )
    figure.suptitle((heading + "\n" if heading else "") + params_caption(params), fontsize=9)
    write_via_temporary(Path(path), "", figure.savefig)
    plt.close(figure)


def animate(
    path: str | Path,
    rec: Recording,
    environments: Sequence[Environment],
    titles: Sequence[str],
    params: WorldParams,
    heading: str = "",
    max_frames: int = MAX_FRAMES,
    fps: int = 20,
) -> int:
    """The episodes animated (2D top view; 3D both projections), each agent drawn in
    the colour of the behavior in control, with the first agent's DOA shares beside
    (a cursor marks the step). A team world is one panel: the time moves all its
    agents, an agent at its goal leaves, one that collided stays. A ``.gif``
    (Pillow) or ``.mp4`` (FFmpeg from imageio-ffmpeg). Returns the number of frames."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    suffix = Path(path).suffix.lower()
    if suffix not in ANIMATION_FORMATS:
        raise FuzzyevoError(f"{path}: an animation is a .gif or an .mp4")
    geometries = [geometry(e, params.goal_radius) for e in environments]
    panels_of = scenes(rec.position, rec.steps, rec.outcome, titles, params)
    three = geometries[0]["dims"] == 3
    views = _views(three)
    panels = len(panels_of) * len(views)
    columns = min(4, panels) + 1  # the shares' column last
    rows = math.ceil(panels / (columns - 1))
    figure, axes = plt.subplots(
        rows, columns, figsize=(3.2 * columns, 3.0 * rows + 0.8), squeeze=False
    )
    for ax in axes.flat:
        ax.set_visible(False)
    dominant = rec.dominant()
    last = int(rec.steps.max())
    stride = max(1, math.ceil((last + 1) / max_frames))
    times = list(range(0, last + 1, stride))
    if times[-1] != last:
        times.append(last)
    trails: list[tuple[int, Any, Any, int, int]] = []
    for p, scene in enumerate(panels_of):
        for v, (a, b, la, lb) in enumerate(views):
            cell = p * len(views) + v
            ax = axes[cell // (columns - 1), cell % (columns - 1)]
            ax.set_visible(True)
            for k in scene.agents:
                _draw_world(ax, geometries[k], a, b, scenery=k == scene.agents[0])
                points = rec.position[k, : int(rec.steps[k]) + 1]
                ax.plot(points[:, a], points[:, b], color="0.85", lw=0.8)  # the path, faint
                (trail,) = ax.plot([], [], color="0.3", lw=1.2)
                (agent,) = ax.plot([], [], "o", ms=6 if len(scene.agents) == 1 else 5)
                trails.append((k, trail, agent, a, b))
            _mark_endings(ax, rec, scene, a, b)
            ax.set_title(scene_title(rec, scene) + (f" ({la}-{lb})" if three else ""), fontsize=9)
    share_ax = axes[0, columns - 1]
    share_ax.set_visible(True)
    steps0 = int(rec.steps[0])
    share_ax.stackplot(
        np.arange(steps0),
        np.nan_to_num(rec.shares[0, :steps0], nan=0.0).T,
        colors=[behavior_color(j) for j in range(len(rec.primitives))],
        labels=list(rec.primitives),
        alpha=0.8,
    )
    share_ax.set_ylim(0, 1)
    share_ax.set_xlim(0, max(steps0 - 1, 1))
    share_ax.set_xlabel("step")
    first = titles[0] + (", agent 0" if int(params.agents) > 1 else "")
    share_ax.set_title(f"{first}: DOA shares", fontsize=9)
    share_ax.legend(fontsize=7, loc="lower left")
    cursor = share_ax.axvline(0, color="k", lw=1)
    caption = figure.suptitle("", fontsize=9)
    figure.tight_layout(rect=(0, 0, 1, 0.95))  # room for the caption

    def update(frame: int) -> None:
        t = times[frame]
        for k, trail, agent, a, b in trails:
            upto = min(t, int(rec.steps[k]))
            points = rec.position[k, : upto + 1]
            trail.set_data(points[:, a], points[:, b])
            if t > upto and int(rec.outcome[k]) == GOAL:
                agent.set_data([], [])  # gone from the world after its goal
                continue
            agent.set_data([points[-1, a]], [points[-1, b]])
            d = int(dominant[k, upto]) if upto < int(rec.steps[k]) else int(dominant[k, upto - 1])
            agent.set_color(behavior_color(d))
        cursor.set_xdata([min(t, max(steps0 - 1, 0))] * 2)
        caption.set_text((heading + ", " if heading else "") + f"step {t}")

    moving = [x for _, trail, agent, _, _ in trails for x in (trail, agent)] + [cursor, caption]
    write_via_temporary(
        Path(path),
        "",
        lambda temporary: write_movie(temporary, figure, moving, update, len(times), fps, dpi=80),
    )
    plt.close(figure)
    return len(times)
