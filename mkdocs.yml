# The manual as a site: `pip install -e ".[docs]"`, then `mkdocs serve`, or
# `mkdocs build --strict -d site` as .ci/run does (tests/test_docs.py builds it too).
site_name: shaderlab
site_description: Render 3D scenes offscreen twice, with GLSL and with a numpy reference rasterizer, and diff them pixel by pixel
docs_dir: docs
strict: true
exclude_docs: |
  /extensions/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      toggle:
        icon: material/weather-night
        name: dark
    - scheme: slate
      toggle:
        icon: material/weather-sunny
        name: light

extra_css:
  - stylesheets/extra.css

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.highlight

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            # shaderlab's subpackages are the repository's folders (package-dir); this
            # extension lets Griffe follow them (see its docstring).
            extensions:
              - docs/extensions/package_dir.py
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2

nav:
  - Home: index.md
  - Course:
      - Transforms and clipping: transforms.md
      - Lines and points: lines.md
      - Triangles and the z-buffer: raster.md
      - Lighting and shading: shading.md
      - Textures and anti-aliasing: textures.md
      - Shadows: shadows.md
      - Local and global illumination: global.md
      - Geometry: geometry.md
      - Curves, surfaces and fractals: curves.md
  - Using it:
      - Offscreen rendering and the G-buffer: rendering.md
      - The pytest plugin: pytest-plugin.md
      - Batch rendering: batch.md
      - Shader lab: lab.md
      - The course in Python: course.md
      - Backends and drivers: backends.md
      - What the reference does: comparison.md
      - Performance: performance.md
      - Limits: limits.md
  - Architecture: ARCHITECTURE.md
  - API reference: api.md
