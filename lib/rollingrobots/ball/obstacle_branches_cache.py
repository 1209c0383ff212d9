"""The cache of ``pr-obstacle-branches``: the four traces of :mod:`~rollingrobots.ball.obstacle_branches` run one after
another (:func:`trace_all`), assembled with the switch, the members the chapter checks and the
points around each fold (:func:`compute_cache`), and the direct method from a cold guess on one
side (:func:`side_guess`, :func:`cold_side`).

``python -m rollingrobots.ball.obstacle_branches_cache [--store]`` runs it all from the stored
Fig. 3.3 solution and writes ``data/pr_obstacle_branches.npz``.
"""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np

from rollingrobots.ball.ball_maneuver import NX, BallManeuver
from rollingrobots.ball.obstacle_branches import (BRANCH_NAMES, TRACE_KW, TRACE_TOL, OffsetFamily, coarse_start,
                                                  natural_trace, side_of, starting_solution, switch_offset, trace)
from rollingrobots.continuation import BVPSolveError

__all__ = ["side_guess", "cold_side", "trace_all", "compute_cache", "store_cache", "load_cache", "CACHE_FILE",
           "FIGURE_OFFSETS"]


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


def trace_all(fam: OffsetFamily, start, *, say=None, max_steps: int = 200) -> tuple:
    """The four traces, from the solution ``start`` at the reference offset s0 (on the first side):

    1. back: towards the first side's free end (the obstacle moving away from the path);
    2. forward: the other way, through the first side's fold onto the family through the obstacle,
       stopped three points after the second turning point of s;
    3. the other side from its free end (solve_bvp there from the first side's free-end solution)
       by arclength, stopped ten points after its first turning point;
    4. the other side where the switch is expected: Fig. 3.3's pipeline from nothing with the
       obstacle at s = 0.05 on the first side's side of the line (the height continuation pushes
       the plain tracking path to the other side), then :func:`~rollingrobots.ball.obstacle_branches.natural_trace` to s = -0.1.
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
    """``python -m rollingrobots.ball.obstacle_branches_cache [--store]``: trace the families from the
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
