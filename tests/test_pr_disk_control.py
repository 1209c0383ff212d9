"""Putkaradze & Rogers Sec. 3.1 (seed 000): the disk's controlled equations derived by SymPy and generated."""

import numpy as np
import pytest
import sympy as sp

from rollingrobots.ball import disk_control, dynamics
from rollingrobots.ball.disk_tpbvp import DiskProblem
from rollingrobots.ball.parameters import BallParameters

DISK = BallParameters.from_json("pr_disk_two_rails.json")
PROB = DiskProblem(DISK, gamma=(0.3, 0.7), alpha=2.0, beta=0.5, delta=0.1, z_a=0.2, phi_a=0.1)


def _random_y(rng, N=6):
    return np.vstack([rng.uniform(0, 2 * np.pi, (2, N)), rng.normal(size=(2, N)), rng.uniform(-1, 1, (1, N)),
                      rng.normal(size=(1, N)), rng.normal(size=(6, N))])


def test_derivation_is_regular():
    """derive(2) completes: it raises RuntimeError itself unless H_uu = diag(gamma) (3.25), so the
    assertion below repeats that check from outside; and H_uu does depend on the weights."""
    d = disk_control.derive(2)
    assert d["H_uu"] == sp.diag(*d["symbols"]["gamma"])
    assert d["H_uu"].free_symbols == set(d["symbols"]["gamma"])


def test_without_a_desired_path_the_disk_tracks_the_origin(rng):
    """z_d omitted means the desired path z_d = 0 (the signatures' default), the same for the right-hand
    side, its Jacobian, the control and H^, so a solve that gives none of them z_d is consistent (mutation
    testing, issue 10 item 7: every test passed z_d explicitly)."""
    y = _random_y(rng)
    for method in (PROB.rhs, PROB.jacobian, PROB.control, PROB.regular_hamiltonian):
        np.testing.assert_array_equal(method(y), method(y, 0.0))
    assert not np.allclose(PROB.rhs(y), PROB.rhs(y, 0.4))      # z_d does enter


def test_state_equation_matches_the_uncontrolled_disk(rng):
    """x' = f(x, pi): its phi'' component is kappa of (2.6) evaluated at u = pi (dynamics.disk_phi_ddot)."""
    y = _random_y(rng)
    rhs = PROB.rhs(y, z_d=0.4)
    u = PROB.control(y, z_d=0.4)
    np.testing.assert_allclose(rhs[2:4], u, rtol=1e-13)
    kappa = dynamics.disk_phi_ddot(DISK, y[4], y[5], y[:2].T, y[2:4].T, u.T)
    np.testing.assert_allclose(rhs[5], kappa, rtol=1e-11, atol=1e-13)


def test_control_matches_printed_3_26(rng):
    y = _random_y(rng)
    Z = PROB.rails_at(y[:2].T)
    p = DISK
    phi = y[4]
    m = np.array([p.m0, *p.masses])
    z1 = np.column_stack([np.full(y.shape[1], p.zeta0[0]), Z[0][:, :, 0]])
    z3 = np.column_stack([np.full(y.shape[1], p.zeta0[2]), Z[0][:, :, 1]])
    den = p.d[1] + np.sum(m * ((p.r * np.sin(phi)[:, None] + z1) ** 2 + (p.r * np.cos(phi)[:, None] + z3) ** 2), 1)
    lam = y[6:]
    for i in range(2):
        num = m[i + 1] * ((p.r * np.cos(phi) + Z[0][:, i, 1]) * Z[1][:, i, 0] - (p.r * np.sin(phi) + Z[0][:, i, 0]) * Z[1][:, i, 1])
        pi_printed = -(lam[2 + i] + lam[5] * num / den) / PROB.gamma[i]
        np.testing.assert_allclose(PROB.control(y)[i], pi_printed, rtol=1e-12)


@pytest.mark.ledger("pr", "(3.28)")
def test_tpbvp_is_the_hamiltonian_system_of_the_regular_hamiltonian(rng):
    """x' = H^_lambda, lambda' = -H^_x, by central differences of the generated H^ (rails re-evaluated)."""
    y = _random_y(rng, 3)
    rhs = PROB.rhs(y, z_d=0.3)
    h = 1e-6
    for k in range(12):
        e = np.zeros((12, 1))
        e[k] = h
        dH = (PROB.regular_hamiltonian(y + e, 0.3) - PROB.regular_hamiltonian(y - e, 0.3)) / (2 * h)
        want = dH if k >= 6 else -dH          # x' = H_lambda (k >= 6 are lambdas), lambda' = -H_x
        target = rhs[k - 6] if k >= 6 else rhs[6 + k]
        np.testing.assert_allclose(target, want, rtol=1e-6, atol=1e-7)


def test_jacobian_by_central_differences(rng):
    y = _random_y(rng, 3)
    J = PROB.jacobian(y, 0.3)
    h = 1e-6
    for k in range(12):
        e = np.zeros((12, 1))
        e[k] = h
        num = (PROB.rhs(y + e, 0.3) - PROB.rhs(y - e, 0.3)) / (2 * h)
        np.testing.assert_allclose(J[:, k, :], num, rtol=1e-6, atol=1e-6)


def test_pi_minimizes_H(rng):
    """H_u = 0 at pi and H_uu = diag(gamma) > 0: H(pi + e) - H(pi) = gamma e^2 / 2."""
    d = disk_control.derive(2)
    s = d["symbols"]
    y = _random_y(rng, 1)[:, 0]
    Z = PROB.rails_at(y[:2][None])
    subs = dict(zip(d["y"], y))
    for i in range(2):
        for k in range(5):
            subs[s["Z"][i][k][0]] = Z[k][0, i, 0]
            subs[s["Z"][i][k][1]] = Z[k][0, i, 1]
    par = [s["r"], s["g"], s["d2"], *s["m"], *s["zeta0"], *s["gamma"], s["alpha"], s["beta"], s["delta"],
           s["z_a"], s["phi_a"], s["Fe1"]]
    subs.update(dict(zip(par, PROB.vector)))
    subs[s["z_d"]] = 0.3
    pi = [float(v) for v in d["pi"].subs(subs)]
    H = sp.lambdify(s["u"], d["H"].subs(subs))
    H0 = H(*pi)
    for i in range(2):
        e = [0.0, 0.0]
        e[i] = 0.01
        assert H(*(np.array(pi) + e)) - H0 == pytest.approx(PROB.gamma[i] * 0.01**2 / 2, rel=1e-6)


def test_bad_problem_is_rejected():
    with pytest.raises(ValueError, match="gamma"):
        DiskProblem(DISK, gamma=(0.3, 0.0))
    with pytest.raises(ValueError, match="n = 2"):
        DiskProblem(BallParameters.from_json("pr_ball_three_rails.json"), gamma=(1, 1))


# --- boundary conditions (3.7), (3.8) and the endpoint function (3.19) -------------------

from rollingrobots.generated import disk_control_n2 as gen  # noqa: E402

TARGETS = np.array([-1.5, -1.6, 0.1, -0.2, 0.05, 0.01, 0.3, -0.1, 1.0, 0.02])


@pytest.mark.ledger("pr", "(3.2)", "(3.8)", "(3.19)")
def test_final_conditions_match_the_paper(rng):
    """psi of (3.8) and lambda(b) - G_x(b) transcribed by hand: Pi, rest, position; G = nu^T psi."""
    yb = _random_y(rng, 1)[:, 0]
    nu = rng.normal(size=5)
    Z = PROB.rails_at(yb[:2][None])
    out = gen.final_conditions(yb, nu, Z[0][0], Z[1][0], PROB.vector, TARGETS)
    p, phi = DISK, yb[4]
    m = np.array([p.m0, *p.masses])
    zeta = np.vstack([p.zeta0, *(rail.zeta(yb[i]) for i, rail in enumerate(p.rails))])
    cm = m @ zeta / p.M
    Lam = np.array([[np.cos(phi), 0, -np.sin(phi)], [0, 1, 0], [np.sin(phi), 0, np.cos(phi)]])
    Pi = (Lam @ cm)[0]
    psi = [Pi - TARGETS[5], yb[2] - TARGETS[6], yb[3] - TARGETS[7], PROB.z_a - p.r * (phi - PROB.phi_a) - TARGETS[8],
           -p.r * yb[5] - TARGETS[9]]
    np.testing.assert_allclose(out[:5], psi, atol=1e-14)
    # G_x(b) by central differences of nu^T psi (rails re-evaluated)
    h = 1e-6

    def G(y):
        Zy = PROB.rails_at(y[:2][None])
        return nu @ gen.final_conditions(y, nu, Zy[0][0], Zy[1][0], PROB.vector, TARGETS)[:5]

    Gx = np.array([(G(yb + h * e) - G(yb - h * e)) / (2 * h) for e in np.eye(12)[:6]])
    np.testing.assert_allclose(out[5:], yb[6:] - Gx, rtol=1e-7, atol=1e-8)


def test_boundary_jacobians_by_central_differences(rng):
    ya = _random_y(rng, 1)[:, 0]
    yb = _random_y(rng, 1)[:, 0]
    nu = rng.normal(size=5)
    h = 1e-6
    Ja = gen.initial_conditions_jacobian(ya, PROB.vector, TARGETS)
    num = np.column_stack([(gen.initial_conditions(ya + h * e, PROB.vector, TARGETS)
                            - gen.initial_conditions(ya - h * e, PROB.vector, TARGETS)) / (2 * h) for e in np.eye(12)])
    np.testing.assert_allclose(Ja, num, atol=1e-8)

    def fin(v):
        y, n_ = v[:12], v[12:]
        Z = PROB.rails_at(y[:2][None])
        return gen.final_conditions(y, n_, Z[0][0], Z[1][0], PROB.vector, TARGETS)

    v = np.concatenate([yb, nu])
    Z = PROB.rails_at(yb[:2][None])
    Jb = gen.final_conditions_jacobian(yb, nu, Z[0][0], Z[1][0], Z[2][0], PROB.vector, TARGETS)
    num = np.column_stack([(fin(v + h * e) - fin(v - h * e)) / (2 * h) for e in np.eye(17)])
    np.testing.assert_allclose(Jb, num, rtol=1e-6, atol=1e-7)


@pytest.mark.ledger("pr", "(3.10)")
def test_running_cost_is_3_10_at_pi(rng):
    y = _random_y(rng)
    zd = rng.normal(size=y.shape[1])
    Z = PROB.rails_at(y[:2].T)
    u = PROB.control(y, zd)
    L = gen.running_cost(y.T, Z[0], Z[1], PROB.vector, zd)
    z = PROB.z_a - DISK.r * (y[4] - PROB.phi_a)
    want = (PROB.alpha / 2 * (z - zd) ** 2 + PROB.beta / 2 * (DISK.r * y[5]) ** 2
            + 0.5 * (PROB.gamma[0] * u[0] ** 2 + PROB.gamma[1] * u[1] ** 2) + PROB.delta)
    np.testing.assert_allclose(L, want, rtol=1e-12)


def test_structured_costate_equations_agree_with_the_direct_derivative():
    """(DC.1)-(DC.3) of the chapter: -H_x with kappa's partials as symbols and kappa_x = (N_x -
    kappa D_x)/D, against SymPy's direct -H_x at u = pi.  Both come from derive()'s H, so this
    checks the presentation (quotient rule, block structure), not H itself (other tests do)."""
    d = disk_control.derive(1)
    assert disk_control.costate_structure_residual(1) < 1e-10
    # the structured H_theta block really carries the rail's partials (not identically zero)
    assert d["N_x"][0] != 0 and d["D_x"][0] != 0
