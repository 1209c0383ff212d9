"""The derivatives IPOPT asks of the trapezoidal transcription of :mod:`rollingrobots.direct`,
assembled node by node from the model's own small functions.

The transcription's constraint Jacobian and its Lagrangian's Hessian are block sparse: the defect

    d_k = x_{k+1} - x_k - h_k/2 (f(x_k, u_k, w_k) + f(x_{k+1}, u_{k+1}, w_{k+1}))

involves the nodes k and k+1 only, and in the Lagrangian sigma J + sum_k mu_k^T d_k + nu^T b(x_0, x_N)
the second derivatives at node k come from one function of that node,

    sigma c_k L(x_k, u_k, w_k) + v_k^T f(x_k, u_k, w_k),   c_k = (h_{k-1} + h_k)/2,
    v_k = -(h_k mu_k + h_{k-1} mu_{k-1})/2   (h_{-1} = h_N = 0),

plus the boundary term's, which couples x_0 and x_N.  So both matrices are built from CasADi's
exact derivatives of f and L at one node (SX functions, mapped over the nodes), placed by a
constant sparse matrix.  CasADi's own derivatives of the whole MX graph are the same numbers up
to rounding (tests/test_direct_derivatives.py compares them).  The two node functions are
compiled (:func:`rollingrobots.compiled.jit`, once per kernel), which makes them several times
cheaper to evaluate: their evaluation is most of an IPOPT solve's time on the book's meshes
(the ball's node Hessian has 28 926 instructions).  They are set up in a fraction of a second,
where expanding the whole graph to SX takes seconds at every solve.

Variables and constraints are ordered as :func:`rollingrobots.direct.solve_trapezoidal` orders
them: z = (x_0, ..., x_N, u_0, ..., u_N), g = (d_0, ..., d_{N-1}, b).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import sparse

from rollingrobots.compiled import jit

__all__ = ["structured_derivatives"]


def _nonzeros(M):
    """The structural nonzeros of a CasADi matrix as a column, in its (column-major) order."""
    import casadi as ca

    nz = M.nnz()
    return ca.reshape(M.nz[:], nz, 1) if nz else type(M).zeros(0, 1)


def _placed(rows, cols, weights, sources, shape, n_sources, upper=False):
    """(CasADi sparsity, DM A) such that the nonzeros of the matrix, in the sparsity's order, are
    A @ v for the vector v of the sources: entry (rows[i], cols[i]) gets weights[i] * v[sources[i]],
    repeated entries summed.  ``upper`` keeps the entries with row <= col only (the triangle IPOPT
    takes of a symmetric matrix)."""
    import casadi as ca

    rows, cols = np.asarray(rows, np.int64), np.asarray(cols, np.int64)
    weights, sources = np.asarray(weights, float), np.asarray(sources, np.int64)
    if upper:
        keep = rows <= cols
        rows, cols, weights, sources = rows[keep], cols[keep], weights[keep], sources[keep]
    # the pattern in CasADi's column-major (CCS) order: entries sorted by (col, row)
    key = cols * shape[0] + rows
    uniq, slot = np.unique(key, return_inverse=True)
    pr, pc = (uniq % shape[0]).astype(np.int64), (uniq // shape[0]).astype(np.int64)
    sp = ca.Sparsity.triplet(int(shape[0]), int(shape[1]), pr.tolist(), pc.tolist())
    A = sparse.csc_matrix((weights, (slot, sources)), shape=(uniq.size, n_sources))
    A.sum_duplicates()                            # canonical: sorted row indices, no repeats
    # the DM straight from the compressed columns (CasADi's own layout): converting the SciPy
    # matrix took a tenth of a second on the book's meshes
    pattern = ca.Sparsity(A.shape[0], A.shape[1], A.indptr.tolist(), A.indices.tolist())
    return sp, ca.DM(pattern, A.data)


def _indices(nx, nu, N1):
    """(node(k), ends): the z-indices of (x_k, u_k) at node k, and of (x_0, x_N)."""
    def node(k):
        return np.concatenate([k * nx + np.arange(nx), nx * N1 + k * nu + np.arange(nu)]).astype(np.int64)

    return node, np.concatenate([np.arange(nx), (N1 - 1) * nx + np.arange(nx)]).astype(np.int64)


@lru_cache(maxsize=16)
def _jacobian_layout(nx, nu, h, dr, dc, nb, br, bc):
    """(sparsity, A) of the constraint Jacobian: its nonzeros are A @ (df/d(x, u) at each node's
    nonzeros, 1, the boundary Jacobian's nonzeros).  The same for every solve on one mesh (kept)."""
    h, dr, dc, br, bc = (np.asarray(v) for v in (h, dr, dc, br, bc))
    N = h.size
    N1, ndf = N + 1, dr.size
    node, ends = _indices(nx, nu, N1)
    rows, cols, wts, src = [], [], [], []
    one = ndf * N1                                # the index of the constant 1 in the sources
    for k in range(N):
        r0 = k * nx
        for j, sgn in ((k, -1.0), (k + 1, 1.0)):             # +-I from x_{k+1} - x_k
            rows.append(r0 + np.arange(nx)), cols.append(j * nx + np.arange(nx))
            wts.append(np.full(nx, sgn)), src.append(np.full(nx, one))
            # -h_k/2 df/d(x, u) at node j
            rows.append(r0 + dr), cols.append(node(j)[dc])
            wts.append(np.full(ndf, -0.5 * h[k])), src.append(j * ndf + np.arange(ndf))
    rows.append(nx * N + br), cols.append(ends[bc])
    wts.append(np.ones(br.size)), src.append(one + 1 + np.arange(br.size))
    return _placed(np.concatenate(rows), np.concatenate(cols), np.concatenate(wts),
                   np.concatenate(src), (nx * N + nb, nx * N1 + nu * N1), one + 1 + br.size)


@lru_cache(maxsize=16)
def _hessian_layout(nx, nu, N1, hr, hc, hbr, hbc):
    """(sparsity, B) of the Lagrangian's Hessian (upper triangle): its nonzeros are B @ (each
    node's Hessian nonzeros, the boundary term's).  The same for every solve on one mesh (kept)."""
    hr, hc, hbr, hbc = (np.asarray(v, np.int64) for v in (hr, hc, hbr, hbc))
    nh = hr.size
    node, ends = _indices(nx, nu, N1)
    rows, cols, wts, src = [], [], [], []
    for k in range(N1):
        rows.append(node(k)[hr]), cols.append(node(k)[hc])
        wts.append(np.ones(nh)), src.append(k * nh + np.arange(nh))
    rows.append(ends[hbr]), cols.append(ends[hbc])
    wts.append(np.ones(hbr.size)), src.append(nh * N1 + np.arange(hbr.size))
    # a node's triangle keeps its order in z (x_k before u_k, x_0 before x_N), so its entries
    # land in the upper triangle; the filter only guards that
    nz = nx * N1 + nu * N1
    return _placed(np.concatenate(rows), np.concatenate(cols), np.concatenate(wts),
                   np.concatenate(src), (nz, nz), nh * N1 + hbr.size, upper=True)


#: node functions by the model they were derived from (the serialisation of f and L): the
#: solves of one kernel transcribe a few models many times, and differentiating the ball's
#: node Hessian, then serialising it for :func:`rollingrobots.compiled.jit`'s key, took about a
#: second at every solve
_node_cache: dict = {}


def _node_functions(f, L, x, u, w):
    """((rows, cols, df/d(x, u)), (rows, cols, triu Hessian of a L + v.f in (x, u))): the node
    functions (compiled), their outputs the structural nonzeros of those patterns."""
    import casadi as ca

    key = ca.Function("fl", [x, u, w], [f, L]).serialize()
    if key not in _node_cache:
        xu = ca.vertcat(x, u)
        Df = ca.jacobian(f, xu)
        dr, dc = Df.sparsity().get_triplet()
        a, vk = ca.SX.sym("a"), ca.SX.sym("v", x.numel())
        Hn = ca.triu(ca.hessian(a * L + ca.dot(vk, f), xu)[0])
        hr, hc = Hn.sparsity().get_triplet()
        _node_cache[key] = ((dr, dc, jit(ca.Function("df", [x, u, w], [_nonzeros(Df)]))),
                            (hr, hc, jit(ca.Function("hn", [x, u, w, a, vk], [_nonzeros(Hn)]))))
    return _node_cache[key]


def structured_derivatives(*, f, L, x, u, w, t, W, boundary, X, U, z, g):
    """``jac_g`` and ``hess_lag`` Functions for :func:`casadi.nlpsol` (its options of those names)
    of the transcription with dynamics ``f`` and running cost ``L`` (SX expressions of ``x``,
    ``u``, ``w``), nodes ``t`` (N + 1), per-node inputs ``W`` ((N + 1, nw) array), boundary
    equalities ``boundary(x_0, x_N)``, on the MX variables ``X`` (nx, N + 1) and ``U``
    (nu, N + 1) whose columns stacked form ``z``, with constraints ``g`` (MX, the defects then the
    boundary equalities).  Signatures as CasADi's own: jac_g (x, p) -> (g, jac_g_x), hess_lag
    (x, p, lam_f, lam_g) -> (triu_hess_gamma_x_x).
    """
    import casadi as ca

    t = np.asarray(t, float)
    N1 = t.size
    N = N1 - 1
    nx, nu, nw = x.numel(), u.numel(), w.numel()
    nz = nx * N1 + nu * N1
    h = np.diff(t)
    Wdm = ca.DM(np.asarray(W, float).reshape(N1, nw).T)

    # --- constraint Jacobian: the defects' blocks from df/d(x, u) at each node ----------------
    (dr, dc, Dfun), (hr, hc, Hfun) = _node_functions(f, L, x, u, w)
    Dmap = Dfun.map(N1)
    # the boundary rows, from the boundary function's own Jacobian in (x_0, x_N) (MX: the
    # callable is written for the MX variables of rollingrobots.direct)
    xa, xb = ca.MX.sym("xa", nx), ca.MX.sym("xb", nx)
    bnd = boundary(xa, xb)
    nb = bnd.numel()
    Jb = ca.jacobian(bnd, ca.vertcat(xa, xb))
    br, bc = Jb.sparsity().get_triplet()
    Jb_fun = ca.Function("jb", [xa, xb], [_nonzeros(Jb)])
    jsp, A = _jacobian_layout(nx, nu, tuple(h), tuple(dr), tuple(dc), nb, tuple(br), tuple(bc))
    zs, ps = ca.MX.sym("x", nz), ca.MX.sym("p", 0)
    Xz = ca.reshape(zs[: nx * N1], nx, N1)
    Uz = ca.reshape(zs[nx * N1:], nu, N1)
    gz = ca.Function("g", [z], [g])(zs)
    v = ca.vertcat(ca.vec(Dmap(Xz, Uz, Wdm)), 1, Jb_fun(Xz[:, 0], Xz[:, -1]))
    jac_g = ca.Function("nlp_jac_g", [zs, ps], [gz, ca.MX(jsp, ca.mtimes(A, v))],
                        ["x", "p"], ["g", "jac_g_x"])

    # --- Lagrangian Hessian: one node function, the boundary term apart ----------------------
    Hmap = Hfun.map(N1)
    lb = ca.MX.sym("lb", nb)
    Hb = ca.triu(ca.hessian(ca.dot(lb, bnd), ca.vertcat(xa, xb))[0])
    hbr, hbc = Hb.sparsity().get_triplet()
    Hb_fun = ca.Function("hb", [xa, xb, lb], [_nonzeros(Hb)])
    hsp_all, B = _hessian_layout(nx, nu, N1, tuple(hr), tuple(hc), tuple(hbr), tuple(hbc))
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nx * N + nb)
    M = ca.reshape(lam_g[: nx * N], nx, N)
    Mh = M * ca.repmat(ca.DM(h).T, nx, 1)
    V = -0.5 * (ca.horzcat(Mh, ca.DM.zeros(nx, 1)) + ca.horzcat(ca.DM.zeros(nx, 1), Mh))
    c = np.zeros(N1)                              # the trapezoidal weights c_k of L_k in J
    c[:-1] += h / 2
    c[1:] += h / 2
    Arow = lam_f * ca.DM(c).T
    vals = ca.vertcat(ca.vec(Hmap(Xz, Uz, Wdm, Arow, V)),
                      Hb_fun(Xz[:, 0], Xz[:, -1], lam_g[nx * N:]))
    hess = ca.Function("nlp_hess_l", [zs, ps, lam_f, lam_g], [ca.MX(hsp_all, ca.mtimes(B, vals))],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return jac_g, hess
