"""Direct transcription of a fixed-horizon optimal control problem: trapezoidal collocation + IPOPT.

The direct method is the warm start of the indirect (Pontryagin) solves of the book: it needs no
costate guess and converges from a crude initial guess.  Problem data come as CasADi expressions
translated from the same SymPy derivation the indirect method uses (:func:`sympy_to_casadi`), so
the two methods solve the same problem and never a second hand-written model.

Discretization, on nodes t_0 < ... < t_N (h_k = t_{k+1} - t_k):

    x_{k+1} - x_k - h_k/2 (f(x_k, u_k, w_k) + f(x_{k+1}, u_{k+1}, w_{k+1})) = 0,
    J ~ sum_k h_k/2 (L_k + L_{k+1}),

with w_k known per-node inputs (the desired path at t_k, say) and boundary equalities
b(x_0, x_N) = 0.  The multipliers mu_k of the defect constraints estimate the costate at the
interval midpoints: IPOPT's Lagrangian is J + sum mu_k^T defect_k, whose stationarity in x_k is the
trapezoidal discretization of lambda' = -H_x with lambda = -mu (see :func:`costate_estimate`).

>>> import casadi as ca
>>> x, u, w = ca.SX.sym("x", 1), ca.SX.sym("u", 1), ca.SX.sym("w", 0)
>>> sol = solve_trapezoidal(f=u, L=0.5 * u**2, x=x, u=u, w=w, t=np.linspace(0, 1, 21),
...                        boundary=lambda xa, xb: ca.vertcat(xa[0], xb[0] - 1.0))
>>> round(sol["cost"], 6)        # minimum-effort 0 -> 1 in unit time: u = 1, J = 1/2
0.5
"""

from __future__ import annotations

import time

import numpy as np
import sympy as sp

from rollingrobots.perturb import perturb_guess
from rollingrobots.progress import progress as _bar

__all__ = ["sympy_to_casadi", "solve_trapezoidal", "costate_estimate", "DirectTranscriptionError",
           "richardson", "mesh_richardson", "SAME_EXTREMAL_PATH_TOL"]

#: Two direct solutions of one problem on a coarse and a finer mesh are taken for the same
#: extremal when their paths (the compared coordinates, at the coarse nodes) differ by at most
#: this, and only then does :func:`richardson` form their extrapolated cost.  Units: those of the
#: compared coordinates -- the ball's GC position in radii, the disk's angles in radians, the
#: yoke's shell versor (unitless) and position (m, on a path 0.22 m long).  The same extremal on two meshes differs by the trapezoidal O(h^2) error,
#: measured on the book's meshes: 1.5e-4, 1.7e-4 and 1.9e-4 radii between 150 and 300 intervals
#: at Fig. 3.3's obstacle (relu4, tanh) and on the course (warm starts); 2.6e-4 and 5.0e-4
#: radii between 150 intervals and the indirect solution at the obstacle's switch pair
#: (tests/expected/pr_obstacle_branches.json, pair_cold_max_z_difference); 2.2e-3 / 1.8e-3 rad
#: in the masses' angles between the disk's 200 and 400 intervals (warm / cold start); 1.0e-4
#: and 4.9e-4 in the yoke's shell path between fiori-optimal's 200 / 400 and 80 / 160 intervals.
#: Different extremals differ by their detour or their motions: 0.117 to 0.16 radii between the
#: cold starts' two meshes at Fig. 3.3's obstacle and on the course, 6.6 rad in the masses'
#: angles between the disk's two extremals (no second extremal of the yoke's task has been
#: found to measure).  2e-2 lies a factor 9 above the largest
#: same-extremal difference and 6 below the smallest different-extremal one.  A mesh much
#: coarser than the book's raises the same extremal's difference as h^2: pass ``tol`` then.
SAME_EXTREMAL_PATH_TOL = 2e-2


class DirectTranscriptionError(RuntimeError):
    """IPOPT did not converge; the message carries its status and the constraint violation."""


def _IterationBar(nz: int, ng: int, bar):
    """An IPOPT ``iteration_callback`` (a CasADi Callback) that advances ``bar`` once per iteration
    and shows the cost and the largest constraint violation (the constraints are equalities g = 0)."""
    import casadi as ca

    class IterationBar(ca.Callback):
        def __init__(self):
            ca.Callback.__init__(self)
            self.construct("iteration_bar", {})

        def get_n_in(self):
            return ca.nlpsol_n_out()

        def get_n_out(self):
            return 1

        def get_name_in(self, i):
            return ca.nlpsol_out(i)

        def get_name_out(self, i):
            return "ret"

        def get_sparsity_in(self, i):
            n = ca.nlpsol_out(i)
            if n == "f":
                return ca.Sparsity.scalar()
            if n in ("x", "lam_x"):
                return ca.Sparsity.dense(nz)
            if n in ("g", "lam_g"):
                return ca.Sparsity.dense(ng)
            return ca.Sparsity(0, 0)

        def eval(self, arg):
            g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
            bar.update(1)
            bar.set_postfix_str(f"cost {float(arg[ca.nlpsol_out().index('f')]):.6g}, "
                                f"violation {np.max(np.abs(g)) if g.size else 0.0:.1e}", refresh=False)
            return [0]

    return IterationBar()


def sympy_to_casadi(exprs, symbols, values):
    """Evaluate SymPy expressions with CasADi objects substituted for ``symbols``.

    ``values`` are CasADi scalars (or numbers) in the order of ``symbols``; returns a CasADi
    column with one entry per expression.  Uses ``sympy.lambdify`` with CasADi's elementary functions.
    """
    import casadi as ca

    ns = {name: getattr(ca, name) for name in ("sin", "cos", "tan", "tanh", "exp", "log", "sqrt", "fabs")}
    ns["Abs"] = ca.fabs
    fn = sp.lambdify(list(symbols), list(sp.Matrix(exprs)), modules=[ns])
    return ca.vertcat(*fn(*values))


def solve_trapezoidal(*, f, L, x, u, w, t, boundary, W=None, x_guess=None, u_guess=None, x_bounds=None,
                      u_bounds=None, tol: float = 1e-9, max_iter: int = 500, verbose: bool = False,
                      derivatives: str = "structured", p=None, P=None) -> dict:
    """Solve the transcribed problem with IPOPT.

    Parameters
    ----------
    f, L : CasADi SX expressions of ``x`` (nx), ``u`` (nu), ``w`` (nw): dynamics and running cost.
    t : (N + 1,) increasing nodes.  ``W`` : (N + 1, nw) per-node inputs.
    boundary : callable (x_0, x_N) -> CasADi column of equalities.
    x_guess (N + 1, nx), u_guess (N + 1, nu) : initial guess (default zeros).
    x_bounds, u_bounds : optional (lower, upper) arrays of length nx / nu.
    p, P : optional CasADi SX parameters that ``f`` and ``L`` depend on, and their values (the
        same at every node).  Numbers that change from solve to solve (an obstacle's centre, say)
        passed this way leave f and L the same functions, so that what is compiled for them
        (:mod:`rollingrobots.compiled`) serves every solve.
    derivatives : ``"structured"`` (default) gives IPOPT the constraint Jacobian and the
        Lagrangian's Hessian assembled node by node from CasADi's derivatives of f and L
        (:func:`rollingrobots.direct_derivatives.structured_derivatives`: the same numbers up to
        rounding, a few times cheaper to evaluate); ``"casadi"`` lets CasADi differentiate the
        whole transcription itself (the reference the tests compare with).

    Returns a dict with ``t``, ``x`` (N+1, nx), ``u`` (N+1, nu), ``cost``, ``mu`` (N, nx) defect
    multipliers, ``iterations``, ``seconds``, ``max_violation``.  Raises :class:`DirectTranscriptionError`
    if IPOPT does not report success.
    """
    import casadi as ca

    t = np.asarray(t, float)
    if t.ndim != 1 or t.size < 3 or np.any(np.diff(t) <= 0):
        raise ValueError(f"t must be at least 3 increasing nodes; got shape {t.shape}")
    if derivatives not in ("structured", "casadi"):
        raise ValueError(f"derivatives must be 'structured' or 'casadi'; got {derivatives!r}")
    N1 = t.size
    nx, nu, nw = x.numel(), u.numel(), w.numel()
    W = np.zeros((N1, nw)) if W is None else np.asarray(W, float).reshape(N1, nw)
    if p is not None:            # the parameters as per-node inputs that do not change along t
        P = np.asarray(P, float).ravel()
        if P.size != p.numel():
            raise ValueError(f"P has {P.size} values for the {p.numel()} parameters p")
        w, W, nw = ca.vertcat(w, p), np.hstack([W, np.tile(P, (N1, 1))]), nw + p.numel()
    F = ca.Function("f", [x, u, w], [f]).map(N1)
    Lf = ca.Function("L", [x, u, w], [L]).map(N1)
    # MX decision variables with the mapped dynamics as one function node: the NLP's derivatives are
    # the functions' own (not an expanded copy per node), so setting up large problems stays fast.
    X = ca.MX.sym("X", nx, N1)
    U = ca.MX.sym("U", nu, N1)
    h = ca.DM(np.diff(t)).T
    FX = F(X, U, ca.DM(W.T))
    LX = Lf(X, U, ca.DM(W.T))
    defects = X[:, 1:] - X[:, :-1] - 0.5 * ca.repmat(h, nx, 1) * (FX[:, :-1] + FX[:, 1:])
    J = ca.sum2(0.5 * h * (LX[:, :-1] + LX[:, 1:]))
    bnd = boundary(X[:, 0], X[:, -1])
    g = ca.vertcat(ca.reshape(defects, -1, 1), bnd)
    z = ca.vertcat(ca.reshape(X, -1, 1), ca.reshape(U, -1, 1))
    # show_eval_warnings off: a trial point of IPOPT's line search where f or g is NaN (e.g. the cold
    # start of Fig. 3.3) is rejected and the step shortened -- routine, and the outcome is judged by
    # IPOPT's return status below; CasADi's one-line warning for it landed in the chapters' outputs
    opts = {"ipopt.tol": tol, "ipopt.max_iter": max_iter, "ipopt.print_level": 5 if verbose else 0,
            "print_time": False, "ipopt.sb": "yes", "show_eval_warnings": bool(verbose)}
    if derivatives == "structured":
        from rollingrobots.direct_derivatives import structured_derivatives

        opts["jac_g"], opts["hess_lag"] = structured_derivatives(
            f=f, L=L, x=x, u=u, w=w, t=t, W=W, boundary=boundary, X=X, U=U, z=z, g=g)
    bar = _bar(total=max_iter, desc="direct transcription (IPOPT)", unit="iter")
    if not bar.disable:       # the callback costs a little per iteration: only when a bar is drawn
        opts["iteration_callback"] = _IterationBar(z.numel(), g.numel(), bar)
    solver = ca.nlpsol("direct", "ipopt", {"x": z, "f": J, "g": g}, opts)
    xg = np.zeros((N1, nx)) if x_guess is None else np.asarray(x_guess, float)
    ug = np.zeros((N1, nu)) if u_guess is None else np.asarray(u_guess, float)
    z0 = np.concatenate([xg.T.reshape(-1, order="F"), ug.T.reshape(-1, order="F")])
    z0 = perturb_guess(z0, "direct.solve_trapezoidal")     # make test-portable's switch (off: z0 itself)
    lbz, ubz = -np.inf * np.ones(z0.size), np.inf * np.ones(z0.size)
    if x_bounds is not None:
        lbz[: nx * N1] = np.tile(np.asarray(x_bounds[0], float), N1)
        ubz[: nx * N1] = np.tile(np.asarray(x_bounds[1], float), N1)
    if u_bounds is not None:
        lbz[nx * N1:] = np.tile(np.asarray(u_bounds[0], float), N1)
        ubz[nx * N1:] = np.tile(np.asarray(u_bounds[1], float), N1)
    t0 = time.perf_counter()
    res = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=0, ubg=0)
    seconds = time.perf_counter() - t0
    bar.close()
    stats = solver.stats()
    gval = np.asarray(res["g"]).ravel()
    viol = float(np.max(np.abs(gval)))
    if not stats.get("success", False):
        raise DirectTranscriptionError(f"IPOPT did not converge: status {stats.get('return_status')!r} after "
                                       f"{stats.get('iter_count')} iterations, max constraint violation {viol:.3e}")
    zs = np.asarray(res["x"]).ravel()
    Xs = zs[: nx * N1].reshape(N1, nx)
    Us = zs[nx * N1:].reshape(N1, nu)
    mu = np.asarray(res["lam_g"]).ravel()[: nx * (N1 - 1)].reshape(N1 - 1, nx)
    return {"t": t, "x": Xs, "u": Us, "cost": float(res["f"]), "mu": mu, "iterations": int(stats["iter_count"]),
            "seconds": seconds, "max_violation": viol}


def costate_estimate(sol: dict) -> np.ndarray:
    """lambda at the nodes, (N + 1, nx), from the defect multipliers (lambda = -mu at interval midpoints).

    Interior nodes average the two neighbouring midpoints; the end nodes extrapolate linearly.
    """
    mu = -np.asarray(sol["mu"])
    t = np.asarray(sol["t"])
    tm = 0.5 * (t[1:] + t[:-1])
    return _extrapolated(t, tm, mu)


def _extrapolated(t, tm, vals):
    out = np.empty((t.size, vals.shape[1]))
    for k in range(vals.shape[1]):
        out[:, k] = np.interp(t, tm, vals[:, k])
        for end, (i0, i1) in ((0, (0, 1)), (-1, (-1, -2))):
            slope = (vals[i1, k] - vals[i0, k]) / (tm[i1] - tm[i0])
            out[end, k] = vals[i0, k] + slope * (t[end] - tm[i0])
    return out


def richardson(costs, paths, *, order: int = 2, tol: float = SAME_EXTREMAL_PATH_TOL) -> dict:
    """The Richardson value of one problem's costs on two meshes -- only if both found one extremal.

    ``costs`` = (J_coarse, J_fine); ``paths`` = ((t_coarse, X_coarse), (t_fine, X_fine)), the
    uniform mesh nodes and the compared coordinates X at them (one row per node).  The fine path
    is interpolated linearly to the coarse nodes (exact at nested meshes) and its largest
    distance from the coarse one is ``path_difference``.  Within ``tol`` the two are one extremal
    and the cost error C h^order of the scheme (order 2: the trapezoidal rule of
    :func:`solve_trapezoidal`) is removed: with r = h_coarse / h_fine,
    ``extrapolated`` = (r^order J_fine - J_coarse) / (r^order - 1), (4 J_fine - J_coarse) / 3 at
    r = 2.  Beyond ``tol`` the meshes reached different extremals and an extrapolation between
    them is the value of none: ``extrapolated`` is None, and each mesh's cost stands on its own.
    Returns ``extrapolated``, ``same_extremal`` and ``path_difference``.

    >>> t1, t2 = np.linspace(0, 1, 11), np.linspace(0, 1, 21)
    >>> one = richardson((1.04, 1.01), ((t1, np.sin(t1)), (t2, np.sin(t2) + 1e-4)))
    >>> round(one["extrapolated"], 12), one["same_extremal"]      # (4 * 1.01 - 1.04) / 3
    (1.0, True)
    >>> two = richardson((1.04, 1.01), ((t1, np.sin(t1)), (t2, -np.sin(t2))))
    >>> two["extrapolated"], two["same_extremal"], round(two["path_difference"], 4)
    (None, False, 1.6829)
    """
    if not tol > 0:
        raise ValueError(f"tol = {tol} is out of range (valid range: > 0)")
    if int(order) != order or order < 1:
        raise ValueError(f"order = {order} is out of range (valid: integer >= 1)")
    (t1, X1), (t2, X2) = ((np.asarray(t, float), np.asarray(X, float)) for t, X in paths)
    X1, X2 = (X.reshape(X.shape[0], -1) for X in (X1, X2))
    for t, X in ((t1, X1), (t2, X2)):
        if t.ndim != 1 or t.size < 2 or X.shape[0] != t.size:
            raise ValueError(f"a path has {X.shape[0]} rows on {t.size} nodes "
                             "(valid: one row per node, >= 2 nodes)")
    if X1.shape[1] != X2.shape[1]:
        raise ValueError(f"the paths compare {X1.shape[1]} and {X2.shape[1]} coordinates (valid: the same)")
    if not (np.isclose(t1[0], t2[0]) and np.isclose(t1[-1], t2[-1])):
        raise ValueError(f"the meshes span [{t1[0]}, {t1[-1]}] and [{t2[0]}, {t2[-1]}] "
                         "(valid: the same interval)")
    r = (t2.size - 1) / (t1.size - 1)           # h_coarse / h_fine on uniform meshes
    if not r > 1:
        raise ValueError(f"the second mesh has {t2.size - 1} intervals, the first {t1.size - 1} "
                         "(valid: the second finer)")
    X2_at_1 = np.column_stack([np.interp(t1, t2, X2[:, k]) for k in range(X2.shape[1])])
    diff = float(np.max(np.abs(X1 - X2_at_1)))
    same = bool(diff <= tol)                    # a NaN difference is not the same extremal
    c1, c2 = (float(c) for c in costs)
    value = (r**order * c2 - c1) / (r**order - 1) if same else None
    return {"extrapolated": value, "same_extremal": same, "path_difference": diff}


def mesh_richardson(coarse: dict, fine: dict, columns, **kw) -> dict:
    """:func:`richardson` of two solutions of :func:`solve_trapezoidal` (``t``, ``x``, ``cost``),
    their paths compared in the state ``columns`` (an index list or a slice); ``kw`` as
    :func:`richardson`'s."""
    return richardson((coarse["cost"], fine["cost"]),
                      ((coarse["t"], coarse["x"][:, columns]), (fine["t"], fine["x"][:, columns])), **kw)
