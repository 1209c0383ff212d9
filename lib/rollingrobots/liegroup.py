"""Structure-preserving integration on SO(3) x R^n: the Runge--Kutta--Munthe-Kaas method of order 4.

The rotation is updated only by exponentials, ``R <- expm(Omega) R``, so it stays in
SO(3) to rounding error whatever the step; the Euclidean part is classical RK4 with the
same stages.  The equations are ``R' = hat(omega(t, R, y)) R`` (spatial angular velocity,
as in Ohsawa (9a)) and ``y' = g(t, R, y)``.

>>> import numpy as np
>>> # a spin about e3 at rate 1
>>> f = lambda t, R, y: (np.array([0.0, 0.0, 1.0]), np.array([1.0]))
>>> t, R, y = rkmk4(f, (0.0, np.pi / 2), np.eye(3), np.zeros(1), n_steps=4)
>>> np.allclose(R[-1] @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), float(y[-1, 0]) == np.pi / 2
(True, True)
"""

from __future__ import annotations

import numpy as np

from rollingrobots.so3 import expm_so3

__all__ = ["dexpinv_so3", "rkmk4"]


def dexpinv_so3(omega, a):
    """dexp^{-1}_Omega(A) to the order RK4 needs: A - 1/2 [Omega, A] + 1/12 [Omega, [Omega, A]]."""
    c1 = np.cross(omega, a)
    return a - 0.5 * c1 + np.cross(omega, c1) / 12.0


def rkmk4(f, t_span, R0, y0, n_steps: int):
    """Integrate ``R' = hat(w) R, y' = v`` with ``(w, v) = f(t, R, y)`` in ``n_steps`` equal RKMK4 steps.

    Returns ``t`` (n+1), ``R`` (n+1, 3, 3), ``y`` (n+1, len(y0)).  A batch of independent
    problems integrates in one call: ``R0`` of shape (..., 3, 3) and ``y0`` of shape (..., m), with
    ``f`` returning (..., 3) and (..., m); then ``R`` is (n+1, ..., 3, 3) and ``y`` (n+1, ..., m).
    """
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps = {n_steps!r} is out of range (valid range: integer >= 1)")
    t0, t1 = map(float, t_span)
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
        raise ValueError(f"t_span = {t_span!r} is out of range (valid: finite t0 < t1)")
    h = (t1 - t0) / n_steps
    ts = t0 + h * np.arange(n_steps + 1)
    R = np.asarray(R0, float)
    y = np.asarray(y0, float)
    Rs = np.empty((n_steps + 1,) + R.shape)
    ys = np.empty((n_steps + 1,) + y.shape)
    Rs[0], ys[0] = R, y
    for n in range(n_steps):
        t = ts[n]
        w1, v1 = f(t, R, y)
        K1 = h * w1
        w2, v2 = f(t + h / 2, expm_so3(K1 / 2) @ R, y + h / 2 * v1)
        K2 = h * dexpinv_so3(K1 / 2, w2)
        w3, v3 = f(t + h / 2, expm_so3(K2 / 2) @ R, y + h / 2 * v2)
        K3 = h * dexpinv_so3(K2 / 2, w3)
        w4, v4 = f(t + h, expm_so3(K3) @ R, y + h * v3)
        K4 = h * dexpinv_so3(K3, w4)
        R = expm_so3((K1 + 2 * K2 + 2 * K3 + K4) / 6.0) @ R
        y = y + h / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4)
        Rs[n + 1], ys[n + 1] = R, y
    return ts, Rs, ys
