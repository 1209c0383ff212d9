"""Ledger checks for Fiori (seed 002), Sec. 2 and Sec. 3.1-3.4: the so(3) identities, the inertia tensors,
the kinetic energies (19)-(41) from point-mass bodies, the rolling constraint, and the variations (45)-(65).

Independent of the library: everything comes from tests/_fiori_ledger_model.py (a transcription of its
own, NumPy only) and SymPy. Where a check is a pure identity it is asserted to 1e-12 (rounding); central
differences of step 1e-6 to 1e-7 relative (truncation ~1e-12, rounding ~1e-10); Gauss-Legendre quadrature
of smooth integrands with 40 nodes to 1e-10. Each "as printed" check asserts a relative difference above
1e-2 at one of its samples at least (observed up to O(1)): a printed formula that is not an identity.
"""

import numpy as np
import pytest
import sympy as sp

import _fiori_ledger_model as M
from _fiori_ledger_model import E_Z, PAR, hat, sigma, diamond, bracket, rot_x, rot_y, expm_so3, rel


@pytest.fixture
def rng():
    return np.random.default_rng(20261215)


# --- Sec. 2.1: so(3) ---------------------------------------------------------------------------------------

@pytest.mark.ledger("fiori", "(1)")
def test_cross_product_norm_1():
    """(1): |x x z|^2 = |x|^2 |z|^2 - (x^T z)^2, symbolically."""
    x, z = sp.Matrix(sp.symbols("x1:4", real=True)), sp.Matrix(sp.symbols("z1:4", real=True))
    assert sp.expand(x.cross(z).dot(x.cross(z)) - (x.dot(x) * z.dot(z) - x.dot(z) ** 2)) == 0


@pytest.mark.ledger("fiori", "(2)", "(3)")
def test_hat_map_2_basis_3_and_pairing(rng):
    """(2): [[x]] z = x x z and [[x]] is skew; (3): Sigma_Y, Sigma_P, Sigma_C = [[e_x]], [[e_y]], [[e_z]] are a
    basis, orthogonal under <A, B> = tr(A^T B) = -tr(AB) with norm^2 2; the commutator is skew and
    antisymmetric; -Omega^2 is non-negative definite (Sec. 2.1)."""
    for _ in range(5):
        x, z = rng.normal(size=(2, 3))
        assert hat(x) @ z == pytest.approx(np.cross(x, z), abs=1e-14)
        assert np.max(np.abs(hat(x) + hat(x).T)) == 0
        O, P = hat(x), hat(z)
        assert np.trace(O.T @ P) == pytest.approx(-np.trace(O @ P), abs=1e-14)
        assert np.max(np.abs(bracket(O, P) + bracket(P, O))) < 1e-14
        assert np.max(np.abs(bracket(O, P) + bracket(O, P).T)) < 1e-14
        assert np.linalg.eigvalsh(-O @ O).min() > -1e-14
    basis = [M.SIG_Y, M.SIG_P, M.SIG_C]
    for S, e in zip(basis, np.eye(3)):
        assert np.array_equal(S, hat(e))
    G = np.array([[np.trace(A.T @ B) for B in basis] for A in basis])
    assert np.array_equal(G, 2 * np.eye(3))
    assert np.linalg.matrix_rank(np.array([S.ravel() for S in basis])) == 3


@pytest.mark.ledger("fiori", "(4)")
def test_adjoint_representation_4(rng):
    """(4): Ad_R(Omega) = R Omega R^T is in so(3) and Ad_R [[x]] = [[R x]] (the spatial angular velocity of
    Sec. 2.4's observation and of (37))."""
    for _ in range(5):
        R, x = expm_so3(rng.normal(size=3)), rng.normal(size=3)
        A = R @ hat(x) @ R.T
        assert np.max(np.abs(A + A.T)) < 1e-14 and A == pytest.approx(hat(R @ x), abs=1e-14)


@pytest.mark.ledger("fiori", "(5)")
def test_trace_of_outer_product_5(rng):
    """(5): |x|^2 = tr(x x^T)."""
    x = rng.normal(size=3)
    assert np.trace(np.outer(x, x)) == pytest.approx(x @ x, rel=1e-15)


@pytest.mark.ledger("fiori", "(131)")
def test_projections_131_and_sigma_Y_sigma_P(rng):
    """(131): sigma(M) = sum_k tr(Sigma_k^T M)/2 Sigma_k equals (M - M^T)/2; sigma_Y, sigma_P of (76), (82)
    are orthogonal projectors (idempotent, self-adjoint under the trace pairing, tr(Sigma^T Sigma) = 2)."""
    for _ in range(5):
        A, B = rng.normal(size=(2, 3, 3))
        s131 = sum(M.sigma_axis(A, S) for S in (M.SIG_Y, M.SIG_P, M.SIG_C))
        assert s131 == pytest.approx(0.5 * (A - A.T), abs=1e-14)
        for S in (M.SIG_Y, M.SIG_P):
            P = M.sigma_axis(A, S)
            assert M.sigma_axis(P, S) == pytest.approx(P, abs=1e-14)
            assert np.trace(M.sigma_axis(A, S).T @ B) == pytest.approx(np.trace(A.T @ M.sigma_axis(B, S)), abs=1e-13)


@pytest.mark.ledger("fiori", "(54)", "(55)")
def test_diamond_54_and_the_chain_55(rng):
    """(54): a <> b := -sigma(a b^T) = sigma(b a^T). (55): [[a x b]] = [[[a]], [[b]]] (the extraction lost the
    comma of the Lie bracket) = -2 sigma(a b^T) = 2 a <> b holds, but the printed middle member a b^T - b a^T
    is minus [[a x b]] (erratum (errata-fiori-55)); Sec. 3.3: the diamond is half the hat of the cross product."""
    for _ in range(5):
        a, b = rng.normal(size=(2, 3))
        assert diamond(a, b) == pytest.approx(sigma(np.outer(b, a)), abs=1e-15)
        H = hat(np.cross(a, b))
        assert bracket(hat(a), hat(b)) == pytest.approx(H, abs=1e-14)
        assert -2 * sigma(np.outer(a, b)) == pytest.approx(H, abs=1e-14)
        assert 2 * diamond(a, b) == pytest.approx(H, abs=1e-14)
        assert np.outer(b, a) - np.outer(a, b) == pytest.approx(H, abs=1e-14)       # the derived middle member
        printed_middle = np.outer(a, b) - np.outer(b, a)
        assert rel(printed_middle, H) == pytest.approx(2.0)                           # = -H: a sign


@pytest.mark.ledger("fiori", "(50)", "(117)")
def test_ad_star_is_the_dual_of_ad(rng):
    """Sec. 2.1 / (50): <ad*_Omega Lambda, Psi> = <Lambda, [Omega, Psi]> gives ad*_Omega Lambda = [Lambda, Omega];
    (117): Ad*_R(X) = R^T X R is the dual of Ad_R."""
    for _ in range(5):
        O, L, P = (hat(x) for x in rng.normal(size=(3, 3)))
        assert np.trace(M.ad_star(O, L).T @ P) == pytest.approx(np.trace(L.T @ bracket(O, P)), abs=1e-13)
        R = expm_so3(rng.normal(size=3))
        assert np.trace((R.T @ L @ R).T @ P) == pytest.approx(np.trace(L.T @ (R @ P @ R.T)), abs=1e-13)


# --- Sec. 2.2: inertia tensors -------------------------------------------------------------------------

def _cloud(rng, n=7, centred=False):
    q, m = rng.normal(size=(n, 3)), rng.uniform(0.5, 2.0, n)
    if centred:
        q = q - (m @ q) / m.sum()
    return q, m


@pytest.mark.ledger("fiori", "(6)", "(7)", "(8)", "(9)", "(10)", "(11)", "(12)", "(13)", "(14)", "(15)")
def test_kinetic_energy_forms_6_to_15(rng):
    """(6)-(15) for a cloud of point masses (the integrals become sums): K (6) = (7) = w^T J w / 2 with J of
    (8); (9) = (10) with Rdot = R Omega and J^ of (11); (12), (13) relate J and J^; (14) = (7) with
    J = -sum m [[q]]^2 (15)."""
    q, m = _cloud(rng)
    w = rng.normal(size=3)
    R = expm_so3(rng.normal(size=3))
    Rd = R @ hat(w)
    J = sum(mi * ((qi @ qi) * np.eye(3) - np.outer(qi, qi)) for qi, mi in zip(q, m))          # (8)
    Jh = sum(mi * np.outer(qi, qi) for qi, mi in zip(q, m))                                   # (11)
    K6 = 0.5 * sum(mi * np.cross(w, qi) @ np.cross(w, qi) for qi, mi in zip(q, m))
    K7a = 0.5 * sum(mi * ((w @ w) * (qi @ qi) - (w @ qi) ** 2) for qi, mi in zip(q, m))
    K9 = 0.5 * sum(mi * np.trace(np.outer(Rd @ qi, Rd @ qi)) for qi, mi in zip(q, m))
    K10 = 0.5 * np.trace(hat(w) @ Jh @ hat(w).T)
    K14 = 0.5 * sum(mi * w @ hat(qi).T @ hat(qi) @ w for qi, mi in zip(q, m))
    for K in (K7a, 0.5 * w @ J @ w, K9, K10, K14):
        assert K == pytest.approx(K6, rel=1e-13)
    assert J == pytest.approx(np.trace(Jh) * np.eye(3) - Jh, rel=1e-13)                         # (12)
    assert Jh == pytest.approx(0.5 * np.trace(J) * np.eye(3) - J, rel=1e-13, abs=1e-13)          # (13)
    assert J == pytest.approx(-sum(mi * hat(qi) @ hat(qi) for qi, mi in zip(q, m)), rel=1e-13)   # (15)


@pytest.mark.ledger("fiori", "(16)", "(17)")
def test_huygens_steiner_16_17(rng):
    """(16): -sum m [[q + p]]^2 expands with cross terms that vanish about the centre of mass; (17):
    J_L = J - m [[p]]^2."""
    q, m = _cloud(rng, centred=True)
    p = rng.normal(size=3)
    J = -sum(mi * hat(qi) @ hat(qi) for qi, mi in zip(q, m))
    JL = -sum(mi * hat(qi + p) @ hat(qi + p) for qi, mi in zip(q, m))
    cross = -sum(mi * (hat(qi) @ hat(p) + hat(p) @ hat(qi)) for qi, mi in zip(q, m))
    assert np.max(np.abs(cross)) < 1e-12
    assert JL == pytest.approx(J - m.sum() * hat(p) @ hat(p), rel=1e-13)
    assert np.max(np.abs(JL - J)) > 0.1                                      # the shift is not trivial


@pytest.mark.ledger("fiori", "(12)", "(13)", "(21)", "(24)", "(28)")
def test_tensors_of_sec_2_3():
    """Sec. 2.3 (the bodies behind (20)-(31)): shell J_S = 2/3 m_S r^2 I, J^_S = j_S/2 I; yoke
    J_Y = diag(j_xx, j_yy, j_xx + j_yy), J^_Y = diag(j_yy, j_xx, 0), m_Y = 2 (m_b + m_h), c_Y = 0; pendulum
    J_P = diag(j_P, j_P, 0) about its pivot, J^_P = diag(0, 0, j_P), c_P = -l/2 e_z -- from the point-mass
    bodies (second moments exact), and the paper's (13) maps J to J^ in each case."""
    B, k = M.bodies(), M.constants()
    mS, f, Jh, J = M.moments(B["S"])
    assert mS == pytest.approx(PAR["m_S"]) and np.max(np.abs(f)) < 1e-15
    assert J == pytest.approx(2 / 3 * PAR["m_S"] * PAR["r"] ** 2 * np.eye(3), abs=1e-15)
    assert Jh == pytest.approx(k["JS"], abs=1e-15)
    mY, f, Jh, J = M.moments(B["Y"])
    assert mY == pytest.approx(2 * (PAR["m_b"] + PAR["m_h"])) and np.max(np.abs(f)) < 1e-15
    assert J == pytest.approx(np.diag([k["jxx"], k["jyy"], k["jxx"] + k["jyy"]]), abs=1e-14)
    assert Jh == pytest.approx(k["JY"], abs=1e-14)
    mP, f, Jh, J = M.moments(B["P"])
    assert f / mP == pytest.approx(k["c"], abs=1e-15)
    assert J == pytest.approx(np.diag([k["jP"], k["jP"], 0]), abs=1e-15) and Jh == pytest.approx(k["JP"], abs=1e-15)
    for body in B.values():
        _, _, Jh, J = M.moments(body)
        assert Jh == pytest.approx(0.5 * np.trace(J) * np.eye(3) - J, abs=1e-14)


# --- Sec. 2.4-2.7: kinetic energies from the bodies' positions ---------------------------------------------

def _motion(rng, rolling):
    """A random instant of motion: R_S, R_Y, R_P and q as functions of t (first order is all that matters)."""
    RS0, w = expm_so3(rng.normal(size=3) * 2), rng.normal(size=3)
    tY, tP, dY, dP = rng.uniform(-np.pi, np.pi, 2).tolist() + rng.normal(size=2).tolist()
    q0 = np.array([*rng.normal(size=2), PAR["r"]])
    qd = PAR["r"] * np.cross(RS0 @ w, E_Z) if rolling else np.array([*rng.normal(size=2), 0.0])
    f = {"RS": lambda t: RS0 @ expm_so3(t * w), "RY": lambda t: rot_x(tY + t * dY), "RP": lambda t: rot_y(tP + t * dP),
         "q": lambda t: q0 + t * qd}
    return f, dict(RS=RS0, w=w, tY=tY, tP=tP, dY=dY, dP=dP, q=q0, qd=qd)


def _fd(F, h=1e-6):
    return (F(h) - F(-h)) / (2 * h)


def _energies(f):
    """K of each body: 1/2 sum m |d/dt position|^2 (central differences), and U = g sum m z."""
    B = M.bodies()
    Q = {"S": lambda t: np.eye(3), "Y": lambda t: f["RY"](t), "P": lambda t: f["RY"](t) @ f["RP"](t)}
    K, U = {}, {}
    for b, pts in B.items():
        pos = {t: [f["q"](t) + f["RS"](t) @ Q[b](t) @ qi for qi, _ in pts] for t in (-1e-6, 0.0, 1e-6)}
        vel = [(pos[1e-6][i] - pos[-1e-6][i]) / 2e-6 for i in range(len(pts))]
        K[b] = 0.5 * sum(mi * vi @ vi for vi, (_, mi) in zip(vel, pts))
        U[b] = PAR["g"] * sum(mi * xi[2] for xi, (_, mi) in zip(pos[0.0], pts))
    return K, U


@pytest.mark.ledger("fiori", "(19)", "(20)", "(22)", "(23)", "(25)")
def test_shell_and_yoke_kinetic_energy_19_to_25(rng):
    """(19)-(21): K_S = m_S |q'|^2/2 + tr(Omega_S J^_S Omega_S^T)/2 (+ m_S q'^T R_S' c_S, c_S = 0); (22)-(24):
    the six terms of K_Y, with Rdot's by central differences; (25): K_Y = m_Y |q'|^2/2 +
    tr((Omega_Y + Omega_S) R_Y J^_Y R_Y^T (.)^T)/2, which uses R_Y Omega_Y = Omega_Y R_Y (Sec. 2.4's
    observation, checked here too)."""
    k = M.constants()
    for _ in range(3):
        f, st = _motion(rng, rolling=False)
        K, _ = _energies(f)
        OS = hat(st["w"])
        qd = st["qd"]
        assert K["S"] == pytest.approx(0.5 * PAR["m_S"] * qd @ qd + 0.5 * np.trace(OS @ k["JS"] @ OS.T), rel=1e-8)
        RS, RY = f["RS"](0.0), f["RY"](0.0)
        RSd, RYd = _fd(f["RS"]), _fd(f["RY"])
        mY = 2 * (PAR["m_b"] + PAR["m_h"])
        # (20): the printed order tr(R_S^T Omega J^ Omega^T R_S) is the same trace (any symmetric J^)
        S = rng.normal(size=(3, 3))
        S = S + S.T
        assert np.trace(RS.T @ OS @ S @ OS.T @ RS) == pytest.approx(np.trace(RS @ OS @ S @ OS.T @ RS.T), rel=1e-12)
        # (22): the right-hand side, point by point
        K22 = 0.5 * sum(mi * np.sum((qd + RSd @ RY @ qi + RS @ RYd @ qi) ** 2) for qi, mi in M.bodies()["Y"])
        assert K["Y"] == pytest.approx(K22, rel=1e-8)
        K23 = (0.5 * mY * qd @ qd + 0.5 * np.trace(RSd @ RY @ k["JY"] @ RY.T @ RSd.T)
               + 0.5 * np.trace(RS @ RYd @ k["JY"] @ RYd.T @ RS.T) + np.trace(RSd @ RY @ k["JY"] @ RYd.T @ RS.T))
        assert K["Y"] == pytest.approx(K23, rel=1e-8)
        OY = st["dY"] * M.SIG_Y
        assert RY @ OY == pytest.approx(OY @ RY, abs=1e-15)
        K25 = 0.5 * mY * qd @ qd + 0.5 * np.trace((OY + OS) @ RY @ k["JY"] @ RY.T @ (OY + OS).T)
        assert K["Y"] == pytest.approx(K25, rel=1e-8)


@pytest.mark.ledger("fiori", "(26)", "(27)", "(29)", "(30)", "(31)")
def test_pendulum_kinetic_energy_26_to_31(rng):
    """(26)-(28): the ten terms of (27); as printed, two of them are wrong (the second carries R_Y' for R_Y,
    the last R_P^T R_Y'^T for R_P'^T R_Y^T): erratum (errata-fiori-27); with them corrected (27) is the
    kinetic energy. (29)-(31) as printed (R_Y Omega_P R_P^T, and m_Y in (31)) differ (errata-fiori-31); with
    R_Y Omega_P R_Y^T and m_P they are the pendulum's rotational, Coriolis and total kinetic energies."""
    k = M.constants()
    mP, c = PAR["m_P"], k["c"]
    e27, e29, e30, e31 = [], [], [], []
    for _ in range(5):
        f, st = _motion(rng, rolling=False)
        K, _ = _energies(f)
        RS, RY, RP = f["RS"](0.0), f["RY"](0.0), f["RP"](0.0)
        RSd, RYd, RPd = _fd(f["RS"]), _fd(f["RY"]), _fd(f["RP"])
        qd, JP = st["qd"], k["JP"]
        tr = np.trace
        K26 = 0.5 * sum(mi * np.sum((qd + RSd @ RY @ RP @ qi + RS @ RYd @ RP @ qi + RS @ RY @ RPd @ qi) ** 2)
                        for qi, mi in M.bodies()["P"])
        assert K["P"] == pytest.approx(K26, rel=1e-8)                                                # (26)

        def K27(printed):
            second = RSd @ RY @ RP @ JP @ RP.T @ (RYd.T if printed else RY.T) @ RSd.T
            last = RS @ RYd @ RP @ JP @ (RP.T @ RYd.T if printed else RPd.T @ RY.T) @ RS.T
            return (0.5 * mP * qd @ qd + 0.5 * tr(second) + 0.5 * tr(RS @ RYd @ RP @ JP @ RP.T @ RYd.T @ RS.T)
                    + 0.5 * tr(RS @ RY @ RPd @ JP @ RPd.T @ RY.T @ RS.T) + mP * qd @ RSd @ RY @ RP @ c
                    + mP * qd @ RS @ RYd @ RP @ c + mP * qd @ RS @ RY @ RPd @ c
                    + tr(RSd @ RY @ RP @ JP @ RP.T @ RYd.T @ RS.T) + tr(RSd @ RY @ RP @ JP @ RPd.T @ RY.T @ RS.T)
                    + tr(last))
        assert K27(False) == pytest.approx(K["P"], rel=1e-8)
        e27.append(rel(K27(True), K["P"]))
        OS, OY, OP = hat(st["w"]), st["dY"] * M.SIG_Y, st["dP"] * M.SIG_P
        B = RY @ RP @ JP @ RP.T @ RY.T

        def parts(last):
            W = OS + OY + RY @ OP @ last
            return 0.5 * tr(W @ B @ W.T), mP * qd @ RS @ W @ RY @ RP @ c
        rot, cor = parts(RY.T)
        assert rot + cor + 0.5 * mP * qd @ qd == pytest.approx(K["P"], rel=1e-8)
        # the rotational part alone: the pendulum's energy at q' = 0 (the same bodies, q frozen)
        f0 = dict(f, q=lambda t: st["q"])
        K0, _ = _energies(f0)
        assert rot == pytest.approx(K0["P"], rel=1e-8)
        rot_p, cor_p = parts(RP.T)
        e29.append(rel(rot_p, rot))
        e30.append(rel(cor_p, cor))
        e31.append(rel(0.5 * 2 * (PAR["m_b"] + PAR["m_h"]) * qd @ qd + cor_p + rot_p, K["P"]))
    # not identities: wrong by up to O(1) (at some states the wrong terms are small)
    for e in (e27, e29, e30, e31):
        assert max(e) > 1e-2, e


@pytest.mark.ledger("fiori", "(32)", "(33)", "(34)", "(36)")
def test_potential_and_lagrangian_32_to_36(rng):
    """(32): U_P = m_P g e_z^T (q + R_S R_Y R_P c_P) = m_P g (r + e_z^T R_S R_Y R_P c_P); (33)-(35): L = K - U
    with m_R = m_S + m_Y + m_P, U_S, U_Y constant; (34) as printed differs (errata-fiori-31), with
    R_Y Omega_P R_Y^T it is L; (36) in gamma = R_S^T e_z, v = R_S^T q' (|gamma| = 1, gamma^T v = 0) is L."""
    k = M.constants()
    e34 = []
    for _ in range(5):
        f, st = _motion(rng, rolling=False)
        K, U = _energies(f)
        RS, RY, RP = st["RS"], rot_x(st["tY"]), rot_y(st["tP"])
        c, qd = k["c"], st["qd"]
        assert U["P"] == pytest.approx(PAR["m_P"] * PAR["g"] * (PAR["r"] + E_Z @ RS @ RY @ RP @ c), rel=1e-12)
        assert U["S"] == pytest.approx(PAR["m_S"] * PAR["g"] * PAR["r"], rel=1e-12)
        assert U["Y"] == pytest.approx(2 * (PAR["m_b"] + PAR["m_h"]) * PAR["g"] * PAR["r"], rel=1e-12)
        L = sum(K.values()) - U["P"]               # up to the constant (U_S + U_Y + m_P g r)
        const = PAR["m_P"] * PAR["g"] * PAR["r"]
        OS, OY, OP = hat(st["w"]), st["dY"] * M.SIG_Y, st["dP"] * M.SIG_P

        def L34(last):
            W = OS + OY + RY @ OP @ last
            B = RY @ RP @ k["JP"] @ RP.T @ RY.T
            return (0.5 * k["mR"] * qd @ qd + 0.5 * np.trace(OS @ k["JS"] @ OS.T)
                    + 0.5 * np.trace((OY + OS) @ RY @ k["JY"] @ RY.T @ (OY + OS).T)
                    + PAR["m_P"] * qd @ RS @ W @ RY @ RP @ c + 0.5 * np.trace(W @ B @ W.T)
                    - PAR["m_P"] * PAR["g"] * (RS.T @ E_Z) @ (RY @ RP @ c))
        assert L34(RY.T) - const == pytest.approx(L, rel=1e-8)
        e34.append(rel(L34(RP.T) - const, L))
        gam, v = RS.T @ E_Z, RS.T @ qd
        assert gam @ gam == pytest.approx(1.0) and abs(gam @ v) < 1e-14
        assert M.ell(gam, st["tY"], st["tP"], st["w"], st["dY"], st["dP"], v) - const == pytest.approx(L, rel=1e-8)
    assert max(e34) > 1e-2


@pytest.mark.ledger("fiori", "(37)", "(38)", "(39)", "(40)", "(41)", "(85)", "(86)", "(109)")
def test_rolling_constraint_37_to_41_and_86(rng):
    """Rolling without slipping from nothing: the contact point q - r e_z of the shell has zero velocity, so
    q' = (R_S omega) x r e_z = r R_S Omega_S R_S^T e_z = r R_S' gamma ((86), (109)); the printed (37)
    q' = r Omega_S Omega_S^T R_S^T e_z differs -- it is even of degree 2 in the angular velocity
    (errata-fiori-37). (38): v = r Omega_S gamma; (39): gamma' = -Omega_S gamma (central difference);
    (40)-(41): l_c, the printed (41), is the bodies' L on the constraint."""
    r = PAR["r"]
    e37 = []
    for _ in range(5):
        f, st = _motion(rng, rolling=True)
        RS, w, qd = st["RS"], st["w"], st["qd"]
        bottom = -r * RS.T @ E_Z                                                 # the material point at the contact
        contact = _fd(lambda t: f["q"](t) + f["RS"](t) @ bottom)
        assert np.max(np.abs(contact)) < 1e-8                                   # the material contact point is at rest
        assert qd == pytest.approx(r * RS @ hat(w) @ RS.T @ E_Z, abs=1e-14)
        assert qd == pytest.approx(r * _fd(f["RS"]) @ (RS.T @ E_Z), rel=1e-8, abs=1e-9)   # (86)
        printed = r * hat(w) @ hat(w).T @ RS.T @ E_Z
        e37.append(rel(printed, qd))
        assert r * hat(2 * w) @ hat(2 * w).T @ RS.T @ E_Z == pytest.approx(4 * printed)   # degree 2: not a velocity
        gam, v = RS.T @ E_Z, RS.T @ qd
        assert v == pytest.approx(r * hat(w) @ gam, abs=1e-14)                   # (38)
        gd = _fd(lambda t: f["RS"](t).T @ E_Z)
        assert gd == pytest.approx(-hat(w) @ gam, rel=1e-8, abs=1e-9)             # (39)
        K, U = _energies(f)
        L = sum(K.values()) - U["P"] + PAR["m_P"] * PAR["g"] * PAR["r"]
        args = (gam, st["tY"], st["tP"], w, st["dY"], st["dP"])
        assert M.ell_c(*args) == pytest.approx(L, rel=1e-8)                          # (40)
        assert M.ell_c_41(*args) == pytest.approx(L, rel=1e-8)                       # (41)
    assert max(e37) > 1e-2


# --- Sec. 3.1-3.4: the variations -----------------------------------------------------------------------

def _family(rng):
    """A two-parameter family R(t, u) = R0 exp(hat(a(t, u))) in SO(3)."""
    R0 = expm_so3(rng.normal(size=3))
    A = rng.normal(size=(5, 3)) * 0.5
    return lambda t, u: R0 @ expm_so3(A[0] + t * A[1] + u * A[2] + t * u * A[3] + t * t * A[4])


def _d(F, x, h=1e-5):
    return (F(x + h) - F(x - h)) / (2 * h)


@pytest.mark.ledger("fiori", "(18)", "(45)", "(46)", "(47)", "(48)", "(49)", "(73)", "(80)")
def test_tangent_space_18_and_variation_of_Omega_45_to_48_73_80(rng):
    """(18), (45): R^T dR/dt and R^T dR/du are in so(3); (46): both identities; (47):
    dOmega/du - d(delta Omega)/dt = -delta Omega Omega + Omega delta Omega; (48) (and (73), (80), the same
    statement for the yoke and the pendulum): dOmega/du = d(delta Omega)/dt + ad_Omega(delta Omega).
    Nested central differences (steps 1e-5, 1e-4): bounds 1e-6."""
    for _ in range(3):
        R = _family(rng)
        t0, u0 = rng.uniform(0, 1, 2)
        Om = lambda t, u: R(t, u).T @ _d(lambda s: R(s, u), t)
        dOm = lambda t, u: R(t, u).T @ _d(lambda s: R(t, s), u)
        O, dO = Om(t0, u0), dOm(t0, u0)
        assert np.max(np.abs(O + O.T)) < 1e-9 and np.max(np.abs(dO + dO.T)) < 1e-9
        dO_du = _d(lambda s: Om(t0, s), u0, 1e-4)
        ddO_dt = _d(lambda s: dOm(s, u0), t0, 1e-4)
        Rt, Ru, Rtu = _d(lambda s: R(s, u0), t0), _d(lambda s: R(t0, s), u0), \
            _d(lambda s: _d(lambda x: R(x, s), t0), u0, 1e-4)
        Rs = R(t0, u0)
        assert dO_du == pytest.approx((Ru.T @ Rs) @ (Rs.T @ Rt) + Rs.T @ Rtu, abs=1e-6)          # (46) first
        assert ddO_dt == pytest.approx((Rt.T @ Rs) @ (Rs.T @ Ru) + Rs.T @ Rtu, abs=1e-6)         # (46) second
        assert dO_du - ddO_dt == pytest.approx(-dO @ O + O @ dO, abs=1e-6)                       # (47)
        assert dO_du == pytest.approx(ddO_dt + bracket(O, dO), abs=1e-6)                         # (48)
        assert np.max(np.abs(bracket(O, dO))) > 1e-2                                             # not trivially 0
    # the joints: R_Y(t, u) = rot_x(theta(t, u)) -- ad vanishes, dOmega_Y/du = d(delta Omega_Y)/dt
    th = lambda t, u: 0.3 + t + 2 * u + 3 * t * u
    Om = lambda t, u: rot_x(th(t, u)).T @ _d(lambda s: rot_x(th(s, u)), t)
    dOm = lambda t, u: rot_x(th(t, u)).T @ _d(lambda s: rot_x(th(t, s)), u)
    assert _d(lambda s: Om(0.4, s), 0.2, 1e-4) == pytest.approx(_d(lambda s: dOm(s, 0.2), 0.4, 1e-4), abs=1e-6)


@pytest.mark.ledger("fiori", "(51)", "(52)", "(53)", "(56)")
def test_variation_of_gamma_51_to_56(rng):
    """(51): dgamma/du = (dR_S/du)^T e_z = -delta Omega_S gamma; (52)-(53): -a^T delta Omega gamma
    = -tr(delta Omega gamma a^T) = -<sigma(a gamma^T), delta Omega>; (56): = -<gamma <> a, delta Omega>."""
    R = _family(rng)
    t0, u0 = 0.3, 0.6
    gam = R(t0, u0).T @ E_Z
    dO = R(t0, u0).T @ _d(lambda s: R(t0, s), u0)
    assert _d(lambda s: R(t0, s).T @ E_Z, u0) == pytest.approx(-dO @ gam, abs=1e-9)
    assert _d(lambda s: R(t0, s), u0).T @ E_Z == pytest.approx(-dO @ gam, abs=1e-9)
    a = rng.normal(size=3)
    lhs = -a @ (dO @ gam)
    assert -np.trace(dO @ np.outer(gam, a)) == pytest.approx(lhs, rel=1e-12)
    assert -np.trace(sigma(np.outer(a, gam)).T @ dO) == pytest.approx(lhs, rel=1e-12)
    assert -np.trace(diamond(gam, a).T @ dO) == pytest.approx(lhs, rel=1e-12)


@pytest.mark.ledger("fiori", "(58)", "(59)", "(60)", "(62)", "(63)")
def test_variation_of_v_57_to_63(rng):
    """(57)-(60) for families R_S(t, u), q(t, u) (any, before the constraint): v = R_S^T dq/dt,
    dv/du = -delta Omega v + R_S^T d2q/dudt (58), d/dt(R_S^T dq/du) = -Omega R_S^T dq/du + R_S^T d2q/dtdu (59),
    dv/du = -delta Omega v + Omega R_S^T dq/du + d/dt(R_S^T dq/du) (60). Then, with (61)
    R_S^T dq/du = r delta Omega gamma and v = r Omega gamma, (62) and (63): -delta Omega (r Omega gamma)
    + Omega (r delta Omega gamma) = r ad_Omega(delta Omega) gamma."""
    R = _family(rng)
    C = rng.normal(size=(4, 3))
    q = lambda t, u: C[0] + t * C[1] + u * C[2] + np.sin(t * u) * C[3]
    t0, u0 = 0.4, 0.7
    Rs = R(t0, u0)
    O = Rs.T @ _d(lambda s: R(s, u0), t0)
    dO = Rs.T @ _d(lambda s: R(t0, s), u0)
    v = lambda t, u: R(t, u).T @ _d(lambda s: q(s, u), t)
    qtu = _d(lambda s: _d(lambda x: q(x, s), t0), u0, 1e-4)
    dv_du = _d(lambda s: v(t0, s), u0, 1e-4)
    assert dv_du == pytest.approx(-dO @ v(t0, u0) + Rs.T @ qtu, abs=1e-6)                                 # (58)
    qu = lambda t: _d(lambda s: q(t, s), u0)
    lhs59 = _d(lambda s: R(s, u0).T @ qu(s), t0, 1e-4)
    assert lhs59 == pytest.approx(-O @ Rs.T @ qu(t0) + Rs.T @ qtu, abs=1e-6)                              # (59)
    assert dv_du == pytest.approx(-dO @ v(t0, u0) + O @ Rs.T @ qu(t0) + lhs59, abs=1e-6)                   # (60)
    r, gam = PAR["r"], rng.normal(size=3)
    Om, dOm = hat(rng.normal(size=3)), hat(rng.normal(size=3))
    assert -dOm @ (r * Om @ gam) + Om @ (r * dOm @ gam) == pytest.approx(r * bracket(Om, dOm) @ gam, abs=1e-14)   # (63)


def _gl(n=40):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1), 0.5 * w


@pytest.mark.ledger("fiori", "(50)", "(64)", "(65)")
def test_integrations_by_parts_50_64_65(rng):
    """(50): int <A, d(delta Omega)/dt + ad_Omega delta Omega> = int <-A' + ad*_Omega A, delta Omega> for
    delta Omega vanishing at t = 0, 1; (64): the four members for the v-term (the last sigma reads
    sigma(dl/dv gamma^T): a sigma of a vector alone means nothing, so the bracket must close after gamma^T);
    (65): r int <(dl/dv)' <> gamma + ad*_Omega(gamma <> dl/dv), delta Omega>. Gauss-Legendre, 40 nodes."""
    C = rng.normal(size=(6, 3))
    Om = lambda t: hat(C[0] + t * C[1])
    A = lambda t: hat(np.cos(t) * C[2] + t ** 2 * C[3])
    dOm = lambda t: np.sin(np.pi * t) * hat(C[4] + t * C[5])
    pv = lambda t: np.array([np.cos(2 * t), t, t ** 3]) + C[2]
    gam = lambda t: np.array([np.sin(t), np.cos(t), t])
    ts, ws = _gl()
    d = lambda F, t: _d(F, t, 1e-5)
    ip = lambda X, Y: np.trace(X.T @ Y)
    lhs50 = sum(w * ip(A(t), d(dOm, t) + bracket(Om(t), dOm(t))) for t, w in zip(ts, ws))
    rhs50 = sum(w * ip(-d(A, t) + M.ad_star(Om(t), A(t)), dOm(t)) for t, w in zip(ts, ws))
    assert lhs50 == pytest.approx(rhs50, rel=1e-8)
    r = PAR["r"]
    ad = lambda t: bracket(Om(t), dOm(t))
    quad = lambda f: sum(w * f(t) for t, w in zip(ts, ws))
    m1 = r * quad(lambda t: pv(t) @ (d(lambda s: dOm(s) @ gam(s), t) + ad(t) @ gam(t)))
    m2 = quad(lambda t: -r * d(pv, t) @ (dOm(t) @ gam(t)) + r * pv(t) @ (ad(t) @ gam(t)))
    m3 = quad(lambda t: -r * np.trace(dOm(t) @ np.outer(gam(t), d(pv, t))) + r * np.trace(ad(t) @ np.outer(gam(t), pv(t))))
    m4 = quad(lambda t: -r * ip(sigma(np.outer(d(pv, t), gam(t))), dOm(t)) + r * ip(sigma(np.outer(pv(t), gam(t))), ad(t)))
    m65 = r * quad(lambda t: ip(diamond(d(pv, t), gam(t)) + M.ad_star(Om(t), diamond(gam(t), pv(t))), dOm(t)))
    for m in (m2, m3, m4, m65):
        assert m == pytest.approx(m1, rel=1e-8)
    assert abs(m1) > 1e-2


@pytest.mark.ledger("fiori", "(44)")
def test_variation_of_the_action_44(rng):
    """(44): d/du l along a variation is the sum of the pairings of the fiber derivatives (so(3) parts by
    sigma of the Jacobian, Sec. 2.1) with the variations -- the chain rule with the paper's pairing, for the
    printed (36) with free matrices R_Y, R_P."""
    RS, s = M.random_state(rng)
    gam, tY, tP, w, dY, dP = s[0:3], s[3], s[4], s[5:8], s[8], s[9]
    v = rng.normal(size=3)
    RY0, RP0 = rot_x(tY), rot_y(tP)
    dw, dg, dv, ddY, ddP = rng.normal(size=(5, 3))
    dRY, dRP = RY0 @ hat(rng.normal(size=3)), RP0 @ hat(rng.normal(size=3))
    F = lambda u: M.ell(gam + u * dg, tY, tP, w + u * dw, dY + u * ddY[0], dP + u * ddP[0], v + u * dv,
                        RY=RY0 + u * dRY, RP=RP0 + u * dRP)
    lhs = _d(F, 0.0, 1e-6)
    z = np.r_[gam, tY, tP, w, dY, dP, v]
    g = M.cs_grad(M.state_fn(M.ell), z)
    fib_S = 0.5 * hat(g[5:8])                                  # = sigma(Jacobian in Omega_S) (Sec. 2.1)
    J_RY = M.jacobian_in(lambda X: M.ell(gam, tY, tP, w, dY, dP, v, RY=X, RP=RP0), RY0)
    J_RP = M.jacobian_in(lambda X: M.ell(gam, tY, tP, w, dY, dP, v, RY=RY0, RP=X), RP0)
    rhs = (np.trace(fib_S.T @ hat(dw)) + g[10:13] @ dv + g[0:3] @ dg + np.trace(J_RY.T @ dRY)
           + np.trace(J_RP.T @ dRP) + np.trace((0.5 * g[8] * M.SIG_Y).T @ (ddY[0] * M.SIG_Y))
           + np.trace((0.5 * g[9] * M.SIG_P).T @ (ddP[0] * M.SIG_P)))
    assert lhs == pytest.approx(rhs, rel=1e-8)
