"""Both sides of the obstacle: the TPBVP (3.65) of Fig. 3.3 as a family in the obstacle's offset s.

The Fig. 3.3 maneuver (:mod:`~rollingrobots.ball.ball_maneuver`: same robot, horizon, weights, sigmoid obstacle (3.46))
with its one obstacle moved perpendicular to the straight path from z_a to z_b:

    v(s) = p_0 + s n,     n = (-e_2, e_1),  e = (z_b - z_a) / |z_b - z_a|,

p_0 the foot of the reference centre on the line (Fig. 3.3's centre (0.55, 0.4) has s = -0.106: it
lies right of the line, seen from z_a).  s > 0 puts the obstacle left of the line.

A solution *passes on the left* when, where the GC comes closest to the centre, it lies on the
n side of it (``middle``: through the obstacle, a negative clearance).  Pseudo-arclength
continuation in s (:func:`rollingrobots.continuation.pseudo_arclength`, driven by :func:`trace`)
carries a family until it ends in a fold, or until the obstacle no longer touches the path (|s|
beyond rho + 4 eps, where the sigmoid is below 3e-4 of its height on the straight line); from the
Fig. 3.3 solution it reaches the left family's fold and the family through the obstacle behind it.
The traces the book stores, and the cold starts, are in :mod:`~rollingrobots.ball.obstacle.branches_cache`.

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
        """The TPBVPs of s as a :class:`~rollingrobots.continuation.BVPFamily`.  The boundary conditions do not depend on s; the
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


def switch_offset(fam: OffsetFamily, left: dict, right: dict, *, iterations: int = 8, tol: float = 1e-9,
                  say=None, bracket=None) -> dict:
    """The offset where the left and right costs are equal.

    ``left`` and ``right``: a family each, its traced ``s`` and ``cost`` and ``guess(s)``, a
    solution (t, y, nu) of the family near s (its nearest stored member).  Starts from the crossing
    of the two families' costs interpolated in s (the grid cell where J_left - J_right changes
    sign), then a secant iteration on g(s) = J_left(s) - J_right(s) with each cost from solve_bvp
    at s at the maneuver's tolerance (started from ``guess(s)``), until |g| < ``tol`` J_left.
    Returns s, both costs, both solve_bvp results and the number of secant steps; raises
    RuntimeError if the costs do not cross on the families' common range of s.

    ``bracket`` = ((s_a, g_a), (s_b, g_b, (left result, J_left, right result, J_right))): two offsets
    where g is already known from solve_bvp at the maneuver's tolerance, on either side of the
    crossing (as :func:`~rollingrobots.ball.obstacle.cold_start.kind_switch` has them); the secant
    iteration then starts from them, with no interpolated crossing and no solves of its own there.
    """
    say = say or (lambda *_: None)

    def interp(br, s):
        order = np.argsort(br["s"])
        return np.interp(s, np.array(br["s"])[order], np.array(br["cost"])[order])

    def solve_side(br, s):
        res = fam.solve_at(s, *br["guess"](s))
        return res, fam.at(s).cost(res)

    def g(s):
        rl, jl = solve_side(left, s)
        rr, jr = solve_side(right, s)
        say(f"  s = {s:.9f}: left {jl:.10g}, right {jr:.10g}")
        return jl - jr, (rl, jl, rr, jr)

    if bracket is not None:
        (s_a, ga), (s_b, gb, out) = bracket
        if np.sign(ga) == np.sign(gb):
            raise ValueError(f"the bracket's costs do not cross: g = {ga:.6g} at s = {s_a:.6g}, {gb:.6g} at {s_b:.6g}")
        return _secant(g, s_a, ga, s_b, gb, out, iterations, tol)
    lo = max(min(left["s"]), min(right["s"]))
    hi = min(max(left["s"]), max(right["s"]))
    if not lo < hi:
        raise RuntimeError(f"the left and right families share no range of s (left {min(left['s']):.4g} to "
                           f"{max(left['s']):.4g}, right {min(right['s']):.4g} to {max(right['s']):.4g})")
    grid = np.linspace(lo, hi, 401)
    diff = interp(left, grid) - interp(right, grid)
    k = np.flatnonzero(np.diff(np.sign(diff)) != 0)
    if k.size == 0:
        raise RuntimeError(f"the left and right costs do not cross on the common range s in [{lo:.4g}, {hi:.4g}]")
    k = int(k[0])
    s_a, s_b = grid[k], grid[k + 1]
    ga, _ = g(s_a)
    gb, out = g(s_b)
    return _secant(g, s_a, ga, s_b, gb, out, iterations, tol)


def _secant(g, s_a, ga, s_b, gb, out, iterations, tol):
    # the secant iteration of switch_offset from g(s_a) = ga, g(s_b) = gb (out: the solves at s_b)
    s_new, steps = s_b, 0
    for steps in range(1, iterations + 1):
        s_new = s_b - gb * (s_b - s_a) / (gb - ga)
        gn, out = g(s_new)
        s_a, ga, s_b, gb = s_b, gb, s_new, gn
        if abs(gn) < tol * out[1]:
            break
    rl, jl, rr, jr = out
    return {"s": float(s_new), "cost_left": jl, "cost_right": jr, "left": rl, "right": rr, "iterations": steps}


def starting_solution(fam: OffsetFamily, warm: dict | None):
    """The Fig. 3.3 solution at the reference offset: from the stored warm start (the default
    obstacle) or from the whole Fig. 3.3 pipeline from nothing (any other obstacle)."""
    out = fam.man.solve(warm=warm)
    return out["result"]


def family_ending_free(fam: OffsetFamily, branches: list, side: str, leaving: str) -> dict:
    """The family of ``side`` in ``branches`` (``pr-obstacle-branches``' JSON ``branches``) whose
    last point is the free end where the obstacle leaves the path to ``leaving``: s = +s_untouched
    (``left``) or -s_untouched (``right``), to 1e-12 (the traces stop there exactly).  E.g. the
    near right family, traced from the mirrored reference, ends as the obstacle leaves to the left.
    Raises LookupError unless exactly one family does.

    >>> fam = OffsetFamily(BallManeuver.from_json())
    >>> brs = [{"side": "right", "s": [0.4, 0.2], "cost": [5.9, 9.0]},
    ...        {"side": "right", "s": [-0.1, 0.4], "cost": [12.0, 5.8]}]
    >>> family_ending_free(fam, brs, "right", "left")["cost"][-1]
    5.8
    """
    if side not in BRANCH_NAMES or leaving not in ("left", "right"):
        raise ValueError(f"side = {side!r}, leaving = {leaving!r}: valid are side in {BRANCH_NAMES}, "
                         "leaving = left or right")
    end = fam.s_untouched if leaving == "left" else -fam.s_untouched
    found = [br for br in branches if br["side"] == side and abs(br["s"][-1] - end) < 1e-12]
    if len(found) != 1:
        raise LookupError(f"{len(found)} {side} families end at s = {end:g} (the obstacle leaving to the "
                          f"{leaving}); expected one")
    return found[0]


__all__ += ["Trace", "fold_parabola_fit", "starting_solution", "family_ending_free", "ContinuationError", "NX", "TRACE_TOL",
            "TRACE_KW", "coarse_start", "end_at", "trace_from_checkpoint", "side_code"]


# -- the traces' settings and their first point ----------------------------

TRACE_TOL = 1e-4
#: the traces' settings: tolerance, first and largest step in the norm (OB.2), mesh cap
TRACE_KW = {"tol": TRACE_TOL, "ds": 3.0, "ds_max": 12.0, "max_nodes": 1500}


def coarse_start(fam: OffsetFamily, s0: float, t, y, nu):
    """The trace's first point: solve_bvp at ``TRACE_TOL`` from every fourth node of (t, y, nu)
    (solve_bvp refines a mesh but never coarsens it; the traces need about 200 nodes, not 800)."""
    keep = np.unique(np.r_[np.arange(0, np.size(t), 4), np.size(t) - 1])
    return fam.solve_at(s0, np.asarray(t)[keep], np.asarray(y)[:, keep], nu, tol=TRACE_TOL)
