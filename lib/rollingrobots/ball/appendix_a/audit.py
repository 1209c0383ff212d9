"""The audit of Putkaradze & Rogers' Appendix A: each hand-transcribed formula against an
independent reference at random states (``reproduce pr-appendixA``).

:func:`audit_disk` (A.1, the disk's H_x, :mod:`~rollingrobots.ball.appendix_a.disk`) compares

- the state formulas (A.5)-(A.9) with the SymPy derivation's kappa (lambdified);
- the derivative formulas (A.14)-(A.16), (A.19), (A.21)-(A.23), (A.25) with central differences of
  the transcribed parent formula (rails re-evaluated at theta +- h);
- the assembled H_x blocks (A.13), (A.18), (A.20), (A.24) with -lambda' of the generated TPBVP
  right-hand side (3.28) at u = pi.

:func:`audit_ball` (A.2, the ball's H_x, :mod:`~rollingrobots.ball.appendix_a.ball`) compares the
rotations with Rodrigues' formula, kappa (A.32) and its derivatives with the hand-written (2.3)
and central differences of it, and the H_x blocks with the generated TPBVP (3.65).  Each row's
reference, as the output names it, is in :mod:`~rollingrobots.ball.appendix_a.table`.
"""

from __future__ import annotations

import numpy as np

from rollingrobots.ball import paths
from rollingrobots.ball.appendix_a.ball import (BallState, GammaF_A34, Gamma_A33, H_A38, H_Omega_A59, H_q_A61,
                                                H_theta_A45, H_thetad_A47, H_z_A52_A57, Lambda_A30, Q_A41, Qt_A42,
                                                S_prime_A51, S_prime_A56, dGammaF_dq_A71, dGamma_dq_A70, dQtW_dq_A63,
                                                dQW_dq_A62, dV_dz_A50, dV_dz_A55, hat, kappa_A32, kappa_Omega_A68,
                                                kappa_q_A69, kappa_theta_A64, kappa_thetad_A67)
from rollingrobots.ball.appendix_a.disk import (D, H_A10, H_phi, H_phid, H_theta, H_thetad, K, K_phi,
                                                K_theta_printed, K_theta_read, N, P, P_phi, P_theta, DiskState,
                                                kappa, kappa_phi, kappa_phid, kappa_theta, kappa_thetad)
from rollingrobots.ball.appendix_a.table import FORMULAS_BALL, REFERENCES_BALL, REFERENCES_DISK
from rollingrobots.ball.parameters import BallParameters

__all__ = ["STATUS_RTOL", "status", "audit_disk", "audit_ball"]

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
    out = []
    for eq, e in errs.items():
        worst = max(e)
        out.append({"eq": eq, "max_rel_error": worst, "status": status(worst, tol),
                    "reference": REFERENCES_DISK[eq]})
    return out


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

    def add(eq, got, ref):
        errs.setdefault(eq, []).append(_rel(got, ref))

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
                add("A.52", H_z_A52_A57(s), -lamdot[13:15])
            else:
                add("A.57", H_z_A52_A57(s), -lamdot[13:15])
        # the remaining rows with the tanh obstacle
        prob = BallProblem(p, gamma=tuple(gamma), obstacles=obst_t, **kw)
        u = prob.control(y[:, None], zd)[:, 0]
        lamdot = prob.rhs(y[:, None], zd)[15:, 0]
        s = BallState(p, y[:3], y[3:6], y[6:10], y[10:13], y[13:15], u, y[15:], gamma=gamma, z_d=zd,
                      obstacles=obst_t, **kw)
        add("A.30", Lambda_A30(q), Lam_ref)
        add("A.33", Gamma_A33(q), Lam_ref.T @ [0, 0, 1])
        add("A.34", GammaF_A34(q, s.Fe), Lam_ref.T @ s.Fe)
        add("A.39", 0.5 * Q_A41(q) @ s.W, 0.5 * so3.quat_multiply(q, np.r_[0.0, s.W]))
        add("A.40", p.r * Qt_A42(q) @ s.W, np.cross(Lam_ref @ s.W, [0, 0, p.r])[:2])
        Wd_ref = dynamics.omega_dot(p, Lam_ref[2], s.W, s.theta, s.thetad, s.u, Fe_body=Lam_ref.T @ s.Fe)
        add("A.32", kappa_A32(s), Wd_ref)
        add("A.38", H_A38(s), prob.regular_hamiltonian(y[:, None], zd)[0])
        add("A.45", H_theta_A45(s), -lamdot[:3])
        add("A.47", H_thetad_A47(s), -lamdot[3:6])
        add("A.59", H_Omega_A59(s), -lamdot[10:13])
        add("A.61", H_q_A61(s), -lamdot[6:10])
        ob = obst_t[0]
        yy = np.linalg.norm(s.z - ob.center) - ob.radius
        add("A.51", S_prime_A51(yy, ob.eps), (paths.sigmoid(yy + h, ob.eps) - paths.sigmoid(yy - h, ob.eps)) / (2 * h))
        add("A.50", dV_dz_A50(s.z, ob), [(paths.obstacle_potential(s.z + h * e, ob.center, ob.radius, ob.height,
                                                                   eps=ob.eps)
                                          - paths.obstacle_potential(s.z - h * e, ob.center, ob.radius, ob.height,
                                                                     eps=ob.eps)) / (2 * h) for e in np.eye(2)])
        ob = obst_r[0]
        yy = -0.1
        add("A.56", S_prime_A56(yy), (np.maximum(0, -(yy + h)) ** 4 - np.maximum(0, -(yy - h)) ** 4) / (2 * h))
        zin = np.asarray(ob.center) + 0.2 * np.array([np.cos(ang), np.sin(ang)])
        add("A.55", dV_dz_A55(zin, ob), [(paths.obstacle_potential(zin + h * e, ob.center, ob.radius, ob.height,
                                                                   kind="relu4")
                                          - paths.obstacle_potential(zin - h * e, ob.center, ob.radius, ob.height,
                                                                     kind="relu4")) / (2 * h) for e in np.eye(2)])
        add("A.62", dQW_dq_A62(s.W), np.column_stack([(Q_A41(q + h * e) @ s.W - Q_A41(q - h * e) @ s.W) / (2 * h)
                                                      for e in np.eye(4)]))
        add("A.63", dQtW_dq_A63(q, s.W), np.column_stack([(Qt_A42(q + h * e) @ s.W - Qt_A42(q - h * e) @ s.W) / (2 * h)
                                                          for e in np.eye(4)]))
        a_, b_ = rng.normal(size=3), rng.normal(size=3)
        add("A.65", hat(a_) @ hat(b_), (hat(b_) @ hat(a_)).T)
        add("A.70", dGamma_dq_A70(q), np.column_stack([(Gamma_A33(q + h * e) - Gamma_A33(q - h * e)) / (2 * h)
                                                       for e in np.eye(4)]))
        add("A.71", dGammaF_dq_A71(q, s.Fe), np.column_stack([(GammaF_A34(q + h * e, s.Fe) - GammaF_A34(q - h * e, s.Fe))
                                                              / (2 * h) for e in np.eye(4)]))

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
            np.column_stack([cd("theta", j) for j in range(3)]))
        add("A.64 (read)", np.column_stack([kappa_theta_A64(s, j) for j in range(1, 4)]),
            np.column_stack([cd("theta", j) for j in range(3)]))
        add("A.67", np.column_stack([kappa_thetad_A67(s, j) for j in range(1, 4)]),
            np.column_stack([cd("thetad", j) for j in range(3)]))
        add("A.68", np.column_stack([kappa_Omega_A68(s, j) for j in range(3)]),
            np.column_stack([cd("W", j) for j in range(3)]))
        add("A.69", np.column_stack([kappa_q_A69(s, j) for j in range(4)]),
            np.column_stack([cd("q", j) for j in range(4)]))
    order = FORMULAS_BALL[:FORMULAS_BALL.index("A.64") + 1] + ["A.64 (read)"] + FORMULAS_BALL[FORMULAS_BALL.index("A.64") + 1:]
    return [{"eq": eq, "max_rel_error": max(errs[eq]), "status": status(max(errs[eq]), tol),
             "reference": REFERENCES_BALL[eq]} for eq in order]
