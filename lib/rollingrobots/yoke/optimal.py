"""A minimum-effort rest-to-rest maneuver of Fiori's yoke-pendulum robot (the book's addition).

The paper only simulates open-loop torque profiles (Sec. 5.3). Here the robot is steered: its contact
point goes from (0, 0) to a target (x_T, y_T) in a fixed time T, starting and ending at rest with the
pendulum hanging (velocities zero, R_S R_Y R_P e_z = e_z; the shell's final attitude and heading are
free), with Sec. 5.2's parameters and friction, minimising

    J = int_0^T (tau_Y^2 + tau_P^2) dt,       |tau_Y|, |tau_P| <= tau_max (0.5 N m by default).

The motors' limit tau_max (ten times the paper's 0.05 N m pulses) is what makes a far target out of
reach in T; the book's task stays well inside it (the bound is inactive, so Pontryagin's H_u = 0 holds).

Method: direct transcription (trapezoidal collocation, :func:`rollingrobots.direct.solve_trapezoidal`,
IPOPT) of the book's verified (110), generated from its SymPy derivation into CasADi
(:mod:`rollingrobots.yoke.ocp_model` -> :mod:`rollingrobots.generated.yoke_casadi`). State
x = (q (4, the shell's quaternion), theta_Y, theta_P, omega_S (3), theta_Y', theta_P', x, y), control
u = (tau_Y, tau_P). The checks of :func:`~rollingrobots.yoke.optimal_results.run`: the cost on a mesh twice as fine, a solve from the
resting robot (no knowledge of the maneuver), a re-simulation of the torques with the adaptive RKMK
(:mod:`rollingrobots.yoke.simulate`, the NumPy module of (110)), and first-order optimality
(Pontryagin's H_u = 0 and lambda' = -H_x with the costates from IPOPT's multipliers, at the interval
midpoints, where the discrete optimality conditions do not hold them by construction).

The two readings of the torques (``pairing``, one place: :func:`pairing_factor`):

* ``physical`` (the book's reading, default): tau_Y, tau_P and the friction coefficients are
  physical couples and coefficients, in N m and N m s;
* ``trace``: Fiori's (85) read literally -- the matrix torque tau Sigma paired with delta Omega by the
  trace does the work 2 tau delta theta, so every torque and friction coefficient acts doubled
  ({doc}`fiori_notation`, the errata on (85)). The cost is then in the paper's torque units.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import numpy as np

from rollingrobots import direct
from rollingrobots.yoke.lagrangian import YokeParameters

__all__ = ["PAIRINGS", "pairing_factor", "Maneuver", "ManeuverFailed", "control_system", "solve", "pipeline",
           "resimulate", "optimality", "intervals_for", "resimulation_steps", "export_arrays",
           "compare_with_numpy", "guess", "torque_function", "resimulation_error", "horizon_costs",
           "local_exponents", "damped_double_integrator_exponent"]

PAIRINGS = ("physical", "trace")
NX, NU = 13, 2
#: start: at rest at the origin, shell frame = inertial frame, yoke level, pendulum hanging
X0 = np.array([1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])


def pairing_factor(pairing: str) -> float:
    """How many physical N m one unit of torque (and of friction) is in the given reading of (85).

    >>> pairing_factor("physical"), pairing_factor("trace")
    (1.0, 2.0)
    """
    if pairing not in PAIRINGS:
        raise ValueError(f"pairing = {pairing!r} is out of range (valid: {' or '.join(PAIRINGS)})")
    # trace pairing: <tau Sigma, delta Omega> = tr((tau Sigma)^T delta theta Sigma) = 2 tau delta theta
    return 2.0 if pairing == "trace" else 1.0


class ManeuverFailed(direct.DirectTranscriptionError):
    """No maneuver reaches the target in T: IPOPT's status and residual are in the message."""


@dataclass
class Maneuver:
    """The task: target (m), horizon T (s), the robot, friction (k_S, k_Y, k_P), the reading of (85)."""

    target: tuple = (0.20, 0.10)
    T: float = 10.0
    p: YokeParameters = None
    k: tuple = (0.08, 0.02, 0.05)
    pairing: str = "physical"
    #: the motors' limit |tau_Y|, |tau_P| <= tau_max (in the reading's units; N m when physical): without
    #: one, whirling the pendulum fast reaches far targets with huge torques, so "out of reach" needs it
    tau_max: float = 0.5
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        if self.p is None:
            from rollingrobots.yoke.parameters import SEC52

            self.p = YokeParameters(**SEC52)
        pairing_factor(self.pairing)
        if not (np.isfinite(self.T) and self.T > 0):
            raise ValueError(f"T = {self.T!r} is out of range (valid range: T > 0)")
        self.target = tuple(float(v) for v in self.target)
        if not (np.isfinite(self.tau_max) and self.tau_max > 0):
            raise ValueError(f"tau_max = {self.tau_max!r} is out of range (valid range: tau_max > 0)")

    @property
    def forces_scale(self) -> float:
        return pairing_factor(self.pairing)


def intervals_for(T: float, fast: bool = False) -> int:
    """Collocation intervals: 20 per second (h = 0.05 s, ~14 nodes per hanging period 0.72 s), >= 40;
    ``fast``: 8 per second, >= 20."""
    per_s, least = (8, 20) if fast else (20, 40)
    return max(least, int(round(per_s * T)))


def control_system(man: Maneuver):
    """CasADi (x, u, f(x, u), L(x, u)): (110) from the generated module, solved for the accelerations."""
    if "system" in man._cache:
        return man._cache["system"]
    import casadi as ca

    from rollingrobots.generated import yoke_casadi as C

    x, u = ca.SX.sym("x", NX), ca.SX.sym("u", NU)
    quat, ang, om, rates = x[0:4], x[4:6], x[6:9], x[9:11]
    s = man.forces_scale
    par = man.p.as_array()
    st = ca.vertcat(C.gravity_direction(quat), ang, om, rates)
    A = C.equations_110(st, par, ca.vertcat(*(s * np.asarray(man.k)), s * u))
    acc = ca.solve(A[:, :5], A[:, 5])                  # x' = J^-1 (f + Q/2 - Jdot x), (110)
    kin = C.shell_kinematics(quat, om, par[1])
    f = ca.vertcat(kin[0:4], rates, acc, kin[4:6])
    L = ca.sumsqr(u)
    man._cache["system"] = (x, u, f, L)
    return man._cache["system"]


def compare_with_numpy(man: Maneuver, n_states: int = 20, seed: int = 14) -> float:
    """Largest relative difference between the transcription's accelerations (the CasADi module,
    ``casadi.solve``) and those the re-simulation integrates (the NumPy module of (110), ``numpy.linalg.solve``,
    :func:`rollingrobots.yoke.euler_poincare.accelerations`) at random states and torques."""
    import casadi as ca

    from rollingrobots import so3
    from rollingrobots.yoke import euler_poincare as EP

    x, u, f, _ = control_system(man)
    F = ca.Function("f", [x, u], [f])
    rng = np.random.default_rng(seed)
    s, worst = man.forces_scale, 0.0
    for _ in range(n_states):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        X, U = np.r_[quat, rng.normal(size=9)], 0.1 * rng.normal(size=2)
        got = np.array(F(X, U)).ravel()[6:11]
        a = EP.accelerations(man.p, so3.quat_to_rot(quat).T @ [0, 0, 1], X[4], X[5], X[6:9], X[9], X[10],
                             tuple(s * np.asarray(man.k)), tuple(s * U))
        ref = np.r_[a["Omega_S_dot"], a["theta_Y_ddot"], a["theta_P_ddot"]]
        worst = max(worst, float(np.max(np.abs(got - ref)) / np.max(np.abs(ref))))
    return worst


def _boundary(man: Maneuver):
    import casadi as ca

    from rollingrobots.generated import yoke_casadi as C

    xT, yT = man.target

    def b(xa, xb):
        hang = C.pendulum_axis(xb[0:4], xb[4:6])
        return ca.vertcat(xa - X0, xb[6:11], xb[11] - xT, xb[12] - yT, hang[0:2])
    return b


def guess(man: Maneuver, t, kind: str):
    """``rest``: the robot resting at the start all along, zero torques (nothing of the maneuver known);
    ``path``: the same with the centre moving on the straight line to the target."""
    xg = np.tile(X0, (len(t), 1))
    if kind == "path":
        xg[:, 11:13] = np.outer(t / man.T, man.target)
    elif kind != "rest":
        raise ValueError(f"guess kind = {kind!r}; valid: rest, path")
    return xg, np.zeros((len(t), NU))


def _interpolated(sol, t):
    xs = np.column_stack([np.interp(t, sol["t"], sol["x"][:, i]) for i in range(NX)])
    us = np.column_stack([np.interp(t, sol["t"], sol["u"][:, i]) for i in range(NU)])
    return xs, us


def solve(man: Maneuver, n_intervals: int, start="path", max_iter: int = 300, tol: float = 1e-10) -> dict:
    """One IPOPT solve on ``n_intervals`` uniform intervals from ``start`` (``rest``, ``path`` or a
    solution dict to interpolate); raises :class:`ManeuverFailed` with IPOPT's status and residual."""
    if int(n_intervals) != n_intervals or n_intervals < 4:
        raise ValueError(f"n_intervals = {n_intervals!r} is out of range (valid range: integer >= 4)")
    x, u, f, L = control_system(man)
    t = np.linspace(0.0, man.T, int(n_intervals) + 1)
    xg, ug = _interpolated(start, t) if isinstance(start, dict) else guess(man, t, start)
    w = __import__("casadi").SX.sym("w", 0)
    try:
        sol = direct.solve_trapezoidal(f=f, L=L, x=x, u=u, w=w, t=t, boundary=_boundary(man), x_guess=xg,
                                       u_guess=ug, u_bounds=(-man.tau_max * np.ones(NU), man.tau_max * np.ones(NU)),
                                       tol=tol, max_iter=max_iter)
    except direct.DirectTranscriptionError as exc:
        why = ("infeasible: out of reach in T" if "Infeasible_Problem_Detected" in str(exc)
               else "none found")
        raise ManeuverFailed(f"no maneuver to target ({man.target[0]:g}, {man.target[1]:g}) m in T = {man.T:g} s "
                             f"with |tau| <= {man.tau_max:g} ({why}): {exc}") from None
    return sol


def pipeline(man: Maneuver, n_intervals: int) -> dict:
    """The solution (mesh sequencing: n/4 intervals from the straight-line guess, then n), the same on 2n
    intervals from it, and a solve on n intervals from the resting robot."""
    from rollingrobots.progress import progress

    bar = progress(total=4, desc="fiori-optimal IPOPT solves", unit="solve")
    done = {}
    t0 = time.perf_counter()
    for name, n, start in (("coarse", max(4, n_intervals // 4), "path"), ("main", n_intervals, "coarse"),
                           ("fine", 2 * n_intervals, "main"), ("cold", n_intervals, "rest")):
        bar.set_postfix(stage=f"{name}, {n} intervals")
        done[name] = solve(man, n, done.get(start, start))
        if name == "main":
            seconds = time.perf_counter() - t0
        bar.update(1)
        bar.set_postfix(stage=name, cost=f"{done[name]['cost']:.6g}", iterations=done[name]["iterations"])
    bar.close()
    return {**done, "solve_seconds": seconds}


def torque_function(sol: dict, scale: float = 1.0):
    """tau(t) = scale * (piecewise-linear interpolation of the nodal torques), as trapezoidal collocation
    assumes between nodes."""
    t, U = sol["t"], sol["u"]

    def tau(s):
        return scale * np.interp(s, t, U[:, 0]), scale * np.interp(s, t, U[:, 1])
    return tau


def resimulate(man: Maneuver, sol: dict, steps_per_interval: int = 10) -> dict:
    """The torques of ``sol`` integrated by the book's adaptive RKMK (the 8(5, 3) pair at rtol 1e-10,
    :func:`rollingrobots.liegroup_adaptive.rkmk_adaptive` through
    :func:`rollingrobots.yoke.simulate.simulate`) with the NumPy module of (110), stepping onto every
    collocation node (where the piecewise-linear torques have kinks), in physical units (torques and
    friction times :func:`pairing_factor`); the output is on ``steps_per_interval`` points per
    collocation interval. The integration error is then far below the collocation's, so the
    difference from the collocated path measures the transcription alone."""
    from rollingrobots.yoke.simulate import simulate

    n = len(sol["t"]) - 1
    s = man.forces_scale
    tau = torque_function(sol, s)
    tau.switch_times = tuple(float(t) for t in sol["t"][1:-1])
    return simulate(man.p, np.eye(3), 0.0, 0.0, T=man.T, n_steps=n * steps_per_interval,
                    k=tuple(s * np.asarray(man.k)), tau=tau, method="adaptive", rtol=1e-10, atol=1e-12)


def resimulation_error(sol: dict, sim: dict) -> float:
    """Largest distance (m) between the collocated centre and the re-simulated one at the nodes."""
    q = np.column_stack([np.interp(sol["t"], sim["t"], sim["q"][:, i]) for i in range(2)])
    return float(np.max(np.linalg.norm(q - sol["x"][:, 11:13], axis=1)))


def optimality(man: Maneuver, sol: dict) -> dict:
    """Pontryagin's H_u = 0 with the costates lambda = -mu from IPOPT's defect multipliers.

    H = L + lambda . f, H_u = 2 u + f_u^T lambda. IPOPT's stationarity in u_k makes H_u vanish at the
    nodes with the node-averaged costate by construction; here it is evaluated at the interval
    midpoints (lambda's own place, states and torques averaged), with the continuous Hamiltonian, where
    it vanishes only as the mesh is refined. ``H_u_residual``: the L2 norm over [0, T] of H_u over that
    of L_u = 2 u; ``H_u_max_residual``: the largest |H_u| over the largest |L_u| (it sits in the last
    intervals, where the terminal conditions make the multipliers least accurate).
    """
    import casadi as ca

    x, u, f, L = control_system(man)
    lam = ca.SX.sym("lam", NX)
    H = L + ca.dot(lam, f)
    Hu_fun = ca.Function("H_u", [x, u, lam], [ca.gradient(H, u)])
    t, X, U = sol["t"], sol["x"], sol["u"]
    mu = -np.asarray(sol["mu"])                         # lambda at the midpoints
    Xm, Um = 0.5 * (X[1:] + X[:-1]), 0.5 * (U[1:] + U[:-1])
    Hu = np.array(Hu_fun.map(len(Xm))(Xm.T, Um.T, mu.T)).T
    h = np.diff(t)[:, None]
    l2 = float(np.sqrt(np.sum(h * Hu**2)) / np.sqrt(np.sum(h * (2 * Um)**2)))
    return {"t_mid": 0.5 * (t[1:] + t[:-1]), "lambda": mu, "H_u": Hu, "H_u_residual": l2,
            "H_u_max_residual": float(np.max(np.abs(Hu)) / np.max(2 * np.abs(U)))}


def export_arrays(man: Maneuver, sol: dict, sim: dict, params_extra: dict) -> dict:
    """The ``--export`` arrays on the re-simulation's uniform grid (at least 2001 points, see
    :func:`resimulation_steps`): the torques of the solution (as collocation interpolates them between
    nodes) and the re-simulation's states."""
    from rollingrobots.yoke.lagrangian import rot_x, rot_y

    t = sim["t"]
    if len(t) < 2001 or np.max(np.abs(np.diff(t) - man.T / (len(t) - 1))) > 1e-9 * man.T:
        raise ValueError(f"the re-simulation has {len(t)} points; the export needs >= 2001 uniform ones")
    tau = torque_function(sol)
    params = {**{k: getattr(man.p, k) for k in YokeParameters.ORDER},
              **dict(zip(("k_S", "k_Y", "k_P"), man.k)), **params_extra, "pairing": man.pairing}
    return {"t": t, "tau_Y": tau(t)[0], "tau_P": tau(t)[1], "R_S": sim["R_S"],
            "R_Y": np.stack([rot_x(a) for a in sim["theta_Y"]]), "R_P": np.stack([rot_y(a) for a in sim["theta_P"]]),
            "omega_S": sim["omega_S"], "theta_Y": sim["theta_Y"], "theta_P": sim["theta_P"],
            "theta_Y_dot": sim["theta_Y_dot"], "theta_P_dot": sim["theta_P_dot"], "q": sim["q"],
            "params": json.dumps(params)}


def resimulation_steps(n_intervals: int, least_per_interval: int = 10) -> int:
    """Output points of the re-simulation per collocation interval: at least ``least_per_interval`` and enough for 2000 steps
    in all (the export's 2001 points); the nodes fall on steps, so no step straddles a kink of tau.

    >>> resimulation_steps(200), resimulation_steps(80)
    (10, 25)
    """
    return max(least_per_interval, -(-2000 // n_intervals))


def horizon_costs(horizons, *, target=(0.20, 0.10), k=(0.08, 0.02, 0.05), p=None,
                  fast: bool = False) -> list:
    """The least effort J(T) of the maneuver for each horizon T (s), each on
    :func:`intervals_for`'s mesh (h = 0.05 s; ``fast``: 0.125 s) by the same mesh sequencing as
    :func:`pipeline` (a quarter of the intervals from the straight-line guess, then all): a list
    of dicts {"T", "cost", "peak_torque", "n_intervals"}."""
    out = []
    for T in horizons:
        man = Maneuver(target=target, T=float(T), p=p, k=k)
        n = intervals_for(man.T, fast)
        sol = solve(man, n, solve(man, max(4, n // 4), "path"))
        out.append({"T": man.T, "cost": float(sol["cost"]),
                    "peak_torque": float(np.max(np.abs(sol["u"]))), "n_intervals": n})
    return out


def local_exponents(T, J):
    """(T_mid, p): the local exponent p = -d log J / d log T between consecutive horizons (so that
    J ~ T^-p), by differences of the logarithms, at the geometric midpoints T_mid.

    >>> T = np.array([1.0, 2.0, 4.0])
    >>> [float(x) for x in local_exponents(T, 5.0 * T**-3)[1]]
    [3.0, 3.0]
    """
    T, J = np.asarray(T, float), np.asarray(J, float)
    if T.ndim != 1 or T.shape != J.shape or T.size < 2 or np.any(np.diff(T) <= 0) or np.any(J <= 0):
        raise ValueError(f"T = {T.tolist()!r}, J = {J.tolist()!r} are out of range (valid: two or "
                         f"more increasing horizons with positive costs)")
    lt, lj = np.log(T), np.log(J)
    return np.exp(0.5 * (lt[1:] + lt[:-1])), -np.diff(lj) / np.diff(lt)


def damped_double_integrator_exponent(T_over_tau: float) -> float:
    """The local exponent -d log J / d log T of the least effort J = min int u^2 dt of a
    rest-to-rest move of m x'' + c x' = u (any distance), at T / tau, tau = m / c: 3 for
    T << tau (inertia dominates, J = 12 m^2 d^2 / T^3), 1 for T >> tau (friction dominates,
    J -> c^2 d^2 / T).  J = z^T W(T)^-1 z, z = (d, 0), with the controllability Gramian of
    (x, v)' = (v, -v + u) (time in units of tau) in closed form, e^{As} B = (1 - e^-s, e^-s):
    W_11 = T - 2 (1 - e^-T) + (1 - e^-2T)/2, W_12 = (1 - e^-T) - (1 - e^-2T)/2,
    W_22 = (1 - e^-2T)/2, so J = W_22 / det W; differentiated by central differences in log T.

    >>> [round(damped_double_integrator_exponent(x), 3) for x in (1e-2, 1.0, 1e3)]
    [3.0, 2.819, 1.002]
    """
    x = float(T_over_tau)
    if not (np.isfinite(x) and x > 0):
        raise ValueError(f"T_over_tau = {T_over_tau!r} is out of range (valid: a finite number > 0)")

    def cost(T):
        a, b = -np.expm1(-T), -np.expm1(-2 * T)
        w11, w12, w22 = T - 2 * a + b / 2, a - b / 2, b / 2
        return w22 / (w11 * w22 - w12**2)

    e = 1e-3
    return float(-(np.log(cost(x * np.exp(e))) - np.log(cost(x * np.exp(-e)))) / (2 * e))
