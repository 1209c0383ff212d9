"""SO(3) tools: against scipy's matrix exponential, group structure, round trips, input errors."""

import numpy as np
import pytest
from scipy.linalg import expm

from rollingrobots import so3
from rollingrobots.liegroup import dexpinv_so3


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


def test_log_inverts_exp_including_near_pi(rng):
    a = rng.normal(size=(30, 3))
    a = a / np.linalg.norm(a, axis=1, keepdims=True) * rng.uniform(0, np.pi - 1e-3, size=(30, 1))
    np.testing.assert_allclose(so3.logm_so3(so3.expm_so3(a)), a, atol=1e-9)
    axis = np.array([0.0, 0.6, 0.8])
    R = so3.expm_so3((np.pi - 1e-6) * axis)
    np.testing.assert_allclose(so3.expm_so3(so3.logm_so3(R)), R, atol=1e-6)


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
    """At theta = pi the trace can round below -1; the angle must stay pi, not NaN."""
    n = rng.normal(size=(50, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    a = so3.logm_so3(so3.expm_so3(np.pi * n))
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), np.pi, atol=1e-7)
    np.testing.assert_allclose(so3.expm_so3(a), so3.expm_so3(np.pi * n), atol=1e-7)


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
    cannot.  (The t^2 term of (1 - cos t)/t^2 changes R by less than 1e-19 below t = 1e-4: under
    the rounding of R's entries, so no test in double precision can see it.)"""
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
    for R in (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])):
        a = so3.logm_so3(R)
        np.testing.assert_allclose(np.linalg.norm(a), np.pi, atol=1e-12)
        np.testing.assert_allclose(so3.expm_so3(a), R, atol=1e-12)
    for axis in ([0.0, 0.6, -0.8], [-0.6, 0.0, 0.8], [0.48, -0.6, -0.64], [-1.0, 0.0, 0.0]):
        a = (np.pi - 1e-5) * np.array(axis) / np.linalg.norm(axis)
        np.testing.assert_allclose(so3.logm_so3(so3.expm_so3(a)), a, atol=1e-4)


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
