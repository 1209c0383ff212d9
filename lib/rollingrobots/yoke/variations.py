"""The variations of Fiori Sec. 3.2-3.4, carried out with SymPy (displayed step by step in the book).

* (45)-(48): with R_S(t, u) and delta Omega_S := R_S^T dR_S/du, the variation of Omega_S = R_S^T dR_S/dt
  is d(delta Omega_S)/dt + [Omega_S, delta Omega_S].  Derived with non-commuting symbols for the
  matrices: along R_S(t, u) = R_S(t) exp(u H(t)) to first order in u, Omega(u) = (1 - uH)(Omega(1 + uH) + u H').
* (50): the ad term moved onto the momentum, <Lambda, [Omega, H]> = <ad*_Omega Lambda, H> with
  ad*_Omega Lambda = [Lambda, Omega] (:func:`rollingrobots.yoke.euler_poincare.ad_star_rule`).
* (51): the advected gamma = R_S^T e_z varies by -delta Omega_S gamma.
* (52)-(56): <a, -H gamma> (in R^3) = -<gamma <> a, H> (trace pairing tr(A^T B)) with a <> b := -sigma(a b^T) (54),
  and the vector form (55) [[a x b]] = 2 a <> b.
* (58)-(63): the variation of v = R_S^T q' on the constraint (61) dq/du = r (dR_S/du) gamma:
  dv/du = r d(delta Omega gamma)/dt + r [Omega, delta Omega] gamma.

Each function returns SymPy expressions; the ``*_residual`` functions return the difference between
the two sides (zero when the paper's step holds), so the tests can check them and the book show them.
"""

from __future__ import annotations

import sympy as sp

from rollingrobots.symbolic import hat

__all__ = ["variation_of_omega", "variation_of_gamma", "diamond_residual", "diamond_vector_residual",
           "variation_of_v"]

# non-commuting symbols for the matrices of (45)-(48), (58)-(63)
Omega, H, Hdot, Gamma, Gammadot = sp.symbols(r"\Omega_S \delta\Omega_S \delta\dot\Omega_S \gamma \dot\gamma",
                                             commutative=False)
u, r = sp.symbols("u r")


def variation_of_omega():
    """(46)-(48): returns (Omega(u) to first order, d Omega/du at u = 0)."""
    # R(t, u) = R(t)(1 + u H(t)): Omega(u) = R(u)^T R(u)' with R^T R' = Omega, (1 + uH)^T = 1 - uH
    Omega_u = sp.expand((1 - u * H) * (Omega * (1 + u * H) + u * Hdot))
    return Omega_u, sp.expand(sp.diff(Omega_u, u).subs(u, 0))


def variation_of_gamma():
    """(51): gamma(u) = (R(1 + uH))^T e_z = (1 - uH) gamma; returns d gamma/du at u = 0."""
    return sp.expand(sp.diff((1 - u * H) * Gamma, u).subs(u, 0))


def _diamond(a, b):
    """a <> b := -sigma(a b^T) (54)."""
    M = a * b.T
    return -(M - M.T) / 2


def diamond_residual():
    """(52)-(56) with explicit vectors: <a, -hat(eta) gamma>_{R^3} + <gamma <> a, hat(eta)>, the trace
    pairing <A, B> = tr(A^T B) (zero: the step (56) holds for every a, gamma, eta)."""
    a = sp.Matrix(sp.symbols("a1:4", real=True))
    g = sp.Matrix(sp.symbols("gamma1:4", real=True))
    eta = sp.Matrix(sp.symbols("eta1:4", real=True))
    lhs = (a.T * (-hat(eta) * g))[0, 0]
    rhs = -(_diamond(g, a).T * hat(eta)).trace()
    return sp.expand(lhs - rhs)


def diamond_vector_residual():
    """(55): [[a x b]] - 2 a <> b (zero)."""
    a = sp.Matrix(sp.symbols("a1:4", real=True))
    b = sp.Matrix(sp.symbols("b1:4", real=True))
    return sp.expand(hat(a.cross(b)) - 2 * _diamond(a, b))


def variation_of_v():
    """(60)-(63): dv/du on the constraint.  Returns (the right-hand side of (62), its difference from
    (63) r (delta Omega gamma)' + r [Omega, delta Omega] gamma), with (delta Omega gamma)' expanded as
    H' gamma + H gamma'."""
    d_dt = Hdot * Gamma + H * Gammadot                        # d/dt (delta Omega gamma)
    rhs62 = -H * (r * Omega * Gamma) + Omega * (r * H * Gamma) + r * d_dt
    rhs63 = r * d_dt + r * (Omega * H - H * Omega) * Gamma
    return sp.expand(rhs62), sp.expand(rhs62 - rhs63)


def reduction_71_residual():
    """(66) + (70) => (71), with explicit time-dependent vectors gamma(t), p(t) = dl/dv, a(t) = dl/dgamma
    and omega(t) (Omega = [[omega]]).

    (66) is read as  d/dt Lambda - ad*_Omega Lambda = -gamma <> a + r p' <> gamma - r ad*_Omega(p <> gamma)
    - k Omega  (Lambda = dl/dOmega at v = r Omega gamma; the printed "ad*_Omega(dl/dv) <> gamma" taken as
    ad*_Omega(p <> gamma), which is what (65) has), and (70) as Lambda_c = Lambda + r gamma <> p.  Then
    d/dt Lambda_c - ad*_Omega Lambda_c = (66)'s right-hand side + r (d/dt(gamma <> p) - ad*_Omega(gamma <> p)),
    and the function returns that minus (71)'s right-hand side -gamma <> a + r gamma' <> p - k Omega: zero,
    because p' <> gamma + gamma <> p' = 0 and the ad* terms cancel.  Returns (the added term, the residual).
    """
    t, k = sp.symbols("t k_S", real=True)
    vec = lambda name: sp.Matrix([sp.Function(f"{name}_{i}")(t) for i in range(1, 4)])
    g, p, a, w = vec("gamma"), vec("p"), vec("a"), vec("omega")
    Om = hat(w)
    ad_star = lambda L: L * Om - Om * L                     # ad*_Omega Lambda = [Lambda, Omega] (50)
    rhs66 = -_diamond(g, a) + r * _diamond(p.diff(t), g) - r * ad_star(_diamond(p, g)) - k * Om
    added = r * (_diamond(g, p).diff(t) - ad_star(_diamond(g, p)))
    rhs71 = -_diamond(g, a) + r * _diamond(g.diff(t), p) - k * Om
    return added, sp.expand(rhs66 + added - rhs71)
