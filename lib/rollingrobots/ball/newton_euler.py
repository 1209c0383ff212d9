"""An independent derivation of the ball's equation (2.3): Newton--Euler about the contact point,
with every acceleration obtained by SymPy differentiation of positions (not typed in).

Positions: r_i(t) = r_GC(t) + Lambda(t) zeta_i(theta_i(t)), the static body at zeta_0.
Kinematics substituted after differentiating: Lambda' = Lambda hat(Omega) (body angular
velocity) and rolling without slipping, r_GC' = omega x (r e3) with omega = Lambda Omega.
Balance of angular momentum about the (instantaneously fixed) contact point P:

    sum_i (r_i - P) x m_i (a_i + g e3) + d/dt(Lambda I Omega) - (r e3) x F_e = 0,

linear in Omega'; it is solved numerically.  Used by the tests and the dynamics chapter to
check :func:`rollingrobots.ball.dynamics.omega_dot`.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from rollingrobots import symbolic
from rollingrobots.ball.parameters import BallParameters

__all__ = ["newton_euler_system", "omega_dot_newton_euler"]

t = sp.Symbol("t", real=True)


@lru_cache(maxsize=8)
def _system(p_json: str):
    p = BallParameters.from_dict(__import__("json").loads(p_json))
    n = p.n
    L = sp.Matrix(3, 3, lambda i, j: sp.Function(f"L{i}{j}")(t))
    W = sp.Matrix([sp.Function(f"W{k}")(t) for k in range(3)])
    th = [sp.Function(f"th{i}")(t) for i in range(n)]
    z = sp.Matrix([sp.Function("z1")(t), sp.Function("z2")(t), 0])
    r, g = sp.nsimplify(p.r), sp.nsimplify(p.g)
    e3 = sp.Matrix([0, 0, 1])
    # numeric symbols the state is substituted into
    Ls = sp.Matrix(3, 3, sp.symbols("Ls0:9"))
    Ws = sp.Matrix(sp.symbols("Ws0:3"))
    Wds = sp.Matrix(sp.symbols("Wds0:3"))
    ths, thds, thdds = (sp.symbols(f"{nm}0:{max(n, 1)}")[:n] for nm in ("ths", "thds", "thdds"))
    Fe = sp.Matrix(sp.symbols("Fe0:3"))

    def kin(expr):
        """Replace derivatives using Lambda' = Lambda hat(W), rolling for z', then the state symbols."""
        omega = L * W
        zdot = (omega.cross(r * e3))
        rules2 = {}
        # second derivatives first
        Ld = L * symbolic.hat(W)
        Ldd = Ld * symbolic.hat(W) + L * symbolic.hat(W.diff(t))
        zdd = zdot.diff(t)
        for i in range(3):
            for j in range(3):
                rules2[L[i, j].diff(t, 2)] = Ldd[i, j]
        for k in range(2):
            rules2[z[k].diff(t, 2)] = zdd[k]
        # xreplace: each rule's left side is a subtree of expr exactly as written (Derivative and
        # function objects), so a structural replacement does what subs did, without subs'
        # matching (most of this derivation's time); second derivatives before first ones
        expr = expr.xreplace(rules2)
        rules1 = {L[i, j].diff(t): Ld[i, j] for i in range(3) for j in range(3)}
        rules1.update({z[k].diff(t): zdot[k] for k in range(2)})
        expr = expr.xreplace(rules1)
        # now only W', W, th'', th', th, L remain (W' may appear from Ldd and zdd)
        expr = expr.xreplace({th[i].diff(t, 2): thdds[i] for i in range(n)})
        expr = expr.xreplace({th[i].diff(t): thds[i] for i in range(n)})
        expr = expr.xreplace({W[k].diff(t): Wds[k] for k in range(3)})
        expr = expr.xreplace({th[i]: ths[i] for i in range(n)})
        expr = expr.xreplace({W[k]: Ws[k] for k in range(3)})
        expr = expr.xreplace({L[i, j]: Ls[i, j] for i in range(3) for j in range(3)})
        if expr.has(sp.Derivative) or any(expr.has(f) for f in (*th, *W, *L, z[0], z[1])):
            raise RuntimeError("a derivative or a function of t is left after the kinematic "
                               "substitutions (a rule's left side did not occur as written)")
        return expr

    zetas = [sp.Matrix([sp.nsimplify(x) for x in p.zeta0])] + [rail.sympy(th[i]) for i, rail in enumerate(p.rails)]
    masses = [sp.nsimplify(p.m0)] + [sp.nsimplify(m) for m in p.masses]
    P = z - r * e3                                             # contact point
    total = sp.zeros(3, 1)
    for m, zeta in zip(masses, zetas):
        ri = z + L * zeta
        ai = ri.diff(t, 2)
        total += (ri - P).cross(m * (ai + g * e3))
    I = sp.diag(*[sp.nsimplify(x) for x in p.d])
    total += (L * I * W).diff(t)
    total -= (r * e3).cross(Fe)
    eq = kin(total)
    A = eq.jacobian(list(Wds))
    b = eq.subs({w: 0 for w in Wds})
    args = list(Ls) + list(Ws) + list(ths) + list(thds) + list(thdds) + list(Fe)
    return sp.lambdify(args, A, "numpy"), sp.lambdify(args, b, "numpy")


def newton_euler_system(p: BallParameters):
    """(A, b) as functions of the state: A Omega' + b = 0 (spatial components)."""
    return _system(p.to_json())


def omega_dot_newton_euler(p: BallParameters, Lambda, Omega, theta, theta_dot, theta_ddot, Fe_spatial=(0, 0, 0)):
    """Omega' at one state from the Newton--Euler balance (numbers in, numbers out)."""
    A_f, b_f = newton_euler_system(p)
    args = [*np.asarray(Lambda, float).ravel(), *Omega, *theta, *theta_dot, *theta_ddot, *Fe_spatial]
    A = np.asarray(A_f(*args), float)
    b = np.asarray(b_f(*args), float).ravel()
    return np.linalg.solve(A, -b)
