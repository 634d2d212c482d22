"""One self-contained HTML page of simulated episodes (the ``view`` command).

The page holds plotly.js itself (``include_plotlyjs=True``): it opens without a
network. It shows one episode at a time (a menu picks which): its world (obstacles as
sphere meshes, hazards as translucent spheres of their sensing radius, the goal; in
2D filled circles), the path coloured by outcome, and a time slider (plotly frames)
that moves a marker along every path.

The hook for recordings: :func:`build_figure` and :func:`write_view` take optional
per-step degree-of-applicability shares, ``doa_shares`` of shape
``(episodes, steps + 1, behaviors)`` with ``behaviors`` their names. Given, each path's
points are coloured by the dominant behavior and a panel below stacks the shares over
time (with a cursor the slider moves); None, the page has no panel.

plotly is imported here only (the ``viz`` extra), so the base install does without it.
The page records every script error into ``window.fuzzyevoErrors`` and, once plotly
has drawn, appends ``<div id="fuzzyevo-status" data-errors=N>`` to the body: a
headless browser's DOM dump tells whether it rendered cleanly.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.viz.files import check_output, write_via_temporary
from fuzzyevo.viz.scenes import ViewAgent, ViewEpisode, episodes_of

__all__ = ["ViewAgent", "ViewEpisode", "build_figure", "episodes_of", "view_report", "write_view"]

if TYPE_CHECKING:
    from plotly.graph_objects import Figure

    from fuzzyevo.behaviors.evaluation import SimulationReport

OUTCOME_COLORS = {"goal": "#2ca02c", "collision": "#d62728", "timeout": "#ff7f0e"}
BEHAVIOR_COLORS = ("#1f77b4", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
OBSTACLE_COLOR = "#7f7f7f"
HAZARD_COLOR = "#e6b800"
MEETING_COLOR = "#d62728"  # where a team's agents met, and their near misses
#: At most this many slider positions (frames); long episodes are sampled evenly.
MAX_FRAMES = 120
HTML_SUFFIXES = (".html", ".htm")

#: Collects script errors from the first line of the page on.
ERROR_HOOK = """<script>
window.fuzzyevoErrors = [];
window.addEventListener("error", function (e) { window.fuzzyevoErrors.push(String(e.message)); });
window.addEventListener("unhandledrejection", function (e) {
  window.fuzzyevoErrors.push("unhandled rejection: " + String(e.reason));
});
(function () {
  var original = console.error;
  console.error = function () {
    window.fuzzyevoErrors.push(Array.prototype.join.call(arguments, " "));
    return original.apply(console, arguments);
  };
})();
</script>"""

#: Runs once plotly has drawn (plotly's ``post_script``).
STATUS_SCRIPT = """
var status = document.createElement("div");
status.id = "fuzzyevo-status";
status.setAttribute("data-errors", String(window.fuzzyevoErrors.length));
status.setAttribute("data-canvases", String(document.querySelectorAll("canvas").length));
status.style.display = "none";
status.textContent = "rendered; errors: " + JSON.stringify(window.fuzzyevoErrors);
document.body.appendChild(status);
"""


def sphere_mesh(center: Sequence[float], radius: float, rings: int = 10, segments: int = 16):
    """Vertices ``(x, y, z)`` and triangles ``(i, j, k)`` of a UV sphere."""
    theta = np.linspace(0.0, np.pi, rings + 1)[:, None]
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)[None, :]
    x = center[0] + radius * np.sin(theta) * np.cos(phi)
    y = center[1] + radius * np.sin(theta) * np.sin(phi)
    z = center[2] + radius * np.cos(theta) * np.ones_like(phi)
    a, b = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    v00 = (a * segments + b).ravel()
    v01 = (a * segments + (b + 1) % segments).ravel()
    v10 = v00 + segments
    v11 = v01 + segments
    i = np.concatenate([v00, v00])
    j = np.concatenate([v10, v11])
    k = np.concatenate([v11, v01])
    return (x.ravel(), y.ravel(), z.ravel()), (i, j, k)


def circle(center: Sequence[float], radius: float, points: int = 48):
    angle = np.linspace(0.0, 2 * np.pi, points)
    return center[0] + radius * np.cos(angle), center[1] + radius * np.sin(angle)


def _check_shares(
    doa_shares: np.ndarray | None, behaviors: Sequence[str] | None, episodes: list[ViewEpisode]
) -> np.ndarray | None:
    if doa_shares is None:
        return None
    shares = np.asarray(doa_shares, dtype=float)
    rows = 1 + max(a.row for e in episodes for a in e.agents)
    longest = max(len(a.path) for e in episodes for a in e.agents)
    if shares.ndim != 3 or shares.shape[0] < rows or shares.shape[1] < longest:
        raise FuzzyevoError(
            f"doa_shares: shape {shares.shape}, expected (>= {rows}, >= {longest}, behaviors)"
        )
    if behaviors is None or len(behaviors) != shares.shape[2]:
        raise FuzzyevoError(f"doa_shares: give one behavior name for each of {shares.shape[2]}")
    return shares


def frame_steps(longest: int, limit: int = MAX_FRAMES) -> np.ndarray:
    """The steps the slider stops at: 0, the last one, and evenly between."""
    count = min(limit, longest)
    return np.unique(np.linspace(0, longest - 1, count).round().astype(np.int64))


def build_figure(
    episodes: Sequence[ViewEpisode],
    caption: str = "",
    doa_shares: np.ndarray | None = None,
    behaviors: Sequence[str] | None = None,
) -> Figure:
    """The page's figure. Every trace's ``meta`` says what it is: ``{"role": "path" |
    "marker" | "obstacle" | "hazard" | "goal" | "start" | "meeting" | "near-miss" |
    "share" | "cursor", "episode": k}``: a path, marker, goal and start per agent (a
    team world's agents in one episode), the agents that met and the near misses per
    team world. ``doa_shares`` is indexed by each agent's ``row``; the panel below
    shows the first agent's of each episode."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    episodes = list(episodes)
    if not episodes:
        raise FuzzyevoError("nothing to view: no episodes")
    shares = _check_shares(doa_shares, behaviors, episodes)
    three = episodes[0].geometry["dims"] == 3
    kind = "scene" if three else "xy"
    specs: list[list[dict[str, Any]]] = [[{"type": kind}]]
    if shares is not None:
        specs.append([{"type": "xy"}])
    figure = make_subplots(
        rows=len(specs),
        cols=1,
        specs=specs,
        row_heights=[0.72, 0.28] if shares is not None else None,
        vertical_spacing=0.06,
    )
    owner: list[int] = []  # the episode of each trace
    markers: list[int] = []  # indices of the traces the frames move
    moving: list[tuple[ViewAgent, bool]] = []  # the agent each marker shows, in a team?
    cursors: list[int] = []

    def add(trace: Any, k: int, role: str, row: int = 1) -> int:
        trace.update(meta={"role": role, "episode": k}, visible=k == 0)
        figure.add_trace(trace, row=row, col=1)
        owner.append(k)
        return len(owner) - 1

    def body(center: Sequence[float], radius: float, color: str, opacity: float, name: str):
        if three:
            (x, y, z), (i, j, k) = sphere_mesh(center, radius)
            return go.Mesh3d(
                x=x, y=y, z=z, i=i, j=j, k=k, color=color, opacity=opacity, name=name,
                hoverinfo="name", showlegend=False, flatshading=True,
            )  # fmt: skip
        x, y = circle(center, radius)
        return go.Scatter(
            x=x, y=y, fill="toself", fillcolor=color, opacity=opacity, mode="lines",
            line={"color": color, "width": 0.5}, name=name, hoverinfo="name", showlegend=False,
        )  # fmt: skip

    def point(xyz: np.ndarray, **style: Any):
        if three:
            return go.Scatter3d(x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2], **style)
        return go.Scatter(x=xyz[:, 0], y=xyz[:, 1], **style)

    for k, episode in enumerate(episodes):
        world = episode.geometry
        team = len(episode.agents) > 1
        for *center, radius in world["hazards"]:
            add(body(center, radius, HAZARD_COLOR, 0.18, "hazard (sensing radius)"), k, "hazard")
        for *center, radius in world["obstacles"]:
            solid = 1.0 if three else 0.8
            add(body(center, radius, OBSTACLE_COLOR, solid, "obstacle"), k, "obstacle")
        for m, agent in enumerate(episode.agents):
            own = agent.geometry
            add(body(own["goal"], own["goal_radius"], "#2ca02c", 0.35, "goal"), k, "goal")
            color = OUTCOME_COLORS.get(agent.outcome, "black")
            name = (f"agent {m}: " if team else f"{episode.title}: ") + agent.outcome
            style: dict[str, Any] = {"mode": "lines", "line": {"color": color, "width": 4}}
            if shares is not None:
                assert behaviors is not None
                dominant = np.argmax(shares[agent.row, : len(agent.path)], axis=1)
                palette = np.array(BEHAVIOR_COLORS * (1 + len(behaviors) // len(BEHAVIOR_COLORS)))
                style = {
                    "mode": "lines+markers",
                    "line": {"color": color, "width": 3},
                    "marker": {"color": palette[dominant].tolist(), "size": 3},
                    "text": [behaviors[d] for d in dominant],
                }
            # a team's many agents would crowd the legend: their names show on hover
            add(point(agent.path, name=name, showlegend=not team, **style), k, "path")
            add(
                point(np.asarray([own["start"]]), mode="markers", name="start",
                      marker={"color": "black", "size": 5}, showlegend=False),
                k, "start",
            )  # fmt: skip
            markers.append(
                add(
                        point(agent.path[:1], mode="markers", name=f"agent {m}", showlegend=False,
                          marker={"color": color, "size": 8,
                                  "line": {"color": "black", "width": 1}}),
                    k, "marker",
                )
            )  # fmt: skip
            moving.append((agent, team))
        met = [a.path[-1] for a in episode.agents if a.outcome == "agent-collision"]
        if met:
            add(
                point(np.asarray(met), mode="markers", name="agents met",
                      marker={"color": MEETING_COLOR, "size": 9, "symbol": "x"}),
                k, "meeting",
            )  # fmt: skip
        if episode.near:
            add(
                point(
                    np.asarray([n.point for n in episode.near]), mode="markers", name="near miss",
                    marker={"color": "rgba(0,0,0,0)", "size": 11,
                            "line": {"color": MEETING_COLOR, "width": 2}},
                    text=[f"agents {n.first} and {n.second}, step {n.step}, surfaces "
                          f"{n.clearance:.2f} apart" for n in episode.near],
                ),
                k, "near-miss",
            )  # fmt: skip
        if shares is not None:
            assert behaviors is not None
            first = episode.agents[0]
            steps = np.arange(len(first.path))
            for b, name in enumerate(behaviors):
                add(
                    go.Scatter(
                        x=steps, y=shares[first.row, : len(steps), b], stackgroup=f"doa{k}",
                        name=name, mode="lines",
                        line={"color": BEHAVIOR_COLORS[b % len(BEHAVIOR_COLORS)]},
                    ),
                    k, "share", row=2,
                )  # fmt: skip
            cursors.append(
                add(
                    go.Scatter(x=[0, 0], y=[0, 1], mode="lines", showlegend=False,
                               line={"color": "black", "dash": "dot"}, name="now"),
                    k, "cursor", row=2,
                )
            )  # fmt: skip

    # The frames' traces start as plain dicts in unvalidated Frames: they only move
    # the markers and cursors the traces above define. plotly validates each frame
    # once, when they are assigned, instead of three times over (as go.Scatter, in
    # go.Frame, then on assignment): the frames were about four fifths of a page's
    # build, measured with cProfile, and a page now builds in about half the time.
    times = frame_steps(max(e.steps + 1 for e in episodes))
    frames = []
    marker_type = "scatter3d" if three else "scatter"
    for t in times:
        data: list[dict[str, Any]] = []
        for agent, team in moving:
            moved: dict[str, Any] = {"type": marker_type}
            if team and t >= len(agent.path) and agent.outcome == "goal":
                moved.update(x=[], y=[], z=[]) if three else moved.update(x=[], y=[])
            else:  # a team's agent at its goal has left; one that collided stays
                at = agent.path[min(int(t), len(agent.path) - 1)]
                moved.update(x=[float(at[0])], y=[float(at[1])])
                if three:
                    moved["z"] = [float(at[2])]
            data.append(moved)
        data.extend({"type": "scatter", "x": [int(t), int(t)], "y": [0, 1]} for _ in cursors)
        frames.append(
            go.Frame(name=str(int(t)), data=data, traces=markers + cursors, _validate=False)
        )
    figure.frames = frames
    animate = {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
               "transition": {"duration": 0}}  # fmt: skip
    slider = {
        "active": 0,
        "currentvalue": {"prefix": "step "},
        "pad": {"t": 30},
        "steps": [
            {"label": str(int(t)), "method": "animate", "args": [[str(int(t))], animate]}
            for t in times
        ],
    }
    menu = [
        {
            "label": f"{e.title}: {e.outcome} ({e.steps} steps)",
            "method": "restyle",
            "args": [{"visible": [owner_k == k for owner_k in owner]}],
        }
        for k, e in enumerate(episodes)
    ]
    play = {"mode": "immediate", "fromcurrent": True, "frame": {"duration": 40, "redraw": True},
            "transition": {"duration": 0}}  # fmt: skip
    figure.update_layout(
        title={"text": caption.replace("\n", "<br>"), "font": {"size": 13}},
        sliders=[slider],
        updatemenus=[
            {"buttons": menu, "direction": "down", "x": 1.0, "y": 1.1, "xanchor": "right"},
            {
                "type": "buttons",
                "direction": "left",
                "x": 0.0,
                "y": -0.02,
                "xanchor": "right",
                "buttons": [
                    {"label": "play", "method": "animate", "args": [None, play]},
                    {"label": "pause", "method": "animate", "args": [[None], animate]},
                ],
            },
        ],
        height=900 if shares is not None else 760,
        margin={"l": 40, "r": 20, "t": 110, "b": 40},
        legend={"orientation": "h", "y": 1.02 if shares is None else 0.335},
    )
    if three:
        figure.update_scenes(aspectmode="data")
    else:
        figure.update_yaxes(scaleanchor="x", scaleratio=1, row=1, col=1)
    if shares is not None:
        whose = " (agent 0)" if any(len(e.agents) > 1 for e in episodes) else ""
        figure.update_yaxes(title_text="DOA share" + whose, range=[0, 1], row=2, col=1)
        figure.update_xaxes(title_text="step", row=2, col=1)
    return figure


def page(figure: Figure, plotly_js: bool | str = True) -> str:
    """The figure as one HTML page with the error hook; ``plotly_js``: True puts
    plotly.js inside the page, ``"directory"`` loads it from a ``plotly.min.js`` beside
    the page (many pages in one folder share one copy; still offline)."""
    html = figure.to_html(
        include_plotlyjs=plotly_js, full_html=True, post_script=STATUS_SCRIPT, auto_play=False
    )
    head = html.find("<head>")
    if head < 0:
        raise FuzzyevoError("plotly wrote a page without <head>")
    end = head + len("<head>")
    return html[:end] + ERROR_HOOK + html[end:]


def write_view(
    out: str | Path,
    episodes: Sequence[ViewEpisode],
    caption: str = "",
    doa_shares: np.ndarray | None = None,
    behaviors: Sequence[str] | None = None,
    argument: str = "--html",
    plotly_js: bool | str = True,
) -> Path:
    """Write the page to ``out`` (``.html``): the whole file or nothing (``plotly_js``:
    see :func:`page`; with ``"directory"`` the caller writes ``plotly.min.js``)."""
    target = check_output(out, argument, HTML_SUFFIXES)
    text = page(build_figure(episodes, caption, doa_shares, behaviors), plotly_js)
    write_via_temporary(target, argument, lambda p: p.write_text(text, encoding="utf-8"))
    return target


def view_report(
    out: str | Path,
    report: SimulationReport,
    doa_shares: np.ndarray | None = None,
    behaviors: Sequence[str] | None = None,
    heading: str = "",
    plotly_js: bool | str = True,
) -> Path:
    """A recorded simulation (``run_simulation(..., record=True)``) as a page."""
    from fuzzyevo.viz.paths import params_caption

    caption = (heading + "\n" if heading else "") + params_caption(report.params)
    episodes = episodes_of(report)
    return write_view(out, episodes, caption, doa_shares, behaviors, plotly_js=plotly_js)
