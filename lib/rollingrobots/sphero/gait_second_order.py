"""Second-order conditions of the Sphero's full-state extremals: Jacobi fields on SO(3) x R^4 and
the reduced Hessian of the direct transcription.

The problem of :mod:`rollingrobots.sphero.gait_derivation` fixes both ends of the full state
(phi, R, x) in Q = S^1 x S^1 x SO(3) x R^2 (phi(0) = phi(T) = 0, R(0) = I, x(0) = 0, R(T),
x(T) given), so the test is for conjugate times (Bonnard, Caillau & Trelat, ESAIM: COCV 13
(2007); :mod:`rollingrobots.second_order`):

* the state is (R, y) with y = (phi1, phi2, x1, x2), the costate (mu, gamma, p) in R^7, mu the
  right-trivialised costate of R (the chapter's (OG.1)); the variations of R are right-trivialised
  too (R varied as Exp(xi) R, ``trivialisation="right"``, the left perturbation eta of
  :func:`rollingrobots.sphero.gait.flow`), so dx(t)/dp(0) is 7 x 7, in the group's dimension;
* the Jacobian of the canonical system is the generated one (dg/dy and d omega*/dy of
  :mod:`rollingrobots.generated.sphero_gait`, permuted to that order; nothing depends on R, the
  chart's own term hat(omega*) xi is added by :func:`rollingrobots.second_order.jacobi_fields`)
  in :func:`canonical_system`; :func:`jacobi_certificate` integrates the same system compiled,
  :func:`rollingrobots.sphero.conjugate.compiled_system` (the closed form of Example 6.3's
  canonical system on SO(3) x R^4, with mu free; ``tests/test_ohsawa_optimal_gait.py`` checks
  its field and Jacobian against these generated ones);
* the strengthened Legendre condition: the dynamics (9) are linear in u and L = |u|^2/2, so in
  the minimising convention of the module H_uu = I (minus the Hessian -I of Ohsawa's H_c, which
  :func:`rollingrobots.sphero.gait_derivation.maximising_control` checks symbolically): least
  eigenvalue 1.  The costate's sign convention (Ohsawa maximises) moves no zero of det dx/dp(0).

No invented roots.  This is a sub-Riemannian problem (two wheel fields, brackets up to length 5
to span the 7 directions, each bracket a factor of order 1/32): the column-scaled Jacobian's
smallest singular value sigma is tiny, about 1e-12 over half of the fig6 horizon, far below the
module's SIGMA_TOL = 1e-8, which assumes an integration error near 1e-12 of O(1) entries.  So the
sign is trusted against a measured error instead: the fields are integrated twice, at
:data:`RTOL_FINE` and at the module's RTOL, and ``sigma_tol`` is :data:`ERROR_SAFETY` times the
largest 2-norm difference of the two scaled matrices on 200 uniform times.  By Weyl's inequality
sigma of the exact matrix differs from the computed one by at most the error's 2-norm; the
difference of the runs estimates the error of the coarser run, and the finer run, whose sigma is
used, is about RTOL / RTOL_FINE = 45 times more accurate (DOP853's error is proportional to its
tolerance): that ratio is the margin.  :func:`rollingrobots.second_order.find_conjugate_times`
takes it through its column scales: the fields' norms times sigma_tol / SIGMA_TOL, a change of
units that turns "sigma > SIGMA_TOL" into "sigma > sigma_tol" (and the multiplicity threshold,
100 times it, with it).  Below the first
trusted time t_min the Jacobi fields decide nothing; there the certificate is the direct check:

* the reduced Hessian (:mod:`rollingrobots.reduced_hessian`) of the gait's own transcription
  (trapezoidal, attitude as a quaternion, the end condition of
  :func:`rollingrobots.sphero.gait.solve_direct`) at the extremal sampled on two meshes, with
  least-squares multipliers (KKT residual O(h^2), reported).  By the Morse index theorem its
  number of negative eigenvalues, on a fine enough mesh, is the number of conjugate times in
  (0, T), the short arc (0, t_min) included.

``local_minimum`` is True only when both agree on 0: Legendre strict, no conjugate time in
[t_min, T] (T not conjugate), and no negative eigenvalue on either mesh.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from rollingrobots import second_order as so
from rollingrobots import so3
from rollingrobots.generated import sphero_gait as gg
from rollingrobots.reduced_hessian import inertia
from rollingrobots.sphero.model import SpheroParameters

__all__ = ["RTOL_FINE", "ERROR_SAFETY", "MESHES", "MESHES_FAST", "PERM", "canonical_system",
           "jacobi_certificate", "transcription_hessian", "reduced_hessian_index", "certify",
           "GaitCertificate"]

#: DOP853's tolerance of the accurate run of the Jacobi fields: 100 machine epsilons, the
#: smallest SciPy accepts without raising it itself.
RTOL_FINE = 100 * float(np.finfo(float).eps)
#: sigma_tol = ERROR_SAFETY x the measured error: the error of the run at RTOL, which bounds the
#: fine run's by the tolerances' ratio RTOL / RTOL_FINE = 45 (the margin; a factor 10 more would
#: exceed the fig6 extremal's sigma on most of [T/2, T], ~6e-12 against a measured 7e-13).
ERROR_SAFETY = 1.0
#: Meshes of the reduced-Hessian check (intervals; the second halves the step).  The null space of
#: the (8N + 15) x 10(N + 1) constraint Jacobian is a dense SVD: N = 100 keeps it to seconds.  At
#: the fig6 extremal the least eigenvalue over the largest is 0.038, 0.032, 0.029 on 20, 40, 80
#: intervals: converged far from 0 long before these meshes.
MESHES = (50, 100)
MESHES_FAST = (40, 80)
#: the module's order (y, p) = (phi1, phi2, x1, x2, mu1, mu2, mu3, gamma1, gamma2, p1, p2) -> the
#: generated order Y = (phi1, phi2, x1, x2, gamma1, gamma2, mu1, mu2, mu3, p1, p2): w = Y[PERM]
PERM = np.array([0, 1, 2, 3, 6, 7, 8, 4, 5, 9, 10])
_N_ERROR_GRID = 200     # times where the two runs are compared


def _legendre_matrix() -> np.ndarray:
    """H_uu of the minimising convention: the Hessian of L = |u|^2/2 (f is linear in u)."""
    return np.eye(2)


def canonical_system(params: SpheroParameters):
    """(field, jacobian, H_uu) on SO(3) x R^4 for :func:`rollingrobots.second_order.jacobi_fields`.

    field(t, R, y, p) = (omega*, y', p') with y = (phi, x), p = (mu, gamma, p_x); the jacobian is
    d(omega*, y', p')/d(xi, y, p), the xi column zero (nothing depends on R).

    >>> import numpy as np
    >>> from rollingrobots.sphero.model import SpheroParameters
    >>> f, A, H_uu = canonical_system(SpheroParameters.paper())
    >>> y, p = np.zeros(4), np.array([0.1, -0.2, 0.3, 1.0, 0.5, 0.2, -0.1])
    >>> om, dy, dp = f(0.0, np.eye(3), y, p)
    >>> A(0.0, np.eye(3), y, p).shape, H_uu(0.0, np.eye(3), y, p).tolist()
    ((14, 14), [[1.0, 0.0], [0.0, 1.0]])
    """
    pa = params.as_array()
    huu = _legendre_matrix()

    def Y(y, p):
        out = np.empty(11)
        out[PERM] = np.concatenate([y, p])
        return out

    def field(t, R, y, p):
        v = Y(y, p)
        g = gg.gait_rhs(v, pa)
        return gg.gait_angular_velocity(v, pa), g[0:4], g[PERM[4:]]

    def jacobian(t, R, y, p):
        v = Y(y, p)
        A = np.zeros((14, 14))
        A[0:3, 3:] = gg.gait_angular_velocity_jacobian(v, pa)[:, PERM]
        A[3:, 3:] = gg.gait_jacobian(v, pa)[np.ix_(PERM, PERM)]
        return A

    return field, jacobian, lambda t, R, y, p: huu


def _initial(z7):
    """(y0, p0) of the module from the shooting's (gamma0, mu0, p)."""
    z = np.asarray(z7, float)[:7]
    return np.zeros(4), np.concatenate([z[2:5], z[0:2], z[5:7]])


def _scaled_dx(flow, t):
    J = flow.fundamental(t)[:, 7:]
    return J[:7] / np.linalg.norm(J, axis=0)


def jacobi_certificate(params: SpheroParameters, z7, T: float) -> dict:
    """Legendre, conjugate times in [t_min, T] (sigma trusted against the measured error), Morse
    index of the extremal from the costate z7 = (gamma0, mu0, p) on [0, T], fixed ends.

    Returns ``legendre_min_eig``, ``conjugate_times``, ``multiplicities``, ``morse_index`` (the
    count in (0, T)), ``t_min``, ``sigma_tol``, ``error_estimate``, ``sigma_min_at_T``,
    ``sigma_min_trusted`` (least sigma on [t_min, T]), ``scaled_det_sign`` (+1/-1 if constant on
    [t_min, T], else 0), the scanned ``t``, ``sigma_min``, ``scaled_det``, and ``seconds``.
    """
    from rollingrobots.sphero import conjugate

    t0 = time.perf_counter()
    huu = canonical_system(params)[2]
    y0, p0 = _initial(z7)
    # the same canonical system compiled (conjugate.compiled_system: CasADi's exact Jacobian of
    # the closed form; the tests check it against the generated one of canonical_system)
    compiled = conjugate.compiled_system(params)
    runs = [so.jacobi_fields(compiled, y0, p0, T, R0=np.eye(3), trivialisation="right",
                             rtol=rt, atol=rt) for rt in (RTOL_FINE, so.RTOL)]
    fine = runs[0]
    grid = np.linspace(0.0, T, _N_ERROR_GRID + 1)[1:]
    err = max(float(np.linalg.norm(_scaled_dx(fine, t) - _scaled_dx(runs[1], t), 2)) for t in grid)
    sigma_tol = ERROR_SAFETY * err
    unit = sigma_tol / so.SIGMA_TOL

    def pair_M(t):
        return fine.fundamental(t)[:7, 7:]

    def scale(t):
        return unit * np.linalg.norm(fine.fundamental(t)[:, 7:], axis=0)

    search = so.find_conjugate_times(pair_M, T, scale=scale, extra_times=fine.steps)
    lam, _ = so.legendre(lambda t: huu(t, *fine.state(t)),
                         np.unique(np.concatenate([fine.steps, np.linspace(0.0, T, 200)])))
    interior = [(t, m) for t, m in zip(search.times, search.multiplicities)
                if t < T * (1.0 - so.END_RTOL)]
    sigma = np.asarray(search.sigma_min) * unit          # back to the fields' own units
    signs = np.unique(np.sign(search.scaled_det))
    return {"legendre_min_eig": float(lam), "conjugate_times": [float(t) for t in search.times],
            "multiplicities": [int(m) for m in search.multiplicities],
            "morse_index": int(sum(m for _, m in interior)), "t_min": float(search.t_min),
            "sigma_tol": float(sigma_tol), "error_estimate": float(err),
            "sigma_min_at_T": float(sigma[-1]), "sigma_min_trusted": float(np.min(sigma)),
            "scaled_det_sign": int(signs[0]) if signs.size == 1 else 0,
            "t": np.asarray(search.t), "sigma_min": sigma, "scaled_det": np.asarray(search.scaled_det),
            "seconds": time.perf_counter() - t0}


# --- the direct check: the gait's transcription, its Hessian and constraint Jacobian -----------

def transcription_hessian(params: SpheroParameters, R_target, x_target, t, X, U, *, phi_T=(0.0, 0.0)):
    """Reduced Hessian of the transcription of :func:`rollingrobots.sphero.gait.solve_direct` at
    nodes (X (N+1, 8) = (phi, q, x), U (N+1, 2)), with least-squares multipliers.

    The same NLP as ``solve_direct``: the trapezoidal defects and cost of
    :func:`rollingrobots.direct.solve_trapezoidal` on the model of ``gait._casadi_model``, the
    boundary phi(0) = 0, q(0) = (1, 0, 0, 0), x(0) = 0, phi(T) = phi_T, x(T) = x_target and the
    vector part of conj(q_target) q(T) = 0 (written again here: ``solve_direct`` does not expose
    its NLP); variables node by node, X then U.  One SVD of J_g gives both its null space Z and
    the multipliers lambda = -U_r S_r^-1 V_r^T grad J; H_L = Hessian of J + lambda . g (CasADi).
    Returns ``reduced`` = Z^T H_L Z, ``kkt_residual`` (max |grad J + J_g^T lambda|) and
    ``constraint_residual`` (max |g|).
    """
    import casadi as ca

    from rollingrobots.sphero import gait

    R_target, x_target, _, phi_T = gait.validate_target(R_target, x_target, float(t[-1]), phi_T)
    t = np.asarray(t, float)
    N1 = t.size
    Xs_, Uc_, f = gait._casadi_model(params)
    F = ca.Function("f", [Xs_, Uc_], [f])
    Lf = ca.Function("L", [Xs_, Uc_], [0.5 * ca.sumsqr(Uc_)])
    Xv, Uv = ca.SX.sym("X", 8, N1), ca.SX.sym("U", 2, N1)
    h = np.diff(t)
    g, J = [], 0
    for k in range(N1 - 1):
        fk, fk1 = F(Xv[:, k], Uv[:, k]), F(Xv[:, k + 1], Uv[:, k + 1])
        g.append(Xv[:, k + 1] - Xv[:, k] - 0.5 * h[k] * (fk + fk1))
        J += 0.5 * h[k] * (Lf(Xv[:, k], Uv[:, k]) + Lf(Xv[:, k + 1], Uv[:, k + 1]))
    xa, xb = Xv[:, 0], Xv[:, -1]
    q_t = so3.rot_to_quat(R_target)
    a0, av = q_t[0], ca.DM(q_t[1:])
    g += [xa[0:2], xa[2] - 1.0, xa[3:6], xa[6:8], xb[0:2] - ca.DM(phi_T), xb[6:8] - ca.DM(x_target),
          a0 * xb[3:6] - xb[2] * av - ca.cross(av, xb[3:6])]
    g = ca.vertcat(*g)
    w = ca.vertcat(ca.reshape(Xv, -1, 1), ca.reshape(Uv, -1, 1))
    lam = ca.SX.sym("lam", g.numel())
    first = ca.Function("first", [w], [ca.gradient(J, w), ca.jacobian(g, w), g])
    second = ca.Function("second", [w, lam], [ca.hessian(J + ca.dot(lam, g), w)[0]])
    w0 = np.concatenate([np.asarray(X, float).ravel(), np.asarray(U, float).ravel()])
    grad, Jg, gv = (np.array(a) for a in first(w0))
    grad = grad.ravel()
    Us, sv, Vt = np.linalg.svd(Jg)
    rank = int(np.sum(sv > max(Jg.shape) * np.finfo(float).eps * sv[0]))
    mult = -Us[:, :rank] @ ((Vt[:rank] @ grad) / sv[:rank])
    HL = np.array(second(w0, mult))
    Z = Vt[rank:].T
    return {"reduced": Z.T @ (0.5 * (HL + HL.T)) @ Z,
            "kkt_residual": float(np.max(np.abs(grad + Jg.T @ mult))),
            "constraint_residual": float(np.max(np.abs(gv)))}


def _nodes(params, sol, N):
    """The extremal of a shooting solution sampled on N + 1 uniform nodes: t, X (phi, q, x), U."""
    from rollingrobots.sphero import gait

    ex = gait.extremal_path(params, sol, n_points=N + 1)
    q = np.array([so3.rot_to_quat(R) for R in ex["R"]])
    for k in range(1, len(q)):          # the continuous branch of the double cover, q(0) = 1
        if q[k] @ q[k - 1] < 0:
            q[k] = -q[k]
    return ex["t"], np.concatenate([ex["phi"], q, ex["x"]], axis=1), ex["u"]


def reduced_hessian_index(params, sol, meshes) -> dict:
    """Inertia of the reduced Hessian of the gait's transcription at the extremal ``sol`` (a
    :func:`rollingrobots.sphero.gait.solve_indirect` result) on each mesh; each mesh's N must
    divide the last (one sampling of the extremal serves all)."""
    meshes = [int(N) for N in meshes]
    if any(N < 2 or meshes[-1] % N for N in meshes):
        raise ValueError(f"meshes = {meshes!r} is out of range (valid: N >= 2 dividing the last)")
    t_all, X_all, U_all = _nodes(params, sol, meshes[-1])
    out = {"meshes": meshes, "negative": [], "zero": [], "kkt_residual": [],
           "constraint_residual": [], "least_eigenvalue_ratio": []}
    for N in meshes:
        k = meshes[-1] // N
        d = transcription_hessian(params, sol["R_target"], sol["x_target"], t_all[::k], X_all[::k],
                                  U_all[::k], phi_T=sol["phi_T"])
        red = d["reduced"]
        neg, zero, _ = inertia(red, np.zeros((0, red.shape[0])))
        lam = np.linalg.eigvalsh(red)
        out["negative"].append(int(neg))
        out["zero"].append(int(zero))
        out["kkt_residual"].append(d["kkt_residual"])
        out["constraint_residual"].append(d["constraint_residual"])
        out["least_eigenvalue_ratio"].append(float(lam[0] / np.max(np.abs(lam))))
    return out


@dataclass
class GaitCertificate:
    """The certificate of one extremal: the interface's dict and the details behind it."""
    second_order: dict
    jacobi: dict
    direct: dict

    def checks(self) -> dict:
        """JSON-ready details (no arrays)."""
        j = {k: v for k, v in self.jacobi.items() if not isinstance(v, np.ndarray)}
        return {"jacobi": j, "reduced_hessian": self.direct}


def certify(params: SpheroParameters, sol: dict, *, fast: bool = False) -> GaitCertificate:
    """Both checks for a shooting solution ``sol`` (with ``z``, ``T``, ``R_target``, ``x_target``)."""
    jac = jacobi_certificate(params, sol["z"][:7], sol["T"])
    t0 = time.perf_counter()
    direct = reduced_hessian_index(params, sol, MESHES_FAST if fast else MESHES)
    direct["seconds"] = time.perf_counter() - t0
    strict = jac["legendre_min_eig"] > so.LEGENDRE_RTOL * float(np.max(np.abs(_legendre_matrix())))
    local_min = bool(strict and not jac["conjugate_times"] and all(n == 0 for n in direct["negative"]))
    result = so.SecondOrder(
        method=(f"{so.METHOD}; Jacobian: generated (sphero_gait), right-trivialised on SO(3); "
                f"fixed end; sign trusted from t = {jac['t_min']:.4g} (sigma above "
                f"{ERROR_SAFETY:g} x the measured integration error); reduced Hessian of the "
                f"trapezoidal transcription on {direct['meshes'][0]} and {direct['meshes'][1]} intervals"),
        legendre_min_eig=jac["legendre_min_eig"], conjugate_times=tuple(jac["conjugate_times"]),
        morse_index=jac["morse_index"], local_minimum=local_min,
        reduced_hessian_negative_eigenvalues=direct["negative"][-1])
    return GaitCertificate(second_order=result.as_dict(), jacobi=jac, direct=direct)
