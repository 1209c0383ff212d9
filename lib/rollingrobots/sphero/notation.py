"""Ohsawa's notation for displayed SymPy results: the constant c and the heading psi put back.

The derivation (:mod:`rollingrobots.sphero.derivation`) works with the raw parameters, so its
results contain c = rho I_s / (2 w (I_s + J)) of (7) written out, and psi = c (phi1 - phi2) of (8)
inside every sine and cosine.  :func:`to_paper` rewrites an expression with the symbols ``C``
(c) and ``PSI`` (psi) where they occur, so that a chapter displays ``c r rho / h cos psi`` and not
``I_s r rho^2 cos(I_s rho (phi1 - phi2) / (2 w (I_s + J))) / (2 h w (I_s + J))``.  The
rewriting is checked: substituting c and psi back must give the input (:func:`to_paper` raises
otherwise), so a display can never show a different expression.

>>> from rollingrobots.sphero import derivation as d, curvature as cv
>>> to_paper(cv.local_curvature()[1])
Matrix([
[c*r*rho*cos(psi)/h],
[c*r*rho*sin(psi)/h]])
>>> to_paper(d.spin_constraint_solution()["omega3"])
J*c*(-dphi1 + dphi2)/I_s
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from rollingrobots.sphero import derivation as d

__all__ = ["C", "PSI", "to_paper", "from_paper", "LATEX_NAMES"]

#: Ohsawa's c of (7) and psi of (8) as symbols of their own (display only).
C = sp.Symbol("c", positive=True)
PSI = sp.Symbol("psi", real=True)

_C_EXPR = d.rho * d.I_s / (2 * d.w * (d.I_s + d.J))


def from_paper(expr):
    """Undo :func:`to_paper`: c and psi written out in the raw parameters and wheel angles."""
    return sp.sympify(expr).subs(PSI, C * (d.phi1 - d.phi2)).subs(C, _C_EXPR)


@lru_cache(maxsize=4096)
def _trig_psi(e):
    """sin/cos whose argument is a rational multiple of c (phi1 - phi2), plus a remainder."""
    arg = e.args[0]
    q = sp.simplify(arg / (_C_EXPR * (d.phi1 - d.phi2)))
    if q.is_Rational:
        return e.func(q * PSI)
    # c phi_2 - delta and similar: split the part proportional to (phi1 - phi2)
    k = sp.simplify(sp.diff(arg, d.phi1) / _C_EXPR)
    if k.is_Rational and sp.simplify(sp.diff(arg, d.phi1) + sp.diff(arg, d.phi2)) == 0:
        rest = sp.simplify(arg - k * _C_EXPR * (d.phi1 - d.phi2))
        return e.func(k * PSI + rest)
    return e


@lru_cache(maxsize=4096)
def _pull_c(m):
    """In a product, trade the factors rho / (2 w (I_s + J)) for c / I_s as often as they occur.

    (This and :func:`_trig_psi` are pure functions of a SymPy expression, remembered within the
    process: the same products and sines recur across the displays, e.g. every entry of u*, H_c
    and their Jacobians, and each would cost a ``simplify`` again.)"""
    if not m.is_Mul:
        return m
    pw = m.as_powers_dict()
    n = min(pw.get(d.rho, 0), -pw.get(d.w, 0), -pw.get(d.I_s + d.J, 0))
    if n <= 0 or not sp.Integer(n) == n:
        return m
    return C**n * sp.simplify(m / _C_EXPR**n)


def _pythagoras(e):
    """Every cos(psi)^k with k >= 2 rewritten as cos(psi)^(k-2) (1 - sin(psi)^2), until none is left."""
    cos = sp.cos(PSI)
    is_high = lambda x: x.is_Pow and x.base == cos and x.exp.is_Integer and x.exp >= 2   # noqa: E731
    while e.has(cos) and any(is_high(x) for x in sp.preorder_traversal(e)):
        e = sp.expand(e.replace(is_high, lambda x: cos ** (x.exp - 2) * (1 - sp.sin(PSI) ** 2)))
    return e


def to_paper(expr, rational: bool = False):
    """``expr`` with c and psi = c (phi1 - phi2) substituted back (Ohsawa (7), (8)); checked.

    ``rational=True`` also cancels the rational function of the parameters left around
    sin psi, cos psi (with cos^2 psi = 1 - sin^2 psi): a cheap simplification for the long
    bracket fields of Theorem 4.1, where ``simplify`` is slow.
    """
    expr = sp.sympify(expr)
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(lambda e: to_paper(e, rational))
    out = expr.replace(lambda e: isinstance(e, (sp.sin, sp.cos)), _trig_psi)
    if rational:
        out = sp.factor(sp.cancel(_pythagoras(sp.expand(out))))
    out = sp.factor_terms(out)
    out = out.replace(lambda e: e.is_Mul, _pull_c)
    if not _same(from_paper(out), expr):
        raise RuntimeError(f"to_paper changed the expression: {expr} -> {out}")
    return out


def _same(x, y, trials: int = 3) -> bool:
    """x == y: exactly if expand says so, else at random points to 1e-10 (trig identities that
    expand does not find, e.g. products of sines of psi and delta).

    The random points are rationals p/37; x - y and y are evaluated there by
    :func:`_at_points` (40-digit mpmath, at least the 30 digits of ``sp.N(.., 30)``)."""
    diff = sp.sympify(x - y)
    if diff == 0 or sp.expand(diff) == 0:
        return True
    import random

    rnd = random.Random(0)
    syms = sorted(diff.free_symbols, key=str)
    points = [[sp.Rational(rnd.randint(11, 97), 37) for _ in syms] for _ in range(trials)]
    for dv, yv in zip(_at_points(diff, syms, points), _at_points(sp.sympify(y), syms, points)):
        if abs(dv) > 1e-10 * (1 + abs(yv)):
            return False
    return True


def _at_points(expr, syms, points, dps: int = 40):
    """complex(expr) at each point (values of ``syms``): one lambdified mpmath function at ``dps``
    digits; substituting into a long expression and ``evalf`` cost ~1 s a point there, this ~3 ms.
    Falls back to ``sp.N(expr.subs(..), 30)`` for what mpmath cannot evaluate."""
    import mpmath

    try:
        f = sp.lambdify(syms, expr, "mpmath")
        with mpmath.workdps(dps):
            return [complex(f(*[mpmath.mpf(int(q.p)) / int(q.q) for q in pt])) for pt in points]
    except (TypeError, ValueError, NameError, AttributeError, ZeroDivisionError):
        return [complex(sp.N(expr.subs(dict(zip(syms, pt))), 30)) for pt in points]


#: LaTeX names of every symbol the Ohsawa chapters display (no ``phid``, ``thetad_1``).
LATEX_NAMES = dict(d.LATEX_NAMES)
LATEX_NAMES.update({C: "c", PSI: r"\psi", d.I_s: r"I_{\mathrm s}", d.rho: r"\rho"})
