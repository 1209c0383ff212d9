"""An independent transcription of Fiori's model (seed 002) for the ledger checks (tests/test_ledger_fiori*.py).

Nothing here imports ``rollingrobots``: the so(3) operators, the point-mass bodies, the printed
Lagrangians (36)/(41) and the printed formulas of Sec. 4 and the appendices are written again from the
paper, and every derivative is taken numerically -- by the complex step (exact to rounding for the
analytic functions below; every function is written with ``.T``, never a conjugate, so that it stays
analytic) or by central differences along the motion.

Conventions (the paper's): Omega_S = hat(omega) (shell, body frame), Omega_Y = thd_Y Sigma_Y,
Omega_P = thd_P Sigma_P, R_Y = rot_x(theta_Y), R_P = rot_y(theta_P), gamma = R_S^T e_z, v = R_S^T q';
pairing <A, B> = tr(A^T B); fiber derivative dl/dOmega = the so(3) element with <dl/dOmega, Psi> =
directional derivative along Psi, i.e. hat(grad_omega l)/2 (Sec. 2.1, since <hat a, hat b> = 2 a.b).
"""

from __future__ import annotations

import numpy as np

E_Z = np.array([0.0, 0.0, 1.0])

# Sec. 5.2's values (SI)
PAR = dict(m_S=2.0, r=0.3, m_b=2.0, b=0.2, m_h=5.0, h=0.5, m_P=1.0, l=0.2, g=9.81)


def rel(a, b):
    """Largest absolute difference relative to the largest entry of ``b`` (the tests' error)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def hat(x):
    """(2)."""
    x1, x2, x3 = x
    z = 0 * x1
    return np.array([[z, -x3, x2], [x3, z, -x1], [-x2, x1, z]])


def vee(W):
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


SIG_Y, SIG_P, SIG_C = hat([1.0, 0, 0]), hat([0, 1.0, 0]), hat([0, 0, 1.0])     # (3)


def sigma(M):
    """sigma(M) = (M - M^T)/2 (below (53))."""
    return 0.5 * (M - M.T)


def sigma_axis(M, S):
    """sigma_Y, sigma_P of (76), (82): tr(M^T S)/2 S."""
    return 0.5 * np.trace(M.T @ S) * S


def sigma_bar_P(M):
    """The projection onto span{Sigma_P, Sigma_C} (Appendix B, before (120))."""
    return sigma_axis(M, SIG_P) + sigma_axis(M, SIG_C)


def diamond(a, b):
    """(54): a <> b := -sigma(a b^T)."""
    return -sigma(np.outer(a, b))


def bracket(A, B):
    return A @ B - B @ A


def ad_star(Om, La):
    """ad*_Omega(Lambda) = [Lambda, Omega]: the dual of ad under tr(A^T B) (checked in the tests)."""
    return bracket(La, Om)


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    o, z = 1 + 0 * a, 0 * a
    return np.array([[o, z, z], [z, c, -s], [z, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    o, z = 1 + 0 * a, 0 * a
    return np.array([[c, z, s], [z, o, z], [-s, z, c]])


def expm_so3(w):
    """Rodrigues' formula (real input)."""
    w = np.asarray(w, float)
    th = np.sqrt(w @ w)
    K = hat(w)
    if th < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K


# --- the bodies, as point masses (cubatures exact for the second moments) -----------------------------

def bodies(p=PAR):
    """Point masses (positions in the body's own frame, masses) of the shell, the yoke and the pendulum.

    Shell: the six vertices +-r e_i with m_S/6 each (a spherical 3-design: the same mass, first and second
    moments as the uniform thin shell). Rods: two Gauss points at centre +- L/(2 sqrt 3) along the rod, half
    the mass each (exact for polynomials of degree 3 along the rod). The yoke's four rods as Sec. 2.3
    describes them (the arrangement giving the printed j_xx, j_yy): length b along y at x = +-h/2, length h
    along x at y = +-b/2; the pendulum: length l from the pivot along -z.
    """
    r = p["r"]
    shell = [(s * r * e, p["m_S"] / 6) for e in np.eye(3) for s in (1, -1)]

    def rod(m, L, centre, direction):
        d = L / (2 * np.sqrt(3)) * np.asarray(direction, float)
        return [(np.asarray(centre, float) + s * d, m / 2) for s in (1, -1)]

    yoke = []
    for sx in (1, -1):
        yoke += rod(p["m_b"], p["b"], [sx * p["h"] / 2, 0, 0], [0, 1, 0])
    for sy in (1, -1):
        yoke += rod(p["m_h"], p["h"], [0, sy * p["b"] / 2, 0], [1, 0, 0])
    pend = rod(p["m_P"], p["l"], [0, 0, -p["l"] / 2], [0, 0, 1])
    return {"S": shell, "Y": yoke, "P": pend}


def moments(points):
    m = sum(mi for _, mi in points)
    first = sum(mi * q for q, mi in points)
    Jhat = sum(mi * np.outer(q, q) for q, mi in points)
    J = sum(mi * ((q @ q) * np.eye(3) - np.outer(q, q)) for q, mi in points)
    return m, first, Jhat, J


def constants(p=PAR):
    """The paper's closed forms of Sec. 2.3 (J^_S = j_S/2 I, J^_Y = diag(j_yy, j_xx, 0), ...)."""
    jxx = (p["m_b"] / 6 + p["m_h"] / 2) * p["b"] ** 2
    jyy = (p["m_b"] / 2 + p["m_h"] / 6) * p["h"] ** 2
    jP = p["m_P"] * p["l"] ** 2 / 3
    return dict(JS=p["m_S"] * p["r"] ** 2 / 3 * np.eye(3), JY=np.diag([jyy, jxx, 0.0]), JP=np.diag([0, 0, jP]),
                c=np.array([0, 0, -p["l"] / 2]), mR=p["m_S"] + 2 * (p["m_b"] + p["m_h"]) + p["m_P"],
                jxx=jxx, jyy=jyy, jP=jP)


# --- the printed Lagrangians --------------------------------------------------------------------------

def ell(gam, tY, tP, w, dY, dP, v, p=PAR, RY=None, RP=None, OmPbar=None):
    """The reduced Lagrangian (36) as printed (J^_R read as J^_S, constant dropped).

    ``RY``, ``RP``: free matrices in place of rot_x(tY), rot_y(tP) (for the Jacobians (94), (95));
    ``OmPbar``: a free so(3) matrix in place of R_Y Omega_P R_Y^T (Appendix B's (119))."""
    k = constants(p)
    RY = rot_x(tY) if RY is None else RY
    RP = rot_y(tP) if RP is None else RP
    OS, OY, OP = hat(w), dY * SIG_Y, dP * SIG_P
    Wp = OS + OY + (RY @ OP @ RY.T if OmPbar is None else OmPbar)
    B = RY @ RP @ k["JP"] @ RP.T @ RY.T
    Wy = OY + OS
    xi = RY @ RP @ k["c"]
    return (0.5 * k["mR"] * (v @ v) + 0.5 * np.trace(OS @ k["JS"] @ OS.T)
            + 0.5 * np.trace(Wy @ RY @ k["JY"] @ RY.T @ Wy.T) + p["m_P"] * v @ (Wp @ xi)
            + 0.5 * np.trace(Wp @ B @ Wp.T) - p["m_P"] * p["g"] * gam @ xi)


def ell_c(gam, tY, tP, w, dY, dP, p=PAR, **kw):
    """(40): l_c = l at v = r Omega_S gamma."""
    return ell(gam, tY, tP, w, dY, dP, p["r"] * hat(w) @ gam, p, **kw)


def ell_c_41(gam, tY, tP, w, dY, dP, p=PAR, RY=None, RP=None):
    """(41) as printed (a transcription of its own, for the comparison with (40))."""
    k = constants(p)
    RY = rot_x(tY) if RY is None else RY
    RP = rot_y(tP) if RP is None else RP
    OS, OY, OP = hat(w), dY * SIG_Y, dP * SIG_P
    Wp = OS + OY + RY @ OP @ RY.T
    B = RY @ RP @ k["JP"] @ RP.T @ RY.T
    Wy = OY + OS
    xi = RY @ RP @ k["c"]
    return (0.5 * k["mR"] * p["r"] ** 2 * np.trace(OS @ np.outer(gam, gam) @ OS.T)
            + 0.5 * np.trace(OS @ k["JS"] @ OS.T) + 0.5 * np.trace(Wy @ RY @ k["JY"] @ RY.T @ Wy.T)
            + p["m_P"] * p["r"] * gam @ OS.T @ Wp @ xi + 0.5 * np.trace(Wp @ B @ Wp.T)
            - p["m_P"] * p["g"] * gam @ xi)


def potential(gam, tY, tP, p=PAR):
    k = constants(p)
    return p["m_P"] * p["g"] * gam @ (rot_x(tY) @ rot_y(tP) @ k["c"])


# --- derivatives ----------------------------------------------------------------------------------------

H_CS = 1e-30


def cs_grad(f, x):
    """Complex-step gradient of a real-analytic f at the real vector x."""
    x = np.asarray(x, float)
    g = np.empty(x.size)
    for i in range(x.size):
        xc = x.astype(complex)
        xc[i] += 1j * H_CS
        g[i] = np.imag(f(xc)) / H_CS
    return g


def state_fn(fun, p=PAR):
    """f(z) with z = (gamma (3), tY, tP, omega (3), dY, dP, v (3)) for fun(gam, tY, tP, w, dY, dP, v, p)."""
    return lambda z: fun(z[0:3], z[3], z[4], z[5:8], z[8], z[9], z[10:13], p)


def fiber(s, p=PAR):
    """The derivatives of Sec. 3-4 at the state s = (gamma, tY, tP, omega, dY, dP) (12 numbers), all from
    the printed (36) by the complex step:

    A_c = dl_c/dOmega_S (70 left), A_f = dl/dOmega_S at v = r Omega_S gamma (112), a = dl/dgamma (88),
    pv = dl/dv (90), L_Y, L_P = the coefficients of dl_c/dOmega_Y, dl_c/dOmega_P on Sigma_Y, Sigma_P,
    T_Y, T_P = the coefficients of sigma_Y(R_Y^T dl_c/dR_Y), sigma_P(R_P^T dl_c/dR_P) -- the directional
    derivatives of l_c along R_Y -> R_Y exp(e Sigma_Y), i.e. dl_c/dtheta_Y / 2 (the pairing's factor 2)."""
    s = np.asarray(s, float)
    gam, w = s[0:3], s[5:8]
    v = p["r"] * hat(w) @ gam
    g_l = cs_grad(state_fn(ell, p), np.r_[s, v])
    g_lc = cs_grad(lambda z: ell_c(z[0:3], z[3], z[4], z[5:8], z[8], z[9], p), s)
    return {"A_c": 0.5 * hat(g_lc[5:8]), "A_f": 0.5 * hat(g_l[5:8]), "a": g_l[0:3], "pv": g_l[10:13],
            "L_Y": 0.5 * g_lc[8], "L_P": 0.5 * g_lc[9], "T_Y": 0.5 * g_lc[3], "T_P": 0.5 * g_lc[4],
            "dl_dtheta": g_l[3:5], "dl_dthetadot": g_l[8:10]}


def jacobian_in(f, M):
    """The 3 x 3 Jacobian of the scalar f in the entries of M (complex step)."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Mc = M.astype(complex)
            Mc[i, j] += 1j * H_CS
            out[i, j] = np.imag(f(Mc)) / H_CS
    return out


# --- states and the true motion ---------------------------------------------------------------------------

def random_state(rng):
    """(R_S, s) with s = (gamma, tY, tP, omega, dY, dP)."""
    RS = expm_so3(rng.normal(size=3) * 2)
    return RS, np.r_[RS.T @ E_Z, rng.uniform(-np.pi, np.pi, 2), rng.normal(size=3), rng.normal(size=2)]


def s_dot(s, acc):
    """d/dt of s = (gamma, tY, tP, omega, dY, dP) given acc = (omega', thetaY'', thetaP'') (gamma' = -Omega gamma,
    the advection (39), checked separately)."""
    gam, w = s[0:3], s[5:8]
    return np.r_[-hat(w) @ gam, s[8], s[9], acc]


def d_dt(F, s, sd, h=1e-6):
    """Central difference of F along the motion through s with velocity sd."""
    return (F(s + h * sd) - F(s - h * sd)) / (2 * h)
