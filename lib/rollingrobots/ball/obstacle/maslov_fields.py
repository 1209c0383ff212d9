"""The focal times of the ball's obstacle extremals (Putkaradze & Rogers (3.65)) by the Maslov count.

The same Jacobi fields and end condition as
:func:`rollingrobots.ball.obstacle.second_order.jacobi_certificate` (the variational equations of
(3.65) by fourth-order Magnus steps on the BVP's mesh, the fields ending in the end plane of
(3.38) with its end Hessian), counted by :mod:`rollingrobots.maslov` instead of the rank test:
the fields' plane is stepped backward from t = b by exp(-Omega_k) (the inverse of each Magnus
step) and re-orthonormalised at every node (QR: the plane is unchanged), and its crossings of
the vertical are the eigenvalue -1 crossings of W = (X + iY)(X - iY)^-1.

Why not the rank test's fields: those are Phi(t) Phi(b)^-1 B from the forward fundamental matrix,
whose condition number reaches 1e10 to 3e13 on the traced families (measured), so the fields
come out nearly parallel; at a simple focal time the column-scaled dx(t) then has, beside its
vanishing singular value (1e-17), others at 6e-8 to 1e-6, which the rank test counts as
multiplicity (MULTIPLICITY_TOL = 1e-6): 4 + 2 and 3 on the two short stubs of the families
where the orthonormal frame's next singular value is 1.4e-4 and 3e-4.  Stepping backward with
re-orthonormalisation never forms Phi(b)^-1.

The chart: the rank test's chart of the sphere's tangent space (Householder,
:func:`rollingrobots.ball.obstacle.second_order.tangent_basis`) switches between two reflections
where q_0 changes sign, an orthogonal change of basis that leaves W's eigenvalues but not its
step-to-step motion unchanged.  Here the tangent basis is (q i, q j, q k), the versor times the
quaternion units: orthonormal, orthogonal to q and smooth in q everywhere.  The same orthogonal
map acts on dq and on dlambda_q, so the chart is canonical (dlambda_q . dq = (Q^T dlambda_q) .
(Q^T dq) for tangent dq), as :mod:`rollingrobots.maslov` needs.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from rollingrobots import maslov
from rollingrobots.ball.obstacle import second_order as bso

__all__ = ["smooth_tangent_basis", "maslov_fields"]

_C = np.sqrt(3.0) / 6.0


def smooth_tangent_basis(q) -> np.ndarray:
    """(q i, q j, q k) for the versor q = (q0, q1, q2, q3) normalised: an orthonormal basis
    (4, 3) of q^perp, smooth in q (no switch, unlike the Householder basis).

    >>> import numpy as np
    >>> q = np.array([0.6, 0.0, 0.8, 0.0])
    >>> Q = smooth_tangent_basis(q)
    >>> bool(np.allclose(Q.T @ Q, np.eye(3))), bool(np.allclose(Q.T @ q, 0))
    (True, True)
    """
    a, b, c, d = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[-b, -c, -d], [a, -d, c], [d, a, -b], [-c, b, a]])


def _chart(q):
    """(lift (30, 28), projection (28, 30)) of (dx, dlambda) at the versor q, smooth basis."""
    Q = smooth_tangent_basis(q)
    L1 = np.zeros((bso.NX, bso.N_CHART))
    L1[:6, :6] = np.eye(6)
    L1[bso.Q_SLICE, 6:9] = Q
    L1[10:, 9:] = np.eye(5)
    L = bso.both(L1)
    return L, L.T


def maslov_fields(man, res, *, mu: float = 1.0, end_hessian: bool = True,
                  substeps: int = bso.MAGNUS_SUBSTEPS, flow=None) -> dict:
    """The focal times of the solve_bvp extremal ``res`` by the Maslov count.

    Returns ``focal_times`` (in t), ``multiplicities``, ``directions`` (+1 each under the
    strengthened Legendre condition), ``morse_index`` (the crossings in (a, b) with
    multiplicity), ``search`` (the :class:`rollingrobots.maslov.MaslovSearch`, in u = b - t),
    ``start`` (the arc [b - start, b] before the first scanned point, where the end plane's
    vertical part has not left -1 by ``START_TOL``), ``sigma_min_past_start`` (X's least
    singular value, scale-free) and ``isotropy`` (the frame's largest |X^T Y - Y^T X|).
    ``end_hessian=False`` drops the end Hessian S (the flat end), for comparison only.  ``flow``:
    the :class:`rollingrobots.ball.obstacle.second_order.MagnusFlow` of ``res`` if already
    integrated (``substeps`` is then its own).  The scan visits the Magnus grid's nodes (where the
    frame is stored) and only as many other points as the halving and the root search need.
    """
    if flow is None:
        flow = bso.magnus_fields(man, res, mu=mu, substeps=substeps)
    if getattr(flow, "exponents", None) is None:
        raise ValueError("flow has no Magnus exponents (valid: a MagnusFlow of magnus_fields)")
    end = bso.end_condition(man, res.y[:, -1], res.p, mu)
    prob = man.problem(mu)
    a, T, n = man.a, flow.T, bso.N_CHART
    nodes = flow._t
    # the end plane B of the rank test, from its chart (Householder) into the smooth one: the
    # same orthogonal change of basis on dq and dlambda_q
    qb = res.y[bso.Q_SLICE, -1]
    Lh, _ = bso.chart_maps(qb)
    Ls, _ = _chart(qb)
    R = Ls[:bso.NX, :n].T @ Lh                          # (14, 14) orthogonal
    V = R @ end["V"]
    W = np.linalg.svd(V, full_matrices=True)[0][:, V.shape[1]:]
    S = R @ end["S"] @ R.T if end_hessian else np.zeros((n, n))
    B = np.zeros((2 * n, n))
    B[:n, :V.shape[1]], B[n:, V.shape[1]:], B[n:, :V.shape[1]] = V, W, S @ V
    # backward by the inverse Magnus steps, re-orthonormalised at every node
    Einv = expm(-flow.exponents)
    ys = res.sol(a + nodes)
    charts = [_chart(ys[bso.Q_SLICE, k]) for k in range(nodes.size)]
    frames = np.empty((nodes.size, 2 * n, n))
    frames[-1] = maslov.orthonormal_frame(B)
    for k in range(nodes.size - 2, -1, -1):
        frames[k] = maslov.orthonormal_frame(charts[k][1] @ (Einv[k] @ (charts[k + 1][0] @ frames[k + 1])))

    def frame_at(t):
        i = int(np.searchsorted(nodes, t))
        if i < nodes.size and abs(nodes[i] - t) <= 1e-13 * T:
            return frames[i]
        if i >= nodes.size or i == 0:
            raise ValueError(f"t = {t!r} is out of range (valid: 0 <= t <= {T})")
        # one backward Magnus step from node i to t (the same fourth-order formula)
        h = nodes[i] - t
        pts = a + np.array([t + (0.5 - _C) * h, t + (0.5 + _C) * h])
        A1, A2 = np.moveaxis(prob.jacobian(res.sol(pts), man.z_d(pts)), -1, 0)
        Om = 0.5 * h * (A1 + A2) + (np.sqrt(3.0) / 12.0) * h ** 2 * (A2 @ A1 - A1 @ A2)
        _, P = _chart(res.sol(a + t)[bso.Q_SLICE])
        return P @ (expm(-Om) @ (charts[i][0] @ frames[i]))

    search = maslov.maslov_search(lambda u: frame_at(T - u), T, grid=T - nodes, n_uniform=0,
                                  direction=-1)
    found = sorted((T - u if u < T else T, m, d)
                   for u, m, d in zip(search.times, search.multiplicities, search.directions))
    index = sum(m for t, m, _ in found if t < T)        # a crossing at t = 0 is listed as T
    return {"focal_times": [float(t + a) for t, _, _ in found],
            "multiplicities": [int(m) for _, m, _ in found],
            "directions": [int(d) for _, _, d in found],
            "morse_index": int(index), "search": search, "start": float(search.start),
            "sigma_min_past_start": float(np.min(search.sigma_min)),
            "isotropy": float(search.isotropy)}
