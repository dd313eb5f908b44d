# The documentation site: `make docs` builds it into site/ with --strict (a broken link, a missing
# page or a docstring mkdocstrings cannot read fails the build). Nothing is fetched at build time.
site_name: mjcost
site_description: Human-centred costmaps learned from two-person motion capture, and robot-arm trajectories planned around them in MuJoCo.
docs_dir: docs
site_dir: site
use_directory_urls: false   # the built site also works opened from disk (file://)
strict: true

theme:
  name: material
  font: false               # no Google Fonts: the pages load nothing from the network
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: teal
      toggle: {icon: material/weather-night, name: Dark mode}
    - scheme: slate
      primary: teal
      toggle: {icon: material/weather-sunny, name: Light mode}

extra_css:
  - stylesheets/extra.css

plugins:
  - search                  # built into a local index; the social and privacy plugins stay off
  - autorefs:
      resolve_closest: true # a public name is documented twice: on its public page and its stage's
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            extensions:
              - tools/griffe_sphinx_roles.py:SphinxRoles
            docstring_style: google
            docstring_options:
              warn_missing_types: false  # mypy checks types; an unannotated parameter is not a broken reference
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true     # a missing included file fails the build

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial: tutorial.md
  - Your data:
      - your-data.md
      - Messy recordings: messy-recordings.md
      - ROS 2 bags: ros2.md
  - Your arm: your-arm.md
  - Planning:
      - Planning and statuses: planning.md
      - The person as a hard constraint: person-safety.md
      - Body parts, profiles, export: costmaps.md
  - Streaming: streaming.md
  - Scale (Dask): scale.md
  - Benchmarks: benchmarks.md
  - Architecture:
      - architecture.md
      - How it works: how-it-works.md
  - Reference:
      - Commands and outputs: commands.md
      - Inputs and exit codes: inputs-and-exit-codes.md
      - Dependencies: dependencies.md
      - Development: development.md
  - API reference:
      - api/index.md
      - Public API (irl): api/irl.md
      - Public API (mjcost): api/mjcost.md
      - Errors, statuses, I/O, executors: api/support.md
      - Stage packages:
          - irl.data: api/irl.data.md
          - irl.model: api/irl.model.md
          - irl.costmap: api/irl.costmap.md
          - mjcost.sim: api/mjcost.sim.md
          - mjcost.plan: api/mjcost.plan.md
          - mjcost.check: api/mjcost.check.md
          - mjcost.live: api/mjcost.live.md
          - mjcost.app: api/mjcost.app.md
