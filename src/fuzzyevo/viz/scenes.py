"""What a picture of episodes shows in one panel: a *scene* is a team world's agents
(one agent alone in a single-agent world), by their rows of a recording, with the
team's near misses (:func:`fuzzyevo.world.teams.near_misses`). The matplotlib
figures (:mod:`fuzzyevo.viz.why_plots`) and the HTML page (:mod:`fuzzyevo.viz.html`)
draw the same scenes."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.simulator import OUTCOMES
from fuzzyevo.world.step import GOAL
from fuzzyevo.world.teams import NearMiss, near_misses

if TYPE_CHECKING:
    from fuzzyevo.behaviors.evaluation import SimulationReport

__all__ = ["Scene", "ViewAgent", "ViewEpisode", "episodes_of", "scenes", "team_summary"]


@dataclass(frozen=True)
class Scene:
    """One panel: a team world's agents (one agent alone in a single-agent world),
    by their rows of the recording, with the team's near misses."""

    title: str
    agents: range
    near: tuple[NearMiss, ...]


def scenes(
    position: np.ndarray,
    steps: np.ndarray,
    outcome: np.ndarray,
    titles: Sequence[str],
    params: WorldParams,
) -> list[Scene]:
    """The panels of recorded episodes (``position`` (agents, max_steps + 1, 3), team-
    major): one per team world of ``params.agents`` consecutive agents (``titles``:
    one per team world)."""
    k = int(params.agents)
    if len(outcome) != k * len(titles):
        raise FuzzyevoError(f"{len(outcome)} recorded agents are not {len(titles)} teams of {k}")
    misses = near_misses(position, steps, outcome, k, params.agent_radius)
    return [
        Scene(title, range(t * k, (t + 1) * k), tuple(m for m in misses if m.team == t))
        for t, title in enumerate(titles)
    ]


def team_summary(outcomes: Sequence[int], near: int) -> str:
    """``"2/4 at goal, 2 agent-collisions, 1 near miss"``: how a team's agents ended."""

    def counted(n: int, word: str) -> str:
        return (
            f"{n} {word}"
            if n == 1
            else f"{n} {word}s"
            if not word.endswith("s")
            else f"{n} {word}es"
        )

    ended = list(outcomes)
    words = [f"{ended.count(GOAL)}/{len(ended)} at goal"]
    words += [counted(ended.count(o), OUTCOMES[o]) for o in (3, 2, 0) if ended.count(o)]
    if near:
        words.append(counted(near, "near miss"))
    return ", ".join(words)


@dataclass(frozen=True)
class ViewAgent:
    """One agent of an episode: ``geometry`` as :func:`fuzzyevo.world.geometry.geometry`
    gives it (its start and goal; a team's agents share the obstacles and hazards),
    ``path`` (points, 3) from the start to its last step, and its row in the
    ``doa_shares`` given to :func:`build_figure`."""

    outcome: str
    geometry: dict
    path: np.ndarray
    row: int


@dataclass(frozen=True)
class ViewEpisode:
    """One episode to show: one agent, or a team world's agents with their near
    misses (:func:`fuzzyevo.world.teams.near_misses`)."""

    title: str
    agents: tuple[ViewAgent, ...]
    near: tuple[NearMiss, ...] = ()

    @property
    def outcome(self) -> str:
        """The agent's outcome, or how the team's agents ended."""
        if len(self.agents) == 1:
            return self.agents[0].outcome
        ended = [OUTCOMES.index(a.outcome) for a in self.agents]
        return team_summary(ended, len(self.near))

    @property
    def geometry(self) -> dict:
        """The world (with the first agent's start and goal)."""
        return self.agents[0].geometry

    @property
    def path(self) -> np.ndarray:
        """The first agent's path."""
        return self.agents[0].path

    @property
    def steps(self) -> int:
        """The steps until the last agent finished."""
        return max(len(a.path) for a in self.agents) - 1


def episodes_of(report: SimulationReport) -> list[ViewEpisode]:
    """The episodes of a simulation run with ``record=True``: one per environment,
    or per team world (``report.params.agents`` consecutive agents)."""
    from fuzzyevo.world.geometry import geometry

    result = report.result
    if result.trajectories is None:
        raise FuzzyevoError("the simulation was not recorded (record=True)")
    titles = [f"env {index}" for index in report.indices]
    found = scenes(result.trajectories, result.steps, result.outcome, titles, report.params)
    return [
        ViewEpisode(
            scene.title,
            tuple(
                ViewAgent(
                    OUTCOMES[int(result.outcome[a])],
                    geometry(report.environments[a], report.params.goal_radius),
                    np.asarray(result.trajectories[a, : int(result.steps[a]) + 1], dtype=float),
                    a,
                )
                for a in scene.agents
            ),
            scene.near,
        )
        for scene in found
    ]
