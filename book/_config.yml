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

# The PDF edition (`make pdf`: book/_build/latex/book.pdf, linked from the home page).
# XeLaTeX: the pages' Unicode (Greek letters, dashes, arrows in outputs) without inputenc
# declarations; Debian's texlive-xetex and FreeFont (fonts-freefont-otf).
latex:
  latex_engine: xelatex
  # Sphinx's own LaTeX (sphinxmanual); sphinx-jupyterbook-latex's class needs bbm, pgfplots and
  # tikz, which Debian ships only in its largest TeX packages
  use_jupyterbook_latex: false
  latex_documents:
    targetname: book.tex

sphinx:
  extra_extensions:
    - sphinx_proof
    - sphinx_exercise
    # the API reference appendix (api.md, written by tools/api_page.py at every build)
    - autoapi.extension
  local_extensions:
    offline_assets: _ext/
    math_tags: _ext/
    api_docstrings: _ext/
    ref_titles: _ext/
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
    # autoapi reads lib/ statically (astroid; nothing is imported); the page's autoapimodule
    # directives take the objects from it. No pages of its own (they would need toctrees).
    autoapi_dirs: ["../lib/rollingrobots"]
    autoapi_generate_api_docs: false
    autoapi_add_toctree_entry: false
    autoapi_options: [members, undoc-members, show-module-summary]
    # Only one kind of warning is let through, and only this one: autoapi cannot follow an
    # import of names that SymPy creates at run time (rollingrobots.sphero.printed imports the
    # symbols of derivation.py); those names are then left out of the page, nothing else.
    suppress_warnings: ["autoapi.python_import_resolution"]
    # Offline, no intersphinx: annotations naming other libraries' classes (numpy.ndarray,
    # sympy.Matrix, ...) and the standard library's cannot be links; every reference to the
    # book's own library must resolve (-n).
    nitpick_ignore_regex:
      - ["py:.*", "(numpy|np|scipy|sympy|sp|casadi|ca|matplotlib|plt|mpl|tqdm|nbformat|jupytext|dask|distributed|IPython)([.].*)?"]
      - ["py:.*", "(pathlib|collections|typing|dataclasses|functools|argparse|types|os|io)([.].*)?"]
    # the PDF: A4, 10 pt, 2 cm side margins so that an 88-column code line fits the text
    # column (tests/test_page_layout.py checks the .tex), code lines wrapped if one does not
    latex_elements:
      papersize: a4paper
      pointsize: 10pt
      sphinxsetup: "hmargin={2cm,2cm}, vmargin={2.2cm,2.2cm}, verbatimwrapslines=true"
      # no general index (it would need Debian's xindy); the contents and the API appendix
      # (one section per module) are the way in
      printindex: ""
    latex_domain_indices: false
    latex_use_xindy: false
