"""The yoke-pendulum robot as a control system for a direct transcription: SymPy -> CasADi.

The equations of motion are the book's verified (110) of Fiori (the augmented matrix
``equations_110`` of :func:`rollingrobots.yoke.euler_poincare.codegen_functions`, the same SymPy
expressions as the NumPy module :mod:`rollingrobots.generated.yoke_euler_poincare`). The shell's
attitude, which (110) needs only through gamma = R_S^T e_z, is carried by a unit quaternion
q = (q_0, q_1, q_2, q_3) (scalar first) so that the transcription has no orthogonality
constraints:

    R_S(q) = (rotation matrix of q / |q|)              (homogeneous of degree 0 in q),
    q' = (1/2) q * (0, omega_S)                        (R_S' = R_S [[omega_S]], body velocity),
    (x', y') = r (w_2, -w_1),  w = R_S omega_S         (rolling, as rollingrobots.yoke.simulate).

All of these are SymPy expressions rendered by :func:`rollingrobots.codegen.render_casadi_module`
into :mod:`rollingrobots.generated.yoke_casadi` (``python -m rollingrobots.generate``); nothing of
the model is transcribed by hand into CasADi.

>>> residual = attitude_rate_residual()       # d/dt R(q) - R(q) [[w]] along q' (unit q)
>>> residual
Matrix([
[0, 0, 0],
[0, 0, 0],
[0, 0, 0]])
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from rollingrobots.symbolic import hat

__all__ = ["quaternion_symbols", "attitude", "quaternion_rate", "attitude_rate_residual", "casadi_functions"]


def quaternion_symbols():
    return sp.Matrix(sp.symbols("q0:4", real=True))


def attitude(q) -> sp.Matrix:
    """R(q) for q / |q| (the usual formula divided by |q|^2, so any nonzero q gives a rotation)."""
    a, b, c, d = q
    n2 = a**2 + b**2 + c**2 + d**2
    return sp.Matrix([[a**2 + b**2 - c**2 - d**2, 2 * (b * c - a * d), 2 * (b * d + a * c)],
                      [2 * (b * c + a * d), a**2 - b**2 + c**2 - d**2, 2 * (c * d - a * b)],
                      [2 * (b * d - a * c), 2 * (c * d + a * b), a**2 - b**2 - c**2 + d**2]]) / n2


def quaternion_rate(q, w) -> sp.Matrix:
    """q' = (1/2) q * (0, w): the quaternion of R' = R [[w]] (w the body angular velocity)."""
    a, b, c, d = q
    w1, w2, w3 = w
    return sp.Matrix([-b * w1 - c * w2 - d * w3, a * w1 + c * w3 - d * w2,
                      a * w2 + d * w1 - b * w3, a * w3 + b * w2 - c * w1]) / 2


def attitude_rate_residual() -> sp.Matrix:
    """(dR/dq) q' - R [[w]] on the unit sphere |q| = 1 (zero: the quaternion rate is the body rate).

    Each entry is a fraction whose denominator is a power of |q|^2; on the sphere it vanishes
    exactly when its numerator is divisible by the (irreducible) |q|^2 - 1, so the numerators are
    reduced modulo |q|^2 - 1 in q0 (a third of the time of ``simplify`` after putting
    q0 = sqrt(1 - q1^2 - q2^2 - q3^2), which gave the same zero matrix).

    >>> attitude_rate_residual().is_zero_matrix
    True
    """
    q, w = quaternion_symbols(), sp.Matrix(sp.symbols("w1:4", real=True))
    R = attitude(q)
    qd = quaternion_rate(q, w)
    Rdot = sp.Matrix(3, 3, lambda i, j: sum(sp.diff(R[i, j], q[k]) * qd[k] for k in range(4)))
    sphere = sp.Poly(sum(x**2 for x in q) - 1, q[0])

    def on_sphere(e):
        numerator, _ = sp.fraction(sp.cancel(e))
        return sp.Poly(numerator, q[0]).rem(sphere).as_expr().expand()
    return sp.ImmutableMatrix((Rdot - R * hat(w)).applyfunc(on_sphere))


@lru_cache(maxsize=None)
def casadi_functions():
    """What :mod:`rollingrobots.generated.yoke_casadi` contains."""
    from rollingrobots.codegen import Argument, Function
    from rollingrobots.yoke import euler_poincare as EP

    _, ep_functions = EP.codegen_functions()
    by_name = {f.name: f for f in ep_functions}
    src = "rollingrobots.yoke.ocp_model"
    q = quaternion_symbols()
    w = sp.Matrix(sp.symbols("w1:4", real=True))
    r = sp.Symbol("r", positive=True)
    tY, tP = sp.symbols("theta_Y theta_P", real=True)
    R = attitude(q)
    spatial = R * w
    RY = sp.Matrix([[1, 0, 0], [0, sp.cos(tY), -sp.sin(tY)], [0, sp.sin(tY), sp.cos(tY)]])
    RP = sp.Matrix([[sp.cos(tP), 0, sp.sin(tP)], [0, 1, 0], [-sp.sin(tP), 0, sp.cos(tP)]])
    qa = Argument("quaternion", list(q), "the shell's attitude, scalar first (any nonzero norm)")
    wa = Argument("omega", list(w), "omega_S, the shell's body angular velocity")
    fns = [
        by_name["equations_110"],
        by_name["energy"],
        Function("shell_kinematics", [qa, wa, Argument("r", r, "shell radius")],
                 sp.Matrix([*quaternion_rate(q, w), r * spatial[1], -r * spatial[0]]),
                 "(q', x', y'): the quaternion rate of R_S' = R_S [[omega_S]] and the rolling constraint "
                 "(x', y') = r (w_2, -w_1), w = R_S omega_S.", src),
        Function("gravity_direction", [qa], R.T * sp.Matrix([0, 0, 1]), "gamma = R_S^T e_z (39).", src),
        Function("attitude", [qa], R, "R_S(q) for the unit quaternion q / |q|.", src),
        Function("pendulum_axis", [qa, Argument("angles", [tY, tP], "theta_Y, theta_P")],
                 R * RY * RP * sp.Matrix([0, 0, 1]),
                 "R_S R_Y R_P e_z: the pendulum hangs (its centre of mass below the centre) when this is e_z.",
                 src),
    ]
    return ("Fiori's (110) and the shell's reconstruction as CasADi expressions, for the direct "
            "transcription of the optimal maneuver (rollingrobots.yoke.optimal)."), fns
