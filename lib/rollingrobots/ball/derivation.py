"""The ball's equation (2.3) and the disk's (2.6)-(2.8), derived step by step (Putkaradze & Rogers Sec. 2).

Sec. 2 of the paper recalls (2.3) from its refs. [3, 4]; its Appendix B rederives it on SE(3)
(carried out in :mod:`.appendix_b`).  This module derives it with SymPy from the balance of
angular momentum about the contact point, one step per function result, so that a chapter can
display each step:

1. kinematics (body frame): for a body vector w(t), Lambda^T d/dt(Lambda w) = w' + Omega x w
   (from Lambda' = Lambda hat(Omega)); Gamma = Lambda^T e3 with e3 fixed gives Gamma' = Gamma x Omega;
   rolling without slipping gives the body velocity Omega x r Gamma of the geometric centre;
2. the velocity of m_i, v_i = Omega x r Gamma + d/dt zeta_i(theta_i(t)) + Omega x zeta_i
   (SymPy's chain rule produces theta_i' zeta_i');
3. its acceleration a_i = v_i' + Omega x v_i with Gamma' substituted; the terms in r cancel;
4. the moment balance about the contact point, sum_i s_i x m_i (a_i + g Gamma) + I Omega' + Omega x I Omega
   - r Gamma x Gamma~ = 0 (the contact force has no moment about the contact point);
5. s x (Omega' x s) = -hat(s)^2 Omega', so the balance is linear in Omega': A Omega' = b, (2.3).

The sum over the masses is linear, so one generic term (index i, any rail) carries the whole
derivation; the static body is the term with theta_i' = theta_i'' = 0.  Every symbol carries its
LaTeX name (Omega_1, \\dot\\theta_i, \\zeta'_{i,1}, ...), so the results display in the paper's notation.

>>> d = derive_ball()
>>> d["a_minus_printed"]
Matrix([
[0],
[0],
[0]])
>>> sp.simplify(derive_disk()["phi_ddot_minus_printed"])
0
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

__all__ = ["derive_ball", "derive_disk", "display_symbols", "d_theta"]

t = sp.Symbol("t", real=True)


def _sym(name):
    return sp.Symbol(name, real=True)


def display_symbols() -> dict:
    """The display symbols (LaTeX names) of one generic mass m_i on its rail zeta_i(theta_i)."""
    return {
        "Omega": sp.Matrix([_sym(rf"\Omega_{k}") for k in (1, 2, 3)]),
        "Omega_dot": sp.Matrix([_sym(rf"\dot\Omega_{k}") for k in (1, 2, 3)]),
        "Gamma": sp.Matrix([_sym(rf"\Gamma_{k}") for k in (1, 2, 3)]),
        "Gamma_F": sp.Matrix([_sym(rf"\tilde\Gamma_{k}") for k in (1, 2, 3)]),
        "zeta": [sp.Matrix([_sym(rf"\zeta{p}_{{i,{k}}}") for k in (1, 2, 3)]) for p in ("", "'", "''", "'" * 3)],
        "theta": _sym(r"\theta_i"), "theta_dot": _sym(r"\dot\theta_i"), "theta_ddot": _sym(r"\ddot\theta_i"),
        "I": sp.diag(*[_sym(f"d_{k}") for k in (1, 2, 3)]),
        "m": _sym("m_i"), "r": sp.Symbol("r", positive=True), "g": sp.Symbol("g", positive=True),
    }


@lru_cache(maxsize=None)
def derive_ball() -> dict:
    """(2.3) for one generic term of the sum, step by step; see the module docstring.

    Returns the body velocity ``v`` and acceleration ``a`` of m_i, the cancelling ``r_terms`` of
    step 3, the balance ``balance`` (step 4), the identity residual ``hat_identity`` (step 5),
    ``A`` = d balance / d Omega' with sign flipped (so A Omega' = b), ``b``, and their differences
    from the printed (2.3) (``A_minus_printed``, ``b_minus_printed``, all zero).
    """
    S = display_symbols()
    W = sp.Matrix([sp.Function(f"Omega{k}")(t) for k in (1, 2, 3)])
    G = sp.Matrix([sp.Function(f"Gamma{k}")(t) for k in (1, 2, 3)])
    th = sp.Function("theta")(t)
    zeta = sp.Matrix([sp.Function(f"zeta{k}")(th) for k in (1, 2, 3)])
    r, g, m, I = S["r"], S["g"], S["m"], S["I"]

    def D(w):
        """Body components of the time derivative of Lambda w (Lambda' = Lambda hat(Omega))."""
        return w.diff(t) + W.cross(w)

    Gdot_rule = dict(zip(G.diff(t), G.cross(W)))                     # D(Gamma) = 0: Gamma' = Gamma x Omega
    v = W.cross(r * G) + D(zeta)                                      # rolling + relative motion
    a_raw = D(v)
    r_terms = sp.expand((W.cross(r * G.diff(t)) + W.cross(W.cross(r * G))).subs(Gdot_rule))
    a = sp.expand(a_raw.subs(Gdot_rule))

    # to display symbols: highest derivatives first
    def disp(e):
        """Functions of t -> the display symbols (highest derivatives first)."""
        e = e.subs({th.diff(t, 2): S["theta_ddot"]}).subs({th.diff(t): S["theta_dot"]})
        for k in range(3):
            f = zeta[k]
            e = e.subs({f.diff(th, 2): S["zeta"][2][k]}).subs({f.diff(th): S["zeta"][1][k]})
            e = e.subs({f: S["zeta"][0][k]})
        e = e.subs({W[k].diff(t): S["Omega_dot"][k] for k in range(3)})
        e = e.subs({W[k]: S["Omega"][k] for k in range(3)}).subs({G[k]: S["Gamma"][k] for k in range(3)})
        return e.subs({th: S["theta"]})

    Wd, Ws, Gs = S["Omega_dot"], S["Omega"], S["Gamma"]
    z0, z1, z2 = S["zeta"][:3]
    s = r * Gs + z0
    v_d, a_d = disp(v), disp(a)
    v_printed = Ws.cross(s) + S["theta_dot"] * z1
    a_printed = (Wd.cross(s) + Ws.cross(Ws.cross(z0) + 2 * S["theta_dot"] * z1) + S["theta_dot"] ** 2 * z2
                 + S["theta_ddot"] * z1)
    GF = S["Gamma_F"]
    balance = m * s.cross(a_d + g * Gs) + I * Wd + Ws.cross(I * Ws) - r * Gs.cross(GF)
    hat_s = sp.Matrix([[0, -s[2], s[1]], [s[2], 0, -s[0]], [-s[1], s[0], 0]])
    hat_identity = sp.expand(s.cross(Wd.cross(s)) + hat_s**2 * Wd)
    A = sp.expand(-balance.jacobian(Wd))
    b = sp.expand(balance.subs({w: 0 for w in Wd}))
    A_printed = m * hat_s**2 - I
    b_printed = (Ws.cross(I * Ws) + r * GF.cross(Gs) + m * s.cross(
        g * Gs + Ws.cross(Ws.cross(z0) + 2 * S["theta_dot"] * z1) + S["theta_dot"] ** 2 * z2
        + S["theta_ddot"] * z1))
    return {
        "symbols": S, "s": s, "v": v_d, "v_minus_printed": sp.expand(v_d - v_printed),
        "a": a_d, "a_minus_printed": sp.expand(a_d - a_printed), "r_terms": disp(r_terms),
        "balance": balance, "hat_identity": hat_identity, "A": A, "b": b,
        "A_minus_printed": sp.expand(A - A_printed), "b_minus_printed": sp.expand(b - b_printed),
        "b_printed": b_printed, "A_printed": A_printed,
    }


@lru_cache(maxsize=None)
def derive_disk() -> dict:
    """(2.6)-(2.8) from (2.3): the ball restricted to the e1-e3 plane (Sec. 2.2).

    E2 is a principal axis normal to the plane of the rails, Lambda(phi) is the rotation about e2
    by -phi (E1 at angle phi counterclockwise from e1, e2 into the page), so
    Gamma = Lambda^T e3 = (sin phi, 0, cos phi), Omega = (0, -phi', 0), the rails have
    zeta_{i,2} = 0, and F_e = (F_{e,1}, 0, F_{e,3}).  Returns the substitutions, the rows 1 and 3
    of A Omega' - b (zero: the motion stays planar), phi'' from row 2 (``phi_ddot``), its
    difference from the printed (2.6)-(2.7), and z' = (Lambda Omega x r e3)_1 for (2.8).
    """
    d = derive_ball()
    S = d["symbols"]
    phi, phid, phidd = _sym(r"\phi"), _sym(r"\dot\phi"), _sym(r"\ddot\phi")
    F1, F3 = _sym(r"F_{e,1}"), _sym(r"F_{e,3}")
    c, s_ = sp.cos(phi), sp.sin(phi)
    Lam = sp.Matrix([[c, 0, -s_], [0, 1, 0], [s_, 0, c]])
    Fe = sp.Matrix([F1, 0, F3])
    rules = {**dict(zip(S["Omega"], [0, -phid, 0])), **dict(zip(S["Omega_dot"], [0, -phidd, 0])),
             **dict(zip(S["Gamma"], Lam.T * sp.Matrix([0, 0, 1]))), **dict(zip(S["Gamma_F"], Lam.T * Fe)),
             S["zeta"][0][1]: 0, S["zeta"][1][1]: 0, S["zeta"][2][1]: 0}
    W_dot = sp.Matrix([0, -phidd, 0])
    residual = (d["A"] * W_dot - d["b"]).subs(rules)
    planar_rows = sp.simplify(sp.Matrix([residual[0], residual[2]]))
    # row 2 with d_2 and one mass term: the sum over i is linear in the mass terms, so the one-mass
    # numerator and denominator are the i-th terms of the paper's sums
    A22, b2 = sp.expand(d["A"][1, 1].subs(rules)), sp.expand(d["b"][1].subs(rules))
    phi_ddot = b2 / (-A22)
    r, g, m = S["r"], S["g"], S["m"]
    z1, z3 = S["zeta"][0][0], S["zeta"][0][2]
    p1, p3 = S["zeta"][1][0], S["zeta"][1][2]
    q1, q3 = S["zeta"][2][0], S["zeta"][2][2]
    td, tdd = S["theta_dot"], S["theta_ddot"]
    K = ((g + r * phid**2) * (z3 * s_ - z1 * c) + (r * c + z3) * (-2 * phid * td * p3 + td**2 * q1 + tdd * p1)
         - (r * s_ + z1) * (2 * phid * td * p1 + td**2 * q3 + tdd * p3))                               # (2.7)
    d2 = sp.Symbol("d_2", real=True)
    den = d2 + m * ((r * s_ + z1) ** 2 + (r * c + z3) ** 2)
    printed = (-r * F1 + m * K) / den                                                                      # (2.6)
    omega = Lam * sp.Matrix([0, -phid, 0])
    z_dot = omega.cross(r * sp.Matrix([0, 0, 1]))[0]
    return {"phi": phi, "phi_dot": phid, "phi_ddot_symbol": phidd, "Lambda": Lam, "rules": rules,
            "planar_rows": planar_rows, "numerator": sp.expand(b2), "denominator": sp.expand(-A22),
            "phi_ddot": phi_ddot, "K": K, "printed": printed,
            "phi_ddot_minus_printed": sp.simplify(sp.expand(phi_ddot - printed)),
            "z_dot": z_dot, "F_e": (F1, F3)}


def d_theta(expr):
    """Total derivative with respect to theta_i of an expression in the display symbols: the rail
    enters through zeta_i, zeta_i', zeta_i'' (each the theta_i-derivative of the previous one);
    theta_i', theta_i'', Omega, Gamma do not depend on theta_i."""
    z = display_symbols()["zeta"]
    out = 0 * expr
    for order in range(3):
        for k in range(3):
            out += sp.diff(expr, z[order][k]) * z[order + 1][k]
    return out
