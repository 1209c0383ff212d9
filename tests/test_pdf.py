"""The PDF edition (``make pdf``; issue 15 section 1): every chapter, resolved references, the
figures, and math typeset as math.

Runs on ``book/_build/latex/book.pdf`` (and the ``book.tex`` / ``book.log`` beside it), which
``make test`` builds before pytest; without them these tests fail and say so.  The text of the
PDF comes from poppler's ``pdftotext``, its images from ``pdfimages -list`` (Debian's
poppler-utils, installed by ``make tex``).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from functools import lru_cache
from pathlib import Path

import nbformat
import pytest
import yaml

BOOK = Path(__file__).resolve().parents[1] / "book"
LATEX = BOOK / "_build" / "latex"
PDF = LATEX / "book.pdf"
EXECUTED = BOOK / "_build" / "jupyter_execute"
# TeX control words that mean a formula reached the page as its source text
RAW_TEX = re.compile(r"\\textbackslash\{\}(frac|begin|end|tag|mathbf|mathrm|boldsymbol|dot|ddot|hat|sqrt|left|right|"
                     r"alpha|omega|Omega|theta|varphi|sum|int|partial|times|cdot)\b")


def _need(path: Path) -> Path:
    if not path.is_file():
        pytest.fail(f"{path} not found: build the PDF first (`make pdf`; `make test` does it)")
    return path


@lru_cache(maxsize=1)
def pdf_text() -> str:
    tool = shutil.which("pdftotext") or pytest.fail("pdftotext not found (poppler-utils; `make tex`)")
    return subprocess.run([tool, "-enc", "UTF-8", str(_need(PDF)), "-"], capture_output=True, text=True,
                          check=True, timeout=120).stdout


def _toc_files() -> list[Path]:
    toc = yaml.safe_load((BOOK / "_toc.yml").read_text())
    names = [toc["root"]]

    def walk(node):
        if isinstance(node, dict):
            names.extend([node["file"]] if "file" in node else [])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(toc.get("parts", []))
    return [BOOK / f"{n}.md" for n in names]


def _title(md: Path) -> str:
    m = re.search(r"^# (.+)$", md.read_text(), re.M)
    assert m, f"{md} has no title"
    return m.group(1)


def _norm(s: str) -> str:
    """Letters and digits only, lower case: what survives line breaks, hyphenation and ligatures."""
    s = s.replace("ﬁ", "fi").replace("ﬂ", "fl").replace("ﬀ", "ff")
    return re.sub(r"[^0-9a-z]", "", s.lower())


def _title_words(title: str) -> str:
    """A title without its math and markup: the words pdftotext can be expected to give back."""
    title = re.sub(r"\$[^$]*\$", " ", title)                   # math is typeset, not text
    title = re.sub(r"\{[\w:-]+\}`([^`<]*)[^`]*`", r"\1", title)  # {role}`text <target>`
    return title.replace("`", "")


def test_title_check_can_fail():
    text = _norm("The Sphero kine-\nmatic model\n")
    assert _norm(_title_words("The Sphero kinematic model")) in text
    assert _norm(_title_words("The $\\mathsf{SO}(3)$ ball")) == "theball"
    assert _norm(_title_words("Curvature and holonomy")) not in text


def test_every_chapter_title_is_in_the_pdf():
    text = _norm(pdf_text())
    missing = [f"{md.relative_to(BOOK)}: {t!r}" for md in _toc_files()
               if _norm(_title_words(t := _title(md))) not in text]
    assert not missing, f"chapters missing from the PDF: {missing}"


def test_no_unresolved_reference():
    text = pdf_text()
    assert "??" not in text, [text[max(0, i - 60):i + 20] for i in [text.find("??")]]
    log = _need(LATEX / "book.log").read_text(errors="replace")
    bad = re.findall(r"LaTeX Warning: (?:Reference|Citation|Hyper reference) .* undefined.*", log)
    assert not bad, bad[:5]


def _figures_in_sources() -> int:
    """Figures the HTML shows: image outputs of the executed chapters and figures/images of the pages."""
    n = 0
    for md in _toc_files():
        executed = EXECUTED / md.relative_to(BOOK).with_suffix(".ipynb")
        if executed.exists():
            nb = nbformat.read(executed, as_version=4)
            n += sum(1 for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                     if "image/png" in o.get("data", {}) or "image/jpeg" in o.get("data", {}))
        n += len(re.findall(r"^[`:]{3,}\{(?:figure|image)\}", md.read_text(), re.M))
    return n


def test_figures_are_embedded():
    tool = shutil.which("pdfimages") or pytest.fail("pdfimages not found (poppler-utils; `make tex`)")
    rows = subprocess.run([tool, "-list", str(_need(PDF))], capture_output=True, text=True, check=True,
                          timeout=120).stdout.splitlines()[2:]
    images = [r for r in rows if r.split()[2:3] == ["image"]]       # not the soft masks (alpha)
    figures = _figures_in_sources()
    assert figures > 10, f"only {figures} figures found in the executed chapters: were they built?"
    assert len(images) >= figures, f"{len(images)} images in the PDF for {figures} figures"


def test_math_is_typeset_not_printed_as_source():
    """Formulas reach LaTeX as math: no TeX command escaped into text (``\\textbackslash{}frac``)
    outside inline code, and at least as many ``\\tag`` as the pages and outputs carry."""
    tex = _need(LATEX / "book.tex").read_text()
    prose = re.sub(r"\\sphinxcode\{\\sphinxupquote\{(?:[^{}]|\{[^{}]*\})*\}\}", "", tex)
    raw = [prose[max(0, m.start() - 80):m.end() + 40] for m in RAW_TEX.finditer(prose)]
    assert not raw, f"{len(raw)} formulas printed as TeX source, e.g. {raw[:3]}"
    want = 0
    for md in _toc_files():
        executed = EXECUTED / md.relative_to(BOOK).with_suffix(".ipynb")
        if executed.exists():
            nb = nbformat.read(executed, as_version=4)
            want += sum(c.source.count("\\tag{") for c in nb.cells if c.cell_type == "markdown")
            want += sum(str(o.get("data", {}).get("text/latex", "")).count("\\tag{")
                        for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
        else:
            want += md.read_text().count("\\tag{")
    assert want > 100 and tex.count("\\tag{") >= want, (tex.count("\\tag{"), want)
    assert not re.search(r"^\$\$|\\\\\[|\\\\begin\{equation", pdf_text(), re.M)


def test_pdf_is_linked_from_the_html():
    index = (BOOK / "_build" / "html" / "index.html")
    if not index.exists():
        pytest.fail(f"{index} not found: build the book first")
    assert 'href="book.pdf"' in index.read_text()
    assert (BOOK / "_build" / "html" / "book.pdf").read_bytes() == PDF.read_bytes()
