"""Inertia tensors of the shell, yoke and pendulum from their mass distributions (Fiori Sec. 2.2-2.3).

Everything is integrated from the definitions: the standard tensor (8)
J = int (|q|^2 I - q q^T) dm and the non-standard tensor (11) J^ = int q q^T dm, for a thin
spherical shell (surface density), thin rods (line density) and the yoke's rectangular frame of
four rods; the identities (12), (13) and Huygens-Steiner (17) are then checked, not assumed.

>>> J = shell()["J"]
>>> m_S, r = sp.Symbol("m_S", positive=True), sp.Symbol("r", positive=True)
>>> J == sp.Rational(2, 3) * m_S * r**2 * sp.eye(3)
True
"""

from __future__ import annotations

import sympy as sp

from rollingrobots.symbolic import hat

__all__ = ["shell", "rod", "yoke_frame", "pendulum", "standard_from_nonstandard", "nonstandard_from_standard",
           "hat", "model_constants"]

s_, u_, v_ = sp.symbols("s u v", real=True)


def _tensors(q: sp.Matrix, dm, limits):
    """Mass, first moment, J^ and J by integrating q (a parametrized point) with density dm."""
    def integ(e):
        out = e * dm
        for lim in limits:
            out = sp.integrate(out, lim)
        return sp.simplify(out)
    m = integ(sp.Integer(1))
    first = sp.Matrix([integ(qi) for qi in q])
    Jhat = sp.Matrix(3, 3, lambda i, j: integ(q[i] * q[j]))
    J = sp.Matrix(3, 3, lambda i, j: integ((q.dot(q)) * (1 if i == j else 0) - q[i] * q[j]))
    return {"m": m, "first_moment": first, "Jhat": Jhat, "J": J}


def shell():
    """Thin spherical shell of mass m_S, radius r, centred at the origin (surface integral)."""
    m, r = sp.symbols("m_S r", positive=True)
    th, ph = sp.symbols("vartheta varphi", real=True)
    q = r * sp.Matrix([sp.sin(th) * sp.cos(ph), sp.sin(th) * sp.sin(ph), sp.cos(th)])
    dm = m / (4 * sp.pi) * sp.sin(th)
    return _tensors(q, dm, [(ph, 0, 2 * sp.pi), (th, 0, sp.pi)])


def rod(m, length, center, direction):
    """Thin rod of mass m and the given length, centred at ``center``, along the unit ``direction``."""
    c, a = sp.Matrix(center), sp.Matrix(direction)
    q = c + s_ * a
    return _tensors(q, m / length, [(s_, -length / 2, length / 2)])


def yoke_frame():
    """The yoke: a rectangular frame in the x-y plane, two rods of length b (mass m_b) along y at
    x = +-h/2 and two of length h (mass m_h) along x at y = +-b/2 -- the arrangement that gives the
    printed j_xx = (m_b/6 + m_h/2) b^2 and j_yy = (m_b/2 + m_h/6) h^2."""
    mb, mh, b, h = sp.symbols("m_b m_h b h", positive=True)
    parts = [rod(mb, b, [sx * h / 2, 0, 0], [0, 1, 0]) for sx in (1, -1)] + \
            [rod(mh, h, [0, sy * b / 2, 0], [1, 0, 0]) for sy in (1, -1)]
    total = {k: sum((p[k] for p in parts[1:]), parts[0][k]) for k in parts[0]}
    total["parts"] = parts
    return total


def pendulum():
    """Slender rod of mass m_P and length l hanging from the origin along -z (tensors about the pivot)."""
    m, l = sp.symbols("m_P l", positive=True)
    return rod(m, l, [0, 0, -l / 2], [0, 0, 1])


def standard_from_nonstandard(Jhat):
    """(12): J = tr(J^) I - J^."""
    return sp.trace(Jhat) * sp.eye(3) - Jhat


def nonstandard_from_standard(J):
    """(13): J^ = tr(J)/2 I - J."""
    return sp.trace(J) / 2 * sp.eye(3) - J


def model_constants(par):
    """J^_S, J^_Y, J^_P, c_P and m_R in the symbols ``par = (m_S, r, m_b, b, m_h, h, m_P, l, g)``, in the
    closed forms the derivations use (the values the integrations above give: ``fiori-inertia`` checks
    J^_Y = diag(j_yy, j_xx, 0), J^_P = diag(0, 0, m_P l^2/3), c_P = -l/2 e_z and J^_S = m_S r^2/3 I)."""
    mS, r, mb, b, mh, h, mP, l, _g = par
    JS = mS * r**2 / 3 * sp.eye(3)
    JY = sp.diag((mb / 2 + mh / 6) * h**2, (mb / 6 + mh / 2) * b**2, 0)
    JP = sp.diag(0, 0, mP * l**2 / 3)
    cP = sp.Matrix([0, 0, -l / 2])
    mR = mS + 2 * (mb + mh) + mP
    return JS, JY, JP, cP, mR
