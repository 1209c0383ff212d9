"""SymPy derivation of the Sphero kinematic model, Ohsawa Sections 2--3.

Each function returns SymPy objects and names the printed equation it
re-derives; nothing here is numeric.  The steps, in the paper's order:

1. :func:`wheel_contact_points` -- y_w^(1), y_w^(2) (Sec. 2.3);
2. :func:`wheel_constraint_system` -- the six scalar no-slip equations
   written as ``Y omega = b`` (Sec. 2.3);
3. :func:`solve_wheel_constraints` -- the least-squares solution
   ``omega = (Y^T Y)^{-1} Y^T b`` and its residual, which vanishes
   identically: the overdetermined system is consistent, giving (4)--(5);
4. :func:`spin_constraint_solution` -- with I_s omega_3 + J psi' = 0,
   (6), (7) and the constant c;
5. :func:`kinematic_system` -- substituting the holonomic constraint (8),
   the kinematic control system (9b) and the ground no-slip condition (3);
6. :func:`connection_forms` -- the local connection forms (13)--(14) read off
   from (15).

:func:`codegen_functions` lists what is turned into
:mod:`rollingrobots.generated.sphero_kinematics`.

>>> d = solve_wheel_constraints()
>>> d["residual"]
Matrix([
[0],
[0],
[0],
[0],
[0],
[0]])
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from rollingrobots import symbolic
from rollingrobots.codegen import Argument, Function

__all__ = [
    "SYMBOLS",
    "wheel_contact_points",
    "wheel_constraint_system",
    "solve_wheel_constraints",
    "spin_constraint_solution",
    "kinematic_system",
    "connection_forms",
    "codegen_functions",
]

# Physical parameters (positive), wheel and unit angles, their rates.
r, rho, h, w, I_s, J = sp.symbols("r rho h w I_s J", positive=True)
phi1, phi2, psi = sp.symbols("phi1 phi2 psi", real=True)
dphi1, dphi2, dpsi = sp.symbols("dphi1 dphi2 dpsi", real=True)
omega = sp.Matrix(sp.symbols("omega1:4", real=True))

SYMBOLS = dict(r=r, rho=rho, h=h, w=w, I_s=I_s, J=J, phi1=phi1, phi2=phi2, psi=psi,
               dphi1=dphi1, dphi2=dphi2, dpsi=dpsi, omega=omega)

#: How the chapter typesets the symbols (rates as dots, phi as varphi).
LATEX_NAMES = {phi1: r"\varphi_1", phi2: r"\varphi_2", psi: r"\psi", dphi1: r"\dot\varphi_1",
               dphi2: r"\dot\varphi_2", dpsi: r"\dot\psi", omega[0]: r"\omega_1", omega[1]: r"\omega_2",
               omega[2]: r"\omega_3"}

#: The order of the ``params`` argument of every generated Sphero function.
PARAMETER_ORDER = (r, rho, h, w, I_s, J)

e3 = sp.Matrix([0, 0, 1])


def wheel_contact_points(psi_=psi):
    """y_w^(1)(psi), y_w^(2)(psi): wheel--sphere contact points, body frame of the unit (Sec. 2.3)."""
    y1 = sp.Matrix([w * sp.cos(psi_), w * sp.sin(psi_), -h])
    y2 = sp.Matrix([-w * sp.cos(psi_), -w * sp.sin(psi_), -h])
    return y1, y2


def e_psi(psi_=psi):
    """e_psi = (-sin psi, cos psi, 0): the wheels' rolling direction (Sec. 2.3)."""
    return sp.Matrix([-sp.sin(psi_), sp.cos(psi_), 0])


@lru_cache(maxsize=None)
def wheel_constraint_system():
    """``Y`` (6x3) and ``b`` (6) of the wheel no-slip constraints ``Y omega = b`` (Sec. 2.3).

    Built from the velocities, not typed from the paper: the sphere's material
    point at y_w^(i) moves with ``omega x y_w^(i)`` relative to the centre, the
    wheel rim with ``(w psi' - rho phi_1') e_psi`` resp. ``-(w psi' + rho phi_2') e_psi``.
    """
    y1, y2 = wheel_contact_points()
    ep = e_psi()
    v_wheel1 = (w * dpsi - rho * dphi1) * ep
    v_wheel2 = -(w * dpsi + rho * dphi2) * ep
    # omega x y = -y x omega = -hat(y) omega, hence Y = -[hat(y1); hat(y2)]
    Y = -sp.Matrix.vstack(symbolic.hat(y1), symbolic.hat(y2))
    b = sp.Matrix.vstack(v_wheel1, v_wheel2)
    # sanity: Y omega really is the stacked omega x y_i
    assert symbolic.is_zero(Y * omega - sp.Matrix.vstack(omega.cross(y1), omega.cross(y2)))
    return Y, b


@lru_cache(maxsize=None)
def solve_wheel_constraints():
    """Least squares ``omega = (Y^T Y)^{-1} Y^T b`` as in the paper, plus its residual.

    Returns a dict with ``Y``, ``b``, ``YtY``, ``det_YtY``, ``omega`` (3-vector
    in psi, rates and parameters) and ``residual = Y omega - b``, which is
    identically zero: the six equations are consistent, so the least-squares
    solution is the exact solution -- this gives Ohsawa (4) and (5).
    """
    Y, b = wheel_constraint_system()
    # The targeted rewrites below give exactly what sp.simplify gave at each step (the same
    # expressions, checked in tests/test_ohsawa_kinematics.py) in a third of its time:
    # cos^2 + sin^2 is all there is to simplify in Y^T Y and its determinant.
    YtY = (Y.T * Y).applyfunc(sp.trigsimp)
    det = sp.factor(sp.trigsimp(YtY.det()))
    # YtY is 3x3 and small: an exact inverse is cheap and exact here.
    om = (YtY.inv() * (Y.T * b)).applyfunc(lambda e: sp.trigsimp(sp.factor(e)))
    residual = (Y * om - b).applyfunc(sp.expand)
    return {"Y": Y, "b": b, "YtY": YtY, "det_YtY": det, "omega": om, "residual": residual}


@lru_cache(maxsize=None)
def spin_constraint_solution():
    """Solve I_s omega_3 + J psi' = 0 together with (5): Ohsawa (6), (7) and c.

    Returns ``omega3`` (6), ``dpsi`` (7), ``c`` and the holonomic constraint (8)
    ``psi = c (phi1 - phi2)`` (with psi(0) = phi(0) = 0).
    """
    om = solve_wheel_constraints()["omega"]
    w3 = sp.Symbol("w3")
    sol = sp.solve([sp.Eq(w3, om[2]), sp.Eq(I_s * w3 + J * dpsi, 0)], [w3, dpsi], dict=True)
    if len(sol) != 1:
        raise RuntimeError(f"expected one solution of the spin constraint, got {sol}")
    omega3 = sp.factor(sol[0][w3])
    dpsi_sol = sp.factor(sol[0][dpsi])
    c = sp.factor(sp.simplify(dpsi_sol / (dphi1 - dphi2)))
    if c.has(dphi1) or c.has(dphi2):
        raise RuntimeError("psi' is not proportional to phi1' - phi2': (7) would fail")
    return {"omega3": omega3, "dpsi": dpsi_sol, "c": c, "psi": c * (phi1 - phi2)}


@lru_cache(maxsize=None)
def kinematic_system():
    """The kinematic control system (9) with psi eliminated by (8).

    ``omega`` is (9b) (spatial angular velocity, R' = hat(omega) R), ``xdot`` the
    centre velocity from the ground no-slip condition (3), derived here from
    ``[xdot; 0] - r hat(omega) e3 = 0``.
    """
    om = solve_wheel_constraints()["omega"]
    spin = spin_constraint_solution()
    sub = {dpsi: spin["dpsi"]}
    om = sp.Matrix([om[0], om[1], spin["omega3"]]).subs(sub)
    om = om.subs(psi, spin["psi"])
    om = sp.simplify(om)
    # Ground no-slip (Sec. 2.3): contact-point velocity [xdot; 0] + omega x (-r e3) = 0.
    xd1, xd2 = sp.symbols("xd1 xd2")
    vc = sp.Matrix([xd1, xd2, 0]) + om.cross(-r * e3)
    sol = sp.solve([vc[0], vc[1]], [xd1, xd2], dict=True)[0]
    xdot = sp.simplify(sp.Matrix([sol[xd1], sol[xd2]]))
    if not symbolic.is_zero(vc[2]):
        raise RuntimeError("the ground contact velocity has a vertical part: (3) would fail")
    return {"omega": om, "xdot": xdot, "c": spin["c"], "psi": spin["psi"]}


@lru_cache(maxsize=None)
def connection_forms():
    """Local connection forms (13)--(14): ``A_so3`` (3x2, columns A_1, A_2) and ``A_R2`` (2x2).

    Read off from (15), ``omega = -A_i phi_i'`` and ``xdot = -A_i^{R^2} phi_i'``,
    i.e. minus the coefficients of the rates.
    """
    ks = kinematic_system()
    A_so3 = -ks["omega"].jacobian([dphi1, dphi2])
    A_R2 = -ks["xdot"].jacobian([dphi1, dphi2])
    # the system is linear in the rates: nothing of them is left in A
    for A in (A_so3, A_R2):
        if A.has(dphi1) or A.has(dphi2):
            raise RuntimeError("connection form depends on the rates: (9) is not linear in phi'")
    # already in simplest form: sp.simplify returned them unchanged (tests/test_ohsawa_kinematics.py)
    return {"A_so3": A_so3, "A_R2": A_R2}


def codegen_functions() -> tuple[str, list[Function]]:
    """What :mod:`rollingrobots.generated.sphero_kinematics` contains."""
    ks = kinematic_system()
    cf = connection_forms()
    spin = spin_constraint_solution()
    phi_arg = Argument("phi", [phi1, phi2], "wheel angles")
    dphi_arg = Argument("dphi", [dphi1, dphi2], "wheel rates (the controls u of (9c))")
    par = Argument("params", list(PARAMETER_ORDER), "sphere radius, wheel radius, depth of the wheel plane, "
                   "half track width, moment of inertia of the shell, of the unit")
    src = "rollingrobots.sphero.derivation"
    fns = [
        Function("angular_velocity", [phi_arg, dphi_arg, par], ks["omega"],
                 "Spatial angular velocity omega of the sphere, Ohsawa (9b); R' = hat(omega) R (9a).",
                 f"{src}.kinematic_system"),
        Function("center_velocity", [phi_arg, dphi_arg, par], ks["xdot"],
                 "Velocity of the sphere's centre, Ohsawa (9b) second line (from the no-slip condition (3)).",
                 f"{src}.kinematic_system"),
        Function("unit_heading", [phi_arg, par], spin["psi"],
                 "Heading psi of the two-wheeled unit, the holonomic constraint (8).",
                 f"{src}.spin_constraint_solution"),
        Function("connection_so3", [phi_arg, par], cf["A_so3"],
                 "so(3) part of the local connection form, Ohsawa (13): column i is the vector A_i^so(3).",
                 f"{src}.connection_forms"),
        Function("connection_r2", [phi_arg, par], cf["A_R2"],
                 "R^2 part of the local connection form, Ohsawa (14): column i is A_i^{R^2}.",
                 f"{src}.connection_forms"),
        Function("coupling_constant", [par], spin["c"],
                 "The constant c = rho I_s / (2 w (I_s + J)) of Ohsawa (7).",
                 f"{src}.spin_constraint_solution"),
    ]
    doc = ("Sphero kinematic model, Ohsawa Sections 2-3: the kinematic control system (9), the holonomic\n"
           "constraint (8), the constant c, the connection forms (13)-(14).")
    return doc, fns
