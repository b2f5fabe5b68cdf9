# The documentation site: `mkdocs build --strict` (the `docs` extra) writes it to site/.
# The pages are the Markdown of docs/ (the tables between `<!-- generated: NAME -->`
# comments are written by `stigmergy docs`); the API reference is rendered from the
# packages' docstrings by mkdocstrings, which reads the source without importing it.
site_name: stigmergy
site_description: Foraging robot swarms that coordinate through virtual pheromones
docs_dir: docs
site_dir: site
strict: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The environment: environment.md
  - Policies:
      - Built-in and your own: policies.md
      - Batch policies: batching.md
      - Learning robots: learning.md
  - Experiments: experiments.md
  - Results: results.md
  - Benchmarks: benchmarks.md
  - Fidelity to the paper: fidelity.md
  - Extending: extending.md
  - The play window: ui.md
  - Layout of the code: layout.md
  - API reference:
      - reference/index.md
      - stigmergy: reference/stigmergy.md
      - agents: reference/agents.md
      - experiments: reference/experiments.md
  - Changelog: changelog.md

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - search.highlight
    - content.code.copy

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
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
            # The docstrings name grouped parameters ("keep, share: ...") and leave
            # types to the signatures; griffe would warn on both.
            docstring_options:
              warn_missing_types: false
              warn_unknown_params: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_", "^__version__$"]
            show_if_no_docstring: true
            heading_level: 2
