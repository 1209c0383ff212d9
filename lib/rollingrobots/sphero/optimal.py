"""SymPy: the optimal control problem (22) by Pontryagin's principle, Ohsawa Sections 6.1--6.3.

q = (phi1, phi2, x1, x2), p = (gamma1, gamma2, p1, p2).  :func:`pontryagin` derives the
control Hamiltonian H_c, the maximizing control u* (and checks that H_c is strictly concave
in u), the Hamiltonian H = H_c(u*) (23) and the canonical equations (24).
:func:`involution_brackets` computes the six Poisson brackets of F1 = H, F2 = gamma1 + gamma2,
F3 = p1, F4 = p2 (complete integrability, Sec. 6.3).

>>> br = involution_brackets()
>>> sorted(set(br.values()))
[0]
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from rollingrobots import symbolic
from rollingrobots.sphero import derivation as d

__all__ = ["Q", "P", "pontryagin", "involution_brackets", "u_star_shift", "rhs_in_u_star",
           "codegen_functions"]

x1, x2 = sp.symbols("x1 x2", real=True)
gamma1, gamma2, p1, p2 = sp.symbols("gamma1 gamma2 p1 p2", real=True)
u1, u2 = sp.symbols("u1 u2", real=True)
Q = (d.phi1, d.phi2, x1, x2)
P = (gamma1, gamma2, p1, p2)
U = (u1, u2)


@lru_cache(maxsize=None)
def pontryagin():
    """H_c, u*, H (23) and the canonical vector field (24) on T*(S x R^2)."""
    A_R2 = d.connection_forms()["A_R2"]
    pvec = sp.Matrix([p1, p2])
    u = sp.Matrix(U)
    xdot = -A_R2 * u                                          # (15)
    Hc = (pvec.T * xdot)[0] + gamma1 * u1 + gamma2 * u2 - (u1**2 + u2**2) / 2
    grad = sp.Matrix([sp.diff(Hc, ui) for ui in U])
    hess = sp.hessian(Hc, U)
    if hess != -sp.eye(2):
        raise RuntimeError(f"H_c is not -|u|^2/2 + linear in u: Hessian {hess}")
    sol = sp.solve(list(grad), U, dict=True)[0]
    ustar = sp.Matrix([sol[u1], sol[u2]])
    H = Hc.subs(sol)
    qdot = sp.Matrix([sp.diff(H, pi) for pi in P])
    pdot = sp.Matrix([-sp.diff(H, qi) for qi in Q])
    return {"Hc": Hc, "u_star": ustar, "H": H, "qdot": qdot, "pdot": pdot,
            "rhs": sp.Matrix.vstack(qdot, pdot)}


@lru_cache(maxsize=None)
def involution_brackets() -> dict:
    """{F_i, F_j} for i < j (simplified); all zero means the four integrals are in involution."""
    H = pontryagin()["H"]
    F = {"F1": H, "F2": gamma1 + gamma2, "F3": p1, "F4": p2}
    out = {}
    names = list(F)
    for i in range(4):
        for j in range(i + 1, 4):
            out[f"{{{names[i]},{names[j]}}}"] = sp.simplify(symbolic.poisson_bracket(F[names[i]], F[names[j]], Q, P))
    return out


def u_star_shift(U) -> dict:
    """gamma_i -> U_i + (gamma_i - u*_i): the costates written with the symbols U = (u*_1, u*_2);
    the shift gamma_i - u*_i is free of gamma (Sec. 6.2).  The two shifts are simplified once per
    process (``_shifts``; a chapter asks for them and :func:`rhs_in_u_star` again, each
    simplify ~1 s); a new dict each call.

    >>> U = sp.symbols("U1 U2", real=True)
    >>> sh, back = u_star_shift(U), dict(zip(U, pontryagin()["u_star"]))
    >>> [sp.simplify(sh[g].subs(back) - g) for g in (gamma1, gamma2)]
    [0, 0]
    """
    return {g: U_i + s for g, U_i, s in zip((gamma1, gamma2), U, _shifts())}


@lru_cache(maxsize=None)
def _shifts() -> tuple:
    """(simplify(gamma_1 - u*_1), simplify(gamma_2 - u*_2)), free of gamma and of U."""
    pm = pontryagin()
    return tuple(sp.simplify(g - u) for g, u in zip((gamma1, gamma2), pm["u_star"]))


def rhs_in_u_star(U):
    """The derived (24) with u*_i kept as the symbols ``U``, in the paper's notation: exactly
    ``to_paper(sp.simplify(rhs.subs(u_star_shift(U))))`` (tests/test_ohsawa_optimal.py), whose
    simplify of the four trigonometric entries took ~6 s.  Once gamma is written with u*, each
    entry is a sum of products that ``expand`` collects, and ``to_paper`` factors it as simplify's
    result (the printed (24), already factored, is not: there simplify is kept)."""
    from rollingrobots.sphero.notation import to_paper

    f = pontryagin()["rhs"].subs(u_star_shift(U), simultaneous=True)
    return to_paper(f.applyfunc(sp.expand))


def codegen_functions():
    """What :mod:`rollingrobots.generated.sphero_optimal` contains."""
    from rollingrobots.codegen import Argument, Function

    pm = pontryagin()
    z = list(Q) + list(P)
    zarg = Argument("z", z, "state and costate (phi1, phi2, x1, x2, gamma1, gamma2, p1, p2)")
    par = Argument("params", list(d.PARAMETER_ORDER), "r, rho, h, w, I_s, J as in sphero_kinematics")
    rhs = pm["rhs"]
    src = "rollingrobots.sphero.optimal.pontryagin"
    fns = [
        Function("canonical_rhs", [zarg, par], rhs,
                 "The canonical equations (24): z' = (dH/dp, -dH/dq) for H of (23).", src),
        Function("canonical_jacobian", [zarg, par], rhs.jacobian(z),
                 "Jacobian d(z')/dz of (24) (for shooting and variational equations).", src),
        Function("hamiltonian", [zarg, par], pm["H"], "The Hamiltonian H of (23).", src),
        Function("optimal_control", [zarg, par], pm["u_star"],
                 "The maximizing control u* of Sec. 6.2: u_i = gamma_i - p . A_i^{R^2}(phi).", src),
    ]
    return "Pontryagin's principle for the optimal control problem (22), Ohsawa Sec. 6.2-6.3.", fns
