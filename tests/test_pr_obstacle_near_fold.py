"""The near right family of pr-obstacle-branches ends in a fold of its own, which the stored
trace steps over.

The stored trace 4 takes one continuation step from s = 0.1755 to 0.2516 and lands on the family
past fold 3 (rollingrobots.ball.obstacle.family_index.split_landings cuts that piece off).  Here
the near family is traced again from the stored switch pair with steps ten times shorter: it
turns at s = 0.1978 (cost 7.49), a fold distinct from fold 3 (s = 0.1946, cost 7.61), and the
determinant of the collocation Jacobian at fixed s changes sign across the turn (the independent
test of a fold, as for the stored folds).  Its own file so that pytest-xdist's loadfile puts it
beside, not after, tests/test_pr_obstacle_branches.py.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from rollingrobots.ball import ball_maneuver as bm
from rollingrobots.ball.obstacle import branches as obr
from rollingrobots.ball.obstacle import branches_cache as obc
from rollingrobots.ball.obstacle.results import branch_lists


def test_near_family_turns_in_its_own_fold_inside_the_stored_step():
    fam = obr.OffsetFamily(bm.BallManeuver.from_json(kind="tanh"))
    cache = obc.load_cache()
    assert cache is not None
    s0 = float(cache["switch_s"])
    res = obr.coarse_start(fam, s0, cache["switch_right_t"], cache["switch_right_y"],
                           cache["switch_right_nu"])
    assert obr.side_of(fam, s0, res)[0] < 0                       # passes right
    # the stored trace's own steps up to s = 0.17, then steps ten times shorter
    up = obr.trace(fam, res.x, res.y, res.p, s0, 0.17, **dict(obr.TRACE_KW, max_steps=40))
    x, y, p = up.solutions[-1]
    fine = obr.trace(fam, x, y, p, up.s[-1], 0.27, tol=obr.TRACE_TOL, ds=0.3, ds_max=1.0,
                     max_nodes=1500, max_steps=120, stop_turns=1, after_turn=3)
    assert len(fine.folds) == 1
    k = fine.folds[0]
    s_turn = obr.fold_parabola_fit(SimpleNamespace(s=fine.s, arclength=fine.arclength), k)
    # the stored step from trace point 121 to 122 spans the turn
    brs = branch_lists(cache)
    near = next(b for b in brs if b["trace"] == 2 and "lands_on" not in b and b["side"] == "right")
    landed = next(b for b in brs if "lands_on" in b)
    assert near["s"][-1] < s_turn < landed["s"][0]
    assert s_turn == pytest.approx(0.1978, abs=1e-3)                # measured 0.19777
    assert fine.cost[k] == pytest.approx(7.49, rel=5e-3)            # measured 7.48995
    # a fold distinct from fold 3, where trace 3 turns
    fold3 = int(cache["fold_index"][2])
    assert abs(s_turn - cache["trace_s"][fold3]) > 2e-3
    assert cache["trace_cost"][fold3] - fine.cost[k] > 0.05
    # the independent test: det of the collocation Jacobian at fixed s changes sign across it
    mesh = np.linspace(fam.man.a, fam.man.b, 500)
    signs = []
    for j in (k - 3, k + 3):
        r = fine.results[j]
        sign, sigma = obr.jacobian_sign_and_sigma(fam, fine.s[j], SimpleNamespace(sol=r.sol, p=r.p),
                                                  mesh)
        signs.append(sign)
    assert signs[0] == -signs[1]
