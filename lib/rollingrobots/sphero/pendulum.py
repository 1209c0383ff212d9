"""SymPy: Ohsawa Sec. 6.4 step by step -- the reduction (26)-(31) of the extremals to a pendulum,
and the two cases of its solution (Theorem 6.1).

Every step starts from the canonical equations (24) as derived by
:func:`rollingrobots.sphero.optimal.pontryagin` (not from the printed (24)) and returns what it
derived together with the check that it equals the closed form shown in the chapter:

1. :func:`new_variables` -- p = |p|(cos delta, sin delta), gamma~_i := u*_i
   = gamma_i - (r rho / 2h)|p| sin(c phi_2 - delta), and phi_1 = phi1 + phi2, phi_2 = phi1 - phi2 (25);
2. :func:`hamiltonian_26` -- H = gamma~_i^2 / 2 = ((gamma~_1 + gamma~_2)^2 + (gamma~_1 - gamma~_2)^2) / 4 (26);
3. :func:`angle_equations` -- (27)-(28), and the time derivative of (gamma~_1 + gamma~_2) /
   (gamma~_1 - gamma~_2) = cot theta along (24), which gives theta' = c a cos(c phi_2 - delta) (29a);
4. :func:`energy_equation` -- (29a)^2 + c^2 (29b)^2: theta'^2 = c^2 (a^2 - 4 (sqrt H cos theta - sigma_1)^2);
5. :func:`half_angle_substitution` -- with T = tan(theta/2) the energy equation factors as
   c^2 (L + U T^2)(M + N T^2) / (1 + T^2)^2; tan(vartheta/2) = K tan(theta/2) with K^2 = U / L (30)
   turns it into vartheta'^2 = 2 (E + A cos vartheta) (31), E and A read off as coefficients;
6. :func:`center_quadrature` -- x' as an explicit function of theta, theta' (the quadrature for x);
7. :func:`pendulum_cases` -- the ansatz sin(vartheta/2) = k sn(lambda t + s_0 | m) in (31);
   matching coefficients gives exactly two families, k^2 = (E + A)/(2A), m = k^2, lambda^2 = A
   (libration, needs E < A) and k^2 = 1, m = 2A/(E + A), lambda^2 = (E + A)/2 (rotation, needs
   E > A).  The Jacobi functions enter only through sn' = cn dn, cn^2 = 1 - sn^2,
   dn^2 = 1 - m sn^2 (DLMF 22.13.1, 22.6.1).

>>> cases = pendulum_cases()
>>> sorted(c["case"] for c in cases)
['oscillating', 'rotating']
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from rollingrobots.sphero import derivation as d
from rollingrobots.sphero import notation as N
from rollingrobots.sphero import optimal

__all__ = ["SYMBOLS", "LATEX_NAMES", "new_variables", "hamiltonian_26", "angle_equations",
           "energy_equation", "half_angle_substitution", "center_quadrature", "pendulum_cases"]

pnorm = sp.Symbol("|p|", positive=True)
delta, theta, vartheta = sp.symbols("delta theta vartheta", real=True)
H, a = sp.symbols("H a", positive=True)
sigma1, sigma2 = sp.symbols("sigma1 sigma2", real=True)
gt1, gt2 = sp.symbols("gammat1 gammat2", real=True)
Phi1, Phi2 = sp.symbols("Phi1 Phi2", real=True)           # Ohsawa's phi_1, phi_2 of (20), (25)
theta_dot, vartheta_dot = sp.symbols("thetadot varthetadot", real=True)
T, Tt = sp.symbols("T Ttilde", real=True)                  # tan(theta/2), tan(vartheta/2)
E, A = sp.symbols("E A", real=True)
L, U, M, Nn, K = sp.symbols("L U M N K", positive=True)
t, s0, lam, k2, m = sp.symbols("t s_0 lambda k2 m", real=True)
sn, cn, dn = sp.symbols("sn cn dn", real=True)
y = sp.Symbol("y", real=True)                              # sin(vartheta / 2)

SYMBOLS = dict(pnorm=pnorm, delta=delta, theta=theta, vartheta=vartheta, H=H, a=a, sigma1=sigma1,
               sigma2=sigma2, E=E, A=A, K=K)

#: LaTeX names of the Sec. 6 symbols (together with :data:`notation.LATEX_NAMES`).
LATEX_NAMES = dict(N.LATEX_NAMES)
LATEX_NAMES.update({
    pnorm: r"|\mathbf p|", delta: r"\delta", theta: r"\theta", vartheta: r"\vartheta",
    sigma1: r"\sigma_1", sigma2: r"\sigma_2", gt1: r"\tilde\gamma_1", gt2: r"\tilde\gamma_2",
    Phi1: r"\phi_1", Phi2: r"\phi_2", theta_dot: r"\dot\theta", vartheta_dot: r"\dot\vartheta",
    T: "T", Tt: r"\tilde T", Nn: "N", k2: "k^2",
    lam: r"\lambda", s0: "s_0", sn: r"\operatorname{sn}", cn: r"\operatorname{cn}",
    dn: r"\operatorname{dn}", y: r"\sin\tfrac{\vartheta}{2}",
    optimal.gamma1: r"\gamma_1", optimal.gamma2: r"\gamma_2", optimal.p1: "p_1", optimal.p2: "p_2",
    optimal.x1: "x_1", optimal.x2: "x_2", optimal.u1: "u_1", optimal.u2: "u_2",
})

Z = list(optimal.Q) + list(optimal.P)


def _zero(expr) -> bool:
    """expr == 0 identically: exactly when expand finds it, else at random rational points to
    30 digits (:func:`notation._same`; trigonometric identities ``simplify`` is slow to find)."""
    e = sp.sympify(expr)
    if isinstance(e, sp.MatrixBase):
        return all(_zero(x) for x in e)
    return N._same(e, sp.Integer(0))


def _polar(expr):
    """p = |p| (cos delta, sin delta) and psi written as c phi_2 (Phi2), in the paper's notation."""
    e = N.to_paper(sp.sympify(expr).subs({optimal.p1: pnorm * sp.cos(delta), optimal.p2: pnorm * sp.sin(delta)}))
    return e.subs(N.PSI, N.C * Phi2)


def _ddt(f):
    """Time derivative of f(z) along the derived canonical equations (24)."""
    rhs = optimal.pontryagin()["rhs"]
    return sum((sp.diff(f, zk) * rk for zk, rk in zip(Z, rhs)), sp.Integer(0))


@lru_cache(maxsize=None)
def new_variables() -> dict:
    """gamma~_i := u*_i in polar costate coordinates; the check that it is the printed form."""
    u = optimal.pontryagin()["u_star"]
    claimed = [g - d.r * d.rho / (2 * d.h) * pnorm * sp.sin(N.C * Phi2 - delta)
               for g in (optimal.gamma1, optimal.gamma2)]
    derived = [_polar(u[i]) for i in range(2)]
    ok = all(_zero(N.from_paper(dv - cl).subs(Phi2, d.phi1 - d.phi2)) for dv, cl in zip(derived, claimed))
    if not ok:
        raise RuntimeError(f"gamma~ is not gamma - (r rho/2h)|p| sin(c phi_2 - delta): {derived}")
    return {"gamma_tilde": sp.Matrix(claimed), "u_star": u, "ok": ok}


@lru_cache(maxsize=None)
def hamiltonian_26() -> dict:
    """(26): H of (23) in terms of gamma~ (an identity in gamma~_1, gamma~_2)."""
    Hd = optimal.pontryagin()["H"]
    u = optimal.pontryagin()["u_star"]
    half_sum = (u[0] ** 2 + u[1] ** 2) / 2
    ok = _zero(Hd - half_sum)
    form = ((gt1 + gt2) ** 2 + (gt1 - gt2) ** 2) / 4
    ok = ok and _zero(form - (gt1**2 + gt2**2) / 2)
    rhs = optimal.pontryagin()["rhs"]
    Phi_dot = sp.Matrix([rhs[0] + rhs[1], rhs[0] - rhs[1]])   # phi_1' = gamma~_1 + gamma~_2, ...
    ok = ok and _zero(Phi_dot - sp.Matrix([u[0] + u[1], u[0] - u[1]]))
    return {"H": form, "Phi_dot": sp.Matrix([gt1 + gt2, gt1 - gt2]), "ok": ok}


def _raw(claimed):
    """A closed form in the paper's notation (c, Phi2, a) written out in the raw parameters and
    wheel angles, as the derived expressions are (inverse of :func:`_polar` up to the polar p)."""
    return N.from_paper(claimed.subs(a, d.r * d.rho * pnorm / d.h)).subs(Phi2, d.phi1 - d.phi2)


@lru_cache(maxsize=None)
def angle_equations() -> dict:
    """(27)-(29): the angle theta, its rate theta' (29a) derived along (24), and (29b).

    Each derived expression (in polar p, raw parameters) is compared with the claimed closed
    form written out in the same raw terms (``_raw``); the derived side is not first put
    into the paper's notation (:func:`rollingrobots.sphero.notation.to_paper`), whose
    simplification of these long rational functions cost ~20 s and was shown nowhere: the
    check is the same identity."""
    u = optimal.pontryagin()["u_star"]
    s, dlt = u[0] + u[1], u[0] - u[1]
    pol = {optimal.p1: pnorm * sp.cos(delta), optimal.p2: pnorm * sp.sin(delta)}
    a_def = d.r * d.rho * pnorm / d.h
    # (27): gamma~_1 + gamma~_2 = 2 sigma_1 - a sin(c phi_2 - delta), gamma~_1 - gamma~_2 = 2 sigma_2
    sum27 = s.subs(pol)
    claimed_sum = 2 * sigma1 - a * sp.sin(N.C * Phi2 - delta)
    chk = sum27 - _raw(claimed_sum).subs(sigma1, (optimal.gamma1 + optimal.gamma2) / 2)
    ok = _zero(chk) and _zero(dlt - (optimal.gamma1 - optimal.gamma2))
    # d/dt (gamma~_1 - gamma~_2) along (24): the paper's intermediate step
    claimed_ddt_diff = N.C * a * (gt1 + gt2) * sp.cos(N.C * Phi2 - delta)
    ok = ok and _zero(_ddt(dlt).subs(pol) - _raw(claimed_ddt_diff).subs(gt1, sum27 - gt2))
    # cot theta = (gamma~_1 + gamma~_2) / (gamma~_1 - gamma~_2), so theta' = -sin^2(theta) d/dt cot theta
    cot = s / dlt
    sin2 = dlt**2 / (s**2 + dlt**2)                        # (27): sin theta = dlt / (2 sqrt H)
    ddt_cot = _ddt(cot)
    claimed = N.C * a * sp.cos(N.C * Phi2 - delta)
    ok = ok and _zero((-sin2 * ddt_cot).subs(pol) - _raw(claimed))
    # the paper's form of d/dt cot theta: -(4H / (gamma~_1 - gamma~_2)^2) c a cos(c phi_2 - delta)
    claimed_cot = -4 * H / (gt1 - gt2) ** 2 * N.C * a * sp.cos(N.C * Phi2 - delta)
    ok = ok and _zero(ddt_cot.subs(pol) - _raw(claimed_cot).subs(
        {H: (s**2 + dlt**2).subs(pol) / 4}).subs({gt1: dlt.subs(pol), gt2: 0}))
    return {
        "eq27a": sp.Eq(gt1 + gt2, claimed_sum), "eq27a_rhs": 2 * sp.sqrt(H) * sp.cos(theta),
        "eq27b": sp.Eq(gt1 - gt2, 2 * sigma2), "eq27b_rhs": 2 * sp.sqrt(H) * sp.sin(theta),
        "eq28": sp.Matrix([2 * sp.sqrt(H) * sp.cos(theta), 2 * sp.sqrt(H) * sp.sin(theta)]),
        "ddt_gamma_diff": claimed_ddt_diff, "ddt_cot_theta": claimed_cot,
        "eq29a": claimed, "eq29b": (sp.Eq(2 * (sp.sqrt(H) * sp.cos(theta) - sigma1),
                                          -a * sp.sin(N.C * Phi2 - delta))),
        "a": a_def, "ok": ok,
    }


@lru_cache(maxsize=None)
def energy_equation() -> dict:
    """theta'^2 = c^2 (a^2 - 4 (sqrt H cos theta - sigma_1)^2): (29a)^2 + c^2 (29b)^2, cos^2 + sin^2 = 1."""
    X = sp.Symbol("X")                 # c phi_2 - delta
    c = N.C
    lhs = (c * a * sp.cos(X)) ** 2 + c**2 * (-a * sp.sin(X)) ** 2          # theta'^2 + c^2 (2(...))^2
    total = sp.trigsimp(lhs)
    rhs = c**2 * (a**2 - 4 * (sp.sqrt(H) * sp.cos(theta) - sigma1) ** 2)
    return {"sum_of_squares": total, "theta_dot_sq": rhs, "ok": _zero(total - c**2 * a**2)}


@lru_cache(maxsize=None)
def half_angle_substitution() -> dict:
    """(30)-(31): T = tan(theta/2) factors the energy equation; K^2 = U/L makes it a pendulum.

    ``factored_named`` and ``general_K_named`` are ``factored`` and ``general_K`` with the four
    coefficients written as the symbols L, U, M, N (checked equal after substituting back)."""
    c = N.C
    rhs = energy_equation()["theta_dot_sq"]
    cos_th = (1 - T**2) / (1 + T**2)
    in_T = sp.factor(sp.together(rhs.subs(sp.cos(theta), cos_th)))
    Lx, Ux = a - 2 * (sp.sqrt(H) - sigma1), a + 2 * (sp.sqrt(H) + sigma1)
    Mx, Nx = a + 2 * (sp.sqrt(H) - sigma1), a - 2 * (sp.sqrt(H) + sigma1)
    factored = c**2 * (Lx + Ux * T**2) * (Mx + Nx * T**2) / (1 + T**2) ** 2
    ok = _zero(in_T - factored)
    # the same with the four coefficients as named symbols, for display (a line of the page)
    named = {L: Lx, U: Ux, M: Mx, Nn: Nx}
    factored_named = c**2 * (L + U * T**2) * (M + Nn * T**2) / (1 + T**2) ** 2
    # vartheta = 2 atan(K tan(theta/2)): d vartheta / d theta = K (1 + T^2) / (1 + K^2 T^2)
    Ksym = sp.Symbol("K", positive=True)
    dvt_dth = sp.simplify(sp.diff(2 * sp.atan(Ksym * sp.tan(theta / 2)), theta).subs(sp.tan(theta / 2), T))
    ok = ok and _zero(dvt_dth - Ksym * (1 + T**2) / (1 + Ksym**2 * T**2))
    general = sp.simplify((dvt_dth**2 * factored).subs(T, Tt / Ksym))
    general_named = sp.factor((dvt_dth**2 * factored_named).subs(T, Tt / Ksym))
    ok = ok and _zero(general_named.subs(named) - general)
    Kval = sp.sqrt(Ux / Lx)
    vt_sq = sp.simplify((dvt_dth**2 * factored).subs(Ksym, Kval).subs(T, Tt / Kval))
    Cv = sp.Symbol("C_v")               # cos vartheta = (1 - Tt^2) / (1 + Tt^2)
    in_cos = sp.simplify(vt_sq.subs(Tt, sp.sqrt((1 - Cv) / (1 + Cv))))
    poly = sp.Poly(sp.expand(in_cos), Cv)
    if poly.degree() != 1:
        raise RuntimeError(f"vartheta'^2 is not linear in cos(vartheta): {in_cos}")
    sH = sp.Symbol("sH", positive=True)
    E_d = sp.factor(sp.cancel((poly.coeff_monomial(1) / 2).subs(H, sH**2))).subs(sH, sp.sqrt(H))
    A_d = sp.factor(sp.cancel((poly.coeff_monomial(Cv) / 2).subs(H, sH**2))).subs(sH, sp.sqrt(H))
    E_pr = c**2 / 2 * (a**2 + 4 * (H - sigma1**2))
    A_pr = 2 * c**2 * a * sp.sqrt(H)
    ok = ok and _zero(E_d - E_pr) and _zero(A_d - A_pr)
    return {"cos_theta": cos_th, "factored": factored, "L": Lx, "U": Ux, "M": Mx, "N": Nx,
            "factored_named": factored_named, "general_K_named": general_named,
            "dvartheta_dtheta": dvt_dth, "general_K": general, "K": Kval,
            "vartheta_dot_sq": vt_sq, "in_cos_vartheta": in_cos,
            "E": E_d, "A": A_d, "eq31": 2 * (E + A * sp.cos(vartheta)), "ok": ok}


@lru_cache(maxsize=None)
def center_quadrature() -> dict:
    """x' along an extremal as a function of theta, theta' (from (24), (28), (29a), (29b))."""
    c = N.C
    # x' = -A_i^{R^2} u*_i = (r rho / 2h)(u1 + u2)(-sin c phi_2, cos c phi_2) (derived (24))
    xdot = _polar(optimal.pontryagin()["rhs"][2:4, 0])
    X = sp.Symbol("X")
    sinX = -2 * (sp.sqrt(H) * sp.cos(theta) - sigma1) / a        # (29b)
    cosX = theta_dot / (c * a)                                     # (29a)
    rot = {sp.sin(c * Phi2): sinX * sp.cos(delta) + cosX * sp.sin(delta),
           sp.cos(c * Phi2): cosX * sp.cos(delta) - sinX * sp.sin(delta)}
    s_u = sp.Symbol("S_u")
    # u1 + u2 = phi_1' = 2 sqrt H cos theta (28)
    claimed = d.r * d.rho / (2 * d.h) * 2 * sp.sqrt(H) * sp.cos(theta) * sp.Matrix(
        [-(sinX * sp.cos(delta) + cosX * sp.sin(delta)), cosX * sp.cos(delta) - sinX * sp.sin(delta)])
    # check the structure x' = (r rho/2h)(u1 + u2)(-sin psi, cos psi) on the derived field
    u = optimal.pontryagin()["u_star"]
    struct = optimal.pontryagin()["rhs"][2:4, 0] - d.r * d.rho / (2 * d.h) * (u[0] + u[1]) * sp.Matrix(
        [-sp.sin(d.spin_constraint_solution()["psi"]), sp.cos(d.spin_constraint_solution()["psi"])])
    ok = _zero(struct)
    return {"xdot": xdot, "xdot_theta": sp.simplify(claimed), "sin_X": sinX, "cos_X": cosX, "ok": ok}


@lru_cache(maxsize=None)
def pendulum_cases() -> list[dict]:
    """Solve (31) by the ansatz y = sin(vartheta/2) = k sn(lambda t + s_0 | m); both families.

    With cos vartheta = 1 - 2 y^2, (31) gives y'^2 = (1 - y^2) vartheta'^2 / 4
    = (1 - y^2)((E + A)/2 - A y^2).  For y = k sn(u | m), u = lambda t + s_0,
    y'^2 = k^2 lambda^2 cn^2 dn^2 = k^2 lambda^2 (1 - sn^2)(1 - m sn^2); equating the
    coefficients of sn^0, sn^2, sn^4 gives three equations for (k^2, lambda^2, m).
    """
    ydot_sq_pend = (1 - y**2) * (2 * (E + A * (1 - 2 * y**2))) / 4
    lam2 = sp.Symbol("lambda2", positive=True)
    lhs = k2 * lam2 * (1 - sn**2) * (1 - m * sn**2)              # (k sn)'^2 with sn' = cn dn
    rhs = ydot_sq_pend.subs(y**2, k2 * sn**2)
    rhs = sp.expand(ydot_sq_pend.subs(y, sp.sqrt(k2) * sn))
    eqs = sp.Poly(sp.expand(lhs - rhs), sn).all_coeffs()
    sols = sp.solve([e for e in eqs if e != 0], [k2, lam2, m], dict=True)
    out = []
    for s in sols:
        kk, ll, mm = (sp.factor(s[k2]), sp.factor(s[lam2]), sp.factor(s[m]))
        case = "rotating" if kk == 1 else "oscillating"
        need = "E > A" if case == "rotating" else "E < A"
        # the solution: sin(vartheta/2) = k sn(sqrt(lambda^2) t + s_0 | m); check it satisfies (31)
        S = sp.sqrt(kk) * sn
        vt_dot_sq = 4 * kk * ll * cn**2 * dn**2 / (1 - S**2)       # vartheta'^2 = 4 y'^2 / (1 - y^2)
        resid = sp.simplify(vt_dot_sq.subs({cn**2: 1 - sn**2, dn**2: 1 - mm * sn**2})
                            - 2 * (E + A * (1 - 2 * S**2)))
        out.append({"case": case, "k2": kk, "lambda2": ll, "m": mm, "needs": need,
                    "solution": sp.Eq(sp.sin(vartheta / 2), sp.sqrt(kk) * sp.Function("sn")(
                        sp.sqrt(ll) * t + s0, mm)),
                    "residual": resid})
    if sorted(o["case"] for o in out) != ["oscillating", "rotating"]:
        raise RuntimeError(f"expected one libration and one rotation family, got {sols}")
    return out
