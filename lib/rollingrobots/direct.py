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

__all__ = ["sympy_to_casadi", "solve_trapezoidal", "costate_estimate", "DirectTranscriptionError"]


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
                      u_bounds=None, tol: float = 1e-9, max_iter: int = 500, verbose: bool = False) -> dict:
    """Solve the transcribed problem with IPOPT.

    Parameters
    ----------
    f, L : CasADi SX expressions of ``x`` (nx), ``u`` (nu), ``w`` (nw): dynamics and running cost.
    t : (N + 1,) increasing nodes.  ``W`` : (N + 1, nw) per-node inputs.
    boundary : callable (x_0, x_N) -> CasADi column of equalities.
    x_guess (N + 1, nx), u_guess (N + 1, nu) : initial guess (default zeros).
    x_bounds, u_bounds : optional (lower, upper) arrays of length nx / nu.

    Returns a dict with ``t``, ``x`` (N+1, nx), ``u`` (N+1, nu), ``cost``, ``mu`` (N, nx) defect
    multipliers, ``iterations``, ``seconds``, ``max_violation``.  Raises :class:`DirectTranscriptionError`
    if IPOPT does not report success.
    """
    import casadi as ca

    t = np.asarray(t, float)
    if t.ndim != 1 or t.size < 3 or np.any(np.diff(t) <= 0):
        raise ValueError(f"t must be at least 3 increasing nodes; got shape {t.shape}")
    N1 = t.size
    nx, nu, nw = x.numel(), u.numel(), w.numel()
    W = np.zeros((N1, nw)) if W is None else np.asarray(W, float).reshape(N1, nw)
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
