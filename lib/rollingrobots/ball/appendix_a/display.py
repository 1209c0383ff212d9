"""The chapter's side-by-side display of Putkaradze & Rogers' Appendix A: each audited formula as
the text extraction prints it, its error against its reference and, where the audit finds it
wrong, the derived form (``side_by_side_markdown``).

The printed LaTeX is ``data/pr_appendix_a_printed.json``, the derived forms
:data:`rollingrobots.ball.appendix_a.table.DERIVED_LATEX`.  The rest of this module is layout
only: a row too wide for the text column is broken before a top-level relation or + / - sign, a
``\\left...\\right`` group wider than a line is opened, and a matrix too wide is printed by
groups of its columns; no symbol is added, dropped or reordered (``tests/test_display_width.py``).
``error_figure`` draws the audit's errors against the status threshold.
"""

from __future__ import annotations

import re

from rollingrobots.ball.appendix_a.table import DERIVED_LATEX

__all__ = ["side_by_side_markdown", "error_figure", "ERROR_FLOOR"]


def _break_latex(line: str, width: int = 60) -> list[str]:
    """Split a long LaTeX line at top-level + and - signs (outside braces, environments and \\left...\\right),
    so that each piece is at most about ``width`` characters of source."""
    pieces, depth, start, k = [], 0, 0, 0
    while k < len(line):
        if line.startswith(r"\left", k) and not line.startswith(r"\leftarrow", k):
            depth += 1
            k += 5
            continue
        if line.startswith(r"\right", k) and not line.startswith(r"\rightarrow", k):
            depth -= 1
            k += 6
            continue
        if line.startswith(r"\begin{", k) or line.startswith(r"\end{", k):
            depth += 1 if line[k + 1] == "b" else -1          # no break inside a matrix
        ch = line[k]
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch in "+-" and depth == 0 and k - start > width and line[k - 1] == " ":
            pieces.append(line[start:k].rstrip())
            start = k
        k += 1
    pieces.append(line[start:].strip())
    return [p for p in pieces if p]


def _top_level_cuts(row):
    """Top-level break candidates of one row: positions before a relation (=, \\equiv) or a binary
    + / - sign, outside braces, environments and \\left...\\right groups; and the \\left groups at top level."""
    cands, groups, depth, k, stack = [], [], 0, 0, []
    prev = ""
    while k < len(row):
        if re.match(r"\\left(?![a-z])", row[k:]):
            if depth == 0:
                stack.append(k)
            depth += 1; k += 5; continue
        if re.match(r"\\right(?![a-z])", row[k:]):
            depth -= 1; k += 6
            md = re.match(r"\s*(\\\}|\\[a-z]+|\\\||.)", row[k:])
            k += len(md.group(0)) if md else 0
            if depth == 0 and stack:
                groups.append((stack.pop(), k))
            continue
        m = re.match(r"\\(begin|end)\{[^}]*\}", row[k:])
        if m:
            depth += 1 if m.group(1) == "begin" else -1; k += len(m.group(0)); continue
        if row.startswith(r"\equiv", k) and depth == 0:
            cands.append(k); k += 6; prev = "="; continue
        m = re.match(r"\\[A-Za-z]+", row[k:])
        if m:
            k += len(m.group(0)); prev = "a"; continue
        ch = row[k]
        if ch == "\\" and k + 1 < len(row):
            k += 2; prev = "a"; continue
        if ch in "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif depth == 0 and ch == "=":
            cands.append(k)
        elif depth == 0 and ch in "+-" and prev not in ("", "=", "(", "[", "&", "{", "op"):
            cands.append(k)
        if not ch.isspace():
            prev = "op" if ch in "+-=" else ("(" if ch in "([" else ("&" if ch == "&" else "a"))
        k += 1
    return cands, groups


def _break_row(row, width):
    """A row of LaTeX as lines of at most ``width`` (visible_len), broken before top-level relations
    and binary signs; a \\left...\\right group wider than a line is opened so its inside can break."""
    from rollingrobots.bookutils import visible_len

    for _ in range(8):
        cands, groups = _top_level_cuts(row)
        cuts = [0] + cands + [len(row)]
        segs = [row[a:b] for a, b in zip(cuts, cuts[1:])]
        wide = [s for s in segs if _vlen(s) > width]
        if not wide or not groups:
            break
        # open the widest top-level \left group lying in a too-wide segment
        best = max(groups, key=lambda g: visible_len(row[g[0]:g[1]]))
        if visible_len(row[best[0]:best[1]]) <= width * 0.6:
            break
        s, e = best
        row = row[:s] + _opened(row[s:e]) + row[e:]
    cands, _ = _top_level_cuts(row)
    cuts = [0] + cands + [len(row)]
    segs = [row[a:b].strip() for a, b in zip(cuts, cuts[1:])]
    lines, cur = [], ""
    for sgm in segs:
        if not sgm:
            continue
        if cur and _vlen(cur + " " + sgm) > width:
            lines.append(cur); cur = sgm
        else:
            cur = (cur + " " + sgm).strip()
    if cur:
        lines.append(cur)
    for _ in range(4):          # a line still too wide because of a matrix
        new = [piece for ln in lines
               for piece in (_wide_matrix_lines(ln, width) if _vlen(ln) > width else [ln])]
        if new == lines:
            break
        lines = new
    return lines


def _split_top(tex: str, sep: str) -> list[str]:
    """``tex`` split at ``sep`` (``\\\\`` or ``&``) outside braces and environments."""
    parts, depth, start, k = [], 0, 0, 0
    while k < len(tex):
        m = re.match(r"\\(begin|end)\{[^}]*\}", tex[k:])
        if m:
            depth += 1 if m.group(1) == "begin" else -1
            k += len(m.group(0))
            continue
        if depth == 0 and tex.startswith(sep, k):
            parts.append(tex[start:k])
            k += len(sep)
            start = k
            continue
        if tex[k] == "\\":
            k += 2
            continue
        depth += {"{": 1, "}": -1}.get(tex[k], 0)
        k += 1
    parts.append(tex[start:])
    return parts


def _matrices(tex: str) -> list[tuple[int, int, str, str]]:
    """The outermost matrix environments of ``tex``: (start, end, name, body)."""
    out, k = [], 0
    while True:
        m = re.compile(r"\\begin\{([bpvB]?matrix)\}").search(tex, k)
        if not m:
            return out
        depth, j = 0, m.start()
        while j < len(tex):
            mm = re.match(r"\\(begin|end)\{[^}]*\}", tex[j:])
            if mm:
                depth += 1 if mm.group(1) == "begin" else -1
                j += len(mm.group(0))
                if depth == 0:
                    break
                continue
            j += 1
        body = tex[m.end():j - len(rf"\end{{{m.group(1)}}}")]
        out.append((m.start(), j, m.group(1), body))
        k = j


def _vlen(tex: str) -> float:
    """``bookutils.visible_len`` with a matrix as wide as its widest row of cells."""
    from rollingrobots.bookutils import visible_len

    mats = _matrices(tex)
    if not mats:
        return visible_len(tex)
    n, k = 0.0, 0
    for s, e, _, body in mats:
        n += visible_len(tex[k:s])
        rows = [_split_top(r, "&") for r in _split_top(body, "\\\\") if r.strip()]
        ncol = max(len(r) for r in rows)
        n += sum(max(_vlen(r[c]) if c < len(r) else 0 for r in rows) + 2 for c in range(ncol)) + 1
        k = e
    return n + visible_len(tex[k:])


_DELIMS = {"bmatrix": ("[", "]"), "pmatrix": ("(", ")"), "vmatrix": ("|", "|"),
           "Bmatrix": (r"\{", r"\}"), "matrix": (".", ".")}


def _wide_matrix_lines(line: str, width: float) -> list[str]:
    """A line whose widest part is a matrix: the matrix's long cells broken into aligned rows and,
    if it is still too wide, its columns spread over several lines (``[ c_1 c_2`` / ``c_3 c_4 ]``)."""
    mats = [m for m in _matrices(line) if m[2] != "matrix"]     # not one already spread
    if not mats:
        return [line]
    s, e, name, body = max(mats, key=lambda m: _vlen(line[m[0]:m[1]]))
    rows = [_split_top(r, "&") for r in _split_top(body, "\\\\") if r.strip()]
    ncol = max(len(r) for r in rows)
    rows = [r + [""] * (ncol - len(r)) for r in rows]
    colw = [max(_vlen(r[c]) for r in rows) + 2 for c in range(ncol)]
    budget = width + 4        # visible_len overestimates a matrix (no operator spacing in cells)
    groups, cur, w = [], [], 0.0
    for c in range(ncol):
        if cur and w + colw[c] > budget:
            groups.append(cur)
            cur, w = [], 0.0
        cur.append(c)
        w += colw[c]
    groups.append(cur)

    def cell(tex, cw):
        if _vlen(tex) <= cw:
            return tex
        pieces = _break_row(tex.strip(), cw)
        # a continuation line's leading sign is binary ({}: MathJax spaces it so, not as a unary +)
        return (r"\begin{aligned}&" + r" \\ &\quad ".join([pieces[0]] + [_binary(p) for p in pieces[1:]])
                + r"\end{aligned}")

    opener, closer = _DELIMS[name]
    out = []
    for g in groups:
        cw = (width - 4) / len(g) - 2
        body_g = r" \\ ".join(" & ".join(cell(r[c], cw) for c in g) for r in rows)
        block = rf"\left{opener}\begin{{matrix}} {body_g} \end{{matrix}}\right{closer}"
        if len(groups) > 1:      # each group of columns on its own line, labelled
            cols = f"{g[0] + 1}" if len(g) == 1 else f"{g[0] + 1}--{g[-1] + 1}"
            label = rf"\text{{columns {cols} of {ncol}}}" if g == groups[0] else \
                rf"\text{{columns {cols}}}"
            block = rf"\overset{{{label}}}{{{block}}}"
        out.append(block)
    head, tail = line[:s], line[e:]
    if len(out) == 1 and _vlen(head + out[0] + tail) > width:
        # a product of wide factors: each factor on its own line, the product sign shown
        def times(t):
            return t if re.match(r"\s*([-+=,.]|\\cdot|\\times|$)", t) else r"\cdot " + t
        parts = ([head] if _vlen(head) > 6 else []) + [out[0] if _vlen(head) > 6 else head + out[0]]
        if _vlen(head) > 6:
            parts[-1] = times(parts[-1])
        if _vlen(tail) > 2:
            parts.append(times(tail))
        else:
            parts[-1] += tail
        return parts
    out[0] = head + out[0]
    out[-1] = out[-1] + tail
    return out


def _opened(group):
    """``\\left X body \\right Y`` -> ``\\Bigl X body \\Bigr Y``."""
    m = re.match(r"\\left\s*(\\\{|\\langle|\\lvert|\\\||\.|.)", group)
    opener = m.group(1)
    mr = re.search(r"\\right\s*(\\\}|\\rangle|\\rvert|\\\||\.|.)$", group)
    closer = mr.group(1)
    body = group[m.end():mr.start()]
    size = "bigg" if (r"\frac" in body or r"\sum" in body) else "Big"
    o = "" if opener == "." else rf"\{size}l{opener} "
    c = "" if closer == "." else rf" \{size}r{closer}"
    return o + body + c


#: The column's width for the printed formulas, in ``bookutils.visible_len`` units (with margin).
_WIDTH = 46


def _binary(line: str) -> str:
    """A line that starts with + or - continues a sum: ``{}`` before the sign keeps its spacing.

    >>> _binary("+ a"), _binary("= b")
    ('{}+ a', '= b')
    """
    return "{}" + line if line.lstrip()[:1] in ("+", "-") else line


def _top_level_amps(row: str) -> list[int]:
    """Positions of the alignment points ``&`` of a row outside braces and environments."""
    out, depth, k = [], 0, 0
    while k < len(row):
        m = re.match(r"\\(begin|end)\{[^}]*\}", row[k:])
        if m:
            depth += 1 if m.group(1) == "begin" else -1
            k += len(m.group(0))
            continue
        if row[k] == "\\":
            k += 2
            continue
        depth += {"{": 1, "}": -1}.get(row[k], 0)
        if row[k] == "&" and depth == 0:
            out.append(k)
        k += 1
    return out


def _rows(block: str) -> list[str]:
    """The rows of one extracted display block: an aligned/split/gathered block split at its
    top-level ``\\\\``, a plain block at its newlines; empty rows dropped."""
    b = block.strip()
    m = re.fullmatch(r"\\begin\{(split|aligned|gathered|align\*?)\}(.*)\\end\{\1\}[\s,.]*", b, re.S)
    while m:
        b = m.group(2).strip()
        m = re.fullmatch(r"\\begin\{(split|aligned|gathered|align\*?)\}(.*)\\end\{\1\}[\s,.]*", b, re.S)
    rows, depth, start, k = [], 0, 0, 0
    while k < len(b):
        mm = re.match(r"\\(begin|end)\{[^}]*\}", b[k:])
        if mm:
            depth += 1 if mm.group(1) == "begin" else -1
            k += len(mm.group(0))
            continue
        if b.startswith("\\\\", k) and depth == 0:
            rows.append(b[start:k])
            k += 2
            start = k
            continue
        if b[k] == "\\":
            k += 2
            continue
        depth += {"{": 1, "}": -1}.get(b[k], 0)
        k += 1
    rows.append(b[start:])
    out = []
    for r in rows:
        out += [ln.strip() for ln in r.splitlines()] if r"\begin" not in r else [r.strip()]
    return [r for r in out if r.strip()]


def _display(blocks: list[str], tag: str | None = None) -> str:
    """Display blocks as one aligned display, each row broken at top-level relations and signs to
    fit the column (a ``\\left...\\right`` group wider than a line is opened first)."""
    from rollingrobots.bookutils import visible_len

    rows = [r for b in blocks for r in _rows(b)]
    # the extraction sometimes breaks a line between a \left and its \right, which MathJax cannot
    # typeset: then the sized delimiters become plain ones
    if any(len(re.findall(r"\\left(?![a-z])", r)) != len(re.findall(r"\\right(?![a-z])", r))
           for r in rows):
        rows = [re.sub(r"\\(left|right)(?![a-z])", "",
                       r.replace(r"\left.", "").replace(r"\right.", "")) for r in rows]
    lines, split = [], []
    for row in rows:
        amps = _top_level_amps(row)
        lhs, rhs = (row[:amps[0]], row[amps[0] + 1:]) if amps else ("", row)
        split.append((lhs, "".join(c if k + len(lhs) + 1 not in amps else " "
                                   for k, c in enumerate(rhs))))
    # every row starts at the alignment point, right of the widest left-hand side
    indent = max(visible_len(lhs) for lhs, _ in split) + 2
    for lhs, rhs in split:
        head = lhs.strip() + " &" if lhs.strip() else "&"     # "lhs &= ..." keeps its point
        pieces = _break_row(rhs.strip(), _WIDTH - indent)
        lines += [head + pieces[0]] + [r"&\quad " + _binary(p) for p in pieces[1:]]
    body = r"\begin{aligned}" + r" \\ ".join(lines) + r"\end{aligned}"
    return "$$\n" + body + (rf"\tag{{{tag}}}" if tag else "") + "\n$$"


def side_by_side_markdown(rows: list[dict]) -> str:
    """Markdown for the chapter: per audited row its error and status, the printed formula as the
    text extraction gives it (``data/pr_appendix_a_printed.json``) and, where the audit finds it
    wrong, the derived formula (:data:`rollingrobots.ball.appendix_a.table.DERIVED_LATEX`).  The
    printed display carries the paper's number; a formula audited twice (as extracted and as read)
    is printed once."""
    from rollingrobots.paths import load_json

    printed = load_json("pr_appendix_a_printed.json")
    out, shown = [], set()
    for r in rows:
        eq = r["eq"]
        base = eq.split(" ")[0]
        verdict = "agrees" if r["status"] == "agrees" else "**differs**"
        out.append(f"**({base})**{' ' + eq[len(base):].strip() if eq != base else ''}: "
                   f"max. relative error {r['max_rel_error']:.1e} against {r['reference']}: {verdict}.")
        if base not in shown:
            out.append("\n*Printed (as extracted):*\n")
            out.append(_display(printed[base], tag=base))
            shown.add(base)
        if eq in DERIVED_LATEX:
            out.append("\n*Derived:*\n")
            out.append(_display(DERIVED_LATEX[eq]))
        elif r["status"] == "agrees":
            out.append("\n*Derived:* the printed formula, as transcribed (it agrees with its reference).")
        else:
            out.append("\n*Derived:* see the row read against its neighbours below.")
        out.append("")
    return "\n".join(out)


#: Where ``error_figure`` draws a formula whose error is exactly 0 (an identity checked at random
#: vectors, (A.65)): below the smallest nonzero error of the audit (about 1e-16, rounding), so
#: that the log scale can show it.
ERROR_FLOOR = 1e-17


def error_figure(rows: list[dict], tol: float | None = None):
    """The largest relative error of each audited formula (``rows``: the ``formulas`` of
    ``pr-appendixA``), in the order of Appendix A, on a log scale, with the status threshold
    ``tol`` (default :data:`rollingrobots.ball.appendix_a.audit.STATUS_RTOL`).  Circles: the
    references by central differences, whose rounding sets a floor near 1e-8; squares: the exact
    references (SymPy, generated code, geometry, identities), at rounding.  The formulas above the
    threshold are labelled."""
    from matplotlib.figure import Figure

    from rollingrobots.ball.appendix_a import audit

    tol = audit.STATUS_RTOL if tol is None else tol
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    ax = fig.subplots()
    x = list(range(len(rows)))
    err = [max(float(r["max_rel_error"]), ERROR_FLOOR) for r in rows]
    by_cd = ["central differences" in r["reference"] for r in rows]
    for cd, marker, label in ((True, "o", "reference by central differences (h = 1e-6)"),
                              (False, "s", "exact reference (SymPy, generated code, geometry)")):
        xs = [k for k in x if by_cd[k] == cd]
        ax.semilogy(xs, [err[k] for k in xs], marker, ls="none", ms=6, label=label)
    ax.axhline(tol, color="crimson", ls="--", lw=1, label=f"status threshold {tol:g}")
    for k, r in enumerate(rows):
        if r["status"] != "agrees":
            ax.annotate(f"({r['eq']}) as extracted", (k, err[k]), textcoords="offset points",
                        xytext=(6, -4), fontsize=8)
    ax.set_xticks(x, [r["eq"].replace(" (read against A.8)", " read").replace(" (read)", " read")
                      for r in rows], rotation=90, fontsize=7)
    ax.set_xlabel("formula of Appendix A (A.1: the disk, A.2: the ball)")
    ax.set_ylabel("largest relative error at random states")
    ax.set_ylim(ERROR_FLOOR / 3, 1e2)
    fig.legend(fontsize=8, loc="outside lower center", ncol=3)
    return fig
