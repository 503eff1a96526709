# The docs site: `pip install -e ".[docs]"`, then `mkdocs serve` (or `mkdocs build --strict`,
# as .ci/run does: a broken link or a page left out of nav fails it). The reference pages
# are generated: `python docs/gen_reference.py`.
site_name: orbitview
site_description: A fast, solid 3D mesh viewer for Python people
docs_dir: docs
exclude_docs: |
  gen_reference.py
  make_screenshot.sh
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true  # a README section that is gone fails the build
validation:  # every one a warning, so that --strict fails on it
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Installing: install.md
  - Using it:
      - The command line: usage.md
      - The window: window.md
      - Saved views: saved-views.md
      - Rendering datasets: datasets.md
      - From Python: python.md
  - Reference:
      - Options: reference/options.md
      - Keys: reference/keys.md
  - Inside:
      - How it is built: architecture.md
      - Crease normals: crease-normals.md
      - Compiled kernels: kernels.md
      - Faults and hostile input: faults.md
      - Tests: testing.md
      - Benchmarks: benchmarks.md
