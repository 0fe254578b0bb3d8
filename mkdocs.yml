# The user's guide: `mkdocs build --strict` (CI, .ci/run) or `mkdocs serve` (pip install -e ".[docs]").
# docs/_hooks/ generate the CLI option tables from the Typer app and the figures from
# `stlplan plan` / `stlplan plot` while the site builds; tests/docs/ run every example.
site_name: stlplan
site_description: Robust planning from Signal Temporal Logic specifications
strict: true
docs_dir: docs
exclude_docs: |
  _hooks/
theme:
  name: material
  font: false            # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
hooks:
  - docs/_hooks/cli_reference.py
  - docs/_hooks/figures.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            heading_level: 3
            members_order: source
            docstring_section_style: list
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Tutorials:
      - Your first mission: tutorials/first-mission.md
      - A dynamics plugin: tutorials/dynamics-plugin.md
      - Gate a plan in CI: tutorials/ci-gate.md
      - A combinatorial mission: tutorials/combinatorial-mission.md
  - How-to guides:
      - Evaluate a trace: how-to/evaluate-a-trace.md
      - Falsify, verify and certify: how-to/falsify-verify-certify.md
      - Simulate and plot: how-to/simulate-and-plot.md
      - Bench on a Dask cluster: how-to/bench-on-dask.md
      - Plan a fleet: how-to/plan-a-fleet.md
      - Limits and exit codes: how-to/limits.md
  - Reference:
      - The STL language: reference/stl.md
      - Mission files: reference/mission-file.md
      - Dynamics models: reference/models.md
      - Plan files and JSON output: reference/output.md
      - Command line: reference/cli.md
      - Python API: reference/python-api.md
  - Explanation:
      - The method: explanation/method.md
      - Certification: explanation/certification.md
      - Performance: explanation/performance.md
  - Results: results.md
