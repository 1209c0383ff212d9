"""The library's docstrings as reStructuredText for the API appendix (sphinx-autoapi).

The docstrings are written for a reader of the source: ``|p|`` is a norm, ``|x| < 1`` an absolute
value.  In reStructuredText ``|name|`` is a substitution reference, an error when nothing defines
it (and the book builds with ``-W``).  Before autoapi renders a docstring, this extension escapes
every such bar outside literals (````code````, ``:math:`...```) and doctest blocks (``>>>`` and
their outputs, shown verbatim), so the page shows the docstring's text as written.  Idempotent: an
escaped bar is left alone (autoapi and autodoc may both pass a docstring through here).

Two more habits of plain-text docstrings are made valid reStructuredText the same way: a
numpy-style section (``Parameters`` over a row of dashes, as the generated modules write) becomes
a rubric, and a formula's indented continuation line (which reST would read as an unterminated
definition list) joins its paragraph.  Members a module only imports are skipped: each object is
documented once, in the module that defines it (so ``:class:`Function``` has one target).

>>> escape_bars("a = r rho |p| / h")
'a = r rho \\\\|p\\\\| / h'
>>> escape_bars("``x | y`` and :math:`|x|` stay")
'``x | y`` and :math:`|x|` stay'
>>> escape_bars(escape_bars("|z - v|")) == escape_bars("|z - v|")
True
>>> process(["norm |q|:", "", ">>> abs(-1) | 0", "1", "", "after |a|"])
['norm \\\\|q\\\\|:', '', '>>> abs(-1) | 0', '1', '', 'after \\\\|a\\\\|']
>>> process(["Parameters", "----------", "x : float"])
['.. rubric:: Parameters', '', 'x : float']
>>> process(["x(T) = a", "       + b,", "the end."])
['x(T) = a', '+ b,', 'the end.']
>>> process(["* item", "  more", "     formula"])
['* item', '  more', '  formula']
"""

from __future__ import annotations

import re

# literals in which a bar is text: ``...``, :role:`...`, `...`
_LITERAL = re.compile(r"``.+?``|:[\w:-]+:`[^`]*`|`[^`]*`")
_BAR = re.compile(r"(?<!\\)\|")


def escape_bars(line: str) -> str:
    out, pos = [], 0
    for m in _LITERAL.finditer(line):
        out.append(_BAR.sub(r"\\|", line[pos:m.start()]))
        out.append(m.group(0))
        pos = m.end()
    out.append(_BAR.sub(r"\\|", line[pos:]))
    return "".join(out)


_UNDERLINE = re.compile(r"^\s*-{3,}\s*$")
# lines that open reST structure and so keep their indentation: fields, directives, doctests (a
# bullet right under a paragraph line, without a blank line, is no list in reST: it is joined)
_STRUCTURE = re.compile(r"^(:|\.\. |>>>|\.\.\.)")


_BULLET = re.compile(r"^([-*+]|\d+[.)]|#\.) +")


def _text_indent(stripped: str, indent: int) -> float:
    """Where a paragraph's text starts: after a bullet's marker; never joined after a field or directive."""
    if _STRUCTURE.match(stripped):
        return float("inf")
    m = _BULLET.match(stripped)
    return indent + (m.end() if m else 0)


def process(lines: list[str]) -> list[str]:
    """Escape the bars of a docstring's lines, except in doctest blocks and literal blocks (``::``);
    numpy-style section headers to rubrics; a paragraph's over-indented continuation lines joined."""
    out, verbatim, literal_indent, para_indent = [], False, None, None
    for k, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if not stripped:
            verbatim = False
            para_indent = None
            out.append(line)
            continue
        if literal_indent is not None and indent <= literal_indent:
            literal_indent = None
        if stripped.startswith(">>>"):
            verbatim = True
        if verbatim or literal_indent is not None:
            out.append(line)
        elif _UNDERLINE.match(line) and out and out[-1].strip() and para_indent is not None:
            out[-1] = " " * (len(out[-1]) - len(out[-1].lstrip())) + ".. rubric:: " + out[-1].strip()
            out.append("")
            para_indent = None
            continue
        else:
            if para_indent is not None and indent > para_indent and not _STRUCTURE.match(stripped) \
                    and not _STRUCTURE.match(out[-1].lstrip()) and not out[-1].rstrip().endswith(":"):
                line = " " * int(para_indent) + stripped     # a continuation line: same paragraph
                indent = int(para_indent)
            out.append(escape_bars(line))
            if para_indent is None:
                para_indent = _text_indent(stripped, indent)
        if stripped.endswith("::") and not verbatim:
            literal_indent = indent
    return out


def _process_docstring(app, what, name, obj, options, lines):
    lines[:] = process(lines)


def _skip_imported(app, what, name, obj, skip, options):
    """Document an object in its own module only (autoapi marks re-exported names ``imported``)."""
    return True if getattr(obj, "imported", False) else None


def setup(app):
    app.setup_extension("sphinx.ext.autodoc")       # the events below are autodoc's
    app.connect("autodoc-process-docstring", _process_docstring)
    app.connect("autodoc-skip-member", _skip_imported)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
