"""Second-order certificate of the ball's obstacle extremals (Putkaradze & Rogers (3.65), Fig. 3.3).

An extremal of the TPBVP (3.65) satisfies Pontryagin's first-order conditions; whether it is a
local minimum of (3.40) is answered here twice, by means that share only the problem
(:mod:`rollingrobots.second_order` for the method, Bonnard, Caillau & Trelat, ESAIM: COCV 13
(2007), BCT07 below):

1. **Indirect (Jacobi fields).**  H_uu = diag(gamma) ((3.61)-(3.62); ``ball_control.derive``
   checks it symbolically), so the strengthened Legendre condition holds with least eigenvalue
   min gamma_i.  The Jacobi fields are the variational equations of (3.65) with the chain-rule
   Jacobian of :meth:`~rollingrobots.ball.ball_tpbvp.BallProblem.jacobian` (generated pieces, no
   finite differences), integrated from the fixed initial state (3.37) along the BVP solution
   itself by fourth-order Magnus steps on its mesh (:func:`magnus_fields`; DOP853 from y(a), the
   shared :func:`rollingrobots.second_order.jacobi_fields`, gives the same search to 5 digits and
   is kept as ``method="dop853"``).

   **The rank test over-counts multiplicity on the traced families.**  The fields ending in the
   end plane are Phi(t) Phi(b)^-1 B, and cond Phi(b) reaches 1e10 to 3e13 on the members of
   ``pr-obstacle-branches``' families (measured), so the column-scaled fields' least singular
   value past t_min is 1e-10 to 1e-7, and at a simple focal time further singular values
   of 6e-8 to 1e-6 fall below MULTIPLICITY_TOL (the two stubs past a turn: 4 + 2 and 3 where
   each focal time is simple).  The focal times it finds are right (to 4 digits, against the
   Maslov count).  :func:`rollingrobots.ball.obstacle.maslov_fields.maslov_fields` counts the
   same fields by their Maslov index (orthonormal frames stepped backward, no Phi(b)^-1), which
   :func:`rollingrobots.ball.obstacle.family_index.direct_index` uses; Fig. 3.3's verdicts rest
   on this rank test and its agreement with the reduced Hessian on two meshes.

2. **Direct (reduced Hessian).**  The trapezoidal transcription of
   :meth:`~rollingrobots.ball.ball_maneuver.BallManeuver.direct` (the same CasADi model) at IPOPT's
   solution: the exact Hessian of its Lagrangian on the null space of the constraint Jacobian;
   its negative eigenvalues are the index of the discrete problem
   (:mod:`rollingrobots.reduced_hessian`), on two meshes.

**The attitude: quaternions, projected.**  (3.65) is written in the versor q in R^4 (x in R^15,
lambda in R^15), not on SO(3).  Every solution keeps |q| (q' = q Omega/2 is tangent to the sphere
for any q), so the linearised flow keeps q . dq = 0, and dq(0) = 0 (the fixed start) gives
dq(t) tangent to the unit sphere for all t.  And the Hamiltonian depends on lambda_q only through
its part tangent at q (Q(q)^T q = 0 in q' = Q(q) Omega / 2), so the field (dx, dlambda) = (0,
(0, q(t), 0)) is a Jacobi field for every t: in R^15, det dx(t)/dlambda(0) vanishes identically.
The fields are therefore taken on the sphere's tangent space: dq = Q_t xi, dlambda_q -> Q_t^T
dlambda_q, with Q_t (4 x 3) an orthonormal basis of q(t)^perp; the 30 x 30 fundamental matrix of
the embedded system becomes the 28 x 28 one of the chart, P(t) Phi(t) L(0) (L the lift at q_a,
P(t) the projection at q(t)).  It is well defined: the lift's choice of dlambda_q along q adds
the gauge field, which P(t) annihilates.  The pairing dlambda_q . dq = (Q^T dlambda_q) . (Q^T dq)
for tangent dq, so the chart keeps the symplectic form and the index theorem applies in it.

**The end condition.**  The initial state is fixed (3.37); at t = b the ten conditions psi = 0 of
(3.38) (the centre of mass over the contact point, Pi = Delta_b, two; theta', Omega, z fixed)
leave a four-dimensional set of admissible end states on the unit sphere (14 - 10: the three
mass angles and the attitude, on the level set of Pi), curved (Pi is quadratic in q and
nonlinear in theta).  With G_b = nu . psi ((3.57); the cost (3.40) has no terminal term), the
second variation of J along variations keeping (3.37), (3.38) to first order is

    d^2 J = int_a^b (dx, du)^T H_(x,u)(x,u) (dx, du) dt + dx(b)^T G_b,xx dx(b),
    dx' = f_x dx + f_u du,  dx(a) = 0,  psi_x dx(b) = 0,

and the boundary term of its first variation gives the natural condition at b: fields with
dx(b) in V = ker psi_x (tangent to the sphere) and dlambda(b) - G_b,xx dx(b) in V^perp, the graph
of S = P G_b,xx P^T over V in the chart (the embedding's coordinates are linear, so G_b,xx needs no
curvature term of the sphere: the quaternion's radial direction is not a variation here).  The
focal times are the t in (0, b) where such a field has dx(t) = 0 (the index theorem with an end
manifold).  S is read from the generated ``final_conditions_jacobian``: its rows lambda - G_x
differentiated in x(b) are -G_b,xx exactly.  The flat end (S = 0) is kept as
``flat_end_focal_times`` to show that the term matters.
"""

from __future__ import annotations

import time

import numpy as np

from rollingrobots import second_order as so
from rollingrobots.generated import ball_control_n3 as gen
from rollingrobots.reduced_hessian import inertia

__all__ = ["NX", "Q_SLICE", "MAGNUS_SUBSTEPS", "REDUCED_HESSIAN_INTERVALS", "tangent_basis", "chart_maps", "both",
           "MagnusFlow", "magnus_fields", "canonical_system", "end_condition", "ChartFlow",
           "jacobi_certificate", "transcription_hessian", "reduced_hessian_inertia", "direct_solutions",
           "certificate", "jacobi_index"]

NX = 15                    # (theta, theta', q, Omega, z) of (3.35)
Q_SLICE = slice(6, 10)     # the versor q in x (and lambda_q in lambda)
N_CHART = NX - 1           # on the unit sphere: 14


def tangent_basis(q) -> np.ndarray:
    """An orthonormal basis (4, 3) of the tangent space q^perp of the unit sphere at the versor q
    (the last three columns of the Householder reflection that maps e0 to q/|q|).

    >>> import numpy as np
    >>> q = [0.6, 0.0, 0.8, 0.0]
    >>> Q = tangent_basis(q)
    >>> bool(np.allclose(Q.T @ Q, np.eye(3))), bool(np.allclose(Q.T @ q, 0))
    (True, True)
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q)
    e = np.zeros(4)
    e[0] = 1.0
    v = e - q if q[0] < 0 else e + q      # the better-conditioned of the two reflections
    Hh = np.eye(4) - 2.0 * np.outer(v, v) / (v @ v)
    return Hh[:, 1:]


def chart_maps(q):
    """(lift (15, 14), projection (14, 15)) of one of x or lambda at the versor q: the chart of
    the unit sphere's tangent space in the q block, the identity elsewhere."""
    Q = tangent_basis(q)
    lift = np.zeros((NX, N_CHART))
    lift[:6, :6] = np.eye(6)
    lift[Q_SLICE, 6:9] = Q
    lift[10:, 9:] = np.eye(5)
    return lift, lift.T


def both(M) -> np.ndarray:
    """[[M, 0], [0, M]]: a chart map of x or lambda made the map of (x, lambda) (what
    ``np.block`` gives, without its per-call checks: the chart is built at every scan point).

    >>> both(np.array([[1.0, 2.0]])).tolist()
    [[1.0, 2.0, 0.0, 0.0], [0.0, 0.0, 1.0, 2.0]]
    """
    r, c = M.shape
    out = np.zeros((2 * r, 2 * c))
    out[:r, :c] = M
    out[r:, c:] = M
    return out


class ChartFlow(so.JacobiFlow):
    """A :class:`~rollingrobots.second_order.JacobiFlow` of (3.65) in R^30 (``flow``: DOP853's or
    :class:`MagnusFlow`) seen in the chart of the sphere's tangent space: ``fundamental(t)`` is
    the 28 x 28 matrix P(t) Phi(t) L(0)."""

    def __init__(self, flow: so.JacobiFlow):
        super().__init__(sol=flow.sol, T=flow.T, n=N_CHART, group=None, jacobian=flow.jacobian,
                         steps=flow.steps)
        self.embedded = flow
        L0, _ = chart_maps(flow.state(0.0)[0][Q_SLICE])
        self._lift0 = both(L0)

    def state(self, t):
        return self.embedded.state(t)[:2] if isinstance(self.embedded, MagnusFlow) else \
            (self.sol(t)[:NX], self.sol(t)[NX:2 * NX])

    def projection(self, t) -> np.ndarray:
        """P(t) (28, 30): the chart at q(t) for both x and lambda."""
        _, P = chart_maps(self.state(t)[0][Q_SLICE])
        return both(P)

    def fundamental(self, t):
        return self.projection(t) @ self.embedded.fundamental(t) @ self._lift0


#: sub-intervals of every interval of the BVP's mesh on which :func:`magnus_fields` integrates
#: the Jacobi fields.  Measured on Fig. 3.3's sigmoid extremal (767 nodes): Phi(b) with 2 and 4
#: sub-steps differs by 2.7e-10 of its largest entry, and the focal search's least sigma past
#: t_min is 2.39397e-8 with 2 sub-steps as with DOP853 at rtol = atol = 1e-12 (the same t_min,
#: no focal time either way): 2 keeps the error far below SIGMA_TOL = 1e-8 at half the cost
MAGNUS_SUBSTEPS = 2


class MagnusFlow(so.JacobiFlow):
    """The Jacobi fields of (3.65) along a solve_bvp solution, in R^30, by the fourth-order Magnus
    integrator on a fixed grid (:func:`magnus_fields`): ``fundamental(t)`` by cubic Hermite
    interpolation between the grid's nodes (Phi' = A Phi at both ends), of the same order."""

    def __init__(self, t, Phi, dPhi, sol, a, mesh, exponents=None):
        # the search's extra points (``steps``): the BVP's mesh, not every sub-step (the uniform
        # 1000 points of the search come on top)
        super().__init__(sol=sol, T=float(t[-1]), n=NX, group=None,
                         jacobian="chain rule through the generated pieces (BallProblem.jacobian)",
                         steps=np.asarray(mesh) - a)
        self._t, self._Phi, self._dPhi, self._a = np.asarray(t), Phi, dPhi, a
        # the Magnus exponents Omega_k of the grid's steps (Phi_{k+1} = exp(Omega_k) Phi_k): the
        # Maslov count (:func:`maslov_fields`) steps its frame backward by exp(-Omega_k)
        self.exponents = exponents

    def state(self, t):
        z = self.sol(self._a + t)
        return z[:NX], z[NX:2 * NX]

    def fundamental(self, t):
        k = int(np.clip(np.searchsorted(self._t, t) - 1, 0, self._t.size - 2))
        h = self._t[k + 1] - self._t[k]
        x = (t - self._t[k]) / h
        h00, h10 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x
        h01, h11 = -2 * x**3 + 3 * x**2, x**3 - x**2
        return (h00 * self._Phi[k] + h10 * h * self._dPhi[k] + h01 * self._Phi[k + 1]
                + h11 * h * self._dPhi[k + 1])


def magnus_fields(man, res, *, mu: float = 1.0, substeps: int = MAGNUS_SUBSTEPS) -> MagnusFlow:
    """The fundamental matrix of the variational equations of (3.65) along the solve_bvp solution
    ``res`` (its own x(t), lambda(t): no re-integration of the extremal, whose forward flow is
    unstable), from Phi(0) = I, by the fourth-order Magnus method (Iserles & Norsett, Proc. R. Soc.
    A 455 (1999); two Gauss points: Omega = h/2 (A1 + A2) + sqrt(3) h^2/12 [A2, A1], Phi_{k+1} =
    exp(Omega) Phi_k) on the BVP's mesh with every interval cut into ``substeps``.  The Jacobian A
    is :meth:`rollingrobots.ball.ball_tpbvp.BallProblem.jacobian` evaluated at all the grid's
    points in one vectorised call, which is what makes this a second rather than the minutes of an
    adaptive integrator calling it point by point (:func:`rollingrobots.second_order.jacobi_fields`, used by
    :func:`jacobi_certificate` with ``method="dop853"``)."""
    from scipy.linalg import expm

    prob = man.problem(mu)
    mesh = np.asarray(res.x, dtype=float)
    frac = np.arange(substeps) / substeps
    t = np.concatenate([(mesh[:-1, None] + np.diff(mesh)[:, None] * frac).ravel(), mesh[-1:]])
    h = np.diff(t)
    c = np.sqrt(3.0) / 6.0
    pts = np.concatenate([t, t[:-1] + (0.5 - c) * h, t[:-1] + (0.5 + c) * h])
    A = np.moveaxis(prob.jacobian(res.sol(pts), man.z_d(pts)), -1, 0)
    n = t.size
    An, A1, A2 = A[:n], A[n:2 * n - 1], A[2 * n - 1:]
    Om = 0.5 * h[:, None, None] * (A1 + A2) + (np.sqrt(3.0) / 12.0) * h[:, None, None] ** 2 * (
        A2 @ A1 - A1 @ A2)
    E = expm(Om)
    Phi = np.empty((n, 2 * NX, 2 * NX))
    Phi[0] = np.eye(2 * NX)
    for k in range(n - 1):
        Phi[k + 1] = E[k] @ Phi[k]
    return MagnusFlow(t - man.a, Phi, An @ Phi, res.sol, man.a, mesh, exponents=Om)


def canonical_system(man, mu: float = 1.0):
    """(field, jacobian) of (3.65) at obstacle height ``mu`` in the calling convention of
    :func:`rollingrobots.second_order.jacobi_fields` (x in R^15, p = lambda, the time s = t - a)."""
    prob = man.problem(mu)

    def field(s, x, p):
        v = prob.rhs(np.concatenate([x, p])[:, None], man.z_d(np.array([man.a + s])))[:, 0]
        return v[:NX], v[NX:]

    def jacobian(s, x, p):
        return prob.jacobian(np.concatenate([x, p])[:, None], man.z_d(np.array([man.a + s])))[:, :, 0]

    return field, jacobian


def end_condition(man, yb, nu, mu: float = 1.0) -> dict:
    """The end condition of the Jacobi fields in the chart at y(b) = (x(b), lambda(b)), multipliers nu.

    ``psi_x`` (the Jacobian of (3.38) in R^15), ``V`` (an orthonormal basis of its kernel in the
    chart), ``P`` = V V^T, ``S`` = P G_b,xx P^T (the Hessian of nu . psi, projected), from
    ``final_conditions_jacobian``.
    """
    prob = man.problem(mu)
    k = len(nu)
    yb = np.asarray(yb, dtype=float)
    Z = prob.rails_at(yb[:3][None])
    Jb = gen.final_conditions_jacobian(yb, np.asarray(nu, float), Z[0][0], Z[1][0], Z[2][0],
                                       prob.vector, man.targets)
    psi_x, G = Jb[:k, :NX], -Jb[k:k + NX, :NX]
    lift, proj = chart_maps(yb[Q_SLICE])
    A = psi_x @ lift
    _, s, Vt = np.linalg.svd(A)
    rank = int(np.sum(s > max(A.shape) * np.finfo(float).eps * s[0]))
    V = Vt[rank:].T
    S = proj @ (0.5 * (G + G.T)) @ lift
    return {"psi_x": psi_x, "V": V, "P": V @ V.T, "S": S, "rank": rank,
            "G_asymmetry": float(np.max(np.abs(G - G.T)))}


def jacobi_certificate(man, res, *, mu: float = 1.0, end_hessian: bool = True, method: str = "magnus",
                       substeps: int = MAGNUS_SUBSTEPS):
    """(chart flow, focal search, end condition) of the solve_bvp extremal ``res``.

    ``method`` ``"magnus"`` (:func:`magnus_fields`, about a second) or ``"dop853"``
    (:func:`rollingrobots.second_order.jacobi_fields` from y(a), rtol = atol = 1e-12, minutes:
    the shared machinery's own integration, the check of the first).  ``end_hessian=False`` drops
    S (the flat end): the wrong end condition, for comparison only.
    """
    if method not in ("magnus", "dop853"):
        raise ValueError(f"method = {method!r} is out of range (valid: 'magnus', 'dop853')")
    y0, yb = res.y[:, 0], res.y[:, -1]
    end = end_condition(man, yb, res.p, mu)
    if method == "magnus":
        flow = ChartFlow(magnus_fields(man, res, mu=mu, substeps=substeps))
    else:
        field, jac = canonical_system(man, mu)
        flow = ChartFlow(so.jacobi_fields(field, y0[:NX], y0[NX:], man.b - man.a, jacobian=jac))
    search = so.conjugate_times(flow, end_projection=end["P"],
                                end_hessian=end["S"] if end_hessian else None)
    return flow, search, end


def transcription_hessian(man, sol, mu: float = 1.0) -> dict:
    """H_L and J_g of the trapezoidal transcription of
    :meth:`rollingrobots.ball.ball_maneuver.BallManeuver.direct` at the direct
    solution ``sol`` (its ``t``, ``x``, ``u``): the same defects, cost and boundary equalities as
    :func:`rollingrobots.direct.solve_trapezoidal`, differentiated exactly by CasADi; the
    multipliers by least squares (``kkt_residual`` is what is left, of the order of IPOPT's
    tolerance at its solution).  Assembled node by node (f and L at t_k depend on (x_k, u_k)
    alone), dense: 0.12 s against 10.4 s for CasADi's Hessian of the whole MX graph on 75
    intervals, the same H_L to 1e-12 of its largest entry (measured on Fig. 3.3's sigmoid)."""
    d = _transcription_sparse(man, sol, mu)
    return {"H_L": d["H_L"].toarray(), "J_g": d["J_g"].toarray(), "multipliers": d["multipliers"],
            "kkt_residual": d["kkt_residual"]}


def _transcription_sparse(man, sol, mu: float = 1.0) -> dict:
    """H_L, J_g (scipy.sparse CSR), the gradient of the cost and the least-squares multipliers of
    the trapezoidal transcription at ``sol``, assembled node by node (see
    :func:`transcription_hessian`, which returns them dense)."""
    import casadi as ca
    from scipy import sparse
    from scipy.sparse.linalg import splu

    from rollingrobots.ball.ball_maneuver import _casadi_model, potential_sx

    prob = man.problem(mu)
    Ff, Lf0, sig_f, psi_f = _casadi_model(man.robot)
    par = ca.DM(prob.vector)
    tg = ca.DM(man.targets)
    x, u, w = ca.SX.sym("x", NX), ca.SX.sym("u", 3), ca.SX.sym("w", 2)
    V = potential_sx(prob, x)
    t = np.asarray(sol["t"], dtype=float)
    N1, nu = t.size, 3
    nz = (NX + nu) * N1
    xu = ca.vertcat(x, u)
    f, L = Ff(x, u, w, par), Lf0(x, u, w, par, V)
    c, wl = ca.SX.sym("c", NX), ca.SX.sym("wl")
    # every node's share: f and L depend on (x_k, u_k, z_d(t_k)) alone, so the transcription's
    # Jacobian is banded and the Lagrangian's Hessian block diagonal in (x_k, u_k), plus the
    # boundary conditions' Hessians at the two ends
    node = ca.Function("node", [x, u, w, c, wl],
                       [ca.jacobian(f, xu), ca.gradient(L, xu), ca.hessian(wl * L + ca.dot(c, f), xu)[0]])
    nodes = node.map(N1)
    Xs, Us = np.asarray(sol["x"], float), np.asarray(sol["u"], float)
    Wd = np.asarray(man.z_d(t), float)
    h = np.diff(t)
    wk = np.zeros(N1)
    wk[:-1] += 0.5 * h
    wk[1:] += 0.5 * h
    Fxu, gL, _ = (np.asarray(a) for a in nodes(Xs.T, Us.T, Wd.T, np.zeros((NX, N1)), np.zeros((1, N1))))
    Fxu = Fxu.reshape(NX, N1, NX + nu).transpose(1, 0, 2)        # (N1, NX, NX + nu)
    gL = gL.reshape(NX + nu, N1).T
    ix = np.arange(NX * N1).reshape(N1, NX)                      # z = (X by node, U by node)
    iu = NX * N1 + np.arange(nu * N1).reshape(N1, nu)
    ixu = np.hstack([ix, iu])                                    # (N1, NX + nu)
    # defects d_k = x_{k+1} - x_k - h_k/2 (f_k + f_{k+1}): rows NX k + i
    rows, cols, vals = [], [], []
    E = np.hstack([np.eye(NX), np.zeros((NX, nu))])
    for side, sign in ((0, -1.0), (1, 1.0)):
        blk = sign * E[None] - 0.5 * h[:, None, None] * Fxu[side:N1 - 1 + side]     # (N, NX, NX+nu)
        r = np.broadcast_to((NX * np.arange(N1 - 1))[:, None, None] + np.arange(NX)[None, :, None], blk.shape)
        cc = np.broadcast_to(ixu[side:N1 - 1 + side][:, None, :], blk.shape)
        rows.append(r.ravel()), cols.append(cc.ravel()), vals.append(blk.ravel())
    xs = ca.SX.sym("xs", NX)
    lam_s, lam_p = ca.SX.sym("ls", NX), ca.SX.sym("lp", 10)
    sig_e, psi_e = sig_f(xs, tg), psi_f(xs, tg, par)
    n_sig, n_psi = sig_e.numel(), psi_e.numel()
    ends = ca.Function("ends", [xs, lam_s, lam_p],
                       [ca.jacobian(sig_e, xs), ca.jacobian(psi_e, xs),
                        ca.hessian(ca.dot(lam_s[:n_sig], sig_e), xs)[0],
                        ca.hessian(ca.dot(lam_p[:n_psi], psi_e), xs)[0]])
    Js0, Jp0, _, _ = (np.asarray(a) for a in ends(Xs[0], np.zeros(NX), np.zeros(10)))
    _, JpN, _, _ = (np.asarray(a) for a in ends(Xs[-1], np.zeros(NX), np.zeros(10)))
    r0 = NX * (N1 - 1)
    for blk, r_off, node_k in ((Js0, r0, 0), (JpN, r0 + n_sig, N1 - 1)):
        rr, cc = np.meshgrid(np.arange(blk.shape[0]), np.arange(NX), indexing="ij")
        rows.append(r_off + rr.ravel()), cols.append(ix[node_k][cc.ravel()]), vals.append(blk.ravel())
    m = r0 + n_sig + n_psi
    Jg = sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m, nz))
    grad = np.zeros(nz)
    np.add.at(grad, ixu.ravel(), (wk[:, None] * gL).ravel())
    # least-squares multipliers of Jg^T lam = -grad: the semi-normal equations (Jg Jg^T) lam =
    # -Jg grad by the sparse LU, corrected twice (Bjorck's corrected semi-normal equations: the
    # least-squares solution to the accuracy of a QR solve when Jg is not too ill-conditioned)
    lu = splu(sparse.csc_matrix(Jg @ Jg.T))
    mult = lu.solve(-(Jg @ grad))
    for _ in range(2):
        mult = mult + lu.solve(Jg @ (-grad - Jg.T @ mult))
    lam_d = mult[:r0].reshape(N1 - 1, NX)
    ck = np.zeros((N1, NX))
    ck[:-1] -= 0.5 * h[:, None] * lam_d
    ck[1:] -= 0.5 * h[:, None] * lam_d
    _, _, Hn = (np.asarray(a) for a in nodes(Xs.T, Us.T, Wd.T, ck.T, wk[None]))
    Hn = Hn.reshape(NX + nu, N1, NX + nu).transpose(1, 0, 2)     # (N1, NX+nu, NX+nu)
    ls = np.zeros(NX)
    ls[:n_sig] = mult[r0:r0 + n_sig]
    lp = np.zeros(10)
    lp[:n_psi] = mult[r0 + n_sig:]
    Hs0 = np.asarray(ends(Xs[0], ls, lp)[2])
    HpN = np.asarray(ends(Xs[-1], ls, lp)[3])
    hr = [np.broadcast_to(ixu[:, :, None], Hn.shape).ravel(), ix[0].repeat(NX), ix[-1].repeat(NX)]
    hc = [np.broadcast_to(ixu[:, None, :], Hn.shape).ravel(), np.tile(ix[0], NX), np.tile(ix[-1], NX)]
    HL = sparse.csr_matrix((np.concatenate([Hn.ravel(), Hs0.ravel(), HpN.ravel()]),
                            (np.concatenate(hr), np.concatenate(hc))), shape=(nz, nz))
    return {"H_L": HL, "J_g": Jg, "grad": grad, "multipliers": mult, "state_columns": ix.ravel(),
            "state_rows": np.arange(r0 + n_sig),
            "kkt_residual": float(np.max(np.abs(grad + Jg.T @ mult)))}


def _inertia_eliminated(H_L, J_g, rows, cols) -> tuple:
    """:func:`rollingrobots.reduced_hessian.inertia` of (H_L, J_g) (sparse) with the null space of
    J_g by elimination instead of a dense SVD: the unknowns ``cols`` (the states) are solved for
    from the rows ``rows`` (the defects and the initial conditions: a square, block-bidiagonal,
    nonsingular block, by the sparse LU) in terms of the others (the controls), the remaining rows
    (the end conditions) leave the null space of a small dense matrix (SVD, with numpy's rank rule
    as ``inertia``), and the basis is orthonormalised by QR.  Z^T H_L Z with Z orthonormal has the
    same eigenvalues for every orthonormal basis of ker J_g, so the counts, zero within
    :data:`rollingrobots.reduced_hessian.EIG_RTOL` of the largest, are ``inertia``'s."""
    from scipy import sparse
    from scipy.sparse.linalg import splu

    from rollingrobots.reduced_hessian import EIG_RTOL

    J = sparse.csr_matrix(J_g)
    n = J.shape[1]
    cols, rows = np.asarray(cols), np.asarray(rows)
    free = np.setdiff1d(np.arange(n), cols)
    other = np.setdiff1d(np.arange(J.shape[0]), rows)
    Jr, Jo = J[rows], J[other]
    if rows.size != cols.size:
        raise ValueError(f"rows ({rows.size}) and cols ({cols.size}) must make a square block")
    M = -splu(sparse.csc_matrix(Jr[:, cols])).solve(Jr[:, free].toarray())   # d states = M d controls
    C = Jo[:, cols] @ M + Jo[:, free].toarray()
    if C.shape[0]:
        _, s, Vt = np.linalg.svd(C)
        rank = int(np.sum(s > max(C.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)))
        K = Vt[rank:].T
    else:
        K = np.eye(free.size)
    if K.shape[1] == 0:
        return 0, 0, 0
    Z = np.zeros((n, K.shape[1]))
    Z[cols], Z[free] = M @ K, K
    Q = np.linalg.qr(Z)[0]
    Hs = sparse.csr_matrix(H_L)
    lam = np.linalg.eigvalsh(Q.T @ (0.5 * (Hs @ Q + Hs.T @ Q)))
    tol = EIG_RTOL * max(float(np.max(np.abs(lam))), np.finfo(float).tiny)
    return int(np.sum(lam < -tol)), int(np.sum(np.abs(lam) <= tol)), int(np.sum(lam > tol))


def _transcription_hessian_graph(man, sol, mu: float = 1.0) -> dict:
    """:func:`transcription_hessian` by CasADi's exact Hessian of the whole NLP graph and a dense
    least-squares solve for the multipliers (the construction before the node-by-node assembly;
    seconds on 75 intervals, kept for the test that the two agree)."""
    import casadi as ca

    from rollingrobots.ball.ball_maneuver import _casadi_model, potential_sx

    prob = man.problem(mu)
    Ff, Lf0, sig_f, psi_f = _casadi_model(man.robot)
    par = ca.DM(prob.vector)
    tg = ca.DM(man.targets)
    x, u, w = ca.SX.sym("x", NX), ca.SX.sym("u", 3), ca.SX.sym("w", 2)
    V = potential_sx(prob, x)
    t = np.asarray(sol["t"], dtype=float)
    N1 = t.size
    F = ca.Function("f", [x, u, w], [Ff(x, u, w, par)]).map(N1)
    Lf = ca.Function("L", [x, u, w], [Lf0(x, u, w, par, V)]).map(N1)
    X, U = ca.MX.sym("X", NX, N1), ca.MX.sym("U", 3, N1)
    Wd = ca.DM(np.asarray(man.z_d(t)).T)
    h = ca.DM(np.diff(t)).T
    FX, LX = F(X, U, Wd), Lf(X, U, Wd)
    defects = X[:, 1:] - X[:, :-1] - 0.5 * ca.repmat(h, NX, 1) * (FX[:, :-1] + FX[:, 1:])
    J = ca.sum2(0.5 * h * (LX[:, :-1] + LX[:, 1:]))
    g = ca.vertcat(ca.reshape(defects, -1, 1), sig_f(X[:, 0], tg), psi_f(X[:, -1], tg, par))
    z = ca.vertcat(ca.reshape(X, -1, 1), ca.reshape(U, -1, 1))
    lam = ca.MX.sym("lam", g.numel())
    fun = ca.Function("kkt", [z, lam], [ca.gradient(J, z), ca.jacobian(g, z),
                                        ca.hessian(J + ca.dot(lam, g), z)[0]])
    z0 = np.concatenate([np.asarray(sol["x"]).ravel(), np.asarray(sol["u"]).ravel()])
    grad, Jg, _ = (np.array(a) for a in fun(z0, np.zeros(g.numel())))
    mult = -np.linalg.lstsq(Jg.T, grad.ravel(), rcond=None)[0]
    HL = np.array(fun(z0, mult)[2])
    return {"H_L": HL, "J_g": Jg, "multipliers": mult,
            "kkt_residual": float(np.max(np.abs(grad.ravel() + Jg.T @ mult)))}


def reduced_hessian_inertia(man, sol, mu: float = 1.0) -> dict:
    """Inertia (negative, zero, positive) of the transcription's reduced Hessian at ``sol``, the
    KKT residual and the mesh (intervals)."""
    d = _transcription_sparse(man, sol, mu)
    # the null space by eliminating the states (the defects and initial conditions determine them
    # from the controls): inertia's counts without its dense SVD of J_g, minutes on 150 intervals
    neg, zero, pos = _inertia_eliminated(d["H_L"], d["J_g"], d["state_rows"], d["state_columns"])
    return {"intervals": int(len(sol["t"]) - 1), "negative": neg, "zero": zero, "positive": pos,
            "kkt_residual": d["kkt_residual"]}


#: the meshes (intervals) of the reduced-Hessian check: the book's direct mesh (150,
#: BallManeuver.direct_intervals) and its half; a dense SVD of the constraint Jacobian on 300
#: intervals (4525 x 5418) costs minutes, and two meshes show whether the count changes
REDUCED_HESSIAN_INTERVALS = (75, 150)


def direct_solutions(man, res, intervals=REDUCED_HESSIAN_INTERVALS, mu: float = 1.0) -> list:
    """The direct method at obstacle height ``mu`` warm-started from the extremal ``res`` on each
    mesh (as :func:`~rollingrobots.ball.ball_maneuver.direct_comparison`): the KKT points whose
    reduced Hessians are counted."""
    out = []
    for N in intervals:
        t = np.linspace(man.a, man.b, int(N) + 1)
        Y = res.sol(t)
        guess = {"t": t, "x": Y[:NX].T, "u": man.problem(mu).control(Y, man.z_d(t)).T}
        out.append(man.direct(mu, int(N), guess=guess))
    return out


def certificate(man, res, directs=None, *, mu: float = 1.0) -> dict:
    """Both checks of one extremal: ``res`` the solve_bvp result, ``directs`` the direct solutions
    (two meshes at least; default :func:`direct_solutions`) at the same extremal.  Returns
    ``second_order`` (the interface's fields; ``reduced_hessian_negative_eigenvalues`` is the finest
    mesh's count, and ``local_minimum`` needs the two checks to agree on every mesh) and the
    details: ``t_min`` of the focal search (the arc [b - t_min, b] where the scaled fields are
    singular to rounding, certified by the theorem and by the reduced Hessian only), the least
    ``sigma_min`` past it, the flat end's focal times, the reduced Hessian on each mesh, seconds.
    """
    t0 = time.perf_counter()
    flow, search, end = jacobi_certificate(man, res, mu=mu)
    legendre = float(np.min(man.gamma))          # H_uu = diag(gamma), constant (3.61)-(3.62)
    flat = so.conjugate_times(flow, end_projection=end["P"]).times
    jacobi_seconds = time.perf_counter() - t0
    t1 = time.perf_counter()
    if directs is None:
        directs = direct_solutions(man, res, mu=mu)
    meshes = [reduced_hessian_inertia(man, d, mu) for d in directs]
    for m, d in zip(meshes, directs):
        m["cost_direct"] = float(d["cost"])
    rh_seconds = time.perf_counter() - t1
    index = sum(m for t, m in zip(search.times, search.multiplicities)
                if t < flow.T * (1.0 - so.END_RTOL))
    agree = all(m["negative"] == index and m["zero"] == 0 for m in meshes)
    strict = legendre > so.LEGENDRE_RTOL * float(np.max(man.gamma))
    local_min = bool(strict and not search.times and agree)
    past = search.t <= flow.T - search.t_min
    return {
        "second_order": {
            "method": (f"{so.METHOD}; Jacobian: chain rule through the generated pieces of (3.65) "
                       f"(BallProblem.jacobian); quaternion fields projected on the unit sphere's "
                       f"tangent space (14 + 14); partly free end with an end Hessian (the curvature "
                       f"of (3.38) against lambda(b)); reduced Hessian of the trapezoidal transcription "
                       f"on {', '.join(str(m['intervals']) for m in meshes)} intervals"),
            "legendre_min_eig": legendre,
            "conjugate_times": [float(t + man.a) for t in search.times],
            "morse_index": int(index), "local_minimum": local_min,
            "reduced_hessian_negative_eigenvalues": int(meshes[-1]["negative"])},
        "cost": float(man.cost(res)),
        "indirect_direct_agree": bool(agree),
        "focal_search_t_min": float(search.t_min),
        "sigma_min_past_t_min": float(np.min(search.sigma_min[past])),
        "flat_end_focal_times": [float(t + man.a) for t in flat],
        "end_tangent_dimension": int(end["V"].shape[1]),
        "reduced_hessian": meshes,
        "jacobi_seconds": jacobi_seconds, "reduced_hessian_seconds": rh_seconds,
    }


def jacobi_index(man, res, *, mu: float = 1.0) -> dict:
    """The indirect certificate alone (no direct solve): cost, focal times (in t), multiplicities,
    Morse index, the search's uncertified arc ``t_min`` before b, the flat end's focal times."""
    flow, search, end = jacobi_certificate(man, res, mu=mu)
    index = sum(m for t, m in zip(search.times, search.multiplicities)
                if t < flow.T * (1.0 - so.END_RTOL))
    flat = so.conjugate_times(flow, end_projection=end["P"]).times
    return {"cost": float(man.cost(res)), "focal_times": [float(t + man.a) for t in search.times],
            "multiplicities": [int(m) for m in search.multiplicities], "morse_index": int(index),
            "t_min": float(search.t_min), "flat_end_focal_times": [float(t + man.a) for t in flat]}
