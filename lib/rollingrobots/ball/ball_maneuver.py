"""The ball's obstacle-avoidance maneuver (Putkaradze & Rogers Fig. 3.3): direct warm start, TPBVP, continuation.

Pipeline (:meth:`BallManeuver.solve`), for one obstacle function ((3.46) or (3.47)):

1. direct transcription (trapezoidal collocation + IPOPT, :mod:`rollingrobots.direct`) with the
   obstacles at height zero -- the plain tracking problem; its defect multipliers estimate lambda;
2. the TPBVP (3.65) with ``solve_bvp`` (generated right-hand side and chain-rule Jacobian of
   :mod:`ball_tpbvp`, generated boundary-condition Jacobians, nu as unknown parameters);
3. continuation in mu = obstacle height / full height from 0 to 1 (:mod:`rollingrobots.continuation`);
4. a direct solve at full height from the indirect solution, for the comparison of costs.

The converged solution can be stored (``data/``) and re-solved from, so the book builds quickly.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from rollingrobots import paths as rr_paths
from rollingrobots.ball import paths
from rollingrobots.ball.ball_tpbvp import BallProblem, Obstacle
from rollingrobots.ball.disk_maneuver import BVPSolveError
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.generated import ball_control_n3 as gen

__all__ = ["BallManeuver", "BVPSolveError"]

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
        from rollingrobots.ball.appendix_a import Lambda_A30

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
        import casadi as ca

        from rollingrobots.ball import ball_control
        from rollingrobots.direct import costate_estimate, solve_trapezoidal, sympy_to_casadi

        d = ball_control.derive(3)
        s = d["symbols"]
        prob = self.problem(mu)
        p = self.robot
        par_syms = [s["r"], s["g"], *s["d"], *s["m"], *s["zeta0"], *s["gamma"], s["alpha"], s["beta"], s["delta"],
                    *s["Fe"]]
        x, u, w = ca.SX.sym("x", NX), ca.SX.sym("u", 3), ca.SX.sym("w", 2)
        syms = [*d["x"], *s["u"], *s["z_d"], *par_syms]
        vals = [*(x[i] for i in range(NX)), *(u[i] for i in range(3)), w[0], w[1], *prob.vector]
        for i, rail in enumerate(p.rails):
            for k in range(3):
                Zk = rail.derivative_with(x[i], k, ca.cos, ca.sin)
                syms += list(s["Z"][i][k])
                vals += list(Zk)
        A = ca.reshape(sympy_to_casadi(list(d["A"].T), syms, vals), 3, 3)
        b = sympy_to_casadi(d["b"], syms, vals)
        kappa = ca.solve(A, b)                      # CasADi: the 3x3 solve inside the NLP's expression graph
        kap_syms = list(s["kappa"])
        f = sympy_to_casadi(d["f"], syms + kap_syms, vals + [kappa[0], kappa[1], kappa[2]])
        zz = x[13:15]
        V = 0
        for ob in prob.obstacles:
            dist = ca.sqrt((zz[0] - ob.center[0]) ** 2 + (zz[1] - ob.center[1]) ** 2)
            V += ob.height * (0.5 * (1 + ca.tanh(-(dist - ob.radius) / ob.eps)) if ob.kind == "tanh"
                              else ca.fmax(0, ob.radius - dist) ** 4)
        L = sympy_to_casadi([d["L"]], syms + [s["V"]], vals + [V])
        tg = self.targets
        sig_syms = [*d["x"], *s["theta_a"], *s["thetad_a"], *s["q_a"], *s["Omega_a"], *s["z_a"], *s["Delta_b"],
                    *s["thetad_b"], *s["Omega_b"], *s["z_b"]]

        def boundary(xa, xb):
            sig = sympy_to_casadi(d["sigma"], sig_syms, [*(xa[i] for i in range(NX)), *tg])
            zb_syms, zb_vals = [], []
            for i, rail in enumerate(p.rails):
                zb_syms += list(s["Z"][i][0])
                zb_vals += list(rail.derivative_with(xb[i], 0, ca.cos, ca.sin))
            psi = sympy_to_casadi(d["psi"], sig_syms + par_syms + zb_syms,
                                  [*(xb[i] for i in range(NX)), *tg, *prob.vector, *zb_vals])
            return ca.vertcat(sig, psi)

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
        sol = solve_trapezoidal(f=f, L=L, x=x, u=u, w=w, t=t, W=self.z_d(t), boundary=boundary, x_guess=xg,
                                u_guess=ug, max_iter=1000)
        sol["lambda"] = costate_estimate(sol)
        sol["mu"] = mu
        return sol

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
        from scipy.integrate import solve_bvp

        prob = self.problem(mu)
        bc, bc_jac = self._bc(prob)

        def fun(tt, yy, _nu):
            return prob.rhs(yy, self.z_d(tt))

        def fun_jac(tt, yy, _nu):
            return prob.jacobian(yy, self.z_d(tt)), np.zeros((NY, NNU, tt.size))

        kw = dict(fun_jac=fun_jac, bc_jac=bc_jac) if analytic_jacobians else {}
        res = solve_bvp(fun, bc, t, y, p=nu, tol=tol or self.bvp_tol, max_nodes=max_nodes, **kw)
        if res.status != 0:
            resid = float(np.max(res.rms_residuals)) if res.rms_residuals is not None else float("nan")
            raise BVPSolveError(f"solve_bvp failed at mu = {mu:.6g}: {res.message} "
                                f"(max relative residual {resid:.3e}, {res.x.size} nodes)")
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

    def solve(self, progress=None, warm: dict | None = None) -> dict:
        """From nothing (``warm`` None) or from a stored solution at mu = 1 (``warm``: t, y, nu)."""
        from rollingrobots.ball import ball_control
        from rollingrobots.continuation import natural_parameter

        say = progress or (lambda *_: None)
        ball_control.derive(3)                           # the SymPy side of the direct method (not timed)
        t0 = time.perf_counter()
        path = []
        if warm is None:
            say(f"direct transcription, obstacles at height 0 ({self.direct_intervals} intervals)")
            d0 = self.direct(0.0)
            say(f"  IPOPT: cost {d0['cost']:.8g} in {d0['iterations']} iterations, {d0['seconds']:.2f} s")
            y0 = np.vstack([d0["x"].T, d0["lambda"].T])
            guess = (d0["t"], y0, self.nu_estimate(0.0, y0[:, -1]))
            say("indirect method and continuation in the obstacle height, mu = 0 -> 1")
            (tf, yf, nuf), path = natural_parameter(self.corrector, guess, 0.0, 1.0, step=0.1, min_step=1e-3,
                                                    progress=say)
        else:
            tf, yf, nuf = warm["t"], warm["y"], warm["nu"]
            say("indirect method from the stored solution at full height")
        final = self.indirect(1.0, tf, yf, nuf)
        solve_seconds = time.perf_counter() - t0
        return {"result": final, "path": path, "solve_seconds": solve_seconds}
