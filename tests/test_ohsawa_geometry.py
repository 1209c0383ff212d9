"""Ohsawa Sections 4-5 (seed 001): curvature, brackets and controllability, area rule, rotational holonomy."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from rollingrobots import liegroup, so3
from rollingrobots.generated import sphero_geometry as geo
from rollingrobots.generated import sphero_kinematics as gen
from rollingrobots.sphero import curvature as cv
from rollingrobots.sphero import derivation as d
from rollingrobots.sphero import holonomy, model, printed

PAPER = model.SpheroParameters.paper()


# --- curvature --------------------------------------------------------------------


@pytest.mark.parametrize("name, expr", [("curvature_so3", printed.eq16), ("curvature_r2", printed.eq17)])
@pytest.mark.ledger("ohsawa", "(16)", ids="curvature_so3-eq16")
@pytest.mark.ledger("ohsawa", "(17)", ids="curvature_r2-eq17")
def test_generated_curvature_matches_printed_16_17(name, expr, rng):
    f = sp.lambdify([d.phi1, d.phi2, *d.PARAMETER_ORDER], expr())
    for _ in range(20):
        phi = rng.uniform(-30, 30, 2)
        par = np.array([rng.uniform(0.5, 2), rng.uniform(0.05, 0.4), rng.uniform(0.2, 1), rng.uniform(0.2, 1),
                        rng.uniform(0.5, 2), rng.uniform(0, 10)])
        np.testing.assert_allclose(getattr(geo, name)(phi, par), np.asarray(f(*phi, *par), float).ravel(),
                                   rtol=1e-12, atol=1e-15)


@pytest.mark.ledger("ohsawa", "(16)")
def test_curvature_is_minus_the_bracket_of_horizontal_lifts():
    """B = -A([X1, X2]): the bracket formula and the structure equation agree symbolically."""
    a, W = cv.lie_bracket(cv.horizontal_lift(0), cv.horizontal_lift(1))
    B_so3, B_R2 = cv.local_curvature()
    assert a == sp.zeros(2, 1)
    assert sp.simplify(W + sp.Matrix.vstack(B_so3, B_R2)) == sp.zeros(5, 1)


def _embedded_field(i):
    """X_i on the embedding of Q in R^2 x R^9 x R^2 (R by its 9 entries): an independent route to brackets."""
    cf = d.connection_forms()
    Rs = sp.Matrix(3, 3, sp.symbols("R0:9"))
    Rd = -cv.symbolic.hat(cf["A_so3"][:, i]) * Rs
    return sp.Matrix([1 if k == i else 0 for k in range(2)] + list(Rd) + list(-cf["A_R2"][:, i])), Rs


def test_structured_brackets_match_brackets_of_embedded_vector_fields():
    X1, Rs = _embedded_field(0)
    X2, _ = _embedded_field(1)
    x = sp.symbols("x1 x2")
    coords = [d.phi1, d.phi2, *Rs, *x]

    def br(X, Y):
        return Y.jacobian(coords) * X - X.jacobian(coords) * Y

    emb = {"12": br(X1, X2)}
    emb["112"] = br(X1, emb["12"])
    emb["212"] = br(X2, emb["12"])
    F = cv.horizontal_brackets(3)
    vals = {d.r: 1, d.rho: 0.3, d.h: 0.75, d.w: 0.8, d.I_s: 1, d.J: 5, d.phi1: 0.7, d.phi2: -0.4}
    R0 = so3.expm_so3([0.2, -0.5, 0.9])
    vals.update({Rs[i, j]: R0[i, j] for i in range(3) for j in range(3)})
    for word, Z in emb.items():
        a, W = F[word]
        Zv = np.array(Z.subs(vals), float).ravel()
        Wv = np.array(W.subs(vals), float).ravel()
        np.testing.assert_allclose(Zv[:2], np.array(a.subs(vals), float).ravel(), atol=1e-14)
        np.testing.assert_allclose(Zv[2:11].reshape(3, 3), so3.hat(Wv[:3]) @ R0, atol=1e-13)   # right-invariant
        np.testing.assert_allclose(Zv[11:], Wv[3:], atol=1e-14)


@pytest.mark.ledger("ohsawa", "Theorem 4.1 (proof)")
def test_printed_span_condition_has_rank_three_not_five():
    _, rank = cv.span_in_g()
    assert rank == 3


@pytest.mark.ledger("ohsawa", "Theorem 4.1")
def test_larc_rank_seven_everywhere_at_length_five(rng):
    ranks = cv.bracket_ranks(PAPER.as_array(), rng.uniform(-20, 20, 2))
    assert [ranks[n]["rank_TQ"] for n in range(1, 6)] == [2, 3, 5, 6, 7]
    exact = {s: sp.nsimplify(v) for s, v in zip(d.PARAMETER_ORDER, PAPER.as_array())}
    det = cv.larc_determinant(exact)
    assert det.free_symbols == set() and det != 0


def test_larc_determinant_general_formula(rng):
    """The general determinant (DomainMatrix over the rational functions, seconds) against the
    closed form typed in here by hand, and that closed form against a plain NumPy determinant of
    the numerically evaluated 7x7 matrix at random parameters and shapes (shares only the bracket
    fields with the symbolic route)."""
    det = cv.larc_determinant()
    P = d.I_s**2 * d.w**2 + 2 * d.I_s * d.J * d.h**2 + 2 * d.I_s * d.J * d.w**2 + d.J**2 * d.h**2 + d.J**2 * d.w**2
    expected = -d.I_s**3 * d.r**2 * d.rho**17 * P**2 / (2048 * d.h**10 * d.w**11 * (d.I_s + d.J) ** 7)
    assert sp.simplify(det - expected) == 0
    M = cv.larc_matrix()
    f = sp.lambdify([*d.PARAMETER_ORDER, d.phi1, d.phi2], M, "numpy")
    g = sp.lambdify(list(d.PARAMETER_ORDER), expected, "numpy")
    for _ in range(3):
        par = rng.uniform(0.3, 2.0, 6)
        phi = rng.uniform(-10, 10, 2)
        num = np.linalg.det(np.asarray(f(*par, *phi), float))
        assert num == pytest.approx(g(*par), rel=1e-6)


# --- area rule --------------------------------------------------------------------


def _hand_closed_form(p, a, b):
    c = p.rho * p.I_s / (2 * p.w * (p.I_s + p.J))
    k = p.r * p.rho / (c * p.h)
    return k * np.array([np.cos(c * a) + np.cos(c * b) - np.cos(c * (a - b)) - 1,
                         np.sin(c * a) - np.sin(c * b) - np.sin(c * (a - b))])


@pytest.mark.parametrize("a, b, J", [(7 * np.pi, 6 * np.pi, 5.0), (3.0, 11.0, 0.5), (40.0, 2.0, 0.0)])
@pytest.mark.ledger("ohsawa", "(18)", "Example 5.1", "Fig. 5", ids="3.0-11.0-0.5")
def test_area_rule_three_ways(a, b, J):
    p = model.SpheroParameters.paper(J=J)
    loop = holonomy.rectangle_loop(a, b)
    want = _hand_closed_form(p, a, b)
    np.testing.assert_allclose(geo.area_rule_rectangle([a, b], p.as_array()), want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(holonomy.stokes_displacement(p, loop), want, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(holonomy.traverse(p, loop)["displacement"], want, rtol=1e-8, atol=1e-9)


@pytest.mark.ledger("ohsawa", "Example 5.1")
def test_printed_example51_formula_differs_exactly_by_the_spurious_term():
    diff = sp.simplify(cv.area_rule_rectangle()
                       - printed.example51_closed_form().subs({printed.alpha: cv.alpha, printed.beta: cv.beta}))
    c = printed.c()
    assert diff[0] == 0
    assert sp.simplify(diff[1] - d.r * d.rho / (c * d.h)) == 0


def test_stokes_handles_non_rectangular_and_clockwise_loops():
    p = PAPER
    diamond = holonomy.diamond_loop(5.0, 9.0)           # clockwise in the (phi1, phi2) plane
    np.testing.assert_allclose(holonomy.stokes_displacement(p, diamond),
                               holonomy.traverse(p, diamond)["displacement"], rtol=1e-8, atol=1e-10)


def test_open_loops_and_bad_warp_are_rejected():
    with pytest.raises(ValueError, match=r"loop is not closed: first corner \[0.0, 0.0\] != last corner \[1.0, 0.0\]"):
        holonomy.traverse(PAPER, [[0, 0], [1, 0], [1, 1], [1, 0]])
    with pytest.raises(ValueError, match="warp = 1.5 is out of range"):
        holonomy.traverse(PAPER, holonomy.rectangle_loop(1, 1), warp=1.5)


# --- rotational holonomy ----------------------------------------------------------


def test_rkmk4_is_fourth_order_and_stays_on_so3():
    """A genuinely time-dependent omega: RKMK4 against a tight quaternion DOP853 reference."""
    p = PAPER.as_array()
    u = model.slalom_control()

    def f(t, R, y):
        return gen.angular_velocity(y, u(t), p), u(t)

    ref = model.simulate(PAPER, u, T=8.0, n_samples=2)
    errs = []
    for n in (40, 80, 160):
        _, R, y = liegroup.rkmk4(f, (0.0, 8.0), np.eye(3), np.zeros(2), n)
        errs.append(np.max(np.abs(R[-1] - ref.R[-1])))
        assert np.max(np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3))) < 1e-13
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.6), (errs, orders)


def test_fig6_holonomy_equals_the_product_of_printed_exponentials():
    a, b = np.pi, 1.5 * np.pi
    tr = holonomy.traverse(PAPER, holonomy.diamond_loop(a, b))
    E = [expm(so3.hat(np.asarray(sp.lambdify([printed.alpha, printed.beta, *d.PARAMETER_ORDER], v)(
        a, b, *PAPER.as_array()), float).ravel())) for v in printed.fig6_holonomy_factors()]
    np.testing.assert_allclose(tr["R_T"], E[3] @ E[2] @ E[1] @ E[0], atol=1e-12)


def test_holonomy_does_not_depend_on_the_time_parametrization():
    loop = holonomy.rectangle_loop(4.0, 7.0)
    a = holonomy.traverse(PAPER, loop)
    b = holonomy.traverse(PAPER, loop, warp=0.8, steps_per_unit_time=80)
    np.testing.assert_allclose(b["R_T"], a["R_T"], atol=1e-9)
    np.testing.assert_allclose(b["displacement"], a["displacement"], atol=1e-9)


def test_holonomy_traversal_ends_on_the_last_corner_with_any_warp():
    """phi' = u integrates exactly under RKMK4 (Simpson's rule on each step), and the warp's
    cos(2 pi tau) sums to zero over an edge's equally spaced steps, so every traversal ends on the
    loop's last corner to rounding, and ``phi_end_error`` reports that end (mutation testing, issue 10
    item 7: the reported error was read one step before the end, and no test read it)."""
    loop = holonomy.rectangle_loop(4.0, 7.0)
    for warp in (0.0, 0.8):
        tr = holonomy.traverse(PAPER, loop, warp=warp)
        assert np.ptp(tr["phi"][:, 0]) > 3.9 and np.ptp(tr["phi"][:, 1]) > 6.9      # the wheels went round
        np.testing.assert_allclose(tr["phi"][-1], loop[-1], rtol=0, atol=1e-12)
        assert tr["phi_end_error"] < 1e-12, tr["phi_end_error"]


def test_holonomy_displacement_does_not_depend_on_the_start():
    """(9) does not involve x: a loop started at x0 = (3, -2) moves the ball by the same displacement as from
    the origin, and ends at x0 plus it (mutation testing, issue 10 item 7: from the origin, the default, the
    end point and the displacement coincide, so a sum in place of the difference went unseen)."""
    loop = holonomy.rectangle_loop(2.0, 3.0)
    home = holonomy.traverse(PAPER, loop)
    away = holonomy.traverse(PAPER, loop, x0=(3.0, -2.0))
    assert np.linalg.norm(home["displacement"]) > 0.01
    np.testing.assert_allclose(away["displacement"], home["displacement"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(away["x"][-1], np.array([3.0, -2.0]) + home["displacement"], rtol=0, atol=1e-12)


def test_holonomy_traversal_attitudes_at_every_output_time_by_dop853():
    """The whole attitude history of a traversal, not only its end: (9) integrated edge by edge as a
    12-dimensional ODE (R' = hat(w) R, x' = v, flattened) by SciPy's DOP853 at the traversal's own
    output times agrees with RKMK4's R and x at every one of them, one attitude per time (mutation
    testing, issue 10 item 7: a history that dropped an attitude per edge, misaligned with t, went unseen;
    the other tests read R_T only)."""
    p = PAPER.as_array()
    loop = holonomy.rectangle_loop(2.0, 3.0)
    tr = holonomy.traverse(PAPER, loop, steps_per_unit_time=80)
    assert len(tr["R"]) == len(tr["t"]) == len(tr["x"])
    R, x, t_start = np.eye(3), np.zeros(2), 0.0
    for k in range(len(loop) - 1):
        dphi = loop[k + 1] - loop[k]
        duration = float(np.sum(np.abs(dphi)))
        u = dphi / duration

        def rhs(t, z):
            phi = loop[k] + (t - t_start) * u
            w, v = gen.angular_velocity(phi, u, p), gen.center_velocity(phi, u, p)
            return np.r_[(so3.hat(w) @ z[:9].reshape(3, 3)).ravel(), v]

        on = (tr["t"] > t_start + 1e-12) & (tr["t"] <= t_start + duration + 1e-12)
        sol = solve_ivp(rhs, (t_start, t_start + duration), np.r_[R.ravel(), x], method="DOP853",
                        t_eval=tr["t"][on], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(sol.y[:9].T.reshape(-1, 3, 3), tr["R"][on], rtol=0, atol=1e-8)
        np.testing.assert_allclose(sol.y[9:].T, tr["x"][on], rtol=0, atol=1e-8)
        R, x, t_start = sol.y[:9, -1].reshape(3, 3), sol.y[9:, -1], t_start + duration
    assert np.linalg.norm(tr["R_T"] - np.eye(3)) > 0.1               # the loop turned the ball


@pytest.mark.parametrize("J_over_Is, angle", [(5.0, 0.0), (5.5, np.pi * 0.3 / 0.75), (3.0, 0.0)])
def test_beta_two_pi_over_c_pure_rotation(J_over_Is, angle):
    """x(T) = x(0) always; R_T = identity for integer J/I_s, exp(-alpha rho/h e1^) for J/I_s = k + 1/2."""
    p = model.SpheroParameters.paper(J=J_over_Is)
    tr = holonomy.traverse(p, holonomy.diamond_loop(np.pi, 2 * np.pi / p.c), steps_per_unit_time=2.0)
    assert np.linalg.norm(tr["displacement"]) < 1e-9
    got, axis = holonomy.rotation_angle_axis(tr["R_T"])
    assert got == pytest.approx(angle, abs=1e-9)
    if angle:
        np.testing.assert_allclose(axis, [-1, 0, 0], atol=1e-9)


@pytest.mark.ledger("ohsawa", "(21)", "Fig. 6")
def test_holonomy_matches_quaternion_integration_of_the_kinematics():
    """Traverse with the piecewise-constant control (21) through the generic DOP853 quaternion simulator."""
    a, b = np.pi, 1.5 * np.pi
    edges = [(a, (0.5, 0.5)), (b, (0.5, -0.5)), (a, (-0.5, -0.5)), (b, (-0.5, 0.5))]
    R, phi, x = np.eye(3), np.zeros(2), np.zeros(2)
    for T, u in edges:
        tr = model.simulate(PAPER, model.constant_control(*u), T=T, n_samples=2, phi0=phi, x0=x,
                            quat0=so3.rot_to_quat(R)[()])
        R, phi, x = tr.R[-1], tr.phi[-1], tr.x[-1]
    ref = holonomy.traverse(PAPER, holonomy.diamond_loop(a, b))
    np.testing.assert_allclose(R, ref["R_T"], atol=1e-8)
    np.testing.assert_allclose(x, ref["x"][-1], atol=1e-8)


@pytest.mark.ledger("ohsawa", "Theorem 4.1")
def test_composed_loops_reach_the_stored_target():
    """Constructive controllability: the stored loop sizes reach (R*, x*) under an independent simulation."""
    from rollingrobots import paths

    steer = paths.load_json("ohsawa_steering.json")
    R_star = so3.expm_so3(steer["R_target_rotation_vector"])
    sizes, resid = holonomy.steer_by_loops(PAPER, steer["x_target"], R_star, guess=steer["warm_start"])
    assert resid < 1e-8
    # replay the three loops with the quaternion DOP853 simulator, edge by edge
    R, phi, x = np.eye(3), np.zeros(2), np.zeros(2)
    loops = [holonomy.rectangle_loop(*sizes[:2]), holonomy.diamond_loop(*sizes[2:4]), holonomy.rectangle_loop(*sizes[4:])]
    for corners in loops:
        for k in range(4):
            dphi = corners[k + 1] - corners[k]
            T = float(np.sum(np.abs(dphi)))
            tr = model.simulate(PAPER, model.constant_control(*(dphi / T)), T=T, n_samples=2, phi0=phi, x0=x,
                                quat0=so3.rot_to_quat(R)[()])
            R, phi, x = tr.R[-1], tr.phi[-1], tr.x[-1]
    np.testing.assert_allclose(x, steer["x_target"], atol=1e-6)
    np.testing.assert_allclose(R, R_star, atol=1e-6)
    # 5 equations, 6 sizes: the rule holds b3 at its guess value, so the root is isolated.  From a guess
    # 1e-3 away on the five free sizes the solve returns to the same sizes, within what the certificate
    # bounds (|J^-1| |F|), not merely to a nearby member of the curve of solutions
    assert sizes[5] == steer["warm_start"][5] == steer["cold_guess"][5]
    moved = np.asarray(steer["warm_start"]) + np.r_[1e-3 * np.ones(5), 0.0]
    again, resid2 = holonomy.steer_by_loops(PAPER, steer["x_target"], R_star, guess=moved)
    assert resid2 < 1e-12 and again[5] == sizes[5]
    cert = holonomy.steering_certificate(PAPER, steer["x_target"], R_star, again)
    assert 10 < cert["jacobian_inverse_norm"] < 100          # regular: the root is isolated
    # each within the Newton bound of the root (at most 1e-10, tests/expected/ohsawa_geometry.json)
    assert np.max(np.abs(again - sizes)) < 1e-10 + cert["newton_bound"]
    with pytest.raises(ValueError, match="fixed = 6 is out of range"):
        holonomy.steer_by_loops(PAPER, steer["x_target"], R_star, guess=moved, fixed=6)


def test_area_rule_closed_form_keeps_its_digits_for_a_wide_track():
    """Issue 10 item 6: ``ohsawa-fig5 --set w=1e9``.  The sum form of Example 5.1 cancels to 0 for
    x_1 (c ~ 2e-11); the product form (G.10) must agree with the Lie-group integration of (9),
    which shares no code with either closed form."""
    from rollingrobots import catalogue

    n = catalogue.reproduce("ohsawa-fig5", fast=True, w=1e9).numbers
    ode, closed = np.array(n["displacement_ode"]), np.array(n["displacement_closed_form"])
    assert abs(ode[0]) > 1e-9                                  # the centre did move
    assert closed[0] == pytest.approx(ode[0], rel=1e-6)
    assert abs(closed[1] - ode[1]) < 1e-12


def test_area_rule_product_form_equals_the_derived_sum_form():
    from rollingrobots.sphero import curvature as cv

    _, same = cv.area_rule_product()
    assert same
    # and the numeric product form against the generated sum form where both are accurate
    from rollingrobots.generated import sphero_geometry as geo

    for a_, b_ in ((7 * np.pi, 6 * np.pi), (1.3, -4.2), (30.0, 2.0)):
        np.testing.assert_allclose(holonomy.area_rule_rectangle_stable(PAPER, a_, b_),
                                   geo.area_rule_rectangle([a_, b_], PAPER.as_array()), atol=1e-12)


@pytest.mark.parametrize("JI", [0.25, 2.7, 5.5])
def test_pure_rotation_closed_form_against_integration(JI):
    """(G.11) against RKMK4 integration of (19) along the loop (21) with beta = 2 pi / c (the
    integration uses the generated connection, not the closed form)."""
    q = model.SpheroParameters.paper(J=JI)
    tr = holonomy.traverse(q, holonomy.diamond_loop(np.pi, 2 * np.pi / q.c), steps_per_unit_time=2.0)
    np.testing.assert_allclose(tr["R_T"], holonomy.pure_rotation_holonomy(q, np.pi), atol=1e-9)


def test_pure_rotation_is_trivial_exactly_in_the_stated_cases():
    """The chapter's statement after (G.11): identity iff J/I_s integer, or a in 2 pi Z, or
    a in pi + 2 pi Z with 2 J/I_s integer (a = alpha rho / (2h); alpha = 5 pi gives a = pi)."""
    eye = np.eye(3)
    assert np.allclose(holonomy.pure_rotation_holonomy(model.SpheroParameters.paper(J=3.0), np.pi), eye)
    assert np.allclose(holonomy.pure_rotation_holonomy(model.SpheroParameters.paper(J=5.5), 5 * np.pi), eye)
    assert np.allclose(holonomy.pure_rotation_holonomy(model.SpheroParameters.paper(J=2.25), 10 * np.pi), eye)
    assert not np.allclose(holonomy.pure_rotation_holonomy(model.SpheroParameters.paper(J=5.5), np.pi), eye)
    assert not np.allclose(holonomy.pure_rotation_holonomy(model.SpheroParameters.paper(J=2.25), 5 * np.pi), eye)


def test_horizontal_bracket_X12_is_minus_the_curvature():
    import sympy as sp

    from rollingrobots.sphero import curvature as cv

    shape, g = cv.horizontal_brackets(2)["12"]
    B_so3, B_R2 = cv.local_curvature()
    assert shape.is_zero_matrix
    assert sp.simplify(g + sp.Matrix.vstack(B_so3, B_R2)).is_zero_matrix


def test_to_paper_substitutes_c_and_psi_and_changes_nothing():
    import sympy as sp

    from rollingrobots.sphero import curvature as cv
    from rollingrobots.sphero import notation as N

    B = cv.local_curvature()[1]
    out = N.to_paper(B)
    assert N.C in out.free_symbols and N.PSI in out.free_symbols and d.I_s not in out.free_symbols
    assert sp.simplify(N.from_paper(out) - B).is_zero_matrix


def test_named_larc_closed_form_is_the_closed_form(rng):
    """(G.7) displays the closed form with its polynomial factor named P: substituting P back gives
    the closed form, checked at random parameters (plain floats, not SymPy's simplification)."""
    named, P_poly = cv.larc_determinant_closed_form(named=True)
    P_sym = sp.Symbol("P", positive=True)
    assert P_sym in named.free_symbols and P_sym not in cv.larc_determinant_closed_form().free_symbols
    whole = sp.lambdify(list(d.PARAMETER_ORDER), cv.larc_determinant_closed_form(), "math")
    in_P = sp.lambdify([*d.PARAMETER_ORDER, P_sym], named, "math")
    poly = sp.lambdify(list(d.PARAMETER_ORDER), P_poly, "math")
    for _ in range(5):
        par = rng.uniform(0.3, 2.0, 6)
        assert in_P(*par, poly(*par)) == pytest.approx(whole(*par), rel=1e-12)


def test_holonomy_input_refuses_a_loop_with_one_zero_length_edge():
    # one repeated corner in an otherwise proper loop: the holonomy of an edge needs a direction
    square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.0, 0.0)]
    assert holonomy.validate_loop(square).shape == (5, 2)
    with pytest.raises(ValueError, match="repeated corner"):
        holonomy.validate_loop(square[:2] + [(1.0, 0.0)] + square[2:])


# --- the side-by-side traversal (the steering solve's finite differences) against the one-loop path


def test_batched_rkmk4_equals_rkmk4_problem_by_problem():
    """rkmk4_batch on three problems with their own spans and starts is rkmk4 on each (same steps)."""
    p = PAPER.as_array()
    rates = np.array([[0.6, -0.4], [-0.2, 0.9], [0.5, 0.5]])
    t0, t1 = np.array([0.0, 1.5, -2.0]), np.array([2.0, 2.5, 1.0])
    R0 = so3.expm_so3([[0.1, 0.2, 0.3], [0.0, 0.0, 0.0], [-1.0, 0.5, 2.0]])
    y0 = np.array([[0.1, 0.2], [1.0, -1.0], [0.0, 3.0]])
    fb = lambda t, R, y: (gen.angular_velocity(y, rates * np.cos(t)[:, None], p), rates * np.cos(t)[:, None])
    tb, Rb, yb = liegroup.rkmk4_batch(fb, t0, t1, R0, y0, 7)
    for b in range(3):
        f = lambda t, R, y: (gen.angular_velocity(y, rates[b] * np.cos(t), p), rates[b] * np.cos(t))
        t, R, y = liegroup.rkmk4(f, (t0[b], t1[b]), R0[b], y0[b], 7)
        np.testing.assert_allclose(tb[:, b], t, rtol=0, atol=1e-15)
        np.testing.assert_allclose(Rb[:, b], R, rtol=0, atol=1e-14)
        np.testing.assert_allclose(yb[:, b], y, rtol=0, atol=1e-14)
        assert np.linalg.norm(R[-1] - R0[b]) > 0.1                      # it did rotate
    with pytest.raises(ValueError, match="out of range"):
        liegroup.rkmk4_batch(fb, t1, t0, R0, y0, 7)


def test_traverse_ends_equals_traverse_loop_by_loop():
    """Loops of different sizes (so different step counts on some edges, grouped apart), a warp,
    and starts away from the identity: every end state is traverse's to rounding."""
    loops = np.stack([holonomy.rectangle_loop(2.0, 1.0), holonomy.rectangle_loop(2.0 + 1e-7, 1.0),
                      holonomy.diamond_loop(1.0, 3.0), holonomy.rectangle_loop(-1.5, 0.7)])
    R0 = so3.expm_so3([[0.0, 0.0, 0.0], [0.3, 0.0, -0.2], [0.0, 1.0, 0.0], [0.5, 0.5, 0.5]])
    x0 = np.array([[0.0, 0.0], [1.0, 2.0], [-1.0, 0.0], [0.0, 0.5]])
    for warp in (0.0, 0.6):
        R, x = holonomy.traverse_ends(PAPER, loops, steps_per_unit_time=6.0, warp=warp, R0=R0, x0=x0)
        for b in range(len(loops)):
            tr = holonomy.traverse(PAPER, loops[b], steps_per_unit_time=6.0, warp=warp, R0=R0[b], x0=x0[b])
            np.testing.assert_allclose(R[b], tr["R_T"], rtol=0, atol=1e-14)
            np.testing.assert_allclose(x[b], tr["x"][-1], rtol=0, atol=1e-14)
            assert np.linalg.norm(tr["R_T"] - R0[b]) > 1e-2
    with pytest.raises(ValueError, match="warp = 1.0 is out of range"):
        holonomy.traverse_ends(PAPER, loops, warp=1.0)


def test_batched_steering_residual_equals_the_one_loop_residual():
    """The residual the steering solve and its certificate evaluate side by side, at a point, at
    its finite-difference neighbours and at a row that skips the middle loop (a zero size), is
    the one-row residual through compose_loops, row by row."""
    from rollingrobots import paths

    steer = paths.load_json("ohsawa_steering.json")
    R_star = so3.expm_so3(steer["R_target_rotation_vector"])
    s = np.array([2.0, 1.5, 1.0, -1.2, -1.5, 1.0])
    S = np.stack([s, s + 1e-6 * np.eye(6)[0], s - 1e-6 * np.eye(6)[3], np.r_[s[:2], 0.0, s[3:]]])
    many = holonomy._steering_residuals(PAPER, np.asarray(steer["x_target"]), R_star)(S)
    one = holonomy._steering_residual(PAPER, np.asarray(steer["x_target"]), R_star)
    for row, val in zip(S, many):
        np.testing.assert_allclose(val, one(row), rtol=0, atol=1e-13)
    R, x = holonomy.compose_loops_ends(PAPER, S)
    R1, x1, runs = holonomy.compose_loops(PAPER, S[3])
    assert len(runs) == 2
    np.testing.assert_allclose(R[3], R1, rtol=0, atol=1e-14)
    np.testing.assert_allclose(x[3], x1, rtol=0, atol=1e-14)


def test_area_rule_from_the_generic_form_is_the_direct_integral_of_B():
    """area_rule_rectangle integrates K (cos, sin)(k (phi1 - phi2)) with K, k symbols and
    substitutes the values read off B^R2; the result is the very expression (structurally equal)
    that integrating B^R2 itself and simplifying gives."""
    _, B = cv.local_curvature()
    inner = sp.integrate(B, (d.phi2, 0, cv.beta))
    direct = sp.simplify(-sp.integrate(inner, (d.phi1, 0, cv.alpha)))
    assert cv.area_rule_rectangle() == direct


def test_generic_rank_of_the_span_matrix_is_sympys_simplifying_rank():
    """curvature._generic_rank (full rank at one exact rational point, else SymPy) gives
    M.rank(simplify=True) on [A_1 A_2 B], and falls back to SymPy for a matrix of lower rank."""
    M, rank = cv.span_in_g()
    assert rank == M.rank(simplify=True) == 3
    low = sp.Matrix.hstack(M[:, 0], M[:, 1], M[:, 0] + sp.cos(d.phi1) * M[:, 1])
    assert cv._generic_rank(low) == low.rank(simplify=True) == 2


def test_curvature_is_what_simplify_gives_of_the_structure_equation():
    """local_curvature factors the terms of Cartan's structure equation (factor_terms) where it
    called sp.simplify: the same expressions."""
    from rollingrobots import symbolic

    cf = d.connection_forms()
    A, AR = cf["A_so3"], cf["A_R2"]
    B_so3 = symbolic.cartan_curvature(A[:, 0], A[:, 1], d.phi1, d.phi2, symbolic.so3_structure_constants())
    B_R2 = symbolic.cartan_curvature(AR[:, 0], AR[:, 1], d.phi1, d.phi2)
    assert cv.local_curvature() == (sp.simplify(B_so3), sp.simplify(B_R2))


def test_larc_fraction_field_matrix_is_sympys_from_matrix():
    """curvature._fraction_field_matrix builds the DomainMatrix of the general LARC matrix over
    the very domain DomainMatrix.from_Matrix constructs, with equal entries, so the same det."""
    from sympy.polys.matrices import DomainMatrix

    psi = d.spin_constraint_solution()["psi"]
    C, S = sp.symbols("C S", real=True)
    M = cv.larc_matrix().subs({sp.cos(psi): C, sp.sin(psi): S})
    got, want = cv._fraction_field_matrix(M), DomainMatrix.from_Matrix(M)
    assert got.domain == want.domain and got.shape == want.shape
    assert got.to_Matrix() == want.to_Matrix()
    assert got.det() == want.det()
