"""The adaptive RKMK (rollingrobots.liegroup_adaptive), pairs 8(5, 3) and 5(4), on a genuinely 3-D rotation.

The problem is tests/test_liegroup.py's: the torque-free asymmetric rigid body started near its
intermediate axis (it tumbles: the body angular velocity visits all three axes), R' = R hat(W).

Independence: the reference is SciPy's DOP853 on the matrix ODE (nine entries of R as a vector, not
re-orthonormalized) at rtol 1e-13.  The integrator under test takes its Butcher coefficients from the
same SciPy class (a transcription would be the alternative), so the order test checks what the
chart construction does with them: with the truncated dexp^{-1} of RKMK4 (order 4 in Theta) the
observed order would fall to 4-5, with a wrong chart (R Exp(Theta) for Exp(Theta) R) to 1.

Measured (this machine): observed orders 7.9-8.0 at 8/16/32 fixed steps over T = 4 (DOP853's pair),
5.0 at 32/64/128 (Dormand-Prince 5(4)); at rtol = atol
= 1e-6 ... 1e-10 the global error is 0.2-2 times the tolerance; every accepted step's actual local
error (against the reference started from the step's own start) is below 1e-3 of the tolerance
(the 8th-order result is propagated, the 5th-order estimate is what is controlled).
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rollingrobots import so3
from rollingrobots.liegroup_adaptive import _expm_many, dexpinv_exact, expm_vec, rkmk_adaptive

I_BODY = np.array([1.0, 2.0, 3.5])
W0 = np.array([0.4, 1.5, 0.3])
R0 = so3.expm_so3([0.2, -0.5, 0.3])
T = 4.0


def _euler(W):
    return np.cross(I_BODY * W, W) / I_BODY


def _f(t, R, W):
    return R @ W, _euler(W)          # spatial angular velocity w = R W


def _matrix_rhs(t, z):
    R, W = z[:9].reshape(3, 3), z[9:]
    return np.concatenate([(R @ so3.hat(W)).ravel(), _euler(W)])


def _reference(t_span=(0.0, T), R=R0, W=W0, t_eval=None):
    sol = solve_ivp(_matrix_rhs, t_span, np.concatenate([R.ravel(), W]), method="DOP853", rtol=1e-13,
                    atol=1e-14, t_eval=t_eval)
    return sol.y[:9].T.reshape(-1, 3, 3), sol.y[9:].T


def _err(R, W, Rr, Wr):
    return max(np.max(np.abs(R - Rr)), np.max(np.abs(W - Wr)))


def test_the_rotation_is_genuinely_three_dimensional():
    out = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-8, atol=1e-10)
    cosines = out.y @ W0 / (np.linalg.norm(out.y, axis=1) * np.linalg.norm(W0))
    assert np.min(cosines) < 0.5 and np.min(np.ptp(out.y, axis=0)) > 0.3


@pytest.mark.parametrize("pair,order,steps", [("DOP853", 8, (8, 16, 32)), ("RK45", 5, (32, 64, 128))])
def test_order_at_fixed_steps(pair, order, steps):
    """Tolerances so loose that every step is accepted and max_step = h0 = T/n fixes the step: the
    observed order is the pair's (8 and 5, within 0.7)."""
    Rr, Wr = (a[-1] for a in _reference())
    errs = []
    for n in steps:
        out = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-2, atol=1e6, h0=T / n, max_step=T / n, pair=pair)
        assert out.n_accepted == n and out.n_rejected == 0
        assert np.allclose(np.diff(out.t_steps), T / n, rtol=1e-12, atol=0)
        errs.append(_err(out.R[-1], out.y[-1], Rr, Wr))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > order - 0.7) & (orders < order + 0.7)), (errs, orders)


@pytest.mark.parametrize("pair,tol", [("DOP853", 1e-6), ("DOP853", 1e-8), ("DOP853", 1e-10), ("RK45", 1e-5),
                                      ("RK45", 1e-8)])
def test_error_control_meets_the_tolerance(pair, tol):
    """Globally: the error at T is of the order of the tolerance (within a factor 10 above; and not
    wastefully below: more than tol/1000).  Locally: every accepted step, restarted from its own start
    by the reference, agrees with the step's end in the scaled norm the controller uses (<= 1)."""
    out = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=tol, atol=tol, pair=pair)
    Rr, Wr = (a[-1] for a in _reference())
    e = _err(out.R[-1], out.y[-1], Rr, Wr)
    assert tol / 1000 < e < 10 * tol, e
    worst = 0.0
    for i in range(out.n_accepted):
        ta, tb = out.t_steps[i], out.t_steps[i + 1]
        Rb, Wb = (a[-1] for a in _reference((ta, tb), out.R[i], out.y[i]))
        theta = so3.logm_so3(out.R[i + 1] @ Rb.T)            # the rotation error as an angle
        scaled = np.r_[theta / (tol + tol), (out.y[i + 1] - Wb) / (tol + tol * np.abs(Wb))]
        worst = max(worst, float(np.sqrt(np.mean(scaled**2))))
    assert worst <= 1.0, worst


def test_tighter_tolerance_costs_more_and_gains_accuracy():
    runs = [rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=t, atol=t) for t in (1e-5, 1e-9)]
    Rr, Wr = (a[-1] for a in _reference())
    assert runs[1].nfev > runs[0].nfev
    assert _err(runs[1].R[-1], runs[1].y[-1], Rr, Wr) < 1e-3 * _err(runs[0].R[-1], runs[0].y[-1], Rr, Wr)


def test_group_structure_is_kept():
    """R stays orthogonal (products of exponentials) over a long run with thousands of steps, while the
    matrix form integrated by DOP853 at the same tolerance drifts off SO(3) (something could move)."""
    out = rkmk_adaptive(_f, (0.0, 400.0), R0, W0, rtol=1e-6, atol=1e-8)
    R = out.R
    assert out.n_accepted > 200
    assert np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))) < 1e-12
    assert np.max(np.abs(np.linalg.det(R) - 1)) < 1e-12
    sol = solve_ivp(_matrix_rhs, (0.0, 400.0), np.concatenate([R0.ravel(), W0]), method="DOP853", rtol=1e-6,
                    atol=1e-8)
    Rm = sol.y[:9, -1].reshape(3, 3)
    assert np.max(np.abs(Rm @ Rm.T - np.eye(3))) > 1e-9


@pytest.mark.parametrize("pair,per_step,extra", [("DOP853", 12, 3), ("RK45", 6, 0)])
def test_fsal_and_evaluation_count(pair, per_step, extra):
    """DOP853: 12 evaluations per attempted step (11 stages + the FSAL stage, whose (w, v) starts the next
    step), 3 more per step with output inside; RK45: 6 (5 + FSAL), its continuous extension free; both
    2 to start (the first stage and the starting-step estimate)."""
    out = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-8, atol=1e-8, pair=pair)
    assert out.nfev == 2 + per_step * (out.n_accepted + out.n_rejected)
    dense = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-8, atol=1e-8, t_eval=np.linspace(0, T, 401), pair=pair)
    assert dense.nfev == out.nfev + extra * out.n_accepted


@pytest.mark.parametrize("pair", ["DOP853", "RK45"])
def test_continuous_extension_between_steps(pair):
    """Output at 401 times (most inside steps) against the reference: within 50 tol, R on SO(3); output
    times that are step ends are the step ends' values exactly."""
    t_eval = np.linspace(0.0, T, 401)
    out = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-9, atol=1e-9, t_eval=t_eval, pair=pair)
    Rr, Wr = _reference(t_eval=t_eval)
    assert np.array_equal(out.t, t_eval)
    assert _err(out.R, out.y, Rr, Wr) < 50e-9
    assert np.max(np.abs(np.einsum("nij,nkj->nik", out.R, out.R) - np.eye(3))) < 1e-12
    plain = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-9, atol=1e-9, pair=pair)
    at_ends = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-9, atol=1e-9, t_eval=plain.t_steps[::3], pair=pair)
    assert np.array_equal(at_ends.R, plain.R[::3]) and np.array_equal(at_ends.y, plain.y[::3])


def test_output_times_that_start_after_t0():
    """t_eval from 0.5 to T (not from t0 = 0): every requested time is output, the first one too, and
    agrees with the reference (mutation testing, issue 10 item 7: a first output time after t0 could be
    dropped unseen; the other tests start their output at t0)."""
    t_eval = np.linspace(0.5, T, 351)
    out = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-9, atol=1e-9, t_eval=t_eval)
    Rr, Wr = _reference(t_eval=t_eval)
    assert np.array_equal(out.t, t_eval)
    assert _err(out.R, out.y, Rr, Wr) < 50e-9


def test_a_repeated_output_time_is_output_twice():
    """t_eval need only be sorted, as the docstring says (SciPy's solve_ivp, the reference here, wants it
    strictly increasing): a time listed twice is output twice, with the same state both times (mutation
    testing, issue 10 item 7: a rule refusing repeated times went unseen)."""
    t_eval = np.array([0.0, 0.5, 0.5, 1.0])
    out = rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-9, atol=1e-9, t_eval=t_eval)
    assert np.array_equal(out.t, t_eval)
    np.testing.assert_array_equal(out.R[1], out.R[2])
    np.testing.assert_array_equal(out.y[1], out.y[2])
    Rr, Wr = _reference(t_eval=np.unique(t_eval))
    assert _err(np.delete(out.R, 2, 0), np.delete(out.y, 2, 0), Rr, Wr) < 50e-9


def test_steps_land_on_switching_times_and_see_each_segment_from_inside():
    """y' = 1 before s1 = 0.3137, -2 on [s1, s2 = 2.71), 0.5 after: with steps onto s1, s2 and stages at a
    segment's end taken from inside, y is piecewise linear and exact to rounding; the attitude spins at
    a rate that jumps too (exactly Exp(...) R0)."""
    s1, s2 = 0.3137, 2.71

    def f(t, R, y):
        v = 1.0 if t < s1 else (-2.0 if t < s2 else 0.5)
        return np.array([0.0, 0.0, v]), np.array([v])

    out = rkmk_adaptive(f, (0.0, 4.0), np.eye(3), np.zeros(1), rtol=1e-10, atol=1e-12, switch_times=(s1, s2, 7.0))
    assert s1 in out.t_steps and s2 in out.t_steps
    exact = s1 - 2.0 * (s2 - s1) + 0.5 * (4.0 - s2)
    assert abs(out.y[-1, 0] - exact) < 1e-12
    assert np.max(np.abs(out.R[-1] - so3.expm_so3([0.0, 0.0, exact]))) < 1e-12
    # without the switching times the jumps fall inside steps: the error is far larger
    blind = rkmk_adaptive(f, (0.0, 4.0), np.eye(3), np.zeros(1), rtol=1e-10, atol=1e-12)
    assert abs(blind.y[-1, 0] - exact) > 1e3 * abs(out.y[-1, 0] - exact) + 1e-12


def test_dexpinv_exact_inverts_dexp_at_small_and_large_angles(rng):
    def dexp(w):
        """The closed form of the differential of exp (its coefficients by their series below 0.05, where
        1 - cos and t - sin cancel)."""
        th = np.linalg.norm(w)
        K = so3.hat(w)
        if th < 0.05:
            c1, c2 = 0.5 - th**2 / 24 + th**4 / 720, 1 / 6 - th**2 / 120 + th**4 / 5040
        else:
            c1, c2 = (1 - np.cos(th)) / th**2, (th - np.sin(th)) / th**3
        return np.eye(3) + c1 * K + c2 * K @ K

    for scale in (3e-4, 1e-2, 0.5, 2.5):
        for _ in range(5):
            th, a = rng.normal(size=3), rng.normal(size=3)
            th *= scale / np.linalg.norm(th)
            assert np.allclose(dexp(th) @ np.array(dexpinv_exact(th, a)), a, rtol=0, atol=1e-13), (scale, th)


def test_dexpinv_exact_takes_plain_sequences(rng):
    """Theta and A given as lists or tuples (the branch that is not an ndarray's .tolist()) give the
    same exact inverse: dexp_Theta applied to it returns A (mutation testing, issue 10 item 7)."""
    for scale in (1e-2, 1.5):
        th, a = rng.normal(size=3), rng.normal(size=3)
        th *= scale / np.linalg.norm(th)
        K, n = so3.hat(th), np.linalg.norm(th)
        dexp = np.eye(3) + (1 - np.cos(n)) / n**2 * K + (n - np.sin(n)) / n**3 * K @ K
        for args in ((list(th), list(a)), (tuple(th), tuple(a)), (th, list(a)), (list(th), a)):
            assert np.allclose(dexp @ np.array(dexpinv_exact(*args)), a, rtol=0, atol=1e-12), args


def test_scalar_exponentials_match_so3(rng):
    for scale in (1e-5, 1e-3, 1.0, 3.0):
        a = rng.normal(size=3)
        a *= scale / np.linalg.norm(a)
        assert np.allclose(expm_vec(a), so3.expm_so3(a), rtol=0, atol=1e-15)
    many = rng.normal(size=(20, 3)) * np.logspace(-6, 0.5, 20)[:, None]
    assert np.allclose(_expm_many(many), so3.expm_so3(many), rtol=0, atol=1e-15)


def test_bad_input_and_failure_are_reported():
    for kw, match in ((dict(rtol=0.0), "rtol"), (dict(atol=-1.0), "atol"), (dict(rtol=1e-16), "rtol"),
                      (dict(t_eval=[1.0, 0.5]), "t_eval"), (dict(t_eval=[0.0, 9.0]), "t_eval")):
        with pytest.raises(ValueError, match=match):
            rkmk_adaptive(_f, (0.0, T), R0, W0, **kw)
    with pytest.raises(ValueError, match="t_span"):
        rkmk_adaptive(_f, (1.0, 0.0), R0, W0)
    with pytest.raises(ValueError, match="pair"):
        rkmk_adaptive(_f, (0.0, T), R0, W0, pair="RK4")
    with pytest.raises(ValueError, match="rotation"):
        rkmk_adaptive(_f, (0.0, T), 2 * R0, W0)
    # a right-hand side that turns to NaN at t = 1: the step shrinks to rounding, and the error says where
    nan_f = lambda t, R, W: (R @ W, _euler(W) * (np.nan if t > 1.0 else 1.0))  # noqa: E731
    with pytest.raises(RuntimeError, match=r"below rounding at t = (1\.0|0\.9999)"):
        rkmk_adaptive(nan_f, (0.0, T), R0, W0)
    with pytest.raises(RuntimeError, match="max_steps"):
        rkmk_adaptive(_f, (0.0, T), R0, W0, rtol=1e-12, atol=1e-12, max_steps=5)


def test_dexpinv_exact_to_rounding_at_its_series_boundary():
    # just below |Theta|^2 = 1e-6 the series c = 1/12 + t^2/720 + t^4/30240 replaces
    # (1 - (t/2) cot(t/2)) / t^2; against 40-digit mpmath the result is exact to rounding (a wrong
    # sign of the t^2 term would be 3.5e-15 off)
    import mpmath as mp

    mp.mp.dps = 40
    theta = np.array([0.6e-3, -0.5e-3, 0.55e-3])          # |Theta|^2 = 9.1e-7
    a = np.array([1.0, 1.2, 0.0])                         # perpendicular to Theta: c matters most
    t = mp.sqrt(sum(mp.mpf(x) ** 2 for x in theta))
    c = (1 - (t / 2) * mp.cot(t / 2)) / t**2
    T, A = [mp.mpf(x) for x in theta], [mp.mpf(x) for x in a]
    c1 = [T[1] * A[2] - T[2] * A[1], T[2] * A[0] - T[0] * A[2], T[0] * A[1] - T[1] * A[0]]
    c2 = [T[1] * c1[2] - T[2] * c1[1], T[2] * c1[0] - T[0] * c1[2], T[0] * c1[1] - T[1] * c1[0]]
    ref = np.array([float(A[i] - c1[i] / 2 + c * c2[i]) for i in range(3)])
    got = np.array(dexpinv_exact(theta, a))
    assert np.max(np.abs(got - ref)) < 5e-16
