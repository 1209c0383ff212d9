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

import math

import numpy as np

from rollingrobots.so3 import expm_so3_one, expm_so3_rows

__all__ = ["dexpinv_so3", "rkmk4", "rkmk4_batch"]


def dexpinv_so3(omega, a):
    """dexp^{-1}_Omega(A) to the order RK4 needs: A - 1/2 [Omega, A] + 1/12 [Omega, [Omega, A]].

    >>> dexpinv_so3(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]))
    array([ 0.91666667, -0.5       ,  0.        ])
    """
    omega = np.asarray(omega, float)
    a = np.asarray(a, float)
    c1 = _cross(omega, a)
    return a - 0.5 * c1 + _cross(omega, c1) / 12.0


_NEXT, _PREV = [1, 2, 0], [2, 0, 1]


def _cross(a, b):
    """``np.cross(a, b)`` over the last axis of float arrays: the same products and differences
    (component i is a_j b_k - a_k b_j), in four index operations instead of np.cross's axis
    handling (~20 us a call on (B, 3) stacks, a third of an RKMK4 step's own work)."""
    return a[..., _NEXT] * b[..., _PREV] - a[..., _PREV] * b[..., _NEXT]


def _dexpinv_one(o0, o1, o2, a0, a1, a2):
    """:func:`dexpinv_so3` of one pair of vectors on Python floats, the same operations: a tuple."""
    c0, c1, c2 = o1 * a2 - o2 * a1, o2 * a0 - o0 * a2, o0 * a1 - o1 * a0
    d0, d1, d2 = o1 * c2 - o2 * c1, o2 * c0 - o0 * c2, o0 * c1 - o1 * c0
    return a0 - 0.5 * c0 + d0 / 12.0, a1 - 0.5 * c1 + d1 / 12.0, a2 - 0.5 * c2 + d2 / 12.0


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
    call makes f's calls and the state's array operations once for all B problems, which is
    the point: a finite-difference Jacobian integrates its columns' problems side by side (the
    so(3) work costs a few microseconds a problem and stage, ``ROWS_IN_PYTHON``).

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


#: up to this many problems, :func:`_steps` does the Lie-algebra work row by row on Python floats
#: (~4 us a row and stage); above, on arrays (~80 us a stage, whatever the rows).  Measured on
#: (8, 3) stacks: 35 us a stage row by row against 90 us on arrays.
ROWS_IN_PYTHON = 24


def _steps(f, ts, h, hc, R, y):
    """The RKMK4 steps on the grid ``ts`` (:func:`rkmk4`'s loop, shared with :func:`rkmk4_batch`).

    ``h`` advances the times (a scalar, or (B,) per problem); ``hc`` multiplies the increments
    (``h`` itself, or ``h[:, None]`` against the (B, .) stacks).  The operations are those of
    the single-problem loop in the same order ((h/2) v, (h/6) sum), so a batch's problem b
    rounds as the single problem does, up to the stacked products.  The increments K in so(3),
    their dexp^{-1} and exponentials are computed row by row on Python floats for up to
    ``ROWS_IN_PYTHON`` problems (:func:`rollingrobots.so3.expm_so3_one`,
    :func:`_dexpinv_one`), on arrays above (:func:`rollingrobots.so3.expm_so3_rows`,
    :func:`dexpinv_so3`): the same formula, the same operations.
    """
    n_steps = len(ts) - 1
    Rs = np.empty((n_steps + 1,) + R.shape)
    ys = np.empty((n_steps + 1,) + y.shape)
    Rs[0], ys[0] = R, y
    lead = R.shape[:-2]
    if math.prod(lead) <= ROWS_IN_PYTHON:
        hs = np.broadcast_to(np.asarray(h, float), lead).ravel().tolist()
        _steps_rows(f, ts, h, hc, hs, lead, R, y, Rs, ys)
        return Rs, ys
    for n in range(n_steps):
        t = ts[n]
        w1, v1 = f(t, R, y)
        K1 = hc * np.asarray(w1, float)
        w2, v2 = f(t + h / 2, expm_so3_rows(K1 / 2) @ R, y + hc / 2 * v1)
        K2 = hc * dexpinv_so3(K1 / 2, w2)
        w3, v3 = f(t + h / 2, expm_so3_rows(K2 / 2) @ R, y + hc / 2 * v2)
        K3 = hc * dexpinv_so3(K2 / 2, w3)
        w4, v4 = f(t + h, expm_so3_rows(K3) @ R, y + hc * v3)
        K4 = hc * dexpinv_so3(K3, w4)
        R = expm_so3_rows((K1 + 2 * K2 + 2 * K3 + K4) / 6.0) @ R
        y = y + hc / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4)
        Rs[n + 1], ys[n + 1] = R, y
    return Rs, ys


def _steps_rows(f, ts, h, hc, hs, lead, R, y, Rs, ys):
    """:func:`_steps`' loop with the so(3) work on Python floats, one row (problem) at a time:
    ``hs`` the step of each row (a list), ``lead`` the problems' shape (() for one problem).
    The state y and f's arguments stay arrays.  Fills ``Rs``, ``ys`` in place."""
    shape = lead + (3, 3)

    def rows(w):
        return np.asarray(w, float).reshape(-1, 3).tolist()

    def rot(K):
        return np.array([expm_so3_one(k0, k1, k2) for k0, k1, k2 in K]).reshape(shape)

    def increment(O, w):
        # h dexp^{-1}_O(w) per row
        return [(hb * d0, hb * d1, hb * d2) for hb, (d0, d1, d2) in
                zip(hs, (_dexpinv_one(o0, o1, o2, a0, a1, a2)
                         for (o0, o1, o2), (a0, a1, a2) in zip(O, rows(w))))]

    def halves(K):
        return [(k0 / 2, k1 / 2, k2 / 2) for k0, k1, k2 in K]

    for n in range(len(ts) - 1):
        t = ts[n]
        w1, v1 = f(t, R, y)
        K1 = [(hb * a0, hb * a1, hb * a2) for hb, (a0, a1, a2) in zip(hs, rows(w1))]
        O1 = halves(K1)
        w2, v2 = f(t + h / 2, rot(O1) @ R, y + hc / 2 * v1)
        K2 = increment(O1, w2)
        O2 = halves(K2)
        w3, v3 = f(t + h / 2, rot(O2) @ R, y + hc / 2 * v2)
        K3 = increment(O2, w3)
        w4, v4 = f(t + h, rot(K3) @ R, y + hc * v3)
        K4 = increment(K3, w4)
        R = rot([((a0 + 2 * b0 + 2 * c0 + d0) / 6.0, (a1 + 2 * b1 + 2 * c1 + d1) / 6.0,
                  (a2 + 2 * b2 + 2 * c2 + d2) / 6.0)
                 for (a0, a1, a2), (b0, b1, b2), (c0, c1, c2), (d0, d1, d2) in zip(K1, K2, K3, K4)]) @ R
        y = y + hc / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4)
        Rs[n + 1], ys[n + 1] = R, y
