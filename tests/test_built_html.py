"""The built site loads nothing from outside: no external script, stylesheet, font or image.

Runs on ``book/_build/html``; ``make test`` builds the book before running pytest.
(The browser check, ``make check-html``, additionally blocks and reports any request
that leaves the machine while pages load.)
"""

import re
from pathlib import Path

import pytest

HTML = Path(__file__).resolve().parents[1] / "book" / "_build" / "html"
EXTERNAL = r"(?:https?:)?//"
PATTERNS = [
    re.compile(rf"<script\b[^>]*\bsrc=[\"']{EXTERNAL}[^\"']+", re.I),
    re.compile(rf"<link\b[^>]*\bhref=[\"']{EXTERNAL}[^\"']+[^>]*>", re.I),
    re.compile(rf"<img\b[^>]*\bsrc=[\"']{EXTERNAL}[^\"']+", re.I),
    re.compile(rf"@import\s+(?:url\()?[\"']?{EXTERNAL}", re.I),
    re.compile(rf"url\(\s*[\"']?{EXTERNAL}", re.I),
    re.compile(r"<script\b[^>]*>[^<]*https?://[^<]*</script>", re.I),   # inline scripts naming a URL
]


@pytest.fixture(scope="module")
def built_files():
    if not (HTML / "index.html").is_file():
        pytest.fail(f"{HTML}/index.html not found: build the book first (`make html`; `make test` does it)")
    return [p for p in HTML.rglob("*") if p.suffix in {".html", ".css"} and p.is_file()]


def _offending(text: str) -> list[str]:
    hits = []
    for pat in PATTERNS:
        for m in pat.finditer(text):
            s = m.group(0)
            # <link rel="canonical|next|prev|author"> are navigation, not loaded resources
            if s.lower().startswith("<link") and not re.search(r"rel=[\"'](stylesheet|preload|icon|modulepreload|"
                                                               r"prefetch|preconnect|dns-prefetch)", s, re.I):
                continue
            hits.append(s[:160])
    return hits


def test_patterns_catch_external_resources():
    """The check can fail: each kind of external reference is caught."""
    for bad in ['<script src="https://cdn.example/x.js"></script>',
                '<link rel="stylesheet" href="//fonts.example/css">',
                "@font-face { src: url(https://fonts.example/f.woff2) }",
                '<script>const THEBE_JS_URL = "https://unpkg.com/thebe"</script>']:
        assert _offending(bad), bad
    assert not _offending('<link rel="next" href="https://example.org/next.html">')
    assert not _offending('<script src="_static/mathjax/es5/tex-svg-full.js"></script>')


def test_built_site_loads_nothing_external(built_files):
    assert any(p.name == "index.html" for p in built_files)
    problems = {str(p.relative_to(HTML)): hits for p in built_files if (hits := _offending(p.read_text(errors="replace")))}
    assert not problems, problems


def test_mathjax_is_served_locally(built_files):
    page = (HTML / "chapters" / "ohsawa_kinematics.html").read_text()
    assert re.search(r"<script[^>]*src=\"\.\./_static/mathjax/es5/tex-svg-full\.js", page)
    assert (HTML / "_static" / "mathjax" / "es5" / "tex-svg-full.js").stat().st_size > 1_000_000


def test_every_figure_is_an_image(built_files):
    """A matplotlib Figure that reached the page as its text repr means IPython had no figure formatter."""
    bad = [f.name for f in built_files if f.suffix == ".html" and "&lt;Figure size" in f.read_text(errors="replace")]
    assert not bad, f"figures rendered as text instead of images in: {bad}"
