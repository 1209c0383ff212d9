"""book/_ext/ref_titles.py: a {ref} to a section whose title holds math gets the title's nodes.

The extension runs inside the Sphinx build (tests/test_pdf.py and the built HTML check its effect
on the real book); here it runs on a small docutils document with a stand-in for Sphinx's ``app``,
to check what the build cannot show: that the link gets copies of the title's nodes *only*, not of
the document they come from. (The last CI run's PDF step was killed: ``copy.deepcopy`` of a title
node followed its parent up to the whole chapter, with its notebook outputs, for every link.)
"""

from __future__ import annotations

import importlib.util
import tracemalloc
from pathlib import Path
from types import SimpleNamespace

from docutils import nodes
from docutils.frontend import get_default_settings
from docutils.parsers.rst import Parser
from docutils.utils import new_document

EXT = Path(__file__).resolve().parents[1] / "book" / "_ext" / "ref_titles.py"


def _ext():
    spec = importlib.util.spec_from_file_location("ref_titles", EXT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _source_document(payload_paragraphs: int) -> nodes.document:
    """A document with one labelled section titled 'The constraint $Y\\omega = b$' and a big body."""
    doc = new_document("source", get_default_settings(Parser))
    section = nodes.section(ids=["sec-constraint"])
    title = nodes.title("", "The constraint ")
    title += nodes.math("Y\\omega = b", "Y\\omega = b")
    section += title
    for k in range(payload_paragraphs):
        section += nodes.paragraph("", "x" * 200 + str(k))
    doc += section
    return doc


def _app(source: nodes.document):
    sectname = "The constraint Y\\omega = b"
    labels = {"sec-constraint": ("source", "sec-constraint", sectname)}
    env = SimpleNamespace(get_domain=lambda name: SimpleNamespace(labels=labels),
                          get_doctree=lambda docname: source, _ref_titles_cache=None)
    return SimpleNamespace(env=env), sectname


def _linking_document(sectname: str, links: int) -> nodes.document:
    doc = new_document("linking", get_default_settings(Parser))
    para = nodes.paragraph()
    for _ in range(links):
        para += nodes.inline("", sectname, classes=["std", "std-ref"])
    doc += para
    return doc


def test_a_link_gets_the_titles_math():
    ext = _ext()
    app, sectname = _app(_source_document(3))
    doc = _linking_document(sectname, 2)
    ext._fix(app, doc, "linking")
    for inline in doc.findall(nodes.inline):
        maths = list(inline.findall(nodes.math))
        assert [m.astext() for m in maths] == ["Y\\omega = b"]
        assert inline.astext() == "The constraint Y\\omega = b"
        # the copies hang under the link, not under the source's title
        assert all(m.parent is inline for m in maths)


def test_a_link_copies_the_title_only_not_its_document():
    """Memory allocated by resolving 20 links is far below one copy of the source (~2.4 MB)."""
    ext = _ext()
    source = _source_document(10_000)
    app, sectname = _app(source)
    doc = _linking_document(sectname, 20)
    tracemalloc.start()
    ext._fix(app, doc, "linking")
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert sum(1 for _ in doc.findall(nodes.math)) == 20  # the links were resolved
    assert peak < 500_000, f"resolving 20 links allocated {peak} bytes at peak"


def test_copy_of_title_nodes_holds_no_parent():
    """The helper that copies a title's nodes returns parentless copies of its children
    (``copy.deepcopy`` follows ``parent``: the check below shows it would copy the page)."""
    import copy

    ext = _ext()
    page = nodes.section()
    page += nodes.paragraph(text="a long page " * 10_000)
    title = nodes.title()
    title += [nodes.Text("The wheel constraints "), nodes.math(text=r"Y\omega = b")]
    page += title
    copies = ext._copy_of_title_nodes(title)
    assert [c.astext() for c in copies] == ["The wheel constraints ", r"Y\omega = b"]
    assert all(c.parent is None for c in copies)
    assert copy.deepcopy(title.children[1]).parent is not None     # what the check guards against
