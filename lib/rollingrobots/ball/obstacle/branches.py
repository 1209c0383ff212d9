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
                  say=None) -> dict:
    """The offset where the left and right costs are equal.

    ``left`` and ``right``: a family each, its traced ``s`` and ``cost`` and ``guess(s)``, a
    solution (t, y, nu) of the family near s (its nearest stored member).  Starts from the crossing
    of the two families' costs interpolated in s (the grid cell where J_left - J_right changes
    sign), then a secant iteration on g(s) = J_left(s) - J_right(s) with each cost from solve_bvp
    at s at the maneuver's tolerance (started from ``guess(s)``), until |g| < ``tol`` J_left.
    Returns s, both costs, both solve_bvp results and the number of secant steps; raises
    RuntimeError if the costs do not cross on the families' common range of s.
    """
    say = say or (lambda *_: None)

    def interp(br, s):
        order = np.argsort(br["s"])
        return np.interp(s, np.array(br["s"])[order], np.array(br["cost"])[order])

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

    def solve_side(br, s):
        res = fam.solve_at(s, *br["guess"](s))
        return res, fam.at(s).cost(res)

    def g(s):
        rl, jl = solve_side(left, s)
        rr, jr = solve_side(right, s)
        say(f"  s = {s:.9f}: left {jl:.10g}, right {jr:.10g}")
        return jl - jr, (rl, jl, rr, jr)

    ga, _ = g(s_a)
    gb, out = g(s_b)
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


# -- the Morse index along the traced families ------------------------------

__all__ += ["INDEX_FOLD_DISTANCE", "TRACE_MATCH_RTOL", "FoldIndexError", "stored_positions",
            "index_points", "fold_index_changes", "place_member", "direct_index", "family_indices"]

#: The index of a family is read at one point of it at least this many traced points from the
#: fold(s) that end it (or, on a family the trace stops sooner, at its point farthest from the
#: fold).  At the fold itself the second variation is singular (a zero eigenvalue of the reduced
#: Hessian).  On the stored traces six points lie 0.016 to 0.1 in s from a fold (the two stubs
#: traced past a turn reach 0.03 and 0.003 only).  The distance is a choice, not a label's
#: tolerance: what certifies a reading is the reduced Hessian itself, the same count on both
#: meshes and no eigenvalue within ``EIG_RTOL`` of zero (:func:`family_indices` raises otherwise).
INDEX_FOLD_DISTANCE = 6

#: A solution re-solved at a traced point's s (at the maneuver's tolerance 1e-6, from the last one)
#: is that point's when the costs agree to this.  The traces are at tolerance 1e-4
#: (``TRACE_TOL``), yet a re-solved traced point costs what the trace recorded to 8e-10 to
#: 1.3e-9 relative (measured along the walks of :func:`family_indices` on the stored traces),
#: while the other family of a fold at the same s differs by 0.2 % or more a few points from
#: it: 1e-3 lies far from both.
TRACE_MATCH_RTOL = 1e-3


class FoldIndexError(RuntimeError):
    """The Morse indices of the two families a fold joins do not differ by exactly one."""


def stored_positions(cache) -> dict:
    """Key -> (trace index, s) of the stored solutions the index may be read from that lie on a
    traced point: beside each fold (``fold{k}_0``, ``fold{k}_2``: the points before and after the
    turning point i of fold k), three points before it (``prefold{k}``) and the middle member
    (``middle``: the trace point halfway between the first two folds), as
    :func:`~rollingrobots.ball.obstacle.branches_cache.first_traces_cache` and ``add_near`` store
    them.  A stored s that is not the traced point's raises ``ValueError``."""
    S = np.asarray(cache["trace_s"], float)
    folds = [int(i) for i in cache["fold_index"]]
    out = {}
    for k, i in enumerate(folds):
        for key, j in ((f"fold{k}_0", i - 1), (f"fold{k}_2", i + 1), (f"prefold{k}", i - 3)):
            if f"{key}_t" in cache:
                out[key] = j
    if "middle_t" in cache:
        out["middle"] = (folds[0] + folds[1]) // 2
    for key, j in out.items():
        s_key = float(cache[f"{key}_s"]) if f"{key}_s" in cache else None
        if s_key is not None and abs(s_key - S[j]) > 1e-12:
            raise ValueError(f"stored member {key} has s = {s_key!r}, trace point {j} has s = {S[j]!r}")
    return {key: (j, float(S[j])) for key, j in out.items()}


def _fold_ends(family, folds) -> list[int]:
    return [i for i in (family["index"][0], family["index"][-1]) if i in folds]


def index_points(families, folds, positions: dict, extra: dict | None = None,
                 distance: int = INDEX_FOLD_DISTANCE) -> list[dict]:
    """Where each family's index is read (no solving: the plan).  ``families`` as
    :func:`~rollingrobots.ball.obstacle.results.branch_lists` (each with its trace indices
    ``index``), ``folds`` the folds' trace indices, ``positions`` key -> (trace index, s) of the
    stored members on traced points (:func:`stored_positions`), ``extra`` family number -> (key,
    fractional trace index) of members between traced points to prefer (the switch pair).

    For each family: the member on it farthest from its fold(s), in traced points; when that is
    fewer than ``distance`` (or the family's own farthest point, when it is shorter), the
    ``walk``: the traced points from the member outwards to that distance, each to be re-solved
    from the last (:func:`family_indices`).  ``extra`` members are taken when far enough.

    >>> fams = [{"index": [0, 1, 2, 3, 4, 5, 6, 7, 8]}, {"index": [8, 9, 10, 11]}]
    >>> pts = index_points(fams, [8], {"fold0_0": (7, 0.7), "fold0_2": (9, 0.9)})
    >>> [(p["key"], p["walk"]) for p in pts]
    [('fold0_0', [6, 5, 4, 3, 2]), ('fold0_2', [10, 11])]
    """
    extra = extra or {}
    out = []
    for j, br in enumerate(families):
        idx = list(br["index"])
        ends = _fold_ends(br, folds)

        def dist(p, ends=ends):
            return min((abs(p - f) for f in ends), default=np.inf)

        need = min(distance, max(dist(p) for p in idx))
        on = [(key, p) for key, (p, _) in positions.items() if idx[0] <= p <= idx[-1]]
        if j in extra and dist(extra[j][1]) >= need:
            key, p = extra[j]
            out.append({"family": j, "key": key, "position": float(p), "walk": []})
            continue
        if not on:
            raise LookupError(f"no stored member lies on family {j} (trace points {idx[0]} to {idx[-1]})")
        key, p = max(on, key=lambda kp: dist(kp[1]))
        walk = []
        if dist(p) < need:
            # away from a single fold end; between two, towards the family's middle
            if len(ends) == 1:
                step = 1 if ends[0] == idx[0] else -1
            else:
                step = 1 if p < (idx[0] + idx[-1]) / 2 else -1
            q = p
            while dist(q) < need:
                q += step
                walk.append(q)
        out.append({"family": j, "key": key, "position": float(p), "walk": walk})
    return out


def fold_index_changes(families, folds, indices) -> list[dict]:
    """Each fold (trace index in ``folds``) with the two families it joins (the one ending there,
    the one beginning there, numbers into ``families``) and their indices ``indices[j]``; raises
    :class:`FoldIndexError` unless they differ by exactly one (a simple fold of a one-parameter
    family of extremals: one eigenvalue of the second variation crosses zero there).

    >>> fams = [{"index": [0, 1, 2]}, {"index": [2, 3, 4]}, {"index": [4, 5]}]
    >>> [f["change"] for f in fold_index_changes(fams, [2, 4], [0, 1, 2])]
    [1, 1]
    >>> try:
    ...     fold_index_changes(fams, [2, 4], [0, 1, 3])
    ... except FoldIndexError as exc:
    ...     print(exc)
    fold at trace point 4: index 1 before, 3 after (a fold changes it by one)
    """
    out = []
    for i in folds:
        before = [j for j, br in enumerate(families) if br["index"][-1] == i]
        after = [j for j, br in enumerate(families) if br["index"][0] == i]
        if len(before) != 1 or len(after) != 1:
            raise LookupError(f"fold at trace point {i}: {len(before)} families end and {len(after)} begin there")
        a, b = before[0], after[0]
        change = int(indices[b]) - int(indices[a])
        if abs(change) != 1:
            raise FoldIndexError(f"fold at trace point {i}: index {indices[a]} before, {indices[b]} after "
                                 f"(a fold changes it by one)")
        out.append({"trace_point": int(i), "families": [a, b], "morse_index": [int(indices[a]), int(indices[b])],
                    "change": change})
    return out


def place_member(families, side: str, s: float, cost: float) -> tuple[int, float]:
    """(family number, fractional trace index) of a solution at (s, cost) that passes on ``side``
    and lies between traced points (e.g. the switch pair): the family of that side whose cost,
    interpolated linearly in s between its two traced points around s, agrees to
    ``FAMILY_MATCH_RTOL`` of :mod:`rollingrobots.ball.obstacle.second_order` (2 %: the
    interpolation's error on the traces' spacing against the 10 % between distinct families of one
    side away from the folds; the switch pair's is 0.2 %).  Raises LookupError naming the
    interpolated costs unless exactly one family does.

    >>> fams = [{"side": "left", "index": [0, 1, 2], "s": [0.0, 0.1, 0.2],
    ...          "cost": [1.0, 2.0, 3.0]}]
    >>> place_member(fams, "left", 0.15, 2.5)
    (0, 1.5)
    """
    from rollingrobots.ball.obstacle.second_order import FAMILY_MATCH_RTOL

    found, seen = [], []
    for j, br in enumerate(families):
        ss, cc = np.asarray(br["s"], float), np.asarray(br["cost"], float)
        if br["side"] != side or not (ss.min() <= s <= ss.max()):
            continue
        for k in range(ss.size - 1):
            lo, hi = sorted((ss[k], ss[k + 1]))
            if lo <= s <= hi and hi > lo:
                w = (s - ss[k]) / (ss[k + 1] - ss[k])
                c = cc[k] + w * (cc[k + 1] - cc[k])
                seen.append(f"family {j}: {c:.6g}")
                if abs(c - cost) <= FAMILY_MATCH_RTOL * cost:
                    found.append((j, float(br["index"][k] + w)))
    if len(found) != 1:
        raise LookupError(f"{len(found)} traced {side} families pass (s, cost) = ({s:.6g}, {cost:.6g}) to "
                          f"{FAMILY_MATCH_RTOL:g}; interpolated costs there: {', '.join(seen) or 'none'}")
    return found[0]


def direct_index(man, res, mu: float = 1.0) -> dict:
    """The second-order counts of the extremal ``res`` of ``man`` in the form of
    :func:`rollingrobots.ball.obstacle.second_order.certificate` (``cost``, ``second_order``,
    ``reduced_hessian`` per mesh, ``sigma_min_past_t_min``), with the reduced Hessian's inertia
    from the KKT matrix (:func:`rollingrobots.reduced_hessian.inertia_kkt`: the same counts as
    the certificate's SVD basis, by Sylvester's law; measured equal, (0, 0, 218), on the switch
    pair's 75-interval transcription in 1.4 s of CPU against 15.7 s) of the trapezoidal
    transcription at ``res`` itself sampled on the meshes ``REDUCED_HESSIAN_INTERVALS`` (75, 150)
    (multipliers by least squares; ``kkt_residual`` is the O(h^2) left over), and the
    Jacobi-field focal search beside it.  Unlike the certificate it starts no IPOPT solve,
    which from a saddle would slide to a nearby minimum."""
    from rollingrobots import second_order as so
    from rollingrobots.ball.obstacle import second_order as bso
    from rollingrobots.reduced_hessian import inertia_kkt

    flow, search, _ = bso.jacobi_certificate(man, res, mu=mu)
    index = sum(m for t, m in zip(search.times, search.multiplicities) if t < flow.T * (1.0 - so.END_RTOL))
    past = search.t <= flow.T - search.t_min
    meshes = []
    for N in bso.REDUCED_HESSIAN_INTERVALS:
        # the extremal itself sampled on the mesh, not IPOPT's solution started from it: IPOPT
        # minimises, and from a saddle (index >= 1) it slides to a nearby minimum (measured: on
        # the family through the obstacle its KKT point had index 0 where the Jacobi fields count 1)
        t = np.linspace(man.a, man.b, int(N) + 1)
        Y = res.sol(t)
        d = {"t": t, "x": Y[:bso.NX].T, "u": man.problem(mu).control(Y, man.z_d(t)).T}
        h = bso.transcription_hessian(man, d, mu)
        neg, zero, pos = inertia_kkt(h["H_L"], h["J_g"])
        meshes.append({"intervals": int(N), "negative": neg, "zero": zero, "positive": pos,
                       "kkt_residual": h["kkt_residual"]})
    return {"cost": float(man.cost(res)), "reduced_hessian": meshes,
            "sigma_min_past_t_min": float(np.min(search.sigma_min[past])),
            "second_order": {"morse_index": int(index), "conjugate_times": [float(t + man.a) for t in search.times],
                             "legendre_min_eig": float(np.min(man.gamma))}}


def family_indices(fam: OffsetFamily, cache, families, *, members: dict | None = None, certify=None,
                   say=None) -> dict:
    """The Morse index of every traced family (``families`` as
    :func:`~rollingrobots.ball.obstacle.results.branch_lists`, cut at the folds), read at one
    point of each and propagated along it (the index of a one-parameter family of extremals is
    constant between folds), with the check that it changes by exactly one at each fold
    (:func:`fold_index_changes`, which raises :class:`FoldIndexError` otherwise).

    Where (:func:`index_points`): a ``members`` solution (name -> (side, s, solve_bvp result),
    e.g. the switch pair) when it lies far enough from the folds, else the stored member of the
    family farthest from them, re-solved at the maneuver's tolerance from the cache and carried
    along the traced points (``walk``) to :data:`INDEX_FOLD_DISTANCE` of them, each re-solved
    point's cost checked against the traced one to :data:`TRACE_MATCH_RTOL`.  How: ``certify(man,
    res)`` (default :func:`direct_index`: the reduced Hessian of the direct transcription on two
    meshes, which must count the same negative eigenvalues and no zero one, else RuntimeError;
    beside it the Jacobi-field count, reported with whether it agrees).

    Returns ``families`` ({"name", "s", "cost", "morse_index"}, the arrays aligned with the traced
    points), ``index_points`` (per family: where and what was counted), ``folds`` (the fold check)
    and ``cpu_seconds``.
    """
    say = say or (lambda *_: None)
    certify = certify or direct_index
    t_all = time.process_time()
    S, C = np.asarray(cache["trace_s"], float), np.asarray(cache["trace_cost"], float)
    folds = [int(i) for i in cache["fold_index"]]
    positions = stored_positions(cache)
    extra, given = {}, {}
    for name, (side, s, res) in (members or {}).items():
        res.mu = 1.0
        j, p = place_member(families, side, float(s), fam.at(s).cost(res))
        extra[j] = (name, p)
        given[name] = (float(s), res)
    plan = index_points(families, folds, positions, extra)
    points = []
    for pt in plan:
        t0 = time.process_time()
        key, j = pt["key"], pt["family"]
        walked = []
        if key in given:
            s, res = given[key]
        else:
            s = positions[key][1]
            res = fam.solve_at(s, cache[f"{key}_t"], cache[f"{key}_y"], cache[f"{key}_nu"])
            p = positions[key][0]
            for q in [p] + pt["walk"]:
                if q != p:
                    s = float(S[q])
                    res = fam.solve_at(s, res.x, res.y, res.p)
                res.mu = 1.0
                cost = fam.at(s).cost(res)
                mismatch = abs(cost - C[q]) / C[q]
                walked.append({"trace_point": int(q), "s": s, "cost": cost, "cost_traced": float(C[q]),
                               "mismatch": float(mismatch)})
                if mismatch > TRACE_MATCH_RTOL:
                    raise RuntimeError(f"family {j}: the solution re-solved at trace point {q} (s = {s:.6g}) "
                                       f"costs {cost:.8g}, the traced point {C[q]:.8g} (relative "
                                       f"{mismatch:.2g} > TRACE_MATCH_RTOL = {TRACE_MATCH_RTOL:g}): "
                                       f"another family")
        res.mu = 1.0
        man = fam.at(s)
        cert = certify(man, res)
        rh = cert["reduced_hessian"]
        counts = [int(m["negative"]) for m in rh]
        if len(set(counts)) != 1 or any(m["zero"] for m in rh):
            raise RuntimeError(f"family {j} at s = {s:.6g}: the reduced Hessian's negative eigenvalues "
                               f"{counts} on {[m['intervals'] for m in rh]} intervals, zero ones "
                               f"{[m['zero'] for m in rh]}: no index can be read here")
        so = cert["second_order"]
        points.append({"family": j, "member": key, "s": float(s), "cost": float(cert["cost"]),
                       "trace_position": pt["position"] if not walked else float(walked[-1]["trace_point"]),
                       "walk": walked, "morse_index": counts[0],
                       "reduced_hessian": [{k: m[k] for k in ("intervals", "negative", "zero", "positive",
                                                              "kkt_residual")} for m in rh],
                       "jacobi_index": int(so["morse_index"]), "jacobi_focal_times": so["conjugate_times"],
                       "jacobi_agrees": bool(so["morse_index"] == counts[0]),
                       "jacobi_sigma_min_past_t_min": cert["sigma_min_past_t_min"],
                       "legendre_min_eig": so["legendre_min_eig"],
                       "cpu_seconds": time.process_time() - t0})
        say(f"family {j} ({families[j]['side']}): index {counts[0]} at s = {s:.4f} (reduced Hessian "
            f"{counts}, Jacobi {so['morse_index']}), {points[-1]['cpu_seconds']:.0f} s CPU")
    indices = [pt["morse_index"] for pt in sorted(points, key=lambda p: p["family"])]
    checks = fold_index_changes(families, folds, indices)
    out = [{"name": f"{br['side']} (trace {int(br['trace']) + 1}, points {br['index'][0]}-{br['index'][-1]})",
            "s": list(br["s"]), "cost": list(br["cost"]), "morse_index": [indices[j]] * len(br["s"])}
           for j, br in enumerate(families)]
    return {"families": out, "index_points": points, "folds": checks,
            "cpu_seconds": time.process_time() - t_all}
