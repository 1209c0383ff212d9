"""Appendix A.1 of Putkaradze & Rogers, transcribed by hand: the disk's H_x, (A.5)-(A.25).

Each function is one printed formula, written in NumPy from the text (not from the SymPy
derivation), for one mass i or summed over i = 0..n as printed.  The audit
(:func:`audit_disk`) compares each with an independent reference:

- the state formulas (A.5)-(A.9) with the SymPy derivation's kappa (lambdified);
- the derivative formulas (A.14)-(A.16), (A.19), (A.21)-(A.23), (A.25) with central differences of
  the transcribed parent formula (rails re-evaluated at theta +- h);
- the assembled H_x blocks (A.13), (A.18), (A.20), (A.24) with -lambda' of the generated TPBVP
  right-hand side (3.28) at u = pi.

Rails are circles (:class:`CircularRail`); ``Z[k]`` below is d^k zeta / d theta^k, shape (n + 1, 3)
including the static mass m_0 (whose derivatives vanish).

Reading the extraction: in (A.15) the text's primes are garbled (for instance zeta''''_{i,3}, and
the same order of derivative on all three terms of a bracket); ``K_theta_printed`` transcribes the
characters as they stand, ``K_theta_read`` the formula one obtains by reading each bracket against
its parent (A.8) -- the derivative of (A.8) term by term.  Both are audited.
"""

from __future__ import annotations

import numpy as np

from rollingrobots.ball.parameters import BallParameters

__all__ = ["DiskState", "audit_disk", "FORMULAS"]


class DiskState:
    """A state (theta, theta', phi, phi'), control u = theta'', costate, and the rails at theta."""

    def __init__(self, p: BallParameters, theta, thetad, phi, phid, u, lam=None, *, alpha=0.0, beta=0.0, z_a=0.0,
                 phi_a=0.0, z_d=0.0, Fe1=0.0):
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


#: The audited formulas of Appendix A.1 in the paper's order.
FORMULAS = ["A.5", "A.6", "A.7", "A.8", "A.9", "A.13", "A.14", "A.15", "A.16", "A.18", "A.19", "A.20", "A.21",
            "A.22", "A.23", "A.24", "A.25"]


def _rel(a, b) -> float:
    a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def audit_disk(p: BallParameters, n_points: int = 20, seed: int = 0, tol: float = 1e-6) -> list[dict]:
    """Compare every transcribed formula of A.1 with its reference at random points.

    Returns ``[{"eq", "max_rel_error", "status", "reference"}, ...]``; status "agrees" when the
    largest relative error is below ``tol`` (central differences with h = 1e-6 resolve ~1e-9),
    otherwise "typo".  (A.15) appears twice: as extracted, and as read against (A.8).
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
                      phi_a=prob.phi_a, z_d=z_d, Fe1=prob.Fe1)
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
            "A.13": "generated -lambda'", "A.18": "generated -lambda'", "A.20": "generated -lambda'",
            "A.24": "generated -lambda'"}
    out = []
    for eq, e in errs.items():
        worst = max(e)
        out.append({"eq": eq, "max_rel_error": worst, "status": "agrees" if worst < tol else "typo",
                    "reference": refs.get(eq, "central differences of the transcribed parent formula")})
    return out
