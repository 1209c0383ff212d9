"""The chapters' display helpers (rollingrobots.bookutils): what a reader sees of them."""

import IPython.display
import sympy as sp
from markdown_it import MarkdownIt

from rollingrobots import bookutils


def _captured(monkeypatch, fn, *args, **kw):
    shown = []
    monkeypatch.setattr(IPython.display, "display", lambda *objs, **_: shown.extend(objs))
    fn(*args, **kw)
    return shown


def test_show_rows_is_one_aligned_display_with_one_tag(monkeypatch):
    x, P = sp.symbols("x P")
    (math,) = _captured(monkeypatch, bookutils.show_rows, [("f", x**2 + P), ("P", "x + 1")], "G.7")
    tex = math.data
    assert tex.startswith(r"\begin{aligned}") and tex.count(r"\tag{G.7}") == 1
    assert tex.count(r" \\ ") == 1 and "P &= x + 1" in tex


def test_show_rows_wraps_long_sums(monkeypatch):
    xs = sp.symbols("x1:9")
    (math,) = _captured(monkeypatch, bookutils.show_rows, [("s", sum(xs))], None, terms=3)
    assert math.data.count(r"\\") == 2              # 8 terms, 3 a row: three rows


def test_table_cells_with_a_bar_stay_one_cell(monkeypatch):
    """A '|' in a cell (an absolute value) ended the cell and shifted the row (seen on the
    Ohsawa pages); it is escaped, and the Markdown parser the book uses keeps the row whole."""
    (md,) = _captured(monkeypatch, bookutils.table, [("|x(T) - x(0)|", 1.5)], ["quantity", "value"])
    html = MarkdownIt("commonmark").enable("table").render(md.data)
    assert html.count("<td>") == 2 and "<td>|x(T) - x(0)|</td>" in html
