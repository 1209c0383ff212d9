"""Ledger checks for Putkaradze & Rogers (seed 000), Appendix A: every audited formula one by one, and
the printed forms the audit does not transcribe (the explicit matrices of (A.59), (A.61), the first
forms of (A.19), (A.22), (A.25), (A.63), (A.64), (A.70), the legible rows of (A.71)'s second form).

The per-formula tests run :mod:`rollingrobots.ball.appendix_a`, whose functions are the book's
transcription of the printed formulas: what they share with the code under test is that
transcription (read here against the paper); the references are independent (SymPy kappa,
central differences of the parent formula, Rodrigues' rotation, the generated TPBVP).  The new
transcriptions below are this file's own and use the audit module only for the parent formula
named in each docstring.  Tolerances: 1e-6 relative against central differences, 1e-12 for
identities in floating point; an extraction error shows as a relative error above 1e-2.
"""

import numpy as np
import pytest

from rollingrobots.ball.appendix_a import audit as AU, table as AT
from rollingrobots.ball.appendix_a import ball as A2       # A.2: the ball's formulas
from rollingrobots.ball.appendix_a import disk as A1       # A.1: the disk's formulas
from rollingrobots.ball import paths
from rollingrobots.ball.parameters import BallParameters

DISK = BallParameters.from_json("pr_disk_two_rails.json")
BALL = BallParameters.from_json("pr_ball_three_rails.json")
TYPOS = {"A.15", "A.64"}        # errata-pr-a15, errata-pr-a64: the extracted forms


@pytest.fixture(scope="module")
def disk_rows():
    return {row["eq"]: row for row in AU.audit_disk(DISK, n_points=4, seed=11)}


@pytest.fixture(scope="module")
def ball_rows():
    return {row["eq"]: row for row in AU.audit_ball(BALL, n_points=3, seed=11)}


def _verdict(row, eq):
    if eq in TYPOS:
        assert row["status"] == "typo" and row["max_rel_error"] > 1e-2, row
    else:
        assert row["status"] == "agrees" and row["max_rel_error"] < 1e-6, row


# The ledger items each audited formula checks: its own number (the audit's "A.15 (read against A.8)" and
# "A.64 (read)" are (A.15), (A.64) read), and besides: (A.8) is the K_i of (2.7); the hand H (A.10), (A.38)
# is H of (3.20), (3.58), and at u = pi the regular Hamiltonian of (3.27), (3.64).
ALSO = {"A.8": ("(2.7)",), "A.10": ("(3.20)", "(3.27)"), "A.38": ("(3.58)", "(3.64)")}


def _declared(eqs):
    return [pytest.param(eq, marks=pytest.mark.ledger("pr", f"({eq.split()[0]})", *ALSO.get(eq, ()))) for eq in eqs]


@pytest.mark.parametrize("eq", _declared(AT.FORMULAS + ["A.15 (read against A.8)"]))
def test_appendix_a1(disk_rows, eq):
    """(A.5)-(A.25), one formula of A.1 (the disk) against its independent reference (see module doc)."""
    _verdict(disk_rows[eq], eq)


@pytest.mark.parametrize("eq", _declared(AT.FORMULAS_BALL + ["A.64 (read)"]))
def test_appendix_a2(ball_rows, eq):
    """(A.30)-(A.71), one formula of A.2 (the ball) against its independent reference (see module doc)."""
    _verdict(ball_rows[eq], eq)


# --- printed forms the audit does not transcribe ---------------------------------------------


def _qmul(p, q):
    return np.r_[p[0] * q[0] - p[1:] @ q[1:], p[0] * q[1:] + q[0] * p[1:] + np.cross(p[1:], q[1:])]


def _hat(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@pytest.mark.ledger("pr", "(A.39)", "(A.40)", "(A.41)", "(A.42)", "(A.59)", "(A.61)")
def test_A39_A41_A42_A59_A61_explicit_matrices(rng):
    """(A.39)/(A.41): Q Omega = q Omega# (this file's quaternion product); (A.40)/(A.42): r Q~ Omega =
    (Lambda Omega x r e3)_12; (A.59): the printed explicit matrices are Q~^T and Q^T; (A.61): the printed
    4 x 2 matrix times 2 is [d(Q~ Omega)/dq]^T and the printed 4 x 4 matrix is [d(Q Omega)/dq]^T, both
    against central differences of this file's products (Lambda of (A.30), the paper's extension)."""
    h = 1e-6
    for _ in range(4):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        W = rng.normal(size=3)
        q0, q1, q2, q3 = q
        W1, W2, W3 = W
        Qt = A2.Qt_A42(q)
        np.testing.assert_allclose(A2.Q_A41(q) @ W, _qmul(q, np.r_[0.0, W]), atol=1e-14)
        np.testing.assert_allclose(Qt @ W, np.cross(A2.Lambda_A30(q) @ W, [0, 0, 1.0])[:2], atol=1e-14)
        Qt_T_printed = np.array([[2 * (q1 * q2 + q0 * q3), -(1 - 2 * (q2**2 + q3**2))],
                                 [1 - 2 * (q1**2 + q3**2), -2 * (q1 * q2 - q0 * q3)],
                                 [2 * (q2 * q3 - q0 * q1), -2 * (q1 * q3 + q0 * q2)]])
        Q_T_printed = np.array([[-q1, q0, q3, -q2], [-q2, -q3, q0, q1], [-q3, q2, -q1, q0]])
        np.testing.assert_allclose(Qt_T_printed, Qt.T, atol=1e-15)
        np.testing.assert_allclose(Q_T_printed, A2.Q_A41(q).T, atol=1e-15)
        M61 = np.array([[q3 * W1 - q1 * W3, q3 * W2 - q2 * W3],
                        [q2 * W1 - 2 * q1 * W2 - q0 * W3, -q2 * W2 - q3 * W3],
                        [q1 * W1 + q3 * W3, 2 * q2 * W1 - q1 * W2 - q0 * W3],
                        [q0 * W1 - 2 * q3 * W2 + q2 * W3, 2 * q3 * W1 + q0 * W2 - q1 * W3]])
        N61 = 0.5 * np.array([[0, W1, W2, W3], [-W1, 0, -W3, W2], [-W2, W3, 0, -W1], [-W3, -W2, W1, 0]])

        def qtw(qq):
            return np.cross(A2.Lambda_A30(qq) @ W, [0, 0, 1.0])[:2]
        dQt = np.column_stack([(qtw(q + h * e) - qtw(q - h * e)) / (2 * h) for e in np.eye(4)])
        dQ = np.column_stack([(_qmul(q + h * e, np.r_[0.0, W]) - _qmul(q - h * e, np.r_[0.0, W])) / (2 * h)
                              for e in np.eye(4)])
        np.testing.assert_allclose(2 * M61, dQt.T, atol=1e-8)
        np.testing.assert_allclose(2 * N61, dQ.T, atol=1e-8)


@pytest.mark.ledger("pr", "(A.63)", "(A.70)", "(A.71)")
def test_A63_A70_A71_first_and_second_forms(rng):
    """(A.63), (A.70): the first printed form equals twice the second; (A.71): the first form is the audited
    one (test_appendix_a2[A.71]); of its second form rows 1-2 are legible and are half the first form's
    (the third row is garbled by the extraction)."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    W, F = rng.normal(size=3), rng.normal(size=3)
    q0, q1, q2, q3 = q
    W1, W2, W3 = W
    F1, F2, F3 = F
    first_63 = np.array([[2 * q3 * W1 - 2 * q1 * W3, 2 * q2 * W1 - 4 * q1 * W2 - 2 * q0 * W3, 2 * q1 * W1 + 2 * q3 * W3,
                          2 * q0 * W1 - 4 * q3 * W2 + 2 * q2 * W3],
                         [2 * q3 * W2 - 2 * q2 * W3, -2 * q2 * W2 - 2 * q3 * W3, 4 * q2 * W1 - 2 * q1 * W2 - 2 * q0 * W3,
                          4 * q3 * W1 + 2 * q0 * W2 - 2 * q1 * W3]])
    np.testing.assert_allclose(first_63, A2.dQtW_dq_A63(q, W), atol=1e-15)
    first_70 = np.array([[-2 * q2, 2 * q3, -2 * q0, 2 * q1], [2 * q1, 2 * q0, 2 * q3, 2 * q2], [0, -4 * q1, -4 * q2, 0]])
    np.testing.assert_allclose(first_70, A2.dGamma_dq_A70(q), atol=1e-15)
    second_71 = 2 * np.array([[q3 * F2 - q2 * F3, q2 * F2 + q3 * F3, -2 * q2 * F1 + q1 * F2 - q0 * F3,
                               -2 * q3 * F1 + q0 * F2 + q1 * F3],
                              [-q3 * F1 + q1 * F3, q2 * F1 - 2 * q1 * F2 + q0 * F3, q1 * F1 + q3 * F3,
                               -q0 * F1 - 2 * q3 * F2 + q2 * F3]])
    np.testing.assert_allclose(second_71, A2.dGammaF_dq_A71(q, F)[:2], atol=1e-15)


def _disk_state(rng):
    return A1.DiskState(DISK, rng.uniform(0, 6, 2), rng.normal(size=2), rng.uniform(-3, 3), rng.normal(),
                       rng.normal(size=2))


@pytest.mark.ledger("pr", "(A.19)", "(A.22)", "(A.25)")
def test_A19_A22_A25_first_forms(rng):
    """The first printed forms of (A.19), (A.22), (A.25) against central differences of the audit module's
    (A.5)/(A.8) (the parents; their own audit is test_appendix_a1[A.5], [A.8])."""
    h = 1e-6
    for _ in range(4):
        s = _disk_state(rng)
        S, C, r, g = np.sin(s.phi), np.cos(s.phi), DISK.r, DISK.g
        z, z1, z2 = s.Z[0], s.Z[1], s.Z[2]
        pd, td, tdd = s.phid, s.td, s.tdd
        D = A1.D(s)
        first_19 = (s.m / D * ((r * C + z[:, 2]) * (-2 * pd * z1[:, 2] + 2 * td * z2[:, 0])
                               - (r * S + z[:, 0]) * (2 * pd * z1[:, 0] + 2 * td * z2[:, 2])))[1:]
        cd_19 = []
        for i in range(2):
            v = s.thetad.copy()
            v[i] += h
            kp = A1.kappa(s.moved(thetad=v))
            v[i] -= 2 * h
            cd_19.append((kp - A1.kappa(s.moved(thetad=v))) / (2 * h))
        np.testing.assert_allclose(first_19, cd_19, rtol=1e-6, atol=1e-9)
        first_22 = ((g + r * pd**2) * (z[:, 2] * C + z[:, 0] * S)
                    + (-r * S) * (-2 * pd * td * z1[:, 2] + td**2 * z2[:, 0] + tdd * z1[:, 0])
                    - (r * C) * (2 * pd * td * z1[:, 0] + td**2 * z2[:, 2] + tdd * z1[:, 2]))
        cd_22 = (A1.K(s.moved(phi=s.phi + h)) - A1.K(s.moved(phi=s.phi - h))) / (2 * h)
        np.testing.assert_allclose(first_22, cd_22, rtol=1e-6, atol=1e-9)
        first_25 = 1 / D * float(s.m @ ((2 * r * pd) * (z[:, 2] * S - z[:, 0] * C)
                                        - 2 * td * ((r * C + z[:, 2]) * z1[:, 2] + (r * S + z[:, 0]) * z1[:, 0])))
        cd_25 = (A1.kappa(s.moved(phid=pd + h)) - A1.kappa(s.moved(phid=pd - h))) / (2 * h)
        assert first_25 == pytest.approx(cd_25, rel=1e-6, abs=1e-9)


def _ball_state(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return A2.BallState(BALL, rng.uniform(0, 6, 3), rng.normal(size=3), q, rng.normal(size=3), rng.normal(size=2),
                       rng.normal(size=3), Fe=rng.normal(size=3) * 0.3)


def _sym(M):
    return 0.5 * (M + M.T)


@pytest.mark.ledger("pr", "(A.64)", "(A.65)", "(A.66)")
def test_A64_first_form_and_A65_A66(rng):
    """(A.64), first form as extracted: the first brace carries zeta_j'' for zeta_j' (twice) and zeta_j''' for
    zeta_j'' -- off by O(1) against central differences of (2.3) (A2.kappa_A32, audited as test_appendix_a2[A.32]);
    read with the primes of (3.36) it equals the read second form.  (A.65)-(A.66): hat(s) hat(z') + hat(z') hat(s)
    = 2 Sym(hat(s) hat(z')), the step between the two forms.  errata-pr-a64."""
    h = 1e-6
    worst_printed, worst_read = 0.0, 0.0
    for _ in range(3):
        s = _ball_state(rng)
        Ainv = np.linalg.inv(s.A)
        kap = A2.kappa_A32(s)
        for j in range(1, 4):
            Z, W = s.Z, s.W
            Aj = s.m[j] * (_hat(s.s[j]) @ _hat(Z[1][j]) + _hat(Z[1][j]) @ _hat(s.s[j]))
            np.testing.assert_allclose(Aj, 2 * s.m[j] * _sym(_hat(s.s[j]) @ _hat(Z[1][j])), atol=1e-14)
            brace2 = np.cross(W, np.cross(W, Z[1][j]) + 2 * s.td[j] * Z[2][j]) + s.td[j] ** 2 * Z[3][j] + s.tdd[j] * Z[2][j]

            def first(b1):
                return -Ainv @ Aj @ Ainv @ (s.A @ kap) + Ainv @ (s.m[j] * np.cross(Z[1][j], b1)
                                                                 + s.m[j] * np.cross(s.s[j], brace2))
            printed = first(s.p.g * s.Gamma + np.cross(W, np.cross(W, Z[0][j]) + 2 * s.td[j] * Z[2][j])
                            + s.td[j] ** 2 * Z[3][j] + s.tdd[j] * Z[2][j])
            read = first(s.p.g * s.Gamma + np.cross(W, np.cross(W, Z[0][j]) + 2 * s.td[j] * Z[1][j])
                         + s.td[j] ** 2 * Z[2][j] + s.tdd[j] * Z[1][j])
            np.testing.assert_allclose(read, A2.kappa_theta_A64(s, j), rtol=1e-12, atol=1e-14)
            th = s.theta.copy()
            th[j - 1] += h
            kp = A2.kappa_A32(s.moved(theta=th))
            th[j - 1] -= 2 * h
            cd = (kp - A2.kappa_A32(s.moved(theta=th))) / (2 * h)
            scale = np.max(np.abs(cd))
            worst_printed = max(worst_printed, np.max(np.abs(printed - cd)) / scale)
            worst_read = max(worst_read, np.max(np.abs(read - cd)) / scale)
    assert worst_read < 1e-6
    assert worst_printed > 1e-2


@pytest.mark.ledger("pr", "(A.10)", "(A.38)")
def test_A10_A38_lost_dots(rng):
    """(A.38) (and (A.10), printed the same way): with the extracted lambda_theta^T theta (no dot) and
    lambda_theta^T u for lambda_theta^T theta' and lambda_theta'^T u, H_theta would gain lambda_theta and H_u
    would lose lambda_theta': central differences of H (A.38) read with the dots give the audited column
    form (A.45), and read as extracted they differ from it by lambda_theta -- contradicting (A.44)-(A.45)
    (test_A44_A46_ball_row_forms) and (3.60): the dots are meant.  errata-pr-extraction."""
    s = _ball_state(rng)
    s.lam = rng.normal(size=15)
    lt, ltd = s.lam_parts[0], s.lam_parts[1]
    H = A2.H_A38(s)                                    # with theta' and lambda_theta' (read)
    H_printed = H - lt @ s.thetad + lt @ s.theta - ltd @ s.u + lt @ s.u
    h = 1e-6
    for i in range(3):
        e = np.eye(3)[i] * h
        dH = (A2.H_A38(s.moved(theta=s.theta + e)) - A2.H_A38(s.moved(theta=s.theta - e))) / (2 * h)
        assert dH == pytest.approx(A2.H_theta_A45(s)[i], rel=1e-6, abs=1e-8)
        Hp = (A2.H_A38(s.moved(theta=s.theta + e)) - lt @ s.thetad + lt @ (s.theta + e) - ltd @ s.u + lt @ s.u)
        Hm = (A2.H_A38(s.moved(theta=s.theta - e)) - lt @ s.thetad + lt @ (s.theta - e) - ltd @ s.u + lt @ s.u)
        assert (Hp - Hm) / (2 * h) - A2.H_theta_A45(s)[i] == pytest.approx(lt[i], rel=1e-6, abs=1e-8)
    assert H_printed != pytest.approx(H)


# --- the row forms (A.12), (A.17), (A.44), (A.46), (A.49), (A.54), (A.58), (A.60) ------------------
# Each printed row form transcribed here from the text, as a 1 x k row: the derivatives of kappa it
# names (d kappa / d theta, ...) are central differences (h = 1e-6) of the audited parent kappa
# ((A.5) for the disk, test_appendix_a1[A.5]; (A.32) for the ball, test_appendix_a2[A.32]), the
# matrices Q (A.41) and Q~ (A.42) are typed from the paper below, and every form is compared with the
# library's derivation: -lambda' of the generated TPBVP at u = pi, which is H_x at u = pi (H_u = 0
# there), as a row.  Bound: 1e-6 relative, what central differences with h = 1e-6 of functions of
# unit scale resolve (their error, h^2 f''' ~ 1e-12, and the rounding, eps / h ~ 1e-10, are far
# below); a wrong sign or a missing term is an O(1) relative error.

H_CD = 1e-6


def _cd(fun, x, h=H_CD):
    """Central differences of fun at x, one column per component of x: shape fun(x).shape + (len(x),)."""
    x = np.asarray(x, float)
    cols = [(np.asarray(fun(x + h * e)) - np.asarray(fun(x - h * e))) / (2 * h) for e in np.eye(len(x))]
    return np.stack(cols, axis=-1)


def _Q_printed(q):
    """(A.41), as printed."""
    q0, q1, q2, q3 = q
    return np.array([[-q1, -q2, -q3], [q0, -q3, q2], [q3, q0, -q1], [-q2, q1, q0]])


def _Qt_printed(q):
    """(A.42), as printed."""
    q0, q1, q2, q3 = q
    return np.array([[2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
                     [-(1 - 2 * (q2**2 + q3**2)), -2 * (q1 * q2 - q0 * q3), -2 * (q1 * q3 + q0 * q2)]])


def _rel_err(got, ref):
    return float(np.max(np.abs(np.asarray(got) - np.asarray(ref))) / np.max(np.abs(ref)))


def _disk_at_pi(rng):
    """A random disk state, costate and cost at u = pi, and -lambda' of the generated TPBVP there."""
    from rollingrobots.ball.disk_tpbvp import DiskProblem

    gamma = rng.uniform(0.5, 2.0, 2)
    prob = DiskProblem(DISK, gamma=tuple(gamma), alpha=rng.uniform(0.5, 2), beta=rng.uniform(0, 1), delta=0.1,
                       z_a=rng.normal(), phi_a=rng.normal(), Fe1=rng.normal())
    y = np.r_[rng.uniform(0, 2 * np.pi, 2), rng.normal(size=2), rng.uniform(-np.pi, np.pi), rng.normal(),
              rng.normal(size=6)]
    z_d = rng.normal()
    u = prob.control(y[:, None], z_d)[:, 0]
    s = A1.DiskState(DISK, y[:2], y[2:4], y[4], y[5], u, y[6:], alpha=prob.alpha, beta=prob.beta, z_a=prob.z_a,
                    phi_a=prob.phi_a, z_d=z_d, Fe1=prob.Fe1, delta=prob.delta)
    return s, -prob.rhs(y[:, None], z_d)[6:, 0]


@pytest.mark.ledger("pr", "(A.12)", "(A.17)")
def test_A12_A17_disk_row_forms(rng):
    """(A.12): dH/dtheta = lambda_phi' dkappa/dtheta; (A.17): dH/dtheta' = lambda_theta^T + lambda_phi'
    dkappa/dtheta' (the lambda_theta of lambda_theta^T theta' in (A.10), no dot: as printed, and right).
    Both against the generated -lambda', and each is the transpose of the audited column form
    ((A.13), (A.18): test_appendix_a1)."""
    worst = 0.0
    for _ in range(4):
        s, Hx = _disk_at_pi(rng)
        lam_theta, lam_phid = s.lam[:2], s.lam[-1]
        kappa_theta = _cd(lambda th: A1.kappa(s.moved(theta=th)), s.theta)[None, :]      # 1 x n
        kappa_thetad = _cd(lambda td: A1.kappa(s.moved(thetad=td)), s.thetad)[None, :]
        row_12 = lam_phid * kappa_theta
        row_17 = lam_theta[None, :] + lam_phid * kappa_thetad
        assert row_12.shape == row_17.shape == (1, 2)
        for row, ref, column in ((row_12, Hx[:2], A1.H_theta(s)), (row_17, Hx[2:4], A1.H_thetad(s))):
            worst = max(worst, _rel_err(row, ref[None, :]))
            np.testing.assert_allclose(row.T[:, 0], column, rtol=1e-6, atol=1e-9)
        # dropping lambda_theta^T from (A.17) is an O(1) error: the test sees the term
        assert _rel_err(lam_phid * kappa_thetad, Hx[None, 2:4]) > 1e-2
    assert worst < 1e-6


def _ball_at_pi(rng, obstacles):
    """A random ball state (unit versor), costate and cost at u = pi with ``obstacles``, and -lambda'."""
    from rollingrobots.ball.ball_tpbvp import BallProblem

    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    z = rng.uniform(0.2, 1.0, 2)
    gamma = rng.uniform(0.5, 2.0, 3)
    kw = dict(alpha=rng.uniform(0.5, 2), beta=rng.uniform(0.2, 1), delta=0.1, Fe=rng.normal(size=3) * 0.3)
    obst = obstacles(z)
    prob = BallProblem(BALL, gamma=tuple(gamma), obstacles=obst, **kw)
    y = np.r_[rng.uniform(0, 2 * np.pi, 3), rng.normal(size=3), q, rng.normal(size=3), z, rng.normal(size=15)]
    zd = rng.uniform(0, 1, 2)
    u = prob.control(y[:, None], zd)[:, 0]
    s = A2.BallState(BALL, y[:3], y[3:6], y[6:10], y[10:13], y[13:15], u, y[15:], gamma=gamma, z_d=zd,
                    obstacles=obst, **kw)
    return s, -prob.rhs(y[:, None], zd)[15:, 0]


def _no_obstacle(z):
    return ()


@pytest.mark.ledger("pr", "(A.44)", "(A.46)")
def test_A44_A46_ball_row_forms(rng):
    """(A.44): dH/dtheta = lambda_Omega^T dkappa/dtheta; (A.46): dH/dtheta' = lambda_theta^T + lambda_Omega^T
    dkappa/dtheta' (kappa of (A.32), 3 x n derivatives).  Against the generated -lambda'; transposes of the
    audited (A.45), (A.47)."""
    worst = 0.0
    for _ in range(3):
        s, Hx = _ball_at_pi(rng, _no_obstacle)
        lam_theta, _, _, lam_W, _ = s.lam_parts
        kappa_theta = _cd(lambda th: A2.kappa_A32(s.moved(theta=th)), s.theta)            # 3 x n
        kappa_thetad = _cd(lambda td: A2.kappa_A32(s.moved(thetad=td)), s.thetad)
        row_44 = lam_W[None, :] @ kappa_theta
        row_46 = lam_theta[None, :] + lam_W[None, :] @ kappa_thetad
        assert row_44.shape == row_46.shape == (1, 3)
        for row, ref, column in ((row_44, Hx[:3], A2.H_theta_A45(s)), (row_46, Hx[3:6], A2.H_thetad_A47(s))):
            worst = max(worst, _rel_err(row, ref[None, :]))
            np.testing.assert_allclose(row.T[:, 0], column, rtol=1e-6, atol=1e-9)
        assert _rel_err(lam_W[None, :] @ kappa_thetad, Hx[None, 3:6]) > 1e-2
    assert worst < 1e-6


def _two(kind):
    """Two obstacles whose discs hold z (so the ReLU^4 terms do not vanish), radii 0.3 and 0.45."""
    from rollingrobots.ball.ball_tpbvp import Obstacle

    def make(z):
        return (Obstacle(tuple(z + [0.1, -0.05]), 0.3, 1.5, kind, 0.2),
                Obstacle(tuple(z + [-0.2, 0.15]), 0.45, 0.8, kind, 0.15))
    return make


@pytest.mark.ledger("pr", "(A.49)", "(A.54)")
def test_A49_A54_row_forms_of_H_z(rng):
    """(A.49), S the sigmoid (A.48): dH/dz = alpha (z - z_d)^T - 1/(2 eps) sum_j h_j [1 - tanh^2((rho_j -
    |z - v_j|)/eps)] (z - v_j)^T / |z - v_j|; (A.54), S = ReLU^4 (A.53): dH/dz = alpha (z - z_d)^T
    - 4 sum_j h_j [max{0, rho_j - |z - v_j|}]^3 (z - v_j)^T / |z - v_j|; both forms of each, with two
    obstacles (the sum), against the generated -lambda'.  The printed eps of (A.49) is one eps per
    obstacle here (each obstacle carries its own)."""
    worst = {"tanh": 0.0, "relu4": 0.0}
    for kind in worst:
        for _ in range(3):
            s, Hx = _ball_at_pi(rng, _two(kind))
            z, zd, alpha = s.z, s.z_d, s.alpha
            first = alpha * (z - zd)[None, :]          # alpha (z - z_d)^T + sum_j dV_j/dz, dV_j/dz by central diff.
            for ob in s.obstacles:
                first = first + _cd(lambda zz: paths.obstacle_potential(zz, ob.center, ob.radius, ob.height,
                                                                        kind=ob.kind, eps=ob.eps), z)[None, :]
            second = alpha * (z - zd)[None, :]
            for ob in s.obstacles:
                v, rho, h = np.asarray(ob.center), ob.radius, ob.height
                d = np.linalg.norm(z - v)
                if kind == "tanh":
                    sech2 = 1 - np.tanh((rho - d) / ob.eps) ** 2
                    second = second - 1 / (2 * ob.eps) * h * sech2 * (z - v)[None, :] / d
                else:
                    assert d < rho                                        # inside: the term is not zero
                    second = second - 4 * h * max(0.0, rho - d) ** 3 * (z - v)[None, :] / d
            for row in (first, second):
                assert row.shape == (1, 2)
                worst[kind] = max(worst[kind], _rel_err(row, Hx[None, 13:15]))
            # the obstacles matter: alpha (z - z_d)^T alone is off by O(1)
            assert _rel_err(alpha * (z - zd)[None, :], Hx[None, 13:15]) > 1e-2
    assert worst["tanh"] < 1e-6 and worst["relu4"] < 1e-6, worst


@pytest.mark.ledger("pr", "(A.58)")
def test_A58_row_form_of_H_Omega(rng):
    """(A.58), both forms: dH/dOmega = beta r^2 (Q~ Omega)^T Q~ + 1/2 lambda_q^T Q + lambda_Omega^T dkappa/dOmega
    + r lambda_z^T Q~ = r [beta r (Q~ Omega)^T + lambda_z^T] Q~ + 1/2 lambda_q^T Q + lambda_Omega^T dkappa/dOmega,
    with Q, Q~ as printed in (A.41), (A.42).  Against the generated -lambda'; the transpose of the audited (A.59)."""
    worst = 0.0
    for _ in range(3):
        s, Hx = _ball_at_pi(rng, _no_obstacle)
        _, _, lam_q, lam_W, lam_z = (v[None, :] for v in s.lam_parts)
        r, beta, W = BALL.r, s.beta, s.W
        Q, Qt = _Q_printed(s.q), _Qt_printed(s.q)
        QtW = (Qt @ W)[None, :]
        kappa_W = _cd(lambda w: A2.kappa_A32(s.moved(W=w)), W)                             # 3 x 3
        first = beta * r**2 * QtW @ Qt + 0.5 * lam_q @ Q + lam_W @ kappa_W + r * lam_z @ Qt
        second = r * (beta * r * QtW + lam_z) @ Qt + 0.5 * lam_q @ Q + lam_W @ kappa_W
        for row in (first, second):
            assert row.shape == (1, 3)
            worst = max(worst, _rel_err(row, Hx[None, 10:13]))
        np.testing.assert_allclose(second.T[:, 0], A2.H_Omega_A59(s), rtol=1e-6, atol=1e-9)
    assert worst < 1e-6


@pytest.mark.ledger("pr", "(A.60)")
def test_A60_row_form_of_H_q(rng):
    """(A.60), its four forms: beta r^2 / 2 d/dq[(Q~ Omega)^T (Q~ Omega)] + 1/2 lambda_q^T d(Q Omega)/dq
    + lambda_Omega^T dkappa/dq + r lambda_z^T d(Q~ Omega)/dq; the same with beta r^2 (Q~ Omega)^T d(Q~ Omega)/dq
    for the first term; [beta r^2 (Q~ Omega)^T + r lambda_z^T] d(Q~ Omega)/dq + ...; r [beta r (Q~ Omega)^T
    + lambda_z^T] d(Q~ Omega)/dq + ....  The q-derivatives (1 x 4, 2 x 4, 4 x 4, 3 x 4) are central differences
    of the printed (A.41), (A.42) and of kappa (A.32) in the paper's extension off the unit sphere (the
    polynomial Lambda of (A.30)), as the generated equations differentiate.  Against the generated -lambda';
    the transpose of the audited (A.61)."""
    worst = 0.0
    for _ in range(3):
        s, Hx = _ball_at_pi(rng, _no_obstacle)
        _, _, lam_q, lam_W, lam_z = (v[None, :] for v in s.lam_parts)
        r, beta, W, q = BALL.r, s.beta, s.W, s.q
        QtW = (_Qt_printed(q) @ W)[None, :]
        d_sq = _cd(lambda qq: (_Qt_printed(qq) @ W) @ (_Qt_printed(qq) @ W), q)[None, :]   # 1 x 4
        d_QtW = _cd(lambda qq: _Qt_printed(qq) @ W, q)                                      # 2 x 4
        d_QW = _cd(lambda qq: _Q_printed(qq) @ W, q)                                        # 4 x 4
        kappa_q = _cd(lambda qq: A2.kappa_A32(s.moved(q=qq)), q)                            # 3 x 4
        rest = 0.5 * lam_q @ d_QW + lam_W @ kappa_q
        forms = [beta * r**2 / 2 * d_sq + rest + r * lam_z @ d_QtW,
                 beta * r**2 * QtW @ d_QtW + rest + r * lam_z @ d_QtW,
                 (beta * r**2 * QtW + r * lam_z) @ d_QtW + rest,
                 r * (beta * r * QtW + lam_z) @ d_QtW + rest]
        for row in forms:
            assert row.shape == (1, 4)
            worst = max(worst, _rel_err(row, Hx[None, 6:10]))
        np.testing.assert_allclose(forms[-1].T[:, 0], A2.H_q_A61(s), rtol=1e-6, atol=1e-9)
    assert worst < 1e-6
