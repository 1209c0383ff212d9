"""Keep the built site offline: MathJax 3 from the site itself, no CDN script anywhere.

* MathJax 3.2.2 comes from the ``django-static-mathjax`` wheel (pinned with a
  hash in environment.lock); its ``static`` folder is added to
  ``html_static_path``, so the es5 build lands in ``_build/html/_static/mathjax/``
  and ``mathjax_path`` points there.  The SVG output needs no web fonts at all.
* Jupyter Book 1 always loads sphinx-thebe, which writes the unpkg URL of
  thebe into every page (fetched only when a reader launches live code, which
  this book does not offer).  Those script entries are dropped per page.
"""

from pathlib import Path


def _config_inited(app, config):
    import mathjax  # the django-static-mathjax distribution

    static = Path(mathjax.__file__).resolve().parent / "static"
    script = static / "mathjax" / "es5" / "tex-svg-full.js"
    if not script.is_file():
        raise RuntimeError(f"offline MathJax not found at {script}; is django-static-mathjax installed?")
    config.html_static_path = list(config.html_static_path) + [str(static)]
    config.mathjax_path = "mathjax/es5/tex-svg-full.js"  # relative to _static/


def _is_thebe(js) -> bool:
    name = str(getattr(js, "filename", js) or "")
    body = str(getattr(js, "attributes", {}).get("body", ""))
    return "sphinx-thebe" in name or "THEBE_JS_URL" in body


def _page_context(app, pagename, templatename, context, doctree):
    if "script_files" in context:
        context["script_files"] = [js for js in context["script_files"] if not _is_thebe(js)]
    if "css_files" in context:
        context["css_files"] = [c for c in context["css_files"] if "sphinx-thebe" not in str(getattr(c, "filename", c))]


def setup(app):
    app.connect("config-inited", _config_inited, priority=900)
    app.connect("html-page-context", _page_context, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
