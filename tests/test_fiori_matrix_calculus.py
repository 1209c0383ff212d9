"""Fiori (seed 002), (91), (94), (95) in matrix notation (rollingrobots.yoke.matrix_calculus).

The symbolic comparison ``MC.difference`` (products of matrix symbols reduced with Omega^T = -Omega,
J^T = J, R^T R = I) is checked two ways that share no code with it:
* numerically, the matrix-symbol results against the entry-wise Jacobians of
  ``euler_poincare.derive`` (free 3 x 3 matrices, a separate SymPy derivation) at random states;
* it must *fail* where the printed formula is wrong ((94)'s third term) and on a planted sign error.
Tolerance: 1e-10 relative between exact formulas (observed ~1e-15).
"""

import numpy as np
import pytest
import sympy as sp

from rollingrobots.yoke import euler_poincare as EP
from rollingrobots.yoke import inertia_operator as IO
from rollingrobots.yoke import lagrangian as Lg
from rollingrobots.yoke import matrix_calculus as MC

P = Lg.YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)   # Sec. 5.2's values


def _values(rng):
    g = rng.normal(size=3)
    g /= np.linalg.norm(g)
    tY, tP = rng.uniform(-np.pi, np.pi, 2)
    w, dY, dP = rng.normal(size=3), *rng.normal(size=2)
    OS = Lg.hat(w)
    vals = {"R_Y": Lg.rot_x(tY), "R_P": Lg.rot_y(tP), "Omega_S": OS,
            "Omega_Y": dY * IO.SIGMA["Y"], "Omega_P": dP * IO.SIGMA["P"], "J_S": P.Jhat_S,
            "J_Y": P.Jhat_Y, "J_P": P.Jhat_P, "gamma": g.reshape(3, 1),
            "gammadot": (-OS @ g).reshape(3, 1), "c_P": np.asarray(P.c_P).reshape(3, 1),
            "m_R": P.m_R, "m_P": P.m_P, "r": P.r, "g": P.g}
    return vals, (g, tY, tP, w, dY, dP)


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_symbolic_differences():
    d94 = MC.derive_94()
    assert MC.difference(d94["total"], MC.printed_94(corrected=True)) == sp.ZeroMatrix(3, 3)
    gap = MC.difference(d94["total"], MC.printed_94())
    assert gap != sp.ZeroMatrix(3, 3)                         # the erratum is seen ...
    assert MC.difference(gap, MC.erratum_94()) == sp.ZeroMatrix(3, 3)   # ... and is exactly it
    assert MC.difference(MC.derive_95()["total"], MC.printed_95()) == sp.ZeroMatrix(3, 3)
    assert MC.difference(MC.derive_91(), MC.printed_91()) == sp.ZeroMatrix(3, 3)


def test_difference_catches_a_planted_sign_error():
    s = MC.symbols()
    wrong = MC.printed_95() + 2 * s["m_P"] * s["g"] * s["R_Y"].T * s["gamma"] * s["c_P"].T
    assert MC.difference(MC.derive_95()["total"], wrong) != sp.ZeroMatrix(3, 3)


def test_chain_rule_through_W():
    s = MC.symbols()
    G = sp.MatrixSymbol("G", 3, 3)
    want = G * s["R_Y"] * s["Omega_P"].T + G.T * s["R_Y"] * s["Omega_P"]
    assert sp.simplify(MC.derive_94()["chain_rule"] - want) == sp.ZeroMatrix(3, 3)


def test_against_the_entrywise_derivation(rng):
    """The matrix-symbol (94), (95), (91) against euler_poincare's entry-wise Jacobians of the
    printed (41) ((94), (95)) and of the book's Lagrangian ((91)), a separate derivation."""
    d94, d95, d91 = MC.derive_94()["total"], MC.derive_95()["total"], MC.derive_91()
    for _ in range(3):
        vals, state = _values(rng)
        ref_pr = EP.derived(P, *state, form="printed")
        ref_book = EP.derived(P, *state, form="book")
        assert _rel(MC.evaluate(d94, vals), ref_pr["94"]) < 1e-10
        assert _rel(MC.evaluate(d95, vals), ref_pr["95"]) < 1e-10
        assert _rel(MC.evaluate(d91, vals), ref_book["91"]) < 1e-10
        # the printed (94) as written here is the one the numerical audit evaluates
        assert _rel(MC.evaluate(MC.printed_94(), vals), EP.printed(P, *state)["94"]) < 1e-10
        assert _rel(MC.evaluate(MC.printed_94(), vals), ref_pr["94"]) > 1e-3


def test_bad_input_is_named():
    with pytest.raises(TypeError, match="not a product"):
        MC.canonical(MC.symbols()["R_Y"].I * MC.symbols()["R_P"])
