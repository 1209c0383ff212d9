"""Putkaradze & Rogers Fig. 3.3 (seed 000): the ball avoids an obstacle (issue 5).

Re-solves from the stored warm start (data/pr_ball_obstacles_warm.npz) for both obstacle functions
and checks the solution; the whole pipeline from nothing runs here too (issue 10 item 1, about
40 s for both obstacle functions); the pseudo-arclength variant is marked slow (``make test-slow``).
Tolerances as in tests/expected/pr_obstacle_avoidance.json (solve_bvp at 1e-6 relative).
"""

import numpy as np
import pytest

from rollingrobots.ball import ball_maneuver as bm


@pytest.fixture(scope="module", params=["tanh", "relu4"])
def solved(request):
    man = bm.BallManeuver.from_json(kind=request.param)
    warm = bm.load_warm(request.param)
    assert warm is not None, "the stored warm start is missing: run `make reproduce-slow`"
    out = man.solve(warm=warm)
    return man, out, bm.verify(man, out)


@pytest.mark.ledger("pr", "Fig. 3.3", ids="tanh")
def test_boundary_conditions_and_rest_to_rest(solved):
    """The solver's own conditions (3.37), (3.38), evaluated by the same generated functions that
    solve_bvp imposed: this guards the wiring (targets, end state), not the derivation."""
    man, out, v = solved
    assert v["bc_residual"] < 1e-10
    assert v["max_bvp_residual"] <= 1.01 * man.bvp_tol
    np.testing.assert_allclose(v["z_final"], man.z_b, atol=1e-10)
    assert v["final_speed"] < 1e-10
    y0 = out["result"].y[:, 0]
    np.testing.assert_allclose(y0[:15], man.targets[:15], atol=1e-12)


@pytest.mark.ledger("pr", "Fig. 3.3", ids="tanh")
def test_H_u_vanishes_with_the_hand_written_dynamics(solved):
    assert solved[2]["max_abs_H_u"] < 1e-6


def test_costate_reintegration(solved):
    """Shares the generated costate right-hand side with the solver (it checks the collocation,
    not the derivation of lambda' = -H_x^T, which pr-ball-controlled checks by central differences)."""
    assert solved[2]["costate_reintegration_error"] < 1e-5


@pytest.mark.ledger("pr", "Fig. 3.3", ids="tanh")
def test_uncontrolled_ball_reproduces_the_path(solved):
    assert solved[2]["resimulation_error"] < 1e-6


def test_physics_holds(solved):
    man, out, v = solved
    assert v["min_normal_force"] > 0
    assert v["quaternion_norm_drift"] < 1e-8
    q_b = out["result"].y[6:10, -1]
    assert np.linalg.norm(q_b - np.asarray(man.q_a)) > 0.1       # the versor did turn: the drift bound is not trivial


@pytest.mark.ledger("pr", "(3.47)", ids="relu4")
def test_clearance_depends_on_the_obstacle_function(solved):
    man, out, v = solved
    if man.obstacles[0].kind == "tanh":
        assert v["min_clearance"][0] > 0
    else:                         # ReLU^4 vanishes to fourth order at the boundary: a shallow incursion
        assert -0.1 < v["min_clearance"][0] < 0


@pytest.mark.ledger("pr", "Fig. 3.3", ids="tanh")
def test_cost_agrees_with_the_direct_method(solved):
    """The direct method warm-started from the indirect solution (so it checks the cost, not which
    optimum); its model is the same SymPy derivation translated to CasADi, not the generated code.
    The cold start, which does not start from the indirect solution, is in the chapter's key numbers."""
    man, out, v = solved
    J = man.cost(out["result"])
    d = bm.direct_comparison(man, out)
    assert d["cost_direct"] == pytest.approx(J, rel=5e-3)
    # both meshes on the indirect solution's extremal (GC paths 1.5e-4 and 1.7e-4 radii apart
    # measured, the O(h^2) error), so the Richardson value exists and lands on J
    assert d["direct_meshes_same_extremal"] and d["max_z_difference_direct_meshes"] < 1e-3
    assert d["cost_direct_extrapolated"] == pytest.approx(J, rel=1e-4)


def test_mesh_refinement(solved):
    """The same solver at 100 times the tolerance, from every fourth node: a convergence check."""
    m = bm.mesh_refinement(solved[0], solved[1])
    assert abs(m["cost_loose"] - m["cost_tight"]) < 1e-5 * m["cost_tight"]


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError, match="obstacle kind"):
        bm.BallManeuver.from_json(kind="gauss")
    with pytest.raises(ValueError, match="not at rest"):
        bm.BallManeuver.from_json(theta_a=[0.3, -1.5707963267948966, -1.5707963267948966])
    with pytest.raises(ValueError, match="unknown maneuver setting"):
        bm.BallManeuver.from_json(horizon=3)


@pytest.mark.parametrize("kind", ["tanh", "relu4"])
@pytest.mark.ledger("pr", "(3.46)", ids="tanh")
@pytest.mark.ledger("pr", "Fig. 3.3")
@pytest.mark.ledger("pr", "(3.47)", ids="relu4")
def test_whole_pipeline_from_nothing_reaches_the_stored_solution(kind):
    """Issue 10 item 1: CI runs the pipeline from nothing -- direct warm start at obstacle height 0,
    costate from the IPOPT multipliers, continuation in the height with solve_bvp -- and checks that
    it reaches the solution the chapter re-solves from the stored cache data/pr_ball_obstacles_warm.npz
    (so the cache is what the pipeline produces, not evidence of its own).

    Tolerances: both ends are solve_bvp solutions at relative tolerance 1e-6 that converge to the
    same collocation solution (measured: cost 4e-10, state 3e-10, costate 4e-9, nu 3e-9 relative,
    tanh); the bounds (cost 1e-7, state 1e-6, costate and nu 1e-5 relative to their largest
    entry) stay far below the difference between the two obstacle functions' solutions and allow
    for other platforms' floating point.  What this does not cover: both ends use the same generated
    right-hand side, so an error in the generated (3.65) would be reproduced; the chapter's checks
    (H_u with the hand-written (2.3), re-simulation) cover that.  About 15 s (tanh) and 22 s (relu4).
    """
    man = bm.BallManeuver.from_json(kind=kind)
    out = man.solve()
    cached = bm.BallManeuver.from_json(kind=kind).solve(warm=bm.load_warm(kind))
    d = bm.pipeline_vs_stored(man, out, cached)
    assert d["continuation_steps"] >= 3              # the continuation did move the obstacle height
    assert out["path"][0].mu == 0 and out["path"][-1].mu == 1
    assert d["relative_cost_difference"] < 1e-7
    assert d["max_rel_state_difference"] < 1e-6
    assert d["max_rel_costate_difference"] < 1e-5
    assert d["max_rel_nu_difference"] < 1e-5
    # the obstacle moved the solution: at mu = 0 (plain tracking) the cost is lower (5.20 against
    # 9.68 for tanh, 5.67 for relu4)
    assert out["path"][0].cost < 0.95 * d["cost_pipeline"]


@pytest.mark.slow
def test_pseudo_arclength_continuation_reaches_the_same_solution():
    for kind in ("tanh", "relu4"):
        man = bm.BallManeuver.from_json(kind=kind)
        out = man.solve(method="arclength")
        warm = man.solve(warm=bm.load_warm(kind))
        assert man.cost(out["result"]) == pytest.approx(man.cost(warm["result"]), rel=1e-6)


# --- second order: which of the extremals are minima (lib/rollingrobots/ball/obstacle/second_order.py) ---


def test_the_costate_along_the_versor_is_invisible(solved):
    """Why the Jacobi fields are taken in the chart of the unit sphere: (3.65) depends on
    lambda_q only through its part tangent at q (q' = Q(q) Omega / 2 with Q(q)^T q = 0), so
    adding c q to lambda_q leaves x' unchanged at every node, and the Jacobian maps the gauge field
    (0, (0, q, 0)) to its own time derivative (0, (0, q', 0)): a Jacobi field with dx = 0, which
    makes det dx/dlambda(0) vanish identically in R^15.  By hand: the rhs at a shifted costate,
    the Jacobian against the field's derivative, to rounding."""
    from rollingrobots.ball.obstacle import second_order as bso

    man, out, _ = solved
    res = out["result"]
    prob = man.problem(1.0)
    t = np.linspace(man.a, man.b, 7)
    y = res.sol(t)
    shifted = y.copy()
    shifted[15 + 6:15 + 10] += 0.3 * y[6:10]
    zd = man.z_d(t)
    np.testing.assert_allclose(prob.rhs(shifted, zd)[:15], prob.rhs(y, zd)[:15], rtol=0, atol=1e-10)
    J = prob.jacobian(y, zd)
    gauge = np.zeros_like(y)
    gauge[15 + 6:15 + 10] = y[6:10]
    d_gauge = np.zeros_like(y)
    d_gauge[15 + 6:15 + 10] = prob.rhs(y, zd)[6:10]
    np.testing.assert_allclose(np.einsum("ijn,jn->in", J, gauge), d_gauge, rtol=0, atol=1e-9)
    # the chart: an orthonormal basis of q^perp at every node
    for q in y[6:10].T:
        Q = bso.tangent_basis(q)
        np.testing.assert_allclose(Q.T @ Q, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(Q.T @ q, 0.0, atol=1e-14)


@pytest.fixture(scope="module")
def certificates(solved):
    from rollingrobots.ball.obstacle import second_order as bso

    man, out, _ = solved
    return man, bso.certificate(man, out["result"])


@pytest.mark.ledger("pr", "Fig. 3.3", ids="tanh")
def test_the_extremal_is_a_local_minimum_by_both_checks(certificates):
    """The continuation's extremal of each obstacle function: strict Legendre (H_uu = diag(gamma),
    least eigenvalue min gamma), no focal time of the end condition (3.38) past the search's
    uncertified arc, so Morse index 0; and the independent check, the reduced Hessian of the
    trapezoidal transcription at IPOPT's solution on 75 and 150 intervals, has no negative (and no
    zero) eigenvalue on either mesh.  The flat end (without the Hessian of nu . psi) is computed
    beside it; the KKT residual says the direct solutions are KKT points (IPOPT's tol 1e-9)."""
    man, c = certificates
    so = c["second_order"]
    assert so["legendre_min_eig"] == pytest.approx(min(man.gamma)) and so["legendre_min_eig"] > 0
    assert so["conjugate_times"] == [] and so["morse_index"] == 0
    assert [m["negative"] for m in c["reduced_hessian"]] == [0, 0]
    assert [m["zero"] for m in c["reduced_hessian"]] == [0, 0]
    assert [m["intervals"] for m in c["reduced_hessian"]] == [75, 150]
    assert all(m["kkt_residual"] < 1e-6 for m in c["reduced_hessian"])
    assert c["indirect_direct_agree"] and so["local_minimum"]
    assert so["reduced_hessian_negative_eigenvalues"] == 0
    # the end space: 14 (the sphere) - 10 conditions (3.38)
    assert c["end_tangent_dimension"] == 4
    # the focal search decides everything outside an arc before b shorter than half the horizon
    assert c["focal_search_t_min"] < 0.5 * (man.b - man.a)


def test_no_richardson_value_between_two_extremals():
    """direct_comparison (the direct method on 150 and 300 intervals) compares the meshes by their
    GC paths z (columns 13:15 of the state) through direct.richardson, run here on stand-in
    solutions: by hand, J_150 = 4, J_300 = 1 give (4 - 4) / 3 = 0 for GC paths 1e-4 apart even
    when the other coordinates differ by 1 (the path decides, not the masses' angles), and None
    with the difference for GC paths 0.14 apart (Fig. 3.3's cold start: two different extremals).
    cold_numbers passes the decision on unchanged."""
    from types import SimpleNamespace

    from rollingrobots.ball.obstacle.results import cold_numbers

    def sol(n, dz=0.0, dother=0.0):
        t = np.linspace(0.0, 10.0, n + 1)
        x = np.zeros((n + 1, bm.NX)) + dother
        x[:, 13], x[:, 14] = t / 10, 0.1 * np.sin(np.pi * t / 10) + dz
        return {"t": t, "x": x, "cost": 4.0 if n == 150 else 1.0}

    def comparison(**fine):
        man = SimpleNamespace(direct_intervals=150, a=0.0, b=10.0, z_d=lambda t: t,
                              problem=lambda mu: SimpleNamespace(control=lambda Y, zd: np.zeros((3, Y.shape[1]))),
                              direct=lambda mu, N, guess: sol(N, **(fine if N == 300 else {})))
        out = {"result": SimpleNamespace(sol=lambda t: np.zeros((bm.NY, np.size(t))))}
        return bm.direct_comparison(man, out)

    same = comparison(dz=1e-4, dother=1.0)
    assert same["cost_direct_extrapolated"] == pytest.approx(0.0, abs=1e-14) and same["direct_meshes_same_extremal"]
    other = comparison(dz=0.14)
    assert other["cost_direct_extrapolated"] is None and not other["direct_meshes_same_extremal"]
    assert other["max_z_difference_direct_meshes"] == pytest.approx(0.14, rel=1e-9)
    assert (other["cost_direct"], other["cost_direct_fine"]) == (4.0, 1.0)     # each mesh's own cost stays
    cold = {"cost_direct_cold": 4.0, "cost_direct_cold_fine": 1.0, "cost_indirect_from_cold": 3.9,
            "cost_direct_cold_extrapolated": None, "cold_meshes_same_extremal": False}
    got = cold_numbers(cold)
    assert got["cost_direct_cold_extrapolated"] is None and got["cold_meshes_same_extremal"] is False
    assert got["cost_direct_cold"] == 4.0 and got["cost_direct_cold_fine"] == 1.0


def test_the_headline_is_the_cheapest_certified_local_minimum():
    """cheapest_certified by hand (the headline rule of pr-obstacle-course and of the extremals
    at Fig. 3.3's obstacle, as pr-disk-tracking's): of a certified extremal at cost 10.6, an
    uncertified one at 9.0 and a certified one at 10.0 the headline is the last, certified; with
    none certified it is the cheapest (9.0), and headline_certified says it is not a minimum."""
    from rollingrobots.ball.obstacle.results import cheapest_certified

    def ext(name, cost, minimum):
        return {"name": name, "cost": cost, "second_order": {"local_minimum": minimum, "tag": name}}

    got = cheapest_certified([ext("a", 10.6, True), ext("b", 9.0, False), ext("c", 10.0, True)])
    assert (got["headline_extremal"], got["cost_headline"], got["headline_certified"]) == ("c", 10.0, True)
    assert got["second_order"]["tag"] == "c"
    none = cheapest_certified([ext("a", 10.6, False), ext("b", 9.0, False)])
    assert (none["headline_extremal"], none["cost_headline"], none["headline_certified"]) == ("b", 9.0, False)
