"""Direct transcription (rollingrobots.direct) on the minimum-effort double integrator, solved by hand.

x1' = x2, x2' = u, J = int_0^1 u^2 / 2 dt, x(0) = (0, 0), x(1) = (1, 0).  Pontryagin: H = l1 x2 + l2 u
+ u^2 / 2, u = -l2, l1' = 0, l2' = -l1, so u is linear in t; the boundary conditions give
u = 6 - 12 t, x1 = 3 t^2 - 2 t^3, x2 = 6 t - 6 t^2, J = 6, and the costate l = (-12, 12 t - 6).
With bounds on the velocity or the control the optimum must respect them, and they bind (the
unbounded optimum violates them), so the cost rises above 6.

Independence: the hand solution above; nothing is shared with direct.py but CasADi and IPOPT.
Tolerances: the trapezoidal discretization is second order (the control at the two end nodes only first
order: it is compared at the interior nodes); at N = 80 intervals the measured errors are 6e-4 of the
cost, 6e-5 in x1, 6e-4 of |u| and of |l|, and halving h divides them by about 4 (measured orders
1.88-1.99, asserted in (1.8, 2.2)).  IPOPT may overstep a bound by its relaxation 1e-8 (relative).
"""

import casadi as ca
import numpy as np
import pytest

from rollingrobots.direct import SAME_EXTREMAL_PATH_TOL, costate_estimate, richardson, solve_trapezoidal


def _solve(n, x_bounds=None, u_bounds=None, reverse=False):
    x, u, w = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("w", 0)
    start, end = (1.0, 0.0) if reverse else (0.0, 1.0)
    return solve_trapezoidal(f=ca.vertcat(x[1], u), L=0.5 * u**2, x=x, u=u, w=w, t=np.linspace(0, 1, n + 1),
                             boundary=lambda xa, xb: ca.vertcat(xa[0] - start, xa[1], xb[0] - end, xb[1]),
                             x_bounds=x_bounds, u_bounds=u_bounds, tol=1e-12)


def _errors(sol):
    t = sol["t"]
    lam = costate_estimate(sol)
    return (abs(sol["cost"] - 6.0),
            np.max(np.abs(sol["x"][:, 0] - (3 * t**2 - 2 * t**3))),
            np.max(np.abs(sol["u"][1:-1, 0] - (6 - 12 * t[1:-1]))),     # the end nodes' u: first order
            np.max(np.abs(lam - np.column_stack([-12.0 + 0 * t, 12 * t - 6]))))


def test_double_integrator_converges_to_the_hand_solution_at_second_order():
    errs = np.array([_errors(_solve(n)) for n in (20, 40, 80)])
    assert np.all(errs[-1] < [2e-3 * 6, 1e-3, 1e-2 * 6, 1e-2 * 12])
    for k in range(errs.shape[1]):
        orders = np.log2(errs[:-1, k] / errs[1:, k])
        assert np.all((orders > 1.8) & (orders < 2.2)), (k, errs[:, k])


def test_reported_seconds_and_iterations_are_the_solves():
    # the result reports its own solve: its time lies within the time measured around the call (not
    # a speed target: any machine passes), and IPOPT took at least one iteration
    import time

    t0 = time.perf_counter()
    sol = _solve(20)
    elapsed = time.perf_counter() - t0
    assert 0.0 < sol["seconds"] <= elapsed
    assert sol["iterations"] >= 1


def test_the_guess_is_where_ipopt_starts_node_by_node():
    """x' = u (two states, two controls), J = int (u1^2 - 1)^2 + (u2^2 - 1)^2 dt, x(0) = 0, x(1) free: every
    control with u1, u2 in {-1, +1} at each node is a global minimum (J = 0).  Started exactly at u = (+1, -1)
    (and the states it gives), IPOPT must stay there: the guess reaches the solver as given, each node's
    controls together (mutation testing, issue 10 item 7: a guess laid out in the wrong order went unseen,
    since a convex test problem converges from anywhere)."""
    x, u, w = ca.SX.sym("x", 2), ca.SX.sym("u", 2), ca.SX.sym("w", 0)
    t = np.linspace(0, 1, 21)
    u_guess = np.column_stack([np.ones(21), -np.ones(21)])
    sol = solve_trapezoidal(f=ca.vertcat(u[0], u[1]), L=(u[0]**2 - 1) ** 2 + (u[1]**2 - 1) ** 2, x=x, u=u, w=w,
                            t=t, boundary=lambda xa, xb: ca.vertcat(xa[0], xa[1]),
                            x_guess=np.column_stack([t, -t]), u_guess=u_guess, tol=1e-12)
    assert sol["cost"] < 1e-12
    np.testing.assert_allclose(sol["u"], u_guess, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sol["x"][-1], [1.0, -1.0], rtol=0, atol=1e-9)


@pytest.mark.parametrize("reverse", [False, True])
def test_velocity_bounds_hold_and_bind(reverse):
    """|x2| <= 1.2 (the free optimum peaks at 1.5): an upper bound going forward, a lower one backward."""
    big = np.inf
    bounds = ([-big, -1.2], [big, big]) if reverse else ([-big, -big], [big, 1.2])
    sol = _solve(40, x_bounds=bounds, reverse=reverse)
    v = sol["x"][:, 1] * (-1 if reverse else 1)
    assert v.max() <= 1.2 + 1e-7 and v.max() > 1.2 - 1e-6
    assert sol["cost"] > 6.0 * 1.05
    assert abs(sol["x"][-1, 0] - (0.0 if reverse else 1.0)) < 1e-9


def test_control_bounds_hold_and_bind_on_both_sides():
    """|u| <= 5 (the free optimum runs from 6 down to -6): both bounds bind."""
    sol = _solve(40, u_bounds=([-5.0], [5.0]))
    u = sol["u"][:, 0]
    assert -5.0 - 1e-7 <= u.min() < -5.0 + 1e-6 and 5.0 - 1e-6 < u.max() <= 5.0 + 1e-7
    assert sol["cost"] > 6.0


def test_an_infeasible_problem_raises_with_ipopts_status():
    """|x2| <= 0.5 cannot cover the distance 1 in unit time: IPOPT reports infeasibility, and the solver
    raises with that status and the constraint violation instead of returning a point."""
    from rollingrobots.direct import DirectTranscriptionError

    with pytest.raises(DirectTranscriptionError, match="Infeasible"):
        _solve(20, x_bounds=([-np.inf, -np.inf], [np.inf, 0.5]))


def test_the_progress_bar_follows_ipopts_iterations(drawn_bars):
    """With a bar drawn (a terminal; forced here), IPOPT reports each iteration to it through a CasADi
    callback that reads the cost and the constraints by their names: the bar counts IPOPT's iterations
    (and its starting point) and ends showing the final cost, and the solution is the one found without
    a bar (mutation testing, issue 10 item 7: the tests' stderr is no terminal, so no test had ever drawn
    the bar)."""
    from rollingrobots import direct

    plain = _solve(20)
    bars = drawn_bars(direct)
    shown = _solve(20)
    assert shown["iterations"] == plain["iterations"] >= 1
    np.testing.assert_allclose(shown["x"], plain["x"], rtol=0, atol=1e-12)
    assert bars[0].n == plain["iterations"] + 1
    assert f"cost {plain['cost']:.6g}, violation" in bars[0].postfix, bars[0].postfix


def test_costate_estimate_follows_its_rule_at_the_nodes():
    """costate_estimate by hand on multipliers mu = -t^2 at the midpoints of a uniform mesh of 10 intervals
    (lambda = -mu): an interior node averages its two midpoints, t^2 + h^2/4; the end nodes extrapolate the
    line through the two nearest midpoints, t^2 - 3h^2/4 at both ends (-0.0075 at t = 0, 0.9925 at t = 1),
    the smallest error of any two-midpoint line (mutation testing, issue 10 item 7: the line through the
    first and the third midpoint, off by -5h^2/4, went unseen: the double integrator's costate is linear)."""
    t = np.linspace(0.0, 1.0, 11)
    h, tm = 0.1, 0.5 * (t[1:] + t[:-1])
    lam = costate_estimate({"t": t, "mu": -np.column_stack([tm**2, 2 * tm**2])})
    want = np.r_[-0.75 * h**2, t[1:-1] ** 2 + h**2 / 4, 1.0 - 0.75 * h**2]
    np.testing.assert_allclose(lam[:, 0], want, rtol=0, atol=1e-15)
    np.testing.assert_allclose(lam[:, 1], 2 * want, rtol=0, atol=1e-15)


# --- Richardson extrapolation only between two meshes of one extremal ------------------------

def _paths(n1, n2, shift=0.0, flip=False):
    """x = sin(pi t) on a coarse and a fine mesh of [0, 1]; the fine one shifted by ``shift``
    (a discretization error) or mirrored (another extremal, 2 apart at t = 1/2)."""
    t1, t2 = np.linspace(0, 1, n1 + 1), np.linspace(0, 1, n2 + 1)
    x2 = (-1 if flip else 1) * np.sin(np.pi * t2) + shift
    return (t1, np.sin(np.pi * t1)), (t2, x2)


def test_richardson_of_one_extremal_removes_the_h2_term():
    """J(h) = 1 + 8 h^2 by hand on 10 and 20 intervals: J = 1.08 and 1.02, and
    (4 * 1.02 - 1.08) / 3 = 1 exactly; paths 1e-4 apart (an O(h^2) error) are one extremal."""
    got = richardson((1.08, 1.02), _paths(10, 20, shift=1e-4))
    assert got["same_extremal"] is True
    assert got["extrapolated"] == pytest.approx(1.0, abs=1e-13)
    assert got["path_difference"] == pytest.approx(1e-4, rel=1e-9)


def test_richardson_between_two_extremals_is_none_with_the_paths_difference():
    """The same costs on mirrored paths (2 apart at t = 1/2, a node of both meshes): no value, and
    the difference is reported; the formula would have given 1.0 here."""
    got = richardson((1.08, 1.02), _paths(10, 20, flip=True))
    assert got["extrapolated"] is None and got["same_extremal"] is False
    assert got["path_difference"] == pytest.approx(2.0, rel=1e-12)


def test_richardson_decides_at_the_tolerance():
    """Just within SAME_EXTREMAL_PATH_TOL: a value; just beyond: None (an explicit tol too)."""
    within = richardson((1.08, 1.02), _paths(10, 20, shift=0.99 * SAME_EXTREMAL_PATH_TOL))
    beyond = richardson((1.08, 1.02), _paths(10, 20, shift=1.01 * SAME_EXTREMAL_PATH_TOL))
    assert within["extrapolated"] is not None and beyond["extrapolated"] is None
    assert richardson((1.08, 1.02), _paths(10, 20, shift=0.5), tol=1.0)["same_extremal"]


def test_richardson_tolerance_separates_the_measured_differences():
    """The constant's provenance: same-extremal meshes differ by <= 2.2e-3 (the trapezoidal
    O(h^2) error, largest measured: the disk's masses' angles between 200 and 400 intervals),
    different extremals by >= 0.117 (the course's cold start's two meshes, radii); the tolerance
    must lie between, a factor 5 or more from each."""
    assert 5 * 2.2e-3 <= SAME_EXTREMAL_PATH_TOL <= 0.117 / 5


def test_richardson_on_non_nested_meshes_uses_the_mesh_ratio():
    """10 and 15 intervals, r = 1.5: J(h) = 1 + 8 h^2 gives 1.08 and 1 + 8 / 225; by hand
    (r^2 J_fine - J_coarse) / (r^2 - 1) = 1.  The fine path is interpolated to the coarse nodes:
    sin(pi t) at 10 nodes against its linear interpolant from 16 differs by < 2e-2."""
    c2 = 1 + 8 / 225
    got = richardson((1.08, c2), _paths(10, 15), tol=0.05)
    assert got["extrapolated"] == pytest.approx(1.0, abs=1e-12)
    assert 0 < got["path_difference"] < 2e-2


@pytest.mark.parametrize("costs, paths, kw, match", [
    ((1.0, 1.0), _paths(20, 10), {}, "second finer"),
    ((1.0, 1.0), ((np.linspace(0, 1, 11), np.zeros(11)), (np.linspace(0, 2, 21), np.zeros(21))), {},
     "same interval"),
    ((1.0, 1.0), ((np.linspace(0, 1, 11), np.zeros(10)), (np.linspace(0, 1, 21), np.zeros(21))), {},
     "rows on 11 nodes"),
    ((1.0, 1.0), ((np.linspace(0, 1, 11), np.zeros((11, 2))), (np.linspace(0, 1, 21), np.zeros(21))), {},
     "compare 2 and 1 coordinates"),
    ((1.0, 1.0), _paths(10, 20), {"tol": 0.0}, r"tol = 0.0 is out of range"),
    ((1.0, 1.0), _paths(10, 20), {"order": 0}, r"order = 0 is out of range"),
])
def test_richardson_rejects_bad_input_naming_the_value(costs, paths, kw, match):
    with pytest.raises(ValueError, match=match):
        richardson(costs, paths, **kw)


def test_no_richardson_formula_outside_the_shared_rule():
    """Every extrapolation between two meshes goes through direct.richardson, which compares the
    paths first: the library holds no other (4 J_fine - J_coarse) / 3."""
    import re
    from pathlib import Path

    import rollingrobots

    pattern = re.compile(r"\(\s*4\s*\*[^()\n]*\w+[^()\n]*-[^()\n]*\)\s*/\s*3\b")
    root = Path(rollingrobots.__file__).parent
    hits = [f"{p.relative_to(root)}:{i}" for p in root.rglob("*.py") if p.name != "direct.py"
            for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert not hits, hits
    assert pattern.search('"x": (4 * costs[N2] - costs[N1]) / 3,')       # the guard sees the old form
    assert pattern.search("(4 * fine[\"cost\"] - coarse[\"cost\"]) / 3")
