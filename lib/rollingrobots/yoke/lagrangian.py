"""The Lagrangian of the yoke-pendulum robot from the bodies' positions (Fiori Sec. 2.4-2.7).

A material point q_b of body B (shell S, yoke Y, pendulum P) is at q + R_S Q_B q_b in the inertial
frame, with Q_S = I, Q_Y = R_Y, Q_P = R_Y R_P. Its velocity in the shell frame is v + W_B q_b with
v = R_S^T q' and W_B = Omega_S Q_B + Q_B' (Q_Y' = R_Y Omega_Y, Q_P' = R_Y Omega_Y R_P + R_Y R_P Omega_P).
Integrating |v + W_B q_b|^2 over the body with its mass m_B, first moment m_B c_B and
non-standard tensor J^_B gives

    K_B = m_B |v|^2 / 2 + m_B v^T W_B c_B + tr(W_B J^_B W_B^T) / 2,

and the potential is U_P = m_P g gamma^T R_Y R_P c_P (gamma = R_S^T e_z) up to a constant.
:func:`reduced_lagrangian` is this, evaluated numerically; :func:`kinetic_energy_by_quadrature`
integrates |velocity|^2 over discretized bodies instead (an independent check of the moment
identity); ``printed_*`` transcribe (31), (34), (36), (41) for the audit.
"""

from __future__ import annotations

import numpy as np

from rollingrobots.so3 import hat

__all__ = ["YokeParameters", "rot_x", "rot_y", "hat", "reduced_lagrangian", "kinetic_energy_by_quadrature",
           "printed_K_P_31", "printed_L_34", "printed_l_36", "printed_lc_41"]


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


class YokeParameters:
    """Masses and sizes (Sec. 2.3): shell m_S, r; yoke rods m_b (length b), m_h (length h); pendulum m_P, l; g."""

    def __init__(self, m_S, r, m_b, b, m_h, h, m_P, l, g=9.81):
        vals = dict(m_S=m_S, r=r, m_b=m_b, b=b, m_h=m_h, h=h, m_P=m_P, l=l, g=g)
        for k, v in vals.items():
            if not (np.isfinite(v) and (v > 0 if k != "g" else v >= 0)):
                raise ValueError(f"parameter {k} = {v!r} is out of range (valid range: {'>= 0' if k == 'g' else '> 0'})")
        if l > r:
            raise ValueError(f"pendulum length l = {l} exceeds the shell radius r = {r}")
        self.__dict__.update(vals)

    #: the order of the generated modules' ``params`` argument
    ORDER = ("m_S", "r", "m_b", "b", "m_h", "h", "m_P", "l", "g")

    def as_array(self) -> np.ndarray:
        """(m_S, r, m_b, b, m_h, h, m_P, l, g): the ``params`` argument of the generated modules."""
        return np.array([getattr(self, k) for k in self.ORDER], float)

    @property
    def m_Y(self):
        return 2 * (self.m_b + self.m_h)

    @property
    def m_R(self):
        return self.m_S + self.m_Y + self.m_P

    @property
    def Jhat_S(self):
        return self.m_S * self.r**2 / 3 * np.eye(3)

    @property
    def Jhat_Y(self):
        jxx = (self.m_b / 6 + self.m_h / 2) * self.b**2
        jyy = (self.m_b / 2 + self.m_h / 6) * self.h**2
        return np.diag([jyy, jxx, 0.0])

    @property
    def Jhat_P(self):
        return np.diag([0.0, 0.0, self.m_P * self.l**2 / 3])

    @property
    def c_P(self):
        return np.array([0.0, 0.0, -self.l / 2])


def _bodies(p, theta_Y, theta_P, thd_Y, thd_P, Omega_S):
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    OY, OP = hat([thd_Y, 0, 0]), hat([0, thd_P, 0])
    QY, QP = RY, RY @ RP
    WS = Omega_S
    WY = Omega_S @ QY + RY @ OY
    WP = Omega_S @ QP + RY @ OY @ RP + RY @ RP @ OP
    return RY, RP, OY, OP, WS, WY, WP


def reduced_lagrangian(p: YokeParameters, gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P, v):
    """l(gamma, R_Y, R_P, Omega_S, Omega_Y, Omega_P, v) from the moment expansion (constant dropped)."""
    v = np.asarray(v, float)
    RY, RP, OY, OP, WS, WY, WP = _bodies(p, theta_Y, theta_P, thd_Y, thd_P, Omega_S)
    K = 0.5 * p.m_R * v @ v
    K += 0.5 * np.trace(WS @ p.Jhat_S @ WS.T) + 0.5 * np.trace(WY @ p.Jhat_Y @ WY.T)
    K += p.m_P * v @ (WP @ p.c_P) + 0.5 * np.trace(WP @ p.Jhat_P @ WP.T)
    U = p.m_P * p.g * np.asarray(gamma) @ (RY @ RP @ p.c_P)
    return K - U


def kinetic_energy_by_quadrature(p: YokeParameters, theta_Y, theta_P, Omega_S, thd_Y, thd_P, v, n: int = 64):
    """The same kinetic energy by summing (1/2) dm |velocity|^2 over discretized bodies.

    Shell: Gauss-Legendre in cos(theta) x uniform in azimuth (exact for the quadratic integrand);
    rods: Gauss-Legendre along each rod.  Velocities in the shell frame: v + W_B q_b.
    """
    v = np.asarray(v, float)
    RY, RP, OY, OP, WS, WY, WP = _bodies(p, theta_Y, theta_P, thd_Y, thd_P, Omega_S)
    x, w = np.polynomial.legendre.leggauss(n)
    K = 0.0
    # shell: points r (sin th cos ph, sin th sin ph, cos th), dm = m_S/(4 pi) d(cos th) d(ph)
    ph = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    ct, st = x, np.sqrt(1 - x**2)
    pts = p.r * np.stack([st[:, None] * np.cos(ph)[None], st[:, None] * np.sin(ph)[None],
                          np.repeat(ct[:, None], ph.size, 1)], -1).reshape(-1, 3)
    dm = (p.m_S / (4 * np.pi) * np.repeat(w[:, None], ph.size, 1) * (2 * np.pi / ph.size)).ravel()
    vel = v + pts @ WS.T
    K += 0.5 * np.sum(dm * np.sum(vel**2, 1))

    def rod(m, length, center, direction, W):
        s = 0.5 * length * x
        pts = np.asarray(center) + s[:, None] * np.asarray(direction)
        vel = v + pts @ W.T
        return 0.5 * np.sum(m / length * 0.5 * length * w * np.sum(vel**2, 1))

    for sx in (1, -1):
        K += rod(p.m_b, p.b, [sx * p.h / 2, 0, 0], [0, 1, 0], WY)
    for sy in (1, -1):
        K += rod(p.m_h, p.h, [0, sy * p.b / 2, 0], [1, 0, 0], WY)
    K += rod(p.m_P, p.l, [0, 0, -p.l / 2], [0, 0, 1], WP)
    return K


# --- the printed forms --------------------------------------------------------------------------

def printed_K_P_31(p, R_S, qdot, theta_Y, theta_P, Omega_S, thd_Y, thd_P, as_printed=True):
    """(31): K_P as printed -- 1/2 m_Y |q'|^2 (m_P if not as_printed) and R_Y Omega_P R_P^T."""
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    OY, OP = hat([thd_Y, 0, 0]), hat([0, thd_P, 0])
    Wsum = Omega_S + OY + RY @ OP @ (RP.T if as_printed else RY.T)
    I_P = RY @ RP @ p.Jhat_P @ RP.T @ RY.T
    m = p.m_Y if as_printed else p.m_P
    return (0.5 * m * qdot @ qdot + p.m_P * qdot @ R_S @ Wsum @ RY @ RP @ p.c_P
            + 0.5 * np.trace(Wsum @ I_P @ Wsum.T))


def printed_L_34(p, R_S, qdot, theta_Y, theta_P, Omega_S, thd_Y, thd_P, as_printed=True):
    """(34) with J^_R read as J^_S, the pendulum term R_Y Omega_P R_P^T as printed (R_Y^T if not)."""
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    OY, OP = hat([thd_Y, 0, 0]), hat([0, thd_P, 0])
    Wp = Omega_S + OY + RY @ OP @ (RP.T if as_printed else RY.T)
    I_P = RY @ RP @ p.Jhat_P @ RP.T @ RY.T
    Wy = OY + Omega_S
    ez = np.array([0, 0, 1.0])
    return (0.5 * p.m_R * qdot @ qdot + 0.5 * np.trace(Omega_S @ p.Jhat_S @ Omega_S.T)
            + 0.5 * np.trace(Wy @ RY @ p.Jhat_Y @ RY.T @ Wy.T) + p.m_P * qdot @ R_S @ Wp @ RY @ RP @ p.c_P
            + 0.5 * np.trace(Wp @ I_P @ Wp.T) - p.m_P * p.g * (R_S.T @ ez) @ (RY @ RP @ p.c_P))


def printed_l_36(p, gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P, v):
    """(36) as printed (its pendulum term is R_Y Omega_P R_Y^T)."""
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    OY, OP = hat([thd_Y, 0, 0]), hat([0, thd_P, 0])
    Wp = Omega_S + OY + RY @ OP @ RY.T
    I_P = RY @ RP @ p.Jhat_P @ RP.T @ RY.T
    Wy = OY + Omega_S
    return (0.5 * p.m_R * v @ v + 0.5 * np.trace(Omega_S @ p.Jhat_S @ Omega_S.T)
            + 0.5 * np.trace(Wy @ RY @ p.Jhat_Y @ RY.T @ Wy.T) + p.m_P * v @ Wp @ RY @ RP @ p.c_P
            + 0.5 * np.trace(Wp @ I_P @ Wp.T) - p.m_P * p.g * gamma @ (RY @ RP @ p.c_P))


def printed_lc_41(p, gamma, theta_Y, theta_P, Omega_S, thd_Y, thd_P):
    """(41) as printed."""
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    OY, OP = hat([thd_Y, 0, 0]), hat([0, thd_P, 0])
    Wp = Omega_S + OY + RY @ OP @ RY.T
    I_P = RY @ RP @ p.Jhat_P @ RP.T @ RY.T
    Wy = OY + Omega_S
    g_ = np.asarray(gamma)
    return (0.5 * p.m_R * p.r**2 * np.trace(Omega_S @ np.outer(g_, g_) @ Omega_S.T)
            + 0.5 * np.trace(Omega_S @ p.Jhat_S @ Omega_S.T) + 0.5 * np.trace(Wy @ RY @ p.Jhat_Y @ RY.T @ Wy.T)
            + p.m_P * p.r * g_ @ Omega_S.T @ Wp @ RY @ RP @ p.c_P + 0.5 * np.trace(Wp @ I_P @ Wp.T)
            - p.m_P * p.g * g_ @ (RY @ RP @ p.c_P))
