# Docs site: pip install -e ".[docs]" && mkdocs build --strict  (tests/workflow/test_docs.py runs it)
site_name: granular-wsl
site_description: Elastic Wannier-Stark ladders and Bloch oscillations in 1D granular crystals (Shi et al., J. Appl. Phys. 2018), a reproducible pipeline
docs_dir: docs
site_dir: site
exclude_docs: |
  *.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Results: results.md
  - Configuration: configuration.md
  - Paper notes: paper_notes.md
  - Numerics: numerics.md
  - Performance: performance.md
  - Reliability: reliability.md
  - LDV recordings: recordings.md
  - Cluster: cluster.md
  - Architecture: ARCHITECTURE.md
  - API: api.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            show_root_heading: true
            members_order: source
            docstring_style: sphinx
            show_if_no_docstring: false
            filters: ["!^_"]
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
markdown_extensions:
  - attr_list
  - admonition
  - tables
  - md_in_html
  - toc:
      permalink: true
  - pymdownx.superfences
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
