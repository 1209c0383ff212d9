"""The compiled option of rollingrobots.second_order (rollingrobots.second_order_compiled):
the same Jacobi fields as
the NumPy field and Jacobian, on R^n and on SO(3) x R^k in both trivialisations.

The references are the hand-written systems of tests/test_second_order.py: the oscillator
(conjugate times k pi by hand) and a top whose field depends on R (so the derivative in xi,
taken by CasADi through R varied as Exp(xi) R or R Exp(xi), and the chart's own term are both
exercised).  DOP853 runs the same steps on both, so the fields agree to the integration's
rounding (~1e-12 relative), far inside the 1e-9 used here.
"""

import casadi as ca
import numpy as np
import pytest

from rollingrobots import second_order as so
from rollingrobots.second_order_compiled import compile_system
from rollingrobots.so3 import expm_so3, hat

E3 = np.array([0.0, 0.0, 1.0])


def test_oscillator_compiled_conjugate_times_are_k_pi():
    sys_ = compile_system(lambda x, p: (-p, x), 1)
    flow = so.jacobi_fields(sys_, [0.0], [1.0], 7.0)
    assert flow.jacobian == "compiled (CasADi)"
    s = so.conjugate_times(flow)
    np.testing.assert_allclose(s.times, [np.pi, 2 * np.pi], atol=1e-9)
    np.testing.assert_allclose(sys_.jacobian_at([0.3, -0.2]), [[0.0, -1.0], [1.0, 0.0]], atol=0)


def _top_field(t, R, y, p):
    return -p, np.zeros(0), np.cross(p, -p) + np.cross(R.T @ E3, E3)


def _top_jac(triv):
    def jac(t, R, y, p):
        A = np.zeros((6, 6))
        A[:3, 3:] = -np.eye(3)
        dG = hat(R.T @ E3) if triv == "left" else R.T @ hat(E3)
        A[3:, :3] = -hat(E3) @ dG
        return A
    return jac


def _top_sx(R, y, p):
    e3 = ca.DM(E3)
    return -p, ca.SX(0, 1), ca.cross(p, -p) + ca.cross(R.T @ e3, e3)


@pytest.mark.parametrize("triv", ["left", "right"])
def test_top_compiled_fields_are_the_hand_jacobians(triv):
    R0, mu0 = expm_so3([0.5, -0.3, 0.2]), [0.2, 0.4, -1.0]
    ref = so.jacobi_fields(_top_field, [], mu0, 2.0, jacobian=_top_jac(triv), R0=R0,
                           trivialisation=triv)
    sys_ = compile_system(_top_sx, 3, group="SO3", trivialisation=triv)
    new = so.jacobi_fields(sys_, [], mu0, 2.0, R0=R0, trivialisation=triv)
    for t in (0.7, 2.0):
        Phi = ref.fundamental(t)
        assert np.max(np.abs(Phi - np.eye(6))) > 0.5                # the fields move
        np.testing.assert_allclose(new.fundamental(t), Phi, rtol=0, atol=1e-9)
        np.testing.assert_allclose(new.state(t)[0], ref.state(t)[0], rtol=0, atol=1e-10)
    # the Jacobian itself, the chart's term included, at a point off the extremal
    R, mu = expm_so3([-0.4, 0.9, 0.3]), np.array([1.0, -0.5, 0.25])
    A = _top_jac(triv)(0.0, R, None, mu)
    A[:3, :3] += hat(-mu) if triv == "right" else -hat(-mu)
    np.testing.assert_allclose(sys_.jacobian_at(mu, R), A, rtol=0, atol=1e-15)


def test_compiled_refuses_bad_input_naming_the_value():
    sys_ = compile_system(lambda x, p: (-p, x), 1)
    with pytest.raises(ValueError, match="jacobian given with a compiled system"):
        so.jacobi_fields(sys_, [0.0], [1.0], 1.0, jacobian=lambda t, x, p: np.eye(2))
    with pytest.raises(ValueError, match="R0 given"):
        so.jacobi_fields(sys_, [0.0], [1.0], 1.0, R0=np.eye(3))
    with pytest.raises(ValueError, match="p0 has 2 entries"):
        so.jacobi_fields(sys_, [0.0], [1.0, 2.0], 1.0)
    with pytest.raises(ValueError, match="T = -1"):
        so.jacobi_fields(sys_, [0.0], [1.0], -1.0)
    top = compile_system(_top_sx, 3, group="SO3", trivialisation="left")
    with pytest.raises(ValueError, match="trivialisation = 'right' is out of range"):
        so.jacobi_fields(top, [], [0.1, 0.2, 0.3], 1.0, R0=np.eye(3), trivialisation="right")
    with pytest.raises(ValueError, match="R0 = None is out of range"):
        so.jacobi_fields(top, [], [0.1, 0.2, 0.3], 1.0, trivialisation="left")
    with pytest.raises(ValueError, match="n = 0 is out of range"):
        compile_system(lambda x, p: (-p, x), 0)
    with pytest.raises(ValueError, match="group = 'SE3' is out of range"):
        compile_system(_top_sx, 3, group="SE3")
    with pytest.raises(ValueError, match="field returned"):
        compile_system(lambda x, p: (-p, ca.vertcat(x, x)), 1)
