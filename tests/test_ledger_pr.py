"""Ledger checks for Putkaradze & Rogers (seed 000), Secs. 2-3: the items no other test checks.

Each test cites the paper's equation numbers; ``data/ledger/pr.json`` points at them.  The
formulas are transcribed here from the paper, written from scratch in NumPy/SymPy: the rails
(circles c + rho (cos th u + sin th v)), the quaternion product, the rotation of a versor by
Rodrigues' formula and the right-hand side of (2.3) are this file's own, so the checks share no
code with ``rollingrobots`` unless a docstring says so.  Tolerances: 1e-10 relative for
identities evaluated in floating point, 1e-6 for central differences (h = 1e-6).
"""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import minimize_scalar

# --- this file's own transcriptions ------------------------------------------------------


def hat(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def qmul(p, q):
    """Hamilton product, scalar first."""
    p0, pv, q0, qv = p[0], np.asarray(p[1:]), q[0], np.asarray(q[1:])
    return np.r_[p0 * q0 - pv @ qv, p0 * qv + q0 * pv + np.cross(pv, qv)]


def qconj(q):
    return np.r_[q[0], -np.asarray(q[1:])]


def rot_rodrigues(q):
    """The rotation of the versor q = (cos a/2, sin a/2 n): exp(a hat(n)) (no quaternion algebra)."""
    a = 2 * np.arctan2(np.linalg.norm(q[1:]), q[0])
    n = q[1:] / max(np.linalg.norm(q[1:]), 1e-300)
    return expm(a * hat(n))


def rot_A30(q):
    """(A.30) transcribed."""
    q0, q1, q2, q3 = q
    return np.array([[1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
                     [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
                     [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)]])


def random_versor(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


class Ball:
    """A random ball: inertia (triangle inequality), offset CM zeta_0, n circular rails."""

    def __init__(self, rng, n=3, planar=False):
        self.r, self.g = rng.uniform(0.8, 1.5), rng.uniform(0.5, 10.0)
        self.m = np.r_[rng.uniform(0.5, 2.0), rng.uniform(0.05, 0.5, n)]
        self.d = rng.uniform(0.4, 0.8, 3)
        self.n = n
        self.rails = []
        for _ in range(n):
            if planar:                   # rails in the body e1-e3 plane (Sec. 2.2)
                u, v = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
                c = np.array([rng.uniform(-0.2, 0.2), 0.0, rng.uniform(-0.2, 0.2)])
            else:
                u = rng.normal(size=3)
                u /= np.linalg.norm(u)
                v = np.cross(u, rng.normal(size=3))
                v /= np.linalg.norm(v)
                c = rng.uniform(-0.1, 0.1, 3)
            self.rails.append((c, rng.uniform(0.2, 0.5), u, v))
        self.zeta0 = np.array([rng.uniform(-0.1, 0.1), 0.0 if planar else rng.uniform(-0.1, 0.1),
                               rng.uniform(-0.1, 0.1)])

    @property
    def M(self):
        return float(np.sum(self.m))

    def Z(self, theta, k):
        """d^k zeta_i / d theta^k for i = 0..n (zeta_0 constant), rows."""
        rows = [self.zeta0 if k == 0 else np.zeros(3)]
        for (c, rho, u, v), th in zip(self.rails, theta):
            cs = [np.cos(th), -np.sin(th), -np.cos(th), np.sin(th)][k % 4]
            sn = [np.sin(th), np.cos(th), -np.sin(th), -np.cos(th)][k % 4]
            rows.append((c if k == 0 else 0) + rho * (cs * u + sn * v))
        return np.array(rows)


def omega_dot_2_3(b, Gamma, Omega, theta, thetad, thetadd, Fe_body=np.zeros(3)):
    """(2.3), first line, transcribed: [sum m_i hat(s_i)^2 - I]^{-1} [Omega x I Omega + r Fe~ x Gamma
    + sum m_i s_i x {g Gamma + Omega x (Omega x zeta_i + 2 th'_i zeta'_i) + th'^2 zeta'' + th'' zeta'}]."""
    Z0, Z1, Z2 = b.Z(theta, 0), b.Z(theta, 1), b.Z(theta, 2)
    td, tdd = np.r_[0.0, thetad], np.r_[0.0, thetadd]
    I = np.diag(b.d)
    A = -I.copy()
    rhs = np.cross(Omega, I @ Omega) + b.r * np.cross(Fe_body, Gamma)
    for i in range(b.n + 1):
        s = b.r * Gamma + Z0[i]
        A += b.m[i] * hat(s) @ hat(s)
        inner = (b.g * Gamma + np.cross(Omega, np.cross(Omega, Z0[i]) + 2 * td[i] * Z1[i]) + td[i] ** 2 * Z2[i]
                 + tdd[i] * Z1[i])
        rhs += b.m[i] * np.cross(s, inner)
    return np.linalg.solve(A, rhs), A


def phi_ddot_2_6(b, phi, phid, theta, thetad, thetadd, Fe1=0.0):
    """(2.6)-(2.7) transcribed (components 1 and 3 of the rails)."""
    Z0, Z1, Z2 = b.Z(theta, 0), b.Z(theta, 1), b.Z(theta, 2)
    td, tdd = np.r_[0.0, thetad], np.r_[0.0, thetadd]
    S, C, r, g = np.sin(phi), np.cos(phi), b.r, b.g
    num, den = -r * Fe1, b.d[1]
    for i in range(b.n + 1):
        z1, z3 = Z0[i, 0], Z0[i, 2]
        K = ((g + r * phid**2) * (z3 * S - z1 * C)
             + (r * C + z3) * (-2 * phid * td[i] * Z1[i, 2] + td[i] ** 2 * Z2[i, 0] + tdd[i] * Z1[i, 0])
             - (r * S + z1) * (2 * phid * td[i] * Z1[i, 0] + td[i] ** 2 * Z2[i, 2] + tdd[i] * Z1[i, 2]))
        num += b.m[i] * K
        den += b.m[i] * ((r * S + z1) ** 2 + (r * C + z3) ** 2)
    return num / den


def Lambda_3_1(phi):
    """(3.1) transcribed."""
    return np.array([[np.cos(phi), 0, -np.sin(phi)], [0, 1, 0], [np.sin(phi), 0, np.cos(phi)]])


# --- Sec. 2 ----------------------------------------------------------------------------------


@pytest.mark.ledger("pr", "(2.4)")
def test_2_4_hat_squared_is_the_printed_symmetric_matrix():
    """(2.4): hat(v)^2 = hat(v) hat(v) is the printed matrix (= v v^T - |v|^2 I), for symbolic v."""
    v1, v2, v3 = sp.symbols("v1:4", real=True)
    H = sp.Matrix([[0, -v3, v2], [v3, 0, -v1], [-v2, v1, 0]])
    printed = sp.Matrix([[-(v2**2 + v3**2), v1 * v2, v1 * v3], [v1 * v2, -(v1**2 + v3**2), v2 * v3],
                         [v1 * v3, v2 * v3, -(v1**2 + v2**2)]])
    assert sp.simplify(H * H - printed) == sp.zeros(3, 3)
    assert printed != sp.zeros(3, 3) and printed.T == printed


def _mass_accelerations(b, Lam, Omega, Omega_dot, theta, thetad, thetadd):
    """Spatial accelerations of m_0..m_n and of the GC, from positions x_i = z + Lam zeta_i,
    with omega = Lam Omega, rolling z' = omega x r e3 (the third line of (2.3)); written out
    by the product rule (no formula of the paper for the accelerations)."""
    e3 = np.array([0.0, 0, 1])
    Z0, Z1, Z2 = b.Z(theta, 0), b.Z(theta, 1), b.Z(theta, 2)
    td, tdd = np.r_[0.0, thetad], np.r_[0.0, thetadd]
    w, wd = Lam @ Omega, Lam @ Omega_dot          # omega' = Lam Omega' since Lam' Omega = Lam hat(Omega) Omega = 0
    a_gc = np.cross(wd, b.r * e3)
    acc = []
    for i in range(b.n + 1):
        rho, rhod = Lam @ Z0[i], Lam @ Z1[i]
        acc.append(a_gc + np.cross(wd, rho) + np.cross(w, np.cross(w, rho)) + 2 * td[i] * np.cross(w, rhod)
                   + Lam @ (td[i] ** 2 * Z2[i] + tdd[i] * Z1[i]))
    return np.array(acc)


def _balance_with_contact_force(b, Lam, Omega, theta, thetad, thetadd, Fe=np.zeros(3)):
    """(B.14)-(B.15): linear momentum balance with the contact force lambda, angular momentum balance
    about the GC with its torque (-r e3) x lambda; 6 linear equations for (Omega', lambda)."""
    e3 = np.array([0.0, 0, 1])
    Z0 = b.Z(theta, 0)
    I = np.diag(b.d)

    def residual(Wd, lam):
        acc = _mass_accelerations(b, Lam, Omega, Wd, theta, thetad, thetadd)
        lin = b.m @ acc - (lam + Fe - b.M * b.g * e3)
        ang = sum(np.cross(Lam @ Z0[i], b.m[i] * (acc[i] + b.g * e3)) for i in range(b.n + 1))
        ang = ang + Lam @ (I @ Wd + np.cross(Omega, I @ Omega)) - np.cross(-b.r * e3, lam)
        return np.r_[lin, ang]

    r0 = residual(np.zeros(3), np.zeros(3))
    Mx = np.column_stack([residual(*np.split(e, 2)) - r0 for e in np.eye(6)])
    sol = np.linalg.solve(Mx, -r0)
    return sol[:3], sol[3:]


@pytest.mark.ledger("pr", "(2.3)", "(3.36)", "(3.59)", "(B.14)", "(B.15)")
def test_2_3_by_momentum_balances_with_the_contact_force(rng):
    """(2.3) first line and (B.14)-(B.15): eliminating the contact force from the two balances gives the
    printed Omega'; the rolling constraint enters through the third line of (2.3).  Also (A.32), (3.36),
    (3.59), which restate it.  Independent: this file's momentum balances vs this file's (2.3)."""
    worst = 0.0
    for _ in range(6):
        b = Ball(rng)
        q = random_versor(rng)
        Lam = rot_rodrigues(q)
        W, Fe = rng.normal(size=3), rng.normal(size=3)
        th, thd, thdd = rng.uniform(0, 2 * np.pi, 3), rng.normal(size=3), rng.normal(size=3)
        Wd_bal, lam = _balance_with_contact_force(b, Lam, W, th, thd, thdd, Fe)
        Wd_23, _ = omega_dot_2_3(b, Lam.T @ [0, 0, 1], W, th, thd, thdd, Fe_body=Lam.T @ Fe)
        worst = max(worst, np.max(np.abs(Wd_bal - Wd_23)) / np.max(np.abs(Wd_23)))
        assert np.max(np.abs(Wd_23)) > 1e-2                # the ball does accelerate
    assert worst < 1e-10


@pytest.mark.ledger("pr", "(2.3)")
def test_2_3_matches_the_library_and_the_normal_force(rng):
    """The library's (2.3) and N of Remark 3.2.1 against this file's balances (shares the rail data only)."""
    from rollingrobots.ball import dynamics
    from rollingrobots.ball.parameters import BallParameters
    from rollingrobots.ball.rails import CircularRail

    b = Ball(rng)
    p = BallParameters(r=b.r, g=b.g, m0=float(b.m[0]), d=tuple(b.d), zeta0=tuple(b.zeta0),
                       masses=tuple(b.m[1:]), rails=tuple(CircularRail(center=c, radius=rho, u=u, v=v)
                                                          for c, rho, u, v in b.rails))
    Lam = rot_rodrigues(random_versor(rng))
    W, th, thd, thdd = rng.normal(size=3), rng.uniform(0, 6, 3), rng.normal(size=3), rng.normal(size=3)
    Wd_bal, lam = _balance_with_contact_force(b, Lam, W, th, thd, thdd)
    Wd = dynamics.omega_dot(p, Lam[2], W, th, thd, thdd)
    np.testing.assert_allclose(Wd, Wd_bal, rtol=1e-10, atol=1e-12)
    N = dynamics.normal_force(p, Lam[2], W, Wd, th, thd, thdd)
    assert N == pytest.approx(lam[2], rel=1e-10)


@pytest.mark.ledger("pr", "(2.3)", "(3.35)", "(A.31)")
def test_2_3_kinematics_quaternion_rate_and_rolling(rng):
    """(2.3) lines 2-3 and (3.35) rows 3 and 5: q' = q Omega# / 2 gives Lambda' = Lambda hat(Omega) for the
    rotation (A.30) of q; z' = (Lambda Omega x r e3)_12 is the velocity for which the material point at
    the contact point is at rest (rolling without slipping)."""
    qs = sp.symbols("q0:4", real=True)
    Ws = sp.symbols("W1:4", real=True)
    L = sp.Matrix(rot_A30(qs))
    qdot = 0.5 * sp.Matrix(qmul(np.array(qs, dtype=object), np.array([0, *Ws], dtype=object)))
    Ldot = sum((L.diff(qs[k]) * qdot[k] for k in range(4)), sp.zeros(3, 3))
    f = sp.lambdify([qs, Ws], Ldot - L * sp.Matrix(hat(Ws)), "numpy")
    e3 = np.array([0.0, 0, 1])
    for _ in range(5):
        q, W, r = random_versor(rng), rng.normal(size=3), rng.uniform(0.5, 2)
        assert np.max(np.abs(np.array(f(q, W), float))) < 1e-13
        Lam = rot_rodrigues(q)
        w = Lam @ W
        zdot = np.r_[np.cross(w, r * e3)[:2], 0.0]
        Xc = Lam.T @ (-r * e3)                       # body point now touching the floor

        def x(t):                                     # its spatial position (spatial angular velocity w)
            return t * zdot + expm(t * hat(w)) @ Lam @ Xc
        v_contact = (x(1e-6) - x(-1e-6)) / 2e-6
        assert np.max(np.abs(v_contact)) < 1e-8 and np.linalg.norm(zdot) > 1e-3


@pytest.mark.ledger("pr", "(2.6)", "(2.7)", "(2.8)", "(3.21)")
def test_2_6_2_7_are_the_planar_ball_and_2_8(rng):
    """(2.6)-(2.7) and (3.21)-(3.22): phi'' of the disk is -Omega'_2 of (2.3) at Lambda = (3.1),
    Omega = -phi' e2, with E2 normal to the rails' plane; the motion stays planar (Omega'_1 = Omega'_3 = 0);
    (2.8): z' = (Lambda Omega x r e3)_1 = -r phi'.  Also the external force F_e = F_e1 e1."""
    e3 = np.array([0.0, 0, 1])
    for _ in range(10):
        b = Ball(rng, n=2, planar=True)
        phi, phid, Fe1 = rng.uniform(-np.pi, np.pi), rng.normal(), rng.normal()
        th, thd, thdd = rng.uniform(0, 2 * np.pi, 2), rng.normal(size=2), rng.normal(size=2)
        Lam, W = Lambda_3_1(phi), np.array([0.0, -phid, 0.0])
        Wd, _ = omega_dot_2_3(b, Lam.T @ e3, W, th, thd, thdd, Fe_body=Lam.T @ [Fe1, 0, 0])
        k = phi_ddot_2_6(b, phi, phid, th, thd, thdd, Fe1)
        assert k == pytest.approx(-Wd[1], rel=1e-10, abs=1e-13)
        assert abs(Wd[0]) < 1e-12 and abs(Wd[2]) < 1e-12
        assert np.cross(Lam @ W, b.r * e3)[0] == pytest.approx(-b.r * phid, rel=1e-13)


@pytest.mark.ledger("pr", "(3.1)", "Fig. 2.2")
def test_3_1_rotation_of_the_disk():
    """(3.1): Lambda~(phi) is the rotation by phi about -e2: E1 turns counterclockwise from e1 towards e3
    (e2 into the page, Fig. 2.2), and Omega = (Lambda^-1 Lambda')^vee = -phi' e2 (Sec. 2.2)."""
    phi, phid = sp.symbols("phi phid", real=True)
    L = sp.Matrix([[sp.cos(phi), 0, -sp.sin(phi)], [0, 1, 0], [sp.sin(phi), 0, sp.cos(phi)]])
    assert sp.simplify(L.T * L) == sp.eye(3) and sp.simplify(L.det()) == 1
    assert list(L[:, 0]) == [sp.cos(phi), 0, sp.sin(phi)]
    Om = sp.simplify(L.T * L.diff(phi) * phid)
    assert Om == sp.Matrix([[0, 0, -phid], [0, 0, 0], [phid, 0, 0]])          # hat(-phid e2)
    np.testing.assert_allclose(np.array(L.subs(phi, 0.7), float), expm(0.7 * hat([0, -1.0, 0])), atol=1e-15)


# --- Sec. 3: boundary conditions (3.3)-(3.4), (3.32)-(3.33) -------------------------------


@pytest.mark.ledger("pr", "(3.3)", "(3.4)")
def test_3_3_3_4_rest_is_an_equilibrium_iff_the_CM_is_below_or_above_the_GC(rng):
    """(3.3)-(3.4): with Pi the first spatial component, at rest (phi' = theta' = theta'' = 0) the disk's
    phi'' of (2.6) is -g M Pi / D: zero iff Pi(Lambda~(phi) [sum m_i zeta_i / M]) = 0."""
    for _ in range(10):
        b = Ball(rng, n=2, planar=True)
        phi, th = rng.uniform(-np.pi, np.pi), rng.uniform(0, 2 * np.pi, 2)
        cm = b.m @ b.Z(th, 0) / b.M
        Pi = (Lambda_3_1(phi) @ cm)[0]
        k = phi_ddot_2_6(b, phi, 0.0, th, np.zeros(2), np.zeros(2))
        D = b.d[1] + sum(b.m[i] * np.sum((Lambda_3_1(phi) @ b.Z(th, 0)[i] + [0, 0, b.r]) ** 2) for i in range(3))
        assert k == pytest.approx(-b.g * b.M * Pi / D, rel=1e-10, abs=1e-14)
        assert abs(Pi) > 1e-6                        # generic: not at rest
    # and a configuration with Pi = 0: turn phi until the CM is straight below (or above) the GC
    b = Ball(rng, n=2, planar=True)
    th = rng.uniform(0, 2 * np.pi, 2)
    cm = b.m @ b.Z(th, 0) / b.M
    phi0 = np.arctan2(cm[0], cm[2])                  # (Lambda~ cm)_1 = cos phi cm_1 - sin phi cm_3 = 0
    assert abs(phi_ddot_2_6(b, phi0, 0.0, th, np.zeros(2), np.zeros(2))) < 1e-13


@pytest.mark.ledger("pr", "(3.32)", "(3.33)")
def test_3_32_3_33_rest_is_an_equilibrium_iff_the_CM_is_below_or_above_the_GC(rng):
    """(3.31)-(3.33): with Pi the first two spatial components, at rest Omega' of (2.3) vanishes iff
    Pi([q (sum m_i zeta_i / M)# q^-1]^flat) = 0; the quaternion rotation is Lambda of (A.30)."""
    e3 = np.array([0.0, 0, 1])
    for _ in range(5):
        b = Ball(rng)
        q, th = random_versor(rng), rng.uniform(0, 2 * np.pi, 3)
        cm = b.m @ b.Z(th, 0) / b.M
        spatial = qmul(qmul(q, np.r_[0.0, cm]), qconj(q))[1:]
        np.testing.assert_allclose(spatial, rot_A30(q) @ cm, atol=1e-15)
        Wd, _ = omega_dot_2_3(b, rot_A30(q).T @ e3, np.zeros(3), th, np.zeros(3), np.zeros(3))
        assert np.linalg.norm(Wd) > 1e-4 and np.linalg.norm(spatial[:2]) > 1e-4
        # rotate the ball so that the CM is on the vertical through the GC: Lambda' = R Lambda, R cm_sp || e3
        c = spatial / np.linalg.norm(spatial)
        ax = np.cross(c, e3)
        R = expm(np.arcsin(np.linalg.norm(ax)) * hat(ax / np.linalg.norm(ax))) if c[2] > 0 else \
            expm((np.pi - np.arcsin(np.linalg.norm(ax))) * hat(ax / np.linalg.norm(ax)))
        Lam = R @ rot_A30(q)
        assert np.linalg.norm((Lam @ cm)[:2]) < 1e-12
        Wd0, _ = omega_dot_2_3(b, Lam.T @ e3, np.zeros(3), th, np.zeros(3), np.zeros(3))
        assert np.linalg.norm(Wd0) < 1e-12


@pytest.mark.ledger("pr", "(3.31)", "(A.30)", "(A.33)")
def test_3_29_3_31_quaternion_rotation_is_A30_and_A33(rng):
    """(3.29)-(3.31), and the formulas after (3.36): [q v# q^-1]^flat = Lambda v with Lambda of (A.30), and
    Gamma = [q^-1 e3# q]^flat = Lambda^T e3 = (A.33); the rotation of (A.30) is that of Rodrigues."""
    for _ in range(10):
        q, v = random_versor(rng), rng.normal(size=3)
        np.testing.assert_allclose(qmul(qmul(q, np.r_[0.0, v]), qconj(q)), np.r_[0.0, rot_A30(q) @ v], atol=1e-14)
        np.testing.assert_allclose(qmul(qmul(qconj(q), [0.0, 0, 0, 1]), q)[1:], rot_A30(q).T @ [0, 0, 1], atol=1e-14)
        np.testing.assert_allclose(rot_A30(q), rot_rodrigues(q), atol=1e-13)


# --- Sec. 3.1: the disk's Pontryagin conditions (3.20)-(3.27) ---------------------------------


def _disk_sympy(n=2):
    """(3.20)-(3.22) for n masses with rails zeta_i,c(theta_i) undefined functions (this file's own)."""
    th = sp.symbols(f"th1:{n + 1}", real=True)
    thd = sp.symbols(f"thd1:{n + 1}", real=True)
    u = sp.symbols(f"u1:{n + 1}", real=True)
    phi, phid, r, g, d2, Fe1 = sp.symbols("phi phid r g d2 F_e1", real=True)
    alpha, beta, delta, za, phia, zd = sp.symbols("alpha beta delta z_a phi_a z_d", real=True)
    m = sp.symbols(f"m0:{n + 1}", positive=True)
    gam = sp.symbols(f"gamma1:{n + 1}", positive=True)
    lam = sp.symbols(f"lambda1:{2 * n + 3}", real=True)
    z1 = [sp.Symbol("zeta01", real=True)] + [sp.Function(f"zeta{i}1")(th[i - 1]) for i in range(1, n + 1)]
    z3 = [sp.Symbol("zeta03", real=True)] + [sp.Function(f"zeta{i}3")(th[i - 1]) for i in range(1, n + 1)]
    td, tdd = [0, *thd], [0, *u]
    S, C = sp.sin(phi), sp.cos(phi)

    def d(e, i, k=1):
        return 0 if i == 0 else sp.diff(e, th[i - 1], k)
    K22 = [(g + r * phid**2) * (z3[i] * S - z1[i] * C)
           + (r * C + z3[i]) * (-2 * phid * td[i] * d(z3[i], i) + td[i] ** 2 * d(z1[i], i, 2))
           - (r * S + z1[i]) * (2 * phid * td[i] * d(z1[i], i) + td[i] ** 2 * d(z3[i], i, 2))
           + ((r * C + z3[i]) * d(z1[i], i) - (r * S + z1[i]) * d(z3[i], i)) * tdd[i] for i in range(n + 1)]
    K27 = [(g + r * phid**2) * (z3[i] * S - z1[i] * C)
           + (r * C + z3[i]) * (-2 * phid * td[i] * d(z3[i], i) + td[i] ** 2 * d(z1[i], i, 2) + tdd[i] * d(z1[i], i))
           - (r * S + z1[i]) * (2 * phid * td[i] * d(z1[i], i) + td[i] ** 2 * d(z3[i], i, 2) + tdd[i] * d(z3[i], i))
           for i in range(n + 1)]
    D = d2 + sum(m[i] * ((r * S + z1[i]) ** 2 + (r * C + z3[i]) ** 2) for i in range(n + 1))
    kappa = (-r * Fe1 + sum(m[i] * K22[i] for i in range(n + 1))) / D
    L = alpha / 2 * (za - r * (phi - phia) - zd) ** 2 + beta / 2 * (-r * phid) ** 2 + \
        sum(gam[i] / 2 * u[i] ** 2 for i in range(n)) + delta
    f = [*thd, *u, phid, kappa]
    H = L + sum(lam[k] * f[k] for k in range(2 * n + 2))
    return dict(th=th, thd=thd, u=u, phi=phi, phid=phid, lam=lam, m=m, gam=gam, r=r, z1=z1, z3=z3, K22=K22,
                K27=K27, D=D, H=H, kappa=kappa, n=n)


@pytest.mark.ledger("pr", "(3.22)")
def test_3_22_is_2_7_regrouped():
    """(3.22) collects the theta''_i terms of (2.7): the difference vanishes identically."""
    s = _disk_sympy(2)
    for a, b in zip(s["K22"], s["K27"]):
        assert sp.expand(a - b) == 0
        assert a != 0


def _numeric(expr, s, rng):
    """expr at a random point: rails zeta_i1 = a cos + b sin 2th, zeta_i3 = c sin + e cos 3th (any smooth
    functions will do), then random values for every symbol."""
    rails = {}
    for i in range(1, s["n"] + 1):
        th = s["th"][i - 1]
        a, b_, c, e = rng.uniform(0.1, 0.4, 4)
        rails[s["z1"][i]] = a * sp.cos(th) + b_ * sp.sin(2 * th)
        rails[s["z3"][i]] = c * sp.sin(th) + e * sp.cos(3 * th)
    out = expr.subs(rails).doit()
    # sorted: a set's order changes with the hash seed, and the values must not
    vals = {x: rng.uniform(0.3, 1.5) for x in sorted(out.free_symbols, key=str)}
    return complex(out.subs(vals).evalf()).real


@pytest.mark.ledger("pr", "(3.20)", "(3.23)", "(3.24)", "(3.25)", "(3.26)", "(3.28)")
def test_3_23_to_3_26_pontryagin_for_the_disk(rng):
    """(3.20) -> (3.23) H_u, (3.24)-(3.25) H_uu = diag(gamma), (3.26) pi solves H_u = 0, from this file's
    (3.20)-(3.22) by SymPy differentiation (compared at random points with random smooth rails); and the
    envelope step of (3.28): d/dx H(x, pi(x)) = H_x at u = pi."""
    s = _disk_sympy(2)
    n, u, lam, m, r, phi = s["n"], s["u"], s["lam"], s["m"], s["r"], s["phi"]
    S, C = sp.sin(phi), sp.cos(phi)
    H = s["H"]
    pi = []
    for i in range(n):
        j = i + 1
        num = m[j] * ((r * C + s["z3"][j]) * sp.diff(s["z1"][j], s["th"][i])
                      - (r * S + s["z1"][j]) * sp.diff(s["z3"][j], s["th"][i]))
        printed_3_23 = s["gam"][i] * u[i] + lam[n + i] + lam[2 * n + 1] * num / s["D"]
        assert abs(_numeric(sp.diff(H, u[i]) - printed_3_23, s, rng)) < 1e-12
        assert abs(_numeric(sp.diff(H, u[i]), s, rng)) > 1e-3
        for k in range(n):
            assert sp.diff(H, u[i], u[k]) == (s["gam"][i] if i == k else 0)          # (3.24)
        pi.append(-(lam[n + i] + lam[2 * n + 1] * num / s["D"]) / s["gam"][i])     # printed (3.26)
    sub = dict(zip(u, pi))
    for i in range(n):
        assert abs(_numeric(sp.diff(H, u[i]).subs(sub), s, rng)) < 1e-12
    Hhat = H.subs(sub)
    for x in (s["phi"], s["phid"], s["thd"][0]):
        diff = sp.diff(Hhat, x) - sp.diff(H, x).subs(sub)
        assert abs(_numeric(diff, s, rng)) < 1e-10
        assert abs(_numeric(sp.diff(H, x).subs(sub), s, rng)) > 1e-3


@pytest.mark.ledger("pr", "(3.20)")
def test_3_20_printed_first_row_theta_contradicts_A12():
    """(3.20), (3.35), (A.31) print theta (no dot) as the first block of f; with it, H_theta would carry
    lambda_theta, contradicting the paper's own (A.12) H_theta = lambda_phi' kappa_theta.  With theta' (the
    reading of (3.6), (A.4)) (A.12) holds.  See errata-pr-extraction."""
    s = _disk_sympy(1)
    th, lam = s["th"][0], s["lam"]
    H_dot = s["H"]
    H_printed = H_dot - lam[0] * s["thd"][0] + lam[0] * th
    A12 = lam[3] * sp.diff(s["kappa"], th)
    assert sp.simplify(sp.diff(H_dot, th) - A12) == 0
    assert sp.simplify(sp.diff(H_printed, th) - A12) == lam[0]


# --- Sec. 3.2: the ball's Pontryagin conditions (3.58)-(3.63) ---------------------------------


@pytest.mark.ledger("pr", "(3.58)", "(3.60)", "(3.61)", "(3.62)", "(3.63)")
def test_3_58_3_60_to_3_63_pontryagin_for_the_ball(rng):
    """(3.58) (with theta' in the first row), (3.60): d kappa/d theta''_i = A^-1 (m_i s_i x zeta'_i) (kappa is
    affine in u), (3.61)-(3.62) H_uu = diag(gamma), (3.63) pi minimises H; on this file's (2.3)."""
    e3 = np.array([0.0, 0, 1])
    for _ in range(3):
        b = Ball(rng)
        q = random_versor(rng)
        Lam = rot_A30(q)
        G = Lam.T @ e3
        W, z, zd = rng.normal(size=3), rng.normal(size=2), rng.normal(size=2)
        th, thd = rng.uniform(0, 2 * np.pi, 3), rng.normal(size=3)
        lam = rng.normal(size=15)
        gam, alpha, beta, delta = rng.uniform(0.5, 2, 3), 1.3, 0.4, 0.1
        l_th, l_thd, l_q, l_W, l_z = lam[:3], lam[3:6], lam[6:10], lam[10:13], lam[13:]

        def H(u):
            kap, _ = omega_dot_2_3(b, G, W, th, thd, u)
            zdot = np.cross(Lam @ W, b.r * e3)[:2]
            f = np.r_[thd, u, 0.5 * qmul(q, np.r_[0.0, W]), kap, zdot]
            L = alpha / 2 * np.sum((z - zd) ** 2) + beta / 2 * zdot @ zdot + np.sum(gam / 2 * u**2) + delta
            return L + lam @ f
        u0 = rng.normal(size=3)
        k0, A = omega_dot_2_3(b, G, W, th, thd, u0)
        Z0, Z1 = b.Z(th, 0), b.Z(th, 1)
        for i in range(3):
            e = np.eye(3)[i]
            dk = omega_dot_2_3(b, G, W, th, thd, u0 + e)[0] - k0
            s_i = b.r * G + Z0[i + 1]
            np.testing.assert_allclose(dk, np.linalg.solve(A, b.m[i + 1] * np.cross(s_i, Z1[i + 1])), rtol=1e-9,
                                       atol=1e-12)                                        # (3.60)
        pi = np.array([-(l_thd[i] + l_W @ np.linalg.solve(A, b.m[i + 1] * np.cross(b.r * G + Z0[i + 1], Z1[i + 1])))
                       / gam[i] for i in range(3)])                                        # (3.63)
        H0 = H(pi)
        for i in range(3):
            e = 0.01 * np.eye(3)[i]
            assert H(pi + e) - H0 == pytest.approx(gam[i] * 0.01**2 / 2, rel=1e-6)      # (3.61)-(3.62)
            assert H(pi - e) - H0 == pytest.approx(gam[i] * 0.01**2 / 2, rel=1e-6)
        assert l_th.size == 3 and l_q.size == 4 and l_z.size == 2


@pytest.mark.ledger("pr", "(3.40)")
def test_3_40_running_cost_of_the_ball(rng):
    """(3.40): the generated running cost equals this file's transcription, |(Lambda Omega x r e3)_12|^2 with
    Lambda from Rodrigues (shares nothing with the generated code but the parameter layout)."""
    from rollingrobots.ball.ball_tpbvp import BallProblem, Obstacle
    from rollingrobots.ball.parameters import BallParameters

    p = BallParameters.from_json("pr_ball_three_rails.json")
    prob = BallProblem(p, gamma=(0.3, 0.7, 0.5), alpha=2.0, beta=0.5, delta=0.1,
                       obstacles=(Obstacle((0.4, 0.5), 0.3, 1.5, "tanh", 0.1),))
    for _ in range(4):
        q = random_versor(rng)
        y = np.r_[rng.uniform(0, 6, 3), rng.normal(size=3), q, rng.normal(size=3), rng.uniform(0.2, 0.8, 2),
                  rng.normal(size=15)]
        zd = rng.uniform(0, 1, 2)
        u = prob.control(y[:, None], zd)[:, 0]
        W, z = y[10:13], y[13:15]
        zdot = np.cross(rot_rodrigues(q) @ W, [0, 0, p.r])[:2]
        ob = prob.obstacles[0]
        V = ob.height * 0.5 * (1 + np.tanh(-(np.linalg.norm(z - ob.center) - ob.radius) / ob.eps))   # (3.45)-(3.46)
        want = 1.0 * np.sum((z - zd) ** 2) + 0.25 * zdot @ zdot + 0.5 * np.sum(np.array(prob.gamma) * u**2) + V + 0.1
        assert prob.running_cost(y[:, None], zd)[0] == pytest.approx(want, rel=1e-12)


# --- (3.12)-(3.17), (3.42)-(3.47): paths and obstacles ---------------------------------------


def S_3_13(t, eps):
    return 0.5 * (1 + np.tanh(-np.asarray(t, float) / eps))


def path_3_12(t, za, zb, ae, be, eps, q):
    """(3.12)/(3.42) with (3.14)-(3.17)/(3.43)-(3.44) transcribed; q is the cubic (printed or corrected)."""
    za, zb = np.asarray(za, float), np.asarray(zb, float)
    k1 = (zb - za) / (q(be) - q(ae))
    k2 = np.where(k1 != 0, zb / np.where(k1 != 0, k1, 1) - q(be), 0.0)
    zt = k1 * (np.asarray(q(t))[..., None] + k2) if za.ndim else k1 * (q(t) + k2)
    w, y = S_3_13(t - ae, eps), S_3_13(-t + be, eps)
    if za.ndim:
        w, y = w[..., None], y[..., None]
    return (za * w + zt * (1 - w)) * (1 - y) + zb * y, zt


def q_printed(ae, be):
    return lambda t: -np.asarray(t, float) ** 3 / 3 + 0.5 * (ae + be) * t - ae * be * t


def q_corrected(ae, be):
    return lambda t: -np.asarray(t, float) ** 3 / 3 + 0.5 * (ae + be) * np.asarray(t, float) ** 2 - ae * be * t


@pytest.mark.ledger("pr", "(3.12)", "(3.13)", "(3.14)", "(3.15)", "(3.42)")
def test_3_12_to_3_15_windows():
    """(3.13): S falls from 1 to 0 at 0 (S(0) = 1/2); (3.14)-(3.15): w ~ 1 before a_e, y ~ 1 after b_e;
    (3.12): z_d holds z_a before a_e, follows z~_d between, holds z_b after b_e (any z~_d); and the
    library's desired_path is this transcription (printed and corrected cubic)."""
    from rollingrobots.ball import paths

    eps = 0.01
    assert S_3_13(0.0, eps) == 0.5 and S_3_13(-1.0, eps) == pytest.approx(1.0) and S_3_13(1.0, eps) < 1e-80
    ae, be, za, zb = 0.0, 2.0, 0.0, 10.0
    t = np.array([-0.5, 0.7, 1.3, 2.5])
    for q, printed in ((q_printed(ae, be), True), (q_corrected(ae, be), False)):
        zd, zt = path_3_12(t, za, zb, ae, be, eps, q)
        np.testing.assert_allclose(zd[[0, 3]], [za, zb], atol=1e-12)
        np.testing.assert_allclose(zd[1:3], zt[1:3], atol=1e-12)
        lib, lib_t = paths.desired_path(t, za, zb, ae, be, eps, printed=printed)
        np.testing.assert_allclose(lib, zd, atol=1e-12)
        np.testing.assert_allclose(lib_t, zt, atol=1e-12)


@pytest.mark.ledger("pr", "(3.16)", "(3.17)", "Fig. 3.1")
def test_3_16_3_17_printed_cubic_fails_its_claims_and_fig_3_1():
    """(3.16)-(3.17): z~_d(a_e) = z_a and z~_d(b_e) = z_b hold for any q, but z~_d'(a_e) = z~_d'(b_e) = 0 needs
    q'(a_e) = q'(b_e) = 0: the printed q' = -t^2 + (a_e + b_e)/2 - a_e b_e does not vanish there; the corrected
    q' = -(t - a_e)(t - b_e) does.  Fig. 3.1 (a_e = 0, z_a = 0, b_e = 2, z_b = 10): with the printed cubic the
    path swings to z = -10 at t = 1, against the caption ("moves to the right"); corrected, it rises
    monotonically from rest at 0 to rest at 10.  errata-pr-cubic."""
    t, a, b = sp.symbols("t a_e b_e", real=True)
    qp = -t**3 / 3 + (a + b) * t / 2 - a * b * t
    qc = -t**3 / 3 + (a + b) * t**2 / 2 - a * b * t
    assert sp.expand(sp.diff(qc, t) + (t - a) * (t - b)) == 0
    assert sp.simplify(sp.diff(qp, t).subs(t, a)) != 0 and sp.simplify(sp.diff(qp, t).subs(t, b)) != 0
    ts = np.linspace(0, 2, 2001)
    _, zt_p = path_3_12(ts, 0.0, 10.0, 0.0, 2.0, 0.01, q_printed(0.0, 2.0))
    _, zt_c = path_3_12(ts, 0.0, 10.0, 0.0, 2.0, 0.01, q_corrected(0.0, 2.0))
    assert zt_p[[0, -1]] == pytest.approx([0.0, 10.0]) and zt_c[[0, -1]] == pytest.approx([0.0, 10.0])
    assert zt_p[1000] == pytest.approx(-10.0) and np.min(zt_p) < -9
    assert np.all(np.diff(zt_c) > 0)
    vel = np.gradient(zt_c, ts)
    assert abs(vel[0]) < 0.02 and abs(vel[-1]) < 0.02 and abs(np.gradient(zt_p, ts)[0]) > 10


@pytest.mark.ledger("pr", "(3.42)", "(3.43)", "(3.44)", "Fig. 3.2")
def test_3_43_3_44_and_fig_3_2():
    """(3.42)-(3.44), Fig. 3.2 (a_e = 0, z_a = (0, 0), b_e = 0.5, z_b = (1, 1)): the printed cubic gives
    q'(a_e) = 1/4 (the ball does not start from rest), q'(b_e) = 0 by coincidence; the corrected cubic starts
    and stops at rest; componentwise k_1, k_2 with k_2 = 0 where k_1 = 0 (text after (3.44))."""
    h = 1e-6
    for q, start_speed in ((q_printed(0.0, 0.5), "moving"), (q_corrected(0.0, 0.5), "rest")):
        _, z0 = path_3_12(np.array([0.0, h, 0.5 - h, 0.5]), np.zeros(2), np.ones(2), 0.0, 0.5, 0.01, q)
        np.testing.assert_allclose(z0[[0, 3]], [[0, 0], [1, 1]], atol=1e-12)
        v0, v1 = (z0[1] - z0[0]) / h, (z0[3] - z0[2]) / h
        assert np.max(np.abs(v1)) < 1e-4
        assert (np.max(np.abs(v0)) > 1.0) == (start_speed == "moving")
    _, zt = path_3_12(np.linspace(0, 0.5, 5), np.array([0.0, 2.0]), np.array([1.0, 2.0]), 0.0, 0.5, 0.01,
                      q_corrected(0.0, 0.5))
    np.testing.assert_allclose(zt[:, 1], 0.0)


@pytest.mark.ledger("pr", "(3.45)", "(3.46)", "(3.47)")
def test_3_45_to_3_47_obstacle_functions():
    """(3.45)-(3.46): V_j ~ h_j inside the disc |z - v_j| < rho_j, ~ 0 outside; (3.46) is (3.13); (3.47):
    ReLU^4(-y) vanishes outside and is a C^2 cutoff (in fact C^3: the fourth derivative jumps from 24 to 0)."""
    y = sp.Symbol("y", real=True)
    inside = (-y) ** 4                     # ReLU^4(-y) for y < 0; 0 for y > 0
    for k in range(4):
        assert sp.diff(inside, y, k).subs(y, 0) == 0        # matches the zero branch up to the 3rd derivative
    assert sp.diff(inside, y, 4) == 24
    h, rho, v = 2.0, 0.3, np.array([0.5, 0.5])
    V = lambda z, eps: h * S_3_13(np.linalg.norm(z - v) - rho, eps)  # noqa: E731
    assert V(v, 0.01) == pytest.approx(h) and V(v + [0.5, 0], 0.01) < 1e-10
    assert V(v + [rho, 0], 0.01) == pytest.approx(h / 2)
    from rollingrobots.ball import paths

    for z in (v, v + [0.1, 0.2], v + [0.4, 0]):
        assert paths.obstacle_potential(z, v, rho, h, kind="tanh", eps=0.01) == pytest.approx(V(z, 0.01), abs=1e-15)
        want = h * max(0.0, rho - np.linalg.norm(z - v)) ** 4
        assert paths.obstacle_potential(z, v, rho, h, kind="relu4") == pytest.approx(want, abs=1e-15)


# --- (3.28), (3.65): the endpoint conditions, signs included --------------------------------


@pytest.mark.ledger("pr", "(3.28)", "(3.65)")
def test_3_28_3_65_transversality_conditions_on_solvable_problems():
    """The boundary conditions of (3.28)/(3.65) -- H^(a) = G_a, lambda(a) = -G_x(a), H^(b) = -G_b,
    lambda(b) = G_x(b) -- on problems x' = u, L = u^2/2 + delta whose optimum is found by direct minimisation
    (no Pontryagin): each condition holds with the printed sign and fails with the other."""
    va, vb, ae, be, delta = 0.7, 1.3, 0.2, 1.5, 0.4
    # free a, b; x(a) = 0, x(b) = 1: for given a, b the optimal u is 1/(b - a)
    J = lambda a, b: va / 2 * (a - ae) ** 2 + vb / 2 * (b - be) ** 2 + 1 / (2 * (b - a)) + delta * (b - a)  # noqa: E731
    from scipy.optimize import minimize

    res = minimize(lambda ab: J(*ab), [ae, be], method="Nelder-Mead", options={"xatol": 1e-12, "fatol": 1e-15,
                                                                                "maxiter": 5000})
    a, b = res.x
    lam = -1 / (b - a)                       # H_u = u + lambda = 0 with u = 1/(b - a); lambda' = -H_x = 0
    Hhat = 0.5 * lam**2 + delta - lam**2    # H(pi) = pi^2/2 + delta + lambda pi, pi = -lambda
    G_a, G_b = va * (a - ae), vb * (b - be)
    assert Hhat == pytest.approx(G_a, abs=1e-6) and Hhat == pytest.approx(-G_b, abs=1e-6)
    assert abs(Hhat + G_a) > 1e-2 and abs(Hhat - G_b) > 1e-2
    # fixed a = 0, b = 1; free x(b) with p = k/2 (x(b) - 1)^2, x(0) = 0: u = c constant
    k = 3.0
    c = minimize_scalar(lambda c: k / 2 * (c - 1) ** 2 + c**2 / 2).x
    lam = -c
    assert lam == pytest.approx(k * (c - 1), rel=1e-6) and abs(lam + k * (c - 1)) > 1e-2          # lambda(b) = G_x(b)
    # free x(a) with p = k/2 (x(a) - 1)^2, x(1) = 0: x(0) = s, u = -s
    s = minimize_scalar(lambda s: k / 2 * (s - 1) ** 2 + s**2 / 2).x
    lam = s                                   # lambda = -u
    assert lam == pytest.approx(-k * (s - 1), rel=1e-6) and abs(lam - k * (s - 1)) > 1e-2          # lambda(a) = -G_x(a)


# --- (3.19), (3.57): sizes of the multipliers -------------------------------------------------


@pytest.mark.ledger("pr", "(3.19)", "(3.57)")
def test_3_19_3_57_multiplier_sizes():
    """(3.19): xi in R^{2n+2} and nu in R^{n+2+c} match the rows of (3.7), (3.8); (3.57): xi in R^{2n+9},
    nu in R^{n+5+c} match (3.37), (3.38) -- and not the printed nu-vector of (3.57), which has c + n + 2 rows
    (no Omega(b) - Omega_b).  The generated final conditions have the (3.38) rows (shares the generated code).
    errata-pr-357."""
    from rollingrobots.generated import ball_control_n3 as gb
    from rollingrobots.generated import disk_control_n2 as gd

    # the blocks of each printed vector, with their sizes, as transcribed from the paper
    blocks = {
        "(3.7)": lambda n, c: {"theta(a)": n, "theta'(a)": n, "phi(a)": 1, "-r phi'(a)": 1},
        "(3.8)": lambda n, c: {"Pi": c, "theta'(b)": n, "z(b)": 1, "-r phi'(b)": 1},
        "(3.37)": lambda n, c: {"theta(a)": n, "theta'(a)": n, "q(a)": 4, "Omega(a)": 3, "z(a)": 2},
        "(3.38)": lambda n, c: {"Pi": c, "theta'(b)": n, "Omega(b)": 3, "z(b)": 2},
        "(3.57) nu-vector": lambda n, c: {"Pi": c, "theta(b)": n, "z(b)": 2},
    }
    claimed = {"(3.7)": lambda n, c: 2 * n + 2, "(3.8)": lambda n, c: n + 2 + c,          # xi, nu of (3.19)
               "(3.37)": lambda n, c: 2 * n + 9, "(3.38)": lambda n, c: n + 5 + c,       # xi, nu of (3.57)
               "(3.57) nu-vector": lambda n, c: n + 5 + c}
    for n in (1, 2, 3):
        for c in (0, 1, 2, 3):
            for name, b in blocks.items():
                rows = sum(b(n, c).values())
                if name == "(3.57) nu-vector":
                    assert rows == claimed[name](n, c) - 3          # three rows short: no Omega(b) - Omega_b
                else:
                    assert rows == claimed[name](n, c), name
    assert len(gd.final_conditions(np.zeros(12), np.zeros(5), np.zeros((2, 2)), np.zeros((2, 2)), np.ones(16),
                                   np.zeros(10))) == 5 + 6     # psi (n + 2 + c = 5 with c = 1) and lambda(b) rows
    out = gb.final_conditions(np.r_[np.zeros(6), 1.0, np.zeros(23)], np.zeros(10), np.zeros((3, 3)),
                              np.zeros((3, 3)), np.ones(21), np.zeros(25))
    assert len(out) == 10 + 15                                  # psi (n + 5 + c = 10 with c = 2) and lambda(b) rows


# --- the DAE formulations (3.49)-(3.56) -------------------------------------------------------


def _kinematics(q, W):
    return 0.5 * qmul(q, np.r_[0.0, W])


@pytest.mark.ledger("pr", "(3.49)", "(3.50)")
def test_3_49_3_50_first_dae_is_equivalent_where_q0_is_nonzero(rng):
    """(3.49)-(3.50): along f_1 the derivative of h_1 = |q|^2 is 2 q0 (q0' + q^flat . Omega / 2), so h_1 = 1
    forces q0' = (q Omega# / 2)_0, the first row of (3.35), exactly where q0 != 0.  On an arc with q0 = 0 the
    DAE admits q0' = 0 and q^flat' = (q^flat x Omega)/2: |q| = 1 holds, yet it is not (3.35) -- the
    equivalence claimed after (3.50) needs q0 != 0.  errata-pr-dae."""
    qs = sp.symbols("q0:4", real=True)
    Ws = sp.symbols("W1:4", real=True)
    q0dot = sp.Symbol("q0dot", real=True)
    vec = sp.Matrix(qmul(np.array(qs, dtype=object), np.array([0, *Ws], dtype=object)))[1:, 0] / 2
    dh = sp.expand(2 * qs[0] * q0dot + 2 * sum(qs[k + 1] * vec[k] for k in range(3)))
    assert sp.factor(dh) == sp.factor(2 * qs[0] * (q0dot + (qs[1] * Ws[0] + qs[2] * Ws[1] + qs[3] * Ws[2]) / 2))
    # the spurious arc: q0 = 0 throughout, q0' = 0 (the control), q^flat' = (q0 Omega + q^flat x Omega)/2
    W = np.array([0.3, -0.8, 0.5])
    qv0 = np.array([0.6, 0.0, 0.8])                            # |q| = 1, q0 = 0, q^flat . Omega != 0

    def dae(t, y):
        return np.r_[0.0, 0.5 * (y[0] * W + np.cross(y[1:], W))]
    sol_dae = solve_ivp(dae, (0, 1), np.r_[0.0, qv0], rtol=1e-12, atol=1e-12)
    sol_ode = solve_ivp(lambda t, y: _kinematics(y, W), (0, 1), np.r_[0.0, qv0], rtol=1e-12, atol=1e-12)
    assert abs(np.linalg.norm(sol_dae.y[:, -1]) - 1) < 1e-10        # h_1 = 1 holds on the DAE arc
    assert abs(sol_ode.y[0, -1]) > 0.1                               # (3.35) leaves q0 = 0 at once
    assert np.max(np.abs(sol_dae.y[:, -1] - sol_ode.y[:, -1])) > 0.1


@pytest.mark.ledger("pr", "(3.52)", "(3.53)", "(3.54)", "(3.55)")
def test_3_51_to_3_56_second_dae_branch_and_imitator(rng):
    """(3.53)-(3.54): h_2 = |q|^2 = 1 fixes the control q0 only up to sign; the two roots give different f_2
    (q^flat' and kappa through Gamma), and only q0 = +sqrt(1 - |q^flat|^2) on the branch of the initial versor
    is (3.35).  (3.51)-(3.52): on that branch the imitator state q~0, integrated with the first row of
    q Omega#/2, equals the algebraic q0 (perfect integration up to 1e-9).  errata-pr-dae."""
    def Wt(t):
        return np.array([np.sin(t), 0.5 * np.cos(2 * t), 0.3])
    q_init = np.array([0.9, 0.3, -0.2, np.sqrt(1 - 0.81 - 0.09 - 0.04)])

    def f2(t, y, sign):                     # y = (q~0, q^flat); control q0 from h_2 = 1
        qv = y[1:]
        q0 = sign * np.sqrt(max(0.0, 1 - qv @ qv))
        return _kinematics(np.r_[q0, qv], Wt(t))      # rows: q~0' (scalar part), q^flat'
    ode = solve_ivp(lambda t, y: _kinematics(y, Wt(t)), (0, 1), q_init, rtol=1e-12, atol=1e-13)
    plus = solve_ivp(f2, (0, 1), q_init, args=(1.0,), rtol=1e-12, atol=1e-13)
    minus = solve_ivp(f2, (0, 1), q_init, args=(-1.0,), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(plus.y[1:, -1], ode.y[1:, -1], atol=1e-9)
    qv = plus.y[1:, -1]
    assert plus.y[0, -1] == pytest.approx(np.sqrt(1 - qv @ qv), abs=1e-9)        # q~0 = q0 (3.52)
    assert np.max(np.abs(minus.y[1:, -1] - ode.y[1:, -1])) > 0.1               # the other root is not (3.35)
    q_other = np.r_[-np.sqrt(1 - q_init[1:] @ q_init[1:]), q_init[1:]]
    assert np.max(np.abs(rot_A30(q_other) - rot_A30(q_init))) > 0.1             # a different attitude, not -q
