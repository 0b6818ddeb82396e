site_name: effcomm
site_description: Effective communication for multi-agent RL over noisy channels (Tung et al., JSAC 2021)
docs_dir: docs
site_dir: site
strict: true
nav:
  - Guide:
      - Quick start: guide/index.md
      - Reproduce the paper: guide/reproduce.md
      - Your own channel: guide/channel.md
      - Your own environment: guide/environment.md
      - Your own agent: guide/agent.md
      - Scale out: guide/scale.md
  - API reference: api.md
  - Framework results: framework_results.md
  - Design decisions: design.md
  - Architecture: architecture.md
  - Scale-out backends: scale.md
  - Results: results.md
theme:
  name: mkdocs
markdown_extensions:
  - tables
  - fenced_code
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
