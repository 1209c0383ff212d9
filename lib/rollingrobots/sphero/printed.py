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
