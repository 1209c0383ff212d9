"""Continuation solvers (rollingrobots.continuation) on the Bratu problem, whose solutions are known exactly.

y'' + mu e^y = 0, y(0) = y(1) = 0 has y(x) = -2 ln[cosh((x - 1/2) th / 2) / cosh(th / 4)] with
th = sqrt(2 mu) cosh(th / 4): two branches for mu < mu_c = max_th th^2 / (2 cosh^2(th/4)) = 3.51383...,
joined at a fold. Pseudo-arclength must pass the fold and reach the upper branch.
"""

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from rollingrobots.continuation import BVPFamily, ContinuationError, natural_parameter, pseudo_arclength


def _bratu():
    def fun(t, y, p, mu):
        return np.vstack([y[1], -mu * np.exp(y[0])])

    def fun_jac(t, y, p, mu):
        J = np.zeros((2, 2, t.size))
        J[0, 1] = 1
        J[1, 0] = -mu * np.exp(y[0])
        return J, np.zeros((2, 0, t.size)), np.vstack([0 * t, -np.exp(y[0])])

    def bc(ya, yb, p, mu):
        return np.array([ya[0], yb[0]])

    def bc_jac(ya, yb, p, mu):
        return np.array([[1.0, 0], [0, 0]]), np.array([[0, 0], [1.0, 0]]), np.zeros((2, 0)), np.zeros(2)

    return BVPFamily(fun, bc, fun_jac, bc_jac, k=0, cost=lambda sol, mu: float(sol.sol(0.5)[0]))


def _exact_midpoints(mu):
    g = lambda th: th - np.sqrt(2 * mu) * np.cosh(th / 4)  # noqa: E731
    return [-2 * np.log(1 / np.cosh(th / 4)) for th in (brentq(g, 1e-6, 4.7), brentq(g, 4.7, 30))]


MU_C = -minimize_scalar(lambda th: -th**2 / (2 * np.cosh(th / 4) ** 2), bounds=(1, 10), method="bounded").fun


TH_C = minimize_scalar(lambda th: -th**2 / (2 * np.cosh(th / 4) ** 2), bounds=(1, 10), method="bounded",
                       options={"xatol": 1e-12}).x


def test_pseudo_arclength_passes_the_fold_to_the_upper_branch():
    fam = _bratu()
    t = np.linspace(0, 1, 21)
    res, path, folds = pseudo_arclength(fam, t, np.zeros((2, 21)), None, 0.5, 1.0, ds=0.2, ds_max=0.3,
                                        folds_before_stop=1)
    lower, upper = _exact_midpoints(1.0)
    assert res.sol(0.5)[0] == pytest.approx(upper, rel=1e-5)
    assert len(folds) == 1 and folds[0] == pytest.approx(MU_C, abs=0.02)
    assert max(r.mu for r in path if r.accepted) <= MU_C + 1e-6       # no solution exists beyond the fold
    x = np.linspace(0, 1, 11)
    th = brentq(lambda th: th - np.sqrt(2.0) * np.cosh(th / 4), 4.7, 30)
    exact = -2 * np.log(np.cosh((x - 0.5) * th / 2) / np.cosh(th / 4))
    np.testing.assert_allclose(res.sol(x)[0], exact, atol=1e-4)


def test_pseudo_arclength_without_fold_stays_on_the_lower_branch():
    fam = _bratu()
    res, path, folds = pseudo_arclength(fam, np.linspace(0, 1, 11), np.zeros((2, 11)), None, 0.2, 2.0, ds=0.3)
    assert folds == []
    assert res.sol(0.5)[0] == pytest.approx(_exact_midpoints(2.0)[0], rel=1e-5)


def test_natural_parameter_cannot_pass_the_fold_and_says_where_it_stopped():
    fam = _bratu()

    def solve(mu, guess):
        from rollingrobots.continuation import _solve_natural
        t, y = guess
        res = _solve_natural(fam, t, y, None, mu, 1e-6, 5000)
        ok = res.status == 0 and abs(res.sol(0.5)[0]) < 50
        return ((res.x, res.y) if ok else guess), {"success": ok, "cost": float(res.sol(0.5)[0]) if ok else np.nan,
                                                  "residual": float(np.max(res.rms_residuals)), "nodes": res.x.size}

    with pytest.raises(ContinuationError, match="last converged mu") as exc:
        natural_parameter(solve, (np.linspace(0, 1, 11), np.zeros((2, 11))), 1.0, 4.0, step=0.2, min_step=1e-3)
    assert 3.0 < exc.value.last_mu <= MU_C + 1e-6


def test_natural_parameter_attempt_budget_stops_with_the_count_and_the_last_mu():
    """A toy corrector that fails beyond mu = 0.3 (a wall): with a budget of 3 attempts the
    steps are 0 -> 0.25 (accepted), 0.625 (failed), 0.4375 (failed), then the budget is spent,
    the last converged mu is 0.25 (by hand: step 0.25, grown 1.5x to 0.375, halved to 0.1875).
    Without the budget the same corrector closes in on the wall (the test above)."""
    calls = []

    def solve(mu, guess):
        calls.append(mu)
        ok = mu < 0.3
        return guess, {"success": ok, "cost": 1.0, "residual": 0.0 if ok else 5.0, "nodes": 1}

    with pytest.raises(ContinuationError, match=r"budget spent: 3 corrector attempts") as exc:
        natural_parameter(solve, None, 0.0, 1.0, step=0.25, max_attempts=3)
    assert calls == [0.0, 0.25, 0.625, 0.4375]
    assert exc.value.last_mu == 0.25 and len(exc.value.path) == 4
    # a budget that is enough does not change the result
    calls.clear()
    _, path = natural_parameter(lambda mu, g: (g, {"success": True, "cost": 1.0, "residual": 0.0, "nodes": 1}),
                                None, 0.0, 1.0, step=0.5, max_attempts=2)
    assert [p.mu for p in path] == [0.0, 0.5, 1.0]
    with pytest.raises(ValueError, match="max_attempts = 0"):
        natural_parameter(solve, None, 0.0, 1.0, max_attempts=0)


def _theta(mu, branch):
    """theta of y(x) = -2 ln[cosh((x - 1/2) theta / 2) / cosh(theta / 4)]: root of theta = sqrt(2 mu) cosh(theta / 4)
    on the lower (0) or upper (1) branch."""
    if mu >= MU_C:                  # at the fold (to rounding) both branches meet at theta_c
        return TH_C
    g = lambda th: th - np.sqrt(2 * mu) * np.cosh(th / 4)  # noqa: E731
    return brentq(g, 1e-9, TH_C) if branch == 0 else brentq(g, TH_C, 30)


def _bratu_slope(recorded):
    """Bratu with the initial slope as an unknown parameter (k = 1): y(0) = 0, y'(0) = p, y(1) = 0; the exact
    slope is y'(0) = theta tanh(theta / 4).  ``recorded`` collects every solution the continuation accepts."""
    base = _bratu()
    fun = base.fun

    def fun_jac(t, y, p, mu):
        J, _, dmu = base.fun_jac(t, y, p, mu)
        return J, np.zeros((2, 1, t.size)), dmu

    def bc(ya, yb, p, mu):
        return np.array([ya[0], yb[0], ya[1] - p[0]])

    def bc_jac(ya, yb, p, mu):
        return (np.array([[1.0, 0], [0, 0], [0, 1.0]]), np.array([[0, 0], [1.0, 0], [0, 0]]),
                np.array([[0.0], [0.0], [-1.0]]), np.zeros(3))

    def cost(sol, mu):
        recorded.append((sol, mu))
        return float(sol.p[0])

    return BVPFamily(fun, bc, fun_jac, bc_jac, k=1, cost=cost)


def _arclength_inner(r1, m1, r0, m0, tau):
    """<S1 - S0, tau> in the norm of pseudo_arclength's docstring, ||.||^2 = int_0^1 |dy|^2 dt + |dp|^2 + dmu^2,
    by Simpson's rule on a fine grid (independent of the module's trapezoidal norm); tau = (y, p, mu) parts."""
    from scipy.integrate import simpson

    x = np.linspace(0, 1, 2001)
    ty, tp, tm = tau
    return simpson(np.sum((r1.sol(x) - r0.sol(x)) * ty(x), 0), x=x) + (r1.p - r0.p) @ tp + (m1 - m0) * tm


def test_pseudo_arclength_with_an_unknown_parameter_follows_the_exact_curve_through_the_fold():
    """k = 1: every accepted point lies on the exact solution curve (both the profile and the slope p = y'(0)),
    the path turns at the fold mu_c, ends on the upper branch, and each corrector step satisfies the arclength
    condition <S_new - S_k, tau_k> = h (tau_k the unit secant) with h the recorded increment of s."""
    recorded = []
    t = np.linspace(0, 1, 21)
    y = np.zeros((2, 21))
    res, path, folds = pseudo_arclength(_bratu_slope(recorded), t, y, np.array([0.0]), 0.5, 1.0, ds=0.2, ds_max=0.3,
                                        folds_before_stop=1)
    th_u = _theta(1.0, 1)
    assert res.p[0] == pytest.approx(th_u * np.tanh(th_u / 4), rel=1e-5)
    assert res.sol(0.5)[0] == pytest.approx(-2 * np.log(1 / np.cosh(th_u / 4)), rel=1e-5)
    assert len(folds) == 1 and folds[0] == pytest.approx(MU_C, abs=0.02)
    accepted = [r for r in path if r.accepted]
    assert len(accepted) == len(recorded) >= 6
    for (sol, mu), rec in zip(recorded, accepted):
        assert rec.mu == mu
        slopes = [th * np.tanh(th / 4) for th in (_theta(mu, 0), _theta(mu, 1))]
        assert min(abs(sol.p[0] - s) for s in slopes) < 1e-4 * max(slopes)
        assert rec.cost == sol.p[0]
    # the upper branch was reached only after the fold: the slopes increase monotonically along the path
    p_path = [sol.p[0] for sol, _ in recorded]
    assert np.all(np.diff(p_path) > 0)
    # the arclength condition of the corrector (from the third accepted point on: the first two are the start)
    for j in range(3, len(recorded)):
        (r2, m2), (r1, m1), (r0, m0) = recorded[j], recorded[j - 1], recorded[j - 2]
        chord = np.sqrt(_arclength_inner(r1, m1, r0, m0, (lambda x: r1.sol(x) - r0.sol(x), r1.p - r0.p, m1 - m0)))
        tau = (lambda x: (r1.sol(x) - r0.sol(x)) / chord, (r1.p - r0.p) / chord, (m1 - m0) / chord)
        h = accepted[j].s - accepted[j - 1].s
        assert h > 0
        assert _arclength_inner(r2, m2, r1, m1, tau) == pytest.approx(h, rel=2e-3, abs=1e-5)


def test_pseudo_arclength_downwards_in_mu_stays_on_the_lower_branch():
    res, path, folds = pseudo_arclength(_bratu(), np.linspace(0, 1, 11), np.zeros((2, 11)), None, 3.0, 0.5, ds=0.3)
    assert folds == []
    assert res.sol(0.5)[0] == pytest.approx(_exact_midpoints(0.5)[0], rel=1e-5)
    mus = [r.mu for r in path if r.accepted]
    assert mus[0] == 3.0 and mus[1] < 3.0 and np.all(np.diff(mus) < 0)


def test_pseudo_arclength_failures_raise_with_where_they_stopped():
    fam = _bratu()
    t, y = np.linspace(0, 1, 11), np.zeros((2, 11))
    with pytest.raises(ContinuationError, match="start") as exc:        # no solution exists beyond mu_c
        pseudo_arclength(fam, t, y, None, 5.0, 6.0, max_nodes=200)
    assert np.isnan(exc.value.last_mu) and exc.value.residual > 1e-6
    with pytest.raises(ContinuationError, match="no crossing") as exc:   # the fold is several steps away
        pseudo_arclength(fam, t, y, None, 0.5, 1.0, ds=0.2, ds_max=0.3, folds_before_stop=1, max_steps=2)
    assert 0.5 < exc.value.last_mu < MU_C
    with pytest.raises(ContinuationError, match="first_step"):          # the second start point beyond mu_c
        pseudo_arclength(fam, t, y, None, 3.5, 5.0, first_step=1.0, max_nodes=200)


@pytest.mark.parametrize("bad, name", [({"first_step": 0.0}, "first_step"), ({"first_step": -0.01}, "first_step"),
                                       ({"ds_min": 0.0}, "ds_min"), ({"ds": 1e-5}, "ds"),
                                       ({"ds_max": float("inf")}, "ds_max"), ({"max_steps": 0}, "max_steps"),
                                       ({"folds_before_stop": -1}, "folds_before_stop")])
def test_pseudo_arclength_refuses_steps_that_cannot_form_a_secant(bad, name):
    """A zero first step would give two starting solutions that differ by rounding only, and a secant
    (tangent) of noise; a zero minimum step, the same later on.  Each bad setting is refused before any
    solve, naming itself and its valid range (the corrected points of a valid run are at least ds_min
    apart, so the guard against coinciding points in the loop is then never reached)."""
    fam = _bratu()
    t, y = np.linspace(0, 1, 11), np.zeros((2, 11))
    with pytest.raises(ValueError, match=rf"^{name} = .* is out of range \(valid range: "):
        pseudo_arclength(fam, t, y, None, 0.5, 1.0, **bad)


def test_pseudo_arclength_takes_a_constant_step_at_the_edge_of_the_range():
    """ds = ds_min = ds_max (a constant step, the edge of the valid range ds, ds_max >= ds_min) is accepted:
    after the first step every step is 0.05 of arclength, and the path crosses mu_stop (mutation testing,
    issue 10 item 7: a strict bound refusing the edge went unseen)."""
    fam = _bratu()
    t, y = np.linspace(0, 1, 11), np.zeros((2, 11))
    sol, path, folds = pseudo_arclength(fam, t, y, None, 0.5, 1.0, ds=0.05, ds_min=0.05, ds_max=0.05)
    assert sol.status == 0 and folds == []
    np.testing.assert_allclose(np.diff([st.s for st in path[2:]]), 0.05, rtol=1e-12)
    assert path[-2].mu < 1.0 <= path[-1].mu


def test_solve_bvp_checked_uses_the_jacobians_it_is_given():
    """The analytic Jacobians passed to solve_bvp_checked reach solve_bvp: both are called, and the
    solution is the one found without them, to the tolerance (mutation testing, issue 10 item 7: a dropped
    fun_jac, which solve_bvp silently replaces by finite differences, went unseen)."""
    from rollingrobots.continuation import solve_bvp_checked

    calls = {"fun_jac": 0, "bc_jac": 0}
    mu = 1.0

    def fun(x, y):                         # Bratu: y'' + mu e^y = 0, y(0) = y(1) = 0
        return np.vstack([y[1], -mu * np.exp(y[0])])

    def fun_jac(x, y):
        calls["fun_jac"] += 1
        J = np.zeros((2, 2, x.size))
        J[0, 1], J[1, 0] = 1.0, -mu * np.exp(y[0])
        return J

    def bc_jac(ya, yb):
        calls["bc_jac"] += 1
        return np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [1.0, 0.0]])

    bc = lambda ya, yb: np.array([ya[0], yb[0]])
    t, y = np.linspace(0, 1, 11), np.zeros((2, 11))
    with_jac = solve_bvp_checked(fun, bc, t, y, None, fun_jac=fun_jac, bc_jac=bc_jac, tol=1e-8, max_nodes=1000,
                                 where="Bratu")
    plain = solve_bvp_checked(fun, bc, t, y, None, tol=1e-8, max_nodes=1000, where="Bratu")
    assert calls["fun_jac"] >= 1 and calls["bc_jac"] >= 1
    assert np.max(np.abs(with_jac.sol(t) - plain.sol(t))) < 1e-6
    assert np.max(np.abs(with_jac.sol(t)[0])) > 0.1                # the solution is not the guess


def test_natural_parameter_follows_the_lower_branch_with_the_documented_step_rule():
    """Up and down the lower branch: the end value is the exact one; the steps in mu grow by ``grow`` after a
    success (capped at max_step), never overshoot mu1, and every attempt is recorded."""
    fam = _bratu()
    from rollingrobots.continuation import _solve_natural

    def solve(mu, guess):
        t, y = guess
        res = _solve_natural(fam, t, y, None, mu, 1e-8, 5000)
        return (res.x, res.y), {"success": res.status == 0, "cost": float(res.sol(0.5)[0]),
                                "residual": float(np.max(res.rms_residuals)), "nodes": res.x.size}

    for mu0, mu1 in ((0.5, 3.0), (3.0, 0.5)):
        start = _solve_natural(fam, np.linspace(0, 1, 11), np.zeros((2, 11)), None, mu0, 1e-8, 5000)
        (x, y), path = natural_parameter(solve, (start.x, start.y), mu0, mu1, step=0.1, grow=1.5, max_step=0.3)
        assert np.interp(0.5, x, y[0]) == pytest.approx(_exact_midpoints(mu1)[0], rel=1e-6)
        mus = np.array([r.mu for r in path])
        assert all(r.accepted for r in path) and mus[0] == mu0 and mus[-1] == mu1
        steps = np.abs(np.diff(mus)) / abs(mu1 - mu0)
        assert steps[0] == pytest.approx(0.1)
        # grow by 1.5 after each success, capped at max_step; the last step is cut to land on mu1
        assert np.allclose(steps[1:-1], np.minimum(0.1 * 1.5 ** np.arange(1, len(steps) - 1), 0.3))
        assert steps[-1] <= min(0.1 * 1.5 ** (len(steps) - 1), 0.3) + 1e-12
        assert np.all(np.sign(np.diff(mus)) == np.sign(mu1 - mu0))
        assert path[-1].cost == pytest.approx(_exact_midpoints(mu1)[0], rel=1e-6)


def test_natural_parameter_halves_the_step_after_a_failure():
    """A corrector that fails above mu = 2: every failed attempt is followed by one at half the distance from
    the last converged mu, until the step falls below min_step."""
    def solve(mu, guess):
        ok = mu <= 2.0
        return mu, {"success": ok, "cost": mu, "residual": 0.0 if ok else 1.0, "nodes": 1}

    with pytest.raises(ContinuationError, match="stalled") as exc:
        natural_parameter(solve, 1.0, 1.0, 3.0, step=0.25, min_step=0.01, grow=1.0)
    path = exc.value.path
    assert exc.value.last_mu == 2.0 and exc.value.residual == 1.0
    last_good = None
    for a, b in zip(path, path[1:]):
        last_good = a.mu if a.accepted else last_good
        if not a.accepted:
            assert b.mu - last_good == pytest.approx(0.5 * (a.mu - last_good))
    fails = [r for r in path if not r.accepted]
    # h = step * span = 0.5: mu = 1.5, 2 converge; 2.5, 2.25, 2.125, 2.0625, 2.03125 fail; the next
    # step, 0.015625, is below min_step * span = 0.02
    assert [r.mu for r in path if r.accepted] == [1.0, 1.5, 2.0]
    assert len(fails) == 5 and fails[-1].mu == 2.03125


def test_natural_parameter_rejects_bad_settings_and_a_failed_start():
    ok = lambda mu, g: (g, {"success": True, "cost": 0.0, "residual": 0.0, "nodes": 1})  # noqa: E731
    for kw in (dict(step=0.0), dict(min_step=0.0), dict(grow=0.9)):
        with pytest.raises(ValueError, match="step"):
            natural_parameter(ok, 0.0, 0.0, 1.0, **kw)
    with pytest.raises(ValueError, match="equal"):
        natural_parameter(ok, 0.0, 1.0, 1.0)
    bad = lambda mu, g: (g, {"success": False, "cost": 0.0, "residual": 0.5, "nodes": 1})  # noqa: E731
    with pytest.raises(ContinuationError, match="start") as exc:
        natural_parameter(bad, 0.0, 0.0, 1.0)
    assert np.isnan(exc.value.last_mu) and exc.value.residual == 0.5 and len(exc.value.path) == 1


def test_solve_bvp_checked_returns_the_solution_or_raises_with_the_residual():
    from rollingrobots.continuation import BVPSolveError, solve_bvp_checked

    fam = _bratu()
    fun = lambda t, y, p: fam.fun(t, y, p, 1.0)  # noqa: E731
    bc = lambda ya, yb, p: np.r_[fam.bc(ya, yb, p, 1.0), p[0]]  # noqa: E731
    t = np.linspace(0, 1, 11)
    res = solve_bvp_checked(fun, bc, t, np.zeros((2, 11)), np.zeros(1), tol=1e-8, max_nodes=5000, where="mu = 1")
    assert res.status == 0 and res.sol(0.5)[0] == pytest.approx(_exact_midpoints(1.0)[0], rel=1e-6)
    with pytest.raises(BVPSolveError, match=r"mu = 5.*residual") as exc:
        solve_bvp_checked(lambda t, y, p: fam.fun(t, y, p, 5.0), bc, t, np.zeros((2, 11)), np.zeros(1), tol=1e-8,
                          max_nodes=100, where="mu = 5")
    assert "nan" not in str(exc.value)


def test_pseudo_arclength_with_the_bratu_eigenvalue_as_unknown_parameter():
    """The unknown parameter inside the ODE: y'' + p e^y = 0, y(0) = y(1) = 0, continued in the slope
    mu = y'(0) = theta tanh(theta / 4), with p = theta^2 / (2 cosh^2(theta / 4)) exactly.  p(mu) rises to its
    maximum mu_c = 3.5138... at theta_c and falls again; mu itself is monotone, so no fold in mu."""
    recorded = []

    def fun(t, y, p, mu):
        return np.vstack([y[1], -p[0] * np.exp(y[0])])

    def fun_jac(t, y, p, mu):
        J = np.zeros((2, 2, t.size))
        J[0, 1] = 1
        J[1, 0] = -p[0] * np.exp(y[0])
        dp = np.zeros((2, 1, t.size))
        dp[1, 0] = -np.exp(y[0])
        return J, dp, np.zeros((2, t.size))

    def bc(ya, yb, p, mu):
        return np.array([ya[0], yb[0], ya[1] - mu])

    def bc_jac(ya, yb, p, mu):
        return (np.array([[1.0, 0], [0, 0], [0, 1.0]]), np.array([[0, 0], [1.0, 0], [0, 0]]), np.zeros((3, 1)),
                np.array([0.0, 0.0, -1.0]))

    def cost(sol, mu):
        recorded.append((sol, mu))
        return float(sol.p[0])

    def exact_p(mu):
        th = brentq(lambda th: th * np.tanh(th / 4) - mu, 1e-9, 50)
        return th**2 / (2 * np.cosh(th / 4) ** 2)

    fam = BVPFamily(fun, bc, fun_jac, bc_jac, k=1, cost=cost)
    t = np.linspace(0, 1, 21)
    y = np.vstack([t * (1 - t), 1 - 2 * t])                     # slope 1 at t = 0
    res, path, folds = pseudo_arclength(fam, t, y, np.array([1.5]), 1.0, 8.0, ds=0.5, ds_max=1.0)
    assert folds == []
    assert res.p[0] == pytest.approx(exact_p(8.0), rel=1e-5)
    for sol, mu in recorded:
        assert sol.p[0] == pytest.approx(exact_p(mu), rel=1e-5)
    ps = [sol.p[0] for sol, _ in recorded]
    assert max(ps) == pytest.approx(MU_C, rel=2e-2) and ps[-1] < max(ps)   # p passed its maximum


def test_pseudo_arclength_halves_the_step_at_a_wall_until_it_stalls():
    """A corrector that cannot converge beyond mu = 0.6 (the Bratu equations give NaN there): after each
    failed attempt the arclength step is halved, so the run stops with 'stalled' after
    log2(ds / ds_min) failures at most, its last converged mu below the wall (mutation testing, issue 10
    item 7: a step reset to a constant instead of halved never stalls)."""
    base = _bratu()

    def fun(t, y, p, mu):
        return base.fun(t, y, p, mu) * (np.nan if mu > 0.6 else 1.0)

    fam = BVPFamily(fun, base.bc, base.fun_jac, base.bc_jac, k=0, cost=base.cost)
    failures = []

    def progress(msg):
        failures.extend(["x"] if "FAILED" in msg else [])
        if len(failures) > 200:
            raise RuntimeError("the step does not shrink after failures")

    t, y = np.linspace(0, 1, 11), np.zeros((2, 11))
    with pytest.raises(ContinuationError, match="stalled") as exc:
        pseudo_arclength(fam, t, y, None, 0.5, 2.0, ds=0.05, ds_min=1e-3, ds_max=0.05, progress=progress)
    assert 0.5 < exc.value.last_mu <= 0.6
    # each failure halves the step; a success grows it by 1.5 at most: the failures since the last success
    # are at most log2(ds_max / ds_min) + 1
    fails_at_end = 0
    for r in reversed(exc.value.path):
        if r.accepted:
            break
        fails_at_end += 1
    assert 1 <= fails_at_end <= int(np.log2(0.05 / 1e-3)) + 1


def test_pseudo_arclength_reports_a_failed_final_correction_with_where_it_stopped():
    """The path crosses mu_stop = 0.8, but the corrector cannot solve at mu_stop itself (the equations give
    NaN exactly there): the error says so, with the converged mu nearest mu_stop and the attempts so far
    (mutation testing, issue 10 item 7)."""
    base = _bratu()

    def fun(t, y, p, mu):
        return base.fun(t, y, p, mu) * (np.nan if mu == 0.8 else 1.0)

    fam = BVPFamily(fun, base.bc, base.fun_jac, base.bc_jac, k=0, cost=base.cost)
    t, y = np.linspace(0, 1, 11), np.zeros((2, 11))
    with pytest.raises(ContinuationError, match="final correction at mu = 0.8") as exc:
        pseudo_arclength(fam, t, y, None, 0.5, 0.8, ds=0.1)
    assert isinstance(exc.value.last_mu, float) and 0.7 < exc.value.last_mu < 0.9
    assert len(exc.value.path) >= 3 and all(r.accepted for r in exc.value.path)
