"""A reference to a section whose title holds math shows that math typeset, not as TeX source.

``{ref}`label``` without an explicit text takes the section's title as plain text
(``clean_astext``): a title ``The wheel constraints $Y\\boldsymbol\\omega = \\mathbf b$`` becomes
the link text ``The wheel constraints Y\\boldsymbol\\omega = \\mathbf b``, raw TeX on the HTML
page and in the PDF.  After the references are resolved, this extension gives such a link the
title's own nodes (its math included), for every builder.  ``tests/test_pdf.py`` fails on raw
TeX in the PDF.

The title's nodes are copied with docutils' own ``Node.deepcopy`` (the node and its children),
never ``copy.deepcopy``, which follows each node's ``parent`` and so copies the title's whole
document, outputs included, once per link: that made the LaTeX build (one doctree for the whole
book) grow by gigabytes and run for tens of minutes, and the HTML pages with many such links
slow (:func:`_copy_of_title_nodes` below is checked by ``tests/test_page_layout.py``).
"""

from __future__ import annotations

from docutils import nodes


def _titles_with_math(app) -> dict[str, list]:
    """Plain title text -> the title's children, for the labelled sections whose title has math."""
    cache = getattr(app.env, "_ref_titles_cache", None)
    if cache is not None:
        return cache
    out: dict[str, list] = {}
    trees: dict[str, nodes.document] = {}
    for _name, (docname, labelid, sectname) in app.env.get_domain("std").labels.items():
        if "\\" not in (sectname or "") or not docname:
            continue
        try:
            tree = trees.setdefault(docname, app.env.get_doctree(docname))
        except (FileNotFoundError, OSError):
            continue
        for node in tree.findall(nodes.Element):
            if labelid in node.get("ids", []):
                title = node.next_node(nodes.title) if isinstance(node, nodes.section) else None
                if title is not None and any(isinstance(c, nodes.math) for c in title.findall(nodes.math)):
                    out[sectname] = _copy_of_title_nodes(title)
                break
    app.env._ref_titles_cache = out
    return out


def _copy_of_title_nodes(title) -> list:
    """Copies of a title's children, detached from its document (no parent)."""
    return [child.deepcopy() for child in title.children]


def _fix(app, doctree, docname):
    titles = _titles_with_math(app)
    if not titles:
        return
    for inline in list(doctree.findall(nodes.inline)):
        if "std-ref" not in inline.get("classes", []) or len(inline.children) != 1:
            continue
        text = inline.astext()
        if text in titles and isinstance(inline.children[0], nodes.Text):
            inline.children = []
            for child in titles[text]:
                inline += child.deepcopy()


def _reset(app, env, *args):
    env._ref_titles_cache = None


def setup(app):
    app.connect("env-updated", _reset)
    app.connect("doctree-resolved", _fix)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
