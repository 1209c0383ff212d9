"""RKMK4 (rollingrobots.liegroup) on a genuinely 3-D rotation: the torque-free asymmetric rigid body.

The planar simulations of the Fiori chapters rotate the shell about one fixed axis, where every
commutator in dexp^{-1} vanishes, so a wrong coefficient in its truncated series
A - 1/2 [Omega, A] + 1/12 [Omega, [Omega, A]] goes unseen there (issue 10 item 7).  Here the body's
angular velocity wanders through all three axes (an asymmetric body started off its principal axes).

Independence: the reference solution is SciPy's DOP853 on the matrix ODE R' = R hat(W) (the nine
entries of R integrated as a vector, re-orthonormalized by nothing), and the conserved quantities are
the kinetic energy W . I W / 2 and the spatial angular momentum R I W, both exact invariants of the
Euler equations.  Nothing is shared with liegroup.py but the right-hand side written below and
so3.hat/expm_so3 inside rkmk4 (tested in test_so3.py).

Tolerances: at n = 40, 80, 160, 320 steps over T = 4 (|W| ~ 1.6, so |h W| from 0.16 down to 0.02)
the global error of a fourth-order method falls by 16 per halving; the observed orders lie in
(3.7, 4.3) (measured 3.97-3.99).  With the 1/12 replaced by 1/6 (or 1/10) the orders fall to ~3 (measured
2.9-3.0), with -1/2 replaced by -1/4 to 2.0: the order test and the invariants catch each.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rollingrobots import so3
from rollingrobots.liegroup import dexpinv_so3, rkmk4

I_BODY = np.array([1.0, 2.0, 3.5])             # principal moments, all distinct
W0 = np.array([0.4, 1.5, 0.3])                 # near the intermediate axis: it tumbles
R0 = so3.expm_so3([0.2, -0.5, 0.3])
T = 4.0


def _euler(W):
    """Euler's equations without torque: I W' = (I W) x W."""
    return np.cross(I_BODY * W, W) / I_BODY


def _rkmk4(n):
    # rkmk4 integrates R' = hat(w) R with the spatial angular velocity w = R W
    f = lambda t, R, W: (R @ W, _euler(W))
    return rkmk4(f, (0.0, T), R0, W0, n_steps=n)


def _reference():
    def rhs(t, z):
        R, W = z[:9].reshape(3, 3), z[9:]
        return np.concatenate([(R @ so3.hat(W)).ravel(), _euler(W)])

    sol = solve_ivp(rhs, (0.0, T), np.concatenate([R0.ravel(), W0]), method="DOP853",
                    rtol=1e-13, atol=1e-14)
    return sol.y[:9, -1].reshape(3, 3), sol.y[9:, -1]


def test_the_rotation_is_genuinely_three_dimensional():
    """The body's angular velocity changes direction by a large angle (not a rotation about one axis)."""
    _, R, W = _rkmk4(320)
    cosines = W @ W0 / (np.linalg.norm(W, axis=1) * np.linalg.norm(W0))
    assert np.min(cosines) < 0.5
    assert np.min(np.ptp(W, axis=0)) > 0.3        # every component moves


def test_rkmk4_order_4_on_the_free_rigid_body():
    R_ref, W_ref = _reference()
    errs = []
    for n in (40, 80, 160, 320):
        _, R, W = _rkmk4(n)
        errs.append(max(np.max(np.abs(R[-1] - R_ref)), np.max(np.abs(W[-1] - W_ref))))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 3.7) & (orders < 4.3)), orders
    assert errs[-1] < 1e-8


def test_rkmk4_keeps_the_invariants_to_its_order():
    """Energy and spatial angular momentum: the drift at n = 320 is tiny, while the body's momentum
    in the body frame (I W) changes by order one (something moves)."""
    _, R, W = _rkmk4(320)
    m_spatial = np.einsum("nij,nj->ni", R, I_BODY * W)
    energy = 0.5 * np.sum(I_BODY * W**2, axis=1)
    assert np.max(np.abs(m_spatial - m_spatial[0])) < 1e-8
    assert np.ptp(energy) < 1e-8 * energy[0]
    assert np.max(np.abs(I_BODY * W - I_BODY * W0)) > 0.5
    # and R stays a rotation (products of exponentials)
    assert np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))) < 1e-13


def test_dexpinv_series_against_the_exact_inverse(rng):
    """dexp^{-1}_Omega(A) truncated after the third term differs from the exact dexp^{-1} by
    O(|Omega|^4 |A|) (the next Bernoulli term, B_4 = -1/30, is 1/720 ad^4): the ratio error / |Omega|^4 stays
    bounded as Omega shrinks, which a wrong 1/2 or 1/12 would break (error ~ |Omega| or |Omega|^2).
    The exact inverse is the closed form of the left-trivialized differential of exp on so(3)."""
    def dexp(w):
        th = np.linalg.norm(w)
        K = so3.hat(w)
        return np.eye(3) + (1 - np.cos(th)) / th**2 * K + (th - np.sin(th)) / th**3 * K @ K

    for _ in range(5):
        d, a = rng.normal(size=3), rng.normal(size=3)
        d /= np.linalg.norm(d)
        ratios = []
        for s in (0.2, 0.1, 0.05):
            exact = np.linalg.solve(dexp(s * d), a)
            ratios.append(np.linalg.norm(dexpinv_so3(s * d, a) - exact) / s**4)
        assert max(ratios) < 2 * np.linalg.norm(a) / 720 + 1e-6


def test_rkmk4_one_step_is_simpsons_rule_for_a_time_dependent_rate_about_a_fixed_axis():
    # About a fixed axis a, hat(w) commutes with itself at every time: with w = g(t) a the exact
    # solution is R(t) = expm(theta(t) a) R0, theta = integral of g, every commutator of dexp^{-1}
    # vanishes, and one RKMK4 step reduces to classical RK4 on theta' = g(t): Simpson's rule, exact
    # for a cubic g.  The same holds for y' = v(t).  So one step (n_steps = 1 is valid) over [0, 1]
    # must give the exact result to rounding -- and only if f is called at t, t + h/2 and t + h.
    a = np.array([0.36, -0.48, 0.8])                       # a unit axis, genuinely 3-D
    g = lambda t: 1.0 + 2.0 * t - 3.0 * t**2 + 4.0 * t**3   # integral over [0, 1]: 1 + 1 - 1 + 1 = 2
    f = lambda t, R, y: (g(t) * a, np.array([3.0 * t**2, np.cos(0.0 * t)]))
    t, R, y = rkmk4(f, (0.0, 1.0), R0, np.zeros(2), n_steps=1)
    assert t.tolist() == [0.0, 1.0]
    np.testing.assert_allclose(R[-1], so3.expm_so3(2.0 * a) @ R0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(y[-1], [1.0, 1.0], rtol=0, atol=1e-14)
    # a quartic rate is not integrated exactly by Simpson's rule: the check can tell
    g4 = lambda t: 5.0 * t**4
    t, R, y = rkmk4(lambda t, R, y: (g4(t) * a, np.zeros(1)), (0.0, 1.0), R0, np.zeros(1), n_steps=1)
    err = np.linalg.norm(R[-1] - so3.expm_so3(1.0 * a) @ R0)
    assert 1e-3 < err < 0.1        # Simpson's error for 5 t^4 on one interval: 1/24 in theta


def test_rkmk4_refuses_a_span_that_does_not_move_forward():
    """t_span with t1 <= t0 or a non-finite end is refused with the value and the rule, before any step:
    an empty span would return a constant solution with a zero step, and a reversed one would step back
    in time (mutation testing, issue 10 item 7: the empty span slipped through)."""
    f = lambda t, R, y: (np.zeros(3), np.zeros(1))
    for span in [(1.0, 1.0), (1.0, 0.0), (0.0, np.inf), (np.nan, 1.0)]:
        with pytest.raises(ValueError, match=r"t_span = .* is out of range \(valid: finite t0 < t1\)"):
            rkmk4(f, span, np.eye(3), np.zeros(1), n_steps=4)


def test_row_by_row_and_array_paths_agree_and_dexpinv_is_the_cross_product_series(monkeypatch):
    """rkmk4 does the so(3) work on Python floats for up to ROWS_IN_PYTHON problems and on arrays
    above: the same formula, so the same steps to rounding; and dexpinv_so3 (whose cross products
    are written by index) equals the series with np.cross (an independent implementation) to the
    last bit."""
    from rollingrobots import liegroup

    rng = np.random.default_rng(3)
    o, a = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    c1 = np.cross(o, a)
    np.testing.assert_array_equal(dexpinv_so3(o, a), a - 0.5 * c1 + np.cross(o, c1) / 12.0)
    np.testing.assert_array_equal(liegroup._dexpinv_one(*o[0], *a[0]), dexpinv_so3(o[0], a[0]))
    W0s = W0 + 0.3 * rng.normal(size=(6, 3))
    R0s = so3.expm_so3(rng.normal(size=(6, 3)))
    f = lambda t, R, W: (np.einsum("...ij,...j->...i", R, W), _euler(W))
    _, R_rows, W_rows = rkmk4(f, (0.0, T), R0s, W0s, n_steps=80)
    monkeypatch.setattr(liegroup, "ROWS_IN_PYTHON", 0)
    _, R_arr, W_arr = rkmk4(f, (0.0, T), R0s, W0s, n_steps=80)
    np.testing.assert_allclose(R_rows, R_arr, rtol=0, atol=1e-14)
    np.testing.assert_allclose(W_rows, W_arr, rtol=0, atol=1e-14)
    monkeypatch.setattr(liegroup, "ROWS_IN_PYTHON", 24)
    for b in range(6):                                   # one problem at a time: the same steps
        _, R1, W1 = rkmk4(f, (0.0, T), R0s[b], W0s[b], n_steps=80)
        np.testing.assert_allclose(R1, R_rows[:, b], rtol=0, atol=1e-14)
        np.testing.assert_allclose(W1, W_rows[:, b], rtol=0, atol=1e-14)
