"""Ohsawa Section 6 (seed 001): Pontryagin's equations, integrability, Theorem 6.1, Example 6.3."""

import numpy as np
import pytest
import sympy as sp

from rollingrobots.generated import sphero_optimal as gopt
from rollingrobots.sphero import derivation as d
from rollingrobots.sphero import extremals, model, optimal, printed
from rollingrobots.sphero.results import THM61_CASES

P = model.SpheroParameters.paper()
Z = list(optimal.Q) + list(optimal.P)


def _random_states(rng, n=15):
    return np.column_stack([rng.uniform(-20, 20, (n, 4)), rng.normal(0, 5, (n, 2)), rng.normal(0, 10, (n, 2))])


@pytest.mark.ledger("ohsawa", "(23)")
def test_generated_hamiltonian_and_control_match_printed(rng):
    H_pr = sp.lambdify([*Z, *d.PARAMETER_ORDER], printed.eq23())
    u_pr = sp.lambdify([*Z, *d.PARAMETER_ORDER], printed.u_star())
    for z in _random_states(rng):
        assert gopt.hamiltonian(z, P.as_array()) == pytest.approx(H_pr(*z, *P.as_array()), rel=1e-12)
        np.testing.assert_allclose(gopt.optimal_control(z, P.as_array()),
                                   np.asarray(u_pr(*z, *P.as_array()), float).ravel(), rtol=1e-12, atol=1e-12)


@pytest.mark.ledger("ohsawa", "(24)")
def test_canonical_rhs_matches_printed_24_except_the_xdot_sign(rng):
    rhs_pr = sp.lambdify([*Z, *d.PARAMETER_ORDER], printed.eq24())
    for z in _random_states(rng):
        got = gopt.canonical_rhs(z, P.as_array())
        want = np.asarray(rhs_pr(*z, *P.as_array()), float).ravel()
        np.testing.assert_allclose(got[[0, 1, 4, 5, 6, 7]], want[[0, 1, 4, 5, 6, 7]], rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(got[2:4], -want[2:4], rtol=1e-11, atol=1e-11)   # the erratum


def test_canonical_rhs_is_the_hamiltonian_vector_field_by_complex_step(rng):
    h = 1e-30
    for z in _random_states(rng, 5):
        grad = np.empty(8)
        for i in range(8):
            zc = z.astype(complex)
            zc[i] += 1j * h
            grad[i] = gopt.hamiltonian(zc, P.as_array()).imag / h
        np.testing.assert_allclose(gopt.canonical_rhs(z, P.as_array()), np.concatenate([grad[4:], -grad[:4]]),
                                   rtol=1e-12, atol=1e-12)


def test_canonical_jacobian_by_complex_step(rng):
    h = 1e-30
    z = _random_states(rng, 1)[0]
    J = np.empty((8, 8))
    for i in range(8):
        zc = z.astype(complex)
        zc[i] += 1j * h
        J[:, i] = gopt.canonical_rhs(zc, P.as_array()).imag / h
    np.testing.assert_allclose(gopt.canonical_jacobian(z, P.as_array()), J, rtol=1e-12, atol=1e-12)


@pytest.mark.ledger("ohsawa", "(23)")
def test_hamiltonian_is_half_the_squared_control(rng):
    for z in _random_states(rng, 5):
        u = gopt.optimal_control(z, P.as_array())
        assert gopt.hamiltonian(z, P.as_array()) == pytest.approx(0.5 * u @ u, rel=1e-12)


@pytest.mark.ledger("ohsawa", "(25)")
def test_involution():
    assert all(v == 0 for v in optimal.involution_brackets().values())


@pytest.mark.ledger("ohsawa", "(25)")
def test_first_integrals_conserved_along_extremals():
    t = np.linspace(0, 10, 101)
    z = extremals.integrate_extremal(P, THM61_CASES["oscillating"], t)
    F = extremals.first_integrals(P, z)
    for name, vals in F.items():
        assert np.max(np.abs(vals - vals[0])) < 1e-8 * max(1.0, abs(vals[0])), name


@pytest.mark.parametrize("case", ["oscillating", "rotating"])
@pytest.mark.ledger("ohsawa", "Theorem 6.1")
def test_theorem_61_closed_form_matches_integration_to_1e_9(case):
    t = np.linspace(0, 10, 401)
    ex = extremals.exact_extremal(P, THM61_CASES[case], t)
    num = extremals.integrate_extremal(P, THM61_CASES[case], t)
    assert ex["constants"]["case"] == case
    assert np.max(np.abs(ex["phi"] - num[:, :2])) < 1e-9
    assert np.max(np.abs(ex["x"] - num[:, 2:4])) < 1e-9


@pytest.mark.parametrize("case", ["oscillating", "rotating"])
@pytest.mark.ledger("ohsawa", "(31)")
def test_pendulum_equation_31_holds_along_the_solution(case):
    """vartheta from the elliptic formulas satisfies vartheta'^2 = 2(E + A cos vartheta); check by central differences."""
    k = extremals.pendulum_constants(P, THM61_CASES[case])
    t = np.linspace(0.5, 9.5, 50)
    eps = 1e-5
    vt, _ = extremals._vartheta(k, t)
    vdot = (extremals._vartheta(k, t + eps)[0] - extremals._vartheta(k, t - eps)[0]) / (2 * eps)
    np.testing.assert_allclose(vdot**2, 2 * (k["E"] + k["A"] * np.cos(vt)), rtol=1e-6, atol=1e-10)


def test_separatrix_motion_is_refused_not_computed():
    """E = A is the pendulum's separatrix (an infinite period), which the elliptic formulas of Sec. 6.4 do
    not cover: it is refused with E and A, as the class HypothesisError documents (mutation testing,
    issue 10 item 7: a guard testing E = -A instead went unseen)."""
    for E in (1.0, 1.0 + 1e-14):
        with pytest.raises(extremals.HypothesisError, match="separatrix motion"):
            extremals._vartheta({"E": E, "A": 1.0, "vartheta0": 0.3, "vartheta_dot0": 0.5}, np.linspace(0, 1, 5))


def test_failed_hypothesis_is_reported_not_computed():
    with pytest.raises(extremals.HypothesisError, match=r"a - 2\(sqrt H - sigma_1\) = -5.96 <= 0"):
        extremals.exact_extremal(P, THM61_CASES["hypothesis fails"], np.linspace(0, 1, 5))


def test_a_missing_entry_of_z0_is_refused_with_the_rule():
    """A None in z0 (a JSON null, say) is not a number: it is refused with the rule and the value it was
    given, as a NaN is, and not with NumPy's TypeError of an object array (mutation testing, issue 10
    item 7: z0 was not converted to floats before the check)."""
    z0 = [0.0, 0.0, 0.0, 0.0, 0.3, -0.2, None, 1.0]
    for call in (lambda: extremals.integrate_extremal(P, z0, np.linspace(0, 1, 3)),
                 lambda: extremals.pendulum_constants(P, z0)):
        with pytest.raises(ValueError, match=r"z0 must be 8 finite numbers .* got \[0.0, .*None, 1.0\]"):
            call()


@pytest.mark.parametrize("t", [[0.0, 0.5, 0.5, 1.0], [0.0, 1.0, 0.5], [0.1, 0.5, 1.0], [0.0], [[0.0, 1.0]]])
def test_exact_extremal_refuses_a_grid_that_is_not_strictly_increasing_from_0(t):
    """A repeated node, a decreasing one, a grid not starting at 0, a single node or a 2-D grid: each is
    refused with the rule (mutation testing, issue 10 item 7: the repeated node slipped through)."""
    with pytest.raises(ValueError, match="increasing 1-D grid starting at 0"):
        extremals.exact_extremal(P, THM61_CASES["oscillating"], np.array(t))


def test_multistart_skips_a_start_outside_theorem_61():
    """A start whose closed-form flow does not exist (the hypothesis of Theorem 6.1 fails there) is a
    failed start of the many-start search, not an error: alone, it yields no extremal (mutation testing,
    issue 10 item 7: the residual returned for such a start could be broken unseen)."""
    bad = np.asarray(THM61_CASES["hypothesis fails"], float)[4:]
    with pytest.raises(extremals.HypothesisError):
        extremals._endpoint_exact(P, bad, 10.0, np.zeros(4))
    assert extremals.find_extremals(P, n_starts=0, extra_guesses=[bad]) == []


@pytest.mark.ledger("ohsawa", "Example 6.3", "Fig. 7")
def test_example_63_least_cost_extremal_from_the_direct_transcription():
    direct = extremals.direct_transcription(P, N=30, n_starts=2)
    # the piecewise-constant controls sit at the midpoints of 30 equal intervals of [0, T = 10]
    np.testing.assert_allclose(direct["t_mid"], (np.arange(30) + 0.5) * 10 / 30, rtol=0, atol=1e-12)
    # and they are feasible: the wheels turn by phi_T, and (9) integrated by DOP853 under them (one
    # constant control per interval, edge to edge) ends at x_T
    U, dt = direct["u"], 10 / 30
    np.testing.assert_allclose(U.sum(axis=0) * dt, [10 * np.pi, 10 * np.pi], rtol=0, atol=1e-7)
    phi, x, q = np.zeros(2), np.zeros(2), (1.0, 0.0, 0.0, 0.0)
    for u in U:
        tr = model.simulate(P, model.constant_control(*u), T=dt, n_samples=2, phi0=phi, x0=x, quat0=q)
        phi, x, q = tr.phi[-1], tr.x[-1], tuple(tr.quat[-1])
    np.testing.assert_allclose(x, [1.0, 1.0], rtol=0, atol=1e-6)
    sol = extremals.shoot(P, direct["costate_guess"])
    assert sol["residual"] < 1e-9
    assert sol["cost"] <= direct["cost"]
    z = extremals.integrate_extremal(P, sol["z0"], np.linspace(0, 10, 3))
    np.testing.assert_allclose(z[-1, :4], [10 * np.pi, 10 * np.pi, 1, 1], atol=1e-9)
    assert extremals.pendulum_constants(P, sol["z0"])["case"] == "oscillating"


def test_costate_guess_of_the_direct_transcription_is_near_the_extremal():
    """The costate guess is fitted to the piecewise-constant optimum by u1 + u2 = 2 sigma_1 - (r rho / h)(p1 sin
    psi - p2 cos psi) along it (Sec. 6.2, psi = c (phi1 - phi2)): it lies within 1 % of the extremal's p and
    15 % of its gamma(0) that shooting certifies from it (measured: 0.6 % and 10 % at N = 30), and that
    extremal is the one of the mirror pair the controls are near, gamma1(0) - gamma2(0) = u1(0) - u2(0) of
    the same sign (mutation testing, issue 10 item 7: a wrong heading in the fit went unseen because the
    shooting converged anyway, to the mirror)."""
    direct = extremals.direct_transcription(P, N=30, n_starts=2)
    sol = extremals.shoot(P, direct["costate_guess"])
    guess, exact = direct["costate_guess"], sol["z0"][4:]
    assert np.max(np.abs(guess[2:] - exact[2:]) / np.abs(exact[2:])) < 0.01
    assert np.max(np.abs(guess[:2] - exact[:2]) / np.abs(exact[:2])) < 0.15
    U = direct["u"]
    assert np.sign(exact[0] - exact[1]) == np.sign(U[0, 0] - U[0, 1]) != 0


def test_direct_transcription_with_no_feasible_start_raises():
    """On one interval the wheel constraints fix the constant control, hence x(T): any other x_T is
    infeasible, and no start may be returned as an optimum (mutation testing, issue 10 item 7: an
    infeasible first start was accepted unseen)."""
    with pytest.raises(RuntimeError, match="no feasible optimum in 1 starts"):
        extremals.direct_transcription(P, N=1, x_T=(5.0, 5.0), n_starts=1)


def test_direct_transcription_jacobian_against_quadrature_of_15():
    """The analytic constraint Jacobian SLSQP is given equals central differences of x(T) computed
    independently: (15), x' = K (u1 + u2) (-sin psi, cos psi), by 20-node Gauss-Legendre quadrature on
    each interval (no closed form, so no cancellation where om = c (u1 - u2) is small).  Controls at
    random, with some intervals of om ~ 1e-7 and one of om = 0 (the closed form's series branches).
    Tolerance 1e-8: the differences' truncation (step 1e-5, ~1e-10) and rounding (1e-16 / 1e-5 ~ 1e-11)
    on entries of size ~0.1; the Jacobian's own series error is below 1e-13 relative."""
    N, T = 12, 10.0
    dt, c, K = T / N, P.c, P.r * P.rho / (2 * P.h)
    tau, wts = np.polynomial.legendre.leggauss(20)
    tau, wts = (tau + 1) * dt / 2, wts * dt / 2

    def x_quad(U):
        u1, u2 = U[:N], U[N:]
        om = c * (u1 - u2)
        psi0 = np.concatenate([[0.0], np.cumsum(om * dt)])[:-1]
        psi = psi0[:, None] + om[:, None] * tau
        return K * np.array([np.sum((u1 + u2) * (-np.sin(psi) @ wts)), np.sum((u1 + u2) * (np.cos(psi) @ wts))])

    rng = np.random.default_rng(3)
    U = np.pi + rng.normal(0, 4, 2 * N)
    U[N:N + 3] = U[:3] + np.array([1e-7, -3e-7, 0.0]) / c
    J = extremals._direct_endpoint_jacobian(U, N, dt, c, K)
    # the value's closed form (cos psi1 - cos psi0) / om cancels for small om: ~1e-16 / |om| = 1e-9 here
    np.testing.assert_allclose(extremals._direct_endpoint(U, N, dt, c, K), x_quad(U), rtol=0, atol=1e-8)
    h = 1e-5
    E = h * np.eye(2 * N)
    ref = np.column_stack([(x_quad(U + e) - x_quad(U - e)) / (2 * h) for e in E])
    assert np.max(np.abs(ref)) > 0.05
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-8)


def test_multistart_at_other_wheel_angles_meets_them():
    """Example 6.3's search at wheel angles phi_T = (6 pi, 8 pi) instead of (10 pi, 10 pi), seeded by the
    direct transcription at those angles: the extremal found meets phi_T and x_T under the closed-form
    flow of Theorem 6.1 (the search's first stage uses it too, but not the DOP853 flow of the shooting that
    certifies the result), and is no dearer than the
    piecewise-constant optimum it was seeded from (mutation testing, issue 10 item 7: the search could
    have certified every extremal against the default angles; a start that reaches an extremal already
    found must not count it again)."""
    phi_T = (6 * np.pi, 8 * np.pi)
    direct = extremals.direct_transcription(P, N=30, n_starts=2, phi_T=phi_T)
    # a second start next to the first reaches the same extremal, and the search counts it once
    g = np.asarray(direct["costate_guess"])
    seen = []                                 # the progress callback: (starts done, starts, extremals found)
    found = extremals.find_extremals(P, n_starts=0, extra_guesses=[g, g * (1 + 1e-4)], phi_T=phi_T,
                                     progress=lambda *a: seen.append(a))
    assert len(found) == 1 and seen == [(1, 2, 1), (2, 2, 1)]
    sol = found[0]
    end = extremals.exact_extremal(P, sol["z0"], np.linspace(0.0, 10.0, 401))
    np.testing.assert_allclose([*end["phi"][-1], *end["x"][-1]], [*phi_T, 1.0, 1.0], rtol=0, atol=1e-7)
    assert sol["cost"] <= direct["cost"]


def test_random_starts_of_the_search_reach_extremals_that_meet_the_ends():
    """Example 6.3's random starts (gamma(0) about the mean wheel rate, p ~ N(0, 15^2)), not only the
    seeded ones: the extremals found from 8 of them are distinct, sorted by cost, and meet phi_T and x_T
    under the closed-form flow (mutation testing, issue 10 item 7: no test drew a random start)."""
    found = extremals.find_extremals(P, n_starts=8, seed=3)
    assert len(found) >= 1
    assert [f["cost"] for f in found] == sorted(f["cost"] for f in found)
    for f in found:
        end = extremals.exact_extremal(P, f["z0"], np.linspace(0.0, 10.0, 401))
        np.testing.assert_allclose([*end["phi"][-1], *end["x"][-1]], [10 * np.pi, 10 * np.pi, 1.0, 1.0],
                                   rtol=0, atol=1e-7)


def test_a_failed_integration_says_where_it_stopped(monkeypatch):
    """When DOP853 gives up, the error names the time reached and SciPy's reason.  No finite start with
    valid parameters has been found on which DOP853 fails, so SciPy's failure is simulated here: this
    checks the reporting only, not when a failure happens (mutation testing, issue 10 item 7)."""
    from types import SimpleNamespace

    failed = SimpleNamespace(success=False, t=np.array([0.0, 3.25]), message="Required step size is less than "
                             "spacing between numbers.")
    monkeypatch.setattr(extremals, "solve_ivp", lambda *a, **k: failed)
    with pytest.raises(RuntimeError, match=r"integration of \(24\) failed at t = 3.25: Required step size"):
        extremals.integrate_extremal(P, THM61_CASES["oscillating"], np.linspace(0.0, 10.0, 5))


def test_shooting_failure_raises_with_residual():
    with pytest.raises(RuntimeError, match="residual"):
        extremals.shoot(P, [0.0, 0.0, 0.0, 0.0], T=10.0, tol=1e-30)


def test_reduction_steps_of_sec_6_4_all_check():
    """Each step of (25)-(31) is derived from the derived canonical equations (24) and checked
    against its displayed closed form (exact or at random rational points to 30 digits)."""
    from rollingrobots.sphero import pendulum as pd

    for step in (pd.new_variables, pd.hamiltonian_26, pd.angle_equations, pd.energy_equation,
                 pd.half_angle_substitution, pd.center_quadrature):
        assert step()["ok"], step.__name__


def test_symbolic_E_A_match_the_numerical_pendulum_constants(rng):
    """The E, A of the SymPy half-angle substitution, evaluated, against extremals.pendulum_constants
    (a separate NumPy implementation of (31))."""
    from rollingrobots.sphero import notation as N
    from rollingrobots.sphero import pendulum as pd

    ha = pd.half_angle_substitution()
    for z0 in THM61_CASES["oscillating"], THM61_CASES["rotating"]:
        k = extremals.pendulum_constants(P, z0)
        vals = {N.C: P.c, pd.a: k["a"], pd.H: k["H"], pd.sigma1: k["sigma1"]}
        assert float(ha["E"].subs(vals)) == pytest.approx(k["E"], rel=1e-12)
        assert float(ha["A"].subs(vals)) == pytest.approx(k["A"], rel=1e-12)


@pytest.mark.parametrize("E, A", [(0.3, 0.8), (1.5, 0.4)])
def test_pendulum_families_solve_31_numerically(E, A):
    """The two families of pendulum_cases, evaluated with SciPy's ellipj (independent of the SymPy
    identities sn' = cn dn used to derive them), satisfy vartheta'^2 = 2(E + A cos vartheta)."""
    from scipy import special

    from rollingrobots.sphero import pendulum as pd

    case = "oscillating" if E < A else "rotating"
    fam = next(c for c in pd.pendulum_cases() if c["case"] == case)
    k2 = float(fam["k2"].subs({pd.E: E, pd.A: A}))
    lam = np.sqrt(float(fam["lambda2"].subs({pd.E: E, pd.A: A})))
    m = float(fam["m"].subs({pd.E: E, pd.A: A}))
    assert 0 < m < 1
    t = np.linspace(0.1, 3.0, 50)
    dt = 1e-6
    if case == "oscillating":
        vt = lambda tt: 2 * np.arcsin(np.sqrt(k2) * special.ellipj(lam * tt + 0.3, m)[0])
    else:
        vt = lambda tt: 2 * special.ellipj(lam * tt + 0.3, m)[3]          # vartheta / 2 = am
    vdot = (vt(t + dt) - vt(t - dt)) / (2 * dt)
    np.testing.assert_allclose(vdot**2, 2 * (E + A * np.cos(vt(t))), rtol=1e-6, atol=1e-8)


def test_named_half_angle_forms_are_the_derived_ones(rng):
    """(O.10) and (O.12) display the factored energy equation with its coefficients named L, U, M, N:
    with the coefficients substituted back they equal the derived forms, at random numbers."""
    from rollingrobots.sphero import notation as N
    from rollingrobots.sphero import pendulum as pd

    ha = pd.half_angle_substitution()
    back = {pd.L: ha["L"], pd.U: ha["U"], pd.M: ha["M"], pd.Nn: ha["N"]}
    for named, derived in ((ha["factored_named"], ha["factored"]),
                           (ha["general_K_named"], ha["general_K"])):
        assert {pd.L, pd.U, pd.M, pd.Nn} <= named.free_symbols
        for _ in range(5):
            vals = {N.C: rng.uniform(0.1, 1), pd.a: rng.uniform(1, 3), pd.H: rng.uniform(0.1, 1),
                    pd.sigma1: rng.normal(), pd.T: rng.normal(), pd.Tt: rng.normal(),
                    sp.Symbol("K", positive=True): rng.uniform(0.5, 2)}
            assert float(named.subs(back).subs(vals)) == pytest.approx(float(derived.subs(vals)),
                                                                       rel=1e-12)


@pytest.mark.ledger("ohsawa", "(23)", "(24)")
def test_registry_entry_integrability_reports_the_xdot_sign_and_the_involution():
    """``ohsawa-integrability`` through the registry (the chapter derives the same with the library's
    functions, so this is where CI runs the entry itself): u* and H agree with the printed (23); of the
    printed (24) exactly the two x' components differ (their sign, errata-ohsawa-eq24); the six brackets of
    F1..F4 vanish.  Shares optimal.pontryagin with the tests above; the expectations are the paper's
    claims and the erratum, not the code's output."""
    from rollingrobots import catalogue

    n = catalogue.reproduce("ohsawa-integrability", fast=True).numbers
    assert n["u_star_agrees"] is True and n["H_agrees_with_23"] is True
    assert n["eq24_components_differing"] == ["x1'", "x2'"]
    assert set(n["eq24_components_agreeing"]) == {"phi1'", "phi2'", "gamma1'", "gamma2'", "p1'", "p2'"}
    assert sorted(n["poisson_brackets"]) == ["{F1,F2}", "{F1,F3}", "{F1,F4}", "{F2,F3}", "{F2,F4}", "{F3,F4}"]
    assert set(n["poisson_brackets"].values()) == {"0"}


# --- second order: focal times of the free attitude, Morse index (sphero/conjugate.py) ---------

# 10-digit costates (gamma(0), p) of two extremals of the full multistart, polished by shooting:
# the least-cost one and the third cheapest (cost ~1312.77)
LEAST_COST = [3.4631181148, 25.9715163905, -66.0330390984, -66.0330390984]
THIRD = [16.3262576546, 13.9386296213, -95.0900084399, -18.6859113752]


@pytest.fixture(scope="module")
def third_extremal():
    return extremals.shoot(P, THIRD)["z0"]


def test_closed_form_connections_are_the_generated_ones_and_their_derivatives(rng):
    from rollingrobots.generated import sphero_kinematics as gkin
    from rollingrobots.sphero import conjugate

    pa = P.as_array()
    for phi in rng.uniform(-30, 30, (5, 2)):
        Aso, AR, dAso, dAR = conjugate._connections(phi, pa)
        np.testing.assert_allclose(Aso, gkin.connection_so3(phi, pa), rtol=0, atol=1e-14)
        np.testing.assert_allclose(AR, gkin.connection_r2(phi, pa), rtol=0, atol=1e-14)
        for k in range(2):     # complex step of the generated forms: exact to rounding
            ph = phi.astype(complex)
            ph[k] += 1e-30j
            np.testing.assert_allclose(dAso[k], gkin.connection_so3(ph, pa).imag / 1e-30, atol=1e-14)
            np.testing.assert_allclose(dAR[k], gkin.connection_r2(ph, pa).imag / 1e-30, atol=1e-14)


def test_full_field_at_mu_zero_is_the_generated_canonical_system_and_rotation(rng):
    from rollingrobots.generated import sphero_kinematics as gkin
    from rollingrobots.sphero import conjugate

    F, pa = conjugate.full_field(P), P.as_array()
    for z in _random_states(rng, 5):
        om, qd, Pd = F(0.0, np.eye(3), z[:4], np.concatenate([np.zeros(3), z[4:]]))
        rhs = gopt.canonical_rhs(z, pa)
        np.testing.assert_allclose(np.concatenate([qd, Pd[3:]]), rhs, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Pd[:3], 0.0, atol=0)              # mu stays 0
        np.testing.assert_allclose(om, gkin.angular_velocity(z[:2], gopt.optimal_control(z, pa), pa),
                                   rtol=1e-12, atol=1e-12)


def test_full_jacobian_matches_central_differences_of_the_full_field(rng):
    from rollingrobots import second_order as so
    from rollingrobots.sphero import conjugate

    F, Jf = conjugate.full_field(P), conjugate.full_jacobian(P)

    def flat(t, R, w):
        return np.concatenate([np.ravel(a) for a in F(t, R, w[:4], w[4:])])

    for z in _random_states(rng, 4):
        w = np.concatenate([z[:4], np.zeros(3), z[4:]])
        A = Jf(0.0, np.eye(3), w[:4], w[4:])
        fd = so._central_jacobian(flat, 0.0, np.eye(3), w, "right")
        # central differences at h ~ 6e-6 |z|: truncation and rounding ~1e-9 relative
        np.testing.assert_allclose(A, fd, rtol=0, atol=1e-6 * max(1.0, np.max(np.abs(A))))
    with pytest.raises(ValueError, match="mu = .* out of range"):
        Jf(0.0, np.eye(3), w[:4], np.concatenate([[1e-3, 0, 0], z[4:]]))


def test_compiled_system_is_the_full_field_and_jacobian_at_mu_zero(rng):
    """conjugate.compiled_system (what certify integrates) against the NumPy full_field and
    full_jacobian (generated (q, p) block): the same A, chart term included, to rounding, and
    the same fundamental matrix after DOP853 on [0, 2] (same steps: ~1e-12 of entries ~10)."""
    from rollingrobots import second_order as so
    from rollingrobots.so3 import hat
    from rollingrobots.sphero import conjugate

    F, Jf, C = conjugate.full_field(P), conjugate.full_jacobian(P), conjugate.compiled_system(P)
    for z in _random_states(rng, 4):
        w = np.concatenate([z[:4], np.zeros(3), z[4:]])
        A = Jf(0.0, np.eye(3), w[:4], w[4:]).copy()
        A[:3, :3] += hat(F(0.0, np.eye(3), w[:4], w[4:])[0])         # right-trivialised chart
        np.testing.assert_allclose(C.jacobian_at(w, np.eye(3)), A, rtol=0,
                                   atol=1e-13 * max(1.0, np.max(np.abs(A))))
    z0 = np.array(THM61_CASES["oscillating"])
    P0 = np.concatenate([np.zeros(3), z0[4:]])
    ref = so.jacobi_fields(F, z0[:4], P0, 2.0, jacobian=Jf, R0=np.eye(3), trivialisation="right")
    new = so.jacobi_fields(C, z0[:4], P0, 2.0, R0=np.eye(3), trivialisation="right")
    Phi = ref.fundamental(2.0)
    assert np.max(np.abs(Phi - np.eye(14))) > 1.0
    np.testing.assert_allclose(new.fundamental(2.0), Phi, rtol=0, atol=1e-9 * np.max(np.abs(Phi)))


def test_transcription_dynamics_are_the_generated_centre_velocity(rng):
    from rollingrobots.generated import sphero_kinematics as gkin
    from rollingrobots.sphero import conjugate

    node = conjugate._node_functions(*P.as_array())
    for x, u in zip(rng.uniform(-20, 20, (5, 4)), rng.normal(0, 5, (5, 2))):
        f = np.array(node(x, u, np.zeros(4))[0]).ravel()
        np.testing.assert_allclose(f[:2], u, atol=0)
        np.testing.assert_allclose(f[2:], gkin.center_velocity(x[:2], u, P.as_array()), rtol=1e-13,
                                   atol=1e-14)


def test_structured_reduced_hessian_is_casadis_trapezoidal_one(third_extremal):
    """The block assembly and the tangent basis of sphero/conjugate against the generic
    rollingrobots.reduced_hessian.trapezoidal (CasADi's exact Hessian, SVD null space)."""
    import casadi as ca
    from scipy.linalg import block_diag

    from rollingrobots import reduced_hessian as rh
    from rollingrobots.sphero import conjugate

    N = 16
    t = np.linspace(0.0, 10.0, N + 1)
    zt = extremals.integrate_extremal(P, third_extremal, t)
    U = gopt.optimal_control(zt, P.as_array())
    mine = conjugate.transcription_kkt(P, t, zt[:, :4], U)
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u", 2)
    k, psi = P.r * P.rho / (2 * P.h), P.c * (x[0] - x[1])
    f = ca.vertcat(u[0], u[1], -k * ca.sin(psi) * (u[0] + u[1]), k * ca.cos(psi) * (u[0] + u[1]))
    ref = rh.trapezoidal(f=f, L=(u[0] ** 2 + u[1] ** 2) / 2, x=x, u=u, t=t, X=zt[:, :4], U=U,
                         x_start=zt[0, :4], x_end=zt[-1, :4])
    order = np.concatenate([[4 * j + i for i in range(4)] + [4 * (N + 1) + 2 * j, 4 * (N + 1) + 2 * j + 1]
                            for j in range(N + 1)])
    H = ref["H_L"][np.ix_(order, order)]
    np.testing.assert_allclose(block_diag(*mine["blocks"]), H, rtol=0, atol=1e-10 * np.max(np.abs(H)))
    assert conjugate.reduced_hessian_index(P, third_extremal, N)["inertia"] == list(
        rh.inertia(ref["H_L"], ref["J_g"]))


def test_mapped_transcription_blocks_equal_the_node_by_node_ones_bitwise(third_extremal):
    """transcription_kkt evaluates CasADi's node function at all nodes in one mapped call: the
    Jacobians Df and the blocks of H_L are exactly (tolerance 0) those of one call a node (the
    assembly it replaced), with the same least-squares multipliers."""
    from rollingrobots.sphero import conjugate

    N = 20
    t = np.linspace(0.0, 10.0, N + 1)
    zt = extremals.integrate_extremal(P, third_extremal, t)
    U = gopt.optimal_control(zt, P.as_array())
    got = conjugate.transcription_kkt(P, t, zt[:, :4], U)
    node = conjugate._node_functions(*P.as_array())
    h, lam = np.diff(t), got["multipliers"][8:].reshape(N, 4)
    wt = np.zeros(N + 1)
    wt[:-1] += 0.5 * h
    wt[1:] += 0.5 * h
    for k in range(N + 1):
        assert np.array_equal(got["Df"][k], np.array(node(zt[k, :4], U[k], np.zeros(4))[1]))
        comb = np.zeros(4)
        if k > 0:
            comb += -0.5 * h[k - 1] * lam[k - 1]
        if k < N:
            comb += -0.5 * h[k] * lam[k]
        blk = np.array(node(zt[k, :4], U[k], comb)[2])
        blk[4:, 4:] += wt[k] * np.eye(2)
        assert np.array_equal(got["blocks"][k], blk), k


def test_focal_times_of_the_free_attitude_are_the_reduced_problems(third_extremal):
    """The whole problem on SO(3) x R^4 (attitude free at T) against the reduced (24) with fixed
    ends and the generated Jacobian only: backward (focal) and forward (conjugate) times agree,
    and the index is 1 both ways and by the reduced Hessian on two meshes."""
    from rollingrobots import second_order as so
    from rollingrobots.sphero import conjugate

    z0, pa = third_extremal, P.as_array()
    red = so.jacobi_fields(lambda t, x, q: np.split(gopt.canonical_rhs(np.concatenate([x, q]), pa), 2),
                           z0[:4], z0[4:], 10.0,
                           jacobian=lambda t, x, q: gopt.canonical_jacobian(np.concatenate([x, q]), pa))
    back = so.conjugate_times(red, end_projection=np.zeros((4, 4))).times
    fwd = so.conjugate_times(red).times
    cert = conjugate.certify(P, z0)
    assert len(back) == len(fwd) == 1
    np.testing.assert_allclose(cert["conjugate_times"], back, rtol=0, atol=1e-8)
    np.testing.assert_allclose(cert["conjugate_times_forward"], fwd, rtol=0, atol=1e-8)
    assert cert["morse_index"] == cert["morse_index_forward"] == 1
    assert [d["negative"] for d in cert["reduced_hessian"]] == [1, 1]
    assert cert["local_minimum"] is False
    assert 0.0 < cert["t_min"] < 10.0 and cert["legendre_min_eig"] == 1.0


def test_least_cost_extremal_is_a_local_minimum():
    from rollingrobots.sphero import conjugate

    z0 = extremals.shoot(P, LEAST_COST)["z0"]
    cert = conjugate.certify(P, z0)
    assert cert["conjugate_times"] == [] and cert["conjugate_times_forward"] == []
    assert cert["morse_index"] == 0 and cert["local_minimum"] is True
    assert [d["negative"] for d in cert["reduced_hessian"]] == [0, 0]
    curves = conjugate.jacobi_curves(P, z0)
    assert curves["t"].shape == curves["scaled_det"].shape == curves["sigma_min"].shape
    trusted = curves["t"] <= 10.0 - curves["t_min"]
    assert np.all(curves["sigma_min"][trusted] > 1e-8)       # SIGMA_TOL: no focal time there


def test_second_order_refuses_bad_input():
    from rollingrobots.sphero import conjugate

    with pytest.raises(ValueError, match=r"z0 = .* out of range"):
        conjugate.certify(P, [0.0] * 7)
    with pytest.raises(ValueError, match=r"N = 1 is out of range"):
        conjugate.reduced_hessian_index(P, [0.0, 0, 0, 0] + LEAST_COST, 1)
    with pytest.raises(TypeError, match="SpheroParameters"):
        conjugate.full_field({"r": 1.0})


@pytest.mark.parametrize("case", ["oscillating", "rotating"])
def test_multistart_endpoint_is_the_last_point_of_the_exact_extremal(case):
    """The multistart's endpoint (no theta, vartheta on the grid) is exact_extremal's last point:
    the same quadrature, bit for bit."""
    z0 = np.asarray(THM61_CASES[case], float)
    end = extremals._endpoint_exact(P, z0[4:], 10.0, z0[:4])
    full = extremals.exact_extremal(P, z0, np.linspace(0.0, 10.0, 401))
    np.testing.assert_array_equal(end, np.concatenate([full["phi"][-1], full["x"][-1]]))


def test_random_point_check_of_notation_evaluates_as_sympy_N_does():
    """notation._at_points (lambdified mpmath, 40 digits) against sp.N(subs, 30) on an
    expression with the trig functions, roots and parameters of the derivations, and _same's
    verdicts: true for an identity expand does not settle, false for a perturbed one."""
    import random

    from rollingrobots.sphero import notation as N

    e = (sp.sin(d.phi1 - d.phi2) ** 2 * d.rho / (d.w * (d.I_s + d.J)) + sp.sqrt(d.h) * sp.cos(d.phi1)
         - sp.atan(d.J / d.r))
    syms = sorted(e.free_symbols, key=str)
    rnd = random.Random(1)
    pts = [[sp.Rational(rnd.randint(11, 97), 37) for _ in syms] for _ in range(4)]
    got = N._at_points(e, syms, pts)
    want = [complex(sp.N(e.subs(dict(zip(syms, pt))), 30)) for pt in pts]
    np.testing.assert_allclose(got, want, rtol=1e-25, atol=0)
    ident = sp.sin(d.phi1 + d.phi2) - sp.sin(d.phi1) * sp.cos(d.phi2) - sp.cos(d.phi1) * sp.sin(d.phi2)
    assert sp.expand(ident) != 0 and N._same(ident, sp.Integer(0))
    assert not N._same(ident + 1e-6 * d.rho, sp.Integer(0))


def test_angle_equations_check_fails_for_a_wrong_closed_form(monkeypatch):
    """angle_equations compares the derived expressions with the claimed closed forms in raw
    terms (pendulum._raw); a wrong claim (theta' with sin for cos) is caught."""
    from rollingrobots.sphero import pendulum as pd

    raw = pd._raw
    monkeypatch.setattr(pd, "_raw", lambda e: raw(e.replace(sp.cos, sp.sin)))
    pd.angle_equations.cache_clear()
    try:
        assert not pd.angle_equations()["ok"]
    finally:
        monkeypatch.setattr(pd, "_raw", raw)
        pd.angle_equations.cache_clear()
    assert pd.angle_equations()["ok"]


def test_forward_search_evaluates_the_fields_once_a_time_and_finds_the_same(third_extremal):
    """conjugate._forward shares one evaluation of the Jacobi fields between M(t) and its column
    scales; the search is the one with two evaluations, to the last bit."""
    from rollingrobots import second_order as so
    from rollingrobots.sphero import conjugate

    flow = conjugate._flow(P, third_extremal, 10.0)
    n = flow.n

    def M(t):
        J = flow.fundamental(t)[:, n:]
        return np.vstack([J[3:n], J[n:n + 3]])

    def scale(t):
        return np.linalg.norm(flow.fundamental(t)[:, n:], axis=0)

    want = so.find_conjugate_times(M, flow.T, scale=scale, extra_times=flow.steps)
    got = conjugate._forward(flow)
    assert got.times == want.times and got.multiplicities == want.multiplicities
    np.testing.assert_array_equal(got.scaled_det, want.scaled_det)
    np.testing.assert_array_equal(got.sigma_min, want.sigma_min)


def test_derived_24_in_u_star_is_what_simplify_gives():
    """optimal.rhs_in_u_star (expand, then to_paper) is the chapter's former
    to_paper(simplify(rhs with gamma_i = u*_i + shift)), the same expressions entry by entry."""
    from rollingrobots.sphero.notation import to_paper

    U = sp.symbols(r"u_1^\\star u_2^\\star", real=True)
    rhs = optimal.pontryagin()["rhs"].subs(optimal.u_star_shift(U), simultaneous=True)
    old = to_paper(sp.simplify(rhs))
    assert optimal.rhs_in_u_star(U) == old
