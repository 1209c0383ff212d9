"""Appendix A.2 of Putkaradze & Rogers, transcribed by hand: the ball's H_x, (A.30)-(A.71).

Each function is one printed formula (its name ends with the formula's number), written in NumPy
from the text, not from the SymPy derivation; :mod:`rollingrobots.ball.appendix_a.audit` compares
each with an independent reference.  The quaternion is the versor q = (q0, q1, q2, q3); ``Z[k]``
is d^k zeta / d theta^k, shape (n + 1, 3), with index 0 the static mass m_0.

Reading the extraction (each formula against its neighbours): (A.26)-(A.31) print eta for the
versor q; (A.38) prints lambda_theta^T theta and lambda_theta^T u for lambda_theta^T theta' and
lambda_theta'^T u; (A.67) has i for j in theta'_i zeta''_i; (A.69) is illegible as extracted
(Gamma printed as r, lines repeated): the book transcribes the form reconstructed from its last
line.  (A.64) is transcribed both as extracted and as read with the primes of (3.36).
"""

from __future__ import annotations

import numpy as np

from rollingrobots.ball import paths
from rollingrobots.ball.parameters import BallParameters

__all__ = ["BallState", "hat", "Lambda_A30", "Gamma_A33", "GammaF_A34", "Q_A41", "Qt_A42", "dQW_dq_A62",
           "dQtW_dq_A63", "dGamma_dq_A70", "dGammaF_dq_A71", "kappa_A32", "H_A38", "kappa_theta_A64",
           "H_theta_A45", "kappa_thetad_A67", "H_thetad_A47", "S_prime_A51", "dV_dz_A50", "S_prime_A56",
           "dV_dz_A55", "H_z_A52_A57", "kappa_Omega_A68", "H_Omega_A59", "kappa_q_A69", "H_q_A61"]


def _cross(a, b):
    return np.cross(a, b)


def hat(v):
    """The hat map: ``hat(v) @ w == v x w``; (A.65) is an identity between two of them."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def Lambda_A30(q):
    """(A.30): the rotation matrix Lambda of the versor q = (q0, q1, q2, q3)."""
    q0, q1, q2, q3 = q
    return np.array([[1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
                     [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
                     [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)]])


def Gamma_A33(q):
    """(A.33): Gamma = Lambda^T e3, the vertical in the body frame."""
    q0, q1, q2, q3 = q
    return np.array([2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)])


def GammaF_A34(q, F):
    """(A.34): Gamma~ = Lambda^T F_e, the external force in the body frame."""
    q0, q1, q2, q3 = q
    F1, F2, F3 = F
    return np.array([(1 - 2 * (q2**2 + q3**2)) * F1 + 2 * (q1 * q2 + q0 * q3) * F2 + 2 * (q1 * q3 - q0 * q2) * F3,
                     2 * (q1 * q2 - q0 * q3) * F1 + (1 - 2 * (q1**2 + q3**2)) * F2 + 2 * (q2 * q3 + q0 * q1) * F3,
                     2 * (q1 * q3 + q0 * q2) * F1 + 2 * (q2 * q3 - q0 * q1) * F2 + (1 - 2 * (q1**2 + q2**2)) * F3])


def Q_A41(q):
    """(A.41): the 4 x 3 matrix Q with q' = Q Omega / 2 ((A.39))."""
    q0, q1, q2, q3 = q
    return np.array([[-q1, -q2, -q3], [q0, -q3, q2], [q3, q0, -q1], [-q2, q1, q0]])


def Qt_A42(q):
    """(A.42): the 2 x 3 matrix Q~ of (A.40), r Q~ Omega = (Lambda Omega x r e3)_12."""
    q0, q1, q2, q3 = q
    return np.array([[2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
                     [-(1 - 2 * (q2**2 + q3**2)), -2 * (q1 * q2 - q0 * q3), -2 * (q1 * q3 + q0 * q2)]])


def dQW_dq_A62(W):
    """(A.62): d(Q Omega)/dq, 4 x 4."""
    W1, W2, W3 = W
    return np.array([[0, -W1, -W2, -W3], [W1, 0, W3, -W2], [W2, -W3, 0, W1], [W3, W2, -W1, 0]], float)


def dQtW_dq_A63(q, W):
    """(A.63): d(Q~ Omega)/dq, 2 x 4."""
    q0, q1, q2, q3 = q
    W1, W2, W3 = W
    return 2 * np.array([[q3 * W1 - q1 * W3, q2 * W1 - 2 * q1 * W2 - q0 * W3, q1 * W1 + q3 * W3,
                          q0 * W1 - 2 * q3 * W2 + q2 * W3],
                         [q3 * W2 - q2 * W3, -q2 * W2 - q3 * W3, 2 * q2 * W1 - q1 * W2 - q0 * W3,
                          2 * q3 * W1 + q0 * W2 - q1 * W3]])


def dGamma_dq_A70(q):
    """(A.70): dGamma/dq, 3 x 4."""
    q0, q1, q2, q3 = q
    return 2 * np.array([[-q2, q3, -q0, q1], [q1, q0, q3, q2], [0, -2 * q1, -2 * q2, 0]])


def dGammaF_dq_A71(q, F):
    """(A.71): dGamma~/dq, 3 x 4."""
    q0, q1, q2, q3 = q
    F1, F2, F3 = F
    return np.array([
        [2 * q3 * F2 - 2 * q2 * F3, 2 * q2 * F2 + 2 * q3 * F3, -4 * q2 * F1 + 2 * q1 * F2 - 2 * q0 * F3,
         -4 * q3 * F1 + 2 * q0 * F2 + 2 * q1 * F3],
        [-2 * q3 * F1 + 2 * q1 * F3, 2 * q2 * F1 - 4 * q1 * F2 + 2 * q0 * F3, 2 * q1 * F1 + 2 * q3 * F3,
         -2 * q0 * F1 - 4 * q3 * F2 + 2 * q2 * F3],
        [2 * q2 * F1 - 2 * q1 * F2, 2 * q3 * F1 - 2 * q0 * F2 - 4 * q1 * F3, 2 * q0 * F1 + 2 * q3 * F2 - 4 * q2 * F3,
         2 * q1 * F1 + 2 * q2 * F2]])


class BallState:
    """A state of the ball with control, costate and cost data; rails evaluated at theta (index 0: m_0)."""

    def __init__(self, p: BallParameters, theta, thetad, q, W, z, u, lam=None, *, alpha=0.0, beta=0.0,
                 delta=0.0, gamma=(1.0, 1.0, 1.0), Fe=(0.0, 0.0, 0.0), z_d=(0.0, 0.0), obstacles=()):
        self.p, self.n = p, p.n
        self.theta, self.thetad, self.q, self.W, self.z, self.u = (np.asarray(v, float)
                                                                   for v in (theta, thetad, q, W, z, u))
        self.lam = None if lam is None else np.asarray(lam, float)
        self.alpha, self.beta, self.delta, self.gamma = alpha, beta, delta, np.asarray(gamma, float)
        self.Fe, self.z_d, self.obstacles = np.asarray(Fe, float), np.asarray(z_d, float), obstacles
        self.m = np.array([p.m0, *p.masses])
        self.td, self.tdd = np.r_[0.0, self.thetad], np.r_[0.0, self.u]
        self.Z = [np.vstack([np.asarray(p.zeta0) if k == 0 else np.zeros(3),
                             *(rail.derivative(self.theta[i], k) for i, rail in enumerate(p.rails))])
                  for k in range(4)]
        self.Gamma = Gamma_A33(self.q)
        self.GammaF = GammaF_A34(self.q, self.Fe)
        self.s = p.r * self.Gamma + self.Z[0]
        self.A = sum(self.m[i] * hat(self.s[i]) @ hat(self.s[i]) for i in range(self.n + 1)) - np.diag(p.d)

    def moved(self, **kw) -> "BallState":
        args = dict(theta=self.theta, thetad=self.thetad, q=self.q, W=self.W, z=self.z, u=self.u, lam=self.lam)
        args.update(kw)
        return BallState(self.p, **args, alpha=self.alpha, beta=self.beta, delta=self.delta, gamma=self.gamma,
                         Fe=self.Fe, z_d=self.z_d, obstacles=self.obstacles)

    @property
    def lam_parts(self):
        n = self.n
        L = self.lam
        return L[:n], L[n:2 * n], L[2 * n:2 * n + 4], L[2 * n + 4:2 * n + 7], L[2 * n + 7:]

    def w(self, i):
        """Omega x (Omega x zeta_i + 2 theta_i' zeta_i') + theta_i'^2 zeta_i'' + theta_i'' zeta_i'."""
        Z = self.Z
        return (_cross(self.W, _cross(self.W, Z[0][i]) + 2 * self.td[i] * Z[1][i]) + self.td[i] ** 2 * Z[2][i]
                + self.tdd[i] * Z[1][i])


def kappa_A32(s: BallState):
    """(A.32): kappa = Omega', restating (3.36): the ball's equation of motion (2.3) solved for
    Omega'."""
    I = np.diag(s.p.d)
    b = _cross(s.W, I @ s.W) + s.p.r * _cross(s.GammaF, s.Gamma)
    for i in range(s.n + 1):
        b = b + s.m[i] * _cross(s.s[i], s.p.g * s.Gamma + s.w(i))
    return np.linalg.solve(s.A, b)


def H_A38(s: BallState):
    """(A.38), its lambda_theta^T theta and lambda_theta^T u read as lambda_theta^T theta' and
    lambda_theta'^T u."""
    lt, ltd, lq, lW, lz = s.lam_parts
    Qt, Q = Qt_A42(s.q), Q_A41(s.q)
    V = sum(paths.obstacle_potential(s.z, ob.center, ob.radius, ob.height, kind=ob.kind, eps=ob.eps)
            for ob in s.obstacles)
    return (s.alpha / 2 * np.sum((s.z - s.z_d) ** 2) + s.beta * s.p.r**2 / 2 * np.sum((Qt @ s.W) ** 2)
            + np.sum(s.gamma / 2 * s.u**2) + V + s.delta + lt @ s.thetad + ltd @ s.u + 0.5 * lq @ (Q @ s.W)
            + lW @ kappa_A32(s) + s.p.r * lz @ (Qt @ s.W))


def _sym(M):
    """Sym(M) = (M + M^T) / 2, as in (A.64) and (A.69)."""
    return 0.5 * (M + M.T)


def kappa_theta_A64(s: BallState, j: int, printed: bool = False):
    """(A.64), second form, for mass j = 1..n; ``printed`` uses the extracted theta_j'^2 zeta_j''' in the first brace."""
    Z, kap = s.Z, kappa_A32(s)
    first_dd = Z[3][j] if printed else Z[2][j]
    brace1 = (s.p.g * s.Gamma + _cross(s.W, _cross(s.W, Z[0][j]) + 2 * s.td[j] * Z[1][j])
              + s.td[j] ** 2 * first_dd + s.tdd[j] * Z[1][j])
    brace2 = (_cross(s.W, _cross(s.W, Z[1][j]) + 2 * s.td[j] * Z[2][j]) + s.td[j] ** 2 * Z[3][j]
              + s.tdd[j] * Z[2][j])
    inner = _cross(Z[1][j], brace1) + _cross(s.s[j], brace2) - 2 * _sym(hat(s.s[j]) @ hat(Z[1][j])) @ kap
    return np.linalg.solve(s.A, s.m[j] * inner)


def H_theta_A45(s: BallState):
    """(A.45): H_theta = kappa_theta^T lambda_Omega, with kappa_theta of (A.64) read."""
    return np.array([kappa_theta_A64(s, j) @ s.lam_parts[3] for j in range(1, s.n + 1)])


def kappa_thetad_A67(s: BallState, j: int):
    """(A.67) for mass j = 1..n (the printed theta'_i zeta''_i read with j)."""
    Z = s.Z
    return 2 * np.linalg.solve(s.A, s.m[j] * _cross(s.s[j], _cross(s.W, Z[1][j]) + s.td[j] * Z[2][j]))


def H_thetad_A47(s: BallState):
    """(A.47): H_theta' = lambda_theta + kappa_theta'^T lambda_Omega, with (A.67)."""
    return s.lam_parts[0] + np.array([kappa_thetad_A67(s, j) @ s.lam_parts[3] for j in range(1, s.n + 1)])


def S_prime_A51(y, eps):
    """(A.51): S'(y) of the sigmoid (3.46)."""
    return -1 / (2 * eps) * (1 - np.tanh(-y / eps) ** 2)


def dV_dz_A50(z, ob):
    """(A.50): dV_j/dz of the obstacle potential (3.45) with the sigmoid (3.46)."""
    d = np.linalg.norm(z - ob.center)
    return -ob.height / (2 * ob.eps) * (1 - np.tanh((ob.radius - d) / ob.eps) ** 2) * (z - ob.center) / d


def S_prime_A56(y):
    """(A.56): S'(y) of the ReLU^4 (3.47)."""
    return -4 * np.maximum(0.0, -y) ** 3


def dV_dz_A55(z, ob):
    """(A.55): dV_j/dz of (3.45) with the ReLU^4 (3.47)."""
    d = np.linalg.norm(z - ob.center)
    return -4 * ob.height * np.maximum(0.0, ob.radius - d) ** 3 * (z - ob.center) / d


def H_z_A52_A57(s: BallState):
    """(A.52) (sigmoid obstacles, (A.50)) and (A.57) (ReLU^4 obstacles, (A.55)): H_z."""
    out = s.alpha * (s.z - s.z_d)
    for ob in s.obstacles:
        out = out + (dV_dz_A50(s.z, ob) if ob.kind == "tanh" else dV_dz_A55(s.z, ob))
    return out


def kappa_Omega_A68(s: BallState, j: int):
    """(A.68): dkappa/dOmega_j, the column of Omega's component j = 0, 1, 2."""
    I = np.diag(s.p.d)
    e = np.eye(3)[j]
    Z = s.Z
    acc = _cross(e, I @ s.W) + _cross(s.W, I @ e)
    for i in range(s.n + 1):
        acc = acc + s.m[i] * _cross(s.s[i], _cross(e, _cross(s.W, Z[0][i]) + 2 * s.td[i] * Z[1][i])
                                    + _cross(s.W, _cross(e, Z[0][i])))
    return np.linalg.solve(s.A, acc)


def H_Omega_A59(s: BallState):
    """(A.59): H_Omega, with kappa_Omega of (A.68)."""
    lt, ltd, lq, lW, lz = s.lam_parts
    Qt, Q, r = Qt_A42(s.q), Q_A41(s.q), s.p.r
    kW = np.column_stack([kappa_Omega_A68(s, j) for j in range(3)])
    return r * Qt.T @ (s.beta * r * (Qt @ s.W) + lz) + 0.5 * Q.T @ lq + kW.T @ lW


def kappa_q_A69(s: BallState, j: int):
    """(A.69) as reconstructed from its last line (the extraction is illegible)."""
    r, g = s.p.r, s.p.g
    Gj = dGamma_dq_A70(s.q)[:, j]
    GFj = dGammaF_dq_A71(s.q, s.Fe)[:, j]
    kap = kappa_A32(s)
    brace = sum(s.m[i] * (-g * s.Z[0][i] + r * s.w(i)) for i in range(s.n + 1)) - r * s.GammaF
    sym = sum(s.m[i] * _sym(hat(s.s[i]) @ hat(Gj)) for i in range(s.n + 1))
    return np.linalg.solve(s.A, _cross(Gj, brace) + r * (_cross(GFj, s.Gamma) - 2 * sym @ kap))


def H_q_A61(s: BallState):
    """(A.61): H_q, with kappa_q of the reconstructed (A.69), (A.62) and (A.63)."""
    lt, ltd, lq, lW, lz = s.lam_parts
    Qt, r = Qt_A42(s.q), s.p.r
    kq = np.column_stack([kappa_q_A69(s, j) for j in range(4)])
    return (r * dQtW_dq_A63(s.q, s.W).T @ (s.beta * r * (Qt @ s.W) + lz) + 0.5 * dQW_dq_A62(s.W).T @ lq
            + kq.T @ lW)
