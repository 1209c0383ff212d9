"""Uncontrolled dynamics of the rolling ball (2.3) and disk (2.6)-(2.8), Putkaradze & Rogers Sec. 2.

Implemented from the printed formulas (vectorized over leading axes); the test suite checks them
against an independent Newton--Euler derivation (:mod:`rollingrobots.ball.newton_euler`).
The masses follow prescribed motions theta_i(t) (stepper motors, Sec. 2.1).

>>> import numpy as np
>>> from rollingrobots.ball.parameters import BallParameters
>>> p = BallParameters.from_json("pr_ball_three_rails.json")
>>> # the masses at rest
>>> motion = circular_motion(rates=[0.0, 0.0, 0.0], phases=[0.0, 0.0, 0.0])
>>> sim = simulate(p, motion, T=1.0)
>>> bool(np.all(sim["normal_force"] > 0))
True
"""

from __future__ import annotations

import json

import numpy as np
from scipy.integrate import solve_ivp

from rollingrobots import so3
from rollingrobots.ball.parameters import BallParameters

__all__ = ["hat2", "omega_dot", "normal_force", "energy", "circular_motion", "ramped_motion", "simulate",
           "disk_phi_ddot"]


def hat2(v) -> np.ndarray:
    """hat(v)^2, the symmetric matrix of (2.4), vectorized."""
    v = np.asarray(v, float)
    H = so3.hat(v)
    return H @ H


def _rails(p: BallParameters, theta):
    theta = np.asarray(theta, float)
    zeta = np.stack([rail.zeta(theta[..., i]) for i, rail in enumerate(p.rails)], axis=-2)
    dz = np.stack([rail.dzeta(theta[..., i]) for i, rail in enumerate(p.rails)], axis=-2)
    ddz = np.stack([rail.ddzeta(theta[..., i]) for i, rail in enumerate(p.rails)], axis=-2)
    return zeta, dz, ddz


def omega_dot(p: BallParameters, Gamma, Omega, theta, theta_dot, theta_ddot, Fe_body=None) -> np.ndarray:
    """(2.3), first line: the body angular acceleration.

    Omega' = [sum_i m_i hat(s_i)^2 - I]^{-1} [Omega x I Omega + r Fe_body x Gamma
             + sum_i m_i s_i x {g Gamma + Omega x (Omega x zeta_i + 2 theta_i' zeta_i') + theta_i'^2 zeta_i'' + theta_i'' zeta_i'}],
    s_i = r Gamma + zeta_i, the sum running over i = 0 (the static body, zeta_0 fixed) .. n.
    """
    Gamma = np.asarray(Gamma, float)
    Omega = np.asarray(Omega, float)
    I = np.diag(p.d)
    zeta, dz, ddz = _rails(p, theta)
    td = np.asarray(theta_dot, float)[..., None]
    tdd = np.asarray(theta_ddot, float)[..., None]
    batch = np.broadcast_shapes(Gamma.shape[:-1], Omega.shape[:-1], zeta.shape[:-2])
    zeta0 = np.broadcast_to(np.asarray(p.zeta0), batch + (1, 3))
    zeta_all = np.concatenate([zeta0, np.broadcast_to(zeta, batch + zeta.shape[-2:])], axis=-2)
    m = np.array([p.m0, *p.masses])
    dz_all = np.concatenate([np.zeros(batch + (1, 3)), np.broadcast_to(dz, batch + dz.shape[-2:])], axis=-2)
    ddz_all = np.concatenate([np.zeros(batch + (1, 3)), np.broadcast_to(ddz, batch + ddz.shape[-2:])], axis=-2)
    td_all = np.concatenate([np.zeros(batch + (1, 1)), np.broadcast_to(td, batch + td.shape[-2:])], axis=-2)
    tdd_all = np.concatenate([np.zeros(batch + (1, 1)), np.broadcast_to(tdd, batch + tdd.shape[-2:])], axis=-2)
    G = np.broadcast_to(Gamma, batch + (3,))[..., None, :]
    W = np.broadcast_to(Omega, batch + (3,))[..., None, :]
    s = p.r * G + zeta_all
    A = np.einsum("k,...kij->...ij", m, hat2(s)) - I
    inner = (p.g * G + np.cross(W, np.cross(W, zeta_all) + 2 * td_all * dz_all) + td_all**2 * ddz_all
             + tdd_all * dz_all)
    rhs = np.cross(Omega, Omega @ I) + np.einsum("k,...ki->...i", m, np.cross(s, inner))
    if Fe_body is not None:
        rhs = rhs + p.r * np.cross(np.asarray(Fe_body, float), Gamma)
    return np.linalg.solve(A, rhs[..., None])[..., 0]


def _accelerations_body(p, Gamma, Omega, Omega_dot, theta, theta_dot, theta_ddot):
    """Spatial accelerations of m_0 .. m_n expressed in the body frame (rolling without slipping)."""
    zeta, dz, ddz = _rails(p, theta)
    td = np.asarray(theta_dot, float)[..., None]
    tdd = np.asarray(theta_ddot, float)[..., None]
    G, W, Wd = (np.asarray(x, float)[..., None, :] for x in (Gamma, Omega, Omega_dot))
    batch = zeta.shape[:-2]
    z0 = np.broadcast_to(np.asarray(p.zeta0), batch + (1, 3))
    zeta_all = np.concatenate([z0, zeta], axis=-2)
    dz_all = np.concatenate([np.zeros_like(z0), dz], axis=-2)
    ddz_all = np.concatenate([np.zeros_like(z0), ddz], axis=-2)
    td_all = np.concatenate([np.zeros(batch + (1, 1)), td], axis=-2)
    tdd_all = np.concatenate([np.zeros(batch + (1, 1)), tdd], axis=-2)
    return (np.cross(Wd, p.r * G + zeta_all) + np.cross(W, np.cross(W, zeta_all)) + 2 * td_all * np.cross(W, dz_all)
            + td_all**2 * ddz_all + tdd_all * dz_all)


def normal_force(p: BallParameters, Gamma, Omega, Omega_dot, theta, theta_dot, theta_ddot, Fe_spatial_3=0.0):
    """N = M (g + e3 . a_CM) - e3 . F_e (Remark 3.2.1); rolling requires N > 0."""
    acc = _accelerations_body(p, Gamma, Omega, Omega_dot, theta, theta_dot, theta_ddot)
    m = np.array([p.m0, *p.masses])
    e3_dot_a = np.einsum("...ki,...i->...k", acc, np.asarray(Gamma, float))      # e3 . a_i = Gamma . A_i
    return p.M * p.g + np.einsum("k,...k->...", m, e3_dot_a) - Fe_spatial_3


def energy(p: BallParameters, Gamma, Omega, theta, theta_dot):
    """Kinetic + potential energy (heights measured from the plane of the centre)."""
    zeta, dz, _ = _rails(p, theta)
    G, W = np.asarray(Gamma, float), np.asarray(Omega, float)
    td = np.asarray(theta_dot, float)[..., None]
    v0 = np.cross(W, p.r * G + np.asarray(p.zeta0))
    vi = np.cross(W[..., None, :], p.r * G[..., None, :] + zeta) + td * dz
    m = np.asarray(p.masses)
    T = 0.5 * p.m0 * np.sum(v0**2, -1) + 0.5 * np.einsum("k,...k->...", m, np.sum(vi**2, -1)) \
        + 0.5 * np.einsum("...i,ij,...j->...", W, np.diag(p.d), W)
    V = p.g * (p.m0 * (G @ np.asarray(p.zeta0)) + np.einsum("k,...k->...", m, np.einsum("...ki,...i->...k", zeta, G)))
    return T + V


def circular_motion(rates, phases, accelerations=None):
    """theta_i(t) = phase_i + rate_i t + accel_i t^2 / 2 (returns theta, theta', theta'' at t)."""
    rates = np.asarray(rates, float)
    phases = np.asarray(phases, float)
    acc = np.zeros_like(rates) if accelerations is None else np.asarray(accelerations, float)

    def motion(t):
        t = np.asarray(t, float)[..., None]
        return phases + rates * t + 0.5 * acc * t**2, rates + acc * t + 0 * t, acc + 0 * t
    return motion


def ramped_motion(rates, phases, tau: float = 1.0):
    """theta_i = phase_i + rate_i (t - tau (1 - exp(-t / tau))): the masses start at rest and
    spin up smoothly to ``rates`` (theta' = rate (1 - e^{-t/tau}))."""
    rates = np.asarray(rates, float)
    phases = np.asarray(phases, float)
    if not tau > 0:
        raise ValueError(f"tau = {tau!r} is out of range (valid range: tau > 0)")

    def motion(t):
        t = np.asarray(t, float)[..., None]
        e = np.exp(-t / tau)
        return phases + rates * (t - tau * (1 - e)), rates * (1 - e), rates * e / tau
    return motion


def simulate(p: BallParameters, motion, T: float, *, dt: float = 0.01, quat0=(1.0, 0.0, 0.0, 0.0),
             Omega0=(0.0, 0.0, 0.0), z0=(0.0, 0.0), rtol: float = 1e-10, atol: float = 1e-12) -> dict:
    """Integrate (2.3) with F_e = 0 under prescribed mass motions; samples every ``dt``.

    The state is (q, Omega, z): the unit quaternion of Lambda (body to spatial, scalar first;
    Lambda' = Lambda hat(Omega) is q' = q * (0, Omega) / 2), the body angular velocity and the
    position of the geometric centre.  Returns the arrays of the ``pr-ball-free`` export.
    """
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"T = {T!r} is out of range (valid range: T > 0)")
    if not (0 < dt <= 0.01 * (1 + 1e-12)):
        raise ValueError(f"dt = {dt!r} is out of range (valid range: 0 < dt <= 0.01)")

    def rhs(t, y):
        q, W = y[:4], y[4:7]
        # Trial stages of the integrator leave the unit sphere slightly; the vector field is
        # extended off it by evaluating the rotation of q/|q|.  The drift of the accepted
        # solution is reported (``quaternion_norm_drift``), never corrected.
        R = so3.quat_to_rot(q / np.linalg.norm(q))
        Gamma = R[2]                                   # Lambda^T e3 = third row of Lambda
        th, thd, thdd = motion(t)
        Wd = omega_dot(p, Gamma, W, th, thd, thdd)
        qd = 0.5 * so3.quat_multiply(q, np.concatenate([[0.0], W]))
        zd = (R @ np.cross(W, p.r * Gamma))[:2]         # (Lambda Omega x r e3)_12 = Lambda (Omega x r Gamma)
        return np.concatenate([qd, Wd, zd])

    n = int(np.ceil(T / dt - 1e-9)) + 1
    t = np.linspace(0.0, T, n)
    y0 = np.concatenate([np.asarray(quat0, float), np.asarray(Omega0, float), np.asarray(z0, float)])
    sol = solve_ivp(rhs, (0.0, T), y0, method="DOP853", t_eval=t, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"integration of (2.3) failed at t = {sol.t[-1]:.6g}: {sol.message}")
    Y = sol.y.T
    quat, Omega, z = Y[:, :4], Y[:, 4:7], Y[:, 7:9]
    drift = np.abs(np.linalg.norm(quat, axis=1) - 1.0)
    R = so3.quat_to_rot(quat / np.linalg.norm(quat, axis=1, keepdims=True))
    Gamma = R[:, 2, :]
    th, thd, thdd = motion(t)
    Wd = omega_dot(p, Gamma, Omega, th, thd, thdd)
    N = normal_force(p, Gamma, Omega, Wd, th, thd, thdd)
    return {"t": t, "theta": th, "theta_dot": thd, "theta_ddot": thdd, "quat": quat, "Omega": Omega,
            "Omega_dot": Wd, "z": z, "normal_force": N, "params": p.to_json(),
            "energy": energy(p, Gamma, Omega, th, thd), "quaternion_norm_drift": drift}


def disk_phi_ddot(p: BallParameters, phi, phi_dot, theta, theta_dot, theta_ddot, Fe1=0.0):
    """(2.6)-(2.7): phi'' of the rolling disk (rails in the e1-e3 plane of the body, E2 normal to it)."""
    zeta, dz, ddz = _rails(p, theta)
    m = np.array([p.m0, *p.masses])
    z_all = np.concatenate([np.broadcast_to(np.asarray(p.zeta0), zeta.shape[:-2] + (1, 3)), zeta], axis=-2)
    dz_all = np.concatenate([np.zeros(zeta.shape[:-2] + (1, 3)), dz], axis=-2)
    ddz_all = np.concatenate([np.zeros(zeta.shape[:-2] + (1, 3)), ddz], axis=-2)
    td = np.concatenate([np.zeros(np.shape(theta_dot)[:-1] + (1,)), np.asarray(theta_dot, float)], axis=-1)
    tdd = np.concatenate([np.zeros(np.shape(theta_ddot)[:-1] + (1,)), np.asarray(theta_ddot, float)], axis=-1)
    phi = np.asarray(phi, float)[..., None]
    phid = np.asarray(phi_dot, float)[..., None]
    z1, z3 = z_all[..., 0], z_all[..., 2]
    r, g = p.r, p.g
    K = ((g + r * phid**2) * (z3 * np.sin(phi) - z1 * np.cos(phi))
         + (r * np.cos(phi) + z3) * (-2 * phid * td * dz_all[..., 2] + td**2 * ddz_all[..., 0] + tdd * dz_all[..., 0])
         - (r * np.sin(phi) + z1) * (2 * phid * td * dz_all[..., 0] + td**2 * ddz_all[..., 2] + tdd * dz_all[..., 2]))
    den = p.d[1] + np.sum(m * ((r * np.sin(phi) + z1) ** 2 + (r * np.cos(phi) + z3) ** 2), axis=-1)
    return (-r * Fe1 + np.sum(m * K, axis=-1)) / den
