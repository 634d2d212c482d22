"""Trajectory figures: a 2D top view, or for 3D the top (x-y) and side (x-z) projections."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fuzzyevo.world.environments import Environment
from fuzzyevo.world.params import WorldParams

COLORS = {0: "tab:orange", 1: "tab:green", 2: "tab:red"}
LABELS = {0: "timeout", 1: "goal", 2: "collision"}


def params_caption(params: WorldParams) -> str:
    changed = {k: v for k, v in params.as_dict().items() if v != getattr(WorldParams(), k)}
    if not changed:
        return "world: default WorldParams"
    listed = ", ".join(f"{k}={v:g}" for k, v in changed.items())
    return "world: default WorldParams except " + listed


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
    """Write one panel per environment (two per environment in 3D) to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    three = environments[0].dims == 3
    views = [(0, 1, "x", "y"), (0, 2, "x", "z")] if three else [(0, 1, "x", "y")]
    panels = len(environments) * len(views)
    columns = min(4, panels)
    rows = math.ceil(panels / columns)
    figure, axes = plt.subplots(
        rows, columns, figsize=(3.6 * columns, 3.4 * rows + 0.6), squeeze=False
    )
    for ax in axes.flat:
        ax.set_visible(False)
    for k, env in enumerate(environments):
        for v, (a, b, la, lb) in enumerate(views):
            ax = axes.flat[k * len(views) + v]
            ax.set_visible(True)
            for center, radius in zip(env.hazard_centers, env.hazard_radii, strict=True):
                ax.add_patch(Circle((center[a], center[b]), radius, color="gold", alpha=0.25))
            for center, radius in zip(env.obstacle_centers, env.obstacle_radii, strict=True):
                ax.add_patch(Circle((center[a], center[b]), radius, color="0.45"))
            ax.add_patch(
                Circle((env.goal[a], env.goal[b]), params.goal_radius, color="tab:green", alpha=0.4)
            )
            path_k = trajectories[k, : steps[k] + 1]
            ax.plot(path_k[:, a], path_k[:, b], color=COLORS[int(outcomes[k])], lw=1.2)
            ax.plot(env.start[a], env.start[b], "ko", ms=3)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(la)
            ax.set_ylabel(lb)
            ax.set_title(
                f"{titles[k]}: {LABELS[int(outcomes[k])]}" + (f" ({la}-{lb})" if three else ""),
                fontsize=9,
            )
    figure.suptitle((heading + "\n" if heading else "") + params_caption(params), fontsize=9)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
