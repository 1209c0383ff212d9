"""The disk's optimal maneuver (Putkaradze & Rogers Sec. 3.1): direct warm start, indirect TPBVP, continuation.

The extremals it finds are certified (second-order conditions) by :mod:`rollingrobots.ball.disk_second_order`.

Pipeline (:meth:`DiskManeuver.solve`):

1. direct transcription (:mod:`rollingrobots.direct`, trapezoidal collocation + IPOPT) at the weak
   tracking weight ``alpha_start``: no costate guess needed; its defect multipliers estimate lambda;
2. the multipliers nu of the final conditions by linear least squares from lambda(b) = G_x(b)^T;
3. the TPBVP (3.28) with ``scipy.integrate.solve_bvp`` (generated right-hand side, Jacobian and
   boundary-condition Jacobians, nu as unknown parameters), then natural-parameter continuation
   (:mod:`rollingrobots.continuation`) in mu with alpha = alpha_start (alpha / alpha_start)^mu;
4. a second direct solve at the final alpha, for the cost comparison.

:func:`verify` checks the result by means independent of the generated code where possible.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from rollingrobots import paths as rr_paths
from rollingrobots.ball import dynamics, paths
from rollingrobots.ball.disk_tpbvp import DiskProblem
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.continuation import BVPSolveError, solve_bvp_checked
from rollingrobots.generated import disk_control_n2 as gen

__all__ = ["DiskManeuver", "BVPSolveError", "verify", "cold_comparison", "direct_richardson", "net_turns",
           "gravity_acceleration_cap"]


@dataclass(frozen=True)
class DiskManeuver:
    robot: BallParameters
    a: float
    b: float
    z_a: float
    z_b: float
    a_e: float
    b_e: float
    eps: float
    theta_a: tuple
    phi_a: float
    gamma: tuple
    alpha_start: float
    alpha: float
    beta: float = 0.0
    delta: float = 0.0
    direct_intervals: int = 200
    bvp_tol: float = 1e-8

    def __post_init__(self):
        if not self.b > self.a:
            raise ValueError(f"b = {self.b} must be greater than a = {self.a}")
        if len(self.theta_a) != self.robot.n:
            raise ValueError(f"theta_a = {list(self.theta_a)} needs one entry per mass (n = {self.robot.n})")
        if not (self.alpha_start > 0 and self.alpha > 0):
            raise ValueError(f"alpha_start = {self.alpha_start}, alpha = {self.alpha} must be > 0 "
                             "(the continuation runs in log alpha)")
        for name in ("beta", "delta"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} = {getattr(self, name)} is out of range (valid range: >= 0)")
        if int(self.direct_intervals) != self.direct_intervals or self.direct_intervals < 10:
            raise ValueError(f"direct_intervals = {self.direct_intervals} is out of range (valid: integer >= 10)")
        if not 0 < self.bvp_tol < 1e-2:
            raise ValueError(f"bvp_tol = {self.bvp_tol} is out of range (valid range: 0 < tol < 1e-2)")
        DiskProblem(self.robot, tuple(self.gamma))          # validates the rails and gamma

    @classmethod
    def from_json(cls, name: str = "pr_disk_tracking.json", **overrides) -> "DiskManeuver":
        raw = {k: v for k, v in rr_paths.load_json(name).items() if not k.startswith("_")}
        robot = BallParameters.from_json(raw.pop("robot"))
        unknown = set(overrides) - set(raw)
        if unknown:
            raise ValueError(f"unknown maneuver setting(s) {sorted(unknown)}; valid: {', '.join(sorted(raw))}")
        raw.update(overrides)
        raw["theta_a"], raw["gamma"] = tuple(raw["theta_a"]), tuple(raw["gamma"])
        return cls(robot=robot, **raw)

    # -- the problem at a given tracking weight --------------------------------------------

    def problem(self, alpha: float) -> DiskProblem:
        return DiskProblem(self.robot, tuple(self.gamma), alpha=alpha, beta=self.beta, delta=self.delta,
                           z_a=self.z_a, phi_a=self.phi_a)

    def alpha_at(self, mu: float) -> float:
        """The continuation path alpha(mu) = alpha_start (alpha / alpha_start)^mu, mu in [0, 1]."""
        return float(self.alpha_start * (self.alpha / self.alpha_start) ** mu)

    @property
    def targets(self) -> np.ndarray:
        n = self.robot.n
        return np.array([*self.theta_a, *np.zeros(n), 0.0, 0.0, *np.zeros(n), self.z_b, 0.0])

    def z_d(self, t):
        return paths.desired_path(t, self.z_a, self.z_b, self.a_e, self.b_e, self.eps)[0]

    def z_d_dot(self, t, h: float = 1e-6):
        return (self.z_d(np.asarray(t) + h) - self.z_d(np.asarray(t) - h)) / (2 * h)

    def z(self, phi):
        """GC position z = z_a - r (phi - phi_a) (rolling without slipping)."""
        return self.z_a - self.robot.r * (np.asarray(phi) - self.phi_a)

    # -- direct transcription ----------------------------------------------------------------

    def casadi_model(self, alpha: float) -> dict:
        """(3.18) at tracking weight ``alpha`` as CasADi expressions, for the direct transcription.

        Returns ``f``, ``L`` (SX of the symbols ``x`` (2n + 2), ``u`` (n), ``w`` (1, the desired
        position z_d)) and ``boundary(x_a, x_b)``, the equalities (3.7), (3.8): the SymPy
        derivation of :mod:`rollingrobots.ball.disk_control` translated, not a second model.
        :meth:`direct` solves it; :mod:`rollingrobots.ball.disk_second_order` differentiates it.
        """
        import casadi as ca

        from rollingrobots.ball import disk_control
        from rollingrobots.direct import sympy_to_casadi

        p, n = self.robot, self.robot.n
        d = disk_control.derive(n)
        s = d["symbols"]
        prob = self.problem(alpha)
        par_syms = [s["r"], s["g"], s["d2"], *s["m"], *s["zeta0"], *s["gamma"], s["alpha"], s["beta"], s["delta"],
                    s["z_a"], s["phi_a"], s["Fe1"]]
        x, u, w = ca.SX.sym("x", 2 * n + 2), ca.SX.sym("u", n), ca.SX.sym("w", 1)
        syms = [*d["x"], *s["u"], s["z_d"], *par_syms]
        vals = [*(x[i] for i in range(2 * n + 2)), *(u[i] for i in range(n)), w[0], *prob.vector]
        for i, rail in enumerate(p.rails):
            for k in range(3):
                Zk = rail.derivative_with(x[i], k, ca.cos, ca.sin)
                syms += list(s["Z"][i][k])
                vals += [Zk[0], Zk[2]]
        f = sympy_to_casadi(d["f"], syms, vals)
        L = sympy_to_casadi([d["L"]], syms, vals)
        sigma_syms = [*d["x"], *par_syms, *s["theta_a"], *s["thetad_a"], s["zdot_a"], s["Delta_b"], *s["thetad_b"],
                      s["z_b"], s["zdot_b"]]

        def boundary(xa, xb):
            tg = list(self.targets)
            sig = sympy_to_casadi(d["sigma"], sigma_syms, [*(xa[i] for i in range(2 * n + 2)), *prob.vector, *tg])
            zb_syms, zb_vals = [], []
            for i, rail in enumerate(p.rails):
                Z0 = rail.derivative_with(xb[i], 0, ca.cos, ca.sin)
                zb_syms += list(s["Z"][i][0])
                zb_vals += [Z0[0], Z0[2]]
            psi = sympy_to_casadi(d["psi"], sigma_syms + zb_syms,
                                  [*(xb[i] for i in range(2 * n + 2)), *prob.vector, *tg, *zb_vals])
            return ca.vertcat(sig, psi)

        return {"f": f, "L": L, "x": x, "u": u, "w": w, "boundary": boundary}

    def direct(self, alpha: float, intervals: int | None = None, guess: dict | None = None) -> dict:
        """Trapezoidal collocation of (3.18) at tracking weight ``alpha`` (IPOPT through CasADi)."""
        from rollingrobots.direct import costate_estimate, solve_trapezoidal

        p, n = self.robot, self.robot.n
        model = self.casadi_model(alpha)
        f, L, x, u, w, boundary = (model[k] for k in ("f", "L", "x", "u", "w", "boundary"))
        N = int(intervals or self.direct_intervals)
        t = np.linspace(self.a, self.b, N + 1)
        if guess is None:                      # masses resting, disk rolling along the desired path
            xg = np.zeros((N + 1, 2 * n + 2))
            xg[:, :n] = self.theta_a
            xg[:, 2 * n] = self.phi_a - (self.z_d(t) - self.z_a) / p.r
            ug = None
        else:
            xg = np.column_stack([np.interp(t, guess["t"], guess["x"][:, k]) for k in range(2 * n + 2)])
            ug = np.column_stack([np.interp(t, guess["t"], guess["u"][:, k]) for k in range(n)])
        sol = solve_trapezoidal(f=f, L=L, x=x, u=u, w=w, t=t, W=self.z_d(t)[:, None], boundary=boundary,
                                x_guess=xg, u_guess=ug)
        sol["lambda"] = costate_estimate(sol)
        sol["alpha"] = alpha
        return sol

    def cold_guess(self, intervals: int | None = None) -> dict:
        """A guess that knows nothing of any solution: rest, the masses at their initial angles,
        the GC on the straight line from z_a to z_b at constant speed (phi from z = z_a - r (phi - phi_a)).

        The direct method started from this guess checks the indirect method
        independently (the warm-started direct solve of :meth:`solve` starts from the indirect
        solution and so cannot disagree with it).
        """
        n = self.robot.n
        N = int(intervals or self.direct_intervals)
        t = np.linspace(self.a, self.b, N + 1)
        x = np.zeros((N + 1, 2 * n + 2))
        x[:, :n] = self.theta_a
        z_line = self.z_a + (self.z_b - self.z_a) * (t - self.a) / (self.b - self.a)
        x[:, 2 * n] = self.phi_a - (z_line - self.z_a) / self.robot.r
        return {"t": t, "x": x, "u": np.zeros((N + 1, n))}

    def direct_cold(self, alpha: float | None = None, intervals: int | None = None) -> dict:
        """The direct method at tracking weight ``alpha`` (default: the final one) from :meth:`cold_guess`."""
        alpha = self.alpha if alpha is None else alpha
        return self.direct(alpha, intervals, guess=self.cold_guess(intervals))

    # -- the indirect method -------------------------------------------------------------------

    def _bc_functions(self, prob: DiskProblem):
        tg = self.targets
        ny = 4 * self.robot.n + 4
        n_init = 2 * self.robot.n + 2

        def bc(ya, yb, nu):
            Z = prob.rails_at(yb[: self.robot.n][None])
            return np.concatenate([gen.initial_conditions(ya, prob.vector, tg),
                                   gen.final_conditions(yb, nu, Z[0][0], Z[1][0], prob.vector, tg)])

        def bc_jac(ya, yb, nu):
            Z = prob.rails_at(yb[: self.robot.n][None])
            Ja = gen.initial_conditions_jacobian(ya, prob.vector, tg)
            Jb = gen.final_conditions_jacobian(yb, nu, Z[0][0], Z[1][0], Z[2][0], prob.vector, tg)
            nb, k = Jb.shape[0], Jb.shape[1] - ny
            return (np.vstack([Ja, np.zeros((nb, ny))]), np.vstack([np.zeros((n_init, ny)), Jb[:, :ny]]),
                    np.vstack([np.zeros((n_init, k)), Jb[:, ny:]]))

        return bc, bc_jac

    def nu_estimate(self, alpha: float, yb) -> np.ndarray:
        """nu from lambda(b) = G_x(b)^T in the least-squares sense (G is linear in nu)."""
        prob = self.problem(alpha)
        Z = prob.rails_at(np.asarray(yb)[: self.robot.n][None])
        k = self.robot.n + 3
        J = gen.final_conditions_jacobian(yb, np.zeros(k), Z[0][0], Z[1][0], Z[2][0], prob.vector, self.targets)
        r0 = gen.final_conditions(yb, np.zeros(k), Z[0][0], Z[1][0], prob.vector, self.targets)
        return np.linalg.lstsq(J[k:, -k:], -r0[k:], rcond=None)[0]

    def indirect(self, alpha: float, t, y, nu, *, tol: float | None = None, analytic_jacobians: bool = True,
                 max_nodes: int = 200_000):
        """solve_bvp on (3.28) from the guess (t, y, nu); returns the scipy result, or raises BVPSolveError."""
        prob = self.problem(alpha)
        k = len(nu)
        bc, bc_jac = self._bc_functions(prob)

        def fun(tt, yy, _nu):
            return prob.rhs(yy, self.z_d(tt))

        def fun_jac(tt, yy, _nu):
            return prob.jacobian(yy, self.z_d(tt)), np.zeros((yy.shape[0], k, tt.size))

        jac = dict(fun_jac=fun_jac, bc_jac=bc_jac) if analytic_jacobians else {}
        res = solve_bvp_checked(fun, bc, t, y, nu, tol=tol or self.bvp_tol, max_nodes=max_nodes,
                                where=f"alpha = {alpha:.6g}", **jac)
        res.alpha = alpha
        return res

    def cost(self, res, n_fine: int = 4001) -> float:
        """J of (3.11) for fixed a, b: Simpson's rule of L at u = pi on a fine grid of the interpolant."""
        from scipy.integrate import simpson

        tt = np.linspace(self.a, self.b, n_fine)
        Y = res.sol(tt)
        prob = self.problem(res.alpha)
        Z = prob.rails_at(Y[: self.robot.n].T)
        return float(simpson(gen.running_cost(Y.T, Z[0], Z[1], prob.vector, self.z_d(tt)), x=tt))

    def solve(self, progress=None) -> dict:
        """The whole pipeline; returns the final solve_bvp result, the direct solutions, the path and timings."""
        from rollingrobots.continuation import natural_parameter

        from rollingrobots.ball import disk_control

        say = progress or (lambda *_: None)
        disk_control.derive(self.robot.n)     # the SymPy derivation behind the direct method (cached; not timed)
        t0 = time.perf_counter()
        say(f"direct transcription at alpha = {self.alpha_start:g} ({self.direct_intervals} intervals)")
        warm = self.direct(self.alpha_start)
        say(f"  IPOPT: cost {warm['cost']:.8g} in {warm['iterations']} iterations, {warm['seconds']:.2f} s")
        y0 = np.vstack([warm["x"].T, warm["lambda"].T])
        guess0 = (warm["t"], y0, self.nu_estimate(self.alpha_start, y0[:, -1]))

        def corrector(mu, guess):
            alpha = self.alpha_at(mu)
            try:
                res = self.indirect(alpha, *guess)
            except BVPSolveError as exc:
                return guess, {"success": False, "cost": float("nan"), "residual": float("inf"), "nodes": 0,
                               "error": str(exc)}
            return (res.x, res.y, res.p), {"success": True, "cost": self.cost(res),
                                           "residual": float(np.max(res.rms_residuals)), "nodes": res.x.size,
                                           "result": res}

        say(f"indirect method (solve_bvp) and continuation alpha = {self.alpha_start:g} -> {self.alpha:g}")
        (tf, yf, nuf), path = natural_parameter(corrector, guess0, 0.0, 1.0, step=0.25, progress=say)
        final = self.indirect(self.alpha, tf, yf, nuf)
        solve_seconds = time.perf_counter() - t0
        say(f"direct transcription at alpha = {self.alpha:g}, for comparison")
        direct_final = self.direct(self.alpha, guess=warm)
        return {"result": final, "warm_start": warm, "direct": direct_final, "path": path,
                "solve_seconds": solve_seconds}


def _disk_kinematics(man: DiskManeuver, Y, u):
    """Gamma, Omega, Omega' of the disk in the ball's frame convention (rotation about e2 by -phi)."""
    n = man.robot.n
    phi, phid = Y[2 * n], Y[2 * n + 1]
    kappa = dynamics.disk_phi_ddot(man.robot, phi, phid, Y[:n].T, Y[n:2 * n].T, u.T)
    zero = np.zeros_like(phi)
    Gamma = np.stack([np.sin(phi), zero, np.cos(phi)], -1)
    return Gamma, np.stack([zero, -phid, zero], -1), np.stack([zero, -kappa, zero], -1)


def verify(man: DiskManeuver, out: dict, n_fine: int = 4001) -> dict:
    """Checks of a solved maneuver, each by means independent of the generated code where possible.

    - ``bc_residual``: the boundary conditions (3.7), (3.8), lambda(b) = G_x(b)^T at the solution;
    - ``max_bvp_residual``: solve_bvp's maximum relative collocation residual;
    - ``max_abs_H_u``: H_u of (3.23) evaluated with the hand-written (2.6) ``dynamics.disk_phi_ddot``
      (d kappa / d u by central differences), at the control u = pi used by the solution;
    - ``hamiltonian_balance``: max |H^(t) - H^(a) - int_a^t dH^/ds ds| (H^ depends on t only through z_d),
      beside ``H_hat_variation`` = max H^ - min H^ (the balance is not trivial: H^ does change);
    - ``resimulation_error``: max |z_sim - z| when the uncontrolled equation (2.6) is integrated
      (solve_ivp, rtol 1e-11) from the initial state with the solution's u(t);
    - ``min_normal_force`` (Remark 3.2.1, N > 0 keeps the disk on the floor), ``z_final``, speeds
      (``max_speed``: the re-simulation retraces a moving disk, not one at rest).
    """
    from scipy.integrate import cumulative_simpson, solve_ivp

    res = out["result"]
    prob = man.problem(res.alpha)
    n = man.robot.n
    bc, _ = man._bc_functions(prob)
    tt = np.linspace(man.a, man.b, n_fine)
    Y = res.sol(tt)
    zd = man.z_d(tt)
    u = prob.control(Y, zd)
    # H_u with the hand formula of the dynamics module
    h = 1e-6
    dk = []
    for i in range(n):
        e = np.zeros_like(u)
        e[i] = h
        kp = dynamics.disk_phi_ddot(man.robot, Y[2 * n], Y[2 * n + 1], Y[:n].T, Y[n:2 * n].T, (u + e).T)
        km = dynamics.disk_phi_ddot(man.robot, Y[2 * n], Y[2 * n + 1], Y[:n].T, Y[n:2 * n].T, (u - e).T)
        dk.append((kp - km) / (2 * h))
    lam = Y[2 * n + 2:]
    H_u = np.array([man.gamma[i] * u[i] + lam[n + i] + lam[2 * n + 1] * dk[i] for i in range(n)])
    # H^ balance: dH^/dt = partial_t H^ = -alpha (z - z_d) z_d'
    H = prob.regular_hamiltonian(Y, zd)
    dHdt = -res.alpha * (man.z(Y[2 * n]) - zd) * man.z_d_dot(tt)
    balance = float(np.max(np.abs(H - H[0] - cumulative_simpson(dHdt, x=tt, initial=0.0))))
    # re-simulate the uncontrolled disk under u(t)
    from scipy.interpolate import CubicSpline

    u_of_t = CubicSpline(tt, u.T)

    def rhs(t, x):
        ut = u_of_t(t)
        k = dynamics.disk_phi_ddot(man.robot, x[2 * n], x[2 * n + 1], x[:n], x[n:2 * n], ut)
        return np.concatenate([x[n:2 * n], ut, [x[2 * n + 1], k]])

    sim = solve_ivp(rhs, (man.a, man.b), Y[:2 * n + 2, 0], t_eval=tt, rtol=1e-11, atol=1e-12, method="DOP853")
    resim = float(np.max(np.abs(man.z(sim.y[2 * n]) - man.z(Y[2 * n]))))
    Gamma, Omega, Omega_dot = _disk_kinematics(man, Y, u)
    N = dynamics.normal_force(man.robot, Gamma, Omega, Omega_dot, Y[:n].T, Y[n:2 * n].T, u.T)
    return {
        "bc_residual": float(np.max(np.abs(bc(res.y[:, 0], res.y[:, -1], res.p)))),
        "max_bvp_residual": float(np.max(res.rms_residuals)),
        "max_abs_H_u": float(np.max(np.abs(H_u))),
        "hamiltonian_balance": balance,
        "H_hat_variation": float(np.ptp(H)),
        "resimulation_error": resim,
        "min_normal_force": float(np.min(N)),
        "z_final": float(man.z(Y[2 * n, -1])),
        "final_speed": float(abs(man.robot.r * Y[2 * n + 1, -1])),
        "max_speed": float(np.max(np.abs(man.robot.r * Y[2 * n + 1]))),
        "max_tracking_error": float(np.max(np.abs(man.z(Y[2 * n]) - zd))),
        "max_abs_u": float(np.max(np.abs(u))),
        "nodes": int(res.x.size),
        "samples": {"t": tt, "y": Y, "u": u, "z_d": zd, "normal_force": N, "H_hat": H},
    }


def mesh_refinement(man: DiskManeuver, out: dict, factor: float = 100.0) -> dict:
    """Re-solve at a looser tolerance (bvp_tol * factor), from every fourth node; compare the costs."""
    res = out["result"]
    keep = np.unique(np.r_[np.arange(0, res.x.size, 4), res.x.size - 1])
    loose = man.indirect(res.alpha, res.x[keep], res.y[:, keep], res.p, tol=man.bvp_tol * factor)
    return {"tol_loose": man.bvp_tol * factor, "nodes_loose": int(loose.x.size), "cost_loose": man.cost(loose),
            "tol_tight": man.bvp_tol, "nodes_tight": int(res.x.size), "cost_tight": man.cost(res)}


def net_turns(man: DiskManeuver, x) -> list:
    """Net turns (theta_i(b) - theta_i(a)) / 2 pi of each mass, from states x of shape (2n + 2, m)."""
    n = man.robot.n
    return ((np.asarray(x)[:n, -1] - np.asarray(x)[:n, 0]) / (2 * np.pi)).tolist()


def direct_richardson(man: DiskManeuver, coarse: dict, fine: dict) -> dict:
    """:func:`rollingrobots.direct.richardson` of two direct solutions of :meth:`DiskManeuver.direct`
    on nested meshes, their paths compared in the configuration: the masses' angles theta_i and
    the disk's phi (radians), which tell two extremals apart when the GC follows the same path
    (the cold start's extremal and the continuation's differ in how the masses move)."""
    from rollingrobots.direct import mesh_richardson

    return mesh_richardson(coarse, fine, [*range(man.robot.n), 2 * man.robot.n])


def cold_comparison(man: DiskManeuver, out: dict) -> dict:
    """The direct method from the cold guess at the final alpha on N and 2N intervals.

    Returns the two costs, ``cost_direct_cold_extrapolated`` (their Richardson value by
    :func:`rollingrobots.direct.richardson`, the trapezoidal cost error being O(h^2): null when the
    two meshes reached different extremals, ``cold_meshes_same_extremal`` false, with the
    configuration paths' difference in ``max_path_difference_cold_meshes``), and the extremal of
    (3.28) that solve_bvp reaches from the cold direct solution (its costate
    from the IPOPT multipliers): its cost, the checks of :func:`verify`, and the masses' net turns,
    beside those of the continuation's extremal ``out``; ``direct_cold`` and ``direct_cold_fine``
    the two direct solutions (for the reduced Hessian of :mod:`rollingrobots.ball.disk_second_order`).
    When the two extremals differ, the cold start found another extremal; the lower cost says
    which is cheaper, the second-order certificate whether each is a local minimum.
    """
    N1, N2 = man.direct_intervals, 2 * man.direct_intervals
    t0 = time.perf_counter()
    coarse = man.direct_cold(man.alpha, N1)
    fine = man.direct_cold(man.alpha, N2)
    seconds = time.perf_counter() - t0
    rich = direct_richardson(man, coarse, fine)
    y0 = np.vstack([coarse["x"].T, coarse["lambda"].T])
    res = man.indirect(man.alpha, coarse["t"], y0, man.nu_estimate(man.alpha, y0[:, -1]))
    checks = verify(man, {"result": res})
    tt = checks["samples"]["t"]
    y_cont = out["result"].sol(tt)
    return {"cost_direct_cold": coarse["cost"], "cost_direct_cold_fine": fine["cost"],
            "cost_direct_cold_extrapolated": rich["extrapolated"],
            "cold_meshes_same_extremal": rich["same_extremal"],
            "max_path_difference_cold_meshes": rich["path_difference"],
            "direct_cold_iterations": [coarse["iterations"], fine["iterations"]],
            "direct_cold_seconds": seconds,
            "cost_indirect_from_cold": man.cost(res),
            "net_turns_cold": net_turns(man, checks["samples"]["y"]),
            "net_turns_continuation": net_turns(man, y_cont),
            "max_phi_difference": float(np.max(np.abs(checks["samples"]["y"][2 * man.robot.n]
                                                      - y_cont[2 * man.robot.n]))),
            "checks_from_cold": {k: v for k, v in checks.items() if k != "samples"},
            "result_from_cold": res, "direct_cold": coarse, "direct_cold_fine": fine}


def gravity_acceleration_cap(robot: BallParameters, n_grid: int = 73) -> dict:
    """How fast gravity alone can roll the disk: the largest phi'' of (2.6) from rest.

    At rest (phi' = theta' = theta'' = 0) the only torque is gravity's on the offset centre of
    mass, so max |phi''| over a grid of the disk angle phi and the mass angles theta (``n_grid``
    points per angle) bounds the acceleration the masses can give while they move slowly.  A
    rest-to-rest move of D radii at constant |phi''| = a, accelerating then braking, takes
    T = 2 sqrt(D / a): ``rest_to_rest_time(D)``.  Also the largest distance of the centre of mass
    from the GC (in the disk's plane).  Used to choose the horizon of data/pr_disk_tracking.json.
    """
    if int(n_grid) != n_grid or n_grid < 5:
        raise ValueError(f"n_grid = {n_grid} is out of range (valid: integer >= 5)")
    g = np.linspace(0.0, 2 * np.pi, int(n_grid))
    grids = np.meshgrid(*([g] * (robot.n + 1)), indexing="ij")
    phi = grids[0].ravel()
    theta = np.stack([G.ravel() for G in grids[1:]], -1)
    zero = np.zeros_like(theta)
    kappa = dynamics.disk_phi_ddot(robot, phi, 0 * phi, theta, zero, zero)
    zeta = np.stack([rail.zeta(theta[:, i]) for i, rail in enumerate(robot.rails)], 1)
    cm = (robot.m0 * np.asarray(robot.zeta0) + np.einsum("i,nik->nk", np.asarray(robot.masses), zeta)) / robot.M
    cap = float(np.max(np.abs(kappa)))
    return {"max_phi_ddot_at_rest": cap, "max_cm_offset": float(np.max(np.hypot(cm[:, 0], cm[:, 2]))),
            "rest_to_rest_time": lambda D: 2.0 * np.sqrt(D / cap)}
