"""so3's tolerances are "within atol" (``<=``): an input that meets one exactly is accepted. With
atol = 0 an exactly skew matrix (``hat(v)``, whose A + A^T is exactly zero) and the identity (whose
R^T R - I and det R - 1 are exactly zero) sit on the boundary, and the smallest defect above it is
refused.  (Mutation testing: the strict and the inclusive comparison were told apart by no test.)"""

import numpy as np
import pytest

from rollingrobots import so3


def test_vee_accepts_an_exactly_skew_matrix_at_zero_tolerance():
    v = np.array([0.3, -1.25, 2.0])
    A = so3.hat(v)
    assert np.max(np.abs(A + A.T)) == 0.0
    assert np.array_equal(so3.vee(A, atol=0.0), v)
    B = A.copy()
    B[0, 0] = 2.0**-60                       # A + A^T is 2^-59 there: above a zero tolerance
    with pytest.raises(ValueError, match="skew-symmetric"):
        so3.vee(B, atol=0.0)


def test_the_identity_is_a_rotation_at_zero_tolerance():
    I = np.eye(3)
    assert np.max(np.abs(I.T @ I - I)) == 0.0 and np.linalg.det(I) == 1.0
    assert bool(so3.is_rotation(I, atol=0.0))
    # a half-turn about z has exact entries too: R^T R = I and det R = 1 exactly
    Rz = np.diag([-1.0, -1.0, 1.0])
    assert bool(so3.is_rotation(Rz, atol=0.0))
    # the smallest orthogonality defect is refused at zero tolerance, and accepted within it
    S = np.diag([1.0 + 2.0**-52, 1.0, 1.0])
    assert not bool(so3.is_rotation(S, atol=0.0)) and bool(so3.is_rotation(S, atol=1e-15))
