"""The Fig. 3.3 maneuver with the obstacle moved: which side the path takes, and where a side ends.

The obstacle of Fig. 3.3 (Putkaradze & Rogers Sec. 3.2, the sigmoid (3.46) or the cutoff (3.47))
can be passed on either side of the straight path z_a -> z_b: two local optima of the TPBVP
(3.65).  ``pr-fig3.3 --set obstacle_x=... obstacle_y=... side=left|right`` asks for one of them:

1. the *reference* solution of the side: for ``left``, the stored Fig. 3.3 solution (the book's
   obstacle centre (0.55, 0.4) lies right of the straight path seen from z_a, so the path passes
   it on the left); for ``right``, the solution with the centre mirrored across the straight
   path, (0.4, 0.55), which pushes the path to the other side: reached from the stored solution
   by :func:`mirrored_reference` (continuation in the obstacle height down to 0, no obstacle, then
   in the radius at the mirrored centre), or, with ``from_scratch``/another robot, by the pipeline
   from nothing (direct method, continuation in the height,
   :meth:`~rollingrobots.ball.ball_maneuver.BallManeuver.solve`) at the mirrored centre;
2. natural-parameter continuation (:func:`rollingrobots.continuation.natural_parameter`,
   ``solve_bvp`` as corrector) from the reference obstacle to the requested one, moving its
   centre, radius and height together along a straight segment (tau = 0 -> 1).

Where that side's solution ends (a fold of the family in the obstacle's position), the
continuation stalls and the point fails with :class:`SideLost`, naming the last obstacle
reached.  So a sweep of one side over a grid marks, by its failed points, the region where
that side's solution could not be followed; the boundary of that region estimates the fold
curve on the grid's resolution (a stall can also be the continuation's own limit: the
error says so).

>>> import numpy as np
>>> np.round(mirror((0.55, 0.4), (0.0, 0.0), (1.0, 1.0)), 12).tolist()
[0.4, 0.55]
>>> side_of_point((0.55, 0.4), (0.0, 0.0), (1.0, 1.0))
'right'
"""

from __future__ import annotations

import dataclasses
import time
from functools import lru_cache

import numpy as np

__all__ = ["SIDES", "POSITION_ATTEMPTS", "SideLost", "lattice_path", "mirror", "side_of_point", "side_taken",
           "solve_side", "mirrored_reference"]

SIDES = ("left", "right")

#: :func:`side_of_point` labels a point "on the line" when its signed distance from the line is
#: below this (in the maneuver's length unit, the radius).  Its size: the distance is one cross
#: product of a unit vector with a difference of coordinates of order 1, exact to a few eps
#: (~1e-16; the grid centres on the diagonal of the sweeps give 0 or ~1e-17), while the grid's
#: nearest centres off the line are 0.035 away.  1e-12 lies far between the two.
ON_LINE_ATOL = 1e-12


class SideLost(RuntimeError):
    """The side's solution could not be continued to the requested obstacle (a fold, or the
    continuation's step limit): carries the last obstacle parameter tau reached."""


def _unit(z_a, z_b) -> np.ndarray:
    d = np.subtract(z_b, z_a).astype(float)
    return d / np.linalg.norm(d)


def mirror(center, z_a, z_b) -> np.ndarray:
    """``center`` reflected across the straight line through ``z_a`` and ``z_b``."""
    d = _unit(z_a, z_b)
    w = np.subtract(center, z_a).astype(float)
    return np.asarray(z_a, float) + 2 * (w @ d) * d - w


def side_of_point(point, z_a, z_b) -> str:
    """``left`` or ``right`` of the directed line z_a -> z_b (``on the line`` when within
    :data:`ON_LINE_ATOL` of it, read at call time)."""
    d = _unit(z_a, z_b)
    w = np.subtract(point, z_a)
    cross = d[0] * w[1] - d[1] * w[0]
    return "on the line" if abs(cross) < ON_LINE_ATOL else ("left" if cross > 0 else "right")


def side_taken(man, res, n: int = 2001) -> str:
    """The side on which the GC path passes the (first) obstacle: at the closest approach, the GC
    is on that side of the line through the obstacle centre parallel to z_a -> z_b."""
    tt = np.linspace(man.a, man.b, n)
    z = res.sol(tt)[13:15].T
    ob = man.obstacles[0]
    k = int(np.argmin(np.linalg.norm(z - ob.center, axis=1)))
    d = _unit(man.z_a, man.z_b)
    w = z[k] - np.asarray(ob.center)
    return "left" if d[0] * w[1] - d[1] * w[0] > 0 else "right"


def _with_obstacle(man, center, radius, height):
    ob = dataclasses.replace(man.obstacles[0], center=tuple(float(c) for c in center), radius=float(radius),
                             height=float(height))
    return dataclasses.replace(man, obstacles=(ob, *man.obstacles[1:]))


@lru_cache(maxsize=4)
def _from_nothing(ref) -> dict:
    """The pipeline from nothing for the maneuver ``ref`` (kept per process: a sweep's worker
    computes a side's reference once; the result does not depend on the caching)."""
    return ref.solve(warm=None)


_RIGHT_CACHE: dict = {}


def mirrored_reference(man, warm: dict, *, r0: float = 0.02, guess_nodes: int = 300,
                       max_nodes: int = 6000) -> dict:
    """The solution with ``man``'s obstacle mirrored across the straight path, from the solution
    ``warm`` (``t``, ``y``, ``nu``, at :data:`STORED_TOL`) with ``man``'s obstacle, at
    ``man.bvp_tol``:

    1. the mesh thinned for that tolerance as :func:`solve_side` does, and natural-parameter
       continuation in the obstacle height mu from 1 down to 0 (at mu = 0 the obstacle is gone:
       the plain tracking solution, that of every obstacle position);
    2. at the mirrored centre and full height, natural-parameter continuation in the obstacle's
       radius from ``r0`` up to its own (tau = 0 -> 1), each guess thinned to about
       ``guess_nodes`` nodes (solve_bvp refines a mesh but never coarsens it: without the thinning
       the mesh doubles at every hard step until ``max_nodes`` stops the continuation).

    The radius, not the height: at the book's mirrored centre (0.4, 0.55) the plain tracking path
    runs 0.085 inside the obstacle, on its flat top, where a growing height hardly pushes it (the
    natural continuation in the height, down and up again, stalls at mu = 0.12); a
    growing obstacle at full height pushes it out from the start.  By the maneuver's near-mirror
    symmetry the solution passes the obstacle on the other side.  Returns ``result`` (solve_bvp at
    the full radius from the last guess thinned the same way), ``path`` (the radius leg's steps,
    ``mu`` = tau), ``path_down``, ``plain`` (the plain tracking solution (t, y, nu) at mu = 0),
    ``solve_seconds`` and ``maneuver`` (``man`` with the mirrored obstacle)."""
    from rollingrobots.continuation import BVPSolveError, natural_parameter

    t0 = time.perf_counter()
    ob = man.obstacles[0]
    center = mirror(ob.center, man.z_a, man.z_b)
    ref = _with_obstacle(man, center, ob.radius, ob.height)
    k = max(1, int(round((man.bvp_tol / STORED_TOL) ** 0.25)))
    t, y = _thin(np.asarray(warm["t"]), np.asarray(warm["y"]), k)
    down, path_down = natural_parameter(man.corrector, (t, y, warm["nu"]), 1.0, 0.0, step=0.1, min_step=1e-3)

    def thinned(guess):
        tg, yg, pg = guess
        tt, yy = _thin(tg, yg, max(1, tg.size // guess_nodes))
        return tt, yy, pg

    def corrector(tau, guess):
        m = _with_obstacle(man, center, r0 + tau * (ob.radius - r0), ob.height)
        try:
            res = m.indirect(1.0, *thinned(guess), max_nodes=max_nodes)
        except BVPSolveError:
            return guess, {"success": False, "cost": float("nan"), "residual": float("inf"), "nodes": 0}
        return (res.x, res.y, res.p), {"success": True, "cost": m.cost(res),
                                       "residual": float(np.max(res.rms_residuals)), "nodes": res.x.size}

    last, path = natural_parameter(corrector, down, 0.0, 1.0, step=0.1, min_step=1e-3)
    return {"result": ref.indirect(1.0, *thinned(last), max_nodes=max_nodes), "path": path,
            "path_down": path_down, "plain": down, "solve_seconds": time.perf_counter() - t0, "maneuver": ref}


def _mirrored_cached(man, warm: dict) -> dict:
    """:func:`mirrored_reference` of ``man`` from ``warm`` (the stored solution, thinned), kept per
    process like :func:`_from_nothing`: a sweep's worker computes the right side's reference once."""
    key = (man, warm["t"].size, float(warm["y"][0, 1]), float(warm["y"][-1, -1]))
    if key not in _RIGHT_CACHE:
        _RIGHT_CACHE[key] = mirrored_reference(man, warm)
    return _RIGHT_CACHE[key]


def _thin(t, y, k: int):
    keep = np.unique(np.r_[np.arange(0, t.size, k), t.size - 1])
    return t[keep], y[:, keep]


#: the tolerance the stored solution was computed at (ball_maneuver, data/pr_ball_obstacles.json)
STORED_TOL = 1e-6


#: the budget of the continuation in the obstacle's position: corrector attempts (solve_bvp calls,
#: accepted or not) after the reference.  A point near the reference needs 0-2; one beyond its side's
#: fold would otherwise halve its step down to ``min_step`` at 5-8 s of CPU an attempt (profiled on
#: the 9 x 9 sweep's corner (0.3, 0.7)): a count, not a clock, so that a point's result is
#: the same on any machine and under any load.
POSITION_ATTEMPTS = 4

#: each guess of the continuation in the obstacle's position is thinned to about this many nodes
#: before solve_bvp (which refines a mesh but never coarsens it)
GUESS_NODES = 300


def lattice_path(start, goal, h: float, first_axis: int = 0) -> list:
    """The waypoints of the continuation in the obstacle from ``start`` to ``goal`` (4-vectors:
    centre v_1, v_2, radius, height), the goal last.

    ``h`` = 0: the goal alone (the straight segment).  ``h`` > 0: the centre's first coordinate
    moves first (``first_axis`` 0; 1: the second first), in equal steps of at most ``h``, then the
    other, then radius and height together in one segment.  Waypoints are rounded to 1e-9, so
    that on a grid of spacing ``h`` through ``start`` every waypoint is a grid node and two
    targets' paths share their nodes (each node has one predecessor: the paths form a tree rooted
    at ``start``).

    >>> path = lattice_path([0.55, 0.4, 0.2, 20], [0.45, 0.5, 0.2, 20], 0.05)
    >>> [w[:2].tolist() for w in path]
    [[0.5, 0.4], [0.45, 0.4], [0.45, 0.45], [0.45, 0.5]]
    >>> path = lattice_path([0.55, 0.4, 0.2, 20], [0.45, 0.5, 0.2, 20], 0.05, first_axis=1)
    >>> [w[:2].tolist() for w in path]
    [[0.55, 0.45], [0.55, 0.5], [0.5, 0.5], [0.45, 0.5]]
    """
    if first_axis not in (0, 1):
        raise ValueError(f"first_axis = {first_axis!r} is out of range (valid range: 0 or 1)")
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    if h == 0:
        return [goal]
    if not h > 0:
        raise ValueError(f"path_step = {h!r} is out of range (valid range: path_step >= 0)")
    out, cur = [], start.copy()
    for axis in (first_axis, 1 - first_axis):
        d = goal[axis] - cur[axis]
        n = int(np.ceil(abs(d) / h - 1e-9))
        base = cur.copy()
        for k in range(1, n + 1):
            cur = base.copy()
            cur[axis] = base[axis] + d * k / n
            out.append(np.round(cur, 9))
        cur = out[-1].copy() if n else cur
    if not np.array_equal(np.round(cur[2:], 9), np.round(goal[2:], 9)):
        out.append(np.round(goal, 9))
    return out or [np.round(goal, 9)]


#: solutions at the lattice nodes already reached in this process, per maneuver and side (a sweep's
#: worker solves each node once for all the targets whose paths pass it; a node's solution does not
#: depend on which target asked first: its path from the reference is unique)
_NODES: dict = {}


def solve_side(man, side: str, target: dict, *, warm: dict | None, step: float = 1.0,
               min_step: float = 1.0 / 32, max_nodes: int = 5000,
               max_attempts: int | None = POSITION_ATTEMPTS, path_step: float = 0.0,
               guess_nodes: int | None = GUESS_NODES) -> dict:
    """The solution of ``side`` at the obstacle ``target`` (``center``, ``radius``, ``height``).

    ``man`` is the maneuver with the book's obstacle; ``warm`` the stored solution for it (the
    left side's reference; the right side's is :func:`mirrored_reference` from it, once per
    process; ``None`` runs the pipeline from nothing).  A looser ``man.bvp_tol`` than the
    stored 1e-6 thins the reference's mesh first (collocation error ~ h^4: every k-th node,
    k = (tol / 1e-6)^(1/4)), so a sweep at tolerance 1e-4 solves on a third of the nodes.  The
    obstacle moves from the reference to the target through the waypoints of
    :func:`~rollingrobots.ball.obstacle.sides.lattice_path` (``path_step`` 0: in one straight segment); on each segment the
    continuation tries its end at once (``step`` 1 of the segment), halving the step after a
    failure, for at most ``max_attempts`` attempts (:data:`~rollingrobots.ball.obstacle.sides.POSITION_ATTEMPTS`), each from
    the last solution thinned to about ``guess_nodes`` nodes (:data:`GUESS_NODES`).  The solution
    at the target is a last ``solve_bvp`` from the last waypoint's.  Returns ``solve``'s dict
    (``result`` at the target, ``path`` of the continuation in the obstacle height,
    ``solve_seconds``) plus ``maneuver`` (``man`` with the target obstacle), ``reference_center``
    and ``position_path`` (the continuation's attempts, every segment's).  Raises
    :class:`SideLost` if a segment stalls or spends its budget.
    """
    from rollingrobots.continuation import BVPSolveError, ContinuationError, natural_parameter

    if side not in SIDES:
        raise ValueError(f"side = {side!r} is out of range (valid range: side = left or right)")
    ob = man.obstacles[0]
    ref_center = np.asarray(ob.center, float) if side == "left" else mirror(ob.center, man.z_a, man.z_b)
    ref = _with_obstacle(man, ref_center, ob.radius, ob.height)
    k = max(1, int(round((man.bvp_tol / STORED_TOL) ** 0.25)))
    if warm is None:
        out = dict(_from_nothing(ref))
    elif side == "right":      # mirrored_reference thins the stored mesh itself
        out = dict(_mirrored_cached(man, warm))
    else:
        t, y = _thin(warm["t"], warm["y"], k)
        warm = {**warm, "t": t, "y": y}
        out = ref.solve(warm=warm)
    start = np.r_[ref_center, ob.radius, ob.height]
    goal = np.r_[target["center"], target["radius"], target["height"]]
    at = _with_obstacle(man, goal[:2], goal[2], goal[3])
    position_path = []
    t0 = time.perf_counter()

    def segment(a, b, guess):
        def corrector(tau, g):
            v = a + tau * (b - a)
            m = _with_obstacle(man, v[:2], v[2], v[3])
            tg, yg, pg = g
            if guess_nodes:
                tg, yg = _thin(tg, yg, max(1, tg.size // guess_nodes))
            try:
                res = m.indirect(1.0, tg, yg, pg, max_nodes=max_nodes)
            except BVPSolveError:
                return g, {"success": False, "cost": float("nan"), "residual": float("inf"), "nodes": 0}
            return (res.x, res.y, res.p), {"success": True, "cost": m.cost(res),
                                           "residual": float(np.max(res.rms_residuals)), "nodes": res.x.size}

        try:
            sol, path = natural_parameter(corrector, guess, 0.0, 1.0, step=step, min_step=min_step,
                                          max_attempts=max_attempts)
        except ContinuationError as exc:
            v = a + exc.last_mu * (b - a)
            why = (f"its budget of {max_attempts} corrector attempts was spent" if "budget" in str(exc)
                   else f"its step fell below {min_step:g} of the segment")
            seg = "" if path_step == 0 else (f"the segment from ({a[0]:.4g}, {a[1]:.4g}) to ({b[0]:.4g}, "
                                             f"{b[1]:.4g}) of the lattice path of step {path_step:g}: ")
            return None, (f"{seg}it stalled at tau = {exc.last_mu:.4g}, centre ({v[0]:.4g}, {v[1]:.4g}), "
                          f"radius {v[2]:.4g}, height {v[3]:.4g}; {why}")
        return (sol, [r.as_dict() for r in path]), None

    if not np.array_equal(start, goal):
        res = out["result"]
        key0 = (man, side, warm is not None, step, min_step, max_nodes, max_attempts, guess_nodes)

        def walk(route):
            sol, prev, records_all = (res.x, res.y, res.p), start, []
            for w in route:
                key = (*key0, tuple(prev.tolist()), tuple(w.tolist()))
                found = _NODES.get(key) if path_step else None
                if found is None:
                    found = segment(prev, w, sol)
                    if path_step:
                        _NODES[key] = found
                done, lost = found
                if lost is not None:
                    return None, lost
                sol, records = done
                records_all += records
                prev = w
            return (sol, records_all), None

        routes = [lattice_path(start, goal, path_step)]
        if path_step:     # the other lattice route, v_2 first, only where the first is lost
            other = lattice_path(start, goal, path_step, first_axis=1)
            if len(other) != len(routes[0]) or any(not np.array_equal(a, b) for a, b in zip(other, routes[0])):
                routes.append(other)
        losts = []
        for route in routes:
            walked, lost = walk(route)
            if walked is not None:
                break
            losts.append(lost)
        if walked is None:
            via = "" if len(losts) == 1 else f"; along v_2 first: {losts[1]}"
            raise SideLost(f"the {side}-side solution could not be continued from the obstacle at "
                           f"({start[0]:.4g}, {start[1]:.4g}) to ({goal[0]:.4g}, {goal[1]:.4g}): {losts[0]}{via}: the "
                           f"side's solution ends between there and the segment's end (a fold), or needs "
                           f"more steps than the budget")
        (tf, yf, nuf), position_path = walked
        out = {**out, "result": at.indirect(1.0, tf, yf, nuf, max_nodes=max_nodes)}
    out["solve_seconds"] = out["solve_seconds"] + time.perf_counter() - t0   # the reference, then the continuation
    return {**out, "maneuver": at, "reference_center": ref_center.tolist(), "position_path": position_path}
