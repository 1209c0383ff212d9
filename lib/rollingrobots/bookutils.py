"""Small display helpers for the chapters (rendered SymPy next to the paper's equation numbers).

Importing this module in a notebook also makes a bare :class:`matplotlib.figure.Figure` (what the
library's figure functions return; they never touch pyplot) display as a PNG image: IPython only
registers its figure formatter when pyplot is imported, and without it a figure renders as the text
``<Figure size ... with n Axes>`` (tests/test_built_html.py fails the build on that text).
"""

from __future__ import annotations

import json
import re

import numpy as np
import sympy as sp

__all__ = ["show", "compare_printed", "key_numbers", "set_symbol_names", "embed_animation"]

_SYMBOL_NAMES: dict = {}


def _register_figure_display():
    """Display matplotlib Figures as PNG in the running IPython shell (no-op outside IPython)."""
    try:
        from IPython import get_ipython
        from IPython.core.pylabtools import select_figure_formats
    except ImportError:
        return
    shell = get_ipython()
    if shell is not None:
        select_figure_formats(shell, {"png"}, bbox_inches="tight")


_register_figure_display()


def set_symbol_names(names: dict):
    """LaTeX names for symbols in every later :func:`show` (e.g. ``dphi1`` as a dotted varphi)."""
    _SYMBOL_NAMES.update(names)


def _latex(expr) -> str:
    return sp.latex(expr, symbol_names=_SYMBOL_NAMES)


def show(lhs: str, expr, eq: str | None = None):
    """Display ``lhs = expr`` as LaTeX, tagged with the paper's equation number ``eq``."""
    from IPython.display import Math, display

    tag = rf"\qquad\text{{[{eq}]}}" if eq else ""
    display(Math(rf"{lhs} = {_latex(expr)}{tag}"))


def compare_printed(rows):
    """Table of (equation, derived, printed) rows: does derived - printed simplify to zero?

    Only small expressions go through ``simplify`` here (single equations of Sec. 2-3).
    """
    from IPython.display import Markdown, display

    lines = ["| equation | derived - printed | agrees |", "|---|---|---|"]
    ok_all = True
    for eq, derived, printed in rows:
        diff = sp.simplify(sp.Matrix(derived) - sp.Matrix(printed)) if isinstance(derived, sp.MatrixBase) \
            else sp.simplify(derived - printed)
        ok = (diff == sp.zeros(*diff.shape)) if isinstance(diff, sp.MatrixBase) else diff == 0
        ok_all &= bool(ok)
        lines.append(f"| {eq} | ${_latex(diff)}$ | {'yes' if ok else '**no**'} |")
    display(Markdown("\n".join(lines)))
    return ok_all


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return x


def key_numbers(numbers: dict):
    """Print a chapter's key numbers as JSON (the chapter tests compare this output with stored values)."""
    print(json.dumps(_jsonable(numbers), indent=1, sort_keys=True))


# matplotlib's ``to_jshtml`` links Font Awesome 4 from a CDN for its player buttons; the book's
# theme already serves Font Awesome 6 (which keeps the 4.x class names) from the built site, so
# the link is dropped to keep the site fully offline.
_CDN_LINK = re.compile(r"<link\b[^>]*href=[\"']https?://[^\"']*font-awesome[^\"']*[\"'][^>]*>\s*", re.I)


def embed_animation(anim):
    """An animation as self-contained HTML (frames as data URIs, no external stylesheet).

    >>> import matplotlib; matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> from matplotlib.animation import FuncAnimation
    >>> fig, ax = plt.subplots(); line, = ax.plot([0, 1], [0, 1])
    >>> html = embed_animation(FuncAnimation(fig, lambda i: (line,), frames=2)).data
    >>> "font-awesome" in html, "<img" in html
    (False, True)
    """
    from IPython.display import HTML

    html = anim.to_jshtml()
    import matplotlib.pyplot as plt

    plt.close(anim._fig)
    return HTML(_CDN_LINK.sub("", html))


def show_settings(name: str, width: int = 96):
    """Print a data file's ``_about`` text (wrapped) and its settings, one per line."""
    import textwrap

    from rollingrobots.paths import load_json

    raw = load_json(name)
    about = raw.pop("_about", "")
    print(textwrap.fill(about, width))
    print()
    for k, v in raw.items():
        print(textwrap.fill(f"{k} = {json.dumps(v)}", width, subsequent_indent="    "))
