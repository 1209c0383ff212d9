"""An obstacle course for the ball: (3.45) summed over three sigmoid obstacles (3.46).

The Fig. 3.3 maneuver (same robot, horizon, weights; rest to rest from z_a = (0, 0) to z_b = (1, 1))
with the course of ``data/pr_ball_obstacle_course.json``: obstacles A and B side by side leave a
gap left of the straight path, which the straight path misses (it runs through B's left edge); C
sits on the straight path further on, its centre to the left, so a path leaving the gap must turn
right to pass it -- a second turn.  The pipeline is Fig. 3.3's (:meth:`~rollingrobots.ball.ball_maneuver.BallManeuver.solve`: direct
transcription at obstacle height 0, the indirect method, natural-parameter continuation in the
height), and so are the checks (:func:`~rollingrobots.ball.ball_maneuver.verify`, :func:`~rollingrobots.ball.ball_maneuver.cold_comparison`).

Positions are described in path coordinates: ``a`` along e = (z_b - z_a)/|z_b - z_a| from z_a and
``l`` along the left normal n (:func:`path_coordinates`).
"""

from __future__ import annotations

import numpy as np


from rollingrobots.ball.ball_maneuver import BallManeuver

__all__ = ["COURSE_FILE", "WARM_FILE", "COLD_TURNS", "maneuver", "path_coordinates", "gap_and_turns", "load_warm",
           "store_warm"]

COURSE_FILE = "pr_ball_obstacle_course.json"
WARM_FILE = "pr_obstacle_course_warm.npz"

#: The course's cold start: the constant-speed guess with the third mass turning once backwards
#: (net turns (0, 0, -1); :meth:`~rollingrobots.ball.ball_maneuver.BallManeuver.cold_guess`).  Why
#: not the masses at rest: from them IPOPT's landing is decided by rounding.  Eight starts moved by
#: 1e-12 to 1e-10 relative reached 10.056 or 14.210 on 150 intervals (the masses turning about
#: (0.13, 0.22, -1.50) and (0.11, -0.34, -1.01)) and 13.565 or 20.924 on 300.  From this guess
#: all eight reached the first on both meshes (10.056 and 10.049).  Guesses naming that
#: extremal's own turns did not: (0.13, 0.22, -1.5) reached 13.26, (0, 0, -1.5) three extremals.
#: make test-portable checks the course's claims under rounding.
COLD_TURNS = (0.0, 0.0, -1.0)


def maneuver(**overrides) -> BallManeuver:
    """The course as a :class:`~rollingrobots.ball.ball_maneuver.BallManeuver` (sigmoid obstacles; ``overrides`` as in ``from_json``)."""
    return BallManeuver.from_json(COURSE_FILE, kind="tanh", **overrides)


def path_coordinates(man: BallManeuver, z) -> np.ndarray:
    """(a, l) of points z (..., 2): along the straight path from z_a and across it (left positive).

    >>> man = maneuver()
    >>> np.round(path_coordinates(man, [[1.0, 1.0], [0.0, 1.0]]), 4).tolist()
    [[1.4142, 0.0], [0.7071, 0.7071]]
    """
    d = np.subtract(man.z_b, man.z_a)
    e = d / np.linalg.norm(d)
    n = np.array([-e[1], e[0]])
    rel = np.asarray(z, float) - np.asarray(man.z_a, float)
    return np.stack([rel @ e, rel @ n], -1)


def gap_and_turns(man: BallManeuver, z, turn_size: float = 0.05) -> dict:
    """Where the path crosses the line through the centres of the first two obstacles (the gap),
    against the gap's edges there; and the turns of the path: the local extrema of its lateral
    offset l(a) larger than ``turn_size`` in size (a turn to the left then back shows as a
    maximum of l; the ripples of a few hundredths near the ends are not turns).

    The gap's edges are the two obstacles' boundaries on the segment joining their centres.
    """
    A, B = (np.asarray(o.center, float) for o in man.obstacles[:2])
    rA, rB = man.obstacles[0].radius, man.obstacles[1].radius
    u = (B - A) / np.linalg.norm(B - A)
    w = np.array([-u[1], u[0]])
    side = (np.asarray(z) - A) @ w               # signed distance from the line through A and B
    k = np.flatnonzero(np.diff(np.sign(side)) != 0)
    if k.size == 0:
        crossing = float("nan")
    else:
        k = int(k[0])
        f = side[k] / (side[k] - side[k + 1])
        zc = z[k] + f * (z[k + 1] - z[k])
        crossing = float((zc - A) @ u)           # distance from A's centre along A -> B
    dAB = float(np.linalg.norm(B - A))
    a_l = path_coordinates(man, z)
    lat = a_l[:, 1]
    dl = np.diff(lat)
    ext = [i + 1 for i in range(len(dl) - 1) if dl[i] * dl[i + 1] < 0 and abs(lat[i + 1]) > turn_size]
    return {"gap_crossing_from_A": crossing, "gap_from": rA, "gap_to": dAB - rB,
            "threads_gap": bool(rA < crossing < dAB - rB),
            "gap_clearance": float(min(crossing - rA, dAB - rB - crossing)),
            "turns": [{"a": float(a_l[i, 0]), "l": float(lat[i])} for i in ext]}


def load_warm() -> dict | None:
    """The stored solution at full height (t, y, nu) and its continuation record (as Fig. 3.3's)."""
    from rollingrobots.ball import ball_maneuver as bm

    return bm.load_warm("course", file=WARM_FILE)


def store_warm(out: dict) -> str:
    from rollingrobots.ball import ball_maneuver as bm

    return bm.store_warm({"course": out}, file=WARM_FILE)


def main(argv=None) -> int:
    """``python -m rollingrobots.ball.obstacle.course [--store]``: the course's pipeline from nothing."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--store", action="store_true", help=f"write the solution to data/{WARM_FILE}")
    args = ap.parse_args(argv)
    man = maneuver()
    out = man.solve(progress=lambda m: print(m, flush=True))
    print(f"solved in {out['solve_seconds']:.1f} s; cost {man.cost(out['result']):.8g}", flush=True)
    if args.store:
        print("wrote", store_warm(out))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())


