"""SymPy: the controlled equations of the rolling disk, Putkaradze & Rogers (3.18)-(3.28).

For n masses on arbitrary rails: the rails enter through undefined functions zeta_{i,1}(theta_i),
zeta_{i,3}(theta_i) whose derivatives up to the third are replaced by symbols after all
differentiation, so the generated code takes the rail values (and derivatives up to the fourth, which the
Jacobian needs) at the nodes as inputs and works for any rail shape.

x = (theta (n), theta' (n), phi, phi'), u = theta'' (n), lambda (2n + 2).  Derived here:
kappa (2.6)/(3.21)-(3.22), H (3.20), H_u (3.23), H_uu (3.24)-(3.25), pi (3.26), the regular
Hamiltonian (3.27) and the TPBVP right-hand side of (3.28), x' = H_lambda(pi), lambda' = -H_x(pi)
(on H_u = 0 the envelope theorem gives H^_x = H_x), with its Jacobian.

>>> d = derive(1)
>>> d["H_uu"]
Matrix([[gamma1]])
"""

from __future__ import annotations

import time
from functools import lru_cache

import sympy as sp

from rollingrobots.codegen import Argument, Function

__all__ = ["derive", "codegen_functions", "latex_names"]

_PRIMES = ["", "'", "''", "'''", "''''"]


def latex_names(d: dict) -> dict:
    """LaTeX names of the derivation's symbols (for ``bookutils.set_symbol_names``): the paper's
    theta_i, dot theta_i, phi, lambda_k, m_i, zeta_{0,k}, F_{e,1}, and zeta^(k)_{i,c} for the
    symbol Z{i}_{c}_{k} = d^k zeta_{i,c} / d theta_i^k (mass i, component c, order k)."""
    s = d["symbols"]
    n = len(s["theta"])
    names = {s["phi"]: r"\phi", s["phid"]: r"\dot\phi", s["Fe1"]: r"F_{e,1}", s["d2"]: "d_2"}
    for i in range(n):
        names[s["theta"][i]] = r"\theta_{%d}" % (i + 1)
        names[s["thetad"][i]] = r"\dot\theta_{%d}" % (i + 1)
        names[s["u"][i]] = r"u_{%d}" % (i + 1)
        names[s["gamma"][i]] = r"\gamma_{%d}" % (i + 1)
        for k in range(5):
            for c, sym in zip((1, 3), s["Z"][i][k]):
                names[sym] = r"\zeta%s_{%d,%d}" % (_PRIMES[k], i + 1, c)
    for k, lam in enumerate(s["lam"]):
        names[lam] = r"\lambda_{%d}" % (k + 1)
    for i, mi in enumerate(s["m"]):
        names[mi] = r"m_{%d}" % i
    names[s["zeta0"][0]], names[s["zeta0"][1]] = r"\zeta_{0,1}", r"\zeta_{0,3}"
    names.update({s["z_a"]: "z_a", s["phi_a"]: r"\phi_a", s["z_d"]: "z_d"})
    return names


@lru_cache(maxsize=None)
def derive(n: int) -> dict:
    """All symbolic objects of Sec. 3.1 for n masses; ``seconds`` records how long it took."""
    if int(n) != n or n < 1:
        raise ValueError(f"n = {n!r} is out of range (valid range: integer >= 1)")
    t0 = time.perf_counter()
    th = sp.symbols(f"theta1:{n + 1}", real=True)
    thd = sp.symbols(f"thetad1:{n + 1}", real=True)
    u = sp.symbols(f"u1:{n + 1}", real=True)
    phi, phid = sp.symbols("phi phid", real=True)
    lam = sp.symbols(f"lambda1:{2 * n + 3}", real=True)
    r, g, d2, Fe1 = sp.symbols("r g d2 F_e1", real=True)
    m = sp.symbols(f"m0:{n + 1}", positive=True)
    alpha, beta, delta, z_a, phi_a, z_d = sp.symbols("alpha beta delta z_a phi_a z_d", real=True)
    gam = sp.symbols(f"gamma1:{n + 1}", positive=True)
    z01, z03 = sp.symbols("zeta0_1 zeta0_3", real=True)
    # rails as undefined functions of their own parameter
    F1 = [sp.Function(f"zeta{i + 1}_1")(th[i]) for i in range(n)]
    F3 = [sp.Function(f"zeta{i + 1}_3")(th[i]) for i in range(n)]
    Z = [[sp.Symbol(f"Z{i + 1}_{c}_{k}", real=True) for c in (1, 3)] for i in range(n) for k in range(5)]
    Zs = {i: {k: Z[i * 5 + k] for k in range(5)} for i in range(n)}

    zeta1 = [z01] + F1
    zeta3 = [z03] + F3
    d1 = [0] + [sp.diff(f, th[i]) for i, f in enumerate(F1)]
    d3 = [0] + [sp.diff(f, th[i]) for i, f in enumerate(F3)]
    dd1 = [0] + [sp.diff(f, th[i], 2) for i, f in enumerate(F1)]
    dd3 = [0] + [sp.diff(f, th[i], 2) for i, f in enumerate(F3)]
    td = [0] + list(thd)
    tdd = [0] + list(u)
    S, C = sp.sin(phi), sp.cos(phi)
    K = [(g + r * phid**2) * (zeta3[i] * S - zeta1[i] * C)
         + (r * C + zeta3[i]) * (-2 * phid * td[i] * d3[i] + td[i] ** 2 * dd1[i])
         - (r * S + zeta1[i]) * (2 * phid * td[i] * d1[i] + td[i] ** 2 * dd3[i])
         + ((r * C + zeta3[i]) * d1[i] - (r * S + zeta1[i]) * d3[i]) * tdd[i] for i in range(n + 1)]      # (3.22)
    den = d2 + sum(m[i] * ((r * S + zeta1[i]) ** 2 + (r * C + zeta3[i]) ** 2) for i in range(n + 1))
    kappa = (-r * Fe1 + sum(m[i] * K[i] for i in range(n + 1))) / den                                     # (3.21)
    f = sp.Matrix([*thd, *u, phid, kappa])                                                                   # (3.6)
    L = (alpha / 2 * (z_a - r * (phi - phi_a) - z_d) ** 2 + beta / 2 * (r * phid) ** 2
         + sum(gam[i] / 2 * u[i] ** 2 for i in range(n)) + delta)                                          # (3.10)
    H = L + (sp.Matrix(lam).T * f)[0]                                                                        # (3.20)
    H_u = sp.Matrix([sp.diff(H, ui) for ui in u])                                                            # (3.23)
    H_uu = sp.simplify(H_u.jacobian(u))                                                                      # (3.24)
    if H_uu != sp.diag(*gam):
        raise RuntimeError(f"H_uu is not diag(gamma): {H_uu}")
    # H is quadratic in u with Hessian diag(gamma): pi = -gamma^{-1} H_u(u = 0)                                (3.26)
    H_u0 = H_u.subs({ui: 0 for ui in u})
    pi = sp.Matrix([-H_u0[i] / gam[i] for i in range(n)])
    sub_pi = dict(zip(u, pi))
    x = [*th, *thd, phi, phid]
    xdot = f.subs(sub_pi)                                                                                     # (3.28)
    lamdot = sp.Matrix([-sp.diff(H, xi) for xi in x]).subs(sub_pi)
    H_hat = H.subs(sub_pi)                                                                                    # (3.27)

    def to_symbols(e):
        """Derivative(zeta_i(theta_i), theta_i, k) -> Z symbols (highest order first).  By
        xreplace: the derivatives and the rails' functions occur in e exactly as written, so the
        structural replacement does what subs did, without its matching (most of derive's time)."""
        for i in range(n):
            for k in (4, 3, 2, 1):
                e = e.xreplace({sp.diff(F1[i], th[i], k): Zs[i][k][0], sp.diff(F3[i], th[i], k): Zs[i][k][1]})
            e = e.xreplace({F1[i]: Zs[i][0][0], F3[i]: Zs[i][0][1]})
        return e

    y = x + list(lam)
    # The costate equations lambda' = -H_x^T in structured form (for display): kappa as an
    # undefined function of (x, u), so that -H_x shows which blocks carry kappa's partials, and
    # kappa = N / D with the x-derivatives of N and D (Appendix A.1's (A.13)-(A.25) in the same
    # pieces); rails still functions of theta here, so N_theta includes zeta'.
    kap_f = sp.Function("kappa")(*x, *u)
    kap_x = [sp.Symbol(r"\kappa_{%s}" % nm, real=True) for nm in
             [r"\theta_{%d}" % (i + 1) for i in range(n)] + [r"\dot\theta_{%d}" % (i + 1) for i in range(n)]
             + [r"\phi", r"\dot\phi"]]
    H_abs = L + (sp.Matrix(lam).T * sp.Matrix([*thd, *u, phid, kap_f]))[0]
    lamdot_abs = sp.Matrix([-sp.diff(H_abs, xi) for xi in x]).subs(
        {sp.diff(kap_f, xi): kx for xi, kx in zip(x, kap_x)})
    N = -r * Fe1 + sum(m[i] * K[i] for i in range(n + 1))
    N_x = sp.Matrix([sp.diff(N, xi) for xi in x])
    D_x = sp.Matrix([sp.diff(den, xi) for xi in x])
    # Boundary conditions (3.7), (3.8) and endpoint function (3.19), for fixed a and b (v_a = v_b = 0)
    # and c = 1: Pi picks the spatial e1 component of the centre of mass relative to the GC, so the
    # final constraint Pi = Delta_b = 0 puts the centre of mass straight below (or above) the GC and
    # the disk can stay at rest after t = b.  Lambda(phi) is the rotation about e2 by -phi (E1 at
    # angle phi counterclockwise from e1): its first row is (cos phi, 0, -sin phi).
    th_a = sp.symbols(f"theta_a1:{n + 1}", real=True)
    thd_a = sp.symbols(f"thetad_a1:{n + 1}", real=True)
    thd_b = sp.symbols(f"thetad_b1:{n + 1}", real=True)
    zd_a, Delta_b, z_b, zd_b = sp.symbols("zdot_a Delta_b z_b zdot_b", real=True)
    nu = sp.symbols(f"nu1:{n + 4}", real=True)
    M = sum(m)
    Pi = (C * sum(m[i] * zeta1[i] for i in range(n + 1)) - S * sum(m[i] * zeta3[i] for i in range(n + 1))) / M
    sigma = sp.Matrix([*(th[i] - th_a[i] for i in range(n)), *(thd[i] - thd_a[i] for i in range(n)),
                       phi - phi_a, -r * phid - zd_a])                                                       # (3.7)
    psi = sp.Matrix([Pi - Delta_b, *(thd[i] - thd_b[i] for i in range(n)), z_a - r * (phi - phi_a) - z_b,
                     -r * phid - zd_b])                                                                      # (3.8)
    G_b = (sp.Matrix(nu).T * psi)[0]                 # the x(b)-dependent part of G (3.19)
    G_xb = sp.Matrix([sp.diff(G_b, xi) for xi in x])
    final = sp.Matrix.vstack(psi, sp.Matrix(lam) - G_xb)                                                   # (3.28)
    final_jac = sp.Matrix.hstack(final.jacobian(y), final.jacobian(nu))
    rhs_fun = sp.Matrix.vstack(xdot, lamdot)
    jac_fun = rhs_fun.jacobian(th)               # theta enters through the rails too: do it before substituting
    jac = sp.Matrix.hstack(jac_fun, rhs_fun.jacobian(y[n:]))
    out = {
        "symbols": dict(theta=th, thetad=thd, u=u, phi=phi, phid=phid, lam=lam, r=r, g=g, d2=d2, Fe1=Fe1, m=m,
                        alpha=alpha, beta=beta, delta=delta, z_a=z_a, phi_a=phi_a, z_d=z_d, gamma=gam,
                        zeta0=(z01, z03), Z=Zs),
        "kappa": to_symbols(kappa), "H": to_symbols(H), "H_u": to_symbols(H_u), "H_uu": H_uu,
        "pi": to_symbols(pi), "H_hat": to_symbols(H_hat), "rhs": to_symbols(rhs_fun), "jac": to_symbols(jac),
        "x": x, "y": y, "f": to_symbols(f), "L": to_symbols(L), "L_hat": to_symbols(L.subs(sub_pi)),
        "Pi": to_symbols(Pi), "sigma": sigma, "psi": to_symbols(psi), "G_xb": to_symbols(G_xb),
        "lamdot_structured": lamdot_abs, "kappa_x_symbols": kap_x, "lamdot": to_symbols(lamdot),
        "N": to_symbols(N), "D": to_symbols(den), "N_x": to_symbols(N_x), "D_x": to_symbols(D_x),
        "final": to_symbols(final), "final_jac": to_symbols(final_jac), "initial_jac": sigma.jacobian(y),
    }
    out["symbols"].update(theta_a=th_a, thetad_a=thd_a, thetad_b=thd_b, zdot_a=zd_a, Delta_b=Delta_b, z_b=z_b,
                          zdot_b=zd_b, nu=nu)
    out["seconds"] = time.perf_counter() - t0
    return out


def _arguments(d: dict, n: int):
    s = d["symbols"]
    y = Argument("y", d["y"], "state and costate (theta, theta', phi, phi', lambda_1..lambda_{2n+2})")
    Zargs = [Argument(f"Z{k}", sp.Matrix([[s["Z"][i][k][0], s["Z"][i][k][1]] for i in range(n)]),
                      f"d^{k} zeta_i / d theta_i^{k}, components (1, 3), one row per mass") for k in range(5)]
    par = Argument("params", [s["r"], s["g"], s["d2"], *s["m"], *s["zeta0"], *s["gamma"], s["alpha"], s["beta"],
                              s["delta"], s["z_a"], s["phi_a"], s["Fe1"]],
                   "r, g, d2, m0..mn, zeta0 (1, 3), gamma_1..gamma_n, alpha, beta, delta, z_a, phi_a, F_e1")
    zd = Argument("z_d", s["z_d"], "desired position z_d(t) at the nodes")
    return y, Zargs, par, zd


def _bc_arguments(d: dict):
    s = d["symbols"]
    return Argument("targets", [*s["theta_a"], *s["thetad_a"], s["zdot_a"], s["Delta_b"], *s["thetad_b"], s["z_b"],
                                s["zdot_b"]],
                    "theta_a (n), theta'_a (n), z'_a, Delta_b, theta'_b (n), z_b, z'_b of (3.7)-(3.8)")


def codegen_functions(n: int = 2):
    """What :mod:`rollingrobots.generated.disk_control_n2` contains (the disk with ``n`` masses)."""
    d = derive(n)
    y, Zargs, par, zd = _arguments(d, n)
    src = "rollingrobots.ball.disk_control.derive"
    ynoth = Argument("y", d["y"], "state and costate (theta, theta', phi, phi', lambda)")
    yb = Argument("yb", d["y"], "y at t = b")
    nu = Argument("nu", list(d["symbols"]["nu"]), "multipliers nu of the final conditions (3.8) in G (3.19)")
    tg = _bc_arguments(d)
    fns = [
        Function("tpbvp_rhs", [ynoth, *Zargs, par, zd], d["rhs"],
                 "Right-hand side of the TPBVP (3.28): (x', lambda') = (H_lambda, -H_x) at u = pi.", src),
        Function("tpbvp_jacobian", [ynoth, *Zargs, par, zd], d["jac"],
                 "Jacobian of :func:`tpbvp_rhs` with respect to y (theta through the rails included).", src),
        Function("optimal_control", [ynoth, *Zargs[:2], par, zd], d["pi"], "The control pi of (3.26).", src),
        Function("regular_hamiltonian", [ynoth, *Zargs[:3], par, zd], d["H_hat"],
                 "The regular Hamiltonian H^ of (3.27).", src),
        Function("running_cost", [ynoth, *Zargs[:2], par, zd], d["L_hat"],
                 "The integrand L of (3.10) at u = pi (the cost of a solution is its integral).", src),
        Function("initial_conditions", [Argument("ya", d["y"], "y at t = a"), par, tg], d["sigma"],
                 "sigma(x(a)) of (3.7): zero at a solution.", src),
        Function("initial_conditions_jacobian", [Argument("ya", d["y"], "y at t = a"), par, tg], d["initial_jac"],
                 "d sigma / d y(a).", src),
        Function("final_conditions", [yb, nu, *Zargs[:2], par, tg], d["final"],
                 "psi(x(b)) of (3.8) and lambda(b) - G_x(b)^T of (3.28), G of (3.19): zero at a solution.", src),
        Function("final_conditions_jacobian", [yb, nu, *Zargs[:3], par, tg], d["final_jac"],
                 "d final_conditions / d (y(b), nu) (theta through the rails included).", src),
    ]
    return f"Controlled equations of the rolling disk with {n} masses, Putkaradze & Rogers (3.18)-(3.28).", fns


def costate_structure_residual(n: int = 1, n_points: int = 5, seed: int = 0) -> float:
    """max |lambda' (structured) - lambda' (derived)| at random points, both at u = pi.

    The structured form (``lamdot_structured``: kappa's partials as symbols) with
    kappa_x = (N_x - kappa D_x) / D substituted, against SymPy's direct -H_x (``lamdot`` is at
    u = pi; here both are compared at the same u = pi).  Random values for every symbol.
    """
    import numpy as np

    d = derive(n)
    rng = np.random.default_rng(seed)
    kappa = d["N"] / d["D"]
    kx = {k: (nx - kappa * dx) / d["D"] for k, nx, dx in zip(d["kappa_x_symbols"], d["N_x"], d["D_x"])}
    structured = d["lamdot_structured"].subs(kx)
    pi, u = d["pi"], list(d["symbols"]["u"])
    syms = sorted((structured.free_symbols | d["lamdot"].free_symbols | pi.free_symbols) - set(u), key=str)
    f_struct = sp.lambdify([*syms, *u], structured, "numpy")
    f_direct = sp.lambdify(syms, d["lamdot"], "numpy")
    f_pi = sp.lambdify(syms, pi, "numpy")
    worst = 0.0
    for _ in range(n_points):
        vals = [abs(v) + 0.5 if s_.is_positive else v for s_, v in zip(syms, rng.normal(size=len(syms)))]
        u_vals = np.asarray(f_pi(*vals), float).ravel()
        a = np.asarray(f_struct(*vals, *u_vals), float).ravel()
        b = np.asarray(f_direct(*vals), float).ravel()
        worst = max(worst, float(np.max(np.abs(a - b)) / (1 + np.max(np.abs(b)))))
    return worst
