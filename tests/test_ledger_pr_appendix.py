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

from rollingrobots.ball import appendix_a as A
from rollingrobots.ball.parameters import BallParameters

DISK = BallParameters.from_json("pr_disk_two_rails.json")
BALL = BallParameters.from_json("pr_ball_three_rails.json")
TYPOS = {"A.15", "A.64"}        # errata-pr-a15, errata-pr-a64: the extracted forms


@pytest.fixture(scope="module")
def disk_rows():
    return {row["eq"]: row for row in A.audit_disk(DISK, n_points=4, seed=11)}


@pytest.fixture(scope="module")
def ball_rows():
    return {row["eq"]: row for row in A.audit_ball(BALL, n_points=3, seed=11)}


def _verdict(row, eq):
    if eq in TYPOS:
        assert row["status"] == "typo" and row["max_rel_error"] > 1e-2, row
    else:
        assert row["status"] == "agrees" and row["max_rel_error"] < 1e-6, row


@pytest.mark.parametrize("eq", A.FORMULAS + ["A.15 (read against A.8)"])
def test_appendix_a1(disk_rows, eq):
    """(A.5)-(A.25), one formula of A.1 (the disk) against its independent reference (see module doc)."""
    _verdict(disk_rows[eq], eq)


@pytest.mark.parametrize("eq", A.FORMULAS_BALL + ["A.64 (read)"])
def test_appendix_a2(ball_rows, eq):
    """(A.30)-(A.71), one formula of A.2 (the ball) against its independent reference (see module doc)."""
    _verdict(ball_rows[eq], eq)


# --- printed forms the audit does not transcribe ---------------------------------------------


def _qmul(p, q):
    return np.r_[p[0] * q[0] - p[1:] @ q[1:], p[0] * q[1:] + q[0] * p[1:] + np.cross(p[1:], q[1:])]


def _hat(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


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
        Qt = A.Qt_A42(q)
        np.testing.assert_allclose(A.Q_A41(q) @ W, _qmul(q, np.r_[0.0, W]), atol=1e-14)
        np.testing.assert_allclose(Qt @ W, np.cross(A.Lambda_A30(q) @ W, [0, 0, 1.0])[:2], atol=1e-14)
        Qt_T_printed = np.array([[2 * (q1 * q2 + q0 * q3), -(1 - 2 * (q2**2 + q3**2))],
                                 [1 - 2 * (q1**2 + q3**2), -2 * (q1 * q2 - q0 * q3)],
                                 [2 * (q2 * q3 - q0 * q1), -2 * (q1 * q3 + q0 * q2)]])
        Q_T_printed = np.array([[-q1, q0, q3, -q2], [-q2, -q3, q0, q1], [-q3, q2, -q1, q0]])
        np.testing.assert_allclose(Qt_T_printed, Qt.T, atol=1e-15)
        np.testing.assert_allclose(Q_T_printed, A.Q_A41(q).T, atol=1e-15)
        M61 = np.array([[q3 * W1 - q1 * W3, q3 * W2 - q2 * W3],
                        [q2 * W1 - 2 * q1 * W2 - q0 * W3, -q2 * W2 - q3 * W3],
                        [q1 * W1 + q3 * W3, 2 * q2 * W1 - q1 * W2 - q0 * W3],
                        [q0 * W1 - 2 * q3 * W2 + q2 * W3, 2 * q3 * W1 + q0 * W2 - q1 * W3]])
        N61 = 0.5 * np.array([[0, W1, W2, W3], [-W1, 0, -W3, W2], [-W2, W3, 0, -W1], [-W3, -W2, W1, 0]])

        def qtw(qq):
            return np.cross(A.Lambda_A30(qq) @ W, [0, 0, 1.0])[:2]
        dQt = np.column_stack([(qtw(q + h * e) - qtw(q - h * e)) / (2 * h) for e in np.eye(4)])
        dQ = np.column_stack([(_qmul(q + h * e, np.r_[0.0, W]) - _qmul(q - h * e, np.r_[0.0, W])) / (2 * h)
                              for e in np.eye(4)])
        np.testing.assert_allclose(2 * M61, dQt.T, atol=1e-8)
        np.testing.assert_allclose(2 * N61, dQ.T, atol=1e-8)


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
    np.testing.assert_allclose(first_63, A.dQtW_dq_A63(q, W), atol=1e-15)
    first_70 = np.array([[-2 * q2, 2 * q3, -2 * q0, 2 * q1], [2 * q1, 2 * q0, 2 * q3, 2 * q2], [0, -4 * q1, -4 * q2, 0]])
    np.testing.assert_allclose(first_70, A.dGamma_dq_A70(q), atol=1e-15)
    second_71 = 2 * np.array([[q3 * F2 - q2 * F3, q2 * F2 + q3 * F3, -2 * q2 * F1 + q1 * F2 - q0 * F3,
                               -2 * q3 * F1 + q0 * F2 + q1 * F3],
                              [-q3 * F1 + q1 * F3, q2 * F1 - 2 * q1 * F2 + q0 * F3, q1 * F1 + q3 * F3,
                               -q0 * F1 - 2 * q3 * F2 + q2 * F3]])
    np.testing.assert_allclose(second_71, A.dGammaF_dq_A71(q, F)[:2], atol=1e-15)


def _disk_state(rng):
    return A.DiskState(DISK, rng.uniform(0, 6, 2), rng.normal(size=2), rng.uniform(-3, 3), rng.normal(),
                       rng.normal(size=2))


def test_A19_A22_A25_first_forms(rng):
    """The first printed forms of (A.19), (A.22), (A.25) against central differences of the audit module's
    (A.5)/(A.8) (the parents; their own audit is test_appendix_a1[A.5], [A.8])."""
    h = 1e-6
    for _ in range(4):
        s = _disk_state(rng)
        S, C, r, g = np.sin(s.phi), np.cos(s.phi), DISK.r, DISK.g
        z, z1, z2 = s.Z[0], s.Z[1], s.Z[2]
        pd, td, tdd = s.phid, s.td, s.tdd
        D = A.D(s)
        first_19 = (s.m / D * ((r * C + z[:, 2]) * (-2 * pd * z1[:, 2] + 2 * td * z2[:, 0])
                               - (r * S + z[:, 0]) * (2 * pd * z1[:, 0] + 2 * td * z2[:, 2])))[1:]
        cd_19 = []
        for i in range(2):
            v = s.thetad.copy()
            v[i] += h
            kp = A.kappa(s.moved(thetad=v))
            v[i] -= 2 * h
            cd_19.append((kp - A.kappa(s.moved(thetad=v))) / (2 * h))
        np.testing.assert_allclose(first_19, cd_19, rtol=1e-6, atol=1e-9)
        first_22 = ((g + r * pd**2) * (z[:, 2] * C + z[:, 0] * S)
                    + (-r * S) * (-2 * pd * td * z1[:, 2] + td**2 * z2[:, 0] + tdd * z1[:, 0])
                    - (r * C) * (2 * pd * td * z1[:, 0] + td**2 * z2[:, 2] + tdd * z1[:, 2]))
        cd_22 = (A.K(s.moved(phi=s.phi + h)) - A.K(s.moved(phi=s.phi - h))) / (2 * h)
        np.testing.assert_allclose(first_22, cd_22, rtol=1e-6, atol=1e-9)
        first_25 = 1 / D * float(s.m @ ((2 * r * pd) * (z[:, 2] * S - z[:, 0] * C)
                                        - 2 * td * ((r * C + z[:, 2]) * z1[:, 2] + (r * S + z[:, 0]) * z1[:, 0])))
        cd_25 = (A.kappa(s.moved(phid=pd + h)) - A.kappa(s.moved(phid=pd - h))) / (2 * h)
        assert first_25 == pytest.approx(cd_25, rel=1e-6, abs=1e-9)


def _ball_state(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return A.BallState(BALL, rng.uniform(0, 6, 3), rng.normal(size=3), q, rng.normal(size=3), rng.normal(size=2),
                       rng.normal(size=3), Fe=rng.normal(size=3) * 0.3)


def _sym(M):
    return 0.5 * (M + M.T)


def test_A64_first_form_and_A65_A66(rng):
    """(A.64), first form as extracted: the first brace carries zeta_j'' for zeta_j' (twice) and zeta_j''' for
    zeta_j'' -- off by O(1) against central differences of (2.3) (A.kappa_A32, audited as test_appendix_a2[A.32]);
    read with the primes of (3.36) it equals the read second form.  (A.65)-(A.66): hat(s) hat(z') + hat(z') hat(s)
    = 2 Sym(hat(s) hat(z')), the step between the two forms.  errata-pr-a64."""
    h = 1e-6
    worst_printed, worst_read = 0.0, 0.0
    for _ in range(3):
        s = _ball_state(rng)
        Ainv = np.linalg.inv(s.A)
        kap = A.kappa_A32(s)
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
            np.testing.assert_allclose(read, A.kappa_theta_A64(s, j), rtol=1e-12, atol=1e-14)
            th = s.theta.copy()
            th[j - 1] += h
            kp = A.kappa_A32(s.moved(theta=th))
            th[j - 1] -= 2 * h
            cd = (kp - A.kappa_A32(s.moved(theta=th))) / (2 * h)
            scale = np.max(np.abs(cd))
            worst_printed = max(worst_printed, np.max(np.abs(printed - cd)) / scale)
            worst_read = max(worst_read, np.max(np.abs(read - cd)) / scale)
    assert worst_read < 1e-6
    assert worst_printed > 1e-2


def test_A12_A44_row_forms_and_A10_A38_lost_dots(rng):
    """(A.12), (A.17), (A.44), (A.46): H depends on theta only through kappa, so H_theta = lambda_kappa kappa_theta;
    the audited column forms (A.13), (A.45) equal -lambda' of the generated TPBVP.  With the extracted
    lambda_theta^T theta (no dot) of (A.38) and lambda_theta^T u of (A.10), H_theta would gain lambda_theta and H_u
    would lose lambda_theta': both contradict (A.12)-(A.13), (A.44)-(A.45) and (3.23), (3.60) -- the dots are
    meant.  errata-pr-extraction."""
    s = _ball_state(rng)
    s.lam = rng.normal(size=15)
    lt, ltd = s.lam_parts[0], s.lam_parts[1]
    H = A.H_A38(s)                                    # with theta' and lambda_theta' (read)
    H_printed = H - lt @ s.thetad + lt @ s.theta - ltd @ s.u + lt @ s.u
    h = 1e-6
    for i in range(3):
        e = np.eye(3)[i] * h
        dH = (A.H_A38(s.moved(theta=s.theta + e)) - A.H_A38(s.moved(theta=s.theta - e))) / (2 * h)
        assert dH == pytest.approx(A.H_theta_A45(s)[i], rel=1e-6, abs=1e-8)
        Hp = (A.H_A38(s.moved(theta=s.theta + e)) - lt @ s.thetad + lt @ (s.theta + e) - ltd @ s.u + lt @ s.u)
        Hm = (A.H_A38(s.moved(theta=s.theta - e)) - lt @ s.thetad + lt @ (s.theta - e) - ltd @ s.u + lt @ s.u)
        assert (Hp - Hm) / (2 * h) - A.H_theta_A45(s)[i] == pytest.approx(lt[i], rel=1e-6, abs=1e-8)
    assert H_printed != pytest.approx(H)
