"""The truncated dexp^{-1} series of the RKMK4 integrator against the exact inverse derivative of exp.

For u in R^3 (theta = |u|), the exact dexp^{-1}_u(a) on so(3) is (Iserles et al., Acta Numerica 2000)

    a - 1/2 u x a + (1 - (theta/2) cot(theta/2)) / theta^2  u x (u x a),

whose coefficient expands as 1/12 + theta^2/720 + ...  RKMK4 needs the series to O(theta^2):
the truncation's error must shrink like |u|^4 (observed order 4).  A wrong coefficient shows as a
lower order (1/2 wrong: order 1; 1/12 wrong: order 2), which planar (commuting) motions cannot see.
"""

import numpy as np

from rollingrobots import so3
from rollingrobots.liegroup import dexpinv_so3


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
