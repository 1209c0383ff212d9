"""The cache of ``pr-obstacle-branches``: the traces of :mod:`~rollingrobots.ball.obstacle.branches`
run one after another -- the first side through its folds and the other side from its free end
(:func:`trace_all`, assembled by :func:`first_traces_cache`), then the other side near the
straight path from the mirrored reference (:func:`trace_near`, appended with the switch by
:func:`add_near`) -- with the members the chapter checks and the points around each fold
(:func:`compute_cache` does both).  The direct method from a cold start on one side is
:mod:`~rollingrobots.ball.obstacle.cold_start`.

``python -m rollingrobots.ball.obstacle.branches_cache [--near-only] [--store]`` runs it from the
stored Fig. 3.3 solution and writes ``data/pr_obstacle_branches.npz``.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from rollingrobots.ball.ball_maneuver import BallManeuver
from rollingrobots.ball.obstacle.branches import (BRANCH_NAMES, TRACE_KW, TRACE_TOL, OffsetFamily, Trace,
                                                  coarse_start, side_of, starting_solution, switch_offset, trace)
from rollingrobots.continuation import BVPSolveError

__all__ = ["trace_all", "trace_near", "near_reference", "NEAR_KW", "joined", "compute_cache", "first_traces_cache",
           "add_near", "strip_near", "store_cache", "load_cache", "CACHE_FILE", "FIGURE_OFFSETS"]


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
    """The first three traces, from the solution ``start`` at the reference offset s0 (on the first side):

    1. back: towards the first side's free end (the obstacle moving away from the path);
    2. forward: the other way, through the first side's fold onto the family through the obstacle,
       stopped three points after the second turning point of s;
    3. the other side from its free end (solve_bvp there from the first side's free-end solution)
       by arclength, stopped ten points after its first turning point.

    The fourth, the other side near the straight path, is :func:`trace_near`.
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
    return back, fwd, third


def near_reference(fam: OffsetFamily, start, warm: dict | None = None) -> dict:
    """The reference of trace 4: the solution with the obstacle at the mirrored centre, offset -s0
    (the mirror image of the first side's situation), at ``TRACE_TOL`` by
    :func:`~rollingrobots.ball.obstacle.sides.mirrored_reference` (the height continuation down to
    no obstacle, then a continuation in the radius at the mirrored centre, which pushes the path to
    the other side) from ``warm`` (the stored Fig. 3.3 solution) or, without it, from ``start``
    (the first side's solution at s0).  Adds ``s``, the reference's offset."""
    from rollingrobots.ball.obstacle.sides import mirrored_reference

    warm = warm if warm is not None else {"t": start.x, "y": start.y, "nu": start.p}
    ref = mirrored_reference(replace(fam.man, bvp_tol=TRACE_TOL), warm)
    return {**ref, "s": fam.offset_of(ref["maneuver"].obstacles[0].center)}


#: trace 4's settings: each direction stops three points after its first turning point of s
NEAR_KW = dict(TRACE_KW, stop_turns=1, after_turn=3)


def near_free_end(fam: OffsetFamily, start) -> float:
    """The first side's free end (the end trace 4 goes ``into``): -0.4 when the first side is left."""
    s0 = fam.offset_of(fam.obstacle.center)
    return -(1.0 if side_of(fam, s0, start)[0] > 0 else -1.0) * fam.s_untouched


def trace_near(fam: OffsetFamily, start, *, warm: dict | None = None, say=None, max_steps: int = 120) -> tuple:
    """Trace 4: the other side's family near the straight path, from :func:`near_reference` by
    pseudo-arclength continuation in s (``NEAR_KW``) ``into`` the other side's way (towards the
    first side's free end :func:`near_free_end`, through s = 0) and ``away`` (towards the other
    side's free end), each stopped three points after its first turning point of s, or at the
    free end.  Returns (the reference's dict, ``into``, ``away``)."""
    say = say or (lambda *_: None)
    free = near_free_end(fam, start)
    say("trace 4: the reference at the mirrored centre (height down, radius up)")
    ref = near_reference(fam, start, warm)
    res, s_ref = ref["result"], ref["s"]
    kw = dict(NEAR_KW, max_steps=max_steps, say=say)
    say(f"  from s = {s_ref:.4g} towards s = {free:.4g}")
    into = trace(fam, res.x, res.y, res.p, s_ref, free, desc="near family, into", **kw)
    say(f"  from s = {s_ref:.4g} towards s = {-free:.4g}")
    away = trace(fam, res.x, res.y, res.p, s_ref, -free, desc="near family, away", **kw)
    return ref, into, away


def joined(back: Trace, fwd: Trace) -> Trace:
    """Two traces from one point, as one: ``back`` reversed without its first point (``fwd`` has
    it), then ``fwd``; the arclength negative along ``back``, its turning points re-indexed."""
    n = len(back.s) - 1
    order = list(range(n, 0, -1))

    def cat(name):
        return [getattr(back, name)[i] for i in order] + list(getattr(fwd, name))

    back_folds = sorted(range(len(back.folds)), key=lambda k: -back.folds[k])
    return Trace(s=cat("s"), cost=cat("cost"), arclength=[-back.arclength[i] for i in order] + list(fwd.arclength),
                 lateral=cat("lateral"), min_clearance=cat("min_clearance"), residual=cat("residual"),
                 nodes=cat("nodes"), solutions=cat("solutions"),
                 folds=[n - back.folds[k] for k in back_folds] + [f + n for f in fwd.folds],
                 fold_parabola=[back.fold_parabola[k] for k in back_folds] + list(fwd.fold_parabola),
                 seconds=back.seconds + fwd.seconds, results=cat("results"))


_POINT_ARRAYS = ("trace_s", "trace_cost", "trace_arclength", "trace_lateral", "trace_min_clearance",
                 "trace_residual", "trace_nodes", "trace_branch", "trace_id", "trace_max_abs_H_u",
                 "trace_min_normal_force")


def _point_arrays(fam: OffsetFamily, tr: Trace, tid: int) -> dict:
    """The per-point arrays of one trace: s, cost, ..., the side code (where it passes: through
    the obstacle, a negative clearance, else by its side) and :func:`quick_checks`."""
    lat, clr = np.array(tr.lateral), np.array(tr.min_clearance)
    code = np.where(clr < 0, BRANCH_NAMES.index("middle"), np.where(lat > 0, BRANCH_NAMES.index("left"),
                                                                     BRANCH_NAMES.index("right")))
    qc = [quick_checks(fam, s, r) for s, r in zip(tr.s, tr.results)]
    return {"trace_s": np.array(tr.s), "trace_cost": np.array(tr.cost), "trace_arclength": np.array(tr.arclength),
            "trace_lateral": lat, "trace_min_clearance": clr, "trace_residual": np.array(tr.residual),
            "trace_nodes": np.array(tr.nodes), "trace_branch": code, "trace_id": np.full(len(tr.s), tid),
            "trace_max_abs_H_u": np.array([q["max_abs_H_u"] for q in qc]),
            "trace_min_normal_force": np.array([q["min_normal_force"] for q in qc])}


def _fold_arrays(k: int, tr: Trace, i: int) -> dict:
    """The solutions around a trace's turning point i (fold k of the cache): three points before,
    and the points before, at and after it (empty when the trace does not reach that far)."""
    if i < 3 or i + 1 >= len(tr.s):
        return {}
    x, y, p = _subsample(tr.results[i - 3])
    out = {f"prefold{k}_t": x, f"prefold{k}_y": y, f"prefold{k}_nu": p, f"prefold{k}_s": np.array(tr.s[i - 3])}
    for j, d in enumerate((-1, 0, 1)):
        x, y, p = _subsample(tr.results[i + d])
        out.update({f"fold{k}_{j}_t": x, f"fold{k}_{j}_y": y, f"fold{k}_{j}_nu": p})
    return out


def _solve_offsets(fam: OffsetFamily, arrays: dict, families: dict, S, solutions, only_missing: bool) -> list:
    """The figure's offsets: for each family (``families``: side -> indices into S, solutions)
    that reaches within 0.03 of an offset, solve_bvp there from its nearest point; returns the keys
    written (with ``only_missing``, a side already stored at an offset is kept)."""
    written = []
    for k, s in enumerate(FIGURE_OFFSETS):
        for side, idx in families.items():
            near = [i for i in idx if abs(S[i] - s) < 0.03]
            if not near or (only_missing and f"offset{k}_{side}_t" in arrays):
                continue
            j = min(near, key=lambda i: abs(S[i] - s))
            try:
                res = fam.solve_at(s, *solutions[j])
            except BVPSolveError:
                continue
            x, y, p = _subsample(res)
            arrays.update({f"offset{k}_{side}_t": x, f"offset{k}_{side}_y": y, f"offset{k}_{side}_nu": p})
            written += [f"offset{k}_{side}_{v}" for v in ("t", "y", "nu")]
    return written


def compute_cache(fam: OffsetFamily, start, *, warm: dict | None = None, say=None, traces: tuple | None = None,
                  near: tuple | None = None) -> dict:
    """Everything the reproduction re-solves from: :func:`first_traces_cache` (the traces of
    :func:`trace_all`, or ``traces`` given), then :func:`add_near` (the other side near the
    straight path, :func:`trace_near` or ``near`` given, and the switch)."""
    arrays = first_traces_cache(fam, start, say=say, traces=traces)
    return add_near(fam, arrays, start, warm=warm, say=say, near=near)


def first_traces_cache(fam: OffsetFamily, start, *, say=None, traces: tuple | None = None) -> dict:
    """The first three traces (:func:`trace_all`, or ``traces`` given), one member of the family
    through the obstacle, the points around each fold and the figure's offsets on each family, the
    solutions re-solved at the maneuver's tolerance.

    The traced points are stored in one list: trace 0 (the back trace reversed, then the forward
    one, meeting at s0, :func:`joined`) and trace 1 (the other side's from its free end), told apart
    by ``trace_id``.
    """
    say = say or (lambda *_: None)
    t0 = time.perf_counter()
    back, fwd, third = traces if traces is not None else trace_all(fam, start, say=say)
    s0 = fam.offset_of(fam.obstacle.center)
    first = "left" if side_of(fam, s0, start)[0] > 0 else "right"
    other = {"left": "right", "right": "left"}[first]
    trs = [joined(back, fwd), third]
    say(f"checks of {sum(len(tr.s) for tr in trs)} traced points")
    parts = [_point_arrays(fam, tr, k) for k, tr in enumerate(trs)]
    arrays = {name: np.concatenate([p[name] for p in parts]) for name in _POINT_ARRAYS}
    offset = np.cumsum([0] + [len(tr.s) for tr in trs])
    folds = [int(f + offset[k]) for k, tr in enumerate(trs) for f in tr.folds]
    S = arrays["trace_s"].tolist()
    solutions = [x for tr in trs for x in tr.solutions]
    code = arrays["trace_branch"]
    arrays.update({"fold_index": np.array(folds, int),
                   "fold_parabola_continuation": np.array([v for tr in trs for v in tr.fold_parabola]),
                   "trace_tol": np.array(TRACE_TOL), "s0": np.array(s0), "first_side": np.array(first),
                   "start_index": np.array(len(back.s) - 1),
                   "trace_seconds": np.array([back.seconds, fwd.seconds, third.seconds])})
    k = 0
    for tr in trs:
        for i in tr.folds:
            arrays.update(_fold_arrays(k, tr, i))
            k += 1
    # one member of the family through the obstacle between the first two folds (its middle point)
    j = (folds[0] + folds[1]) // 2
    res = fam.solve_at(S[j], *solutions[j])
    x, y, p = _subsample(res)
    arrays.update({"middle_s": np.array(S[j]), "middle_t": x, "middle_y": y, "middle_nu": p})
    arrays["figure_offsets"] = np.array(FIGURE_OFFSETS)
    # the figure's offsets: the first side up to its fold, the family through the obstacle between
    # the first two folds, the other side from its free end up to its first fold
    f0 = folds[0]
    hi = int(offset[1]) + (third.folds[0] if third.folds else len(third.s) - 1)
    other_idx = [i for i in range(int(offset[1]), hi + 1) if code[i] == BRANCH_NAMES.index(other)]
    fams = {first: list(range(0, f0 + 1)), "middle": list(range(f0, folds[1] + 1)), other: other_idx}
    _solve_offsets(fam, arrays, fams, S, solutions, only_missing=False)
    arrays["seconds"] = np.array(time.perf_counter() - t0 + np.nansum(arrays["trace_seconds"]))
    return arrays


def strip_near(arrays: dict) -> dict:
    """The cache without what :func:`add_near` added (as before it)."""
    if "near_first_index" not in arrays:
        return dict(arrays)
    n, nf = int(arrays["near_first_index"]), int(arrays["near_first_fold"])
    out = {k: v for k, v in arrays.items() if k not in set(arrays["near_keys"].tolist()) | {"near_keys"}}
    out.update({name: arrays[name][:n] for name in _POINT_ARRAYS})
    out.update({"fold_index": arrays["fold_index"][:nf],
                "fold_parabola_continuation": arrays["fold_parabola_continuation"][:nf],
                "trace_seconds": arrays["trace_seconds"][:-1],
                "seconds": np.array(float(arrays["seconds"]) - float(arrays["near_seconds"])),
                "switch_s": np.array(np.nan)})
    return out


def add_near(fam: OffsetFamily, arrays: dict, start, *, warm: dict | None = None, say=None,
             near: tuple | None = None) -> dict:
    """The cache ``arrays`` (of :func:`first_traces_cache`; a previous :func:`add_near` is first
    undone, :func:`strip_near`) with trace 4 (:func:`trace_near`, or ``near`` given as its
    result), the other side's family near the straight path, appended as ``trace_id`` 2 (``into``
    reversed, then ``away``, :func:`joined`), its folds, the figure's offsets it adds, and the
    switch (:func:`~rollingrobots.ball.obstacle.branches.switch_offset`) between the first side up
    to its fold and this family between its folds.  ``start`` is the first side's solution at s0,
    ``warm`` the stored one (:func:`near_reference`).
    """
    say = say or (lambda *_: None)
    t0 = time.perf_counter()
    arrays = strip_near(arrays)
    before = set(arrays)
    ref, into, away = near if near is not None else trace_near(fam, start, warm=warm, say=say)
    tr = joined(into, away)
    n = int(arrays["trace_s"].size)
    nf = int(arrays["fold_index"].size)
    say(f"checks of {len(tr.s)} traced points")
    part = _point_arrays(fam, tr, int(arrays["trace_id"].max()) + 1)
    arrays.update({name: np.concatenate([arrays[name], part[name]]) for name in _POINT_ARRAYS})
    first = str(arrays["first_side"])
    other = {"left": "right", "right": "left"}[first]
    i_ref = len(into.s) - 1
    arrays.update({"fold_index": np.r_[arrays["fold_index"], [n + f for f in tr.folds]].astype(int),
                   "fold_parabola_continuation": np.r_[arrays["fold_parabola_continuation"], tr.fold_parabola],
                   "trace_seconds": np.r_[arrays["trace_seconds"], tr.seconds],
                   "near_start_index": np.array(n + i_ref), "near_reference_s": np.array(tr.s[i_ref]),
                   "near_reference_seconds": np.array(ref["solve_seconds"]),
                   "near_reference_radius_tau": np.array([r.mu for r in ref["path"] if r.accepted]),
                   "near_reference_radius_cost": np.array([r.cost for r in ref["path"] if r.accepted])})
    for k, i in enumerate(tr.folds):
        arrays.update(_fold_arrays(nf + k, tr, i))
    # the near family: the other side's points between the turning points around the reference
    lo = max([f for f in tr.folds if f <= i_ref], default=0)
    hi = min([f for f in tr.folds if f >= i_ref], default=len(tr.s) - 1)
    code = part["trace_branch"]
    idx = [i for i in range(lo, hi + 1) if code[i] == BRANCH_NAMES.index(other)]
    _solve_offsets(fam, arrays, {other: idx}, tr.s, tr.solutions, only_missing=True)
    # the switch: the first side up to its fold (guesses: its stored members), the near family
    f0 = int(arrays["fold_index"][0])
    firsts = [(float(arrays["s0"]), (start.x, start.y, start.p))]
    firsts += [(float(s), tuple(arrays[f"offset{k}_{first}_{v}"] for v in ("t", "y", "nu")))
               for k, s in enumerate(arrays["figure_offsets"]) if f"offset{k}_{first}_t" in arrays]

    def nearest(members):
        return lambda s: min(members, key=lambda m: abs(m[0] - s))[1]

    sides = {first: {"s": arrays["trace_s"][:f0 + 1], "cost": arrays["trace_cost"][:f0 + 1],
                     "guess": nearest(firsts)},
             other: {"s": [tr.s[i] for i in idx], "cost": [tr.cost[i] for i in idx],
                     "guess": nearest([(tr.s[i], tr.solutions[i]) for i in idx])}}
    say("the switch: where the left and right costs are equal")
    try:
        sw = switch_offset(fam, sides["left"], sides["right"], say=say)
    except RuntimeError as exc:               # the traced families' costs do not cross
        say(f"  no switch on the traced families: {exc}")
        arrays["switch_s"] = np.array(np.nan)
    else:
        arrays["switch_s"] = np.array(sw["s"])
        arrays["switch_iterations"] = np.array(sw["iterations"])
        for side in ("left", "right"):
            x, y, p = _subsample(sw[side])
            arrays.update({f"switch_{side}_t": x, f"switch_{side}_y": y, f"switch_{side}_nu": p})
    # the plain tracking path (no obstacle, mu = 0: the height continuation's end): where it passes p0
    plain = fam.man.indirect(0.0, *ref["plain"], tol=TRACE_TOL)
    lat, _ = side_of(fam, 0.0, plain)
    arrays.update({"plain_lateral_at_p0": np.array(lat), "plain_cost": np.array(fam.man.cost(plain))})
    seconds = time.perf_counter() - t0 + tr.seconds + float(ref["solve_seconds"])
    arrays.update({"near_first_index": np.array(n), "near_first_fold": np.array(nf),
                   "near_seconds": np.array(seconds), "seconds": np.array(float(arrays["seconds"]) + seconds)})
    arrays["near_keys"] = np.array(sorted(set(arrays) - before - set(_POINT_ARRAYS)))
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
    """``python -m rollingrobots.ball.obstacle.branches_cache [--near-only] [--store]``: trace the
    families from the stored Fig. 3.3 solution (data/pr_ball_obstacles_warm.npz) and write the
    cache; with ``--near-only``, keep the stored cache's first three traces and (re)do only trace 4
    and the switch (:func:`add_near`)."""
    import argparse

    from rollingrobots.ball import ball_maneuver as bm

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--store", action="store_true", help=f"write data/{CACHE_FILE}")
    ap.add_argument("--near-only", action="store_true", help="only trace 4 and the switch, on the stored cache")
    args = ap.parse_args(argv)
    man = BallManeuver.from_json(kind="tanh")
    fam = OffsetFamily(man)
    warm = bm.load_warm("tanh")
    start = starting_solution(fam, warm)
    say = lambda m: print(m, flush=True)  # noqa: E731
    if args.near_only:
        arrays = add_near(fam, load_cache(), start, warm=warm, say=say)
    else:
        arrays = compute_cache(fam, start, warm=warm, say=say)
    print(f"traced {arrays['trace_s'].size} points in {float(arrays['seconds']):.0f} s; folds at "
          f"{arrays['trace_s'][arrays['fold_index']]}; switch at s = {float(arrays['switch_s']):.6g}")
    if args.store:
        print("wrote", store_cache(arrays))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
