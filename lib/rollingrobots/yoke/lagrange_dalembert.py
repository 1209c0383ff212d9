"""Equations of motion of the yoke-pendulum robot by the Lagrange-d'Alembert principle in local coordinates.

An independent route to the accelerations (not the paper's matrix calculus of Sec. 3-4): around the
current shell attitude R0 the shell is R_S = R0 exp(hat(phi)) with exponential coordinates phi, so that
Omega_S = phi' - (1/2) phi x phi' + O(phi^2) (right trivialization); the yoke and pendulum angles
theta_Y, theta_P (rotations about the shell's x axis and the yoke's y axis) and the centre's position
(x, y) complete the coordinates. L = K - U is built from the bodies' positions with the moment
expansion of :mod:`rollingrobots.yoke.lagrangian`, to first order in phi (enough for the
Euler-Lagrange equations at phi = 0). Rolling without slipping, q' = r (R_S Omega_S) x e_z, is a
linear constraint A(q) q' = 0, and

    M q'' + (d^2 L / dq' dq) q' - dL/dq = Q + A^T mu,     A q'' + A' q' = 0

are solved for (q'', mu) at phi = 0, where Omega_S' = phi''. Generalized forces Q: -k_S Omega_S on the
shell (body frame), tau_Y - k_Y theta_Y' and tau_P - k_P theta_P' on the joint angles (internal
motor torques do virtual work only through the relative angles, so they need no reaction term).

>>> from rollingrobots.yoke.lagrangian import YokeParameters
>>> import numpy as np
>>> p = YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)
>>> # hanging at rest: an equilibrium
>>> acc = accelerations(p, np.eye(3), 0.0, 0.0, np.zeros(3), 0.0, 0.0)
>>> bool(np.allclose(acc["Omega_S_dot"], 0) and abs(acc["theta_Y_ddot"]) < 1e-12)
True
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from rollingrobots.symbolic import hat as _hat
from rollingrobots.yoke.inertia import model_constants

__all__ = ["derive", "accelerations", "energy"]


@lru_cache(maxsize=None)
def derive():
    """SymPy: M, the velocity-dependent force F, the constraint A and A' q' at phi = 0 (generic R0)."""
    R0 = sp.Matrix(3, 3, sp.symbols("R0_0:9", real=True))
    phi = sp.Matrix(sp.symbols("phi1:4", real=True))
    phid = sp.Matrix(sp.symbols("phid1:4", real=True))
    tY, tP, dY, dP, x, y, xd, yd = sp.symbols("theta_Y theta_P thetad_Y thetad_P x y xd yd", real=True)
    mS, r, mb, b, mh, h, mP, l, g = sp.symbols("m_S r m_b b m_h h m_P l g", positive=True)
    kS, kY, kP, tauY, tauP = sp.symbols("k_S k_Y k_P tau_Y tau_P", real=True)
    q = [*phi, tY, tP, x, y]
    qd = [*phid, dY, dP, xd, yd]
    R = R0 * (sp.eye(3) + _hat(phi))                     # first order in phi suffices at phi = 0
    Om = phid - phi.cross(phid) / 2
    OS = _hat(Om)
    RY = sp.Matrix([[1, 0, 0], [0, sp.cos(tY), -sp.sin(tY)], [0, sp.sin(tY), sp.cos(tY)]])
    RP = sp.Matrix([[sp.cos(tP), 0, sp.sin(tP)], [0, 1, 0], [-sp.sin(tP), 0, sp.cos(tP)]])
    OY, OP = _hat([dY, 0, 0]), _hat([0, dP, 0])
    JS, JY, JP, cP, mR = model_constants((mS, r, mb, b, mh, h, mP, l, g))
    v = R.T * sp.Matrix([xd, yd, 0])
    WY = OS * RY + RY * OY
    WP = OS * RY * RP + RY * OY * RP + RY * RP * OP
    K = (mR / 2 * v.dot(v) + (OS * JS * OS.T).trace() / 2 + (WY * JY * WY.T).trace() / 2
         + mP * v.dot(WP * cP) + (WP * JP * WP.T).trace() / 2)
    gam = R.T * sp.Matrix([0, 0, 1])
    U = mP * g * gam.dot(RY * RP * cP)
    L = K - U
    at0 = {s_: 0 for s_ in phi}
    Lqd = sp.Matrix([sp.diff(L, v_) for v_ in qd])
    M = Lqd.jacobian(qd).subs(at0)
    F = (Lqd.jacobian(q) * sp.Matrix(qd)).subs(at0) - sp.Matrix([sp.diff(L, v_) for v_ in q]).subs(at0)
    # constraint: (x', y') = r ((R_S Omega) x e_z)_12 = r (w_2, -w_1), w = R_S Omega
    w = R * Om
    C = sp.Matrix([xd - r * w[1], yd + r * w[0]])
    A = C.jacobian(qd)
    Adot_qd = \
        sp.Matrix([sum(sp.diff(A[i, j], q[k]) * qd[k] * qd[j] for j in range(7) for k in range(7)) for i in range(2)])
    Q = sp.Matrix([*(-kS * Om), tauY - kY * dY, tauP - kP * dP, 0, 0])
    return {"R0": R0, "state": [tY, tP, *phid, dY, dP, xd, yd], "params": [mS, r, mb, b, mh, h, mP, l, g],
            "forces": [kS, kY, kP, tauY, tauP], "M": M, "F": F, "A": A.subs(at0), "Adot_qd": Adot_qd.subs(at0),
            "Q": Q.subs(at0), "E": (K + U).subs(at0)}


def codegen_functions():
    """What :mod:`rollingrobots.generated.yoke_equations` contains."""
    from rollingrobots.codegen import Argument, Function

    d = derive()
    src = "rollingrobots.yoke.lagrange_dalembert.derive"
    R0 = Argument("R_S", d["R0"], "shell attitude (body to inertial)")
    st = Argument("state", d["state"], "theta_Y, theta_P, Omega_S (3), theta_Y', theta_P', x', y'")
    par = Argument("params", d["params"], "m_S, r, m_b, b, m_h, h, m_P, l, g")
    frc = Argument("forces", d["forces"], "k_S, k_Y, k_P, tau_Y, tau_P")
    fns = [
        Function("mass_matrix", [R0, st, par], d["M"], "M = d^2 L / dq' dq' at phi = 0 (q = phi, theta_Y, theta_P, x, y).",
                 src),
        Function("bias_force", [R0, st, par], d["F"], "(d^2 L / dq' dq) q' - dL/dq at phi = 0.", src),
        Function("constraint_matrix", [R0, st, par], d["A"], "A of the rolling constraint A q' = 0.", src),
        Function("constraint_bias", [R0, st, par], d["Adot_qd"], "A' q' at phi = 0.", src),
        Function("generalized_force", [st, frc], d["Q"], "Q: friction and motor torques.", src),
        Function("energy", [R0, st, par], d["E"], "E = K + U (constant dropped).", src),
    ]
    return "Equations of motion of Fiori's yoke-pendulum robot by Lagrange-d'Alembert in local coordinates.", fns


def _state(p, R_S, theta_Y, theta_P, Omega_S, thd_Y, thd_P):
    w = np.asarray(R_S, float) @ np.asarray(Omega_S, float)
    return np.array([theta_Y, theta_P, *Omega_S, thd_Y, thd_P, p.r * w[1], -p.r * w[0]], float)


def accelerations(p, R_S, theta_Y, theta_P, Omega_S, thd_Y, thd_P, k=(0.0, 0.0, 0.0), tau=(0.0, 0.0)) -> dict:
    """Omega_S' (body frame), theta_Y'', theta_P'' and the centre's acceleration at a state on the constraint."""
    from rollingrobots.generated import yoke_equations as gen

    R = np.asarray(R_S, float)
    st, par = _state(p, R, theta_Y, theta_P, Omega_S, thd_Y, thd_P), p.as_array()
    M, F = gen.mass_matrix(R, st, par), gen.bias_force(R, st, par)
    A, Adq = gen.constraint_matrix(R, st, par), gen.constraint_bias(R, st, par)
    Q = gen.generalized_force(st, [*k, *tau])
    n, m = M.shape[0], A.shape[0]
    KKT = np.block([[M, -A.T], [A, np.zeros((m, m))]])
    sol = np.linalg.solve(KKT, np.concatenate([Q - F, -Adq]))
    qdd, mu = sol[:n], sol[n:]
    return {"Omega_S_dot": qdd[:3], "theta_Y_ddot": qdd[3], "theta_P_ddot": qdd[4], "center_acceleration": qdd[5:7],
            "constraint_force": mu}


def energy(p, R_S, theta_Y, theta_P, Omega_S, thd_Y, thd_P) -> float:
    """E = K + U (constant dropped) on the constraint."""
    from rollingrobots.generated import yoke_equations as gen

    R = np.asarray(R_S, float)
    return float(gen.energy(R, _state(p, R, theta_Y, theta_P, Omega_S, thd_Y, thd_P), p.as_array()))
