"""Both sides of the obstacle (pr-obstacle-branches) and the obstacle course (pr-obstacle-course),
issue 12 sections 1-2.

The traced families are stored (data/pr_obstacle_branches.npz) and so is the course's solution
(data/pr_obstacle_course_warm.npz); the chapter re-solves from them.  These tests prove from
nothing, on a representative part, that the pipeline produces them: the course's whole pipeline,
the first continuation steps from the Fig. 3.3 solution (which tests/test_pr_fig33.py reproduces
from nothing), the near family's reference and its first steps from the same solution, and the
continuation through the first fold from a stored point before it.
"""

import numpy as np
import pytest

from rollingrobots.ball import ball_maneuver as bm
from rollingrobots.ball.obstacle import branches as obr
from rollingrobots.ball.obstacle import family_index as ofi
from rollingrobots.ball.obstacle import branches_cache as obc
from rollingrobots.ball.obstacle import course as oc


@pytest.fixture(scope="module")
def fam():
    return obr.OffsetFamily(bm.BallManeuver.from_json(kind="tanh"))


@pytest.fixture(scope="module")
def cache():
    c = obc.load_cache()
    assert c is not None, "the stored cache is missing: python -m rollingrobots.ball.obstacle.branches_cache --store"
    return c


def test_offset_line_by_hand(fam):
    """(OB.1) by hand: the foot of (0.55, 0.4) on the diagonal is (0.475, 0.475), the left normal
    (-1, 1)/sqrt 2, so Fig. 3.3's offset is (0.4 - 0.55)/sqrt 2."""
    np.testing.assert_allclose(fam.p0, [0.475, 0.475], atol=1e-15)
    np.testing.assert_allclose(fam.n, np.array([-1.0, 1.0]) / np.sqrt(2), atol=1e-15)
    assert fam.offset_of((0.55, 0.4)) == pytest.approx(-0.15 / np.sqrt(2), abs=1e-15)
    np.testing.assert_allclose(fam.center(fam.offset_of((0.55, 0.4))), (0.55, 0.4), atol=1e-15)
    with pytest.raises(ValueError, match="moves one obstacle"):
        obr.OffsetFamily(oc.maneuver())


def test_rhs_s_derivative_against_a_wider_difference(fam, cache):
    """The family's d rhs / ds (central difference, h = 1e-6) against a fourth-order difference
    with h = 1e-3 built from the problem's rhs directly (shares the rhs, not the differencing)."""
    t, y, nu = cache["offset2_left_t"], cache["offset2_left_y"], cache["offset2_left_nu"]
    s = float(cache["figure_offsets"][2])
    f = fam.family()
    _, _, dfds = f.fun_jac(t, y, nu, s)
    zd = fam.man.z_d(t)
    h = 1e-3
    r = [fam.at(s + k * h).problem(1.0).rhs(y, zd) for k in (-2, -1, 1, 2)]
    ref = (r[0] - 8 * r[1] + 8 * r[2] - r[3]) / (12 * h)
    assert np.max(np.abs(ref)) > 1.0                # the obstacle does pull on the costate
    assert np.max(np.abs(dfds - ref)) < 1e-5 * np.max(np.abs(ref))


def test_collocation_det_sign_on_bratu():
    """The fold check on a problem with a known fold: y'' + lambda e^y = 0, y(0) = y(1) = 0 has two
    solutions for lambda < 3.5138 (exact: y(1/2) = 2 ln cosh(theta/4), theta = sqrt(2 lambda)
    cosh(theta/4)); on one mesh the collocation Jacobian's determinant has opposite signs on the
    two branches, and the same sign at two points of one branch."""
    from scipy.integrate import solve_bvp
    from scipy.optimize import brentq

    def make(lam):
        def fun(x, y):
            return np.vstack([y[1], -lam * np.exp(y[0])])

        def fj(x, y):
            J = np.zeros((2, 2, x.size))
            J[0, 1] = 1.0
            J[1, 0] = -lam * np.exp(y[0])
            return J
        return fun, fj

    def bc(ya, yb):
        return np.array([ya[0], yb[0]])

    def bj(ya, yb):
        return np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [1.0, 0.0]])

    x = np.linspace(0, 1, 41)
    signs = {}
    for lam in (1.5, 2.0):
        fun, fj = make(lam)
        for branch, a in (("lower", 0.1), ("upper", 3.0)):
            r = solve_bvp(fun, bc, x, np.vstack([a * np.sin(np.pi * x), a * np.pi * np.cos(np.pi * x)]),
                          fun_jac=fj, bc_jac=bj, tol=1e-8)
            theta = brentq(lambda th: th - np.sqrt(2 * lam) * np.cosh(th / 4), *((0.1, 4.0) if branch == "lower"
                                                                                 else (4.0, 30.0)))
            assert r.sol(0.5)[0] == pytest.approx(2 * np.log(np.cosh(theta / 4)), rel=1e-5)
            signs[lam, branch] = obr.collocation_det_sign(fun, bc, fj, bj, x, r.sol(x), np.zeros(0))
    assert signs[1.5, "lower"][0] == signs[2.0, "lower"][0] == -signs[1.5, "upper"][0] == -signs[2.0, "upper"][0]
    assert all(v[1] > 0 for v in signs.values())


def test_permutation_sign_against_numpy():
    rng = np.random.default_rng(1)
    for _ in range(20):
        perm = rng.permutation(7)
        assert obr._perm_sign(perm) == round(np.linalg.det(np.eye(7)[perm]))


def test_stored_trace_has_both_sides_and_the_folds(cache):
    """The cache as traced: both sides and the family through the obstacle, the left family's fold
    and the second turn after it; the sides on their sides, the middle inside the obstacle; the
    near family (trace 2) passes right and reaches across the straight path (s < 0)."""
    s, code, tid = cache["trace_s"], cache["trace_branch"], cache["trace_id"]
    assert set(code.tolist()) == {0, 1, 2}
    assert set(tid.tolist()) == {0, 1, 2}
    folds = cache["fold_index"]
    assert folds.size >= 2 and np.all(tid[folds[:2]] == 0)
    clear = cache["trace_min_clearance"]
    assert np.all(clear[folds[0] + 1:folds[1]] < 0)                       # the middle crosses the obstacle
    i0 = int(cache["start_index"])
    assert clear[i0] > 0.05                                               # Fig. 3.3 avoids it
    assert s.min() < -0.35 and s.max() > 0.35                             # carried until it stops touching
    assert np.max(cache["trace_residual"]) <= 1.01 * float(cache["trace_tol"])
    i = int(cache["near_start_index"])
    assert tid[i] == 2 and s[i] == pytest.approx(-float(cache["s0"]), abs=1e-12)
    assert code[i] == 2 and clear[i] > 0.05                               # the mirrored reference passes right
    near = tid == 2
    assert s[near].min() < -0.05 < 0.05 < s[near].max()                   # across the straight path


def test_family_ending_free_is_the_near_family_by_its_trace(fam, cache):
    """``family_ending_free(..., "right", leaving="left")`` on the JSON's ``branches`` is the last
    piece of trace 2 (where the near right family's trace, past its landing on the family past
    fold 3, ends) in the cache's own arrays, ending at s = 0.4 (rho +
    4 eps = 0.2 + 4 * 0.05 by hand); no left family ends at the other free end (the left family's
    trace starts there), and a bad side names the valid ones."""
    from rollingrobots.ball.obstacle.results import branch_lists

    brs = [{k: br[k] for k in ("side", "s", "cost", "min_clearance")} for br in branch_lists(cache)]
    near = obr.family_ending_free(fam, brs, "right", leaving="left")
    last = int(np.flatnonzero(cache["trace_id"] == 2)[-1])
    assert near["s"][-1] == pytest.approx(0.4, abs=1e-12)
    assert near["cost"][-1] == cache["trace_cost"][last] and near["s"][-1] == cache["trace_s"][last]
    with pytest.raises(LookupError, match="0 left families end at s = -0.4"):
        obr.family_ending_free(fam, brs, "left", leaving="right")
    with pytest.raises(ValueError, match="side = 'up'"):
        obr.family_ending_free(fam, brs, "up", leaving="left")


def test_stored_switch_pair_costs_the_same_on_opposite_sides(fam, cache):
    """Re-solved at tolerance 1e-6 from the stored arrays at the stored switch offset: one solution
    passes left, one right, and their costs agree to the secant iteration's 1e-9 (the re-solve from
    the stored, subsampled mesh moves a cost by about the collocation error, so the bound is 1e-6);
    a little to either side the other side is cheaper (the costs do cross there)."""
    s = float(cache["switch_s"])
    assert np.isfinite(s)
    out = {}
    for side in ("left", "right"):
        k = f"switch_{side}"
        res = fam.solve_at(s, cache[f"{k}_t"], cache[f"{k}_y"], cache[f"{k}_nu"])
        out[side] = (fam.at(s).cost(res), obr.side_of(fam, s, res)[0], res)
    assert out["left"][1] > 0.05 and out["right"][1] < -0.05
    assert out["left"][0] == pytest.approx(out["right"][0], rel=1e-6)
    ds = 0.01
    g = {}
    for d in (-ds, ds):
        g[d] = [fam.at(s + d).cost(fam.solve_at(s + d, out[side][2].x, out[side][2].y, out[side][2].p))
                for side in ("left", "right")]
    # the obstacle moving left (s up) makes the left path costlier: left cheaper below, right above
    assert g[-ds][0] < g[-ds][1] and g[ds][0] > g[ds][1]


@pytest.mark.ledger("pr", "(3.65)")
def test_continuation_from_fig33_lands_on_the_stored_family(fam, cache):
    """From nothing but the Fig. 3.3 solution (reproduced from nothing by test_pr_fig33.py): the
    first three pseudo-arclength steps in s reach the stored trace's points (s and cost; the
    stored trace was made by the same steps, so this shows the cache is what the pipeline gives)."""
    man = fam.man
    warm = bm.load_warm("tanh")
    s0 = fam.offset_of(man.obstacles[0].center)
    start = obr.coarse_start(fam, s0, warm["t"], warm["y"], warm["nu"])
    tr = obr.trace(fam, start.x, start.y, start.p, s0, -float(cache["trace_s"][0]), folds_before_stop=2,
                   max_steps=2, stop_after=True, **obr.TRACE_KW)
    i0 = int(cache["start_index"])
    assert len(tr.s) >= 3 and tr.s[-1] > s0 + 0.005            # the obstacle did move
    np.testing.assert_allclose(tr.s, cache["trace_s"][i0:i0 + len(tr.s)], rtol=0, atol=1e-6)
    np.testing.assert_allclose(tr.cost, cache["trace_cost"][i0:i0 + len(tr.s)], rtol=1e-7)


def test_near_family_from_the_mirrored_reference(fam, cache):
    """Trace 4 from nothing but the stored Fig. 3.3 solution (reproduced from nothing by
    test_pr_fig33.py): the height continuation down to no obstacle and the radius continuation at
    the mirrored centre (rollingrobots.ball.obstacle.branches_cache.near_reference, at the traces' tolerance) reach
    the stored reference -- its offset is -s0 (the mirror image (0.4, 0.55) of (0.55, 0.4), by
    hand), its cost and the costs recorded along the radius continuation are the stored ones, and
    it passes right -- and
    the first two pseudo-arclength steps each way reach the stored trace's points (the stored trace
    was made by the same steps, so this shows that the cache is what the pipeline gives)."""
    warm = bm.load_warm("tanh")
    start = obr.starting_solution(fam, warm)
    ref = obc.near_reference(fam, start, warm)
    i = int(cache["near_start_index"])
    np.testing.assert_allclose(ref["maneuver"].obstacles[0].center, (0.4, 0.55), atol=1e-15)
    assert ref["s"] == pytest.approx(float(cache["near_reference_s"]), abs=1e-12)
    res = ref["result"]
    assert fam.at(ref["s"]).cost(res) == pytest.approx(cache["trace_cost"][i], rel=1e-7)
    np.testing.assert_allclose([r.cost for r in ref["path"] if r.accepted], cache["near_reference_radius_cost"],
                               rtol=1e-7)
    assert obr.side_of(fam, ref["s"], res)[0] < -0.05
    free = obc.near_free_end(fam, start)
    for goal, sl in ((free, slice(i, i - 3, -1)), (-free, slice(i, i + 3))):
        kw = dict(obc.NEAR_KW, max_steps=1, stop_after=True)
        tr = obr.trace(fam, res.x, res.y, res.p, ref["s"], goal, **kw)
        assert len(tr.s) >= 3 and abs(tr.s[-1] - ref["s"]) > 0.005      # the obstacle did move
        np.testing.assert_allclose(tr.s[:3], cache["trace_s"][sl], rtol=0, atol=1e-6)
        np.testing.assert_allclose(tr.cost[:3], cache["trace_cost"][sl], rtol=1e-7)


def test_continuation_turns_at_the_stored_fold(fam, cache):
    """From the stored point three steps before the first fold, the continuation turns (a sign
    change of ds/d(arclength)) at the stored fold: the five-point parabola's vertex within 1e-3."""
    from types import SimpleNamespace

    s_start = float(cache["prefold0_s"])
    res = fam.solve_at(s_start, cache["prefold0_t"], cache["prefold0_y"], cache["prefold0_nu"], tol=obr.TRACE_TOL)
    i = int(cache["fold_index"][0])
    direction = np.sign(cache["trace_s"][i] - s_start)
    # towards the fold; stopped two points after the first turn of s
    tr = obr.trace(fam, res.x, res.y, res.p, s_start, s_start + direction, stop_turns=1, after_turn=2,
                   max_steps=15, **obr.TRACE_KW)
    assert len(tr.folds) >= 1
    s_fold = obr.fold_parabola_fit(SimpleNamespace(s=tr.s, arclength=tr.arclength), tr.folds[0])
    stored = obr.fold_parabola_fit(SimpleNamespace(s=cache["trace_s"].tolist(),
                                                   arclength=cache["trace_arclength"].tolist()), i)
    assert s_fold == pytest.approx(stored, abs=1e-3)
    assert direction * (s_fold - s_start) > 0.002               # it did travel to the fold


def test_course_pipeline_from_nothing_reaches_the_recorded_first_steps():
    """The course's pipeline from nothing -- direct transcription at obstacle height 0 (IPOPT),
    costate from its multipliers, solve_bvp at mu = 0 and mu = 0.1 -- reaches the costs recorded
    when the stored course solution was computed (data/pr_obstacle_course_warm.npz holds the whole
    record, to mu = 1).  A representative part: the full run takes about 14 minutes on this
    shared machine; the chapter re-solves the stored full-height solution and checks it."""
    from rollingrobots.ball import ball_control
    from rollingrobots.continuation import natural_parameter

    man = oc.maneuver()
    warm = oc.load_warm()
    recorded = {round(r.mu, 6): r.cost for r in warm["path"] if r.accepted}
    ball_control.derive_model(3)
    d0 = man.direct(0.0)
    y0 = np.vstack([d0["x"].T, d0["lambda"].T])
    guess = (d0["t"], y0, man.nu_estimate(0.0, y0[:, -1]))
    _, path = natural_parameter(man.corrector, guess, 0.0, 0.1, step=1.0, max_step=1.0)   # one step, as recorded
    got = {round(r.mu, 6): r.cost for r in path if r.accepted}
    assert set(got) == {0.0, 0.1}
    for mu, cost in got.items():
        assert cost == pytest.approx(recorded[mu], rel=2e-7)     # the record has 8 significant digits
    assert got[0.1] > 1.2 * got[0.0]                              # the obstacles did push the path


@pytest.mark.ledger("pr", "(3.45)")
def test_course_stored_solution_threads_the_gap_and_turns_twice():
    """The stored course solution re-solved at full height: it passes between A and B, turns left
    into the gap and right around C, and keeps clear of all three (the sigmoid (3.46))."""
    from rollingrobots.ball import ball_maneuver as bm_

    man = oc.maneuver()
    out = man.solve(warm=oc.load_warm())
    v = bm_.verify(man, out, integrations=False)
    z = out["result"].sol(np.linspace(man.a, man.b, 2001))[13:15].T
    g = oc.gap_and_turns(man, z)
    assert g["threads_gap"] and g["gap_clearance"] > 0.03
    assert [np.sign(t["l"]) for t in g["turns"]] == [1.0, -1.0]
    assert min(v["min_clearance"]) > 0.03 and len(v["min_clearance"]) == 3
    assert v["max_abs_H_u"] < 1e-6


def test_bad_obstacle_settings_are_refused():
    from rollingrobots import catalogue

    for name, bad in (("obstacle_radius", 0.0), ("obstacle_radius", 1.5), ("obstacle_height", -1.0),
                      ("obstacle_x", 5.0), ("obstacle_y", -3.0)):
        with pytest.raises(ValueError, match=rf"{name} = .* is out of range \(valid range: "):
            catalogue.validate("pr-obstacle-branches", {name: bad})
    assert catalogue.validate("pr-obstacle-branches", {"obstacle_x": 0.6}) == {"obstacle_x": 0.6}


def test_joined_traces_by_hand():
    """Two traces from one point as one (rollingrobots.ball.obstacle.branches_cache.joined): the first reversed
    without its start, then the second; arclength negative along the first; a turning point of
    each re-indexed (by hand: back turns at its index 2 of 4 -> joined index 1, fwd at 1 -> 4)."""
    def tr(s, folds):
        n = len(s)
        return obr.Trace(s=list(s), cost=[10 * v for v in s], arclength=list(range(n)), lateral=[0.0] * n,
                         min_clearance=[0.0] * n, residual=[0.0] * n, nodes=[1] * n, solutions=list(s),
                         folds=folds, fold_parabola=[s[f] + 0.5 for f in folds], seconds=1.0, results=list(s))

    back = tr([0.0, -1.0, -2.0, -1.5], [2])
    fwd = tr([0.0, 1.0, 2.0, 1.5], [2])
    j = obc.joined(back, fwd)
    assert j.s == [-1.5, -2.0, -1.0, 0.0, 1.0, 2.0, 1.5]
    assert j.arclength == [-3, -2, -1, 0, 1, 2, 3]
    assert j.folds == [1, 5] and [j.s[f] for f in j.folds] == [-2.0, 2.0]
    assert j.fold_parabola == [-1.5, 2.5] and j.seconds == 2.0
    assert j.results == j.s and j.cost == [10 * v for v in j.s]


def _toy_family(n: int = 61):
    """The critical points of J(x; s) = x^4/4 - x^2/2 - s x traced in x in [-1.6, 1.6]: s = x^3 - x,
    folds where ds/dx = 3 x^2 - 1 = 0 (x = -+1/sqrt 3), index 1 where J'' = 3 x^2 - 1 < 0 (by
    hand: the middle branch is the local maximum), cut at the folds as branch_lists cuts a trace."""
    x = np.linspace(-1.6, 1.6, n)
    s = x**3 - x
    folds = obr.turning_points(s)
    cuts = [0] + folds + [n - 1]
    fams = [{"side": "left", "index": list(range(a, b + 1)), "s": s[a:b + 1].tolist(),
             "cost": (x[a:b + 1] ** 4 / 4 - x[a:b + 1] ** 2 / 2 - s[a:b + 1] * x[a:b + 1]).tolist()}
            for a, b in zip(cuts[:-1], cuts[1:])]
    return x, s, folds, fams


def test_index_propagation_rule_on_a_fold_pair_by_hand():
    """The rule of family_indices on a family whose index is known by hand (_toy_family): read
    at the planned point of each piece (index_points: at least INDEX_FOLD_DISTANCE points from
    its folds), propagated along it, the index is J'''s count at every traced point except the
    folds themselves (where J'' = 0), and the fold check passes; one wrong count raises."""
    x, s, folds, fams = _toy_family()
    assert len(folds) == 2 and len(fams) == 3
    positions = {f"p{k}": (p, float(s[p])) for k, p in enumerate((1, folds[0] + 1, folds[1] + 1))}
    plan = ofi.index_points(fams, folds, positions)
    counted = []
    for pt in plan:
        q = pt["walk"][-1] if pt["walk"] else int(pt["position"])
        assert min(abs(q - f) for f in folds) >= ofi.INDEX_FOLD_DISTANCE
        counted.append(int(3 * x[q] ** 2 - 1 < 0))
    assert counted == [0, 1, 0]
    checks = ofi.fold_index_changes(fams, folds, counted)
    assert [c["change"] for c in checks] == [1, -1] and [c["families"] for c in checks] == [[0, 1], [1, 2]]
    for br, i in zip(fams, counted):
        inner = [p for p in br["index"] if p not in folds]
        assert all(int(3 * x[p] ** 2 - 1 < 0) == i for p in inner)
    with pytest.raises(ofi.FoldIndexError, match="index 1 before, 3 after"):
        ofi.fold_index_changes(fams, folds, [0, 1, 3])


def test_index_plan_on_the_stored_families(cache):
    """Where family_indices reads the index of each stored family (no solving): a member at least
    INDEX_FOLD_DISTANCE traced points from the family's fold(s), or the family's farthest point
    when it is shorter (the two stubs past a turn, 3 points), and the switch pair placed on the
    left family before its fold and on the near right family (trace 3) -- by hand from the cache."""
    from rollingrobots.ball.obstacle.results import branch_lists

    brs = branch_lists(cache)
    folds = [int(i) for i in cache["fold_index"]]
    s = float(cache["switch_s"])
    cost = 16.5004067                                      # tests/expected: switch_cost_left
    jl, pl = ofi.place_member(brs, "left", s, cost)
    jr, pr = ofi.place_member(brs, "right", s, cost)
    assert (brs[jl]["trace"], brs[jl]["index"][-1]) == (0, folds[0])
    assert brs[jr]["trace"] == 2 and brs[jr]["index"][0] == folds[3]
    plan = ofi.index_points(brs, folds, ofi.stored_positions(cache),
                            {jl: ("switch_left", pl), jr: ("switch_right", pr)})
    # eight pieces, seven readings: the near family's last piece lands on the family past fold 3
    assert len(brs) == 8 and len(plan) == 7 and [pt["family"] for pt in plan] == [0, 1, 2, 3, 4, 5, 6]
    for pt in plan:
        br = brs[pt["family"]]
        q = pt["walk"][-1] if pt["walk"] else pt["position"]
        ends = [f for f in (br["index"][0], br["index"][-1]) if f in folds]
        farthest = max(min(abs(p - f) for f in ends) for p in br["index"])
        assert min(abs(q - f) for f in ends) >= min(ofi.INDEX_FOLD_DISTANCE, farthest)
    assert [pt["key"] for pt in plan][:2] == ["switch_left", "middle"] and plan[-1]["key"] == "switch_right"
    # the fold check joins the families a fold cuts a trace into
    checks = ofi.fold_index_changes(brs, folds, [0, 1, 2, 0, 1, 2, 1, 1])
    assert [c["families"] for c in checks] == [[0, 1], [1, 2], [3, 4], [5, 6]]


def test_near_family_trace_lands_on_the_family_past_fold_3(cache):
    """Trace 4 (the near right family) steps from s = 0.1755 to 0.2516 in one continuation step
    and from there runs on the extremals trace 3 traced past fold 3: branch_lists cuts its last
    piece off with lands_on = that family, so the index read on the near family (at the switch)
    is not carried to them.  Checked from the cache's arrays: each landed point's cost against
    the family past fold 3 interpolated in s (where it was traced), and the points before the
    step outside that family's range."""
    from rollingrobots.ball.obstacle.results import branch_lists

    brs = branch_lists(cache)
    folds = [int(i) for i in cache["fold_index"]]
    past3 = next(j for j, b in enumerate(brs) if b["index"][0] == folds[2])
    landed = [b for b in brs if "lands_on" in b]
    assert len(landed) == 1 and landed[0]["lands_on"] == past3 and landed[0]["trace"] == 2
    near = next(b for b in brs if b["trace"] == 2 and b["index"][-1] == landed[0]["index"][0] - 1)
    assert near["index"][0] == folds[3] and near["s"][-1] < min(brs[past3]["s"])
    s3, c3 = np.asarray(brs[past3]["s"]), np.asarray(brs[past3]["cost"])
    order = np.argsort(s3)
    inside = [(s, c) for s, c in zip(landed[0]["s"], landed[0]["cost"]) if s <= s3.max()]
    assert len(inside) >= 4
    for s, c in inside:
        assert abs(np.interp(s, s3[order], c3[order]) - c) <= ofi.FAMILY_MATCH_RTOL * c
    assert landed[0]["s"][-1] == pytest.approx(0.4, abs=1e-12)


def test_kkt_inertia_equals_the_null_space_count():
    """rollingrobots.reduced_hessian.inertia_kkt (the KKT matrix's banded eigenvalues, shifted by
    the number of constraints) against inertia (an SVD basis of ker J_g) on random symmetric
    H_L and sparse full-rank J_g: the same (negative, zero, positive), by Sylvester's law; and
    the oscillator's transcription on 40 intervals, index k for k pi < T (hand)."""
    import casadi as ca

    from rollingrobots import reduced_hessian as rh

    rng = np.random.default_rng(0)
    for _ in range(30):
        n = int(rng.integers(5, 40))
        m = int(rng.integers(0, n - 1))
        A = rng.normal(size=(n, n))
        J = rng.normal(size=(m, n)) * (rng.random((m, n)) < 0.4)
        J[np.arange(m), rng.permutation(n)[:m]] += 3.0
        assert rh.inertia_kkt(A + A.T, J) == rh.inertia(A + A.T, J)
    x, u = ca.SX.sym("x", 1), ca.SX.sym("u", 1)
    for T, k in ((2.5, 0), (4.5, 1), (8.0, 2)):
        d = rh.trapezoidal(f=u, L=(u**2 - x**2) / 2, x=x, u=u, t=np.linspace(0.0, T, 41),
                           X=np.zeros((41, 1)), U=np.zeros((41, 1)), x_start=[0.0], x_end=[0.0])
        assert rh.inertia_kkt(d["H_L"], d["J_g"])[0] == k
    with pytest.raises(ValueError, match="rank deficient"):
        rh.inertia_kkt(np.eye(3), np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]))


@pytest.mark.slow
def test_maslov_count_agrees_with_the_reduced_hessian_on_the_stub_of_trace_4(fam, cache):
    """The short piece of trace 4 before its fold (read at prefold3, one traced point re-solved):
    the Jacobi fields' Maslov count (direct_index's second_order) and the reduced Hessian on 75
    and 150 intervals share only the problem and must give the same index (the Morse index
    theorem); the focal time is simple and its crossing has the Legendre sign (-1 scanning
    backward).  The rank test counted 3 here (multiplicity of nearly parallel fields)."""
    from rollingrobots.ball.obstacle.results import branch_lists

    brs = branch_lists(cache)
    folds = [int(i) for i in cache["fold_index"]]
    positions = ofi.stored_positions(cache)
    plan = [p for p in ofi.index_points(brs, folds, positions) if p["key"] == "prefold3"]
    assert len(plan) == 1
    q0 = positions["prefold3"][0]
    res = fam.solve_at(float(cache["trace_s"][q0]), cache["prefold3_t"], cache["prefold3_y"],
                       cache["prefold3_nu"])
    s = float(cache["trace_s"][q0])
    for q in plan[0]["walk"]:
        s = float(cache["trace_s"][q])
        res = fam.solve_at(s, res.x, res.y, res.p)
    res.mu = 1.0
    cert = ofi.direct_index(fam.at(s), res)
    counts = [m["negative"] for m in cert["reduced_hessian"]]
    assert counts[0] == counts[1] and all(m["zero"] == 0 for m in cert["reduced_hessian"])
    assert cert["second_order"]["morse_index"] == counts[0]
    assert set(cert["maslov"]["multiplicities"]) <= {1} and set(cert["maslov"]["directions"]) <= {-1}
    assert cert["maslov"]["isotropy"] < 1e-9


def test_eliminated_inertia_equals_the_kkt_inertia_on_a_saddle(fam, cache):
    """The reduced Hessian's inertia that family_index.direct_index reads (second_order's
    elimination of the states: eigenvalues of Z^T H_L Z, Z orthonormal) against the KKT matrix's
    (rollingrobots.reduced_hessian.inertia_kkt, Sylvester's law): the same counts on the
    transcription of the stored member halfway between folds 1 and 2 (index 1: the family
    between those folds is a saddle of the traced kind), sampled on 75 intervals."""
    from scipy.interpolate import CubicSpline

    from rollingrobots.ball.obstacle import second_order as bso
    from rollingrobots import reduced_hessian as rh

    s = float(cache["middle_s"])
    man = fam.at(s)
    t = np.linspace(man.a, man.b, 76)
    Y = CubicSpline(cache["middle_t"], cache["middle_y"], axis=1)(t)
    d = {"t": t, "x": Y[:bso.NX].T, "u": man.problem(1.0).control(Y, man.z_d(t)).T}
    h = bso._transcription_sparse(man, d, 1.0)
    elim = bso._inertia_eliminated(h["H_L"], h["J_g"], h["state_rows"], h["state_columns"])
    kkt = rh.inertia_kkt(h["H_L"].toarray(), h["J_g"].toarray())
    assert elim == kkt
    assert elim[0] == 1 and elim[1] == 0
