"""Second-order conditions of Example 6.3's extremals: focal times, Morse index, local minima.

Problem (22) of Ohsawa (Sec. 6.1) fixes the wheel angles phi and the centre x at both ends and
leaves the attitude R of the sphere free ("the rotational configurations at the end times are
immaterial").  On the whole configuration space SO(3) x S x R^2 the end condition is therefore
partly free: with R(0) = I (the problem is invariant under R -> R S, so fixing R(0) loses
nothing) the end manifold at T is {R free, q = q_T}, its tangent space V = the attitude
directions xi, and the Jacobi fields must end in V x V^perp (the focal version of
:func:`rollingrobots.second_order.conjugate_times`, Bonnard, Caillau & Trelat, ESAIM: COCV 13
(2007), BCT07).

The canonical system on SO(3) x R^4, right-trivialised (R' = hat(omega) R, Ohsawa (9a), the
spatial angular velocity of the generated ``angular_velocity``; mu the spatial costate of R):
in Ohsawa's maximising convention H_c = p . x' + gamma . u + mu . omega - |u|^2/2 with
x' = -A^{R^2}(phi) u (15) and omega = -A^{so(3)}(phi) u (13), so

    u* = b := gamma - A^{R^2 T} p - A^{so(3) T} mu,   H = |b|^2/2,
    q' = (b, -A^{R^2} b),   omega = -A^{so(3)} b,   mu' = omega x mu,
    gamma_k' = b . (d_k A^{R^2 T} p + d_k A^{so(3) T} mu),   p' = 0,

(d_k = d/dphi_k; H is free of R in this trivialisation, so mu' is the coadjoint term alone).
Transversality at the free attitude gives mu(T) = 0, hence mu = 0 all along: the reduced
extremal of (24) with mu = 0 is an extremal of the whole problem, and u* is Ohsawa's.
At mu = 0 the linearised system is block triangular: d mu' = omega x d mu (an orthogonal
transport), and d mu = 0 on every field that ends in V x V^perp.  So the focal times of the
whole problem are the t at which a Jacobi field of (24) with dq(T) = 0 has dq(t) = 0, and the
Morse index (their number with multiplicity, BCT07) is that of the reduced problem with fixed
ends; ``tests/test_ohsawa_optimal.py`` checks both counts and the reduced forward search
(the zeros of det dq(t)/dp(0)) against each other.

Jacobians: the (q, p) block is the generated ``canonical_jacobian`` of
:mod:`rollingrobots.generated.sphero_optimal` (exact at mu = 0, where every term of H that is
quadratic in (q, p) and carries mu vanishes); the blocks in mu and xi are the closed forms
above, with the connection forms and their derivatives in closed form (checked against the
generated ``connection_so3`` and ``connection_r2`` by complex step in the tests).
The Jacobian is evaluated only at mu = 0 (the extremal's) and refuses any other point.
:func:`certify` integrates the same system compiled (:func:`compiled_system`: the closed form of
:func:`full_field` in CasADi symbols, its exact Jacobian and the variational equations in one
call; tests check it against :func:`full_jacobian` and the generated gait Jacobians).

Near t = 0 the Jacobi matrix of this sub-Riemannian problem (two controls, four states,
growth vector (2, 3, 4)) vanishes to order 1 + 1 + 3 + 5 = 10: its sign there is rounding.
The focal search runs backward from T; the search's t_min (the first trusted point of the
arc before T) is refined on the grid T 2^(-j/8) and reported, and below it the certificate is
the theorem that under the strengthened Legendre condition the first conjugate time is
positive (BCT07).  :func:`jacobi_curves` returns the scaled determinant and the smallest singular
value against t for the figure of the second-order chapter.

The direct check, :func:`reduced_hessian_index`: the trapezoidal transcription of (22) (fixed
ends in q; the attitude, which neither cost nor the other states see, left out) at the
extremal sampled on N intervals; the number of negative eigenvalues of its reduced Hessian
(:mod:`rollingrobots.reduced_hessian`) must equal the Morse index on every mesh.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from rollingrobots import reduced_hessian as rh
from rollingrobots import second_order as so
from rollingrobots import second_order_compiled as soc
from rollingrobots.generated import sphero_optimal as gopt
from rollingrobots.so3 import hat
from rollingrobots.sphero.model import SpheroParameters

__all__ = ["T", "END_PROJECTION", "MESHES", "legendre_matrix", "full_field", "full_jacobian",
           "compiled_system", "certify", "jacobi_curves", "transcription_kkt",
           "reduced_hessian_index"]

T = 10.0                  # Example 6.3's horizon
# V: the attitude directions xi of the state (xi, phi1, phi2, x1, x2), free at T
END_PROJECTION = np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0])
# The direct check's meshes: on 100 intervals the costliest extremal of the full multistart
# (10 focal times, the wheels near 70 rad/s) still has ~10 intervals per focal time, and its
# count is already the Jacobi fields' (measured on all 16 extremals); 200 halves h
MESHES = (100, 200)
_REFINE = 8               # t_min refined on T 2^(-j/_REFINE)


def _params(params) -> np.ndarray:
    if not isinstance(params, SpheroParameters):
        raise TypeError(f"params must be SpheroParameters, got {type(params).__name__}")
    return params.as_array()


def _z0(z0) -> np.ndarray:
    z = np.asarray(z0, dtype=float)
    if z.shape != (8,) or not np.all(np.isfinite(z)):
        raise ValueError(f"z0 = {z0!r} is out of range (valid: 8 finite numbers, "
                         f"(phi1, phi2, x1, x2, gamma1, gamma2, p1, p2) at t = 0)")
    return z


@lru_cache(maxsize=None)
def legendre_matrix() -> np.ndarray:
    """H_uu in the book's minimising convention: minus the Hessian of Ohsawa's H_c in u, from
    the SymPy derivation :func:`rollingrobots.sphero.optimal.pontryagin` (the identity)."""
    import sympy as sp

    from rollingrobots.sphero import optimal

    return -np.array(sp.hessian(optimal.pontryagin()["Hc"], optimal.U), dtype=float)


def _connections(phi, pa):
    """A^{so(3)} (3, 2), A^{R^2} (2, 2) of Ohsawa (13)-(14) and their phi-derivatives, in closed
    form: both depend on phi through psi = c (phi1 - phi2) alone (the generated
    ``connection_so3``, ``connection_r2``; tests check values and derivatives against them)."""
    r, rho, h, w, I_s, J = pa
    k, kR, j = rho / (2.0 * h), r * rho / (2.0 * h), J * rho / (2.0 * w * (I_s + J))
    c = I_s * rho / (2.0 * w * (I_s + J))
    psi = c * (phi[0] - phi[1])
    cs, sn = np.cos(psi), np.sin(psi)
    Aso = np.array([[k * cs, k * cs], [k * sn, k * sn], [j, -j]])
    AR = np.array([[kR * sn, kR * sn], [-kR * cs, -kR * cs]])
    dso = np.array([[-k * sn, -k * sn], [k * cs, k * cs], [0.0, 0.0]])
    dR = np.array([[kR * cs, kR * cs], [kR * sn, kR * sn]])
    return Aso, AR, [c * dso, -c * dso], [c * dR, -c * dR]


def full_field(params: SpheroParameters):
    """The canonical system on SO(3) x R^4 (module docstring) as ``field(t, R, q, P)`` for
    :func:`rollingrobots.second_order.jacobi_fields`: P = (mu, gamma, p), returns
    (omega, q', P')."""
    pa = _params(params)

    def field(t, R, q, P):
        mu, gam, pp = P[:3], P[3:5], P[5:7]
        Aso, AR, dAso, dAR = _connections(np.asarray(q[:2], float), pa)
        b = gam - AR.T @ pp - Aso.T @ mu
        om = -Aso @ b
        qd = np.concatenate([b, -AR @ b])
        gd = [b @ (dAR[k].T @ pp + dAso[k].T @ mu) for k in range(2)]
        return om, qd, np.concatenate([np.cross(om, mu), gd, [0.0, 0.0]])
    return field


def full_jacobian(params: SpheroParameters):
    """d(omega, q', P')/d(xi, q, P) at mu = 0 (module docstring): the generated (q, p) block and
    the closed-form blocks in mu; zero in xi (H is free of R)."""
    pa = _params(params)

    def jac(t, R, q, P):
        mu, gam, pp = P[:3], P[3:5], P[5:7]
        if np.any(mu != 0.0):
            raise ValueError(f"mu = {mu.tolist()} is out of range (valid: mu = 0, the costate of "
                             f"the free attitude along the extremal)")
        phi = np.asarray(q[:2], float)
        Aso, AR, dAso, dAR = _connections(phi, pa)
        z = np.concatenate([q, gam, pp])
        b = gopt.optimal_control(z, pa)
        G = gopt.canonical_jacobian(z, pa)        # rows (q', gamma', p'), cols (q, gamma, p)
        A = np.zeros((14, 14))
        # rows: omega 0:3, q' 3:7, mu' 7:10, P' 10:14; cols: xi 0:3, q 3:7, mu 7:10, P 10:14
        A[3:7, 3:7], A[3:7, 10:14] = G[:4, :4], G[:4, 4:]
        A[10:14, 3:7], A[10:14, 10:14] = G[4:, :4], G[4:, 4:]
        db_dq = np.zeros((2, 4))
        for k in range(2):
            db_dq[:, k] = -dAR[k].T @ pp
        db_dP = np.hstack([np.eye(2), -AR.T])
        for k in range(2):
            A[0:3, 3 + k] = -dAso[k] @ b - Aso @ db_dq[:, k]
        A[0:3, 10:14] = -Aso @ db_dP
        A[0:3, 7:10] = Aso @ Aso.T
        A[3:5, 7:10], A[5:7, 7:10] = -Aso.T, AR @ Aso.T
        A[7:10, 7:10] = hat(-Aso @ b)               # d(omega x mu)/d mu = hat(omega)
        for k in range(2):
            A[10 + k, 7:10] = -Aso @ (dAR[k].T @ pp) + dAso[k] @ b
        return A
    return jac


@lru_cache(maxsize=8)
def _compiled(pa: tuple):
    from rollingrobots.sphero.extremals import _field_sx

    return soc.compile_system(_field_sx(pa), 7, group="SO3", trivialisation="right")


def compiled_system(params: SpheroParameters):
    """The canonical system of :func:`full_field` with its variational equations, compiled
    (:func:`rollingrobots.second_order_compiled.compile_system`, CasADi's exact Jacobian at every mu, not
    only at mu = 0; the tests check it against :func:`full_jacobian` and against the generated
    Jacobians of :mod:`rollingrobots.generated.sphero_gait`).  The Jacobi fields of
    :func:`certify` integrate it: the same DOP853 run as with the NumPy field and Jacobian, about
    eight times less CPU."""
    return _compiled(tuple(float(v) for v in _params(params)))


def _flow(params, z0, T_):
    z0 = _z0(z0)
    return so.jacobi_fields(compiled_system(params), z0[:4], np.concatenate([np.zeros(3), z0[4:]]),
                            T_, R0=np.eye(3), trivialisation="right")


def _t_min(flow) -> float:
    """The smallest s on T 2^(-j/8) at which the backward focal matrix is trusted (sigma >
    SIGMA_TOL, the machinery's rule; it checks the value again)."""
    n, T_ = flow.n, flow.T
    W, V = np.eye(n)[:, 3:], np.eye(n)[:, :3]
    B = np.zeros((2 * n, n))
    B[:n, :3], B[n:, 3:] = V, W
    back = np.linalg.solve(flow.fundamental(T_), B)
    best = None
    for s in T_ * 2.0 ** (-np.arange(so._N_GEOMETRIC * _REFINE, _REFINE - 1, -1) / _REFINE):
        J = flow.fundamental(T_ - s) @ back
        sig = np.linalg.svd(J[:n] / np.linalg.norm(J, axis=0), compute_uv=False)[-1]
        if sig > so.SIGMA_TOL:
            best = float(s)
            break
    return best


def _forward(flow, t_min=None):
    """Zeros of the forward focal matrix [dq(t); d mu(t)] over the fields from dp(0) = I: here
    (block triangular at mu = 0) the zeros of det dq(t)/dP(0), the conjugate times from the
    start of the fixed-end reduced problem."""
    n = flow.n
    last = [None, None]

    def fields(t):
        # the search asks for M(t) and then scale(t) at the same t: one evaluation of the fields
        if last[0] is None or last[0] != t:
            last[:] = [t, flow.fundamental(t)[:, n:]]
        return last[1]

    def M(t):
        J = fields(t)
        return np.vstack([J[3:n], J[n:n + 3]])

    def scale(t):
        return np.linalg.norm(fields(t), axis=0)

    return so.find_conjugate_times(M, flow.T, scale=scale, t_min=t_min,
                                   extra_times=flow.steps)


def jacobi_curves(params: SpheroParameters, z0, *, T: float = T) -> dict:
    """The focal search of one extremal against t, for a figure: ``t``, ``scaled_det`` (the
    determinant of the backward focal matrix, columns scaled by their Jacobi fields' norms,
    |det| <= 1), ``sigma_min`` (its smallest singular value), ``focal_times``, ``t_min`` (the
    trusted arc ends T - t_min before T), and the same for the forward search from the start
    (``t_forward``, ``scaled_det_forward``, ``sigma_min_forward``, ``conjugate_times_forward``,
    ``t_min_forward``).  Arrays of the searches' own grids (about 1100 points each)."""
    flow = _flow(params, z0, T)
    return _curves(flow)


def _curves(flow):
    t_min = _t_min(flow)
    back = so.conjugate_times(flow, end_projection=END_PROJECTION, t_min=t_min)
    fwd = _forward(flow)
    return {"t": back.t, "scaled_det": back.scaled_det, "sigma_min": back.sigma_min,
            "focal_times": list(back.times), "multiplicities": list(back.multiplicities),
            "t_min": back.t_min, "t_forward": fwd.t, "scaled_det_forward": fwd.scaled_det,
            "sigma_min_forward": fwd.sigma_min, "conjugate_times_forward": list(fwd.times),
            "multiplicities_forward": list(fwd.multiplicities), "t_min_forward": fwd.t_min}


@lru_cache(maxsize=8)
def _node_functions(r, rho, h, w, I_s, J):
    """CasADi: f, its Jacobian in w = (x, u) and the Hessian of lam . f, mapped over nodes."""
    import casadi as ca

    x, u, lam = ca.SX.sym("x", 4), ca.SX.sym("u", 2), ca.SX.sym("lam", 4)
    c = I_s * rho / (2.0 * w * (I_s + J))
    psi = c * (x[0] - x[1])
    k = r * rho / (2.0 * h)
    # Ohsawa (9c), (15): phi' = u, x' = -A^{R^2}(phi) u (tests check it against the generated one)
    f = ca.vertcat(u[0], u[1], -k * ca.sin(psi) * (u[0] + u[1]), k * ca.cos(psi) * (u[0] + u[1]))
    wv = ca.vertcat(x, u)
    return ca.Function("node", [x, u, lam], [f, ca.jacobian(f, wv), ca.hessian(ca.dot(lam, f), wv)[0]])


def transcription_kkt(params: SpheroParameters, t, X, U) -> dict:
    """H_L and J_g of the trapezoidal transcription of (22) with fixed ends (the defects and cost
    of :func:`rollingrobots.reduced_hessian.trapezoidal`, variables ordered node by node,
    (x_k, u_k)), assembled from its structure: each defect couples two nodes and is affine in
    neither, so H_L is block diagonal, node k's block h-weighted grad^2 L minus
    (h/2)(lam_{k-1} + lam_k) . grad^2 f (``blocks``).  Least-squares multipliers, as there.

    >>> from rollingrobots.sphero import extremals
    >>> P = SpheroParameters.paper()
    >>> t = np.linspace(0.0, 1.0, 5)
    >>> z = extremals.integrate_extremal(P, [0, 0, 0, 0, 1.0, 2.0, 0.5, -0.5], t)
    >>> d = transcription_kkt(P, t, z[:, :4], gopt.optimal_control(z, P.as_array()))
    >>> len(d["blocks"]), d["blocks"][0].shape, d["J_g"].shape
    (5, (6, 6), (24, 30))
    """
    t = np.asarray(t, float)
    N1 = t.size
    X, U = np.reshape(X, (N1, 4)), np.reshape(U, (N1, 2))
    # every node in one call of the mapped function (the same instructions per node as node by
    # node, so the same numbers, without ~2N calls of CasADi's DM interface)
    nodes = _node_functions(*_params(params)).map(N1)
    h = np.diff(t)
    Df = list(np.asarray(nodes(X.T, U.T, np.zeros((4, N1)))[1]).reshape(4, N1, 6).transpose(1, 0, 2))
    m = 6 * N1
    Jg = np.zeros((8 + 4 * (N1 - 1), m))
    Jg[0:4, 0:4] = np.eye(4)
    Jg[4:8, m - 6:m - 2] = np.eye(4)
    E = np.hstack([np.eye(4), np.zeros((4, 2))])
    for k in range(N1 - 1):
        rows = slice(8 + 4 * k, 12 + 4 * k)
        Jg[rows, 6 * k:6 * k + 6] = -E - 0.5 * h[k] * Df[k]
        Jg[rows, 6 * k + 6:6 * k + 12] = E - 0.5 * h[k] * Df[k + 1]
    wt = np.zeros(N1)
    wt[:-1] += 0.5 * h
    wt[1:] += 0.5 * h
    grad = np.zeros(m)
    for k in range(N1):
        grad[6 * k + 4:6 * k + 6] = wt[k] * U[k]          # L = |u|^2 / 2
    from scipy.sparse import csr_matrix
    from scipy.sparse.linalg import spsolve

    Js = csr_matrix(Jg)          # banded: the normal equations are sparse, unlike a dense lstsq
    mult = -spsolve((Js @ Js.T).tocsc(), Js @ grad)
    lam = mult[8:].reshape(N1 - 1, 4)
    comb = np.zeros((N1, 4))
    comb[1:] += -0.5 * h[:, None] * lam            # node k's lam_{k-1} term, then its lam_k term
    comb[:-1] += -0.5 * h[:, None] * lam
    blocks = np.asarray(nodes(X.T, U.T, comb.T)[2]).reshape(6, N1, 6).transpose(1, 0, 2).copy()
    blocks[:, 4, 4] += wt
    blocks[:, 5, 5] += wt
    blocks = list(blocks)
    return {"blocks": blocks, "Df": Df, "h": h, "J_g": Jg, "multipliers": mult,
            "kkt_residual": float(np.max(np.abs(grad + Jg.T @ mult)))}


def _tangent_basis(Df, h):
    """An orthonormal basis of ker J_g, node by node: the control variations dU with
    dX(0) = 0 carried by the linearised defects (each solved for dX_{k+1}) and dX(N) = 0."""
    N1, mu = len(Df), 2 * len(Df)
    I4 = np.eye(4)
    dX = [np.zeros((4, mu))]
    for k in range(N1 - 1):
        E0, E1 = np.zeros((2, mu)), np.zeros((2, mu))
        E0[:, 2 * k:2 * k + 2], E1[:, 2 * k + 2:2 * k + 4] = np.eye(2), np.eye(2)
        rhs = (I4 + 0.5 * h[k] * Df[k][:, :4]) @ dX[k] + 0.5 * h[k] * (Df[k][:, 4:] @ E0
                                                                        + Df[k + 1][:, 4:] @ E1)
        dX.append(np.linalg.solve(I4 - 0.5 * h[k] * Df[k + 1][:, :4], rhs))
    _, s, Vt = np.linalg.svd(dX[-1])
    null = Vt[int(np.sum(s > mu * np.finfo(float).eps * s[0])):].T     # numpy's rank rule
    # node k's rows (dX_k null, dU_k): one product for all states, interleaved node by node
    Z = np.empty((N1, 6, null.shape[1]))
    Z[:, :4] = (np.vstack(dX) @ null).reshape(N1, 4, -1)
    Z[:, 4:] = null.reshape(N1, 2, -1)
    return np.linalg.qr(Z.reshape(6 * N1, -1))[0]


def reduced_hessian_index(params: SpheroParameters, z0, N: int, *, T: float = T) -> dict:
    """Negative eigenvalues of the reduced Hessian of (22)'s trapezoidal transcription on N
    intervals at the extremal through ``z0`` (sampled by DOP853 at rtol 1e-12), with its
    inertia (counted by :func:`rollingrobots.reduced_hessian.inertia` on Z^T H_L Z) and KKT
    residual (O(h^2): the continuous extremal is not the discrete KKT point)."""
    from rollingrobots.sphero import extremals

    if isinstance(N, bool) or int(N) != N or N < 2:
        raise ValueError(f"N = {N!r} is out of range (valid: an integer >= 2)")
    z0 = _z0(z0)
    t = np.linspace(0.0, T, int(N) + 1)
    return _reduced_hessian(params, t, extremals.integrate_extremal(params, z0, t))


def _reduced_hessian(params, t, zt) -> dict:
    """:func:`reduced_hessian_index` at the extremal sampled as zt (N + 1, 8) at the nodes t."""
    N = t.size - 1
    d = transcription_kkt(params, t, zt[:, :4], gopt.optimal_control(zt, _params(params)))
    Z = _tangent_basis(d["Df"], d["h"])
    # Z^T H_L Z with H_L block diagonal: the node blocks applied in one batched product, then
    # one matrix product (not N + 1 rank-6 products: each a BLAS call of its own)
    BZ = np.matmul(np.array(d["blocks"]), Z.reshape(len(d["blocks"]), 6, -1))
    red = Z.T @ BZ.reshape(Z.shape)
    inert = rh.inertia_in_basis(red)          # Z is orthonormal: the same counts as rh.inertia
    return {"N": int(N), "negative": inert[0], "inertia": list(inert), "kkt_residual": d["kkt_residual"]}


def _reduced_hessians(params, z0, T_, meshes) -> list:
    """:func:`reduced_hessian_index` on each mesh, the extremal integrated once: DOP853's steps
    do not depend on its output times, so the samples on the finest mesh that divides by the
    others are the ones each mesh's own run would give."""
    from rollingrobots.sphero import extremals

    meshes = [int(N) for N in meshes]
    finest = max(meshes)
    if any(N < 2 or finest % N for N in meshes):
        return [reduced_hessian_index(params, z0, N, T=T_) for N in meshes]
    t = np.linspace(0.0, T_, finest + 1)
    zt = extremals.integrate_extremal(params, _z0(z0), t)
    return [_reduced_hessian(params, t[::finest // N], zt[::finest // N]) for N in meshes]


def certify(params: SpheroParameters, z0, *, T: float = T, meshes=MESHES) -> dict:
    """The second-order certificate of the Example 6.3 extremal through ``z0``.

    Returns the interface's ``conjugate_times`` (the focal times of the partly free end, t in
    (0, T]), ``morse_index``, ``local_minimum``, with ``legendre_min_eig``, ``t_min`` (the
    trusted search starts T - t_min before T; the short arc is certified by the theorem),
    the forward cross-check (``conjugate_times_forward``, ``t_min_forward``: the zeros of
    det dq(t)/dP(0), same count), ``reduced_hessian_negative_eigenvalues`` (one per mesh of
    ``meshes``), ``method``.
    """
    flow = _flow(params, z0, T)
    curves = _curves(flow)
    grid = np.unique(np.concatenate([flow.steps, np.linspace(0.0, flow.T, 200)]))
    H = legendre_matrix()
    lam, _ = so.legendre(lambda t: H, grid)
    lam_max = float(np.max(np.abs(np.linalg.eigvalsh(H))))
    times = curves["focal_times"]
    index = sum(m for t, m in zip(times, curves["multiplicities"]) if t < flow.T * (1.0 - so.END_RTOL))
    direct = _reduced_hessians(params, z0, T, meshes)
    cert = so.SecondOrder(
        method=f"{so.METHOD}; Jacobian: CasADi's derivative of the closed-form canonical system "
               f"(compiled; equal to the generated (q, p) block and the closed-form attitude "
               f"blocks); partly free end (attitude free at T)",
        legendre_min_eig=lam, conjugate_times=tuple(times), morse_index=int(index),
        local_minimum=bool(lam > so.LEGENDRE_RTOL * lam_max and not times),
        reduced_hessian_negative_eigenvalues=direct[-1]["negative"]).as_dict()
    cert.update({"t_min": curves["t_min"], "multiplicities": curves["multiplicities"],
                 "conjugate_times_forward": curves["conjugate_times_forward"],
                 "t_min_forward": curves["t_min_forward"],
                 "morse_index_forward": int(sum(curves["multiplicities_forward"][i]
                                                for i, t in enumerate(curves["conjugate_times_forward"])
                                                if t < flow.T * (1.0 - so.END_RTOL))),
                 "reduced_hessian": direct})
    return cert
