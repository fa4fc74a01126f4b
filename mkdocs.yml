# The documentation site: mkdocs build --strict (pip install -e '.[docs]'); tests/test_docs.py
# builds it with warnings as errors.
site_name: eea
site_description: The estimation-exploration algorithm (Bongard & Lipson 2004) for crossing the reality gap
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
  *.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks/generated.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            members_order: source
            show_root_heading: true
            heading_level: 3
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Guide:
      - Getting started: guide/getting-started.md
      - Your own robot: guide/own-robot.md
      - A real robot: guide/real-robot.md
      - Reproducing the paper: guide/paper.md
      - The run directory: guide/run-directory.md
  - Results:
      - Results: results.md
      - "§1-8: behind the defaults": results/measurements/README.md
      - "§6: random targets": results/measurements/random_targets/README.md
      - "§7: noisy targets": results/measurements/noisy_targets/README.md
      - "§8: at equal target trials": results/measurements/equal_trials/README.md
      - "§9: a target that breaks": results/measurements/damage/README.md
      - "§10: a wrong model told from a failed search": results/measurements/misfit/README.md
      - "§11: the hedge on undeclared differences": results/measurements/hedge/README.md
      - "The paper's algorithm: 10 runs": results/README.md
      - "Its report": results/paper/report.md
      - "The robust preset's report": results/robust/report.md
      - "The two compared": results/comparison/comparison.md
      - "eea 0.1's runs (superseded)": results/eea-0.1/README.md
      - "eea 0.1's report": results/eea-0.1/report.md
      - "§5d: trial choice (retired)": results/measurements/estimation/trial_choice/table.md
  - Architecture: architecture.md
  - Specification: spec.md
  - Reference:
      - Configuration: reference/configuration.md
      - Commands: reference/commands.md
      - Python API: reference/api.md
  - Changelog: changelog.md
