"""SymPy: Pontryagin's principle for the Sphero's full state, attitude included (the book's
extension of Sec. 6, where the paper leaves the attitude free).

The problem: minimise int_0^T |u|^2 / 2 dt subject to the kinematics (9) on
Q = S^1 x S^1 x SO(3) x R^2, i.e. phi' = u, R' = hat(omega) R with the spatial angular
velocity omega = -A^so(3)(phi) u of (15), x' = -A^{R^2}(phi) u, with phi(0) = phi(T) = 0,
R(0) = I, x(0) = 0, R(T) = R_target, x(T) = x_target.

Costates: gamma for phi, p for x, and mu in so(3)^* for R in the *right* trivialisation
(mu = pi R^T for the costate pi in T*_R SO(3)), natural because (9a) is right-invariant:
omega is spatial.  The steps, each a function below:

1. :func:`control_hamiltonian` -- H_c = gamma . u + mu . omega + p . x' - |u|^2 / 2
   (maximised, as Ohsawa Sec. 6.2 writes it);
2. :func:`maximising_control` -- u* from dH_c/du = 0 (H_c has Hessian -I in u:
   strictly concave), u* = gamma - A^so(3)T mu - A^{R^2}T p, and H = H_c(u*) = |u*|^2 / 2;
3. :func:`costate_equations` -- phi' = dH/dgamma, x' = dH/dp, gamma' = -dH/dphi,
   p' = -dH/dx = 0, and on so(3)^* the Lie--Poisson equation of the right trivialisation
   mu' = (dH/dmu) x mu = omega* x mu (the "-" Lie--Poisson bracket; R(t)^T mu(t) is then
   conserved: it is the momentum map of the right action, under which H is invariant);
4. :func:`reduced_system` -- because H does not depend on R, y = (phi, x, gamma, mu, p) in
   R^11 obeys a closed ODE y' = g(y); R follows by reconstruction R' = hat(omega*(y)) R;
5. :func:`jacobians` -- dg/dy (11 x 11) and d omega*/dy (3 x 11), for the variational
   equations of the shooting method.

With R free (Sec. 6's problem) transversality gives mu(T) = 0, hence mu = R M with M = 0:
mu vanishes identically and the system is Ohsawa's (23)-(24) (:func:`released_attitude_check`).

>>> checks = invariants()
>>> checks["dH/dt"], checks["d|mu|^2/dt"]
(0, 0)
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from rollingrobots import symbolic
from rollingrobots.sphero import derivation as d

__all__ = ["Y", "control_hamiltonian", "maximising_control", "costate_equations", "reduced_system",
           "jacobians", "invariants", "factored_forms", "released_attitude_check", "codegen_functions", "LATEX_NAMES"]

x1, x2 = sp.symbols("x1 x2", real=True)
gamma1, gamma2 = sp.symbols("gamma1 gamma2", real=True)
mu1, mu2, mu3 = sp.symbols("mu1 mu2 mu3", real=True)
p1, p2 = sp.symbols("p1 p2", real=True)
u1, u2 = sp.symbols("u1 u2", real=True)
U = sp.Matrix([u1, u2])
PHI = sp.Matrix([d.phi1, d.phi2])
X = sp.Matrix([x1, x2])
GAMMA = sp.Matrix([gamma1, gamma2])
MU = sp.Matrix([mu1, mu2, mu3])
P = sp.Matrix([p1, p2])
#: The order of the reduced state y of every generated function.
Y = (d.phi1, d.phi2, x1, x2, gamma1, gamma2, mu1, mu2, mu3, p1, p2)

LATEX_NAMES = {**d.LATEX_NAMES, gamma1: r"\gamma_1", gamma2: r"\gamma_2", mu1: r"\mu_1",
               mu2: r"\mu_2", mu3: r"\mu_3", p1: "p_1", p2: "p_2", x1: "x_1", x2: "x_2",
               u1: "u_1", u2: "u_2"}


def _cancels(expr) -> bool:
    """expr is 0 as a rational function of its symbols and sines, cosines (numerator of
    ``together`` expanded): exact, and a few hundredths of a second where ``simplify`` of the same
    differences took seconds.  False only means "not shown this way"."""
    return sp.expand(sp.numer(sp.together(expr))) == 0


def _zero(expr) -> bool:
    """expr == 0 (scalar or matrix, entrywise): :func:`_cancels` first, ``symbolic.is_zero``
    (simplify) only for an entry it leaves; the same verdict, an entry that cancels is 0."""
    if isinstance(expr, sp.MatrixBase):
        return all(_zero(e) for e in expr)
    return _cancels(expr) or symbolic.is_zero(expr)


def _simplified(expr):
    """``sp.simplify(expr)``, entrywise for a matrix, except that an entry :func:`_cancels` shows
    to be 0 is that 0 (what simplify returns for it, reached without simplify's search)."""
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(_simplified)
    return sp.Integer(0) if _cancels(expr) else sp.simplify(expr)


@lru_cache(maxsize=None)
def control_hamiltonian():
    """H_c(phi, gamma, mu, p; u) and the pieces of (9)/(15) it is made of (step 1)."""
    cf = d.connection_forms()
    omega = -cf["A_so3"] * U                    # (15), spatial angular velocity
    xdot = -cf["A_R2"] * U
    Hc = (GAMMA.T * U)[0] + (MU.T * omega)[0] + (P.T * xdot)[0] - (u1**2 + u2**2) / 2
    return {"Hc": Hc, "omega": omega, "xdot": xdot, "A_so3": cf["A_so3"], "A_R2": cf["A_R2"]}


@lru_cache(maxsize=None)
def maximising_control():
    """u* (step 2): the unique maximiser of H_c, and H = H_c(u*).

    Raises if the Hessian of H_c in u is not -I (then u* would not be unique or not a maximum).
    """
    ch = control_hamiltonian()
    Hc = ch["Hc"]
    hess = sp.hessian(Hc, list(U))
    if not _zero(hess + sp.eye(2)):
        raise RuntimeError(f"H_c is not -|u|^2/2 + linear in u: Hessian {hess}")
    grad = sp.Matrix([sp.diff(Hc, ui) for ui in U])
    sol = sp.solve(list(grad), list(U), dict=True)[0]
    ustar = sp.Matrix([sol[u1], sol[u2]])
    closed = GAMMA - ch["A_so3"].T * MU - ch["A_R2"].T * P
    if not _zero(ustar - closed):
        raise RuntimeError("u* is not gamma - A^so3 T mu - A^R2 T p")
    # H in the compact form |u*|^2 / 2 (its derivatives then keep the chain-rule structure, and the
    # generated code evaluates u* once), checked against H_c(u*) expanded
    H = (closed.T * closed)[0] / 2
    if not _zero(Hc.subs(sol) - H):
        raise RuntimeError("H_c(u*) != |u*|^2 / 2")
    return {"u_star": closed, "H": H, "u_star_solved": ustar}


@lru_cache(maxsize=None)
def costate_equations():
    """Step 3: the canonical equations for (phi, gamma), (x, p) and the Lie--Poisson equation for mu."""
    H = maximising_control()["H"]
    dH = lambda v: sp.Matrix([sp.diff(H, s) for s in v])  # noqa: E731
    omega_star = dH(MU)
    ch = control_hamiltonian()
    ustar = maximising_control()["u_star"]
    # dH/dmu is the angular velocity the optimal control produces (a check of the pairing)
    if not symbolic.is_zero(sp.expand(omega_star - ch["omega"].subs({u1: ustar[0], u2: ustar[1]}))):
        raise RuntimeError("dH/dmu is not omega(u*)")
    return {
        "phi_dot": dH(GAMMA), "x_dot": dH(P), "gamma_dot": -dH(PHI), "p_dot": -dH(X),
        # right trivialisation: mu' = -ad*_{dH/dmu} mu, in R^3 the cross product (dH/dmu) x mu
        "mu_dot": omega_star.cross(MU), "omega_star": omega_star,
    }


@lru_cache(maxsize=None)
def reduced_system():
    """Step 4: y' = g(y) on R^11 (order :data:`Y`) and omega*(y) for R' = hat(omega*) R."""
    ce = costate_equations()
    g = sp.Matrix.vstack(ce["phi_dot"], ce["x_dot"], ce["gamma_dot"], ce["mu_dot"], ce["p_dot"])
    if g.has(*[s for s in g.free_symbols if s.name.startswith("R")]):
        raise RuntimeError("the reduced system depends on R")
    return {"g": g, "omega_star": ce["omega_star"]}


@lru_cache(maxsize=None)
def jacobians():
    """Step 5: dg/dy (11 x 11) and d omega*/dy (3 x 11)."""
    rs = reduced_system()
    return {"dg_dy": rs["g"].jacobian(list(Y)), "domega_dy": rs["omega_star"].jacobian(list(Y))}


@lru_cache(maxsize=None)
def invariants() -> dict:
    """dH/dt and d|mu|^2/dt along y' = g(y), expanded (both must be 0: H and the Casimir)."""
    rs = reduced_system()
    H = maximising_control()["H"]
    grad = sp.Matrix([sp.diff(H, s) for s in Y])
    # expand suffices: both vanish term by term (H_phi . H_gamma - H_gamma . H_phi, and
    # H_mu . (H_mu x mu)); simplify only if expand leaves something
    dH = sp.expand((grad.T * rs["g"])[0])
    casimir = sp.expand((MU.T * rs["g"][6:9, 0])[0] * 2)
    return {"dH/dt": dH if dH == 0 else sp.simplify(dH),
            "d|mu|^2/dt": casimir if casimir == 0 else sp.simplify(casimir)}


@lru_cache(maxsize=None)
def factored_forms() -> dict:
    """The equations of step 3 in the compact forms the chapter displays, each checked against the
    derived one: phi' = u*, x' = -A^{R^2} u*, omega* = -A^so(3) u*, gamma' = -(du*/dphi)^T u*.

    ``ok`` is the conjunction of the four checks (exact, by ``expand``).
    """
    ce = costate_equations()
    ch = control_hamiltonian()
    us = maximising_control()["u_star"]
    du = us.jacobian(list(PHI))
    checks = {"phi'": ce["phi_dot"] - us, "x'": ce["x_dot"] + ch["A_R2"] * us,
              "omega*": ce["omega_star"] + ch["A_so3"] * us, "gamma'": ce["gamma_dot"] + du.T * us}
    ok = {k: symbolic.is_zero(sp.expand(v)) for k, v in checks.items()}
    return {"A_so3": ch["A_so3"], "A_R2": ch["A_R2"], "du_dphi": du, "checks": ok, "ok": all(ok.values())}


def released_attitude_check() -> dict:
    """With mu = 0 (R free, transversality mu(T) = 0 and mu = R M): u*, H and the (phi, x, gamma, p)
    equations become exactly Ohsawa's (23)-(24) as derived in :mod:`rollingrobots.sphero.optimal`.

    Returns the differences (all zero) keyed by what is compared.
    """
    from rollingrobots.sphero import optimal

    pm = optimal.pontryagin()
    zero = {mu1: 0, mu2: 0, mu3: 0}
    mc = maximising_control()
    ce = costate_equations()
    full = sp.Matrix.vstack(ce["phi_dot"], ce["x_dot"], ce["gamma_dot"], ce["p_dot"]).subs(zero)
    out = {"u*": _simplified(mc["u_star"].subs(zero) - pm["u_star"]),
           "H": _simplified(mc["H"].subs(zero) - pm["H"]),
           "(24)": _simplified(full - pm["rhs"]),
           "mu'": _simplified(ce["mu_dot"].subs(zero))}
    return out


def codegen_functions():
    """What :mod:`rollingrobots.generated.sphero_gait` contains."""
    from rollingrobots.codegen import Argument, Function

    mc = maximising_control()
    rs = reduced_system()
    jac = jacobians()
    yarg = Argument("y", list(Y), "reduced state (phi1, phi2, x1, x2, gamma1, gamma2, mu1, mu2, mu3, p1, p2)")
    par = Argument("params", list(d.PARAMETER_ORDER), "r, rho, h, w, I_s, J as in sphero_kinematics")
    src = "rollingrobots.sphero.gait_derivation"
    fns = [
        Function("gait_hamiltonian", [yarg, par], mc["H"],
                 "The Hamiltonian H = |u*|^2 / 2 of the full-state problem (attitude included).",
                 f"{src}.maximising_control"),
        Function("gait_control", [yarg, par], mc["u_star"],
                 "The maximising control u* = gamma - A^so3(phi)^T mu - A^R2(phi)^T p.",
                 f"{src}.maximising_control"),
        Function("gait_angular_velocity", [yarg, par], rs["omega_star"],
                 "omega* = dH/dmu = -A^so3(phi) u*: R' = hat(omega*) R reconstructs the attitude.",
                 f"{src}.reduced_system"),
        Function("gait_rhs", [yarg, par], rs["g"],
                 "y' = g(y): canonical equations for (phi, x, gamma, p), Lie-Poisson mu' = omega* x mu.",
                 f"{src}.reduced_system"),
        Function("gait_jacobian", [yarg, par], jac["dg_dy"],
                 "dg/dy (11 x 11), for the variational equations of shooting.", f"{src}.jacobians"),
        Function("gait_angular_velocity_jacobian", [yarg, par], jac["domega_dy"],
                 "d omega*/dy (3 x 11), for the variational equation of the attitude.", f"{src}.jacobians"),
    ]
    doc = ("Pontryagin's principle for the Sphero's full state (attitude included): H, u*, the reduced\n"
           "canonical + Lie-Poisson system y' = g(y) and its Jacobians (book chapter ohsawa_optimal_gait).")
    return doc, fns
