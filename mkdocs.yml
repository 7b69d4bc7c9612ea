# The documentation site: `make docs` builds it into site/ (no network); .ci/run builds it strict,
# so a broken link, a page missing from the nav or an API reference that does not resolve fails CI.
site_name: jamsweep
site_description: Campaigns on the jamming transition of 2D bidisperse dissipative disks
repo_url: ""
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false   # the built site opens from file:// too

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  font: false               # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - search.highlight
    - content.code.copy

plugins:
  - search
  - offline
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            heading_level: 2

markdown_extensions:
  - tables
  - toc:
      permalink: true
      slugify: !!python/object/apply:pymdownx.slugs.slugify {kwds: {case: lower}}  # GitHub's anchors
  - admonition
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true

nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - User guide:
      - Configs: guide/config.md
      - Quasistatic states: guide/quasistatic.md
      - Campaigns on a laptop, SLURM and Dask: guide/campaigns.md
      - Reducing and selecting: reduce.md
      - Run files (HDF5): hdf5.md
      - Export to OVITO: guide/export.md
      - From Python: guide/python.md
  - Results:
      - The report on a laptop: results/laptop.md
      - Critical scaling over decades: results/decades.md
      - Finite-size collapse: results/finite-size.md
      - Mechanics of the jammed states: results/mechanics.md
  - Physics and reproduction:
      - The specification: physics.md
      - The protocol of one run: protocol.md
      - The report's numbers, explained: reproduction.md
      - What controls φ_c: reproduction/control-map.md
      - Accuracy benches: accuracy.md
  - Performance and accuracy: performance.md
  - Known limits: limits.md
  - Development: development.md
  - API reference: api.md
  - Saved outputs:
      - Benchmarks:
          - Mechanics speed: bench/mechanics.md
          - Quasistatic φ_J: bench/jamming-point.md
          - φ_J against the FIRE step: bench/jamming-point-dt.md
          - The origin of a chain: bench/origin.md
          - The Newton finish: bench/newton.md
          - Accuracy table: bench/accuracy-table.md
          - Accuracy table, N = 4096: bench/n4096/accuracy-table.md
          - Stability table: bench/stability-table.md
          - Protocols, laptop campaign: bench/protocols-laptop.md
          - Protocols, shared growth: bench/protocols-laptop-shared.md
          - Job-array shards: bench/shards.md
      - Reproduction:
          - Protocol map: reproduction/protocol-map.md
          - Readings of the definitions: reproduction/readings.md
          - Readings, η_n = 0.01: reproduction/readings-eta-0.01.md
          - Laptop campaign, η_n = 0.01: reproduction/laptop-eta-0.01-summary.md
          - Laptop campaign, η_n = 0.01, cost: reproduction/laptop-eta-0.01-cost.md
          - Basin of φ_c, η_n = 0.01: reproduction/basin-eta-0.01.md
          - Basin of φ_c, η_n = 0.1: reproduction/basin-eta-0.1.md
          - Decades campaign: reproduction/decades/summary.md
          - Decades against growth: reproduction/decades/vs-growth.md
          - Finite-size collapse: reproduction/decades/collapse-N.md
          - Mechanics campaign: reproduction/mechanics/summary.md
          - Mechanics against growth: reproduction/mechanics/vs-growth.md
  - Changelog: changelog.md
  - How to cite: cite.md
