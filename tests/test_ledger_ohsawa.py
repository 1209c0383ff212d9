"""Checks of Ohsawa's numbered items that nothing else checked: identities, restated formulas,
the steps of the proofs (evidence of data/ledger/ohsawa.json).

Independent of the library under test: every printed formula is typed in again here from the
seed text (001_d2b232ec5325cebf.txt, the equation number in each test's name), every derived
one is derived here with SymPy from the paper's starting point, and the numerical integrations
use their own right-hand sides.  Where a test does use the library it says so.
"""

import numpy as np
import pytest
import sympy as sp
from scipy import special
from scipy.integrate import solve_ivp
from scipy.linalg import expm

# --- the paper's symbols and printed formulas, typed in here -----------------------------------

r, rho, h, w, Is, J = sp.symbols("r rho h w I_s J", positive=True)
f1, f2, psi = sp.symbols("varphi1 varphi2 psi", real=True)
df1, df2, dpsi = sp.symbols("dvarphi1 dvarphi2 dpsi", real=True)
om = sp.Matrix(sp.symbols("omega1:4", real=True))
c = rho * Is / (2 * w * (Is + J))                       # below (7)
s = c * (f1 - f2)                                       # the heading of (8)
PAPER = {r: 1, rho: sp.Rational(3, 10), h: sp.Rational(3, 4), w: sp.Rational(4, 5), Is: 1, J: 5}


def hat(a):
    """The hat map exactly as printed in (2)."""
    return sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def nhat(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]], float)


def zero(expr) -> bool:
    return sp.simplify(sp.expand_trig(sp.simplify(expr))) == sp.zeros(*expr.shape) if hasattr(expr, "shape") \
        else sp.simplify(sp.expand_trig(sp.simplify(expr))) == 0


def A_so3_printed():
    """(13): A_1, A_2 as 3-vectors (columns)."""
    a, k = rho / (2 * h), c * J / Is
    return sp.Matrix([[a * sp.cos(s), a * sp.cos(s)], [a * sp.sin(s), a * sp.sin(s)], [k, -k]])


def A_R2_printed():
    """(14): A_i^{R^2}, the same for i = 1, 2."""
    col = r * rho / (2 * h) * sp.Matrix([sp.sin(s), -sp.cos(s)])
    return sp.Matrix.hstack(col, col)


def omega_9b_printed():
    a, k = rho / (2 * h), c * J / Is
    return sp.Matrix([-a * sp.cos(s), -a * sp.sin(s), -k]) * df1 + sp.Matrix([-a * sp.cos(s), -a * sp.sin(s), k]) * df2


def xdot_9b_printed():
    return r * rho / (2 * h) * (df1 + df2) * sp.Matrix([-sp.sin(s), sp.cos(s)])


# --- Section 2: kinematics ------------------------------------------------------------------------


@pytest.mark.ledger("ohsawa", "(2)")
def test_eq2_hat_map_and_the_cross_product_identity():
    """(2) and the identity below it: hat(a) b = a x b = -b x a = -hat(b) a.  Also checks that the
    library's two hat maps (NumPy so3.hat, SymPy symbolic.hat) are the printed matrix (uses the library)."""
    from rollingrobots import so3, symbolic

    a, b = sp.Matrix(sp.symbols("a1:4")), sp.Matrix(sp.symbols("b1:4"))
    assert hat(a) * b - a.cross(b) == sp.zeros(3, 1)
    assert sp.expand(hat(a) * b + hat(b) * a) == sp.zeros(3, 1)
    assert symbolic.hat(a) == hat(a)
    v = np.array([0.3, -1.2, 2.5])
    np.testing.assert_array_equal(so3.hat(v), nhat(v))


@pytest.mark.ledger("ohsawa", "(1)")
def test_eq1_velocity_of_a_material_point():
    """(1): d/dt (x_c + R qbar) = [x'; 0] + hat(omega) R qbar with hat(omega) = R' R^T, for a random
    rigid motion (R(t) = exp(t hat(a)) exp(t^2 hat(b)) R0), by central differences."""
    rng = np.random.default_rng(1)
    a, b, qbar = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    R0 = expm(nhat(rng.normal(size=3)))

    def R(t):
        return expm(t * nhat(a)) @ expm(t**2 * nhat(b)) @ R0

    def x(t):
        return np.array([np.sin(t), t**2, 0.7])           # x_c = (x, r): the height is constant

    t, eps = 0.4, 1e-6
    Rdot = (R(t + eps) - R(t - eps)) / (2 * eps)
    W = Rdot @ R(t).T
    assert np.max(np.abs(W + W.T)) < 1e-8                   # R' R^T is in so(3), so omega exists
    qdot = (x(t + eps) + R(t + eps) @ qbar - x(t - eps) - R(t - eps) @ qbar) / (2 * eps)
    xdot = (x(t + eps) - x(t - eps)) / (2 * eps)
    np.testing.assert_allclose(qdot, xdot + W @ R(t) @ qbar, atol=1e-8)
    assert abs(xdot[2]) < 1e-12 and np.linalg.norm(W) > 0.5     # a real rotation, a flat translation


@pytest.mark.ledger("ohsawa", "(3)")
def test_eq3_ground_no_slip():
    """(3): f(R, omega^, x'; -r R^T e3) = [x'; 0] - r hat(omega) e3 = 0 gives x' = r (omega2, -omega1)."""
    xd = sp.Matrix(sp.symbols("xd1 xd2"))
    e3 = sp.Matrix([0, 0, 1])
    # the contact point qbar_c = -r R^T e3, so hat(omega) R qbar_c = -r hat(omega) e3 (R R^T = I)
    R = sp.Matrix(sp.rot_axis3(sp.Symbol("t")) * sp.rot_axis1(sp.Symbol("u")))   # any rotation
    assert sp.simplify(R * (-r * R.T * e3) + r * e3) == sp.zeros(3, 1)
    contact = sp.Matrix([xd[0], xd[1], 0]) - r * hat(om) * e3
    sol = sp.solve(list(contact[:2]), list(xd), dict=True)[0]
    assert sp.Matrix([sol[xd[0]], sol[xd[1]]]) == r * sp.Matrix([om[1], -om[0]])
    assert contact[2] == 0


def _wheel_system():
    """Sec. 2.3: Y omega = b from the two wheel contacts (contact points and e_psi as printed)."""
    y1 = sp.Matrix([w * sp.cos(psi), w * sp.sin(psi), -h])
    y2 = sp.Matrix([-w * sp.cos(psi), -w * sp.sin(psi), -h])
    ep = sp.Matrix([-sp.sin(psi), sp.cos(psi), 0])
    Y = -sp.Matrix.vstack(hat(y1), hat(y2))
    b = sp.Matrix.vstack((w * dpsi - rho * df1) * ep, -(w * dpsi + rho * df2) * ep)
    return y1, y2, Y, b


@pytest.mark.ledger("ohsawa", "(4)", "(5)")
def test_eq4_eq5_solve_the_wheel_constraints_exactly():
    """(4)-(5): omega = (Y^T Y)^-1 Y^T b; the six equations are consistent (zero residual), and the
    stacked -hat(y) omega really is omega x y (the identity of (2))."""
    y1, y2, Y, b = _wheel_system()
    assert sp.expand(Y * om - sp.Matrix.vstack(om.cross(y1), om.cross(y2))) == sp.zeros(6, 1)
    sol = sp.simplify((Y.T * Y).inv() * Y.T * b)
    assert zero(Y * sol - b)
    eq4 = -rho / (2 * h) * (df1 + df2) * sp.Matrix([sp.cos(psi), sp.sin(psi)])
    eq5 = dpsi - rho / (2 * w) * (df1 - df2)
    assert zero(sol[:2, 0] - eq4)
    assert zero(sol[2] - eq5)


@pytest.mark.ledger("ohsawa", "(6)", "(7)")
def test_eq6_eq7_spin_constraint_and_c():
    """(6), (7) and c: I_s omega_3 + J psi' = 0 together with (5)."""
    w3 = sp.Symbol("w3")
    eq5 = dpsi - rho / (2 * w) * (df1 - df2)
    sol = sp.solve([w3 - eq5, Is * w3 + J * dpsi], [w3, dpsi], dict=True)
    assert len(sol) == 1
    assert sp.simplify(sol[0][w3] - (-c * J / Is * (df1 - df2))) == 0       # (6)
    assert sp.simplify(sol[0][dpsi] - c * (df1 - df2)) == 0                 # (7)
    assert sp.limit(c, J, 0) == rho / (2 * w)                               # Remark 2.1's limit J/I_s -> 0


@pytest.mark.ledger("ohsawa", "(8)")
def test_eq8_integrates_eq7():
    """(8): psi = c (phi1 - phi2) has derivative (7) along any curve and psi = 0 at phi = 0."""
    t = sp.Symbol("t")
    p1, p2 = sp.Function("p1")(t), sp.Function("p2")(t)
    psi8 = c * (p1 - p2)
    assert sp.simplify(psi8.diff(t) - c * (p1.diff(t) - p2.diff(t))) == 0
    assert psi8.subs({p1: 0, p2: 0}) == 0


@pytest.mark.ledger("ohsawa", "(9b)")
def test_eq9b_from_eq3_eq4_eq6_and_eq8():
    """(9b), both lines: (4) and (6) with psi = c(phi1 - phi2) of (8); x' from (3)."""
    eq4 = -rho / (2 * h) * (df1 + df2) * sp.Matrix([sp.cos(s), sp.sin(s)])
    omega = sp.Matrix([eq4[0], eq4[1], -c * J / Is * (df1 - df2)])
    assert zero(omega - omega_9b_printed())
    xdot = r * sp.Matrix([omega[1], -omega[0]])
    assert zero(xdot - xdot_9b_printed())


# --- Section 3: the principal connection ----------------------------------------------------------


def _connection_numeric(phi, par):
    vals = dict(zip([r, rho, h, w, Is, J], par))
    vals.update({f1: phi[0], f2: phi[1]})
    A = np.array(A_so3_printed().subs(vals), float)
    AR = np.array(A_R2_printed().subs(vals), float)
    return A, AR


def _form(phi, R, par, dphi, Rdot, xdot):
    """(12) with (13)-(14): A_q(v) = (Ad_{R^-1}(R' R^-1 + A_i dphi_i), x' + A_i^{R^2} dphi_i)."""
    A, AR = _connection_numeric(phi, par)
    so3 = R.T @ (Rdot @ R.T + nhat(A @ dphi)) @ R
    return so3, xdot + AR @ dphi


@pytest.mark.ledger("ohsawa", "(11)", "(12)")
def test_eq12_connection_form_properties():
    """(12)-(14) define a principal connection: (i) ker A_q is the distribution (9); (ii) A is
    equivariant under the right action (10), A(T Phi_g v) = Ad_{g^-1} A(v); (iii) A(xi_Q) = xi for the
    generators (11) xi_Q = (0, R hat(xi), v) of (10).  Random points and vectors."""
    rng = np.random.default_rng(12)
    par = np.array([1.0, 0.3, 0.75, 0.8, 1.0, 5.0])
    for _ in range(5):
        phi, dphi = rng.uniform(-9, 9, 2), rng.normal(size=2)
        R, R0 = expm(nhat(rng.normal(size=3))), expm(nhat(rng.normal(size=3)))
        vals = dict(zip([r, rho, h, w, Is, J], par))
        vals.update({f1: phi[0], f2: phi[1], df1: dphi[0], df2: dphi[1]})
        omega = np.array(omega_9b_printed().subs(vals), float).ravel()
        xdot = np.array(xdot_9b_printed().subs(vals), float).ravel()
        so3, r2 = _form(phi, R, par, dphi, nhat(omega) @ R, xdot)         # (i) horizontal
        assert np.max(np.abs(so3)) < 1e-14 and np.max(np.abs(r2)) < 1e-14
        xi, v = rng.normal(size=3), rng.normal(size=2)
        so3, r2 = _form(phi, R, par, np.zeros(2), R @ nhat(xi), v)         # (iii) vertical
        np.testing.assert_allclose(so3, nhat(xi), atol=1e-14)
        np.testing.assert_allclose(r2, v, atol=1e-14)
        Rdot, xd = nhat(rng.normal(size=3)) @ R, rng.normal(size=2)        # (ii) any vector
        a_so3, a_r2 = _form(phi, R, par, dphi, Rdot, xd)
        b_so3, b_r2 = _form(phi, R @ R0, par, dphi, Rdot @ R0, xd)
        np.testing.assert_allclose(b_so3, R0.T @ a_so3 @ R0, atol=1e-13)
        np.testing.assert_allclose(b_r2, a_r2, atol=1e-14)
        assert np.linalg.norm(a_so3) > 0.1                                 # something was compared


@pytest.mark.ledger("ohsawa", "(13)", "(14)", "(15)")
def test_eq13_eq14_eq15_reproduce_eq9b():
    """(15) with the printed (13)-(14): omega = -A_i phi_i', x' = -A_i^{R^2} phi_i' is (9b)."""
    dphi = sp.Matrix([df1, df2])
    assert zero(-A_so3_printed() * dphi - omega_9b_printed())
    assert zero(-A_R2_printed() * dphi - xdot_9b_printed())


# --- Section 4: curvature and the proof of Theorem 4.1 ------------------------------------------------


def _curvature_from_printed_connection():
    A = A_so3_printed()
    AR = A_R2_printed()
    B_so3 = A[:, 1].diff(f1) - A[:, 0].diff(f2) + A[:, 0].cross(A[:, 1])
    B_R2 = AR[:, 1].diff(f1) - AR[:, 0].diff(f2)
    return sp.simplify(B_so3), sp.simplify(B_R2)


@pytest.mark.ledger("ohsawa", "(16)", "(17)")
def test_eq16_eq17_curvature_from_the_printed_connection():
    """(16)-(17) from the structure equation B = dA2/dphi1 - dA1/dphi2 + A1 x A2 (+ for the right
    action), with the printed (13)-(14)."""
    B_so3, B_R2 = _curvature_from_printed_connection()
    assert zero(B_so3 - rho**2 / (2 * h * w) * sp.Matrix([-sp.sin(s), sp.cos(s), 0]))
    assert zero(B_R2 - c * r * rho / h * sp.Matrix([sp.cos(s), sp.sin(s)]))


@pytest.mark.ledger("ohsawa", "Theorem 4.1 (proof)")
def test_theorem41_proof_span_condition():
    """The proof of Theorem 4.1: each summand's claim holds (A_1, A_2, B span so(3); their R^2 parts span
    R^2) but h_1 + h_2 = span{A_1, A_2, B} has rank 3 in the 5-dimensional g, not 5: three vectors
    cannot span g, so the conclusion drawn from the two summands does not follow."""
    A, AR = A_so3_printed(), A_R2_printed()
    B_so3, B_R2 = _curvature_from_printed_connection()
    pt = {**PAPER, f1: sp.Rational(7, 10), f2: sp.Rational(-2, 5)}
    M_so3 = sp.Matrix.hstack(A, B_so3).subs(pt)
    M_R2 = sp.Matrix.hstack(AR, B_R2).subs(pt)
    assert M_so3.rank(simplify=True) == 3
    assert M_R2.rank(simplify=True) == 2
    assert sp.Matrix.vstack(M_so3, M_R2).rank(simplify=True) == 3


@pytest.mark.ledger("ohsawa", "Theorem 4.1")
def test_theorem41_statement_by_the_rank_condition():
    """Theorem 4.1 (fiber controllability) by Chow--Rashevskii, independently of the library: the
    brackets 1, 2, [1,2], [1,[1,2]], [2,[1,2]], [1,[1,[1,2]]], [1,[1,[1,[1,2]]]] of the fields
    X_i = d/dphi_i - (A_i)_Q on Q embedded in R^2 x R^9 x R^2 (R by its entries; (13)-(15) with the
    caption's parameters) span a 7-dimensional space (dim Q = 7) at random points; the brackets up to
    length 3 span 5 directions, with [1,[1,[1,2]]] 6.  cos and sin of c(phi1 - phi2) are the
    polynomial variables C, S (with d/dphi1 C = -c S, d/dphi1 S = c C), so the brackets are
    polynomials and cheap."""
    C, S = sp.symbols("C S")
    Rs = sp.Matrix(3, 3, sp.symbols("R0:9"))
    other = [*Rs, *sp.symbols("x1 x2")]
    cc = c.subs(PAPER)
    trig = {sp.cos(s.subs(PAPER)): C, sp.sin(s.subs(PAPER)): S}
    A, AR = A_so3_printed().subs(PAPER).subs(trig), A_R2_printed().subs(PAPER).subs(trig)
    X = [sp.Matrix([1 if k == i else 0 for k in range(2)] + list(-hat(A[:, i]) * Rs) + list(-AR[:, i]))
         for i in range(2)]
    assert not any(e.has(f1, f2) for v in X for e in v)

    def jac(V):
        d_f1 = cc * (-S * V.diff(C) + C * V.diff(S))          # chain rule through C, S
        return sp.Matrix.hstack(d_f1, -d_f1, V.jacobian(other))

    def br(U, V):
        return (jac(V) * U - jac(U) * V).expand()

    F = {"1": X[0], "2": X[1]}
    F["12"] = br(F["1"], F["2"])
    F["112"] = br(F["1"], F["12"])
    F["212"] = br(F["2"], F["12"])
    F["1112"] = br(F["1"], F["112"])
    F["11112"] = br(F["1"], F["1112"])
    fn = sp.lambdify([C, S, *Rs], sp.Matrix.hstack(*F.values()), "numpy")
    rng = np.random.default_rng(41)
    for _ in range(3):
        R0 = expm(nhat(rng.normal(size=3)))
        ang = float(cc) * rng.uniform(-20, 20)
        M = np.asarray(fn(np.cos(ang), np.sin(ang), *R0.ravel()), float)      # 13 x 7
        sv = np.linalg.svd(M, compute_uv=False)
        assert sv[6] > 1e-9 * sv[0], sv
        ranks = [np.linalg.matrix_rank(M[:, :n], tol=1e-9 * sv[0]) for n in (3, 5, 6)]
        assert ranks == [3, 5, 6], ranks          # lengths <= 2, <= 3, then [1,[1,[1,2]]] adds one


# --- Section 5: holonomy ------------------------------------------------------------------------------


@pytest.mark.parametrize("J_val", [5, sp.Rational(1, 2)], ids=["J5", "J_half"])
@pytest.mark.ledger("ohsawa", "Example 5.1", "Fig. 5", ids="J5")
@pytest.mark.ledger("ohsawa", "(18)")
def test_eq18_stokes_and_the_dropped_factor(J_val):
    """(18): -oint A_i dphi_i equals -int_D B^{R^2} on the rectangle [0, alpha] x [0, beta]
    (counterclockwise), and the last printed line -int_D (cos, sin) lacks the factor c r rho / h of
    (17).  Example 5.1: the closed form's second component has no -1; the caption's values give
    (-5.0010, -0.2457), not the printed (-0.37, -0.01).  Parameters as exact rationals (the caption's,
    and J/I_s = 1/2), alpha and beta symbolic."""
    al, be = sp.symbols("alpha beta", positive=True)
    par = {**PAPER, J: J_val}
    AR = A_R2_printed().subs(par)
    k = c.subs(par)
    sk = k * (f1 - f2)
    B_R2 = k * r * rho / h * sp.Matrix([sp.cos(sk), sp.sin(sk)])
    B_R2 = B_R2.subs(par)
    # the four edges, counterclockwise: (0,0) -> (al,0) -> (al,be) -> (0,be) -> (0,0)
    line = (sp.integrate(AR[:, 0].subs(f2, 0), (f1, 0, al)) + sp.integrate(AR[:, 1].subs(f1, al), (f2, 0, be))
            - sp.integrate(AR[:, 0].subs(f2, be), (f1, 0, al)) - sp.integrate(AR[:, 1].subs(f1, 0), (f2, 0, be)))
    area = sp.integrate(sp.integrate(B_R2, (f2, 0, be)), (f1, 0, al))
    assert sp.simplify(sp.expand_trig(-line + area)) == sp.zeros(2, 1)
    last_line = sp.integrate(sp.integrate(sp.Matrix([sp.cos(sk), sp.sin(sk)]), (f2, 0, be)), (f1, 0, al))
    assert sp.simplify(area - (k * r * rho / h).subs(par) * last_line) == sp.zeros(2, 1)
    pref = (r * rho / (k * h)).subs(par)
    derived = pref * sp.Matrix([sp.cos(k * al) + sp.cos(k * be) - sp.cos(k * (al - be)) - 1,
                                sp.sin(k * al) - sp.sin(k * be) - sp.sin(k * (al - be))])
    assert sp.simplify(sp.expand_trig(-area - derived)) == sp.zeros(2, 1)
    printed = derived + sp.Matrix([0, -pref])                      # Example 5.1 as printed
    assert sp.simplify(sp.expand_trig(-area - printed)) != sp.zeros(2, 1)
    if J_val == 5:
        num = np.array((-area).subs({al: 7 * sp.pi, be: 6 * sp.pi}).evalf(), float).ravel()
        np.testing.assert_allclose(num, [-5.0010, -0.2457], atol=5e-5)
        assert np.linalg.norm(num - [-0.37, -0.01]) > 4


def _phi_tilde_forms():
    """Sec. 5.2: A_i dphi_i rewritten in phi-tilde = (phi1 + phi2, phi1 - phi2) of (20)."""
    A = A_so3_printed()
    At1 = (A[:, 0] + A[:, 1]) / 2          # dphi1 = (dphit1 + dphit2)/2, dphi2 = (dphit1 - dphit2)/2
    At2 = (A[:, 0] - A[:, 1]) / 2
    return At1, At2


@pytest.mark.ledger("ohsawa", "(20)")
def test_eq20_connection_and_curvature_in_the_new_coordinates():
    """(20) and the displays after it: A~_1 = (rho/2h)(cos c phi~2, sin c phi~2, 0), A~_2 = (cJ/I_s) e3,
    and B^{R^2} = -(c r rho / 2h)(cos, sin) dphi~1 ^ dphi~2 (dphi1 ^ dphi2 = -dphi~1 ^ dphi~2 / 2)."""
    At1, At2 = _phi_tilde_forms()
    pt2 = f1 - f2
    assert zero(At1 - rho / (2 * h) * sp.Matrix([sp.cos(c * pt2), sp.sin(c * pt2), 0]))
    assert zero(At2 - c * J / Is * sp.Matrix([0, 0, 1]))
    # the Jacobian of phi -> phi~ has determinant -2, so dphi1 ^ dphi2 = -(1/2) dphit1 ^ dphit2
    assert sp.Matrix([[1, 1], [1, -1]]).det() == -2
    B_R2 = c * r * rho / h * sp.Matrix([sp.cos(s), sp.sin(s)])
    assert zero(B_R2 * sp.Rational(-1, 2) - (-c * r * rho / (2 * h) * sp.Matrix([sp.cos(pt2 * c), sp.sin(pt2 * c)])))


def _u21(t, al, be):
    """(21), the piecewise-constant control."""
    if t < al:
        return np.array([0.5, 0.5])
    if t < al + be:
        return np.array([0.5, -0.5])
    if t < 2 * al + be:
        return np.array([-0.5, -0.5])
    return np.array([-0.5, 0.5])


def _phi21(t, al, be):
    """The loop printed with (21)."""
    p1 = t / 2 if t < al + be else al + be - t / 2
    p2 = t / 2 if t < al else (al - t / 2 if t < 2 * al + be else t / 2 - (al + be))
    return np.array([p1, p2])


def _rotate_along_21(par, al, be, n=400):
    """Integrate (19) R' = (-A_i(phi) phi_i') R with the control (21), edge by edge (own RHS, (13))."""
    vals = dict(zip([r, rho, h, w, Is, J], par))
    Af = sp.lambdify([f1, f2], A_so3_printed().subs(vals), "numpy")
    ARf = sp.lambdify([f1, f2], A_R2_printed().subs(vals), "numpy")
    y = np.concatenate([np.zeros(2), np.eye(3).ravel(), np.zeros(2)])
    edges = [0, al, al + be, 2 * al + be, 2 * (al + be)]
    for t0, t1 in zip(edges[:-1], edges[1:]):
        u = _u21((t0 + t1) / 2, al, be)

        def rhs(t, y, u=u):
            A, AR = np.asarray(Af(*y[:2]), float), np.asarray(ARf(*y[:2]), float)
            return np.concatenate([u, (nhat(-A @ u) @ y[2:11].reshape(3, 3)).ravel(), -AR @ u])

        y = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
    return y[:2], y[2:11].reshape(3, 3), y[11:]


@pytest.mark.ledger("ohsawa", "(19)", "(21)", "Fig. 6")
def test_eq21_control_traverses_the_printed_loop_and_the_holonomy_is_the_printed_product():
    """(21): the control integrates to the printed phi(t) (closing at T = 2(alpha + beta)); along the
    loop, (19) integrated numerically gives the product of the four printed exponentials (Fig. 6's
    alpha = pi, beta = 3 pi / 2 and the caption's parameters)."""
    al, be = np.pi, 1.5 * np.pi
    T = 2 * (al + be)
    edges = [0, al, al + be, 2 * al + be, T]

    def integral_of_u(t):            # exact: u is constant on each edge
        out = np.zeros(2)
        for t0, t1 in zip(edges[:-1], edges[1:]):
            out += _u21((t0 + t1) / 2, al, be) * max(0.0, min(t, t1) - t0)
        return out

    ts = np.linspace(0, T, 997)
    phi_int = np.array([integral_of_u(t) for t in ts])
    phi_pr = np.array([_phi21(t, al, be) for t in ts])
    assert np.max(np.abs(phi_int - phi_pr)) < 1e-12
    np.testing.assert_allclose(_phi21(T, al, be), [0, 0], atol=1e-15)
    par = [1.0, 0.3, 0.75, 0.8, 1.0, 5.0]
    a, k = 0.3 / 1.5, float(c.subs(PAPER)) * 5.0
    cb = float(c.subs(PAPER)) * be
    E1 = expm(nhat(-al * a * np.array([1, 0, 0])))
    E2 = expm(nhat(-be * k * np.array([0, 0, 1])))
    E3 = expm(nhat(al * a * np.array([np.cos(cb), np.sin(cb), 0])))
    E4 = expm(nhat(be * k * np.array([0, 0, 1])))
    phi_T, R_T, _ = _rotate_along_21(par, al, be)
    np.testing.assert_allclose(phi_T, [0, 0], atol=1e-12)
    np.testing.assert_allclose(R_T, E4 @ E3 @ E2 @ E1, atol=1e-10)
    assert np.linalg.norm(R_T - np.eye(3)) > 0.1             # a genuine holonomy


@pytest.mark.parametrize("J_over_Is, moves", [(5.0, False), (5.5, True)])
@pytest.mark.ledger("ohsawa", "(21)")
def test_sec52_beta_two_pi_over_c(J_over_Is, moves):
    """Sec. 5.2, beta = 2 pi / c: x(T) = x(0) (the area rule), and R_T = I for integer J/I_s (the
    caption's 5): no rotational phase either.  For J/I_s = 5.5 a genuine pure rotation."""
    par = [1.0, 0.3, 0.75, 0.8, 1.0, J_over_Is]
    cc = 0.3 / (2 * 0.8 * (1 + J_over_Is))
    _, R_T, x_T = _rotate_along_21(par, np.pi, 2 * np.pi / cc)
    assert np.linalg.norm(x_T) < 1e-8
    dist = np.linalg.norm(R_T - np.eye(3))        # = 2 sqrt(2) sin(angle / 2), well conditioned at 0
    assert (dist > 0.5) if moves else (dist < 1e-9), dist


# --- Section 6: optimal control --------------------------------------------------------------------------

x1, x2, g1, g2, p1, p2, u1, u2 = sp.symbols("x1 x2 gamma1 gamma2 p1 p2 u1 u2", real=True)
Qc, Pc = [f1, f2, x1, x2], [g1, g2, p1, p2]
# Identities are decided as polynomials: sin and cos of c(phi1 - phi2) (= c phi~2) and of delta become
# symbols, reduced modulo sin^2 + cos^2 = 1 (SymPy's simplify is far too slow here).
Sn, Cs, Sd, Cd, pn = sp.symbols("Sn Cs Sd Cd pnorm", real=True)
Pt2 = sp.Symbol("phit2", real=True)
POLAR = {p1: pn * Cd, p2: pn * Sd}                   # p = |p| (cos delta, sin delta), Sec. 6.4
SIN_SD = Sn * Cd - Cs * Sd                           # sin(c phi~2 - delta), the angle-difference formula
COS_SD = Cs * Cd + Sn * Sd                           # cos(c phi~2 - delta)


def pzero(expr) -> bool:
    """expr == 0 as a rational function of the trig symbols, modulo sin^2 + cos^2 = 1."""
    exprs = list(expr) if hasattr(expr, "shape") else [expr]
    for e in exprs:
        # every sin/cos argument is c (phi1 - phi2) in some spelling: rewrite it as phi~2
        e = sp.sympify(e).replace(lambda x: isinstance(x, (sp.sin, sp.cos)),
                                  lambda x: x.func(sp.cancel(sp.expand(x.args[0].subs(f1, f2 + Pt2 / c)))))
        e = e.subs({sp.sin(Pt2): Sn, sp.cos(Pt2): Cs}).subs(POLAR)
        assert not e.has(f1, f2, sp.sin, sp.cos), e
        num = sp.expand(sp.numer(sp.together(e)))
        if num == 0:
            continue
        rem = sp.reduced(num, [Sn**2 + Cs**2 - 1, Sd**2 + Cd**2 - 1], Sn, Sd)[1]
        if sp.expand(rem) != 0:
            return False
    return True


def _pontryagin():
    """H_c of Sec. 6.2 with (14), maximized in u (u*), H (23) and Hamilton's equations."""
    AR = A_R2_printed()
    u = sp.Matrix([u1, u2])
    Hc = (sp.Matrix([p1, p2]).T * (-AR * u))[0] + g1 * u1 + g2 * u2 - (u1**2 + u2**2) / 2
    sol = sp.solve([Hc.diff(u1), Hc.diff(u2)], [u1, u2], dict=True)[0]
    assert sp.hessian(Hc, (u1, u2)) == -sp.eye(2)                       # a maximum
    H = Hc.subs(sol)
    qdot = [H.diff(v) for v in Pc]
    pdot = [-H.diff(v) for v in Qc]
    return sol, H, qdot, pdot


def _ustar_printed():
    k = r * rho / (2 * h) * (p1 * sp.sin(s) - p2 * sp.cos(s))
    return g1 - k, g2 - k


@pytest.mark.ledger("ohsawa", "(23)")
def test_eq23_hamiltonian_and_optimal_control():
    """u_i* = gamma_i - p . A_i^{R^2} as printed in Sec. 6.2, and (23): H = (u1*^2 + u2*^2)/2."""
    sol, H, _, _ = _pontryagin()
    us = _ustar_printed()
    assert pzero(sol[u1] - us[0]) and pzero(sol[u2] - us[1])
    assert pzero(H - (us[0] ** 2 + us[1] ** 2) / 2)
    assert not pzero(H - (us[0] ** 2 + us[1] ** 2))                     # the check can fail


@pytest.mark.ledger("ohsawa", "(24)")
def test_eq24_hamiltons_equations_and_the_sign_of_xdot():
    """(24): the gamma' lines and phi' = u* as printed; the printed x' has the wrong sign:
    dH/dp = -A_i u_i* = +(r rho/2h)(u1* + u2*)(-sin, cos), as in (9b) and in the general form above (24)."""
    _, _, qdot, pdot = _pontryagin()
    us = _ustar_printed()
    k = r * rho / (2 * h)
    xdot_printed = -k * (us[0] + us[1]) * sp.Matrix([-sp.sin(s), sp.cos(s)])
    gdot_printed = c * k * (p1 * sp.cos(s) + p2 * sp.sin(s)) * (us[0] + us[1]) * sp.Matrix([1, -1])
    assert pzero(sp.Matrix(qdot[:2]) - sp.Matrix(us))
    assert pzero(sp.Matrix(pdot[:2]) - gdot_printed)
    assert sp.Matrix(pdot[2:]) == sp.zeros(2, 1)
    assert pzero(sp.Matrix(qdot[2:]) + xdot_printed)                    # derived = - printed
    assert not pzero(sp.Matrix(qdot[2:]) - xdot_printed)


def _pb(F, G):
    return sum(F.diff(q) * G.diff(p) - G.diff(q) * F.diff(p) for q, p in zip(Qc, Pc))


@pytest.mark.ledger("ohsawa", "(25)", "Theorem 6.1")
def test_eq25_canonical_coordinates_and_conservation():
    """(25): {phi~_i, sigma_j} = delta_ij, {phi~1, phi~2} = {sigma1, sigma2} = 0, so the change is canonical;
    H in the new coordinates does not depend on phi~1, so sigma1 (hence gamma1 + gamma2) is conserved.
    Also the involution of F1..F4 of Sec. 6.3, computed here with the bracket as printed."""
    pt1, pt2 = f1 + f2, f1 - f2
    sg1, sg2 = (g1 + g2) / 2, (g1 - g2) / 2
    assert [_pb(pt1, sg1), _pb(pt1, sg2), _pb(pt2, sg1), _pb(pt2, sg2)] == [1, 0, 0, 1]
    assert _pb(pt1, pt2) == 0 and _pb(sg1, sg2) == 0
    _, H, _, _ = _pontryagin()
    P1, P2, S1, S2 = sp.symbols("Phi1 Phi2 Sigma1 Sigma2")
    Hn = sp.expand(H.subs({f1: (P1 + P2) / 2, f2: (P1 - P2) / 2, g1: S1 + S2, g2: S1 - S2}, simultaneous=True))
    assert Hn.diff(P1) == 0 and Hn.diff(P2) != 0
    Fs = [H, g1 + g2, p1, p2]
    assert all(pzero(_pb(Fs[i], Fs[j])) for i in range(4) for j in range(i + 1, 4))
    assert not pzero(_pb(H, g1))                                         # gamma1 alone is not conserved


def _gt():
    """gamma~_i = u_i* (Sec. 6.4)."""
    return list(_ustar_printed())


@pytest.mark.ledger("ohsawa", "(26)")
def test_eq26_hamiltonian_in_the_shifted_momenta():
    """gamma~_i = gamma_i - (r rho/2h)|p| sin(c phi~2 - delta) and (26): H = gamma~_i^2/2 = ((sum)^2 + (diff)^2)/4."""
    gt = _gt()
    for gi, g in zip(gt, (g1, g2)):
        assert pzero(gi - (g - r * rho / (2 * h) * pn * SIN_SD))
    _, H, _, _ = _pontryagin()
    assert pzero(H - (gt[0] ** 2 + gt[1] ** 2) / 2)
    assert sp.expand((gt[0] ** 2 + gt[1] ** 2) / 2 - ((gt[0] + gt[1]) ** 2 + (gt[0] - gt[1]) ** 2) / 4) == 0


@pytest.mark.ledger("ohsawa", "(27a)", "(27b)", "(28)")
def test_eq27_eq28_angle_theta_and_the_shape_rates():
    """(27a)-(27b): the sum and difference of gamma~ as printed, and (sum)^2 + (diff)^2 = 4H, so theta
    exists; (28): phi~' = (gamma~1 + gamma~2, gamma~1 - gamma~2) from Hamilton's equations."""
    gt = _gt()
    assert pzero(gt[0] + gt[1] - (g1 + g2 - r * rho / h * pn * SIN_SD))
    assert gt[0] - gt[1] == g1 - g2
    _, H, qdot, _ = _pontryagin()
    assert pzero((gt[0] + gt[1]) ** 2 + (gt[0] - gt[1]) ** 2 - 4 * H)
    assert pzero(sp.Matrix([qdot[0] + qdot[1] - (gt[0] + gt[1]), qdot[0] - qdot[1] - (gt[0] - gt[1])]))


@pytest.mark.ledger("ohsawa", "(29a)", "(29b)")
def test_eq29a_eq29b_the_angle_equation():
    """(29a): theta' = c a cos(c phi~2 - delta), a = r rho |p| / h, from theta = atan2(diff, sum) along
    Hamilton's equations (theta' (S^2 + D^2) = S D' - D S'); the intermediate printed
    gamma1' - gamma2' = c (r rho/h)|p| (gamma~1 + gamma~2) cos(c phi~2 - delta); (29b) from (27a)."""
    _, H, qdot, pdot = _pontryagin()
    field = dict(zip(Qc + Pc, qdot + pdot))
    gt = _gt()
    S, D = gt[0] + gt[1], gt[0] - gt[1]

    def ddt(F):
        return sum(F.diff(v) * field[v] for v in Qc + Pc)

    a = r * rho * pn / h
    assert pzero(S * ddt(D) - D * ddt(S) - c * a * COS_SD * (S**2 + D**2))
    assert not pzero(S * ddt(D) - D * ddt(S) - c * a * SIN_SD * (S**2 + D**2))
    assert pzero(pdot[0] - pdot[1] - c * r * rho / h * pn * S * COS_SD)
    sg1, th = sp.symbols("sigma1 theta", real=True)
    sH = sp.sqrt(H)
    # (27a) solved for the sine: a sin(...) = 2 sigma1 - 2 sqrt H cos theta  =>  (29b)
    sin_from_27a = (2 * sg1 - 2 * sH * sp.cos(th)) / a
    assert sp.expand(2 * (sH * sp.cos(th) - sg1) + a * sin_from_27a) == 0


@pytest.mark.ledger("ohsawa", "(30)", "(31)", "Theorem 6.1 (proof)")
def test_eq30_eq31_deformation_gives_the_pendulum():
    """(30)-(31): with theta'^2 = c^2 (a^2 - 4 (sqrt H cos theta - sigma1)^2) (from (29a)-(29b)) and
    tan(vartheta/2) = kappa^-1 tan(theta/2), kappa^-2 = (a + 2(sqrt H + sigma1))/(a - 2(sqrt H - sigma1)),
    vartheta'^2 = c^2 (a^2 + 4(H - sigma1^2) + 4 a sqrt H cos vartheta) = 2 (E + A cos vartheta),
    with E, A as printed.  Rational in t = tan(theta/2)."""
    a, sH, sg1, cc, t = sp.symbols("a sqrtH sigma1 c t", positive=True)
    K2 = (a + 2 * (sH + sg1)) / (a - 2 * (sH - sg1))          # the square of (30)'s factor
    cos_th = (1 - t**2) / (1 + t**2)
    thdot2 = cc**2 * (a**2 - 4 * (sH * cos_th - sg1) ** 2)
    dvt_dth = sp.sqrt(K2) * (1 + t**2) / (1 + K2 * t**2)       # d/dtheta of 2 atan(sqrt(K2) tan(theta/2))
    cos_vt = (1 - K2 * t**2) / (1 + K2 * t**2)
    E = cc**2 / 2 * (a**2 + 4 * (sH**2 - sg1**2))
    A = 2 * cc**2 * a * sH
    lhs = thdot2 * dvt_dth**2
    assert sp.simplify(lhs - cc**2 * (a**2 + 4 * (sH**2 - sg1**2) + 4 * a * sH * cos_vt)) == 0
    assert sp.simplify(lhs - 2 * (E + A * cos_vt)) == 0


@pytest.mark.ledger("ohsawa", "(30)")
def test_eq30_second_factor_is_positive_as_claimed():
    """Below (30): "a + 2(sqrt H + sigma1) > 0 follows from (29b)".  Over random states (with H, sigma1,
    a computed from the printed u*), a + 2(sqrt H + sigma1) >= 0 always, with the minimum approached."""
    rng = np.random.default_rng(30)
    r_, rho_, h_, w_, Is_, J_ = 1.0, 0.3, 0.75, 0.8, 1.0, 5.0
    cc = rho_ * Is_ / (2 * w_ * (Is_ + J_))
    z = np.column_stack([rng.uniform(-20, 20, (20000, 2)), rng.normal(0, 3, (20000, 2)), rng.normal(0, 5, (20000, 2))])
    ss = cc * (z[:, 0] - z[:, 1])
    k = r_ * rho_ / (2 * h_) * (z[:, 4] * np.sin(ss) - z[:, 5] * np.cos(ss))
    uu = z[:, 2:4] - k[:, None]
    H = 0.5 * np.sum(uu**2, axis=1)
    a = r_ * rho_ * np.hypot(z[:, 4], z[:, 5]) / h_
    val = a + 2 * (np.sqrt(H) + 0.5 * (z[:, 2] + z[:, 3]))
    assert val.min() >= -1e-12
    assert val.min() < 0.05 * np.median(val)


def _pendulum(E, A, v0, T=10.0):
    """vartheta'' = -A sin vartheta (the derivative of (31)) with vartheta'(0) = +sqrt(2(E + A cos v0)); own RHS."""
    t = np.linspace(0, T, 201)
    sol = solve_ivp(lambda _, y: [y[1], -A * np.sin(y[0])], (0, T), [v0, np.sqrt(2 * (E + A * np.cos(v0)))],
                    t_eval=t, method="DOP853", rtol=1e-12, atol=1e-12)
    return t, sol.y[0]


def _printed_solution(E, A, v0, t, m):
    """The printed vartheta(t) = 2 arcsin(sn(m, F(m, vartheta0/2) + sqrt((E+A)/2) t)), F with 1 - m sin^2."""
    F0 = special.ellipkinc(v0 / 2, m)
    sn = special.ellipj(F0 + np.sqrt((E + A) / 2) * t, m)[0]
    return 2 * np.arcsin(sn)


@pytest.mark.ledger("ohsawa", "Theorem 6.1 (proof)")
def test_theorem61_proof_cases_modulus_and_branch():
    """Sec. 6.4 after (31).  E > A: vartheta' never vanishes, vartheta *rotates* (the printed "A < E ...
    oscillatory" names the wrong case); the rotating solution is 2 am(F + sqrt((E+A)/2) t | m) with
    m = 2A/(E+A), and the printed m = sqrt(2A/(E+A)) is wrong; 2 arcsin sn equals it only while
    |vartheta| <= pi.  E < A: vartheta oscillates, sin(vartheta/2) = k sn(sqrt(A) t + s0 | k^2),
    k^2 = (E+A)/(2A)."""
    E, A, v0 = 1.3, 0.5, 0.2
    t, v = _pendulum(E, A, v0)
    assert np.all(np.diff(v) > 0) and v[-1] > 2 * np.pi                     # rotation
    m = 2 * A / (E + A)
    am = special.ellipj(special.ellipkinc(v0 / 2, m) + np.sqrt((E + A) / 2) * t, m)[3]
    assert np.max(np.abs(2 * am - v)) < 1e-9
    first = v < np.pi                                                       # before the first half turn
    assert np.max(np.abs(_printed_solution(E, A, v0, t, m)[first] - v[first])) < 1e-9
    assert np.max(np.abs(_printed_solution(E, A, v0, t, np.sqrt(m))[first] - v[first])) > 1e-2
    assert np.max(np.abs(_printed_solution(E, A, v0, t, m) - v)) > 1.0       # the branch after |vartheta| = pi
    E, A = 0.51, 0.83                                                       # Example 6.3's regime, E < A
    t, v = _pendulum(E, A, v0)
    assert np.max(np.abs(v)) < np.pi                                         # libration
    k2 = (E + A) / (2 * A)
    s0 = special.ellipkinc(np.arcsin(np.sin(v0 / 2) / np.sqrt(k2)), k2)
    np.testing.assert_allclose(np.sin(v / 2), np.sqrt(k2) * special.ellipj(np.sqrt(A) * t + s0, k2)[0], atol=1e-9)


#: A candidate extremal of Example 6.3 (phi(0) = x(0) = 0, then gamma(0), p): found by the library's
#: direct transcription and shooting (the least-cost one of ohsawa-ex6.3, cost 1289.392).  Only the
#: search is the library's; everything below checks the candidate with this file's own equations.
EX63_Z0 = [0.0, 0.0, 0.0, 0.0, 3.463118110643566, 25.97151638897746, -66.0330391040568, -66.03303910419164]


@pytest.mark.ledger("ohsawa", "Example 6.3", "Fig. 7")
def test_example63_extremal_meets_the_boundary_conditions_and_is_the_oscillating_case():
    """Example 6.3: with Hamilton's equations derived here from (23), the candidate reaches
    x(T) = (1, 1), phi(T) = (10 pi, 10 pi) at T = 10; its cost is H T = 1289.39; the hypothesis of
    Theorem 6.1 holds; and with E, A as printed after (31), E = 0.510 < A = 0.828: the pendulum
    oscillates, whereas the paper says "the case with A < E".  Fig. 7(b): the centre reverses its
    direction of motion where u1* + u2* changes sign: 4 times ("several switches in its direction")."""
    _, H, qdot, pdot = _pontryagin()
    z = Qc + Pc
    f = sp.lambdify(z, [e.subs(PAPER) for e in qdot + pdot], "numpy")
    Hf = sp.lambdify(z, H.subs(PAPER), "numpy")
    t = np.linspace(0, 10, 2001)
    sol = solve_ivp(lambda _, y: f(*y), (0, 10), EX63_Z0, t_eval=t, method="DOP853", rtol=1e-12, atol=1e-12)
    y = sol.y
    np.testing.assert_allclose(y[:4, -1], [10 * np.pi, 10 * np.pi, 1.0, 1.0], atol=1e-6)
    Hs = Hf(*y)
    assert np.ptp(Hs) < 1e-8 * Hs[0]
    assert 10 * Hs[0] == pytest.approx(1289.392, abs=1e-3)
    cc = float(c.subs(PAPER))
    a = 1.0 * 0.3 * np.hypot(EX63_Z0[6], EX63_Z0[7]) / 0.75
    sH, sg1 = np.sqrt(Hs[0]), (EX63_Z0[4] + EX63_Z0[5]) / 2
    assert a - 2 * (sH - sg1) > 0                                        # Theorem 6.1's hypothesis
    E = cc**2 / 2 * (a**2 + 4 * (Hs[0] - sg1**2))
    A = 2 * cc**2 * a * sH
    assert E == pytest.approx(0.5101, abs=1e-4) and A == pytest.approx(0.8284, abs=1e-4)
    assert E < A
    usum = y[4] + y[5] - 2 * 0.3 / (2 * 0.75) * (y[6] * np.sin(cc * (y[0] - y[1])) - y[7] * np.cos(cc * (y[0] - y[1])))
    reversals = int(np.sum(np.diff(np.sign(usum)) != 0))
    assert reversals == 4, reversals                                     # "several switches"


@pytest.mark.ledger("ohsawa", "(28)", "(29a)", "(30)", "(31)", "Theorem 6.1")
def test_theorem61_reduction_along_the_example63_extremal():
    """Theorem 6.1 along a real extremal (the candidate above, integrated with this file's equations):
    theta = atan2(gamma~1 - gamma~2, gamma~1 + gamma~2) of (27) obeys (29a) and stays in (-pi, pi);
    vartheta of (30) obeys the pendulum (31), vartheta'^2 = 2(E + A cos vartheta), by central
    differences; and phi~ is the quadrature (28) of 2 sqrt(H) (cos theta, sin theta)."""
    _, H, qdot, pdot = _pontryagin()
    z = Qc + Pc
    f = sp.lambdify(z, [e.subs(PAPER) for e in qdot + pdot], "numpy")
    t = np.linspace(0, 10, 4001)
    y = solve_ivp(lambda _, y: f(*y), (0, 10), EX63_Z0, t_eval=t, method="DOP853", rtol=1e-12, atol=1e-12).y
    cc = float(c.subs(PAPER))
    k = 0.3 / (2 * 0.75)
    ph2 = y[0] - y[1]
    shift = k * (y[6] * np.sin(cc * ph2) - y[7] * np.cos(cc * ph2))
    S, D = y[4] + y[5] - 2 * shift, y[4] - y[5]
    Hv = (S**2 + D**2) / 4
    sH, sg1 = np.sqrt(Hv[0]), (EX63_Z0[4] + EX63_Z0[5]) / 2
    pn, dl = np.hypot(EX63_Z0[6], EX63_Z0[7]), np.arctan2(EX63_Z0[7], EX63_Z0[6])
    a = 0.3 * pn / 0.75
    theta = np.arctan2(D, S)
    assert np.max(np.abs(theta)) < np.pi - 0.1                            # (30) assumes theta in (-pi, pi)
    dt = t[1] - t[0]
    thdot = np.gradient(np.unwrap(theta), dt, edge_order=2)
    np.testing.assert_allclose(thdot[5:-5], (cc * a * np.cos(cc * ph2 - dl))[5:-5], atol=1e-5)       # (29a)
    kap = np.sqrt((a + 2 * (sH + sg1)) / (a - 2 * (sH - sg1)))
    vt = 2 * np.arctan(kap * np.tan(theta / 2))                                                      # (30)
    vtdot = np.gradient(vt, dt, edge_order=2)
    E = cc**2 / 2 * (a**2 + 4 * (Hv[0] - sg1**2))
    A = 2 * cc**2 * a * sH
    np.testing.assert_allclose(vtdot[5:-5] ** 2, (2 * (E + A * np.cos(vt)))[5:-5], rtol=1e-4, atol=1e-6)  # (31)
    assert np.ptp(vt) > 1.0                                                                          # it swings
    rates = 2 * sH * np.stack([np.cos(theta), np.sin(theta)])                                        # (28)
    quad = np.concatenate([np.zeros((2, 1)), np.cumsum((rates[:, 1:] + rates[:, :-1]) / 2 * dt, axis=1)], axis=1)
    np.testing.assert_allclose(quad, np.stack([y[0] + y[1], y[0] - y[1]]), atol=1e-4)
