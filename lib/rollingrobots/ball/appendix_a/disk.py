"""Appendix A.1 of Putkaradze & Rogers, transcribed by hand: the disk's H_x, (A.5)-(A.25).

Each function is one printed formula, written in NumPy from the text (not from the SymPy
derivation), for one mass i or summed over i = 0..n as printed; its docstring names the formula.
:mod:`rollingrobots.ball.appendix_a.audit` compares each with an independent reference.

Rails are circles (:class:`~rollingrobots.ball.rails.CircularRail`); ``Z[k]`` below is
d^k zeta / d theta^k, shape (n + 1, 3), including the static mass m_0 (whose derivatives vanish).

Reading the extraction: in (A.15) the text's primes are garbled (for instance zeta''''_{i,3}, and
the same order of derivative on all three terms of a bracket); ``K_theta_printed`` transcribes the
characters as they stand, ``K_theta_read`` the formula one obtains by reading each bracket against
its parent (A.8) -- the derivative of (A.8) term by term.  Both are audited.  In (A.10) the
extracted lambda_theta^T u is read as lambda_theta'^T u, as in (3.20).
"""

from __future__ import annotations

import numpy as np

from rollingrobots.ball.parameters import BallParameters

__all__ = ["DiskState", "K", "P", "N", "D", "kappa", "K_theta_read", "K_theta_printed", "P_theta",
           "kappa_theta", "H_theta", "kappa_thetad", "H_thetad", "K_phi", "P_phi", "kappa_phi", "H_phi",
           "kappa_phid", "H_phid", "H_A10"]


class DiskState:
    """A state (theta, theta', phi, phi'), control u = theta'', costate, and the rails at theta."""

    def __init__(self, p: BallParameters, theta, thetad, phi, phid, u, lam=None, *, alpha=0.0, beta=0.0, z_a=0.0,
                 phi_a=0.0, z_d=0.0, Fe1=0.0, delta=0.0):
        self.delta = delta
        self.p = p
        self.n = p.n
        self.theta, self.thetad, self.u = (np.asarray(v, float) for v in (theta, thetad, u))
        self.phi, self.phid = float(phi), float(phid)
        self.lam = None if lam is None else np.asarray(lam, float)
        self.alpha, self.beta, self.z_a, self.phi_a, self.z_d, self.Fe1 = alpha, beta, z_a, phi_a, z_d, Fe1
        self.m = np.array([p.m0, *p.masses])
        # index 0 is the static mass m_0: theta_0' = theta_0'' = 0 and its rail derivatives vanish
        self.td = np.r_[0.0, self.thetad]
        self.tdd = np.r_[0.0, self.u]
        self.Z = [np.vstack([np.asarray(p.zeta0) if k == 0 else np.zeros(3),
                             *(rail.derivative(self.theta[i], k) for i, rail in enumerate(p.rails))])
                  for k in range(5)]

    def moved(self, **kw) -> "DiskState":
        args = dict(theta=self.theta, thetad=self.thetad, phi=self.phi, phid=self.phid, u=self.u, lam=self.lam)
        args.update(kw)
        return DiskState(self.p, **args, alpha=self.alpha, beta=self.beta, z_a=self.z_a, phi_a=self.phi_a,
                         z_d=self.z_d, Fe1=self.Fe1)


# --- (A.5)-(A.9): kappa = N / D ------------------------------------------------------------

def K(s: DiskState) -> np.ndarray:
    """(A.8), i = 0..n."""
    S, C, r, g = np.sin(s.phi), np.cos(s.phi), s.p.r, s.p.g
    z, z1, z2 = s.Z[0], s.Z[1], s.Z[2]
    return ((g + r * s.phid**2) * (z[:, 2] * S - z[:, 0] * C)
            + (r * C + z[:, 2]) * (-2 * s.phid * s.td * z1[:, 2] + s.td**2 * z2[:, 0] + s.tdd * z1[:, 0])
            - (r * S + z[:, 0]) * (2 * s.phid * s.td * z1[:, 0] + s.td**2 * z2[:, 2] + s.tdd * z1[:, 2]))


def P(s: DiskState) -> np.ndarray:
    """(A.9), i = 0..n."""
    S, C, r = np.sin(s.phi), np.cos(s.phi), s.p.r
    return (r * S + s.Z[0][:, 0]) ** 2 + (r * C + s.Z[0][:, 2]) ** 2


def N(s: DiskState) -> float:
    """(A.6)."""
    return -s.p.r * s.Fe1 + float(s.m @ K(s))


def D(s: DiskState) -> float:
    """(A.7)."""
    return s.p.d[1] + float(s.m @ P(s))


def kappa(s: DiskState) -> float:
    """(A.5)."""
    return N(s) / D(s)


# --- (A.14)-(A.16): theta derivatives ------------------------------------------------------

def K_theta_read(s: DiskState) -> np.ndarray:
    """(A.15) read against (A.8): dK_i/dtheta_i, i = 0..n."""
    S, C, r, g = np.sin(s.phi), np.cos(s.phi), s.p.r, s.p.g
    z, z1, z2, z3 = s.Z[0], s.Z[1], s.Z[2], s.Z[3]
    pd, td, tdd = s.phid, s.td, s.tdd
    return ((g + r * pd**2) * (z1[:, 2] * S - z1[:, 0] * C)
            + z1[:, 2] * (-2 * pd * td * z1[:, 2] + td**2 * z2[:, 0] + tdd * z1[:, 0])
            + (r * C + z[:, 2]) * (-2 * pd * td * z2[:, 2] + td**2 * z3[:, 0] + tdd * z2[:, 0])
            - z1[:, 0] * (2 * pd * td * z1[:, 0] + td**2 * z2[:, 2] + tdd * z1[:, 2])
            - (r * S + z[:, 0]) * (2 * pd * td * z2[:, 0] + td**2 * z3[:, 2] + tdd * z2[:, 2]))


def K_theta_printed(s: DiskState) -> np.ndarray:
    """(A.15) character by character as extracted (primes as they stand)."""
    S, C, r, g = np.sin(s.phi), np.cos(s.phi), s.p.r, s.p.g
    z, z1, z2, z3, z4 = s.Z
    pd, td, tdd = s.phid, s.td, s.tdd
    return ((g + r * pd**2) * (z1[:, 2] * S - z1[:, 0] * C)
            + z1[:, 2] * (-2 * pd * td * z2[:, 2] + td**2 * z3[:, 0] + tdd * z2[:, 0])
            + (r * C + z[:, 2]) * (-2 * pd * td * z3[:, 2] + td**2 * z3[:, 0] + tdd * z3[:, 0])
            - z1[:, 0] * (2 * pd * td * z1[:, 0] + td**2 * z3[:, 2] + tdd * z2[:, 2])
            - (r * S + z[:, 0]) * (2 * pd * td * z3[:, 0] + td**2 * z4[:, 2] + tdd * z3[:, 2]))


def P_theta(s: DiskState) -> np.ndarray:
    """(A.16)."""
    S, C, r = np.sin(s.phi), np.cos(s.phi), s.p.r
    return 2 * ((r * S + s.Z[0][:, 0]) * s.Z[1][:, 0] + (r * C + s.Z[0][:, 2]) * s.Z[1][:, 2])


def kappa_theta(s: DiskState, K_theta=K_theta_read) -> np.ndarray:
    """(A.14), i = 1..n."""
    Dv, Nv = D(s), N(s)
    return (s.m / Dv**2 * (Dv * K_theta(s) - Nv * P_theta(s)))[1:]


def H_theta(s: DiskState, K_theta=K_theta_read) -> np.ndarray:
    """(A.13): lambda_phi' kappa_theta."""
    return s.lam[-1] * kappa_theta(s, K_theta)


# --- (A.17)-(A.19): theta' derivatives -----------------------------------------------------

def kappa_thetad(s: DiskState) -> np.ndarray:
    """(A.19), second form, i = 1..n."""
    S, C, r = np.sin(s.phi), np.cos(s.phi), s.p.r
    z, z1, z2 = s.Z[0], s.Z[1], s.Z[2]
    val = 2 * s.m / D(s) * ((r * C + z[:, 2]) * (-s.phid * z1[:, 2] + s.td * z2[:, 0])
                            - (r * S + z[:, 0]) * (s.phid * z1[:, 0] + s.td * z2[:, 2]))
    return val[1:]


def H_thetad(s: DiskState) -> np.ndarray:
    """(A.18): lambda_theta + lambda_phi' kappa_theta'."""
    return s.lam[: s.n] + s.lam[-1] * kappa_thetad(s)


# --- (A.20)-(A.23): phi derivatives --------------------------------------------------------

def K_phi(s: DiskState) -> np.ndarray:
    """(A.22), second form, i = 0..n."""
    S, C, r, g = np.sin(s.phi), np.cos(s.phi), s.p.r, s.p.g
    z, z1, z2 = s.Z[0], s.Z[1], s.Z[2]
    pd, td, tdd = s.phid, s.td, s.tdd
    return ((g + r * pd**2) * (z[:, 2] * C + z[:, 0] * S)
            - r * (S * (-2 * pd * td * z1[:, 2] + td**2 * z2[:, 0] + tdd * z1[:, 0])
                   + C * (2 * pd * td * z1[:, 0] + td**2 * z2[:, 2] + tdd * z1[:, 2])))


def P_phi(s: DiskState) -> np.ndarray:
    """(A.23), last form."""
    S, C, r = np.sin(s.phi), np.cos(s.phi), s.p.r
    return 2 * r * (s.Z[0][:, 0] * C - s.Z[0][:, 2] * S)


def kappa_phi(s: DiskState) -> float:
    """(A.21)."""
    Dv = D(s)
    return (Dv * float(s.m @ K_phi(s)) - N(s) * float(s.m @ P_phi(s))) / Dv**2


def H_phi(s: DiskState) -> float:
    """(A.20)."""
    r = s.p.r
    return -s.alpha * r * (s.z_a - r * (s.phi - s.phi_a) - s.z_d) + s.lam[-1] * kappa_phi(s)


# --- (A.24)-(A.25): phi' derivatives -------------------------------------------------------

def kappa_phid(s: DiskState) -> float:
    """(A.25), last form."""
    S, C, r = np.sin(s.phi), np.cos(s.phi), s.p.r
    z, z1 = s.Z[0], s.Z[1]
    terms = (r * s.phid * (z[:, 2] * S - z[:, 0] * C)
             - s.td * ((r * C + z[:, 2]) * z1[:, 2] + (r * S + z[:, 0]) * z1[:, 0]))
    return 2 / D(s) * float(s.m @ terms)


def H_phid(s: DiskState) -> float:
    """(A.24)."""
    return s.beta * s.p.r**2 * s.phid + s.lam[-2] + s.lam[-1] * kappa_phid(s)


def H_A10(s: DiskState, gamma) -> float:
    """(A.10), last form (lambda_theta'^T u read for the extracted lambda_theta^T u)."""
    r = s.p.r
    lt, ltd = s.lam[: s.n], s.lam[s.n: 2 * s.n]
    return (s.alpha / 2 * (s.z_a - r * (s.phi - s.phi_a) - s.z_d) ** 2 + s.beta * r**2 / 2 * s.phid**2
            + float(np.sum(np.asarray(gamma) / 2 * s.u**2)) + s.delta + lt @ s.thetad + ltd @ s.u
            + s.lam[-2] * s.phid + s.lam[-1] * kappa(s))


