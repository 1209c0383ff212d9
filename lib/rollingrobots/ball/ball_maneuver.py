"""The ball's obstacle-avoidance maneuver (Putkaradze & Rogers Fig. 3.3): direct warm start, TPBVP, continuation.

Pipeline (:meth:`BallManeuver.solve`), for one obstacle function ((3.46) or (3.47)):

1. direct transcription (trapezoidal collocation + IPOPT, :mod:`rollingrobots.direct`) with the
   obstacles at height zero -- the plain tracking problem; its defect multipliers estimate lambda;
2. the TPBVP (3.65) with ``solve_bvp`` (generated right-hand side and chain-rule Jacobian of
   :mod:`~rollingrobots.ball.ball_tpbvp`, generated boundary-condition Jacobians, nu as unknown parameters);
3. continuation in mu = obstacle height / full height from 0 to 1 (:mod:`rollingrobots.continuation`);
4. a direct solve at full height from the indirect solution, for the comparison of costs, and one
   from a cold guess that knows nothing of it (:func:`cold_comparison`).  The converged solution
   can be stored (``data/``) and re-solved from.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from rollingrobots import paths as rr_paths
from rollingrobots.ball import paths
from rollingrobots.ball.ball_tpbvp import BallProblem, Obstacle
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.ball.potential_casadi import obstacle_values, potential_sx
from rollingrobots.continuation import BVPSolveError, solve_bvp_checked
from rollingrobots.direct import mesh_richardson
from rollingrobots.generated import ball_control_n3 as gen

__all__ = ["BallManeuver", "BVPSolveError", "cold_comparison", "pipeline_vs_stored"]

NX = 15
NY = 30
NNU = 10


@dataclass(frozen=True)
class BallManeuver:
    robot: BallParameters
    a: float
    b: float
    z_a: tuple
    z_b: tuple
    a_e: float
    b_e: float
    eps: float
    theta_a: tuple
    q_a: tuple
    gamma: tuple
    alpha: float
    beta: float
    delta: float
    obstacles: tuple
    direct_intervals: int = 150
    bvp_tol: float = 1e-6

    def __post_init__(self):
        if not self.b > self.a:
            raise ValueError(f"b = {self.b} must be greater than a = {self.a}")
        if len(self.theta_a) != 3 or len(self.q_a) != 4 or abs(np.linalg.norm(self.q_a) - 1) > 1e-12:
            raise ValueError(f"theta_a = {list(self.theta_a)} needs 3 entries and q_a = {list(self.q_a)} must be a "
                             "unit quaternion")
        if not 0 < self.bvp_tol < 1e-2:
            raise ValueError(f"bvp_tol = {self.bvp_tol} is out of range (valid range: 0 < tol < 1e-2)")
        BallProblem(self.robot, tuple(self.gamma), alpha=self.alpha, beta=self.beta, delta=self.delta)
        cm = self.center_of_mass_offset(np.r_[self.theta_a], np.r_[self.q_a])
        if np.hypot(cm[0], cm[1]) > 1e-9:
            raise ValueError(f"the initial configuration is not at rest: the centre of mass is {cm[:2].tolist()} "
                             "off the vertical through the GC (3.32)")

    @classmethod
    def from_json(cls, name: str = "pr_ball_obstacles.json", kind: str = "tanh", **overrides) -> "BallManeuver":
        raw = {k: v for k, v in rr_paths.load_json(name).items() if not k.startswith("_")}
        robot = BallParameters.from_json(raw.pop("robot"))
        obstacles = raw.pop("obstacles")
        if kind not in obstacles:
            raise ValueError(f"obstacle kind = {kind!r}; valid: {', '.join(obstacles)}")
        unknown = set(overrides) - set(raw)
        if unknown:
            raise ValueError(f"unknown maneuver setting(s) {sorted(unknown)}; valid: {', '.join(sorted(raw))}")
        raw.update(overrides)
        for k in ("z_a", "z_b", "theta_a", "q_a", "gamma"):
            raw[k] = tuple(raw[k])
        obs = tuple(Obstacle(tuple(o["center"]), o["radius"], o["height"], kind, o.get("eps", 0.01))
                    for o in obstacles[kind])
        return cls(robot=robot, obstacles=obs, **raw)

    # -- model pieces -------------------------------------------------------------------------

    def center_of_mass_offset(self, theta, q):
        from rollingrobots.ball.appendix_a.ball import Lambda_A30

        p = self.robot
        m = np.array([p.m0, *p.masses])
        zeta = np.vstack([p.zeta0, *(rail.zeta(theta[i]) for i, rail in enumerate(p.rails))])
        return Lambda_A30(q) @ (m @ zeta) / p.M

    def problem(self, mu: float) -> BallProblem:
        """The problem with every obstacle at mu times its full height."""
        obs = tuple(replace(o, height=o.height * mu) for o in self.obstacles)
        return BallProblem(self.robot, tuple(self.gamma), alpha=self.alpha, beta=self.beta, delta=self.delta,
                           obstacles=obs)

    @property
    def targets(self) -> np.ndarray:
        return np.r_[self.theta_a, np.zeros(3), self.q_a, np.zeros(3), self.z_a, [0.0, 0.0], np.zeros(3), np.zeros(3),
                     self.z_b]

    def z_d(self, t):
        return paths.desired_path(t, self.z_a, self.z_b, self.a_e, self.b_e, self.eps)[0]

    # -- direct transcription -----------------------------------------------------------------

    def direct(self, mu: float, intervals: int | None = None, guess: dict | None = None) -> dict:
        """Trapezoidal collocation of (3.48) with the obstacles at mu times their height (IPOPT)."""
        import casadi as ca

        from rollingrobots.direct import costate_estimate, solve_trapezoidal

        prob = self.problem(mu)
        F, Lf, sig_f, psi_f = _casadi_model(self.robot)
        tg = ca.DM(self.targets)
        x, u, w = ca.SX.sym("x", NX), ca.SX.sym("u", 3), ca.SX.sym("w", 2)
        # the model's parameters and the obstacles' as symbols (values P): f and L are then the
        # same functions at every obstacle and mu, and are compiled once (rollingrobots.compiled)
        par = ca.SX.sym("par", len(prob.vector))
        q = ca.SX.sym("q", 5 * len(prob.obstacles))
        V = potential_sx(prob, x, q)
        P = np.concatenate([np.asarray(prob.vector, float), obstacle_values(prob)])
        N = int(intervals or self.direct_intervals)
        t = np.linspace(self.a, self.b, N + 1)
        if guess is None:                 # masses at rest, no rotation, the GC on the desired path
            xg = np.zeros((N + 1, NX))
            xg[:, :3] = self.theta_a
            xg[:, 6:10] = self.q_a
            xg[:, 13:15] = self.z_d(t)
            ug = None
        else:
            xg = np.column_stack([np.interp(t, guess["t"], guess["x"][:, k]) for k in range(NX)])
            ug = np.column_stack([np.interp(t, guess["t"], guess["u"][:, k]) for k in range(3)])
        sol = solve_trapezoidal(f=F(x, u, w, par), L=Lf(x, u, w, par, V), x=x, u=u, w=w, t=t, W=self.z_d(t),
                                boundary=lambda xa, xb: ca.vertcat(sig_f(xa, tg), psi_f(xb, tg,
                                                                                    ca.DM(prob.vector))),
                                x_guess=xg, u_guess=ug, max_iter=1000, p=ca.vertcat(par, q), P=P)
        sol["lambda"] = costate_estimate(sol)
        sol["mu"] = mu
        return sol

    def cold_guess(self, intervals: int | None = None, turns=(0.0, 0.0, 0.0)) -> dict:
        """A guess that knows nothing of any solution, to check the indirect method independently:
        no rotation (q = q_a, Omega = 0), the masses turning at constant speed by ``turns`` (net
        turns, as :func:`net_turns`; by default at rest), the GC on the straight line from z_a to
        z_b at constant speed, zero controls.  From the masses at rest, rounding can decide which
        local solution IPOPT reaches (:data:`rollingrobots.ball.obstacle.cold_start.KIND_TURNS`).

        >>> g = BallManeuver.from_json().cold_guess(10, turns=(0.0, 0.0, -1.0))
        >>> bool(np.isclose(g["x"][-1, 2] - g["x"][0, 2], -2 * np.pi)), g["u"].shape
        (True, (11, 3))
        """
        n = np.asarray(turns, float).ravel()
        if n.size != 3 or not np.all(np.isfinite(n)):
            raise ValueError(f"turns needs 3 finite entries (one per mass); got {n.tolist()}")
        N = int(intervals or self.direct_intervals)
        t = np.linspace(self.a, self.b, N + 1)
        x = np.zeros((N + 1, NX))
        x[:, :3] = np.asarray(self.theta_a) + 2 * np.pi * np.outer((t - self.a) / (self.b - self.a), n)
        x[:, 3:6] = 2 * np.pi * n / (self.b - self.a)
        x[:, 6:10] = self.q_a
        s = (t - self.a) / (self.b - self.a)
        x[:, 13:15] = np.asarray(self.z_a) + np.outer(s, np.subtract(self.z_b, self.z_a))
        return {"t": t, "x": x, "u": np.zeros((N + 1, 3))}

    # -- the indirect method ---------------------------------------------------------------------

    def _bc(self, prob: BallProblem):
        tg = self.targets

        def bc(ya, yb, nu):
            Z = prob.rails_at(yb[:3][None])
            return np.concatenate([gen.initial_conditions(ya, tg),
                                   gen.final_conditions(yb, nu, Z[0][0], Z[1][0], prob.vector, tg)])

        def bc_jac(ya, yb, nu):
            Z = prob.rails_at(yb[:3][None])
            Ja = gen.initial_conditions_jacobian(ya, tg)
            Jb = gen.final_conditions_jacobian(yb, nu, Z[0][0], Z[1][0], Z[2][0], prob.vector, tg)
            nb = Jb.shape[0]
            return (np.vstack([Ja, np.zeros((nb, NY))]), np.vstack([np.zeros((NX, NY)), Jb[:, :NY]]),
                    np.vstack([np.zeros((NX, NNU)), Jb[:, NY:]]))

        return bc, bc_jac

    def nu_estimate(self, mu: float, yb) -> np.ndarray:
        prob = self.problem(mu)
        Z = prob.rails_at(np.asarray(yb)[:3][None])
        J = gen.final_conditions_jacobian(yb, np.zeros(NNU), Z[0][0], Z[1][0], Z[2][0], prob.vector, self.targets)
        r0 = gen.final_conditions(yb, np.zeros(NNU), Z[0][0], Z[1][0], prob.vector, self.targets)
        return np.linalg.lstsq(J[NNU:, NY:], -r0[NNU:], rcond=None)[0]

    def indirect(self, mu: float, t, y, nu, *, tol: float | None = None, analytic_jacobians: bool = True,
                 max_nodes: int = 10_000):
        prob = self.problem(mu)
        bc, bc_jac = self._bc(prob)

        def fun(tt, yy, _nu):
            return prob.rhs(yy, self.z_d(tt))

        def fun_jac(tt, yy, _nu):
            return prob.jacobian(yy, self.z_d(tt)), np.zeros((NY, NNU, tt.size))

        jac = dict(fun_jac=fun_jac, bc_jac=bc_jac) if analytic_jacobians else {}
        res = solve_bvp_checked(fun, bc, t, y, nu, tol=tol or self.bvp_tol, max_nodes=max_nodes,
                                where=f"mu = {mu:.6g}", **jac)
        res.mu = mu
        return res

    def cost(self, res, n_fine: int = 4001) -> float:
        from scipy.integrate import simpson

        tt = np.linspace(self.a, self.b, n_fine)
        return float(simpson(self.problem(res.mu).running_cost(res.sol(tt), self.z_d(tt)), x=tt))

    def corrector(self, mu, guess):
        """One continuation step: solve_bvp at mu from ``guess = (t, y, nu)``."""
        try:
            res = self.indirect(mu, *guess)
        except BVPSolveError as exc:
            return guess, {"success": False, "cost": float("nan"), "residual": float("inf"), "nodes": 0,
                           "error": str(exc)}
        return (res.x, res.y, res.p), {"success": True, "cost": self.cost(res),
                                       "residual": float(np.max(res.rms_residuals)), "nodes": res.x.size}

    def family(self):
        """The TPBVPs of mu in [0, 1] as a :class:`~rollingrobots.continuation.BVPFamily` (for pseudo-arclength continuation).

        The right-hand side depends on mu only through the obstacles' gradient in lambda_z', linearly:
        d rhs / d mu = rhs(mu = 1) - rhs(mu = 0) exactly.  The boundary conditions do not depend on mu.
        """
        from rollingrobots.continuation import BVPFamily

        p0, p1 = self.problem(0.0), self.problem(1.0)
        bc, bc_jac = self._bc(p0)

        # rhs and Jacobian are affine in mu (the heights scale V_z, V_zz): evaluate them as such, so that
        # the corrector's Newton iterates may visit mu < 0 (negative heights) without a model error
        def fun(tt, yy, nu, mu):
            zd = self.z_d(tt)
            r0 = p0.rhs(yy, zd)
            return r0 + mu * (p1.rhs(yy, zd) - r0)

        def fun_jac(tt, yy, nu, mu):
            zd = self.z_d(tt)
            J0, r0 = p0.jacobian(yy, zd), p0.rhs(yy, zd)
            return J0 + mu * (p1.jacobian(yy, zd) - J0), np.zeros((NY, NNU, tt.size)), p1.rhs(yy, zd) - r0

        def bc_jac4(ya, yb, nu, mu):
            return (*bc_jac(ya, yb, nu), np.zeros(NY + NNU))

        def cost(sol, mu):
            sol.mu = mu
            return self.cost(sol) if 0 <= mu <= 1 else float("nan")

        return BVPFamily(fun, lambda ya, yb, nu, mu: bc(ya, yb, nu), fun_jac, bc_jac4, k=NNU, cost=cost)

    def solve(self, progress=None, warm: dict | None = None, method: str = "natural") -> dict:
        """From nothing (``warm`` None) or from a stored solution at mu = 1 (``warm``: t, y, nu)."""
        from rollingrobots.ball import ball_control
        from rollingrobots.continuation import natural_parameter

        say = progress or (lambda *_: None)
        if warm is None:
            ball_control.derive_model(3)                 # the SymPy side of the direct method (not timed)
        t0 = time.perf_counter()
        path = []
        if warm is None:
            say(f"direct transcription, obstacles at height 0 ({self.direct_intervals} intervals)")
            d0 = self.direct(0.0)
            say(f"  IPOPT: cost {d0['cost']:.8g} in {d0['iterations']} iterations, {d0['seconds']:.2f} s")
            y0 = np.vstack([d0["x"].T, d0["lambda"].T])
            guess = (d0["t"], y0, self.nu_estimate(0.0, y0[:, -1]))
            if method == "natural":
                say("indirect method and natural-parameter continuation in the obstacle height, mu = 0 -> 1")
                (tf, yf, nuf), path = natural_parameter(self.corrector, guess, 0.0, 1.0, step=0.1, min_step=1e-3,
                                                        progress=say)
            elif method == "arclength":
                from rollingrobots.continuation import pseudo_arclength

                say("indirect method and pseudo-arclength continuation in the obstacle height, mu = 0 -> 1")
                res, path, folds = pseudo_arclength(self.family(), *guess, 0.0, 1.0, ds=2.0, ds_max=20.0,
                                                    first_step=0.05, tol=self.bvp_tol, max_nodes=10_000,
                                                    progress=say)
                tf, yf, nuf = res.x, res.y, res.p
            else:
                raise ValueError(f"method = {method!r}; valid: 'natural', 'arclength'")
        else:
            tf, yf, nuf = warm["t"], warm["y"], warm["nu"]
            path = warm.get("path", [])
            say("indirect method from the stored solution at full height")
        final = self.indirect(1.0, tf, yf, nuf)
        solve_seconds = time.perf_counter() - t0
        return {"result": final, "path": path, "solve_seconds": solve_seconds}


@lru_cache(maxsize=8)
def _casadi_model(robot: BallParameters):
    """CasADi functions of the ball's f, L, sigma, psi, translated once from the SymPy derivation
    (:func:`~rollingrobots.ball.ball_control.derive_model`: the model alone, not the TPBVP's
    derivatives, which the generated code holds).

    f(x, u, z_d, params) with kappa = A^{-1} b by CasADi's 3x3 solve; L(x, u, z_d, params, V);
    sigma(x_a, targets); psi(x_b, targets, params).  Rails enter through their CasADi expressions.
    """
    import casadi as ca

    from rollingrobots.ball import ball_control
    from rollingrobots.direct import sympy_to_casadi

    d = ball_control.derive_model(3)
    s = d["symbols"]
    par_syms = [s["r"], s["g"], *s["d"], *s["m"], *s["zeta0"], *s["gamma"], s["alpha"], s["beta"], s["delta"],
                *s["Fe"]]
    x, u, w = ca.SX.sym("x", NX), ca.SX.sym("u", 3), ca.SX.sym("w", 2)
    par = ca.SX.sym("par", len(par_syms))
    V = ca.SX.sym("V")
    tg = ca.SX.sym("tg", 25)
    syms = [*d["x"], *s["u"], *s["z_d"], *par_syms]
    vals = [*(x[i] for i in range(NX)), *(u[i] for i in range(3)), w[0], w[1], *(par[i] for i in range(len(par_syms)))]
    zb_syms, zb_vals = [], []
    for i, rail in enumerate(robot.rails):
        for k in range(3):
            Zk = rail.derivative_with(x[i], k, ca.cos, ca.sin)
            syms += list(s["Z"][i][k])
            vals += list(Zk)
            if k == 0:
                zb_syms += list(s["Z"][i][0])
                zb_vals += list(Zk)
    A = ca.reshape(sympy_to_casadi(list(d["A"].T), syms, vals), 3, 3)
    b = sympy_to_casadi(d["b"], syms, vals)
    kappa = ca.solve(A, b)                      # the 3x3 solve inside the NLP's expression graph
    f = sympy_to_casadi(d["f"], syms + list(s["kappa"]), vals + [kappa[0], kappa[1], kappa[2]])
    L = sympy_to_casadi([d["L"]], syms + [s["V"]], vals + [V])
    tg_syms = [*s["theta_a"], *s["thetad_a"], *s["q_a"], *s["Omega_a"], *s["z_a"], *s["Delta_b"], *s["thetad_b"],
               *s["Omega_b"], *s["z_b"]]
    xs = [x[i] for i in range(NX)]
    tgs = [tg[i] for i in range(25)]
    sigma = sympy_to_casadi(d["sigma"], [*d["x"], *tg_syms], [*xs, *tgs])
    psi = sympy_to_casadi(d["psi"], [*d["x"], *tg_syms, *par_syms, *zb_syms],
                          [*xs, *tgs, *(par[i] for i in range(len(par_syms))), *zb_vals])
    return (ca.Function("f", [x, u, w, par], [f]), ca.Function("L", [x, u, w, par, V], [L]),
            ca.Function("sigma", [x, tg], [sigma]), ca.Function("psi", [x, tg, par], [psi]))


# -- verification ------------------------------------------------------------------------------


def samples(man: BallManeuver, res, n: int = 2001) -> dict:
    """The solution on a uniform grid (the export's arrays)."""
    tt = np.linspace(man.a, man.b, n)
    Y = res.sol(tt)
    prob = man.problem(res.mu)
    zd = man.z_d(tt)
    return {"t": tt, "y": Y, "u": prob.control(Y, zd), "Omega_dot": prob.omega_dot(Y, zd), "z_d": zd,
            "H_hat": prob.regular_hamiltonian(Y, zd)}


def motion_from(man: BallManeuver, res, s: dict):
    """theta(t), theta'(t), theta''(t) of the solution, as ``dynamics.simulate`` takes them."""
    from scipy.interpolate import CubicSpline

    u_of_t = CubicSpline(s["t"], s["u"].T)

    def motion(t):
        Y = res.sol(np.asarray(t, float))
        return np.moveaxis(Y[:3], 0, -1), np.moveaxis(Y[3:6], 0, -1), u_of_t(t)
    return motion


def verify(man: BallManeuver, out: dict, n: int = 2001, *, integrations: bool = True) -> dict:
    """Checks of a solved maneuver, each by means independent of the generated code where possible.

    - ``bc_residual``, ``max_bvp_residual`` (solve_bvp's relative collocation residual);
    - ``max_abs_H_u``: (3.60) with d kappa / d u by central differences of the hand-written (2.3);
    - ``costate_reintegration_error``: lambda re-integrated backwards from lambda(b) by DOP853
      (rtol 1e-10) along the solution's x(t), relative to max |lambda|;
    - ``resimulation_error``: ``dynamics.simulate`` (2.3) from the initial state under the solution's
      theta(t), max |z_sim - z|;
    - clearances, the normal force (Remark 3.2.1), the versor-norm drift, the end state;
    - with ``integrations=False`` the two integrations (costate re-integration, re-simulation) are
      skipped and reported as nan (for a quick H_u check of a second extremal);
    - ``max_abs_u`` and ``max_detour`` (largest distance of the GC from the straight line z_a -> z_b):
      the scale of what the residuals above are small against (a ball at rest passes any of them).
    """
    from scipy.integrate import solve_ivp

    from rollingrobots.ball import dynamics

    res = out["result"]
    prob = man.problem(res.mu)
    p = man.robot
    s = samples(man, res, n)
    Y, u, tt = s["y"], s["u"], s["t"]
    q, W, z = Y[6:10].T, Y[10:13].T, Y[13:15].T
    from rollingrobots.ball.appendix_a.ball import Lambda_A30

    Lam = np.stack([Lambda_A30(qk) for qk in q])
    Gamma = Lam[:, 2, :]
    th, thd = Y[:3].T, Y[3:6].T
    # H_u with the hand-written (2.3)
    h = 1e-6
    dk = []
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        dk.append((dynamics.omega_dot(p, Gamma, W, th, thd, u.T + e) - dynamics.omega_dot(p, Gamma, W, th, thd, u.T - e))
                  / (2 * h))
    lam_W = Y[NX + 10:NX + 13].T
    H_u = np.array([man.gamma[i] * u[i] + Y[NX + 3 + i] + np.sum(lam_W * dk[i], 1) for i in range(3)])
    # costate re-integration along the solution's state
    def costate_rhs(t, lam):
        x = res.sol(t)[:NX]
        return prob.rhs(np.r_[x, lam][:, None], man.z_d(np.array([t])))[NX:, 0]

    if integrations:
        back = solve_ivp(costate_rhs, (man.b, man.a), res.sol(man.b)[NX:], t_eval=tt[::-1], method="DOP853", rtol=1e-10,
                         atol=1e-10)
        lam_err = float(np.max(np.abs(back.y[:, ::-1] - Y[NX:])) / np.max(np.abs(Y[NX:])))
        # re-simulation of the uncontrolled ball
        sim = dynamics.simulate(p, motion_from(man, res, s), T=man.b - man.a, dt=(man.b - man.a) / (n - 1),
                                quat0=man.q_a, z0=man.z_a, rtol=1e-11, atol=1e-12)
        resim = float(np.max(np.abs(sim["z"] - z)))
    else:
        lam_err, resim, sim = float("nan"), float("nan"), {"z": np.full_like(z, np.nan)}
    N = dynamics.normal_force(p, Gamma, W, s["Omega_dot"].T, th, thd, u.T)
    clear = [float(np.min(np.linalg.norm(z - ob.center, axis=1)) - ob.radius) for ob in man.obstacles]
    line = np.subtract(man.z_b, man.z_a) / np.linalg.norm(np.subtract(man.z_b, man.z_a))
    bc, _ = man._bc(prob)
    vel = prob.rhs(Y[:, -1:], s["z_d"][-1])[13:15, 0]
    return {
        "bc_residual": float(np.max(np.abs(bc(res.y[:, 0], res.y[:, -1], res.p)))),
        "max_bvp_residual": float(np.max(res.rms_residuals)),
        "max_abs_H_u": float(np.max(np.abs(H_u))),
        "costate_reintegration_error": lam_err,
        "resimulation_error": resim,
        "min_normal_force": float(np.min(N)),
        "min_clearance": clear,
        "quaternion_norm_drift": float(np.max(np.abs(np.linalg.norm(q, axis=1) - 1))),
        "max_abs_u": float(np.max(np.abs(u))),
        "max_detour": float(np.max(np.abs((z[:, 0] - man.z_a[0]) * line[1] - (z[:, 1] - man.z_a[1]) * line[0]))),
        "z_final": z[-1].tolist(),
        "final_speed": float(np.linalg.norm(vel)),
        "nodes": int(res.x.size),
        "samples": s | {"normal_force": N, "z_sim": sim["z"]},
    }


def mesh_refinement(man: BallManeuver, out: dict, factor: float = 100.0) -> dict:
    res = out["result"]
    keep = np.unique(np.r_[np.arange(0, res.x.size, 4), res.x.size - 1])
    loose = man.indirect(res.mu, res.x[keep], res.y[:, keep], res.p, tol=man.bvp_tol * factor)
    return {"tol_loose": man.bvp_tol * factor, "nodes_loose": int(loose.x.size), "cost_loose": man.cost(loose),
            "tol_tight": man.bvp_tol, "nodes_tight": int(res.x.size), "cost_tight": man.cost(res)}


def direct_comparison(man: BallManeuver, out: dict) -> dict:
    """The direct method at full height, warm-started from the indirect solution, on N and 2N intervals;
    ``cost_direct_extrapolated`` is null when their GC paths show two extremals (as :func:`cold_comparison`)."""
    N1, N2 = man.direct_intervals, 2 * man.direct_intervals
    sols = {}
    for N in (N1, N2):
        t = np.linspace(man.a, man.b, N + 1)
        Y = out["result"].sol(t)
        sols[N] = man.direct(1.0, N, guess={"t": t, "x": Y[:NX].T, "u": man.problem(1.0).control(Y, man.z_d(t)).T})
    rich = mesh_richardson(sols[N1], sols[N2], slice(13, 15))       # the GC paths z decide
    return {"cost_direct": sols[N1]["cost"], "cost_direct_fine": sols[N2]["cost"], "direct_intervals": [N1, N2],
            "cost_direct_extrapolated": rich["extrapolated"], "direct_meshes_same_extremal": rich["same_extremal"],
            "max_z_difference_direct_meshes": rich["path_difference"]}


def net_turns(x) -> list:
    """Net turns (theta_i(b) - theta_i(a)) / 2 pi of the three masses, from states x of shape (>= 3, m)."""
    return ((np.asarray(x)[:3, -1] - np.asarray(x)[:3, 0]) / (2 * np.pi)).tolist()


def cold_comparison(man: BallManeuver, out: dict, turns=(0.0, 0.0, 0.0), *, with_result: bool = False):
    """The direct method at full height from :meth:`BallManeuver.cold_guess` (the masses turning by
    ``turns``) on N and 2N intervals: a check of the indirect solution that does not start from it.
    Returns both costs and their Richardson value by :func:`rollingrobots.direct.richardson` (null
    when the GC paths differ by ``max_z_difference_cold_meshes`` radii beyond its tolerance: two
    extremals), and the extremal of (3.65) solve_bvp reaches from the coarse cold solution (costate
    from the IPOPT multipliers): its cost and H_u check, so that a different cost is shown to be
    another extremal, not a poor iterate.  ``with_result``: (that dict, the solve_bvp result)."""
    N1, N2 = man.direct_intervals, 2 * man.direct_intervals
    t0 = time.perf_counter()
    sols = {N: man.direct(1.0, N, guess=man.cold_guess(N, turns)) for N in (N1, N2)}
    seconds = time.perf_counter() - t0
    c1, c2 = sols[N1]["cost"], sols[N2]["cost"]
    rich = mesh_richardson(sols[N1], sols[N2], slice(13, 15))       # the GC paths z decide
    tt = sols[N1]["t"]
    z_ind = out["result"].sol(tt)[13:15].T
    y0 = np.vstack([sols[N1]["x"].T, sols[N1]["lambda"].T])
    res = man.indirect(1.0, tt, y0, man.nu_estimate(1.0, y0[:, -1]))
    checks = verify(man, {"result": res}, integrations=False)
    numbers = {
        "cold_guess_turns": [float(v) for v in turns], "cost_direct_cold": c1, "cost_direct_cold_fine": c2,
        "cost_direct_cold_extrapolated": rich["extrapolated"],
        "direct_cold_iterations": [sols[N1]["iterations"], sols[N2]["iterations"]],
        "direct_cold_seconds": seconds, "cold_meshes_same_extremal": rich["same_extremal"],
        "max_z_difference_cold_vs_indirect": float(np.max(np.abs(sols[N1]["x"][:, 13:15] - z_ind))),
        "net_turns_cold": [net_turns(sols[N]["x"].T) for N in (N1, N2)],
        "net_turns_indirect": net_turns(out["result"].y), "cost_indirect_from_cold": man.cost(res),
        "max_abs_H_u_from_cold": checks["max_abs_H_u"], "max_z_difference_cold_meshes": rich["path_difference"],
        "min_clearance_from_cold": checks["min_clearance"]}
    return (numbers, res) if with_result else numbers


def pipeline_vs_stored(man: BallManeuver, out: dict, cached: dict, n: int = 2001) -> dict:
    """How far the pipeline's solution ``out`` (run from nothing) is from the chapter's ``cached``
    one (``solve(warm=load_warm(kind))``: solve_bvp at full height from the stored arrays).

    Both are solve_bvp solutions at the same tolerance, compared on a uniform grid: the cost
    (relative), the state and the costate (max difference relative to the block's max |y|), nu.
    """
    tt = np.linspace(man.a, man.b, n)
    y_new, y_old = out["result"].sol(tt), cached["result"].sol(tt)
    rel = [float(np.max(np.abs(y_new[sl] - y_old[sl])) / np.max(np.abs(y_old[sl])))
           for sl in (slice(0, NX), slice(NX, NY))]
    J_new, J_old = man.cost(out["result"]), man.cost(cached["result"])
    return {"relative_cost_difference": abs(J_new - J_old) / J_old, "cost_pipeline": J_new, "cost_cached": J_old,
            "max_rel_state_difference": rel[0], "max_rel_costate_difference": rel[1],
            "max_rel_nu_difference": float(np.max(np.abs(out["result"].p - cached["result"].p))
                                           / np.max(np.abs(cached["result"].p))),
            "continuation_steps": sum(1 for r in out["path"] if r.accepted),
            "pipeline_seconds": out["solve_seconds"]}


# -- the stored warm start ------------------------------------------------------------------------

WARM_FILE = "pr_ball_obstacles_warm.npz"


PATH_FIELDS = ("mu", "accepted", "cost", "residual", "nodes", "seconds")


def load_warm(kind: str, file: str = WARM_FILE) -> dict | None:
    """The stored solution at full height (t, y, nu) and the continuation path that produced it
    (``file`` in data/: Fig. 3.3's by default, the obstacle course's is another)."""
    from rollingrobots.continuation import ContinuationStep

    path = rr_paths.data_dir() / file
    if not path.is_file():
        return None
    with np.load(path) as f:
        if f"{kind}_t" not in f:
            return None
        rec = [ContinuationStep(float(r[0]), bool(r[1]), float(r[2]), float(r[3]), int(r[4]), float(r[5]))
               for r in f[f"{kind}_path"]]
        return {"t": f[f"{kind}_t"], "y": f[f"{kind}_y"], "nu": f[f"{kind}_nu"], "path": rec,
                "pipeline_seconds": float(f[f"{kind}_seconds"])}


def store_warm(solutions: dict, max_nodes: int = 600, file: str = WARM_FILE) -> str:
    """Write the converged solutions (kind -> ``solve`` output) to data/, subsampled to <= max_nodes."""
    arrays = {}
    for kind, out in solutions.items():
        res = out["result"]
        step = max(1, int(np.ceil(res.x.size / max_nodes)))
        keep = np.unique(np.r_[np.arange(0, res.x.size, step), res.x.size - 1])
        arrays[f"{kind}_t"], arrays[f"{kind}_y"], arrays[f"{kind}_nu"] = res.x[keep], res.y[:, keep], res.p
        arrays[f"{kind}_path"] = np.array([[getattr(r, k) for k in PATH_FIELDS] for r in out["path"]], float)
        arrays[f"{kind}_seconds"] = np.array(out["solve_seconds"])
    path = rr_paths.data_dir() / file
    np.savez_compressed(path, **arrays)
    return str(path)


def main(argv=None) -> int:
    """``python -m rollingrobots.ball.ball_maneuver [--store]``: the whole pipeline from nothing, both obstacle kinds."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--store", action="store_true", help=f"write the solutions to data/{WARM_FILE}")
    args = ap.parse_args(argv)
    sols = {}
    for kind in ("tanh", "relu4"):
        print(f"== obstacle function {kind} ==", flush=True)
        man = BallManeuver.from_json(kind=kind)
        out = man.solve(progress=lambda m: print(m, flush=True))
        print(f"solved in {out['solve_seconds']:.1f} s; cost {man.cost(out['result']):.8g}", flush=True)
        sols[kind] = out
    if args.store:
        print("wrote", store_warm(sols))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
