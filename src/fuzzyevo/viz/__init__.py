"""Interactive and static views of episodes and rulesets: an offline HTML viewer
(:mod:`fuzzyevo.viz.html`, needs the ``viz`` extra: plotly) and the figure of a
ruleset's sets and firing strengths (:mod:`fuzzyevo.viz.rules`, matplotlib)."""
