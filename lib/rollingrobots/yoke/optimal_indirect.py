"""Pontryagin on the Lie group for the yoke robot's least-effort maneuver, and its second-order checks.

The direct method (:mod:`rollingrobots.yoke.optimal`, trapezoidal collocation of Fiori's (110) with
the shell's attitude as a quaternion) gives a KKT point; this module has the indirect method's
canonical system on the Lie group and the direct second-order check.

**The canonical equations.**  The state is (R, y): the shell's attitude R = R_S in SO(3) and
y = (theta_Y, theta_P, omega_S (3), theta_Y', theta_P', x, y) in R^9, with R' = R [[omega_S]] and
y' = g(R, y, u) ((110) solved for the accelerations, and the rolling constraint; g depends on R
through gamma = R^T e_z and through w = R omega_S).  The costate is left-trivialised, as the book's
Lie-group integrators trivialise the velocity: mu in R^3 pairs with xi in R Exp(xi), p in R^9 with
dy.  With H(R, y, mu, p, u) = |u|^2 + mu . omega_S + p . g(R, y, u) (normal extremal, minimised in u),
Pontryagin's principle on T*SO(3) x T*R^9 reads

    R' = R [[omega_S]],    y' = H_p,
    mu' = mu x omega_S - D_R H,       D_R H . xi = d/ds H(R Exp(s xi), ...) at s = 0,
    p'  = -H_y,

(the Euler-Poincare form of the costate equation: ad*_omega mu = mu x omega, as for the heavy top's
Pi' = Pi x Omega + m g l Gamma x chi), with u eliminated by H_u = 2 u + g_u^T p = 0: g is affine in
u (the torques enter (110) linearly, through Q), so u* = -g_u^T p / 2 and H_uu = 2 I (the strengthened
Legendre condition holds with least eigenvalue 2 in either pairing of (85)).  That elimination is
valid while the motors' bound |tau| <= tau_max is inactive (the book's maneuver peaks at 0.12 of
0.5 N m).  With an active bound the minimiser is u* = clip(-g_u^T p / 2, -tau_max, tau_max) (H is
separable in the two torques), the extremal has saturated arcs and switching times, the
Hamiltonian is no longer smooth, and neither a shooting on this system nor the Jacobi fields of a
regular Hamiltonian apply (the second variation then lives on the unsaturated arcs).

**The ends.**  At t = 0 everything is fixed (R = I, y = 0).  At T the maneuver fixes rest and the
position, c(R, y) = (omega_S, theta_Y', theta_P', x - x_T, y - y_T, (R R_Y R_P e_z)_{x,y}) = 0
(9 conditions, the pendulum hanging), and leaves free what these allow: a 3-dimensional end
manifold M in the (R, theta_Y, theta_P) directions (the shell's attitude and heading, with the joint
angles that keep the pendulum plumb).  Transversality: (mu, p)(T) = C^T nu, C = dc in the
trivialised chart (9 x 12, ``canonical_system(man)["C"]``), nu in R^9.  The Jacobi fields of the
focal test end in the tangent space V = ker C and, differentiating the transversality along a
family of extremals, dp(T) = S dx(T) + C^T dnu with S = d/dx [C(x)^T nu] in the chart of the
variations (R varied as R Exp(xi); ``canonical_system(man)["S"]``): the ``end_hessian`` of
:func:`rollingrobots.second_order.conjugate_times`, whose group block is not symmetric.

The costates of IPOPT's multipliers (lambda = -mu of the defects,
:func:`rollingrobots.direct.costate_estimate`) map to the trivialisation by
mu_i = lambda_q . (q * (0, e_i)) / 2 (:func:`costates_from_multipliers`).  The Jacobian of the
canonical system is CasADi's exact derivative of the generated (110)
(:mod:`rollingrobots.generated.yoke_casadi`), with the trivialised chart taken through the
quaternion q * e(xi), e(xi) = (1 - |xi|^2/8, xi/2), exact to second order at xi = 0 (what first and
second derivatives there need).

**The indirect confirmation**, :func:`shoot` and :func:`confirm`: a single shooting over the 10 s
did not get going (integrated from the multipliers' costates, the extremal had not reached T after
minutes; presumably the friction, which damps the state, makes the adjoint grow and magnifies the
multipliers' small errors at t = 0); multiple shooting on 20 intervals, unknowns p(0), the state and
costate at the inner nodes (R_j = R^_j Exp(xi_j)) and nu, equations the jumps at the nodes, the
9 end conditions and the transversality, Newton with each interval's Jacobi fields as the
Jacobian, from IPOPT's states and costates: on the book's task 3 steps to a residual of 8e-14.

**The Jacobi half of the second-order check**, :func:`riccati_certificate`.  The rank test of
the Jacobi fields (:func:`rollingrobots.second_order.conjugate_times`) fails here: composed over
the intervals, the backward fields lose their independence (each interval's fundamental matrix
has a condition number of ~4e5, the product over 20 of them ~1e111: the friction damps the
state and makes the costate grow), the least singular value falls to 1e-11 and the test
reports spurious focal times.  The plane the fields span is well defined all the same, and its
graph dp = K dx solves the matrix Riccati equation, integrated backward from the end
(:func:`rollingrobots.riccati.riccati`), which carries the plane and not a basis of it.
The end manifold enters as the penalised end K(T) = S + c_pen C^T C: the second variation with
that terminal term equals the constrained one on the end's tangent space, so a bounded K on
[0, T] for one c_pen certifies that the constrained second variation is positive definite: no
focal time in (0, T], Morse index 0 (the argument is in that function's docstring).  The
plane must be Lagrangian for the left-trivialised symplectic form, K - K^T = hat(mu) (+) 0: S
from CasADi satisfies it at T to rounding (the antisymmetric part of S is what makes it so),
and the integrated K keeps it (a check the integration does not impose).

**The direct second-order check**, :func:`reduced_hessian_inertia`: the inertia of the
transcription's Hessian of the Lagrangian on the null space of its constraint Jacobian (Nocedal &
Wright, Ch. 12), with the basis from eliminating the states (the defects fix X given u) and then
the 9 end rows; Sylvester's law of inertia makes the count the basis's.
"""

from __future__ import annotations

import numpy as np

from rollingrobots import so3
from rollingrobots.compiled import Buffered, jit
from rollingrobots.yoke import optimal as O

__all__ = ["NY", "canonical_system", "costates_from_multipliers", "reduced_hessian_inertia", "shoot",
           "confirm", "RICCATI_PENALTIES", "riccati_certificate"]

NY = 9                   # y = (theta_Y, theta_P, omega_S, theta_Y', theta_P', x, y)
N = 3 + NY               # the group's dimension plus y's: the Jacobi fields' chart


def _qmul(a, b):
    """Hamilton product (scalar first) of CasADi or NumPy quaternions: R(a * b) = R(a) R(b)."""
    import casadi as ca

    return ca.vertcat(a[0] * b[0] - ca.dot(a[1:4], b[1:4]),
                      a[0] * b[1:4] + b[0] * a[1:4] + ca.cross(a[1:4], b[1:4]))


def _near_identity(v):
    """The quaternion of Exp(v) to second order, (1 - |v|^2/8, v/2): its value and first and second
    derivatives at v = 0 are Exp's."""
    import casadi as ca

    return ca.vertcat(1 - ca.dot(v, v) / 8, v / 2)


def _jacobian_from_hessian(Hz, zeta, y, mu, p):
    """The Jacobian of the field (omega, H_p, mu x omega - D_R H, -H_y) in (eta, y, mu, p) from
    the Hessian of H*(R Exp(zeta), y, mu, p) in w = (zeta, y, mu, p) at zeta = 0, h its Hessian
    and g its gradient: rows H_p and -H_y are rows of h; D_R H is the zeta-gradient taken at
    R Exp(eta) and varied in eta, and Exp(eta) Exp(xi) = Exp(eta + xi + eta x xi / 2 + ...)
    (Baker-Campbell-Hausdorff on so(3)) makes its eta-derivative h_zz + hat(g_z) / 2, not the
    symmetric h_zz.  The same matrix as the Jacobian of the field (tests/test_fiori_optimal.py
    compares them), in ~20 % fewer instructions of CasADi's virtual machine (a symmetric Hessian
    and one common subexpression pass): the Jacobi fields and the Riccati equation evaluate it
    ~50 000 times."""
    import casadi as ca

    z0 = ca.DM.zeros(3)
    h, g = (ca.substitute(e, zeta, z0) for e in ca.hessian(Hz, ca.vertcat(zeta, y, mu, p)))
    omega = y[2:5]
    J = ca.SX.zeros(2 * N, 2 * N)
    J[0:3, 5:8] = ca.DM.eye(3)                              # omega = y[2:5]
    J[3:12, :] = h[15:24, :]                                # y' = H_p
    J[12:15, :] = -h[0:3, :]                                # mu' = mu x omega - D_R H
    J[12:15, 0:3] = -(h[0:3, 0:3] + 0.5 * ca.skew(g[0:3]))
    J[12:15, 5:8] += ca.skew(mu)
    J[12:15, 12:15] += -ca.skew(omega)
    J[15:24, :] = -h[3:12, :]                               # p' = -H_y
    return ca.cse(J)


def canonical_system(man: O.Maneuver) -> dict:
    """CasADi functions of (q, y, mu, p) (q any unit quaternion of R): ``field`` (omega, y', mu', p')
    (24), ``jacobian`` its derivative in (xi, y, mu, p) (24 x 24, R varied as R Exp(xi)), ``u``
    u* = -g_u^T p / 2, ``H`` the Hamiltonian at u*, ``H_uu``; of (q, y): ``end`` c (9) and ``C``
    its derivative (9 x 12); of (q, y, nu): ``S`` = d/d(xi, y) [C^T nu] (12 x 12)."""
    if "canonical" in man._cache:
        return man._cache["canonical"]
    import casadi as ca

    from rollingrobots.generated import yoke_casadi as C

    x, u, f, L = O.control_system(man)
    F = ca.Function("F", [x, u], [f, L])
    q, eta, xi = ca.SX.sym("q", 4), ca.SX.sym("eta", 3), ca.SX.sym("xi", 3)
    y, mu, p, nu = ca.SX.sym("y", NY), ca.SX.sym("mu", 3), ca.SX.sym("p", NY), ca.SX.sym("nu", 9)
    zero3 = ca.DM.zeros(3)
    qq = _qmul(_qmul(q, _near_identity(eta)), _near_identity(xi))   # R Exp(eta) Exp(xi)
    fx, Lx = F(ca.vertcat(qq, y), u)
    H = Lx + ca.dot(mu, y[2:5]) + ca.dot(p, fx[4:13])
    # H is quadratic in u (L = |u|^2, g affine in u), so its Taylor polynomial at u = 0 is H itself
    # and u* = -H_uu^-1 H_u(0) is exact; H* is built from it without substituting u* into g
    H_uu = ca.substitute(ca.hessian(H, u)[0], u, ca.DM.zeros(2))
    H_u0 = ca.substitute(ca.gradient(H, u), u, ca.DM.zeros(2))
    ustar = -ca.solve(H_uu, H_u0)
    Hs = ca.substitute(H, u, ca.DM.zeros(2)) + 0.5 * ca.dot(H_u0, ustar)
    grad = ca.substitute(ca.gradient(Hs, ca.vertcat(xi, y, mu, p)), xi, zero3)
    omega = y[2:5]
    # (omega, y' = H_p, mu' = mu x omega - D_R H, p' = -H_y)
    field = ca.vertcat(omega, grad[15:24], ca.cross(mu, omega) - grad[0:3], -grad[3:12])
    jac = _jacobian_from_hessian(ca.substitute(Hs, xi, zero3), eta, y, mu, p)

    def sub0(e):
        return ca.substitute(ca.substitute(e, xi, zero3), eta, zero3)

    def at0(e):
        return ca.substitute(e, xi, zero3)
    args = [q, y, mu, p]
    xT, yT = man.target
    c = ca.vertcat(y[2:7], y[7] - xT, y[8] - yT, C.pendulum_axis(qq, y[0:2])[0:2])
    Cj = ca.jacobian(c, ca.vertcat(xi, y))
    grad_nu = at0(ca.gradient(ca.dot(nu, c), ca.vertcat(xi, y)))
    S = ca.substitute(ca.jacobian(grad_nu, ca.vertcat(eta, y)), eta, zero3)
    out = {
        "field": ca.Function("field", args, [sub0(field)]),
        "field_and_jacobian": ca.Function("field_and_jacobian", args, [sub0(field), jac]),
        "jacobian": ca.Function("jacobian", args, [jac]),
        "u": ca.Function("u", args, [sub0(ustar)]),
        "H": ca.Function("H", args, [sub0(Hs)]),
        "H_uu": ca.Function("H_uu", args, [sub0(H_uu)]),
        "end": ca.Function("end", [q, y], [sub0(c)]),
        "C": ca.Function("C", [q, y], [sub0(Cj)]),
        "S": ca.Function("S", [q, y, nu], [S]),
    }
    man._cache["canonical"] = out
    return out


def _quat(R):
    return so3.rot_to_quat(np.asarray(R), atol=1e-6)


def _quat_fast(R):
    """:func:`_quat` of one matrix on Python floats (:func:`rollingrobots.so3.rot_to_quat_one`,
    the same float64 quaternion): the right-hand sides of the Jacobi fields and of the Riccati
    equation need it ~50 000 times, where the array version's ~50 us a call were a tenth of the
    fiori_optimal chapter."""
    return so3.rot_to_quat_one(R, atol=1e-6)


def _field_and_jacobian(man):
    """``canonical_system(man)["field_and_jacobian"]`` compiled (:func:`rollingrobots.compiled.jit`:
    the same operations in the same order, so the same numbers) and called through
    :class:`~rollingrobots.compiled.Buffered`; one per maneuver.  The Jacobi fields of
    :func:`shoot` and the Riccati equation of :func:`riccati_certificate` call it ~50 000 times:
    ~0.7 ms a call in CasADi's virtual machine (41 000 instructions), ~0.15 ms compiled, after a
    few seconds of compiling, once.  The Riccati equation takes its Jacobian too: the same SX
    nodes as the ``jacobian`` function's, hence the same numbers, and one compile, not two.

    >>> man = O.Maneuver()
    >>> vm = Buffered(canonical_system(man)["field_and_jacobian"])
    >>> q, y, mu, p = [1.0, 0, 0, 0], np.full(NY, 0.1), [0.1, -0.2, 0.3], np.ones(NY)
    >>> fast = _field_and_jacobian(man)(q, y, mu, p)
    >>> all(np.array_equal(a, b) for a, b in zip(fast, vm(q, y, mu, p)))
    True
    """
    if "field_and_jacobian" not in man._cache:
        man._cache["field_and_jacobian"] = Buffered(jit(canonical_system(man)["field_and_jacobian"]))
    return man._cache["field_and_jacobian"]


def _callbacks(man):
    """(field, jacobian, H_uu) in the calling convention of :mod:`rollingrobots.second_order`.
    The field and its Jacobian come from one compiled call (:func:`_field_and_jacobian`); the
    Jacobian is kept for the call with the same arguments that
    :func:`rollingrobots.second_order.jacobi_fields` makes next."""
    cs = canonical_system(man)
    both = _field_and_jacobian(man)
    last = {}

    def key(t, R, y, p):
        return (t, np.asarray(R).tobytes(), np.asarray(y).tobytes(), np.asarray(p).tobytes())

    def field(t, R, y, p):
        v, J = both(_quat_fast(R), y, p[:3], p[3:])
        last["key"], last["J"] = key(t, R, y, p), J
        v = v.ravel()
        return v[:3], v[3:3 + NY], v[3 + NY:]

    def jacobian(t, R, y, p):
        if last.get("key") == key(t, R, y, p):
            return last["J"]
        return both(_quat_fast(R), y, p[:3], p[3:])[1]

    def H_uu(t, R, y, p):
        return np.asarray(cs["H_uu"](_quat(R), y, p[:3], p[3:]))

    return field, jacobian, H_uu


def _accessory_callbacks(man):
    """(field, jacobian) for :func:`rollingrobots.riccati.accessory_matrix`, which takes only
    omega from the field: omega is y's omega_S (the field's first entries are y[2:5] itself), so
    only the Jacobian of the compiled :func:`_field_and_jacobian` is used, once per right-hand
    side of the Riccati equation."""
    both = _field_and_jacobian(man)

    def field(t, R, y, p):
        return np.asarray(y)[2:5], None, None

    def jacobian(t, R, y, p):
        return both(_quat_fast(R), y, p[:3], p[3:])[1]

    return field, jacobian


def _trivialise(q, lam):
    """The left-trivialised (mu, p) of the transcription's costate lambda (13) at the quaternion q:
    mu_i = lambda_q . dq/dxi_i, dq/dxi_i = q * (0, e_i) / 2."""
    q = np.asarray(q, float) / np.linalg.norm(q)
    dq = np.column_stack([so3.quat_multiply(q, np.r_[0.0, e]) / 2 for e in np.eye(3)])
    return np.r_[dq.T @ lam[:4], lam[4:13]]


def costates_from_multipliers(sol: dict) -> tuple:
    """(mu, p) at t = 0 and at T (12 each) from IPOPT's defect multipliers (lambda = -mu at the
    midpoints, extrapolated to the ends by :func:`rollingrobots.direct.costate_estimate`)."""
    from rollingrobots import direct

    lam = direct.costate_estimate(sol)
    X = sol["x"]
    return _trivialise(X[0, :4], lam[0]), _trivialise(X[-1, :4], lam[-1])


def _transcription_blocks(man: O.Maneuver, sol: dict) -> dict:
    """The trapezoidal transcription of :func:`rollingrobots.yoke.optimal.solve` at ``sol``: per node
    the Hessian of the Lagrangian in (X_k, u_k) (15 x 15; it is block diagonal: every term of the
    cost and of the defects is a sum of functions of one node), the dynamics' Jacobians
    A_k = F_x, B_k = F_u, and the end rows' Jacobian at X_N with their multipliers (least squares
    from the stationarity in X_N; IPOPT's own are not returned)."""
    import casadi as ca

    from rollingrobots.generated import yoke_casadi as C

    x, u, f, L = O.control_system(man)
    w, lam, xb, nub = ca.SX.sym("w"), ca.SX.sym("lam", O.NX), ca.SX.sym("xb", O.NX), ca.SX.sym("nu", 9)
    xu = ca.vertcat(x, u)
    node = ca.Function("node", [x, u, w, lam],
                       [ca.hessian(w * L - ca.dot(lam, f), xu)[0], ca.jacobian(f, x), ca.jacobian(f, u),
                        ca.gradient(w * L, x)])
    xT, yT = man.target
    end = ca.vertcat(xb[6:11], xb[11] - xT, xb[12] - yT, C.pendulum_axis(xb[0:4], xb[4:6])[0:2])
    endf = ca.Function("end", [xb, nub], [ca.jacobian(end, xb), ca.hessian(ca.dot(nub, end), xb)[0]])
    t, X, U, mu = sol["t"], sol["x"], sol["u"], np.asarray(sol["mu"])
    h = np.diff(t)
    n1 = t.size
    hl, hr = np.r_[0.0, h], np.r_[h, 0.0]
    wts = 0.5 * (hl + hr)                                   # the trapezoidal cost's node weights
    mu_l = np.vstack([np.zeros(O.NX), mu])                 # the defect left of node k (none at 0)
    mu_r = np.vstack([mu, np.zeros(O.NX)])
    lam_node = 0.5 * (hl[:, None] * mu_l + hr[:, None] * mu_r)
    out = node.map(n1)(X.T, U.T, wts[None, :], lam_node.T)
    Hn = np.array(out[0]).reshape(15, n1, 15).transpose(1, 0, 2)
    A = np.array(out[1]).reshape(O.NX, n1, O.NX).transpose(1, 0, 2)
    B = np.array(out[2]).reshape(O.NX, n1, O.NU).transpose(1, 0, 2)
    Lx = np.array(out[3]).T
    Bend, _ = (np.array(a) for a in endf(X[-1], np.zeros(9)))
    # stationarity in X_N: w_N L_x + mu_{N-1}^T (I - h/2 A_N) + Bend^T nu = 0
    rhs = -(Lx[-1] + mu[-1] - 0.5 * h[-1] * A[-1].T @ mu[-1])
    nu = np.linalg.lstsq(Bend.T, rhs, rcond=None)[0]
    _, Hend = (np.array(a) for a in endf(X[-1], nu))
    Hn[-1, :O.NX, :O.NX] += Hend
    return {"H": Hn, "A": A, "B": B, "end_jacobian": Bend, "nu": nu, "h": h,
            "end_stationarity": float(np.max(np.abs(Bend.T @ nu - rhs)))}


def _eliminated_basis(blocks: dict) -> np.ndarray:
    """A basis (15 (N+1) x 2 (N+1) - 9, rows node by node: X_k then u_k) of the null space of the
    transcription's constraint Jacobian: the linearised defects give dX_{k+1} from dX_k, du_k and
    du_{k+1} (I - h/2 A_{k+1} is invertible for the mesh's h), dX_0 = 0 fixes the start, and an
    orthonormal null basis of the end rows on the du's is the last step.

    >>> rng, n1 = np.random.default_rng(0), 6
    >>> b = {"A": 0.1 * rng.normal(size=(n1, 13, 13)), "B": rng.normal(size=(n1, 13, 2)),
    ...      "h": np.full(n1 - 1, 0.5), "end_jacobian": rng.normal(size=(9, 13))}
    >>> Z = _eliminated_basis(b)                  # the end rows see dX_N = Z[-15:-2]
    >>> Z.shape, bool(np.max(np.abs(b["end_jacobian"] @ Z[-15:-2])) < 1e-12)
    ((90, 3), True)
    """
    A, B, h = blocks["A"], blocks["B"], blocks["h"]
    n1, nx, nu = A.shape[0], O.NX, O.NU
    m = nu * n1
    dX = np.zeros((n1, nx, m))
    eye = np.eye(nx)
    # dX_{k+1} depends on du_0 .. du_{k+1} alone: its columns past nu (k + 2) stay zero, so each
    # step (and each node's product with the null basis below) works on that leading block only
    for k in range(n1 - 1):
        c = nu * (k + 2)
        rhs = (eye + 0.5 * h[k] * A[k]) @ dX[k, :, :c]
        rhs[:, nu * k:nu * (k + 1)] += 0.5 * h[k] * B[k]
        rhs[:, nu * (k + 1):c] += 0.5 * h[k] * B[k + 1]
        dX[k + 1, :, :c] = np.linalg.solve(eye - 0.5 * h[k] * A[k + 1], rhs)
    E = blocks["end_jacobian"] @ dX[-1]
    _, s, Vt = np.linalg.svd(E)
    Nb = Vt[int(np.sum(s > max(E.shape) * np.finfo(float).eps * s[0])):].T
    Z = np.empty((n1, nx + nu, Nb.shape[1]))
    for k in range(n1):
        c = nu * (k + 1)
        Z[k, :nx] = dX[k, :, :c] @ Nb[:c]
    Z[:, nx:] = Nb.reshape(n1, nu, -1)                      # du_k: the identity's rows of Nb
    return Z.reshape(n1 * (nx + nu), Nb.shape[1])


def reduced_hessian_inertia(man: O.Maneuver, sol: dict) -> dict:
    """(negative, zero, positive) eigenvalue counts of the transcription's reduced Hessian at ``sol``
    (:func:`rollingrobots.reduced_hessian.inertia_in_basis` on the basis of ``_eliminated_basis``;
    the count does not depend on the basis, Sylvester's law of inertia), its least eigenvalue
    relative to the largest, and the size of the null space."""
    from rollingrobots import reduced_hessian as RH

    peak = float(np.max(np.abs(sol["u"])))
    if peak >= man.tau_max * (1.0 - 1e-6):
        raise ValueError(f"the solution's largest torque {peak:.6g} is at the motors' bound tau_max = "
                         f"{man.tau_max:g} (valid: an inactive bound; the reduced Hessian here has no "
                         f"bound multipliers, an active bound's would restrict the null space)")
    blocks = _transcription_blocks(man, sol)
    Z = _eliminated_basis(blocks)
    Hn = blocks["H"]
    n1 = Hn.shape[0]
    Zn = Z.reshape(n1, 15, Z.shape[1])
    HZ = np.einsum("kij,kjm->kim", Hn, Zn).reshape(Z.shape)
    neg, zero, pos = RH.inertia_in_basis(Z.T @ HZ)
    return {"negative": neg, "zero": zero, "positive": pos, "dimension": Z.shape[1],
            "end_stationarity": blocks["end_stationarity"]}



def _orthonormal(R):
    """The rotation nearest R (polar factor): the products of Newton's updates drift by rounding."""
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


class _Chain:
    """The Jacobi flow of a multiple-shooting extremal on [0, T] for
    :func:`rollingrobots.second_order.conjugate_times`: segment j's flow times the product of the
    earlier segments' fundamental matrices (the charts agree at the nodes, where R is continuous)."""

    def __init__(self, flows, nodes):
        self.flows, self.nodes = flows, np.asarray(nodes, float)
        self.n, self.T, self.group, self.jacobian = N, float(nodes[-1]), "left", "caller"
        self.steps = np.concatenate([nodes[j] + f.steps for j, f in enumerate(flows)])
        self.before = [np.eye(2 * N)]
        for f in flows[:-1]:
            self.before.append(f.fundamental(f.T) @ self.before[-1])

    def _segment(self, t):
        j = int(np.clip(np.searchsorted(self.nodes, t, side="right") - 1, 0, len(self.flows) - 1))
        return j, float(np.clip(t - self.nodes[j], 0.0, self.flows[j].T))

    def state(self, t):
        j, s = self._segment(t)
        return self.flows[j].state(s)

    def fundamental(self, t):
        j, s = self._segment(t)
        return self.flows[j].fundamental(s) @ self.before[j]

    def variations(self, t):
        Phi = self.fundamental(t)
        return Phi[:N, N:], Phi[N:, N:]


def shoot(man: O.Maneuver, sol: dict, segments: int = 20, tol: float = 1e-9, max_iter: int = 10):
    """Multiple shooting of (M.6) on ``segments`` equal intervals, from the states and trivialised
    costates of ``sol`` at the nodes (IPOPT's multipliers): unknowns p(0), (xi_j, y_j, mu_j, p_j)
    at the interior nodes (R_j = R^_j Exp(xi_j)) and nu; residuals the jumps at the nodes and the 21
    end equations; Newton with the segments' Jacobi fields.  Returns the ``_Chain`` flow, p(0),
    nu, the residual history."""
    from rollingrobots import direct
    from rollingrobots import second_order as so

    field, jacobian, _ = _callbacks(man)
    cs = canonical_system(man)
    T = man.T
    nodes = np.linspace(0.0, T, segments + 1)
    lam = direct.costate_estimate(sol)
    X = sol["x"]

    def at(t):
        k = int(np.argmin(np.abs(sol["t"] - t)))
        q = X[k, :4] / np.linalg.norm(X[k, :4])
        return so3.quat_to_rot(q), X[k, 4:].copy(), _trivialise(q, lam[k])

    start = [at(t) for t in nodes[:-1]]
    Rs = [np.eye(3)] + [s[0] for s in start[1:]]
    ys = [np.zeros(NY)] + [s[1] for s in start[1:]]
    ps = [s[2] for s in start]
    XT = X[-1]
    pT_guess = _trivialise(XT[:4], lam[-1])
    nu = np.linalg.lstsq(np.asarray(cs["C"](XT[:4] / np.linalg.norm(XT[:4]), XT[4:])).T, pT_guess,
                         rcond=None)[0]
    M = segments
    nz = N + 2 * N * (M - 1) + 9
    history = []
    for it in range(max_iter + 1):
        flows = [so.jacobi_fields(field, ys[j], ps[j], nodes[j + 1] - nodes[j], jacobian=jacobian,
                                  R0=_orthonormal(Rs[j]))
                 for j in range(M)]
        r = np.zeros(nz)
        Jm = np.zeros((nz, nz))

        def col(j):        # columns of node j's unknowns: p(0) at j = 0, else (xi, y, mu, p)
            return slice(0, N) if j == 0 else slice(N + 2 * N * (j - 1), N + 2 * N * j)

        for j in range(M):
            Re, ye, pe = flows[j].state(flows[j].T)
            Phi = flows[j].fundamental(flows[j].T)
            A = Phi[:, N:] if j == 0 else Phi
            if j < M - 1:
                rows = slice(2 * N * j, 2 * N * (j + 1))
                r[rows] = np.r_[so3.logm_so3(Rs[j + 1].T @ Re), ye - ys[j + 1], pe - ps[j + 1]]
                Jm[rows, col(j)] = A
                Jm[rows, col(j + 1)] = -np.eye(2 * N)
            else:
                q = _quat(Re)
                c = np.asarray(cs["end"](q, ye)).ravel()
                Cm = np.asarray(cs["C"](q, ye))
                S = np.asarray(cs["S"](q, ye, nu))
                rows = slice(2 * N * (M - 1), nz)
                r[rows] = np.r_[c, pe - Cm.T @ nu]
                Jm[rows, col(j)] = np.r_[Cm @ A[:N], A[N:] - S @ A[:N]]
                Jm[2 * N * (M - 1) + 9:, nz - 9:] = -Cm.T
        history.append(float(np.max(np.abs(r))))
        if history[-1] <= tol or it == max_iter:
            break
        dz = np.linalg.solve(Jm, -r)
        ps[0] = ps[0] + dz[:N]
        for j in range(1, M):
            d = dz[col(j)]
            Rs[j] = Rs[j] @ so3.expm_so3(d[:3])
            ys[j], ps[j] = ys[j] + d[3:N], ps[j] + d[N:]
        nu = nu + dz[nz - 9:]
    if history[-1] > tol:
        raise RuntimeError(f"the multiple shooting of the yoke maneuver did not converge in {max_iter} "
                           f"Newton steps: residual {history[-1]:.3e} > {tol:g} (history "
                           f"{', '.join(f'{h:.2e}' for h in history)})")
    return {"flow": _Chain(flows, nodes), "p0": ps[0], "nu": nu, "history": history, "nodes": nodes}



def confirm(man: O.Maneuver, shot: dict) -> dict:
    """The indirect confirmation from :func:`shoot`'s extremal: its cost (Simpson on 4001 points of
    the dense output, error ~(T/4000)^4, far below the mesh's), its largest torque (u* is H's
    minimiser only while it stays inside the bound), and the Hamiltonian's mean and spread (constant
    along an extremal of an autonomous system: a check of the canonical equations that the
    shooting does not impose)."""
    from scipy.integrate import simpson

    cs = canonical_system(man)
    flow, T = shot["flow"], man.T
    t = np.linspace(0.0, T, 4001)
    args = [(_quat_fast(Rk), yk, pk[:3], pk[3:]) for Rk, yk, pk in (flow.state(s) for s in t)]
    u_at, H_at = Buffered(cs["u"]), Buffered(cs["H"])
    u = np.array([u_at(*a)[0].ravel() for a in args])
    H = np.array([float(H_at(*a)[0][0, 0]) for a in args])
    peak = float(np.max(np.abs(u)))
    if peak >= man.tau_max:
        raise ValueError(f"the extremal's largest torque {peak:.4g} reaches the motors' bound tau_max = "
                         f"{man.tau_max:g} (valid: an inactive bound, where u* = -g_u^T p / 2 minimises H)")
    return {"cost_indirect": float(simpson(np.sum(u**2, axis=1), x=t)), "max_abs_tau": peak,
            "hamiltonian": float(np.mean(H)), "hamiltonian_spread": float(np.ptp(H)),
            "shooting_residual": shot["history"][-1], "newton_steps": len(shot["history"]) - 1}


#: The penalties c_pen of the Riccati certificate's end plane K(T) = S + c_pen C^T C
#: (:func:`riccati_certificate`).  C's rows are O(1) (|C| <= 1: the end conditions in rad, m and
#: rad/s), so c_pen compares with the second variation's own O(1) end curvature (J ~ 0.05 over a
#: path of 0.2 m).  Measured on the book's task: c_pen = 1 leaves the penalised end's directions
#: too cheap and K blows up at t = 7.47 s (a focal time of the penalised problem, not of the
#: constrained one: kept to show that the test can fail); 1e2 and 1e4 stay bounded.  One bounded
#: c_pen certifies; the next, a hundred times harder, shows the verdict does not hinge on it.
RICCATI_PENALTIES = (1.0, 1e2, 1e4)


def riccati_certificate(man: O.Maneuver, shot: dict, penalties=RICCATI_PENALTIES, *, rtol=None,
                        atol=None) -> dict:
    """The Jacobi half of the second-order check of :func:`shoot`'s extremal: the Riccati equation
    of the accessory problem (:func:`rollingrobots.riccati.riccati`) integrated backward
    from the penalised end K(T) = S + c_pen C^T C (S, C at the extremal's end and its nu,
    :func:`canonical_system`), for each penalty, stopping at the shooting's nodes.  Bounded on
    [0, T] for one c_pen: no focal time of the end condition in (0, T], Morse index 0 (the
    certificate of the function's docstring; strict Legendre, H_uu = 2 I, holds while the bound
    is inactive).  Also the Lagrangian defect: the plane stays Lagrangian for the trivialised
    symplectic form, K - K^T = hat(mu) (+) 0 (mu the extremal's), which the integration does not
    impose; its largest deviation over the steps is reported relative to |K|."""
    from rollingrobots import riccati as ric
    from rollingrobots import second_order as so

    field, jacobian = _accessory_callbacks(man)
    cs = canonical_system(man)
    flow, T = shot["flow"], man.T
    A = ric.accessory_matrix(flow, field, jacobian)
    R, y, p = flow.state(T)
    q = _quat(R)
    S = np.asarray(cs["S"](q, y, shot["nu"]))
    Cm = np.asarray(cs["C"](q, y))
    runs = []
    for c in penalties:
        K_T = S + float(c) * Cm.T @ Cm
        sol = ric.riccati(A, T, K_T, breakpoints=shot["nodes"][1:-1], rtol=rtol, atol=atol)
        run = {"penalty": float(c), "bounded": sol.bounded, "blow_up_time": sol.blow_up_time,
               "max_norm_over_end_norm": float(np.max(sol.norm) / np.linalg.norm(K_T)),
               "t": sol.t, "norm": sol.norm}
        if sol.bounded:
            mu0 = flow.state(0.0)[2][:3]
            J = np.zeros((N, N))
            J[:3, :3] = so3.hat(mu0)
            run["lagrangian_defect"] = float(np.max(np.abs(sol.K0 - sol.K0.T - J))
                                             / np.linalg.norm(sol.K0))
            run["K0"] = sol.K0
        runs.append(run)
    K_T0 = S - S.T
    mu_T = p[:3]
    end_defect = float(np.max(np.abs(K_T0[:3, :3] - so3.hat(mu_T))) + np.max(np.abs(K_T0[3:, :]))
                       + np.max(np.abs(K_T0[:3, 3:])))
    return {"runs": runs, "certified": any(r["bounded"] for r in runs),
            "end_lagrangian_defect": end_defect / max(1.0, float(np.linalg.norm(S)))}
