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

__all__ = ["dexpinv_so3", "rkmk4", "rkmk4_batch"]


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
    return (ts,) + _steps(f, ts, h, h, R, y)


def rkmk4_batch(f, t0, t1, R0, y0, n_steps: int):
    """:func:`rkmk4` (the RKMK4 of Ohsawa (9a)'s R' = hat(omega) R) for B problems, each on its own span.

    ``n_steps`` steps each; ``t0``, ``t1`` of shape (B,), ``R0`` (B, 3, 3), ``y0`` (B, m);
    ``f(t, R, y)`` receives ``t`` of shape (B,) and returns (B, 3) and (B, m).
    Returns ``t`` (n+1, B), ``R`` (n+1, B, 3, 3),
    ``y`` (n+1, B, m).  Problem b takes the steps of ``rkmk4(f_b, (t0[b], t1[b]), ...)`` with
    the same operations in the same order, elementwise over the stack, so its result is the
    same to rounding (the stacked matrix products may round differently, by an ulp or so); one
    call costs about as much Python as one problem, which is the point: a finite-difference
    Jacobian integrates its columns' problems side by side.

    >>> import numpy as np
    >>> # spins about e3 at rate 1 over quarter and half turns
    >>> f = lambda t, R, y: (np.tile([0.0, 0.0, 1.0], (len(t), 1)), np.ones((len(t), 1)))
    >>> t, R, y = rkmk4_batch(f, [0.0, 0.0], [np.pi / 2, np.pi], np.stack([np.eye(3)] * 2),
    ...                       np.zeros((2, 1)), n_steps=8)
    >>> np.round(R[-1] @ [1.0, 0.0, 0.0], 12) + 0.0
    array([[ 0.,  1.,  0.],
           [-1.,  0.,  0.]])
    """
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps = {n_steps!r} is out of range (valid range: integer >= 1)")
    t0 = np.asarray(t0, float)
    t1 = np.asarray(t1, float)
    if t0.ndim != 1 or t0.shape != t1.shape:
        raise ValueError(f"t0 and t1 must be 1-D of one length; got shapes {t0.shape}, {t1.shape}")
    if not (np.all(np.isfinite(t0)) and np.all(np.isfinite(t1)) and np.all(t1 > t0)):
        raise ValueError(f"t0, t1 = {t0.tolist()}, {t1.tolist()} are out of range "
                         "(valid: finite t0 < t1 elementwise)")
    R = np.asarray(R0, float)
    y = np.asarray(y0, float)
    B = len(t0)
    if R.shape != (B, 3, 3) or y.ndim != 2 or len(y) != B:
        raise ValueError(f"R0 must be ({B}, 3, 3) and y0 ({B}, m); got {R.shape} and {y.shape}")
    h = (t1 - t0) / n_steps
    ts = t0 + h * np.arange(n_steps + 1)[:, None]
    return (ts,) + _steps(f, ts, h, h[:, None], R, y)


def _steps(f, ts, h, hc, R, y):
    """The RKMK4 steps on the grid ``ts`` (:func:`rkmk4`'s loop, shared with :func:`rkmk4_batch`).

    ``h`` advances the times (a scalar, or (B,) per problem); ``hc`` multiplies the increments
    (``h`` itself, or ``h[:, None]`` against the (B, .) stacks).  The operations are those of
    the single-problem loop in the same order ((h/2) v, (h/6) sum), so a batch's problem b
    rounds as the single problem does, up to the stacked products.
    """
    n_steps = len(ts) - 1
    Rs = np.empty((n_steps + 1,) + R.shape)
    ys = np.empty((n_steps + 1,) + y.shape)
    Rs[0], ys[0] = R, y
    for n in range(n_steps):
        t = ts[n]
        w1, v1 = f(t, R, y)
        K1 = hc * w1
        w2, v2 = f(t + h / 2, expm_so3(K1 / 2) @ R, y + hc / 2 * v1)
        K2 = hc * dexpinv_so3(K1 / 2, w2)
        w3, v3 = f(t + h / 2, expm_so3(K2 / 2) @ R, y + hc / 2 * v2)
        K3 = hc * dexpinv_so3(K2 / 2, w3)
        w4, v4 = f(t + h, expm_so3(K3) @ R, y + hc * v3)
        K4 = hc * dexpinv_so3(K3, w4)
        R = expm_so3((K1 + 2 * K2 + 2 * K3 + K4) / 6.0) @ R
        y = y + hc / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4)
        Rs[n + 1], ys[n + 1] = R, y
    return Rs, ys
