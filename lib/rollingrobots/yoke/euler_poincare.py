"""The paper's route to the equations of motion: matrix calculus on so(3), Fiori (85)-(105), (110).

Everything here follows Sec. 3-4 literally, with SymPy doing the matrix calculus:

* the reduced Lagrangian l(gamma, R_Y, R_P, Omega_S, Omega_Y, Omega_P, v) is written with *free*
  3 x 3 matrices for Omega_S, Omega_Y, Omega_P, R_Y, R_P (9 symbols each), in two forms: the book's
  (from the bodies' positions, :mod:`rollingrobots.yoke.lagrangian`) and the printed (36);
  l_c = l at v = r Omega_S gamma (40);
* fiber derivatives (Sec. 2.1): dl/dOmega = sigma(Jacobian of l in the 9 entries), projected onto
  span{Sigma_Y} / span{Sigma_P} by sigma_Y / sigma_P (76), (82) for the joints; dl_c/dR_Y, dl_c/dR_P are
  the Jacobians in the 9 entries; dl/dgamma, dl/dv are gradients at fixed v, evaluated on v = r Omega_S gamma;
* ad* is derived from its definition <ad*_Omega Lambda, Psi> = <Lambda, [Omega, Psi]> with the trace
  pairing (Sec. 2.1), not assumed (it comes out as [Lambda, Omega]);
* then the joints are put on their axes (Omega_S = [[omega_S]], Omega_Y = theta_Y' Sigma_Y,
  Omega_P = theta_P' Sigma_P, R_Y = rot_x(theta_Y), R_P = rot_y(theta_P)) and (85) is written in the
  coordinates x = (omega_S, theta_Y', theta_P') of (133): with lambda the coordinates of
  (Lambda_S, Lambda_Y, Lambda_P), lambda = Jmat x (the operator (97)-(98) as a 5 x 5 matrix) and

      Jmat x' = f(state) + Q/2 - Jdot x,                                                   (110)

  Jdot x = (d lambda / d gamma) gamma' + (d lambda / d theta) theta' (gamma' = -Omega_S gamma), the
  time derivative of the operator applied to Omega -- the term (102)/(105) print as J Omega (erratum).

Generalized forces: the book's torques are physical (vector) torques -- friction -k_S omega_S on the
shell, tau_Y - k_Y theta_Y' and tau_P - k_P theta_P' about the joint axes. Under the trace pairing a
matrix T in so(3) does virtual work <T, delta Omega> = 2 vee(T) . delta omega, so the physical torque tau
is the matrix [[tau]]/2, whence Q/2 in coordinates.  Read literally with k_S = 0.08, the paper's
-k_S Omega_S would be the torque -2 k_S omega_S: the book's friction coefficients and torques are
the physical ones (data/fiori_simulations.json says so).

The printed fiber derivatives (87)-(95) are transcribed in ``printed_*`` for the audit
(:func:`audit`); :func:`accelerations` solves (110) with the generated module
:mod:`rollingrobots.generated.yoke_euler_poincare` and is compared in the tests with the
independent Lagrange-d'Alembert equations of :mod:`rollingrobots.yoke.lagrange_dalembert`.

>>> from rollingrobots.yoke.lagrangian import YokeParameters
>>> import numpy as np
>>> p = YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)
>>> # hanging at rest
>>> a = accelerations(p, np.array([0, 0, 1.0]), 0.0, 0.0, np.zeros(3), 0.0, 0.0)
>>> bool(np.allclose(a["Omega_S_dot"], 0) and abs(a["theta_P_ddot"]) < 1e-12)
True
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from rollingrobots.symbolic import hat as _hat
from rollingrobots.yoke.inertia import model_constants as _inertias
from rollingrobots.yoke import inertia_operator as IO
from rollingrobots.yoke.lagrangian import hat, rot_x, rot_y

__all__ = ["derive", "ad_star_rule", "codegen_functions", "accelerations", "energy", "momenta", "printed", "audit"]


# --- symbolic helpers (the paper's operators) ------------------------------------------------------

def _vee(W):
    # not symbolic.vee: W is sigma(...) by construction, and its skew-symmetry check would simplify
    # expressions of hundreds of terms
    return sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])


def _sigma(M):
    """sigma(M) = (M - M^T)/2, the projection onto so(3) (below (53))."""
    return (M - M.T) / 2


def _sigma_axis(M, S):
    """sigma_Y / sigma_P of (76), (82): tr(M^T S)/2 S."""
    return (M.T * S).trace() / 2 * S


def _diamond(a, b):
    """a <> b := -sigma(a b^T) = sigma(b a^T) (54)."""
    return _sigma(b * a.T)


def _jacobian_matrix(f, M):
    """The 3 x 3 matrix of partial derivatives of the scalar f in the entries of M."""
    return sp.Matrix(3, 3, lambda i, j: sp.diff(f, M[i, j]))


SIG = {"Y": _hat([1, 0, 0]), "P": _hat([0, 1, 0]), "C": _hat([0, 0, 1])}


def ad_star_rule():
    """ad*_Omega(Lambda) derived from <ad*_Omega Lambda, Psi> = <Lambda, [Omega, Psi]> (trace pairing).

    Returns the SymPy difference ad*_Omega Lambda - [Lambda, Omega] for generic Omega, Lambda in so(3)
    (zero: ad* is [Lambda, Omega], in vectors lambda x omega).

    >>> ad_star_rule()
    Matrix([
    [0, 0, 0],
    [0, 0, 0],
    [0, 0, 0]])
    """
    w = sp.symbols("w1:4", real=True)
    lam = sp.symbols("l1:4", real=True)
    Om, La = _hat(w), _hat(lam)
    basis = [SIG["Y"], SIG["P"], SIG["C"]]
    # coordinates c of ad* in the basis: <sum c_k S_k, S_j> = 2 c_j = <La, [Om, S_j]>
    c = [((La.T * (Om * S - S * Om)).trace()) / 2 for S in basis]
    ad_star = sum((ck * S for ck, S in zip(c, basis)), sp.zeros(3, 3))
    return sp.simplify(ad_star - (La * Om - Om * La))


# --- the Lagrangian with free matrices --------------------------------------------------------------

@lru_cache(maxsize=None)
def _symbols():
    free = {n: sp.Matrix(3, 3, sp.symbols(f"{n}_0:9", real=True)) for n in ("OS", "OY", "OP", "RY", "RP")}
    gam = sp.Matrix(sp.symbols("gamma1:4", real=True))
    v = sp.Matrix(sp.symbols("v1:4", real=True))
    w = sp.Matrix(sp.symbols("omega1:4", real=True))
    tY, tP, dY, dP = sp.symbols("theta_Y theta_P thetad_Y thetad_P", real=True)
    par = sp.symbols("m_S r m_b b m_h h m_P l g", positive=True)
    frc = sp.symbols("k_S k_Y k_P tau_Y tau_P", real=True)
    return free, gam, v, w, (tY, tP, dY, dP), par, frc


def reduced_lagrangian_matrix(form: str = "book"):
    """l with free matrices: ``form="book"`` from the bodies' positions (W_Y = Omega_S R_Y + R_Y Omega_Y,
    W_P = Omega_S R_Y R_P + R_Y Omega_Y R_P + R_Y R_P Omega_P), ``"printed"`` as (36) (J^_R read as J^_S)."""
    if form not in ("book", "printed"):
        raise ValueError(f"form = {form!r}; valid: 'book', 'printed'")
    free, gam, v, _, _, par, _ = _symbols()
    OS, OY, OP, RY, RP = (free[n] for n in ("OS", "OY", "OP", "RY", "RP"))
    JS, JY, JP, cP, mR = _inertias(par)
    mP, g = par[6], par[8]
    if form == "book":
        WY = OS * RY + RY * OY
        WP = OS * RY * RP + RY * OY * RP + RY * RP * OP
    else:
        WY = (OY + OS) * RY
        WP = (OS + OY + RY * OP * RY.T) * RY * RP
    return (mR / 2 * v.dot(v) + (OS * JS * OS.T).trace() / 2 + (WY * JY * WY.T).trace() / 2
            + mP * v.dot(WP * cP) + (WP * JP * WP.T).trace() / 2 - mP * g * gam.dot(RY * RP * cP))


@lru_cache(maxsize=None)
def derive(form: str = "book") -> dict:
    """The fiber derivatives and (85)/(110) in coordinates.  Returns SymPy objects:

    ``Lambda_S``, ``Lambda_Y``, ``Lambda_P`` (3 x 3, (87), (92), (93)), ``dl_dgamma`` (88), ``dl_dv`` (90),
    ``dlc_dRY`` (94), ``dlc_dRP`` (95), ``gamma_diamond`` (89), ``gammadot_diamond`` (91) -- all on the
    joint axes; ``Jmat`` (5 x 5), ``lam`` = Jmat x, ``Jdot_x``, ``f`` (the forcing terms of (105) without
    torques), ``Q_half`` (the generalized forces, halved: the matrix pairing), and the symbol groups.
    """
    free, gam, v, w, (tY, tP, dY, dP), par, frc = _symbols()
    OS, OY, OP, RY, RP = (free[n] for n in ("OS", "OY", "OP", "RY", "RP"))
    r = par[1]
    ell = reduced_lagrangian_matrix(form)
    on_v = {v[i]: (r * OS * gam)[i] for i in range(3)}
    ell_c = ell.subs(on_v)                                                       # (40)
    RYv = sp.Matrix([[1, 0, 0], [0, sp.cos(tY), -sp.sin(tY)], [0, sp.sin(tY), sp.cos(tY)]])
    RPv = sp.Matrix([[sp.cos(tP), 0, sp.sin(tP)], [0, 1, 0], [-sp.sin(tP), 0, sp.cos(tP)]])
    axes = {id(M): {M[i, j]: val[i, j] for i in range(3) for j in range(3)}
            for M, val in ((OS, _hat(w)), (OY, dY * SIG["Y"]), (OP, dP * SIG["P"]), (RY, RYv),
                           (RP, RPv))}
    on_axes = {s: e for sub in axes.values() for s, e in sub.items()}

    def jacobian_on_axes(M):
        # the other matrices are put on the joint axes before differentiating in M's entries
        # (they are constants for that derivative): the same SymPy expressions after the
        # substitution below (tests/test_fiori_euler_poincare.py compares them), in ~1/3 of
        # the time of differentiating the free-matrix Lagrangian 45 times
        rest = {s: e for key, sub in axes.items() if key != id(M) for s, e in sub.items()}
        return _jacobian_matrix(ell_c.xreplace(rest), M)
    raw = {
        "Lambda_S": _sigma(jacobian_on_axes(OS)),
        "Lambda_Y": _sigma_axis(jacobian_on_axes(OY), SIG["Y"]),
        "Lambda_P": _sigma_axis(jacobian_on_axes(OP), SIG["P"]),
        "dl_dgamma": sp.Matrix([sp.diff(ell, s) for s in gam]).subs(on_v),
        "dl_dv": sp.Matrix([sp.diff(ell, s) for s in v]).subs(on_v),
        "dlc_dRY": jacobian_on_axes(RY),
        "dlc_dRP": jacobian_on_axes(RP),
    }
    d = {k: sp.Matrix(val).xreplace(on_axes) for k, val in raw.items()}
    OSv = _hat(w)
    gdot = -OSv * gam                                                            # (39)
    d["gamma_diamond"] = -_diamond(gam, d["dl_dgamma"])                          # -gamma <> dl/dgamma, (89)
    d["gammadot_diamond"] = _diamond(gdot, d["dl_dv"])                           # gamma' <> dl/dv, (91)
    x = sp.Matrix([*w, dY, dP])
    lam = sp.Matrix([*_vee(d["Lambda_S"]), d["Lambda_Y"][2, 1], d["Lambda_P"][0, 2]])
    Jmat = lam.jacobian(x)
    Jdot_x = lam.jacobian(gam) * gdot + lam.diff(tY) * dY + lam.diff(tP) * dP
    LS = d["Lambda_S"]
    ad_star = LS * OSv - OSv * LS                                                # [Lambda_S, Omega_S], ad_star_rule
    tor_Y = _sigma_axis(RYv.T * d["dlc_dRY"], SIG["Y"])
    tor_P = _sigma_axis(RPv.T * d["dlc_dRP"], SIG["P"])
    f = sp.Matrix([*_vee(ad_star + d["gamma_diamond"] + r * d["gammadot_diamond"]), tor_Y[2, 1], tor_P[0, 2]])
    kS, kY, kP, tauY, tauP = frc
    Q_half = sp.Matrix([*(-kS * w), tauY - kY * dY, tauP - kP * dP]) / 2
    cP = _inertias(par)[3]
    energy = (x.T * lam)[0, 0] + par[6] * par[8] * gam.dot(RYv * RPv * cP)   # k_c = x . J x (101), plus U
    d.update({"Jmat": Jmat, "lam": lam, "energy": energy, "Jdot_x": Jdot_x, "f": f, "Q_half": Q_half, "x": x,
              "gamma": gam, "angles": (tY, tP), "rates": (dY, dP), "omega": w, "params": par, "forces": frc,
              "torque_Y": tor_Y, "torque_P": tor_P})
    return d


def codegen_functions():
    """What :mod:`rollingrobots.generated.yoke_euler_poincare` contains (the book's Lagrangian)."""
    from rollingrobots.codegen import Argument, Function

    d = derive("book")
    src = "rollingrobots.yoke.euler_poincare.derive"
    tY, tP = d["angles"]
    dY, dP = d["rates"]
    st = Argument("state", [*d["gamma"], tY, tP, *d["omega"], dY, dP],
                  "gamma (3), theta_Y, theta_P, omega_S (3, shell body frame), theta_Y', theta_P'")
    par = Argument("params", list(d["params"]), "m_S, r, m_b, b, m_h, h, m_P, l, g")
    frc = Argument("forces", list(d["forces"]), "k_S, k_Y, k_P, tau_Y, tau_P")
    fns = [
        Function("inertia_operator", [st, par], d["Jmat"],
                 "The generalized inertia operator (97)-(99) as a 5 x 5 matrix in x = (omega_S, theta_Y', theta_P').",
                 src),
        Function("momenta", [st, par], d["lam"], "Coordinates of (Lambda_S, Lambda_Y, Lambda_P) (96).", src),
        Function("operator_rate", [st, par], d["Jdot_x"],
                 "Jdot applied to x: the time derivative of the operator along the motion (103), times Omega.", src),
        Function("forcing", [st, par], d["f"],
                 "ad*_{Omega_S}(Lambda_S) - gamma <> dl/dgamma + r gamma' <> dl/dv; sigma_Y(R_Y^T dl_c/dR_Y); "
                 "sigma_P(R_P^T dl_c/dR_P) (the braces of (105)/(110) without torques), in coordinates.", src),
        Function("generalized_force_half", [st, frc], d["Q_half"],
                 "The physical torques in the matrix pairing: (-k_S omega_S, tau_Y - k_Y theta_Y', "
                 "tau_P - k_P theta_P') / 2.", src),
        Function("energy", [st, par], d["energy"],
                 "E = k_c + U = x . J x + m_P g gamma . R_Y R_P c_P (constant dropped), on the constraint.", src,
                 scalar=True),
        Function("equations_110", [st, par, frc], d["Jmat"].row_join(d["f"] + d["Q_half"] - d["Jdot_x"]),
                 "(110) as the augmented 5 x 6 matrix [J | f + Q/2 - Jdot x]: x' = J^-1 (last column).", src,
                 scalar=True),
    ]
    return "Fiori's equations of motion (85)/(110) by matrix calculus on so(3) (the paper's route).", fns


# --- numerics ---------------------------------------------------------------------------------------

def _state(gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P):
    return np.array([*gamma, theta_Y, theta_P, *Omega_S, thd_Y, thd_P], float)


def accelerations(p, gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P, k=(0.0, 0.0, 0.0), tau=(0.0, 0.0),
                  as_printed: bool = False) -> dict:
    """Solve (110) for (omega_S', theta_Y'', theta_P'') (``as_printed``: with (105)'s J Omega for Jdot Omega).

    ``gamma`` = R_S^T e_z; ``Omega_S`` is the body angular velocity vector omega_S of the shell.
    """
    from rollingrobots.generated import yoke_euler_poincare as gen

    st, par = _state(gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P), p.as_array()
    if not as_printed:
        A = gen.equations_110_scalar(st, par, (*k, *tau))
        xd = np.linalg.solve(A[:, :5], A[:, 5])
        return {"Omega_S_dot": xd[:3], "theta_Y_ddot": xd[3], "theta_P_ddot": xd[4]}
    J = gen.inertia_operator(st, par)
    rhs = gen.forcing(st, par) + gen.generalized_force_half(st, [*k, *tau])
    rhs = rhs - (gen.momenta(st, par) if as_printed else gen.operator_rate(st, par))
    xd = np.linalg.solve(J, rhs)
    return {"Omega_S_dot": xd[:3], "theta_Y_ddot": xd[3], "theta_P_ddot": xd[4]}


def energy(p, gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P) -> float:
    """E = k_c + U (constant dropped) on the constraint, from (101)."""
    from rollingrobots.generated import yoke_euler_poincare as gen

    return float(gen.energy_scalar(_state(gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P), p.as_array()))


def momenta(p, gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P):
    from rollingrobots.generated import yoke_euler_poincare as gen

    return gen.momenta(_state(gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P), p.as_array())


# --- the printed fiber derivatives (87)-(95), transcribed -------------------------------------------

def printed(p, gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P) -> dict:
    """(87)-(95) as printed, at a state on the joint axes (Omega_S a vector, rates scalars).

    Key ``"94 corrected"``: (94) with its third term R_Y R_P J^_P R_P^T R_Y^T W^T R_Y Omega_P
    (W = Omega_S + Omega_Y + R_Y Omega_P R_Y^T) for the printed R_Y R_P J^_P R_P^T W R_Y Omega_P.
    """
    g = np.asarray(gamma, float)
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    OS, OY, OP = hat(Omega_S), thd_Y * IO.SIGMA["Y"], thd_P * IO.SIGMA["P"]
    c, JS, JY, JP, mP, mR, r, grav = p.c_P, p.Jhat_S, p.Jhat_Y, p.Jhat_P, p.m_P, p.m_R, p.r, p.g
    A = RY @ JY @ RY.T
    B = RY @ RP @ JP @ RP.T @ RY.T
    gc = np.outer(g, c) @ RP.T @ RY.T                       # gamma c^T R_P^T R_Y^T
    cg = RY @ RP @ np.outer(c, g)                           # R_Y R_P c gamma^T
    Wsum = OS + OY + RY @ OP @ RY.T
    out = {}
    out["87"] = IO.sigma((mR * r**2 * np.outer(g, g) + JS + A + B + mP * r * (gc + cg)) @ OS
                     + (A + B + mP * r * gc) @ OY + (B + mP * r * gc) @ RY @ OP @ RY.T)
    out["88"] = -mP * grav * RY @ RP @ c
    out["89"] = mP * grav * IO.sigma(RY @ RP @ np.outer(c, g))
    out["90"] = OS @ (mR * r * g + mP * RY @ RP @ c) + OY @ (mP * RY @ RP @ c) + RY @ OP @ (mP * RP @ c)
    gd = -OS @ g
    out["91"] = IO.sigma(np.outer(gd, mR * r * g + mP * RY @ RP @ c) @ OS + np.outer(gd, mP * RY @ RP @ c) @ OY
                     + np.outer(gd, mP * RY @ RP @ c) @ RY @ OP @ RY.T)
    out["92"] = IO.sigma_axis((A + B + mP * r * cg) @ OS + (A + B) @ OY + B @ RY @ OP @ RY.T, IO.SIGMA["Y"])
    out["93"] = IO.sigma_axis(RY.T @ (OS @ (RY @ RP @ JP + mP * r * np.outer(g, c)) + OY @ (RY @ RP @ JP)
                                  + RY @ OP @ RY.T @ (RY @ RP @ JP)) @ RP.T, IO.SIGMA["P"])
    Osy = OS + OY
    out["94"] = (Osy.T @ Osy @ RY @ JY + Wsum @ RY @ RP @ JP @ RP.T @ OP.T + RY @ RP @ JP @ RP.T @ Wsum @ RY @ OP
                 + Wsum.T @ Wsum @ RY @ RP @ JP @ RP.T + mP * r * OS @ np.outer(g, c) @ RP.T @ OP.T
                 + mP * r * RY @ RP @ np.outer(c, g) @ OS.T @ RY @ OP + mP * r * Wsum.T @ OS @ np.outer(g, c) @ RP.T
                 - mP * grav * np.outer(g, c) @ RP.T)
    third_printed = RY @ RP @ JP @ RP.T @ Wsum @ RY @ OP
    third_derived = RY @ RP @ JP @ RP.T @ RY.T @ Wsum.T @ RY @ OP
    out["94 corrected"] = out["94"] - third_printed + third_derived
    out["95"] = (RY.T @ Wsum.T @ Wsum @ RY @ RP @ JP + mP * r * RY.T @ Wsum.T @ OS @ np.outer(g, c)
                 - mP * grav * RY.T @ np.outer(g, c))
    return out


@lru_cache(maxsize=None)
def _reference(form: str):
    d = derive(form)
    args = [*d["gamma"], *d["angles"], *d["omega"], *d["rates"], *d["params"]]
    keys = {"87": "Lambda_S", "88": "dl_dgamma", "89": "gamma_diamond", "90": "dl_dv", "91": "gammadot_diamond",
            "92": "Lambda_Y", "93": "Lambda_P", "94": "dlc_dRY", "95": "dlc_dRP", "tY": "torque_Y", "tP": "torque_P"}
    return {eq: sp.lambdify(args, d[k], "numpy") for eq, k in keys.items()}


def derived(p, gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P, form: str = "book") -> dict:
    """The SymPy matrix-calculus results at a state (lambdified; a reference, not the generated code)."""
    f = _reference(form)
    a = [*gamma, theta_Y, theta_P, *Omega_S, thd_Y, thd_P, *p.as_array()]
    out = {eq: np.array(fn(*a), float) for eq, fn in f.items()}
    out["88"], out["90"] = out["88"].ravel(), out["90"].ravel()
    return out


#: what each printed formula is compared with in :func:`audit`
AUDIT_EQUATIONS = {
    "87": "dl_c/dOmega_S (fiber derivative, shell)", "88": "dl/dgamma", "89": "-gamma <> dl/dgamma",
    "90": "dl/dv", "91": "gamma' <> dl/dv", "92": "dl_c/dOmega_Y (sigma_Y)", "93": "dl_c/dOmega_P (sigma_P)",
    "94": "dl_c/dR_Y", "94 corrected": "dl_c/dR_Y, third term corrected", "95": "dl_c/dR_P",
}


#: The audit of Sec. 4.1 (and ``fiori-eom``'s two rows of (105)) labels a formula "agrees" when its
#: largest relative error over the samples is below this, "differs" otherwise.  Its size: each row
#: evaluates one expression two ways (printed, by hand; derived, by SymPy's matrix calculus, or the
#: Lagrange-d'Alembert equations), so agreement is to rounding (measured <= 6.4e-14 over 100
#: samples); 1e-10 leaves a factor 1000 for other states and machines, while the slips found are
#: O(0.1) or more ((94): 0.14, (105) as printed: 1.4).
AGREES_RTOL = 1e-10


def status(max_rel_error: float) -> str:
    """"agrees" below :data:`AGREES_RTOL` (read at call time), else "differs"."""
    return "agrees" if max_rel_error < AGREES_RTOL else "differs"


def audit(p, rng, n_samples: int = 20) -> list[dict]:
    """Printed (87)-(95) vs the matrix calculus at random states.

    (94), (95) are Jacobians in the entries of R_Y, R_P and so depend on how l_c is written off the joint
    axes: they are compared with the derivative of the printed (41) (``reference`` says so), and their
    projections sigma_Y(R_Y^T .), sigma_P(R_P^T .) -- the torques that enter (85) -- with the book's
    Lagrangian.  Everything else is compared with the book's Lagrangian.
    """
    errs = {eq: 0.0 for eq in AUDIT_EQUATIONS}
    errs.update({"94 sigma_Y(R_Y^T .)": 0.0, "95 sigma_P(R_P^T .)": 0.0})
    for _ in range(n_samples):
        g = rng.normal(size=3)
        g /= np.linalg.norm(g)
        s = (g, *rng.uniform(-np.pi, np.pi, 2), rng.normal(size=3), *rng.normal(size=2))
        pr, book, prf = printed(p, *s), derived(p, *s, form="book"), derived(p, *s, form="printed")
        for eq in AUDIT_EQUATIONS:
            ref = prf[eq.split()[0]] if eq[:2] in ("94", "95") else book[eq]
            errs[eq] = max(errs[eq], np.max(np.abs(pr[eq] - ref)) / max(np.max(np.abs(ref)), 1e-300))
        RY, RP = rot_x(s[1]), rot_y(s[2])
        for key, M, R, S, ref in (("94 sigma_Y(R_Y^T .)", pr["94"], RY, IO.SIGMA["Y"], book["tY"]),
                                  ("95 sigma_P(R_P^T .)", pr["95"], RP, IO.SIGMA["P"], book["tP"])):
            got = IO.sigma_axis(R.T @ M, S)
            errs[key] = max(errs[key], np.max(np.abs(got - ref)) / max(np.max(np.abs(ref)), 1e-300))
    rows = []
    for eq, e in errs.items():
        base = eq.split()[0]
        what = AUDIT_EQUATIONS[eq] if eq in AUDIT_EQUATIONS else \
            AUDIT_EQUATIONS[base] + f", projected {eq.split(' ', 1)[1]}"
        ref = "derivative of the printed (41)" if eq in ("94", "94 corrected", "95") else "the book's Lagrangian"
        rows.append({"eq": f"({base})" + (" " + eq.split(" ", 1)[1] if " " in eq else ""), "quantity": what,
                     "max_rel_error": float(e), "status": status(float(e)), "reference": ref})
    return rows


def reduction_70_residual(form: str = "book"):
    """(70): dl_c/dOmega_S - (dl/dOmega_S + r gamma <> dl/dv) at v = r Omega_S gamma, with *free* matrices
    (before the joints are put on their axes); a 3 x 3 SymPy matrix, zero when (70) holds."""
    free, gam, v, _, _, par, _ = _symbols()
    OS, r = free["OS"], par[1]
    ell = reduced_lagrangian_matrix(form)
    on_v = {v[i]: (r * OS * gam)[i] for i in range(3)}
    constrained = _sigma(_jacobian_matrix(ell.subs(on_v), OS))
    free_v = _sigma(_jacobian_matrix(ell, OS)).subs(on_v)
    dl_dv = sp.Matrix([sp.diff(ell, s) for s in v]).subs(on_v)
    return sp.expand(constrained - (free_v + r * _diamond(gam, dl_dv)))


def printed_88_89_symbolic():
    """(88) -m_P g R_Y R_P c_P and (89) m_P g sigma(R_Y R_P c_P gamma^T), transcribed symbolically on the
    joint axes (the symbols of :func:`derive`), for a side-by-side display with the derived ones."""
    _, gam, _, _, (tY, tP, _, _), par, _ = _symbols()
    RYv = sp.Matrix([[1, 0, 0], [0, sp.cos(tY), -sp.sin(tY)], [0, sp.sin(tY), sp.cos(tY)]])
    RPv = sp.Matrix([[sp.cos(tP), 0, sp.sin(tP)], [0, 1, 0], [-sp.sin(tP), 0, sp.cos(tP)]])
    cP = _inertias(par)[3]
    mP, g = par[6], par[8]
    return -mP * g * RYv * RPv * cP, mP * g * _sigma(RYv * RPv * cP * gam.T)


#: LaTeX names of the symbols of :func:`derive` (the paper's notation) for the book's displays
def latex_names() -> dict:
    free, gam, v, w, (tY, tP, dY, dP), par, frc = _symbols()
    names = {gam[i]: rf"\gamma_{i + 1}" for i in range(3)}
    names.update({w[i]: rf"\omega_{{S,{i + 1}}}" for i in range(3)})
    names.update({v[i]: rf"v_{i + 1}" for i in range(3)})
    names.update({tY: r"\theta_Y", tP: r"\theta_P", dY: r"\dot\theta_Y", dP: r"\dot\theta_P"})
    names.update({frc[0]: "k_S", frc[1]: "k_Y", frc[2]: "k_P", frc[3]: r"\tau_Y", frc[4]: r"\tau_P"})
    return names


def printed_90_symbolic():
    """(90) Omega_S (m_R r gamma + m_P R_Y R_P c_P) + Omega_Y (m_P R_Y R_P c_P) + R_Y Omega_P (m_P R_P c_P),
    transcribed symbolically on the joint axes (the symbols of :func:`derive`)."""
    _, gam, _, w, (tY, tP, dY, dP), par, _ = _symbols()
    RYv = sp.Matrix([[1, 0, 0], [0, sp.cos(tY), -sp.sin(tY)], [0, sp.sin(tY), sp.cos(tY)]])
    RPv = sp.Matrix([[sp.cos(tP), 0, sp.sin(tP)], [0, 1, 0], [-sp.sin(tP), 0, sp.cos(tP)]])
    cP = _inertias(par)[3]
    mR, r, mP = _inertias(par)[4], par[1], par[6]
    OS, OY, OP = _hat(w), dY * SIG["Y"], dP * SIG["P"]
    return OS * (mR * r * gam + mP * RYv * RPv * cP) + OY * (mP * RYv * RPv * cP) + RYv * OP * (mP * RPv * cP)


def printed_87_92_93_symbolic():
    """(87), (92), (93) as printed, transcribed symbolically on the joint axes (the symbols of
    :func:`derive`), for a side-by-side display with the derived fiber derivatives: the vector of the
    printed (87) (vee of the 3 x 3 matrix) and the coefficients of Sigma_Y in (92), of Sigma_P in (93).
    The same transcription as :func:`printed`, which the audit evaluates numerically."""
    _, gam, _, w, (tY, tP, dY, dP), par, _ = _symbols()
    RY = sp.Matrix([[1, 0, 0], [0, sp.cos(tY), -sp.sin(tY)], [0, sp.sin(tY), sp.cos(tY)]])
    RP = sp.Matrix([[sp.cos(tP), 0, sp.sin(tP)], [0, 1, 0], [-sp.sin(tP), 0, sp.cos(tP)]])
    JS, JY, JP, c, mR = _inertias(par)
    r, mP = par[1], par[6]
    OS, OY, OP = _hat(w), dY * SIG["Y"], dP * SIG["P"]
    A = RY * JY * RY.T
    B = RY * RP * JP * RP.T * RY.T
    gc = gam * c.T * RP.T * RY.T                              # gamma c^T R_P^T R_Y^T
    cg = RY * RP * c * gam.T                                  # R_Y R_P c gamma^T
    eq87 = _sigma((mR * r**2 * gam * gam.T + JS + A + B + mP * r * (gc + cg)) * OS
                  + (A + B + mP * r * gc) * OY + (B + mP * r * gc) * RY * OP * RY.T)
    eq92 = _sigma_axis((A + B + mP * r * cg) * OS + (A + B) * OY + B * RY * OP * RY.T, SIG["Y"])
    eq93 = _sigma_axis(RY.T * (OS * (RY * RP * JP + mP * r * gam * c.T) + OY * (RY * RP * JP)
                               + RY * OP * RY.T * (RY * RP * JP)) * RP.T, SIG["P"])
    return _vee(eq87), eq92[2, 1], eq93[0, 2]
