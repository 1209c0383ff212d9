"""Displays that fit the text column: ``bookutils`` wrapping by rendered width, and the breaking of
Appendix A's printed formulas (``ball.appendix_a.display._display``).

Whether a display really fits is decided in the browser (``tools/check_html.py --list-wide-math``
on the built page); these tests check what the breaking must not do: lose or reorder content,
change the old behaviour without ``width``, or leave a row wider than asked for.
"""

from __future__ import annotations

import re
from collections import Counter

import pytest
import sympy as sp

from rollingrobots import bookutils
from rollingrobots.ball.appendix_a import display as A
from rollingrobots.paths import load_json

# layout-only tokens that breaking adds or removes
LAYOUT = {r"\left", r"\right", r"\Big", r"\Bigl", r"\Bigr", r"\biggl", r"\biggr", r"\quad",
          r"\qquad", r"\cdot"}


def tokens(tex: str) -> Counter:
    """The symbols of a formula: commands and letters/digits, without environment names and
    layout commands (a check independent of the breaking code)."""
    tex = re.sub(r"\\(begin|end)\{[^}]*\}", " ", tex)
    return Counter(t for t in re.findall(r"\\[A-Za-z]+|[A-Za-z0-9]", tex) if t not in LAYOUT)


def test_without_width_rows_are_as_before():
    a, b, c = sp.symbols("a b c")
    assert bookutils._wrapped_rows("x", a + b + c, 2) == ["x &= a + b", r"&\quad + c"]


def test_width_bounds_every_row_and_keeps_every_term():
    x = sp.symbols("x0:40")
    expr = sum(x[k] * x[k + 1] for k in range(39))
    rows = bookutils._wrapped_rows("y", expr, None, width=30)
    assert len(rows) > 3
    # each row after its prefix ("y &=" or "&\quad") is at most the width left for it
    for r in rows:
        body = r.split("&=", 1)[-1].replace(r"&\quad", "")
        assert bookutils.visible_len(body) <= 30 - 6 + 2
    assert tokens(" ".join(rows)) == tokens("y " + sp.latex(expr))


def test_a_term_wider_than_a_line_is_opened_at_its_sum():
    x = sp.symbols("x0:30")
    expr = sp.Symbol("m") * sum(x[k] ** 2 for k in range(30)) + sp.Symbol("c")
    rows = bookutils._wrapped_rows("y", expr, None, width=30)
    text = " ".join(rows)
    assert text.count(r"\Big(") == text.count(r"\Big)") == 1 and len(rows) > 3
    assert tokens(text) == tokens("y " + sp.latex(expr))


def test_visible_len_counts_a_fraction_by_its_wider_part():
    assert bookutils.visible_len(r"\frac{a + b}{c}") == bookutils.visible_len("a + b") + 0.5
    assert bookutils.visible_len(r"\left( x \right)") == bookutils.visible_len("( x )")


def printed_blocks():
    printed = load_json("pr_appendix_a_printed.json")
    return [(eq, blocks) for eq, blocks in printed.items() if not eq.startswith("_")]


@pytest.mark.parametrize("eq,blocks", printed_blocks(), ids=[e for e, _ in printed_blocks()])
def test_broken_printed_formula_keeps_its_symbols_in_order(eq, blocks):
    """Breaking rows, opening \\left groups and printing matrices by groups of columns must leave
    the formula's symbols as they were, in the same order (a matrix printed by groups of columns
    reorders its entries, so only the multiset is compared there)."""
    shown = A._display(blocks, tag=eq)
    assert shown.count(r"\tag{") == 1
    shown = shown.replace(rf"\tag{{{eq}}}", "")
    spread = r"\text{columns" in shown
    # the labels of a matrix printed in groups of columns are layout, not formula
    shown = re.sub(r"\\overset\{\\text\{columns [^}]*\}\}", " ", shown)
    src = " ".join(blocks)
    assert tokens(shown) == tokens(src)
    if not spread:        # a matrix spread by columns lists its entries column group by group
        def seq(tex):
            tex = re.sub(r"\\(begin|end)\{[^}]*\}", " ", tex)
            return [t for t in re.findall(r"\\[A-Za-z]+|[A-Za-z0-9]", tex) if t not in LAYOUT]
        assert seq(shown) == seq(src)


def test_rows_are_broken_to_the_width():
    """A long sum of short terms is cut into rows no wider than the column allows."""
    row = " + ".join(f"a_{{{k}}} b_{{{k}}}" for k in range(40))
    pieces = A._break_row(row, 30)
    assert len(pieces) > 3 and all(bookutils.visible_len(p) <= 30 for p in pieces)


def test_continued_lines_start_with_a_binary_sign():
    """A line continuing a sum, in a row or in a broken matrix cell, starts ``{}+``/``{}-`` so that
    MathJax spaces the sign as binary (a bare ``&\\quad +`` renders as a unary plus)."""
    printed = load_json("pr_appendix_a_printed.json")
    shown = "\n".join(A._display(b, tag=eq) for eq, b in printed.items() if not eq.startswith("_"))
    continued = re.findall(r"&\\quad\s*(\S)", shown)
    assert continued                                   # the formulas do get broken
    assert not [c for c in continued if c in "+-"], "a continuation line starts with a bare sign"
