# The documentation site: `pip install -e ".[docs]"`, then `mkdocs build --strict`
# (CI does) or `mkdocs serve`. The command reference is generated from the argument
# parser (docs/site_hooks/commands.py) and the API reference from the docstrings
# (mkdocstrings), so neither can drift from the code.
site_name: fuzzyevo
site_description: Evolve fuzzy behavior-coordination controllers with grammatical evolution
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
hooks:
  - docs/site_hooks/commands.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            docstring_style: sphinx
            show_root_heading: true
            members_order: source
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
# pages reached from their study's page, not from the menu
not_in_nav: |
  */report.md
  */analysis.md
  robustness/generalization-tables.md
  robustness/presets-search.md
  robustness/robustness.md
  coordination/search-output*.md
exclude_docs: |
  site_hooks/
nav:
  - Home: index.md
  - Quickstart: quickstart.md
  - Concepts: concepts.md
  - Tutorial: tutorial.md
  - Reference:
      - The command line at a glance: cli.md
      - Commands: commands.md
      - File formats: formats.md
      - Worlds, tasks and behaviors: worlds.md
      - Extending fuzzyevo: extending.md
      - Experiments: experiments.md
      - Grammars and the mapping: grammars.md
      - Gymnasium environments: gymnasium.md
      - Performance: performance.md
  - Architecture: architecture.md
  - Development: development.md
  - Studies:
      - The paper reproduced: reference-run/README.md
      - The paper reproduced (compact world): reference-run-compact/README.md
      - Evolved primitives reused: evolved-primitives/README.md
      - Robustness of the claims: robustness/README.md
      - World presets: robustness/presets.md
      - The 2D CA-GS-RA generalization loss: robustness/generalization.md
      - Against reinforcement learning: rl-comparison/README.md
      - Against reinforcement learning (the tuning protocol): rl-comparison/tuning.md
      - Against reinforcement learning (the tuning runs so far): rl-comparison/tuning-runs/README.md
      - Against reinforcement learning (the study's plan): rl-comparison/study-plan.md
      - Against reinforcement learning (the study's runs so far): rl-comparison/study-runs/README.md
      - Coordination worlds (criteria): coordination/criteria.md
      - Coordination worlds (the search): coordination/search.md
      - Multi-agent tasks (the answers): multi-agent/README.md
      - Multi-agent worlds (the model): multi-agent/model.md
      - Multi-agent tasks (criteria): multi-agent/criteria.md
      - Multi-agent tasks (AGENTAVOIDANCE): multi-agent/primitives.md
      - Multi-agent tasks (findings): multi-agent/findings.md
      - Multi-agent tasks (criteria measured): multi-agent/criteria-output.md
      - Multi-agent tasks (widening 1): multi-agent/widening.md
      - Multi-agent tasks (widening 1 measured): multi-agent/widening-output.md
      - Multi-agent tasks (widening 2, bottlenecks): multi-agent/widening-2.md
      - Multi-agent tasks (widening 2 measured): multi-agent/widening-2-output.md
      - Multi-agent tasks (widening 3, corridors): multi-agent/widening-3.md
      - Multi-agent tasks (widening 3 measured): multi-agent/widening-3-output.md
      - Multi-agent tasks (widening 4, a passage sensor): multi-agent/widening-4.md
      - Multi-agent tasks (widening 4 measured): multi-agent/widening-4-output.md
      - Multi-agent tasks (widening 5, heterogeneous roles): multi-agent/widening-5.md
      - Multi-agent tasks (widening 5 measured): multi-agent/widening-5-output.md
      - Multi-agent tasks (the five steps reviewed): multi-agent/review.md
      - Multi-agent tasks (widening 6, winner-take-all): multi-agent/widening-6.md
      - Multi-agent tasks (widening 6 measured): multi-agent/widening-6-output.md
      - Multi-agent tasks (widening 6, the first run): multi-agent/widening-6-first-run.md
      - Multi-agent tasks (an exploratory study, winner-take-all, 3D): multi-agent/exploratory-wta-3d.md
      - Multi-agent tasks (the exploratory study measured): multi-agent/exploratory-wta-3d-output.md
      - Multi-agent tasks (widening 7, COLLISIONAVOIDANCE for winner-take-all): multi-agent/widening-7.md
      - Multi-agent tasks (widening 7 measured): multi-agent/widening-7-output.md
      - Multi-agent tasks (the study under winner-take-all): multi-agent/study-wta.md
      - Multi-agent tasks (the study measured): multi-agent/study-wta-output.md
      - Multi-agent tasks (the study, teams of 8): multi-agent/study-wta-k8.md
      - Multi-agent tasks (teams of 8 measured): multi-agent/study-wta-k8-output.md
      - Multi-agent tasks (the evolved teams beside ORCA): multi-agent/orca-comparison.md
      - Multi-agent tasks (beside ORCA, teams of 4 measured): multi-agent/orca-comparison-k4-output.md
      - Multi-agent tasks (beside ORCA, teams of 8 measured): multi-agent/orca-comparison-k8-output.md
  - API reference: api.md
