"""A ruleset's fuzzy sets, and what fired when along one episode (``plot-rules``).

One panel per variable: its terms' membership functions; for an output also the
hedged consequent sets the rules use (``VERY LEFT`` is the term's membership to the
power :func:`~fuzzyevo.fuzzy.integrals.hedge_power`, as the engine integrates it),
each set's centroid (its first moment over its area, :meth:`Term.integrals`: the
point Center of Sums pulls towards) marked on the axis.

With an episode, a heat map of the rules' firing strengths (rules x steps), computed
by the plain-Python reference (:func:`fuzzyevo.fuzzy.inference.firing_strengths`) on
the states of a reference episode (:func:`fuzzyevo.world.reference.run_episode`), so
it needs nothing the kernels record.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fuzzyevo.fuzzy.inference import firing_strengths
from fuzzyevo.fuzzy.integrals import hedge_power
from fuzzyevo.fuzzy.language import format_rule
from fuzzyevo.fuzzy.rules import Ruleset
from fuzzyevo.fuzzy.variables import Variable
from fuzzyevo.viz.files import check_output, write_via_temporary

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from fuzzyevo.behaviors.controllers import Controller
    from fuzzyevo.world.environments import Environment
    from fuzzyevo.world.params import WorldParams
    from fuzzyevo.world.reference import Node

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
SAMPLES = 401


@dataclass(frozen=True)
class Firing:
    """The firing strength of each rule at each step of one episode."""

    title: str
    outcome: str
    strengths: np.ndarray  # (rules, steps)


def consequent_sets(ruleset: Ruleset) -> dict[str, list[tuple[str, int]]]:
    """Per output, the ``(term, very)`` sets the rules conclude, in first use order."""
    used: dict[str, list[tuple[str, int]]] = {v.name: [] for v in ruleset.outputs}
    for rule in ruleset.rules:
        for consequent in rule.consequents:
            key = (consequent.term, consequent.very)
            if key not in used[consequent.variable]:
                used[consequent.variable].append(key)
    return used


def set_label(term: str, very: int) -> str:
    return " ".join(["VERY"] * very + [term])


def curve(variable: Variable, term: str, very: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The set ``VERY^very term`` of ``variable`` sampled over its range (the term's
    own points included, so corners are exact)."""
    t = variable.term(term)
    xs = np.linspace(variable.low, variable.high, SAMPLES)
    xs = np.unique(np.concatenate([xs, t.xs[(t.xs >= variable.low) & (t.xs <= variable.high)]]))
    return xs, t.membership_array(xs) ** hedge_power(very)


def centroid(variable: Variable, term: str, very: int = 0) -> float:
    """Where the set pulls an output: its first moment over its area on the range."""
    area, moment = variable.term(term).integrals(variable.low, variable.high, very)
    return moment / area


def reference_root(controller: Controller, ruleset: Ruleset) -> Node:
    """The behavior tree the reference simulator runs for ``controller`` with
    ``ruleset`` as its evolved composite (or, for a single controller, the only one)."""
    from fuzzyevo.world.reference import Node

    if controller.kind == "single":
        return Node(ruleset)
    tree = controller.tree_spec
    dims = controller.dims

    def build(name: str) -> Node:
        node = tree.node(name)
        if node.primitive is not None:
            return Node(node.primitive.ruleset(dims), priority_output=node.primitive.priority)
        if node.rules is None:
            composite = ruleset
        else:
            composite = tree.composite_ruleset(name, dims, dict(node.rules)[dims], tree.source)
        return Node(composite, [(tree.node(c).doa, build(c)) for c in node.children])

    return build(tree.root.name)


def episode_firing(
    controller: Controller,
    ruleset: Ruleset,
    environment: Environment,
    params: WorldParams,
    title: str,
) -> Firing:
    """Run one reference episode and the firing strengths of ``ruleset``'s rules at
    each of its steps."""
    from fuzzyevo.world.reference import run_episode

    scored = controller.task.scored(params)
    needs = controller.needs_priorities([ruleset])
    root = reference_root(controller, ruleset)
    if controller.kind == "single":
        episode = run_episode(environment, root, scored, needs)
    else:  # the hierarchy's own fusion, as the kernel ran the episode
        spec = controller.tree_spec
        cut = spec.fusion_cut or 0.0
        episode = run_episode(environment, root, scored, needs, fusion=spec.fusion, fusion_cut=cut)
    strengths = np.array([firing_strengths(ruleset, state) for state in episode.states]).T
    return Firing(title, episode.outcome, strengths.reshape(len(ruleset.rules), -1))


def rules_figure(ruleset: Ruleset, firing: Firing | None = None, title: str = "") -> Figure:
    """The figure: a panel per variable (``gid`` ``variable:NAME``), then the heat map
    (``gid`` ``firing``) if ``firing`` is given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    variables = [*ruleset.inputs, *ruleset.outputs]
    used = consequent_sets(ruleset)
    columns = min(3, len(variables))
    rows = math.ceil(len(variables) / columns)
    heat_rows = 0 if firing is None else max(2, math.ceil(len(ruleset.rules) / 8))
    figure = plt.figure(figsize=(4.2 * columns + 1.5, 2.6 * rows + 1.3 * heat_rows + 0.8))
    grid = figure.add_gridspec(rows + heat_rows, columns)
    for n, variable in enumerate(variables):
        ax = figure.add_subplot(grid[n // columns, n % columns])
        ax.set_gid(f"variable:{variable.name}")
        output = variable.name in used
        for term in variable.terms:
            xs, mu = curve(variable, term.name)
            ax.plot(xs, mu, lw=1.0, alpha=0.45 if output else 1.0, label=term.name)
        for term_name, very in used.get(variable.name, []):
            xs, mu = curve(variable, term_name, very)
            label = set_label(term_name, very) + " (rules)"
            ax.plot(xs, mu, lw=2.0, ls="--" if very else "-", label=label)
            ax.plot([centroid(variable, term_name, very)], [0.0], "k^", ms=5, clip_on=False)
        kind = "output; bold: the rules' sets, ^: centroids" if output else "input"
        ax.set_title(f"{variable.name} ({kind})", fontsize=8)
        ax.set_xlim(variable.low, variable.high)
        ax.set_ylim(-0.02, 1.05)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6, loc="best", ncol=2)
    if firing is not None:
        ax = figure.add_subplot(grid[rows:, :])
        ax.set_gid("firing")
        image = ax.imshow(
            firing.strengths,
            aspect="auto",
            interpolation="nearest",
            cmap="viridis",
            vmin=0.0,
            vmax=1.0,
        )
        labels = [f"R{i + 1}: {format_rule(r)}" for i, r in enumerate(ruleset.rules)]
        ax.set_yticks(range(len(labels)))
        ax.set_yticklabels([t if len(t) <= 70 else t[:67] + "..." for t in labels], fontsize=6)
        ax.set_xlabel("step")
        ax.set_title(
            f"firing strength per rule along {firing.title} ({firing.outcome}, "
            f"{firing.strengths.shape[1]} steps)",
            fontsize=9,
        )
        figure.colorbar(image, ax=ax, fraction=0.03, pad=0.01)
    if title:
        figure.suptitle(title, fontsize=9)
    figure.tight_layout()
    return figure


def plot_rules(
    out: str | Path,
    ruleset: Ruleset,
    firing: Firing | None = None,
    title: str = "",
    argument: str = "--out",
) -> Path:
    """Write :func:`rules_figure` to ``out`` (PNG, PDF or SVG): the whole file or nothing."""
    import matplotlib.pyplot as plt

    target = check_output(out, argument, FIGURE_SUFFIXES)
    figure = rules_figure(ruleset, firing, title)
    try:
        write_via_temporary(target, argument, lambda p: figure.savefig(p))
    finally:
        plt.close(figure)
    return target
