"""The cost map of the Fig. 3.3 maneuver over the obstacle centre, from a stored ``sweep`` of ``pr-fig3.3``.

A sweep (``python -m rollingrobots sweep pr-fig3.3 --set obstacle_x=... --set obstacle_y=...
--set side=...``, :mod:`rollingrobots.sweep`) holds one point per obstacle centre and side; this
module arranges it on the grid (:func:`grid_of`), draws the map (:func:`cost_map_figure`) and, if
a file of fold points (the bifurcation analysis in the offset s of issue 12, section 1) is
present, overlays them (:func:`fold_points`).

>>> # left of z_a -> z_b is positive
>>> round(offset_of((0.55, 0.4), (0.0, 0.0), (1.0, 1.0)), 12)
-0.106066017178
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["SWEEP_DIR", "load_sweep", "grid_of", "offset_of", "fold_points", "cost_map_figure"]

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
    failed points are NaN (``ok`` False) and their errors are in ``errors``."""
    x, y = sweep["axes"]["obstacle_x"], sweep["axes"]["obstacle_y"]
    shape = (len(y), len(x))
    out = {"x": np.array(x), "y": np.array(y), "ok": np.zeros(shape, bool), "errors": []}
    keys = ("cost", "min_clearance", "left", "max_abs_H_u", "max_bvp_residual", "position_steps", "seconds")
    for k in keys:
        out[k] = np.full(shape, np.nan)
    for p in sweep["points"]:
        i, j = x.index(p["set"]["obstacle_x"]), y.index(p["set"]["obstacle_y"])
        if not p["ok"]:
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
    """Folds of the branches in the offset s (``data/pr_obstacle_branches.json``, key ``folds``:
    ``[{"s", "cost", "branch"}]``, written by the section-1 analysis, ``pr-obstacle-branches``), as
    obstacle centres: the book's centre moved perpendicular to the straight path to offset s.
    None when the file is not there."""
    from rollingrobots import paths

    path = paths.data_dir() / "pr_obstacle_branches.json"
    if not path.is_file():
        return None
    folds = json.loads(path.read_text()).get("folds")
    if not folds:
        return []
    d = np.subtract(z_b, z_a) / np.linalg.norm(np.subtract(z_b, z_a))
    n = np.array([-d[1], d[0]])
    foot = np.asarray(book_center) - offset_of(book_center, z_a, z_b) * n
    return [{**f, "center": (foot + f["s"] * n).tolist()} for f in folds]


def cost_map_figure(grids: dict, man, folds: list | None = None):
    """One panel per side: the cost (colour), the side the path passes the obstacle on (markers),
    the points where the side could not be followed (crosses), the line z_a -> z_b, the book's
    obstacle centre, and the zero-clearance contour (inside it the path cuts into the obstacle)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2 * len(grids), 4.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(grids)))
    finite = np.concatenate([g["cost"][np.isfinite(g["cost"])] for g in grids.values()])
    vmin, vmax = float(finite.min()), float(finite.max())
    for ax, (side, g) in zip(axes, grids.items()):
        X, Y = np.meshgrid(g["x"], g["y"])
        mesh = ax.pcolormesh(X, Y, np.ma.masked_invalid(g["cost"]), shading="nearest", cmap="viridis",
                             vmin=vmin, vmax=vmax)
        if np.isfinite(g["min_clearance"]).sum() > 3:
            ax.contour(X, Y, np.ma.masked_invalid(g["min_clearance"]), levels=[0.0], colors="white",
                       linewidths=1.5, linestyles="--")
        left = g["left"] == 1.0
        right = g["left"] == 0.0
        ax.plot(X[left], Y[left], "^", color="white", ms=4, label="passes on the left")
        ax.plot(X[right], Y[right], "v", color="orange", ms=4, label="passes on the right")
        ax.plot(X[~g["ok"]], Y[~g["ok"]], "x", color="crimson", ms=7, mew=2, label="side not followed")
        ax.plot([man.z_a[0], man.z_b[0]], [man.z_a[1], man.z_b[1]], "k-", lw=1, label="straight path")
        c = man.obstacles[0].center
        ax.plot(*c, "*", color="red", ms=12, mec="k", label="Fig. 3.3's obstacle")
        if folds:
            ax.plot([f["center"][0] for f in folds], [f["center"][1] for f in folds], "D", color="magenta",
                    ms=7, label="folds (section 1)")
        ax.set_xlim(g["x"][0] - 0.03, g["x"][-1] + 0.03)
        ax.set_ylim(g["y"][0] - 0.03, g["y"][-1] + 0.03)
        ax.set_aspect("equal")
        ax.set_xlabel("obstacle centre $v_1$ (radii)")
        ax.set_ylabel("obstacle centre $v_2$ (radii)")
        ax.set_title(f"side = {side}: cost $J$ of the maneuver")
        ax.legend(fontsize=7, loc="upper left")
    fig.colorbar(mesh, ax=list(axes), label="cost $J$ (nondimensional)")
    return fig
