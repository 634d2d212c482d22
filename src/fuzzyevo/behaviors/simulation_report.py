"""What a simulation gave, as ``simulate`` prints it: per episode (or per team world
and agent) the outcome, steps and fitness; with a recording, which behavior was in
control where an episode did not reach its goal, and a team's near misses."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.world.environments import Environment
from fuzzyevo.world.params import WorldParams
from fuzzyevo.world.recording import Recording
from fuzzyevo.world.simulator import OUTCOMES, SimulationResult
from fuzzyevo.world.step import AGENT_COLLISION, COLLISION, GOAL
from fuzzyevo.world.teams import NearMiss, TeamOutcome, near_misses, team_outcomes

__all__ = ["WHY_STEPS", "SimulationReport"]

#: The last steps of an episode that ``why`` shows.
WHY_STEPS = 3


@dataclass(frozen=True)
class SimulationReport:
    task: str
    dims: int
    controller: str
    indices: list[int]
    environments: list[Environment]
    result: SimulationResult
    params: WorldParams
    recording: Recording | None = None  # with why=True
    #: a heterogeneous team's rulesets, one per role (member m runs role m mod R);
    #: empty for a homogeneous team or one agent
    roles: tuple[str, ...] = ()

    def as_json(self, why: bool = False) -> dict:
        """With ``why`` (a recording needed), each episode that did not reach the goal
        also says which behavior was in control at its last step (``why``). A team's:
        :meth:`team_json`."""
        if self.agents > 1:
            return self.team_json(why)
        environments = []
        for k, i in enumerate(self.indices):
            entry: dict[str, Any] = {
                "index": i,
                "outcome": OUTCOMES[self.result.outcome[k]],
                "steps": int(self.result.steps[k]),
                "fitness": float(self.result.fitness[k]),
            }
            if why and self.result.outcome[k] != GOAL:
                entry["why"] = self._why(k)
            environments.append(entry)
        return {
            "task": self.task,
            "dims": self.dims,
            "controller": self.controller,
            "environments": environments,
            "mean_fitness": float(np.mean(self.result.fitness)),
        }

    def _why(self, k: int) -> dict[str, Any]:
        if self.recording is None:
            raise FuzzyevoError("why needs a recording: run_simulation(..., why=True)")
        last = self.recording.why(k, WHY_STEPS)
        dominant = self.recording.dominant()[k, : int(self.recording.steps[k])]
        return {
            "last_steps": last,
            "dominant_share_of_steps": {
                name: float(np.mean(dominant == j)) if len(dominant) else 0.0
                for j, name in enumerate(self.recording.primitives)
            },
        }

    def why_table(self) -> str:
        """Per episode (a team's: per agent) that collided or timed out: the behavior in
        control (largest DOA share) at the last step, the shares there, and how much
        of the episode each behavior was in control; a team's near misses after."""
        k = self.agents
        lines = [
            "why: the behavior in control (largest DOA share) at the last step of each "
            + ("agent" if k > 1 else "episode")
            + " that did not reach the goal",
            f"{'env':>4} {'agent ' if k > 1 else ''}{'outcome':<15} {'step':>5} "
            f"{'in control':<22} shares at that step; share of the episode's steps in control",
        ]
        for a, outcome in enumerate(self.result.outcome):
            if outcome == GOAL:
                continue
            why = self._why(a)
            last = why["last_steps"][-1]
            shares = ", ".join(f"{n} {v:.2f}" for n, v in last["shares"].items())
            control = ", ".join(f"{n} {v:.0%}" for n, v in why["dominant_share_of_steps"].items())
            member = f"{a % k:>5} " if k > 1 else ""
            lines.append(
                f"{self.indices[a // k]:>4} {member}{OUTCOMES[outcome]:<15} {last['step']:>5} "
                f"{last['dominant'] or '(none)':<22} {shares}; {control}"
            )
        if len(lines) == 2:
            lines.append("(every " + ("agent" if k > 1 else "episode") + " reached the goal)")
        if k > 1:
            misses = self.near_misses()
            lines.append(
                f"near misses (surfaces closer than one agent radius, {self.params.agent_radius}, "
                f"without meeting): {len(misses)}"
            )
            lines += [
                f"{self.indices[m.team]:>4} agents {m.first} and {m.second} at step {m.step}, "
                f"surfaces {m.clearance:.2f} apart"
                for m in misses
            ]
        return "\n".join(lines)

    def near_misses(self) -> list[NearMiss]:
        """The team's near misses (:func:`~fuzzyevo.world.teams.near_misses`): needs
        the positions (``record=True`` or ``why=True``)."""
        r = self.result
        if r.trajectories is None:
            raise FuzzyevoError("near misses need the paths: run_simulation(..., record=True)")
        return near_misses(
            r.trajectories, r.steps, r.outcome, self.agents, self.params.agent_radius
        )

    @property
    def agents(self) -> int:
        """The team size (1: one agent per episode)."""
        return int(self.params.agents)

    def teams(self) -> list[TeamOutcome]:
        """Each episode's team outcome (one agent per episode: teams of one)."""
        r = self.result
        return team_outcomes(r.outcome, r.steps, r.fitness, self.agents)

    def team_json(self, why: bool = False) -> dict[str, Any]:
        """Per team world its outcome and its agents'; over all, the mean team fitness
        and the shares of agents at their goals and in agent collisions. ``why`` (a
        recording needed): each agent that did not reach its goal says which behavior
        was in control at its last step, and each team world lists its near misses."""
        k, r = self.agents, self.result
        misses = self.near_misses() if why else []
        entries = []
        for t, (i, team) in enumerate(zip(self.indices, self.teams(), strict=True)):
            agents = []
            for m in range(k):
                a = t * k + m
                entry: dict[str, Any] = {
                    "agent": m,
                    "outcome": OUTCOMES[int(r.outcome[a])],
                    "steps": int(r.steps[a]),
                    "fitness": float(r.fitness[a]),
                    **({"role": m % len(self.roles)} if self.roles else {}),
                }
                if why and r.outcome[a] != GOAL:
                    entry["why"] = self._why(a)
                agents.append(entry)
            world: dict[str, Any] = {"index": i, **dataclasses.asdict(team), "agents": agents}
            if why:
                world["near_misses"] = [
                    {key: value for key, value in dataclasses.asdict(n).items() if key != "team"}
                    for n in misses
                    if n.team == t
                ]
            entries.append(world)
        return {
            "task": self.task,
            "dims": self.dims,
            "controller": self.controller,
            "agents": k,
            **({"roles": list(self.roles)} if self.roles else {}),
            "teams": entries,
            "mean_team_fitness": float(np.mean([t.fitness for t in self.teams()])),
            "agents_at_goal": float(np.mean(r.outcome == GOAL)),
            "agent_collisions": float(np.mean(r.outcome == AGENT_COLLISION)),
            "mean_makespan": float(np.mean([t.makespan for t in self.teams()])),
        }

    def team_table(self) -> str:
        k = self.agents
        roles = ", ".join(f"{m}: {name}" for m, name in enumerate(self.roles))
        lines = [
            f"{self.task} {self.dims}D, {self.controller} controller, teams of {k} agents"
            + (f"; member m runs role m mod {len(self.roles)} ({roles})" if roles else ""),
            f"{'env':>4} {'goal':>5} {'coll':>5} {'agent':>6} {'time':>5} "
            f"{'makespan':>9} {'team fitness':>13}",
        ]
        for i, team in zip(self.indices, self.teams(), strict=True):
            lines.append(
                f"{i:>4} {team.goal:>5} {team.collision:>5} {team.agent_collision:>6} "
                f"{team.timeout:>5} {team.makespan:>9} {team.fitness:>13.2f}"
            )
        summary = self.team_json()
        lines.append(
            f"mean team fitness {summary['mean_team_fitness']:.2f}; agents at goal "
            f"{summary['agents_at_goal']:.0%}, in agent collisions "
            f"{summary['agent_collisions']:.0%}, in obstacle collisions "
            f"{np.mean(self.result.outcome == COLLISION):.0%}; mean makespan "
            f"{summary['mean_makespan']:.0f} steps"
        )
        return "\n".join(lines)

    def table(self) -> str:
        if self.agents > 1:
            return self.team_table()
        lines = [
            f"{self.task} {self.dims}D, {self.controller} controller",
            f"{'env':>4} {'outcome':<10} {'steps':>6} {'fitness':>9}",
        ]
        for k, i in enumerate(self.indices):
            lines.append(
                f"{i:>4} {OUTCOMES[self.result.outcome[k]]:<10} "
                f"{self.result.steps[k]:>6} {self.result.fitness[k]:>9.2f}"
            )
        outcomes = self.result.outcome
        lines.append(
            f"mean fitness {np.mean(self.result.fitness):.2f}; goal "
            f"{np.mean(outcomes == 1):.0%}, collision {np.mean(outcomes == 2):.0%}, "
            f"timeout {np.mean(outcomes == 0):.0%}"
        )
        return "\n".join(lines)
