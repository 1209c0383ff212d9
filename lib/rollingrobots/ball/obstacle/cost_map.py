"""The cost map of the Fig. 3.3 maneuver over the obstacle centre, from a stored ``sweep`` of ``pr-fig3.3``.

A sweep (``python -m rollingrobots sweep pr-fig3.3 --set obstacle_x=... --set obstacle_y=...
--set side=...``, :mod:`rollingrobots.sweep`) holds one point per obstacle centre and side; this
module arranges it on the grid (:func:`~rollingrobots.ball.obstacle.cost_map.grid_of`), draws
the map of each side (:func:`~rollingrobots.ball.obstacle.cost_map.cost_map_figure`) and of the
cheaper side (:func:`~rollingrobots.ball.obstacle.cost_map.cheaper_side`,
:func:`~rollingrobots.ball.obstacle.cost_map.cheaper_side_figure`), and overlays the folds of the
bifurcation analysis in the offset s
(:func:`~rollingrobots.ball.obstacle.cost_map.fold_points`) where its stored traces are present.

>>> # left of z_a -> z_b is positive
>>> round(offset_of((0.55, 0.4), (0.0, 0.0), (1.0, 1.0)), 12)
-0.106066017178
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["SWEEP_DIR", "load_sweep", "load_run", "grid_of", "offset_of", "fold_points", "cheaper_side",
           "on_perpendicular", "section1_family", "section1_cost", "solved_failed_edges", "NEAR_TRACE",
           "section1_switch", "perpendicular_costs", "sweep_benchmark", "section1_far_right",
           "cost_map_figure", "cheaper_side_figure"]

#: the error of a point that a stopped sweep did not finish (see :func:`~rollingrobots.ball.obstacle.cost_map.grid_of`)
NOT_COMPUTED = "NotComputed:"

#: where the chapter's stored sweeps are (one folder per side: ``left/``, ``right/``)
SWEEP_DIR = "sweeps/pr-fig3.3"


def load_sweep(side: str) -> dict | None:
    """The stored sweep of ``side`` (``data/sweeps/pr-fig3.3/SIDE/pr-fig3.3-sweep.json``), or None."""
    from rollingrobots import paths

    path = paths.data_dir() / SWEEP_DIR / side / "pr-fig3.3-sweep.json"
    return json.loads(path.read_text()) if path.is_file() else None


def offset_of(center, z_a, z_b) -> float:
    """Signed distance s of ``center`` from the straight line z_a -> z_b (positive on its left)."""
    d = np.subtract(z_b, z_a) / np.linalg.norm(np.subtract(z_b, z_a))
    w = np.subtract(center, z_a)
    return float(d[0] * w[1] - d[1] * w[0])


def grid_of(sweep: dict) -> dict:
    """The sweep's points on the (obstacle_x, obstacle_y) grid: ``x``, ``y`` (the axes), and arrays
    indexed ``[j, i]`` (y, x) of ``ok``, ``cost``, ``min_clearance``, ``left`` (the path passes the
    obstacle on its left), ``max_abs_H_u``, ``max_bvp_residual``, ``position_steps``, ``seconds``;
    failed points are NaN (``ok`` False) and their errors are in ``errors``.  A point stored with
    the error ``NotComputed: ...`` (a sweep stopped before it ran that point, its finished points
    kept) is neither solved nor failed: ``computed`` is False there, and it is not in ``errors``."""
    x, y = sweep["axes"]["obstacle_x"], sweep["axes"]["obstacle_y"]
    shape = (len(y), len(x))
    out = {"x": np.array(x), "y": np.array(y), "ok": np.zeros(shape, bool), "computed": np.ones(shape, bool),
           "errors": []}
    keys = ("cost", "min_clearance", "left", "max_abs_H_u", "max_bvp_residual", "position_steps", "seconds")
    for k in keys:
        out[k] = np.full(shape, np.nan)
    for p in sweep["points"]:
        i, j = x.index(p["set"]["obstacle_x"]), y.index(p["set"]["obstacle_y"])
        if not p["ok"]:
            if p["error"].startswith(NOT_COMPUTED):
                out["computed"][j, i] = False
            else:
                out["errors"].append((p["set"], p["error"]))
            continue
        n = p["numbers"]
        out["ok"][j, i] = True
        out["cost"][j, i] = n["cost"]
        out["min_clearance"][j, i] = n["min_clearance"][0]
        out["left"][j, i] = float(n["side_taken"] == "left")
        out["max_abs_H_u"][j, i] = n["max_abs_H_u"]
        out["max_bvp_residual"][j, i] = n["max_bvp_residual"]
        out["position_steps"][j, i] = n["position_steps"]
        out["seconds"][j, i] = n["solve_seconds"]
    return out


def fold_points(z_a, z_b, book_center) -> list[dict] | None:
    """The folds of the bifurcation analysis (the families of the TPBVP (3.65) in the
    obstacle's offset s, ``pr-obstacle-branches``), as obstacle centres.

    Read from the stored traces ``data/pr_obstacle_branches.npz``
    (:func:`~rollingrobots.ball.obstacle.branches_cache.load_cache`): for each fold ``k``, its
    offset ``s`` (the continuation's parabola estimate ``fold_parabola_continuation[k]``), the
    traced point's ``s_traced``, ``cost``, ``branch`` (``left``, ``middle`` or ``right``: how the
    traced point passes the obstacle) and ``trace``, and its ``center``: Fig. 3.3's centre moved
    along the perpendicular to the straight path to offset s (its foot plus s times the left
    normal, as ``OffsetFamily.center``).  These are points on one line through Fig. 3.3's centre,
    not curves: over the plane a side's fold curve is estimated by the edge of its solved region
    (:func:`~rollingrobots.ball.obstacle.cost_map.cost_map_figure`).  None when the file (or one of
    its keys) is not there."""
    from rollingrobots.ball.obstacle.branches import BRANCH_NAMES
    from rollingrobots.ball.obstacle.branches_cache import load_cache

    cache = load_cache()
    keys = ("fold_index", "fold_parabola_continuation", "trace_s", "trace_cost", "trace_branch", "trace_id")
    if cache is None or any(k not in cache for k in keys):
        return None
    d = np.subtract(z_b, z_a) / np.linalg.norm(np.subtract(z_b, z_a))
    n = np.array([-d[1], d[0]])
    foot = np.asarray(book_center, float) - offset_of(book_center, z_a, z_b) * n
    out = []
    for k, i in enumerate(int(i) for i in cache["fold_index"]):
        s = float(cache["fold_parabola_continuation"][k])
        out.append({"s": s, "s_traced": float(cache["trace_s"][i]), "cost": float(cache["trace_cost"][i]),
                    "branch": BRANCH_NAMES[int(cache["trace_branch"][i])], "trace": int(cache["trace_id"][i]),
                    "center": (foot + s * n).tolist()})
    return out


def cheaper_side(grids: dict) -> dict:
    """Both sides' grids (``grid_of``) combined: at each centre the cheaper of the sides solved
    there (``cost``), ``which`` (0 for ``left``, 1 for ``right``, NaN where neither side was
    solved), ``left`` (the side the cheaper solution passes the obstacle on, (OS.2)) and
    ``both`` (both sides solved: the comparison is between two local optima), ``computed`` (both
    sweeps ran the centre: elsewhere everything is NaN/False)."""
    gl, gr = grids["left"], grids["right"]
    computed = gl["computed"] & gr["computed"]
    if not (np.array_equal(gl["x"], gr["x"]) and np.array_equal(gl["y"], gr["y"])):
        raise ValueError("the left and right sweeps are on different grids: they cannot be compared point by point")
    cl = np.where(gl["ok"], gl["cost"], np.inf)
    cr = np.where(gr["ok"], gr["cost"], np.inf)
    which = np.where(cr < cl, 1.0, 0.0)
    none = ~(gl["ok"] | gr["ok"])
    which[none] = np.nan
    cost = np.minimum(cl, cr)
    cost[none] = np.nan
    left = np.where(which == 1.0, gr["left"], gl["left"])
    left[none] = np.nan
    for a in (cost, which, left):
        a[~computed] = np.nan
    return {"x": gl["x"], "y": gl["y"], "cost": cost, "which": which, "left": left,
            "both": gl["ok"] & gr["ok"], "ok": ~none & computed, "computed": computed}


def _decorate(ax, g, man, folds):
    ax.plot([man.z_a[0], man.z_b[0]], [man.z_a[1], man.z_b[1]], "k-", lw=1, label="straight path")
    ax.plot(*man.obstacles[0].center, "*", color="red", ms=12, mec="k", label="Fig. 3.3's obstacle")
    if folds:
        ax.plot([f["center"][0] for f in folds], [f["center"][1] for f in folds], "D", color="magenta",
                mec="k", ms=7, label="folds traced in s (obstacle branches)")
    ax.set_xlim(g["x"][0] - 0.03, g["x"][-1] + 0.03)
    ax.set_ylim(g["y"][0] - 0.03, g["y"][-1] + 0.03)
    ax.set_aspect("equal")
    ax.set_xlabel("obstacle centre $v_1$ (radii)")
    ax.set_ylabel("obstacle centre $v_2$ (radii)")


def _norm(grids):
    from matplotlib.colors import Normalize

    finite = np.concatenate([g["cost"][np.isfinite(g["cost"])] for g in grids.values()])
    return Normalize(vmin=float(finite.min()), vmax=float(finite.max()))


def cost_map_figure(grids: dict, man, folds: list | None = None, edges: list | None = None):
    """One panel per side followed: the cost (colour, ), the side the path passes the
    obstacle on (markers), the points where the side could not be followed (crosses), the edge of
    the side's solved region (the contour of solved/not solved at 1/2, between grid points: the
    grid's estimate of that side's fold curve), the section-1 folds (diamonds), the line
    z_a -> z_b and Fig. 3.3's obstacle centre; given ``edges`` (the decisions of
    :mod:`~rollingrobots.ball.obstacle.map_edges`), the folds traced on the grid's edges (dots) and the
    failed centres that the edge's trace reached (squares)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.6 * len(grids) + 1.2, 5.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(grids)))
    norm = _norm(grids)
    for ax, (side, g) in zip(axes, grids.items()):
        X, Y = np.meshgrid(g["x"], g["y"])
        mesh = ax.pcolormesh(X, Y, np.ma.masked_invalid(g["cost"]), shading="nearest", cmap="viridis", norm=norm)
        done = g["computed"]
        if g["ok"].any() and not g["ok"][done].all():
            ax.contour(X, Y, np.ma.masked_where(~done, g["ok"].astype(float)), levels=[0.5], colors="crimson",
                       linewidths=1.5, linestyles="--")
            ax.plot([], [], "--", color="crimson", label="edge of the solved region")
        left = g["left"] == 1.0
        right = g["left"] == 0.0
        ax.plot(X[left], Y[left], "^", color="white", mec="k", mew=0.4, ms=4, label="passes on the left")
        ax.plot(X[right], Y[right], "v", color="orange", mec="k", mew=0.4, ms=4, label="passes on the right")
        lost = ~g["ok"] & done
        ax.plot(X[lost], Y[lost], "x", color="crimson", ms=6, mew=1.5, label="side not reached")
        if not done.all():
            ax.plot(X[~done], Y[~done], ".", color="0.6", ms=4, label="not computed (sweep stopped)")
        if edges:
            fe = [e["fold_center"] for e in edges if e["side"] == side and e["verdict"] == "fold"]
            re_ = [e["failed"] for e in edges if e["side"] == side and e["verdict"] == "reached"]
            ax.plot([c[0] for c in fe], [c[1] for c in fe], "o", color="cyan", mec="k", ms=5,
                    label="fold traced on a grid edge")
            ax.plot([c[0] for c in re_], [c[1] for c in re_], "s", mfc="none", mec="lime", mew=1.8, ms=10,
                    label="failed centre reached by the edge's trace")
        _decorate(ax, g, man, folds)
        ax.set_title(f"side = {side}")
    fig.colorbar(mesh, ax=list(axes), label="cost $J$ (nondimensional)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2 * len(grids), fontsize=8)
    return fig


def cheaper_side_figure(grids: dict, man, folds: list | None = None):
    """The cheaper of the two sides at each centre
    (:func:`~rollingrobots.ball.obstacle.cost_map.cheaper_side`): its cost (colour, the same scale as
    :func:`~rollingrobots.ball.obstacle.cost_map.cost_map_figure`), which side's sweep gave it
    (markers), the centres where only one side was solved (ringed), and where neither was
    (crosses)."""
    from matplotlib.figure import Figure

    c = cheaper_side(grids)
    fig = Figure(figsize=(6.4, 5.4), layout="constrained")
    ax = fig.subplots()
    X, Y = np.meshgrid(c["x"], c["y"])
    mesh = ax.pcolormesh(X, Y, np.ma.masked_invalid(c["cost"]), shading="nearest", cmap="viridis",
                         norm=_norm(grids))
    lw, rw = c["which"] == 0.0, c["which"] == 1.0
    ax.plot(X[lw], Y[lw], "^", color="white", mec="k", mew=0.4, ms=5, label="left-side solution cheaper")
    ax.plot(X[rw], Y[rw], "v", color="orange", mec="k", mew=0.4, ms=5, label="right-side solution cheaper")
    one = c["ok"] & ~c["both"]
    ax.plot(X[one], Y[one], "o", mfc="none", mec="crimson", ms=9, label="only one side solved")
    none = ~c["ok"] & c["computed"]
    ax.plot(X[none], Y[none], "x", color="crimson", ms=6, mew=1.5, label="neither side solved")
    if lw.any() and rw.any():
        ax.contour(X, Y, np.ma.masked_invalid(c["which"]), levels=[0.5], colors="deepskyblue",
                   linewidths=2.0)
        ax.plot([], [], "-", color="deepskyblue", lw=2.0, label="the cheaper side switches")
    if not c["computed"].all():
        ax.plot(X[~c["computed"]], Y[~c["computed"]], ".", color="0.6", ms=4,
                label="not computed on both sides")
    _decorate(ax, c, man, folds)
    ax.set_title("the cheaper side")
    fig.colorbar(mesh, ax=ax, label="least cost $J$ (nondimensional)")
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=8)
    return fig


def on_perpendicular(g: dict, man) -> list[tuple[int, int, float]]:
    """The grid's centres on the perpendicular to the straight path through Fig. 3.3's centre
    (the line of the offsets s of ``pr-obstacle-branches``): ``(i, j, s)`` with ``s`` by (OS.1), in increasing s."""
    d = np.subtract(man.z_b, man.z_a) / np.linalg.norm(np.subtract(man.z_b, man.z_a))
    c = np.asarray(man.obstacles[0].center, float)
    out = [(i, j, offset_of((x, y), man.z_a, man.z_b)) for j, y in enumerate(g["y"]) for i, x in enumerate(g["x"])
           if abs(d @ (np.array([x, y]) - c)) < 1e-9]
    return sorted(out, key=lambda r: r[2])


#: the ``trace_id`` of ``pr-obstacle-branches``' near right family in ``data/pr_obstacle_branches.npz`` (trace 4
#: of :mod:`~rollingrobots.ball.obstacle.branches_cache`, from the mirrored reference: the right
#: side's reference of the sweep)
NEAR_TRACE = 2


def section1_family(side: str) -> tuple[np.ndarray, np.ndarray] | None:
    """The traced points ``(s, cost)`` of ``pr-obstacle-branches``' family that the sweep's ``side`` starts on,
    in increasing s, single-valued in s.  ``left``: the family through Fig. 3.3's solution
    (trace 0) up to its first fold (s = 0.215: the path passes left, near the fold cutting into
    the obstacle).  ``right``: the trace through the mirrored centre (:data:`NEAR_TRACE`)
    from its fold (s = -0.262) to its end at s = 0.4, the obstacle leaving to the left.  Up to
    s = 0.1755 that is the near right family; its next step lands on the branch that trace 1 (the
    right family traced from s = 0.4, folding at s = 0.195) folds into, stepping over the near
    family's own fold at s = 0.1978 (``family_index.split_landings``,
    ``tests/test_pr_obstacle_near_fold.py``), so above trace 1's fold this is that branch, and
    trace 1's points after its fold are used with trace 2's (trace 2 has none between s = 0.175
    and 0.252; the two agree where both have points, ``tests/test_sweep.py``).  None without the file."""
    from rollingrobots.ball.obstacle.branches_cache import load_cache

    if side not in ("left", "right"):
        raise ValueError(f"side = {side!r} is out of range (valid range: side = left or right)")
    cache = load_cache()
    if cache is None:
        return None
    tid, folds = cache["trace_id"], [int(i) for i in cache["fold_index"]]
    S, C = cache["trace_s"], cache["trace_cost"]
    if side == "left":
        idx = np.arange(folds[0] + 1 if folds else tid.size)
        idx = idx[tid[idx] == 0]
        ss, cc = S[idx], C[idx]
    else:
        near = np.flatnonzero(tid == NEAR_TRACE)
        near = near[near >= max([f for f in folds if tid[f] == NEAR_TRACE], default=near[0])]
        f1 = [f for f in folds if tid[f] == 1]
        post = np.flatnonzero(tid == 1)
        post = post[post >= f1[0]] if f1 else post[:0]
        if post.size:
            keep = (S[near] < S[post].min()) | (S[near] > S[post].max())
            near = near[keep]
        ss, cc = np.r_[S[near], S[post]], np.r_[C[near], C[post]]
    order = np.argsort(ss)
    if np.any(np.diff(ss[order]) <= 0):
        raise ValueError(f"the traced {side} family of pr-obstacle-branches is not single-valued in s between its ends")
    return ss[order], cc[order]


def section1_cost(s, side: str = "left") -> np.ndarray | None:
    """The cost of :func:`section1_family` ``(side)`` at the offsets ``s``, linearly interpolated
    between the traced points; NaN outside the traced range; None without the file."""
    fam = section1_family(side)
    if fam is None:
        return None
    return np.interp(np.asarray(s, float), fam[0], fam[1], left=np.nan, right=np.nan)


def section1_far_right() -> tuple[np.ndarray, np.ndarray] | None:
    """``pr-obstacle-branches``' other right branch above the fold at s = 0.195: the right family traced from
    s = 0.4 (trace 1) up to that fold, ``(s, cost)`` in increasing s (at s > 0.195 two
    right-passing solutions exist: this one and the near family of :func:`section1_family`).
    None without the file."""
    from rollingrobots.ball.obstacle.branches_cache import load_cache

    cache = load_cache()
    if cache is None:
        return None
    tid = cache["trace_id"]
    f1 = [int(f) for f in cache["fold_index"] if tid[f] == 1]
    idx = np.flatnonzero(tid == 1)
    idx = idx[idx <= f1[0]] if f1 else idx
    ss, cc = cache["trace_s"][idx], cache["trace_cost"][idx]
    order = np.argsort(ss)
    return ss[order], cc[order]


def section1_switch() -> float | None:
    """The traced switch offset (``pr-obstacle-branches``' ``switch_offset``: where its left family
    and its near right family cost the same, by the secant iteration at tolerance 1e-6), read from
    its stored traces; None without the file."""
    from rollingrobots.ball.obstacle.branches_cache import load_cache

    cache = load_cache()
    return None if cache is None or "switch_s" not in cache else float(cache["switch_s"])


def perpendicular_costs(grids: dict, man) -> list[dict]:
    """On each grid centre of the perpendicular through Fig. 3.3's centre
    (:func:`~rollingrobots.ball.obstacle.cost_map.on_perpendicular`), in increasing s: ``center``,
    ``s``, and per side the sweep's cost (NaN where not solved), the side's ``status`` (``solved``,
    ``not reached``, ``not computed``) and the traced cost of the family it starts on
    (:func:`section1_cost`, NaN beyond it); ``right_far_section1``: the traces' other right
    branch (:func:`section1_far_right`, NaN below its fold at s = 0.195)."""
    g0 = next(iter(grids.values()))
    out = []
    for i, j, s in on_perpendicular(g0, man):
        row = {"center": (float(g0["x"][i]), float(g0["y"][j])), "s": s}
        for side, g in grids.items():
            ok = bool(g["ok"][j, i])
            row[side] = float(g["cost"][j, i]) if ok else float("nan")
            row[f"{side}_status"] = ("solved" if ok else "not reached" if g["computed"][j, i]
                                     else "not computed")
            c1 = section1_cost([s], side)
            row[f"{side}_section1"] = float("nan") if c1 is None else float(c1[0])
        far = section1_far_right()
        row["right_far_section1"] = (float("nan") if far is None else
                                     float(np.interp(s, *far, left=np.nan, right=np.nan)))
        out.append(row)
    return out


def solved_failed_edges(g: dict) -> list[tuple[tuple, tuple]]:
    """The grid's estimate of where a side ends: every pair of neighbouring centres (0.05 apart
    along v_1 or v_2) of which one was solved and the other failed (both computed), as
    ``((x, y) solved, (x, y) failed)``; the side's fold curve crosses each such edge (or the
    continuation's budget ran out there: the failed point's error says which)."""
    ok, done = g["ok"], g["computed"] & ~g["ok"]
    out = []
    ny, nx = ok.shape
    for j in range(ny):
        for i in range(nx):
            for dj, di in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                jj, ii = j + dj, i + di
                if 0 <= jj < ny and 0 <= ii < nx and ok[j, i] and done[jj, ii]:
                    out.append(((float(g["x"][i]), float(g["y"][j])), (float(g["x"][ii]), float(g["y"][jj]))))
    return out


def sweep_benchmark() -> dict | None:
    """The sweep's speed-up benchmark of ``make bench`` (``tools/bench.py``'s ``bench_sweep``: the
    same sweep on a LocalCluster of 1 and of 2 workers, one after the other in one run), the
    ``sweep`` entry of ``data/benchmarks/bench.json``, or None."""
    from rollingrobots import paths

    path = paths.data_dir() / "benchmarks" / "bench.json"
    return json.loads(path.read_text()).get("sweep") if path.is_file() else None


def load_run(side: str) -> dict | None:
    """How the stored sweep of ``side`` was run (``data/sweeps/pr-fig3.3/SIDE/run.json``: the
    command, ``wall_seconds`` and ``cpu_seconds`` measured around it (``tools/stored_sweep.py``:
    ``getrusage`` of the command's processes), the machine's load average at its start and
    stop), or None."""
    from rollingrobots import paths

    path = paths.data_dir() / SWEEP_DIR / side / "run.json"
    return json.loads(path.read_text()) if path.is_file() else None
