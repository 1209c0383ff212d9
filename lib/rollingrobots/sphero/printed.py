"""Ohsawa's printed formulas, Sections 2--3, transcribed as they stand in the paper.

Nothing here is derived: these are the paper's claims, typed in from
``001_d2b232ec5325cebf.txt`` (extraction noise such as stray hats removed, the
mathematics left alone), so that the chapter and the tests can compare them with
:mod:`rollingrobots.sphero.derivation`.  Each function names its equation.
"""

from __future__ import annotations

import sympy as sp

from rollingrobots.sphero.derivation import I_s, J, dphi1, dphi2, dpsi, h, phi1, phi2, psi, r, rho, w

__all__ = ["c", "eq4", "eq5", "eq6", "eq7", "eq8", "eq9b_omega", "eq9b_xdot", "eq13", "eq14"]



def c():
    """c := rho I_s / (2 w (I_s + J)), below (7)."""
    return rho * I_s / (2 * w * (I_s + J))


def eq4():
    """(4): (omega_1, omega_2) = -(rho / 2h)(phi1' + phi2') (cos psi, sin psi)."""
    return -rho / (2 * h) * (dphi1 + dphi2) * sp.Matrix([sp.cos(psi), sp.sin(psi)])


def eq5():
    """(5): omega_3 = psi' - (rho / 2w)(phi1' - phi2')."""
    return dpsi - rho / (2 * w) * (dphi1 - dphi2)


def eq6():
    """(6): omega_3 = -(c J / I_s)(phi1' - phi2')."""
    return -c() * J / I_s * (dphi1 - dphi2)


def eq7():
    """(7): psi' = c (phi1' - phi2')."""
    return c() * (dphi1 - dphi2)


def eq8():
    """(8): psi = c (phi1 - phi2)."""
    return c() * (phi1 - phi2)


def eq9b_omega():
    """(9b), first line: omega as the combination of phi1' and phi2'."""
    a = rho / (2 * h)
    s = c() * (phi1 - phi2)
    k = c() * J / I_s
    col1 = sp.Matrix([-a * sp.cos(s), -a * sp.sin(s), -k])
    col2 = sp.Matrix([-a * sp.cos(s), -a * sp.sin(s), k])
    return col1 * dphi1 + col2 * dphi2


def eq9b_xdot():
    """(9b), second line: x' = (r rho / 2h)(phi1' + phi2') (-sin(c(phi1-phi2)), cos(c(phi1-phi2)))."""
    s = c() * (phi1 - phi2)
    return r * rho / (2 * h) * (dphi1 + dphi2) * sp.Matrix([-sp.sin(s), sp.cos(s)])


def eq13():
    """(13): A_1^so(3), A_2^so(3) as vectors (the columns of a 3x2 matrix)."""
    a = rho / (2 * h)
    s = c() * (phi1 - phi2)
    k = c() * J / I_s
    return sp.Matrix([[a * sp.cos(s), a * sp.cos(s)], [a * sp.sin(s), a * sp.sin(s)], [k, -k]])


def eq14():
    """(14): A_i^{R^2} = (r rho / 2h)(sin(c(phi1-phi2)), -cos(c(phi1-phi2))) for i = 1, 2."""
    s = c() * (phi1 - phi2)
    col = r * rho / (2 * h) * sp.Matrix([sp.sin(s), -sp.cos(s)])
    return sp.Matrix.hstack(col, col)


# --- Section 4-5 -------------------------------------------------------------------

alpha, beta = sp.symbols("alpha beta", real=True)


def eq16():
    """(16): B^so(3) = rho^2 / (2 h w) (-sin(c(phi1-phi2)), cos(c(phi1-phi2)), 0)."""
    s = c() * (phi1 - phi2)
    return rho**2 / (2 * h * w) * sp.Matrix([-sp.sin(s), sp.cos(s), 0])


def eq17():
    """(17): B^{R^2} = (c r rho / h) (cos(c(phi1-phi2)), sin(c(phi1-phi2)))."""
    s = c() * (phi1 - phi2)
    return c() * r * rho / h * sp.Matrix([sp.cos(s), sp.sin(s)])


def example51_closed_form():
    """Example 5.1 as printed: (r rho / (c h)) (cos ca + cos cb - cos c(a-b) - 1, sin ca - sin cb - sin c(a-b) - 1)."""
    k = c()
    return r * rho / (k * h) * sp.Matrix([
        sp.cos(k * alpha) + sp.cos(k * beta) - sp.cos(k * (alpha - beta)) - 1,
        sp.sin(k * alpha) - sp.sin(k * beta) - sp.sin(k * (alpha - beta)) - 1,
    ])


#: Example 5.1's printed value of x(T) - x(0) for the caption's parameters, alpha = 7 pi, beta = 6 pi.
EXAMPLE51_PRINTED_VALUE = (-0.37, -0.01)


def fig6_holonomy_factors():
    """Sec. 5.2: the four exponents (3-vectors v with R <- exp(hat(v)) R) along the loop (21), in order."""
    a = rho / (2 * h)
    k = c() * J / I_s
    return [
        -alpha * a * sp.Matrix([1, 0, 0]),
        -beta * k * sp.Matrix([0, 0, 1]),
        alpha * a * sp.Matrix([sp.cos(c() * beta), sp.sin(c() * beta), 0]),
        beta * k * sp.Matrix([0, 0, 1]),
    ]


# --- Section 6 ----------------------------------------------------------------------

from rollingrobots.sphero.optimal import gamma1, gamma2, p1, p2  # noqa: E402


def u_star():
    """u_i* = gamma_i - (r rho / 2h)(p1 sin(c(phi1-phi2)) - p2 cos(c(phi1-phi2))), Sec. 6.2."""
    s = c() * (phi1 - phi2)
    k = r * rho / (2 * h) * (p1 * sp.sin(s) - p2 * sp.cos(s))
    return sp.Matrix([gamma1 - k, gamma2 - k])


def eq23():
    """(23): H = 1/2 (u1*^2 + u2*^2)."""
    u = u_star()
    return (u[0] ** 2 + u[1] ** 2) / 2


def eq24():
    """(24), the explicit form: (x', phi', p', gamma') in the order (phi1, phi2, x1, x2, gamma1, gamma2, p1, p2)."""
    s = c() * (phi1 - phi2)
    u = u_star()
    k = r * rho / (2 * h)
    xdot = -k * (u[0] + u[1]) * sp.Matrix([-sp.sin(s), sp.cos(s)])
    gdot = c() * k * (p1 * sp.cos(s) + p2 * sp.sin(s)) * (u[0] + u[1]) * sp.Matrix([1, -1])
    return sp.Matrix([u[0], u[1], xdot[0], xdot[1], gdot[0], gdot[1], 0, 0])
