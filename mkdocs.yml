site_name: ffct
site_description: Computed-torque control of free-flying robots (full-order and model-simplified), on Pinocchio
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _griffe/
  *.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    scheme: default
nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Your own robot: own-robot.md
  - Concepts: concepts.md
  - Controllers: controllers.md
  - Cooperative manipulation: cooperative.md
  - Simulation: simulation.md
  - Fast simulations and studies: studies.md
  - Output folders and long runs: outputs.md
  - Visualization: visualization.md
  - ffct with MuJoCo and Basilisk: mujoco-basilisk.md
  - Reproducing the paper: reproduction.md
  - Benchmarks: benchmarks.md
  - Examples: examples.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - ffct: api/ffct.md
      - ffct.robot: api/robot.md
      - ffct.catalog: api/catalog.md
      - ffct.tasks: api/tasks.md
      - ffct.solve: api/solve.md
      - ffct.controllers: api/controllers.md
      - ffct.feedback: api/feedback.md
      - ffct.objects: api/objects.md
      - ffct.simulation: api/simulation.md
      - ffct.analysis: api/analysis.md
      - ffct.executor: api/executor.md
      - ffct.progress: api/progress.md
      - ffct.report: api/report.md
      - ffct.integrations: api/integrations.md
      - ffct.viz: api/viz.md
      - ffct.bench: api/bench.md
      - ffct.peers: api/peers.md
      - ffct.errors: api/errors.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            extensions:
              - griffe_sphinx  # `#:` comments document module and class attributes
              # Sphinx roles, literal blocks and simple tables -> Markdown. References
              # that resolve nowhere fail the build (options: lenient: [module, ...]
              # reports them at INFO level instead, for modules being rewritten).
              - docs/_griffe/rst_markup.py:RstMarkup
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            filters: ["!^_"]
            heading_level: 2
