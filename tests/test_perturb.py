"""The guess-perturbation switch (rollingrobots.perturb): off is the identity, on moves every entry of
a guess by the stated relative amount, repeatably."""

import numpy as np
import pytest

from rollingrobots import perturb


@pytest.fixture
def switch(monkeypatch):
    def set_(value):
        if value is None:
            monkeypatch.delenv(perturb.ENV, raising=False)
        else:
            monkeypatch.setenv(perturb.ENV, value)
    return set_


@pytest.mark.parametrize("value", [None, "", "0", " 0.0 "])
def test_off_returns_the_guess_itself(switch, value):
    switch(value)
    x = np.array([3.0, -1e-300, 0.0, 7e8])
    before = x.copy()
    assert perturb.perturb_guess(x, "test") is x
    assert np.array_equal(x, before)
    assert perturb.perturbation() == 0.0


@pytest.mark.parametrize("eps", [1e-12, 1e-6])
def test_on_moves_every_entry_by_at_most_eps_relative(switch, eps):
    switch(repr(eps))
    x = np.array([[3.0, -1e-300], [0.0, 7e8]])
    y = perturb.perturb_guess(x, "test")
    assert y.shape == x.shape and y is not x
    nz = x != 0
    rel = np.abs(y[nz] - x[nz]) / np.abs(x[nz])
    assert np.all(rel <= eps) and np.all(rel > 0)
    # the zero entry moves at the array's own scale (its largest entry, 7e8)
    assert 0 < abs(y[1, 0]) <= eps * 7e8
    # the sizes are spread over [0, eps], not all at one value (uniform in [-1, 1] per entry)
    z = perturb.perturb_guess(np.linspace(1.0, 2.0, 400), "spread")
    r = (z - np.linspace(1.0, 2.0, 400)) / np.linspace(1.0, 2.0, 400) / eps
    assert r.min() < -0.9 and r.max() > 0.9
    assert abs(np.mean(r)) < 0.15


def test_on_is_seeded_by_where_and_the_guess_not_by_call_order(switch):
    switch("1e-12")
    a, b = np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0])
    first = perturb.perturb_guess(a, "solver")
    perturb.perturb_guess(b, "solver")                # another call in between changes nothing
    assert np.array_equal(perturb.perturb_guess(a, "solver"), first)
    assert not np.array_equal(perturb.perturb_guess(a, "other solver"), first)
    assert not np.array_equal(perturb.perturb_guess(a * 1.5, "solver") / 1.5, first)


def test_on_never_modifies_the_callers_guess(switch):
    switch("1e-9")
    x = np.array([1.0, 2.0])
    perturb.perturb_guess(x, "test")
    assert np.array_equal(x, [1.0, 2.0])
    lst = [1.0, 2.0]
    assert isinstance(perturb.perturb_guess(lst, "test"), np.ndarray) and lst == [1.0, 2.0]


@pytest.mark.parametrize("value, match", [("abc", "is not a number"), ("-1e-12", "is out of range"),
                                          ("0.01", "is out of range"), ("nan", "is out of range")])
def test_bad_values_are_refused_naming_the_value(switch, value, match):
    switch(value)
    with pytest.raises(ValueError, match=rf"ROLLINGROBOTS_PERTURB_GUESS = '{value}' {match}"):
        perturb.perturb_guess(np.ones(2), "test")


def test_the_solver_wrappers_pass_their_guess_through_the_switch(switch, monkeypatch):
    """solve_bvp_checked (every BVP corrector of the ball and the disk) hands scipy the perturbed guess
    when the switch is on, and the caller's own arrays when it is off."""
    import scipy.integrate

    from rollingrobots import continuation

    seen = []

    class _Done:
        status, rms_residuals, x = 0, np.zeros(1), np.zeros(2)

    def fake(fun, bc, t, y, p=None, **kw):
        seen.append((y, p))
        return _Done()

    monkeypatch.setattr(scipy.integrate, "solve_bvp", fake)
    t, y, p = np.linspace(0, 1, 5), np.ones((2, 5)), np.array([2.0])
    switch(None)
    continuation.solve_bvp_checked(None, None, t, y, p, tol=1e-6, max_nodes=10, where="test")
    assert seen[-1][0] is y and seen[-1][1] is p
    switch("1e-12")
    continuation.solve_bvp_checked(None, None, t, y, p, tol=1e-6, max_nodes=10, where="test")
    y2, p2 = seen[-1]
    assert not np.array_equal(y2, y) and not np.array_equal(p2, p)
    np.testing.assert_allclose(y2, y, rtol=1e-12, atol=0)
    np.testing.assert_allclose(p2, p, rtol=1e-12, atol=0)
