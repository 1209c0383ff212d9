"""Both sides of the obstacle: the TPBVP (3.65) of Fig. 3.3 as a family in the obstacle's offset s.

The Fig. 3.3 maneuver (:mod:`ball_maneuver`: same robot, horizon, weights, sigmoid obstacle (3.46))
with its one obstacle moved perpendicular to the straight path from z_a to z_b:

    v(s) = p_0 + s n,     n = (-e_2, e_1),  e = (z_b - z_a) / |z_b - z_a|,

p_0 the foot of the reference centre on the line (Fig. 3.3's centre (0.55, 0.4) has s = -0.106: it
lies right of the line, seen from z_a).  s > 0 puts the obstacle left of the line.

A solution *passes on the left* when, where the GC comes closest to the centre, it lies on the
n side of it.  Pseudo-arclength continuation in s (:func:`rollingrobots.continuation.pseudo_arclength`)
from the Fig. 3.3 solution traces one connected curve: the left family, a fold, the family that goes
through the obstacle (``middle``), a second fold, the right family.  Each family is carried until it
ends in a fold or until the obstacle no longer touches the path (|s| beyond rho + 4 eps, where the
sigmoid is below 3e-4 of its height on the straight line).

A fold found by the continuation (a sign change of ds/d(arclength), located by a parabola through the
last three points) is checked independently by :func:`jacobian_sign_and_sigma`: the determinant of
the collocation Jacobian of the BVP at fixed s (scipy's own, on one common mesh) changes sign across
it, and its smallest singular value dips there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from rollingrobots.ball.ball_maneuver import NNU, NX, NY, BallManeuver
from rollingrobots.continuation import BVPFamily, BVPSolveError, ContinuationError, pseudo_arclength

__all__ = ["OffsetFamily", "trace", "jacobian_sign_and_sigma", "switch_offset",
           "side_of", "BRANCH_NAMES"]

BRANCH_NAMES = ("left", "middle", "right")


@dataclass(frozen=True)
class OffsetFamily:
    """The maneuver ``man`` (one obstacle) with the obstacle's centre at p_0 + s n.

    >>> fam = OffsetFamily(BallManeuver.from_json())
    >>> round(fam.offset_of(fam.man.obstacles[0].center), 4)
    -0.1061
    >>> [round(c, 4) for c in fam.center(0.0)]
    [0.475, 0.475]
    """

    man: BallManeuver

    def __post_init__(self):
        if len(self.man.obstacles) != 1:
            raise ValueError(f"the offset family moves one obstacle; the maneuver has {len(self.man.obstacles)}")

    @property
    def e(self) -> np.ndarray:
        d = np.subtract(self.man.z_b, self.man.z_a)
        return d / np.linalg.norm(d)

    @property
    def n(self) -> np.ndarray:
        """The left normal of the straight path (seen from z_a towards z_b)."""
        return np.array([-self.e[1], self.e[0]])

    @property
    def p0(self) -> np.ndarray:
        c = np.asarray(self.man.obstacles[0].center, float)
        za = np.asarray(self.man.z_a, float)
        return za + ((c - za) @ self.e) * self.e

    @property
    def obstacle(self):
        return self.man.obstacles[0]

    def offset_of(self, center) -> float:
        return float((np.asarray(center, float) - np.asarray(self.man.z_a, float)) @ self.n)

    def center(self, s: float) -> tuple:
        return tuple(float(c) for c in self.p0 + s * self.n)

    @property
    def s_untouched(self) -> float:
        """|s| beyond which the obstacle no longer touches the straight path: rho + 4 eps."""
        return self.obstacle.radius + 4 * self.obstacle.eps

    def at(self, s: float) -> BallManeuver:
        return replace(self.man, obstacles=(replace(self.obstacle, center=self.center(s)),))

    def family(self, on_solution=None, h: float = 1e-6) -> BVPFamily:
        """The TPBVPs of s as a :class:`BVPFamily`.  The boundary conditions do not depend on s; the
        right-hand side depends on it through the obstacle's gradient in lambda_z' only, and its
        s-derivative is taken by a central difference of step ``h`` (the rhs is smooth in s away from
        the centre, where (3.45) is not differentiable: the error is O(h^2) relative).

        ``on_solution(sol, s)`` is called for every accepted solution (the trace records them)."""
        bc, bc_jac = self.man._bc(self.man.problem(1.0))

        def prob(s):
            return self.at(s).problem(1.0)

        def fun(tt, yy, nu, s):
            return prob(s).rhs(yy, self.man.z_d(tt))

        def fun_jac(tt, yy, nu, s):
            zd = self.man.z_d(tt)
            dfds = (prob(s + h).rhs(yy, zd) - prob(s - h).rhs(yy, zd)) / (2 * h)
            return prob(s).jacobian(yy, zd), np.zeros((NY, NNU, tt.size)), dfds

        def bc_jac4(ya, yb, nu, s):
            return (*bc_jac(ya, yb, nu), np.zeros(NY + NNU))

        def cost(sol, s):
            sol.mu = 1.0
            J = self.at(s).cost(sol)
            if on_solution is not None:
                on_solution(sol, s, J)
            return J

        return BVPFamily(fun, lambda ya, yb, nu, s: bc(ya, yb, nu), fun_jac, bc_jac4, k=NNU, cost=cost)

    def solve_at(self, s: float, t, y, nu, tol: float | None = None):
        """solve_bvp at offset s from (t, y, nu) (raises BVPSolveError with its residual)."""
        return self.at(s).indirect(1.0, t, y, nu, tol=tol)


def side_code(fam, s, sol) -> int:
    """0 (left), 1 (middle: through the obstacle) or 2 (right), as :data:`BRANCH_NAMES`."""
    lat, clear = side_of(fam, s, sol)
    return 1 if clear < 0 else (0 if lat > 0 else 2)


def side_of(fam: OffsetFamily, s: float, sol, n: int = 2001) -> tuple[float, float]:
    """(lateral, clearance): where the GC comes closest to the centre v(s), its component along n
    relative to v(s) (> 0: the path passes on the left), and the least clearance |z - v| - rho."""
    tt = np.linspace(fam.man.a, fam.man.b, n)
    z = sol.sol(tt)[13:15].T
    d = z - np.asarray(fam.center(s))
    r = np.linalg.norm(d, axis=1)
    k = int(np.argmin(r))
    return float(d[k] @ fam.n), float(r[k] - fam.obstacle.radius)


@dataclass
class Trace:
    """What :func:`trace` records for every accepted point of the continuation."""

    s: list
    cost: list
    arclength: list
    lateral: list
    min_clearance: list
    residual: list
    nodes: list
    solutions: list          # (t, y, nu) per point
    folds: list              # indices into the lists where ds/d(arclength) changes sign
    fold_parabola: list      # the continuation's parabola estimate of s at each fold
    seconds: float
    results: list = None     # the solve_bvp results (not stored)


class _StopTrace(Exception):
    """Raised inside the continuation once the trace has what it was asked for."""


def turning_points(s) -> list[int]:
    """Indices where the sequence s(k) turns (the extreme point of each change of direction).

    >>> turning_points([0.0, 0.1, 0.2, 0.15, 0.1, 0.12, 0.3])
    [2, 4]
    """
    d = np.sign(np.diff(np.asarray(s, float)))
    return [k + 1 for k in range(len(d) - 1) if d[k] != 0 and d[k + 1] != 0 and d[k] != d[k + 1]]


def trace(fam: OffsetFamily, t, y, nu, s0: float, s_stop: float, *, folds_before_stop: int = 0,
          ds: float = 3.0, ds_max: float = 30.0, first_step: float = 0.01, max_steps: int = 200,
          desc: str = "continuation in s", say=None, tol: float | None = None,
          max_nodes: int = 3000, stop_after: bool = False, stop_turns: int | None = None, after_turn: int = 3,
          checkpoint: str | None = None) -> Trace:
    """Pseudo-arclength continuation in s from the solution (t, y, nu) at s0 until s crosses
    ``s_stop`` after ``folds_before_stop`` folds (the trace then ends at s_stop exactly,
    :func:`end_at`), or, with ``stop_turns``, ``after_turn`` points after the ``stop_turns``-th
    turning point of s.  Progress (step, s, residual) on a :func:`rollingrobots.progress.progress`
    bar; ``say`` (e.g. ``print``) gets the continuation's line per attempt and one per point.
    ``stop_after``: return the points after ``max_steps`` steps instead of raising.
    ``checkpoint``: a file that receives the points so far (pickled) after every point.

    The folds are the turning points of s along the trace; ``fold_parabola`` holds, for each, the
    vertex of the parabola s(arclength) through it and its two neighbours (the continuation's own
    estimate)."""
    from rollingrobots.progress import progress

    rec = {k: [] for k in ("s", "cost", "lateral", "min_clearance", "residual", "nodes", "solutions")}
    bar = progress(total=max_steps + 2, desc=desc, unit="step")

    def on_solution(sol, s, J):
        lat, clear = side_of(fam, s, sol)
        res = float(np.max(sol.rms_residuals))
        for k, v in (("s", float(s)), ("cost", J), ("lateral", lat), ("min_clearance", clear),
                     ("residual", res), ("nodes", int(sol.x.size)), ("solutions", (sol.x, sol.y, sol.p, sol))):
            rec[k].append(v)
        bar.update(1)
        bar.set_postfix(step=len(rec["s"]), s=f"{s:.4f}", residual=f"{res:.1e}")
        if say is not None:
            say(f"  point {len(rec['s'])}: s = {s:.6f}, cost {J:.8g}, lateral {lat:+.4f}, clearance {clear:+.4f}")
        if checkpoint is not None:
            import pickle

            with open(checkpoint, "wb") as fh:
                pickle.dump({k: (v if k != "solutions" else [r[:3] for r in v]) for k, v in rec.items()}, fh)
        if stop_turns is not None:
            turns = turning_points(rec["s"])
            if len(turns) >= stop_turns and len(rec["s"]) - 1 - turns[stop_turns - 1] >= after_turn:
                raise _StopTrace

    t0 = time.perf_counter()
    stopped = False
    try:
        pseudo_arclength(fam.family(on_solution), t, y, nu, s0, s_stop, ds=ds, ds_max=ds_max,
                         first_step=first_step, folds_before_stop=folds_before_stop, max_steps=max_steps,
                         tol=tol or fam.man.bvp_tol, max_nodes=max_nodes, progress=say)
    except _StopTrace:
        stopped = True
    except ContinuationError as exc:
        if not (stop_after and str(exc).startswith("no crossing")):
            raise
        stopped = True
    finally:
        bar.close()
    tr = _as_trace(fam, rec["s"], rec["cost"], rec["lateral"], rec["min_clearance"], rec["residual"], rec["nodes"],
                   [r[:3] for r in rec["solutions"]], [r[3] for r in rec["solutions"]], time.perf_counter() - t0)
    return tr if stopped else end_at(fam, tr, s_stop, tol=tol)


def _as_trace(fam, s, cost, lateral, min_clearance, residual, nodes, solutions, results, seconds) -> Trace:
    """A :class:`Trace` with its arclength (chords in the norm (OB.2)) and its turning points."""
    tt = np.linspace(fam.man.a, fam.man.b, 401)
    arclength = [0.0]
    for k in range(1, len(s)):
        arclength.append(arclength[-1] + _norm_diff(results[k], s[k], results[k - 1], s[k - 1], tt))
    turns = turning_points(s)
    parab = []
    for i in turns:
        a, ss = np.array(arclength[i - 1:i + 2]), np.array(s[i - 1:i + 2])
        c2, c1, c0 = np.polyfit(a - a[1], ss, 2)
        v = -c1 / (2 * c2)
        parab.append(float(c0 + c1 * v + c2 * v * v))
    return Trace(s=list(s), cost=list(cost), arclength=arclength, lateral=list(lateral),
                 min_clearance=list(min_clearance), residual=list(residual), nodes=list(nodes),
                 solutions=list(solutions), folds=turns, fold_parabola=parab, seconds=seconds, results=list(results))


def trace_from_checkpoint(fam: OffsetFamily, path: str) -> Trace:
    """A :class:`Trace` from a ``checkpoint`` file of :func:`trace` (a trace that was stopped):
    the solutions as cubic splines through their mesh values."""
    import pickle
    from types import SimpleNamespace

    from scipy.interpolate import make_interp_spline

    with open(path, "rb") as fh:
        rec = pickle.load(fh)
    results = [SimpleNamespace(x=x, y=y, p=p, sol=make_interp_spline(x, y, k=3, axis=1),
                               rms_residuals=np.array([r])) for (x, y, p), r in zip(rec["solutions"], rec["residual"])]
    return _as_trace(fam, rec["s"], rec["cost"], rec["lateral"], rec["min_clearance"], rec["residual"], rec["nodes"],
                     rec["solutions"], results, float("nan"))


def _norm_diff(r1, s1, r0, s0, tt) -> float:
    """The distance (OB.2) of two solutions."""
    dy = r1.sol(tt) - r0.sol(tt)
    return float(np.sqrt(np.trapezoid(np.sum(dy**2, 0), tt) / (tt[-1] - tt[0]) + np.sum((r1.p - r0.p) ** 2)
                         + (s1 - s0) ** 2))


def end_at(fam: OffsetFamily, tr: Trace, s_stop: float, tol: float | None = None) -> Trace:
    """The trace ended at s_stop exactly: the points past the last crossing of s_stop dropped
    (once the obstacle stops touching the path the solution no longer depends on s, the arclength
    step becomes a step in s alone, and the last one lands far beyond), and the solution at s_stop,
    solved from the last point before it, appended."""
    s = np.array(tr.s)
    inside = np.flatnonzero((s - s_stop) * (s[0] - s_stop) > 0)
    last = int(inside[-1])
    if last == len(s) - 1:
        return tr
    res = fam.solve_at(s_stop, *tr.solutions[last], tol=tol or TRACE_TOL)
    lat, clear = side_of(fam, s_stop, res)
    tt = np.linspace(fam.man.a, fam.man.b, 401)
    keep = slice(0, last + 1)

    def cut(v):
        return list(v[keep])

    return Trace(s=cut(tr.s) + [float(s_stop)], cost=cut(tr.cost) + [fam.at(s_stop).cost(res)],
                 arclength=cut(tr.arclength) + [tr.arclength[last] + _norm_diff(res, s_stop, tr.results[last],
                                                                                tr.s[last], tt)],
                 lateral=cut(tr.lateral) + [lat], min_clearance=cut(tr.min_clearance) + [clear],
                 residual=cut(tr.residual) + [float(np.max(res.rms_residuals))],
                 nodes=cut(tr.nodes) + [int(res.x.size)], solutions=cut(tr.solutions) + [(res.x, res.y, res.p)],
                 folds=[f for f in tr.folds if f <= last], fold_parabola=tr.fold_parabola, seconds=tr.seconds,
                 results=cut(tr.results) + [res])


def fold_parabola_fit(tr: Trace, i: int, half: int = 2) -> float:
    """s at the vertex of the parabola s(arclength) fitted by least squares through the 2 half + 1
    points around the turning point i (the continuation's own estimate uses the last three)."""
    lo, hi = max(0, i - half), min(len(tr.s), i + half + 1)
    a, s = np.array(tr.arclength[lo:hi]), np.array(tr.s[lo:hi])
    c2, c1, c0 = np.polyfit(a - a.mean(), s, 2)
    v = -c1 / (2 * c2)
    return float(c0 + c1 * v + c2 * v * v)


def jacobian_sign_and_sigma(fam: OffsetFamily, s: float, sol, x_mesh) -> tuple[int, float]:
    """(sign of det, smallest singular value) of the collocation Jacobian of the BVP at fixed s,
    evaluated at ``sol`` (``sol.sol(t)``, ``sol.p``) on the mesh ``x_mesh``
    (:func:`collocation_det_sign`).  The same mesh on both sides of a fold makes the signs comparable.
    """
    man = fam.at(s)
    prob = man.problem(1.0)
    bc, bc_jac = man._bc(prob)

    def fun(tt, yy, pp):
        return prob.rhs(yy, man.z_d(tt))

    def fun_jac(tt, yy, pp):
        return prob.jacobian(yy, man.z_d(tt)), np.zeros((NY, NNU, tt.size))

    x = np.asarray(x_mesh, float)
    return collocation_det_sign(fun, bc, fun_jac, bc_jac, x, sol.sol(x), np.asarray(sol.p, float))


def collocation_det_sign(fun, bc, fun_jac, bc_jac, x, y, p) -> tuple[int, float]:
    """(sign of det J, smallest singular value of J) for SciPy's collocation Jacobian J of
    ``solve_bvp`` (``scipy.integrate._bvp``: the 4th-order Lobatto collocation residuals and the
    boundary conditions, differentiated in y at the nodes ``x`` and in the parameters p; with no
    parameters, p of size 0, ``fun``, ``bc`` and their Jacobians take no p, as in solve_bvp).

    A simple fold of a BVP family is where this Jacobian is singular: its determinant changes sign
    there.  The sign comes from the sparse LU (signs of U's diagonal and of both permutations); the
    smallest singular value by inverse iteration on J^T J with the same factors.
    """
    from scipy.integrate import _bvp
    from scipy.sparse.linalg import splu

    n, m = y.shape
    k = p.size
    h = np.diff(x)
    f, b, fj, bj = _bvp.wrap_functions(fun, bc, fun_jac, bc_jac, k, x[0], None, None, float)
    col_fun, sys_jac = _bvp.prepare_sys(n, m, k, f, b, fj, bj, x, h)
    _, y_mid, f_all, f_mid = col_fun(y, p)
    J = sys_jac(y, p, y_mid, f_all, f_mid, b(y[:, 0], y[:, -1], p)).tocsc()
    lu = splu(J, permc_spec="COLAMD")
    diagU = lu.U.diagonal()
    sign = int(np.prod(np.sign(diagU)) * _perm_sign(lu.perm_r) * _perm_sign(lu.perm_c))
    rng = np.random.default_rng(0)
    v = rng.normal(size=J.shape[0])
    v /= np.linalg.norm(v)
    sigma = np.inf
    for _ in range(50):
        w = lu.solve(lu.solve(v), trans="T")
        nw = np.linalg.norm(w)
        new = 1.0 / np.sqrt(nw)
        v = w / nw
        if abs(new - sigma) < 1e-8 * new:
            sigma = new
            break
        sigma = new
    return sign, float(sigma)


def _perm_sign(perm) -> int:
    """Sign of a permutation given as an index array (by counting cycles)."""
    perm = np.asarray(perm)
    seen = np.zeros(perm.size, bool)
    parity = 0
    for i in range(perm.size):
        if not seen[i]:
            j, length = i, 0
            while not seen[j]:
                seen[j] = True
                j = perm[j]
                length += 1
            parity += length - 1
    return -1 if parity % 2 else 1


def switch_offset(fam: OffsetFamily, left: dict, right: dict, tr: Trace, *, iterations: int = 6,
                  tol: float = 1e-9) -> dict:
    """The offset where the left and right costs are equal.

    Starts from the crossing of the two families' costs interpolated in s, then a secant iteration on
    J_left(s) - J_right(s) with each cost from solve_bvp at s (started from the nearest traced member
    of its family).  Returns s, both costs and both solve_bvp results.
    """
    def interp(br, s):
        order = np.argsort(br["s"])
        return np.interp(s, np.array(br["s"])[order], np.array(br["cost"])[order])

    lo = max(min(left["s"]), min(right["s"]))
    hi = min(max(left["s"]), max(right["s"]))
    grid = np.linspace(lo, hi, 401)
    diff = interp(left, grid) - interp(right, grid)
    k = np.flatnonzero(np.diff(np.sign(diff)) != 0)
    if k.size == 0:
        raise RuntimeError(f"the left and right costs do not cross on the common range s in [{lo:.4g}, {hi:.4g}]")
    k = int(k[0])
    s_a, s_b = grid[k], grid[k + 1]

    def solve_side(br, s):
        j = br["index"][int(np.argmin(np.abs(np.array(br["s"]) - s)))]
        res = fam.solve_at(s, *tr.solutions[j])
        return res, fam.at(s).cost(res)

    def g(s):
        rl, jl = solve_side(left, s)
        rr, jr = solve_side(right, s)
        return jl - jr, (rl, jl, rr, jr)

    ga, _ = g(s_a)
    gb, out = g(s_b)
    s_new = s_b
    for _ in range(iterations):
        s_new = s_b - gb * (s_b - s_a) / (gb - ga)
        gn, out = g(s_new)
        s_a, ga, s_b, gb = s_b, gb, s_new, gn
        if abs(gn) < tol * out[1]:
            break
    rl, jl, rr, jr = out
    return {"s": float(s_new), "cost_left": jl, "cost_right": jr, "left": rl, "right": rr}


def starting_solution(fam: OffsetFamily, warm: dict | None):
    """The Fig. 3.3 solution at the reference offset: from the stored warm start (the default
    obstacle) or from the whole Fig. 3.3 pipeline from nothing (any other obstacle)."""
    out = fam.man.solve(warm=warm)
    return out["result"]


__all__ += ["Trace", "fold_parabola_fit", "starting_solution", "ContinuationError", "NX"]


# -- the direct method from a cold guess on one side ---------------------------------------------


def side_guess(fam: OffsetFamily, s: float, side: str, intervals: int, margin: float = 0.1) -> dict:
    """A guess that knows only the side: the GC on the straight line at constant speed plus a
    half-sine bump along n whose peak passes the obstacle's edge by ``margin`` on ``side``, the ball
    rolling along it without slipping (spatial angular velocity (-z_2', z_1', 0)/r, the versor
    integrated from q_a, Omega = Lambda^T omega), the masses at rest at their initial angles and
    zero controls.  (A guess at rest, q = q_a and Omega = 0 under a moving GC, violates the rolling
    constraint so badly that IPOPT's first iterations forget which side it was on.)"""
    from rollingrobots import so3

    man = fam.man
    N = int(intervals)
    t = np.linspace(man.a, man.b, N + 1)
    x = np.zeros((N + 1, NX))
    x[:, :3] = man.theta_a
    sig = (t - man.a) / (man.b - man.a)
    peak = s + {"left": 1.0, "right": -1.0}[side] * (fam.obstacle.radius + margin)
    z = (np.asarray(man.z_a) + np.outer(sig, np.subtract(man.z_b, man.z_a))
         + np.outer(peak * np.sin(np.pi * sig), fam.n))
    zd = np.gradient(z, t, axis=0)
    w = np.column_stack([-zd[:, 1], zd[:, 0], np.zeros(N + 1)]) / man.robot.r
    q = np.zeros((N + 1, 4))
    q[0] = man.q_a
    for k in range(N):                       # exact rotation over each interval at its mean rate
        wm = 0.5 * (w[k] + w[k + 1]) * (t[k + 1] - t[k])
        ang = np.linalg.norm(wm)
        dq = np.r_[np.cos(ang / 2), (np.sin(ang / 2) / ang) * wm if ang > 0 else np.zeros(3)]
        q[k + 1] = so3.quat_multiply(dq, q[k])
    R = so3.quat_to_rot(q)
    x[:, 6:10] = q
    x[:, 10:13] = np.einsum("nji,nj->ni", R, w)
    x[:, 13:15] = z
    return {"t": t, "x": x, "u": np.zeros((N + 1, 3))}


def cold_side(fam: OffsetFamily, s: float, side: str, res_indirect) -> dict:
    """The direct method at offset s from :func:`side_guess` on ``direct_intervals`` (150)
    intervals: its cost (above the indirect one by the trapezoidal O(h^2) error, about 1e-3), the
    side it took, and its largest distance from the indirect solution's GC path."""
    man = fam.at(s)
    N = man.direct_intervals
    t0 = time.perf_counter()
    sol = man.direct(1.0, N, guess=side_guess(fam, s, side, N))
    seconds = time.perf_counter() - t0
    tt = sol["t"]
    z = sol["x"][:, 13:15]
    d = z - np.asarray(fam.center(s))
    k = int(np.argmin(np.linalg.norm(d, axis=1)))
    return {"cost_direct_cold": sol["cost"], "direct_intervals": N, "side": "left" if d[k] @ fam.n > 0 else "right",
            "max_z_difference_cold_vs_indirect": float(np.max(np.abs(z - res_indirect.sol(tt)[13:15].T))),
            "direct_cold_iterations": sol["iterations"], "direct_cold_seconds": seconds}


# -- the cache: the traced families and the solutions the chapter re-solves ----------------------

CACHE_FILE = "pr_obstacle_branches.npz"
TRACE_TOL = 1e-4
#: the traces' settings: tolerance, first and largest step in the norm (OB.2), mesh cap
TRACE_KW = {"tol": TRACE_TOL, "ds": 3.0, "ds_max": 12.0, "max_nodes": 1500}
FIGURE_OFFSETS = (-0.2, 0.0, 0.2)


def _subsample(res, max_nodes: int = 800):
    step = max(1, int(np.ceil(res.x.size / max_nodes)))
    keep = np.unique(np.r_[np.arange(0, res.x.size, step), res.x.size - 1])
    return res.x[keep], res.y[:, keep], res.p


def quick_checks(fam: OffsetFamily, s: float, res) -> dict:
    """H_u (hand-written (2.3)) and the normal force of a traced point (no integrations)."""
    from rollingrobots.ball import ball_maneuver as bm

    res.mu = 1.0
    v = bm.verify(fam.at(s), {"result": res}, n=301, integrations=False)
    return {"max_abs_H_u": v["max_abs_H_u"], "min_normal_force": v["min_normal_force"]}


def coarse_start(fam: OffsetFamily, s0: float, t, y, nu):
    """The trace's first point: solve_bvp at ``TRACE_TOL`` from every fourth node of (t, y, nu)
    (solve_bvp refines a mesh but never coarsens it; the traces need about 200 nodes, not 800)."""
    keep = np.unique(np.r_[np.arange(0, np.size(t), 4), np.size(t) - 1])
    return fam.solve_at(s0, np.asarray(t)[keep], np.asarray(y)[:, keep], nu, tol=TRACE_TOL)


def natural_trace(fam: OffsetFamily, t, y, nu, s_from: float, s_to: float, *, step: float = 0.1,
                  max_step: float = 0.15, say=None, checkpoint: str | None = None) -> Trace:
    """Natural-parameter continuation in s (the previous solution as the guess, solve_bvp at
    ``TRACE_TOL``) from s_from towards s_to, for a family without folds on the way: cheaper than the
    arclength trace where the solution changes fast with s.  It cannot pass a fold: where its step
    falls below 1e-3 of the span it stops, and the points so far are returned (the fold lies just
    beyond the last one)."""
    import pickle

    from rollingrobots.continuation import BVPSolveError, ContinuationError, natural_parameter

    rec = {k: [] for k in ("s", "cost", "lateral", "min_clearance", "residual", "nodes", "solutions")}
    results = []

    def corrector(s, guess):
        try:
            res = fam.solve_at(s, *guess, tol=TRACE_TOL)
        except BVPSolveError:
            return guess, {"success": False, "cost": float("nan"), "residual": float("inf"), "nodes": 0}
        J = fam.at(s).cost(res)
        lat, clear = side_of(fam, s, res)
        r = float(np.max(res.rms_residuals))
        for k, v in (("s", float(s)), ("cost", J), ("lateral", lat), ("min_clearance", clear), ("residual", r),
                     ("nodes", int(res.x.size)), ("solutions", (res.x, res.y, res.p))):
            rec[k].append(v)
        results.append(res)
        if checkpoint is not None:
            with open(checkpoint, "wb") as fh:
                pickle.dump(rec, fh)
        return (res.x, res.y, res.p), {"success": True, "cost": J, "residual": r, "nodes": res.x.size}

    t0 = time.perf_counter()
    try:
        natural_parameter(corrector, (t, y, nu), s_from, s_to, step=step, min_step=1e-3, max_step=max_step,
                          progress=say)
    except ContinuationError as exc:
        if say is not None:
            say(f"  natural continuation stopped: {exc}")
    return _as_trace(fam, rec["s"], rec["cost"], rec["lateral"], rec["min_clearance"], rec["residual"], rec["nodes"],
                     rec["solutions"], results, time.perf_counter() - t0)


def trace_all(fam: OffsetFamily, start, *, say=None, max_steps: int = 200) -> tuple:
    """The four traces, from the solution ``start`` at the reference offset s0 (on the first side):

    1. back: towards the first side's free end (the obstacle moving away from the path);
    2. forward: the other way, through the first side's fold onto the family through the obstacle,
       stopped three points after the second turning point of s;
    3. the other side from its free end (solve_bvp there from the first side's free-end solution)
       by arclength, stopped ten points after its first turning point;
    4. the other side where the switch is expected: Fig. 3.3's pipeline from nothing with the
       obstacle at s = 0.05 on the first side's side of the line (the height continuation pushes
       the plain tracking path to the other side), then :func:`natural_trace` to s = -0.1.
    """
    say = say or (lambda *_: None)
    s0 = fam.offset_of(fam.obstacle.center)
    first = "left" if side_of(fam, s0, start)[0] > 0 else "right"
    sign = 1.0 if first == "left" else -1.0
    free = -sign * fam.s_untouched
    start = coarse_start(fam, s0, start.x, start.y, start.p)
    kw = dict(TRACE_KW, max_steps=max_steps, say=say)
    say(f"trace 1: {first} family from s = {s0:.4g} to s = {free:.4g}")
    back = trace(fam, start.x, start.y, start.p, s0, free, desc=f"{first} family", **kw)
    say(f"trace 2: from s = {s0:.4g} through two turns")
    fwd = trace(fam, start.x, start.y, start.p, s0, -free, stop_turns=2, desc="through the folds", **kw)
    other = {"left": "right", "right": "left"}[first]
    x, y, p = back.solutions[-1]
    res = fam.solve_at(-free, x, y, p, tol=TRACE_TOL)
    say(f"trace 3: {other} family from s = {-free:.4g}")
    third = trace(fam, res.x, res.y, res.p, -free, s0, stop_turns=1, after_turn=10, desc=f"{other} family", **kw)
    s_near = 0.05 * sign
    say(f"trace 4: Fig. 3.3's pipeline at s = {s_near:g}, then natural continuation to s = {-2 * s_near:g}")
    near = fam.at(s_near).solve(progress=say)["result"]
    c = coarse_start(fam, s_near, near.x, near.y, near.p)
    fourth = natural_trace(fam, c.x, c.y, c.p, s_near, -2 * s_near, step=0.25, max_step=0.25, say=say)
    return back, fwd, third, fourth


def compute_cache(fam: OffsetFamily, start, *, say=None, traces: tuple | None = None) -> dict:
    """Everything the reproduction re-solves from: the traces (:func:`trace_all`, or ``traces``
    given), the switch, one member of the family through the obstacle, the points around each
    fold and the figure's offsets on both sides, the solutions re-solved at the maneuver's tolerance.

    The traced points are stored in one list: trace 0 (the back trace reversed, then the forward
    one, meeting at s0) and trace 1 (the other side's), told apart by ``trace_id``.
    """
    say = say or (lambda *_: None)
    t0 = time.perf_counter()
    back, fwd, *others = traces if traces is not None else trace_all(fam, start, say=say)
    s0 = fam.offset_of(fam.obstacle.center)
    first = "left" if side_of(fam, s0, start)[0] > 0 else "right"
    other = {"left": "right", "right": "left"}[first]
    order = list(range(len(back.s) - 1, 0, -1))          # back, reversed, without its start (fwd has it)

    def cat(name):
        out = [getattr(back, name)[i] for i in order] + list(getattr(fwd, name))
        for tr in others:
            out += list(getattr(tr, name))
        return out

    n0 = len(order) + len(fwd.s)
    arclength = [-back.arclength[i] for i in order] + list(fwd.arclength)
    for tr in others:
        arclength += list(tr.arclength)
    results = cat("results")
    solutions = cat("solutions")
    S = cat("s")
    folds = [f + len(order) for f in fwd.folds]
    trace_id = [0] * n0
    start_k = n0
    for k, tr in enumerate(others):
        trace_id += [k + 1] * len(tr.s)
        folds += [f + start_k for f in tr.folds]
        start_k += len(tr.s)
    trace_id = np.array(trace_id)
    # each point by where it passes: through the obstacle (negative clearance), else by its side
    lat, clr = np.array(cat("lateral")), np.array(cat("min_clearance"))
    code = np.where(clr < 0, BRANCH_NAMES.index("middle"), np.where(lat > 0, BRANCH_NAMES.index("left"),
                                                                     BRANCH_NAMES.index("right")))
    f0 = folds[0]
    # the families the switch compares: the first side up to its fold; the other side's points of
    # the last trace given (the one that reaches the first side's range), up to its first fold
    last = others[-1]
    lo = n0 + sum(len(tr.s) for tr in others[:-1])
    hi = lo + (last.folds[0] if last.folds else len(last.s) - 1)
    other_idx = [i for i in range(lo, hi + 1) if code[i] == BRANCH_NAMES.index(other)]
    say(f"checks of {len(S)} traced points")
    qc = [quick_checks(fam, s, r) for s, r in zip(S, results)]
    arrays = {"trace_s": np.array(S), "trace_cost": np.array(cat("cost")), "trace_arclength": np.array(arclength),
              "trace_lateral": np.array(cat("lateral")), "trace_min_clearance": np.array(cat("min_clearance")),
              "trace_residual": np.array(cat("residual")), "trace_nodes": np.array(cat("nodes")),
              "trace_branch": code, "trace_id": trace_id,
              "trace_max_abs_H_u": np.array([q["max_abs_H_u"] for q in qc]),
              "trace_min_normal_force": np.array([q["min_normal_force"] for q in qc]),
              "fold_index": np.array(folds, int),
              "fold_parabola_continuation": np.array(list(fwd.fold_parabola)
                                                      + [v for tr in others for v in tr.fold_parabola]),
              "trace_tol": np.array(TRACE_TOL), "s0": np.array(s0), "first_side": np.array(first),
              "start_index": np.array(len(order)),
              "trace_seconds": np.array([back.seconds, fwd.seconds, *(tr.seconds for tr in others)])}
    for k, i in enumerate(folds):
        if i + 1 >= len(S) or trace_id[i - 3] != trace_id[i] or trace_id[i + 1] != trace_id[i]:
            continue
        x, y, p = _subsample(results[i - 3])
        arrays.update({f"prefold{k}_t": x, f"prefold{k}_y": y, f"prefold{k}_nu": p,
                       f"prefold{k}_s": np.array(S[i - 3])})
        for j, d in enumerate((-1, 0, 1)):
            x, y, p = _subsample(results[i + d])
            arrays.update({f"fold{k}_{j}_t": x, f"fold{k}_{j}_y": y, f"fold{k}_{j}_nu": p})

    def family(lo, hi):
        idx = list(range(lo, hi + 1))
        return {"index": idx, "s": [S[i] for i in idx], "cost": [arrays["trace_cost"][i] for i in idx]}

    by_side = {first: family(0, f0),
               other: {"index": other_idx, "s": [S[i] for i in other_idx],
                       "cost": [arrays["trace_cost"][i] for i in other_idx]}}
    combined = SimpleNamespace(solutions=solutions)
    say("the switch: where the left and right costs are equal")
    try:
        sw = switch_offset(fam, by_side["left"], by_side["right"], combined)
    except RuntimeError as exc:               # the traced families' costs do not cross
        say(f"  no switch on the traced families: {exc}")
        arrays["switch_s"] = np.array(np.nan)
    else:
        arrays["switch_s"] = np.array(sw["s"])
        for side in ("left", "right"):
            x, y, p = _subsample(sw[side])
            arrays.update({f"switch_{side}_t": x, f"switch_{side}_y": y, f"switch_{side}_nu": p})
    # one member of the family through the obstacle between the first two folds (its middle point)
    j = (folds[0] + folds[1]) // 2
    res = fam.solve_at(S[j], *solutions[j])
    x, y, p = _subsample(res)
    arrays.update({"middle_s": np.array(S[j]), "middle_t": x, "middle_y": y, "middle_nu": p})
    arrays["figure_offsets"] = np.array(FIGURE_OFFSETS)
    # the figure's offsets: each family (the first side up to its fold, the family through the
    # obstacle between the first two folds, the other side) that reaches the offset
    fams = {first: list(range(0, f0 + 1)), "middle": list(range(f0, folds[1] + 1)), other: other_idx}
    for k, s in enumerate(FIGURE_OFFSETS):
        for side, idx in fams.items():
            near = [i for i in idx if abs(S[i] - s) < 0.03]
            if not near:
                continue
            j = min(near, key=lambda i: abs(S[i] - s))
            try:
                res = fam.solve_at(s, *solutions[j])
            except BVPSolveError:
                continue
            x, y, p = _subsample(res)
            arrays.update({f"offset{k}_{side}_t": x, f"offset{k}_{side}_y": y, f"offset{k}_{side}_nu": p})
    arrays["seconds"] = np.array(time.perf_counter() - t0 + np.nansum(arrays["trace_seconds"]))
    return arrays


def store_cache(arrays: dict) -> str:
    from rollingrobots import paths as rr_paths

    path = rr_paths.data_dir() / CACHE_FILE
    np.savez_compressed(path, **arrays)
    return str(path)


def load_cache() -> dict | None:
    from rollingrobots import paths as rr_paths

    path = rr_paths.data_dir() / CACHE_FILE
    if not path.is_file():
        return None
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def main(argv=None) -> int:
    """``python -m rollingrobots.ball.obstacle_branches [--store]``: trace the families from the
    stored Fig. 3.3 solution (data/pr_ball_obstacles_warm.npz) and write the cache."""
    import argparse

    from rollingrobots.ball import ball_maneuver as bm

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--store", action="store_true", help=f"write data/{CACHE_FILE}")
    args = ap.parse_args(argv)
    man = BallManeuver.from_json(kind="tanh")
    fam = OffsetFamily(man)
    start = starting_solution(fam, bm.load_warm("tanh"))
    arrays = compute_cache(fam, start, say=lambda m: print(m, flush=True))
    print(f"traced {arrays['trace_s'].size} points in {float(arrays['seconds']):.0f} s; folds at "
          f"{arrays['trace_s'][arrays['fold_index']]}; switch at s = {float(arrays['switch_s']):.6g}")
    if args.store:
        print("wrote", store_cache(arrays))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
