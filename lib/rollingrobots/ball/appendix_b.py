"""(2.3) by Euler-Poincare-Suslov reduction on SE(3): Putkaradze & Rogers, Appendix B, step by step.

The appendix rederives (2.3) in intrinsic coordinates g = (Lambda, z0) in SE(3), the body frame's
origin at m_0's centre of mass (CM).  This module carries out its steps with SymPy, one function
result per step, in the paper's notation, for m_0 and one generic mass m_i on its rail (the sums
over i are linear, so one generic term carries the derivation, as in :mod:`rollingrobots.ball.derivation`):

1. (B.4): the reduced Lagrangian l(Omega, Y0, V_i) with V_i = Omega xi_i + xi_i', where
   (Omega, Y0) in se(3) are the body angular and linear velocities of the CM, xi_i = zeta_i - zeta_0
   is m_i's position from the CM, and the se(3) action is (Omega, Y0) xi = Omega x xi + Y0;
2. (B.12), (B.13): ad (the matrix commutator), ad* as its dual (derived, not transcribed) and the
   diamond u <> xi = -(xi x u, u);
3. (B.8): Pi = dl/dOmega - sum_i dl/dV_i <> xi_i, the body angular momentum about the CM and the
   body linear momentum;
4. (B.11) with gravity: the Euler-Poincare-Suslov equations Pi' = ad*_Omega Pi + f + lambda alpha.
   Gravity breaks the SE(3) invariance that (B.8) assumes; the text names it an advected parameter
   but writes no term for it.  Here f is the virtual work of gravity and of F_e (applied at the
   geometric centre) pulled back to se(3)*; its rotational part is the heavy top's advected term
   dl/dGamma x Gamma.  The rolling constraint Y0 = Omega x s0 (s0 = r Gamma + zeta_0, contact
   point to CM) is three constraints, alpha^j = (-s0 x e_j, e_j), so lambda is a 3-vector;
5. (B.14)-(B.15): the two momentum balances, linear = -lambda and angular = s0 x lambda;
6. the elimination: s0 x (linear) + (angular) = 0 is free of lambda and linear in Omega', and equals
   minus the balance (D.6) of :func:`rollingrobots.ball.derivation.derive_ball` (the moment balance about the contact
   point), that is A Omega' - b of (2.3).

Time derivatives use Gamma' = Gamma x Omega and zeta_i^(p)' = theta_i' zeta_i^(p+1) (:func:`d_dt`).

>>> d = derive_appendix_b()
>>> d["minus_2_3"]
Matrix([
[0],
[0],
[0]])
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .derivation import derive_ball, display_symbols

__all__ = ["symbols_b", "se3_ad", "se3_ad_star", "se3_ad_star_printed", "diamond", "d_dt",
           "derive_appendix_b"]


def _vec(name, sub=None):
    """(name_1, name_2, name_3), or name_{sub,k} with a subscript ``sub`` (valid LaTeX either way)."""
    return sp.Matrix([sp.Symbol(f"{name}_{{{sub},{k}}}" if sub else f"{name}_{k}", real=True) for k in (1, 2, 3)])


def symbols_b() -> dict:
    """The display symbols of :func:`rollingrobots.ball.derivation.display_symbols` plus those of Appendix B: the body
    linear velocity Y0 of the CM (and its rate), m_0 with zeta_0, the multiplier lambda, the
    variations (Sigma, Psi), the velocity V_i of (B.4) and m_i's position xi_i from the CM.

    >>> sorted(k for k in symbols_b() if k.startswith("Y"))
    ['Y0', 'Y0_dot']
    """
    S = dict(display_symbols())
    S.update({"Y0": _vec("Y", "0"), "Y0_dot": _vec(r"\dot Y", "0"), "m0": sp.Symbol("m_0", positive=True),
              "zeta0": sp.Matrix([sp.Symbol(rf"\zeta_{{0,{k}}}", real=True) for k in (1, 2, 3)]),
              "lam": _vec(r"\lambda"), "Sigma": _vec(r"\Sigma"), "Psi": _vec(r"\Psi"), "V": _vec("V", "i"),
              "xi": _vec(r"\xi", "i")})
    return S


def se3_ad(a1, b1, a2, b2):
    """ad_(a1, b1)(a2, b2) = (a1 x a2, a1 x b2 - a2 x b1), the first line of (B.12) (the matrix
    commutator of the 4 x 4 matrices [[hat a, b], [0, 0]]; checked in tests/test_pr_appendix_b.py).

    >>> e = sp.eye(3)
    >>> se3_ad(e[:, 0], e[:, 1], e[:, 1], e[:, 2])[0].T
    Matrix([[0, 0, 1]])
    """
    return a1.cross(a2), a1.cross(b2) - a2.cross(b1)


def se3_ad_star(a1, b1, u, v):
    """ad*_(a1, b1)(u, v) derived as the dual of :func:`se3_ad`, <ad*_X mu, Y> = <mu, ad_X Y> (the
    definition after (B.8)): the gradient of the pairing in the second argument (Y = (a2, b2)).
    It is (u x a1 + v x b1, v x a1); the printed (B.12) has u x a1 in the second slot.

    >>> a1, b1, u, v = (symbols_b()[k] for k in ("Omega", "Y0", "Sigma", "Psi"))
    >>> hand = (u.cross(a1) + v.cross(b1), v.cross(a1))
    >>> [sp.expand(x - y) for x, y in zip(se3_ad_star(a1, b1, u, v), hand)]
    [Matrix([
    [0],
    [0],
    [0]]), Matrix([
    [0],
    [0],
    [0]])]
    """
    a2, b2 = _vec(r"\alpha", "2"), _vec(r"\beta", "2")
    ad_a, ad_b = se3_ad(a1, b1, a2, b2)
    pairing = (u.T * ad_a + v.T * ad_b)[0]
    grad = sp.Matrix([sp.diff(pairing, x) for x in list(a2) + list(b2)])
    return sp.expand(grad[:3, 0]), sp.expand(grad[3:, 0])


def se3_ad_star_printed(a1, b1, u, v):
    """ad* as printed in (B.12): (u x a1 + v x b1, u x a1) (errata-pr-b12: not the dual of ad).

    >>> e = sp.eye(3)
    >>> se3_ad_star_printed(e[:, 0], 0 * e[:, 0], e[:, 1], 0 * e[:, 0])[1].T
    Matrix([[0, 0, -1]])
    """
    return u.cross(a1) + v.cross(b1), u.cross(a1)


def diamond(u, xi):
    """u <> xi = -(xi x u, u) in se(3)*, (B.13): <u <> xi, (a, b)> = -<u, a x xi + b> (B.7).

    >>> e = sp.eye(3)
    >>> [c.T for c in diamond(e[:, 0], e[:, 1])]
    [Matrix([[0, 0, 1]]), Matrix([[-1, 0, 0]])]
    """
    return -xi.cross(u), -u


def d_dt(expr):
    """Total time derivative of an expression in the symbols of :func:`symbols_b` along a motion:
    Omega' = Omega_dot, Y0' = Y0_dot, Gamma' = Gamma x Omega (D.2), zeta_i^(p)' = theta_i'
    zeta_i^(p+1), theta_i'' = theta_ddot; zeta_0, m, r, g, d_k are constant.  theta_ddot itself
    must not occur (its rate is not a symbol).

    >>> S = symbols_b()
    >>> d_dt(S["theta_dot"] * S["zeta"][0][0])
    \\ddot\\theta_i*\\zeta_{i,1} + \\dot\\theta_i**2*\\zeta'_{i,1}
    """
    S = symbols_b()
    if sp.sympify(expr).has(S["theta_ddot"]):
        raise ValueError("d_dt: the expression contains theta_ddot, whose rate is not a symbol")
    Gdot = S["Gamma"].cross(S["Omega"])
    pairs = [(S["Omega"][k], S["Omega_dot"][k]) for k in range(3)]
    pairs += [(S["Y0"][k], S["Y0_dot"][k]) for k in range(3)]
    pairs += [(S["Gamma"][k], Gdot[k]) for k in range(3)]
    pairs += [(S["zeta"][p][k], S["theta_dot"] * S["zeta"][p + 1][k]) for p in range(3) for k in range(3)]
    pairs += [(S["theta_dot"], S["theta_ddot"])]
    return expr.applyfunc(lambda e: sum(sp.diff(e, x) * dx for x, dx in pairs)) if hasattr(expr, "applyfunc") \
        else sum(sp.diff(expr, x) * dx for x, dx in pairs)


@lru_cache(maxsize=None)
def derive_appendix_b() -> dict:
    """(B.4) -> (B.8) -> (B.11) -> (B.14)-(B.15) -> (2.3) for m_0 and one generic m_i; see the
    module docstring.  Returns SymPy matrices:

    ``l`` (B.4) in the independent velocities (Omega, Y0, V_i), ``V`` the V_i of (B.4),
    ``ad_star_general`` (the dual of ad in symbols (alpha_1, beta_1), (u, v)) and
    ``ad_star_printed_minus_derived`` ((B.12) as printed minus it), ``Pi`` (angular, linear) of
    (B.8) and ``Pi_minus_momenta`` (Pi minus (I Omega + m_i xi_i x V_i, m_0 Y0 + m_i V_i), zero),
    ``ad_star_Pi`` (derived dual), ``f_gravity``, ``f_external`` and ``advected`` (dl/dGamma x
    Gamma, to compare with the rotational part of ``f_gravity``), ``alpha_lambda`` = lambda alpha
    of (B.11), ``Pi_dot`` on the constraint Y0 = Omega x s0, ``angular_balance`` and
    ``linear_balance`` of (B.14), ``lambda_eliminated`` = s0 x linear + angular, ``A``, ``b`` (it
    is A Omega' - b, signs as in (2.3)), ``minus_2_3`` = ``lambda_eliminated`` + (D.6) of
    :func:`rollingrobots.ball.derivation.derive_ball` summed over m_0 and m_i (zero), the same with the printed
    ad* of (B.12) (``minus_2_3_printed_ad_star``, not zero), and ``multiplier`` = lambda from the
    linear balance (the contact force; lambda . Gamma is the normal force N).
    """
    S = symbols_b()
    W, Y, Wd = S["Omega"], S["Y0"], S["Omega_dot"]
    G, GF, I, r, g = S["Gamma"], S["Gamma_F"], S["I"], S["r"], S["g"]
    m, m0, z0 = S["m"], S["m0"], S["zeta0"]
    zeta, zeta_p = S["zeta"][0], S["zeta"][1]
    # m_i from the CM (body frame at the CM): the symbol xi_i for the displays, zeta_i - zeta_0 from
    # (B.14) on, before any time derivative (xi_i' = theta_i' zeta_i' since zeta_0 is constant)
    xi = S["xi"]
    to_zeta = dict(zip(xi, zeta - z0))
    xi_dot = S["theta_dot"] * zeta_p
    Vs = S["V"]
    # (B.4): l with the velocities independent; m_0 is the rigid body at the CM
    l_B4 = ((W.T * I * W)[0] + m0 * (Y.T * Y)[0] + m * (Vs.T * Vs)[0]) / 2
    V = W.cross(xi) + Y + xi_dot                       # (Omega, Y0) xi + xi' : the action on V = R^3
    # (B.8): Pi = dl/d(Omega, Y0) - dl/dV_i <> xi_i
    dl_dOmega = sp.Matrix([sp.diff(l_B4, x) for x in W]), sp.Matrix([sp.diff(l_B4, x) for x in Y])
    dl_dV = sp.Matrix([sp.diff(l_B4, x) for x in Vs])
    dia = diamond(dl_dV, xi)
    sub_V = dict(zip(Vs, V))
    Pi = tuple(sp.expand((a - b).subs(sub_V)) for a, b in zip(dl_dOmega, dia))
    # what Pi is physically: the angular momentum about the CM and the linear momentum, in the body
    momenta = (I * W + m * xi.cross(V), m0 * Y + m * V)
    Pi_minus_momenta = tuple(sp.expand(p - q) for p, q in zip(Pi, momenta))
    # virtual work of gravity (potential g (m_0 + m_i) e3 . z0 + g m_i e3 . Lambda xi_i) and of F_e
    # at the geometric centre (body position -zeta_0), with delta(Lambda w) = Lambda (Sigma x w),
    # delta z0 = Lambda Psi and e3 . Lambda w = Gamma . w: the coefficients of (Sigma, Psi)
    Sig, Psi = S["Sigma"], S["Psi"]
    dU = g * (m0 * (G.T * Psi)[0] + m * (G.T * (Sig.cross(xi) + Psi))[0])
    dWe = (GF.T * (Psi + Sig.cross(-z0)))[0]

    def coeff(e):
        return (sp.Matrix([sp.diff(e, x) for x in Sig]), sp.Matrix([sp.diff(e, x) for x in Psi]))

    f_g = tuple(-c for c in coeff(dU))
    f_e = coeff(dWe)
    # the heavy top's advected term for the potential part -g m_i Gamma . xi_i of the Lagrangian
    l_pot = -g * m * (G.T * xi)[0]
    advected = sp.Matrix([sp.diff(l_pot, x) for x in G]).cross(G)
    advected_minus_gravity = sp.expand(advected - f_g[0])
    s0 = r * G + z0
    lam = S["lam"]
    alpha_lam = (-s0.cross(lam), lam)                 # sum_j lambda_j alpha^j, alpha^j = (-s0 x e_j, e_j)
    # on the constraint Y0 = Omega x s0 (it holds along the motion, so it may be used before d/dt)
    on_c = dict(zip(Y, W.cross(s0)))
    Pi_c = tuple(sp.expand(p.subs(to_zeta).subs(on_c)) for p in Pi)
    Pi_dot = tuple(sp.expand(d_dt(p)) for p in Pi_c)

    def balances(ad_star):
        ads = ad_star(W, W.cross(s0), *Pi_c)
        ang = sp.expand(-Pi_dot[0] + ads[0] + f_g[0].subs(to_zeta) + f_e[0])
        lin = sp.expand(-Pi_dot[1] + ads[1] + f_g[1].subs(to_zeta) + f_e[1])
        return ads, ang, lin

    ads, ang, lin = balances(se3_ad_star)
    elim = sp.expand(s0.cross(lin) + ang)
    # elim = A Omega' - b, signed as (2.3): A = sum_i m_i hat(s_i)^2 - I
    A = sp.expand(elim.jacobian(Wd))
    b = sp.expand(-elim.subs({w: 0 for w in Wd}))
    # (D.6) of the book's route for m_0 (static, at zeta_0) and m_i, the body counted once
    dB = derive_ball()
    static = {m: m0, S["theta_dot"]: 0, S["theta_ddot"]: 0,
              **{S["zeta"][0][k]: z0[k] for k in range(3)}}
    body = I * Wd + W.cross(I * W) - r * G.cross(GF)
    D6 = dB["balance"] + dB["balance"].subs(static, simultaneous=True) - body
    minus = sp.expand(elim + D6)
    _, ang_p, lin_p = balances(se3_ad_star_printed)
    minus_printed = sp.expand(s0.cross(lin_p) + ang_p + D6)
    # (B.12) in general symbols: the derived dual of ad, and the printed form minus it
    a1, b1, u, v = _vec(r"\alpha", "1"), _vec(r"\beta", "1"), _vec("u"), _vec("v")
    ad_star_general = se3_ad_star(a1, b1, u, v)
    printed_minus = tuple(sp.expand(x - y) for x, y in zip(se3_ad_star_printed(a1, b1, u, v), ad_star_general))
    return {
        "Pi_minus_momenta": Pi_minus_momenta, "ad_star_general": ad_star_general,
        "ad_star_printed_minus_derived": printed_minus, "ad_star_symbols": (a1, b1, u, v),
        "symbols": S, "xi": xi, "xi_to_zeta": to_zeta, "s0": s0, "l": l_B4, "V": V,
        "dl_dOmega": dl_dOmega, "diamond": dia,
        "Pi": Pi, "Pi_on_constraint": Pi_c, "Pi_dot": Pi_dot, "ad_star_Pi": ads,
        "f_gravity": f_g, "f_external": f_e, "advected": advected,
        "advected_minus_gravity": advected_minus_gravity, "alpha_lambda": alpha_lam,
        "angular_balance": ang, "linear_balance": lin, "lambda_eliminated": elim, "A": A, "b": b,
        "D6": D6, "minus_2_3": minus, "minus_2_3_printed_ad_star": minus_printed,
        "multiplier": -lin,
    }
