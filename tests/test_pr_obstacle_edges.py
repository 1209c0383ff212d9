"""Where a side of the cost map ends (issue 12 sec. 3): the cold starts of
rollingrobots.ball.obstacle.cold_start and the edge decisions of rollingrobots.ball.obstacle.map_edges.

The chapter pr_obstacle_branches computes the cold starts and the second kind of extremal in every
build (its key numbers are in tests/expected/pr_obstacle_branches.json); here are their input
checks.  The edge decisions are stored (data/sweeps/pr-fig3.3/edges.json, a cache that the sweeps
chapter shows): one edge is decided again here from nothing (the Fig. 3.3 warm start that
tests/test_pr_fig33.py reproduces, the sweep's position continuation, then the trace) and must
give the stored verdict and fold.
"""

import numpy as np
import pytest

from rollingrobots.ball import ball_maneuver as bm
from rollingrobots.ball.obstacle import branches as obr
from rollingrobots.ball.obstacle import cold_start as ocold
from rollingrobots.ball.obstacle import map_edges as oe


@pytest.fixture(scope="module")
def fam():
    return obr.OffsetFamily(bm.BallManeuver.from_json(kind="tanh"))


def test_line_family_on_the_perpendicular_is_the_offset_family(fam):
    # the same line given explicitly (a direction of another length): the same centres
    lf = oe.LineFamily(fam.man, origin=tuple(fam.p0), direction=tuple(3 * fam.n))
    for s in (-0.2, 0.0, 0.13):
        assert np.allclose(lf.center(s), fam.center(s), rtol=0, atol=1e-15)
        assert np.allclose(lf.at(s).obstacles[0].center, fam.at(s).obstacles[0].center, rtol=0, atol=1e-15)
    # a line along the path moves the centre along e, not n
    along = oe.LineFamily(fam.man, origin=tuple(fam.p0), direction=tuple(fam.e))
    assert abs((np.subtract(along.center(0.1), fam.p0)) @ fam.n) < 1e-15
    with pytest.raises(ValueError, match="direction must be a nonzero 2-vector"):
        oe.LineFamily(fam.man, origin=(0.3, 0.3), direction=(0.0, 0.0))


def test_bad_edges_and_cold_starts_are_refused(fam):
    with pytest.raises(ValueError, match="side = 'up' is out of range"):
        oe.decide_edge("up", (0.3, 0.5), (0.3, 0.55))
    with pytest.raises(ValueError, match="the edge's ends must differ"):
        oe.decide_edge("left", (0.3, 0.5), (0.3, 0.5))
    with pytest.raises(ValueError, match="guess must be one of"):
        ocold.cold_side(fam, 0.0, "left", guess="warm")
    with pytest.raises(ValueError, match="steps must be >= 1"):
        ocold.cold_side(fam, 0.0, "left", steps=0)
    with pytest.raises(ValueError, match="step must be > 0"):
        ocold.kind_switch(fam, 0.0, None, None, step=0.0)
    with pytest.raises(ValueError, match="the bracket's costs do not cross"):
        obr.switch_offset(fam, {}, {}, bracket=((0.0, 1.0), (0.01, 0.5, None)))


def test_stored_edges_cover_every_solved_failed_pair():
    from rollingrobots.ball.obstacle import cost_map as om

    stored = oe.load_edges()
    assert stored is not None, ("data/sweeps/pr-fig3.3/edges.json is missing: "
                                "python -m rollingrobots.ball.obstacle.map_edges --store")
    for side in ("left", "right"):
        want = {(tuple(np.round(a, 9)), tuple(np.round(b, 9)))
                for a, b in om.solved_failed_edges(om.grid_of(om.load_sweep(side)))}
        got = {(tuple(np.round(e["solved"], 9)), tuple(np.round(e["failed"], 9)))
               for e in stored["edges"] if e["side"] == side}
        assert got == want, side
    for e in stored["edges"]:
        assert e["verdict"] in ("fold", "reached", "undecided")
        if e["verdict"] == "fold":
            # the turning point lies on the edge, and the trace moved to it (not a fold at the start)
            assert 0 < e["fold_turning_point_s"] < e["h"]
            assert e["trace_s"][0] == 0.0 and max(e["trace_s"]) == e["fold_turning_point_s"]


def test_one_edge_from_nothing_gives_the_stored_verdict():
    stored = oe.load_edges()
    folds = [e for e in stored["edges"] if e["verdict"] == "fold"]
    if not folds:
        pytest.skip("no stored edge has a fold")
    e = min(folds, key=lambda e: e["seconds"])       # the cheapest fold edge
    got = oe.decide_edge(e["side"], e["solved"], e["failed"])
    assert got["verdict"] == "fold"
    assert abs(got["cost_at_solved"] - e["cost_at_solved"]) < 1e-3 * e["cost_at_solved"]
    # the same fold: the parabola vertex to within the trace's spacing there
    assert abs(got["s_fold"] - e["s_fold"]) <= max(got["fold_spacing"], e["fold_spacing"])
