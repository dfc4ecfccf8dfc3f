# The documentation site: `pip install -e ".[docs]" && python docs/build_gallery.py && mkdocs serve`
# (CI: `mkdocs build --strict`, warnings are errors). See docs/index.md.
site_name: elastoquincke
site_description: Elasto-electro-hydrodynamics of a Quincke sphere with an elastic filament (Zhu & Stone, JFM)
docs_dir: docs
site_dir: site
repo_name: elastoquincke
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

nav:
  - Home: index.md
  - User guide:
      - Conventions: conventions.md
      - Simulator: simulator.md
      - Analysis: analysis.md
      - Theory: theory.md
      - Minimal model: minimal.md
      - Exact stability: stability.md
      - Hydrodynamic interactions: hydrodynamics.md
      - Sweeps: sweeps.md
      - Figures: figures.md
      - Architecture: architecture.md
      - Live explorer: explore.md
  - Examples:
      - gallery/index.md
      - Three regimes: gallery/regimes.md
      - Sweep and bifurcation diagram: gallery/sweep_diagram.md
      - Exact stability and continuation: gallery/stability_continuation.md
      - Minimal model: gallery/minimal_model.md
      - Design calculator: gallery/design_units.md
      - Dask sweep: gallery/dask_sweep.md
      - 3D motion: gallery/three_d_motion.md
  - API reference:
      - api/index.md
      - params: api/params.md
      - simulation: api/simulation.md
      - result: api/result.md
      - analysis: api/analysis.md
      - theory: api/theory.md
      - stability: api/stability.md
      - sweep: api/sweep.md
      - minimal: api/minimal.md
      - numerics: api/numerics.md

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.inlinehilite

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

hooks:
  - docs/hooks/roles.py
  - docs/hooks/nav.py   # a new docs/*.md page joins "User guide" even if not listed above

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false   # the page title names the module
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: false
            separate_signature: true
            merge_init_into_class: true
            heading_level: 2
            # docstring lint (a parameter without a type, a name documented twice) is for ruff and
            # review, not a reason to fail the site; a reference that cannot be resolved still is
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false

exclude_docs: |
  hooks/
  build_gallery.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: info  # e.g. a formula c[…](ρ, T) in a docstring; missing pages still warn
  anchors: warn
