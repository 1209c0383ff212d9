"""Fiori (91), (94), (95) in the paper's matrix notation: derived by SymPy's matrix calculus, set
next to the printed formulas, and their difference reduced to zero (or to the erratum).

:mod:`rollingrobots.yoke.euler_poincare` derives every fiber derivative entry by entry (free 3 x 3
matrices, then the joint axes) and compares (91), (94), (95) with the printed formulas numerically.
Here the same derivatives are taken with *matrix symbols* (SymPy ``MatrixSymbol``), so that the
result reads like the paper's:

* (91): gamma' <> dl/dv = sigma(p gamma'^T) (54) with p = dl/dv of (90), gamma' kept as a symbol;
* (94): dl_c/dR_Y of the printed Lagrangian (41) (W_Y = (Omega_Y + Omega_S) R_Y,
  W_P = W R_Y R_P with W = Omega_S + Omega_Y + R_Y Omega_P R_Y^T, v = r Omega_S gamma), in two parts:
  the explicit dependence (W held fixed) and the dependence through W by the chain rule
  <G, delta W> with G = dl_c/dW and delta W = delta R_Y Omega_P R_Y^T + R_Y Omega_P delta R_Y^T;
* (95): dl_c/dR_P (R_P enters only explicitly).

The results are simplified with the facts the paper uses: J^_Y, J^_P symmetric and R_Y^T R_Y = I
(R_Y in SO(3)).  :func:`rollingrobots.yoke.matrix_calculus.difference` then decides
derived = printed symbolically: both sides are expanded into sums of products of the matrix
symbols (W written out), and reduced with Omega^T = -Omega (so(3)), J^T = J, R^T R = R R^T = I;
the sums of the coefficients of equal products are compared.  This shares no code with the
entry-wise derivation it complements; the two agree numerically
(tests/test_fiori_matrix_calculus.py).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

__all__ = ["symbols", "derive_91", "derive_94", "derive_95", "printed_91", "printed_94",
           "printed_95", "difference", "canonical", "erratum_94", "latex_names", "tex",
           "aligned_tex", "evaluate", "TERMS", "TERMS_TEX"]


@lru_cache(maxsize=None)
def symbols() -> dict:
    """The matrix symbols: R_Y, R_P, Omega_S, Omega_Y, Omega_P, J^_S, J^_Y, J^_P, W (3 x 3),
    gamma, gamma', c_P (3 x 1), and the scalars m_R, m_P, r, g."""
    M = {n: sp.MatrixSymbol(n, 3, 3) for n in ("R_Y", "R_P", "Omega_S", "Omega_Y", "Omega_P",
                                                  "J_S", "J_Y", "J_P", "W")}
    M.update({n: sp.MatrixSymbol(n, 3, 1) for n in ("gamma", "gammadot", "c_P")})
    M.update({n: sp.Symbol(n, positive=True) for n in ("m_R", "m_P", "r", "g")})
    return M


def latex_names() -> dict:
    """LaTeX names of :func:`rollingrobots.yoke.matrix_calculus.symbols` in the paper's notation
    (``bookutils.set_symbol_names``)."""
    s = symbols()
    return {s["R_Y"]: "R_Y", s["R_P"]: "R_P", s["Omega_S"]: r"\Omega_S", s["Omega_Y"]: r"\Omega_Y",
            s["Omega_P"]: r"\Omega_P", s["J_S"]: r"\hat J_S", s["J_Y"]: r"\hat J_Y",
            s["J_P"]: r"\hat J_P", s["W"]: "W", s["gamma"]: r"\gamma",
            s["gammadot"]: r"\dot\gamma", s["c_P"]: r"\bar c_P", s["m_R"]: "m_R",
            s["m_P"]: "m_P", s["r"]: "r", s["g"]: "g"}


def _W_value():
    s = symbols()
    return s["Omega_S"] + s["Omega_Y"] + s["R_Y"] * s["Omega_P"] * s["R_Y"].T


def _sigma(M):
    """sigma(M) = (M - M^T)/2 (below (53))."""
    return (M - M.T) / 2


# --- reduction to products of symbols ---------------------------------------------------------------

def _factors(term):
    """(coefficient, list of factors) of one product of matrix symbols and their transposes."""
    if isinstance(term, (sp.MatrixSymbol, sp.Transpose, sp.MatPow)):
        term = sp.MatMul(term, evaluate=False)
    if not isinstance(term, sp.MatMul):
        raise TypeError(f"not a product of matrix symbols: {term}")
    scal = [a for a in term.args if not getattr(a, "is_Matrix", False)]
    mats = []
    for a in term.args:
        if isinstance(a, sp.MatPow) and a.exp.is_Integer and a.exp > 0:
            mats += [a.base] * int(a.exp)
        elif getattr(a, "is_Matrix", False):
            mats.append(a)
    if any(not isinstance(m, (sp.MatrixSymbol, sp.Transpose)) for m in mats):
        raise TypeError(f"not a product of matrix symbols: {term}")
    return sp.Mul(*scal), mats


def _reduce(mats):
    """Apply Omega^T = -Omega, J^T = J, R^T R = R R^T = I to a list of factors: (sign, factors)."""
    s = symbols()
    skew = {s["Omega_S"], s["Omega_Y"], s["Omega_P"]}
    sym = {s["J_S"], s["J_Y"], s["J_P"]}
    rot = {s["R_Y"], s["R_P"]}
    sign, out = 1, []
    for f in mats:
        if isinstance(f, sp.Transpose) and f.arg in skew:
            sign, f = -sign, f.arg
        elif isinstance(f, sp.Transpose) and f.arg in sym:
            f = f.arg
        if out:
            a, b = out[-1], f
            if (isinstance(a, sp.Transpose) and a.arg in rot and b == a.arg) or \
                    (isinstance(b, sp.Transpose) and b.arg in rot and a == b.arg):
                out.pop()
                continue
        out.append(f)
    return sign, tuple(out)


def canonical(expr) -> dict:
    """``expr`` (a matrix expression) as {product of factors: coefficient}, W written out and the
    rules of ``_reduce`` applied; products with coefficient zero dropped."""
    s = symbols()
    e = sp.expand(expr.subs(s["W"], _W_value()).doit()).doit()
    e = sp.expand(e)
    out: dict = {}
    for term in sp.Add.make_args(e) if not isinstance(e, sp.MatAdd) else e.args:
        coeff, mats = _factors(term)
        sign, key = _reduce(mats)
        out[key] = sp.expand(out.get(key, 0) + sign * coeff)
    return {k: v for k, v in out.items() if v != 0}


def difference(a, b):
    """a - b after :func:`rollingrobots.yoke.matrix_calculus.canonical`, as a matrix expression
    (``ZeroMatrix`` when a = b)."""
    ca, cb = canonical(a), canonical(b)
    keys = set(ca) | set(cb)
    terms = []
    for k in sorted(keys, key=str):
        c = sp.expand(ca.get(k, 0) - cb.get(k, 0))
        if c != 0:
            terms.append(c * sp.MatMul(*k) if len(k) > 1 else c * k[0])
    return sp.MatAdd(*terms) if terms else sp.ZeroMatrix(*a.shape)


def _simplify_display(expr):
    """Symmetric J^ and R_Y^T R_Y = I in a derived result, keeping W and the other transposes as the
    paper writes them (a sum of products; the factors of W are not expanded)."""
    s = symbols()
    e = expr.subs({s["J_Y"].T: s["J_Y"], s["J_P"].T: s["J_P"]})
    e = sp.expand(e.doit())
    if e == 0 or isinstance(e, sp.ZeroMatrix):
        return sp.ZeroMatrix(*expr.shape)
    terms = []
    for term in (e.args if isinstance(e, sp.MatAdd) else [e]):
        coeff, mats = _factors(term)
        out = []
        for f in mats:
            if out and isinstance(out[-1], sp.Transpose) and out[-1].arg in (s["R_Y"], s["R_P"]) \
                    and f == out[-1].arg:
                out.pop()
                continue
            out.append(f)
        terms.append(coeff * (sp.MatMul(*out) if len(out) > 1 else out[0]))
    return sp.MatAdd(*terms).doit()


# --- the printed Lagrangian (41) with matrix symbols ---------------------------------------------

def _ell_c(W):
    """The R_Y-, R_P-dependent part of l_c (40)-(41): kinetic energies of yoke and pendulum, the
    pendulum's coupling with v = r Omega_S gamma, and its potential energy (the shell's terms and
    m_R |v|^2/2 do not depend on R_Y, R_P)."""
    s = symbols()
    RY, RP, OS, OY = s["R_Y"], s["R_P"], s["Omega_S"], s["Omega_Y"]
    WY = (OY + OS) * RY
    WP = W * RY * RP
    v = s["r"] * OS * s["gamma"]
    return [sp.Trace(WY * s["J_Y"] * WY.T) / 2, s["m_P"] * sp.Trace(v.T * WP * s["c_P"]),
            sp.Trace(WP * s["J_P"] * WP.T) / 2,
            -s["m_P"] * s["g"] * sp.Trace(s["gamma"].T * RY * RP * s["c_P"])]


def _grad(terms, X):
    return sp.MatAdd(*[sp.diff(t, X) for t in terms]).doit()


#: the terms of l_c (40)-(41) that depend on R_Y or R_P, in the order of (41)
TERMS = ("yoke kinetic", "pendulum coupling", "pendulum kinetic", "pendulum potential")
#: their names on the page: l_c = ... + l_Y + l_vP + l_P - U_P
TERMS_TEX = (r"\ell_Y", r"\ell_{vP}", r"\ell_P", r"-U_P")


@lru_cache(maxsize=None)
def derive_94() -> dict:
    """dl_c/dR_Y (94) by matrix calculus, term by term of l_c.

    Returns ``terms``: per term of l_c (:data:`rollingrobots.yoke.matrix_calculus.TERMS`) a tuple
    (name, term, explicit, through_W) --
    the derivative with W held fixed and the one through W, by the chain rule
    G R_Y Omega_P^T + G^T R_Y Omega_P with G = dl_c/dW (``chain_rule``, SymPy's derivative of
    <G, R_Y Omega_P R_Y^T> for a matrix symbol G); ``dl_dW`` (G), ``total``; all simplified for display
    (``_simplify_display``; W kept as a symbol)."""
    s = symbols()
    RY, OP, W = s["R_Y"], s["Omega_P"], s["W"]
    Gs = sp.MatrixSymbol("G", 3, 3)
    chain = sp.diff(sp.Trace(Gs.T * RY * OP * RY.T), RY).doit()      # <G, delta W>, delta W via R_Y
    rows, total = [], []
    for name, t in zip(TERMS, _ell_c(W)):
        explicit = _grad([t], RY)
        G = _grad([t], W)
        through = chain.subs(Gs, G).doit()
        total += [explicit, through]
        rows.append((name, t, _simplify_display(explicit), _simplify_display(through)))
    G = _grad(_ell_c(W), W)
    return {"terms": rows, "dl_dW": _simplify_display(G), "chain_rule": chain,
            "total": _simplify_display(sp.MatAdd(*total).doit())}


@lru_cache(maxsize=None)
def derive_95() -> dict:
    """dl_c/dR_P (95) by matrix calculus (R_P enters only explicitly), term by term of l_c:
    ``terms`` (name, term, derivative) and ``total``, simplified for display."""
    s = symbols()
    rows = [(name, t, _simplify_display(_grad([t], s["R_P"])))
            for name, t in zip(TERMS, _ell_c(s["W"]))]
    return {"terms": rows, "total": _simplify_display(_grad(_ell_c(s["W"]), s["R_P"]))}


def tex(expr, names: dict | None = None) -> list[str]:
    """The LaTeX of a sum of matrix products, one string per term with its sign (``+ ...``,
    ``- ...``; the first without a plus), transposes as ``^{\\mathsf T}``, for aligned displays."""
    names = {**latex_names(), **(names or {})}
    if expr == 0 or (getattr(expr, "is_Matrix", False) and expr == sp.ZeroMatrix(*expr.shape)):
        return ["0"]
    terms = expr.args if isinstance(expr, (sp.MatAdd, sp.Add)) else (expr,)
    out = []
    for t in terms:
        txt = sp.latex(t, symbol_names=names).replace("^{T}", r"^{\mathsf T}")
        txt = txt.strip()
        if not txt.startswith("-"):
            txt = "+ " + txt
        else:
            txt = "- " + txt[1:].lstrip()
        out.append(txt)
    if out[0].startswith("+ "):
        out[0] = out[0][2:]
    return out


def p_90():
    """p = dl/dv at v = r Omega_S gamma as printed (90)."""
    s = symbols()
    RY, RP, c, mP = s["R_Y"], s["R_P"], s["c_P"], s["m_P"]
    return (s["Omega_S"] * (s["m_R"] * s["r"] * s["gamma"] + mP * RY * RP * c)
            + s["Omega_Y"] * (mP * RY * RP * c) + RY * s["Omega_P"] * (mP * RP * c))


def derive_91():
    """gamma' <> p = sigma(p gamma'^T) (54) with p of (90), multiplied out."""
    s = symbols()
    return _sigma(sp.expand(p_90() * s["gammadot"].T))


def printed_91():
    """(91) as printed: sigma{gamma'(m_R r gamma + m_P R_Y R_P c_P)^T Omega_S + gamma'(m_P R_Y R_P
    c_P)^T Omega_Y + gamma'(m_P R_Y R_P c_P)^T R_Y Omega_P R_Y^T}."""
    s = symbols()
    RY, RP, c, mP, gd = s["R_Y"], s["R_P"], s["c_P"], s["m_P"], s["gammadot"]
    a = s["m_R"] * s["r"] * s["gamma"] + mP * RY * RP * c
    b = mP * RY * RP * c
    return _sigma(gd * a.T * s["Omega_S"] + gd * b.T * s["Omega_Y"]
                  + gd * b.T * RY * s["Omega_P"] * RY.T)


def printed_94(corrected: bool = False):
    """(94) as printed (``corrected``: the third term R_Y R_P J^_P R_P^T R_Y^T W^T R_Y Omega_P
    instead of the printed R_Y R_P J^_P R_P^T W R_Y Omega_P, erratum)."""
    s = symbols()
    RY, RP, OS, OY, OP, W = (s[n] for n in ("R_Y", "R_P", "Omega_S", "Omega_Y", "Omega_P", "W"))
    JY, JP, c, g, mP, r, grav = (s[n] for n in ("J_Y", "J_P", "c_P", "gamma", "m_P", "r", "g"))
    third = RY * RP * JP * RP.T * RY.T * W.T * RY * OP if corrected else RY * RP * JP * RP.T * W * RY * OP
    return ((OS + OY).T * (OS + OY) * RY * JY + W * RY * RP * JP * RP.T * OP.T + third
            + W.T * W * RY * RP * JP * RP.T + mP * r * OS * g * c.T * RP.T * OP.T
            + mP * r * RY * RP * c * g.T * OS.T * RY * OP + mP * r * W.T * OS * g * c.T * RP.T
            - mP * grav * g * c.T * RP.T)


def printed_95():
    """(95) as printed."""
    s = symbols()
    RY, RP, OS, W, JP, c, g = (s[n] for n in ("R_Y", "R_P", "Omega_S", "W", "J_P", "c_P", "gamma"))
    mP, r, grav = s["m_P"], s["r"], s["g"]
    return (RY.T * W.T * W * RY * RP * JP + mP * r * RY.T * W.T * OS * g * c.T
            - mP * grav * RY.T * g * c.T)


def erratum_94():
    """The printed (94)'s slip as one term: derived - printed = B (R_Y^T W^T - W) R_Y Omega_P with
    B = R_Y R_P J^_P R_P^T (the third terms: R_Y^T W^T where the paper prints W)."""
    s = symbols()
    RY, RP, JP, W, OP = s["R_Y"], s["R_P"], s["J_P"], s["W"], s["Omega_P"]
    return RY * RP * JP * RP.T * (RY.T * W.T - W) * RY * OP


def aligned_tex(rows, eq: str | None = None, per_line: int = 2) -> str:
    """One aligned LaTeX display: ``rows`` holds (lhs, expr) pairs, expr a matrix expression (its
    terms :func:`rollingrobots.yoke.matrix_calculus.tex`, ``per_line`` to a line) or a LaTeX string;
    numbered ``eq``."""
    lines = []
    for lhs, expr in rows:
        terms = [expr] if isinstance(expr, str) else tex(expr)
        chunks = [" ".join(terms[k:k + per_line]) for k in range(0, len(terms), per_line)]
        lines.append(rf"{lhs} &= {chunks[0]}")
        lines += [rf"&\quad {{}}{c}" for c in chunks[1:]]
    return (r"\begin{aligned}" + r" \\ ".join(lines) + r"\end{aligned}"
            + (rf"\tag{{{eq}}}" if eq else ""))


def evaluate(expr, values: dict):
    """``expr`` with numbers for its matrix symbols (``values``: name -> array or scalar; W is
    computed from Omega_S, Omega_Y, Omega_P, R_Y), as a NumPy array."""
    import numpy as np

    s = symbols()
    sub = {}
    for name, val in values.items():
        sub[s[name]] = sp.ImmutableMatrix(np.asarray(val, float)) if np.ndim(val) else float(val)
    W = (sp.ImmutableMatrix(np.asarray(values["Omega_S"], float))
         + sp.ImmutableMatrix(np.asarray(values["Omega_Y"], float))
         + sp.ImmutableMatrix(np.asarray(values["R_Y"], float) @ np.asarray(values["Omega_P"], float)
                              @ np.asarray(values["R_Y"], float).T))
    sub[s["W"]] = W
    return np.array(sp.Matrix(expr.subs(sub).doit()).evalf(), float)
