"""Pages that fit and numbers that cannot collide (issue 11 section 2).

- No code line of a chapter, and no text output line of its executed notebook, is wider than
  ``WIDTH`` characters (the text column of the HTML page and of the PDF).
- No output is a bare ``True``/``False`` or a raw ``np.float64(...)`` repr: a formatted result
  belongs there.
- Nothing is numbered by Sphinx (no ``$$ ... $$ (label)``, no ``{math}`` with ``:label:``): every
  number on a page is a ``\\tag``, either the paper's own number or the book's ``(CODE.n)`` with the
  chapter's code from ``rollingrobots.bookutils.CHAPTER_TAGS``.
- Each part's notation page lists exactly the codes its chapters number displays with, each with
  its chapter.

The executed notebooks are the ones the book build leaves in ``book/_build/jupyter_execute``
(``make test`` builds first); without a build those tests fail and say so.
"""

import re
from pathlib import Path

import jupytext
import nbformat
import pytest

from rollingrobots.bookutils import CHAPTER_TAGS

BOOK = Path(__file__).resolve().parents[1] / "book"
EXECUTED = BOOK / "_build" / "jupyter_execute" / "chapters"
CHAPTERS = sorted((BOOK / "chapters").glob("*.md"))
NOTEBOOKS = [p for p in CHAPTERS if p.read_text().startswith("---\njupytext:")]
WIDTH = 88

# the papers' numbering: Ohsawa (1)-(31) with letters, Putkaradze & Rogers (2.1), (A.15), (B.3),
# Fiori (1)-(134)
PAPER_TAG = re.compile(r"^(\d+[a-z]?|\d\.\d+[a-z]?|[AB]\.\d+[a-z]?)$")
TAG = re.compile(r"\\tag\*?\{([^}]*)\}")
# ``:label:`` only inside a math directive: sphinx-proof's and sphinx-exercise's ``:label:`` name a
# theorem or an exercise, not an equation
SPHINX_NUMBERED = [re.compile(r"^\$\$\s*\([\w-]+\)\s*$", re.M),
                   re.compile(r"^[`:]{3,}\s*\{math\}[^\n]*\n(?::[\w-]+:[^\n]*\n)*:label:", re.M)]


def wide_lines(text: str, width: int = WIDTH) -> list[str]:
    return [line for line in text.splitlines() if len(line) > width]


def bad_tags(text: str, chapter: str) -> list[str]:
    code = CHAPTER_TAGS.get(chapter)
    own = re.compile(rf"^{code}\.\d+[a-z]?$") if code else None
    return [t for t in TAG.findall(text) if not (PAPER_TAG.match(t) or (own and own.match(t)))]


def stray_outputs(nb) -> list[str]:
    out = []
    for cell in nb.cells:
        for o in cell.get("outputs", []) if cell.cell_type == "code" else []:
            text = o.get("data", {}).get("text/plain", "") if "data" in o else o.get("text", "")
            text = "".join(text) if isinstance(text, list) else text
            if text.strip() in {"True", "False"} or "np.float64(" in text:
                out.append(text.strip()[:80])
    return out


def text_outputs(nb) -> str:
    lines = []
    for cell in nb.cells:
        for o in cell.get("outputs", []) if cell.cell_type == "code" else []:
            if o.get("output_type") == "stream":
                lines.append(o.get("text", ""))
            elif "text/plain" in o.get("data", {}) and not ({"text/html", "text/markdown", "image/png",
                                                            "text/latex"} & set(o["data"])):
                lines.append(o["data"]["text/plain"])
    return "\n".join(lines)


def test_checkers_can_fail():
    assert wide_lines("x" * (WIDTH + 1)) and not wide_lines("x" * WIDTH)
    assert bad_tags(r"a \tag{7} b \tag{K.3} c \tag{G.1}", "ohsawa_kinematics") == ["G.1"]
    assert bad_tags(r"\tag{A.15} \tag{3.57} \tag{9b} \tag{DC.2}", "pr_disk_control") == []
    assert bad_tags(r"\tag{A.3}", "pr_appendix_a") == []       # the paper's (A.3), not the book's
    assert all(len(c) > 1 or c not in "ABC" for c in CHAPTER_TAGS.values())
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(outputs=[
        nbformat.v4.new_output("execute_result", data={"text/plain": "True"}, execution_count=1)])])
    assert stray_outputs(nb) == ["True"]
    assert any(p.search("$$\nx\n$$ (eq-x)\n") for p in SPHINX_NUMBERED)
    assert any(p.search("```{math}\n:nowrap:\n:label: eq-x\nx\n```\n") for p in SPHINX_NUMBERED)
    assert not any(p.search("```{prf:theorem} T\n:label: thm-x\n```\n") for p in SPHINX_NUMBERED)


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_sources_fit_and_number_only_by_tag(chapter):
    text = chapter.read_text()
    assert not [p.pattern for p in SPHINX_NUMBERED if p.search(text)], \
        f"{chapter.name}: a display numbered by Sphinx; tag it with the paper's or the book's number"
    assert not bad_tags(text, chapter.stem), f"{chapter.name}: tags {bad_tags(text, chapter.stem)}"
    if chapter in NOTEBOOKS:
        code = "\n".join(c.source for c in jupytext.read(chapter).cells if c.cell_type == "code")
        assert not wide_lines(code), f"{chapter.name}: code lines over {WIDTH}: {wide_lines(code)[:3]}"


# A notation page names each of its part's own codes with the chapter that uses it:
# "(K.$n$) in {doc}`ohsawa_kinematics`".
LISTED_CODE = re.compile(r"\(([A-Z]+)\.\$n\$\)\s+in\s+\{doc\}`([a-z_]+)`")
NOTATION_PAGES = {"ohsawa_notation": "ohsawa_", "pr_notation": "pr_", "fiori_notation": "fiori_"}


def own_codes_used(text: str, chapter: str) -> set[str]:
    """The chapter's code if it numbers a display with it: a ``\\tag{CODE.n}`` in the source, or
    the string ``"CODE.n"`` handed to a display helper (``show(..., eq="K.3")``) in a code cell."""
    code = CHAPTER_TAGS.get(chapter)
    if not code:
        return set()
    n = rf"{code}\.\d+[a-z]?"
    used = re.search(rf"\\tag\*?\{{{n}\}}", text) or re.search(rf"[\"']\(?{n}\)?[\"']", text)
    return {code} if used else set()


def listed_codes(text: str) -> dict[str, str]:
    return {code: chapter for code, chapter in LISTED_CODE.findall(text)}


def test_notation_checkers_can_fail():
    assert own_codes_used(r"x \tag{K.3}", "ohsawa_kinematics") == {"K"}
    assert own_codes_used('show("u", u, eq="OG.4")', "ohsawa_optimal_gait") == {"OG"}
    assert own_codes_used(r"see (K.3) and \tag{3}", "ohsawa_kinematics") == set()
    assert own_codes_used(r"\tag{G.1}", "ohsawa_kinematics") == set()
    assert listed_codes("(K.$n$) in {doc}`ohsawa_kinematics`, (FO.$n$) in\n{doc}`fiori_x`") \
        == {"K": "ohsawa_kinematics", "FO": "fiori_x"}


@pytest.mark.parametrize("page", sorted(NOTATION_PAGES))
def test_notation_pages_list_exactly_the_codes_used(page):
    """The codes a notation page lists, each with its chapter, are exactly those its part's
    chapters number displays with."""
    part = NOTATION_PAGES[page]
    used = {code: p.stem for p in CHAPTERS if p.stem.startswith(part) and p.stem != page
            for code in own_codes_used(p.read_text(), p.stem)}
    listed = listed_codes((BOOK / "chapters" / f"{page}.md").read_text())
    assert used, f"{page}: no chapter of its part numbers a display (the scan is broken)"
    assert listed == used, (f"{page}: lists {sorted(listed.items())}, the chapters use "
                            f"{sorted(used.items())}")


@pytest.mark.parametrize("chapter", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_outputs_fit(chapter):
    executed = EXECUTED / f"{chapter.stem}.ipynb"
    if not executed.exists():
        pytest.fail(f"{executed} not found: build the book first (`make html`; `make test` does it)")
    nb = nbformat.read(executed, as_version=4)
    assert not stray_outputs(nb), f"{chapter.name}: stray outputs {stray_outputs(nb)[:3]}"
    wide = wide_lines(text_outputs(nb))
    assert not wide, f"{chapter.name}: {len(wide)} output lines over {WIDTH}: {wide[:2]}"
    tags = "\n".join(str(o.get("data", {}).get("text/latex", "")) for c in nb.cells if c.cell_type == "code"
                     for o in c.get("outputs", []))
    assert not bad_tags(tags, chapter.stem), f"{chapter.name}: output tags {bad_tags(tags, chapter.stem)}"


# --- the PDF (issue 15 section 5): code and outputs as LaTeX typesets them -------------------
LATEX_TEX = BOOK / "_build" / "latex" / "book.tex"
_PYG_ESCAPES = {"bs": "\\", "ob": "{", "cb": "}", "us": "_", "sq": "'", "dq": '"', "hy": "-", "lt": "<",
                "gt": ">", "am": "&", "pc": "%", "dl": "$", "ca": "^", "ti": "~", "sh": "#", "at": "@",
                "lb": "[", "rb": "]", "lp": "(", "rp": ")", "cn": ":", "sc": ";", "ob{}": "{"}


def verbatim_lines(tex: str) -> list[str]:
    """The visible text of every line of the code and output blocks of Sphinx's LaTeX.

    >>> verbatim_lines(r"\\begin{sphinxVerbatim}[x]\\PYG{n}{x}\\PYG{o}{=}\\PYG{l+m+mi}{1}\\PYGZsh{}\\PYGZob{}\\end{sphinxVerbatim}")
    ['x=1#{']
    """
    out = []
    for block in re.findall(r"\\begin\{sphinxVerbatim\}(?:\[[^\]]*\])?(.*?)\\end\{sphinxVerbatim\}", tex, re.S):
        block = re.sub(r"\\PYGZ(\w\w)\{\}", lambda m: "\0" + m.group(1) + "\0", block)
        block = re.sub(r"\\PYG\{[^{}]*\}\{", "", block).replace("{", "").replace("}", "")
        block = re.sub(r"\0(\w\w)\0", lambda m: _PYG_ESCAPES.get(m.group(1), "?"), block)
        block = block.replace("\\sphinxhyphen", "-")
        out += block.strip("\n").split("\n")
    return out


LIB = Path(__file__).resolve().parents[1] / "lib" / "rollingrobots"
DOCTEST_LINE = re.compile(r"^\s*((?:>>>|\.\.\.)(?: .*)?)$")
DOCTEST_FLAGS = re.compile(r"\s*# doctest:.*$")


def wide_doctest_lines(text: str, width: int = WIDTH) -> list[str]:
    """The docstring example lines (``>>>`` and ``...``, indentation removed, doctest flags dropped
    as Sphinx's trim_doctest_flags drops them) wider than ``width``."""
    out = []
    for line in text.splitlines():
        m = DOCTEST_LINE.match(line)
        if m and len(DOCTEST_FLAGS.sub("", m.group(1))) > width:
            out.append(m.group(1))
    return out


def test_doctest_width_check_can_fail():
    assert wide_doctest_lines("    >>> " + "x" * 90) == [">>> " + "x" * 90]
    assert wide_doctest_lines("    >>> f(1)  # doctest: +ELLIPSIS" + " " * 80) == []


def test_library_docstring_examples_fit():
    """The library's docstring examples reach the PDF's API appendix; checked here at the source, so a
    wide one fails the unit suite without a PDF build (test_pdf_code_and_outputs_fit checks the PDF)."""
    files = sorted(LIB.rglob("*.py"))
    assert len(files) > 50, f"only {len(files)} library files found under {LIB}"
    wide = {f"{p.relative_to(LIB)}": w for p in files if (w := wide_doctest_lines(p.read_text()))}
    assert not wide, f"docstring example lines over {WIDTH} columns: {wide}"


def test_pdf_width_check_can_fail():
    """The PDF check below sees a Pygments-escaped line one column too wide, and not one that fits."""
    wide = "\\PYG{n}{x}" + "\\PYGZus{}" * (WIDTH - 1)
    tex = f"\\begin{{sphinxVerbatim}}[a]{wide}\n\\PYG{{n}}{{y}}\\end{{sphinxVerbatim}}"
    assert [len(line) for line in verbatim_lines(tex)] == [WIDTH, 1]
    assert [len(line) for line in verbatim_lines(tex.replace("{x}", "{xx}"))] == [WIDTH + 1, 1]


def test_pdf_code_and_outputs_fit():
    """Every code or output line in the PDF (chapters, API docstrings' examples, the Markdown
    pages' code blocks: all that reaches book.tex) is at most WIDTH characters; the LaTeX layout
    (_config.yml: A4, 2 cm margins, 10 pt) fits WIDTH columns of the code font."""
    if not LATEX_TEX.exists():
        pytest.fail(f"{LATEX_TEX} not found: build the PDF first (`make pdf`; `make test` does it)")
    lines = verbatim_lines(LATEX_TEX.read_text())
    assert len(lines) > 500, f"only {len(lines)} code lines found in {LATEX_TEX.name}"
    wide = [line for line in lines if len(line) > WIDTH]
    assert not wide, f"{len(wide)} code/output lines in the PDF over {WIDTH} columns: {wide[:3]}"
