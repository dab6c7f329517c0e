site_name: rodbreak
site_description: Fracture cascades in brittle elastic rods, twist- and quench-controlled
site_author: The rodbreak developers
copyright: Copyright (c) 2026 The rodbreak developers, MIT License
docs_dir: docs
site_dir: site
strict: true

theme:
  name: mkdocs
  highlightjs: true
  hljs_languages: [toml]

nav:
  - Home: index.md
  - The physics: physics.md
  - The fracture model: fracture_model.md
  - Boundary conditions in statics: statics_boundaries.md
  - Command line: cli.md
  - Python API: api.md
  - Adding a protocol: adding_a_protocol.md
  - Adding a rod model: rod_models.md
  - Kirchhoff or Cosserat: rod_model.md
  - File formats: formats.md
  - How to cite: cite.md

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.arithmatex:
      generic: true

# MathJax 3 reads arithmatex's \( \) and \[ \] with its default settings
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            # the docstrings are prose with units in brackets, not Google or NumPy sections
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: false
            show_signature_annotations: true
            separate_signature: true
            line_length: 100
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]
            heading_level: 3
