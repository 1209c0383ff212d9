"""Where a side of the cost map ends: pseudo-arclength continuation along the grid edges between a
solved centre and a failed neighbour (the fold curves over the map).

The sweep of ``pr-fig3.3`` (:mod:`~rollingrobots.ball.obstacle.cost_map`) moves the obstacle by natural
parameter continuation (:func:`~rollingrobots.ball.obstacle.sides.solve_side`), which cannot pass a
fold: a centre where a side was lost lies beyond that side's fold, *or* the continuation stalled
within its budget.  :func:`decide_edge` tells the two apart.  It re-solves the side at the solved
centre as the sweep did, and traces the solution with the pseudo-arclength continuation of
``pr-obstacle-branches`` (:func:`~rollingrobots.ball.obstacle.branches.trace`) along the straight line from the
solved centre to the failed one (:class:`LineFamily`: the centre at p + s d, |d| = 1):

- ``"fold"``: s turns before the failed centre: the side's solution ends on the edge, at the
  turning point (its parabola estimate ``s_fold``, the centre there ``fold_center``);
- ``"reached"``: the trace reaches the failed centre: the sweep's failure was its route's, and
  the cost there is ``cost_at_failed``;
- ``"undecided"``: the trace itself failed (its error is kept).

``python -m rollingrobots.ball.obstacle.map_edges [--side left|right] [--store]`` decides every edge of
the stored sweeps and writes ``data/sweeps/pr-fig3.3/edges.json``.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass

import numpy as np

from rollingrobots.ball.obstacle.branches import OffsetFamily, fold_parabola_fit, trace

__all__ = ["LineFamily", "decide_edge", "decide_all", "EDGES_FILE", "SWEEP_SETTINGS", "FIRST_STEPS", "load_edges"]

#: the stored decisions, beside the sweeps (relative to the data folder)
EDGES_FILE = "sweeps/pr-fig3.3/edges.json"

#: the first natural-parameter step of the trace, in s; a shorter one is tried where it fails (a solved
#: centre close to its side's fold)
FIRST_STEPS = (0.005, 0.001)

#: the stored sweeps' settings (their run.json): the edge's solved end is re-solved with them
SWEEP_SETTINGS = {"bvp_tol": 1e-4, "path_step": 0.05}


@dataclass(frozen=True)
class LineFamily(OffsetFamily):
    """The maneuver with its obstacle's centre at ``origin + s * direction`` (``direction`` is
    normalised): :class:`~rollingrobots.ball.obstacle.branches.OffsetFamily` on any line.

    >>> from rollingrobots.ball.ball_maneuver import BallManeuver
    >>> lf = LineFamily(BallManeuver.from_json(), origin=(0.3, 0.5), direction=(0.0, 2.0))
    >>> [round(c, 4) for c in lf.center(0.05)]
    [0.3, 0.55]
    """

    origin: tuple = (0.0, 0.0)
    direction: tuple = (1.0, 0.0)

    def __post_init__(self):
        super().__post_init__()
        d = np.asarray(self.direction, float)
        if d.shape != (2,) or not np.linalg.norm(d) > 0:
            raise ValueError(f"direction must be a nonzero 2-vector; got {self.direction!r}")

    @property
    def n(self) -> np.ndarray:
        d = np.asarray(self.direction, float)
        return d / np.linalg.norm(d)

    @property
    def p0(self) -> np.ndarray:
        return np.asarray(self.origin, float)


def decide_edge(side: str, solved, failed, *, warm: dict | None = None, max_steps: int = 40,
                say=None) -> dict:
    """The verdict on one edge of the ``side`` sweep from the centre ``solved`` to ``failed``.

    The solved end is solved as the sweep solved it (``pr-fig3.3``'s pipeline,
    :data:`SWEEP_SETTINGS`); the trace runs at the sweep's tolerance from s = 0 to the edge's length
    h, stopping one point after the first turning point of s.  Returns the verdict, the centres,
    h, the trace's s and cost, and for a fold ``s_fold`` (the parabola vertex through the turning
    point and its neighbours, as a fraction ``fold_fraction`` of h), ``fold_center`` and
    ``fold_cost``; for ``"reached"`` the cost and side at the failed centre."""
    from rollingrobots.ball import ball_maneuver as bm
    from rollingrobots.ball.obstacle import sides
    from rollingrobots.ball.obstacle.branches import side_of

    if side not in sides.SIDES:
        raise ValueError(f"side = {side!r} is out of range (valid range: side = left or right)")
    a, b = np.asarray(solved, float), np.asarray(failed, float)
    h = float(np.linalg.norm(b - a))
    if not h > 0:
        raise ValueError(f"the edge's ends must differ; got {solved!r} and {failed!r}")
    man = dataclasses.replace(bm.BallManeuver.from_json(kind="tanh"), bvp_tol=SWEEP_SETTINGS["bvp_tol"])
    ob = man.obstacles[0]
    t0 = time.perf_counter()
    out = sides.solve_side(man, side, {"center": tuple(a), "radius": ob.radius, "height": ob.height},
                           warm=warm if warm is not None else bm.load_warm("tanh"),
                           path_step=SWEEP_SETTINGS["path_step"])
    res = out["result"]
    lf = LineFamily(out["maneuver"], origin=tuple(a), direction=tuple(b - a))
    rec = {"side": side, "solved": a.tolist(), "failed": b.tolist(), "h": h,
           "cost_at_solved": lf.at(0.0).cost(res)}
    errors = []
    for first_step in FIRST_STEPS:
        try:
            # steps shorter than the traces' of pr-obstacle-branches
            # (ds 3, ds_max 12 in the norm (OB.2)): the edge is 0.05 long,
            # and the fold's parabola needs points on both of its sides
            tr = trace(lf, res.x, res.y, res.p, 0.0, h, tol=SWEEP_SETTINGS["bvp_tol"], ds=1.0, ds_max=3.0,
                       first_step=first_step, stop_turns=1, after_turn=2, max_steps=max_steps, max_nodes=3000,
                       stop_after=True, desc=f"{side} edge", say=say)
            break
        except Exception as exc:      # the trace's own failure: a shorter first step, else reported
            errors.append(f"first step {first_step:g}: {type(exc).__name__}: {exc}")
    else:
        return {**rec, "verdict": "undecided", "error": "; ".join(errors), "seconds": time.perf_counter() - t0}
    rec["first_step"] = first_step
    rec.update(trace_s=[float(v) for v in tr.s], trace_cost=[float(v) for v in tr.cost])
    if tr.folds and tr.s[tr.folds[0]] < h:
        i = tr.folds[0]
        s_f = fold_parabola_fit(tr, i, half=1) if 0 < i < len(tr.s) - 1 else float(tr.s[i])
        # the trace's resolution at the fold: its largest step in s on either side of the turning point
        spacing = max(abs(tr.s[i] - tr.s[i - 1]), abs(tr.s[i] - tr.s[i + 1])) if 0 < i < len(tr.s) - 1 else h
        # at_first_step: s turned right after the first natural-parameter step, so the solved centre lies
        # within that step of its side's fold on this edge (located only to the step)
        rec.update(verdict="fold", s_fold=s_f, fold_fraction=s_f / h, fold_center=list(lf.center(s_f)),
                   fold_cost=float(tr.cost[i]), fold_turning_point_s=float(tr.s[i]), fold_spacing=float(spacing),
                   at_first_step=i == 1)
    elif np.isclose(tr.s[-1], h, rtol=0, atol=1e-12):
        last = tr.results[-1]
        rec.update(verdict="reached", cost_at_failed=float(tr.cost[-1]),
                   lateral_at_failed=side_of(lf, h, last)[0])
    else:
        rec.update(verdict="undecided", error=f"the trace stopped at s = {tr.s[-1]:.4g} of {h:.4g} without a turn")
    rec["seconds"] = time.perf_counter() - t0
    return rec


def decide_all(sides=("left", "right"), say=None) -> dict:
    """:func:`decide_edge` on every solved/failed edge of the stored sweeps
    (:func:`~rollingrobots.ball.obstacle.cost_map.solved_failed_edges`)."""
    from rollingrobots.ball.obstacle import cost_map as om
    from rollingrobots.progress import progress

    todo = []
    for side in sides:
        sweep = om.load_sweep(side)
        if sweep is None:
            raise FileNotFoundError(f"no stored sweep for side {side!r} in data/{om.SWEEP_DIR}")
        todo += [(side, a, b) for a, b in om.solved_failed_edges(om.grid_of(sweep))]
    t0, cpu0 = time.perf_counter(), time.process_time()
    edges = []
    for side, a, b in progress(todo, desc="edges", unit="edge"):
        edges.append(decide_edge(side, a, b, say=say))
        if say:
            say(f"{side} {a} -> {b}: {edges[-1]['verdict']}")
    return {"edges": edges, "settings": SWEEP_SETTINGS, "wall_seconds": time.perf_counter() - t0,
            "cpu_seconds": time.process_time() - cpu0}


def load_edges() -> dict | None:
    """The stored decisions (:data:`EDGES_FILE`), or None."""
    from rollingrobots import paths

    p = paths.data_dir() / EDGES_FILE
    return json.loads(p.read_text()) if p.exists() else None


def main(argv=None) -> int:
    import argparse
    import datetime
    import os

    from rollingrobots import paths

    ap = argparse.ArgumentParser(prog="python -m rollingrobots.ball.obstacle.map_edges",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--side", choices=("left", "right"), action="append")
    ap.add_argument("--store", action="store_true", help=f"write data/{EDGES_FILE}")
    args = ap.parse_args(argv)
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    load = os.getloadavg()[0]
    out = decide_all(tuple(args.side or ("left", "right")), say=print)
    out["run"] = {"command": "python -m rollingrobots.ball.obstacle.map_edges" + (" --store" if args.store else ""),
                  "started": started, "load_at_start": load, "load_at_stop": os.getloadavg()[0]}
    if args.store:
        p = paths.data_dir() / EDGES_FILE
        p.write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {p}")
    else:
        print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
