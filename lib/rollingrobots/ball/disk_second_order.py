"""Second-order certificate of the disk's extremals (Putkaradze & Rogers Sec. 3.1, (3.18), (3.28)).

An extremal of (3.28) satisfies Pontryagin's first-order conditions; whether it is a local
minimum of (3.11) is a second-order question, answered here twice, by means that share only the
problem (:mod:`rollingrobots.second_order` for the method, Bonnard, Caillau & Trelat, ESAIM: COCV
13 (2007), BCT07):

1. **Indirect (Jacobi fields).**  H_uu = diag(gamma) ((3.24)-(3.25); ``disk_control.derive``
   checks it symbolically), so the strengthened Legendre condition holds with least eigenvalue
   min gamma_i.  The Jacobi fields are the variational equations of (3.28) with the generated
   Jacobian ``tpbvp_jacobian`` (no finite differences), integrated from the fixed initial state
   (3.7) along the extremal re-integrated from (x(a), lambda(a)) of the BVP solution.
2. **Direct (reduced Hessian).**  The trapezoidal transcription of
   :meth:`rollingrobots.ball.disk_maneuver.DiskManeuver.direct` (the same CasADi model,
   :meth:`rollingrobots.ball.disk_maneuver.DiskManeuver.casadi_model`) at IPOPT's solution: the exact
   Hessian of its Lagrangian on the null space of the constraint Jacobian; its negative
   eigenvalues are the index of the discrete problem (:mod:`rollingrobots.reduced_hessian`), on
   two meshes.

**The end condition.**  The initial state is fixed (3.7); at t = b the five conditions psi = 0 of
(3.8) (c = 1) leave a curve of admissible end states: V = ker psi_x(x(b)) is one-dimensional,
a variation of the two mass angles along the level set of Pi, and that curve is *curved* (Pi is
nonlinear in theta).  Write G_b = nu . psi (the x(b) part of the endpoint function (3.19); the
cost (3.11) has no terminal term here: a, b are fixed and beta, delta weigh running terms).  The
second variation of J along variations (dx, du) that keep (3.7), (3.8) to first order is

    d^2 J = int_a^b (dx, du)^T H_(x,u)(x,u) (dx, du) dt + dx(b)^T G_b,xx dx(b),
    dx' = f_x dx + f_u du,  dx(a) = 0,  psi_x dx(b) = 0,

the Hessian of the Lagrangian J + nu . psi on the tangent space (the multiplier rule for the end
constraint; G_b,xx carries the end curve's curvature against the costate lambda(b) = grad G_b).
Its stationary points are the Jacobi fields (u eliminated by H_uu du = -H_ux dx - f_u^T dlambda),
and the boundary term of the first variation of d^2 J gives the natural condition at b:

    dlambda(b) - G_b,xx dx(b)  in  V^perp = range psi_x^T,  dx(b) in V,

fields ending in the graph of S = G_b,xx over V.  The focal times are the t in (0, b) where
such a field has dx(t) = 0 (the index theorem with an end manifold, as for geodesics normal to
a submanifold); a root at b would be a degenerate end.  S is read from the generated
``final_conditions_jacobian``: its rows lambda - G_x differentiated in x(b) are -S exactly.  Without
S (the flat end ``end_projection`` alone) a spurious focal time appears (:func:`certificate` keeps
that count as ``flat_end_focal_times`` to show the term matters); the reduced Hessian, which
differentiates the constraint Pi = Delta_b itself, decides between the two.
"""

from __future__ import annotations

import time

import numpy as np

from rollingrobots import second_order as so
from rollingrobots.generated import disk_control_n2 as gen
from rollingrobots.reduced_hessian import EIG_RTOL

__all__ = ["canonical_system", "end_condition", "jacobi_certificate", "transcription_hessian",
           "reduced_hessian_inertia", "certificate"]


def canonical_system(man, alpha=None):
    """(field, jacobian, H_uu) of (3.28) at tracking weight ``alpha`` (default the final one), in
    the calling convention of :func:`rollingrobots.second_order.jacobi_fields`: x = (theta,
    theta', phi, phi'), p = lambda, the time s = t - a from 0; the generated ``tpbvp_rhs`` and
    ``tpbvp_jacobian``."""
    prob = man.problem(man.alpha if alpha is None else alpha)
    n = 2 * man.robot.n + 2
    vec = prob.vector
    cache = {}

    def rails(theta):           # the rails' derivatives, shared by the field and its Jacobian
        key = tuple(theta)
        if key not in cache:
            cache.clear()
            cache[key] = [z[0] for z in prob.rails_at(np.asarray(theta)[None])]
        return cache[key]

    # the flow's time s runs from 0 (second_order's convention): t = a + s
    def field(s, x, p):
        y = np.concatenate([x, p])
        v = gen.tpbvp_rhs(y, *rails(x[:man.robot.n]), vec, float(man.z_d(man.a + s)))
        return v[:n], v[n:]

    def jacobian(s, x, p):
        y = np.concatenate([x, p])
        return gen.tpbvp_jacobian(y, *rails(x[:man.robot.n]), vec, float(man.z_d(man.a + s)))

    gamma = np.diag(np.asarray(prob.gamma, dtype=float))
    return field, jacobian, lambda t, x, p: gamma


def end_condition(man, yb, nu, alpha=None) -> dict:
    """The end condition of the Jacobi fields at y(b) = (x(b), lambda(b)) with multipliers nu.

    ``psi_x`` (the Jacobian of (3.8)), ``V`` (an orthonormal basis of its kernel), ``P`` = V V^T,
    ``S`` = G_b,xx (symmetric: the Hessian of nu . psi), from ``final_conditions_jacobian``.
    """
    prob = man.problem(man.alpha if alpha is None else alpha)
    n = 2 * man.robot.n + 2
    k = len(nu)
    yb = np.asarray(yb, dtype=float)
    Z = prob.rails_at(yb[:man.robot.n][None])
    Jb = gen.final_conditions_jacobian(yb, np.asarray(nu, float), Z[0][0], Z[1][0], Z[2][0],
                                       prob.vector, man.targets)
    psi_x, S = Jb[:k, :n], -Jb[k:k + n, :n]
    _, s, Vt = np.linalg.svd(psi_x)
    rank = int(np.sum(s > max(psi_x.shape) * np.finfo(float).eps * s[0]))
    V = Vt[rank:].T
    return {"psi_x": psi_x, "V": V, "P": V @ V.T, "S": 0.5 * (S + S.T),
            "S_asymmetry": float(np.max(np.abs(S - S.T)))}


def jacobi_certificate(man, y0, yb, nu, *, alpha=None, end_hessian=True):
    """The Jacobi fields of the extremal with y(a) = ``y0``, y(b) = ``yb`` and multipliers ``nu``,
    and their focal search: (the :class:`~rollingrobots.second_order.JacobiFlow`, the
    :class:`~rollingrobots.second_order.ConjugateSearch` with flow times s = t - a, the
    :func:`end_condition`).

    ``end_hessian=False`` drops S (the flat end): the wrong end condition, for comparison only.
    """
    field, jac, H_uu = canonical_system(man, alpha)
    n = 2 * man.robot.n + 2
    end = end_condition(man, yb, nu, alpha)
    flow = so.jacobi_fields(field, y0[:n], y0[n:], man.b - man.a, jacobian=jac)
    S = end["S"] if end_hessian else None
    search = so.conjugate_times(flow, end_projection=end["P"], end_hessian=S)
    return flow, search, end


def transcription_hessian(man, sol, alpha=None) -> dict:
    """The trapezoidal transcription of :meth:`rollingrobots.ball.disk_maneuver.DiskManeuver.direct`
    at the direct solution ``sol`` (its ``t``, ``x``, ``u``), differentiated exactly by CasADi:
    the same defects, cost and boundary equalities as
    :func:`rollingrobots.direct.solve_trapezoidal`, variables ordered as there (X node by node,
    then U).  Returns ``grad`` (of J), ``J_g`` and a function ``H_L(lam)``
    (the Lagrangian's Hessian at multipliers lam), all sparse (scipy CSC)."""
    import casadi as ca

    model = man.casadi_model(man.alpha if alpha is None else alpha)
    x, u, w = model["x"], model["u"], model["w"]
    t = np.asarray(sol["t"], dtype=float)
    N1, nx, nu = t.size, x.numel(), u.numel()
    F = ca.Function("f", [x, u, w], [model["f"]])
    Lf = ca.Function("L", [x, u, w], [model["L"]])
    X, U = ca.SX.sym("X", nx, N1), ca.SX.sym("U", nu, N1)
    zd, h = man.z_d(t), np.diff(t)
    Fk = [F(X[:, k], U[:, k], zd[k]) for k in range(N1)]
    Lk = [Lf(X[:, k], U[:, k], zd[k]) for k in range(N1)]
    g = [X[:, k + 1] - X[:, k] - 0.5 * h[k] * (Fk[k] + Fk[k + 1]) for k in range(N1 - 1)]
    J = sum(0.5 * h[k] * (Lk[k] + Lk[k + 1]) for k in range(N1 - 1))
    g = ca.vertcat(*g, model["boundary"](X[:, 0], X[:, -1]))
    z = ca.vertcat(ca.reshape(X, -1, 1), ca.reshape(U, -1, 1))
    lam = ca.SX.sym("lam", g.numel())
    first = ca.Function("first", [z], [ca.gradient(J, z), ca.jacobian(g, z)])
    second = ca.Function("second", [z, lam], [ca.hessian(J + ca.dot(lam, g), z)[0]])
    z0 = np.concatenate([np.asarray(sol["x"]).ravel(), np.asarray(sol["u"]).ravel()])
    grad, Jg = first(z0)
    return {"grad": np.asarray(grad).ravel(), "J_g": Jg.sparse(), "n_x": nx * N1,
            "n_initial_and_defects": nx * N1, "H_L": lambda m: second(z0, m).sparse()}


def reduced_hessian_inertia(man, sol, alpha=None) -> dict:
    """Inertia (negative, zero, positive) of the transcription's reduced Hessian at ``sol``.

    The same quantity as :func:`rollingrobots.reduced_hessian.inertia` (the Hessian of the
    Lagrangian on ker J_g), computed by elimination instead of a dense SVD of J_g (minutes at 400
    intervals on a loaded machine): the defects and the initial conditions (3.7) are as many
    equations as the states X, their Jacobian J_X is square and sparse (banded), so every control
    variation dU fixes dX = D dU, D = -J_X^-1 J_U (one sparse LU); the five final conditions (3.8)
    then restrict dU to ker C, C = psi-rows of J_g times [D; I].  With Z = [D; I] null(C) the
    eigenvalues of the pencil (Z^T H_L Z, Z^T Z) are those of Q^T H_L Q for any orthonormal basis
    Q of ker J_g (Z = Q R), so the inertia and the relative least eigenvalue are the dense
    method's (tests/test_pr_disk_maneuver.py compares them on a coarse mesh).  The multipliers
    solve grad J + J_g^T lam = 0 the same way: lam_f (the five of (3.8)) by least squares on the
    reduced gradient, the others from J_X^T; ``kkt_residual`` is the largest left over, of the
    order of IPOPT's tolerance at its solution.  Eigenvalues within
    ``rollingrobots.reduced_hessian.EIG_RTOL`` of the largest count as zero.
    """
    from scipy.linalg import eigh
    from scipy.sparse.linalg import splu

    d = transcription_hessian(man, sol, alpha)
    Jg = d["J_g"].tocsr()
    nX, m0 = d["n_x"], d["n_initial_and_defects"]
    # rows: the defects (nx N) then the boundary (3.7) (nx rows) and (3.8) (the rest)
    n_def = nX - (2 * man.robot.n + 2)
    rows_a = np.r_[0:n_def + (2 * man.robot.n + 2)]
    rows_f = np.r_[n_def + (2 * man.robot.n + 2):Jg.shape[0]]
    A, Fin = Jg[rows_a], Jg[rows_f]
    J_X, J_U = A[:, :nX].tocsc(), A[:, nX:].toarray()
    if J_X.shape[0] != J_X.shape[1] or m0 != J_X.shape[0]:
        raise ValueError(f"J_X has shape {J_X.shape} (valid: square, the states' count {nX})")
    lu = splu(J_X)
    D = -lu.solve(J_U)
    Z0 = np.vstack([D, np.eye(J_U.shape[1])])
    C = Fin @ Z0
    grad_X, grad_U = d["grad"][:nX], d["grad"][nX:]
    lam_f = np.linalg.lstsq(C.T, -(grad_U + D.T @ grad_X), rcond=None)[0]
    lam_a = -lu.solve(grad_X + Fin[:, :nX].T @ lam_f, trans="T")
    mult = np.empty(Jg.shape[0])
    mult[rows_a], mult[rows_f] = lam_a, lam_f
    kkt = float(np.max(np.abs(d["grad"] + Jg.T @ mult)))
    _, s, Vt = np.linalg.svd(C)
    Z = Z0 @ Vt[int(np.sum(s > max(C.shape) * np.finfo(float).eps * s[0])):].T
    H = d["H_L"](mult)
    HZ = np.asarray(H @ Z)
    lam = eigh(Z.T @ HZ, Z.T @ Z, eigvals_only=True)
    tol = EIG_RTOL * float(np.max(np.abs(lam)))
    return {"intervals": int(len(sol["t"]) - 1), "negative": int(np.sum(lam < -tol)),
            "zero": int(np.sum(np.abs(lam) <= tol)), "positive": int(np.sum(lam > tol)),
            "least_eigenvalue_relative": float(lam[0] / np.max(np.abs(lam))),
            "kkt_residual": kkt}


def certificate(man, res, directs, alpha=None) -> dict:
    """Both checks of one extremal: ``res`` the solve_bvp result, ``directs`` the direct solutions
    (two meshes at least) that converged to the same extremal.  Returns ``second_order`` (the
    interface's fields; ``reduced_hessian_negative_eigenvalues`` is the finest mesh's count, and
    ``local_minimum`` needs the two checks to agree on every mesh) and the details: ``t_min`` of the
    focal search (the short arc before b certified by the theorem, BCT07), the least
    ``sigma_min`` past it, the flat end's focal times, the reduced Hessian on each mesh, seconds.
    """
    t0 = time.perf_counter()
    y0, yb = res.y[:, 0], res.y[:, -1]
    flow, search, end = jacobi_certificate(man, y0, yb, res.p, alpha=alpha)
    H_uu = canonical_system(man, alpha)[2]
    grid = np.unique(np.concatenate([flow.steps, np.linspace(0.0, flow.T, 200)]))
    legendre = so.legendre(lambda t: H_uu(t, *flow.state(t)), grid)[0]
    flat = so.conjugate_times(flow, end_projection=end["P"]).times
    n = 2 * man.robot.n + 2
    x_end, _ = flow.state(flow.T)
    jacobi_seconds = time.perf_counter() - t0
    t1 = time.perf_counter()
    meshes = [reduced_hessian_inertia(man, d, alpha) for d in directs]
    rh_seconds = time.perf_counter() - t1
    index = sum(m for t, m in zip(search.times, search.multiplicities)
                if t < flow.T * (1.0 - so.END_RTOL))
    agree = all(m["negative"] == index and m["zero"] == 0 for m in meshes)
    strict = legendre > so.LEGENDRE_RTOL * float(np.max(man.gamma))
    local_min = bool(strict and not search.times and agree)
    past = search.t >= search.t_min if not search.from_end else search.t <= flow.T - search.t_min
    return {
        "second_order": {
            "method": (f"{so.METHOD}; Jacobian: generated tpbvp_jacobian; partly free end with "
                       f"an end Hessian (the curvature of (3.8) against lambda(b)); reduced Hessian "
                       f"of the trapezoidal transcription on {', '.join(str(m['intervals']) for m in meshes)} "
                       f"intervals"),
            "legendre_min_eig": float(legendre),
            "conjugate_times": [float(t + man.a) for t in search.times],
            "morse_index": int(index), "local_minimum": local_min,
            "reduced_hessian_negative_eigenvalues": int(meshes[-1]["negative"])},
        "indirect_direct_agree": bool(agree),
        "focal_search_t_min": float(search.t_min),
        "sigma_min_past_t_min": float(np.min(search.sigma_min[past])),
        "flat_end_focal_times": [float(t + man.a) for t in flat],
        "end_tangent_dimension": int(end["V"].shape[1]),
        "end_hessian_on_tangent": float((end["V"].T @ end["S"] @ end["V"])[0, 0])
        if end["V"].shape[1] == 1 else (end["V"].T @ end["S"] @ end["V"]).tolist(),
        "reintegration_error": float(np.max(np.abs(x_end - yb[:n]))),
        "reduced_hessian": meshes,
        "jacobi_seconds": jacobi_seconds, "reduced_hessian_seconds": rh_seconds,
    }
