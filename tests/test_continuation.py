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
