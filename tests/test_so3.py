"""SO(3) tools: against scipy's matrix exponential, group structure, round trips, input errors."""

import numpy as np
import pytest
from scipy.linalg import expm

from rollingrobots import so3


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
