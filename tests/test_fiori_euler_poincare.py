"""Fiori (seed 002), Sec. 3-4: the paper's route to the equations of motion (matrix calculus on so(3),
(85)-(105), (110)) against its printed formulas, against the book's independent Lagrange-d'Alembert
equations, and against predictions of Newton-Euler mechanics.

Tolerances: agreements between two exact formulas are asserted to 1e-10 relative (observed 1e-16 ..
1e-14); the central difference of the momenta (step 1e-5) to 1e-7; balances integrated along RKMK4 runs
(1e-3 s steps, Simpson quadrature) to 1e-9 absolute (observed 3e-12); the small-oscillation period,
measured from zero crossings at amplitude 1e-3 rad, to 1e-4 relative (amplitude corrections are 1e-6).
"""

import numpy as np
import pytest
from scipy.integrate import simpson

from rollingrobots import so3
from rollingrobots.yoke import euler_poincare as EP
from rollingrobots.yoke import inertia_operator as IO
from rollingrobots.yoke import invariants as INV
from rollingrobots.yoke import lagrange_dalembert as LD
from rollingrobots.yoke import lagrangian as Lg
from rollingrobots.yoke.simulate import simulate

P = Lg.YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)   # Sec. 5.2's values
K = (0.08, 0.02, 0.05)


def _random_state(rng):
    R = so3.expm_so3(rng.normal(size=3) * 2)
    return R, R.T @ [0, 0, 1.0], *rng.uniform(-np.pi, np.pi, 2), rng.normal(size=3), *rng.normal(size=2)


def _vec(a):
    return np.r_[a["Omega_S_dot"], a["theta_Y_ddot"], a["theta_P_ddot"]]


def test_ad_star_is_derived_from_its_definition(rng):
    assert EP.ad_star_rule() == EP.sp.zeros(3, 3)
    # and numerically: <[L, O], Psi> = <L, [O, Psi]> for random elements
    for _ in range(5):
        O, L, Psi = (Lg.hat(rng.normal(size=3)) for _ in range(3))
        assert np.trace((L @ O - O @ L).T @ Psi) == pytest.approx(np.trace(L.T @ (O @ Psi - Psi @ O)), abs=1e-12)


def test_printed_fiber_derivatives_87_to_95(rng):
    rows = {r["eq"]: r for r in EP.audit(P, rng, 20)}
    for eq, row in rows.items():
        if eq == "(94)":
            assert row["max_rel_error"] > 1e-3, "the printed third term of (94) is expected to differ (erratum)"
        else:
            assert row["max_rel_error"] < 1e-10, row


def test_paper_route_equals_lagrange_dalembert(rng):
    """(110) by matrix calculus vs the independent local-coordinate equations, with friction and torques."""
    worst = 0.0
    for _ in range(20):
        R, g, tY, tP, W, dY, dP = _random_state(rng)
        tau = tuple(rng.normal(size=2))
        a = _vec(LD.accelerations(P, R, tY, tP, W, dY, dP, K, tau))
        b = _vec(EP.accelerations(P, g, tY, tP, W, dY, dP, K, tau))
        worst = max(worst, np.max(np.abs(a - b)) / np.max(np.abs(a)))
    assert worst < 1e-10


def test_printed_105_with_J_Omega_is_wrong_but_harmless_at_rest(rng):
    """(102)/(105)/(110) print J Omega where the derivative of the momenta needs Jdot Omega (erratum)."""
    errs = []
    for _ in range(10):
        R, g, tY, tP, W, dY, dP = _random_state(rng)
        a = _vec(LD.accelerations(P, R, tY, tP, W, dY, dP, K))
        c = _vec(EP.accelerations(P, g, tY, tP, W, dY, dP, K, as_printed=True))
        errs.append(np.max(np.abs(a - c)) / np.max(np.abs(a)))
    assert min(errs) > 1e-3
    R, g, tY, tP, *_ = _random_state(rng)                 # at rest both terms vanish
    a = _vec(LD.accelerations(P, R, tY, tP, np.zeros(3), 0.0, 0.0))
    c = _vec(EP.accelerations(P, g, tY, tP, np.zeros(3), 0.0, 0.0, as_printed=True))
    assert np.max(np.abs(a - c)) < 1e-10 * np.max(np.abs(a))


def test_operator_rate_is_the_time_derivative_of_the_momenta(rng):
    """d/dt lambda along the motion (central difference) = J x' + Jdot x."""
    from rollingrobots.generated import yoke_euler_poincare as gen

    par = P.as_array()
    for _ in range(5):
        R, g, tY, tP, W, dY, dP = _random_state(rng)
        a = _vec(LD.accelerations(P, R, tY, tP, W, dY, dP))
        st = np.r_[g, tY, tP, W, dY, dP]
        st_dot = np.r_[-np.cross(W, g), dY, dP, a]          # gamma' = -Omega_S gamma
        h = 1e-5
        fd = (gen.momenta(st + h * st_dot, par) - gen.momenta(st - h * st_dot, par)) / (2 * h)
        exact = gen.inertia_operator(st, par) @ a + gen.operator_rate(st, par)
        assert np.max(np.abs(fd - exact)) < 1e-7 * np.max(np.abs(exact))


def test_generated_operator_equals_the_printed_99_and_gives_the_kinetic_energy(rng):
    from rollingrobots.generated import yoke_euler_poincare as gen

    for _ in range(10):
        R, g, tY, tP, W, dY, dP = _random_state(rng)
        st = np.r_[g, tY, tP, W, dY, dP]
        J = gen.inertia_operator(st, P.as_array())
        J99 = IO.linear_map_matrix(IO.blocks(P, g, tY, tP))          # the transcription of (98)-(99)
        assert np.max(np.abs(J - J99)) < 1e-13 * np.max(np.abs(J))
        x = np.r_[W, dY, dP]
        U = P.m_P * P.g * g @ (Lg.rot_x(tY) @ Lg.rot_y(tP) @ P.c_P)
        kinetic = LD.energy(P, R, tY, tP, W, dY, dP) - U
        assert x @ J @ x == pytest.approx(kinetic, rel=1e-12)         # k_c = tr(Omega^T J Omega)/2 = x.J x


def test_equilibria_106_to_108(rng):
    """(108): at rest with R_S R_Y R_P e_z = +-e_z nothing accelerates (both routes, any heading); the
    printed (107) vanishes there; a holding torque breaks the equilibrium (zero holding torques, Sec. 4.3)."""
    for _ in range(5):
        tY, tP, alpha = rng.uniform(-np.pi, np.pi, 3)
        Q = Lg.rot_x(tY) @ Lg.rot_y(tP)
        Rz = so3.expm_so3([0, 0, alpha])
        for up in (False, True):
            RS = (Lg.rot_x(np.pi) if up else np.eye(3)) @ Rz @ Q.T
            assert RS @ Q @ [0, 0, 1.0] == pytest.approx([0, 0, -1.0 if up else 1.0], abs=1e-12)
            g = RS.T @ [0, 0, 1.0]
            for acc in (LD.accelerations(P, RS, tY, tP, np.zeros(3), 0.0, 0.0),
                        EP.accelerations(P, g, tY, tP, np.zeros(3), 0.0, 0.0)):
                assert np.max(np.abs(_vec(acc))) < 1e-12
            ez = np.array([0, 0, 1.0])
            M107 = RS.T @ np.outer(ez, ez) @ (Q.T)
            assert np.max(np.abs(M107 - M107.T)) < 1e-12              # sigma(...) = 0
            held = _vec(EP.accelerations(P, g, tY, tP, np.zeros(3), 0.0, 0.0, tau=(0.05, 0.0)))
            assert np.max(np.abs(held)) > 1e-3
        # away from (108) the printed (107) does not vanish and the robot accelerates
        RS = so3.expm_so3(rng.normal(size=3))
        M107 = RS.T @ np.outer([0, 0, 1.0], [0, 0, 1.0]) @ Q.T
        if abs((RS @ Q @ [0, 0, 1.0])[2]) < 0.99:
            assert np.max(np.abs(M107 - M107.T)) > 1e-3
            assert np.max(np.abs(_vec(EP.accelerations(P, RS.T @ [0, 0, 1.0], tY, tP, np.zeros(3), 0.0, 0.0)))) > 1e-3


def _balance_error(s, k_S):
    Ls, rates = zip(*(INV.contact_angular_momentum(P, s["R_S"][i], s["theta_Y"][i], s["theta_P"][i], s["omega_S"][i],
                                                   s["theta_Y_dot"][i], s["theta_P_dot"][i], k_S)
                      for i in range(len(s["t"]))))
    Ls, rates = np.array(Ls), np.array(rates)
    return np.max(np.abs(Ls[-1] - Ls[0] - simpson(rates, x=s["t"], axis=0))), np.max(np.abs(Ls[-1] - Ls[0]))


def test_contact_angular_momentum_balance_along_a_3d_run_with_motors_and_friction():
    """Newton-Euler about the moving contact point (rollingrobots.yoke.invariants), independent of both
    Lagrangian routes, holds along the Lagrange-d'Alembert solution; motor torques are internal."""
    s = simulate(P, so3.expm_so3([0.3, -0.2, 0.1]), 0.2, 0.5, (0.1, -0.3, 0.2), 0.5, -0.4, T=2.0, n_steps=2000, k=K,
                 tau=lambda t: (0.5, -0.2))
    err, change = _balance_error(s, K[0])
    assert err < 1e-9 and change > 0.1


def test_no_slip_and_group_structure_along_a_run():
    s = simulate(P, so3.expm_so3([0.3, -0.2, 0.1]), 0.2, 0.5, (0.1, -0.3, 0.2), 0.5, -0.4, T=1.0, n_steps=1000, k=K,
                 tau=lambda t: (0.5, -0.2))
    t, q, R, W = s["t"], s["q"], s["R_S"], s["omega_S"]
    # the contact point of the shell is at rest: q' + (R_S omega) x (-r e_z) = 0 (q' by central differences)
    qdot = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    w_world = np.einsum("nij,nj->ni", R, W)[1:-1]
    slip = qdot + np.cross(w_world, [0, 0, -P.r])
    assert np.max(np.abs(slip)) < 1e-5 * np.max(np.abs(qdot))      # central-difference error O(dt^2)
    assert np.max(np.abs(q[:, 2] - P.r)) == 0.0
    assert np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))) < 1e-12
    assert np.min(np.linalg.det(R)) == pytest.approx(1.0, abs=1e-12)


def test_planar_small_oscillation_period():
    """Simulation 1's motion (pendulum tilted about y, yoke at 0) is planar; linearized about the hanging
    equilibrium by hand in (phi, psi) = (shell angle about y, pendulum's absolute angle, x = r phi):
    T = (m_R r^2 + I_S + I_Y) phi'^2/2 - m_P r l/2 phi' psi' + m_P l^2/3 psi'^2/2, U = m_P g l/2 psi^2/2,
    (I_S = 2 m_S r^2/3, I_Y = (m_b/2 + m_h/6) h^2 about y), so omega^2 = (m_P g l/2) M_11 / det M."""
    M11 = P.m_R * P.r**2 + 2 * P.m_S * P.r**2 / 3 + (P.m_b / 2 + P.m_h / 6) * P.h**2
    M12, M22 = -P.m_P * P.r * P.l / 2, P.m_P * P.l**2 / 3
    omega = np.sqrt(P.m_P * P.g * P.l / 2 * M11 / (M11 * M22 - M12**2))
    s = simulate(P, np.eye(3), 0.0, 1e-3, T=4.0, n_steps=4000)
    assert np.max(np.abs(s["q"][:, 1])) == 0.0 and np.max(np.abs(s["theta_Y"])) == 0.0     # planar
    v = s["theta_P_dot"]
    i = np.nonzero(np.sign(v[1:]) != np.sign(v[:-1]))[0]
    i = i[np.abs(v[i]) + np.abs(v[i + 1]) > 0]
    tc = s["t"][i] - v[i] * (s["t"][i + 1] - s["t"][i]) / (v[i + 1] - v[i])
    period = 2 * np.mean(np.diff(tc))
    assert period == pytest.approx(2 * np.pi / omega, rel=1e-4)


def test_both_derivations_give_the_same_run():
    """RKMK4 with the paper's (110) and with the Lagrange-d'Alembert equations: one trajectory."""
    runs = [simulate(P, so3.expm_so3([0.3, -0.2, 0.1]), 0.2, 0.5, (0.1, -0.3, 0.2), 0.5, -0.4, T=1.0, n_steps=500,
                     k=K, tau=lambda t: (0.5, -0.2), equations=eq) for eq in ("paper", "lagrange-dalembert")]
    for key in ("q", "R_S", "theta_Y", "theta_P", "omega_S", "energy"):
        assert np.max(np.abs(runs[0][key] - runs[1][key])) < 1e-12, key
    with pytest.raises(ValueError, match="equations = 'newton'; valid: paper, lagrange-dalembert"):
        simulate(P, np.eye(3), 0.0, 0.1, T=1.0, n_steps=10, equations="newton")


def test_symbolic_transcription_of_87_92_93_matches_the_numeric_one(rng):
    """The symbolic transcription of the printed (87), (92), (93) that the chapter sets next to the
    derived operator (E.14) against the numeric transcription the audit uses (``EP.printed``). Both
    transcribe the same printed formulas, independently typed; the numeric one is checked against the
    derivation by the audit, so this ties the displayed printed rows to it."""
    import sympy as sp

    d = EP.derive("book")
    p87, p92, p93 = EP.printed_87_92_93_symbolic()
    args = [*d["gamma"], *d["angles"], *d["omega"], *d["rates"], *d["params"]]
    f = sp.lambdify(args, [p87, p92, p93], "numpy")
    for _ in range(5):
        _, g, tY, tP, w, dY, dP = _random_state(rng)
        v87, v92, v93 = f(*g, tY, tP, *w, dY, dP, *P.as_array())
        pr = EP.printed(P, g, tY, tP, w, dY, dP)
        vee = lambda W: np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(np.ravel(v87), vee(pr["87"]), rtol=1e-12, atol=1e-14)
        assert v92 == pytest.approx(pr["92"][2, 1], rel=1e-12, abs=1e-14)
        assert v93 == pytest.approx(pr["93"][0, 2], rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("form", ["book", "printed"])
def test_derivatives_on_the_axes_equal_the_free_matrix_route(form):
    """EP.derive puts the other matrices on the joint axes before it differentiates the
    constrained Lagrangian in one matrix's entries (a speed-up); the result is the same SymPy
    expression (structural equality, tolerance 0) as differentiating the Lagrangian of five free
    matrices and substituting afterwards, for the shell's fiber derivative (87) and (95)'s
    Jacobian in R_P (the others are built the same way; the generated module, compared by
    ``make check-generated``, covers them all)."""
    import sympy as sp

    free, gam, v, w, (tY, tP, dY, dP), par, _ = EP._symbols()
    OS, OY, OP, RY, RP = (free[n] for n in ("OS", "OY", "OP", "RY", "RP"))
    ell = EP.reduced_lagrangian_matrix(form)
    ell_c = ell.subs({v[i]: (par[1] * OS * gam)[i] for i in range(3)})
    RYv = sp.Matrix([[1, 0, 0], [0, sp.cos(tY), -sp.sin(tY)], [0, sp.sin(tY), sp.cos(tY)]])
    RPv = sp.Matrix([[sp.cos(tP), 0, sp.sin(tP)], [0, 1, 0], [-sp.sin(tP), 0, sp.cos(tP)]])
    on_axes = {}
    for M, val in ((OS, EP._hat(w)), (OY, dY * EP.SIG["Y"]), (OP, dP * EP.SIG["P"]), (RY, RYv),
                   (RP, RPv)):
        on_axes.update({M[i, j]: val[i, j] for i in range(3) for j in range(3)})
    d = EP.derive(form)
    old_S = sp.Matrix(EP._sigma(EP._jacobian_matrix(ell_c, OS))).xreplace(on_axes)
    old_RP = sp.Matrix(EP._jacobian_matrix(ell_c, RP)).xreplace(on_axes)
    assert d["Lambda_S"] == old_S
    assert d["dlc_dRP"] == old_RP
