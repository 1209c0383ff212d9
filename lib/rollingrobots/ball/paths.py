"""Desired paths (3.12)-(3.17), (3.42)-(3.44) and obstacle functions (3.45)-(3.47), Putkaradze & Rogers Sec. 3.

Both the printed cubic q(t) and a corrected one are provided: the printed
q(t) = -t^3/3 + (a_e + b_e) t / 2 - a_e b_e t does not have the zero end velocities the
text claims; q(t) = -t^3/3 + (a_e + b_e) t^2 / 2 - a_e b_e t, with q' = -(t - a_e)(t - b_e), does.

>>> import numpy as np
>>> slope = lambda p: float(cubic(0.0, 0.0, 2.0, printed=p, derivative=True))
>>> slope(False), slope(True)
(0.0, 1.0)
"""

from __future__ import annotations

import numpy as np

__all__ = ["sigmoid", "cubic", "desired_path", "obstacle_potential", "obstacle_derivatives"]


def sigmoid(t, eps: float):
    """S(t) = (1 + tanh(-t / eps)) / 2, (3.13) = (3.46): a smooth time-reversed unit step."""
    if not eps > 0:
        raise ValueError(f"eps = {eps!r} is out of range (valid range: eps > 0)")
    return 0.5 * (1.0 + np.tanh(-np.asarray(t, float) / eps))


def cubic(t, a_e: float, b_e: float, *, printed: bool, derivative: bool = False):
    """q(t) of (3.17)/(3.44) as printed, or corrected (t^2 in the middle term); or its derivative."""
    t = np.asarray(t, float)
    if printed:
        return -t**2 + 0.5 * (a_e + b_e) - a_e * b_e if derivative else \
            -t**3 / 3 + 0.5 * (a_e + b_e) * t - a_e * b_e * t
    return -t**2 + (a_e + b_e) * t - a_e * b_e if derivative else \
        -t**3 / 3 + 0.5 * (a_e + b_e) * t**2 - a_e * b_e * t


def desired_path(t, z_a, z_b, a_e: float, b_e: float, eps: float = 0.01, *, printed: bool = False):
    """z_d(t) of (3.12) (scalar z_a, z_b: the disk) or (3.42) (2-vectors: the ball), and z~_d(t).

    Components with z_b = z_a give k_1 = 0, and then k_2 = 0 as the paper prescribes.
    """
    if not b_e > a_e:
        raise ValueError(f"b_e = {b_e} must be greater than a_e = {a_e}")
    t = np.asarray(t, float)
    za = np.asarray(z_a, float)
    zb = np.asarray(z_b, float)
    qa, qb = cubic(a_e, a_e, b_e, printed=printed), cubic(b_e, a_e, b_e, printed=printed)
    k1 = (zb - za) / (qb - qa)
    with np.errstate(divide="ignore", invalid="ignore"):
        k2 = np.where(k1 != 0, zb / np.where(k1 != 0, k1, 1.0) - qb, 0.0)
    q = cubic(t, a_e, b_e, printed=printed)[..., None] if za.ndim else cubic(t, a_e, b_e, printed=printed)
    z_tilde = k1 * (q + k2)
    w = sigmoid(t - a_e, eps)
    y = sigmoid(-t + b_e, eps)
    if za.ndim:
        w, y = w[..., None], y[..., None]
    z_d = (za * w + z_tilde * (1 - w)) * (1 - y) + zb * y
    return z_d, z_tilde


def obstacle_potential(z, center, radius: float, height: float, *, kind: str = "tanh", eps: float = 0.01):
    """V_j = h_j S(|z - v_j| - rho_j), (3.45), with S the sigmoid (3.46) or ReLU^4 (3.47)."""
    if not radius > 0:
        raise ValueError(f"obstacle radius = {radius!r} is out of range (valid range: > 0)")
    d = np.linalg.norm(np.asarray(z, float) - np.asarray(center, float), axis=-1) - radius
    if kind == "tanh":
        return height * sigmoid(d, eps)
    if kind == "relu4":
        return height * np.maximum(0.0, -d) ** 4
    raise ValueError(f"kind = {kind!r}; valid: 'tanh' (3.46), 'relu4' (3.47)")


def obstacle_derivatives(z, center, radius: float, height: float, *, kind: str = "tanh", eps: float = 0.01):
    """V_j of (3.45) with its gradient and Hessian in z: (V (...), grad (..., 2), hess (..., 2, 2)).

    With y = |z - v| - rho and n = (z - v)/|z - v|: grad V = h S'(y) n and
    hess V = h [S''(y) n n^T + S'(y) (I - n n^T) / |z - v|].  Undefined at the centre z = v,
    which raises.
    """
    V = obstacle_potential(z, center, radius, height, kind=kind, eps=eps)
    dz = np.asarray(z, float) - np.asarray(center, float)
    dist = np.linalg.norm(dz, axis=-1)
    if np.any(dist == 0):
        raise ValueError("the obstacle potential's derivatives are undefined at the obstacle centre z = v")
    y = dist - radius
    nrm = dz / dist[..., None]
    if kind == "tanh":
        th = np.tanh(y / eps)
        sech2 = 1.0 - th**2
        S1, S2 = -sech2 / (2 * eps), sech2 * th / eps**2
    else:                                   # obstacle_potential has validated kind
        c = np.maximum(0.0, -y)
        S1, S2 = -4 * c**3, 12 * c**2
    grad = height * S1[..., None] * nrm
    nn = nrm[..., :, None] * nrm[..., None, :]
    hess = height * (S2[..., None, None] * nn + (S1 / dist)[..., None, None] * (np.eye(2) - nn))
    return V, grad, hess
