# Jupyter Book 1.x configuration (pinned in environment.lock).
title: "Spherical rolling robots: a reproducible companion"
author: The rolling-robots book team
copyright: "2026"
logo: ""
only_build_toc_files: true

execute:
  # jupyter-cache: a rebuild re-executes only chapters whose code changed
  execute_notebooks: cache
  timeout: 900
  allow_errors: false

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution
  myst_dmath_double_inline: true

bibtex_bibfiles:
  - references.bib

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_download_button: true
  use_multitoc_numbering: true
  home_page_in_navbar: true

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""

latex:
  latex_documents:
    targetname: book.tex

sphinx:
  extra_extensions:
    - sphinx_proof
    - sphinx_exercise
  local_extensions:
    offline_assets: _ext/
    math_tags: _ext/
  config:
    # a failing cell fails the build (together with -W)
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    nb_merge_streams: true
    # text/markdown outputs (tables of derived vs printed) are parsed as MyST
    nb_render_markdown_format: myst
    numfig: true
    math_numfig: true
    math_eqref_format: "({number})"
    bibtex_reference_style: author_year
    # nothing from the network: no intersphinx inventories
    intersphinx_mapping: {}
    html_theme_options:
      use_download_button: true
      navigation_with_keys: false
    # an explicit colour mode: without it pydata-sphinx-theme logs a console error on first load
    html_context:
      default_mode: light
    suppress_warnings: []
