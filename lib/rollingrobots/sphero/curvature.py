"""SymPy: curvature of the Sphero connection and the Lie brackets of its horizontal lifts (Ohsawa Sec. 4).

* :func:`local_curvature` -- B^so(3) and B^{R^2} by the Cartan structure equation
  (:func:`rollingrobots.symbolic.cartan_curvature`, plus sign for the right action),
  to compare with the printed (16)--(17);
* :func:`span_in_g` -- the rank, in g = so(3) + R^2 itself, of the vectors A_1, A_2, B
  that the printed proof of Theorem 4.1 uses;
* :func:`horizontal_brackets` -- iterated Lie brackets of the horizontal lifts
  X_i = d/dphi_i - (A_i)_R on Q = T^2 x SO(3) x R^2, in the form (shape part, g part)
  ((A_i)_R the right-invariant field hat(A_i) R of (15), not the generator (A_i)_Q = R hat(A_i) of the
  right action (10), which is left-invariant)
  (the g part acting as a right-invariant field), for the Lie algebra rank condition.

A field a^k d/dphi_k + (W(phi))_R, with (W)_R(R, x) = (hat(W_so3) R, W_R2), has bracket

    [(a, W), (b, U)] = (a.grad b - b.grad a,  a.grad U - b.grad W - [W, U]_so3),

the minus sign because right-invariant fields on SO(3) satisfy [xi_R, eta_R] = -[xi, eta]_R.
With a = e_1, b = e_2 and W = -A_i this gives [X_1, X_2] = -B, i.e. B = -A([hor X, hor Y]).

>>> B_so3, B_R2 = local_curvature()
>>> sorted(str(s) for s in B_R2.free_symbols)
['I_s', 'J', 'h', 'phi1', 'phi2', 'r', 'rho', 'w']
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from rollingrobots import symbolic
from rollingrobots.sphero import derivation as d

__all__ = ["local_curvature", "span_in_g", "horizontal_lift", "lie_bracket", "horizontal_brackets",
           "bracket_words"]

PHI = (d.phi1, d.phi2)


@lru_cache(maxsize=None)
def local_curvature():
    """(B^so(3) as a 3-vector, B^{R^2} as a 2-vector), Ohsawa (16)--(17), by the structure equation."""
    cf = d.connection_forms()
    A, AR = cf["A_so3"], cf["A_R2"]
    B_so3 = symbolic.cartan_curvature(A[:, 0], A[:, 1], d.phi1, d.phi2, symbolic.so3_structure_constants())
    B_R2 = symbolic.cartan_curvature(AR[:, 0], AR[:, 1], d.phi1, d.phi2)  # abelian
    # pulling out the common factors is all sp.simplify did here: the same expressions
    # (tests/test_ohsawa_geometry.py), in a hundredth of the time
    return B_so3.applyfunc(sp.factor_terms), B_R2.applyfunc(sp.factor_terms)


def span_in_g():
    """The 5x3 matrix [A_1 A_2 B] in g = so(3) + R^2 and its rank (the printed proof needs 5)."""
    cf = d.connection_forms()
    B_so3, B_R2 = local_curvature()
    M = sp.Matrix.hstack(sp.Matrix.vstack(cf["A_so3"], cf["A_R2"]), sp.Matrix.vstack(B_so3, B_R2))
    return M, _generic_rank(M)


def _generic_rank(M) -> int:
    """The rank of M over the functions of (phi, parameters), as ``M.rank(simplify=True)`` gives it.

    The rank at one point is a lower bound of the generic rank, and min(M.shape) an upper one:
    where M at phi = 0 and rational parameters (exact rationals, no simplification needed) already
    has full column or row rank, that is the answer; otherwise SymPy's simplifying rank decides.
    """
    point = {s: 0 for s in PHI}
    point.update({s: sp.Rational(k + 3, k + 2) for k, s in enumerate(d.PARAMETER_ORDER)})
    at = M.subs(point)
    full = min(M.shape)
    if all(e.is_Rational for e in at) and at.rank() == full:
        return full
    return M.rank(simplify=True)


def horizontal_lift(i: int):
    """X_i = d/dphi_i - (A_i)_R as (shape part (2), g part (5: so(3) then R^2))."""
    cf = d.connection_forms()
    a = sp.Matrix([1 if k == i else 0 for k in range(2)])
    return a, -sp.Matrix.vstack(cf["A_so3"][:, i], cf["A_R2"][:, i])


def lie_bracket(X, Y):
    """Bracket of two fields (a, W), (b, U) of the form above (see the module docstring)."""
    a, W = X
    b, U = Y
    shape = sp.Matrix([sum(a[k] * b[j].diff(PHI[k]) - b[k] * a[j].diff(PHI[k]) for k in range(2)) for j in range(2)])
    dU = sum((a[k] * U.diff(PHI[k]) for k in range(2)), sp.zeros(5, 1))
    dW = sum((b[k] * W.diff(PHI[k]) for k in range(2)), sp.zeros(5, 1))
    cross = W[:3, :].cross(U[:3, :])
    return shape, dU - dW - sp.Matrix.vstack(cross, sp.zeros(2, 1))


def bracket_words(depth: int) -> list[str]:
    """Words of right-nested brackets up to ``depth``: '1', '2', '12' = [X1, X2], '112' = [X1, [X1, X2]], ..."""
    words = ["1", "2"]
    level = ["12"]
    for _ in range(2, depth):
        words += level
        level = [k + w for k in "12" for w in level]
    return words + level if depth >= 2 else words


@lru_cache(maxsize=None)
def horizontal_brackets(depth: int) -> dict:
    """word -> field (a, W) for every right-nested bracket of X_1, X_2 up to ``depth``."""
    X = {"1": horizontal_lift(0), "2": horizontal_lift(1)}
    out = dict(X)
    level = {"12": lie_bracket(X["1"], X["2"])}
    for n in range(2, depth + 1):
        out.update(level)
        if n == depth:
            break
        level = {k + w: lie_bracket(X[k], f) for k in "12" for w, f in level.items()}
    return out


alpha, beta = sp.symbols("alpha beta", real=True)


@lru_cache(maxsize=None)
def area_rule_rectangle():
    """Closed form of the area rule (18) for the rectangle D = [0, alpha] x [0, beta] (counterclockwise).

    x(T) - x(0) = -int_D B^{R^2} dphi1 dphi2, integrated by SymPy (compare Example 5.1).
    B^{R^2} is K (cos, sin)(k (phi1 - phi2)) (17); SymPy integrates that form in the symbols
    K, k and the values read off B are substituted before the final ``simplify``: the same
    result as integrating B itself (``tests/test_ohsawa_geometry.py``), in a quarter of the time.
    """
    _, B_R2 = local_curvature()
    arg = B_R2[0].atoms(sp.cos).pop().args[0]
    k_val, K_val = sp.diff(arg, d.phi1), B_R2[0] / sp.cos(arg)
    K_, k_ = sp.symbols("K k", positive=True)
    form = sp.Matrix([K_ * sp.cos(k_ * (d.phi1 - d.phi2)), K_ * sp.sin(k_ * (d.phi1 - d.phi2))])
    if sp.expand(form.subs({K_: K_val, k_: k_val}) - B_R2) != sp.zeros(2, 1):
        raise RuntimeError(f"B^R2 is not K (cos, sin)(k (phi1 - phi2)): {B_R2}")
    inner = sp.integrate(form, (d.phi2, 0, beta))
    return sp.simplify(-sp.integrate(inner, (d.phi1, 0, alpha)).subs({K_: K_val, k_: k_val}))


def area_rule_product():
    """The product form of :func:`area_rule_rectangle` and the check that both are equal.

    -(4 r rho / (c h)) sin(c alpha/2) sin(c beta/2) (cos(c(alpha - beta)/2), sin(c(alpha - beta)/2)),
    from cos A + cos B - cos(A - B) - 1 = -4 sin(A/2) sin(B/2) cos((A - B)/2) and
    sin A - sin B - sin(A - B) = -4 sin(A/2) sin(B/2) sin((A - B)/2).
    """
    from rollingrobots.sphero import notation as N

    c = N.C
    k = -4 * d.r * d.rho / (c * d.h) * sp.sin(c * alpha / 2) * sp.sin(c * beta / 2)
    prod = k * sp.Matrix([sp.cos(c * (alpha - beta) / 2), sp.sin(c * (alpha - beta) / 2)])
    diff = N.from_paper(prod) - area_rule_rectangle()
    ok = all(N._same(e, sp.Integer(0)) for e in diff)
    return prod, ok


def codegen_functions():
    """What :mod:`rollingrobots.generated.sphero_geometry` contains."""
    from rollingrobots.codegen import Argument, Function

    B_so3, B_R2 = local_curvature()
    phi_arg = Argument("phi", list(PHI), "wheel angles")
    par = Argument("params", list(d.PARAMETER_ORDER), "r, rho, h, w, I_s, J as in sphero_kinematics")
    src = "rollingrobots.sphero.curvature"
    fns = [
        Function("curvature_so3", [phi_arg, par], B_so3,
                 "Local curvature B^so(3) of the so(3) connection (as a 3-vector), Ohsawa (16).",
                 f"{src}.local_curvature"),
        Function("curvature_r2", [phi_arg, par], B_R2,
                 "Local curvature B^{R^2} of the R^2 connection, Ohsawa (17).", f"{src}.local_curvature"),
        Function("area_rule_rectangle", [Argument("loop", [alpha, beta], "sides of D = [0, alpha] x [0, beta]"), par],
                 area_rule_rectangle(),
                 "Displacement x(T) - x(0) for the counterclockwise rectangular loop, area rule (18) in closed form "
                 "(Example 5.1).", f"{src}.area_rule_rectangle"),
    ]
    return "Curvature of the Sphero connection, Ohsawa (16)-(17), and the closed-form area rule of Example 5.1.", fns


#: Seven right-nested brackets whose values span T_q Q (dim 7) at every point (Theorem 4.1 by the LARC).
LARC_BASIS = ("1", "2", "12", "112", "212", "1112", "11112")


def larc_matrix(words=LARC_BASIS) -> sp.Matrix:
    """7 x len(words) matrix of the fields (shape part over g part) named by ``words``."""
    F = horizontal_brackets(max(len(w) for w in words))
    return sp.Matrix.hstack(*[sp.Matrix.vstack(*F[w]) for w in words])


def larc_determinant(values: dict | None = None):
    """det of :func:`larc_matrix`, as a function of the parameters only.

    The entries depend on phi only through cos psi and sin psi (psi = c (phi1 - phi2));
    they are replaced by symbols C, S and the determinant is reduced modulo C^2 + S^2 - 1.
    A result free of C and S shows that the rank does not depend on the shape.
    ``values`` (symbol -> exact number) substitutes parameters first.  The determinant is
    computed over the field of rational functions (SymPy's ``DomainMatrix``, fraction-free
    over ZZ(r, rho, h, w, I_s, J, C, S)): seconds for the general formula, where expanding a
    Berkowitz determinant of the SymPy expressions took minutes.
    """
    from sympy.polys.matrices import DomainMatrix

    psi = d.spin_constraint_solution()["psi"]
    C, S = sp.symbols("C S", real=True)
    M = larc_matrix().subs({sp.cos(psi): C, sp.sin(psi): S})
    if values:
        M = M.subs(values)
    if M.has(d.phi1) or M.has(d.phi2):
        raise RuntimeError("bracket matrix depends on phi other than through psi")
    dM = _fraction_field_matrix(M) if not values else DomainMatrix.from_Matrix(M)
    det = sp.together(dM.domain.to_sympy(dM.det()))
    num, den = sp.fraction(det)
    reduced = sp.reduced(sp.expand(num), [C**2 + S**2 - 1], C, S)[1]
    return sp.factor(reduced / den)


def _fraction_field_matrix(M):
    """``DomainMatrix.from_Matrix(M)`` for the general LARC matrix, whose entries have the
    parameters in their denominators, so that from_Matrix constructs the fraction field
    ZZ(free symbols): here that field is built from the symbols alone and each entry converted
    into it (the same domain, generators in the same order, equal entries:
    tests/test_ohsawa_geometry.py), ~0.5 s where from_Matrix's construction from the 49
    entries took ~4 s.  Falls back to from_Matrix when an entry is not in that field."""
    from sympy.polys.constructor import construct_domain
    from sympy.polys.matrices import DomainMatrix
    from sympy.polys.polyerrors import CoercionFailed

    K = construct_domain(sorted(M.free_symbols, key=str), field=True)[0]
    try:
        return DomainMatrix([[K.from_sympy(e) for e in M.row(i)] for i in range(M.rows)], M.shape, K)
    except CoercionFailed:
        return DomainMatrix.from_Matrix(M)


def larc_determinant_closed_form(named: bool = False):
    """The closed form the book's controllability proof states for :func:`larc_determinant`.

    -I_s^3 r^2 rho^17 P^2 / (2048 h^10 w^11 (I_s + J)^7) with
    P = I_s^2 w^2 + 2 I_s J h^2 + 2 I_s J w^2 + J^2 h^2 + J^2 w^2 (> 0).  Typed in as a claim
    (like :mod:`rollingrobots.sphero.printed` for the paper's claims), so that the derived
    determinant can be compared with it.  With ``named``, the pair (the formula with a symbol
    ``P``, the polynomial P), for a display that fits the column.
    """
    r, rho, h, w, I_s, J = d.PARAMETER_ORDER
    P = I_s**2 * w**2 + 2 * I_s * J * h**2 + 2 * I_s * J * w**2 + J**2 * h**2 + J**2 * w**2
    P_ = sp.Symbol("P", positive=True) if named else P
    det = -I_s**3 * r**2 * rho**17 * P_**2 / (2048 * h**10 * w**11 * (I_s + J) ** 7)
    return (det, P) if named else det


def bracket_ranks(params, phi, depth: int = 5, rtol: float = 1e-9) -> dict:
    """Numerical ranks of the brackets up to each length at one point: on T_q Q (7) and their g parts (5).

    ``params`` as (r, rho, h, w, I_s, J); ranks by SVD with relative tolerance ``rtol``.
    """
    import numpy as np

    F = horizontal_brackets(depth)
    vals = dict(zip(d.PARAMETER_ORDER, map(float, params)))
    out = {}
    for n in range(1, depth + 1):
        words = [w for w in F if len(w) <= n]
        M = np.array([[float(e.subs(vals).subs({d.phi1: phi[0], d.phi2: phi[1]}))
                       for e in sp.Matrix.vstack(*F[w])] for w in words]).T
        s = np.linalg.svd(M, compute_uv=False)
        brackets_only = np.array([M[2:, i] for i, w in enumerate(words) if len(w) > 1]).T
        sg = np.linalg.svd(brackets_only, compute_uv=False) if brackets_only.size else np.zeros(1)
        out[n] = {"rank_TQ": int(np.sum(s > rtol * s[0])),
                  "rank_g_of_brackets": int(np.sum(sg > rtol * max(sg[0], 1e-300))) if brackets_only.size else 0,
                  "smallest_singular_value": float(s[min(len(s), 7) - 1])}
    return out
