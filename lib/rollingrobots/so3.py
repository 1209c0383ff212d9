"""SO(3), so(3) and unit-quaternion tools, vectorized over leading axes.

Conventions (used throughout the book):

* ``hat`` is the map R^3 -> so(3) of Ohsawa (2) and Marsden--Ratiu (9.2.7):
  ``hat(a) @ b == cross(a, b)``.
* Quaternions are stored **scalar first**, ``q = (q0, q1, q2, q3)``, and
  ``quat_to_rot(q)`` is the rotation taking body vectors to spatial vectors.
* Every function accepts arrays with arbitrary leading axes: a ``(..., 3)``
  array of vectors gives a ``(..., 3, 3)`` array of matrices.

Examples
--------
>>> import numpy as np
>>> hat([1.0, 2.0, 3.0])
array([[ 0., -3.,  2.],
       [ 3.,  0., -1.],
       [-2.,  1.,  0.]])
>>> vee(hat([1.0, 2.0, 3.0]))
array([1., 2., 3.])
>>> R = expm_so3([0.0, 0.0, np.pi / 2])       # quarter turn about e3
>>> np.round(R @ [1.0, 0.0, 0.0], 12) + 0.0
array([0., 1., 0.])
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "hat",
    "hat_rows",
    "vee",
    "expm_so3",
    "expm_so3_rows",
    "expm_so3_one",
    "logm_so3",
    "quat_to_rot",
    "rot_to_quat",
    "rot_to_quat_one",
    "quat_multiply",
    "is_rotation",
]


def _vectors(a, name: str, n: int = 3) -> np.ndarray:
    arr = np.asarray(a)
    if arr.dtype.kind not in "fciu":
        raise TypeError(f"{name} must be numeric, got dtype {arr.dtype}")
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ValueError(f"{name} must have shape (..., {n}); got shape {arr.shape}")
    if arr.dtype.kind in "iu":
        arr = arr.astype(float)
    return arr


def _matrices(a, name: str) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim < 2 or arr.shape[-2:] != (3, 3):
        raise ValueError(f"{name} must have shape (..., 3, 3); got shape {arr.shape}")
    if arr.dtype.kind in "iu":
        arr = arr.astype(float)
    return arr


def hat(a) -> np.ndarray:
    """Hat map R^3 -> so(3), Ohsawa (2): ``hat(a) @ b = a x b``.

    >>> hat([0.0, 0.0, 1.0]) @ [1.0, 0.0, 0.0]
    array([0., 1., 0.])
    """
    return hat_rows(_vectors(a, "a"))


def hat_rows(a) -> np.ndarray:
    """:func:`hat` of an array ``a`` of shape (..., 3) without its checks: for the inner loops of
    integrators, where the checks cost more than the map.

    >>> hat_rows(np.array([[0.0, 0.0, 1.0]])) @ [1.0, 0.0, 0.0]
    array([[0., 1., 0.]])
    """
    out = np.zeros(a.shape[:-1] + (3, 3), dtype=a.dtype)
    out[..., 0, 1] = -a[..., 2]
    out[..., 0, 2] = a[..., 1]
    out[..., 1, 0] = a[..., 2]
    out[..., 1, 2] = -a[..., 0]
    out[..., 2, 0] = -a[..., 1]
    out[..., 2, 1] = a[..., 0]
    return out


def vee(A, *, atol: float = 1e-9) -> np.ndarray:
    """Inverse of :func:`hat`.  Raises if ``A`` is not skew-symmetric within ``atol``.

    >>> vee([[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]])
    array([1., 2., 3.])
    """
    A = _matrices(A, "A")
    asym = np.max(np.abs(A + np.swapaxes(A, -1, -2)), initial=0.0)
    if asym > atol:
        raise ValueError(f"A is not skew-symmetric: max |A + A^T| = {asym:.3g} > atol = {atol:g}")
    return np.stack([A[..., 2, 1], A[..., 0, 2], A[..., 1, 0]], axis=-1)


def expm_so3(a) -> np.ndarray:
    """Rodrigues' formula: ``exp(hat(a))`` for ``a`` of shape (..., 3).

    Accurate for small angles too (series for the two coefficients below
    |a| = 1e-4), so complex-step and finite-difference tests can use it.

    >>> import numpy as np
    >>> np.allclose(expm_so3([0.3, -0.2, 0.5]) @ expm_so3([-0.3, 0.2, -0.5]), np.eye(3))
    True
    """
    a = _vectors(a, "a")
    theta2 = np.sum(a * a, axis=-1)
    theta = np.sqrt(theta2)
    small = np.abs(theta) < 1e-4
    safe = np.where(small, 1.0, theta)
    # sin(t)/t and (1 - cos t)/t^2 with their Taylor series near zero.  Above the series,
    # (1 - cos t)/t^2 is evaluated as (1/2) (sin(t/2) / (t/2))^2: 1 - cos t cancels (at
    # t = 1.1e-4 it keeps 8 digits, and R's off-diagonal entries lost up to 3e5 ulps of their
    # size against 40-digit Rodrigues), the half-angle form does not.
    s = np.where(small, 1.0 - theta2 / 6.0 + theta2**2 / 120.0, np.sin(safe) / safe)
    half = np.sin(safe / 2.0) / (safe / 2.0)
    c = np.where(small, 0.5 - theta2 / 24.0 + theta2**2 / 720.0, 0.5 * half * half)
    K = hat(a)
    eye = np.broadcast_to(np.eye(3), K.shape)
    return eye + s[..., None, None] * K + c[..., None, None] * (K @ K)


# the flattened hat(a) as a[..., _HAT_INDEX] * _HAT_SIGN: [0, -a3, a2, a3, 0, -a1, -a2, a1, 0]
_HAT_INDEX = np.array([0, 2, 1, 2, 0, 0, 1, 0, 0])
_HAT_SIGN = np.array([0.0, -1.0, 1.0, 1.0, 0.0, -1.0, -1.0, 1.0, 0.0])
_EYE_FLAT = np.eye(3).ravel()


def expm_so3_rows(a) -> np.ndarray:
    """Rodrigues' formula for a float array ``a`` of shape (..., 3), without :func:`expm_so3`'s
    checks and its matrix product: exp(hat(a)) = (s hat(a) + c a a^T) + (1 - c |a|^2) I, with
    s = sin(t)/t and c = (1 - cos t)/t^2 (t = |a|) from the same series and half-angle forms.
    hat(a)^2 = a a^T - |a|^2 I (Marsden--Ratiu (9.2.7)'s cross product twice), so this is
    :func:`expm_so3` up to rounding (a few ulps of 1); it is for the inner loops of integrators
    (:mod:`rollingrobots.liegroup`), where expm_so3's checks and ``hat`` cost more than the
    formula.  ``a`` must already be a float array (no conversion is made).

    >>> import numpy as np
    >>> a = np.array([[0.3, -0.2, 0.5], [0.0, 0.0, np.pi / 2], [1e-6, 0.0, 0.0]])
    >>> bool(np.allclose(expm_so3_rows(a), expm_so3(a), rtol=0, atol=1e-15))
    True
    """
    theta2 = np.sum(a * a, axis=-1)
    theta = np.sqrt(theta2)
    if theta.size and theta.min() < 1e-4:
        # the series below 1e-4 (np.where costs ~5 us a call: only where some angle is that small)
        small = theta < 1e-4
        safe = np.where(small, 1.0, theta)
        half = np.sin(safe / 2.0) / (safe / 2.0)
        s = np.where(small, 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0, np.sin(safe) / safe)
        c = np.where(small, 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0, 0.5 * half * half)
    else:
        half = np.sin(theta / 2.0) / (theta / 2.0)
        s = np.sin(theta) / theta
        c = 0.5 * half * half
    outer = (a[..., :, None] * a[..., None, :]).reshape(a.shape[:-1] + (9,))
    E = (s[..., None] * (a[..., _HAT_INDEX] * _HAT_SIGN) + c[..., None] * outer
         + (1.0 - c * theta2)[..., None] * _EYE_FLAT)
    return E.reshape(a.shape[:-1] + (3, 3))


def expm_so3_one(x: float, y: float, z: float) -> list:
    """:func:`expm_so3_rows` of one vector (x, y, z) on Python floats: the same formula in the
    same order, as a nested list (rows), without NumPy's per-operation cost (~40 us a call for
    the array version, ~2 us here); for single-problem integrators.

    >>> import numpy as np
    >>> a = [0.3, -1.2, 2.9]
    >>> bool(np.allclose(expm_so3_one(*a), expm_so3(a), rtol=0, atol=1e-15))
    True
    >>> bool(np.isnan(expm_so3_one(1e300, 0.0, 0.0)).all())     # overflow: NaN, as expm_so3
    True
    """
    theta2 = x * x + y * y + z * z
    theta = math.sqrt(theta2)
    if theta < 1e-4:
        s = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0
        c = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0
    elif theta == math.inf:
        s = c = math.nan            # as np.sin(inf) (math.sin raises): a blown-up flow stays NaN
    else:
        s = math.sin(theta) / theta
        half = math.sin(theta / 2.0) / (theta / 2.0)
        c = 0.5 * half * half
    d = 1.0 - c * theta2
    sx, sy, sz = s * x, s * y, s * z
    cxy, cxz, cyz = c * (x * y), c * (x * z), c * (y * z)
    return [[c * (x * x) + d, -sz + cxy, sy + cxz],
            [sz + cxy, c * (y * y) + d, -sx + cyz],
            [-sy + cxz, sx + cyz, c * (z * z) + d]]


def logm_so3(R, *, atol: float = 1e-8) -> np.ndarray:
    """Rotation vector ``a`` with ``expm_so3(a) = R`` and |a| <= pi (inverse of Rodrigues).

    With R = cos t I + sin t N + (1 - cos t) n n^T (N = hat(n), |n| = 1):

    * the angle is t = atan2(|w|, (tr R - 1)/2), w = vee((R - R^T)/2) = sin(t) n.  Unlike
      arccos of the cosine, it keeps t to a few ulps near 0 and near pi;
    * for t <= pi/2 the axis is w/|w|; for t > pi/2 (cos t < 0) it is read from
      (R + R^T)/2 - cos(t) I = (1 - cos t) n n^T, the column of largest diagonal entry,
      normalised, whose rounding is relative to 1 - cos t instead of to sin t; its sign is
      that of the skew part w.

    So logm_so3(expm_so3(a)) = a to a few ulps, elementwise, for every |a| < pi but the
    last ulp or two (below); a component much smaller than |a| gets an absolute error of
    a few ulps of min(tan(t/2), cot(t/2)) |a|: R's rounding, relative to its O(1)
    entries.  (Measured against 40-digit mpmath: at most 4.2 ulps of each component for
    pi - |a| from 1e-2 to 1e-14 and |a| from 1e-2 to 1e-12; tests/test_so3.py.)

    At a half-turn the skew part is zero (or rounding only) and a and -a are the same
    rotation.  Rule: the sign follows w wherever w . n != 0; where it is exactly zero
    (as for diag(1, -1, -1)) the component of n with the largest diagonal entry of
    R + R^T (the largest |n_k|, the first of equal ones) is positive.  So
    logm_so3(expm_so3(a)) = +-a at |a| = pi, and within an ulp or two of pi, where
    sin|a| (4e-16 at the double below pi) is the size of R's rounding, its sign too is
    R's rounding (21 of 5000 random axes came back as -a there, none at two ulps).

    >>> import numpy as np
    >>> np.allclose(logm_so3(expm_so3([0.1, 0.2, -0.3])), [0.1, 0.2, -0.3])
    True
    >>> logm_so3(np.diag([-1.0, 1.0, -1.0])) / np.pi      # a half-turn about e2: +e2
    array([0., 1., 0.])
    """
    R = _matrices(R, "R")
    if not np.all(is_rotation(R, atol=atol)):
        raise ValueError("R is not a rotation matrix (R^T R != I or det R != 1)")
    w = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                        R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    sin_t = np.linalg.norm(w, axis=-1)
    # no clip needed: atan2 is defined for a cosine that rounds beyond [-1, 1]
    cos_t = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    theta = np.arctan2(sin_t, cos_t)
    # w / |w|; where w = 0 (R = I, or an exact half-turn handled below) the axis is 0
    n = w / np.where(sin_t > 0, sin_t, 1.0)[..., None]
    obtuse = cos_t < 0
    if np.any(obtuse):
        # for t > pi/2, 1 - cos t > sin t: the symmetric part gives the better axis
        B = 0.5 * (R[obtuse] + np.swapaxes(R[obtuse], -1, -2))
        B = B - cos_t[obtuse][..., None, None] * np.eye(3)        # (1 - cos t) n n^T
        j = np.argmax(np.diagonal(B, axis1=-2, axis2=-1), axis=-1)
        col = np.take_along_axis(B, j[..., None, None], axis=-1)[..., 0]   # (1 - cos t) n_j n
        m = col / np.linalg.norm(col, axis=-1, keepdims=True)     # n with n_j > 0
        flip = np.sum(m * w[obtuse], axis=-1) < 0
        n[obtuse] = np.where(flip[..., None], -m, m)
    return theta[..., None] * n


def quat_to_rot(q) -> np.ndarray:
    """Rotation matrix (body -> spatial) of a unit quaternion, scalar first.

    Raises when |q| differs from 1 by more than 1e-6: a drifted quaternion is a
    bug upstream and must not be silently normalised.

    >>> import numpy as np
    >>> q = [np.cos(0.5), 0.0, 0.0, np.sin(0.5)]
    >>> np.allclose(quat_to_rot(q), expm_so3([0.0, 0.0, 1.0]))
    True
    """
    q = _vectors(q, "q", 4)
    norm = np.sqrt(np.sum(q * q, axis=-1))
    bad = np.abs(norm - 1.0) > 1e-6
    if np.any(bad):
        worst = float(np.max(np.abs(norm - 1.0)))
        raise ValueError(f"quaternion is not unit: max | |q| - 1 | = {worst:.3g} (valid: <= 1e-6)")
    w, x, y, z = (q[..., i] for i in range(4))
    out = np.empty(q.shape[:-1] + (3, 3), dtype=q.dtype)
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - w * z)
    out[..., 0, 2] = 2 * (x * z + w * y)
    out[..., 1, 0] = 2 * (x * y + w * z)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - w * x)
    out[..., 2, 0] = 2 * (x * z - w * y)
    out[..., 2, 1] = 2 * (y * z + w * x)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def rot_to_quat(R, *, atol: float = 1e-8) -> np.ndarray:
    """Unit quaternion (scalar first, q0 >= 0) of a rotation matrix (Shepperd's method).

    >>> import numpy as np
    >>> q = rot_to_quat(expm_so3([0.0, 0.0, 1.0]))
    >>> np.allclose(q, [np.cos(0.5), 0.0, 0.0, np.sin(0.5)])
    True
    """
    R = _matrices(R, "R")
    if not np.all(is_rotation(R, atol=atol)):
        raise ValueError("R is not a rotation matrix (R^T R != I or det R != 1)")
    tr = np.trace(R, axis1=-2, axis2=-1)
    d = np.diagonal(R, axis1=-2, axis2=-1)
    # choose the largest of 4 q0^2, 4 q1^2, ... for a well-conditioned square root
    cand = np.stack([tr, d[..., 0], d[..., 1], d[..., 2]], axis=-1)
    k = np.argmax(cand, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    r = R
    for case in range(4):
        m = k == case
        if not np.any(m):
            continue
        Rm = r[m]
        if case == 0:
            s = np.sqrt(1.0 + tr[m]) * 2.0
            q[m] = np.stack([0.25 * s, (Rm[:, 2, 1] - Rm[:, 1, 2]) / s,
                             (Rm[:, 0, 2] - Rm[:, 2, 0]) / s, (Rm[:, 1, 0] - Rm[:, 0, 1]) / s], -1)
        elif case == 1:
            s = np.sqrt(1.0 + Rm[:, 0, 0] - Rm[:, 1, 1] - Rm[:, 2, 2]) * 2.0
            q[m] = np.stack([(Rm[:, 2, 1] - Rm[:, 1, 2]) / s, 0.25 * s,
                             (Rm[:, 0, 1] + Rm[:, 1, 0]) / s, (Rm[:, 0, 2] + Rm[:, 2, 0]) / s], -1)
        elif case == 2:
            s = np.sqrt(1.0 + Rm[:, 1, 1] - Rm[:, 0, 0] - Rm[:, 2, 2]) * 2.0
            q[m] = np.stack([(Rm[:, 0, 2] - Rm[:, 2, 0]) / s, (Rm[:, 0, 1] + Rm[:, 1, 0]) / s,
                             0.25 * s, (Rm[:, 1, 2] + Rm[:, 2, 1]) / s], -1)
        else:
            s = np.sqrt(1.0 + Rm[:, 2, 2] - Rm[:, 0, 0] - Rm[:, 1, 1]) * 2.0
            q[m] = np.stack([(Rm[:, 1, 0] - Rm[:, 0, 1]) / s, (Rm[:, 0, 2] + Rm[:, 2, 0]) / s,
                             (Rm[:, 1, 2] + Rm[:, 2, 1]) / s, 0.25 * s], -1)
    q = np.where(q[..., :1] < 0, -q, q)
    return q



def rot_to_quat_one(R, *, atol: float = 1e-8) -> np.ndarray:
    """:func:`rot_to_quat` of one matrix on Python floats: Shepperd's formulas in the same order,
    so the same float64 quaternion, without NumPy's per-operation cost (~50 us a call for the
    array version).  A matrix that is not a rotation to ``atol`` goes to :func:`rot_to_quat`,
    which raises (or decides a borderline case) as for an array.

    >>> import numpy as np
    >>> R = expm_so3([0.3, -1.2, 2.9])
    >>> bool(np.array_equal(rot_to_quat_one(R), rot_to_quat(R)))
    True
    """
    (a, b, c), (d, e, f), (g, h, i) = np.asarray(R, dtype=float).tolist()
    gram = (a * a + d * d + g * g - 1.0, b * b + e * e + h * h - 1.0, c * c + f * f + i * i - 1.0,
            a * b + d * e + g * h, a * c + d * f + g * i, b * c + e * f + h * i)
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if not (max(abs(v) for v in gram) <= atol and abs(det - 1.0) <= atol):
        return rot_to_quat(R, atol=atol)
    tr = a + e + i
    k = max(range(4), key=(tr, a, e, i).__getitem__)    # the first largest, as numpy's argmax
    if k == 0:
        s = math.sqrt(1.0 + tr) * 2.0
        q = (0.25 * s, (h - f) / s, (c - g) / s, (d - b) / s)
    elif k == 1:
        s = math.sqrt(1.0 + a - e - i) * 2.0
        q = ((h - f) / s, 0.25 * s, (b + d) / s, (c + g) / s)
    elif k == 2:
        s = math.sqrt(1.0 + e - a - i) * 2.0
        q = ((c - g) / s, (b + d) / s, 0.25 * s, (f + h) / s)
    else:
        s = math.sqrt(1.0 + i - a - e) * 2.0
        q = ((d - b) / s, (c + g) / s, (f + h) / s, 0.25 * s)
    return np.array(q) if q[0] >= 0 else -np.array(q)


def quat_multiply(p, q) -> np.ndarray:
    """Hamilton product ``p * q`` (scalar first); ``quat_to_rot(p*q) = quat_to_rot(p) @ quat_to_rot(q)``.

    >>> quat_multiply([1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0])
    array([0., 1., 0., 0.])
    """
    p = _vectors(p, "p", 4)
    q = _vectors(q, "q", 4)
    p0, pv = p[..., :1], p[..., 1:]
    q0, qv = q[..., :1], q[..., 1:]
    s = p0 * q0 - np.sum(pv * qv, axis=-1, keepdims=True)
    v = p0 * qv + q0 * pv + np.cross(pv, qv)
    return np.concatenate([s, v], axis=-1)


def is_rotation(R, *, atol: float = 1e-8) -> np.ndarray:
    """Boolean (...) array: is each ``R`` orthogonal with determinant +1 within ``atol``?

    >>> bool(is_rotation(expm_so3([1.0, 2.0, 3.0])))
    True
    >>> bool(is_rotation(2 * expm_so3([1.0, 2.0, 3.0])))
    False
    """
    R = _matrices(R, "R")
    RtR = np.swapaxes(R, -1, -2) @ R
    orth = np.max(np.abs(RtR - np.eye(3)), axis=(-2, -1)) <= atol
    det = np.abs(np.linalg.det(R) - 1.0) <= atol
    return orth & det
