"""Displayed equations numbered with ``\\tag`` that contain ``\\\\`` (matrices, aligned rows).

Sphinx's MathJax writer wraps any display containing ``\\\\`` in ``\\begin{split}...\\end{split}``,
and MathJax refuses a ``\\tag`` inside ``split`` ("\\tag not allowed in split environment"): the
page would show the raw TeX in an error box.  The book numbers every display by ``\\tag`` (the
paper's numbers, or the book's (CODE.n); see CONTRIBUTING.md), so for such a display this
extension does the wrapping itself and puts the tag after it:
``\\begin{split}BODY\\end{split}\\tag{N}``, passed to MathJax unchanged (``nowrap``, with the
display delimiters added here).
``make check-html`` fails on any MathJax error left on a page.
"""

from __future__ import annotations

import re

from docutils import nodes

TAG = re.compile(r"\\tag\*?\{[^{}]*\}")


def move_tag_out_of_split(tex: str) -> str | None:
    """The display with its single tag moved after the split wrapping, or None if not needed.

    >>> move_tag_out_of_split(r"x = \\begin{matrix}a\\\\b\\end{matrix}\\tag{K.1}")
    '\\\\begin{split}x = \\\\begin{matrix}a\\\\\\\\b\\\\end{matrix}\\\\end{split}\\\\tag{K.1}'
    >>> move_tag_out_of_split(r"x = 1 \\tag{3}") is None     # no \\\\: Sphinx does not wrap it
    True
    """
    tags = TAG.findall(tex)
    if len(tags) != 1 or r"\\" not in tex or "\n\n" in tex.strip():
        return None
    body = TAG.sub("", tex).strip()
    return rf"\begin{{split}}{body}\end{{split}}{tags[0]}"


def latex_display(tex: str) -> str | None:
    r"""The display for LaTeX with its single tag after the ``split`` that Sphinx's LaTeX writer
    puts around every display, or None if it has no single tag.

    >>> print(latex_display(r"x = 1 \tag{3}"))
    \begin{equation*}\begin{split}x = 1\end{split}\tag{3}\end{equation*}
    >>> latex_display(r"x = 1") is None
    True
    """
    tags = TAG.findall(tex)
    if len(tags) != 1 or "\n\n" in tex.strip():
        return None
    body = TAG.sub("", tex).strip()
    return rf"\begin{{equation*}}\begin{{split}}{body}\end{{split}}{tags[0]}\end{{equation*}}"


def _fix(app, doctree, docname):
    latex = app.builder.format == "latex"
    for node in doctree.findall(nodes.math_block):
        if node.get("nowrap"):
            continue
        if latex:
            # Sphinx's LaTeX writer wraps every display in split, where amsmath refuses \tag
            new = latex_display(node.astext())
            if new is not None:
                node.children = [nodes.Text(new)]
                node["nowrap"] = True
            continue
        new = move_tag_out_of_split(node.astext())
        if new is not None:
            # with nowrap Sphinx writes the text as it is, without the display delimiters
            opening, closing = app.config.mathjax_display
            node.children = [nodes.Text(opening + new + closing)]
            node["nowrap"] = True


def setup(app):
    app.connect("doctree-resolved", _fix)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
