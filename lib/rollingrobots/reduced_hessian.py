"""The direct check of the second-order conditions: inertia of a transcription's reduced Hessian.

At a KKT point of the transcribed problem  min J(w)  s.t.  g(w) = 0,  the second-order condition
is on the Hessian of the Lagrangian H_L = d^2/dw^2 (J + lambda^T g) restricted to the tangent space
of the constraints, the null space of J_g = dg/dw: with Z an orthonormal basis of it, the point is a
strict local minimum when Z^T H_L Z > 0, and the number of negative eigenvalues of Z^T H_L Z is
the index of the discrete problem (Nocedal & Wright, Numerical Optimization, Ch. 12 for the
second-order conditions, Ch. 16 for the null-space basis).  The transcription's reduced Hessian
is a discretisation of the second variation, so on a fine enough mesh that number is the Morse
index of the extremal: the count of conjugate times in (0, T) (focal times for a free end) that
:mod:`rollingrobots.second_order` finds from the Jacobi fields (Bonnard, Caillau & Trelat,
ESAIM: COCV 13 (2007)).  The two share no code; ``tests/test_second_order.py`` shows them agree
from 20 intervals on for the oscillator, coarser meshes counting late.

:func:`trapezoidal` builds, for the hand-solved examples, the trapezoidal transcription of
:mod:`rollingrobots.direct` (the same defects and cost) with a fixed start and a fixed or free
end, and returns H_L and J_g by CasADi's exact derivatives at given node values, with
least-squares multipliers.

>>> import casadi as ca, numpy as np
>>> x, u = ca.SX.sym("x", 1), ca.SX.sym("u", 1)
>>> # min int (u^2 - x^2)/2, x' = u, x(0) = x(T) = 0, at x = u = 0
>>> def index(T, N=40):
...     d = trapezoidal(f=u, L=(u**2 - x**2) / 2, x=x, u=u,
...                     t=np.linspace(0.0, T, N + 1),
...                     X=np.zeros((N + 1, 1)), U=np.zeros((N + 1, 1)),
...                     x_start=[0.0], x_end=[0.0])
...     return negative_eigenvalues(d["H_L"], d["J_g"])
>>> [index(T) for T in (2.5, 4.5, 8.0)]     # conjugate times pi, 2 pi: index 0, 1, 2
[0, 1, 2]
"""

from __future__ import annotations

import numpy as np

__all__ = ["EIG_RTOL", "inertia", "inertia_in_basis", "inertia_kkt", "negative_eigenvalues",
           "trapezoidal"]

# An eigenvalue of Z^T H_L Z with |lambda| <= EIG_RTOL max|lambda| counts as zero.  H_L is CasADi's
# exact Hessian and Z an SVD basis, so the reduced Hessian is exact to ~1e-14 relative; its
# eigenvalues are all O(h) (h-weighted sums of the cost), and for the oscillator with T within
# 0.16 of a conjugate time the smallest is still 0.045 of the largest on 20 to 160 intervals: 1e-10
# lies far below either margin, it declares zero only what is zero to rounding.
EIG_RTOL = 1e-10


def _matrix(a, name):
    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"{name} has shape {arr.shape} (valid: a 2-D array)")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} has a NaN or inf entry (valid: finite numbers)")
    return arr


def inertia(H_L, J_g):
    """(negative, zero, positive) eigenvalue counts of Z^T H_L Z, Z an orthonormal basis of ker J_g.

    The null space is that of the SVD, with numpy's rank tolerance (max(shape) eps s_max, Press
    et al., Numerical Recipes, Sec. 2.6); zero eigenvalues are those within :data:`EIG_RTOL`.

    >>> import numpy as np
    >>> # on ker J_g = span(e1): +1
    >>> inertia(np.diag([1.0, -1.0]), np.array([[0.0, 1.0]]))
    (0, 0, 1)
    """
    H = _matrix(H_L, "H_L")
    J = _matrix(J_g, "J_g")
    if H.shape[0] != H.shape[1] or J.shape[1] != H.shape[0]:
        raise ValueError(f"H_L {H.shape} and J_g {J.shape} (valid: H_L (m, m), J_g (k, m))")
    if J.shape[0] == 0:
        Z = np.eye(H.shape[0])
    else:
        _, s, Vt = np.linalg.svd(J)
        rank = int(np.sum(s > max(J.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)))
        Z = Vt[rank:].T
    if Z.shape[1] == 0:
        return 0, 0, 0
    lam = np.linalg.eigvalsh(Z.T @ (0.5 * (H + H.T)) @ Z)
    tol = EIG_RTOL * max(float(np.max(np.abs(lam))), np.finfo(float).tiny)
    return int(np.sum(lam < -tol)), int(np.sum(np.abs(lam) <= tol)), int(np.sum(lam > tol))


def inertia_in_basis(H_reduced):
    """(negative, zero, positive) eigenvalue counts of a reduced Hessian Z^T H_L Z that the caller
    formed with its own basis Z of ker J_g (full column rank, not necessarily orthonormal: e.g. by
    eliminating the states of a transcription, cheaper than :func:`inertia`'s SVD on a fine mesh).
    By Sylvester's law of inertia the counts do not depend on the basis; zero is within
    :data:`EIG_RTOL` of the largest |eigenvalue|, as in :func:`inertia`.

    >>> import numpy as np
    >>> Z = np.array([[2.0], [0.0]])         # ker [0, 1] with a basis of length 2
    >>> inertia_in_basis(Z.T @ np.diag([-1.0, 5.0]) @ Z)
    (1, 0, 0)
    """
    Hr = _matrix(H_reduced, "H_reduced")
    if Hr.shape[0] != Hr.shape[1]:
        raise ValueError(f"H_reduced has shape {Hr.shape} (valid: square (m, m))")
    if Hr.shape[0] == 0:
        return 0, 0, 0
    lam = np.linalg.eigvalsh(0.5 * (Hr + Hr.T))
    tol = EIG_RTOL * max(float(np.max(np.abs(lam))), np.finfo(float).tiny)
    return int(np.sum(lam < -tol)), int(np.sum(np.abs(lam) <= tol)), int(np.sum(lam > tol))


def inertia_kkt(H_L, J_g):
    """(negative, zero, positive) eigenvalue counts of the reduced Hessian Z^T H_L Z, as
    :func:`inertia`, from the inertia of the KKT matrix K = [[H_L, J_g^T], [J_g, 0]] instead of a
    null-space basis: for J_g (m, n) of full row rank m, In(K) = In(Z^T H_L Z) + (m, 0, m)
    (Gould, Math. Programming 32 (1985); Nocedal & Wright, Numerical Optimization, Thm. 16.3).
    K of a transcription is sparse with a narrow band once its rows are put in reverse
    Cuthill-McKee order (a symmetric permutation, which keeps the inertia: Sylvester), so its
    eigenvalues come from LAPACK's banded symmetric solver in O(n b^2) instead of the SVD's
    O(n^3): seconds on meshes where :func:`inertia` takes minutes.  Zero is within
    :data:`EIG_RTOL` of the largest |eigenvalue| of K.  Raises ValueError when J_g is not of full
    row rank (the shift by m needs it), naming its rank.

    >>> import numpy as np
    >>> inertia_kkt(np.diag([1.0, -1.0]), np.array([[0.0, 1.0]]))      # on span(e1): +1
    (0, 0, 1)
    >>> inertia_kkt(np.diag([-1.0, -1.0, 2.0]), np.array([[1.0, 0.0, 0.0]]))
    (1, 0, 1)
    """
    from scipy import sparse
    from scipy.linalg import eigvals_banded
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    H = _matrix(H_L, "H_L")
    J = _matrix(J_g, "J_g")
    n, m = H.shape[0], J.shape[0]
    if H.shape[0] != H.shape[1] or J.shape[1] != n:
        raise ValueError(f"H_L {H.shape} and J_g {J.shape} (valid: H_L (m, m), J_g (k, m))")
    Js = sparse.csr_matrix(J)
    if m:
        from scipy.sparse.linalg import splu

        # full row rank: J J^T is then nonsingular (its sparse LU has no zero pivot)
        try:
            piv = np.abs(splu(sparse.csc_matrix(Js @ Js.T), permc_spec="COLAMD").U.diagonal())
        except RuntimeError:                  # SuperLU: "Factor is exactly singular"
            piv = np.zeros(1)
        if piv.min() <= max(m, n) * np.finfo(float).eps * piv.max():
            raise ValueError(f"J_g ({m} x {n}) is rank deficient (least pivot of J J^T "
                             f"{piv.min():.3g}, largest {piv.max():.3g}): inertia_kkt needs "
                             f"full row rank; use inertia")
    K = sparse.bmat([[sparse.csr_matrix(0.5 * (H + H.T)), Js.T], [Js, None]], format="csr")
    p = reverse_cuthill_mckee(K, symmetric_mode=True)
    Kp = K[p][:, p].tocoo()
    low = Kp.row - Kp.col
    b = int(max(low.max(initial=0), 0))
    band = np.zeros((b + 1, n + m))
    keep = low >= 0
    band[low[keep], Kp.col[keep]] = Kp.data[keep]
    lam = eigvals_banded(band, lower=True)
    tol = EIG_RTOL * max(float(np.max(np.abs(lam))), np.finfo(float).tiny)
    neg, zero, pos = int(np.sum(lam < -tol)), int(np.sum(np.abs(lam) <= tol)), int(np.sum(lam > tol))
    return neg - m, zero, pos - m


def negative_eigenvalues(H_L, J_g) -> int:
    """The number of negative eigenvalues of the reduced Hessian Z^T H_L Z (see :func:`inertia`).

    >>> import numpy as np
    >>> negative_eigenvalues(np.diag([-1.0, -1.0, 2.0]), np.array([[1.0, 0.0, 0.0]]))
    1
    """
    return inertia(H_L, J_g)[0]


def trapezoidal(*, f, L, x, u, t, X, U, x_start, x_end=None):
    """H_L, J_g at nodes (X, U) of the trapezoidal transcription of min int L, x' = f(x, u).

    ``f``, ``L``: CasADi SX expressions of the symbols ``x`` (nx) and ``u`` (nu); ``t`` (N + 1)
    increasing nodes; ``X`` (N + 1, nx), ``U`` (N + 1, nu) the extremal sampled at them;
    ``x_start`` and ``x_end`` the fixed ends (``x_end=None``: a free end).  Returns a dict with
    ``H_L``, ``J_g``, the least-squares ``multipliers`` and ``kkt_residual`` = max |grad J +
    J_g^T lambda| (O(h^2) when (X, U) is the continuous extremal, 0 at the discrete one).
    """
    import casadi as ca

    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 3 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"t = {t!r} is out of range (valid: at least 3 finite increasing nodes)")
    N1, nx, nu = t.size, x.numel(), u.numel()
    X = _matrix(np.reshape(X, (N1, nx)), "X")
    U = _matrix(np.reshape(U, (N1, nu)), "U")
    Xs, Us = ca.SX.sym("X", nx, N1), ca.SX.sym("U", nu, N1)
    F = ca.Function("f", [x, u], [f])
    Lf = ca.Function("L", [x, u], [L])
    h = np.diff(t)
    J, g = 0, [Xs[:, 0] - ca.DM(np.ravel(x_start))]
    if x_end is not None:
        g.append(Xs[:, -1] - ca.DM(np.ravel(x_end)))
    for k in range(N1 - 1):            # the defects and the cost of rollingrobots.direct
        fk, fk1 = F(Xs[:, k], Us[:, k]), F(Xs[:, k + 1], Us[:, k + 1])
        g.append(Xs[:, k + 1] - Xs[:, k] - 0.5 * h[k] * (fk + fk1))
        J += 0.5 * h[k] * (Lf(Xs[:, k], Us[:, k]) + Lf(Xs[:, k + 1], Us[:, k + 1]))
    w = ca.vertcat(ca.reshape(Xs, -1, 1), ca.reshape(Us, -1, 1))
    g = ca.vertcat(*g)
    lam = ca.SX.sym("lam", g.numel())
    fun = ca.Function("kkt", [w, lam], [ca.gradient(J, w), ca.jacobian(g, w),
                                        ca.hessian(J + ca.dot(lam, g), w)[0]])
    w0 = np.concatenate([X.T.ravel(order="F"), U.T.ravel(order="F")])
    grad, Jg, _ = (np.array(a) for a in fun(w0, np.zeros(g.numel())))
    mult = -np.linalg.lstsq(Jg.T, grad.ravel(), rcond=None)[0]
    HL = np.array(fun(w0, mult)[2])
    return {"H_L": HL, "J_g": Jg, "multipliers": mult,
            "kkt_residual": float(np.max(np.abs(grad.ravel() + Jg.T @ mult)))}
