"""Ledger checks for Putkaradze & Rogers (seed 000), Appendix B: SE(3), the Euler-Poincare-Suslov
equations (B.1)-(B.16) and the claim that they give (2.3).

SE(3) is represented by 4 x 4 matrices g = [[Lambda, z], [0, 1]] and se(3) by [[hat(alpha), beta],
[0, 0]]: ad is the matrix commutator, independent of the paper's formulas.  Everything here is
this file's own NumPy/SymPy, except the final comparison with the library's (2.3)
(``dynamics.omega_dot``), which tests/test_ledger_pr.py checks against momentum balances written
from scratch.  Tolerances: 1e-12 for identities, 1e-8 for one-sided uses of the exact Frechet
derivative with a central difference (h = 1e-5).
"""

import numpy as np
import pytest
import sympy as sp
from scipy.linalg import expm, expm_frechet


def hat(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def vee(M):
    return np.array([M[2, 1], M[0, 2], M[1, 0]])


def se3(alpha, beta):
    X = np.zeros((4, 4))
    X[:3, :3], X[:3, 3] = hat(alpha), beta
    return X


def split(X):
    return vee(X[:3, :3]), X[:3, 3].copy()


def group(L, z):
    g = np.eye(4)
    g[:3, :3], g[:3, 3] = L, z
    return g


def ad(x1, x2):
    """(B.12), first line, as printed."""
    (a1, b1), (a2, b2) = x1, x2
    return np.cross(a1, a2), np.cross(a1, b2) - np.cross(a2, b1)


def ad_star(x1, m):
    """ad*_{(alpha1, beta1)}(u, v) = (u x alpha1 + v x beta1, v x alpha1): derived from <ad* m, x2> = <m, ad x2>."""
    (a1, b1), (u, v) = x1, m
    return np.cross(u, a1) + np.cross(v, b1), np.cross(v, a1)


def ad_star_printed(x1, m):
    """(B.12), second line, as printed: its beta_2 component is (u x alpha1)."""
    (a1, b1), (u, v) = x1, m
    return np.cross(u, a1) + np.cross(v, b1), np.cross(u, a1)


def pair(m, x):
    return m[0] @ x[0] + m[1] @ x[1]


@pytest.mark.ledger("pr", "(B.1)")
def test_B1_semidirect_product_is_the_matrix_product(rng):
    """(B.1): (h1, k1)(h2, k2) = (h1 h2, h1 k2 + k1) is the product of the 4 x 4 matrices; identity (I, 0),
    inverse (h^-1, -h^-1 k); K = R^3 is normal: (h, k)(I, k')(h, k)^-1 = (I, h k')."""
    def mul(g1, g2):
        return g1[0] @ g2[0], g1[0] @ g2[1] + g1[1]
    gs = [(expm(hat(rng.normal(size=3))), rng.normal(size=3)) for _ in range(3)]
    for g1, g2 in zip(gs, gs[1:]):
        prod = mul(g1, g2)
        np.testing.assert_allclose(group(*prod), group(*g1) @ group(*g2), atol=1e-13)
    h, k = gs[0]
    inv = (h.T, -h.T @ k)
    np.testing.assert_allclose(group(*mul(gs[0], inv)), np.eye(4), atol=1e-13)
    kp = rng.normal(size=3)
    conj = mul(mul(gs[0], (np.eye(3), kp)), inv)
    np.testing.assert_allclose(conj[0], np.eye(3), atol=1e-13)
    np.testing.assert_allclose(conj[1], h @ kp, atol=1e-13)


@pytest.mark.ledger("pr", "(B.2)", "(B.3)", "(B.4)")
def test_B2_B3_B4_velocities_and_body_velocities(rng):
    """(B.2)-(B.3): v_i = d/dt (Lambda xi_i + z0) = Lambda' xi_i + Lambda xi_i' + z0'; after (B.3): alpha = g^-1 g' =
    (Omega, Lambda^-1 z0') and g' xi = g(alpha xi) (linear part); (B.4): the body velocity g^-1 v_i is
    alpha xi_i + xi_i' (the dot on the second xi of (B.4) is lost in the extraction)."""
    X1, X2 = se3(rng.normal(size=3), rng.normal(size=3)), se3(rng.normal(size=3), rng.normal(size=3))
    xi0, xi1 = rng.normal(size=3), rng.normal(size=3)
    t, h = 0.4, 1e-5

    def g(t):
        return expm(t * X1 + t**2 * X2)

    def xi(t):
        return xi0 + t * xi1 + t**2 * xi0

    def a(t):
        return (g(t) @ np.r_[xi(t), 1.0])[:3]
    G, Gd = g(t), expm_frechet(t * X1 + t**2 * X2, X1 + 2 * t * X2, compute_expm=False)
    L, Ld, zd = G[:3, :3], Gd[:3, :3], Gd[:3, 3]
    xid = xi1 + 2 * t * xi0
    v = (a(t + h) - a(t - h)) / (2 * h)
    np.testing.assert_allclose(v, Ld @ xi(t) + L @ xid + zd, rtol=1e-8)                    # (B.3)
    Om, Y = split(np.linalg.inv(G) @ Gd)
    np.testing.assert_allclose(Om, vee(L.T @ Ld), atol=1e-12)
    np.testing.assert_allclose(Y, L.T @ zd, atol=1e-12)
    alpha_xi = np.cross(Om, xi(t)) + Y
    np.testing.assert_allclose(L @ alpha_xi, Ld @ xi(t) + zd, atol=1e-12)                 # g' xi = g (alpha xi)
    np.testing.assert_allclose(L.T @ v, alpha_xi + xid, rtol=1e-8)                        # (B.4)


@pytest.mark.ledger("pr", "(B.5)")
def test_B5_variation_of_the_body_velocity(rng):
    """(B.5): for g(t, s), Omega = g^-1 dg/dt and eta = g^-1 dg/ds satisfy dOmega/ds = deta/dt + ad_Omega eta, with
    ad of (B.12) (first line); and delta V = delta Omega xi for prescribed xi (V is linear in Omega)."""
    Xs = [se3(rng.normal(size=3), rng.normal(size=3)) for _ in range(4)]

    def X(t, s):
        return t * Xs[0] + s * Xs[1] + t * s * Xs[2] + t**2 * Xs[3]

    def Om(t, s):
        return np.linalg.inv(expm(X(t, s))) @ expm_frechet(X(t, s), Xs[0] + s * Xs[2] + 2 * t * Xs[3],
                                                            compute_expm=False)

    def eta(t, s):
        return np.linalg.inv(expm(X(t, s))) @ expm_frechet(X(t, s), Xs[1] + t * Xs[2], compute_expm=False)
    t, s, h = 0.3, 0.2, 1e-5
    dOm_ds = (Om(t, s + h) - Om(t, s - h)) / (2 * h)
    deta_dt = (eta(t + h, s) - eta(t - h, s)) / (2 * h)
    a, b = ad(split(Om(t, s)), split(eta(t, s)))
    np.testing.assert_allclose(dOm_ds, deta_dt + se3(a, b), atol=1e-8)
    assert np.max(np.abs(se3(a, b))) > 1e-2                       # the ad term matters
    np.testing.assert_allclose(se3(a, b), Om(t, s) @ eta(t, s) - eta(t, s) @ Om(t, s), atol=1e-12)


@pytest.mark.ledger("pr", "(B.6)", "(B.7)", "(B.13)")
def test_B6_B7_B13_diamond_operator(rng):
    """(B.13): <u, Omega xi> = u . (alpha x xi + beta) = -<u <> xi, (alpha, beta)> with u <> xi = -(xi x u, u);
    this is the definition (B.7) and the step of (B.6)."""
    for _ in range(5):
        u, xi, al, be = (rng.normal(size=3) for _ in range(4))
        dia = (-np.cross(xi, u), -u)
        assert u @ (np.cross(al, xi) + be) == pytest.approx(-pair(dia, (al, be)), rel=1e-12)
        assert u @ (np.cross(al, xi) + be) == pytest.approx(al @ np.cross(xi, u) + be @ u, rel=1e-12)


@pytest.mark.ledger("pr", "(B.12)")
def test_B12_printed_coadjoint_action_is_not_the_dual_of_ad(rng):
    """(B.12): ad is the matrix commutator; <ad*_x1 m, x2> = <m, ad_x1 x2> holds for (u x a1 + v x b1, v x a1) and
    fails for the printed (u x a1 + v x b1) . a2 + (u x a1) . b2.  errata-pr-b12."""
    worst_ok, worst_printed = 0.0, 0.0
    for _ in range(5):
        x1, x2 = (rng.normal(size=3), rng.normal(size=3)), (rng.normal(size=3), rng.normal(size=3))
        m = (rng.normal(size=3), rng.normal(size=3))
        np.testing.assert_allclose(se3(*ad(x1, x2)), se3(*x1) @ se3(*x2) - se3(*x2) @ se3(*x1), atol=1e-13)
        rhs = pair(m, ad(x1, x2))
        worst_ok = max(worst_ok, abs(pair(ad_star(x1, m), x2) - rhs))
        worst_printed = max(worst_printed, abs(pair(ad_star_printed(x1, m), x2) - rhs))
    assert worst_ok < 1e-12 and worst_printed > 1e-1


@pytest.mark.ledger("pr", "(B.6)", "(B.8)", "(B.12)")
def test_B8_integration_by_parts_gives_the_coadjoint_equation(rng):
    """(B.6) -> (B.8): for eta vanishing at the ends, int <Pi, eta' + ad_Omega eta> dt = int <-Pi' + ad*_Omega Pi, eta> dt
    (Gauss-Legendre quadrature, exact for these polynomials), so the stationarity condition is (B.8); with the
    printed ad* of (B.12) the identity fails."""
    cs = [rng.normal(size=(4, 3)) for _ in range(6)]

    def poly(c, t):
        return c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3

    def dpoly(c, t):
        return c[1] + 2 * c[2] * t + 3 * c[3] * t**2
    tq, wq = np.polynomial.legendre.leggauss(20)
    tq, wq = 0.5 * (tq + 1), 0.5 * wq                   # [0, 1]
    bump = tq * (1 - tq)                                 # eta(0) = eta(1) = 0
    dbump = 1 - 2 * tq
    lhs = rhs_ok = rhs_pr = 0.0
    for t, w, bb, db in zip(tq, wq, bump, dbump):
        Om = (poly(cs[0], t), poly(cs[1], t))
        Pi = (poly(cs[2], t), poly(cs[3], t))
        dPi = (dpoly(cs[2], t), dpoly(cs[3], t))
        eta = (bb * poly(cs[4], t), bb * poly(cs[5], t))
        deta = (db * poly(cs[4], t) + bb * dpoly(cs[4], t), db * poly(cs[5], t) + bb * dpoly(cs[5], t))
        a = ad(Om, eta)
        lhs += w * pair(Pi, (deta[0] + a[0], deta[1] + a[1]))
        for which, f in (("ok", ad_star), ("pr", ad_star_printed)):
            s = f(Om, Pi)
            val = w * pair((-dPi[0] + s[0], -dPi[1] + s[1]), eta)
            if which == "ok":
                rhs_ok += val
            else:
                rhs_pr += val
    assert lhs == pytest.approx(rhs_ok, rel=1e-12)
    assert abs(lhs - rhs_pr) > 1e-3 * abs(lhs)


@pytest.mark.ledger("pr", "(B.9)", "(B.10)")
def test_B9_rolling_is_three_constraints(rng):
    """(B.9)-(B.10): the rolling constraint Y = Omega x s_0 (text before (B.14)) is <alpha^j, (Omega, Y)> = 0 for
    alpha^j = (-s_0 x e_j, e_j), j = 1, 2, 3, of rank 3: it is not the single constraint (B.9) the text says is
    'the case relevant to the rolling ball' (the multiplier of (B.14) is a 3-vector).  errata-pr-b9."""
    s0 = rng.normal(size=3)
    alphas = np.array([np.r_[-np.cross(s0, e), e] for e in np.eye(3)])
    assert np.linalg.matrix_rank(alphas) == 3
    for _ in range(3):
        Om = rng.normal(size=3)
        assert np.max(np.abs(alphas @ np.r_[Om, np.cross(Om, s0)])) < 1e-13


def _omega_dot_from_B11(p, Lam, Omega, theta, thetad, thetadd, adstar):
    """(B.11) on SE(3) with body origin at m_0's CM: Pi = (K, P) from (B.8) (K = I Omega + sum xi_i x m_i V_i,
    P = m_0 Y + sum m_i V_i), Pi' = ad*_{(Omega, Y)} Pi + gravity + contact force lambda at the contact point
    (B.14)-(B.15), with Y = Omega x s_0; six linear equations for (Omega', lambda)."""
    m = np.array([p.m0, *p.masses])
    I = np.diag(p.d)
    Gam = Lam.T @ [0, 0, 1.0]
    z0 = np.asarray(p.zeta0)
    zeta = np.array([rail.zeta(theta[i]) for i, rail in enumerate(p.rails)])
    dz = np.array([rail.dzeta(theta[i]) for i, rail in enumerate(p.rails)])
    ddz = np.array([rail.ddzeta(theta[i]) for i, rail in enumerate(p.rails)])
    xi, xid, xidd = zeta - z0, thetad[:, None] * dz, thetad[:, None] ** 2 * ddz + thetadd[:, None] * dz
    s0 = p.r * Gam + z0
    Y = np.cross(Omega, s0)
    s0d = p.r * np.cross(Gam, Omega)

    def residual(Wd, lam):
        Yd = np.cross(Wd, s0) + np.cross(Omega, s0d)
        V = np.cross(Omega, xi) + Y + xid
        Vd = np.cross(Wd, xi) + np.cross(Omega, xid) + Yd + xidd
        K = I @ Omega + np.sum(np.cross(xi, m[1:, None] * V), 0)
        P = m[0] * Y + m[1:] @ V
        Kd = I @ Wd + np.sum(np.cross(xid, m[1:, None] * V) + np.cross(xi, m[1:, None] * Vd), 0)
        Pd = m[0] * Yd + m[1:] @ Vd
        aK, aP = adstar((Omega, Y), (K, P))
        torque = np.sum(np.cross(xi, -p.g * m[1:, None] * Gam), 0) + np.cross(-s0, lam)
        force = -p.g * m.sum() * Gam + lam
        return np.r_[Kd - aK - torque, Pd - aP - force]
    r0 = residual(np.zeros(3), np.zeros(3))
    Mx = np.column_stack([residual(*np.split(e, 2)) - r0 for e in np.eye(6)])
    sol = np.linalg.solve(Mx, -r0)
    return sol[:3], sol[3:]


@pytest.mark.ledger("pr", "(2.3)", "(B.8)", "(B.11)", "(B.12)", "(B.14)", "(B.15)")
def test_B11_B14_B15_give_2_3(rng):
    """(B.8), (B.11), (B.14)-(B.15): the Euler-Poincare-Suslov equations on SE(3), with the coadjoint action dual
    to (B.12)'s ad, gravity as an external force (it breaks the SE(3) invariance (B.8) assumes) and the contact
    force eliminated, give Omega' of (2.3) (the library's omega_dot, checked in tests/test_ledger_pr.py against
    momentum balances) and lambda . Gamma = N of Remark 3.2.1; with the printed ad* of (B.12) they do not."""
    from rollingrobots.ball import dynamics
    from rollingrobots.ball.parameters import BallParameters

    p = BallParameters.from_json("pr_ball_three_rails.json").replace(g=9.81, zeta0=[0.05, -0.03, -0.1])
    worst, worst_printed = 0.0, 0.0
    for _ in range(4):
        Lam = expm(hat(rng.normal(size=3) * 1.5))
        W, th, thd, thdd = rng.normal(size=3), rng.uniform(0, 6, 3), rng.normal(size=3), rng.normal(size=3)
        Wd_ref = dynamics.omega_dot(p, Lam[2], W, th, thd, thdd)
        Wd, lam = _omega_dot_from_B11(p, Lam, W, th, thd, thdd, ad_star)
        Wd_pr, _ = _omega_dot_from_B11(p, Lam, W, th, thd, thdd, ad_star_printed)
        scale = np.max(np.abs(Wd_ref))
        worst = max(worst, np.max(np.abs(Wd - Wd_ref)) / scale)
        worst_printed = max(worst_printed, np.max(np.abs(Wd_pr - Wd_ref)) / scale)
        N = dynamics.normal_force(p, Lam[2], W, Wd_ref, th, thd, thdd)
        assert lam @ Lam[2] == pytest.approx(N, rel=1e-9)
    assert worst < 1e-10
    assert worst_printed > 1e-2


@pytest.mark.ledger("pr", "(B.16)")
def test_B16_integration_by_parts():
    """(B.16): -int <kappa, Pi' - ad*Pi - lambda alpha> = int [<kappa', Pi> + <kappa, ad*Pi + lambda alpha>] - <kappa, Pi>|_a^b,
    by SymPy for polynomial kappa(t), Pi(t) and a polynomial stand-in R(t) for ad*Pi + lambda alpha."""
    t, a, b = sp.symbols("t a b", real=True)
    cs = sp.symbols("c0:18", real=True)
    kap = sp.Matrix([cs[0] + cs[1] * t + cs[2] * t**2, cs[3] + cs[4] * t, cs[5] * t**3])
    Pi = sp.Matrix([cs[6] * t, cs[7] + cs[8] * t**2, cs[9] + cs[10] * t])
    R = sp.Matrix([cs[11] * t, cs[12], cs[13] * t**2])
    first = sp.integrate(-(kap.T * (Pi.diff(t) - R))[0], (t, a, b))
    second = sp.integrate((kap.diff(t).T * Pi)[0] + (kap.T * R)[0], (t, a, b)) - \
        ((kap.T * Pi)[0].subs(t, b) - (kap.T * Pi)[0].subs(t, a))
    assert sp.expand(first - second) == 0
    assert sp.expand(first) != 0
