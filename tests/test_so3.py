"""SO(3) tools: against scipy's matrix exponential, group structure, round trips, input errors."""

import numpy as np
import pytest
from scipy.linalg import expm

from rollingrobots import so3
from rollingrobots.liegroup import dexpinv_so3

U = np.finfo(float).eps / 2                                           # the unit roundoff, 2^-53


def _log_tolerance(a):
    """Elementwise bound on logm_so3(R) - a for R the rounded exp(hat(a)).

    R's entries carry their rounding (U of entries of size <= 1), and the log reads them through
    sums and differences, then atan2, a norm, a division and a product (one U each): at most about
    6 U of the result, 8 U allowed.  That bound is relative to each component a_k, except for the
    part of the axis that comes out of a cancellation: below pi/2 the skew part sin(t) n of an
    entry is read beside its symmetric part (1 - cos t) n_k n_j, above pi/2 the other way round,
    so a component gets the absolute rounding min(tan(t/2), cot(t/2)) |a| on top.  Near 0 and near
    pi that factor vanishes and the bound is elementwise relative: 8 ulps of each component."""
    a = np.asarray(a, float)
    t = np.linalg.norm(a, axis=-1, keepdims=True)
    half = np.abs(np.tan(t / 2))                                     # t may round just above pi
    cross = np.where(t > 0, np.minimum(half, 1 / np.where(half > 0, half, 1.0)), 0.0)
    return 8 * U * (np.abs(a) + cross * t)


def _mp_rodrigues(a):
    """exp(hat(a)) to 40 digits (Rodrigues' formula in mpmath), with the elementwise size of its
    terms |I| + |sin(t)/t K| + |(1 - cos t)/t^2 K^2| and t |dR/dt| at a fixed axis, as floats."""
    import mpmath as mp

    with mp.workdps(40):
        x = [mp.mpf(float(v)) for v in a]
        t = mp.sqrt(sum(v * v for v in x))
        K = mp.matrix([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])
        if t == 0:
            return np.eye(3), np.eye(3), np.zeros((3, 3))
        sK, cKK = mp.sin(t) / t * K, (1 - mp.cos(t)) / t**2 * K * K
        N = K / t
        dR = -mp.sin(t) * mp.eye(3) + mp.cos(t) * N + mp.sin(t) * (mp.eye(3) + N * N)
        f = lambda M: np.array(M.tolist(), dtype=float)  # noqa: E731  (rounds each entry once)
        return f(mp.eye(3) + sK + cKK), np.eye(3) + np.abs(f(sK)) + np.abs(f(cKK)), float(t) * np.abs(f(dR))



def test_hat_is_cross_product(rng):
    a, b = rng.normal(size=(2, 50, 3))
    np.testing.assert_allclose(so3.hat(a) @ b[..., None], np.cross(a, b)[..., None], atol=1e-14)


def test_vee_inverts_hat_and_rejects_non_skew(rng):
    a = rng.normal(size=(7, 3))
    np.testing.assert_array_equal(so3.vee(so3.hat(a)), a)
    with pytest.raises(ValueError, match="not skew-symmetric"):
        so3.vee(np.eye(3))


def test_rodrigues_matches_scipy_expm(rng):
    a = rng.normal(size=(20, 3)) * 2
    a[0] = [1e-7, -2e-7, 3e-8]  # the small-angle branch
    for ai, Ri in zip(a, so3.expm_so3(a)):
        np.testing.assert_allclose(Ri, expm(so3.hat(ai)), atol=1e-13)


def test_exponential_is_a_one_parameter_group(rng):
    a = rng.normal(size=3)
    np.testing.assert_allclose(so3.expm_so3(0.3 * a) @ so3.expm_so3(0.7 * a), so3.expm_so3(a), atol=1e-13)
    assert so3.is_rotation(so3.expm_so3(rng.normal(size=(10, 3)))).all()


def test_log_inverts_exp_at_every_angle_including_pi(rng):
    """Uniform angles over the whole of [0, pi], through the library's own expm, elementwise.
    The tolerance is _log_tolerance's (see there): a few ulps of each component, plus R's rounding
    for a component much smaller than |a| at middle angles."""
    n = rng.normal(size=(400, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    theta = np.concatenate([rng.uniform(0, np.pi, size=395), [0.0, np.pi / 2, np.pi - 1e-3,
                                                               np.nextafter(np.pi, 0), np.pi]])
    a = theta[:, None] * n
    got = so3.logm_so3(so3.expm_so3(a))
    # at pi, and at the double below it (sin = 4e-16, R's rounding), the sign is R's rounding: +-a
    got[-2:] *= np.sign(np.sum(got[-2:] * a[-2:], axis=1))[:, None]
    assert np.all(np.abs(got - a) <= _log_tolerance(a)), np.max(np.abs(got - a) / _log_tolerance(a))


def test_log_of_the_identity_whose_trace_rounds_above_three():
    """Q Q^T for a rotation Q is the identity up to rounding, and its computed trace can exceed 3 (by 4.4e-16
    here, so (tr R - 1) / 2 > 1 and arccos of it is nan): the log is still finite, and 0 to rounding
    (mutation testing, issue 10 item 7: the clip of the cosine at 1 was not tested)."""
    Q = so3.expm_so3(2.0 * np.random.default_rng(0).normal(size=(4, 3))[3])
    R = Q @ Q.T
    assert np.trace(R) > 3.0                          # the case itself (else this test checks nothing)
    a = so3.logm_so3(R)
    assert np.all(np.isfinite(a)) and np.max(np.abs(a)) < 1e-15


def test_quaternion_round_trip_and_homomorphism(rng):
    q = rng.normal(size=(40, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    np.testing.assert_allclose(so3.rot_to_quat(so3.quat_to_rot(q)), q, atol=1e-12)
    p = np.roll(q, 1, axis=0)
    np.testing.assert_allclose(so3.quat_to_rot(so3.quat_multiply(p, q)),
                               so3.quat_to_rot(p) @ so3.quat_to_rot(q), atol=1e-13)


def test_quaternion_of_exponential():
    theta, n = 0.9, np.array([0.0, 0.6, 0.8])
    q = np.concatenate([[np.cos(theta / 2)], np.sin(theta / 2) * n])
    np.testing.assert_allclose(so3.quat_to_rot(q), so3.expm_so3(theta * n), atol=1e-14)


def test_bad_inputs_name_the_problem():
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\); got shape \(4,\)"):
        so3.hat([1.0, 2.0, 3.0, 4.0])
    with pytest.raises(ValueError, match="not unit"):
        so3.quat_to_rot([1.0, 0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match="not a rotation"):
        so3.logm_so3(2 * np.eye(3))


# --- checks added for mutation testing (issue 10 item 7): each one could fail for a real reason ---------


S = np.sqrt(0.5)


@pytest.mark.parametrize("q", [(1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1), (0, S, S, 0), (0, S, 0, S),
                               (0, 0, S, S), (S, S, 0, 0), (S, 0, S, 0), (S, 0, 0, S)])
def test_half_turns_and_quarter_turns_have_their_exact_quaternions(q):
    """Shepperd's method picks the largest of 4 q_k^2 so that half-turns (q0 = 0) and rotations about
    coordinate-plane axes (two zero components) come out exactly; a wrong pick divides by zero there."""
    q = np.array(q, float)
    got = so3.rot_to_quat(so3.quat_to_rot(q))
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(abs(got @ q), 1.0, atol=1e-14)       # the same rotation (q and -q)
    np.testing.assert_allclose(np.linalg.norm(got), 1.0, atol=1e-15)


def test_rot_to_quat_refuses_non_rotations_unless_told_the_tolerance():
    R = so3.expm_so3([0.3, -0.2, 0.5])
    with pytest.raises(ValueError, match="not a rotation"):
        so3.rot_to_quat(2 * R)
    with pytest.raises(ValueError, match="not a rotation"):
        so3.rot_to_quat((1 + 1e-6) * R)                               # default atol 1e-8
    q = so3.rot_to_quat((1 + 1e-6) * R, atol=1e-3)                    # a caller's looser tolerance
    np.testing.assert_allclose(so3.quat_to_rot(q), R, atol=1e-5)


def test_vee_tolerance_and_leading_axes(rng):
    A = so3.hat([1.0, 2.0, 3.0])
    A[0, 1] += 1e-6                                                   # not skew within the default 1e-9
    with pytest.raises(ValueError, match="not skew-symmetric"):
        so3.vee(A)
    np.testing.assert_allclose(so3.vee(A, atol=1e-5), [1.0, 2.0, 3.0], atol=1e-5)
    assert so3.vee(so3.hat([1.0, 2.0, 3.0])).shape == (3,)
    a = rng.normal(size=(2, 4, 3))
    np.testing.assert_array_equal(so3.vee(so3.hat(a)), a)
    assert so3.vee(np.zeros((0, 3, 3))).shape == (0, 3)               # an empty batch is not an error


def test_shape_errors_name_the_argument():
    with pytest.raises(ValueError, match=r"a must have shape \(\.\.\., 3\); got shape \(\)"):
        so3.hat(1.0)
    with pytest.raises(ValueError, match=r"p must have shape \(\.\.\., 4\)"):
        so3.quat_multiply([1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 4\)"):
        so3.quat_multiply([1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"A must have shape \(\.\.\., 3, 3\)"):
        so3.vee(np.eye(2))
    with pytest.raises(ValueError, match=r"R must have shape \(\.\.\., 3, 3\)"):
        so3.rot_to_quat(np.eye(2))


# --- the truncated dexp^{-1} series of RKMK4 (rollingrobots.liegroup) -------------------------------
# The truncated dexp^{-1} series of the RKMK4 integrator against the exact inverse derivative of exp.
#
# For u in R^3 (theta = |u|), the exact dexp^{-1}_u(a) on so(3) is (Iserles et al., Acta Numerica 2000)
#
#     a - 1/2 u x a + (1 - (theta/2) cot(theta/2)) / theta^2  u x (u x a),
#
# whose coefficient expands as 1/12 + theta^2/720 + ...  RKMK4 needs the series to O(theta^2):
# the truncation's error must shrink like |u|^4 (observed order 4).  A wrong coefficient shows as a
# lower order (1/2 wrong: order 1; 1/12 wrong: order 2), which planar (commuting) motions cannot see.




def _exact_dexpinv(u, a):
    theta = np.linalg.norm(u)
    coef = (1.0 - 0.5 * theta / np.tan(0.5 * theta)) / theta**2
    return a - 0.5 * np.cross(u, a) + coef * np.cross(u, np.cross(u, a))


def _dexp(u, b, h=1e-6):
    """dexp_u(b) by its definition, d/dt exp(u + t b) exp(-u) at t = 0 (central difference), as a vector."""
    E = (so3.expm_so3(u + h * b) - so3.expm_so3(u - h * b)) / (2 * h) @ so3.expm_so3(u).T
    return so3.vee(0.5 * (E - E.T))


def test_exact_formula_inverts_the_derivative_of_exp(rng):
    """The reference itself, checked from the definition of dexp (so it is not a copy of the series)."""
    for _ in range(5):
        u, a = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(_dexp(u, _exact_dexpinv(u, a)), a, atol=1e-8)


def test_truncated_series_has_observed_order_four(rng):
    u0, a = rng.normal(size=3), rng.normal(size=3)
    u0 /= np.linalg.norm(u0)
    scales = 0.4 / 2.0 ** np.arange(5)
    err = [np.linalg.norm(dexpinv_so3(s * u0, a) - _exact_dexpinv(s * u0, a)) for s in scales]
    orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all((orders > 3.8) & (orders < 4.2)), orders
    # and the leading error term is the next one of the series, theta^2/720 u x (u x a)
    s = scales[-1]
    lead = s**2 / 720.0 * np.cross(s * u0, np.cross(s * u0, a))
    np.testing.assert_allclose(_exact_dexpinv(s * u0, a) - dexpinv_so3(s * u0, a), lead, rtol=1e-2, atol=1e-14)


def test_vectorized_over_leading_axes(rng):
    u, a = rng.normal(size=(4, 3)) * 0.1, rng.normal(size=(4, 3))
    np.testing.assert_allclose(dexpinv_so3(u, a), [dexpinv_so3(ui, ai) for ui, ai in zip(u, a)], atol=1e-15)


def test_log_of_half_turns_about_any_axis(rng):
    """At theta = pi the trace can round below -1; the angle must stay pi, not NaN, and the vector is
    +-a elementwise (the skew part is sin(pi) = 1.2e-16 plus rounding: its sign is noise)."""
    n = rng.normal(size=(50, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    a = np.pi * n
    got = so3.logm_so3(so3.expm_so3(a))
    got *= np.sign(np.sum(got * a, axis=1))[:, None]
    assert np.all(np.abs(got - a) <= _log_tolerance(a))


def test_logm_tolerance_and_shape_errors():
    R = so3.expm_so3([0.3, -0.2, 0.5])
    with pytest.raises(ValueError, match="not a rotation"):
        so3.logm_so3((1 + 1e-6) * R)                                  # default atol 1e-8
    np.testing.assert_allclose(so3.logm_so3((1 + 1e-6) * R, atol=1e-3), [0.3, -0.2, 0.5], atol=1e-5)
    with pytest.raises(ValueError, match=r"R must have shape \(\.\.\., 3, 3\)"):
        so3.logm_so3(np.eye(2))


@pytest.mark.parametrize("theta", [1e-6, 3e-5, 9e-5, 1.1e-4, 1e-3])
def test_rodrigues_coefficients_near_zero_against_the_exact_functions(theta, rng):
    """exp(K) - I = (sin t / t) K + ((1 - cos t) / t^2) K^2 with the coefficients evaluated stably
    (sinc, and 2 sin^2(t/2) / t^2): the Taylor branch below 1e-4 and the closed branch above must
    both match to 1e-12 relative, which a wrong coefficient of sin(t)/t's series (an O(t^2) error)
    cannot.  (The t^2 term of (1 - cos t)/t^2 changes R's entries by about t^4/24 n_k n_j, 1e-18
    below t = 1e-4: hundreds of ulps of an off-diagonal entry of size t, which this test's
    tolerance, relative to the largest entry, cannot see; test_expm_against_mpmath_elementwise
    does.)"""
    n = rng.normal(size=3)
    a = theta * n / np.linalg.norm(n)
    K = so3.hat(a)
    s = np.sinc(theta / np.pi)
    c = 0.5 * np.sinc(theta / (2 * np.pi)) ** 2
    exact = s * K + c * K @ K
    got = so3.expm_so3(a) - np.eye(3)
    # the diagonal of R - I loses its digits to cancellation against 1: one ulp of 1 is allowed
    np.testing.assert_allclose(got, exact, rtol=0, atol=1e-12 * np.max(np.abs(exact)) + np.spacing(1.0))


def test_integer_and_unsigned_inputs_are_converted_before_negation():
    """-a of an unsigned integer array wraps around (-3 -> 253); the tools convert to float first."""
    for dtype in (np.int64, np.uint8):
        np.testing.assert_array_equal(so3.hat(np.array([1, 2, 3], dtype=dtype)), so3.hat([1.0, 2.0, 3.0]))
        np.testing.assert_allclose(so3.expm_so3(np.array([0, 0, 1], dtype=dtype)), so3.expm_so3([0.0, 0.0, 1.0]))


def test_a_reflection_is_not_a_rotation():
    assert not so3.is_rotation(-np.eye(3))                            # orthogonal, det -1
    assert so3.is_rotation(np.eye(3) + 1e-9) and not so3.is_rotation(np.eye(3) + 1e-7)
    assert so3.is_rotation(np.eye(3) + 1e-7, atol=1e-6)


# --- rkmk4's inputs and its Euclidean stages (the 3-D rotation test lives with the integrator's tests) ---


def test_rkmk4_single_step_is_exact_for_a_constant_angular_velocity():
    """R' = hat(w) R with w constant: R(T) = exp(T hat(w)) R0 for any number of steps, one included."""
    from rollingrobots.liegroup import rkmk4

    w = np.array([0.3, -0.4, 1.2])
    R0 = so3.expm_so3([0.1, 0.2, 0.3])
    for n in (1, 3):
        t, R, y = rkmk4(lambda t, R, y: (w, np.zeros(1)), (0.0, 2.0), R0, np.zeros(1), n_steps=n)
        assert len(t) == n + 1 and R.shape == (n + 1, 3, 3)
        np.testing.assert_allclose(R[-1], so3.expm_so3(2.0 * w) @ R0, atol=1e-13)


@pytest.mark.parametrize("n_steps, t_span", [(0, (0.0, 1.0)), (-1, (0.0, 1.0)), (2.5, (0.0, 1.0)), (4, (1.0, 0.0)),
                                             (4, (0.0, 0.0)), (4, (0.0, np.inf)), (4, (np.nan, 1.0))])
def test_rkmk4_rejects_bad_steps_and_spans(n_steps, t_span):
    from rollingrobots.liegroup import rkmk4

    with pytest.raises(ValueError, match="n_steps" if t_span == (0.0, 1.0) else "t_span"):
        rkmk4(lambda t, R, y: (np.zeros(3), np.zeros(1)), t_span, np.eye(3), np.zeros(1), n_steps=n_steps)


def test_rkmk4_euclidean_stages_are_fourth_order_when_coupled_to_the_rotation():
    """y' = R[0, 1] + cos(t) with R spinning at rate 2 about e3 from R(0) = I: R[0, 1] = -sin(2t), so
    y(t) = (cos 2t - 1)/2 + sin t.  The stages must evaluate R and y at the right points: order 4."""
    from rollingrobots.liegroup import rkmk4

    w = np.array([0.0, 0.0, 2.0])
    f = lambda t, R, y: (w, np.array([R[0, 1] + np.cos(t)]))  # noqa: E731
    T = 3.0
    exact = (np.cos(2 * T) - 1) / 2 + np.sin(T)
    err = [abs(rkmk4(f, (0.0, T), np.eye(3), np.zeros(1), n_steps=n)[2][-1, 0] - exact) for n in (10, 20, 40)]
    orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all((orders > 3.7) & (orders < 4.3)), orders


def test_log_of_exact_half_turns_and_of_rotations_just_short_of_pi():
    """At theta = pi exactly the skew part vanishes and the axis comes from R + I = 2 n n^T; just short
    of pi the axis's sign must follow the skew part (whichever row of R + I gave the axis)."""
    for k, R in enumerate((np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]))):
        np.testing.assert_array_equal(so3.logm_so3(R), np.pi * np.eye(3)[k])    # the sign rule: +e_k
    for axis in ([0.0, 0.6, -0.8], [-0.6, 0.0, 0.8], [0.48, -0.6, -0.64], [-1.0, 0.0, 0.0]):
        for eps in (1e-3, 1.0001e-4, 0.9999e-4, 1e-5, 1e-9):      # 1e-4: the old branch threshold
            a = (np.pi - eps) * np.array(axis) / np.linalg.norm(axis)
            got = so3.logm_so3(so3.expm_so3(a))
            assert np.all(np.abs(got - a) <= _log_tolerance(a)), (axis, eps, got - a)


def test_sin_coefficient_of_the_series_branch_to_a_few_ulps(rng):
    """The skew part of exp(K) is (sin t / t) K exactly; in the series branch (t < 1e-4) it must match
    the stably evaluated sinc to 10 ulps, which a wrong t^4 term (off by 1e-14 relative) cannot."""
    off = ~np.eye(3, dtype=bool)
    for theta in (5e-5, 9e-5):
        n = rng.normal(size=3)
        a = theta * n / np.linalg.norm(n)
        R, K = so3.expm_so3(a), so3.hat(a)
        skew = 0.5 * (R - R.T)
        np.testing.assert_allclose(skew[off], np.sinc(theta / np.pi) * K[off], rtol=2e-15, atol=0)


def test_complex_inputs_keep_their_imaginary_part():
    """Complex-step derivatives go through hat, expm_so3 and quat_to_rot: d/dx f = Im f(x + ih)/h."""
    h = 1e-30
    a, da = np.array([0.3, -0.2, 0.5]), np.array([1.0, 0.5, -0.3])
    K = so3.hat(a + 1j * h * da)
    np.testing.assert_allclose(K.imag / h, so3.hat(da), atol=1e-15)
    q, dq = np.array([0.5, 0.5, 0.5, 0.5]), np.array([0.0, 1.0, -1.0, 0.0]) / np.sqrt(2)   # dq . q = 0
    dR = so3.quat_to_rot(q + 1j * h * dq).imag / h
    fd = (so3.quat_to_rot(q + 1e-6 * dq) - so3.quat_to_rot(q - 1e-6 * dq)) / 2e-6
    np.testing.assert_allclose(dR, fd, atol=1e-8)
    assert np.iscomplexobj(so3.vee(so3.hat(1j * a)))


def test_integer_matrices_and_batches_of_matrices():
    assert so3.is_rotation(np.eye(3, dtype=int))
    np.testing.assert_array_equal(so3.logm_so3(np.eye(3, dtype=int)), np.zeros(3))
    batch = np.stack([np.eye(3), 2 * np.eye(3), so3.expm_so3([0.1, 0.2, 0.3])])
    np.testing.assert_array_equal(so3.is_rotation(batch), [True, False, True])   # one verdict per matrix


def test_errors_name_the_argument_and_the_value():
    with pytest.raises(TypeError, match="a must be numeric, got dtype <U1"):
        so3.hat(["x", "y", "z"])
    with pytest.raises(ValueError, match=r"a must have shape \(\.\.\., 3\)"):
        so3.expm_so3([1.0, 2.0])
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 4\)"):
        so3.quat_to_rot([1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"R must have shape \(\.\.\., 3, 3\)"):
        so3.is_rotation(np.eye(2))
    with pytest.raises(ValueError, match=r"max \| \|q\| - 1 \| = 0\.01 "):
        so3.quat_to_rot([1.01, 0.0, 0.0, 0.0])


def test_expm_of_zero_and_of_tiny_angles_is_finite_and_exact():
    # the series branch below |a| = 1e-4: at a = 0 Rodrigues' coefficients are 0/0, and just above
    # zero (1 - cos t)/t^2 loses every digit to cancellation; the series keeps both exact
    assert np.array_equal(so3.expm_so3(np.zeros(3)), np.eye(3))
    a = np.array([3e-9, -4e-9, 1.2e-8])
    K = so3.hat(a)
    np.testing.assert_allclose(so3.expm_so3(a), np.eye(3) + K + K @ K / 2, rtol=0, atol=1e-22)
    batch = so3.expm_so3(np.array([[0.0, 0.0, 0.0], [0.3, -0.2, 0.5]]))
    assert np.all(np.isfinite(batch)) and np.allclose(batch[1], expm(so3.hat([0.3, -0.2, 0.5])))


# --- against 40-digit mpmath: logm through pi, expm near 0 and near pi ---------------------------------


EPS_TO_PI = [1e-2, 1e-3, 1.0001e-4, 0.9999e-4, 1e-5, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14]
SMALL_ANGLES = [1e-2, 1.1e-4, 0.9e-4, 1e-5, 1.1e-6, 0.9e-6, 1e-7, 1e-8, 1e-12]


def _axes(seed, k=5):
    n = np.random.default_rng(seed).normal(size=(k, 3))
    return n / np.linalg.norm(n, axis=1, keepdims=True)


@pytest.mark.parametrize("eps", EPS_TO_PI)
def test_logm_near_pi_against_mpmath_elementwise(eps):
    """R is exp(hat(a)) at 40 digits, rounded once per entry, for t = |a| = pi - eps: its log is a
    to 8 ulps of each component (_log_tolerance; near pi its cross term is eps/2 |a|).  The branch
    that read the axis from (R + I)/2 below eps = 1e-4 was off by about eps (9.8e-5 at 0.9999e-4):
    hundreds of billions of ulps."""
    for a in (np.pi - eps) * _axes(int(1 / eps) % 2**32):
        R = _mp_rodrigues(a)[0]
        got = so3.logm_so3(R)
        assert np.all(np.abs(got - a) <= _log_tolerance(a)), (a, (got - a) / a / U)


def test_logm_at_pi_against_mpmath_elementwise():
    """At |a| = pi (the double nearest pi) the skew part of R is sin(pi) n = 1.2e-16 n plus rounding, so
    the log is +-a, each to 8 ulps; exactly symmetric half-turns follow the stated sign rule."""
    for a in np.pi * _axes(7, 10):
        got = so3.logm_so3(_mp_rodrigues(a)[0])
        got *= np.sign(got @ a)
        assert np.all(np.abs(got - a) <= _log_tolerance(a)), (a, (got - a) / a / U)
    # exactly symmetric R = 2 n n^T - I: the sign rule makes the largest component positive (the
    # first one on a tie), whichever sign n had
    for n, want in (([0.0, -0.6, -0.8], [0.0, 0.6, 0.8]), ([-1.0, 1.0, 0.0], [1.0, -1.0, 0.0]),
                    ([0.48, -0.6, -0.64], [-0.48, 0.6, 0.64])):
        n, want = np.array(n) / np.linalg.norm(n), np.array(want) / np.linalg.norm(want)
        R = 2 * np.outer(n, n) - np.eye(3)
        got = so3.logm_so3(R)
        assert np.all(np.abs(got - np.pi * want) <= 8 * U * np.pi), (n, got)


@pytest.mark.parametrize("theta", SMALL_ANGLES)
def test_logm_of_small_rotations_against_mpmath_elementwise(theta):
    """Small angles, where the old code returned the skew part itself below t = 1e-6 (off by t^2/6
    relative: 1.2e3 ulps at t = 0.9e-6)."""
    for a in theta * _axes(int(1 / theta) % 2**32 + 1):
        got = so3.logm_so3(_mp_rodrigues(a)[0])
        assert np.all(np.abs(got - a) <= _log_tolerance(a)), (a, (got - a) / a / U)


@pytest.mark.parametrize("theta", [np.pi - e for e in EPS_TO_PI] + [np.pi, 3.0, 2.0, 1.0, 0.3] + SMALL_ANGLES)
def test_expm_against_mpmath_elementwise(theta):
    """Each entry of expm_so3(a) within 8 ulps of the size of its terms (|I| + |sin(t)/t K| +
    |(1 - cos t)/t^2 K^2|; a sum of three rounded terms carries a few ulps of that), plus 8 ulps of
    t |dR/dt|: the angle t = sqrt(a . a) is itself rounded (two ulps: the sum of squares and the
    root), which near pi moves the small entries (those where 2 n_k n_j and sin(t) n_m are both
    small) by up to 1e4 ulps of their own size.  The closed form of (1 - cos t)/t^2 lost up to 3e5
    ulps just above the series (t = 1.1e-4) before it was written with the half angle; and the t^2
    term of its series moves the off-diagonal entries by hundreds of ulps at t = 0.9e-4."""
    for a in theta * _axes(int(theta * 1e6) % 2**32 + 2):
        exact, size, dtheta = _mp_rodrigues(a)
        err = np.abs(so3.expm_so3(a) - exact)
        assert np.all(err <= 8 * U * (size + dtheta)), (a, np.max(err / (size + dtheta)) / U)


@pytest.mark.parametrize("theta", [np.pi - e for e in EPS_TO_PI] + [np.pi, 3.0, 2.0, 1.0, 0.3] + SMALL_ANGLES)
def test_closed_form_rodrigues_rows_and_one_against_mpmath_elementwise(theta):
    """expm_so3_rows (arrays, the integrators' batches) and expm_so3_one (Python floats, one
    vector) write hat(a)^2 as a a^T - |a|^2 I instead of a matrix product: the same bound as
    expm_so3 against 40-digit Rodrigues, and the two agree with each other to the last bit
    but for the sine's rounding (NumPy's and libm's may differ by an ulp)."""
    axes = theta * _axes(int(theta * 1e6) % 2**32 + 2)
    rows = so3.expm_so3_rows(np.asarray(axes, float))
    for a, R_rows in zip(axes, rows):
        exact, size, dtheta = _mp_rodrigues(a)
        R_one = np.array(so3.expm_so3_one(*map(float, a)))
        for R in (R_rows, R_one):
            err = np.abs(R - exact)
            assert np.all(err <= 8 * U * (size + dtheta)), (a, np.max(err / (size + dtheta)) / U)
        assert np.all(np.abs(R_rows - R_one) <= 4 * U), a


def test_closed_form_rodrigues_against_scipy_expm_and_at_its_edges():
    """Against scipy.linalg.expm of hat(a) (Pade, an independent method) on random vectors of
    every size from 1e-8 to 1e2, stacked (..., 3) shapes, the series' threshold, and overflow
    (NaN, as expm_so3)."""
    rng = np.random.default_rng(11)
    a = rng.normal(size=(200, 3)) * 10.0 ** rng.uniform(-8, 2, size=(200, 1))
    a[:4] = [[1e-4, 0, 0], [np.nextafter(1e-4, 0), 0, 0], [0, 0, 0], [0, 0, -np.pi]]
    want = np.array([expm(so3.hat(v)) for v in a])
    rows = so3.expm_so3_rows(a)
    one = np.array([so3.expm_so3_one(*v) for v in a.tolist()])
    # the angle's rounding (an ulp of |a|) moves R by about that much, and Pade's scaling and
    # squaring has its own: expm_so3 itself is 1.1e-14 (1 + |a|) from it here, so is this
    tol = 3e-14 * (1.0 + np.linalg.norm(a, axis=1))[:, None, None]
    assert np.all(np.abs(so3.expm_so3(a) - want) <= tol)
    for R in (rows, one):
        assert np.all(np.abs(R - want) <= tol)
        assert np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))) < 1e-14
    assert so3.expm_so3_rows(a.reshape(20, 10, 3)).shape == (20, 10, 3, 3)
    np.testing.assert_array_equal(so3.expm_so3_rows(a.reshape(20, 10, 3)).reshape(200, 3, 3), rows)
    with np.errstate(all="ignore"):
        assert np.isnan(so3.expm_so3_rows(np.array([[1e300, 0.0, 0.0]]))).all()
    assert np.isnan(so3.expm_so3_one(1e300, 0.0, 0.0)).all()
    assert np.isnan(so3.expm_so3_one(np.nan, 0.0, 0.0)).all()
