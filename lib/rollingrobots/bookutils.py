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

__all__ = ["show", "show_entries", "table", "parameter_table", "compare_printed", "key_numbers",
           "set_symbol_names", "embed_animation", "CHAPTER_TAGS", "show_wrapped",
           "show_entries_wrapped", "show_rows", "COLUMN", "visible_len"]

_SYMBOL_NAMES: dict = {}

#: The text column's width in :func:`visible_len` units, with a margin (688 px at 11-15 px a unit).
COLUMN = 48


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


# Equation numbers.  A display tagged with the paper's number shows exactly that number, e.g.
# "(3.18)"; the book's own displays are numbered "(K.3)" with the chapter's code below, so they
# can never be mistaken for the paper's numbers ((A.15) is Putkaradze & Rogers' appendix; no code
# below is a single A, B or C).  Nothing is numbered by Sphinx (tests/test_page_layout.py).
CHAPTER_TAGS = {
    "ohsawa_kinematics": "K", "ohsawa_geometry": "G", "ohsawa_optimal": "O", "ohsawa_optimal_gait": "OG",
    "pr_overview": "PO", "pr_dynamics": "D", "pr_paths": "P", "pr_disk_control": "DC",
    "pr_disk_maneuver": "DM", "pr_ball_control": "BC", "pr_obstacle_avoidance": "OA",
    "pr_appendix_a": "AA", "pr_obstacle_branches": "OB", "pr_obstacle_sweeps": "OS",
    "fiori_lagrangian": "L",
    "fiori_equations": "E", "fiori_integrators": "I", "fiori_simulations": "S", "fiori_optimal": "M",
    "benchmarks": "BM", "reproducing": "R",
}


def _tag(eq: str | None) -> str:
    return rf"\tag{{{eq.strip('()')}}}" if eq else ""


def show(lhs: str, expr, eq: str | None = None):
    """Display ``lhs = expr`` as LaTeX, numbered ``eq``: the paper's equation number ("3.18")
    or the book's own ("K.3", see :data:`CHAPTER_TAGS`)."""
    from IPython.display import Math, display

    display(Math(rf"{lhs} = {_latex(expr)}{_tag(eq)}"))


def show_entries(lhs: str, matrix, eq: str | None = None, names=None, terms: int | None = None,
                 width: float | None = None):
    """Display a long matrix entry by entry, one line each: ``lhs_i = ...`` (``names`` label the
    rows, e.g. the paper's coordinates); the last line carries the number ``eq``.  With ``terms``
    or ``width``, each entry is wrapped as in :func:`show_wrapped`."""
    from IPython.display import Math, display

    m = sp.Matrix(matrix)
    rows = []
    for k in range(m.rows * m.cols):
        i, j = divmod(k, m.cols)
        name = names[k] if names is not None else (f"{i + 1}" if m.cols == 1 else f"{i + 1}{j + 1}")
        entry = f"{{{lhs}}}_{{{name}}}"
        rows += (_wrapped_rows(entry, m[i, j], terms, width) if terms or width
                 else [rf"{entry} &= {_latex(m[i, j])}"])
    display(Math(r"\begin{aligned}" + r" \\ ".join(rows) + r"\end{aligned}" + _tag(eq)))


def show_rows(rows, eq: str | None = None, terms: int | None = None):
    """Display several results as one aligned display numbered ``eq`` (a result with its named
    sub-expressions, or a wide matrix cut into blocks): ``rows`` holds ``(lhs, expr)`` pairs, an
    ``expr`` given as a string is LaTeX as it stands; with ``terms`` each sum is wrapped as in
    :func:`show_wrapped`."""
    from IPython.display import Math, display

    out = []
    for lhs, expr in rows:
        if isinstance(expr, str):
            out.append(rf"{lhs} &= {expr}")
        else:
            out += _wrapped_rows(lhs, expr, terms) if terms else [rf"{lhs} &= {_latex(expr)}"]
    display(Math(r"\begin{aligned}" + r" \\ ".join(out) + r"\end{aligned}" + _tag(eq)))


def _fmt(x, digits: int) -> str:
    """A value with ``digits`` significant digits; containers abbreviated after 6 entries.

    >>> _fmt([{"a": 1.23456789}, np.array([1e-7, 2.0])], 3)
    '[{a: 1.23}, [1.00e-07, 2]]'
    """
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return f"`{x}`" if isinstance(x, str) else str(x)
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if x == 0 or not np.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}" if 1e-3 <= abs(x) < 1e5 else f"{x:.{digits - 1}e}"
    if isinstance(x, dict):
        return "{" + ", ".join(f"{k}: {_fmt(v, digits)}" for k, v in x.items()) + "}"
    if isinstance(x, np.ndarray):
        a = x.astype(object)
    elif isinstance(x, (list, tuple)):
        a = np.empty(len(x), dtype=object)   # elements as they are (np.asarray would descend)
        a[:] = list(x)
    else:
        return str(x)
    flat = [_fmt(v, digits) for v in a.ravel()[:6]]
    more = f", ... ({a.size} values)" if a.size > 6 else ""
    return "[" + ", ".join(flat) + more + "]"


def _cell(text: str) -> str:
    r"""A table cell: a ``|`` in it (an absolute value, ``\|v\|``) is escaped, or it would end the cell.

    >>> _cell("|x(T) - x(0)|")
    '\\|x(T) - x(0)\\|'
    """
    return text.replace("|", r"\|")


def table(rows, headers, digits: int = 4):
    """Display rows as a Markdown table, numbers with ``digits`` significant digits."""
    from IPython.display import Markdown, display

    lines = ["| " + " | ".join(_cell(h) for h in headers) + " |", "|" + "---|" * len(headers)]
    for r in rows:
        lines.append("| " + " | ".join(_cell(c if isinstance(c, str) else _fmt(c, digits))
                                       for c in r) + " |")
    display(Markdown("\n".join(lines)))


def parameter_table(params: dict, meanings: dict | None = None, digits: int = 6):
    """A parameter set (dict or dataclass) as a table: name, value and, if given, meaning."""
    import dataclasses

    if dataclasses.is_dataclass(params):
        params = dataclasses.asdict(params)
    meanings = meanings or {}
    if meanings:
        table([(f"`{k}`", _fmt(v, digits), meanings.get(k, "")) for k, v in params.items()],
              ["name", "value", "meaning"])
    else:
        table([(f"`{k}`", _fmt(v, digits)) for k, v in params.items()], ["name", "value"])


def _flatten(d: dict, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _flatten(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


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


# the output-metadata key under which the exact key numbers travel (a custom mime type would make
# myst-nb warn "unknown output mime type", and every warning fails the build)
KEY_NUMBERS_MIME = "rollingrobots-key-numbers"


def key_numbers(numbers: dict, digits: int = 4):
    """Show a chapter's key numbers as a formatted table; the exact values travel with the output
    as JSON in the output's metadata (key :data:`KEY_NUMBERS_MIME`), which the chapter tests compare with
    ``tests/expected/<chapter>.json`` (bounds and provenance live there, never in the chapter)."""
    from IPython.display import display

    exact = _jsonable(numbers)
    lines = ["| key | value |", "|---|---|"]
    lines += [f"| `{k}` | {_fmt(v, digits)} |" for k, v in _flatten(exact)]
    display({"text/markdown": "\n".join(lines)}, metadata={KEY_NUMBERS_MIME: exact}, raw=True)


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


# Rendered width of a LaTeX row, in units of about one character (11-13 px in the book's column
# of 688 px, measured with tools/check_html.py): what fits the column is about 52 units.
_FUNCS = {"sin", "cos", "tan", "exp", "log", "ln", "det", "sinh", "cosh", "tanh"}
_ZERO = {"left", "right", "Big", "big", "Bigg", "bigg", "displaystyle", "mathbf", "boldsymbol",
         "mathrm", "mathsf", "mathbb", "mathfrak", "operatorname", "text", "hat", "dot", "ddot",
         "tilde", "bar", "widehat", "limits", "nonumber", "mathcal", "vec"}


def _group(tex: str, k: int):
    """(content, end) of the brace group or the single token at ``tex[k]``."""
    if k < len(tex) and tex[k] == "{":
        depth, j = 1, k + 1
        while j < len(tex) and depth:
            depth += {"{": 1, "}": -1}.get(tex[j], 0)
            j += 1
        return tex[k + 1:j - 1], j
    if k < len(tex) and tex[k] == "\\":
        m = re.match(r"\\[A-Za-z]+|\\.", tex[k:])
        return m.group(0), k + len(m.group(0))
    return tex[k:k + 1], k + 1


def visible_len(tex: str) -> float:
    """The rendered width of one row of LaTeX, roughly in characters: a fraction as wide as its
    wider part, scripts at 0.7, a relation or binary sign with its spacing as 2.

    >>> visible_len(r"x + \\frac{a_{1}}{b}")
    5.2
    """
    n, k = 0.0, 0
    while k < len(tex):
        c = tex[k]
        if c == "\\":
            m = re.match(r"\\([A-Za-z]+)|\\(.)", tex[k:])
            name = m.group(1) or m.group(2)
            k += len(m.group(0))
            if name in ("frac", "tfrac", "dfrac"):
                a, k = _group(tex, k)
                b, k = _group(tex, k)
                n += max(visible_len(a), visible_len(b)) + 0.5
            elif name in ("begin", "end"):
                _, k = _group(tex, k)
            elif name in _ZERO or name == "\\":
                pass
            elif name in _FUNCS:
                n += 2.6
            else:
                n += {"quad": 2, "qquad": 4, ",": 0.3, ";": 0.3, " ": 0.3, "!": 0}.get(name, 1)
        elif c in "_^":
            g, k = _group(tex, k + 1)
            n += 0.7 * visible_len(g)
        elif c in "{} &":
            k += 1
        else:
            n += {"+": 2.0, "-": 2.0, "=": 2.0, "<": 2.0, ">": 2.0, "'": 0.35}.get(c, 1)
            k += 1
    return round(n, 2)


def _sum_terms(expr) -> list:
    args = list(sp.Add.make_args(expr)) if isinstance(expr, sp.Add) else [expr]
    return sorted(args, key=sp.default_sort_key) if len(args) > 1 else args


def _term_lines(term, width: float) -> list[str]:
    """One term of a sum as LaTeX lines: the term itself if it fits ``width``, otherwise its
    widest sum factor opened over several lines, ``c \\Big( t_1 + t_2 \\\\ + t_3 \\Big)``."""
    tex = _latex(term)
    if visible_len(tex) <= width or not isinstance(term, sp.Mul):
        return [tex]
    factors = term.as_ordered_factors()
    sums = [f for f in factors if isinstance(f, sp.Add)]
    if not sums:
        return [tex]
    big = max(sums, key=lambda f: len(_latex(f)))
    rest = sp.Mul(*[f for f in factors if f is not big])
    prefix = "-" if rest == -1 else ("" if rest == 1 else _latex(rest))
    inner = _fill_lines(_sum_terms(big), width - 2, None)
    inner[0] = rf"{prefix} \Big({inner[0]}"
    inner[-1] = rf"{inner[-1]}\Big)"
    return inner


def _join_terms(texts: list[str]) -> str:
    out = texts[0]
    for t in texts[1:]:
        out += f" {t}" if t.lstrip().startswith("-") else f" + {t}"
    return out


def _fill_lines(args: list, width: float, terms: int | None) -> list[str]:
    """The terms of a sum filled into lines of at most ``width`` (and ``terms`` terms)."""
    lines, cur = [], []
    for a in args:
        pieces = _term_lines(a, width)
        if len(pieces) > 1:
            if cur:
                lines.append(_join_terms(cur))
            first = pieces[0]
            if lines and not first.lstrip().startswith("-"):
                first = "+ " + first
            lines += [first] + pieces[1:]
            cur = []
            continue
        t = pieces[0]
        if cur and (visible_len(_join_terms(cur + [t])) > width or (terms and len(cur) >= terms)):
            lines.append(_join_terms(cur))
            cur = []
        cur.append(t)
    if cur:
        lines.append(_join_terms(cur))
    for k in range(1, len(lines)):      # a line continuing a sum shows its sign
        if not lines[k].lstrip().startswith(("-", "+")) and not lines[k - 1].rstrip().endswith("("):
            lines[k] = "+ " + lines[k]
    return lines


def _wrapped_rows(lhs: str, expr, terms: int | None, width: float | None = None) -> list[str]:
    """``lhs &= t_1 + ... `` with at most ``terms`` terms of a sum per line (aligned rows); with
    ``width``, also at most ``width`` (:func:`visible_len`) per line, a term wider than that
    opened at its widest sum factor."""
    expr = sp.sympify(expr)
    if width is None:
        args = list(sp.Add.make_args(expr)) if isinstance(expr, sp.Add) else [expr]
        if len(args) > 1:
            args = sorted(args, key=sp.default_sort_key)
        chunks = [args[k:k + terms] for k in range(0, len(args), terms)]
        rows = []
        for j, chunk in enumerate(chunks):
            body = _latex(sp.Add(*chunk, evaluate=False)) if len(chunk) > 1 else _latex(chunk[0])
            if j == 0:
                rows.append(rf"{lhs} &= {body}")
            else:
                sign = "" if body.lstrip().startswith("-") else "+ "
                rows.append(rf"&\quad {sign}{body}")
        return rows
    # every line starts under the "=" after lhs; a continuation line with "\quad +" (4 units)
    lines = _fill_lines(_sum_terms(expr), width - visible_len(lhs) - 6, terms)
    # "{}" before a leading sign: MathJax spaces it as a binary operator, not a unary one
    return [rf"{lhs} &= {lines[0]}"] + [rf"&\quad {{}}{line}" if line[:1] in ("+", "-") else
                                        rf"&\quad {line}" for line in lines[1:]]


def show_wrapped(lhs: str, expr, eq: str | None = None, terms: int = 4,
                 width: float | None = None):
    """Display a long sum ``lhs = expr`` over several aligned lines, ``terms`` terms per line, so
    that it fits the text column; numbered ``eq`` as :func:`show`.  With ``width`` (e.g.
    :data:`COLUMN`), lines are also cut at that rendered width (:func:`visible_len`)."""
    from IPython.display import Math, display

    rows = _wrapped_rows(lhs, expr, terms, width)
    display(Math(r"\begin{aligned}" + r" \\ ".join(rows) + r"\end{aligned}" + _tag(eq)))


def show_entries_wrapped(lhs: str, matrix, eq: str | None = None, names=None, terms: int = 4,
                         width: float | None = None):
    """:func:`show_entries` with each entry wrapped as in :func:`show_wrapped`."""
    show_entries(lhs, matrix, eq, names, terms=terms, width=width)
