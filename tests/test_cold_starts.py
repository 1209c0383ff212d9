"""The ball's cold starts land on one extremal whatever the rounding: the guesses of
rollingrobots.ball.obstacle.cold_start.KIND_TURNS (the second kind's two starts on each side) and
rollingrobots.ball.obstacle.course.COLD_TURNS (the obstacle course's cold start).

From the masses at rest, IPOPT's landing among the local solutions is decided at the level of
rounding (the constants' comments give the measurements), so the claims of pr_obstacle_branches
and pr_obstacle_avoidance start from guesses whose masses turn.  Here each such start is solved as
it is and with its guess moved by 1e-12 and 1e-10 relative through the library's own switch
(rollingrobots.perturb, as make test-portable's guess-perturbed configuration): the three solves
must reach one extremal -- the same cost to IPOPT's accuracy and the same net turns of the masses
-- and, for the second kind, the extremal whose turns the start names rather than the other
start's.  A start that rounding could send elsewhere on this machine fails here; make
test-portable checks the chapters' claims that rest on them.
"""

import numpy as np
import pytest

from rollingrobots.ball import ball_maneuver as bm
from rollingrobots.ball import cost_order as CO
from rollingrobots.ball.obstacle import branches as obr
from rollingrobots.ball.obstacle import cold_start as ocold
from rollingrobots.ball.obstacle import course as ocourse
from rollingrobots.perturb import ENV

PERTURBATIONS = ("", "1e-12", "1e-10")
# One local solution reached three times: IPOPT stops at its tolerance (1e-8 on the scaled NLP),
# so the costs agree far better than 1e-6 relative; two extremals of one kind differ by 5 % or
# more (5.526 and 4.791 at s_0) and their masses' net turns by 0.24 turns or more.
SAME_COST_RTOL = 1e-6
SAME_TURNS_ATOL = 0.01


def _landings(monkeypatch, man, N, turns):
    out = []
    for eps in PERTURBATIONS:
        monkeypatch.setenv(ENV, eps)
        sol = man.direct(1.0, N, guess=man.cold_guess(N, turns))
        out.append((sol["cost"], np.array(bm.net_turns(sol["x"].T))))
    return out


def _assert_one_extremal(landings):
    costs = [c for c, _ in landings]
    assert max(costs) - min(costs) <= SAME_COST_RTOL * min(costs), costs
    turns = np.array([n for _, n in landings])
    assert np.max(np.abs(turns - turns[0])) <= SAME_TURNS_ATOL, turns


@pytest.fixture(scope="module")
def fam():
    return obr.OffsetFamily(bm.BallManeuver.from_json(kind="tanh"))


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("k", range(len(ocold.KIND_TURNS)))
def test_second_kind_starts_reach_one_extremal_under_rounding(monkeypatch, fam, side, k):
    # IPOPT at s_0, where cold_side starts (the continuation to s that follows is warm-started)
    s0 = (-1.0 if side == "left" else 1.0) * fam.s_untouched
    landings = _landings(monkeypatch, fam.at(s0), fam.man.direct_intervals, ocold.KIND_TURNS[k])
    _assert_one_extremal(landings)
    # the extremal the start names: its masses turn nearer to this start's turns than the other's
    dist = [float(np.max(np.abs(landings[0][1] - np.array(t)))) for t in ocold.KIND_TURNS]
    assert int(np.argmin(dist)) == k, (landings[0][1], dist)


def test_course_cold_start_reaches_one_extremal_under_rounding(monkeypatch):
    # the mesh whose extremal the course certifies (ball_maneuver.cold_comparison's coarse one; the
    # 300-interval mesh, which only forms the Richardson value, was measured too: COLD_TURNS)
    man = ocourse.maneuver()
    _assert_one_extremal(_landings(monkeypatch, man, man.direct_intervals, ocourse.COLD_TURNS))


def test_pair_start_keeps_the_cheapest_of_the_guess_and_its_copies(fam, monkeypatch):
    # The three starts at s_0 reach one extremal here, so their costs are made to differ: the
    # first copy's solve is marked cheaper by 1, and the continuation must go on from it.
    solve, calls = bm.BallManeuver.direct, []

    def marked(self, mu, intervals=None, guess=None):
        sol = solve(self, mu, intervals, guess)
        calls.append(guess)
        if len(calls) == 2:
            sol = {**sol, "cost": sol["cost"] - 1.0, "marked": True}
        return sol

    monkeypatch.setattr(bm.BallManeuver, "direct", marked)
    c = ocold.cold_side(fam, 0.0, "right", steps=1, copies=2)
    assert c["start_offset"] == fam.s_untouched and len(c["start_costs"]) == 3
    assert CO.cheapest_start(c["start_costs"]) == 1 and c["start"].get("marked")
    assert c["steps_cost"][0] == c["start"]["cost"]
    # the copies are other guesses, moved by COPY_SPREAD relative (zeros at the array's scale)
    x0, x1 = calls[0]["x"], calls[1]["x"]
    assert 0 < np.max(np.abs(x1 - x0)) <= ocold.COPY_SPREAD * np.max(np.abs(x0))
    with pytest.raises(ValueError, match="copies must be >= 0"):
        ocold.cold_side(fam, 0.0, "right", copies=-1)


def test_guess_turns_are_checked(fam):
    with pytest.raises(ValueError, match="turns belong to the 'constant speed' guess"):
        ocold.cold_side(fam, 0.0, "left", guess="desired path", turns=(0.0, 0.0, -1.0))
    with pytest.raises(ValueError, match="turns needs 3 finite entries"):
        fam.man.cold_guess(10, turns=(0.0, np.nan, 1.0))
    g = fam.man.cold_guess(10)                    # the default: the masses at rest
    assert np.array_equal(g["x"][:, :3], np.tile(fam.man.theta_a, (11, 1)))
    assert not np.any(g["x"][:, 3:6])
