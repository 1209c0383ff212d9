"""Quantities of the yoke-pendulum robot that Newton-Euler predicts exactly (independent of any Lagrangian).

Angular momentum about the contact point.  The contact point C = q - r e_z moves with the centre
(C' = q'), the contact force acts at C, gravity acts at each body's centre of mass, the motor torques and
the joint frictions are internal (action and reaction between shell and yoke, yoke and pendulum), and
the shell's friction -k_S omega_S is a couple from outside.  For the total angular momentum about C,

    L_C = sum_b [ I_{O,b} w_b + m_b (x_b - O) x q' ] + (O - C) x P,    P = sum_b m_b x_b',

(O = q the centre, I_{O,b} the standard inertia of body b about O, w_b its absolute angular velocity,
x_b its centre of mass), Euler's law for a moving reference point gives

    dL_C/dt = sum_b (x_b - C) x (-m_b g e_z) - k_S R_S omega_S - q' x P.             (balance)

Its vertical component has no gravity term: dL_Cz/dt = -k_S (R_S omega_S)_z - (q' x P)_z.  Both routes to
the equations of motion (Lagrange-d'Alembert, the paper's (110)) must reproduce (balance) along their
solutions; the tests integrate its right-hand side along simulations and compare.

>>> import numpy as np
>>> from rollingrobots.yoke.lagrangian import YokeParameters
>>> p = YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)
>>> L, rate = contact_angular_momentum(p, np.eye(3), 0.0, 0.0, np.zeros(3), 0.0, 0.0)
>>> # at rest, hanging: nothing changes
>>> bool(np.allclose(L, 0) and np.allclose(rate, 0))
True
"""

from __future__ import annotations

import numpy as np

from rollingrobots.yoke.lagrangian import rot_x, rot_y

__all__ = ["contact_angular_momentum", "body_frames"]

E_X, E_Y, E_Z = np.eye(3)


def body_frames(p, R_S, theta_Y, theta_P, omega_S, thd_Y, thd_P):
    """World-frame attitudes, angular velocities, masses, centres of mass (relative to the centre O)
    and standard inertias about O of shell, yoke, pendulum."""
    R_S = np.asarray(R_S, float)
    w = np.asarray(omega_S, float)
    RY, RP = rot_x(theta_Y), rot_y(theta_P)
    # angular velocities in the shell frame: the yoke turns about the shell's x axis (R_Y is about x),
    # the pendulum about the yoke's y axis
    w_sh = {"S": w, "Y": w + thd_Y * E_X, "P": w + thd_Y * E_X + thd_P * (RY @ E_Y)}
    Q = {"S": np.eye(3), "Y": RY, "P": RY @ RP}
    J_std = {"S": 2.0 / 3.0 * p.m_S * p.r**2 * np.eye(3),
             "Y": np.trace(p.Jhat_Y) * np.eye(3) - p.Jhat_Y,
             "P": np.trace(p.Jhat_P) * np.eye(3) - p.Jhat_P}
    m = {"S": p.m_S, "Y": p.m_Y, "P": p.m_P}
    c = {"S": np.zeros(3), "Y": np.zeros(3), "P": p.c_P}
    out = {}
    for b in "SYP":
        out[b] = {"m": m[b], "w": R_S @ w_sh[b], "x": R_S @ Q[b] @ c[b],
                  "I": R_S @ Q[b] @ J_std[b] @ Q[b].T @ R_S.T}
    return out


def contact_angular_momentum(p, R_S, theta_Y, theta_P, omega_S, thd_Y, thd_P, k_S: float = 0.0):
    """(L_C, the right-hand side of (balance)) at a state on the rolling constraint; world frame."""
    R_S = np.asarray(R_S, float)
    bodies = body_frames(p, R_S, theta_Y, theta_P, omega_S, thd_Y, thd_P)
    qdot = p.r * np.cross(R_S @ np.asarray(omega_S, float), E_Z)          # rolling without slipping
    L = np.zeros(3)
    P = np.zeros(3)
    grav = np.zeros(3)
    for b in bodies.values():
        v_cm = qdot + np.cross(b["w"], b["x"])
        L += b["I"] @ b["w"] + b["m"] * np.cross(b["x"], qdot)
        P += b["m"] * v_cm
        grav += np.cross(b["x"] + p.r * E_Z, -b["m"] * p.g * E_Z)          # x_b - C = (x_b - O) + r e_z
    L += np.cross(p.r * E_Z, P)
    rate = grav - k_S * (R_S @ np.asarray(omega_S, float)) - np.cross(qdot, P)
    return L, rate
