site_name: underactuated_os
site_description: Operational-space control of robot arms with passive joints (Arai, Tanie & Tachi 1993)
docs_dir: docs
site_dir: site
theme:
  name: mkdocs
  navigation_depth: 3
  highlightjs: false
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.snippets:
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false   # the house style documents related parameters together ("kp, kv, ki")
              warn_missing_types: false    # the types are in the signatures, the units in the text
            show_source: false
            show_root_heading: true
            show_submodules: false
            members_order: source
            heading_level: 2
            show_signature_annotations: false
            separate_signature: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Usage: usage.md
  - Glossary: glossary.md
  - API reference:
      - api/index.md
      - Model: api/model.md
      - Coordinates: api/coordinates.md
      - Paths: api/paths.md
      - Singularities and kinematics: api/analysis.md
      - Advisor: api/advisor.md
      - Controllers: api/controllers.md
      - Simulation: api/simulation.md
      - Engines: api/engines.md
      - Real-time loop: api/realtime.md
      - Viz: api/viz.md
      - Errors, checks, sizes, progress: api/errors.md
  - Architecture: architecture.md
  - Bad input, sizes, files: reference.md
  - Speed: speed.md
  - Real-time loop: realtime.md
  - Arms: arms.md
  - Friction compensation: breakaway.md
  - Operation counts: opcount.md
