site_name: ecs-loco
site_description: Procedural walking for multi-legged creatures in esper ECS games
strict: true
docs_dir: docs
site_dir: build/site
exclude_docs: |
  *.py
  __pycache__/
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Writing your own system: own-system.md
  - Creatures and glTF: creatures.md
  - Imported rigs, alive: living.md
  - Rigs set-up has been tried on: rigs.md
  - Beyond the thesis: behaviours.md
  - The demo game: demo.md
  - Realism, measured: realism.md
  - Gaits, measured: gaits.md
  - Speed: speed.md
  - Meshes as ground: ground.md
  - Tuning: tuning.md
  - API reference:
      - api/index.md
      - Kernels: api/core.md
      - Components: api/components.md
      - Systems: api/systems.md
      - Facade: api/facade.md
      - Tools: api/tools.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
              returns_named_value: false
            extensions:
              - docs/griffe_ecs_loco.py:PackageDirMapping
              - docs/griffe_ecs_loco.py:RestToMarkdown
            show_source: false
            show_root_heading: true
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            signature_crossrefs: true
            show_symbol_type_heading: true
