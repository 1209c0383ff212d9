"""The generalized inertia operator J of Fiori (97)-(99), Lemma 1 and the Appendix C inversion.

J maps (Omega_S, Omega_Y, Omega_P) in so(3) x span{Sigma_Y} x span{Sigma_P} to the momenta
(Lambda_S, Lambda_Y, Lambda_P) of (96)-(98), with the projections (131) sigma (onto so(3)), sigma_Y,
sigma_P (onto the joint axes, Sigma_Y = [[e_x]], Sigma_P = [[e_y]]).  Transcribed from the paper; the
audit compares (101) k_c = tr(Omega^T J Omega)/2 with the kinetic energy built from the bodies'
positions, samples the eigenvalues of the 5 x 5 matrix of the quadratic form (Lemma 1), and solves
(132) by the Appendix C system and by a direct least-squares solve of the linear map.
"""

from __future__ import annotations

import numpy as np

from rollingrobots.yoke.lagrangian import hat, rot_x, rot_y

__all__ = ["blocks", "apply", "kinetic_energy_101", "quadratic_form_matrix", "invert_appendix_c", "SIGMA"]

SIGMA = {"Y": hat([1.0, 0, 0]), "P": hat([0, 1.0, 0]), "C": hat([0, 0, 1.0])}


def sigma(M):
    return 0.5 * (M - M.T)


def sigma_axis(M, S):
    return 0.5 * np.trace(M.T @ S) * S


def blocks(p, gamma, theta_Y, theta_P):
    """J_SS ... J_PP of (99)."""
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    g = np.asarray(gamma, float)
    c = p.c_P
    JP_s = RY @ RP @ p.Jhat_P @ RP.T @ RY.T
    JSS = (p.m_R * p.r**2 * np.outer(g, g) + p.Jhat_S + RY @ p.Jhat_Y @ RY.T + JP_s
           + p.m_P * p.r * (np.outer(g, c) @ RP.T @ RY.T + RY @ RP @ np.outer(c, g)))
    JSY = RY @ p.Jhat_Y @ RY.T + JP_s + p.m_P * p.r * np.outer(g, c) @ RP.T @ RY.T
    JSP = (RY @ RP @ p.Jhat_P + p.m_P * p.r * np.outer(g, c)) @ RP.T
    JYY = RY @ (p.Jhat_Y + RP @ p.Jhat_P @ RP.T) @ RY.T
    JYP = RY @ RP @ p.Jhat_P @ RP.T
    JPP = RP @ p.Jhat_P @ RP.T
    return {"SS": JSS, "SY": JSY, "SP": JSP, "YS": JSY.T, "YY": JYY, "YP": JYP, "PS": JSP.T, "PY": JYP.T,
            "PP": JPP, "RY": RY}


def apply(B, OS, OY, OP):
    """(98): the momenta (Lambda_S, Lambda_Y, Lambda_P)."""
    RY = B["RY"]
    LS = sigma(B["SS"] @ OS) + sigma(B["SY"] @ OY) + sigma(B["SP"] @ OP @ RY.T)
    LY = sigma_axis(B["YS"] @ OS, SIGMA["Y"]) + sigma_axis(B["YY"] @ OY, SIGMA["Y"]) \
        + sigma_axis(B["YP"] @ OP @ RY.T, SIGMA["Y"])
    LP = sigma_axis(B["PS"] @ OS @ RY, SIGMA["P"]) + sigma_axis(B["PY"] @ OY @ RY, SIGMA["P"]) \
        + sigma_axis(B["PP"] @ OP, SIGMA["P"])
    return LS, LY, LP


def kinetic_energy_101(B, OS, OY, OP):
    """(101): k_c = tr(Omega^T J Omega)/2, with tr(A^T B) the inner product of matrices."""
    LS, LY, LP = apply(B, OS, OY, OP)
    return 0.5 * (np.trace(OS.T @ LS) + np.trace(OY.T @ LY) + np.trace(OP.T @ LP))


def _coords(OS, OY, OP):
    return np.array([0.5 * np.trace(OS.T @ SIGMA["Y"]), 0.5 * np.trace(OS.T @ SIGMA["P"]),
                     0.5 * np.trace(OS.T @ SIGMA["C"]), 0.5 * np.trace(OY.T @ SIGMA["Y"]),
                     0.5 * np.trace(OP.T @ SIGMA["P"])])


def _from_coords(x):
    return (x[0] * SIGMA["Y"] + x[1] * SIGMA["P"] + x[2] * SIGMA["C"], x[3] * SIGMA["Y"], x[4] * SIGMA["P"])


def linear_map_matrix(B):
    """J as a 5 x 5 matrix in the coordinates (133) (columns: images of the basis)."""
    return np.column_stack([_coords(*apply(B, *_from_coords(e))) for e in np.eye(5)])


def quadratic_form_matrix(B):
    """Q with k_c = xi^T Q xi / 2 for xi = (X_Y, X_P, X_C, Y_Y, Z_P): Q = 2 * (the map in coordinates),
    since tr(A^T B) = 2 a.b for A = hat(a), B = hat(b)."""
    return 2 * linear_map_matrix(B)


def invert_appendix_c(B, H, K, W, corrected: bool = False):
    """The 5 x 5 system after (134) as printed (``corrected``: entries (2, 4), (3, 4) read
    tr(Sigma_P^T J_SY Sigma_Y), tr(Sigma_C^T J_SY Sigma_Y), the coefficients of the map)."""
    S_Y, S_P, S_C = SIGMA["Y"], SIGMA["P"], SIGMA["C"]
    RY = B["RY"]
    JSS, JSY, JSP, JYY, JYP, JPS, JPY, JPP = (B[k] for k in ("SS", "SY", "SP", "YY", "YP", "PS", "PY", "PP"))
    tr = np.trace
    rows = []
    for S in (S_Y, S_P, S_C):
        rows.append([tr(S_Y.T @ JSS @ S), tr(S_P.T @ JSS @ S), tr(S_C.T @ JSS @ S), tr(S_Y.T @ JSY @ S),
                     tr(RY @ S_P.T @ JSP.T @ S)])
    if corrected:
        rows[1][3] = tr(S_P.T @ JSY @ S_Y)
        rows[2][3] = tr(S_C.T @ JSY @ S_Y)
    rows.append([tr(S_Y.T @ JSY @ S_Y), tr(S_P.T @ JSY @ S_Y), tr(S_C.T @ JSY @ S_Y), tr(S_Y.T @ JYY @ S_Y),
                 tr(RY @ S_P.T @ JYP.T @ S_Y)])
    rows.append([tr(RY.T @ S_Y.T @ JPS.T @ S_P), tr(RY.T @ S_P.T @ JPS.T @ S_P), tr(RY.T @ S_C.T @ JPS.T @ S_P),
                 tr(RY.T @ S_Y.T @ JPY.T @ S_P), tr(S_P.T @ JPP @ S_P)])
    rhs = np.array([tr(H.T @ S_Y), tr(H.T @ S_P), tr(H.T @ S_C), tr(K.T @ S_Y), tr(W.T @ S_P)])
    return np.linalg.solve(np.array(rows), rhs)


# --- Lemma 1 on the whole of (so(3))^3 ----------------------------------------------------------------

def kinetic_energy_general(p, gamma, theta_Y, theta_P, OS, OY, OP):
    """The constrained kinetic energy (v = r Omega_S gamma) for *any* Omega_Y, Omega_P in so(3), not
    only on the joint axes: the moment expansion of :mod:`rollingrobots.yoke.lagrangian` with
    W_Y = Omega_S R_Y + R_Y Omega_Y, W_P = Omega_S R_Y R_P + R_Y Omega_Y R_P + R_Y R_P Omega_P."""
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    v = p.r * OS @ np.asarray(gamma, float)
    WY = OS @ RY + RY @ OY
    WP = OS @ RY @ RP + RY @ OY @ RP + RY @ RP @ OP
    return (0.5 * p.m_R * v @ v + 0.5 * np.trace(OS @ p.Jhat_S @ OS.T) + 0.5 * np.trace(WY @ p.Jhat_Y @ WY.T)
            + p.m_P * v @ (WP @ p.c_P) + 0.5 * np.trace(WP @ p.Jhat_P @ WP.T))


def quadratic_form_full(p, gamma, theta_Y, theta_P):
    """The 9 x 9 matrix G with k_c = xi^T G xi / 2 on (so(3))^3, xi = (omega_S, omega_Y, omega_P) (the
    vectors of the three matrices), by polarization of :func:`kinetic_energy_general` (exact for a
    quadratic form, up to rounding).  Lemma 1 asks whether G is positive definite."""
    def k(xi):
        return kinetic_energy_general(p, gamma, theta_Y, theta_P, hat(xi[:3]), hat(xi[3:6]), hat(xi[6:]))

    E = np.eye(9)
    G = np.empty((9, 9))
    for i in range(9):
        for j in range(9):
            G[i, j] = k(E[i] + E[j]) - k(E[i]) - k(E[j])
    return 0.5 * (G + G.T)
