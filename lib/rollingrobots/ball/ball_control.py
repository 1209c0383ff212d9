"""SymPy: the controlled equations of the rolling ball, Putkaradze & Rogers (3.34)-(3.65).

x = (theta (n), theta' (n), q (4), Omega (3), z (2)), u = theta'' (n), lambda (2n + 9).

The dynamics (3.35)-(3.36) contain kappa = A^{-1} b with the 3x3 matrix A = sum_i m_i hat(s_i)^2 - I
(s_i = r Gamma + zeta_i) and b the bracket of (3.36). A is never inverted symbolically. Instead the
derivation introduces two auxiliary 3-vectors that the numerical layer (:mod:`~rollingrobots.ball.ball_tpbvp`)
computes at each node by two 3x3 solves:

    eta = A^{-1} lambda_Omega   (A is symmetric)   and   kappa = A^{-1} b(x, pi),

and the scalar

    Phi(x, lambda, u, eta, kappa) = L + lambda^T f(x, u, kappa) + eta . (b(x, u) - A(x) kappa).

At eta, kappa as above, Phi = H (the last term vanishes), and for every state direction
d Phi / d x at fixed (u, eta, kappa) = lambda_Omega . A^{-1}(b_x - A_x kappa) + ... = H_x: the
implicit rule d kappa = A^{-1}(db - dA kappa). Likewise H_u = Phi_u, which is affine in u with
Hessian diag(gamma) (3.61)-(3.62), so pi (3.63) is explicit in (x, lambda, eta). The TPBVP
right-hand side (3.65) is (f(x, pi, kappa), -Phi_x) and its Jacobian follows by the chain rule
through pi, eta and kappa, whose derivatives are again 3x3 solves (``ball_tpbvp``).

Rails enter as undefined functions zeta_{i,c}(theta_i), replaced by symbols Z after all
differentiation (as for the disk), and the obstacles through the value, gradient and Hessian of
V(z) = sum_j V_j(z) at the nodes, so the generated code works for any rails and obstacles.
Lambda(q) is (A.30), Gamma = Lambda^T e3 (A.33), Gamma~ = Lambda^T F_e (A.34), omega = Lambda Omega.

>>> d = derive(1)
>>> d["H_uu"]
Matrix([[gamma1]])
"""

from __future__ import annotations

import time
from functools import lru_cache

import sympy as sp
from sympy.ntheory.multinomial import multinomial_coefficients_iterator

from rollingrobots.codegen import Argument, Function

__all__ = ["derive", "derive_model", "codegen_functions", "casadi_functions", "NODE_FUNCTIONS", "rotation_matrix",
           "costate_theta_blocks", "latex_names"]


def rotation_matrix(q) -> sp.Matrix:
    """Lambda(q) of (A.30) (body to spatial, scalar first)."""
    q0, q1, q2, q3 = q
    return sp.Matrix([
        [1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
        [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
        [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)]])


def _hat(v):
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _quat_mul(p, q):
    p0, pv = p[0], sp.Matrix(p[1:])
    q0, qv = q[0], sp.Matrix(q[1:])
    return [p0 * q0 - pv.dot(qv), *(p0 * qv + q0 * pv + pv.cross(qv))]


class _Diff:
    """``sp.diff(e, v)`` for a Symbol ``v``, the same expression, memoised by (e, v).

    SymPy's ``Derivative`` recomputes ``free_symbols`` of every subexpression it visits, asks
    whether each partial result ``is_zero`` and walks it to canonicalise derivatives, which makes
    the TPBVP's second derivatives (``jac_partial``) quadratic in the size of Phi_x. This does
    what SymPy 1.14 does for the node types of :func:`_derive` (Add: ``Add._eval_derivative``;
    Mul: the Leibniz rule of ``Mul._eval_derivative_n_times`` at n = 1; Pow:
    ``Pow._eval_derivative``), with the free symbols cached; anything else (rails
    zeta_i(theta_i), their Derivatives, atoms) goes to ``e.diff(v)``. The only shortcut: a
    Leibniz term whose differentiated factor has zero derivative is 0 (SymPy's Mul gives 0 there
    unless a factor is infinite; none is). ``_derive``'s outputs are checked equal (``==``) to
    plain ``sp.diff`` for n = 1, 2, 3 and the generated modules byte-identical.

    >>> t, w = sp.symbols("t w", real=True)
    >>> e = (w * sp.Function("zeta")(t) + t**2) ** 2 / (1 + w * t)
    >>> _Diff()(e, t) == sp.diff(e, t) and _Diff()(e, w) == sp.diff(e, w)
    True
    """

    def __init__(self):
        self._free, self._memo = {}, {}

    def free(self, e):
        fs = self._free.get(e)
        if fs is None:
            t = type(e)
            if t is sp.Add or t is sp.Mul or t is sp.Pow:
                fs = frozenset().union(*(self.free(a) for a in e.args))
            else:
                fs = frozenset(e.free_symbols)
            self._free[e] = fs
        return fs

    def __call__(self, e, v):
        key = (e, v)
        d = self._memo.get(key)
        if d is not None:
            return d
        t = type(e)
        if v not in self.free(e):
            d = sp.S.Zero
        elif t is sp.Add:
            d = sp.Add(*[self(a, v) for a in e.args])
        elif t is sp.Mul:
            args, terms = e.args, []
            for kvals, c in multinomial_coefficients_iterator(len(args), 1):
                i = kvals.index(1)
                da = self(args[i], v)
                terms.append(c * (sp.Mul(*args[:i], da, *args[i + 1:]) if da is not sp.S.Zero else da))
            d = sp.Add(*terms)
        elif t is sp.Pow:
            base, ex = e.args
            d = e * (self(ex, v) * sp.log(base) + self(base, v) * ex / base)
        else:
            d = e.diff(v)
        self._memo[key] = d
        return d

    def jacobian(self, M, X):
        """``M.jacobian(X)`` for a column ``M``: the same entries, ``M[j].diff(X[i])``."""
        assert M.shape[1] == 1
        return sp.Matrix(M.shape[0], len(X), lambda j, i: self(M[j], X[i]))


class _XReplace:
    """``e.xreplace(rule)`` (``Basic._xreplace``: rebuild a node when a rule fired below it),
    memoised over the subexpressions that the entries of the derivation's matrices share."""

    def __init__(self, rule: dict):
        self._rule, self._memo = rule, {}

    def _xr(self, e):
        hit = self._memo.get(e)
        if hit is None:
            if e in self._rule:
                hit = self._rule[e], True
            else:
                args, changed = [], False
                for a in e.args:
                    a_new, a_changed = self._xr(a)
                    args.append(a_new)
                    changed |= a_changed
                hit = (e.func(*args), True) if changed else (e, False)
            self._memo[e] = hit
        return hit

    def __call__(self, e):
        if isinstance(e, sp.MatrixBase):
            return e.applyfunc(lambda x: self._xr(x)[0])
        return self._xr(e)[0]


def _dot(a, b):
    """``(Matrix(a).T * Matrix(b))[0]``: the Add of the products a_k * b_k with both factors nonzero,
    what ``sdm_matmul_exraw`` builds for entries without infinities."""
    return sp.Add(*[ak * bk for ak, bk in zip(a, b) if ak != 0 and bk != 0])


@lru_cache(maxsize=None)
def derive(n: int) -> dict:
    """All symbolic objects of Sec. 3.2 for n masses; ``seconds`` records how long it took."""
    return _derive(n, tpbvp=True)


@lru_cache(maxsize=None)
def derive_model(n: int) -> dict:
    """The part of :func:`derive` that the direct method needs: the symbols, the state ``x``, A, b
    (3.36), f (3.35), L (3.40), the boundary conditions sigma (3.37) and psi (3.38) and the centre of
    mass ``cm``, the same expressions as :func:`derive` (which builds them the same way and then
    differentiates them for the TPBVP (3.57)-(3.65): the minutes of the derivation, which the direct
    method does not use).  No ``seconds``.

    >>> derive_model(1)["f"] == derive(1)["f"]
    True
    """
    return _derive(n, tpbvp=False)


def _derive(n: int, tpbvp: bool) -> dict:
    if int(n) != n or n < 1:
        raise ValueError(f"n = {n!r} is out of range (valid range: integer >= 1)")
    t0 = time.perf_counter()
    R = sp.Symbol
    th = sp.symbols(f"theta1:{n + 1}", real=True)
    thd = sp.symbols(f"thetad1:{n + 1}", real=True)
    q = sp.symbols("q0:4", real=True)
    W = sp.symbols("Omega1:4", real=True)
    z = sp.symbols("z1:3", real=True)
    u = sp.symbols(f"u1:{n + 1}", real=True)
    x = [*th, *thd, *q, *W, *z]
    nx = len(x)
    lam = sp.symbols(f"lambda1:{nx + 1}", real=True)
    lam_th, lam_thd = lam[:n], lam[n:2 * n]
    lam_q, lam_W, lam_z = lam[2 * n:2 * n + 4], lam[2 * n + 4:2 * n + 7], lam[2 * n + 7:]
    eta = sp.symbols("eta1:4", real=True)
    kap = sp.symbols("kappa1:4", real=True)
    r, g = R("r", real=True), R("g", real=True)
    dd = sp.symbols("d1:4", real=True)
    m = sp.symbols(f"m0:{n + 1}", real=True)
    z0 = sp.symbols("zeta0_1:4", real=True)
    gam = sp.symbols(f"gamma1:{n + 1}", real=True)
    alpha, beta, delta = sp.symbols("alpha beta delta", real=True)
    Fe = sp.symbols("F_e1:4", real=True)
    zd = sp.symbols("z_d1:3", real=True)
    V, Vz, Vzz = R("V", real=True), sp.symbols("V_z1:3", real=True), sp.symbols("V_z11 V_z12 V_z22", real=True)

    F = [[sp.Function(f"zeta{i + 1}_{c}")(th[i]) for c in (1, 2, 3)] for i in range(n)]
    Zs = {i: {k: [R(f"Z{i + 1}_{c}_{k}", real=True) for c in (1, 2, 3)] for k in range(5)} for i in range(n)}
    zeta = [sp.Matrix(z0)] + [sp.Matrix(F[i]) for i in range(n)]
    dzeta = [sp.zeros(3, 1)] + [sp.Matrix([sp.diff(f, th[i]) for f in F[i]]) for i in range(n)]
    ddzeta = [sp.zeros(3, 1)] + [sp.Matrix([sp.diff(f, th[i], 2) for f in F[i]]) for i in range(n)]
    td = [0, *thd]
    tdd = [0, *u]

    Lam = rotation_matrix(q)                                                                  # (A.30)
    Gam = Lam.T * sp.Matrix([0, 0, 1])                                                        # (A.33)
    GamF = Lam.T * sp.Matrix(Fe)                                                              # (A.34)
    Wv = sp.Matrix(W)
    I = sp.diag(*dd)
    s_ = [r * Gam + zeta[i] for i in range(n + 1)]
    A = sum((m[i] * _hat(s_[i]) ** 2 for i in range(n + 1)), sp.zeros(3, 3)) - I               # (3.36)
    b = Wv.cross(I * Wv) + r * GamF.cross(Gam)
    for i in range(n + 1):
        inner = g * Gam + Wv.cross(Wv.cross(zeta[i]) + 2 * td[i] * dzeta[i]) + td[i] ** 2 * ddzeta[i] + tdd[i] * dzeta[i]
        b += m[i] * s_[i].cross(inner)
    omega = Lam * Wv
    zdot = sp.Matrix([r * omega[1], -r * omega[0]])               # (omega x r e3)_12
    qdot = sp.Matrix(_quat_mul(q, [0, *W])) / 2
    kv = sp.Matrix(kap)
    f = sp.Matrix([*thd, *u, *qdot, *kv, *zdot])                                               # (3.35)
    dz = sp.Matrix(z) - sp.Matrix(zd)
    L = (alpha / 2 * dz.dot(dz) + beta / 2 * zdot.dot(zdot) + sum(gam[i] / 2 * u[i] ** 2 for i in range(n))
         + V + delta)                                                                          # (3.40)

    # boundary conditions (3.37), (3.38) with Pi the first two components (c = 2), fixed a and b
    th_a = sp.symbols(f"theta_a1:{n + 1}", real=True)
    thd_a = sp.symbols(f"thetad_a1:{n + 1}", real=True)
    q_a = sp.symbols("q_a0:4", real=True)
    W_a = sp.symbols("Omega_a1:4", real=True)
    z_a = sp.symbols("z_a1:3", real=True)
    Delta_b = sp.symbols("Delta_b1:3", real=True)
    thd_b = sp.symbols(f"thetad_b1:{n + 1}", real=True)
    W_b = sp.symbols("Omega_b1:4", real=True)
    z_b = sp.symbols("z_b1:3", real=True)
    nu = sp.symbols(f"nu1:{n + 8}", real=True)
    M = sum(m)
    cm = Lam * sum((m[i] * zeta[i] for i in range(n + 1)), sp.zeros(3, 1)) / M
    sigma = sp.Matrix([*(th[i] - th_a[i] for i in range(n)), *(thd[i] - thd_a[i] for i in range(n)),
                       *(q[k] - q_a[k] for k in range(4)), *(W[k] - W_a[k] for k in range(3)),
                       *(z[k] - z_a[k] for k in range(2))])                                    # (3.37)
    psi = sp.Matrix([cm[0] - Delta_b[0], cm[1] - Delta_b[1], *(thd[i] - thd_b[i] for i in range(n)),
                     *(W[k] - W_b[k] for k in range(3)), *(z[k] - z_b[k] for k in range(2))])  # (3.38)

    subs = {}
    for i in range(n):
        for c in range(3):
            for k in (4, 3, 2, 1):
                subs[sp.Derivative(F[i][c], (th[i], k))] = Zs[i][k][c]
            subs[F[i][c]] = Zs[i][0][c]

    to_symbols = _XReplace(subs)                                                               # e.xreplace(subs)

    symbols = dict(theta=th, thetad=thd, q=q, Omega=W, z=z, u=u, lam=lam, eta=eta, kappa=kap, r=r, g=g, d=dd,
                   m=m, zeta0=z0, gamma=gam, alpha=alpha, beta=beta, delta=delta, Fe=Fe, z_d=zd, V=V, V_z=Vz,
                   V_zz=Vzz, Z=Zs, theta_a=th_a, thetad_a=thd_a, q_a=q_a, Omega_a=W_a, z_a=z_a,
                   Delta_b=Delta_b, thetad_b=thd_b, Omega_b=W_b, z_b=z_b, nu=nu)
    if not tpbvp:
        return {"symbols": symbols, "x": x, "A": to_symbols(A), "b": to_symbols(b), "f": to_symbols(f),
                "L": to_symbols(L), "Gamma": Gam, "zdot": zdot, "cm": to_symbols(cm), "sigma": sigma,
                "psi": to_symbols(psi)}
    # lambda^T f and eta^T (b - A kappa) as the Matrix product forms them, without its test
    # 0 * entry == 0 (for infinities) that cost an assumption query on every large entry
    Akv = sp.Matrix([_dot(A.row(i), kv) for i in range(3)])
    Phi = L + _dot(lam, f) + _dot(eta, b - Akv)
    D = _Diff()                                                                                # sp.diff, memoised
    H_u = sp.Matrix([D(Phi, ui) for ui in u])                                                  # (3.60)
    H_uu = sp.simplify(D.jacobian(H_u, u))                                                     # (3.61)-(3.62)
    if H_uu != sp.diag(*gam):
        raise RuntimeError(f"H_uu is not diag(gamma): {H_uu}")
    pi = sp.Matrix([-H_u.subs({ui: 0 for ui in u})[i] / gam[i] for i in range(n)])           # (3.63)

    # obstacles: V(z) is an input; its z-derivatives come as V_z, V_zz (chain rule by hand: L is
    # linear in V, so d/dz V = V_z and d/dz V_z = V_zz)
    def d_state(expr, var):
        e = D(expr, var)
        if var in z:
            k = z.index(var)
            e += D(expr, V) * Vz[k]
            e += sum(D(expr, Vz[j]) * (Vzz[0] if j == k == 0 else Vzz[2] if j == k == 1 else Vzz[1])
                     for j in range(2))
        return e

    Phi_x = sp.Matrix([d_state(Phi, xi) for xi in x])
    rhs_partial = sp.Matrix.vstack(f, -Phi_x)                                                  # (3.65), u, eta, kappa free
    y = [*x, *lam]
    jac_vars = [*y, *u, *eta, *kap]
    jac_partial = sp.Matrix([[d_state(e, v) if v in z else D(e, v) for v in jac_vars] for e in rhs_partial])
    A_y = sp.Matrix([[D(A[k], v) for v in y] for k in range(9)])                               # (9, ny)
    b_yu = D.jacobian(b, [*y, *u])
    pi_yeta = D.jacobian(pi, [*y, *eta])
    Phi_hat = Phi                                                                              # H^ at u = pi (numerically)

    G_b = (sp.Matrix(nu).T * psi)[0]                                                           # (3.57)
    G_xb = sp.Matrix([D(G_b, xi) for xi in x])
    final = sp.Matrix.vstack(psi, sp.Matrix(lam) - G_xb)                                       # (3.65)
    final_jac = sp.Matrix.hstack(D.jacobian(final, y), D.jacobian(final, nu))

    out = {
        "symbols": symbols,
        "x": x, "y": y, "A": to_symbols(A), "b": to_symbols(b), "f": to_symbols(f), "L": to_symbols(L),
        "Phi": to_symbols(Phi_hat), "H_u": to_symbols(H_u), "H_uu": H_uu, "pi": to_symbols(pi),
        "rhs_partial": to_symbols(rhs_partial), "jac_partial": to_symbols(jac_partial), "A_y": to_symbols(A_y),
        "b_yu": to_symbols(b_yu), "pi_yeta": to_symbols(pi_yeta), "Gamma": Gam, "zdot": zdot,
        "cm": to_symbols(cm), "sigma": sigma, "psi": to_symbols(psi), "G_xb": to_symbols(G_xb),
        "final": to_symbols(final), "final_jac": to_symbols(final_jac), "initial_jac": sigma.jacobian(y),
    }
    out["seconds"] = time.perf_counter() - t0
    return out


def _args(d: dict, n: int):
    s = d["symbols"]
    y = Argument("y", d["y"], "state and costate (theta, theta', q, Omega, z, lambda_1..lambda_{2n+9})")
    Z = [Argument(f"Z{k}", sp.Matrix([s["Z"][i][k] for i in range(n)]),
                  f"d^{k} zeta_i / d theta_i^{k}, one row per mass") for k in range(5)]
    par = Argument("params", [s["r"], s["g"], *s["d"], *s["m"], *s["zeta0"], *s["gamma"], s["alpha"], s["beta"],
                              s["delta"], *s["Fe"]],
                   "r, g, d1..d3, m0..mn, zeta0 (3), gamma_1..gamma_n, alpha, beta, delta, F_e (3, spatial)")
    u = Argument("u", list(s["u"]), "controls theta''")
    eta = Argument("eta", list(s["eta"]), "eta = A^{-1} lambda_Omega")
    kap = Argument("kappa", list(s["kappa"]), "kappa = A^{-1} b = Omega'")
    path = Argument("z_d", list(s["z_d"]), "desired position z_d(t) at the nodes")
    V = Argument("V", s["V"], "obstacle potential sum_j V_j(z) at the nodes")
    Vz = Argument("V_z", list(s["V_z"]), "its gradient")
    Vzz = Argument("V_zz", list(s["V_zz"]), "its Hessian (11, 12, 22)")
    tg = Argument("targets", [*s["theta_a"], *s["thetad_a"], *s["q_a"], *s["Omega_a"], *s["z_a"], *s["Delta_b"],
                              *s["thetad_b"], *s["Omega_b"], *s["z_b"]],
                  "theta_a, theta'_a, q_a, Omega_a, z_a, Delta_b (2), theta'_b, Omega_b, z_b of (3.37)-(3.38)")
    nu = Argument("nu", list(s["nu"]), "multipliers nu of the final conditions (3.38) in G (3.57)")
    return y, Z, par, u, eta, kap, path, V, Vz, Vzz, tg, nu


def codegen_functions(n: int = 3):
    """What :mod:`rollingrobots.generated.ball_control_n3` contains (the ball with ``n`` masses)."""
    d = derive(n)
    y, Z, par, u, eta, kap, path, V, Vz, Vzz, tg, nu = _args(d, n)
    src = "rollingrobots.ball.ball_control.derive"
    ya = Argument("ya", d["y"], "y at t = a")
    yb = Argument("yb", d["y"], "y at t = b")
    fns = [
        Function("inertia_matrix", [y, Z[0], par], d["A"], "A = sum_i m_i hat(s_i)^2 - I of (3.36).", src),
        Function("inertia_matrix_jacobian", [y, Z[0], Z[1], par], d["A_y"],
                 "d A / d y, rows the entries of A in row-major order (theta through the rails included).", src),
        Function("torque", [y, u, Z[0], Z[1], Z[2], par], d["b"], "b of (3.36): kappa = A^{-1} b.", src),
        Function("torque_jacobian", [y, u, Z[0], Z[1], Z[2], Z[3], par], d["b_yu"], "d b / d (y, u).", src),
        Function("optimal_control", [y, eta, Z[0], Z[1], par], d["pi"],
                 "pi of (3.63) with lambda_Omega^T A^{-1} written as eta^T.", src),
        Function("optimal_control_jacobian", [y, eta, Z[0], Z[1], Z[2], par], d["pi_yeta"],
                 "d pi / d (y, eta).", src),
        Function("tpbvp_rhs_partial", [y, u, eta, kap, Z[0], Z[1], Z[2], Z[3], par, path, Vz],
                 d["rhs_partial"], "(f, -Phi_x) of (3.65) at given u, eta, kappa (u = pi etc. by the caller).", src),
        Function("tpbvp_rhs_partial_jacobian", [y, u, eta, kap, Z[0], Z[1], Z[2], Z[3], Z[4], par, path, Vz, Vzz],
                 d["jac_partial"], "d tpbvp_rhs_partial / d (y, u, eta, kappa).", src),
        Function("hamiltonian", [y, u, eta, kap, Z[0], Z[1], Z[2], par, path, V], d["Phi"],
                 "Phi = H + eta.(b - A kappa): the Hamiltonian (3.58) at consistent eta, kappa; H^ (3.64) at u = pi.",
                 src),
        Function("running_cost", [y, u, par, path, V], d["L"], "The integrand L of (3.40).", src),
        Function("initial_conditions", [ya, tg], d["sigma"], "sigma(x(a)) of (3.37).", src),
        Function("initial_conditions_jacobian", [ya, tg], d["initial_jac"], "d sigma / d y(a).", src),
        Function("final_conditions", [yb, nu, Z[0], Z[1], par, tg], d["final"],
                 "psi(x(b)) of (3.38) (Pi: first two components) and lambda(b) - G_x(b)^T of (3.65).", src),
        Function("final_conditions_jacobian", [yb, nu, Z[0], Z[1], Z[2], par, tg], d["final_jac"],
                 "d final_conditions / d (y(b), nu).", src),
    ]
    return (f"Controlled equations of the rolling ball with {n} masses, Putkaradze & Rogers (3.34)-(3.65).\n\n"
            "kappa = A^{-1} b and eta = A^{-1} lambda_Omega are computed numerically by "
            "rollingrobots.ball.ball_tpbvp (never inverted symbolically).", fns)


#: what the TPBVP evaluates at every node and every Newton iteration: these also go to the CasADi
#: module :mod:`rollingrobots.generated.ball_control_n3_casadi`, which
#: :class:`rollingrobots.ball.ball_tpbvp.BallProblem` compiles (:mod:`rollingrobots.compiled`)
NODE_FUNCTIONS = ("inertia_matrix", "inertia_matrix_jacobian", "torque", "torque_jacobian", "optimal_control",
                  "optimal_control_jacobian", "tpbvp_rhs_partial", "tpbvp_rhs_partial_jacobian")


def casadi_functions(n: int = 3):
    """What :mod:`rollingrobots.generated.ball_control_n3_casadi` contains: the functions of
    :data:`NODE_FUNCTIONS`, the same expressions (and the same CSE) as the NumPy module."""
    doc, fns = codegen_functions(n)
    return (doc + "\n\nThe TPBVP's node functions as CasADi expressions, compiled by "
            "rollingrobots.ball.ball_tpbvp.", [f for f in fns if f.name in NODE_FUNCTIONS])


def costate_theta_blocks(n_points: int = 5, seed: int = 0) -> dict:
    """The H_theta and H_theta' blocks of the ball's costate equations (3.65) for n = 1, structured.

    With kappa and eta = A^{-1} lambda_Omega as symbols (see the module docstring), L and f do
    not depend on theta_1 and A does not depend on theta_1', so

        lambda_theta'   = -Phi_theta   = -eta . (b_theta - A_theta kappa),
        lambda_theta_dot' = -Phi_theta' = -lambda_theta - eta . b_theta'.

    A, b are the one-mass terms of :func:`rollingrobots.ball.derivation.derive_ball` (display
    symbols Gamma, Omega, zeta_i, ...; the static body does not depend on theta_1) and
    d/dtheta_1 is :func:`~rollingrobots.ball.derivation.d_theta`.  ``residual``: the largest
    difference between these forms and the rows of the generated ``rhs_partial`` of
    :func:`derive` (1), at random points (Gamma from the versor by (A.33)), relative to 1 + max|row|.
    """
    import numpy as np

    from rollingrobots.ball import derivation

    dB = derivation.derive_ball()
    S = dB["symbols"]
    eta_s = sp.Matrix([sp.Symbol(rf"\eta_{k}", real=True) for k in (1, 2, 3)])
    kap_s = sp.Matrix([sp.Symbol(rf"\kappa_{k}", real=True) for k in (1, 2, 3)])
    lam_th = sp.Symbol(r"\lambda_{\theta_i}", real=True)
    A_th = derivation.d_theta(dB["A"])
    b_th = derivation.d_theta(dB["b"])
    b_thd = sp.diff(dB["b"], S["theta_dot"])
    lamdot_th = -(eta_s.T * (b_th - A_th * kap_s))[0]
    lamdot_thd = -lam_th - (eta_s.T * b_thd)[0]

    d = derive(1)
    s = d["symbols"]
    nx = len(d["x"])
    rows = d["rhs_partial"][nx], d["rhs_partial"][nx + 1]
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n_points):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        gam = np.array(rotation_matrix(list(q)).T * sp.Matrix([0, 0, 1]), dtype=float).ravel()
        W, eta, kap, Z = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3), rng.normal(size=(4, 3))
        thd, u, lam1, m1, r, g = rng.normal(), rng.normal(), rng.normal(), 0.3, 0.9, 1.1
        gen = {**dict(zip(s["q"], q)), **dict(zip(s["Omega"], W)), **dict(zip(s["eta"], eta)),
               **dict(zip(s["kappa"], kap)), s["thetad"][0]: thd, s["u"][0]: u, s["lam"][0]: lam1,
               s["m"][1]: m1, s["r"]: r, s["g"]: g}
        for k in range(4):
            gen.update(dict(zip(s["Z"][0][k], Z[k])))
        disp = {**dict(zip(S["Gamma"], gam)), **dict(zip(S["Omega"], W)), **dict(zip(eta_s, eta)),
                **dict(zip(kap_s, kap)), S["theta_dot"]: thd, S["theta_ddot"]: u, lam_th: lam1,
                S["m"]: m1, S["r"]: r, S["g"]: g}
        for k in range(4):
            disp.update(dict(zip(S["zeta"][k], Z[k])))
        for row, mine in zip(rows, (lamdot_th, lamdot_thd)):
            a = float(row.xreplace(gen).subs({v: 0 for v in row.free_symbols - set(gen)}))
            b = float(mine.xreplace(disp))
            worst = max(worst, abs(a - b) / (1 + abs(a)))
    return {"A_theta": A_th, "b_theta": b_th, "b_theta_dot": b_thd, "lamdot_theta": lamdot_th,
            "lamdot_theta_dot": lamdot_thd, "eta": eta_s, "kappa": kap_s, "lambda_theta": lam_th,
            "residual": worst}


_PRIMES = ["", "'", "''", "'" * 3, "'" * 4]


def latex_names(d: dict) -> dict:
    """LaTeX names of :func:`derive`'s symbols (for ``bookutils.set_symbol_names``): theta_i,
    dot theta_i, q_k, Omega_k, z_k, lambda_k, eta_k, kappa_k, m_i, gamma_i, and zeta^(k)_{i,c}
    for the symbol Z{i}_{c}_{k} = d^k zeta_{i,c} / d theta_i^k (mass i, component c, order k)."""
    s = d["symbols"]
    names = {}
    for i, (th, thd, u, gm) in enumerate(zip(s["theta"], s["thetad"], s["u"], s["gamma"])):
        names.update({th: r"\theta_{%d}" % (i + 1), thd: r"\dot\theta_{%d}" % (i + 1),
                      u: "u_{%d}" % (i + 1), gm: r"\gamma_{%d}" % (i + 1)})
        for k in range(5):
            for c, sym in zip((1, 2, 3), s["Z"][i][k]):
                names[sym] = r"\zeta%s_{%d,%d}" % (_PRIMES[k], i + 1, c)
    for key, tex in (("q", "q_{%d}"), ("Omega", r"\Omega_{%d}"), ("z", "z_{%d}"), ("eta", r"\eta_{%d}"),
                     ("kappa", r"\kappa_{%d}"), ("lam", r"\lambda_{%d}"), ("Fe", "F_{e,%d}"),
                     ("zeta0", r"\zeta_{0,%d}"), ("d", "d_{%d}"), ("z_d", r"z_{d,%d}")):
        first = 0 if key == "q" else 1
        for k, sym in enumerate(s[key]):
            names[sym] = tex % (k + first)
    for i, mi in enumerate(s["m"]):
        names[mi] = "m_{%d}" % i
    return names
