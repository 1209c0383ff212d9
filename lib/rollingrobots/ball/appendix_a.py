"""Appendix A.1 of Putkaradze & Rogers, transcribed by hand: the disk's H_x, (A.5)-(A.25).

Each function is one printed formula, written in NumPy from the text (not from the SymPy
derivation), for one mass i or summed over i = 0..n as printed.  The audit
(:func:`audit_disk`) compares each with an independent reference:

- the state formulas (A.5)-(A.9) with the SymPy derivation's kappa (lambdified);
- the derivative formulas (A.14)-(A.16), (A.19), (A.21)-(A.23), (A.25) with central differences of
  the transcribed parent formula (rails re-evaluated at theta +- h);
- the assembled H_x blocks (A.13), (A.18), (A.20), (A.24) with -lambda' of the generated TPBVP
  right-hand side (3.28) at u = pi.

Rails are circles (:class:`~rollingrobots.ball.rails.CircularRail`); ``Z[k]`` below is d^k zeta / d theta^k, shape (n + 1, 3)
including the static mass m_0 (whose derivatives vanish).

Reading the extraction: in (A.15) the text's primes are garbled (for instance zeta''''_{i,3}, and
the same order of derivative on all three terms of a bracket); ``K_theta_printed`` transcribes the
characters as they stand, ``K_theta_read`` the formula one obtains by reading each bracket against
its parent (A.8) -- the derivative of (A.8) term by term.  Both are audited.
"""

from __future__ import annotations

import re

import numpy as np

from rollingrobots.ball import paths
from rollingrobots.ball.parameters import BallParameters

__all__ = ["DiskState", "audit_disk", "FORMULAS", "STATUS_RTOL"]

#: The audits label a formula "agrees" when its largest relative error over the random states is
#: below this, "typo" otherwise.  Its size: the symbolic references agree to rounding (<= 1e-14);
#: the central differences (h = 1e-6) carry a rounding error ~eps |f| / (h |f'|), largest where a
#: derivative is small against its function (measured up to 2.7e-8, (A.25); truncation h^2 ~ 1e-12).
#: 1e-6 leaves a factor of about 40 above that, and is far below the slips of the extraction, which
#: change a formula by a relative O(1) ((A.15) and (A.64) as extracted: 10 and 2.8).
STATUS_RTOL = 1e-6


def status(max_rel_error: float, tol: float | None = None) -> str:
    """"agrees" below ``tol`` (default :data:`STATUS_RTOL`, read at call time), else "typo"."""
    return "agrees" if max_rel_error < (STATUS_RTOL if tol is None else tol) else "typo"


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


#: The audited formulas of Appendix A.1 in the paper's order.  Row forms such as (A.12), (A.17) are
#: the transposes of the audited column forms (A.13), (A.18).
FORMULAS = ["A.5", "A.6", "A.7", "A.8", "A.9", "A.10", "A.13", "A.14", "A.15", "A.16", "A.18", "A.19", "A.20", "A.21",
            "A.22", "A.23", "A.24", "A.25"]


def _rel(a, b) -> float:
    a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def audit_disk(p: BallParameters, n_points: int = 20, seed: int = 0, tol: float | None = None) -> list[dict]:
    """Compare every transcribed formula of A.1 with its reference at random points.

    Returns ``[{"eq", "max_rel_error", "status", "reference"}, ...]``; status "agrees" when the
    largest relative error is below ``tol`` (default :data:`STATUS_RTOL`, which says where its size
    comes from), otherwise "typo".  (A.15) appears twice: as extracted, and as read against (A.8).
    """
    import sympy as sp

    from rollingrobots.ball import disk_control
    from rollingrobots.ball.disk_tpbvp import DiskProblem

    if p.n != 2:
        raise ValueError(f"the audit uses the generated n = 2 module; got n = {p.n}")
    d = disk_control.derive(2)
    sy = d["symbols"]
    par_syms = [sy["r"], sy["g"], sy["d2"], *sy["m"], *sy["zeta0"], *sy["gamma"], sy["alpha"], sy["beta"],
                sy["delta"], sy["z_a"], sy["phi_a"], sy["Fe1"]]
    z_syms = [sy["Z"][i][k][c] for i in range(2) for k in range(3) for c in range(2)]
    kappa_ref = sp.lambdify([*d["x"], *sy["u"], *par_syms, *z_syms], d["kappa"], "numpy")
    rng = np.random.default_rng(seed)
    errs: dict[str, list] = {}
    h = 1e-6

    def cd(fun, s, which, i=None):
        """Central difference of fun(state) in theta_i, theta'_i, phi or phi'."""
        def at(step):
            if which in ("theta", "thetad"):
                v = getattr(s, which).copy()
                v[i] += step
                return fun(s.moved(**{which: v}))
            return fun(s.moved(**{which: getattr(s, which) + step}))
        return (at(h) - at(-h)) / (2 * h)

    for _ in range(n_points):
        gamma = rng.uniform(0.5, 2.0, 2)
        prob = DiskProblem(p, gamma=tuple(gamma), alpha=rng.uniform(0.5, 2), beta=rng.uniform(0, 1),
                           delta=0.1, z_a=rng.normal(), phi_a=rng.normal(), Fe1=rng.normal())
        y = np.r_[rng.uniform(0, 2 * np.pi, 2), rng.normal(size=2), rng.uniform(-np.pi, np.pi), rng.normal(),
                  rng.normal(size=6)]
        z_d = rng.normal()
        u = prob.control(y[:, None], z_d)[:, 0]
        s = DiskState(p, y[:2], y[2:4], y[4], y[5], u, y[6:], alpha=prob.alpha, beta=prob.beta, z_a=prob.z_a,
                      phi_a=prob.phi_a, z_d=z_d, Fe1=prob.Fe1, delta=prob.delta)
        zvals = [s.Z[k][i + 1][[0, 2][c]] for i in range(2) for k in range(3) for c in range(2)]
        kref = float(kappa_ref(*y[:6], *u, *prob.vector, *zvals))
        lamdot = prob.rhs(y[:, None], z_d)[6:, 0]           # = -H_x at u = pi
        # P_i is |Lambda(phi) zeta_i + r e3|^2, the squared distance of mass i from the contact point
        # (Lambda: rotation about e2 by -phi), and D = d2 + sum m_i P_i the inertia about it; N = kappa D.
        Lam = np.array([[np.cos(s.phi), 0, -np.sin(s.phi)], [0, 1, 0], [np.sin(s.phi), 0, np.cos(s.phi)]])
        P_ref = np.sum((s.Z[0] @ Lam.T + [0.0, 0.0, p.r]) ** 2, axis=1)
        D_ref = p.d[1] + s.m @ P_ref
        # sum_i m_i K_i = kappa D + r F_e1 is linear in the masses, with K_i independent of them: three
        # mass vectors give the three K_i from the SymPy kappa alone
        Ms = np.array([s.m, s.m * [1.0, 2.0, 0.5], s.m * [0.7, 0.3, 1.9]])
        rhs_K = []
        for mv in Ms:
            vec = prob.vector.copy()
            vec[3:6] = mv
            k_m = float(kappa_ref(*y[:6], *u, *vec, *zvals))
            rhs_K.append(k_m * (p.d[1] + mv @ P_ref) + p.r * prob.Fe1)
        K_ref = np.linalg.solve(Ms, rhs_K)
        rows = {
            "A.5": (kappa(s), kref),
            "A.6": (N(s), kref * D_ref),
            "A.7": (D(s), D_ref),
            "A.8": (K(s), K_ref),
            "A.9": (P(s), P_ref),
            "A.10": (H_A10(s, gamma), prob.regular_hamiltonian(y[:, None], z_d)[0]),
            "A.13": (H_theta(s), -lamdot[:2]),
            "A.14": (kappa_theta(s), [cd(kappa, s, "theta", i) for i in range(2)]),
            "A.15": (K_theta_printed(s)[1:], [cd(lambda q: K(q)[i + 1], s, "theta", i) for i in range(2)]),
            "A.15 (read against A.8)": (K_theta_read(s)[1:], [cd(lambda q: K(q)[i + 1], s, "theta", i)
                                                              for i in range(2)]),
            "A.16": (P_theta(s)[1:], [cd(lambda q: P(q)[i + 1], s, "theta", i) for i in range(2)]),
            "A.18": (H_thetad(s), -lamdot[2:4]),
            "A.19": (kappa_thetad(s), [cd(kappa, s, "thetad", i) for i in range(2)]),
            "A.20": (H_phi(s), -lamdot[4]),
            "A.21": (kappa_phi(s), cd(kappa, s, "phi")),
            "A.22": (K_phi(s), cd(K, s, "phi")),
            "A.23": (P_phi(s), cd(P, s, "phi")),
            "A.24": (H_phid(s), -lamdot[5]),
            "A.25": (kappa_phid(s), cd(kappa, s, "phid")),
        }
        for eq, (got, ref) in rows.items():
            errs.setdefault(eq, []).append(_rel(got, ref))
    refs = {"A.5": "SymPy kappa", "A.6": "SymPy kappa times the inertia about the contact point",
            "A.7": "inertia about the contact point from the rotated rails",
            "A.8": "SymPy kappa at three mass vectors (linear solve)",
            "A.9": "squared distance from the contact point, rotated rails",
            "A.10": "generated H at u = pi", "A.13": "generated -lambda'", "A.18": "generated -lambda'", "A.20": "generated -lambda'",
            "A.24": "generated -lambda'"}
    out = []
    for eq, e in errs.items():
        worst = max(e)
        out.append({"eq": eq, "max_rel_error": worst, "status": status(worst, tol),
                    "reference": refs.get(eq, "central differences of the transcribed parent formula")})
    return out


# =====================================================================================
# Appendix A.2: the ball, (A.30)-(A.71)
# =====================================================================================
#
# Extraction notes (read against neighbours): (A.26)-(A.31) print eta for the versor q; (A.38)
# prints lambda_theta^T theta and lambda_theta^T u for lambda_theta^T theta' and lambda_theta'^T u;
# (A.67) has i for j in theta'_i zeta''_i; (A.69) is illegible as extracted (Gamma printed as r,
# lines repeated): the book audits the form reconstructed from its last line.

def _cross(a, b):
    return np.cross(a, b)


def _hat(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def Lambda_A30(q):
    q0, q1, q2, q3 = q
    return np.array([[1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
                     [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
                     [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)]])


def Gamma_A33(q):
    q0, q1, q2, q3 = q
    return np.array([2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)])


def GammaF_A34(q, F):
    q0, q1, q2, q3 = q
    F1, F2, F3 = F
    return np.array([(1 - 2 * (q2**2 + q3**2)) * F1 + 2 * (q1 * q2 + q0 * q3) * F2 + 2 * (q1 * q3 - q0 * q2) * F3,
                     2 * (q1 * q2 - q0 * q3) * F1 + (1 - 2 * (q1**2 + q3**2)) * F2 + 2 * (q2 * q3 + q0 * q1) * F3,
                     2 * (q1 * q3 + q0 * q2) * F1 + 2 * (q2 * q3 - q0 * q1) * F2 + (1 - 2 * (q1**2 + q2**2)) * F3])


def Q_A41(q):
    q0, q1, q2, q3 = q
    return np.array([[-q1, -q2, -q3], [q0, -q3, q2], [q3, q0, -q1], [-q2, q1, q0]])


def Qt_A42(q):
    q0, q1, q2, q3 = q
    return np.array([[2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
                     [-(1 - 2 * (q2**2 + q3**2)), -2 * (q1 * q2 - q0 * q3), -2 * (q1 * q3 + q0 * q2)]])


def dQW_dq_A62(W):
    W1, W2, W3 = W
    return np.array([[0, -W1, -W2, -W3], [W1, 0, W3, -W2], [W2, -W3, 0, W1], [W3, W2, -W1, 0]], float)


def dQtW_dq_A63(q, W):
    q0, q1, q2, q3 = q
    W1, W2, W3 = W
    return 2 * np.array([[q3 * W1 - q1 * W3, q2 * W1 - 2 * q1 * W2 - q0 * W3, q1 * W1 + q3 * W3,
                          q0 * W1 - 2 * q3 * W2 + q2 * W3],
                         [q3 * W2 - q2 * W3, -q2 * W2 - q3 * W3, 2 * q2 * W1 - q1 * W2 - q0 * W3,
                          2 * q3 * W1 + q0 * W2 - q1 * W3]])


def dGamma_dq_A70(q):
    q0, q1, q2, q3 = q
    return 2 * np.array([[-q2, q3, -q0, q1], [q1, q0, q3, q2], [0, -2 * q1, -2 * q2, 0]])


def dGammaF_dq_A71(q, F):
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
        self.A = sum(self.m[i] * _hat(self.s[i]) @ _hat(self.s[i]) for i in range(self.n + 1)) - np.diag(p.d)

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
    I = np.diag(s.p.d)
    b = _cross(s.W, I @ s.W) + s.p.r * _cross(s.GammaF, s.Gamma)
    for i in range(s.n + 1):
        b = b + s.m[i] * _cross(s.s[i], s.p.g * s.Gamma + s.w(i))
    return np.linalg.solve(s.A, b)


def H_A38(s: BallState):
    lt, ltd, lq, lW, lz = s.lam_parts
    Qt, Q = Qt_A42(s.q), Q_A41(s.q)
    V = sum(paths.obstacle_potential(s.z, ob.center, ob.radius, ob.height, kind=ob.kind, eps=ob.eps)
            for ob in s.obstacles)
    return (s.alpha / 2 * np.sum((s.z - s.z_d) ** 2) + s.beta * s.p.r**2 / 2 * np.sum((Qt @ s.W) ** 2)
            + np.sum(s.gamma / 2 * s.u**2) + V + s.delta + lt @ s.thetad + ltd @ s.u + 0.5 * lq @ (Q @ s.W)
            + lW @ kappa_A32(s) + s.p.r * lz @ (Qt @ s.W))


def _sym(M):
    return 0.5 * (M + M.T)


def kappa_theta_A64(s: BallState, j: int, printed: bool = False):
    """(A.64), second form, for mass j = 1..n; ``printed`` uses the extracted theta_j'^2 zeta_j''' in the first brace."""
    Z, kap = s.Z, kappa_A32(s)
    first_dd = Z[3][j] if printed else Z[2][j]
    brace1 = (s.p.g * s.Gamma + _cross(s.W, _cross(s.W, Z[0][j]) + 2 * s.td[j] * Z[1][j])
              + s.td[j] ** 2 * first_dd + s.tdd[j] * Z[1][j])
    brace2 = (_cross(s.W, _cross(s.W, Z[1][j]) + 2 * s.td[j] * Z[2][j]) + s.td[j] ** 2 * Z[3][j]
              + s.tdd[j] * Z[2][j])
    inner = _cross(Z[1][j], brace1) + _cross(s.s[j], brace2) - 2 * _sym(_hat(s.s[j]) @ _hat(Z[1][j])) @ kap
    return np.linalg.solve(s.A, s.m[j] * inner)


def H_theta_A45(s: BallState):
    return np.array([kappa_theta_A64(s, j) @ s.lam_parts[3] for j in range(1, s.n + 1)])


def kappa_thetad_A67(s: BallState, j: int):
    Z = s.Z
    return 2 * np.linalg.solve(s.A, s.m[j] * _cross(s.s[j], _cross(s.W, Z[1][j]) + s.td[j] * Z[2][j]))


def H_thetad_A47(s: BallState):
    return s.lam_parts[0] + np.array([kappa_thetad_A67(s, j) @ s.lam_parts[3] for j in range(1, s.n + 1)])


def S_prime_A51(y, eps):
    return -1 / (2 * eps) * (1 - np.tanh(-y / eps) ** 2)


def dV_dz_A50(z, ob):
    d = np.linalg.norm(z - ob.center)
    return -ob.height / (2 * ob.eps) * (1 - np.tanh((ob.radius - d) / ob.eps) ** 2) * (z - ob.center) / d


def S_prime_A56(y):
    return -4 * np.maximum(0.0, -y) ** 3


def dV_dz_A55(z, ob):
    d = np.linalg.norm(z - ob.center)
    return -4 * ob.height * np.maximum(0.0, ob.radius - d) ** 3 * (z - ob.center) / d


def H_z_A52_A57(s: BallState):
    out = s.alpha * (s.z - s.z_d)
    for ob in s.obstacles:
        out = out + (dV_dz_A50(s.z, ob) if ob.kind == "tanh" else dV_dz_A55(s.z, ob))
    return out


def kappa_Omega_A68(s: BallState, j: int):
    I = np.diag(s.p.d)
    e = np.eye(3)[j]
    Z = s.Z
    acc = _cross(e, I @ s.W) + _cross(s.W, I @ e)
    for i in range(s.n + 1):
        acc = acc + s.m[i] * _cross(s.s[i], _cross(e, _cross(s.W, Z[0][i]) + 2 * s.td[i] * Z[1][i])
                                    + _cross(s.W, _cross(e, Z[0][i])))
    return np.linalg.solve(s.A, acc)


def H_Omega_A59(s: BallState):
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
    sym = sum(s.m[i] * _sym(_hat(s.s[i]) @ _hat(Gj)) for i in range(s.n + 1))
    return np.linalg.solve(s.A, _cross(Gj, brace) + r * (_cross(GFj, s.Gamma) - 2 * sym @ kap))


def H_q_A61(s: BallState):
    lt, ltd, lq, lW, lz = s.lam_parts
    Qt, r = Qt_A42(s.q), s.p.r
    kq = np.column_stack([kappa_q_A69(s, j) for j in range(4)])
    return (r * dQtW_dq_A63(s.q, s.W).T @ (s.beta * r * (Qt @ s.W) + lz) + 0.5 * dQW_dq_A62(s.W).T @ lq
            + kq.T @ lW)


#: Row forms (A.44), (A.46), (A.49), (A.54), (A.58), (A.60) are the transposes of the audited column
#: forms; (A.35)-(A.37), (A.48), (A.53) restate (3.45)-(3.47) (checked in tests/test_pr_paths.py);
#: (A.41), (A.42) enter through (A.39), (A.40); (A.66) is a definition.
FORMULAS_BALL = ["A.30", "A.32", "A.33", "A.34", "A.38", "A.39", "A.40", "A.45", "A.47", "A.50", "A.51", "A.52",
                 "A.55", "A.56", "A.57", "A.59", "A.61", "A.62", "A.63", "A.64", "A.65", "A.67", "A.68", "A.69",
                 "A.70", "A.71"]


def audit_ball(p: BallParameters, n_points: int = 10, seed: int = 0, tol: float | None = None) -> list[dict]:
    """Every transcribed formula of A.2 against its reference (see the table in the book's chapter);
    status "agrees" below ``tol`` (default :data:`STATUS_RTOL`), otherwise "typo"."""
    from rollingrobots import so3
    from rollingrobots.ball import dynamics
    from rollingrobots.ball.ball_tpbvp import BallProblem, Obstacle

    if p.n != 3:
        raise ValueError(f"the audit uses the generated n = 3 module; got n = {p.n}")
    rng = np.random.default_rng(seed)
    errs: dict[str, list] = {}
    h = 1e-6
    refs: dict[str, str] = {}

    def add(eq, got, ref, how):
        errs.setdefault(eq, []).append(_rel(got, ref))
        refs[eq] = how

    for _ in range(n_points):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        ang = rng.uniform(0, np.pi)
        q = np.r_[np.cos(ang / 2), np.sin(ang / 2) * axis]
        Lam_ref = so3.expm_so3(ang * axis)                    # Rodrigues: independent of any quaternion code
        z = rng.uniform(0.2, 1.0, 2)
        obst_t = (Obstacle(tuple(z + rng.uniform(-0.2, 0.2, 2)), 0.3, 1.5, "tanh", 0.2),)
        obst_r = (Obstacle(tuple(z + rng.uniform(-0.15, 0.15, 2)), 0.35, 2.0, "relu4"),)
        gamma = rng.uniform(0.5, 2.0, 3)
        kw = dict(alpha=rng.uniform(0.5, 2), beta=rng.uniform(0, 1), delta=0.1, Fe=rng.normal(size=3) * 0.3)
        y = np.r_[rng.uniform(0, 2 * np.pi, 3), rng.normal(size=3), q, rng.normal(size=3), z, rng.normal(size=15)]
        zd = rng.uniform(0, 1, 2)
        rows = {}
        for obst in (obst_t, obst_r):
            prob = BallProblem(p, gamma=tuple(gamma), obstacles=obst, **kw)
            u = prob.control(y[:, None], zd)[:, 0]
            lamdot = prob.rhs(y[:, None], zd)[15:, 0]
            s = BallState(p, y[:3], y[3:6], y[6:10], y[10:13], y[13:15], u, y[15:], gamma=gamma, z_d=zd,
                          obstacles=obst, **kw)
            if obst is obst_t:
                add("A.52", H_z_A52_A57(s), -lamdot[13:15], "generated -lambda' (tanh obstacle)")
            else:
                add("A.57", H_z_A52_A57(s), -lamdot[13:15], "generated -lambda' (ReLU^4 obstacle)")
        # the remaining rows with the tanh obstacle
        prob = BallProblem(p, gamma=tuple(gamma), obstacles=obst_t, **kw)
        u = prob.control(y[:, None], zd)[:, 0]
        lamdot = prob.rhs(y[:, None], zd)[15:, 0]
        s = BallState(p, y[:3], y[3:6], y[6:10], y[10:13], y[13:15], u, y[15:], gamma=gamma, z_d=zd,
                      obstacles=obst_t, **kw)
        add("A.30", Lambda_A30(q), Lam_ref, "Rodrigues' formula for the same rotation")
        add("A.33", Gamma_A33(q), Lam_ref.T @ [0, 0, 1], "Rodrigues' rotation, transposed, applied to e3")
        add("A.34", GammaF_A34(q, s.Fe), Lam_ref.T @ s.Fe, "Rodrigues' rotation, transposed, applied to F_e")
        add("A.39", 0.5 * Q_A41(q) @ s.W, 0.5 * so3.quat_multiply(q, np.r_[0.0, s.W]), "quaternion product q Omega# / 2")
        add("A.40", p.r * Qt_A42(q) @ s.W, np.cross(Lam_ref @ s.W, [0, 0, p.r])[:2], "(Lambda Omega x r e3)_12")
        Wd_ref = dynamics.omega_dot(p, Lam_ref[2], s.W, s.theta, s.thetad, s.u, Fe_body=Lam_ref.T @ s.Fe)
        add("A.32", kappa_A32(s), Wd_ref, "the hand-written (2.3) (dynamics.omega_dot)")
        add("A.38", H_A38(s), prob.regular_hamiltonian(y[:, None], zd)[0], "generated H at u = pi")
        add("A.45", H_theta_A45(s), -lamdot[:3], "generated -lambda'")
        add("A.47", H_thetad_A47(s), -lamdot[3:6], "generated -lambda'")
        add("A.59", H_Omega_A59(s), -lamdot[10:13], "generated -lambda'")
        add("A.61", H_q_A61(s), -lamdot[6:10], "generated -lambda' (kappa_q of the reconstructed A.69)")
        ob = obst_t[0]
        yy = np.linalg.norm(s.z - ob.center) - ob.radius
        add("A.51", S_prime_A51(yy, ob.eps), (paths.sigmoid(yy + h, ob.eps) - paths.sigmoid(yy - h, ob.eps)) / (2 * h),
            "central differences of S (3.46)")
        add("A.50", dV_dz_A50(s.z, ob), [(paths.obstacle_potential(s.z + h * e, ob.center, ob.radius, ob.height,
                                                                   eps=ob.eps)
                                          - paths.obstacle_potential(s.z - h * e, ob.center, ob.radius, ob.height,
                                                                     eps=ob.eps)) / (2 * h) for e in np.eye(2)],
            "central differences of V_j (3.45)")
        ob = obst_r[0]
        yy = -0.1
        add("A.56", S_prime_A56(yy), (np.maximum(0, -(yy + h)) ** 4 - np.maximum(0, -(yy - h)) ** 4) / (2 * h),
            "central differences of S (3.47)")
        zin = np.asarray(ob.center) + 0.2 * np.array([np.cos(ang), np.sin(ang)])
        add("A.55", dV_dz_A55(zin, ob), [(paths.obstacle_potential(zin + h * e, ob.center, ob.radius, ob.height,
                                                                   kind="relu4")
                                          - paths.obstacle_potential(zin - h * e, ob.center, ob.radius, ob.height,
                                                                     kind="relu4")) / (2 * h) for e in np.eye(2)],
            "central differences of V_j (3.45) with (3.47)")
        add("A.62", dQW_dq_A62(s.W), np.column_stack([(Q_A41(q + h * e) @ s.W - Q_A41(q - h * e) @ s.W) / (2 * h)
                                                      for e in np.eye(4)]), "central differences of Q Omega (A.39)")
        add("A.63", dQtW_dq_A63(q, s.W), np.column_stack([(Qt_A42(q + h * e) @ s.W - Qt_A42(q - h * e) @ s.W) / (2 * h)
                                                          for e in np.eye(4)]),
            "central differences of Q~ Omega (A.40)")
        a_, b_ = rng.normal(size=3), rng.normal(size=3)
        add("A.65", _hat(a_) @ _hat(b_), (_hat(b_) @ _hat(a_)).T, "the identity at random vectors")
        add("A.70", dGamma_dq_A70(q), np.column_stack([(Gamma_A33(q + h * e) - Gamma_A33(q - h * e)) / (2 * h)
                                                       for e in np.eye(4)]), "central differences of (A.33)")
        add("A.71", dGammaF_dq_A71(q, s.Fe), np.column_stack([(GammaF_A34(q + h * e, s.Fe) - GammaF_A34(q - h * e, s.Fe))
                                                              / (2 * h) for e in np.eye(4)]),
            "central differences of (A.34)")

        # kappa derivatives against central differences of the hand-written (2.3)
        def kappa_ref(st):
            Lq = Lambda_A30(st.q)                  # the paper's polynomial extension off the unit sphere
            return dynamics.omega_dot(p, Lq[2], st.W, st.theta, st.thetad, st.u, Fe_body=Lq.T @ st.Fe)

        def cd(which, k):
            v = getattr(s, which).copy()
            v[k] += h
            plus = kappa_ref(s.moved(**{which: v}))
            v[k] -= 2 * h
            return (plus - kappa_ref(s.moved(**{which: v}))) / (2 * h)

        add("A.64", np.column_stack([kappa_theta_A64(s, j, printed=True) for j in range(1, 4)]),
            np.column_stack([cd("theta", j) for j in range(3)]), "central differences of (2.3)")
        add("A.64 (read)", np.column_stack([kappa_theta_A64(s, j) for j in range(1, 4)]),
            np.column_stack([cd("theta", j) for j in range(3)]), "central differences of (2.3)")
        add("A.67", np.column_stack([kappa_thetad_A67(s, j) for j in range(1, 4)]),
            np.column_stack([cd("thetad", j) for j in range(3)]), "central differences of (2.3)")
        add("A.68", np.column_stack([kappa_Omega_A68(s, j) for j in range(3)]),
            np.column_stack([cd("W", j) for j in range(3)]), "central differences of (2.3)")
        add("A.69", np.column_stack([kappa_q_A69(s, j) for j in range(4)]),
            np.column_stack([cd("q", j) for j in range(4)]),
            "central differences of (2.3); formula reconstructed from its last line")
    order = FORMULAS_BALL[:FORMULAS_BALL.index("A.64") + 1] + ["A.64 (read)"] + FORMULAS_BALL[FORMULAS_BALL.index("A.64") + 1:]
    return [{"eq": eq, "max_rel_error": max(errs[eq]), "status": status(max(errs[eq]), tol),
             "reference": refs[eq]} for eq in order]


# --- Display: the printed formulas (as extracted) and the derived ones, side by side ------------

#: The derived form of the formulas the audit finds wrong as extracted (errata-pr-a15, errata-pr-a64),
#: written out by hand from their parents ((A.8) and (3.36)); each list is one display line.
DERIVED_LATEX = {
    "A.15 (read against A.8)": [
        r"\frac{\partial K_i}{\partial\theta_i} = (g + r\dot\phi^2)(\zeta'_{i,3}\sin\phi - \zeta'_{i,1}\cos\phi)"
        r" + \zeta'_{i,3}(-2\dot\phi\dot\theta_i\zeta'_{i,3} + \dot\theta_i^2\zeta''_{i,1} + \ddot\theta_i\zeta'_{i,1})",
        r"+ (r\cos\phi + \zeta_{i,3})(-2\dot\phi\dot\theta_i\zeta''_{i,3} + \dot\theta_i^2\zeta'''_{i,1}"
        r" + \ddot\theta_i\zeta''_{i,1})",
        r"- \zeta'_{i,1}(2\dot\phi\dot\theta_i\zeta'_{i,1} + \dot\theta_i^2\zeta''_{i,3} + \ddot\theta_i\zeta'_{i,3})",
        r"- (r\sin\phi + \zeta_{i,1})(2\dot\phi\dot\theta_i\zeta''_{i,1} + \dot\theta_i^2\zeta'''_{i,3}"
        r" + \ddot\theta_i\zeta''_{i,3})",
    ],
    "A.64 (read)": [
        r"\frac{\partial\boldsymbol\kappa}{\partial\theta_j} = \Big[\sum_{i=0}^n m_i\hat{\mathbf s}_i^2"
        r" - \mathbb I\Big]^{-1} m_j\Big[\boldsymbol\zeta_j'\times\{g\boldsymbol\Gamma"
        r" + \boldsymbol\Omega\times(\boldsymbol\Omega\times\boldsymbol\zeta_j + 2\dot\theta_j\boldsymbol\zeta_j')"
        r" + \dot\theta_j^2\boldsymbol\zeta_j'' + \ddot\theta_j\boldsymbol\zeta_j'\}",
        r"+ \mathbf s_j\times\{\boldsymbol\Omega\times(\boldsymbol\Omega\times\boldsymbol\zeta_j'"
        r" + 2\dot\theta_j\boldsymbol\zeta_j'') + \dot\theta_j^2\boldsymbol\zeta_j'''"
        r" + \ddot\theta_j\boldsymbol\zeta_j''\} - 2\,\mathbf{Sym}(\hat{\mathbf s}_j\hat{\boldsymbol\zeta}_j')"
        r"\boldsymbol\kappa\Big]",
    ],
}


def _break_latex(line: str, width: int = 60) -> list[str]:
    """Split a long LaTeX line at top-level + and - signs (outside braces, environments and \\left...\\right),
    so that each piece is at most about ``width`` characters of source."""
    pieces, depth, start, k = [], 0, 0, 0
    while k < len(line):
        if line.startswith(r"\left", k) and not line.startswith(r"\leftarrow", k):
            depth += 1
            k += 5
            continue
        if line.startswith(r"\right", k) and not line.startswith(r"\rightarrow", k):
            depth -= 1
            k += 6
            continue
        if line.startswith(r"\begin{", k) or line.startswith(r"\end{", k):
            depth += 1 if line[k + 1] == "b" else -1          # no break inside a matrix
        ch = line[k]
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch in "+-" and depth == 0 and k - start > width and line[k - 1] == " ":
            pieces.append(line[start:k].rstrip())
            start = k
        k += 1
    pieces.append(line[start:].strip())
    return [p for p in pieces if p]


def _balanced_rows(block: str) -> str:
    """The extraction sometimes breaks a line (``\\\\``) between a ``\\left`` and its ``\\right``,
    which MathJax cannot typeset; there the sized delimiters are replaced by plain ones."""
    import re

    rows = block.split(r"\\")
    if all(len(re.findall(r"\\left(?![a-z])", r)) == len(re.findall(r"\\right(?![a-z])", r)) for r in rows):
        return block
    block = block.replace(r"\left.", "").replace(r"\right.", "")
    return re.sub(r"\\(left|right)(?![a-z])", "", block)


def _top_level_cuts(row):
    """Top-level break candidates of one row: positions before a relation (=, \\equiv) or a binary
    + / - sign, outside braces, environments and \\left...\\right groups; and the \\left groups at top level."""
    cands, groups, depth, k, stack = [], [], 0, 0, []
    prev = ""
    while k < len(row):
        if re.match(r"\\left(?![a-z])", row[k:]):
            if depth == 0:
                stack.append(k)
            depth += 1; k += 5; continue
        if re.match(r"\\right(?![a-z])", row[k:]):
            depth -= 1; k += 6
            md = re.match(r"\s*(\\\}|\\[a-z]+|\\\||.)", row[k:])
            k += len(md.group(0)) if md else 0
            if depth == 0 and stack:
                groups.append((stack.pop(), k))
            continue
        m = re.match(r"\\(begin|end)\{[^}]*\}", row[k:])
        if m:
            depth += 1 if m.group(1) == "begin" else -1; k += len(m.group(0)); continue
        if row.startswith(r"\equiv", k) and depth == 0:
            cands.append(k); k += 6; prev = "="; continue
        m = re.match(r"\\[A-Za-z]+", row[k:])
        if m:
            k += len(m.group(0)); prev = "a"; continue
        ch = row[k]
        if ch == "\\" and k + 1 < len(row):
            k += 2; prev = "a"; continue
        if ch in "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif depth == 0 and ch == "=":
            cands.append(k)
        elif depth == 0 and ch in "+-" and prev not in ("", "=", "(", "[", "&", "{", "op"):
            cands.append(k)
        if not ch.isspace():
            prev = "op" if ch in "+-=" else ("(" if ch in "([" else ("&" if ch == "&" else "a"))
        k += 1
    return cands, groups


def _break_row(row, width):
    """A row of LaTeX as lines of at most ``width`` (visible_len), broken before top-level relations
    and binary signs; a \\left...\\right group wider than a line is opened so its inside can break."""
    from rollingrobots.bookutils import visible_len

    for _ in range(8):
        cands, groups = _top_level_cuts(row)
        cuts = [0] + cands + [len(row)]
        segs = [row[a:b] for a, b in zip(cuts, cuts[1:])]
        wide = [s for s in segs if _vlen(s) > width]
        if not wide or not groups:
            break
        # open the widest top-level \left group lying in a too-wide segment
        best = max(groups, key=lambda g: visible_len(row[g[0]:g[1]]))
        if visible_len(row[best[0]:best[1]]) <= width * 0.6:
            break
        s, e = best
        row = row[:s] + _opened(row[s:e]) + row[e:]
    cands, _ = _top_level_cuts(row)
    cuts = [0] + cands + [len(row)]
    segs = [row[a:b].strip() for a, b in zip(cuts, cuts[1:])]
    lines, cur = [], ""
    for sgm in segs:
        if not sgm:
            continue
        if cur and _vlen(cur + " " + sgm) > width:
            lines.append(cur); cur = sgm
        else:
            cur = (cur + " " + sgm).strip()
    if cur:
        lines.append(cur)
    for _ in range(4):          # a line still too wide because of a matrix
        new = [piece for ln in lines
               for piece in (_wide_matrix_lines(ln, width) if _vlen(ln) > width else [ln])]
        if new == lines:
            break
        lines = new
    return lines


def _split_top(tex: str, sep: str) -> list[str]:
    """``tex`` split at ``sep`` (``\\\\`` or ``&``) outside braces and environments."""
    parts, depth, start, k = [], 0, 0, 0
    while k < len(tex):
        m = re.match(r"\\(begin|end)\{[^}]*\}", tex[k:])
        if m:
            depth += 1 if m.group(1) == "begin" else -1
            k += len(m.group(0))
            continue
        if depth == 0 and tex.startswith(sep, k):
            parts.append(tex[start:k])
            k += len(sep)
            start = k
            continue
        if tex[k] == "\\":
            k += 2
            continue
        depth += {"{": 1, "}": -1}.get(tex[k], 0)
        k += 1
    parts.append(tex[start:])
    return parts


def _matrices(tex: str) -> list[tuple[int, int, str, str]]:
    """The outermost matrix environments of ``tex``: (start, end, name, body)."""
    out, k = [], 0
    while True:
        m = re.compile(r"\\begin\{([bpvB]?matrix)\}").search(tex, k)
        if not m:
            return out
        depth, j = 0, m.start()
        while j < len(tex):
            mm = re.match(r"\\(begin|end)\{[^}]*\}", tex[j:])
            if mm:
                depth += 1 if mm.group(1) == "begin" else -1
                j += len(mm.group(0))
                if depth == 0:
                    break
                continue
            j += 1
        body = tex[m.end():j - len(rf"\end{{{m.group(1)}}}")]
        out.append((m.start(), j, m.group(1), body))
        k = j


def _vlen(tex: str) -> float:
    """``bookutils.visible_len`` with a matrix as wide as its widest row of cells."""
    from rollingrobots.bookutils import visible_len

    mats = _matrices(tex)
    if not mats:
        return visible_len(tex)
    n, k = 0.0, 0
    for s, e, _, body in mats:
        n += visible_len(tex[k:s])
        rows = [_split_top(r, "&") for r in _split_top(body, "\\\\") if r.strip()]
        ncol = max(len(r) for r in rows)
        n += sum(max(_vlen(r[c]) if c < len(r) else 0 for r in rows) + 2 for c in range(ncol)) + 1
        k = e
    return n + visible_len(tex[k:])


_DELIMS = {"bmatrix": ("[", "]"), "pmatrix": ("(", ")"), "vmatrix": ("|", "|"),
           "Bmatrix": (r"\{", r"\}"), "matrix": (".", ".")}


def _wide_matrix_lines(line: str, width: float) -> list[str]:
    """A line whose widest part is a matrix: the matrix's long cells broken into aligned rows and,
    if it is still too wide, its columns spread over several lines (``[ c_1 c_2`` / ``c_3 c_4 ]``)."""
    mats = [m for m in _matrices(line) if m[2] != "matrix"]     # not one already spread
    if not mats:
        return [line]
    s, e, name, body = max(mats, key=lambda m: _vlen(line[m[0]:m[1]]))
    rows = [_split_top(r, "&") for r in _split_top(body, "\\\\") if r.strip()]
    ncol = max(len(r) for r in rows)
    rows = [r + [""] * (ncol - len(r)) for r in rows]
    colw = [max(_vlen(r[c]) for r in rows) + 2 for c in range(ncol)]
    budget = width + 4        # visible_len overestimates a matrix (no operator spacing in cells)
    groups, cur, w = [], [], 0.0
    for c in range(ncol):
        if cur and w + colw[c] > budget:
            groups.append(cur)
            cur, w = [], 0.0
        cur.append(c)
        w += colw[c]
    groups.append(cur)

    def cell(tex, cw):
        if _vlen(tex) <= cw:
            return tex
        pieces = _break_row(tex.strip(), cw)
        # a continuation line's leading sign is binary ({}: MathJax spaces it so, not as a unary +)
        return (r"\begin{aligned}&" + r" \\ &\quad ".join([pieces[0]] + [_binary(p) for p in pieces[1:]])
                + r"\end{aligned}")

    opener, closer = _DELIMS[name]
    out = []
    for g in groups:
        cw = (width - 4) / len(g) - 2
        body_g = r" \\ ".join(" & ".join(cell(r[c], cw) for c in g) for r in rows)
        block = rf"\left{opener}\begin{{matrix}} {body_g} \end{{matrix}}\right{closer}"
        if len(groups) > 1:      # each group of columns on its own line, labelled
            cols = f"{g[0] + 1}" if len(g) == 1 else f"{g[0] + 1}--{g[-1] + 1}"
            label = rf"\text{{columns {cols} of {ncol}}}" if g == groups[0] else \
                rf"\text{{columns {cols}}}"
            block = rf"\overset{{{label}}}{{{block}}}"
        out.append(block)
    head, tail = line[:s], line[e:]
    if len(out) == 1 and _vlen(head + out[0] + tail) > width:
        # a product of wide factors: each factor on its own line, the product sign shown
        def times(t):
            return t if re.match(r"\s*([-+=,.]|\\cdot|\\times|$)", t) else r"\cdot " + t
        parts = ([head] if _vlen(head) > 6 else []) + [out[0] if _vlen(head) > 6 else head + out[0]]
        if _vlen(head) > 6:
            parts[-1] = times(parts[-1])
        if _vlen(tail) > 2:
            parts.append(times(tail))
        else:
            parts[-1] += tail
        return parts
    out[0] = head + out[0]
    out[-1] = out[-1] + tail
    return out


def _opened(group):
    """``\\left X body \\right Y`` -> ``\\Bigl X body \\Bigr Y``."""
    m = re.match(r"\\left\s*(\\\{|\\langle|\\lvert|\\\||\.|.)", group)
    opener = m.group(1)
    mr = re.search(r"\\right\s*(\\\}|\\rangle|\\rvert|\\\||\.|.)$", group)
    closer = mr.group(1)
    body = group[m.end():mr.start()]
    size = "bigg" if (r"\frac" in body or r"\sum" in body) else "Big"
    o = "" if opener == "." else rf"\{size}l{opener} "
    c = "" if closer == "." else rf" \{size}r{closer}"
    return o + body + c


#: The column's width for the printed formulas, in ``bookutils.visible_len`` units (with margin).
_WIDTH = 46


def _binary(line: str) -> str:
    """A line that starts with + or - continues a sum: ``{}`` before the sign keeps its spacing.

    >>> _binary("+ a"), _binary("= b")
    ('{}+ a', '= b')
    """
    return "{}" + line if line.lstrip()[:1] in ("+", "-") else line


def _top_level_amps(row: str) -> list[int]:
    """Positions of the alignment points ``&`` of a row outside braces and environments."""
    out, depth, k = [], 0, 0
    while k < len(row):
        m = re.match(r"\\(begin|end)\{[^}]*\}", row[k:])
        if m:
            depth += 1 if m.group(1) == "begin" else -1
            k += len(m.group(0))
            continue
        if row[k] == "\\":
            k += 2
            continue
        depth += {"{": 1, "}": -1}.get(row[k], 0)
        if row[k] == "&" and depth == 0:
            out.append(k)
        k += 1
    return out


def _rows(block: str) -> list[str]:
    """The rows of one extracted display block: an aligned/split/gathered block split at its
    top-level ``\\\\``, a plain block at its newlines; empty rows dropped."""
    import re

    b = block.strip()
    m = re.fullmatch(r"\\begin\{(split|aligned|gathered|align\*?)\}(.*)\\end\{\1\}[\s,.]*", b, re.S)
    while m:
        b = m.group(2).strip()
        m = re.fullmatch(r"\\begin\{(split|aligned|gathered|align\*?)\}(.*)\\end\{\1\}[\s,.]*", b, re.S)
    rows, depth, start, k = [], 0, 0, 0
    while k < len(b):
        mm = re.match(r"\\(begin|end)\{[^}]*\}", b[k:])
        if mm:
            depth += 1 if mm.group(1) == "begin" else -1
            k += len(mm.group(0))
            continue
        if b.startswith("\\\\", k) and depth == 0:
            rows.append(b[start:k])
            k += 2
            start = k
            continue
        if b[k] == "\\":
            k += 2
            continue
        depth += {"{": 1, "}": -1}.get(b[k], 0)
        k += 1
    rows.append(b[start:])
    out = []
    for r in rows:
        out += [ln.strip() for ln in r.splitlines()] if r"\begin" not in r else [r.strip()]
    return [r for r in out if r.strip()]


def _display(blocks: list[str], tag: str | None = None) -> str:
    """Display blocks as one aligned display, each row broken at top-level relations and signs to
    fit the column (a ``\\left...\\right`` group wider than a line is opened first)."""
    from rollingrobots.bookutils import visible_len

    import re

    rows = [r for b in blocks for r in _rows(b)]
    # the extraction sometimes breaks a line between a \left and its \right, which MathJax cannot
    # typeset: then the sized delimiters become plain ones (as _balanced_rows does)
    if any(len(re.findall(r"\\left(?![a-z])", r)) != len(re.findall(r"\\right(?![a-z])", r))
           for r in rows):
        rows = [re.sub(r"\\(left|right)(?![a-z])", "",
                       r.replace(r"\left.", "").replace(r"\right.", "")) for r in rows]
    lines, split = [], []
    for row in rows:
        amps = _top_level_amps(row)
        lhs, rhs = (row[:amps[0]], row[amps[0] + 1:]) if amps else ("", row)
        split.append((lhs, "".join(c if k + len(lhs) + 1 not in amps else " "
                                   for k, c in enumerate(rhs))))
    # every row starts at the alignment point, right of the widest left-hand side
    indent = max(visible_len(lhs) for lhs, _ in split) + 2
    for lhs, rhs in split:
        head = lhs.strip() + " &" if lhs.strip() else "&"     # "lhs &= ..." keeps its point
        pieces = _break_row(rhs.strip(), _WIDTH - indent)
        lines += [head + pieces[0]] + [r"&\quad " + _binary(p) for p in pieces[1:]]
    body = r"\begin{aligned}" + r" \\ ".join(lines) + r"\end{aligned}"
    return "$$\n" + body + (rf"\tag{{{tag}}}" if tag else "") + "\n$$"


def side_by_side_markdown(rows: list[dict]) -> str:
    """Markdown for the chapter: per audited row its error and status, the printed formula as the
    text extraction gives it (``data/pr_appendix_a_printed.json``) and, where the audit finds it
    wrong, the derived formula (:data:`DERIVED_LATEX`).  The printed display carries the paper's
    number; a formula audited twice (as extracted and as read) is printed once."""
    from rollingrobots.paths import load_json

    printed = load_json("pr_appendix_a_printed.json")
    out, shown = [], set()
    for r in rows:
        eq = r["eq"]
        base = eq.split(" ")[0]
        verdict = "agrees" if r["status"] == "agrees" else "**differs**"
        out.append(f"**({base})**{' ' + eq[len(base):].strip() if eq != base else ''}: "
                   f"max. relative error {r['max_rel_error']:.1e} against {r['reference']}: {verdict}.")
        if base not in shown:
            out.append("\n*Printed (as extracted):*\n")
            out.append(_display(printed[base], tag=base))
            shown.add(base)
        if eq in DERIVED_LATEX:
            out.append("\n*Derived:*\n")
            out.append(_display(DERIVED_LATEX[eq]))
        elif r["status"] == "agrees":
            out.append("\n*Derived:* the printed formula, as transcribed (it agrees with its reference).")
        else:
            out.append("\n*Derived:* see the row read against its neighbours below.")
        out.append("")
    return "\n".join(out)
